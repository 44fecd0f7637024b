"""What every ``hyde`` command prints and returns, and the solver options every system takes."""
from __future__ import annotations

import argparse
import math

from design.contract.schema import allowed_values, check_value, format_value
from design.contract.system import DutyRecords
from optimize.limits import SAFETY_WALL_TIME_S

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

MAX_RECORDS = DutyRecords.fields()["verify_records"].high  # beyond it a certification takes days
MAX_LOCAL_WORKERS = 64  # local worker processes; more only on a cluster (--scheduler)
MAX_WORKERS = 10_000  # tasks in flight on a cluster
MAX_TIME_S = 1e6  # a solver wall-time limit of 11.6 days
MAX_ITERATIONS = 1_000_000
MAX_MARGIN_RETRIES = 20


def _span(low, high, low_open: bool, high_open: bool, unit: str) -> str:
    low, high = (None if b is None else format_value(int(b) if float(b).is_integer() else b) for b in (low, high))
    if low is None:
        text = f"{'<' if high_open else '<='} {high}"
    elif high is None:
        text = f"{'>' if low_open else '>='} {low}"
    elif low_open or high_open:
        text = f"{'above' if low_open else 'from'} {low} {'and below' if high_open else 'to'} {high}"
    else:
        text = f"{low} to {high}"
    return f"{text} {unit}" if unit else text


def _shown(text: str) -> str:
    """The text as an error quotes it: at most 30 characters of its printable form (a control or
    exotic character escaped, as repr does, so the error stays one short line)."""
    printable = repr(text)[1:-1]
    return printable if len(printable) <= 30 else f"{printable[:12]}...{printable[-5:]} ({len(text)} characters)"


def _whole(text: str):
    """An int from ``"12"`` or ``"1e12"`` (a float spelling of a whole number); ValueError otherwise."""
    try:
        return int(text)
    except ValueError:
        value = float(text)
        if math.isfinite(value) and not value.is_integer():
            raise
        return int(value) if math.isfinite(value) else value


def bounded(kind, low=None, high=None, *, low_open: bool = False, high_open: bool = False, unit: str = ""):
    """An argparse ``type=``: the text read as ``kind`` (int or float), finite and inside the
    range, else refused at parse time in one line with the allowed range (argparse exits 2)."""
    span = _span(low, high, low_open, high_open, unit)
    noun = "a whole number" if kind is int else "a number"

    def parse(text: str):
        try:
            value = float(text) if kind is float else _whole(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"'{_shown(text)}' is not {noun}; allowed {span}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{_shown(text)} is not a finite number; allowed {span}")
        if ((low is not None and (value <= low if low_open else value < low))
                or (high is not None and (value >= high if high_open else value > high))):
            raise argparse.ArgumentTypeError(f"{_shown(text)} is out of range; allowed {span}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in its own messages
    return parse


def declared_type(spec):
    """An argparse ``type=`` for a declared field (design.contract.schema.Field): the text read as
    the field's kind and checked against its range or choices at parse time, one line."""
    allowed = f"allowed {allowed_values(spec)}"

    def parse(text: str):
        try:
            value = float(text) if spec.kind is float else _whole(text) if spec.kind is int else text
        except (ValueError, OverflowError):
            noun = "a whole number" if spec.kind is int else "a number"
            raise argparse.ArgumentTypeError(f"'{_shown(text)}' is not {noun}; {allowed}") from None
        converted, problem = check_value(value, spec)
        if problem:
            named = "allowed" in problem or "choose" in problem
            shown = f"'{_shown(text)}'" if spec.kind is str else _shown(text)
            raise argparse.ArgumentTypeError(f"{shown} {problem}" + ("" if named else f"; {allowed}"))
        return converted

    parse.__name__ = spec.kind.__name__
    return parse


record_count = bounded(int, 1, MAX_RECORDS)
worker_count = bounded(int, 1, MAX_WORKERS)
time_limit_s = bounded(float, 0.0, MAX_TIME_S, low_open=True, unit="s")
iteration_limit = bounded(int, 1, MAX_ITERATIONS)
retry_count = bounded(int, 0, MAX_MARGIN_RETRIES)
probability = bounded(float, 0.0, 1.0, low_open=True, high_open=True)


def check_workers(workers: int, scheduler: str | None) -> int:
    """``workers``, refused (ValueError, one line) past MAX_LOCAL_WORKERS local processes."""
    if scheduler is None and workers > MAX_LOCAL_WORKERS:
        raise ValueError(f"--workers = {workers} local processes is too many; allowed 1 to {MAX_LOCAL_WORKERS} "
                         f"(more with --scheduler, on a cluster)")
    return workers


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
    parser.add_argument("--max-time", type=time_limit_s, default=max_time_s,
                        help=f"solver wall-time limit [s], above 0 to {MAX_TIME_S:g}; default {max_time_s:g} (a run "
                             f"past 1.25x + 10 s is killed)")
    parser.add_argument("--max-iterations", type=iteration_limit, default=max_iterations,
                        help=f"solver iteration limit, 1 to {MAX_ITERATIONS}; default {max_iterations}")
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

    parser.add_argument("--records", type=record_count, default=None,
                        help=f"unseen records the design is certified on, 1 to {MAX_RECORDS}; default the duty's "
                             f"verify_records ({DEFAULT_RECORDS})")
    add_target_argument(parser)
    add_workers_argument(parser, "local worker processes for the records; default one per core, at most 4")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler (tcp://HOST:PORT)")


def add_workers_argument(parser, help_text: str, default=None):
    """--workers: 1 to MAX_LOCAL_WORKERS local processes (to MAX_WORKERS with --scheduler)."""
    parser.add_argument("--workers", type=worker_count, default=default,
                        help=f"{help_text} (1 to {MAX_LOCAL_WORKERS}; more with --scheduler)")


def add_margin_retries_argument(parser, default: int):
    """--margin-retries: 0 to MAX_MARGIN_RETRIES re-solves with reserves after a failed certification."""
    parser.add_argument("--margin-retries", type=retry_count, default=default,
                        help=f"solve again with reserves on what the records failed, at most this often "
                             f"(0 to {MAX_MARGIN_RETRIES}); default {default}")


def add_target_argument(parser):
    """--target: the pass probability the bound must clear (None: the default for the record count)."""
    from optimize.certify import DEFAULT_TARGET, QUICK_TARGET, records_needed

    parser.add_argument("--target", type=probability, default=None,
                        help=f"pass probability the 95 %% lower bound must clear, above 0 and below 1; default "
                             f"{DEFAULT_TARGET:g} "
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
    return check_workers(workers, getattr(args, "scheduler", None))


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


def preflight(out_dir, records: int, target: float):
    """Before any compute: the output folder (None: none is written) is created and proven
    writable (a temp file written and removed), and ``records`` can certify ``target`` even if all
    pass; a ValueError of one line each, so that nothing is solved or simulated for a result that
    cannot be kept or judged."""
    import os
    import tempfile
    from pathlib import Path

    from optimize.certify import passes_needed

    passes_needed(records, target)  # raises naming the record count and the least that can show the target
    if out_dir is None:
        return
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".hyde-write-test.", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:  # bad input like any other (exit 2), found before the results it would lose
        raise ValueError(f"--out {out} is not a writable folder ({exc.strerror or exc})") from None


class Parser(argparse.ArgumentParser):
    """The command line's ArgumentParser: a usage error is one line, the command and the error
    with the allowed values, not argparse's usage above it (a contract system's generated
    options make that a screen long); ``--help`` is argparse's own."""

    def error(self, message):
        """Exit 2 with the one line."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")
