"""Cartesian heave/pitch controller of the SMSP (seeds/000, eq. 11) with optional feedforward.

Per Cartesian axis (heave x or pitch theta) the paper uses a lag compensator on the position
error and acceleration feedback:

    u = K / (s / w_p + 1) (x_d - x) - K_a xddot                       (eq. 11)

mapped to the two valves by eq. 8.  hyde writes the gains in velocity units so that they do
not depend on the valve size: with the nominal flow gain K_q0 (eq. 17) and the annulus A,

    K   = K_v A / K_q0    (K_v, the velocity-loop gain [1/s])
    K_a = tau_a A / K_q0  (tau_a [s]; eq. 1 then reads  delta_bar = delta_h + w_h tau_a / 2)

The feedforward the paper does not have adds, per mast, the commanded velocity and
acceleration through the inverse of that mast's actual flow gain:

    u_ff,i = (A / K_q,i) [k_v v_d,i + k_a a_d,i]

so that the valve is asked for the flow the motion needs, whatever the pressures (the
feedforward structure inverts the whole valve flow law at the measured pressures, land
leakage included, for the feedback command too), and
(``accel_error_feedback = 1``) lets the acceleration feedback act on the acceleration error
a_d - a instead of on -a, so that it damps the resonance without resisting the commanded
motion.  With ``k_v = k_a = 0`` and ``accel_error_feedback = 0`` the controller is exactly
eq. 11 ("feedback only").
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from design.linear import cadd, cdiv, cmul

FEEDBACK_ONLY = "feedback"
WITH_FEEDFORWARD = "feedforward"
STRUCTURES = (FEEDBACK_ONLY, WITH_FEEDFORWARD)


@dataclass(frozen=True)
class AxisGains:
    """Gains of one Cartesian axis.

    Parameters
    ----------
    velocity_gain_1_s : K_v, DC velocity-loop gain [1/s]
    lag_pole_rad_s : w_p, lag-compensator pole [rad/s]
    accel_feedback_s : tau_a, acceleration feedback in velocity units [s]
    ff_velocity : k_v, velocity feedforward [-] (1 = exact flow inversion)
    ff_accel_s : k_a, acceleration feedforward [s]
    accel_error_feedback : 1 feeds the commanded acceleration through the acceleration
        feedback (feedback on a_d - a), 0 is eq. 11's feedback on -a [-]
    """

    velocity_gain_1_s: float
    lag_pole_rad_s: float
    accel_feedback_s: float
    ff_velocity: float = 0.0
    ff_accel_s: float = 0.0
    accel_error_feedback: float = 0.0


@dataclass(frozen=True)
class CartesianGains:
    """Gains of the two Cartesian axes: heave [m] and pitch [rad] (eq. 11 per axis, ``AxisGains``)."""

    heave: AxisGains
    pitch: AxisGains


AXIS_GAIN_FIELDS = tuple(f.name for f in fields(AxisGains))


# --- time domain (simulation) -------------------------------------------------------------
def lag_state_derivative(lag_state, error, gains: AxisGains):
    """d/dt of the lag-compensator output y, with y = K_v w_p / (s + w_p) e [m/s]."""
    return gains.lag_pole_rad_s * (gains.velocity_gain_1_s * error - lag_state)


def feedback_velocity_command(lag_state, measured_accel, ref_accel, gains: AxisGains):
    """Feedback part of the command, in velocity units [m/s or rad/s]."""
    return lag_state - gains.accel_feedback_s * (measured_accel - gains.accel_error_feedback * ref_accel)


def feedforward_velocity_command(ref_velocity, ref_accel, gains: AxisGains):
    """Feedforward part of the command, in velocity units [m/s or rad/s]."""
    return gains.ff_velocity * ref_velocity + gains.ff_accel_s * ref_accel


# --- frequency domain (optimisation, margins) ---------------------------------------------
def feedback_response(gains: AxisGains, omega):
    """(Re, Im) of the feedback law K_v / (1 + s/w_p) + tau_a s^2 at s = j omega [1/s].

    Multiplied by the normalised plant G A / K_q0 it gives the loop transfer function.
    """
    w_p = gains.lag_pole_rad_s
    den = 1.0 + (omega / w_p) ** 2
    lag = (gains.velocity_gain_1_s / den, -gains.velocity_gain_1_s * (omega / w_p) / den)
    return cadd(lag, (-gains.accel_feedback_s * omega * omega, 0.0))


def feedforward_response(gains: AxisGains, omega):
    """(Re, Im) of k_v s + k_a s^2 at s = j omega."""
    return (-gains.ff_accel_s * omega * omega, gains.ff_velocity * omega)


def tracking_error_response(plant_normalised, flow_gain_ratio, gains: AxisGains, omega):
    """(Re, Im) of E / X_d, the error per unit reference, at s = j omega.

    ``plant_normalised`` is G A / K_q0 at j omega; ``flow_gain_ratio`` is K_q0 / K_q of the
    plant (the feedforward inverts the actual flow gain).

        E / X_d = (1 + G_n tau_a (1 - c) s^2 - G_n (K_q0/K_q) (k_v s + k_a s^2)) / (1 + L)

    with c = ``accel_error_feedback``.
    """
    loop = cmul(plant_normalised, feedback_response(gains, omega))
    tau = gains.accel_feedback_s * (1.0 - gains.accel_error_feedback)
    accel = cmul(plant_normalised, (-tau * omega * omega, 0.0))
    ff = cmul(plant_normalised, feedforward_response(gains, omega))
    num = (1.0 + accel[0] - flow_gain_ratio * ff[0], accel[1] - flow_gain_ratio * ff[1])
    den = (1.0 + loop[0], loop[1])
    return cdiv(num, den), loop
