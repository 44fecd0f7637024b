"""The flexible-joint simulator as a hyde co-design problem (seeds/001, issue 4).

What is designed: the hydraulic simulator of chapters 3-4 (servovalve, supply, vane motor) and
its open-loop compensator, so that the link acceleration measured by the accelerometer
reproduces the function generator's (chapter 2) for a family of joints, 5-15 Hz and damping
0.05-0.2 (sec. 1.3: "damping ratio ... normally less than 0.1 and the natural frequency between
5 to 15 Hz"; the brief's 0.05-0.2).

Decision variables (SI):

* valve size: rated no-load flow Q_r and rated load pressure P_r (Table 4.1: 902 cm^3/s, 207 bar);
  its bandwidth is *not* free but follows the size by :class:`ValveSizeRule` (a bigger valve is
  slower: that is the trade-off);
* supply pressure P_s (sec. 4.2: 86.25 bar) and motor displacement D_m (Table 4.2: 13.36 cm^3/rad);
* the compensator :class:`LeadInverseCompensator`: sec. 3.3.2's inverse (tau s + 1)/(K (s + eps))
  of the reduced model (eq. 3.14) times a lead (tau_z s + 1)/(tau_p s + 1) that buys back the phase
  the servo-amplifier (eq. 3.9, 17 deg at 10 Hz) and the valve (eq. 3.1) take.

Objective: hydraulic power installed, P_s x Q_r [W] (the valve's rated flow at the supply
pressure: what the supply must be able to deliver to the valve at full opening).

Constraints, all from one model (``design.systems.flexjoint*``, exact Jacobians):

* per frequency row on a log grid over [min_frequency_hz, max_frequency_hz]: amplitude error
  20 log10 |T(jw)| and phase lag -arg T(jw) of the tracking transfer function (the compensated
  accelerometer over K_con alpha_d, :func:`design.systems.flexjoint_tracking.tracking_error`);
* per joint of the family (natural frequencies x damping extremes), for the thesis's pulse pair
  (sec. 2.2, +-3000 N m, 3 ms, at 0 and 1.5 s): the peak load pressure (motor rating 69 bar, Table
  4.2, and the valve's rated pressure), the peak command (+-10 V D/A, Table 4.4), the valve's
  commanded and delivered pressure (below the supply, sec. 4.2: no pressure saturation) and the
  accelerometer signal (+-10 V A/D, Table 4.4).  These come from the *linearised* closed loop
  (generator + simulator + compensator, the Jacobian of :func:`closed_loop`) stepped by RK4
  (design.integrate.linear_step_matrices) at 3 ms samples (:func:`response_dt_s`), and a smooth
  max over the samples per row;
* the motor's dead zone, which the linear loop cannot see: per joint, the dead band at most
  ``max_dead_band_fraction`` of the peak load pressure, and the amplitude rows' lower bound raised
  by the gain that leaves (:attr:`FlexJointRequirements.dead_zone_loss_db`).

The verification (:mod:`optimize.flexjoint_verify`) simulates the nonlinear loop, with the motor's
dead zone on, through :func:`closed_loop` too.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from design.components import fluid
from design.control.flexjoint_controllers import (
    STEP_MODEL_CORNER_RAD_S, STEP_MODEL_GAIN, InverseCompensator, polymul,
)
from design.integrate import linear_step_matrices
from design.systems import flexjoint, flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams, PulsePair, check_range
from design.systems.flexjoint_sim import EXACT, SimulatorParams, Smoothing
from design.vector_form import VectorForm
from optimize.codesign import SolvedRun, run_codesign
from design.contract.constraints import ConstraintSet
from optimize.solve import SolveOutcome, SolverOptions
from design.contract.variables import Variable, VariableSet, narrowed

BAR = 1e5
CM3 = 1e-6

THESIS_SIGNAL = flexjoint_tracking.THESIS_SIGNAL
"""+-3000 N m, 3 ms pulses at 0 and 1.5 s, period 3 s (sec. 2.2, Fig. 2.3)."""


# --- the valve family -------------------------------------------------------------------------
@dataclass(frozen=True)
class ValveSizeRule(VectorForm):
    """Bandwidth of a pressure-control servovalve of a given size.

    f_v = reference_bandwidth_hz (reference_flow / Q_r) ** exponent.  The reference is the Moog
    15-010 of the thesis: 902 cm^3/s rated no-load flow (Table 4.1) with about 60 Hz blocked-load
    bandwidth (sec. 5.2, Fig. 5.1).  Exponent 1/2: with the same pilot stage, a bigger valve has a
    longer and heavier spool; the spool's natural frequency goes as sqrt(stiffness / mass) and its
    mass as the flow (port area x stroke), so the bandwidth falls as the square root of the rated
    flow.  A plausible rule, not a catalogue: hyde's assumption, configurable.
    """

    reference_flow_m3_s: float = 902.0 * CM3
    reference_bandwidth_hz: float = 60.0
    exponent: float = 0.5

    def __post_init__(self):
        check_range("ValveSizeRule", "reference_flow_m3_s", self.reference_flow_m3_s, low=0.0)
        check_range("ValveSizeRule", "reference_bandwidth_hz", self.reference_bandwidth_hz, low=0.0)
        check_range("ValveSizeRule", "exponent", self.exponent, low=0.0, high=2.0, low_inclusive=True)

    def bandwidth_hz(self, flow_m3_s):
        """omega_nv of eq. 3.1 [Hz] for a valve of rated no-load flow ``flow_m3_s`` (numbers or symbols)."""
        return self.reference_bandwidth_hz * (self.reference_flow_m3_s / flow_m3_s) ** self.exponent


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


# --- the closed loop: generator -> compensator -> simulator -----------------------------------
N_GEN = flexjoint.N_STATES
N_SIM = flexjoint_sim.N_STATES
N_X = N_GEN + N_SIM + LeadInverseCompensator.N_STATES
MONITORED = ("reference_accel_rad_s2", "reference_v", "output_v", "raw_v", "link_accel_rad_s2", "command_v",
             "load_pressure_pa", "valve_command_pa", "valve_pressure_pa", "link_angle_rad")
"""Signals of :func:`closed_loop`: the generator's alpha_d and K_con alpha_d, the compensated and
raw accelerometer [V], the true link acceleration, the compensator's output v_e [V] (before the
D/A limit), load pressure P_L, the valve's commanded pressure K_v i and its pressure p_v [Pa],
link angle [rad]."""
# state scales: generator, simulator (as flexjoint_sim), compensator
STATE_SCALE = [1.0] * N_GEN + [1.0, 1.0, 1e-3, 1e6, 4e8, 1.0, 1.0] + [1.0, 1.0]


def closed_loop(gen: FlexJointParams, sim: SimulatorParams, comp: LeadInverseCompensator, x, torque_nm,
                smoothing: Smoothing = EXACT, with_dead_zone: bool = True):
    """(dx/dt, monitored) of [generator, simulator, compensator] driven by the generator torque.

    The same composition as design.systems.flexjoint_tracking's closed loop (the generator's link
    acceleration in volts, K_con alpha_d (eq. 3.13), is the compensator's input; Fig. 3.15), with
    :class:`LeadInverseCompensator` in place of a first-order law.  The physics is
    flexjoint.dynamics and flexjoint_sim.dynamics / signals, nothing copied.
    """
    gz, sz, xc = x[0:N_GEN], x[N_GEN:N_GEN + N_SIM], x[N_GEN + N_SIM:N_X]
    alpha_d = flexjoint.link_acceleration(gen, gz)
    v_d = sim.conversion_gain_v_s2_rad * alpha_d
    sig = flexjoint_sim.signals(sim, sz, smoothing, with_dead_zone)
    v_e = comp.output(xc, v_d)
    if with_dead_zone:  # the inverse goes with the dead zone it undoes (off in the linearisation)
        v_e = v_e + flexjoint_sim.dead_band_inverse_v(sim, v_e)
    dx = ca.vertcat(flexjoint.dynamics(gen, gz, torque_nm),
                    flexjoint_sim.dynamics(sim, sz, v_e, smoothing, with_dead_zone),
                    comp.state_derivative(xc, v_d))
    mon = ca.vertcat(alpha_d, v_d, sig["accel_compensated_v"], sig["accel_raw_v"], sig["link_accel_rad_s2"], v_e,
                     sig["load_pressure_pa"], sim.valve_gain_pa_a * sz[2], sz[3], sz[0])
    return dx, mon


N_COMP = len(LeadInverseCompensator.names())


def _symbols():
    x, u = ca.SX.sym("x", N_X), ca.SX.sym("u", 1)
    pg, ps, pc = ca.SX.sym("gen", flexjoint.N_PARAMS), ca.SX.sym("sim", flexjoint_sim.N_PARAMS), ca.SX.sym("comp", N_COMP)
    return x, u, pg, ps, pc


@lru_cache(maxsize=None)
def closed_loop_linearization() -> ca.Function:
    """(gen, sim, comp params) -> (A, B, C) of :func:`closed_loop` at rest, balanced by STATE_SCALE.

    Exact Jacobians; saturations inactive and the dead zone left out, as in
    flexjoint_sim.linearization.  With x = D x_hat: A_hat = D^-1 A D, B_hat = D^-1 B, C_hat = C D.
    """
    x, u, pg, ps, pc = _symbols()
    gen, sim = FlexJointParams.from_vector(pg), SimulatorParams.from_vector(ps)
    comp = LeadInverseCompensator.from_vector(pc)
    dx, mon = closed_loop(gen, sim, comp, x, u[0], EXACT, with_dead_zone=False)
    jac = ca.Function("j", [x, u, pg, ps, pc], [ca.jacobian(dx, x), ca.jacobian(dx, u), ca.jacobian(mon, x)])
    a, b, c = jac(ca.DM.zeros(N_X), ca.DM.zeros(1), pg, ps, pc)
    d, d_inv = ca.diag(ca.DM(STATE_SCALE)), ca.diag(1.0 / ca.DM(STATE_SCALE))
    return ca.Function("flexjoint_closed_loop_linearization", [pg, ps, pc],
                       [ca.mtimes([d_inv, a, d]), ca.mtimes(d_inv, b), ca.mtimes(c, d)],
                       ["gen", "sim", "comp"], ["A", "B", "C"])


@lru_cache(maxsize=None)
def linear_response_function(n_steps: int) -> ca.Function:
    """(M, N, C, torque[1 x n]) -> monitored signals [len(MONITORED) x n] from rest, sample k before step k."""
    x = ca.SX.sym("x", N_X)
    u = ca.SX.sym("u", 1)
    m, nn, c = ca.SX.sym("M", N_X, N_X), ca.SX.sym("N", N_X, 1), ca.SX.sym("C", len(MONITORED), N_X)
    step = ca.Function("step", [x, u, m, nn, c], [ca.mtimes(m, x) + nn * u, ca.mtimes(c, x)])
    acc = step.mapaccum("linear_response", n_steps)
    mx, ux = ca.MX.sym("M", N_X, N_X), ca.MX.sym("u", 1, n_steps)
    nx, cx = ca.MX.sym("N", N_X, 1), ca.MX.sym("C", len(MONITORED), N_X)
    _, y = acc(ca.DM.zeros(N_X), ux, mx, nx, cx)
    return ca.Function("flexjoint_linear_response", [mx, nx, cx, ux], [y], ["M", "N", "C", "torque"], ["y"])


def torque_samples(signal: PulsePair, t_end_s: float, dt_s: float) -> np.ndarray:
    """The generator torque held over each step (value at mid-step), as simulate_tracking does."""
    n = int(round(t_end_s / dt_s))
    return signal.torque_at(np.arange(n) * dt_s + 0.5 * dt_s)


# --- requirements -----------------------------------------------------------------------------
TRACKED_SIGNALS = ("compensated", "link")


@dataclass(frozen=True)
class FlexJointRequirements:
    """What the simulator must reproduce (seeds/001 sec. 1.3 and the brief of issue 4).

    Parameters
    ----------
    min_frequency_hz, max_frequency_hz : the band [Hz] over which the tracking T(jw) is held, and
        the range of the joint family's natural frequencies; sec. 1.3 and 6.1: 5 to 15 Hz.
        ``max_frequency_hz`` is the Pareto epsilon (the highest joint frequency reproduced)
    family_frequencies_hz : natural frequencies of the joints whose pulse responses are bounded
        (peak pressure, command) and simulated; those outside the band are dropped and the band
        edges added; Table 5.1 used 5, 10, 15 Hz
    damping_low, damping_high : damping ratios of the family (sec. 1.3: "normally less than 0.1";
        the brief's 0.05-0.2); the NLP takes the extremes, the verification adds Table 5.1's 0.1
    amplitude_tolerance_db : |20 log10 |T(jw)|| over the band [dB]
    phase_tolerance_deg : |phase lag| over the band [deg] (a lead is as wrong as a lag)
    tracked_signal : "compensated" (the accelerometer after its compensator, what the rig measured
        and Table 5.1 compares, sec. 4.9) or "link" (the true link acceleration)
    accelerometer_range_v : the accelerometer signal stays within the A/D input range, +-10 V
        (Table 4.4)
    pulse_torque_nm, pulse_width_s : the generator's pulses (sec. 2.2: 3000 N m, 0.1 % of the 3 s period)
    n_band_points : frequency rows of the tracking constraints (log grid over the band)
    max_lead_ratio : tau_z / tau_p at most this; sec. 3.3.2's "not more than 10 times" on the
        amplification of input noise, applied to the lead's high-frequency gain
    min_lead_filter_s : tau_p at least this: the rig's compensator ran at 1 ms (Table 4.4)
    motor_dead_band_pa : half-width of the motor's dead zone on the load pressure [Pa] that the
        design must tolerate (the verification simulates it); Table 4.2's stall torques fit a
        breakaway of about 1.3 bar (design.systems.flexjoint_sim), and the thesis blames the
        dead zone for Table 5.1 (sec. 5.5)
    max_dead_band_fraction : the dead band at most this fraction of every joint's peak load
        pressure: the linear model cannot see the dead zone, so the NLP keeps the signal well above
        it, and raises the lower bound of its amplitude rows by the dead zone's loss at this
        fraction (:attr:`dead_zone_loss_db`, 0.04: 0.94 dB)
    dead_band_inverse_error : 1 (the default): no dead-zone inverse, the thesis's loop; below 1: the
        compensator adds a dead-zone inverse whose estimate of the band is off by up to this
        fraction, so that only this fraction of the band is left for the rows above to tolerate
        (:attr:`residual_dead_band_pa`); the verification simulates both ends of the estimate
    """

    min_frequency_hz: float = 5.0
    max_frequency_hz: float = 15.0
    family_frequencies_hz: tuple = (5.0, 10.0, 15.0)
    damping_low: float = 0.05
    damping_high: float = 0.2
    amplitude_tolerance_db: float = 1.0
    phase_tolerance_deg: float = 20.0
    tracked_signal: str = "compensated"
    accelerometer_range_v: float = 10.0
    pulse_torque_nm: float = 3000.0
    pulse_width_s: float = 0.003
    n_band_points: int = 16
    max_lead_ratio: float = 10.0
    min_lead_filter_s: float = 1.0e-3
    motor_dead_band_pa: float = 1.3e5
    max_dead_band_fraction: float = 0.04
    dead_band_inverse_error: float = 1.0

    def __post_init__(self):
        own = "FlexJointRequirements"
        check_range(own, "min_frequency_hz", self.min_frequency_hz, low=0.0)
        check_range(own, "max_frequency_hz", self.max_frequency_hz, low=self.min_frequency_hz, high=100.0)
        check_range(own, "damping_low", self.damping_low, low=0.0, high=1.0)
        check_range(own, "damping_high", self.damping_high, low=self.damping_low, high=1.0, low_inclusive=True)
        check_range(own, "amplitude_tolerance_db", self.amplitude_tolerance_db, low=0.0, high=20.0)
        check_range(own, "phase_tolerance_deg", self.phase_tolerance_deg, low=0.0, high=90.0)
        check_range(own, "accelerometer_range_v", self.accelerometer_range_v, low=0.0)
        check_range(own, "pulse_torque_nm", self.pulse_torque_nm, low=0.0)
        check_range(own, "pulse_width_s", self.pulse_width_s, low=0.0, high=0.1)
        check_range(own, "n_band_points", self.n_band_points, low=2, high=400, low_inclusive=True)
        check_range(own, "max_lead_ratio", self.max_lead_ratio, low=1.0, high=1000.0, low_inclusive=True)
        check_range(own, "min_lead_filter_s", self.min_lead_filter_s, low=0.0, high=0.1)
        check_range(own, "motor_dead_band_pa", self.motor_dead_band_pa, low=0.0, high=50e5, low_inclusive=True)
        check_range(own, "max_dead_band_fraction", self.max_dead_band_fraction, low=0.0, high=0.3)
        check_range(own, "dead_band_inverse_error", self.dead_band_inverse_error, low=0.0, high=1.0,
                    low_inclusive=True)
        if self.tracked_signal not in TRACKED_SIGNALS:
            raise ValueError(f"{own}.tracked_signal = {self.tracked_signal!r} is not allowed; choose one of: "
                             f"{', '.join(TRACKED_SIGNALS)}")
        for f in self.family_frequencies_hz:
            check_range(own, "family_frequencies_hz", f, low=0.0, high=100.0)

    @property
    def residual_dead_band_pa(self) -> float:
        """The part of the dead band the design must tolerate [Pa]: all of it without an inverse,
        the inverse's error with one."""
        return self.motor_dead_band_pa * self.dead_band_inverse_error

    def inverse_estimates_pa(self) -> tuple[float, ...]:
        """The dead-zone inverse's band estimates the verification simulates: none without an
        inverse, else both ends of its error (under- and over-compensated) [Pa]."""
        if self.dead_band_inverse_error >= 1.0 or self.motor_dead_band_pa == 0.0:
            return (0.0,)
        e = self.dead_band_inverse_error
        return (self.motor_dead_band_pa * (1.0 - e), self.motor_dead_band_pa * (1.0 + e))

    @property
    def dead_zone_loss_db(self) -> float:
        """Gain lost in the dead zone at the largest allowed band fraction, in dB (>= 0).

        A sinusoid of amplitude A loses N = (4/pi) delta/A to first order (describing function);
        weighted by the energy of a decaying envelope A0 e^(-sigma t) the loss doubles,
        (8/pi) delta/A0, which is what the nonlinear verification measures at the resonance
        (0.94 dB at 4 %, hyde's 5-10 Hz optimum)."""
        if self.residual_dead_band_pa == 0.0:
            return 0.0
        return -20.0 * math.log10(1.0 - 8.0 / math.pi * self.max_dead_band_fraction)

    def frequencies_hz(self) -> tuple[float, ...]:
        """The family's natural frequencies: those given inside the band, plus both band edges."""
        inside = {float(f) for f in self.family_frequencies_hz if self.min_frequency_hz <= f <= self.max_frequency_hz}
        return tuple(sorted(inside | {float(self.min_frequency_hz), float(self.max_frequency_hz)}))

    def design_dampings(self) -> tuple[float, ...]:
        """The family's damping ratios in the NLP: ``damping_low`` and ``damping_high``."""
        return tuple(sorted({float(self.damping_low), float(self.damping_high)}))

    def verification_dampings(self) -> tuple[float, ...]:
        """The extremes and, when inside, Table 5.1's 0.1."""
        extra = {0.1} if self.damping_low <= 0.1 <= self.damping_high else set()
        return tuple(sorted(set(self.design_dampings()) | extra))

    def family(self, dampings=None) -> list[tuple[float, float]]:
        """[(natural frequency Hz, damping ratio), ...] of the joints to reproduce."""
        return [(f, z) for f in self.frequencies_hz() for z in (dampings or self.design_dampings())]

    def band_grid_rad_s(self, n: int | None = None) -> np.ndarray:
        """Log-spaced tracking rows [rad/s] over the band, ``n`` of them (default ``n_band_points``)."""
        return flexjoint_tracking.band_grid_rad_s(self.min_frequency_hz, self.max_frequency_hz, n or self.n_band_points)

    def signal(self) -> PulsePair:
        """The generator's pulse pair with this torque [N m] and width [s], the thesis's timing (sec. 2.2)."""
        return PulsePair(self.pulse_torque_nm, self.pulse_width_s, THESIS_SIGNAL.period_s,
                         THESIS_SIGNAL.second_pulse_delay_s)


@dataclass(frozen=True)
class DesignMargins:
    """Reserves the optimiser keeps: its tracking rows sit on a grid (the verification checks a
    finer one), its peaks come from the linear loop at 3 ms samples with a smooth max (the
    verification simulates the nonlinear loop, dead zone on, at a finer step)."""

    amplitude_db: float = 0.25
    """0.1 dB for the grid, plus 0.15 dB for the dead zone's loss beyond its first-order estimate
    (dead_zone_loss_db): the verification measured 0.13 dB more on the 5-6 Hz optimum."""
    phase_deg: float = 2.5  # the dead zone adds about 1 deg at the resonance (verification, 10 Hz, zeta 0.05)
    peak_fraction: float = 0.95


PEAK_SHARPNESS = 100.0
"""Kreisselmeier-Steinhauser sharpness on signals normalised by their limit: the smooth max
overestimates the sampled max by at most log(2 n) / 100 (8 % for 2000 samples, about 2 % for a
sinusoid's few samples near its crest)."""
RESPONSE_WINDOW_S = 2.0
"""Both pulses of the pair and Table 5.1's 1.4-2.0 s window."""
MAX_RESPONSE_DT_S = 3e-3
"""Longest sample time of the linear responses.  The pulses are piecewise constant, so a sample
time that divides the pulse width (3 ms, sec. 2.2) holds the torque exactly; 3 ms still gives
more than 18 samples a period at 18 Hz (a sampled crest is within 1.5 % of the true one, inside
DesignMargins.peak_fraction), and a third of the 1 ms samples makes the NLP three times faster."""
RESPONSE_SUBSTEPS = 16
"""RK4 sub-steps per sample (0.19 ms at 3 ms: h omega = 0.13 at a 114 Hz valve)."""


def response_dt_s(req: "FlexJointRequirements") -> float:
    """The sample time of the linear responses: the pulse width divided into steps of at most
    MAX_RESPONSE_DT_S."""
    n = max(1, math.ceil(req.pulse_width_s / MAX_RESPONSE_DT_S - 1e-9))
    return req.pulse_width_s / n


def smooth_peak(values, sharpness: float = PEAK_SHARPNESS):
    """Kreisselmeier-Steinhauser max of |values| (a row vector): >= the max, by <= log(2n)/sharpness."""
    both = ca.horzcat(values, -values)
    top = ca.mmax(both)
    return top + ca.log(ca.sum2(ca.exp(sharpness * (both - top)))) / sharpness


# --- decision variables -----------------------------------------------------------------------
HARDWARE_VARIABLES = ("valve_no_load_flow_m3_s", "valve_rated_pressure_pa", "supply_pressure_pa",
                      "motor_displacement_m3_rad")
COMPENSATOR_VARIABLES = {"comp_gain_s": "gain_s", "comp_time_constant_s": "time_constant_s",
                         "comp_pole_rad_s": "pole_rad_s", "lead_time_constant_s": "lead_time_constant_s",
                         "lead_filter_s": "lead_filter_s"}


def decision_variables(req: FlexJointRequirements) -> list[Variable]:
    """Bounds, scales and units.  Hardware bounds: a valve of 60 cm^3/s (about 1 US gal/min, the
    small end of two-stage servovalves) to 2000 cm^3/s; rated pressure 35-310 bar; supply up to the
    pump's dead-head 172.5 bar (sec. 4.2); a motor of 3-60 cm^3/rad around Table 4.2's 13.36."""
    return [
        Variable("valve_no_load_flow_m3_s", 60 * CM3, 2000 * CM3, 300 * CM3, "valve rated no-load flow Q_r (Table 4.1)",
                 "cm^3/s", 1e6),
        Variable("valve_rated_pressure_pa", 35 * BAR, 310 * BAR, 100 * BAR,
                 "valve rated load pressure P_r: K_v = P_r / 10 mA (Table 4.1)", "bar", 1e-5),
        Variable("supply_pressure_pa", 20 * BAR, 172.5 * BAR, 100 * BAR, "supply pressure P_s (sec. 4.2)", "bar", 1e-5),
        Variable("motor_displacement_m3_rad", 3 * CM3, 60 * CM3, 15 * CM3, "motor displacement D_m (Table 4.2)",
                 "cm^3/rad", 1e6),
        Variable("comp_gain_s", 1e-3, 0.5, 0.025, "compensator: model gain K (K_OL of eq. 3.14)", "s"),
        Variable("comp_time_constant_s", 0.0, 0.5, 0.05, "compensator: zero time constant tau (tau_o of eq. 3.14)", "s"),
        Variable("comp_pole_rad_s", 0.0, 30.0, 1.0, "compensator: pole eps (sec. 3.3.2)", "rad/s"),
        Variable("lead_time_constant_s", 0.0, 0.05, 5e-3, "lead zero time constant tau_z", "ms", 1e3),
        Variable("lead_filter_s", req.min_lead_filter_s, 0.05, 2e-3, "lead pole time constant tau_p", "ms", 1e3),
    ]


def split_values(values: dict, base: SimulatorParams, rule: ValveSizeRule):
    """(simulator params, compensator) of a design; the valve bandwidth follows its flow by ``rule``."""
    q = values["valve_no_load_flow_m3_s"]
    sim = base.with_values(valve_no_load_flow_m3_s=q, valve_rated_pressure_pa=values["valve_rated_pressure_pa"],
                           supply_pressure_pa=values["supply_pressure_pa"],
                           motor_displacement_m3_rad=values["motor_displacement_m3_rad"],
                           valve_natural_frequency_hz=rule.bandwidth_hz(q))
    comp = LeadInverseCompensator(**{f: values[k] for k, f in COMPENSATOR_VARIABLES.items()})
    return sim, comp


def design_values(sim: SimulatorParams, comp: LeadInverseCompensator) -> dict[str, float]:
    """The design's decision values {name: value} [SI], the inverse of :func:`split_values`."""
    out = {k: float(getattr(sim, k)) for k in HARDWARE_VARIABLES}
    out.update({k: float(getattr(comp, f)) for k, f in COMPENSATOR_VARIABLES.items()})
    return out


def hydraulic_power_w(sim: SimulatorParams):
    """The objective: P_s x Q_r [W], the valve's rated flow at the supply pressure."""
    return fluid.hydraulic_power_w(sim.valve_no_load_flow_m3_s, sim.supply_pressure_pa)


THESIS_HARDWARE = SimulatorParams()
"""Tables 4.1-4.2 and sec. 4.2: Moog 15-010 (902 cm^3/s, 207 bar, 60 Hz), 86.25 bar, MPJ-22-1V."""


# --- peaks of the linear loop -----------------------------------------------------------------
PEAK_ROWS = (
    # (group name, monitored signal, limit key, unit shown, description)
    ("peak load pressure / motor rating", "load_pressure_pa", "motor", "Table 4.2: 69 bar"),
    ("peak load pressure / valve rating", "load_pressure_pa", "valve", "Table 4.1: the valve's rated load pressure"),
    ("peak command / D/A range", "command_v", "command", "Table 4.4: +-10 V"),
    ("peak valve command / supply", "valve_command_pa", "supply", "sec. 4.2: the valve cannot ask for more than Ps"),
    ("peak valve pressure / supply", "valve_pressure_pa", "supply", "sec. 4.2: nor deliver more"),
    ("peak accelerometer / A/D range", "raw_v", "accelerometer", "Table 4.4: +-10 V A/D input"),
)


def peak_limits(sim: SimulatorParams, req: FlexJointRequirements) -> dict:
    """{limit key of PEAK_ROWS: limit}: motor and valve rated pressures [Pa], D/A range [V],
    supply pressure [Pa], accelerometer A/D range [V]."""
    inverse = flexjoint_sim.dead_band_inverse_offset_v(sim.with_values(dead_band_inverse_pa=max(req.inverse_estimates_pa())))
    return {"motor": sim.motor_rated_pressure_pa, "valve": sim.valve_rated_pressure_pa,
            "command": sim.command_limit_v - inverse,  # the linear loop's command leaves room for the inverse
            "supply": sim.supply_pressure_pa, "accelerometer": req.accelerometer_range_v}


def linear_responses(sim: SimulatorParams, comp: LeadInverseCompensator, req: FlexJointRequirements, family=None):
    """{(f_n, zeta): monitored signals [len(MONITORED) x n] as numpy arrays} of the linear loop for
    the pulse pair over RESPONSE_WINDOW_S at :func:`response_dt_s` (numbers only; the NLP uses
    :func:`peak_function`, the same computation reduced to its smooth peaks)."""
    dt = response_dt_s(req)
    u = torque_samples(req.signal(), RESPONSE_WINDOW_S, dt)
    lin, resp = closed_loop_linearization(), linear_response_function(len(u))
    out = {}
    for f, z in family or req.family():
        a, b, c = lin(FlexJointParams.from_frequency(f, z).to_list(), sim.to_list(), comp.to_list())
        m, nn = linear_step_matrices(a, b, dt, RESPONSE_SUBSTEPS)
        out[(f, z)] = np.array(resp(m, nn, c, ca.DM(u).T))
    return out


PEAK_SIGNALS = tuple(MONITORED.index(signal) for _, signal, _, _ in PEAK_ROWS)


@lru_cache(maxsize=None)
def peak_function(torque: tuple, dt_s: float) -> ca.Function:
    """(gen, sim, comp params, limits[len(PEAK_ROWS)]) -> smooth peaks of |signal| / limit, one per
    PEAK_ROWS, of the linear loop driven by the torque samples ``torque`` (``dt_s`` apart).

    One Function, so that Ipopt's Jacobian is a few adjoint sweeps through the samples rather than
    the Jacobian of every sample.
    """
    pg, ps, pc = ca.MX.sym("gen", flexjoint.N_PARAMS), ca.MX.sym("sim", flexjoint_sim.N_PARAMS), ca.MX.sym("comp", N_COMP)
    limits = ca.MX.sym("limits", len(PEAK_ROWS))
    a, b, c = closed_loop_linearization()(pg, ps, pc)
    m, nn = linear_step_matrices(a, b, dt_s, RESPONSE_SUBSTEPS)
    y = linear_response_function(len(torque))(m, nn, c, ca.DM(torque).T)
    peaks = [smooth_peak(y[k, :] / limits[i]) for i, k in enumerate(PEAK_SIGNALS)]
    return ca.Function("flexjoint_peaks", [pg, ps, pc, limits], [ca.vertcat(*peaks)],
                       ["gen", "sim", "comp", "limits"], ["peaks"])


# --- the problem ------------------------------------------------------------------------------
@dataclass
class FlexJointProblem:
    """The co-design NLP (run it with :func:`optimize`).

    ``bounds`` narrows decision variables, {name: (lower, upper)} in SI; equal bounds fix one.
    """

    params: SimulatorParams = field(default_factory=SimulatorParams)
    requirements: FlexJointRequirements = field(default_factory=FlexJointRequirements)
    rule: ValveSizeRule = field(default_factory=ValveSizeRule)
    margins: DesignMargins = field(default_factory=DesignMargins)
    bounds: dict = field(default_factory=dict)

    def variables(self) -> list[Variable]:
        """The decision variables, narrowed by ``bounds``."""
        return narrowed(decision_variables(self.requirements), self.bounds)

    def build(self):
        """(VariableSet, objective, ConstraintSet) of the NLP, for :func:`optimize.codesign.run_codesign`.

        Also sets ``outputs``: hydraulic power [W], valve bandwidth [Hz], droop [bar per cm^3/s] and
        the compensator's high-frequency gain [-].  ValueError when the dead zone's loss leaves no
        amplitude band.
        """
        req, mar = self.requirements, self.margins
        variables = VariableSet(self.variables())
        sim, comp = split_values(variables.symbols(), self.params, self.rule)
        cons = ConstraintSet()
        grid = req.band_grid_rad_s()
        labels = [f"{w / 2 / math.pi:.3g} Hz" for w in grid]
        amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, comp, req.tracked_signal),
                                                     grid)
        a_tol, p_tol = req.amplitude_tolerance_db - mar.amplitude_db, req.phase_tolerance_deg - mar.phase_deg
        if req.dead_zone_loss_db >= 2.0 * a_tol:
            raise ValueError(f"FlexJointRequirements.max_dead_band_fraction = {req.max_dead_band_fraction!r} loses "
                             f"{req.dead_zone_loss_db:.3g} dB in the dead zone, more than the amplitude band "
                             f"+-{a_tol:.3g} dB (tolerance less margin) holds; allowed: a fraction whose loss is "
                             f"below {2.0 * a_tol:.3g} dB")
        cons.add("amplitude error", ca.vertcat(*amp), -a_tol + req.dead_zone_loss_db, a_tol, "dB", 1.0, labels,
                 f"20 log10 |T(jw)| of the {req.tracked_signal} signal over the band (lower bound raised by the "
                 f"dead zone's loss, {req.dead_zone_loss_db:.2g} dB)")
        cons.add("phase lag", ca.vertcat(*lag), -p_tol, p_tol, "deg", 10.0, labels, "-arg T(jw) over the band")
        family = req.family()
        dt = response_dt_s(req)
        torque = tuple(float(v) for v in torque_samples(req.signal(), RESPONSE_WINDOW_S, dt))
        peaks_fn = peak_function(torque, dt).map(len(family))
        limits = peak_limits(sim, req)
        gens = ca.horzcat(*[ca.DM(FlexJointParams.from_frequency(f, z).to_list()) for f, z in family])
        peaks = peaks_fn(gens, ca.repmat(ca.vertcat(*sim.to_list()), 1, len(family)),
                         ca.repmat(ca.vertcat(*comp.to_list()), 1, len(family)),
                         ca.repmat(ca.vertcat(*[limits[key] for _, _, key, _ in PEAK_ROWS]), 1, len(family)))
        member_labels = [f"{f:g} Hz, zeta {z:g}" for f, z in family]
        for i, (name, _, _, note) in enumerate(PEAK_ROWS):
            cons.add(name, peaks[i, :].T, -np.inf, mar.peak_fraction, "-", 1.0, member_labels,
                     f"smooth max over the pulse pair of |signal| / limit ({note}), linear loop")
        if req.residual_dead_band_pa > 0.0:
            load = PEAK_ROWS.index(next(r for r in PEAK_ROWS if r[2] == "motor"))
            cons.add("dead band / peak load pressure", req.residual_dead_band_pa / (peaks[load, :].T * limits["motor"]),
                     -np.inf, req.max_dead_band_fraction, "-", 0.01, member_labels,
                     "the motor's dead zone a small part of every joint's signal (linear loop)")
        cons.add("lead ratio", comp.lead_time_constant_s - req.max_lead_ratio * comp.lead_filter_s, -np.inf, 0.0, "s",
                 1e-3, ["tau_z - max_lead_ratio tau_p"], "sec. 3.3.2: high-frequency gain at most 10 times")
        self.outputs = {"hydraulic_power_w": hydraulic_power_w(sim),
                        "valve_bandwidth_hz": sim.valve_natural_frequency_hz,
                        "valve_droop_bar_per_cm3_s": sim.valve_droop_pa_s_m3 * CM3 / BAR,
                        "compensator_high_frequency_gain": comp.high_frequency_gain}
        return variables, hydraulic_power_w(sim), cons

    def initial_guess(self) -> dict[str, float]:
        """The thesis's hardware (Tables 4.1-4.2, 86.25 bar) and sec. 5.4.3's full inverse of
        0.4 s / (s + 15.71), the lead off."""
        sim = self.params.with_values(**{k: getattr(THESIS_HARDWARE, k) for k in HARDWARE_VARIABLES})
        comp = LeadInverseCompensator.thesis_inverse()
        comp = replace(comp, lead_time_constant_s=max(comp.lead_filter_s, self.requirements.min_lead_filter_s),
                       lead_filter_s=max(comp.lead_filter_s, self.requirements.min_lead_filter_s))
        return design_values(sim, comp)


@dataclass
class CodesignOutcome(SolvedRun):
    """A flexible-joint co-design run: the problem, Ipopt's outcome, the simulator and compensator
    it found and the outputs there."""

    problem: FlexJointProblem
    solve: SolveOutcome
    params: SimulatorParams
    compensator: LeadInverseCompensator
    outputs: dict = field(default_factory=dict)
    attempts: list = field(default_factory=list)


POWER_SCALE_W = 1e3


def optimize(problem: FlexJointProblem, options: SolverOptions = SolverOptions(), initial: dict | None = None,
             fallback_exact: bool = True) -> CodesignOutcome:
    """Solve the NLP (optimize.codesign.run_codesign: L-BFGS, exact retry) and split the optimum."""
    run = run_codesign(problem, options, initial, fallback_exact, objective_scale=POWER_SCALE_W)
    sim, comp = split_values(run.solve.values, problem.params, problem.rule)
    return CodesignOutcome(problem, run.solve, sim, comp, run.outputs, run.attempts)
