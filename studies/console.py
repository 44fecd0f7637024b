"""What every ``hyde`` command prints and returns, and the solver options every system takes."""
from __future__ import annotations

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def say(msg: str = ""):
    print(msg, flush=True)


def print_verification(v, indent="  "):
    for c in v.checks:
        say(indent + c.line())
    say(f"{indent}verification: {'PASSED' if v.passed else 'FAILED (' + str(len(v.failed)) + ' requirements)'}")


def add_solver_arguments(parser, max_time_s: float = 120.0, max_iterations: int = 400):
    """--max-time, --max-iterations, --exact-hessian, --verbose: the same for every system."""
    parser.add_argument("--max-time", type=float, default=max_time_s, help=f"solver wall-time limit [s]; default {max_time_s:g} (a run past 1.25x + 10 s is killed)")
    parser.add_argument("--max-iterations", type=int, default=max_iterations,
                        help=f"solver iteration limit; default {max_iterations}")
    parser.add_argument("--exact-hessian", action="store_true",
                        help="exact second derivatives from the start (default: limited-memory, exact only as a retry)")
    parser.add_argument("--verbose", action="store_true", help="print Ipopt's iteration log")


def solver_options(args):
    from optimize.solve import SolverOptions

    return SolverOptions(max_iterations=args.max_iterations, max_wall_time_s=args.max_time,
                         exact_hessian=args.exact_hessian, verbose=args.verbose)


def print_solve(solve, attempts, indent="  "):
    """Ipopt's verdict, iterations and time, and the diagnosis of a failed solve."""
    say(f"{indent}Ipopt: {solve.status}, {solve.iterations} iterations, {solve.wall_time_s:.1f} s ({'; '.join(attempts)})")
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
