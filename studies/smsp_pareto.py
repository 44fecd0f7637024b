"""SMSP Pareto fronts: every point a verified co-design optimum.

    python -m studies.smsp_pareto [--out results/smsp-pareto] [--quick] [--workers N] [--scheduler ADDRESS]
    hyde study smsp-pareto ...

Three epsilon-constraint fronts, each a warm-started continuation chain (``optimize.pareto``):

(a) installed pump power against the accumulator volume allowed,
(b) installed pump power against the heave tracking tolerance,
(c) hydraulic energy drawn per hour of sea state against the supply pressure (held fixed), each
    point the least-pump design at that pressure.

Writes ``pareto.csv`` (one row per point, failed and dominated points marked, the local
trade-off slope from the epsilon bound's multiplier), ``front_<name>.png/.svg`` and
``summary.md``.  Points are stored as they finish: an interrupted study resumes.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

from optimize.certify import QUICK_RECORDS
from optimize.pareto import Front, beyond_end, dominated
from design.systems.smsp_design import DesignMargins
from studies.smsp_row import MARGIN_RETRIES, QUICK_MARGIN_RETRIES
from studies.smsp_row import MAX_ITERATIONS as SMSP_MAX_ITERATIONS
from studies.smsp_row import (design_from_row, hardware_summary, load_config_dict, margin_note, parts_of_config,
                              solve_point)
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
from studies.console import time_limit_s, worker_count
from studies.reporting import number, write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.console import Parser

NAME = "smsp-pareto"

FRONTS = (
    Front("pump_vs_accumulator", "Installed pump power against accumulator volume", "max_accumulator_volume_l",
          "accumulator volume allowed [L]", "installed pump power [kW]",
          (114.0, 48.0, 32.0, 24.0, 16.0, 12.0, 8.0, 6.0), "pump_power", "kW per L", anchor=114.0,
          y_column="pump_power_kw", end_objective="accumulator_volume"),
    Front("pump_vs_tolerance", "Installed pump power against heave tracking tolerance", "heave_tolerance_mm",
          "heave tracking tolerance [mm]", "installed pump power [kW]",
          (12.8, 9.6, 8.0, 6.4, 5.0, 4.0, 3.2, 2.4), "pump_power", "kW per mm", anchor=6.4, y_column="pump_power_kw"),
    # Each point is the least-pump design at that supply pressure; the energy it draws is the
    # front's ordinate.  Minimising the energy itself was tried: its optimum spends the whole
    # supply margin on a smaller bore and a 1000 L/min valve and fails the unseen record
    # (7.3-12 mm heave against 6.4 mm at 21 MPa, with a 0.5-1.0 MPa pressure reserve).
    Front("energy_vs_pressure", "Energy drawn per hour of sea state against supply pressure", "supply_pressure_mpa",
          "supply pressure (fixed) [MPa]", "hydraulic energy drawn [kWh per h]",
          (21.0, 19.0, 17.0, 15.0, 13.8, 12.5, 11.0), "pump_power", "kW of pump per MPa", anchor=21.0,
          y_column="energy_kwh_per_h", end_objective="supply_pressure"),
)
QUICK_POINTS = 2  # --quick: the first points of each front's continuation
QUICK_DUTY = {"verify_records": QUICK_RECORDS}  # records as long as the design's: fewer of them


# At 19 MPa the least-pump design used 100.5 % of the spool on the unseen record: with the
# supply pressure held, feedback has less pressure to work with, so the duty's feedforward is
# given 5 % less of the spool (0.75 instead of the requirement's 0.8) on this front.
ENERGY_FRONT_MARGINS = DesignMargins(spool_reserve=0.05)


def point_problem(spec: dict):
    """(params, requirements, duty, objective, bounds, margins) of one front point."""
    params, req, duty = parts_of_config(spec["config"])
    eps, front = spec["epsilon"], spec["front"]
    bounds, margins = {}, DesignMargins()
    if front not in {f.name for f in FRONTS}:
        raise ValueError(f"front = {front!r} is not known; choose one of: {', '.join(f.name for f in FRONTS)}")
    if eps is None:  # the front's end: the epsilon quantity itself minimised, no bound on it
        margins = ENERGY_FRONT_MARGINS if front == "energy_vs_pressure" else margins
    elif front == "pump_vs_accumulator":
        req = replace(req, max_accumulator_volume_m3=eps / 1e3)
    elif front == "pump_vs_tolerance":
        req = replace(req, heave_tolerance_m=eps / 1e3)
    elif front == "energy_vs_pressure":
        req = replace(req, max_supply_pressure_pa=max(req.max_supply_pressure_pa, eps * 1e6))
        bounds["supply_pressure_pa"] = (eps * 1e6, eps * 1e6)
        margins = ENERGY_FRONT_MARGINS
    return params, req, duty, spec["objective"], bounds, margins


def evaluate_point(spec: dict, previous: dict | None) -> dict:
    """One front point (a runner task): started cold, from the previous point of the chain or
    from the front's anchor, as ``spec['start']`` says (``Front.sequence``)."""
    params, req, duty, objective, bounds, margins = point_problem(spec)
    options = SolverOptions(max_wall_time_s=spec["max_time_s"], max_iterations=spec["max_iterations"])
    anchor = (previous or {}).get("_anchor")
    initial = warm_start(spec["start"], previous)
    row = solve_point(params, req, duty, structure=spec["structure"], objective=objective, bounds=bounds,
                         initial=initial, options=options, margins=margins,
                         margin_retries=spec.get("margin_retries", MARGIN_RETRIES))
    row = {"front": spec["front"], "epsilon": spec["epsilon"], "warm_start": initial is not None, **row}
    row["slope"], row["slope_unit"] = trade_off_slope(spec["front"], row, req) if spec["epsilon"] is not None else (
        math.nan, "")
    row["_anchor"] = anchor if spec["start"] != "cold" else design_from_row(row)
    row["_last_solved"] = design_from_row(row) if row["solved"] else (previous or {}).get("_last_solved")
    return row


def warm_start(start: str, previous: dict | None) -> dict | None:
    """The starting design of a point (``Front.sequence``'s ``start``): none (cold), the front's
    anchor, or the previous point's optimum.  After a point that was not solved the chain goes on
    from its last solved design: a failed point's design is only where the solver gave up (or its
    start, when the run was killed); in the full front (a) run the 12 L point, started from the
    unsolved 16 L point's design, was killed at the hard time limit."""
    previous = previous or {}
    if start == "cold":
        return None
    if start == "anchor":
        return previous.get("_anchor")
    if previous.get("solved") or not previous.get("_last_solved"):
        return design_from_row(previous)
    return previous["_last_solved"]


def trade_off_slope(front: str, row: dict, req) -> tuple[float, str]:
    """d objective / d epsilon from the epsilon bound's multiplier, in the front's unit."""
    if not row.get("status") or row["status"] == "infeasible requirements":
        return math.nan, ""
    if front == "pump_vs_accumulator":  # variable bound [kW per m^3] -> kW per L
        return row["_bound_multipliers"].get("accumulator_volume_m3", 0.0) / 1e3, "kW per L"
    if front == "pump_vs_tolerance":  # the tracking rows' bound is fraction x tolerance [kW per m] -> per mm
        
        per_m = row["_multipliers"].get("heave tracking error on the design record", 0.0)
        return per_m * row.get("_tracking_fraction", DesignMargins().tracking_fraction) / 1e3, "kW per mm"
    return row["_bound_multipliers"].get("supply_pressure_pa", 0.0) * 1e6, "kW of pump per MPa"


def front_x(front: str, row: dict) -> float:
    """The front's abscissa: what the point actually uses (accumulator) or is held to (the
    front's end holds nothing: what it uses)."""
    if front == "pump_vs_accumulator":
        return number(row.get("accumulator_volume_l"))
    if row.get("epsilon") is None:
        return number(row.get("supply_pressure_mpa") if front == "energy_vs_pressure" else math.nan)
    return number(row["epsilon"])


def chains(config: dict, structure: str, quick: bool, max_time_s: float, max_iterations: int) -> list[Chain]:
    """One chain per front, its points in :meth:`optimize.pareto.Front.sequence` order and, for a front
    with an ``end_objective``, its end point last; ``quick`` keeps the first :data:`QUICK_POINTS`
    (no end point), certified on QUICK_RECORDS records."""
    if quick:
        config = {**config, "duty": {**QUICK_DUTY, **config.get("duty", {})}}
    out = []
    for front in FRONTS:
        sequence = front.sequence()[:QUICK_POINTS] if quick else front.sequence()
        pts = [Point(front.point_key(i, eps), {"front": front.name, "epsilon": eps, "start": start,
                                               "objective": front.objective, "config": config, "structure": structure,
                                               "max_time_s": max_time_s, "max_iterations": max_iterations,
                                               "margin_retries": QUICK_MARGIN_RETRIES if quick else MARGIN_RETRIES})
               for i, (eps, start) in enumerate(sequence)]
        if front.end_objective and not quick:  # last, so the grid's stored points keep their keys
            pts.append(Point(front.end_key(), {**pts[0].spec, "epsilon": None, "start": "previous",
                                               "objective": front.end_objective}))
        out.append(Chain(tuple(pts)))
    return out


def front_end(front: Front, rows: list[dict]) -> float | None:
    """The least epsilon the solver finds a design meeting the requirements with (a local minimum):
    the end point's abscissa, when that point was solved."""
    ends = [r for r in rows if r.get("epsilon") is None and r.get("solved")]
    return front_x(front.name, ends[0]) if ends else None


def mark_fronts(rows: list[dict]) -> list[dict]:
    """Per front: each row's x, y, ``dominated`` and ``point`` ('on front', 'dominated', 'failed' or
    :data:`BEYOND_END`, which blanks y and the slope and says why in ``reason``); the rows, changed
    in place."""
    for front in FRONTS:
        idx = [i for i, r in enumerate(rows) if r["front"] == front.name]
        ok = [bool(rows[i].get("solved")) and bool(rows[i].get("verified")) for i in idx]
        xs = [front_x(front.name, rows[i]) for i in idx]
        ys = [number(rows[i].get(front.y_column)) for i in idx]
        end = front_end(front, [rows[i] for i in idx])
        eps = [number(rows[i]["epsilon"]) for i in idx]
        for i, flag, good, y, past in zip(idx, dominated(xs, ys, ok), ok, ys, beyond_end(eps, ok, end)):
            rows[i]["x"] = front_x(front.name, rows[i])
            rows[i]["y"] = y
            rows[i]["dominated"] = flag
            rows[i]["point"] = "dominated" if flag else ("on front" if good else "failed")
            if past:  # the solver's last iterate is no design: nothing to plot
                unit = front.epsilon_label.rsplit("[", 1)[-1].rstrip("]")
                rows[i].update(point=BEYOND_END, y=math.nan, slope=math.nan, reason=(
                    f"beyond the front's end: the least the solver finds meeting every requirement (a local minimum) is "
                    f"{end:.3g} {unit}; "
                    f"{rows[i].get('reason') or ''}").rstrip("; "))
    return rows


BEYOND_END = "beyond the front's end"


COLUMNS = ["front", "epsilon", "x", "y", "point", "objective", "slope", "slope_unit", "status", "solved", "verified",
           "pump_power_kw", "accumulator_volume_l", "supply_pressure_mpa", "empty_table_supply_mpa", "bore_mm",
           "valve_rated_flow_l_min", "energy_kwh_per_h", "verified_heave_error_mm", "verified_pitch_error_deg", "iterations", "warm_start",
           "binding", "variables_at_bounds", "failed_checks", "reason", "margin_retries", "margins", "margin_history"]


def run(out_dir: Path, *, quick: bool = False, workers: int = 1, scheduler: str | None = None, config: dict | None = None,
        structure: str = "feedforward", max_time_s: float = SAFETY_WALL_TIME_S,
        max_iterations: int = SMSP_MAX_ITERATIONS) -> int:
    """Run the three fronts into ``out_dir`` (resuming stored points), write pareto.csv, the figures
    and summary.md.

    ``max_time_s`` is the solver's wall-time limit per point [s].  Returns 0: failed points and
    points beyond a front's end are marked in the outputs, not reported by the exit code.
    """
    out_dir = Path(out_dir)
    rows = run_study(out_dir, chains(config or {}, structure, quick, max_time_s, max_iterations), evaluate_point,
                     workers=workers, scheduler=scheduler, label=NAME)
    rows = mark_fronts(rows)
    design_columns = sorted({k for r in rows for k in r if k.startswith("x.")})
    write_csv_atomic(out_dir / "pareto.csv", rows, COLUMNS + design_columns)
    from studies.pareto_plots import front_figure

    for front in FRONTS:
        mine = [r for r in rows if r["front"] == front.name]
        front_figure(front, mine, out_dir / f"front_{front.name}", end=front_end(front, mine))
    write_text_atomic(out_dir / "summary.md", summary(rows, quick))
    bad = [r for r in rows if r["point"] == "failed"]
    past = [r for r in rows if r["point"] == BEYOND_END]
    print(f"[{NAME}] wrote {out_dir / 'pareto.csv'}, {len(FRONTS)} figures and summary.md; "
          f"{len(rows) - len(bad) - len(past)} of {len(rows)} points verified, {len(past)} beyond a front's end, "
          f"{len(bad)} failed", flush=True)
    return 0


def certified_note(row: dict) -> str:
    """"passed/records (lower bound)" of a certified or failed point, "-" for one never certified."""
    records = row.get("records")
    if not isinstance(records, (int, float)) or not math.isfinite(records) or not records:
        return "-"
    return f"{int(row['records_passed'])}/{int(records)} ({number(row.get('pass_probability_lower_bound')):.3f})"


def summary(rows: list[dict], quick: bool) -> str:
    """summary.md: how each point is made, then per front its figure and one table row per point."""
    lines = [f"# SMSP Pareto fronts{f' (quick run: two points a front, certified on {QUICK_RECORDS} records)' if quick else ''}", "",
             "Each point is a full co-design optimum (optimize.smsp: SLSQP, exact first derivatives), warm-started from the previous point "
             "of its front and certified in the nonlinear closed loop on unseen sea-state records (optimize.certify: "
             "`certified` gives the records that pass every requirement and the 95 % lower bound on the probability "
             "that one does; a point is verified when every requirement's bound clears the target). "
             "`slope` is d objective / d epsilon from the epsilon bound's Lagrange multiplier. A point that fails "
             "verification is solved again from itself with the reserves its failed checks call for (at most twice, "
             "`design.systems.smsp_reserves.tightened_margins`, the SMSP's reserved_case on the one path); the reserves column says what was used. A front with an end "
             "(`least`) also minimises its epsilon quantity itself (a local minimum); the grid's values below it are "
             "reported as beyond the front's end, not as failed points.", ""]
    for front in FRONTS:
        fr = [r for r in rows if r["front"] == front.name]
        lines += [f"## {front.title}", "", f"![{front.name}](front_{front.name}.png)", "",
                  f"| {front.epsilon_label} | {front.objective_label} | slope [{front.slope_unit}] | point | certified "
                  "| design | reason | reserves |", "|---|---|---|---|---|---|---|---|"]
        for r in fr:
            eps = "least (front's end)" if r["epsilon"] is None else f"{r['epsilon']:g}"
            lines.append(f"| {eps} | {number(r.get('y')):.3g} | {number(r.get('slope')):.3g} | "
                         f"{r['point']} | {certified_note(r)} | {hardware_summary(r) if r['point'] != BEYOND_END else '-'} | "
                         f"{r.get('reason') or ''} | {margin_note(r)} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def build_parser(prog="hyde study smsp-pareto") -> argparse.ArgumentParser:
    """The options of ``hyde study smsp-pareto`` (``prog`` names the command in usage lines)."""
    parser = Parser(prog=prog, description=__doc__.split("\n")[0])
    add_study_arguments(parser, f"results/{NAME}")
    return parser


def default_workers() -> int:
    """Local worker processes by default: one per core, at most 4."""
    import os

    return max(1, min(4, os.cpu_count() or 1))


def add_study_arguments(parser, default_out):
    """Add the options every SMSP study takes to ``parser``: --out, --quick, --workers, --scheduler,
    --config and --max-time [s]."""
    parser.add_argument("--out", default=default_out, help="output directory (points are stored there as they finish)")
    parser.add_argument("--quick", action="store_true", help="a short smoke run: short records, two points per front")
    parser.add_argument("--workers", type=worker_count, default=default_workers(),
                        help=f"local worker processes (default {default_workers()}: one per core, at most 4)")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--config", default=None, help="TOML file overriding parameters, requirements and duty")
    parser.add_argument("--max-time", type=time_limit_s, default=SAFETY_WALL_TIME_S,
                        help="solver wall-time safety limit per point [s]; an overrun is a failure")


def main(argv=None) -> int:
    """``hyde study smsp-pareto``: parse ``argv`` and :func:`run`."""
    args = build_parser().parse_args(argv)
    return run(Path(args.out), quick=args.quick, workers=args.workers, scheduler=args.scheduler,
               config=load_config_dict(args.config), max_time_s=args.max_time)


if __name__ == "__main__":
    sys.exit(main())
