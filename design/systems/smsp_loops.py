"""Heave and pitch loops of the SMSP in the frequency domain, from the one nonlinear model.

Each plant of the family is linearised (exact Jacobian of :func:`design.systems.smsp.dynamics`),
transformed to Cartesian axes (eqs. 7-9), and reduced to transfer-function coefficients of
the normalised plant G_n = G A / K_q0 (position per velocity command).  The same functions
serve the optimiser (CasADi symbols) and the verification (numbers).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from design.control.cartesian import AxisGains, tracking_error_response
from design.linear import siso_coefficients, tf_at_jw
from design.systems.smsp import (
    Plant, SMSPParams, axis_plants, flow_gain_at, hydraulic_mode, linearization_function,
)

AXES = ("heave", "pitch")
# state scales of an axis: position, velocity, pressure [Pa], spool; see linear.siso_coefficients
_AXIS_SCALE = [1.0, 1.0, 1e7, 1.0]


def axis_coefficients(p: SMSPParams, payload_kg, heave_offset_m, branch, scheduled: bool = False):
    """{axis: (num, den, w_h, zeta_h, kq_ratio)} for one plant of the family.

    Without ``scheduled`` the input is the spool (normalised by A / K_q0) and ``kq_ratio`` is
    K_q / K_q0 of the plant (its directional flow gain over the nominal); with it the input is
    the velocity command through the valve inversion, and ``kq_ratio`` is 1.
    Works on numbers and on CasADi symbols.
    """
    a, b = linearization_function(scheduled)(ca.vertcat(*p.to_list()), payload_kg,
                                             p.mid_position_m + heave_offset_m, branch)
    if scheduled:
        norm, kq_ratio = 1.0, 1.0
    else:
        k_q0 = p.valve().nominal_flow_gain(p.supply_pressure_pa)
        norm = p.area_m2 / k_q0
        kq_ratio = flow_gain_at(p, payload_kg, branch) / k_q0
    out = {}
    for axis, (a4, b4) in axis_plants(a, b, p.mast_spacing_m).items():
        num, den = siso_coefficients(a4, b4, ca.DM([[1.0, 0.0, 0.0, 0.0]]), scale=_AXIS_SCALE)
        w_h, zeta_h = hydraulic_mode(a4)
        out[axis] = ([c * norm for c in num], den, w_h, zeta_h, kq_ratio)
    return out


def effective_damping(zeta_h, w_h, kq_ratio, gains: AxisGains):
    """Eq. 1 of seeds/000: delta_bar = delta_h + w_h K_q K_a / (2 A), with K_a = tau_a A / K_q0."""
    return zeta_h + w_h * gains.accel_feedback_s * kq_ratio / 2.0


def loop_at(num, den, gains: AxisGains, kq_ratio, omega):
    """(L, E) at j omega: loop transfer function and error per unit reference (Re, Im pairs)."""
    g_n = tf_at_jw(num, den, omega)
    error, loop = tracking_error_response(g_n, 1.0 / kq_ratio, gains, omega)
    return loop, error


# --- numeric analysis (verification, reports) ----------------------------------------------
def numeric_coefficients(p: SMSPParams, plant: Plant, scheduled: bool = False):
    """{axis: (num, den, w_h, zeta_h, kq_ratio)} of ``plant`` for design ``p``, as plain floats.

    :func:`axis_coefficients` at the plant's payload, position and land, with its oil and friction
    overrides applied; for verification and reports.
    """
    out = {}
    for axis, (num, den, w, z, r) in axis_coefficients(plant.plant_params(p), plant.payload_kg, plant.heave_offset_m,
                                                       plant.branch, scheduled).items():
        out[axis] = ([float(c) for c in num], [float(c) for c in den], float(w), float(z), float(r))
    return out


def loop_response(num, den, gains: AxisGains, kq_ratio, omega: np.ndarray):
    """Complex arrays L(j omega) and E(j omega)."""
    loop, error = loop_at(num, den, gains, kq_ratio, np.asarray(omega, dtype=float))
    return loop[0] + 1j * loop[1], error[0] + 1j * error[1]


def loop_polynomials(num, den, gains: AxisGains):
    """Numerator and denominator (highest power first) of the loop L(s), numbers.

    L = G_n (K_v w_p / (s + w_p) + tau_a s^2) = num (tau_a s^3 + tau_a w_p s^2 + K_v w_p) / (den (s + w_p)),
    the same law as :func:`design.control.cartesian.feedback_response`.
    """
    w_p, tau_a = gains.lag_pole_rad_s, gains.accel_feedback_s
    ctrl = np.array([tau_a, tau_a * w_p, 0.0, gains.velocity_gain_1_s * w_p])
    return np.trim_zeros(np.polymul(num, ctrl), "f"), np.polymul(den, [1.0, w_p])


def closed_loop_poles(num, den, gains: AxisGains):
    """Roots of 1 + L(s) = 0, the controller's lag pole included."""
    l_num, l_den = loop_polynomials(num, den, gains)
    return np.roots(np.polyadd(l_den, l_num))


def margins(loop: np.ndarray, omega: np.ndarray):
    """Gain margin [dB], phase margin [deg] and their frequencies from L on a dense grid.

    Crossings are located by linear interpolation between grid points; the smallest margin
    over all crossings is returned (inf when there is none).
    """
    mag = np.abs(loop)
    phase = np.unwrap(np.angle(loop))
    pm, w_c = np.inf, np.nan
    for k in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        t = (1.0 - mag[k]) / (mag[k + 1] - mag[k])
        ph = phase[k] + t * (phase[k + 1] - phase[k])
        value = (np.degrees(ph) + 180.0) % 360.0
        value = value if value <= 180.0 else value - 360.0
        if abs(value) < abs(pm):
            pm, w_c = value, omega[k] + t * (omega[k + 1] - omega[k])
    gm, w_180 = np.inf, np.nan
    im = loop.imag
    for k in np.nonzero(np.diff(np.sign(im)))[0]:
        t = im[k] / (im[k] - im[k + 1])
        re = loop.real[k] + t * (loop.real[k + 1] - loop.real[k])
        if re < 0:
            value = -20.0 * np.log10(-re)
            if value < gm:
                gm, w_180 = value, omega[k] + t * (omega[k + 1] - omega[k])
    return gm, pm, w_180, w_c


ANALYSIS_GRID = np.logspace(np.log10(2 * np.pi * 0.01), np.log10(2 * np.pi * 300.0), 4000)
