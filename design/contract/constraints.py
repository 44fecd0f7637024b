"""Named constraint groups: each NLP row keeps an engineering name and unit."""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np


@dataclass
class ConstraintGroup:
    """A vector of constraints ``lower <= expr <= upper`` sharing one meaning.

    ``expr`` is scaled to order one by ``scale`` (the NLP sees expr / scale); ``labels``
    name each row (e.g. the plant and frequency); ``unit`` is the unit of ``expr * 1``.
    """

    name: str
    expr: ca.MX
    lower: np.ndarray
    upper: np.ndarray
    unit: str
    scale: float = 1.0
    labels: list[str] = field(default_factory=list)
    description: str = ""
    along_record: bool = False
    """One row per sample of a motion record, in time order.  The margin's low points sit at the
    record's events, which a design change scales but hardly moves, so SLSQP's subproblem may
    carry only the rows near them (optimize.slsqp, ``sampled_blocks``)."""
    checked_by: tuple = ()
    """The requirements (``Check.requirement`` of a static or record check, matched as a prefix)
    that re-verify this group's assumption in the nonlinear closed loop.  Every group of a
    contract system must name at least one (optimize.system_run checks it before any solve)."""

    @property
    def size(self) -> int:
        """Number of rows."""
        return int(self.expr.numel())


class ConstraintSet:
    """The NLP's constraints as named groups, in the order they were added."""

    def __init__(self):
        self.groups: list[ConstraintGroup] = []

    def add(self, name, expr, lower=-np.inf, upper=np.inf, unit="", scale=1.0, labels=None, description="",
            along_record=False, checked_by=()):
        """Append group ``name``: ``lower <= expr <= upper`` in ``unit``, seen by the NLP as expr / ``scale``.

        Bounds broadcast to every row; ``labels`` (default: row numbers) must name each row;
        ``along_record``: one row per record sample, in time order; ``checked_by``: the
        requirement(s) of the checks that re-verify the group (:class:`ConstraintGroup`).
        """
        checked_by = (checked_by,) if isinstance(checked_by, str) else tuple(checked_by)
        expr = ca.vec(ca.MX(expr)) if not isinstance(expr, ca.MX) else ca.vec(expr)
        n = int(expr.numel())
        lower = np.broadcast_to(np.asarray(lower, dtype=float), (n,)).copy()
        upper = np.broadcast_to(np.asarray(upper, dtype=float), (n,)).copy()
        labels = list(labels) if labels is not None else [f"{i}" for i in range(n)]
        if len(labels) != n:
            raise ValueError(f"constraint {name}: {len(labels)} labels for {n} rows")
        self.groups.append(ConstraintGroup(name, expr, lower, upper, unit, scale, labels, description, along_record,
                                           checked_by))

    def vector(self) -> ca.MX:
        """Every group's expression divided by its scale, stacked: the NLP's g."""
        return ca.vertcat(*[g.expr / g.scale for g in self.groups])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of :meth:`vector`'s rows, scaled the same way."""
        lo = np.concatenate([g.lower / g.scale for g in self.groups])
        hi = np.concatenate([g.upper / g.scale for g in self.groups])
        return lo, hi

    def record_blocks(self) -> list[slice]:
        """The rows of each ``along_record`` group in :meth:`vector`."""
        return [sl for g, sl in self.slices() if g.along_record]

    def slices(self):
        """(group, slice of its rows in :meth:`vector`) for each group, in order."""
        start = 0
        for g in self.groups:
            yield g, slice(start, start + g.size)
            start += g.size
