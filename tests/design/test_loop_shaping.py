"""design/control/loop_shaping.py on the loop whose answers are known in closed form:
L(s) = K / (s (tau s + 1)), T(s) = K / (tau s^2 + s + K)."""
import math

import casadi as ca
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from design.control.loop_shaping import add_loop_rows, characteristic, loop_checks

TAU = 0.01


def closed_form(k):
    """(-3 dB bandwidth [Hz], |S| peak) of the loop, from |T|^2 = K^2 / ((K - tau w^2)^2 + w^2)."""
    w = np.geomspace(1e-2, 1e5, 2_000_001)
    t = k / np.abs(k - TAU * w ** 2 + 1j * w)
    s = np.abs((1j * w) * (TAU * 1j * w + 1) / (TAU * (1j * w) ** 2 + 1j * w + k))
    return w[np.argmax(t < 2 ** -0.5)] / (2 * math.pi), s.max()


def test_the_characteristic_polynomial_pads_the_numerator():
    assert characteristic([5.0], [TAU, 1.0]) == [TAU, 1.0, 5.0]
    assert characteristic([2.0, 3.0], [1.0, 4.0, 5.0], integrators=2) == [1.0, 4.0, 5.0, 2.0, 3.0]


@pytest.mark.parametrize("k", [20.0, 60.0, 200.0])
def test_the_checks_measure_the_closed_form_bandwidth_and_peak(k):
    bandwidth, peak = closed_form(k)
    checks = {c.requirement: c for c in loop_checks([k], [TAU, 1.0], bandwidth_hz=bandwidth, sensitivity_peak=peak,
                                                     at="here")}
    assert checks["bandwidth"].measured == pytest.approx(bandwidth, rel=5e-3)
    assert checks["sensitivity peak"].measured == pytest.approx(peak, rel=1e-3)
    assert checks["closed loop stable"].measured == pytest.approx(-1 / (2 * TAU) if k > 1 / (4 * TAU) else
                                                                   max(np.roots([TAU, 1.0, k]).real), rel=1e-9)


def test_the_rows_bind_where_the_closed_form_says():
    """The gain at which |S| <= 1.5 becomes active: the rows, evaluated at K, agree with the closed form."""
    gain = ca.MX.sym("k")
    cons = ConstraintSet()
    add_loop_rows(cons, [gain], [TAU, 1.0], bandwidth_rad_s=2 * math.pi * 5.0, sensitivity_peak=1.5, at="here")
    rows = {g.name.split(",")[0]: ca.Function("rows", [gain], [g.expr]) for g in cons.groups}
    for k in (20.0, 60.0, 200.0):
        bandwidth, peak = closed_form(k)
        assert (float(ca.mmax(rows["sensitivity peak"](k))) <= 1.5 ** 2) == (peak <= 1.5 * 0.999) or abs(peak - 1.5) < 0.02
        assert (float(ca.mmin(rows["bandwidth"](k))) >= 0.5) == (bandwidth >= 5.0)
        assert float(ca.mmin(rows["closed loop stable (Routh-Hurwitz)"](k))) > 0.0
