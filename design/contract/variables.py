"""Decision variables with units, bounds and scales.

The NLP sees every variable divided by its nominal value, so that Ipopt works on numbers
near one whatever the unit (Pa next to seconds).  Reports convert to engineering units at
the edge, with ``display_unit`` and ``display_factor``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from design.contract.schema import snap_to_range


@dataclass(frozen=True)
class Variable:
    """One decision variable.

    Parameters
    ----------
    name : SI-suffixed name, also the key in result files
    lower, upper : bounds [SI unit of the name]
    nominal : scale [SI]; the NLP variable is value / nominal
    description : what it is, for reports
    display_unit, display_factor : engineering unit for tables (value * factor)
    """

    name: str
    lower: float
    upper: float
    nominal: float
    description: str
    display_unit: str = ""
    display_factor: float = 1.0

    def __post_init__(self):
        if not (self.lower <= self.upper):
            raise ValueError(f"{self.name}: lower bound {self.lower:g} is above upper bound {self.upper:g}")
        if self.nominal <= 0:
            raise ValueError(f"{self.name}: nominal = {self.nominal:g} must be > 0")


class VariableSet:
    """An ordered set of variables and the scaled NLP vector that carries them."""

    def __init__(self, variables: list[Variable]):
        names = [v.name for v in variables]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate variable names in {names}")
        self.variables = list(variables)
        self.scaled = ca.MX.sym("y", len(variables))

    def __len__(self):
        return len(self.variables)

    @property
    def names(self) -> list[str]:
        """Variable names in NLP order."""
        return [v.name for v in self.variables]

    def symbols(self) -> dict[str, ca.MX]:
        """Physical (unscaled) symbolic value of each variable."""
        return {v.name: self.scaled[i] * v.nominal for i, v in enumerate(self.variables)}

    def nominal(self) -> np.ndarray:
        """Each variable's nominal value [SI], in NLP order: the scaled vector is value / nominal."""
        return np.array([v.nominal for v in self.variables])

    def bounds_scaled(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of the scaled vector."""
        nom = self.nominal()
        return np.array([v.lower for v in self.variables]) / nom, np.array([v.upper for v in self.variables]) / nom

    def scale(self, values: dict[str, float]) -> np.ndarray:
        """Scaled vector from physical values, each clipped into its bounds."""
        out = []
        for v in self.variables:
            out.append(min(max(float(values[v.name]), v.lower), v.upper) / v.nominal)
        return np.array(out)

    def unscale(self, y) -> dict[str, float]:
        """{name: physical value [SI]} from a scaled vector; no clipping (unlike :meth:`scale`), but a
        value on its bound within rounding (schema.ON_BOUND) is that bound exactly: (0.95 / n) * n
        may be 0.9500000000000001, which a result file's range check would refuse."""
        y = np.asarray(y, dtype=float).ravel()
        return {v.name: snap_to_range(float(y[i] * v.nominal), v.lower, v.upper) for i, v in enumerate(self.variables)}

def narrowed(variables: list[Variable], bounds: dict) -> list[Variable]:
    """``variables`` with some bounds narrowed, ``bounds`` = {name: (lower, upper)} in SI; equal
    bounds fix a variable (epsilon fronts, catalogue re-solves).  The new bounds must lie inside
    the variable's own."""
    by_name = {v.name: v for v in variables}
    for name, (lo, hi) in bounds.items():
        if name not in by_name:
            raise ValueError(f"bounds: {name!r} is not a decision variable; choose one of: {', '.join(by_name)}")
        v = by_name[name]
        if not (v.lower <= lo <= hi <= v.upper):
            raise ValueError(f"bounds: {name} = ({lo:g}, {hi:g}) is out of range; allowed {v.lower:g} <= lower "
                             f"<= upper <= {v.upper:g}")
    return [replace(v, lower=bounds[v.name][0], upper=bounds[v.name][1]) if v.name in bounds else v for v in variables]
