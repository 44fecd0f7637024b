"""Ipopt through CasADi, with a report that reads like engineering rather than indices."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from optimize.constraints import ConstraintSet
from optimize.diagnose import diagnose_solve
from optimize.variables import VariableSet

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass
class SolverOptions:
    """Limits and switches of one Ipopt run.

    Parameters
    ----------
    max_iterations : Ipopt iteration limit
    max_wall_time_s : wall-clock limit [s]; the solver never runs longer
    exact_hessian : exact second derivatives (True) or limited-memory BFGS
    tolerance : Ipopt's relative convergence tolerance
    verbose : print Ipopt's iteration log
    """

    max_iterations: int = 400
    max_wall_time_s: float = 120.0
    exact_hessian: bool = False
    tolerance: float = 1e-6
    verbose: bool = False
    ipopt_options: dict = field(default_factory=dict)


@dataclass
class ConstraintReport:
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

    @property
    def violated(self) -> list[ConstraintReport]:
        """Constraints violated beyond the solver's feasibility tolerance."""
        return [c for c in self.constraints if c.violated]


def solve(variables: VariableSet, objective: ca.MX, constraints: ConstraintSet, initial: dict[str, float],
          options: SolverOptions = SolverOptions(), feasibility_tolerance: float = 1e-5,
          objective_scale: float = 1.0) -> SolveOutcome:
    """Minimise ``objective`` subject to ``constraints`` and the variables' bounds.

    Ipopt sees ``objective / objective_scale``; the outcome's objective and multipliers are
    in the objective's own unit.
    """
    g = constraints.vector()
    nlp = {"x": variables.scaled, "f": objective / objective_scale, "g": g}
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
    solver = ca.nlpsol("hyde_ipopt", "ipopt", nlp, {"ipopt": ipopt, "print_time": False})
    lbx, ubx = variables.bounds_scaled()
    lbg, ubg = constraints.bounds()
    x0 = variables.scale(initial)
    start = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    wall = time.perf_counter() - start
    stats = solver.stats()
    if options.verbose:
        print({k: round(v, 3) for k, v in stats.items() if k.startswith("t_wall")})
    status = str(stats.get("return_status", "unknown"))
    # Ipopt may end a hair outside a bound (bound_relax_factor); a stored design must be inside
    y = np.clip(np.asarray(sol["x"]).ravel(), lbx, ubx)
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
    if status == "Invalid_Number_Detected" or not (np.isfinite(float(sol["f"])) and np.all(np.isfinite(g_val))):
        diagnosis = diagnose_solve(variables, constraints, objective, x0, y, status)
    return SolveOutcome(status, success, int(stats.get("iter_count", -1)), wall, variables.unscale(y),
                        float(sol["f"]) * objective_scale, reports, at_bounds, bound_mult, diagnosis=diagnosis)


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
