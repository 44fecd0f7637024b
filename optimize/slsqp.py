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
positive, it is reported infeasible.

SLSQP's line search can accept a long step off a nearly feasible point into a region where the
violation is stationary (measured on 3 % perturbed SMSP starts: feasible at iteration 15, then
26 kW to 5 kW with a violation of 8 MPa by iteration 40, the run "infeasible").  Each run
therefore keeps the iterate of least exact-penalty merit; a run that reaches a violation of
:data:`NEARLY_FEASIBLE` and then exceeds :data:`DIVERGED_VIOLATION`, or that ends in a failed
line search (scipy's status 8) or infeasible above a better iterate, is started again from that
iterate with a fresh Hessian, at most :data:`LINE_SEARCH_RESTARTS` times in all.

Rows sampled along a record (``sampled_blocks``) enter the subproblem only near their low points,
with an exchange to add any left-out row a solution violates (:class:`ElasticSLSQP`): the
subproblem's cost is linear in its rows, and of the SMSP problem's 23,151 rows it carries about
8,800, every answer checked on all of them.

Exact first derivatives come from CasADi; every result is decided by iteration limits and
tolerances.  The wall-time limit only stops the run, and then the status says so.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np
from scipy.optimize import Bounds, minimize
from threadpoolctl import threadpool_limits

CONVERGED = "SLSQP_Converged"
ITERATION_LIMIT = "Maximum_Iterations_Exceeded"
WALL_TIME = "Maximum_WallTime_Exceeded"
INFEASIBLE = "SLSQP_Locally_Infeasible"
INITIAL_PENALTY = 100.0  # per unit of scaled row violation, in the scaled objective's unit
PENALTY_RAISES = 2
LINE_SEARCH_FAILED = 8  # scipy's "Positive directional derivative for linesearch"
LINE_SEARCH_RESTARTS = 3  # fresh-Hessian restarts of one solve, for any of the reasons below
NEARLY_FEASIBLE, DIVERGED_VIOLATION = 1e-3, 0.1  # scaled row violations: the second after the first marks a diverging run
EXCHANGE_WIDTH = 2  # rows kept on each side of a record's low point (4 samples of 0.1 s: 0.4 s of the record)
FTOL = 1e-8  # SLSQP's stopping test on the objective's change (scaled objective)
# a run whose exact-penalty merit has not fallen by STALL_PROGRESS (relative) in STALL_ITERATIONS
# iterations while still infeasible is crawling at a stationary violation: stop it as infeasible
# (measured: the frigate at sea state 5, time scale 0.5, sat at a violation of 0.746 from iteration 30
# to the 400-iteration limit)
STALL_ITERATIONS, STALL_PROGRESS = 40, 1e-6


class ElasticSLSQP:
    """A callable with the interface of a ``casadi.nlpsol`` solver (``solver(x0=..., lbx=...,
    ubx=..., lbg=..., ubg=...)`` returning x, f, g, lam_g, lam_x, and ``stats()``), so that the
    same driver (``optimize.solve``) runs it or Ipopt.

    ``nlp`` is {"x", "f", "g"} (MX); ``max_iterations`` bounds SLSQP's major iterations over
    all penalty raises; ``max_wall_time_s`` stops the run (status :data:`WALL_TIME`);
    ``feasibility_tolerance`` is the largest scaled row violation (the elastic variable) of a
    solution; ``progress`` is None or a function of (iteration, scaled objective, largest
    violation) called every ``progress_every`` iterations.

    ``sampled_blocks`` are slices of g whose rows are samples along a record, in time order
    (``ConstraintGroup.along_record``).  Of those, the subproblem carries only the rows within
    :data:`EXCHANGE_WIDTH` samples of a local minimum of the row's margin at the start: the
    low points sit at the record's events, which a design change scales but hardly moves.  A
    solution that violates a row left out is solved again from there with it and the low
    points there added (an exchange); the answer is checked on every row.
    """

    def __init__(self, nlp: dict, max_iterations: int, max_wall_time_s: float, feasibility_tolerance: float = 1e-6,
                 ftol: float = FTOL, progress=None, progress_every: int = 0, sampled_blocks=()):
        x, f, g = nlp["x"], nlp["f"], nlp["g"]
        self._x = x
        # SLSQP asks for f and g at the same points; one sweep shares what they share (the SMSP
        # objective's supply trajectory is the duty rows')
        self._values = ca.Function("slsqp_values", [x], [f, g])
        self._jacobian = ca.densify(ca.jacobian(ca.vertcat(f, g), x))  # the objective's gradient over g's Jacobian
        self._derivatives: dict = {}
        self.n_x, self.n_g = int(x.numel()), int(g.numel())
        self.max_iterations, self.max_wall_time_s = int(max_iterations), float(max_wall_time_s)
        self.feasibility_tolerance, self.ftol = float(feasibility_tolerance), float(ftol)
        self.progress, self.progress_every = progress, int(progress_every)
        self.sampled_blocks = [slice(b.start, b.stop) for b in sampled_blocks]
        self._stats: dict = {}

    def stats(self) -> dict:
        """Status, iterations, evaluation counts and times of the last call (Ipopt's key names)."""
        return dict(self._stats)

    def _derivative_function(self, selected: np.ndarray) -> ca.Function:
        """[grad f; the Jacobian of the selected rows of g] as one Function (only those rows
        are copied out of CasADi: 25 ms for all 23,000 SMSP rows)."""
        key = selected.tobytes()
        if key not in self._derivatives:
            rows = [0] + [1 + int(i) for i in np.flatnonzero(selected)]
            jac = self._jacobian if len(rows) == self.n_g + 1 else self._jacobian[rows, :]
            self._derivatives[key] = ca.Function("slsqp_derivatives", [self._x], [jac])
        return self._derivatives[key]

    def __call__(self, **args):
        # scipy's subproblem sums rows with BLAS, whose threads split the sums by core count:
        # with one thread the iterates are the same on any machine and under any load
        # (measured: 60 iterations with two threads, 65 with one, both every time)
        with threadpool_limits(limits=1, user_api="blas"):
            return self._solve(**args)

    def _solve(self, *, x0, lbx, ubx, lbg, ubg, **_):
        lbx, ubx, lbg, ubg = (np.asarray(a, dtype=float).ravel() for a in (lbx, ubx, lbg, ubg))
        model = _Evaluations(self._values)
        y = np.clip(np.asarray(x0, dtype=float).ravel(), lbx, ubx)
        started = time.perf_counter()
        penalty, iterations, status, message = INITIAL_PENALTY, 0, CONVERGED, ""
        selected = near_low_points(model.g(y), lbg, ubg, self.sampled_blocks)
        raises = restarts = exchanges = 0
        sub = _Subproblem(model, self._derivative_function(selected), selected, lbg, ubg, penalty, exchanges)
        multipliers = np.zeros(sub.rows.n_inequality + sub.rows.n_equality)
        best = {"merit": np.inf, "y": y}  # the iterate of least exact-penalty merit in this run
        while True:
            res, state = self._run(sub, y, iterations, best, started, lbx, ubx, lbg, ubg,
                                   may_restart=restarts < LINE_SEARCH_RESTARTS)
            iterations = state["iterations"]
            y = np.clip(res.x[:self.n_x], lbx, ubx)
            elastic = float(res.x[self.n_x])
            message = str(res.message)
            if res.multipliers is not None and len(res.multipliers) == len(multipliers):
                multipliers = sub.rows.from_scipy_order(np.asarray(res.multipliers, dtype=float))
            if state.get("clock"):
                status = WALL_TIME
                break
            if state.get("stalled"):  # the last iterate: from the least-merit one the relaxed problem took 52 s, not 38
                status, message = INFEASIBLE, (f"no progress in {STALL_ITERATIONS} iterations at a violation of "
                                               f"{sub.violation(y):.3g}")
                break
            if state.get("diverged") and restarts < LINE_SEARCH_RESTARTS:
                restarts += 1
                y = best["y"]
                continue
            if res.status == 9 or iterations >= self.max_iterations:
                status = ITERATION_LIMIT if elastic <= self.feasibility_tolerance or res.status == 9 else INFEASIBLE
                break
            failed = res.status == LINE_SEARCH_FAILED or (res.status == 0 and elastic > self.feasibility_tolerance)
            if failed and restarts < LINE_SEARCH_RESTARTS and best["merit"] < sub.merit(y) - 1e-9 * abs(best["merit"]):
                # the line search took a long step off a better point (a feasible one, typically) and the
                # run ended where the violation is stationary: start again there with a fresh Hessian
                restarts += 1
                y = best["y"]
                continue
            if res.status == LINE_SEARCH_FAILED and restarts < LINE_SEARCH_RESTARTS and res.nit > 1:
                restarts += 1  # the quasi-Newton Hessian no longer gives a descent direction: reset it here
                continue
            if res.status != 0:
                status = f"SLSQP_Failed ({message})"
                break
            if elastic <= self.feasibility_tolerance:
                left_out = ~selected & (row_margins(model.g(y), lbg, ubg) < -self.feasibility_tolerance)
                if left_out.any():  # solve again from here with those rows and the low points here
                    exchanges += 1
                    selected = selected | left_out | near_low_points(model.g(y), lbg, ubg, self.sampled_blocks)
                    sub = _Subproblem(model, self._derivative_function(selected), selected, lbg, ubg, penalty,
                                      exchanges)
                    multipliers = np.zeros(sub.rows.n_inequality + sub.rows.n_equality)
                    best["merit"] = np.inf  # merits over other rows do not compare
                    continue
                status = CONVERGED
                break
            status = INFEASIBLE
            if raises == PENALTY_RAISES:
                break
            raises += 1
            penalty *= 10.0
            sub = _Subproblem(model, sub.derivative_function, selected, lbg, ubg, penalty, exchanges)
            best["merit"] = np.inf  # merits of another penalty do not compare
        return self._answer(sub, y, multipliers, lbx, ubx, status, iterations, message, started, penalty, exchanges)

    def _run(self, sub: "_Subproblem", y, iterations: int, best: dict, started: float, lbx, ubx, lbg, ubg,
             may_restart: bool = True):
        """One scipy SLSQP run on ``sub`` from ``y``: (its result, a state dict with the iteration
        count over all runs and the flags "diverged", "stalled" and "clock" when the callback stopped it).
        Without ``may_restart`` (the restarts are used up) a diverging run goes on: it may still
        come back, where stopping it would end the solve as failed."""
        n, state = self.n_x, {"iterations": iterations}

        def stop_on_limits(intermediate_result):
            state["iterations"] += 1
            z = intermediate_result.x
            here = np.clip(z[:n], lbx, ubx)
            violation = sub.violation(here)
            state["near"] = state.get("near") or violation <= NEARLY_FEASIBLE
            value = sub.merit(here)
            if value < state.get("progress_merit", np.inf) - STALL_PROGRESS * max(1.0, abs(value)):
                state.update(progress_merit=value, progress_at=state["iterations"])
            elif state["iterations"] - state["progress_at"] >= STALL_ITERATIONS and violation > self.feasibility_tolerance:
                state["stalled"] = True
                raise StopIteration
            if value < best["merit"]:
                best.update(merit=value, y=here)
            elif may_restart and state["near"] and violation > DIVERGED_VIOLATION:
                state["diverged"] = True  # a long step off a feasible point: start again from that point
                raise StopIteration
            if self.progress and self.progress_every and state["iterations"] % self.progress_every == 0:
                self.progress(state["iterations"], sub.model.objective(z[:n]),
                              _largest_violation(sub.model.g(z[:n]), lbg, ubg))
            if time.perf_counter() - started > self.max_wall_time_s:
                state["clock"] = True
                raise StopIteration

        rows = sub.rows
        constraints = [{"type": "ineq", "fun": lambda z: rows.inequality(sub.g(z[:n])) + z[n],
                        "jac": lambda z: rows.elastic_jacobian(sub.jacobian(z[:n]))}]
        if rows.n_equality:
            constraints.append({"type": "eq", "fun": lambda z: rows.equality(sub.g(z[:n])),
                                "jac": lambda z: rows.equality_jacobian(sub.jacobian(z[:n]))})
        res = minimize(lambda z: sub.model.objective(z[:n]) + sub.penalty * z[n], np.append(y, sub.violation(y)),
                       jac=lambda z: np.append(sub.gradient(z[:n]), sub.penalty), method="SLSQP",
                       callback=stop_on_limits, bounds=Bounds(np.append(lbx, 0.0), np.append(ubx, np.inf)),
                       constraints=constraints, options={"maxiter": max(self.max_iterations - iterations, 1),
                                                         "ftol": self.ftol})
        return res, state

    def _answer(self, sub: "_Subproblem", y, multipliers, lbx, ubx, status, iterations, message, started, penalty,
                exchanges) -> dict:
        """The nlpsol-style result at ``y`` and this call's stats."""
        g = sub.model.g(y)
        f_val, df, jac = sub.model.objective(y), sub.gradient(y), sub.jacobian(y)
        lam_g = np.zeros(self.n_g)
        lam_g[sub.selected] = sub.rows.casadi_multipliers(multipliers)
        # CasADi's convention: grad f + J' lam_g + lam_x = 0
        lam_x = -(df + jac.T @ lam_g[sub.selected])
        lam_x[(y > lbx + 1e-9 * np.maximum(1.0, np.abs(lbx))) & (y < ubx - 1e-9 * np.maximum(1.0, np.abs(ubx)))] = 0.0
        counts = sub.model.counts
        self._stats = {"return_status": status, "iter_count": iterations, "success": status == CONVERGED,
                       "message": message, "t_wall_total": time.perf_counter() - started, "elastic_penalty": penalty,
                       "rows_in_subproblem": int(sub.selected.sum()), "exchanges": exchanges,
                       **counts, "n_call_nlp_grad_f": counts["n_call_nlp_jac_g"]}
        return {"x": y, "f": f_val, "g": g, "lam_g": lam_g, "lam_x": lam_x}


class _Evaluations:
    """The model at the points SLSQP asks for: f and g from one call, the subproblem's derivatives,
    each memoised (SLSQP asks for the same point several times) and counted and timed with
    Ipopt's key names."""

    def __init__(self, values_function: ca.Function):
        self._values = values_function
        self.counts = {f"{kind}_nlp_{key}": 0 for kind in ("n_call", "t_wall") for key in ("f", "g", "jac_g")}
        self._memo: dict = {}

    def _cached(self, key: str, fn, y: np.ndarray, round_: int = 0):
        tag = (key, round_, y.tobytes())
        if tag not in self._memo:
            if len(self._memo) > 6:
                self._memo.clear()
            start = time.perf_counter()
            self._memo[tag] = fn(y)
            self.counts[f"n_call_nlp_{key}"] += 1
            self.counts[f"t_wall_nlp_{key}"] += time.perf_counter() - start
        return self._memo[tag]

    def values(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """(f, g) in one call, counted as one f and one g evaluation."""
        def evaluate(v):
            f_val, g_val = self._values(v)
            self.counts["n_call_nlp_f"] += 1
            return float(f_val), np.asarray(g_val, dtype=float).ravel()
        return self._cached("g", evaluate, y)

    def objective(self, y: np.ndarray) -> float:
        return self.values(y)[0]

    def g(self, y: np.ndarray) -> np.ndarray:
        return self.values(y)[1]

    def derivatives(self, fn: ca.Function, y: np.ndarray, round_: int) -> np.ndarray:
        """fn(y) as an array, memoised per ``round_`` (an exchange changes fn's rows)."""
        return self._cached("jac_g", lambda v: np.asarray(fn(v), dtype=float), y, round_)


class _Subproblem:
    """The rows one SLSQP run carries (``selected`` of g) and the exact penalty on them."""

    def __init__(self, model: _Evaluations, derivative_function: ca.Function, selected: np.ndarray,
                 lbg: np.ndarray, ubg: np.ndarray, penalty: float, round_: int):
        self.model, self.derivative_function, self.selected = model, derivative_function, selected
        self.rows = _Rows(lbg[selected], ubg[selected])
        self.penalty, self.round_ = penalty, round_

    def gradient(self, y: np.ndarray) -> np.ndarray:
        return self.model.derivatives(self.derivative_function, y, self.round_)[0]

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        return self.model.derivatives(self.derivative_function, y, self.round_)[1:]

    def g(self, y: np.ndarray) -> np.ndarray:
        return self.model.g(y)[self.selected]

    def violation(self, y: np.ndarray) -> float:
        return max(0.0, -float(np.min(self.rows.inequality(self.g(y)), initial=0.0)))

    def merit(self, y: np.ndarray) -> float:
        """The exact penalty function the elastic row makes."""
        return self.model.objective(y) + self.penalty * self.violation(y)


def row_margins(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> np.ndarray:
    """Each row's distance to its nearer finite bound (negative when violated; inf when free)."""
    with np.errstate(invalid="ignore"):
        return np.minimum(np.where(np.isfinite(lbg), g - lbg, np.inf), np.where(np.isfinite(ubg), ubg - g, np.inf))


def _largest_violation(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    return max(0.0, -float(np.min(row_margins(g, lbg, ubg), initial=0.0)))


def near_low_points(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, blocks, width: int | None = None) -> np.ndarray:
    """Mask of the rows of g that SLSQP's subproblem carries: every row outside ``blocks``, and
    in each block the rows within ``width`` (:data:`EXCHANGE_WIDTH`) rows of a local minimum of
    the margin along the block (a plateau counts once, at its last row)."""
    width = EXCHANGE_WIDTH if width is None else int(width)
    margins = row_margins(g, lbg, ubg)
    keep = np.ones(len(g), dtype=bool)
    for block in blocks:
        m = margins[block]
        near = np.zeros(len(m), dtype=bool)
        finite = np.isfinite(m)
        if finite.any():
            left, right = np.append(np.inf, m[:-1]), np.append(m[1:], np.inf)
            minima = np.flatnonzero(finite & (m <= left) & (m < right))
            for k in range(-width, width + 1):
                near[np.clip(minima + k, 0, len(m) - 1)] = True
        keep[block] = near & finite
    return keep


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

    def from_scipy_order(self, mult: np.ndarray) -> np.ndarray:
        """scipy's multipliers (equality rows first) in this class's order (inequality first)."""
        return np.concatenate([mult[self.n_equality:], mult[:self.n_equality]]) if self.n_equality else mult

    def casadi_multipliers(self, mult: np.ndarray) -> np.ndarray:
        """SLSQP's multipliers (L = f - mult' c, inequality rows then equality rows) as CasADi's
        lam_g (grad f + J' lam_g = 0: negative at an active lower bound, positive at an upper)."""
        lam = np.zeros(len(self.lbg))
        k_lo, k_hi = int(self.lo.sum()), int(self.hi.sum())
        lam[self.lo] = -mult[:k_lo]
        lam[self.hi] = mult[k_lo:k_lo + k_hi]
        lam[self.eq] = -mult[k_lo + k_hi:]
        return lam
