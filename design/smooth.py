"""Operations shared by every model, written once for floats and CasADi symbols alike.

The optimiser needs smooth expressions; the verification simulates the physics "as is".
Each non-smooth operation therefore takes a ``width``: ``width > 0`` gives a smooth
approximation whose transition has that width (in the argument's unit), ``width == 0``
gives the exact, unsmoothed operation.
"""
from __future__ import annotations

import casadi as ca


def _exact(width) -> bool:
    """True for a numeric zero width (float, int, numpy scalar); symbolic widths are smooth."""
    try:
        return float(width) == 0.0
    except (TypeError, RuntimeError):
        return False


def step(z, width):
    """Heaviside step of ``z``: 1 for z > 0, 0 for z < 0 (smooth over ``width``)."""
    if _exact(width):
        return ca.if_else(z >= 0, 1.0, 0.0)
    return 0.5 * (1.0 + ca.tanh(z / width))


def positive_part(z, width):
    """max(z, 0); smooth version is the softplus with the given transition width."""
    if _exact(width):
        return ca.fmax(z, 0.0)
    return width * ca.log1p(ca.exp(-ca.fabs(z) / width)) + ca.fmax(z, 0.0)


def clip01(z, width):
    """min(max(z, 0), 1)."""
    return positive_part(z, width) - positive_part(z - 1.0, width)


def saturation(x, limit, width):
    """``x`` limited to [-limit, limit]; ``width`` is in the unit of ``x``.

    Written through ``clip01`` of (x / limit + 1) / 2, the form the SMSP spool and the cabin's
    flow command were optimised with: any other form of the same clip rounds differently, and
    that round-off moves their co-design optima (within Ipopt's tolerance).  The flexible-joint
    simulator's D/A and valve-pressure limits use it too.
    """
    return limit * (2.0 * clip01((x / limit + 1.0) / 2.0, width / (2.0 * limit)) - 1.0)


def dead_zone(x, half_width, width):
    """``x`` minus its clip to [-half_width, half_width]: zero inside the band, slope one outside."""
    return positive_part(x - half_width, width) - positive_part(-x - half_width, width)


def signed_sqrt(z, width):
    """sign(z) sqrt(|z|), the turbulent-orifice law.

    ``width`` is the laminar region: below it the flow becomes linear in the pressure drop,
    which removes the infinite slope of sqrt at zero (physically: Reynolds number drops).
    With ``width == 0`` the plain law is used.
    """
    if _exact(width):
        return ca.sign(z) * ca.sqrt(ca.fabs(z))
    return z / (z * z + width * width) ** 0.25


def smooth_max(a, b, width):
    """max(a, b)."""
    return b + positive_part(a - b, width)


def ks_max(values, sharpness):
    """Kreisselmeier-Steinhauser max of every entry of ``values``: at least the largest entry and
    at most log(number of entries) / ``sharpness`` above it (``sharpness`` in 1 / the values'
    unit); shifted by the largest entry so that exp stays finite."""
    column = ca.vec(values)
    top = ca.mmax(column)
    return top + ca.log(ca.sum1(ca.exp(sharpness * (column - top)))) / sharpness


def ks_min(values, sharpness):
    """Kreisselmeier-Steinhauser min of every entry (:func:`ks_max` of the negated values)."""
    return -ks_max(-values, sharpness)
