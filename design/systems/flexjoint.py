"""Function generator of the hydraulic flexible-joint robot simulator (seeds/001, chapter 2).

A single rigid link of inertia I is driven through a flexible joint (torsional spring K and
damper D in parallel) by a motor of inertia J; the motor torque u is the input, gravity is
absent (horizontal plane), eqs. 2.1-2.3.  Its link acceleration, for a torque pulse, is the
"function generator" signal that the hydraulic simulator (:mod:`design.systems.flexjoint_sim`)
has to reproduce.

One nonlinear-form model, :func:`dynamics`, serves everything: the transfer function of
eqs. 2.12-2.15 is obtained from its exact Jacobian (:func:`acceleration_coefficients`), and the
verification integrates it.  The closed-form pulse response (eqs. 2.16-2.29) is kept as the
independent check the thesis gives.

Reading of the garbled text: eq. 2.29 is read as alpha(t) = f(t) u(t) - f(t - h) u(t - h) with
f(t) = 300 - 300 e^(-6.325 t) (cos 62.93 t - 0.1 sin 62.93 t) and h = 0.003 s, i.e. the same
bracket for both steps (the PDF drops the exponential's bracket in the second term).  The
thesis rounds the sine coefficient sigma / omega_d = 0.1005 to 0.1; hyde keeps the exact value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from design.linear import rest_linearization, siso_coefficients
from design.vector_form import VectorForm

STATE_NAMES = ("link_angle_rad", "motor_angle_rad", "link_rate_rad_s", "motor_rate_rad_s")
N_STATES = len(STATE_NAMES)


# --- parameter checks shared by the flexible-joint modules -------------------------------------
def numeric_or_none(value):
    """float(value) for a number or a constant CasADi expression, None for a symbol."""
    if isinstance(value, (ca.SX, ca.MX)) and not value.is_constant():
        return None
    try:
        return float(value)
    except (TypeError, RuntimeError, ValueError):
        return None


def check_range(owner: str, name: str, value, low=None, high=None, low_inclusive=False):
    """Raise ValueError naming the field, its value and the allowed range; symbols pass."""
    x = numeric_or_none(value)
    if x is None:
        return
    below = low is not None and (x < low or (x == low and not low_inclusive))
    above = high is not None and x > high
    if math.isnan(x) or below or above:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        bracket = "[" if low_inclusive else "("
        raise ValueError(f"{owner}.{name} = {value!r} is outside the allowed range {bracket}{lo}, {hi}]")


# --- the single-link flexible-joint manipulator ------------------------------------------------
@dataclass(frozen=True)
class FlexJointParams(VectorForm):
    """Single rigid link with one flexible joint, in SI units (seeds/001 Table 2.1, from [9]).

    The thesis writes inertias in N m s^2 / rad, the same as kg m^2.
    """

    link_inertia_kg_m2: float = 5.0
    motor_inertia_kg_m2: float = 5.0
    joint_stiffness_nm_rad: float = 1.0e4
    joint_damping_nms_rad: float = 31.63

    def __post_init__(self):
        for name in self.names():
            undamped_ok = name == "joint_damping_nms_rad"
            check_range("FlexJointParams", name, getattr(self, name), low=0.0, low_inclusive=undamped_ok)

    @classmethod
    def from_frequency(cls, natural_frequency_hz, damping_ratio, link_inertia_kg_m2=5.0,
                       motor_inertia_kg_m2=5.0) -> "FlexJointParams":
        """The joint with a given omega_n [Hz] and zeta (eq. 2.14's definitions inverted).

        I and J stay at Table 2.1's 5 kg m^2 unless given; K = omega_n^2 / (1/I + 1/J) and
        D = 2 zeta omega_n / (1/I + 1/J).  This is how hyde reads "the function generator at
        5, 10, 15 Hz and damping 0.1" of chapter 5 (the thesis does not say which of K, D, I, J
        it changed; it says stiffness and damping are the adjustable parameters, abstract).
        """
        check_range("FlexJointParams.from_frequency", "natural_frequency_hz", natural_frequency_hz, low=0.0)
        check_range("FlexJointParams.from_frequency", "damping_ratio", damping_ratio, low=0.0, low_inclusive=True)
        w = 2.0 * math.pi * natural_frequency_hz
        inv_sum = 1.0 / link_inertia_kg_m2 + 1.0 / motor_inertia_kg_m2
        return cls(link_inertia_kg_m2, motor_inertia_kg_m2, w * w / inv_sum, 2.0 * damping_ratio * w / inv_sum)

    @property
    def _inverse_inertia_sum(self):
        return 1.0 / self.link_inertia_kg_m2 + 1.0 / self.motor_inertia_kg_m2

    @property
    def natural_frequency_rad_s(self):
        """omega_n = sqrt(K/I + K/J), eq. 2.13 and the definitions under it."""
        return (self.joint_stiffness_nm_rad * self._inverse_inertia_sum) ** 0.5

    @property
    def natural_frequency_hz(self):
        """omega_n / (2 pi) [Hz]."""
        return self.natural_frequency_rad_s / (2.0 * math.pi)

    @property
    def damping_ratio(self):
        """zeta = (D/2) sqrt((1/K)(1/I + 1/J)), under eq. 2.13."""
        return 0.5 * self.joint_damping_nms_rad * (self._inverse_inertia_sum / self.joint_stiffness_nm_rad) ** 0.5


def joint_torque(p: FlexJointParams, z):
    """Torque the joint's spring and damper put on the link [N m]: K (phi - theta) + D (dphi - dtheta)."""
    return p.joint_stiffness_nm_rad * (z[1] - z[0]) + p.joint_damping_nms_rad * (z[3] - z[2])


def link_acceleration(p: FlexJointParams, z):
    """theta'' [rad/s^2], eq. 2.1: I theta'' = joint torque."""
    return joint_torque(p, z) / p.link_inertia_kg_m2


def dynamics(p: FlexJointParams, z, u):
    """dz/dt of eqs. 2.1-2.2; z = [theta, phi, theta', phi'], u = motor torque [N m]."""
    torque = u[0] if hasattr(u, "__getitem__") else u
    motor_accel = (torque - joint_torque(p, z)) / p.motor_inertia_kg_m2
    return ca.vertcat(z[2], z[3], link_acceleration(p, z), motor_accel)


# --- linearisation and transfer function --------------------------------------------------------
N_PARAMS = len(FlexJointParams.names())

# theta - phi and its rate: the joint deflection is an invariant subspace of eqs. 2.1-2.2 (the
# rigid-body mode does not feed it) and the link acceleration depends on it alone.
DEFLECTION_PROJECTION = ca.DM([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]])


@lru_cache(maxsize=None)
def linearization_function() -> ca.Function:
    """params -> (A, B, C, D) of :func:`dynamics`, output the link acceleration, at rest."""
    def model(p, z, u):
        return dynamics(p, z, u), link_acceleration(p, z)

    return rest_linearization("flexjoint", FlexJointParams, N_STATES, model)


def linearization(p: FlexJointParams):
    """(A, B, C, D) at rest; numbers give DM, symbols give SX/MX."""
    return linearization_function()(ca.vertcat(*p.to_list()))


def project(a, b, c, projection):
    """Realisation on the invariant subspace w = P z: (P A P+, P B, C P+), P+ = P^T (P P^T)^-1.

    Valid when P A = (P A P+) P and C = (C P+) P, as for :data:`DEFLECTION_PROJECTION`.
    """
    p_plus = ca.mtimes(projection.T, ca.inv(ca.mtimes(projection, projection.T)))
    return ca.mtimes([projection, a, p_plus]), ca.mtimes(projection, b), ca.mtimes(c, p_plus)


def acceleration_coefficients(p: FlexJointParams):
    """(num, den) of theta''(s) / U(s), highest power first, from the exact Jacobian.

    Eq. 2.16: s^2 Theta / U = k1 (tau s + 1) / (s^2 + 2 zeta omega_n s + omega_n^2) with
    k1 = K/(IJ), tau = D/K; Table 2.1 gives 400 (0.00316 s + 1) / (s^2 + 12.65 s + 4000).
    Works on numbers and on CasADi symbols.
    """
    a, b, c, _ = linearization(p)
    a2, b2, c2 = project(a, b, c, DEFLECTION_PROJECTION)
    return siso_coefficients(a2, b2, c2)


# --- closed-form pulse response (eqs. 2.16-2.29) ------------------------------------------------
def poles(p: FlexJointParams):
    """The joint's complex pole pair -sigma +- j omega_d [1/s] (eq. 2.20); numbers only."""
    w, zeta = float(p.natural_frequency_rad_s), float(p.damping_ratio)
    sigma, w_d = zeta * w, w * math.sqrt(max(1.0 - zeta * zeta, 0.0))
    return complex(-sigma, w_d), complex(-sigma, -w_d)


def step_partial_fractions(p: FlexJointParams, torque_nm: float):
    """(a1, a2, a3) of eq. 2.21: (b1 s + b0) U0 / (s (s^2 + 2 zeta w s + w^2)) = a1/s + (a2 s + a3)/(...).

    From eqs. 2.24-2.26: a1 = b0 U0 / w^2, a2 = -a1, a3 = b1 U0 - 2 zeta w a1 (0 for this joint,
    since b1 / b0 = D/K and 2 zeta w / w^2 = D/K).  Table 2.1 with 3000 N m: 300, -300, 0.
    Numbers only, like the closed-form responses below (numpy time grids).
    """
    num, den = (np.array(ca.DM(ca.vertcat(*x))).ravel() for x in acceleration_coefficients(p))
    b1, b0 = num
    _, two_zeta_w, w2 = den / den[0]
    b1, b0 = b1 / den[0], b0 / den[0]
    a1 = b0 * torque_nm / w2
    return a1, -a1, b1 * torque_nm - two_zeta_w * a1


def step_acceleration(p: FlexJointParams, t, torque_nm: float):
    """Link acceleration [rad/s^2] after a torque step of ``torque_nm`` at t = 0 (F1 of eq. 2.28).

    f(t) = a1 + e^(-sigma t) [a2 cos(w_d t) + (a3 - a2 sigma) / w_d sin(w_d t)] for t >= 0.
    """
    t = np.asarray(t, dtype=float)
    a1, a2, a3 = step_partial_fractions(p, torque_nm)
    s_pole, _ = poles(p)
    sigma, w_d = -s_pole.real, s_pole.imag
    tp = np.maximum(t, 0.0)
    f = a1 + np.exp(-sigma * tp) * (a2 * np.cos(w_d * tp) + (a3 - a2 * sigma) / w_d * np.sin(w_d * tp))
    return np.where(t >= 0.0, f, 0.0)


def pulse_acceleration(p: FlexJointParams, t, torque_nm: float = 3000.0, width_s: float = 0.003, start_s: float = 0.0):
    """Eq. 2.29: response to a rectangular torque pulse, two steps (eq. 2.18) of +-``torque_nm``."""
    t = np.asarray(t, dtype=float)
    return step_acceleration(p, t - start_s, torque_nm) - step_acceleration(p, t - start_s - width_s, torque_nm)


@dataclass(frozen=True)
class PulsePair:
    """The thesis's generator input (sec. 2.2, Fig. 2.3): a +3000 N m pulse at 0 s and a -3000 N m
    pulse 1.5 s later, repeating every 3 s, each 0.1 % of the period wide (3 ms)."""

    torque_nm: float = 3000.0
    width_s: float = 0.003
    period_s: float = 3.0
    second_pulse_delay_s: float = 1.5

    def __post_init__(self):
        check_range("PulsePair", "width_s", self.width_s, low=0.0)
        check_range("PulsePair", "second_pulse_delay_s", self.second_pulse_delay_s, low=self.width_s,
                    high=self.period_s - self.width_s)

    def pulses(self, t_end_s: float):
        """[(start time [s], signed torque [N m]), ...] of the pulses starting before t_end_s."""
        out, k = [], 0
        while k * self.period_s < t_end_s:
            for delay, sign in ((0.0, 1.0), (self.second_pulse_delay_s, -1.0)):
                start = k * self.period_s + delay
                if start < t_end_s:
                    out.append((start, sign * self.torque_nm))
            k += 1
        return out

    def torque_at(self, t):
        """u(t) [N m] (pulses are closed at their start, open at their end)."""
        t = np.asarray(t, dtype=float)
        u = np.zeros_like(t)
        for start, torque in self.pulses(float(np.max(t)) + self.period_s):
            u = u + np.where((t >= start) & (t < start + self.width_s), torque, 0.0)
        return u

    def acceleration(self, p: FlexJointParams, t):
        """Closed-form link acceleration [rad/s^2] for the whole train (superposition of eq. 2.29)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for start, torque in self.pulses(float(np.max(t)) + self.width_s):
            out = out + pulse_acceleration(p, t, torque, self.width_s, start)
        return out
