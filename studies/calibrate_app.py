"""hyde calibrate NAME [DATA]: fit a system's model parameters to measurements (optimize/calibrate.py).

Writes ``--out``/calibration.json (estimates, 95 % intervals, correlation, residuals, the
chi-square test, the nonlinear simulation's check) and calibration.png (measured against
fitted), and, when the fit converged with no parameter on a bound, calibrated_params.toml (the
estimates and where they came from) and the model's CONFIG_FILE, calibrated_config.toml (read by
``hyde optimize NAME --config``, with the [calibration] table that marks the fit converged).
Exit 0 when the model explains the data (the chi-square test, optimize.calibrate.P_MISSING), 1
when physics is missing, 2 for bad data (nothing written), 4 when the fit failed (no parameter file).
"""
from __future__ import annotations

import argparse
import importlib
from pathlib import Path

import numpy as np

from optimize.calibrate import MARKER, calibrate, config_text, file_sha256, fitted_distribution, params_toml
from optimize.result_file import write_json_atomic
from optimize.system_run import EXIT_CODES, FAILED
from optimize.registry import CALIBRATIONS
from studies.console import EXIT_FAILED, EXIT_OK, say
from studies.reporting import save_figure_atomic, write_text_atomic
from studies.console import Parser

PARAMS_FILE = "calibrated_params.toml"
MAX_STARTS = 100  # each start is a full fit: the flexible joint's take 13 s


def build_parser() -> argparse.ArgumentParser:
    """NAME, DATA (default: the measurements hyde ships for NAME), --out, --starts."""
    parser = Parser(prog="hyde calibrate", description=__doc__.splitlines()[0])
    parser.add_argument("name", metavar="NAME", help=f"one of: {', '.join(CALIBRATIONS)}")
    parser.add_argument("data", nargs="?", default=None, help="CSV of measurements (default: the shipped thesis data)")
    parser.add_argument("--out", default=None, help="output directory (default results/calibrate-NAME)")
    parser.add_argument("--starts", type=int, default=6, help=f"fit starts (the priors first, then random), 1 to {MAX_STARTS}; default 6")
    return parser


def run(argv=None) -> int:
    """Fit, report, write the report and the figure, and the parameter files of a fit that converged
    off its bounds; exit 0 when the chi-square test finds that the model explains the data, 1 when
    physics is missing, 4 when the fit failed."""
    args = build_parser().parse_args(argv)
    if args.name not in CALIBRATIONS:
        raise ValueError(f"name = {args.name!r} has no calibration; choose one of: {', '.join(CALIBRATIONS)}")
    if not 1 <= args.starts <= MAX_STARTS:
        raise ValueError(f"--starts = {args.starts} is out of range; allowed: 1 to {MAX_STARTS}")
    model = importlib.import_module(CALIBRATIONS[args.name])
    path = Path(args.data) if args.data else Path(str(model.shipped_data_path()))
    out = Path(args.out or f"results/calibrate-{args.name}")
    quantity, unit, factor = model.DISPLAY
    data, result, after = calibrate(model, path, starts=args.starts)
    measured, sigma = result.measured, result.sigma
    say(f"hyde: calibrating {args.name} to {path} ({len(measured)} points, {len(model.PARAMETERS)} parameters: "
        f"{', '.join(p.name for p in model.PARAMETERS)})")
    for line in result.lines(unit, factor):
        say(f"  {line}")
    prior = {p.name: p.prior_mean for p in model.PARAMETERS if p.prior_mean is not None}
    before = np.array(model.simulated(data, prior)) if prior else None
    say("  nonlinear simulation with the calibrated parameters: " + ", ".join(
        f"{lab}: {m * factor:.3g} -> {a * factor:.3g} {unit}" for lab, m, a in zip(result.labels, measured, after)))
    worst = float(np.max(np.abs(result.residuals)))
    worst_sim = float(np.max(np.abs(after - measured)))
    say(f"  worst residual {worst * factor:.3g} {unit} (the fitted model), {worst_sim * factor:.3g} {unit} "
        f"(the nonlinear simulation)")
    shown = args.data if args.data else f"shipped: {path.name}"  # no machine's absolute path in the file
    failure = result.failure
    calibration = {"system": args.name, "data": shown, "data_sha256": file_sha256(path), "status": result.status,
                   "converged": failure is None, "p_value": result.p_value,
                   "model_explains_data": result.explains_data, "cost": result.cost, "chi2": result.chi2,
                   "dof": result.dof, "worst_residual": worst, "worst_simulated_residual": worst_sim}
    assert set(MARKER) <= set(calibration)
    write_json_atomic(out / "calibration.json", {
        **calibration, "failure": failure,
        "parameters": {p.name: {"estimate": result.estimates[p.name], "half_width_95": result.half_widths[p.name],
                                "interval_95": list(result.interval(p.name)),
                                "interval_95_method": "profile likelihood" if p.name in result.intervals else "Gauss-Newton",
                                "half_width_95_data_alone": result.data_half_widths[p.name],
                                "interval_95_data_alone": (list(result.data_intervals[p.name])
                                                           if p.name in result.data_intervals else None),
                                "prior_dominates": p.name in result.prior_dominated, "unit": p.unit, "prior_mean": p.prior_mean, "prior_sd": p.prior_sd,
                                "lower": p.lower, "upper": p.upper} for p in model.PARAMETERS},
        "correlation": result.correlation.tolist(),
        "fitted_distribution": fitted_distribution(result),
        "data_valleys": [dict(zip([p.name for p in model.PARAMETERS], v)) for v in result.valleys],
        "points": [{"label": lab, "measured": m, "sigma": s, "fitted": f, "simulated": a,
                    "simulated_before": None if before is None else b}
                   for lab, m, s, f, a, b in zip(result.labels, measured, sigma, result.predicted, after,
                                                 before if before is not None else [None] * len(after))]})
    figure(result, after, before, quantity, unit, factor, out / "calibration", f"{args.name}: measured against fitted")
    files = [out / PARAMS_FILE] + ([out / model.CONFIG_FILE] if hasattr(model, "config_toml") else [])
    if failure is not None:
        for stale in files:  # an earlier run's files in --out would read as this fit's
            stale.unlink(missing_ok=True)
        say(f"  wrote {out / 'calibration.json'} and calibration.png")
        say(f"hyde: calibration failed: {failure}; no parameter file written")
        return EXIT_CODES[FAILED]
    write_text_atomic(out / PARAMS_FILE, params_toml(result.estimates, calibration))
    if hasattr(model, "config_toml"):  # a contract system reads its calibration through --config
        write_text_atomic(out / model.CONFIG_FILE, config_text(model, result.estimates, calibration, result))
    say(f"  wrote {', '.join(str(f) for f in files)}, calibration.json and calibration.png")
    say(f"hyde: {result.verdict}")
    return EXIT_OK if result.explains_data else EXIT_FAILED


def figure(result, simulated, before, quantity, unit, factor, stem, title):
    """Measured (with sigma bars), fitted (the calibrated model), the nonlinear simulation before
    and after the calibration, one column per point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from studies.axes import engineering_axis

    x = np.arange(len(result.labels))
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.errorbar(x, result.measured * factor, yerr=result.sigma * factor, fmt="ko", capsize=4, label="measured")
    ax.plot(x, result.predicted * factor, "s-", color="C0", label="calibrated model (the fitted prediction)")
    ax.plot(x, simulated * factor, "^--", color="C2", label="calibrated model, nonlinear simulation")
    if before is not None:
        ax.plot(x, before * factor, "v:", color="C3", label="model before calibration, nonlinear simulation")
    ax.set_xticks(x, result.labels)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    engineering_axis(ax, "y", label=f"{quantity} [{unit}]")
    ax.set_title(title)
    fig.tight_layout()
    save_figure_atomic(fig, stem)
    plt.close(fig)
