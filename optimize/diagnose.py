"""Where an NLP stops being finite, said in engineering terms.

Ipopt's ``Invalid_Number_Detected`` names no constraint, and CasADi's warning names a row
index ("NaN detected for output g, at (row 812, col 0)").  :func:`nonfinite_report` evaluates
the objective and every :class:`~design.contract.constraints.ConstraintGroup` separately, with
CasADi Functions of the scaled decision vector, and names what is NaN or Inf by its group,
its row label (``t = 3.20 s``, a plant and frequency, ...) and the decision values in SI
units.  When every value is finite it looks at the first derivatives, which is where a
``sqrt`` or ``log`` at the edge of its domain usually hides (a finite value, an infinite
slope).

The report is meant for a person: short lines, one finding per line, ``""`` when there is
nothing to report.
"""
from __future__ import annotations

import re

import casadi as ca
import numpy as np

from design.contract.constraints import ConstraintSet
from design.contract.variables import VariableSet

__all__ = ["diagnose", "diagnose_solve", "nonfinite_report"]


def _kind(value: float) -> str:
    if np.isnan(value):
        return "NaN"
    return "+Inf" if value > 0 else "-Inf"


def _where(label: str, row: int) -> str:
    """``at t = 3.20 s`` for a meaningful label, ``in row 7`` for an index label."""
    return f"in row {row}" if re.fullmatch(r"\d+", label.strip()) else f"at {label}"


def _evaluate(name: str, x_sym: ca.MX, expr, x: np.ndarray) -> tuple[np.ndarray | None, str]:
    """Values of ``expr`` at ``x`` (flattened), or (None, reason) if it cannot be evaluated."""
    try:
        fn = ca.Function(name, [x_sym], [ca.MX(expr)])
        return np.asarray(fn(ca.DM(x)), dtype=float).ravel(order="F"), ""
    except RuntimeError as exc:  # e.g. free symbols, an evaluation error
        return None, " ".join(str(exc).split())[:200]


def _depends_on(expr, row: int, variables: VariableSet) -> list[str]:
    try:
        flags = ca.which_depends(ca.vec(ca.MX(expr))[row], variables.scaled, 1, False)
    except RuntimeError:
        return []
    return [n for n, f in zip(variables.names, flags) if f]


def _decision_values(variables: VariableSet, x: np.ndarray) -> str:
    values = variables.unscale(x)
    parts = []
    for v in variables.variables:
        value = values[v.name]
        note = ""
        if not np.isfinite(value):
            note = " (not finite)"
        elif value < v.lower or value > v.upper:
            note = f" (outside its bounds {v.lower:.6g} to {v.upper:.6g})"
        parts.append(f"{v.name} = {value:.6g}{note}")
    return "decision values: " + ", ".join(parts)


def _row_finding(what: str, values: np.ndarray, labels: list[str], bad: np.ndarray, depends: list[str]) -> str:
    """E.g. ``constraint 'x' is NaN at t = 0.00 s, and in 12 more of its 751 rows (all NaN), the
    last at t = 1.20 s; it depends on bore_m, supply_pressure_pa``."""
    rows = np.flatnonzero(bad)
    first = int(rows[0])
    line = f"{what} is {_kind(values[first])} {_where(labels[first], first)}"
    if len(rows) > 1:
        counts = {}
        for r in rows:
            counts[_kind(values[r])] = counts.get(_kind(values[r]), 0) + 1
        kinds = f"all {next(iter(counts))}" if len(counts) == 1 else ", ".join(f"{n} {k}" for k, n in counts.items())
        last = int(rows[-1])
        line += f", and in {len(rows) - 1} more of its {len(values)} rows ({kinds}), the last {_where(labels[last], last)}"
    if depends:
        line += f"; it depends on {', '.join(depends)}"
    return line


def _value_findings(variables: VariableSet, constraints: ConstraintSet, objective, x: np.ndarray) -> list[str]:
    out = []
    f, why = _evaluate("diagnose_objective", variables.scaled, objective, x)
    if f is None:
        out.append(f"objective could not be evaluated: {why}")
    elif not np.all(np.isfinite(f)):
        out.append(f"objective is {_kind(f[~np.isfinite(f)][0])}")
    for group in constraints.groups:
        g, why = _evaluate("diagnose_constraint", variables.scaled, group.expr, x)
        if g is None:
            out.append(f"constraint '{group.name}' could not be evaluated: {why}")
            continue
        bad = ~np.isfinite(g)
        if bad.any():
            depends = _depends_on(group.expr, int(np.flatnonzero(bad)[0]), variables)
            out.append(_row_finding(f"constraint '{group.name}'", g, group.labels, bad, depends))
    return out


def _derivative_findings(variables: VariableSet, constraints: ConstraintSet, objective, x: np.ndarray) -> list[str]:
    """Non-finite entries of the objective gradient and of each group's Jacobian."""
    out = []
    names = variables.names
    items = [("objective", ca.MX(objective), ["objective"])]
    items += [(f"constraint '{g.name}'", g.expr, g.labels) for g in constraints.groups]
    for what, expr, labels in items:
        try:
            jac = ca.jacobian(ca.vec(ca.MX(expr)), variables.scaled)
            fn = ca.Function("diagnose_jacobian", [variables.scaled], [jac])
            dense = np.asarray(ca.densify(fn(ca.DM(x))), dtype=float)
        except RuntimeError as exc:
            out.append(f"the derivative of {what} could not be evaluated: {' '.join(str(exc).split())[:200]}")
            continue
        bad = ~np.isfinite(dense)
        if not bad.any():
            continue
        rows, cols = np.nonzero(bad)
        r, c = int(rows[0]), int(cols[0])
        where = "" if what == "objective" else f" {_where(labels[r], r)}"
        wrt = sorted({names[int(k)] for k in cols})
        line = f"the derivative of {what}{where} with respect to {names[c]} is {_kind(dense[r, c])}"
        if len(rows) > 1:
            line += f" ({len(rows)} non-finite entries, with respect to {', '.join(wrt)})"
        out.append(line)
    return out


def nonfinite_report(variables: VariableSet, constraints: ConstraintSet, objective, x, derivatives: bool = True) -> str:
    """Name every NaN or Inf in the objective and the constraint groups at the scaled point ``x``.

    Parameters
    ----------
    variables, constraints, objective : the NLP as :func:`optimize.solve.solve` takes it
        (``objective`` unscaled; only finiteness matters here).
    x : scaled decision vector (value / nominal of each variable), as Ipopt sees it.
    derivatives : when every value is finite, also look for NaN or Inf in the objective's
        gradient and the constraints' Jacobian.

    Returns
    -------
    str
        One line per finding, then one line with the decision values in SI units, e.g.
        ``constraint 'supply pressure margin, mast 1' is NaN at t = 3.20 s; ...`` and
        ``decision values: bore_m = 0.058, ...``; ``""`` when everything is finite.
    """
    x = np.asarray(x, dtype=float).ravel()
    findings = _value_findings(variables, constraints, objective, x)
    if not findings and derivatives:
        findings = _derivative_findings(variables, constraints, objective, x)
    if not findings:
        return ""
    return "\n".join(findings + [_decision_values(variables, x)])


def diagnose(variables: VariableSet, constraints: ConstraintSet, objective, points: dict) -> str:
    """:func:`nonfinite_report` at several named points, e.g. ``{"starting point": x0, ...}``.

    Returns one block per point that has a finding (headed ``at the starting point:``), or
    ``""`` when all points are finite.
    """
    blocks = []
    for name, x in points.items():
        text = nonfinite_report(variables, constraints, objective, x)
        if text:
            blocks.append(f"at the {name}:\n" + "\n".join("  " + line for line in text.splitlines()))
    return "\n".join(blocks)


def diagnose_solve(variables: VariableSet, constraints: ConstraintSet, objective, x0, x_final, status: str) -> str:
    """The diagnosis :func:`optimize.solve.solve` stores when Ipopt met NaN or Inf.

    Looks at the starting and the final point; if both are finite in value and first
    derivative, says so, since the invalid number then came from the second derivatives or
    from a trial point Ipopt did not accept.
    """
    x0, x_final = np.asarray(x0, dtype=float).ravel(), np.asarray(x_final, dtype=float).ravel()
    if np.array_equal(x0, x_final):
        points = {"starting point (which is also the final point: Ipopt did not move)": x0}
    else:
        points = {"starting point": x0, "final point": x_final}
    text = diagnose(variables, constraints, objective, points)
    if text:
        return f"Ipopt status {status}; non-finite values or derivatives:\n{text}"
    return (f"Ipopt status {status}, but the objective, every constraint and their first derivatives are finite "
            "at the starting and at the final point: the invalid number came from the second derivatives "
            "(a limited-memory Hessian does without them) or from a trial point the line search rejected")
