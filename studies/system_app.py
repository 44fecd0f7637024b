"""``hyde optimize NAME`` and ``hyde verify`` for any contract system (design.contract.system).

The options are derived from the system's declared Requirements and Duty: one ``--name`` per
field, with its unit, default and allowed range in the help; ``--config FILE`` (TOML with
``[parameters]``, ``[requirements]``, ``[duty]`` tables) sets any field, and options given on
the command line override the file.
"""
from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from optimize.result_file import read_result_file, write_json_atomic
from design.contract.schema import load_config
from optimize.calibrate import MARKER_SCHEMA, require_converged
from design.contract.system import DutyRecords, System
from optimize.system_run import (CANNOT_BE_MET, CERTIFIED, NOT_CERTIFIED, Design, certify_design, design_and_certify,
                                 load_design, result_data)
from studies.console import (add_certification_arguments, add_solver_arguments, certification_target,
                             certification_workers, preflight, print_certification, print_constraints, print_solve,
                             say, solver_options)
from studies.console import Parser

SECTIONS = ("requirements", "duty")  # the tables with an option per field; parameters come by --config


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def _allowed(spec) -> str:
    if spec.choices:
        return f"one of {', '.join(map(str, spec.choices))}"
    low = "" if spec.low is None else f"{spec.low:g} <="
    high = "" if spec.high is None else f"<= {spec.high:g}"
    return f"allowed {low} value {high}".replace("  ", " ").strip()


def build_parser(system: System, prog: str) -> argparse.ArgumentParser:
    """The options of ``hyde optimize NAME``: each requirement and duty field, --config, --out,
    the solver's and the certification's; a value out of its declared range is refused as it is parsed."""
    from design.contract.schema import shown_unit
    from studies.console import add_margin_retries_argument, declared_type

    parser = Parser(prog=prog, description=system.description)
    for section, cls in zip(SECTIONS, (system.Requirements, system.Duty)):
        group = parser.add_argument_group(section)
        defaults = cls()
        for name, spec in cls.fields().items():
            unit = f" [{shown_unit(spec.unit)}]" if shown_unit(spec.unit) else ""
            group.add_argument(_option(name), dest=f"{section}.{name}", type=declared_type(spec), default=None,
                               metavar=spec.kind.__name__.upper(),
                               help=f"{spec.description}{unit}; default {getattr(defaults, name)!r}, "
                                    f"{_allowed(spec)}".replace("%", "%%"))  # argparse formats help with %
    parser.add_argument("--config", "--params", dest="config", default=None,
                        help="TOML file with [parameters], [requirements], [duty] tables, e.g. the calibrated_config.toml "
                             "of hyde calibrate (--params is the same option)")
    parser.add_argument("--out", default=f"results/{system.name}", help=f"output directory (default results/{system.name})")
    add_margin_retries_argument(parser, 2)
    add_solver_arguments(parser)
    add_certification_arguments(parser)
    return parser


def case_from_args(system: System, args):
    """The Case of the command line: defaults, then --config, then the options given."""
    schema = {"parameters": system.Parameters.fields(), "requirements": system.Requirements.fields(),
              "duty": system.Duty.fields()}
    tables = load_config(args.config, {**schema, **MARKER_SCHEMA}) if args.config else {}
    if args.config:  # a calibration's file is used only if its fit converged (optimize/calibrate.py)
        require_converged(tables, args.config)
    for key, value in vars(args).items():
        section, _, name = key.partition(".")
        if section in SECTIONS and name and value is not None:
            tables.setdefault(section, {})[name] = value
    return system.case_from_tables(tables, args.config or "command line")


def report_certification(system: System, design: Design, out: Path | None):
    """The verdict and each requirement's tally; the worst record's figure in ``out``."""
    from studies.system_plots import record_figure

    cert = design.certification
    print_certification(cert, "  ")
    note = system.certification_note(design.case)
    if note:
        say(f"  {note}")
    if out is not None and cert.traces:
        figure = record_figure(cert.traces["worst record"], out / "worst_record",
                               f"{system.name}: worst of {len(cert.seeds)} records (seed {cert.worst_seed})")
        say(f"  wrote {figure}")


def print_design(system: System, design: Design):
    """The design's variables, and the model's outputs, one per line."""
    for line in system.design_lines(design.case, design.values):
        say(f"  {line}")


def print_verdict(design: Design):
    """The verdict in one line, and its reason: what every hyde command ends with."""
    say(f"  verdict: {design.verdict.upper()} (exit {design.exit_code}): {design.reason}")


def _duty_line(duty) -> str:
    """The duty's own fields (not the record seeds) in one line."""
    seeds = set(DutyRecords.fields())
    own = {k: v for k, v in duty.as_table().items() if k not in seeds}
    return ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in own.items()) or "default"


def run_optimize(system: System, args) -> int:
    """The one path (optimize.system_run.design_and_certify) for the command line: the exit code
    is the verdict's (optimize.system_run.EXIT_CODES); result.json is written for every verdict."""
    case = case_from_args(system, args)
    out = Path(args.out)
    records = args.records if args.records is not None else case.duty.verify_records
    target = certification_target(args, records)
    preflight(out, records, target)
    workers = certification_workers(args)
    defaults = system.Requirements().as_table()
    changed = {k: v for k, v in case.requirements.as_table().items() if v != defaults[k]}
    say(f"hyde: {system.name} co-design, " + (("requirements " + ", ".join(
        f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in changed.items()))
        if changed else "the default requirements") + f"; duty {_duty_line(case.duty)}")
    say(f"  each solve is certified in the nonlinear closed loop on {records} unseen records "
        f"(target P(pass) >= {target:g})")
    design = design_and_certify(system, case, solver_options(args), records=records, target=target,
                                workers=workers, scheduler=args.scheduler, retries=args.margin_retries, progress=lambda line: say(f"    {line}"))
    if design.solve is None:  # shown impossible before any solve: nothing was designed
        write_json_atomic(out / "result.json", result_data(system, design))
        say(f"  wrote {out / 'result.json'}")
        print_verdict(design)
        return design.exit_code
    print_solve(design.solve, design.attempts)
    if design.verdict == CANNOT_BE_MET:
        say("  cannot be met, the least shortfall of each requirement (relaxed problem, a local optimum):")
        for name, (value, unit) in design.shortfalls.items():
            say(f"    {name}: short by {value:.4g} {unit}")
        say("  the design below is the relaxed problem's" if design.certification is None
            else "  the best compromise below meets the rest, and is certified against the requirements it reached:")
    print_design(system, design)
    print_constraints(design.solve.constraints)
    if design.reserves:
        say("  design reserves kept: " + ", ".join(f"{k} {v:+.4g}" for k, v in design.reserves.items()))
    if design.certification is not None:
        report_certification(system, design, out)
    write_json_atomic(out / "result.json", result_data(system, design))
    say(f"  wrote {out / 'result.json'}")
    print_verdict(design)
    return design.exit_code


def run_verify(system: System, path, args) -> int:
    """Certify a stored design again: exit 0 when certified, 1 when not."""
    data, where = read_result_file(path)
    design = load_design(system, data, where)
    if getattr(args, "verify_seed", None) is not None:
        design.case = replace(design.case, duty=replace(design.case.duty, verify_seed=args.verify_seed))
    records = args.records if args.records is not None else design.case.duty.verify_records
    target = certification_target(args, records)
    preflight(None, records, target)
    workers = certification_workers(args)
    say(f"hyde: verifying {path} ({system.name})")
    stored = data.get("verdict") if isinstance(data.get("verdict"), dict) else {}
    if stored.get("verdict") == CANNOT_BE_MET:
        say(f"  this is the best compromise of a case that cannot be met ({stored.get('reason', '')}): it is "
            f"certified against the targets it reached, stored in the file, not the ones asked for")
    print_design(system, design)
    say(f"  certifying in the nonlinear closed loop on {records} unseen records (target P(pass) >= {target:g})")
    design.certification = certify_design(system, design.case, design.values, records, target=target,
                                          workers=workers, scheduler=args.scheduler,
                                          progress=lambda line: say(f"    {line}"))
    report_certification(system, design, None)
    cert = design.certification
    design.verdict = CERTIFIED if cert.passed else NOT_CERTIFIED
    design.reason = cert.summary()
    print_verdict(design)
    return design.exit_code
