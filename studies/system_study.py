"""``hyde study NAME`` for any contract system: the objective against one requirement, swept.

Each point (the system's ``sweep``: a requirement and its values) is co-designed and certified
on unseen records, stored as it finishes through studies.runner (an interrupted study resumes),
then ``front.csv``, ``front.png``/``.svg``, the worst record of the most demanding certified point
and ``summary.md`` are written into ``--out``.
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from optimize.certify import QUICK_RECORDS
from optimize.pareto import dominated
from optimize.solve import SolverOptions
from design.contract.system import System
from optimize.system_run import design_and_certify, load_system
from studies.console import (EXIT_FAILED, EXIT_OK, add_target_argument, certification_target, iteration_limit,
                             preflight, record_count, say, worker_count)
from studies.reporting import write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.console import Parser


def point_case(system: System, spec: dict):
    """The Case of a point: the defaults with the swept requirement set to the point's value."""
    case = system.case()
    requirements = dataclasses.replace(case.requirements, **{spec["requirement"]: spec["value"]})
    return dataclasses.replace(case, requirements=requirements)


def evaluate_point(spec: dict, previous: dict | None) -> dict:
    """One point (a runner task): co-design from the system's start, certify (solving again with
    reserves on what failed, as hyde optimize does), one row of numbers."""
    system = load_system(spec["module"])
    case = point_case(system, spec)
    design = design_and_certify(system, case, SolverOptions(max_iterations=spec["max_iterations"]),
                                records=spec["records"], target=spec["target"])
    row = {spec["requirement"]: spec["value"], "solved": design.solved, "status": design.solve.status,
           "iterations": design.solve.iterations, "objective": design.solve.objective, "certified": design.passed,
           "verdict": design.verdict, "reason": design.reason, "records_passed": None, "records": None, "p_pass_lower": None, "worst_requirement": "", "worst_seed": None,
           "reserves": ", ".join(f"{k} {v:+.4g}" for k, v in design.reserves.items())}
    cert = design.certification
    if cert is not None:
        failing = [t for t in cert.tallies if t.passed < t.records] + [c for c in cert.static if not c.passed]
        row.update(records_passed=cert.every.passed, records=cert.every.records, p_pass_lower=cert.every.lower_bound,
                   worst_requirement=failing[0].requirement if failing else "", worst_seed=cert.worst_seed)
    obj = system.objective
    row[f"objective_{obj.display_unit}"] = design.solve.objective * obj.display_factor
    row.update(design.values)
    return row


def build_parser(system: System) -> argparse.ArgumentParser:
    """--out, --quick, --records, --target, --workers, --scheduler."""
    sweep = system.sweep
    parser = Parser(prog=f"hyde study {system.name}", description=(
        f"{system.objective.name} against {sweep.requirement} ({', '.join(f'{v:g}' for v in sweep.values)}), "
        f"each point co-designed and certified on unseen records; resumable."))
    parser.add_argument("--out", default=f"results/{system.name}-study", help="output directory")
    parser.add_argument("--quick", action="store_true",
                        help=f"points {', '.join(f'{v:g}' for v in sweep.quick_values)} only, {QUICK_RECORDS} records each")
    parser.add_argument("--records", type=record_count, default=None, help="unseen records per point; default the duty's")
    add_target_argument(parser)
    parser.add_argument("--max-iterations", type=iteration_limit, default=400, help="Ipopt iteration limit per point")
    parser.add_argument("--workers", type=worker_count, default=1, help="points computed at once (Dask LocalCluster when > 1)")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    return parser


def main(system: System, argv=None) -> int:
    """Run the sweep, write the front, its figure and summary.md; exit 0 when every point is certified."""
    from studies.system_plots import front_figure, record_figure

    args = build_parser(system).parse_args(argv)
    sweep, out = system.sweep, Path(args.out)
    values = sweep.quick_values if args.quick else sweep.values
    records = args.records or (QUICK_RECORDS if args.quick else system.Duty().verify_records)
    target = certification_target(args, records)
    preflight(out, records, target)  # before any point: --out writable, the records able to show the target
    module = type(system).__module__
    chains = [Chain((Point(f"{sweep.requirement}={v:g}", {"module": module, "requirement": sweep.requirement,
                                                          "value": float(v), "records": records, "target": target,
                                                          "max_iterations": args.max_iterations}),))
              for v in values]
    rows = run_study(out, chains, evaluate_point, workers=args.workers, scheduler=args.scheduler, label=system.name)
    objective = f"objective_{system.objective.display_unit}"
    flags = dominated([r[sweep.requirement] for r in rows], [r[objective] for r in rows],
                      [bool(r["certified"]) for r in rows])
    for row, flag in zip(rows, flags):
        row["dominated"] = flag
    write_csv_atomic(out / "front.csv", rows)
    spec = system.Requirements.fields()[sweep.requirement]
    x_label = f"{spec.description} [{spec.unit}]"
    y_label = f"{system.objective.name} [{system.objective.display_unit}]"
    figure = front_figure(rows, sweep.requirement, x_label, objective, y_label, out / "front",
                          f"{system.name}: {system.objective.name} against {sweep.requirement}")
    say(f"wrote {out / 'front.csv'} and {figure}")
    certified = [r for r in rows if r["certified"]]
    lines = [f"# {system.name}: {system.objective.name} against {sweep.requirement}", "",
             f"{len(certified)} of {len(rows)} points certified on {records} unseen records each "
             f"(target P(pass) >= {target:g} at 95 %).", "",
             f"| {sweep.requirement} [{spec.unit}] | {system.objective.name} [{system.objective.display_unit}] | "
             f"records passed | P(pass) >= | certified |", "|---:|---:|---:|---:|---|"]
    for r in rows:
        bound = "" if r["p_pass_lower"] is None else f"{r['p_pass_lower']:.3f}"
        passed = "" if r["records"] is None else f"{r['records_passed']}/{r['records']}"
        lines.append(f"| {r[sweep.requirement]:g} | {r[objective]:.4g} | {passed} | {bound} | "
                     f"{'yes' if r['certified'] else r.get('verdict', 'no') + ': ' + (r['worst_requirement'] or r['status'])} |")
    if certified:
        last = certified[-1]
        case = point_case(system, {"requirement": sweep.requirement, "value": last[sweep.requirement]})
        design = {k: last[k] for k in (v.name for v in system.variables(case))}
        trace = system.record_trace(case, design, last["worst_seed"])
        record = record_figure(trace, out / "worst_record", f"{system.name}, {sweep.requirement} = "
                                                            f"{last[sweep.requirement]:g}: worst record {last['worst_seed']}")
        lines += ["", f"![front](front.png)", "", f"Worst record of the most demanding certified point: ![]({record.name})"]
    write_text_atomic(out / "summary.md", "\n".join(lines) + "\n")
    say(f"wrote {out / 'summary.md'}")
    return EXIT_OK if len(certified) == len(rows) else EXIT_FAILED
