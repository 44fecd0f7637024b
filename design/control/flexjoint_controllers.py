"""Controllers of the hydraulic flexible-joint simulator (seeds/001 sec. 3.3 and 5.4.3).

Every controller here is one first-order law, written once and used both ways:

    v_e = d e + x,   dx/dt = i e - leak x        C(s) = d + i / (s + leak)

where e is the tracking error alpha_d,v - alpha_v for the feedback controllers (P, PI; Figs. 3.9
and 3.12) and the desired acceleration alpha_d,v itself for the open-loop compensators (Fig.
3.15).  Signals are in volts (accelerations times K_con, eq. 3.13).  :meth:`FirstOrderLaw.
coefficients` gives C(s) as polynomial coefficients (CasADi-friendly); :meth:`state_derivative`
and :meth:`output` are the time-domain law for simulation.

The co-design's compensator, :class:`LeadInverseCompensator`, is sec. 3.3.2's inverse (the same
first-order law) times a lead, with two states.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from design.systems.flexjoint import check_range, numeric_or_none
from design.vector_form import VectorForm

IDENTIFIED_GAIN_S = 0.025
"""K_OL, identified from Fig. 3.6 (sec. 3.3.1)."""
IDENTIFIED_TIME_CONSTANT_S = 0.064
"""tau_o, identified from Fig. 3.6 (sec. 3.3.1)."""
STEP_MODEL_GAIN = 0.4
"""0.4 s / (s + 15.71): model identified from the step response, Fig. 5.11 (sec. 5.4.3)."""
STEP_MODEL_CORNER_RAD_S = 15.71
TUNED_DENOMINATOR_GAIN = 0.8
"""The compensators tried on the rig were (s + z) / (0.8 s), z = 4, 8, 15.71 (sec. 5.4.3-5.4.4)."""


@dataclass(frozen=True)
class FirstOrderLaw:
    """v_e = d e + x, dx/dt = i e - leak x; ``feedback`` says whether e is an error or the reference."""

    direct_gain: float
    integral_gain_1_s: float = 0.0
    leak_rad_s: float = 0.0
    feedback: bool = False

    def coefficients(self):
        """(num, den) of C(s) = (d s + d leak + i) / (s + leak); a pure gain gives ([d], [1])."""
        if numeric_or_none(self.integral_gain_1_s) == 0.0:
            return [self.direct_gain], [1.0]
        return [self.direct_gain, self.direct_gain * self.leak_rad_s + self.integral_gain_1_s], [1.0, self.leak_rad_s]

    def state_derivative(self, x, e):
        """dx/dt = i e - leak x of the law's state ``x`` for input ``e`` [V/s]."""
        return self.integral_gain_1_s * e - self.leak_rad_s * x

    def output(self, x, e):
        """Command v_e = d e + x [V] for state ``x`` and input ``e``."""
        return self.direct_gain * e + x

    def vector(self) -> list:
        """[d, i, leak, 1 for feedback else 0]: the law as numbers for a simulation Function."""
        return [self.direct_gain, self.integral_gain_1_s, self.leak_rad_s, 1.0 if self.feedback else 0.0]


class _Controller:
    """What every controller offers on top of its ``law()``."""

    def coefficients(self):
        """(num, den) of C(s), highest power first."""
        return self.law().coefficients()

    @property
    def feedback(self) -> bool:
        return self.law().feedback


@dataclass(frozen=True)
class FeedforwardGain(_Controller):
    """v_e = g alpha_d,v.  g = 1 is the "not compensated" case of Table 5.1 (compensator 1)."""

    gain: float = 1.0

    def law(self) -> FirstOrderLaw:
        """The pure gain g as a first-order law, open loop (e is the reference)."""
        return FirstOrderLaw(self.gain)


@dataclass(frozen=True)
class ProportionalController(_Controller):
    """v_e = K_p (alpha_d,v - alpha_v), Fig. 3.9; closed loop eq. 3.16 and Table 3.1."""

    kp: float = 2.0

    def __post_init__(self):
        check_range("ProportionalController", "kp", self.kp, low=0.0)

    def law(self) -> FirstOrderLaw:
        """The gain K_p as a first-order law on the tracking error."""
        return FirstOrderLaw(self.kp, feedback=True)


@dataclass(frozen=True)
class PIController(_Controller):
    """v_e = (K_p + K_I / s)(alpha_d,v - alpha_v), Fig. 3.12; closed loop eq. 3.18.

    Defaults are Fig. 3.14's K_p = 2, K_I = 10 1/s.
    """

    kp: float = 2.0
    ki_1_s: float = 10.0

    def __post_init__(self):
        check_range("PIController", "kp", self.kp, low=0.0, low_inclusive=True)
        check_range("PIController", "ki_1_s", self.ki_1_s, low=0.0)

    def law(self) -> FirstOrderLaw:
        """K_p + K_I / s as a first-order law on the tracking error (no leak)."""
        return FirstOrderLaw(self.kp, self.ki_1_s, 0.0, feedback=True)


@dataclass(frozen=True)
class InverseCompensator(_Controller):
    """Open-loop inverse of eq. 3.14: C(s) = (tau_o s + 1) / (K_OL (s + eps)), Fig. 3.15.

    ``pole_rad_s`` is sec. 3.3.2's eps (about 0.1 / tau_o keeps the DC gain at 10 times the
    high-frequency gain); the thesis adopted eps = 0, the default.
    """

    gain_s: float = IDENTIFIED_GAIN_S
    time_constant_s: float = IDENTIFIED_TIME_CONSTANT_S
    pole_rad_s: float = 0.0

    def __post_init__(self):
        check_range("InverseCompensator", "gain_s", self.gain_s, low=0.0)
        check_range("InverseCompensator", "time_constant_s", self.time_constant_s, low=0.0, low_inclusive=True)
        check_range("InverseCompensator", "pole_rad_s", self.pole_rad_s, low=0.0, low_inclusive=True)

    @classmethod
    def of_model(cls, high_frequency_gain=STEP_MODEL_GAIN, corner_rad_s=STEP_MODEL_CORNER_RAD_S, pole_rad_s=0.0):
        """Inverse (s + a) / (g s) of a plant model g s / (s + a); defaults: sec. 5.4.3's
        0.4 s / (s + 15.71), whose inverse is 2.50 + 39.28 / s."""
        return cls(high_frequency_gain / corner_rad_s, 1.0 / corner_rad_s, pole_rad_s)

    @classmethod
    def tuned(cls, zero_rad_s=STEP_MODEL_CORNER_RAD_S, denominator_gain=TUNED_DENOMINATOR_GAIN):
        """(s + z) / (0.8 s), the compensators of sec. 5.4.3-5.4.4 (z = 15.71: 1.25 + 19.64 / s)."""
        return cls.of_model(denominator_gain, zero_rad_s)

    def law(self) -> FirstOrderLaw:
        """(tau_o s + 1) / (K_OL (s + eps)) as d + i / (s + eps), open loop.

        d = tau_o / K_OL and i = (1 - tau_o eps) / K_OL.
        """
        tau, k, eps = self.time_constant_s, self.gain_s, self.pole_rad_s
        return FirstOrderLaw(tau / k, (1.0 - tau * eps) / k, eps)


# --- polynomial algebra (coefficients highest power first; numbers or CasADi symbols) -----------
def polymul(p, q):
    """Coefficients of the product p q (the convolution of the two coefficient lists)."""
    out = [0.0] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] = out[i + j] + a * b
    return out


def polyadd(p, q):
    """Coefficients of the sum p + q, the shorter one padded with leading zeros."""
    n = max(len(p), len(q))
    p = [0.0] * (n - len(p)) + list(p)
    q = [0.0] * (n - len(q)) + list(q)
    return [a + b for a, b in zip(p, q)]


def identified_plant_coefficients(gain_s=IDENTIFIED_GAIN_S, time_constant_s=IDENTIFIED_TIME_CONSTANT_S):
    """(num, den) of eq. 3.14, alpha_v / V_e = K_OL s / (tau_o s + 1)."""
    return [gain_s, 0.0], [time_constant_s, 1.0]


def loop_coefficients(law: FirstOrderLaw, plant_num, plant_den, measured_num=None):
    """(num, den) of output / reference with the law around a plant.

    Feedforward: C G.  Feedback (error = reference - measured): C G / (1 + C G_m), where the
    measured signal G_m = measured_num / plant_den defaults to the output itself.
    """
    c_num, c_den = law.coefficients()
    num = polymul(c_num, plant_num)
    if not law.feedback:
        return num, polymul(c_den, plant_den)
    loop_num = num if measured_num is None else polymul(c_num, measured_num)
    return num, polyadd(polymul(c_den, plant_den), loop_num)


# --- the compensator --------------------------------------------------------------------------
@dataclass(frozen=True)
class LeadInverseCompensator(VectorForm):
    """Open-loop compensator C(s) = (tau s + 1) / (K (s + eps)) x (tau_z s + 1) / (tau_p s + 1).

    The first factor is sec. 3.3.2's inverse of eq. 3.14, K_OL s / (tau_o s + 1), with Fig. 3.15's
    pole eps (:class:`design.control.flexjoint_controllers.InverseCompensator`, whose first-order
    law it uses); the second is a lead, hyde's addition: the thesis's inverse leaves the amplifier
    (eq. 3.9) and the valve (eq. 3.1) uncompensated, 18 deg of lag at 10 Hz and 36 deg at 15 Hz.
    tau_z = tau_p switches the lead off.  Like every compensator of the thesis it acts on the
    desired acceleration in volts, alpha_d,v (Fig. 3.15): feedforward, no feedback.

    Two states: x[0] the inverse's integrator, x[1] the lead's filter.
    """

    gain_s: float = STEP_MODEL_GAIN / STEP_MODEL_CORNER_RAD_S
    """K: the gain K_OL of the model inverted, K_OL s / (tau_o s + 1) (eq. 3.14) [s]; default sec.
    5.4.3's 0.4 / 15.71 = 0.02546 s."""
    time_constant_s: float = 1.0 / STEP_MODEL_CORNER_RAD_S
    """tau: the inverse's zero at -1/tau (eq. 3.14's tau_o)."""
    pole_rad_s: float = 0.0
    """eps: the inverse's pole (sec. 3.3.2; the thesis adopted 0)."""
    lead_time_constant_s: float = 1.0e-3
    """tau_z: the lead's zero at -1/tau_z."""
    lead_filter_s: float = 1.0e-3
    """tau_p: the lead's pole at -1/tau_p."""

    feedback = False  # a class attribute, not a field: what tracking_coefficients asks a law
    N_STATES = 2

    def __post_init__(self):
        check_range("LeadInverseCompensator", "gain_s", self.gain_s, low=0.0)
        check_range("LeadInverseCompensator", "time_constant_s", self.time_constant_s, low=0.0, low_inclusive=True)
        check_range("LeadInverseCompensator", "pole_rad_s", self.pole_rad_s, low=0.0, low_inclusive=True)
        check_range("LeadInverseCompensator", "lead_time_constant_s", self.lead_time_constant_s, low=0.0,
                    low_inclusive=True)
        check_range("LeadInverseCompensator", "lead_filter_s", self.lead_filter_s, low=0.0)

    @classmethod
    def thesis_inverse(cls) -> "LeadInverseCompensator":
        """Sec. 5.4.3's full inverse of 0.4 s / (s + 15.71), 2.50 + 39.28 / s, without lead."""
        return cls()

    def inverse(self) -> InverseCompensator:
        """The inverse factor alone, (tau s + 1) / (K (s + eps)), lead left out."""
        return InverseCompensator(self.gain_s, self.time_constant_s, self.pole_rad_s)

    def law(self):
        """Itself: tracking_coefficients(sim, compensator) asks for ``law().feedback`` and
        ``law().coefficients()``."""
        return self

    def coefficients(self):
        """(num, den) of C(s), highest power first (numbers or CasADi symbols)."""
        c_num, c_den = self.inverse().law().coefficients()
        return (polymul(c_num, [self.lead_time_constant_s, 1.0]), polymul(c_den, [self.lead_filter_s, 1.0]))

    def _lead_output(self, x_lead, e):
        ratio = self.lead_time_constant_s / self.lead_filter_s
        return ratio * e + (1.0 - ratio) * x_lead

    def state_derivative(self, x, e):
        """d/dt [integrator, lead filter] for input e = alpha_d,v [V]."""
        law = self.inverse().law()
        return ca.vertcat(law.state_derivative(x[0], self._lead_output(x[1], e)), (e - x[1]) / self.lead_filter_s)

    def output(self, x, e):
        """v_e [V], the servo-amplifier input."""
        return self.inverse().law().output(x[0], self._lead_output(x[1], e))

    @property
    def high_frequency_gain(self):
        """|C(j inf)| = tau tau_z / (K tau_p) [V/V]."""
        return self.time_constant_s * self.lead_time_constant_s / (self.gain_s * self.lead_filter_s)
