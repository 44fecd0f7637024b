"""SLSQP (scipy) on a CasADi NLP, for problems with few variables and many rows.

The SMSP co-design has 17 variables and about 23,000 rows (every duty sample, every frequency
of the margin grid).  An interior-point method carries a slack and a multiplier per row and
factorises a KKT system of that size each iteration; an SQP method with a dense quasi-Newton
Hessian works in the 17 variables and meets the rows only through a least-squares subproblem
whose cost is linear in the row count, and it identifies the handful of active rows directly.
Measured on the default SMSP problem: the same optimum in 61 iterations and about 20 s against
Ipopt's 327 iterations and 154-205 s (BENCHMARKS.md, "The solve's cost").

SLSQP has no restoration phase: from an infeasible start its linearised rows can be
incompatible.  :class:`ElasticSLSQP` therefore adds one elastic variable ``t >= 0`` to every
inequality row (``c_i(x) + t >= 0``) and ``penalty * t`` to the objective, an exact penalty:
the subproblem is always feasible, and once the penalty exceeds the sum of the multipliers the
optimum has ``t = 0``.  A run that ends with ``t`` above the feasibility tolerance is solved
again from there with ten times the penalty, at most :data:`PENALTY_RAISES` times; still
positive, it is reported infeasible.  A run whose line search fails (the quasi-Newton Hessian
no longer gives a descent direction, scipy's status 8) is started again from where it stopped
with a fresh Hessian, at most :data:`LINE_SEARCH_RESTARTS` times: measured on 3 % perturbed
starts of the SMSP problem, one in ten stopped so after 37 iterations.

Exact first derivatives come from CasADi; every result is decided by iteration limits and
tolerances.  The wall-time limit only stops the run, and then the status says so.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np
from scipy.optimize import Bounds, minimize

CONVERGED = "SLSQP_Converged"
ITERATION_LIMIT = "Maximum_Iterations_Exceeded"
WALL_TIME = "Maximum_WallTime_Exceeded"
INFEASIBLE = "SLSQP_Locally_Infeasible"
INITIAL_PENALTY = 100.0  # per unit of scaled row violation, in the scaled objective's unit
PENALTY_RAISES = 2
LINE_SEARCH_FAILED = 8  # scipy's "Positive directional derivative for linesearch"
LINE_SEARCH_RESTARTS = 3
FTOL = 1e-8  # SLSQP's stopping test on the objective's change (scaled objective)


class ElasticSLSQP:
    """A callable with the interface of a ``casadi.nlpsol`` solver (``solver(x0=..., lbx=...,
    ubx=..., lbg=..., ubg=...)`` returning x, f, g, lam_g, lam_x, and ``stats()``), so that the
    same driver (``optimize.solve``) runs it or Ipopt.

    ``nlp`` is {"x", "f", "g"} (MX); ``max_iterations`` bounds SLSQP's major iterations over
    all penalty raises; ``max_wall_time_s`` stops the run (status :data:`WALL_TIME`);
    ``feasibility_tolerance`` is the largest scaled row violation (the elastic variable) of a
    solution; ``progress`` is None or a function of (iteration, scaled objective, largest
    violation) called every ``progress_every`` iterations.
    """

    def __init__(self, nlp: dict, max_iterations: int, max_wall_time_s: float, feasibility_tolerance: float = 1e-6,
                 ftol: float = FTOL, progress=None, progress_every: int = 0):
        x, f, g = nlp["x"], nlp["f"], nlp["g"]
        self._f = ca.Function("slsqp_f", [x], [f])
        self._g = ca.Function("slsqp_g", [x], [g])
        # SLSQP asks for both at each accepted point; one forward sweep shares what f and g share
        # (the SMSP tie-break's supply trajectory is the duty rows')
        self._derivatives = ca.Function("slsqp_derivatives", [x], [ca.densify(ca.jacobian(ca.vertcat(f, g), x))])
        self.n_x, self.n_g = int(x.numel()), int(g.numel())
        self.max_iterations, self.max_wall_time_s = int(max_iterations), float(max_wall_time_s)
        self.feasibility_tolerance, self.ftol = float(feasibility_tolerance), float(ftol)
        self.progress, self.progress_every = progress, int(progress_every)
        self._stats: dict = {}

    def stats(self) -> dict:
        """Status, iterations, evaluation counts and times of the last call (Ipopt's key names)."""
        return dict(self._stats)

    def __call__(self, *, x0, lbx, ubx, lbg, ubg, **_):
        lbx, ubx, lbg, ubg = (np.asarray(a, dtype=float).ravel() for a in (lbx, ubx, lbg, ubg))
        rows = _Rows(lbg, ubg)
        counts = {f"{kind}_nlp_{key}": 0 for kind in ("n_call", "t_wall") for key in ("f", "g", "jac_g")}
        memo: dict = {}

        def timed(key, fn, y):
            start = time.perf_counter()
            out = fn(y)
            counts[f"n_call_nlp_{key}"] += 1
            counts[f"t_wall_nlp_{key}"] += time.perf_counter() - start
            return out

        def cached(key, fn, y):
            tag = (key, y.tobytes())
            if tag not in memo:
                if len(memo) > 6:
                    memo.clear()
                memo[tag] = timed(key, fn, y)
            return memo[tag]

        def objective(y):
            return float(cached("f", self._f, y))

        def derivatives(y):  # the objective's gradient over the rows' Jacobian
            return cached("jac_g", lambda v: np.asarray(self._derivatives(v), dtype=float), y)

        def gradient(y):
            return derivatives(y)[0]

        def jac_of(y):
            return derivatives(y)[1:]

        def g_of(y):
            return cached("g", lambda v: np.asarray(self._g(v), dtype=float).ravel(), y)

        n = self.n_x
        y = np.clip(np.asarray(x0, dtype=float).ravel(), lbx, ubx)
        started = time.perf_counter()
        penalty, iterations, status, message = INITIAL_PENALTY, 0, CONVERGED, ""
        multipliers = np.zeros(rows.n_inequality + rows.n_equality)
        raises = restarts = 0
        while True:
            t0 = max(0.0, -float(np.min(rows.inequality(g_of(y)), initial=0.0)))
            z0 = np.concatenate([y, [t0]])
            state = {"iterations": iterations}

            def fun(z, penalty=penalty):
                return objective(z[:n]) + penalty * z[n]

            def grad(z, penalty=penalty):
                return np.concatenate([gradient(z[:n]), [penalty]])

            def stop_on_limits(intermediate_result):
                state["iterations"] += 1
                z = intermediate_result.x
                if self.progress and self.progress_every and state["iterations"] % self.progress_every == 0:
                    violation = max(0.0, -float(np.min(rows.inequality(g_of(z[:n])), initial=0.0)))
                    self.progress(state["iterations"], objective(z[:n]), violation)
                if time.perf_counter() - started > self.max_wall_time_s:
                    state["clock"] = True
                    raise StopIteration

            constraints = [{"type": "ineq", "fun": lambda z: rows.inequality(g_of(z[:n])) + z[n],
                            "jac": lambda z: rows.elastic_jacobian(jac_of(z[:n]))}]
            if rows.n_equality:
                constraints.append({"type": "eq", "fun": lambda z: rows.equality(g_of(z[:n])),
                                    "jac": lambda z: rows.equality_jacobian(jac_of(z[:n]))})
            left = self.max_iterations - iterations
            res = minimize(fun, z0, jac=grad, method="SLSQP", callback=stop_on_limits,
                           bounds=Bounds(np.append(lbx, 0.0), np.append(ubx, np.inf)), constraints=constraints,
                           options={"maxiter": max(left, 1), "ftol": self.ftol})
            iterations = state["iterations"]
            y = np.clip(res.x[:n], lbx, ubx)
            elastic = float(res.x[n])
            message = str(res.message)
            if res.multipliers is not None and len(res.multipliers) == len(multipliers):
                # scipy orders equality rows first; ours are inequality first (_Rows.casadi_multipliers)
                mult = np.asarray(res.multipliers, dtype=float)
                multipliers = np.concatenate([mult[rows.n_equality:], mult[:rows.n_equality]]) if rows.n_equality else mult
            if state.get("clock"):
                status = WALL_TIME
                break
            if res.status == 9 or iterations >= self.max_iterations:
                status = ITERATION_LIMIT if elastic <= self.feasibility_tolerance or res.status == 9 else INFEASIBLE
                break
            if res.status == LINE_SEARCH_FAILED and restarts < LINE_SEARCH_RESTARTS and res.nit > 1:
                restarts += 1  # the quasi-Newton Hessian no longer gives a descent direction: reset it here
                continue
            if res.status != 0:
                status = f"SLSQP_Failed ({message})"
                break
            if elastic <= self.feasibility_tolerance:
                status = CONVERGED
                break
            status = INFEASIBLE
            if raises == PENALTY_RAISES:
                break
            raises += 1
            penalty *= 10.0
        g = g_of(y)
        f_val, df = objective(y), gradient(y)
        lam_g = rows.casadi_multipliers(multipliers)
        # CasADi's convention: grad f + J' lam_g + lam_x = 0
        lam_x = -(df + jac_of(y).T @ lam_g)
        lam_x[(y > lbx + 1e-9 * np.maximum(1.0, np.abs(lbx))) & (y < ubx - 1e-9 * np.maximum(1.0, np.abs(ubx)))] = 0.0
        self._stats = {"return_status": status, "iter_count": iterations, "success": status == CONVERGED,
                       "message": message, "t_wall_total": time.perf_counter() - started, "elastic_penalty": penalty,
                       **counts, "n_call_nlp_grad_f": counts["n_call_nlp_jac_g"]}
        return {"x": y, "f": f_val, "g": g, "lam_g": lam_g, "lam_x": lam_x}


class _Rows:
    """The rows lbg <= g <= ubg as SLSQP's c(x) >= 0 and c(x) = 0: g - lbg where lbg is finite,
    ubg - g where ubg is, and g - lbg = 0 where the two are equal."""

    def __init__(self, lbg: np.ndarray, ubg: np.ndarray):
        self.lbg, self.ubg = lbg, ubg
        self.eq = np.isfinite(lbg) & np.isfinite(ubg) & (lbg == ubg)
        self.lo = np.isfinite(lbg) & ~self.eq
        self.hi = np.isfinite(ubg) & ~self.eq
        self.n_inequality = int(self.lo.sum() + self.hi.sum())
        self.n_equality = int(self.eq.sum())

    def inequality(self, g: np.ndarray) -> np.ndarray:
        return np.concatenate([g[self.lo] - self.lbg[self.lo], self.ubg[self.hi] - g[self.hi]])

    def elastic_jacobian(self, jac: np.ndarray) -> np.ndarray:
        """d (c(x) + t) / d (x, t) of the inequality rows."""
        rows = np.vstack([jac[self.lo], -jac[self.hi]])
        return np.hstack([rows, np.ones((rows.shape[0], 1))])

    def equality(self, g: np.ndarray) -> np.ndarray:
        return g[self.eq] - self.lbg[self.eq]

    def equality_jacobian(self, jac: np.ndarray) -> np.ndarray:
        return np.hstack([jac[self.eq], np.zeros((self.n_equality, 1))])

    def casadi_multipliers(self, mult: np.ndarray) -> np.ndarray:
        """SLSQP's multipliers (L = f - mult' c, inequality rows then equality rows) as CasADi's
        lam_g (grad f + J' lam_g = 0: negative at an active lower bound, positive at an upper)."""
        lam = np.zeros(len(self.lbg))
        k_lo, k_hi = int(self.lo.sum()), int(self.hi.sum())
        lam[self.lo] = -mult[:k_lo]
        lam[self.hi] = mult[k_lo:k_lo + k_hi]
        lam[self.eq] = -mult[k_lo + k_hi:]
        return lam
