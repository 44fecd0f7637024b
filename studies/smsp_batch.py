"""The SMSP batch: sea states 4, 5, 6 x destroyer, frigate, carrier x time scaling 1 and 0.5.

    python -m studies.smsp_batch [--out results/smsp-batch] [--quick] [--workers N] [--scheduler ADDRESS]
    hyde study smsp-batch ...

Each of the 18 cases is a co-design optimum verified in the nonlinear closed loop; a case that
cannot be met (the heave amplitude beyond the 3.0 m stroke, say) is a row with the reason, not
a crash.  Writes ``batch.csv``, ``batch.png/.svg`` and ``summary.md``; resumable.
"""
from __future__ import annotations

import sys
from pathlib import Path

from optimize.certify import QUICK_RECORDS
from studies.smsp_row import MARGIN_RETRIES, QUICK_MARGIN_RETRIES
from studies.smsp_row import MAX_ITERATIONS as SMSP_MAX_ITERATIONS
from studies.smsp_row import (hardware_summary, load_config_dict, margin_note, parts_of_config, solve_point)
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
from studies.reporting import number, save_figure_atomic, write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.smsp_pareto import add_study_arguments
from studies.console import Parser

NAME = "smsp-batch"
SEA_STATES = (4, 5, 6)
SHIPS = ("destroyer", "frigate", "carrier")
TIME_SCALES = (1.0, 0.5)
QUICK_CASES = (("destroyer", 5, 0.5), ("carrier", 6, 1.0))
QUICK_DUTY = {"verify_records": QUICK_RECORDS}  # records as long as the design's: fewer of them


def cases(quick: bool):
    """The (ship, sea state, time scale) of every case: all 18, or the two :data:`QUICK_CASES`."""
    if quick:
        return list(QUICK_CASES)
    return [(ship, ss, ts) for ts in TIME_SCALES for ss in SEA_STATES for ship in SHIPS]


def evaluate_case(spec: dict, previous: dict | None) -> dict:
    """One case (a runner task; ``previous`` unused): the configuration with the case's duty,
    co-designed and certified by :func:`studies.smsp_row.solve_point` (the one path).  The row adds ship, sea state, time scale
    and ``outcome``: "verified", "cannot be met" (infeasible requirements) or "failed"."""
    config = spec["config"]
    config = {**config, "duty": {**config.get("duty", {}), "sea_state": spec["sea_state"], "ship": spec["ship"],
                                 "time_scale": spec["time_scale"]}}
    params, req, duty = parts_of_config(config)
    options = SolverOptions(max_wall_time_s=spec["max_time_s"], max_iterations=spec["max_iterations"])
    row = solve_point(params, req, duty, structure=spec["structure"], options=options,
                         margin_retries=spec.get("margin_retries", MARGIN_RETRIES))
    ok = bool(row.get("solved")) and bool(row.get("verified"))
    return {"ship": spec["ship"], "sea_state": spec["sea_state"], "time_scale": spec["time_scale"],
            "outcome": "verified" if ok else ("cannot be met" if row["status"] == "infeasible requirements" else "failed"),
            **row}


COLUMNS = ["ship", "sea_state", "time_scale", "outcome", "pump_power_kw", "accumulator_volume_l", "supply_pressure_mpa",
           "empty_table_supply_mpa", "bore_mm", "valve_rated_flow_l_min", "energy_kwh_per_h", "verified_heave_error_mm", "verified_pitch_error_deg",
           "status", "iterations", "binding", "failed_checks", "reason", "margin_retries", "margins", "margin_history"]


def run(out_dir: Path, *, quick: bool = False, workers: int = 1, scheduler: str | None = None, config: dict | None = None,
        structure: str = "feedforward", max_time_s: float = SAFETY_WALL_TIME_S,
        max_iterations: int = SMSP_MAX_ITERATIONS) -> int:
    """Run the batch into ``out_dir`` (resuming stored points), write batch.csv, batch.png/.svg and summary.md.

    ``quick``: the two quick cases, certified on QUICK_RECORDS records (unless the config sets it);
    ``max_time_s`` is the solver's wall-time limit per case [s].  Returns 0: failed cases and cases
    that cannot be met are rows of the outputs, not reported by the exit code.
    """
    out_dir = Path(out_dir)
    config = dict(config or {})
    if quick:
        config["duty"] = {**QUICK_DUTY, **config.get("duty", {})}
    chains = [Chain((Point(f"{ship}-ss{ss}-ts{ts:g}", {"ship": ship, "sea_state": ss, "time_scale": ts, "config": config,
                                                       "structure": structure, "max_time_s": max_time_s,
                                                       "max_iterations": max_iterations,
                                                       "margin_retries": QUICK_MARGIN_RETRIES if quick else MARGIN_RETRIES}),))
              for ship, ss, ts in cases(quick)]
    rows = run_study(out_dir, chains, evaluate_case, workers=workers, scheduler=scheduler, label=NAME)
    design_columns = sorted({k for r in rows for k in r if k.startswith("x.")})
    write_csv_atomic(out_dir / "batch.csv", rows, COLUMNS + design_columns)
    batch_figure(rows, out_dir / "batch")
    write_text_atomic(out_dir / "summary.md", summary(rows, quick))
    n_ok = sum(r["outcome"] == "verified" for r in rows)
    print(f"[{NAME}] wrote {out_dir / 'batch.csv'}, batch.png and summary.md; {n_ok} of {len(rows)} cases verified",
          flush=True)
    return 0


def batch_figure(rows, stem):
    """``stem``.png/.svg: the verified optimum's installed pump power [kW] per sea state and ship, one
    panel per time scale; a case that failed or cannot be met is labelled so instead of a bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from studies.axes import engineering_axis

    scales = sorted({r["time_scale"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, len(scales), figsize=(5.5 * len(scales), 4.2), squeeze=False, sharey=True)
    colors = {"destroyer": "tab:blue", "frigate": "tab:green", "carrier": "tab:purple"}
    for ax, ts in zip(axes[0], scales):
        for k, ship in enumerate(SHIPS):
            sel = [r for r in rows if r["time_scale"] == ts and r["ship"] == ship]
            for r in sel:
                x = r["sea_state"] + (k - 1) * 0.22
                if r["outcome"] == "verified":
                    ax.bar(x, r["pump_power_kw"], width=0.2, color=colors[ship])
                    ax.text(x, r["pump_power_kw"], f"{r['pump_power_kw']:.0f}", ha="center", va="bottom", fontsize=7)
                else:
                    ax.bar(x, 0.0, width=0.2)
                    ax.text(x, 1.0, "cannot be met" if r["outcome"] == "cannot be met" else "failed", rotation=90,
                            ha="center", va="bottom", fontsize=7, color="tab:red")
        ax.set_title(f"time scale {ts:g}" + (" (frequencies x2)" if ts == 0.5 else ""), fontsize=10)
        ax.set_xticks(SEA_STATES)
        engineering_axis(ax, "x", label="sea state")
        ax.grid(True, axis="y", alpha=0.3)
    engineering_axis(axes[0][0], "y", label="installed pump power of the verified optimum [kW]")  # shared by all
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colors.values()]
    axes[0][-1].legend(handles, list(colors), fontsize=8)
    fig.suptitle("SMSP co-design across sea states, ships and time scaling", fontsize=11)
    save_figure_atomic(fig, stem)
    plt.close(fig)


def summary(rows, quick) -> str:
    """summary.md: the figure and one table row per case (outcome, hardware, verified heave error
    [mm], reason, reserves used)."""
    lines = [f"# SMSP batch{' (quick run)' if quick else ''}", "", "![batch](batch.png)", "",
             "A case that fails verification is solved again with the reserves its failed checks call for (at most "
             "twice); the reserves column says what was used.", "",
             "| ship | sea state | time scale | outcome | design | heave error [mm] | reason | reserves |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        err = number(r.get("verified_heave_error_mm"))
        lines.append(f"| {r['ship']} | {r['sea_state']} | {r['time_scale']:g} | {r['outcome']} | {hardware_summary(r)} | "
                     f"{err:.2f} | {r.get('reason') or ''} | {margin_note(r)} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """``hyde study smsp-batch``: parse ``argv`` and :func:`run`."""
    parser = Parser(prog="hyde study smsp-batch", description=__doc__.split("\n")[0])
    add_study_arguments(parser, f"results/{NAME}")
    args = parser.parse_args(argv)
    return run(Path(args.out), quick=args.quick, workers=args.workers, scheduler=args.scheduler,
               config=load_config_dict(args.config), max_time_s=args.max_time)


if __name__ == "__main__":
    sys.exit(main())
