"""What every ``hyde`` command prints and returns, and the solver options every system takes."""
from __future__ import annotations

from optimize.limits import SAFETY_WALL_TIME_S

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def say(msg: str = ""):
    """Print a line at once (progress must show while long work runs)."""
    print(msg, flush=True)


def print_verification(v, indent="  "):
    """Each check's line and the verdict of one verification."""
    for c in v.checks:
        say(indent + c.line())
    say(f"{indent}verification: {'PASSED' if v.passed else 'FAILED (' + str(len(v.failed)) + ' requirements)'}")


def add_solver_arguments(parser, max_time_s: float = SAFETY_WALL_TIME_S, max_iterations: int = 400):
    """--max-time, --max-iterations, --solver, --exact-hessian, --verbose: the same for every system."""
    parser.add_argument("--max-time", type=float, default=max_time_s, help=f"solver wall-time limit [s]; default {max_time_s:g} (a run past 1.25x + 10 s is killed)")
    parser.add_argument("--max-iterations", type=int, default=max_iterations,
                        help=f"solver iteration limit; default {max_iterations}")
    parser.add_argument("--solver", choices=("ipopt", "slsqp"), default=None,
                        help="NLP solver; default the system's own (SLSQP for the SMSP's few variables and many "
                             "rows, Ipopt for the others)")
    parser.add_argument("--exact-hessian", action="store_true",
                        help="Ipopt with exact second derivatives from the start (default: limited-memory, exact "
                             "only as a retry); implies --solver ipopt")
    parser.add_argument("--verbose", action="store_true", help="print the solver's iteration log")


def solver_options(args):
    """SolverOptions from the parsed --max-time, --max-iterations, --solver, --exact-hessian,
    --verbose; a progress line every PROGRESS_EVERY iterations unless --verbose prints the whole log."""
    from optimize.solve import SolverOptions

    method = getattr(args, "solver", None) or ("ipopt" if args.exact_hessian else None)
    return SolverOptions(max_iterations=args.max_iterations, max_wall_time_s=args.max_time, method=method,
                         exact_hessian=args.exact_hessian, verbose=args.verbose, progress_every=PROGRESS_EVERY)


PROGRESS_EVERY = 10  # solver iterations between progress lines of `hyde optimize` (about 3 s on the SMSP)


def print_solve(solve, attempts, indent="  "):
    """The solver's verdict, iterations and time, and the diagnosis of a failed solve."""
    say(f"{indent}solver: {solve.status}, {solve.iterations} iterations, {solve.wall_time_s:.1f} s ({'; '.join(attempts)})")
    if getattr(solve, "diagnosis", ""):
        say(f"{indent}diagnosis:")
        for line in solve.diagnosis.splitlines():
            say(f"{indent}  {line}")


def print_constraints(constraints, indent="  "):
    """The binding and violated constraint groups of a solve, worst margin first named."""
    binding = [c for c in constraints if c.binding or c.violated]
    if binding:
        say(f"{indent}binding or violated constraints:")
        for c in binding:
            state = "VIOLATED" if c.violated else "binding"
            say(f"{indent}  {state:8s} {c.name}: margin {c.worst_margin:.4g} {c.unit} at {c.worst_label}")


def add_certification_arguments(parser):
    """--records, --target, --workers, --scheduler: the certification over unseen records."""
    from optimize.certify import DEFAULT_RECORDS

    parser.add_argument("--records", type=int, default=None,
                        help=f"unseen records the design is certified on; default the duty's verify_records "
                             f"({DEFAULT_RECORDS})")
    add_target_argument(parser)
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes for the records; default one per core, at most 4")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler (tcp://HOST:PORT)")


def add_target_argument(parser):
    """--target: the pass probability the bound must clear (None: the default for the record count)."""
    from optimize.certify import DEFAULT_TARGET, QUICK_TARGET, records_needed

    parser.add_argument("--target", type=float, default=None,
                        help=f"pass probability the 95 %% lower bound must clear; default {DEFAULT_TARGET:g} "
                             f"({QUICK_TARGET:g} on fewer than {records_needed(DEFAULT_TARGET)} records, as --quick's)")


def certification_target(args, records: int) -> float:
    """--target, or the default for that many records (optimize.certify.default_target)."""
    from optimize.certify import default_target

    return default_target(records) if args.target is None else args.target


def certification_workers(args) -> int:
    """Worker processes for the records: --workers, or one per core, at most 4."""
    import os

    workers = args.workers if args.workers is not None else min(4, os.cpu_count() or 1)
    if workers < 1:
        raise ValueError(f"workers = {workers} must be at least 1")
    return workers


def certify_and_report(args, what: str, certify, default_records: int | None = None):
    """Certify on ``--records`` (default ``default_records``, else DEFAULT_RECORDS) unseen records
    with ``certify(records, target=, workers=, scheduler=, progress=)``, with progress lines and
    the verdict printed; ``what`` says what a record is."""
    from optimize.certify import DEFAULT_RECORDS

    records = args.records if args.records is not None else (default_records or DEFAULT_RECORDS)
    workers = certification_workers(args)
    say(f"  certifying on {records} {what}, {workers} worker(s) ...")
    cert = certify(records, target=certification_target(args, records), workers=workers, scheduler=args.scheduler,
                   progress=lambda line: say(f"    {line}"))
    print_certification(cert, "  ")
    return cert


def print_certification(cert, indent="  "):
    """The verdict first, then each requirement's count, bound and worst record."""
    lines = cert.lines()
    say(indent + lines[0])
    for line in lines[1:]:
        say(indent + "  " + line)
