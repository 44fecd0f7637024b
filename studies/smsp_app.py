"""``hyde optimize smsp`` and ``hyde verify`` of an SMSP result: the ship motion simulation platform."""
from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from design.control.cartesian import STRUCTURES, WITH_FEEDFORWARD
from design.profiles.seastate import ship_response
from optimize.smsp_result import load_result, result_dict, write_json_atomic
from optimize.smsp import SMSPDuty
from optimize.smsp_point import MARGIN_RETRIES, SMSP_MAX_ITERATIONS, codesign_point, margin_note
from optimize.system_run import CANNOT_BE_MET, CERTIFIED, EXIT_CODES, FAILED, NOT_CERTIFIED
from design.contract.checks import Verification
from optimize.smsp_certify import certify_design
from studies.console import (EXIT_FAILED, EXIT_OK, add_certification_arguments, add_margin_retries_argument,
                             add_solver_arguments, certification_target, certification_workers, preflight,
                             print_constraints, print_solve, say, solver_options)
from studies.console import certify_and_report as console_certify
from studies.console import print_certification
from studies.plots import tracking_figure
from optimize.smsp_config import load_smsp_config

NAME = "smsp"
DESCRIPTION = "ship motion simulation platform: heave/pitch masts, accumulator, Cartesian control (seeds/000)"


def build_parser(prog: str = "hyde optimize smsp") -> argparse.ArgumentParser:
    """The options of hyde optimize smsp."""
    opt = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    opt.add_argument("--sea-state", type=int, default=None, help="sea state of Table 1 (4, 5, 6); default 5")
    opt.add_argument("--ship", default=None, help="destroyer, frigate or carrier; default destroyer")
    opt.add_argument("--time-scale", type=float, default=None, help="time scaling, 0.5 doubles frequencies; default 0.5")
    opt.add_argument("--structure", default=WITH_FEEDFORWARD, help=f"controller structure: {', '.join(STRUCTURES)}")
    opt.add_argument("--config", default=None, help="TOML file overriding parameters, requirements and duty")
    opt.add_argument("--out", default="results/smsp", help="output directory")
    add_margin_retries_argument(opt, MARGIN_RETRIES)
    add_solver_arguments(opt, max_iterations=SMSP_MAX_ITERATIONS)
    add_certification_arguments(opt)
    return opt


def _duty_from_args(args, duty: SMSPDuty) -> SMSPDuty:
    changes = {}
    if args.sea_state is not None:
        changes["sea_state"] = args.sea_state
    if args.ship is not None:
        changes["ship"] = args.ship
    if args.time_scale is not None:
        changes["time_scale"] = args.time_scale
    duty = replace(duty, **changes)
    ship_response(duty.sea_state, duty.ship)  # validates sea state and ship with a clear message
    duty.profile("design")  # validates the time scale
    return duty


def run_optimize(args) -> int:
    """hyde optimize smsp: the study point's road (optimize.smsp_point.codesign_point: the solve,
    the relaxed problem when it fails with requirements violated, the fallback, margin retries
    certified on records not used so far), then result.json and the worst record's figure; the
    exit code is the verdict's (optimize.system_run.EXIT_CODES), as for every system."""
    if args.structure not in STRUCTURES:
        raise ValueError(f"structure = {args.structure!r} is not allowed; choose one of: {', '.join(STRUCTURES)}")
    params, req, duty = load_smsp_config(args.config) if args.config else load_smsp_config_defaults()
    duty = _duty_from_args(args, duty)
    duty = replace(duty, ship=ship_response(duty.sea_state, duty.ship).ship.name)  # " Frigate " -> "frigate"
    out = Path(args.out)
    _preflight(args, duty, out)
    records = duty.verify_records if args.records is None else args.records
    target = certification_target(args, records)
    say(f"hyde: SMSP co-design, sea state {duty.sea_state}, {duty.ship}, time scale {duty.time_scale:g}, "
        f"{args.structure} controller")
    say(f"  building the problem: {len(req.plants())} plants, design record {duty.profile('design').duration_s:g} s; "
        f"each solve is certified on {records} unseen records (target P(pass) >= {target:g}) ...")
    row = codesign_point(params, req, duty, structure=args.structure, options=solver_options(args),
                         margin_retries=args.margin_retries, records=records, keep_objects=True,
                         certify_options={"target": target, "workers": certification_workers(args),
                                          "scheduler": args.scheduler, "progress": lambda line: say(f"    {line}")})
    verdict, reason = point_verdict(row)
    outcome, cert = row.get("_outcome"), row.get("_cert")
    if outcome is not None:
        print_solve(outcome.solve, outcome.attempts)
        print_design(outcome.params, req)
        print_constraints(outcome.solve.constraints)
    if row.get("margin_history"):
        say(f"  margin retries: {margin_note(row)}")
    figure = None
    if cert is not None:
        print_certification(cert, "  ")
        data = result_dict(outcome, outcome.params, outcome.gains, args.structure, req, duty,
                           worst_record_verification(cert), "co-designed optimum", certification=cert)
        data["verdict"] = {"verdict": verdict, "reason": reason, "shortfalls": {},
                           "shaping_seeds": row["_shaping_seeds"], "certification_seeds": list(cert.seeds)}
        write_json_atomic(out / "result.json", data)
        figure = worst_record_figure(cert, req, out / "tracking.png", "SMSP optimum")
        say(f"  wrote {out / 'result.json'}" + (f" and {figure}" if figure else ""))
    else:
        say("  no design to write: " + reason)
    say(f"  verdict: {verdict.upper()} (exit {EXIT_CODES[verdict]}): {reason}")
    return EXIT_CODES[verdict]


def point_verdict(row: dict) -> tuple[str, str]:
    """(verdict, reason) of a study point's row (optimize.smsp_point.codesign_point): "cannot be
    met" for requirements shown infeasible (before the solve, or by the relaxed problem), "failed"
    for a solve that failed, else certified or not."""
    if row["status"] == "infeasible requirements":
        return CANNOT_BE_MET, row["reason"]
    if not row["solved"]:
        return FAILED, row["reason"] or f"the solver ended {row['status']}"
    if row["verified"]:
        return CERTIFIED, (f"{row['records_passed']}/{row['records']} unseen records pass every requirement; "
                           f"P(pass) >= {row['pass_probability_lower_bound']:.3f}")
    return NOT_CERTIFIED, row["reason"]


def _preflight(args, duty, out):
    """The checks before any compute (studies.console.preflight): --out writable, the records able
    to show the target, the worker count allowed."""
    records = duty.verify_records if args.records is None else args.records
    preflight(out, records, certification_target(args, records))
    certification_workers(args)


def certify_and_report(p, gains, structure, req, duty, args):
    """The design certified on --records (default: the duty's) unseen records
    (studies.console.certify_and_report)."""
    records = duty.verify_records if args.records is None else args.records
    return console_certify(args, f"unseen records in the nonlinear closed loop (seeds {duty.verify_seed}-"
                                 f"{duty.verify_seed + records - 1})",
                           lambda n, **kw: certify_design(p, gains, structure, req, duty, n, **kw), duty.verify_records)


def worst_record_verification(cert) -> Verification:
    """The static checks and the worst record's checks, as one verification (for the result file)."""
    return Verification(list(cert.static) + list(cert.worst_checks), cert.traces)


def worst_record_figure(cert, req, path, title: str):
    """Tracking figure of the certification's worst record (None when no record was simulated)."""
    if not cert.traces:
        return None
    label = max(cert.traces)
    return tracking_figure({title: cert.traces[label]}, req.heave_tolerance_m, req.pitch_tolerance_rad, path,
                           f"{title}: worst of {len(cert.seeds)} unseen records (seed {cert.worst_seed}, {label})")


def load_smsp_config_defaults():
    """(params, requirements, duty) with no configuration file."""
    from optimize.smsp_config import apply_config

    return apply_config({})


def print_design(p, req):
    """The hardware of a design in one line, display units."""
    say(f"  pump {p.pump_power_w / 1e3:.1f} kW | accumulator {p.accumulator_volume_m3 * 1e3:.1f} L, pre-charge "
        f"{p.accumulator_precharge_pa / 1e6:.2f} MPa | supply {p.supply_pressure_pa / 1e6:.2f} MPa"
        + (f" ({p.at_payload(0.0).supply_pressure_pa / 1e6:.2f} MPa for the empty table)"
           if p.empty_table_supply_fraction != 1.0 else "") + " | bore "
        f"{p.bore_m * 1e3:.1f} mm, rod {p.bore_m * p.rod_to_bore * 1e3:.1f} mm | valve "
        f"{p.valve_rated_flow_m3_s * 6e4:.0f} L/min")


def run_verify(path, args=None) -> int:
    """Certify a stored design again; ``args`` carries --records, --target, --workers, --scheduler."""
    args = args or build_parser().parse_args([])
    p, gains, structure, req, duty, _ = load_result(path)
    if getattr(args, "verify_seed", None) is not None:
        duty = replace(duty, verify_seed=args.verify_seed)
    _preflight(args, duty, None)
    say(f"hyde: verifying {path} ({structure} controller, sea state {duty.sea_state}, {duty.ship}, "
        f"time scale {duty.time_scale:g})")
    print_design(p, req)
    cert = certify_and_report(p, gains, structure, req, duty, args)
    verdict = CERTIFIED if cert.passed else NOT_CERTIFIED
    say(f"  verdict: {verdict.upper()} (exit {EXIT_CODES[verdict]}): {cert.summary()}")
    return EXIT_CODES[verdict]
