"""Requirements on a single loop L(s) = N(s) / (D(s) s^k), written once: the NLP's rows and the
verification's checks.

The rows are exact CasADi expressions of the loop's coefficients (from
``design.linear.siso_coefficients`` of a system's Jacobians): Routh-Hurwitz stability of the
closed loop's characteristic polynomial s^k D + N, the sensitivity peak |S(jw)| = |1 / (1 + L)|
on a frequency grid (gain and phase margins: |S| <= 2 keeps at least 6 dB and 29 deg), and the
bandwidth, |T(jw)| = |L / (1 + L)| >= -3 dB up to the required frequency.  The checks measure the
same three on a dense grid and by the roots, with numbers.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from design.linear import cabs2, cadd, cdiv, hurwitz_minors, polyval_jw
from design.contract.checks import Check

GRID_POINTS = 96  # the |S| rows: 0.1 to 100 x the bandwidth, 1.075 apart (the check finds the peak between)
CHECK_POINTS = 3000
ONE = (1.0, 0.0)


def characteristic(num, den, integrators: int = 1) -> list:
    """Coefficients (highest power first) of s^k D(s) + N(s)."""
    poly = list(den) + [0.0] * integrators
    offset = len(poly) - len(num)
    return [c + (num[i - offset] if i >= offset else 0.0) for i, c in enumerate(poly)]


def loop_at(num, den, w, integrators: int = 1):
    """(Re, Im) of L(jw) = N(jw) / (D(jw) (jw)^k)."""
    re, im = polyval_jw(den, w)
    for _ in range(integrators):
        re, im = -im * w, re * w
    return cdiv(polyval_jw(num, w), (re, im))


def add_loop_rows(cons, num, den, *, bandwidth_rad_s: float, sensitivity_peak: float, at: str, integrators: int = 1):
    """Add to ``cons`` the loop's stability, sensitivity-peak and bandwidth rows, labelled ``at``;
    :func:`loop_checks` re-verifies them (each group's ``checked_by``)."""
    poly = characteristic(num, den, integrators)
    n = len(poly) - 1
    scaled = [poly[k] * bandwidth_rad_s ** (n - k) / (poly[0] * bandwidth_rad_s ** n) for k in range(n + 1)]
    cons.add(f"closed loop stable (Routh-Hurwitz), {at}", ca.vertcat(*scaled[1:], *hurwitz_minors(scaled)), lower=0.0,
             labels=[f"a{k}" for k in range(1, n + 1)] + [f"minor {m}" for m in range(1, n)],
             description="coefficients and Hurwitz minors of s^k D + N with s = w_b z", checked_by="closed loop stable")
    grid = bandwidth_rad_s * np.logspace(-1, 2, GRID_POINTS)
    s2 = [cabs2(cdiv(ONE, cadd(ONE, loop_at(num, den, w, integrators)))) for w in grid]
    cons.add(f"sensitivity peak, {at}", ca.vertcat(*s2), upper=sensitivity_peak ** 2,
             labels=[f"{w:.4g} rad/s" for w in grid], description="|S(jw)|^2", checked_by="sensitivity peak")
    t2 = []
    for w in (0.25, 0.5, 1.0):
        loop = loop_at(num, den, w * bandwidth_rad_s, integrators)
        t2.append(cabs2(cdiv(loop, cadd(ONE, loop))))
    cons.add(f"bandwidth, {at}", ca.vertcat(*t2), lower=0.5, labels=["w_b/4", "w_b/2", "w_b"], description="|T(jw)|^2",
             checked_by="bandwidth")


def loop_checks(num, den, *, bandwidth_hz: float, sensitivity_peak: float, at: str, integrators: int = 1) -> list:
    """The closed loop's largest root real part, its -3 dB bandwidth and its |S| peak, measured."""
    num, den = [float(c) for c in num], [float(c) for c in den]
    w = 2 * math.pi * bandwidth_hz * np.geomspace(0.01, 100.0, CHECK_POINTS)
    loop = np.polyval(num, 1j * w) / (np.polyval(den, 1j * w) * (1j * w) ** integrators)
    below = np.abs(loop / (1 + loop)) < 2 ** -0.5
    bandwidth = w[np.argmax(below)] / (2 * math.pi) if below.any() else w[-1] / (2 * math.pi)
    return [Check.at_most("closed loop stable", np.roots(characteristic(num, den, integrators)).real, 0.0, "1/s", at),
            Check.at_least("bandwidth", bandwidth, bandwidth_hz, "Hz", at, tolerance=1e-3),
            Check.at_most("sensitivity peak", np.abs(1 / (1 + loop)), sensitivity_peak, "", at, tolerance=1e-3)]
