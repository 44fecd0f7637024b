"""Solve any hyde co-design problem: the one piece every system shares.

A system's problem is an object with

* ``build() -> (VariableSet, objective, ConstraintSet)``: CasADi expressions of the scaled
  decision vector; it may also set ``outputs``, a dict of named expressions to evaluate at
  the optimum (energy per hour, bandwidth, ...);
* ``initial_guess() -> dict``: a starting point in SI units;

``run_codesign`` solves it with the problem's ``solver_method`` ("slsqp" or "ipopt"; Ipopt when it
names none) and evaluates the outputs at the optimum.  A failed run is retried: SLSQP's with
Ipopt's limited-memory Hessian, Ipopt's limited-memory run with exact second derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca

from optimize.solve import KILLED_STATUS, SolveOutcome, SolverOptions, solve


class SolvedRun:
    """Mixin of every co-design outcome that holds the solver's ``solve`` (a SolveOutcome)."""

    @property
    def success(self) -> bool:
        """Whether the solver reported a solution (``SolveOutcome.success``); says nothing of the verification."""
        return self.solve.success


@dataclass
class CodesignRun(SolvedRun):
    """What :func:`run_codesign` gives back: the solver's outcome (the retry's when there was one,
    iterations and wall time summed over both), the problem's ``outputs`` evaluated at its
    design, and one line per solver run."""

    solve: SolveOutcome
    outputs: dict = field(default_factory=dict)
    attempts: list = field(default_factory=list)  # one line per solver run


WALL_TIME_STATUSES = ("Maximum_WallTime_Exceeded", KILLED_STATUS)
"""A solver stopped by the clock: the run is reported as failed, never retried, so that no answer
depends on how fast or how loaded the machine was (an iteration limit or a tolerance decides)."""


def run_codesign(problem, options: SolverOptions = SolverOptions(), initial: dict | None = None,
                 fallback_exact: bool = True, objective_scale: float = 1.0) -> CodesignRun:
    """``options.method`` (None: the problem's ``solver_method``, else Ipopt) solves it; a run that
    failed on its own terms (not on the clock: :data:`WALL_TIME_STATUSES`) is retried from the
    same start when ``fallback_exact``: SLSQP's by Ipopt with the limited-memory Hessian, Ipopt's
    limited-memory run with exact second derivatives."""
    variables, objective, cons = problem.build()
    start = initial or problem.initial_guess()
    options = replace(options, method=options.method or getattr(problem, "solver_method", "ipopt"))
    outcome = solve(variables, objective, cons, start, options, objective_scale=objective_scale)
    attempts = [f"{_label(options)}: {outcome.status}, {outcome.iterations} it"]
    on_the_clock = outcome.status in WALL_TIME_STATUSES
    if on_the_clock:
        attempts.append(f"stopped by the wall-time limit ({options.max_wall_time_s:g} s): a failure, not retried")
    again = fallback_options(problem, options)
    if not outcome.success and fallback_exact and not on_the_clock and again is not None:
        retry = solve(variables, objective, cons, start, again, objective_scale=objective_scale)
        attempts.append(f"{_label(again)}: {retry.status}, {retry.iterations} it")
        outcome = after_retry(outcome, retry)
    named = dict(getattr(problem, "outputs", {}) or {})
    outputs = {}
    if named:
        at = ca.Function("outputs", [variables.scaled], list(named.values()))(variables.scale(outcome.values))
        at = [at] if isinstance(at, ca.DM) else at
        outputs = {k: float(v) for k, v in zip(named, at)}
    return CodesignRun(outcome, outputs, attempts)


def after_retry(first: SolveOutcome, retry: SolveOutcome) -> SolveOutcome:
    """The retry's outcome with the iterations, wall time and solver statistics of both runs."""
    return replace(retry, iterations=first.iterations + retry.iterations, wall_time_s=first.wall_time_s + retry.wall_time_s,
                   solver_stats=first.solver_stats + retry.solver_stats)


def fallback_options(problem, options: SolverOptions) -> SolverOptions | None:
    """The solver options of the retry after a failed run of ``options``: SLSQP's is retried by
    Ipopt with the limited-memory Hessian, that one with exact second derivatives; None after an
    exact-Hessian run."""
    method = options.method or getattr(problem, "solver_method", "ipopt")
    if method == "slsqp":
        return replace(options, method="ipopt", exact_hessian=False)
    return None if options.exact_hessian else replace(options, method=method, exact_hessian=True)


def _label(options: SolverOptions) -> str:
    if options.method == "slsqp":
        return "SLSQP"
    return f"{'exact' if options.exact_hessian else 'L-BFGS'} Hessian"
