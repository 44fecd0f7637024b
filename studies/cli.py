"""The ``hyde`` command line: optimize, verify, study, calibrate, check, demo.

Every system is a contract module registered by one line in optimize.registry (``SYSTEMS``):
``hyde optimize NAME`` and ``hyde verify`` are derived from its declarations and take the one
path (studies.system_app, optimize.system_run), ``hyde study NAME`` is its sweep where it has
no study script of its own (studies.system_study, studies.registry).  A result file names its
system, so ``hyde verify`` and ``hyde check`` need nothing else.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import shutil
import sys
import textwrap
from pathlib import Path

from optimize.result_file import ResultFileError, read_result_file
from design.contract.schema import ConfigError
from optimize.certify import DEFAULT_RECORDS
from optimize.limits import SAFETY_WALL_TIME_S
from studies.console import (EXIT_FAILED, EXIT_OK, EXIT_USAGE, MAX_LOCAL_WORKERS, MAX_RECORDS, MAX_TIME_S,
                             add_certification_arguments, record_count, time_limit_s, worker_count)
from optimize.registry import CALIBRATIONS, SYSTEMS  # noqa: F401  (the registry, re-exported)
from studies.registry import STUDIES
from studies.runner import FolderInUse
from studies.console import Parser


def is_contract_system(module_name: str) -> bool:
    """Whether a module defines a contract ``SYSTEM`` (read from its source, without importing it)."""
    tree = ast.parse(Path(importlib.util.find_spec(module_name).origin).read_text(encoding="utf-8"))
    return any(isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "SYSTEM" for t in node.targets)
               for node in tree.body)


def all_studies() -> dict[str, str]:
    """The studies: the named study scripts, and one per system that has none (its sweep)."""
    return {**STUDIES, **{name: module for name, module in SYSTEMS.items() if name not in STUDIES}}


def system(name: str):
    """The System of a registered system (every one is a contract module: optimize.registry)."""
    if name not in SYSTEMS:
        raise ValueError(f"system = {name!r} is not available; choose one of: {', '.join(SYSTEMS)}")
    from optimize.system_run import load_system

    return load_system(SYSTEMS[name])


def describe(module_name: str) -> str:
    """One line on a system or a study: the module's ``DESCRIPTION``, else its docstring's first
    line, read from the source without importing it (the SMSP modules take a second or more to
    import, and ``--help`` should not wait for casadi)."""
    spec = importlib.util.find_spec(module_name)
    tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "DESCRIPTION" for t in node.targets):
            return str(ast.literal_eval(node.value))
    doc = (ast.get_docstring(tree) or "").strip()
    return doc.splitlines()[0] if doc else ""


def _columns() -> int:
    return max(60, shutil.get_terminal_size().columns - 2)  # argparse's own width


def choices_text(title: str, table: dict[str, str]) -> str:
    """``title:`` then one row per choice, its description wrapped under itself (argparse's layout)."""
    width = max(len(name) for name in table) + 2
    rows = [f"{title}:"]
    for name, module in table.items():
        rows.append(textwrap.fill(describe(module), width=_columns(), initial_indent=f"  {name:<{width}}",
                                  subsequent_indent=" " * (width + 2), break_on_hyphens=False))
    return "\n".join(rows)


def missing_choice(args, what: str, title: str, table: dict[str, str]) -> int:
    """``hyde optimize`` / ``hyde study`` without a name: usage, one error line, the choices; exit 2."""
    args.parser.print_usage(sys.stderr)
    print(f"hyde: error: name the {what}; choose one of: {', '.join(table)}", file=sys.stderr)
    print(f"\n{choices_text(title, table)}", file=sys.stderr)
    return EXIT_USAGE


def run_optimize(args) -> int:
    """hyde optimize SYSTEM ...: the system's options, generated from its declarations, and the one path."""
    if args.system is None:
        return missing_choice(args, "system to optimize", "systems", SYSTEMS)
    from studies import system_app

    chosen = system(args.system)
    parser = system_app.build_parser(chosen, f"hyde optimize {args.system}")
    return system_app.run_optimize(chosen, parser.parse_args(args.system_args))


def run_verify(args) -> int:
    """hyde verify FILE: certify the stored design of any system again (the file names its system)."""
    data, _ = read_result_file(args.result)
    name = data.get("system")
    if not isinstance(name, str) or name not in SYSTEMS:
        raise ResultFileError(f"{args.result}: system = {name!r} is not known; choose one of: {', '.join(SYSTEMS)}")
    from studies import system_app

    return system_app.run_verify(system(name), args.result, args)


def run_study_command(args) -> int:
    """hyde study NAME ...: run a study script with its own options."""
    studies = all_studies()
    if args.name is None:
        return missing_choice(args, "study to run", "studies", studies)
    if args.name not in studies:
        raise ValueError(f"study = {args.name!r} is not known; choose one of: {', '.join(studies)}")
    if args.name not in STUDIES:
        from studies import system_study

        return system_study.main(system(args.name), args.study_args)
    return importlib.import_module(STUDIES[args.name]).main(args.study_args)


def run_calibrate(args) -> int:
    """hyde calibrate NAME [DATA] ...: fit a system's model to measurements."""
    if args.name is None:
        return missing_choice(args, "system to calibrate", "calibrations", CALIBRATIONS)
    from studies.calibrate_app import run

    return run([args.name, *args.calibrate_args])


def run_check(args) -> int:
    """hyde check BASELINE.json: a stored baseline against today's model (studies.check_app)."""
    from studies.check_app import run

    return run(args)


def run_demo(args) -> int:
    """hyde demo: the paper's SMSP design against the co-designed optimum."""
    from studies.demo import main as demo_main

    return demo_main(Path(args.out), max_time_s=args.max_time, records=args.records, workers=args.workers)


def _dispatcher(sub, command: str, choices: dict, metavar: str, plural: str, dest: str, rest: str, short: str,
                description: str):
    """A command that hands everything after its first argument to the chosen module's own parser
    (``hyde optimize SYSTEM ...``, ``hyde study NAME ...``); its help lists the choices."""
    parser = sub.add_parser(command, help=short, description=textwrap.fill(description, _columns(), break_on_hyphens=False),
                            epilog=f"{choices_text(plural, choices)}\n\nhyde {command} {metavar} --help lists its options.",
                            formatter_class=argparse.RawDescriptionHelpFormatter)  # the choices one row each
    parser.add_argument(dest, nargs="?", metavar=metavar, help=f"one of: {', '.join(choices)}")
    parser.add_argument(rest, nargs=argparse.REMAINDER, metavar="...",
                        help=f"the {metavar.lower()}'s own options (hyde {command} {metavar} --help)")
    parser.set_defaults(parser=parser)
    return parser


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser: optimize, verify, study, calibrate, check, demo."""
    parser = Parser(prog="hyde", description="Design-space explorer for electro-hydraulic motion systems",
                                     epilog="hyde COMMAND --help describes a command.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", title="commands")
    _dispatcher(sub, "optimize", SYSTEMS, "SYSTEM", "systems", "system", "system_args",
                f"co-design hardware and controller of a system ({', '.join(SYSTEMS)})",
                "Co-design the hardware and the controller of one system, certify the optimum in the nonlinear "
                "closed loop and write result.json.")
    ver = sub.add_parser("verify", help="re-run the verification of a stored result (any system)",
                         description="Re-run the verification of a stored result.json (the file names its system): "
                                     "exit 0 if it passes, 1 if it fails, 2 if the file is unusable.")
    ver.add_argument("result", help="path to result.json")
    add_certification_arguments(ver)
    ver.add_argument("--verify-seed", type=int, default=None, metavar="SEED",
                     help="certify on the records from SEED on instead of the file's verify_seed (other unseen "
                          "records); refused where they overlap the records the design was made on")
    _dispatcher(sub, "study", all_studies(), "NAME", "studies", "name", "study_args",
                f"run a study ({', '.join(all_studies())}); options after the name go to it",
                "Run a study: many certified co-design solves, stored as they finish (resumable), with tables, "
                "figures and summary.md.")
    _dispatcher(sub, "calibrate", CALIBRATIONS, "NAME", "calibrations", "name", "calibrate_args",
                f"fit a system's model parameters to measurements ({', '.join(CALIBRATIONS)})",
                "Fit a system's model parameters to measured data: estimates with 95 % intervals, correlation, "
                "residuals, a figure, and calibrated_config.toml for hyde optimize NAME --config.")
    from studies.check_app import DESCRIPTION as CHECK_DESCRIPTION, add_arguments as add_check_arguments

    add_check_arguments(sub.add_parser("check", help="check a stored baseline: does it still hold, has the optimum moved",
                                       description=CHECK_DESCRIPTION))
    demo = sub.add_parser("demo", help="the paper's SMSP design against the co-designed optimum",
                          description="The SMSP paper's design (seeds/000) verified beside hyde's co-designed optimum, "
                                      "sea state 5, destroyer, time scale 0.5.")
    demo.add_argument("--out", default="results/demo", help="output directory (default results/demo)")
    demo.add_argument("--records", type=record_count, default=DEFAULT_RECORDS,
                      help=f"unseen records each design is certified on, 1 to {MAX_RECORDS}; default {DEFAULT_RECORDS}")
    demo.add_argument("--workers", type=worker_count, default=None,
                      help=f"local worker processes, 1 to {MAX_LOCAL_WORKERS}; default one per core, at most 4")
    demo.add_argument("--max-time", type=time_limit_s, default=SAFETY_WALL_TIME_S,
                      help=f"solver wall-time safety limit [s], above 0 to {MAX_TIME_S:g} (default "
                           f"{SAFETY_WALL_TIME_S:g}); an overrun is a failure")
    return parser


COMMANDS = {"optimize": run_optimize, "verify": run_verify, "study": run_study_command, "demo": run_demo,
            "calibrate": run_calibrate, "check": run_check}


def main(argv=None) -> int:
    """Run one hyde command; the exit code is returned (argparse's --help and errors too)."""
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except SystemExit as exc:  # --help (0) and argparse's usage errors (2) of any level
        return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_USAGE)
    except (ConfigError, ResultFileError, ValueError, FolderInUse) as exc:
        print(f"hyde: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # e.g. --out in a read-only place: one line, not a traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"hyde: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("hyde: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
