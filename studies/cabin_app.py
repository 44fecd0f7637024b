"""``hyde optimize cabin`` and ``hyde verify`` of a cabin result: the forwarder-cabin damping rig (seeds/003)."""
from __future__ import annotations

import argparse
from dataclasses import asdict, fields, replace
from pathlib import Path

from design.control import cabin_controllers as ctl
from design.systems.cabin import LPM, CabinParams
from optimize.cabin import (
    OBJECTIVES,
    CabinDesign,
    CabinProblem,
    CabinRequirements,
    compromise_requirements,
    damping_label,
    decision_variables,
    optimize,
    relax_damping,
    requirements_dict,
    split_values,
)
from optimize.cabin import design_values as decision_values
from optimize.cabin_verify import AMPLITUDE_SPREAD, certify_design, verify
from optimize.result_file import (
    ResultFileError,
    base_result,
    design_values,
    read_result_file,
    require,
    write_json_atomic,
)
from studies.console import (EXIT_FAILED, EXIT_OK, add_certification_arguments, add_solver_arguments, print_constraints,
                             print_solve, print_verification, say, solver_options)
from studies.console import certify_and_report as console_certify

DEFAULT_DELAY_SPREAD_MS = 10.0
NAME = "cabin"
DESCRIPTION = "forwarder cabin active damping rig: cylinders, valves, supply, velocity loops, delay compensator (seeds/003)"


def build_parser(prog: str = "hyde optimize cabin") -> argparse.ArgumentParser:
    """The options of ``hyde optimize cabin`` (``prog`` names the command in usage lines)."""
    opt = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    opt.add_argument("--out", default="results/cabin", help="output directory")
    opt.add_argument("--compensator", default=ctl.FEEDFORWARD,
                     help=f"delay compensator: {', '.join(ctl.COMPENSATORS)} (default feedforward; none: the thesis's "
                          f"loops)")
    opt.add_argument("--objective", default="hydraulic_power", help=f"one of: {', '.join(OBJECTIVES)}")
    opt.add_argument("--delay-ms", type=float, default=None,
                     help="command delay [ms], whole ms; default 80 (sec. 3.2.3), or the --params file's, rounded")
    opt.add_argument("--params", default=None, help="TOML parameter file, e.g. written by hyde calibrate cabin: its "
                                                    "[parameters] replace the rig's defaults")
    opt.add_argument("--delay-spread-ms", type=float, default=DEFAULT_DELAY_SPREAD_MS,
                     help=f"also design and verify at delay +- this [ms]; default {DEFAULT_DELAY_SPREAD_MS:g}, the "
                          f"thesis's 80 +- 10 ms (sec. 3.2.3); 0 designs for the nominal delay only")
    add_solver_arguments(opt)
    add_certification_arguments(opt)
    return opt


def requirements_from_args(args, base: CabinParams | None = None) -> CabinRequirements:
    """The default requirements with the command line's delay, else ``base``'s (a parameter file's
    delay is whole ms already, :func:`params_from_file`; CabinRequirements checks both)."""
    delay_s = args.delay_ms * 1e-3 if args.delay_ms is not None else (base or CabinParams()).command_delay_s
    return replace(CabinRequirements(), command_delay_s=round(delay_s, 9),
                   delay_spread_s=round(args.delay_spread_ms * 1e-3, 9))


def params_from_file(path) -> tuple[CabinParams, dict]:
    """(the rig's parameters with the file's [parameters], what result.json records of the file);
    ResultFileError naming the file and the key for an unknown field or a value out of range."""
    from optimize.calibrate import read_params_file

    numbers, recorded = read_params_file(path, {f.name for f in fields(CabinParams)}, owner="CabinParams")
    if "command_delay_s" in numbers:  # the simulation steps in whole milliseconds
        numbers["command_delay_s"] = round(numbers["command_delay_s"], 3)
    return _build(CabinParams, numbers, str(path), "parameters"), recorded


def print_design(design: CabinDesign):
    """Print a cabin design in three lines: hardware and installed power, loop gains, compensator."""
    p, g, comp = design.params, design.gains, design.compensator
    say(f"  bore {p.bore_m * 1e3:.1f} mm, rod {p.rod_m * 1e3:.1f} mm | valve {p.valve_rated_flow_m3_s / LPM:.1f} L/min | "
        f"supply {design.supply_pressure_pa / 1e6:.2f} MPa | installed {design.hydraulic_power_w / 1e3:.1f} kW")
    say(f"  loops: extend t0 {g.extend_t0_m2 * 1e4:.2f} cm^2, s0 {g.extend_s0_m2 * 1e4:.2f} cm^2; retract t0 "
        f"{g.retract_t0_m2 * 1e4:.2f} cm^2, s0 {g.retract_s0_m2 * 1e4:.2f} cm^2; ki {g.extend_ki_m2_s * 1e4:.3f} cm^2/s")
    if comp.kind == ctl.FEEDFORWARD:
        say(f"  compensator: disturbance feedforward, horizon {comp.prediction_horizon_s * 1e3:.1f} ms, filter "
            f"{comp.prediction_filter_s * 1e3:.1f} ms (noise gain {comp.noise_gain:.2f})")
    elif comp.kind == ctl.SMITH:
        say(f"  compensator: Smith predictor, model delay {comp.model_delay_s * 1e3:.0f} ms")
    else:
        say("  compensator: none (the thesis's loops)")


def result_data(design: CabinDesign, req: CabinRequirements, base: CabinParams, label: str, solve=None,
                verification=None, objective: str | None = None, certification=None) -> dict:
    """The result file's dict: base_result with the cabin's parameters, requirements and compensator."""
    kind = design.compensator.kind
    compensator = {"kind": kind, **{n: getattr(design.compensator, n) for n in ctl.DelayCompensator.names()}}
    sections = {"parameters": asdict(base), "requirements": requirements_dict(req), "compensator": compensator}
    if objective is not None:
        sections["objective"] = objective
    return base_result(NAME, label, decision_variables(req, kind), decision_values(design), solve, verification,
                       certification, **sections)


def certify_and_report(design: CabinDesign, req: CabinRequirements, args):
    """The design certified on --records unseen records (studies.console.certify_and_report)."""
    return console_certify(args, f"unseen records (the delay uniform in {1e3 * req.command_delay_s:g} +- "
                                 f"{1e3 * req.delay_spread_s:g} ms, each roll test's amplitude within "
                                 f"+-{100 * AMPLITUDE_SPREAD:g} %)",
                           lambda records, **kw: certify_design(design, req, records, **kw))


def run_optimize(args) -> int:
    """``hyde optimize cabin``: co-design, verify, write ``--out``/result.json.

    Exit code 0 when Ipopt solved and the verification passed, 1 otherwise (the file is written
    either way); ValueError for an unknown compensator or objective.
    """
    ctl.check_compensator_kind(args.compensator)
    if args.objective not in OBJECTIVES:
        raise ValueError(f"objective = {args.objective!r} is not allowed; choose one of: {', '.join(OBJECTIVES)}")
    base, calibration = params_from_file(args.params) if args.params else (CabinParams(), None)
    req = requirements_from_args(args, base)
    base = base.with_values(command_delay_s=req.command_delay_s)
    problem = CabinProblem(base, req, args.compensator, args.objective)
    say(f"hyde: cabin co-design, {args.compensator} compensator, objective {args.objective}, delay "
        f"{req.command_delay_s * 1e3:g} ms" + (f" +- {req.delay_spread_s * 1e3:g} ms" if req.delay_spread_s else ""))
    options = solver_options(args)
    outcome = optimize(problem, options)
    s = outcome.solve
    print_solve(s, outcome.attempts)
    print_design(outcome.design)
    print_constraints(s.constraints)
    if not s.success and outcome.infeasible:
        say("  not met at the solver's last point: " + "; ".join(outcome.infeasible))
    unmet = []
    if not s.success and any(name.startswith("roll damping") for name in outcome.infeasible):
        outcome, req, unmet = _best_compromise(problem, options)
        s = outcome.solve
    say("  verifying in the nonlinear simulation (exact delay, valve lags, low-flow map, friction) ...")
    v = verify(outcome.design, req)
    print_verification(v, "    ")
    cert = certify_and_report(outcome.design, req, args)
    out = Path(args.out)
    data = result_data(outcome.design, req, base, "best compromise" if unmet else "co-designed optimum", s, v,
                       args.objective, cert)
    data["outputs"] = outcome.outputs
    if unmet:
        data["unmet_requirements"] = unmet
    if calibration:
        data["calibration"] = calibration
    write_json_atomic(out / "result.json", data)
    say(f"  wrote {out / 'result.json'}")
    return EXIT_OK if (s.success and v.passed and cert.passed and not unmet) else EXIT_FAILED


def _best_compromise(problem: CabinProblem, options):
    """The damping targets cannot all be met: the relaxed problem's least shortfall of each, then
    the least-power design for the targets lowered to what it reached (outcome, those
    requirements, the unmet targets for result.json)."""
    say("  the damping targets cannot all be met: solving the relaxed problem (each target given the least "
        "shortfall it needs, the 0.5 and 1 Hz targets first) ...")
    relaxation = relax_damping(problem, options)
    say(f"  relaxed problem: {relaxation.solve.status}, {relaxation.solve.iterations} iterations")
    req = problem.requirements
    unmet = []
    for f, _, target in req.test_points():
        short = relaxation.shortfalls[damping_label(f, target)]
        if short > 1e-6:
            best = target + req.damping_reserve - short
            unmet.append({"requirement": damping_label(f, target), "target": target, "best_found": best,
                          "shortfall": short - req.damping_reserve})
            say(f"    cannot be met: {damping_label(f, target)}: best found {100 * best:.1f} % in the linear design "
                f"estimate at the worst delay (short by {100 * (target - best):.1f} points; a local optimum of "
                f"the relaxed problem)")
    if not unmet:
        say("    every target met in the relaxed problem: solving again from its design")
    compromise = compromise_requirements(req, relaxation)
    say("  best compromise: least power with the targets " + ", ".join(
        f"{f:g} Hz >= {100 * t:.1f} %" for f, t in zip(compromise.frequencies_hz, compromise.min_damping)))
    problem = replace(problem, requirements=compromise)
    outcome = optimize(problem, options, initial=relaxation.values)
    print_solve(outcome.solve, outcome.attempts)
    print_design(outcome.design)
    print_constraints(outcome.solve.constraints)
    return outcome, compromise, unmet


def _section(data, key, where) -> dict:
    return require(data, key, dict, where)


def _build(kind, values: dict, where: str, name: str):
    """kind(**values) with a ValueError turned into a ResultFileError naming the section."""
    known = {f.name for f in fields(kind)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ResultFileError(f"{where}: {name}.{unknown[0]} is not a field of {kind.__name__}")
    try:
        return kind(**values)
    except (TypeError, ValueError) as exc:
        raise ResultFileError(f"{where}: {name}: {exc}") from None


def load_result(path) -> tuple[CabinDesign, CabinRequirements, CabinParams]:
    """Rebuild (design, requirements, base parameters) from a cabin result file."""
    data, where = read_result_file(path)
    params = _section(data, "parameters", where)
    base = _build(CabinParams, params, where, "parameters")
    req_values = {k: tuple(v) if isinstance(v, list) else v for k, v in _section(data, "requirements", where).items()}
    req = _build(CabinRequirements, req_values, where, "requirements")
    comp = dict(_section(data, "compensator", where))
    kind = comp.pop("kind", None)
    if kind not in ctl.COMPENSATORS:
        raise ResultFileError(f"{where}: compensator.kind = {kind!r} is not allowed; choose one of: "
                              f"{', '.join(ctl.COMPENSATORS)}")
    values = design_values(data, decision_variables(req, kind), where)
    return split_values(values, base, req, kind), req, base


def run_verify(path, args=None) -> int:
    """``hyde verify`` of a cabin result file: the verification at the delay spread's nominal and
    ends, then the certification on unseen records; exit code 0 when both pass, 1 otherwise."""
    design, req, _ = load_result(path)
    say(f"hyde: verifying {path} ({design.compensator.kind} compensator, delay {req.command_delay_s * 1e3:g} ms"
        + (f" +- {req.delay_spread_s * 1e3:g} ms)" if req.delay_spread_s else ")"))
    print_design(design)
    v = verify(design, req)
    print_verification(v, "  ")
    cert = certify_and_report(design, req, args or build_parser().parse_args([]))
    return EXIT_OK if (v.passed and cert.passed) else EXIT_FAILED
