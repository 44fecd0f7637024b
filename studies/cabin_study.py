"""The forwarder-cabin study: the thesis reproduced, hyde's co-designed optimum, two fronts.

    python -m studies.cabin_study [--out results/cabin] [--quick] [--workers N] [--scheduler ADDRESS]
    hyde study cabin ...

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis MMK 2016:13), "the thesis".

(a) ``reproduction.csv``: hyde's model of the thesis's rig and controller (design.systems.cabin_design.thesis_design)
    on the four roll tests of sec. 4.2 (6/4/2/2 deg at 0.5/1/1.5/2 Hz) with the 80 ms delay and with
    40 ms, beside the thesis's measured damping (63/48/19/-6 %, sec. 5), its own simulation's
    80 ms -> 40 ms effect (sec. 5) and the pure-delay cap 1 - sin(w tau) (REFERENCE.md);
(b) ``designs.csv`` and ``designs/<name>/result.json``: the thesis's design verified, hyde's
    co-design without compensator (the targets, and the best 1 Hz damping it can reach), with the
    disturbance feedforward, and (not in --quick) with a Smith predictor, each verified in the
    nonlinear simulation; ``hyde verify designs/<name>/result.json`` re-checks any of them;
(c) ``front_flow.csv``: valve rated flow against the damping required at 1.5 Hz (feedforward
    designs), and ``front_delay.csv``: the best damping at 1 Hz against the command delay 20-120 ms,
    without and with the feedforward; each point a warm-started, verified solve, failed and
    dominated points marked;
(d) figures (PNG + SVG): damping against frequency (with the rig calibrated to its measured
    damping, ``hyde calibrate cabin``), both fronts, roll-rate traces; ``summary.md``.

Every solve and simulation is a point of ``studies.runner.run_study``: stored as it finishes, so an
interrupted study resumes and gives the same CSV.  Each solve is the cabin System's
(design.systems.cabin_system) co-design through the one path's solve
(optimize.system_run.codesign), checked at the nominal amplitudes and the point's delay.
"""
from __future__ import annotations

from optimize.limits import SAFETY_WALL_TIME_S
import argparse
import math
import sys
from pathlib import Path

import numpy as np

from optimize.pareto import dominated
from studies.reporting import number, write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.console import Parser

NAME = "cabin"
FREQUENCIES_HZ = (0.5, 1.0, 1.5, 2.0)
AMPLITUDES_DEG = (6.0, 4.0, 2.0, 2.0)  # sec. 4.2: the Stewart rig's roll tests
# sec. 5: measured roll damping at the four tests (80 ms delay)
THESIS_MEASURED = (0.63, 0.48, 0.19, -0.06)
# sec. 5: the thesis's simulation, 80 ms -> 40 ms: "from 70% to 78%", "40% to 56%", "5% to 34%";
# at 2 Hz an amplification (value not given) turned into 13 % damping
THESIS_SIM_80MS = (0.70, 0.40, 0.05, None)
THESIS_SIM_40MS = (0.78, 0.56, 0.34, 0.13)
TARGETS = (0.70, 0.55, 0.0, 0.0)  # the targets

FLOW_FRONT = (0.40, 0.45, 0.50, 0.55, 0.60, 0.65)  # damping required at 1.5 Hz; below 0.4 it does not bind
FLOW_FRONT_QUICK = (0.45, 0.55, 0.65)
DELAY_FRONT_MS = (20, 40, 60, 80, 100, 120)
DELAY_FRONT_QUICK_MS = (40, 80, 120)
TRACE_STEP = 5  # keep every 5th 1 ms sample of the stored roll-rate traces

REPRODUCTION_COLUMNS = ["frequency_hz", "amplitude_deg", "delay_ms", "hyde_simulated", "hyde_linear",
                        "calibrated_simulated", "calibrated_linear", "thesis_measured", "thesis_simulated",
                        "pure_delay_bound"]
DESIGN_COLUMNS = ["design", "compensator", "objective", "status", "solved", "verified", "failed_checks",
                  *[f"damping_{f:g}_hz" for f in FREQUENCIES_HZ], *[f"linear_{f:g}_hz" for f in FREQUENCIES_HZ],
                  "bore_mm", "rod_mm", "valve_rated_flow_l_min", "supply_pressure_mpa", "hydraulic_power_kw",
                  "prediction_horizon_ms", "iterations"]
FRONT_COLUMNS = ["front", "compensator", "epsilon", "x", "y", "point", "reason", "status", "solved", "verified",
                 *[f"damping_{f:g}_hz" for f in FREQUENCIES_HZ], "valve_rated_flow_l_min", "hydraulic_power_kw",
                 "slope", "slope_unit"]


# --------------------------------------------------------------------------- point evaluation
def _case(spec: dict):
    """The cabin System's case of a point: its delay, its damping targets, compensator and
    objective, and no delay spread (the thesis's tests at exactly the point's delay)."""
    from design.systems.cabin import CabinParams
    from design.systems.cabin_design import ROLL_TESTS
    from design.systems.cabin_system import SYSTEM

    targets = {name: float(t) for (_, _, name), t in zip(ROLL_TESTS, spec["min_damping"])}
    objective = "hydraulic_power" if spec["objective"] == "thesis" else spec["objective"]
    requirements = SYSTEM.Requirements(**targets, compensator=spec["compensator"], objective=objective,
                                       objective_frequency_hz=float(spec.get("objective_frequency_hz", 1.0)))
    return SYSTEM.case(CabinParams(command_delay_s=round(spec["delay_ms"] * 1e-3, 9)), requirements,
                       SYSTEM.Duty(delay_spread_ms=0))


def _trace(run) -> dict:
    keep = run.t_s >= run.t_s[-1] - 2.0 / run.frequency_hz
    idx = np.flatnonzero(keep)[::TRACE_STEP]
    return {"t_s": [float(v) for v in run.t_s[idx] - run.t_s[idx[0]]],
            "upper_roll_rate_rad_s": [float(v) for v in run.upper_roll_rate_rad_s[idx]],
            "lower_roll_rate_rad_s": [float(v) for v in run.lower_roll_rate_rad_s[idx]]}


def evaluate_reproduction(spec: dict) -> dict:
    """One reproduction test: the thesis's design at the spec's delay, simulated and linear damping [-].

    Also the pure-delay cap 1 - sin(w tau), with w tau capped at pi / 2 (the cap is 0 beyond).
    """
    from design.control import cabin_controllers as ctl
    from design.systems import cabin_sim as sim
    from design.systems.cabin_checks import at_delay, linear_damping
    from design.systems.cabin_design import thesis_design

    d = at_delay(thesis_design(), spec["delay_ms"] * 1e-3)
    f, a = spec["frequency_hz"], spec["amplitude_deg"]
    damping = ctl.roll_rate_damping(sim.roll_test(d.params, d.gains, a, f))
    return {"hyde_simulated": damping, "hyde_linear": float(linear_damping(d, (f,))[0]),
            "pure_delay_bound": 1.0 - math.sin(min(2 * math.pi * f * spec["delay_ms"] * 1e-3, math.pi / 2))}


def _design_row(design, verification, linear) -> dict:
    from design.control import cabin_controllers as ctl
    from design.systems.cabin import LPM
    from design.systems.cabin_design import design_values

    sim_d = {}
    for c in verification.checks:
        for f in FREQUENCIES_HZ:
            if c.requirement.startswith(f"roll damping at {f:g} Hz"):
                sim_d[f] = c.measured / 100.0
    p = design.params
    row = {f"damping_{f:g}_hz": sim_d.get(f) for f in FREQUENCIES_HZ}
    row.update({f"linear_{f:g}_hz": float(v) for f, v in zip(FREQUENCIES_HZ, linear)})
    row.update(verified=verification.passed, failed_checks="; ".join(c.requirement for c in verification.failed),
               bore_mm=p.bore_m * 1e3, rod_mm=p.rod_m * 1e3, valve_rated_flow_l_min=p.valve_rated_flow_m3_s / LPM,
               supply_pressure_mpa=design.supply_pressure_pa / 1e6, hydraulic_power_kw=design.hydraulic_power_w / 1e3,
               prediction_horizon_ms=(design.compensator.prediction_horizon_s * 1e3
                                      if design.compensator.kind == ctl.FEEDFORWARD else None),
               values=design_values(design), checks=verification.as_dict()["checks"])
    return row


def evaluate_design(spec: dict, previous: dict | None) -> dict:
    """One co-design (or the thesis's design), checked at its delay."""
    from design.systems.cabin_checks import linear_damping, verify
    from design.systems.cabin_design import thesis_design
    from design.systems.cabin_system import SYSTEM, case_delays, design_of, rig
    from optimize.solve import SolverOptions
    from optimize.system_run import codesign

    case = _case(spec)
    req = case.requirements
    if spec["objective"] == "thesis":
        design = thesis_design(rig(case))
        v = verify(design, req, case_delays(case))
        row = {"status": "not optimised", "solved": True, "iterations": 0}
    else:
        source = (previous or {}).get("anchor") if spec.get("start") == "anchor" else previous
        initial = None
        if source and source.get("solved") and source.get("compensator") == spec["compensator"]:
            initial = source["values"]
        options = SolverOptions(max_iterations=spec["max_iterations"], max_wall_time_s=spec["max_time_s"])
        solved = codesign(SYSTEM, case, options, initial=initial, fallback=spec["exact_retry"])
        design = design_of(case, solved.values)
        v = verify(design, req, case_delays(case))
        s = solved.solve
        row = {"status": s.status, "solved": bool(s.success), "iterations": s.iterations,
               "violated": "; ".join(c.name for c in s.constraints if c.violated)}
        eps = spec.get("epsilon_constraint")
        if eps:  # d valve flow [L/min] / d damping bound: the multiplier, in the objective's unit
            row["slope"] = _multiplier(s, eps)
    row.update(_design_row(design, v, linear_damping(design, FREQUENCIES_HZ)))
    row.update(design=spec.get("name", ""), compensator=spec["compensator"], objective=spec["objective"])
    # the continuation's anchor travels with the rows: an "anchor" point hands its own optimum on
    if spec.get("anchor"):
        row["anchor"] = {k: row[k] for k in ("values", "solved", "compensator")}
    else:
        row["anchor"] = (previous or {}).get("anchor")
    if spec.get("trace_hz"):
        key = (case_delays(case)[0], spec["trace_hz"])
        row["trace"] = _trace(v.traces[key])
    return row


def _multiplier(solve, name: str):
    for c in solve.constraints:
        if c.name.startswith(name):
            m = getattr(c, "multiplier", None)
            return None if m is None else float(m)
    return None


def evaluate_calibration(spec: dict) -> dict:
    """The rig calibrated to its measured damping (``hyde calibrate cabin`` on the shipped data:
    optimize/cabin_calibration.py), and the thesis's controller on the calibrated model at the four
    tests: the fitted values with their 95 % half-widths, the linear and the simulated damping [-]."""
    from optimize import cabin_calibration as model
    from optimize.calibrate import calibrate

    data, result, simulated = calibrate(model)
    assert tuple(data["frequency"]) == FREQUENCIES_HZ  # the shipped data are the four tests, in order
    return {"estimates": {k: float(v) for k, v in result.estimates.items()},
            "half_widths": {k: float(v) for k, v in result.half_widths.items()},
            "calibrated_linear": [float(x) for x in result.predicted],  # the fit's own linear estimate
            "calibrated_simulated": [float(x) for x in simulated]}


def evaluate(spec: dict, previous: dict | None) -> dict:
    """The runner's task: a reproduction test, the calibration or a design solve, as ``spec['task']`` says."""
    if spec["task"] == "reproduction":
        return evaluate_reproduction(spec)
    if spec["task"] == "calibration":
        return evaluate_calibration(spec)
    return evaluate_design(spec, previous)


# --------------------------------------------------------------------------- the study
def _design_spec(name, compensator, objective, min_damping, delay_ms=80, quick=False, **extra) -> dict:
    return {"task": "design", "name": name, "compensator": compensator, "objective": objective,
            "min_damping": list(min_damping), "delay_ms": delay_ms, "max_iterations": 150 if quick else 400,
            "max_time_s": SAFETY_WALL_TIME_S, "exact_retry": not quick, **extra}


def chains(quick: bool) -> list[Chain]:
    """Two chains: the reproduction's simulations, and every solve in one warm-started sequence.

    Each solve starts from the optimum of the point it names ("start"): its neighbour in the
    chain by default, or the last "anchor" (the nominal 80 ms design of its compensator), so the
    delay sweeps walk from 80 ms down to 20 ms neighbour by neighbour and then, from the anchor
    again, up to 120 ms; the flow front starts from the feedforward optimum.
    """
    out = [Chain(tuple(Point(f"reproduction-{d}ms-{f:g}hz", {"task": "reproduction", "frequency_hz": f,
                                                             "amplitude_deg": a, "delay_ms": d})
                       for d in (80, 40) for f, a in zip(FREQUENCIES_HZ, AMPLITUDES_DEG))
                 + (Point("calibration", {"task": "calibration"}),))]
    delays = DELAY_FRONT_QUICK_MS if quick else DELAY_FRONT_MS
    flow = FLOW_FRONT_QUICK if quick else FLOW_FRONT

    def delay_points(comp):
        down = sorted((d for d in delays if d < 80), reverse=True)
        up = sorted(d for d in delays if d > 80)
        order = [(80, {"start": "anchor", "anchor": True})] + [(d, {}) for d in down]
        order += [(d, {"start": "anchor"} if i == 0 else {}) for i, d in enumerate(up)]
        return [Point(f"front_delay-{comp}-{d:03d}ms", {
            **_design_spec("", comp, "damping", (0.0, 0.0, 0.0, 0.0), delay_ms=d, quick=quick,
                           objective_frequency_hz=1.0), "front": "delay", "epsilon": d, **how}) for d, how in order]

    points = [Point("design-thesis", _design_spec("thesis", "none", "thesis", TARGETS, trace_hz=1.0)),
              Point("design-none-best", _design_spec("hyde, no compensator (best 1 Hz)", "none", "damping",
                                                     (0.0, 0.0, 0.0, 0.0), quick=quick, objective_frequency_hz=1.0,
                                                     trace_hz=1.0, anchor=True)),
              Point("design-none-targets", _design_spec("hyde, no compensator (targets)", "none", "hydraulic_power",
                                                        TARGETS, quick=quick, trace_hz=1.0, start="anchor")),
              *delay_points("none"),
              Point("design-feedforward", _design_spec("hyde, disturbance feedforward", "feedforward",
                                                       "hydraulic_power", TARGETS, quick=quick, trace_hz=1.0,
                                                       anchor=True)),
              *[Point(f"front_flow-{i:02d}-d15={eps:g}", {
                  **_design_spec("", "feedforward", "valve_flow", (0.70, 0.55, eps, 0.0), quick=quick,
                                 epsilon_constraint="roll damping at 1.5 Hz"), "front": "flow", "epsilon": eps})
                for i, eps in enumerate(flow)],
              *delay_points("feedforward")]
    if not quick:
        points.append(Point("design-smith", _design_spec("hyde, Smith predictor", "smith", "hydraulic_power", TARGETS,
                                                         trace_hz=1.0)))
    out.append(Chain(tuple(points)))
    return out


def _front_rows(rows: list[dict], specs: list[dict]) -> tuple[list[dict], list[dict]]:
    flow, delay = [], []
    for spec, row in zip(specs, rows):
        if spec.get("front") is None:
            continue
        ok = bool(row.get("solved")) and bool(row.get("verified"))
        reason = "" if ok else ("solver: " + str(row.get("status")) if not row.get("solved")
                                else "verification: " + str(row.get("failed_checks")))
        base = {"front": spec["front"], "compensator": spec["compensator"], "epsilon": spec["epsilon"],
                "status": row.get("status"), "solved": row.get("solved"), "verified": row.get("verified"),
                "reason": reason, "valve_rated_flow_l_min": row.get("valve_rated_flow_l_min"),
                "hydraulic_power_kw": row.get("hydraulic_power_kw"), "_ok": ok,
                **{f"damping_{f:g}_hz": row.get(f"damping_{f:g}_hz") for f in FREQUENCIES_HZ}}
        if spec["front"] == "flow":
            flow.append({**base, "x": row.get("damping_1.5_hz"), "y": row.get("valve_rated_flow_l_min"),
                         "slope": row.get("slope"), "slope_unit": "L/min per unit damping"})
        else:
            delay.append({**base, "x": float(spec["epsilon"]), "y": row.get("damping_1_hz")})
    _mark(flow, lambda r: (-number(r["x"]), number(r["y"])))
    for comp in ("none", "feedforward"):
        _mark([r for r in delay if r["compensator"] == comp], lambda r: (number(r["x"]), -number(r["y"])), keep_all=True)
    flow.sort(key=lambda r: r["epsilon"])
    delay.sort(key=lambda r: (r["compensator"], r["epsilon"]))
    return flow, delay


def _mark(rows, minimised, keep_all=False):
    """'on front', 'dominated' or 'failed'.  The delay sweep's x is an input, not a cost: each of
    its verified points is its delay's optimum (keep_all)."""
    xs, ys = zip(*[minimised(r) for r in rows]) if rows else ((), ())
    flags = dominated(xs, ys, [r["_ok"] for r in rows]) if not keep_all else [False] * len(rows)
    for r, dom in zip(rows, flags):
        r["point"] = "failed" if not r["_ok"] else ("dominated" if dom else "on front")


def design_slug(spec: dict) -> str:
    """designs/<slug>: "thesis", or compensator-objective ("feedforward-hydraulic-power")."""
    if spec["objective"] == "thesis":
        return "thesis"
    return f"{spec['compensator']}-{spec['objective'].replace('_', '-')}"


def write_design_files(out: Path, rows: list[dict], specs: list[dict]):
    """designs/<slug>/result.json of every design point, the cabin System's result file (``hyde
    verify`` certifies it again), with the checks at the nominal amplitudes and the point's delay."""
    from design.contract.checks import Check, Verification
    from design.systems.cabin_system import SYSTEM
    from optimize.result_file import write_json_atomic
    from optimize.system_run import Design, result_data

    for spec, row in zip(specs, rows):
        if spec.get("task") != "design" or spec.get("front"):
            continue
        case = _case(spec)
        data = result_data(SYSTEM, Design(SYSTEM.name, case, dict(row["values"])), spec["name"])
        data["verification"] = Verification([Check(**c) for c in row["checks"]]).as_dict()
        data["solver"] = {"status": row.get("status"), "success": row.get("solved"), "iterations": row.get("iterations")}
        write_json_atomic(out / "designs" / design_slug(spec) / "result.json", data)


def run(out: Path, quick: bool = False, workers: int = 1, scheduler: str | None = None) -> int:
    """Run the study into ``out`` (resuming stored points), write CSVs, result files, figures and summary.md.

    Returns 0: failed solves and failed verifications are reported in the outputs, not by the exit code.
    """
    out = Path(out)
    study = chains(quick)
    rows = run_study(out, study, evaluate, workers=workers, scheduler=scheduler, label=NAME)
    specs = [p.spec for c in study for p in c.points]
    repro = [{**{k: s[k] for k in ("frequency_hz", "amplitude_deg", "delay_ms")}, **r} for s, r in zip(specs, rows)
             if s["task"] == "reproduction"]
    calibration = next(r for s, r in zip(specs, rows) if s["task"] == "calibration")
    for r in repro:
        k = FREQUENCIES_HZ.index(r["frequency_hz"])
        for column in ("calibrated_simulated", "calibrated_linear"):  # the calibrated rig: its own delay
            r[column] = calibration[column][k] if r["delay_ms"] == 80 else None
        r["thesis_measured"] = THESIS_MEASURED[k] if r["delay_ms"] == 80 else None
        r["thesis_simulated"] = (THESIS_SIM_80MS if r["delay_ms"] == 80 else THESIS_SIM_40MS)[k]
    write_csv_atomic(out / "reproduction.csv", repro, REPRODUCTION_COLUMNS)
    designs = [r for s, r in zip(specs, rows) if s["task"] == "design" and not s.get("front")]
    write_csv_atomic(out / "designs.csv", designs, DESIGN_COLUMNS)
    write_design_files(out, rows, specs)
    flow, delay = _front_rows(rows, specs)
    write_csv_atomic(out / "front_flow.csv", flow, FRONT_COLUMNS)
    write_csv_atomic(out / "front_delay.csv", delay, FRONT_COLUMNS)
    figures(out, repro, designs, flow, delay, calibration)
    write_text_atomic(out / "summary.md", summary(repro, designs, flow, delay, quick, calibration))
    print(f"hyde: cabin study written to {out}", flush=True)
    return 0


# --------------------------------------------------------------------------- figures and summary
def figures(out: Path, repro, designs, flow, delay, calibration: dict | None = None):
    """Write damping_vs_frequency, front_flow, front_delay and roll_rate_traces (PNG and SVG) into
    ``out``; the first with the calibrated rig's damping when ``calibration`` is given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from studies.axes import engineering_axis
    from studies.reporting import save_figure_atomic

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    f = np.array(FREQUENCIES_HZ)
    ax.plot(f, 100 * np.array(THESIS_MEASURED), "ks-", label="thesis, measured (80 ms)")
    ax.plot(f[:3], 100 * np.array(THESIS_SIM_80MS[:3]), "k^--", label="thesis, simulated (80 ms)")
    ax.plot(f, 100 * np.array(THESIS_SIM_40MS), "kv:", label="thesis, simulated (40 ms)")
    ax.plot(f, 100 * (1 - np.sin(2 * np.pi * f * 0.08)), color="0.6", lw=3, alpha=0.5, label="pure-delay cap, 80 ms")
    if calibration is not None:
        ax.plot(f, 100 * np.array(calibration["calibrated_simulated"]), "D-", color="tab:purple", mfc="none",
                label=f"thesis's controller, calibrated rig ({1e3 * calibration['estimates']['command_delay_s']:.1f} ms)")
    for r in designs:
        d = [number(r.get(f"damping_{x:g}_hz")) for x in FREQUENCIES_HZ]
        name = "thesis's controller, hyde's rig model" if r["design"] == "thesis" else r["design"]
        ax.plot(f, 100 * np.array(d), "o-", label=f"{name}{'' if r['verified'] else ' (fails verification)'}")
    ax.plot(f, 100 * np.array(TARGETS), "r_", ms=25, mew=2, label="targets")
    engineering_axis(ax, "x", label="roll frequency [Hz]")
    engineering_axis(ax, "y", label="roll-rate damping [%]")
    ax.set_title("Roll damping, 80 ms delay (hyde: nonlinear simulation)", fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    save_figure_atomic(fig, out / "damping_vs_frequency")
    plt.close(fig)

    styles = {"on front": ("o", "tab:blue"), "dominated": ("s", "0.6"), "failed": ("x", "tab:red")}
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    for kind, (m, c) in styles.items():
        pts = [r for r in flow if r["point"] == kind and math.isfinite(number(r["x"]))]
        if pts:
            ax.plot([100 * number(r["x"]) for r in pts], [number(r["y"]) for r in pts], m, color=c, ls="none", ms=7,
                    label=kind)
    engineering_axis(ax, "x", label="verified roll damping at 1.5 Hz [%]")
    engineering_axis(ax, "y", label="valve rated flow [L/min]")
    ax.set_title("Valve flow against damping at 1.5 Hz (feedforward designs, 80 ms)", fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save_figure_atomic(fig, out / "front_flow")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    for comp, color in (("none", "tab:orange"), ("feedforward", "tab:blue")):
        rows = [r for r in delay if r["compensator"] == comp]
        good = [r for r in rows if r["point"] != "failed"]
        bad = [r for r in rows if r["point"] == "failed" and math.isfinite(number(r["y"]))]
        if good:
            ax.plot([r["x"] for r in good], [100 * number(r["y"]) for r in good], "o-", color=color,
                    label=f"{comp}: verified best damping at 1 Hz")
        if bad:
            ax.plot([r["x"] for r in bad], [100 * number(r["y"]) for r in bad], "x", color="tab:red", ms=8,
                    label=f"{comp}: failed (solver or verification)")
    tau = np.linspace(0.02, 0.12, 50)
    ax.plot(1e3 * tau, 100 * (1 - np.sin(2 * np.pi * tau)), color="0.6", lw=3, alpha=0.5,
            label="pure-delay cap at 1 Hz")
    ax.axhline(55, color="tab:red", ls=":", label="target at 1 Hz")
    engineering_axis(ax, "x", label="command delay [ms]")
    engineering_axis(ax, "y", label="roll damping at 1 Hz [%]")
    ax.set_title("Best verified damping at 1 Hz against the command delay", fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    save_figure_atomic(fig, out / "front_delay")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    lower_done = False
    for r in designs:
        tr = r.get("trace")
        if not tr:
            continue
        if not lower_done:
            ax.plot(tr["t_s"], tr["lower_roll_rate_rad_s"], "k-", lw=2, alpha=0.4, label="lower frame (disturbance)")
            lower_done = True
        ax.plot(tr["t_s"], tr["upper_roll_rate_rad_s"], lw=1.2, label=r["design"])
    engineering_axis(ax, "x", label="time over the last two periods [s]")
    engineering_axis(ax, "y", label="roll rate [rad/s]")
    ax.set_title("Roll-rate traces, 1 Hz 4 deg test, 80 ms delay (nonlinear simulation)", fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    save_figure_atomic(fig, out / "roll_rate_traces")
    plt.close(fig)


def _pct(v) -> str:
    x = number(v)
    return "-" if not math.isfinite(x) else f"{100 * x:.1f}"


def summary(repro, designs, flow, delay, quick, calibration: dict) -> str:
    """summary.md: the reproduction, design and front tables with the verdicts in words."""
    lines = ["# Forwarder cabin active damping: hyde study", "",
             "Source: seeds/003_151758862a67d8c1.txt (KTH MSc thesis MMK 2016:13). Damping is the thesis's "
             "peak-to-peak roll-rate measure (sec. 4.2), hyde's values from the nonlinear simulation (exact delay, "
             "direction-dependent valve lags, low-flow inaccuracy, leakage, Stribeck friction)."
             + (" Quick run: fewer front points, no Smith predictor." if quick else ""), "",
             "## (a) Reproduction of the thesis (its controller on hyde's model of its rig)", "",
             ("| f [Hz] | amplitude [deg] | delay [ms] | hyde sim [%] | hyde linear [%] | thesis measured [%] | "
              "thesis simulated [%] | 1 - sin(w tau) [%] |"), "|---|---|---|---|---|---|---|---|"]
    for r in repro:
        lines.append(f"| {r['frequency_hz']:g} | {r['amplitude_deg']:g} | {r['delay_ms']} | {_pct(r['hyde_simulated'])} | "
                     f"{_pct(r['hyde_linear'])} | {_pct(r['thesis_measured'])} | {_pct(r['thesis_simulated'])} | "
                     f"{_pct(r['pure_delay_bound'])} |")
    est, half = calibration["estimates"], calibration["half_widths"]
    lines += ["", "The rig calibrated to its measured damping (`hyde calibrate cabin`, docs/calibration.md): delay "
              f"{1e3 * est['command_delay_s']:.1f} +- {1e3 * half['command_delay_s']:.1f} ms, valve gains "
              f"{est['valve_extend_gain']:.2f} +- {half['valve_extend_gain']:.2f} (extend) and "
              f"{est['valve_retract_gain']:.2f} +- {half['valve_retract_gain']:.2f} (retract). The thesis's controller on "
              "it: " + ", ".join(f"{f:g} Hz {_pct(lin)} linear / {_pct(sim)} simulated" for f, lin, sim in
                                 zip(FREQUENCIES_HZ, calibration["calibrated_linear"], calibration["calibrated_simulated"]))
              + " (measured " + " / ".join(_pct(m) for m in THESIS_MEASURED) + ")."]
    lines += ["", "## (b) Designs, verified at 80 ms", "",
              "| design | solver | verified | " + " | ".join(f"{f:g} Hz [%]" for f in FREQUENCIES_HZ)
              + " | bore/rod [mm] | valve [L/min] | Ps [MPa] | 4 Ps Q [kW] |",
              "|---|---|---|" + "---|" * len(FREQUENCIES_HZ) + "---|---|---|---|"]
    for r in designs:
        lines.append(f"| {r['design']} | {r['status']} | {'yes' if r['verified'] else 'NO'} | "
                     + " | ".join(_pct(r.get(f'damping_{f:g}_hz')) for f in FREQUENCIES_HZ)
                     + f" | {number(r['bore_mm']):.1f}/{number(r['rod_mm']):.1f} | {number(r['valve_rated_flow_l_min']):.1f}"
                     f" | {number(r['supply_pressure_mpa']):.2f} | {number(r['hydraulic_power_kw']):.1f} |")
    none_t = next((r for r in designs if r["design"].endswith("(targets)")), None)
    ff = next((r for r in designs if r["compensator"] == "feedforward"), None)
    lines += [""]
    if none_t is not None and none_t["verified"]:
        lines.append("Without a compensator the targets are met (verified).")
    elif none_t is not None:
        lines.append(f"Without a compensator the targets are out of reach: the solver reports {none_t['status']}"
                     + (f" (violated: {none_t.get('violated')})" if none_t.get("violated") else "")
                     + "; feedback through the 80 ms delay cannot exceed 1 - sin(w tau) = 52 % at 1 Hz, below the 55 % "
                     "target, before any valve lag.")
    best = next((r for r in designs if r["design"].endswith("(best 1 Hz)")), None)
    if best is not None:
        lines.append(f"The most damping at 1 Hz a design without compensator reaches while damping every test "
                     f"(verification {'passed' if best['verified'] else 'FAILED'}): {_pct(best.get('damping_1_hz'))} % "
                     f"(target 55 %), at {_pct(best.get('damping_0.5_hz'))} % at 0.5 Hz (target 70 %).")
    if ff is not None:
        lines.append("With the disturbance feedforward the verified damping is "
                     + ", ".join(f"{_pct(ff.get(f'damping_{f:g}_hz'))} %" for f in FREQUENCIES_HZ)
                     + f" at {', '.join(f'{f:g}' for f in FREQUENCIES_HZ)} Hz: verification "
                     f"{'PASSED' if ff['verified'] else 'FAILED (' + str(ff['failed_checks']) + ')'}.")
    lines += ["", "## (c) Fronts", "", "Valve rated flow against damping at 1.5 Hz (feedforward, 80 ms):", "",
              "| required at 1.5 Hz [%] | verified at 1.5 Hz [%] | valve [L/min] | point | reason |", "|---|---|---|---|---|"]
    for r in flow:
        lines.append(f"| {100 * r['epsilon']:.0f} | {_pct(r['x'])} | {number(r['y']):.1f} | {r['point']} | {r['reason']} |")
    lines += ["", "Best verified damping at 1 Hz against the command delay (targets: positive damping at every test):", "",
              "| compensator | delay [ms] | damping at 1 Hz [%] | 1 - sin(w tau) [%] | point | reason |",
              "|---|---|---|---|---|---|"]
    for r in delay:
        bound = 1 - math.sin(2 * math.pi * 1.0 * r["x"] * 1e-3)
        lines.append(f"| {r['compensator']} | {r['x']:g} | {_pct(r['y'])} | {100 * bound:.1f} | {r['point']} | {r['reason']} |")
    lines += ["", "Figures: damping_vs_frequency, front_flow, front_delay, roll_rate_traces (.png, .svg).", ""]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The options of ``hyde study cabin``."""
    ap = Parser(prog="hyde study cabin", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/cabin", help="output directory")
    ap.add_argument("--quick", action="store_true", help="fewer points, no Smith predictor (about 2 minutes)")
    ap.add_argument("--workers", type=int, default=1, help="parallel chains (local processes)")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    return ap


def main(argv=None) -> int:
    """``hyde study cabin``: parse ``argv`` and :func:`run`; ValueError for fewer than one worker."""
    args = build_parser().parse_args(argv)
    if args.workers < 1:
        raise ValueError(f"workers = {args.workers!r} must be at least 1")
    return run(Path(args.out), quick=args.quick, workers=args.workers, scheduler=args.scheduler)


if __name__ == "__main__":
    sys.exit(main())
