"""Axes a design review reads at a glance: plain numbers, engineering spans, units on the label.

matplotlib draws a flat front, say pump power 30.26973-30.26975 kW, with the offset notation
``1e-5+3.02697e1`` and limits a few hundredths of a watt apart, so that the flattest front looks
steepest.  :func:`engineering_axis` is the one place every study figure formats an axis:

* linear axes get plain tick labels: no offset, no scientific multiplier;
* an axis whose view spans less than a meaningful engineering span (the larger of ``rel_span`` of
  the magnitude and a per-quantity minimum such as 1 kW for pump power) is widened symmetrically
  to that span, so a flat front is drawn flat; any other axis keeps its own limits;
* the label carries its unit, ``"pump power [kW]"``.

Call it after everything is drawn: the widening looks at the autoscaled view (which includes every
line, bar and reference marker) and fixes the limits.
"""
from __future__ import annotations

import math
import re

from matplotlib.ticker import ScalarFormatter

REL_SPAN = 0.01
"""Below 1 % of the values' magnitude a difference is not one a design review reads off a figure."""

RESOLUTION = {
    "kW": 1.0, "kWh per h": 1.0, "W": 10.0,
    "MPa": 0.1, "bar": 1.0,
    "L": 1.0, "L/min": 1.0, "cm^3/s": 1.0,
    "m": 0.01, "mm": 0.1,
    "deg": 0.1, "rad/s": 0.01,
    "Hz": 0.1, "s": 0.01, "ms": 1.0,
    "%": 1.0, "dB": 0.5, "V": 0.01,
}
"""The smallest span worth a whole axis, by display unit (the caller's ``min_span`` overrides it)."""

_UNIT = re.compile(r"\[([^\[\]]+)\]")


def unit_of(label: str | None) -> str | None:
    """The unit in a label's last brackets: ``"installed pump power [kW] (log scale)"`` -> ``"kW"``."""
    found = _UNIT.findall(label or "")
    return found[-1] if found else None


def with_unit(label: str, unit: str | None) -> str:
    """``label [unit]`` unless the label names that unit already."""
    if not unit or unit_of(label) == unit:
        return label
    return f"{label} [{unit}]"


def engineering_axis(ax, which: str = "y", *, label: str | None = None, unit: str | None = None, values=None,
                     min_span: float | None = None, rel_span: float = REL_SPAN) -> tuple[float, float]:
    """Format the ``which`` ("x" or "y") axis of ``ax`` for a design review; returns its limits.

    label : axis label; ``unit`` is appended as `` [unit]`` unless the label has it
    unit : display unit; default: the one in the label's brackets.  Picks the default ``min_span``
    values : data the axis must show (default: what is drawn, i.e. the autoscaled view)
    min_span : smallest span the axis may have in display units (default ``RESOLUTION[unit]``, else 0)
    rel_span : smallest span as a fraction of the largest |value| shown

    Log and categorical axes keep their formatter and limits; only the label is set.
    """
    if which not in ("x", "y"):
        raise ValueError(f"which = {which!r} must be 'x' or 'y'")
    axis = ax.xaxis if which == "x" else ax.yaxis
    get_lim, set_lim = (ax.get_xlim, ax.set_xlim) if which == "x" else (ax.get_ylim, ax.set_ylim)
    unit = unit or unit_of(label)
    if label is not None:
        (ax.set_xlabel if which == "x" else ax.set_ylabel)(with_unit(label, unit))
    if axis.get_scale() != "linear":
        return get_lim()
    formatter = axis.get_major_formatter()
    if not isinstance(formatter, ScalarFormatter):  # named categories, bars with their own tick labels
        return get_lim()
    formatter.set_useOffset(False)
    formatter.set_scientific(False)
    first, last = get_lim()
    lo, hi = min(first, last), max(first, last)
    shown = [float(v) for v in (() if values is None else values) if v is not None and math.isfinite(float(v))]
    if shown:
        lo, hi = min(lo, *shown), max(hi, *shown)
    floor = RESOLUTION.get(unit, 0.0) if min_span is None else float(min_span)
    target = max(floor, rel_span * max(abs(lo), abs(hi)))
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= target:
        return first, last
    centre = 0.5 * (lo + hi)
    lo, hi = centre - 0.5 * target, centre + 0.5 * target
    limits = (hi, lo) if last < first else (lo, hi)  # an inverted axis stays inverted
    set_lim(*limits)
    return limits
