"""Properties of the physics written once (issue 13, item 2) and shared by every model.

Each function is checked on plain floats and, where a model uses it symbolically, through
CasADi SX (the path the optimiser's derivatives take): the SX graph is built, turned into a
Function and evaluated at the same numbers, which must agree with the float result.
"""
import math

import casadi as ca
import numpy as np
import pytest

from design.smooth import dead_zone


def via_sx(fn, *args):
    """``fn(*args)`` computed through CasADi SX symbols (one per argument) [float]."""
    symbols = [ca.SX.sym(f"a{i}") for i in range(len(args))]
    return float(ca.Function("f", symbols, [fn(*symbols)])(*args))


def slope_sx(fn, x, *rest):
    """d fn / d(first argument) at ``x`` from CasADi's exact derivative of the SX graph."""
    symbols = [ca.SX.sym(f"a{i}") for i in range(1 + len(rest))]
    expr = fn(*symbols)
    return float(ca.Function("df", symbols, [ca.jacobian(expr, symbols[0])])(x, *rest))


XS = (-7.5, -3.0, -2.0 - 1e-9, -1.0, -1e-12, 0.0, 1e-12, 0.5, 2.0, 2.0 + 1e-9, 3.0, 1e6)


# --- dead zone (the cabin valve's low-flow band, the vane motor's breakaway) ------------------
@pytest.mark.parametrize("x", XS)
@pytest.mark.parametrize("path", ["float", "sx"])
def test_dead_zone_is_zero_inside_the_band_and_shifts_by_it_outside(x, path):
    half = 2.0
    value = float(dead_zone(x, half, 0.0)) if path == "float" else via_sx(lambda a, b: dead_zone(a, b, 0.0), x, half)
    expected = 0.0 if abs(x) <= half else x - math.copysign(half, x)
    assert value == pytest.approx(expected, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("x", [-5.0, -2.5, -1.0, 0.0, 1.5, 2.5, 40.0])
def test_dead_zone_slope_is_zero_inside_and_one_outside(x):
    assert slope_sx(lambda a: dead_zone(a, 2.0, 0.0), x) == (0.0 if abs(x) < 2.0 else 1.0)


@pytest.mark.parametrize("width", [1e-3, 0.05, 0.5])
def test_smooth_dead_zone_is_odd_and_within_its_width_of_the_exact_one(width):
    xs = np.linspace(-6.0, 6.0, 241)
    smooth = np.array([via_sx(lambda a: dead_zone(a, 2.0, width), x) for x in xs])
    exact = np.array([float(dead_zone(x, 2.0, 0.0)) for x in xs])
    np.testing.assert_allclose(smooth, -smooth[::-1], atol=1e-14)
    # each of the two softplus terms is within width ln 2 of its max(., 0)
    assert np.max(np.abs(smooth - exact)) <= 2.0 * width * math.log(2.0) * (1 + 1e-12)
    assert np.all(np.diff(smooth) >= -1e-15)  # monotone, like the exact one
