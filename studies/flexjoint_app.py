"""``hyde optimize flexjoint`` and ``hyde verify`` of a flexjoint result: the flexible-joint robot simulator."""
from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

from design.systems.flexjoint_sim import SimulatorParams
from optimize.flexjoint import (
    HARDWARE_VARIABLES, THESIS_HARDWARE, FlexJointProblem, FlexJointRequirements, LeadInverseCompensator, ValveSizeRule,
    hydraulic_power_w, optimize, split_values,
)
from optimize.flexjoint_verify import VerificationSettings, certify_design, verify
from optimize.result_file import ResultFileError, base_result, design_values, read_result_file, require, write_json_atomic
from studies.console import (EXIT_FAILED, EXIT_OK, add_certification_arguments, add_solver_arguments,
                             print_constraints, print_solve, print_verification, say, solver_options)
from studies.console import certify_and_report as console_certify

NAME = "flexjoint"
DESCRIPTION = ("flexible-joint robot simulator: servovalve, supply, vane motor and compensator reproducing a "
               "function generator (seeds/001)")
BAR, CM3 = 1e5, 1e-6


def build_parser(prog: str = "hyde optimize flexjoint") -> argparse.ArgumentParser:
    """The options of ``hyde optimize flexjoint`` (``prog`` names the command in usage lines)."""
    opt = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    defaults = FlexJointRequirements()
    opt.add_argument("--min-frequency-hz", type=float, default=defaults.min_frequency_hz,
                     help=f"lowest joint natural frequency and band start [Hz]; default {defaults.min_frequency_hz:g}")
    opt.add_argument("--max-frequency-hz", type=float, default=defaults.max_frequency_hz,
                     help=f"highest joint natural frequency and band end [Hz]; default {defaults.max_frequency_hz:g}")
    opt.add_argument("--damping-low", type=float, default=defaults.damping_low, help="lowest joint damping ratio")
    opt.add_argument("--damping-high", type=float, default=defaults.damping_high, help="highest joint damping ratio")
    opt.add_argument("--amplitude-tolerance-db", type=float, default=defaults.amplitude_tolerance_db,
                     help="allowed |amplitude error| over the band [dB]; default 1")
    opt.add_argument("--phase-tolerance-deg", type=float, default=defaults.phase_tolerance_deg,
                     help="allowed |phase lag| over the band [deg]; default 20")
    opt.add_argument("--dead-band-bar", type=float, default=None,
                     help="motor dead-zone half-width the design must tolerate [bar]; default 1.3, or the --params "
                          "file's motor_dead_band_pa")
    opt.add_argument("--dead-zone-inverse-error", type=float, default=defaults.dead_band_inverse_error,
                     help="1 (default): no dead-zone inverse; below 1: the compensator inverts the dead band, its "
                          "estimate off by up to this fraction (verified at both ends)")
    opt.add_argument("--params", default=None, help="TOML parameter file, e.g. written by hyde calibrate flexjoint: its "
                                                    "[parameters] replace the simulator's defaults (the co-design still "
                                                    "sizes valve, supply and motor; a dead band becomes the requirement's "
                                                    "unless --dead-band-bar is given)")
    opt.add_argument("--out", default="results/flexjoint", help="output directory")
    add_solver_arguments(opt)
    add_certification_arguments(opt)
    return opt


def requirements_from_args(args, dead_band_pa: float = FlexJointRequirements().motor_dead_band_pa) -> FlexJointRequirements:
    """FlexJointRequirements from the command line (band, dampings, tolerances, dead band [bar]);
    its own checks reject bad values."""
    return FlexJointRequirements(min_frequency_hz=args.min_frequency_hz, max_frequency_hz=args.max_frequency_hz,
                                 damping_low=args.damping_low, damping_high=args.damping_high,
                                 amplitude_tolerance_db=args.amplitude_tolerance_db,
                                 phase_tolerance_deg=args.phase_tolerance_deg,
                                 motor_dead_band_pa=(args.dead_band_bar * BAR if args.dead_band_bar is not None
                                                     else dead_band_pa),
                                 dead_band_inverse_error=args.dead_zone_inverse_error)


def result_data(problem: FlexJointProblem, values: dict, settings: VerificationSettings, solve=None, verification=None,
                label: str = "co-designed optimum", outputs: dict | None = None, certification=None) -> dict:
    """The result file of a design: base_result plus the sections hyde verify rebuilds it from."""
    parameters = {"simulator": dataclasses.asdict(problem.params), "valve_size_rule": dataclasses.asdict(problem.rule),
                  "verification": dataclasses.asdict(settings),
                  "bounds": {k: list(v) for k, v in sorted(problem.bounds.items())}}
    return base_result(NAME, label, problem.variables(), values, solve, verification, certification, parameters=parameters,
                       requirements=dataclasses.asdict(problem.requirements), outputs=outputs or {})


def _dataclass_from(cls, table, where: str, section: str):
    """cls(**table) with every field's type checked; errors name the section, the field and the value."""
    if not isinstance(table, dict):
        raise ResultFileError(f"{where}: field '{section}' must be a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values = {}
    for key, value in table.items():
        if key not in fields:
            raise ResultFileError(f"{where}: {section}.{key} is not a field of {cls.__name__}; allowed: "
                                  f"{', '.join(fields)}")
        default = fields[key].default
        if isinstance(default, str):
            ok, expected = isinstance(value, str), "a string"
        elif isinstance(default, tuple):
            ok = isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
            expected = "a list of numbers"
            value = tuple(float(v) for v in value) if ok else value
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            expected = "a finite number"
        if not ok:
            raise ResultFileError(f"{where}: {section}.{key} = {value!r} must be {expected}")
        if isinstance(default, int) and not isinstance(default, bool) and isinstance(value, float):
            if not value.is_integer():
                raise ResultFileError(f"{where}: {section}.{key} = {value!r} must be an integer")
            value = int(value)
        values[key] = value
    try:
        return cls(**values)
    except ValueError as exc:
        raise ResultFileError(f"{where}: {section}: {exc}") from None


def load_result(path):
    """(problem, values, settings, data) of a flexjoint result file, every field checked."""
    data, where = read_result_file(path)
    if data.get("system") != NAME:
        raise ResultFileError(f"{where}: field 'system' = {data.get('system')!r}; expected {NAME!r}")
    params = require(data, "parameters", dict, where)
    sim = _dataclass_from(SimulatorParams, require(params, "simulator", dict, where), where, "parameters.simulator")
    rule = _dataclass_from(ValveSizeRule, require(params, "valve_size_rule", dict, where), where,
                           "parameters.valve_size_rule")
    settings = _dataclass_from(VerificationSettings, require(params, "verification", dict, where), where,
                               "parameters.verification")
    req = _dataclass_from(FlexJointRequirements, require(data, "requirements", dict, where), where, "requirements")
    bounds = {}
    for name, pair in require(params, "bounds", dict, where).items():
        if not (isinstance(pair, list) and len(pair) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair)):
            raise ResultFileError(f"{where}: parameters.bounds.{name} = {pair!r} must be a pair [lower, upper]")
        bounds[name] = (float(pair[0]), float(pair[1]))
    problem = FlexJointProblem(sim, req, rule, bounds=bounds)
    try:
        variables = problem.variables()
    except ValueError as exc:
        raise ResultFileError(f"{where}: parameters.{exc}") from None
    values = design_values(data, variables, where)
    return problem, values, settings, data


def params_from_file(path) -> tuple[SimulatorParams, dict]:
    """(the simulator's parameters with the file's [parameters], what result.json records of the
    file); the calibration's noise floor is recorded, not a parameter of the co-design."""
    from optimize.calibrate import read_params_file
    from optimize.flexjoint_calibration import EXTRA

    numbers, recorded = read_params_file(path, set(SimulatorParams.names()), owner="SimulatorParams",
                                         measurement_only=tuple(EXTRA))
    try:
        return SimulatorParams().with_values(**numbers), recorded
    except ValueError as exc:
        raise ResultFileError(f"{path}: parameters: {exc}") from None


def print_design(sim: SimulatorParams, comp: LeadInverseCompensator, indent: str = "  "):
    """Print a design in two lines: hardware (valve, supply, motor; power beside the thesis's) and
    compensator."""
    say(f"{indent}valve {sim.valve_no_load_flow_m3_s / CM3:.0f} cm^3/s ({sim.valve_no_load_flow_m3_s * 6e4:.1f} L/min), "
        f"rated {sim.valve_rated_pressure_pa / BAR:.1f} bar, bandwidth {float(sim.valve_natural_frequency_hz):.0f} Hz | "
        f"supply {sim.supply_pressure_pa / BAR:.1f} bar | motor {sim.motor_displacement_m3_rad / CM3:.2f} cm^3/rad | "
        f"hydraulic power {hydraulic_power_w(sim) / 1e3:.3f} kW (thesis: {hydraulic_power_w(THESIS_HARDWARE) / 1e3:.2f} kW)")
    say(f"{indent}compensator ({comp.time_constant_s * 1e3:.2f} ms s + 1) / ({comp.gain_s * 1e3:.2f} ms (s + "
        f"{comp.pole_rad_s:.2f})) x ({comp.lead_time_constant_s * 1e3:.2f} ms s + 1) / "
        f"({comp.lead_filter_s * 1e3:.2f} ms s + 1), high-frequency gain {comp.high_frequency_gain:.3g}")


def run_optimize(args) -> int:
    """``hyde optimize flexjoint``: co-design, verify, write ``--out``/result.json.

    Exit code 0 when Ipopt solved and the verification passed, 1 otherwise (the file is written
    either way).
    """
    base, calibration = params_from_file(args.params) if args.params else (SimulatorParams(), None)
    req = requirements_from_args(args, base.motor_dead_band_pa if args.params and base.motor_dead_band_pa
                                 else FlexJointRequirements().motor_dead_band_pa)
    problem = FlexJointProblem(params=base.with_values(motor_dead_band_pa=0.0), requirements=req)
    if calibration:
        sized = [k for k in calibration["parameters"] if k in (*HARDWARE_VARIABLES, "valve_natural_frequency_hz")]
        if sized:
            say(f"  note: {', '.join(sized)} from {args.params} describe the thesis's valve; the co-design sizes its own")
    settings = VerificationSettings()
    out = Path(args.out)
    say(f"hyde: flexible-joint simulator co-design, joints {req.min_frequency_hz:g}-{req.max_frequency_hz:g} Hz, "
        f"damping {req.damping_low:g}-{req.damping_high:g}, +-{req.amplitude_tolerance_db:g} dB, "
        f"{req.phase_tolerance_deg:g} deg, dead zone +-{req.motor_dead_band_pa / BAR:.3g} bar")
    options = solver_options(args)
    outcome = optimize(problem, options)
    s = outcome.solve
    print_solve(s, outcome.attempts)
    print_design(outcome.params, outcome.compensator)
    print_constraints(s.constraints)
    if s.at_bounds:
        say(f"  variables at bounds: {', '.join(s.at_bounds)}")
    say("  verifying in the nonlinear closed loop (dead zone on, every joint of the family) ...")
    v = verify(outcome.params, outcome.compensator, req, settings)
    print_verification(v, "    ")
    cert = certify_and_report(outcome.params, outcome.compensator, req, settings, args)
    data = result_data(problem, s.values, settings, s, v, outputs=outcome.outputs, certification=cert)
    if calibration:
        data["calibration"] = calibration
    write_json_atomic(out / "result.json", data)
    say(f"  wrote {out / 'result.json'}")
    return EXIT_OK if (s.success and v.passed and cert.passed) else EXIT_FAILED


def certify_and_report(sim, comp, req, settings, args):
    """The design certified on --records unseen joints of the band (studies.console.certify_and_report)."""
    what = ("unseen joints (frequency and damping uniform in the band"
            + (", the inverse's estimate uniform in its error" if req.dead_band_inverse_error < 1.0 else "") + ")")
    return console_certify(args, what, lambda records, **kw: certify_design(sim, comp, req, settings, records, **kw))


def run_verify(path, args=None) -> int:
    """``hyde verify`` of a flexjoint result file: exit code 0 when every requirement passes, 1 otherwise."""
    problem, values, settings, _ = load_result(path)
    req = problem.requirements
    sim, comp = split_values(values, problem.params, problem.rule)
    say(f"hyde: verifying {path} (joints {req.min_frequency_hz:g}-{req.max_frequency_hz:g} Hz, damping "
        f"{req.damping_low:g}-{req.damping_high:g})")
    print_design(sim, comp)
    v = verify(sim, comp, req, settings)
    print_verification(v, "  ")
    cert = certify_and_report(sim, comp, req, settings, args or build_parser().parse_args([]))
    return EXIT_OK if (v.passed and cert.passed) else EXIT_FAILED
