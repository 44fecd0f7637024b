"""Cylinder velocity loops and the damping measure of the forwarder-cabin rig (seeds/003).

Structure (thesis secs. 3.3 and 6, figs. 14-16):

* outer loop, no feedback: the lower frame's measured rates are "multiplied by -1 and given as
  a reference" (sec. 3.3) and mapped to cylinder reference velocities by the small-angle
  transformation (eqs. 21-24): r = -J0 [zdot_l, thetadot_l, phidot_l];
* per cylinder, a "P velocity controller with a slow integral action added to the control
  signal" (sec. 6), designed by pole placement in RST form (fig. 14, with R = 1, S = s0,
  T = t0 for the first-order plants of eqs. 12-13) and switched per direction on the sign of
  the reference, "zero or positive" taking the extend values (sec. 3.3, fig. 15 block 7):

      u = t0 r - s0 y + u_I,     du_I/dt = k_i (r - y)          [u in m^3/s, r, y in m/s]

Pole placement on G_p = (k / A) / (tau s + 1) = b / (s + a), b = k / (tau A), a = 1 / tau:
A R + B S = s + a + b s0 = s + p_cl gives s0 = (p_cl - a) / b, and T = t0 = p_cl / b gives unit
static gain.  The thesis does not give its closed-loop pole; ``pole_placement_gains``'s default
puts it at twice the valve's own pole (closed-loop time constant 45 ms extend, 40 ms retract),
which makes the feedback's static loop gain b s0 / a exactly one: the fastest pole for which
the loop stays stable whatever the delay (small-gain), consistent with a controller tuned
without the delay that then "had overshoot" with it (sec. 5).  That choice reproduces the
thesis's simulated damping with 80 and 40 ms delays (sec. 5) within a few percentage points
(tests/design/test_cabin.py).

Damping (sec. 4.2): "how much of the peak-to-peak amplitude of the disturbance was decreased",
the upper frame's roll rate against the lower frame's, which is also the upper frame's roll
rate with the cylinders locked: D = 1 - pp(thetadot_upper) / pp(thetadot_lower).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from design.smooth import step
from design.systems import cabin_geometry as geo
from design.systems import cabin_hydraulics as hyd
from design.vector_form import VectorForm


@dataclass(frozen=True)
class RSTGains(VectorForm):
    """Per-direction gains of the cylinder velocity loop (fig. 14; fig. 15 blocks 1, 2, 5).

    t0 : feedforward T [m^2] (flow command per reference velocity)
    s0 : feedback S [m^2] (flow command per measured velocity)
    ki : integral gain [m^2/s] on the velocity error (so u_I acts on the position error)
    """

    extend_t0_m2: float
    extend_s0_m2: float
    extend_ki_m2_s: float
    retract_t0_m2: float
    retract_s0_m2: float
    retract_ki_m2_s: float

    def scaled(self, factor) -> RSTGains:
        """All gains times ``factor`` (0 locks the cylinders: no command at all)."""
        return RSTGains(*[factor * g for g in self.to_list()])


N_GAINS = len(RSTGains.names())


def pole_placement_gains(p, speedup=2.0, integral_rate_1_s=1.0) -> RSTGains:
    """RST gains that place the delay-free closed-loop pole at ``speedup`` / tau per direction.

    Parameters
    ----------
    p : CabinParams (valve gains and time constants of eqs. 10-11, areas for eqs. 12-13)
    speedup : p_cl tau [-], closed-loop pole over the valve's own; 1 is pure feedforward
        (s0 = 0), 2 the default (see the module docstring)
    integral_rate_1_s : k_i b tau [1/s]: the integral's gain in velocity terms, "slow"
    """
    def direction(gain, tau, area):
        per = area / gain  # 1 / (b tau): flow command per unit of velocity, static
        return speedup * per, (speedup - 1.0) * per, integral_rate_1_s * per

    e = direction(p.valve_extend_gain, p.valve_extend_time_constant_s, hyd.piston_area_m2(p))
    r = direction(p.valve_retract_gain, p.valve_retract_time_constant_s, hyd.annulus_area_m2(p))
    return RSTGains(*e, *r)


def reference_velocities(p, lower_rates):
    """Cylinder reference velocities [m/s]: the inverted lower-frame rates through eqs. 21-24.

    ``lower_rates`` = (heave rate [m/s], roll rate, pitch rate [rad/s]) as measured (the
    thesis's IMU gave the roll rate only; pass zeros for what is not measured).
    """
    j0 = geo.cylinder_jacobian(p.frame_width_m, p.frame_length_m, 0.0, 0.0, exact=False)
    return -ca.mtimes(j0, ca.vertcat(*[lower_rates[k] for k in range(3)]))


def velocity_control(gains: RSTGains, reference, measured, integral, width=0.0, branch=None):
    """Flow command [m^3/s] and d/dt of the integral state of one cylinder's loop.

    The direction's gains follow the sign of the reference (extend for r >= 0); ``branch``
    (1 extend, 0 retract) fixes them for the one-sided linearisations; ``width`` [m/s] smooths
    the switch.
    """
    extend = step(reference, width) if branch is None else branch
    t0 = hyd.directional(extend, gains.extend_t0_m2, gains.retract_t0_m2)
    s0 = hyd.directional(extend, gains.extend_s0_m2, gains.retract_s0_m2)
    ki = hyd.directional(extend, gains.extend_ki_m2_s, gains.retract_ki_m2_s)
    return t0 * reference - s0 * measured + integral, ki * (reference - measured)


# --- the damping measure --------------------------------------------------------------------
def peak_to_peak(x) -> float:
    """max(x) - min(x) of a sampled signal, in the signal's unit."""
    x = np.asarray(x, dtype=float)
    return float(x.max() - x.min())


def roll_rate_damping(result, periods=2) -> float:
    """1 - pp(upper roll rate) / pp(lower roll rate) over the last ``periods`` periods [-].

    ``result`` is a :class:`design.systems.cabin_sim.CabinRun` of a sinusoidal disturbance
    (its ``frequency_hz`` sets the window).  Positive damps, negative amplifies (the thesis's
    -6 % at 2 Hz, sec. 5); a rig with locked cylinders scores 0.
    """
    if periods <= 0:
        raise ValueError(f"periods must be positive, got {periods!r}")
    if result.frequency_hz is None:
        raise ValueError("roll_rate_damping needs a run with frequency_hz (a sinusoidal test, e.g. cabin_sim.roll_test)")
    window = periods / result.frequency_hz
    if window > result.t_s[-1] - result.t_s[0]:
        raise ValueError(f"periods = {periods!r} ({window:g} s) is longer than the run ({result.t_s[-1]:g} s)")
    keep = result.t_s >= result.t_s[-1] - window
    return 1.0 - peak_to_peak(result.upper_roll_rate_rad_s[keep]) / peak_to_peak(result.lower_roll_rate_rad_s[keep])


# --- delay compensators (thesis sec. 6: "use predictors") -----------------------------------------
NO_COMPENSATOR, SMITH, FEEDFORWARD = "none", "smith", "feedforward"
COMPENSATORS = (NO_COMPENSATOR, SMITH, FEEDFORWARD)


def check_compensator_kind(kind):
    """``kind`` itself if it is one of ``COMPENSATORS``; ValueError naming the allowed kinds otherwise."""
    if kind not in COMPENSATORS:
        raise ValueError(f"compensator = {kind!r} is not allowed; choose one of: {', '.join(COMPENSATORS)}")
    return kind


@dataclass(frozen=True)
class DelayCompensator(VectorForm):
    """A compensator for the 80 ms command delay (sec. 3.2.3), added to the RST loops.

    ``kind`` picks the structure; the numbers of the other structures are carried but unused.

    * ``"none"``: the thesis's controller.
    * ``"smith"``: a Smith predictor per cylinder (the "predictors" of sec. 6: "future changes
      in the measurement signal are predicted by feeding the control signal through a model of
      the plant").  The model is the identified valve lag and area of each direction (eqs.
      10-13, the same functions as the plant, ``cabin_hydraulics``) with a delay of
      ``model_delay_s``; the loop feeds back y + y_model - y_model(t - model_delay).  It
      takes the delay out of the loop's characteristic equation, not out of the path from the
      disturbance to the cabin: the damping stays below 1 - sin(w tau) (REFERENCE.md).
    * ``"feedforward"``: disturbance prediction.  The measured lower-frame rates w are
      predicted ``prediction_horizon_s`` ahead by a filtered derivative before they become the
      references, w_pred = w + tau_p dw_f/dt with dw_f/dt = (w - w_f) / T_f, that is the lead
      F(s) = 1 + tau_p s / (T_f s + 1).  Exact for a slow sine; its high-frequency gain
      1 + tau_p / T_f is what it costs in sensor noise.

    prediction_horizon_s : tau_p [s]
    prediction_filter_s : T_f [s], the derivative's filter time constant
    model_delay_s : the Smith predictor's model delay [s] (the plant's nominal 80 ms, sec. 3.2.3)
    """

    kind: str = NO_COMPENSATOR
    prediction_horizon_s: float = 0.0
    prediction_filter_s: float = 0.02
    model_delay_s: float = 0.08

    def __post_init__(self):
        check_compensator_kind(self.kind)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The numeric fields (the vector form; ``kind`` is structural)."""
        return tuple(f.name for f in fields(cls) if f.name != "kind")

    @classmethod
    def from_vector(cls, kind: str, vec) -> DelayCompensator:
        """Compensator of structure ``kind`` with its numeric fields from a vector in ``names()`` order."""
        return cls(kind, *[vec[i] for i in range(len(cls.names()))])

    @property
    def noise_gain(self):
        """High-frequency gain of the feedforward predictor, 1 + tau_p / T_f [-] (1 otherwise)."""
        if self.kind != FEEDFORWARD:
            return 1.0
        return 1.0 + self.prediction_horizon_s / self.prediction_filter_s


N_COMPENSATOR = len(DelayCompensator.names())
NONE = DelayCompensator()


def predicted_rates(comp: DelayCompensator, rates, filtered):
    """(w_pred, dw_f/dt) of the feedforward predictor for measured rates ``rates`` and the
    filter state ``filtered`` (both 3-vectors: heave [m/s], roll, pitch [rad/s])."""
    derivative = (rates - filtered) / comp.prediction_filter_s
    return rates + comp.prediction_horizon_s * derivative, derivative


def smith_model(p, model_flow_m3_s, command_m3_s, width_m3_s=0.0, branch=None):
    """The Smith predictor's plant model of one cylinder: (velocity [m/s], d flow/dt).

    The identified flow source of eqs. 8 and 10-13 as the plant has it (the same
    ``cabin_hydraulics`` functions): the limited command through the direction's lag, the
    delivered flow over the fed area; no oil column, friction, dead band or leak.  Direction by
    the command's sign for the lag and the flow's sign for the area, as in the plant;
    ``branch`` fixes both for the one-sided linearisations.
    """
    command = hyd.saturate_command(p, command_m3_s, width_m3_s)
    spool_out = step(command, width_m3_s) if branch is None else branch
    fed_a = step(model_flow_m3_s, width_m3_s) if branch is None else branch
    velocity = model_flow_m3_s / hyd.fed_area_m2(p, fed_a)
    return velocity, hyd.valve_flow_rate(p, model_flow_m3_s, command, spool_out)


def smith_measurement(measured, model_velocity, delayed_model_velocity):
    """What the Smith-predicted loop feeds back: y + y_model - y_model(t - model delay)."""
    return measured + model_velocity - delayed_model_velocity


def lag_step_factor(time_constant_s, step_s):
    """h_eff with x(t + h) = x + h_eff dx/dt exact for a first-order lag under a held input:
    tau (1 - exp(-h / tau)) [s] (the sampled controller's filters and models)."""
    return time_constant_s * (1.0 - ca.exp(-step_s / time_constant_s))
