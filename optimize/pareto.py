"""Pareto fronts by epsilon-constraint continuation.

A front is one objective minimised while a second quantity (the epsilon) is held at a
sequence of values; each point is a full co-design solve, warm-started from the previous
point's optimum, so the sequence is one chain of dependent solves.  The Lagrange multiplier
of the epsilon bound at each optimum is the front's local slope, d objective / d epsilon,
in engineering units (kW of pump per litre of accumulator, per mm of tolerance, ...).

This module knows nothing about a particular system: it holds the fronts' description and the
bookkeeping (chains, dominance); a study supplies the point evaluation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Front:
    """One epsilon-constraint front.

    Parameters
    ----------
    name : key of the front (letters, digits, '_' and '-'), used in point keys and file names
    title : what the front shows, for figures
    epsilon : name of the held quantity, with its display unit in the name (e.g. ``max_accumulator_volume_l``)
    epsilon_label, objective_label : axis labels with units
    values : the epsilon values
    objective : which objective the points minimise (the system's own objective names)
    slope_unit : unit of d objective / d epsilon
    y_column : the row column the front plots and ranks (default: the objective; a front whose
        objective carries a tie-break names the quantity itself)
    anchor : where continuation starts (default: the first value), usually the value of the
        nominal requirements whose optimum is known to converge from a cold start; one chain walks
        from it to the smaller values, one to the larger, each point warm-started from its neighbour
    end_objective : optional objective that minimises the epsilon quantity itself, without its
        bound: its optimum (a local one) is where the front ends (the smallest epsilon a design meets the
        requirements with); values below it have no design, and a study reports them as beyond
        the front's end rather than as failed points
    """

    name: str
    title: str
    epsilon: str
    epsilon_label: str
    objective_label: str
    values: tuple[float, ...]
    objective: str
    slope_unit: str
    anchor: float | None = None
    y_column: str = "objective"
    end_objective: str | None = None

    def __post_init__(self):
        if not self.name or not all(ch.isalnum() or ch in "_-" for ch in self.name):
            raise ValueError(f"front name = {self.name!r}: use letters, digits, '_' and '-' only")
        if len(self.values) < 1:
            raise ValueError(f"front {self.name}: values must hold at least one epsilon")
        if any(not math.isfinite(v) for v in self.values):
            raise ValueError(f"front {self.name}: values must be finite numbers, got {self.values}")

        if self.anchor is not None and self.anchor not in self.values:
            raise ValueError(f"front {self.name}: anchor = {self.anchor:g} must be one of the values {self.values}")

    def sequence(self) -> list[tuple[float, str]]:
        """The continuation as one chain of (epsilon, start): the anchor ("cold"), then the values
        below it walking away from it ("previous": warm-started from the neighbour just solved),
        then the values above it, the first of them warm-started from the anchor's optimum
        ("anchor") and the rest from their neighbour."""
        anchor = self.values[0] if self.anchor is None else self.anchor
        below = sorted((v for v in self.values if v < anchor), reverse=True)
        above = sorted(v for v in self.values if v > anchor)
        out = [(anchor, "cold")] + [(v, "previous") for v in below]
        return out + [(v, "anchor" if i == 0 and below else "previous") for i, v in enumerate(above)]

    def point_key(self, index: int, value: float) -> str:
        """Key of the front's point ``index`` at epsilon ``value``: ``<name>-<index>-<epsilon>=<value>``."""
        return f"{self.name}-{index:02d}-{self.epsilon}={value:g}"

    def end_key(self) -> str:
        """Key of the solve that finds the front's end (``end_objective``)."""
        return f"{self.name}-end-least-{self.epsilon}"


def beyond_end(epsilons, acceptable, end: float | None, rel_tol: float = 1e-6) -> list[bool]:
    """For each point of a front, whether its epsilon lies below the front's end (the least
    epsilon Ipopt finds a design meeting the requirements with) and it has no acceptable design:
    such a point is reported as beyond the end rather than as a failure of the solver."""
    if end is None or not math.isfinite(end):
        return [False] * len(epsilons)
    return [not ok and math.isfinite(e) and e < end * (1.0 - rel_tol) for e, ok in zip(epsilons, acceptable)]


def dominated(xs, ys, ok) -> list[bool]:
    """For each point, whether another acceptable point is no worse in both x and y (both
    minimised) and strictly better in one.  Points that are not acceptable (``ok`` false:
    failed solve or failed verification) are never dominating and are reported as not
    dominated; a study marks them as failed instead."""
    out = []
    for i, (xi, yi) in enumerate(zip(xs, ys)):
        flag = False
        if ok[i]:
            for j, (xj, yj) in enumerate(zip(xs, ys)):
                if j != i and ok[j] and xj <= xi and yj <= yi and (xj < xi or yj < yi):
                    flag = True
                    break
        out.append(flag)
    return out
