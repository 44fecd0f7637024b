"""The ``hyde`` command line: optimize, verify, study, demo.

Each system is a module (``SYSTEMS``) with its own options (``build_parser``),
``run_optimize(args)`` and ``run_verify(path)``; a result file names its system, so
``hyde verify`` needs nothing else.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from optimize.result_file import ResultFileError, read_result_file
from studies.config import ConfigError
from studies.console import EXIT_FAILED, EXIT_USAGE

SYSTEMS = {
    "smsp": "studies.smsp_app",
    "flexjoint": "studies.flexjoint_app",
    "cabin": "studies.cabin_app",
}
STUDIES = {
    "smsp-pareto": "studies.smsp_pareto",
    "smsp-batch": "studies.smsp_batch",
    "smsp-circuits": "studies.smsp_circuits",
    "smsp-design": "studies.smsp_design",
    "flexjoint": "studies.flexjoint_study",
    "cabin": "studies.cabin_study",
}


def system_module(name: str):
    if name not in SYSTEMS:
        raise ValueError(f"system = {name!r} is not available; choose one of: {', '.join(SYSTEMS)}")
    return importlib.import_module(SYSTEMS[name])


def run_optimize(args) -> int:
    app = system_module(args.system)
    return app.run_optimize(app.build_parser(f"hyde optimize {args.system}").parse_args(args.system_args))


def run_verify(args) -> int:
    data, _ = read_result_file(args.result)
    system = data.get("system", "smsp")
    if not isinstance(system, str) or system not in SYSTEMS:
        raise ResultFileError(f"{args.result}: system = {system!r} is not known; choose one of: {', '.join(SYSTEMS)}")
    return system_module(system).run_verify(args.result)


def run_study_command(args) -> int:
    if args.name not in STUDIES:
        raise ValueError(f"study = {args.name!r} is not known; choose one of: {', '.join(STUDIES)}")
    return importlib.import_module(STUDIES[args.name]).main(args.study_args)


def run_demo(args) -> int:
    from studies.demo import main as demo_main

    return demo_main(Path(args.out), max_time_s=args.max_time)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hyde", description="Design-space explorer for electro-hydraulic motion systems")
    sub = parser.add_subparsers(dest="command", required=True)
    opt = sub.add_parser("optimize", help=f"co-design hardware and controller of a system ({', '.join(SYSTEMS)})",
                         add_help=False)
    opt.add_argument("system", help=f"one of: {', '.join(SYSTEMS)} (hyde optimize SYSTEM --help lists its options)")
    opt.add_argument("system_args", nargs=argparse.REMAINDER, help="the system's own options")
    ver = sub.add_parser("verify", help="re-run the verification of a stored result (any system)")
    ver.add_argument("result", help="path to result.json")
    study = sub.add_parser("study", help=f"run a study script ({', '.join(STUDIES)}); options after the name go to it",
                           add_help=False)
    study.add_argument("name", help=f"one of: {', '.join(STUDIES)}")
    study.add_argument("study_args", nargs=argparse.REMAINDER, help="the study's own options (try: hyde study NAME --help)")
    demo = sub.add_parser("demo", help="the paper's SMSP design against the co-designed optimum")
    demo.add_argument("--out", default="results/demo")
    demo.add_argument("--max-time", type=float, default=120.0, help="solver wall-time limit [s]")
    return parser


COMMANDS = {"optimize": run_optimize, "verify": run_verify, "study": run_study_command, "demo": run_demo}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (ConfigError, ResultFileError, ValueError) as exc:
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
