"""When the requirements cannot all be met: the relaxed problem, and by how much each falls short.

An infeasible co-design says little by itself: Ipopt stops at some point of least infeasibility,
and its violated rows mix causes with consequences.  The relaxed problem keeps every constraint
but the named requirement groups hard, gives each named group one slack s_g >= 0 (in the group's
own unit, the same for all its rows) and minimises sum_g w_g s_g / scale_g: the least shortfall
of each requirement the design can reach with everything else met.  Its optimum is local (Ipopt):
a shortfall it reports can be reached, a smaller one is not proven impossible, so the caller
states it as "best found".
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from design.contract.constraints import ConstraintSet
from optimize.solve import SolveOutcome, SolverOptions, solve
from design.contract.variables import Variable, VariableSet

SLACK_PREFIX = "shortfall of "
SHORTFALL_TOLERANCE = 1e-4  # a shortfall below this many of its group's scale is met (solver tolerance)


@dataclass
class Relaxation:
    """The relaxed problem's answer: each group's least shortfall [its unit] and the design there."""

    solve: SolveOutcome
    shortfalls: dict = field(default_factory=dict)  # group name -> shortfall >= 0 in the group's unit
    units: dict = field(default_factory=dict)
    scales: dict = field(default_factory=dict)  # group name -> its scale (what "short" is measured against)

    @property
    def values(self) -> dict:
        """The design at the relaxed optimum [SI], slacks left out."""
        return {k: v for k, v in self.solve.values.items() if not k.startswith(SLACK_PREFIX)}

    def lines(self) -> list[str]:
        """One line per relaxed group: met, or short by how much."""
        return [(f"{name}: met" if s <= 1e-6 * max(1.0, abs(s)) else f"{name}: short by {s:.4g} {self.units[name]}")
                for name, s in self.shortfalls.items()]


def relax(variables: VariableSet, constraints: ConstraintSet, groups: dict, initial: dict,
          options: SolverOptions = SolverOptions(), max_shortfall: dict | None = None) -> Relaxation:
    """Solve the relaxed problem of ``constraints`` with a slack on each group of ``groups``
    ({group name: weight}); every other group and every variable bound stays hard.

    ``max_shortfall`` ({group name: largest slack, in its unit}) bounds the slacks (default: 100 x
    the group's scale).  Raises ValueError naming a group that is not in ``constraints``.
    """
    names = [g.name for g in constraints.groups]
    for name in groups:
        if name not in names:
            raise ValueError(f"groups: {name!r} is not a constraint group; choose among: {', '.join(names)}")
    by_name = {g.name: g for g in constraints.groups}
    slacks = [Variable(SLACK_PREFIX + name, 0.0, (max_shortfall or {}).get(name, 100.0 * by_name[name].scale),
                       by_name[name].scale, f"shortfall of {name}", by_name[name].unit) for name in groups]
    relaxed_vars = VariableSet(list(variables.variables) + slacks)
    n = len(variables)
    y = relaxed_vars.scaled
    old_to_new = lambda expr: ca.substitute(expr, variables.scaled, y[:n])  # noqa: E731
    cons = ConstraintSet()
    for g in constraints.groups:
        expr = old_to_new(g.expr)
        if g.name in groups:
            s = y[n + list(groups).index(g.name)] * by_name[g.name].scale
            if np.any(np.isfinite(g.lower)):
                cons.add(g.name + " (relaxed, lower)", expr + s, lower=g.lower, upper=np.inf, unit=g.unit,
                         scale=g.scale, labels=g.labels, along_record=g.along_record, checked_by=g.checked_by)
            if np.any(np.isfinite(g.upper)):
                cons.add(g.name + " (relaxed, upper)", expr - s, lower=-np.inf, upper=g.upper, unit=g.unit,
                         scale=g.scale, labels=g.labels, along_record=g.along_record, checked_by=g.checked_by)
        else:
            cons.add(g.name, expr, g.lower, g.upper, g.unit, g.scale, g.labels, g.description, g.along_record,
                     g.checked_by)
    objective = sum(w * y[n + i] for i, w in enumerate(groups.values()))
    start = {**initial, **{v.name: v.upper * 0.5 for v in slacks}}
    outcome = solve(relaxed_vars, objective, cons, start, options)
    shortfalls = {name: outcome.values[SLACK_PREFIX + name] for name in groups}
    return Relaxation(outcome, shortfalls, {name: by_name[name].unit for name in groups})


def least_shortfall(problem, failed: SolveOutcome, options: SolverOptions = SolverOptions(),
                    groups: dict | None = None) -> Relaxation | None:
    """After a co-design solve that ended with violated requirement groups: the relaxed problem
    (:func:`relax`) with a slack on each of ``groups`` ({group: weight}; default every violated
    group, weighted alike), every other row hard, started from where the solve stopped and from
    the problem's ``initial_guess()``; the lesser of the two optima.  None when it converges from
    neither start (or there is nothing to relax).  ``problem`` is any co-design problem
    (``build()``, ``initial_guess()``, an optional ``solver_method``)."""
    groups = groups if groups is not None else {c.name: 1.0 for c in failed.constraints if c.violated}
    if not groups:
        return None
    variables, _, cons = problem.build()
    method = options.method or getattr(problem, "solver_method", None)
    scales = {g.name: g.scale for g in cons.groups}
    best = None
    # both starts: the relaxed problem has local optima, and where a failed solve stopped is not
    # always near the best.  On the SMSP energy front (supply held at 11-17 MPa) the second
    # start gave a lesser optimum at 3 of the 5 points (BENCHMARKS.md, "The SMSP Pareto study
    # rerun"); from Ipopt's infeasible point of the frigate / SS5 / 0.5 case at the pump, valve
    # and supply bounds the relaxed problem did not converge at all.
    for start in (failed.values, problem.initial_guess()):
        relaxation = relax(variables, cons, groups, start, replace(options, method=method))
        if relaxation.solve.success and (best is None or relaxation.solve.objective < best.solve.objective):
            best = relaxation
        if best is not None and not unmet(best, scales):
            break
    if best is not None:
        best.scales = scales
    return best


def unmet(relaxation: Relaxation, scales: dict | None = None) -> dict:
    """{group: shortfall [its unit]} of the groups the relaxed optimum leaves short (beyond
    SHORTFALL_TOLERANCE of the group's scale)."""
    scales = scales or relaxation.scales
    return {name: value for name, value in relaxation.shortfalls.items() if value > SHORTFALL_TOLERANCE * scales[name]}


def shortfall_verdict(problem, failed: SolveOutcome, options: SolverOptions = SolverOptions()) -> str | None:
    """:func:`least_shortfall` in words: "cannot be met (...): <group> short by <value> <unit>; ..."
    when the relaxed optimum has a shortfall, "" when it meets every group (the solve failed, not
    the requirements), None when it does not converge from either start (or nothing was violated)."""
    best = least_shortfall(problem, failed, options)
    if best is None:
        return None
    short = _short(best, best.scales)
    if not short:
        return ""
    return "cannot be met (the least shortfall found by the relaxed problem, a local optimum): " + "; ".join(short)


def _short(relaxation: Relaxation, scales: dict) -> list[str]:
    """"<group> short by <value> <unit>" for each group the relaxed optimum leaves short."""
    return [f"{name} short by {value:.4g} {relaxation.units[name]}" for name, value in unmet(relaxation, scales).items()]
