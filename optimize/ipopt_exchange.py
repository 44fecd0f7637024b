"""Ipopt on the rows that matter, with the same row exchange as SLSQP's (optimize.slsqp).

The SMSP co-design has 17 variables and about 23,000 rows, most of them samples of a record far
from their bound.  An interior-point method carries a slack, a multiplier and a barrier term for
every row and factorises a KKT system of that size each iteration: on every row Ipopt needed
400 iterations and 74 s and stopped short (limited-memory Hessian, the default history of 6).
Here Ipopt sees only the rows of each record within :data:`optimize.slsqp.EXCHANGE_WIDTH`
samples of a low point of its margin at the start (about 8,800), with a quasi-Newton history
of :data:`HISTORY`; its answer is checked on every row, and one that violates a row left out is
solved again, warm, with that row and the low points there added.  Measured on the default
problem: the same optimum as SLSQP's to 5 digits in 139 iterations and about 14 s
(BENCHMARKS.md, "Current figures"); SLSQP, on the same rows, takes 58 iterations and 4 s.

Why Ipopt stays the slower here (``benchmarks/ipopt_variants.py``): near the optimum 96 rows
lie within 1e-3 of their bounds and their Jacobian has rank 11 in the 17 variables, most of
them the |T| <= 1 rows of the phase margins at the grid's lowest frequencies, where |T| tends
to 1 on every plant whatever the gains.  An active-set SQP works on a basis of them; the
interior point drives all of them to their bounds at once.  Started at SLSQP's optimum
perturbed by 1 %, SLSQP converges in 9 iterations and Ipopt does not in 400.  Of 20 variants
measured (histories, SR1, the exact Hessian, barrier strategies, correctors, scalings, SPRAL,
and a dense BFGS in the 17 variables as Ipopt's Hessian, which brings Ipopt's own work per
iteration down to SLSQP's) none takes fewer than 138 iterations.

:class:`RowExchangeIpopt` is a callable with the interface of a ``casadi.nlpsol`` solver, so that
``optimize.solve`` runs it like Ipopt itself.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from optimize.slsqp import near_low_points, row_margins

HISTORY = 20  # limited-memory BFGS pairs: 6 (Ipopt's default) does not converge in 400 iterations
MAX_EXCHANGES = 8


class RowExchangeIpopt:
    """``nlp`` is {"x", "f", "g"} (MX); ``ipopt_options`` Ipopt's options; ``sampled_blocks``
    the slices of g sampled along a record (``ConstraintSet.record_blocks``);
    ``feasibility_tolerance`` the largest row violation (scaled rows) an answer may leave on a
    row left out before it is exchanged in; ``callback`` an optional factory of Ipopt's
    iteration callback for a round's rows, ``callback(lbg, ubg)``."""

    def __init__(self, nlp: dict, ipopt_options: dict, sampled_blocks, feasibility_tolerance: float = 1e-6,
                 callback=None, callback_step: int = 1):
        x = nlp["x"]
        self._f = ca.Function("exchange_f", [x], [nlp["f"]])
        self._g = ca.Function("exchange_g", [x], [nlp["g"]])
        self.n_x, self.n_g = int(x.numel()), int(nlp["g"].numel())
        self.options = {**ipopt_options, "limited_memory_max_history": ipopt_options.get(
            "limited_memory_max_history", HISTORY)}
        self.blocks = [slice(b.start, b.stop) for b in sampled_blocks]
        self.tolerance = float(feasibility_tolerance)
        self.callback, self.callback_step = callback, int(callback_step)
        self._stats: dict = {}

    def stats(self) -> dict:
        """The last call's statistics: Ipopt's of each round summed (iterations, evaluation
        counts and times), its last status, the rows of the last round and the exchanges."""
        return dict(self._stats)

    def _solver(self, rows: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, iterations_left: int):
        x = ca.MX.sym("x", self.n_x)
        nlp = {"x": x, "f": self._f(x), "g": self._g(x)[rows.tolist()]}
        opts = {"ipopt": {**self.options, "max_iter": max(1, iterations_left)}, "print_time": False}
        keep = None
        if self.callback is not None:
            keep = self.callback(lbg[rows], ubg[rows])
            opts.update(iteration_callback=keep, iteration_callback_step=self.callback_step)
        return ca.nlpsol("hyde_ipopt_exchange", "ipopt", nlp, opts), keep

    def __call__(self, *, x0, lbx, ubx, lbg, ubg, **_):
        lbx, ubx, lbg, ubg = (np.asarray(a, dtype=float).ravel() for a in (lbx, ubx, lbg, ubg))
        started = time.perf_counter()
        x = np.asarray(x0, dtype=float).ravel()
        g = np.asarray(self._g(x), dtype=float).ravel()
        selected = near_low_points(g, lbg, ubg, self.blocks)
        totals: dict = {}
        budget = int(self.options.get("max_iter", 3000))
        exchanges = 0
        while True:
            rows = np.flatnonzero(selected)
            solver, _keep = self._solver(rows, lbg, ubg, budget - totals.get("iter_count", 0))
            sol = solver(x0=x, lbx=lbx, ubx=ubx, lbg=lbg[rows], ubg=ubg[rows])  # warm: from the last answer
            stats = solver.stats()
            for key, value in stats.items():
                if key == "iter_count" or key.startswith(("n_call_", "t_wall_", "t_proc_")):
                    totals[key] = totals.get(key, 0) + value
            status = str(stats.get("return_status"))
            x = np.asarray(sol["x"], dtype=float).ravel()
            g = np.asarray(self._g(x), dtype=float).ravel()
            left_out = ~selected & (row_margins(g, lbg, ubg) < -self.tolerance)
            if not left_out.any() or not stats.get("success") or exchanges == MAX_EXCHANGES \
                    or totals["iter_count"] >= budget:
                break
            exchanges += 1
            selected = selected | left_out | near_low_points(g, lbg, ubg, self.blocks)
        lam_g = np.zeros(self.n_g)
        lam_g[rows] = np.asarray(sol["lam_g"], dtype=float).ravel()
        self._stats = {**stats, **totals, "return_status": status, "success": bool(stats.get("success")),
                       "rows_in_subproblem": int(len(rows)), "exchanges": exchanges,
                       "t_wall_total": time.perf_counter() - started}
        return {"x": x, "f": float(self._f(x)), "g": g, "lam_g": lam_g, "lam_x": np.asarray(sol["lam_x"]).ravel()}
