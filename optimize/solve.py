"""Ipopt or SLSQP through CasADi, with a report that reads like engineering rather than indices."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from design.contract.constraints import ConstraintSet
from optimize.diagnose import diagnose_solve
from optimize.hard_limit import call_with_hard_limit
from optimize.limits import SAFETY_WALL_TIME_S  # noqa: F401  (re-exported)
from design.contract.variables import VariableSet
from optimize import slsqp
from optimize.ipopt_exchange import RowExchangeIpopt

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level", slsqp.CONVERGED)
METHODS = ("ipopt", "slsqp")


@dataclass
class SolverOptions:
    """Limits and switches of one solver run.

    Parameters
    ----------
    method : "ipopt" (interior point) or "slsqp" (``optimize.slsqp``: sequential quadratic
        programming, for few variables and many rows); None leaves the choice to the problem
        (``run_codesign``: its ``solver_method``, else Ipopt)
    max_iterations : iteration limit
    max_wall_time_s : wall-clock limit [s].  The solver checks it between iterations; a run that
        overruns it by ``hard_limit_grace`` (one factorisation can take minutes) is killed
    hard_limit_grace, hard_limit_extra_s : the run is killed at
        ``max_wall_time_s * (1 + hard_limit_grace) + hard_limit_extra_s``; a grace of None runs
        Ipopt in this process without the hard limit
    exact_hessian : Ipopt's exact second derivatives (True) or limited-memory BFGS (SLSQP keeps
        its own dense BFGS)
    tolerance : Ipopt's relative convergence tolerance
    verbose : print the solver's iteration log
    progress_every : print one line (iteration, objective, largest constraint violation) every
        this many iterations; 0 prints nothing (a study's points are silent)
    row_exchange : the solver's subproblem carries the rows sampled along a record only near their
        low points, exchanging in any it left out that the answer violates (SLSQP:
        ``optimize.slsqp``; Ipopt: ``optimize.ipopt_exchange``); False carries every row
    """

    max_iterations: int = 400
    method: str | None = None
    max_wall_time_s: float = SAFETY_WALL_TIME_S
    exact_hessian: bool = False
    tolerance: float = 1e-6
    verbose: bool = False
    progress_every: int = 0
    ipopt_options: dict = field(default_factory=dict)
    hard_limit_grace: float | None = 0.25
    hard_limit_extra_s: float = 10.0
    row_exchange: bool = True

    def __post_init__(self):
        if self.method is not None and self.method not in METHODS:
            raise ValueError(f"method = {self.method!r} is not allowed; choose one of: {', '.join(METHODS)}")

    def hard_limit_s(self) -> float | None:
        """Wall time [s] at which the solver's child process is killed; None without a hard limit (it
        runs in this process)."""
        if self.hard_limit_grace is None:
            return None
        return float(self.max_wall_time_s) * (1.0 + self.hard_limit_grace) + self.hard_limit_extra_s


KILLED_STATUS = "Killed_At_Hard_Time_Limit"


@dataclass
class ConstraintReport:
    """One named constraint group at the solver's final point: its worst row's margin, whether it binds
    (scaled margin at most 1e-4, nonzero multiplier) or is violated (scaled margin below -10 x
    the feasibility tolerance), and what moving its bound would gain."""

    name: str
    unit: str
    worst_margin: float  # distance to the nearest bound at the worst row [unit]; < 0 = violated
    worst_label: str
    binding: bool
    multiplier: float  # d objective / d bound of the row with the largest multiplier [objective unit per unit]
    violated: bool = False
    description: str = ""
    multiplier_sum: float = 0.0  # d objective / d (every row's bound moved together) [objective unit per unit]


@dataclass
class SolveOutcome:
    """One solve in engineering terms: status, the design in SI units (clipped into its bounds),
    the objective in its own unit, and per constraint group and variable bound what holds the optimum.

    ``success`` is a success status of the solver with no constraint group violated; a run killed at the
    hard limit reports its starting point (``diagnosis`` says so).
    """

    status: str
    success: bool
    iterations: int
    wall_time_s: float
    values: dict[str, float]
    objective: float
    constraints: list[ConstraintReport] = field(default_factory=list)
    at_bounds: list[str] = field(default_factory=list)
    bound_multipliers: dict[str, float] = field(default_factory=dict)
    """d objective / d bound of each variable at a bound [objective unit per SI unit of the variable]."""
    diagnosis: str = ""
    """Where the NLP is NaN or Inf at the starting and the final point (optimize.diagnose), when
    Ipopt reported an invalid number or the final objective or constraints are not finite."""
    solver_stats: list[dict] = field(default_factory=list)
    """The solver's statistics (``casadi.nlpsol.stats()`` or ``ElasticSLSQP.stats()``, Ipopt's key
    names), one dict per run."""

    @property
    def violated(self) -> list[ConstraintReport]:
        """Constraints violated beyond the solver's feasibility tolerance."""
        return [c for c in self.constraints if c.violated]


def solve(variables: VariableSet, objective: ca.MX, constraints: ConstraintSet, initial: dict[str, float],
          options: SolverOptions = SolverOptions(), feasibility_tolerance: float = 1e-5,
          objective_scale: float = 1.0) -> SolveOutcome:
    """Minimise ``objective`` subject to ``constraints`` and the variables' bounds.

    The solver (``options.method``, Ipopt when None) sees ``objective / objective_scale``; the
    outcome's objective and multipliers are in the objective's own unit.
    """
    g = constraints.vector()
    nlp = {"x": variables.scaled, "f": objective / objective_scale, "g": g}
    if options.method == "slsqp":
        solver, progress = _slsqp_solver(nlp, options, objective_scale, feasibility_tolerance, constraints), None
    else:
        solver, progress = _ipopt_solver(nlp, options, constraints, objective_scale)  # progress must outlive the run
    return _solve_with(solver, nlp, variables, objective, constraints, initial, options, feasibility_tolerance,
                       objective_scale)


def _ipopt_solver(nlp, options: SolverOptions, constraints: ConstraintSet, objective_scale: float):
    """(Ipopt's nlpsol, its iteration callback or None)."""
    g, progress = nlp["g"], None
    ipopt = {
        "max_iter": int(options.max_iterations),
        "max_wall_time": float(options.max_wall_time_s),
        "tol": options.tolerance,
        "acceptable_tol": 1e-4,
        "acceptable_iter": 10,
        "print_level": 5 if options.verbose else 0,
        "sb": "yes",
        "mu_strategy": "adaptive",
        "nlp_scaling_method": "gradient-based",
    }
    if not options.exact_hessian:
        ipopt["hessian_approximation"] = "limited-memory"
    ipopt.update(options.ipopt_options)
    show = options.progress_every > 0 and not options.verbose
    blocks = constraints.record_blocks() if options.row_exchange else ()
    if blocks:  # Ipopt on the rows near each record's low points, exchanged (optimize.ipopt_exchange)
        n_x = nlp["x"].numel()
        callback = (lambda lbg, ubg: IterationProgress(n_x, len(lbg), options.progress_every, (lbg, ubg),
                                                       objective_scale)) if show else None
        return RowExchangeIpopt(nlp, ipopt, blocks, callback=callback, callback_step=max(1, options.progress_every)), None
    opts = {"ipopt": ipopt, "print_time": False}
    if show:
        progress = IterationProgress(nlp["x"].numel(), g.numel(), options.progress_every, constraints.bounds(),
                                     objective_scale)
        opts.update(iteration_callback=progress, iteration_callback_step=options.progress_every)
    return ca.nlpsol("hyde_ipopt", "ipopt", nlp, opts), progress


def _slsqp_solver(nlp, options: SolverOptions, objective_scale: float, tolerance: float, constraints: ConstraintSet):
    def progress(iteration, objective, violation):
        print(f"    SLSQP iteration {iteration}: objective {objective * objective_scale:.6g}, largest violation "
              f"{violation:.2e}", flush=True)

    every = options.progress_every if not options.verbose else 1
    return slsqp.ElasticSLSQP(nlp, options.max_iterations, options.max_wall_time_s, tolerance * 0.1,
                              progress=progress if every > 0 else None, progress_every=every,
                              sampled_blocks=constraints.record_blocks() if options.row_exchange else ())


def _solve_with(solver, nlp, variables: VariableSet, objective: ca.MX, constraints: ConstraintSet, initial: dict[str, float],
                options: SolverOptions, feasibility_tolerance: float, objective_scale: float) -> SolveOutcome:
    lbx, ubx = variables.bounds_scaled()
    lbg, ubg = constraints.bounds()
    x0 = variables.scale(initial)
    args = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    sol, stats, wall = _run(solver, args, options, lambda: ca.Function("at_start", [nlp["x"]], [nlp["f"], nlp["g"]])(x0))
    if options.verbose:
        print({k: round(v, 3) for k, v in stats.items() if k.startswith("t_wall")})
    status = str(stats.get("return_status", "unknown"))
    # a solver may end a hair outside a bound (bound_relax_factor); a stored design must be inside
    y = np.clip(np.asarray(sol["x"]).ravel(), lbx, ubx)
    f_val = float(np.asarray(sol["f"]).ravel()[0])
    g_val = np.asarray(sol["g"]).ravel()
    lam = np.asarray(sol["lam_g"]).ravel() * objective_scale
    lam_x = np.asarray(sol["lam_x"]).ravel() * objective_scale
    reports = _constraint_reports(constraints, g_val, lam, feasibility_tolerance)
    at_bounds = [v.name for v, yi, lo, hi in zip(variables.variables, y, lbx, ubx)
                 if min(abs(yi - lo), abs(hi - yi)) <= 1e-6 * max(1.0, abs(yi))]
    # CasADi's multipliers satisfy grad f + J' lam = 0, so d f* / d (active bound) = -lam;
    # bounds act on the scaled variable, so per SI unit divide by the nominal
    bound_mult = {v.name: float(-lam_x[i] / v.nominal) for i, v in enumerate(variables.variables) if v.name in at_bounds}
    success = status in SUCCESS_STATUSES and not any(r.violated for r in reports)
    diagnosis = ""
    if status == "Invalid_Number_Detected" or not (np.isfinite(f_val) and np.all(np.isfinite(g_val))):
        diagnosis = diagnose_solve(variables, constraints, objective, x0, y, status)
    if status == KILLED_STATUS:
        diagnosis = (f"The solver overran max_wall_time_s = {options.max_wall_time_s:g} s inside one step (its own limit is "
                     f"checked between iterations) and was stopped at {wall:.0f} s; the design reported is the "
                     f"starting point, not an optimum")
    return SolveOutcome(status, success, int(stats.get("iter_count", -1)), wall, variables.unscale(y),
                        f_val * objective_scale, reports, at_bounds, bound_mult, diagnosis=diagnosis,
                        solver_stats=[stats])


class IterationProgress(ca.Callback):
    """Ipopt's iteration callback: one line every ``every`` iterations with the objective (in its
    own unit) and the largest violation of the constraint bounds (scaled rows)."""

    def __init__(self, n_x: int, n_g: int, every: int, bounds, objective_scale: float = 1.0):
        ca.Callback.__init__(self)
        self.n_x, self.n_g, self.every, self.iteration = n_x, n_g, every, 0
        self.objective_scale = objective_scale
        self.lower, self.upper = (np.asarray(b, dtype=float).ravel() for b in bounds)
        self.construct("hyde_progress", {})

    def get_n_in(self):
        """Ipopt passes every nlpsol output."""
        return ca.nlpsol_n_out()

    def get_n_out(self):
        """One flag; 0 lets Ipopt go on."""
        return 1

    def get_name_in(self, i):
        """The nlpsol output names (x, f, g, lam_x, lam_g, lam_p)."""
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        """The flag's name."""
        return "ret"

    def get_sparsity_in(self, i):
        """Dense x, g and their multipliers, a scalar f, nothing for the parameters."""
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.n_x)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.n_g)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        """Print the line, flushed (Ipopt may run in a forked child); never stops the solve."""
        g = np.asarray(arg[2], dtype=float).ravel()
        violation = float(np.max(np.concatenate([[0.0], self.lower - g, g - self.upper])))
        print(f"    Ipopt iteration {self.iteration}: objective {float(arg[1]) * self.objective_scale:.6g}, largest violation "
              f"{violation:.2e}", flush=True)
        self.iteration += self.every
        return [0]


def _run(solver, args, options: SolverOptions, at_start):
    """(solution, stats, wall time) of one solver call, in a child process killed at the hard
    limit.  A killed run reports the starting point, evaluated here, with ``KILLED_STATUS``."""
    limit = options.hard_limit_s()
    start = time.perf_counter()
    if limit is None:
        sol = solver(**args)
        return sol, solver.stats(), time.perf_counter() - start

    def in_child():
        out = solver(**args)
        return {k: np.asarray(v) for k, v in out.items()}, _plain(solver.stats())

    run = call_with_hard_limit(in_child, limit)
    if not run.killed:
        sol, stats = run.value
        return sol, stats, run.wall_time_s
    f0, g0 = at_start()
    g0 = np.asarray(g0).ravel()
    sol = {"x": np.asarray(args["x0"]), "f": float(f0), "g": g0, "lam_g": np.zeros(len(g0)),
           "lam_x": np.zeros(len(np.ravel(args["x0"])))}
    stats = {"return_status": KILLED_STATUS, "iter_count": 0, "success": False, "t_wall_total": run.wall_time_s}
    return sol, stats, run.wall_time_s


def _plain(value):
    """The solver's statistics as plain Python values, so they cross the process boundary."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)


def _constraint_reports(constraints: ConstraintSet, g_val, lam, tol) -> list[ConstraintReport]:
    out = []
    for group, sl in constraints.slices():
        g = g_val[sl] * group.scale
        lo, hi = group.lower, group.upper
        margin = np.minimum(np.where(np.isfinite(lo), g - lo, np.inf), np.where(np.isfinite(hi), hi - g, np.inf))
        k = int(np.argmin(margin))
        mult = -lam[sl] / group.scale  # d f* / d bound (see lam_x above)
        scaled_margin = margin[k] / group.scale
        binding = bool(scaled_margin <= 1e-4 and np.max(np.abs(mult)) > 1e-9)
        out.append(ConstraintReport(group.name, group.unit, float(margin[k]), group.labels[k], binding,
                                    float(mult[int(np.argmax(np.abs(mult)))]), bool(scaled_margin < -tol * 10),
                                    group.description, float(np.sum(mult))))
    return out
