"""``hyde check BASELINE.json``: a stored baseline sizing checked against today's model
(optimize.baseline.check): exit 0 when it still holds and the optimum has not moved, 1 on drift
or a verdict lost, 2 on bad input."""
from __future__ import annotations

import sys

from optimize.baseline import (DEFAULT_OBJECTIVE_TOLERANCE, DEFAULT_VARIABLE_TOLERANCE, EXIT_BAD_INPUT, BaselineError,
                               check, load_tolerances, parse_tolerance)
from studies.console import add_workers_argument, certification_workers, record_count, say

DESCRIPTION = ("Check a stored baseline result file against today's model: certify its design again on the records "
               "that certified it, solve its case again, and print stored against new (objective, each design "
               f"variable, each certification figure) with the drift. Defaults: {DEFAULT_OBJECTIVE_TOLERANCE:g} % on "
               f"the objective, {DEFAULT_VARIABLE_TOLERANCE:g} % on each variable, no verdict, requirement or static "
               "check lost. Exit 0: it holds and nothing moved; 1: a quantity moved beyond its tolerance or a verdict "
               "was lost; 2: bad input.")


def add_arguments(parser):
    """The options of hyde check."""
    parser.add_argument("baseline", metavar="BASELINE.json", help="a result file written by hyde optimize (or hyde demo)")
    parser.add_argument("--records", type=record_count, default=None,
                        help="records to certify on; default the baseline's own (its certification's seeds)")
    add_workers_argument(parser, "local worker processes for the records; default one per core, at most 4")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler (tcp://HOST:PORT)")
    parser.add_argument("--tolerance", action="append", default=[], metavar="NAME=PERCENT",
                        help="tolerance of one quantity (the report's first column) in percent; repeatable, "
                             "e.g. --tolerance objective=0.5 --tolerance 'tracking error: worst=5'")
    parser.add_argument("--tolerances", default=None, metavar="FILE",
                        help="TOML file with a [tolerances] table of NAME = PERCENT (--tolerance overrides it)")


def run(args) -> int:
    """Check the baseline; the report is printed, the exit code returned."""
    try:
        tolerances = load_tolerances(args.tolerances) if args.tolerances else {}
        tolerances.update(parse_tolerance(t) for t in args.tolerance)
        workers = certification_workers(args)
    except (BaselineError, ValueError) as exc:
        print(f"hyde: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    result = check(args.baseline, tolerances=tolerances, records=args.records, workers=workers,
                   scheduler=args.scheduler, progress=lambda line: say(f"  {line}"))
    if result.exit_code == EXIT_BAD_INPUT:
        print(f"hyde: error: {result.report}", file=sys.stderr)
        return EXIT_BAD_INPUT
    say(result.report)
    return result.exit_code
