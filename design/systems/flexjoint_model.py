"""The flexible-joint simulator's co-design model (seeds/001, issue 4): the NLP's rows.

What is designed: the hydraulic simulator of chapters 3-4 (servovalve, supply, vane motor) and
its open-loop compensator (:class:`design.control.flexjoint_controllers.LeadInverseCompensator`),
so that the link acceleration measured by the accelerometer reproduces the function generator's
(chapter 2) for a family of joints, 5-15 Hz and damping 0.05-0.2 (sec. 1.3: "damping ratio ...
normally less than 0.1 and the natural frequency between 5 to 15 Hz"; the brief's 0.05-0.2).

Decision variables (SI): the valve's rated no-load flow Q_r and rated load pressure P_r (Table
4.1: 902 cm^3/s, 207 bar), its bandwidth *not* free but following the size by
:class:`ValveSizeRule` (a bigger valve is slower: that is the trade-off); the supply pressure P_s
(sec. 4.2: 86.25 bar), the motor displacement D_m (Table 4.2: 13.36 cm^3/rad); the compensator.
Objective: hydraulic power installed, P_s x Q_r (the valve's rated flow at the supply pressure).

Constraints (:func:`add_rows`), all from one model (``design.systems.flexjoint*``, exact Jacobians):

* per frequency row on a log grid over the band: amplitude error 20 log10 |T(jw)| and phase lag
  -arg T(jw) of the tracking transfer function (the compensated accelerometer over K_con alpha_d,
  :func:`design.systems.flexjoint_tracking.tracking_error`);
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
  by the gain that leaves (the requirements' ``dead_zone_loss_db``).

The nonlinear checks (:mod:`design.systems.flexjoint_checks`) simulate the loop with the motor's
dead zone on, through :func:`closed_loop` too.  ``req`` below is the system's Requirements
(design.systems.flexjoint_system).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from design.components import fluid
from design.contract.variables import Variable
from design.control.flexjoint_controllers import LeadInverseCompensator
from design.integrate import linear_step_matrices
from design.smooth import ks_max
from design.systems import flexjoint, flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams, PulsePair, check_range
from design.systems.flexjoint_sim import EXACT, SimulatorParams, Smoothing

BAR = 1e5
CM3 = 1e-6

THESIS_SIGNAL = flexjoint_tracking.THESIS_SIGNAL
"""+-3000 N m, 3 ms pulses at 0 and 1.5 s, period 3 s (sec. 2.2, Fig. 2.3)."""


# --- the valve family -------------------------------------------------------------------------
@dataclass(frozen=True)
class ValveSizeRule:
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
STATE_SCALE = [1.0] * N_GEN + [1.0, 1.0, 1e-3, 1e6, 4e8, 1.0, 1.0, 1.0] + [1.0, 1.0]
LINEAR_STATES = [k for k in range(N_X) if k != N_GEN + flexjoint_sim.STATE_NAMES.index("friction_state")]
"""The states of the linearised loop: all but the motor friction's, which is off (and inert) there."""
N_LIN = len(LINEAR_STATES)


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
    """(gen, sim, comp params) -> (A, B, C) of :func:`closed_loop` at rest on LINEAR_STATES,
    balanced by STATE_SCALE.

    Exact Jacobians; saturations inactive and the dead zone and the friction left out, as in
    flexjoint_sim.linearization.  With x = D x_hat: A_hat = D^-1 A D, B_hat = D^-1 B, C_hat = C D.
    """
    x, u, pg, ps, pc = _symbols()
    gen, sim = FlexJointParams.from_vector(pg), SimulatorParams.from_vector(ps)
    comp = LeadInverseCompensator.from_vector(pc)
    dx, mon = closed_loop(gen, sim, comp, x, u[0], EXACT, with_dead_zone=False)
    jac = ca.Function("j", [x, u, pg, ps, pc], [ca.jacobian(dx, x), ca.jacobian(dx, u), ca.jacobian(mon, x)])
    a, b, c = jac(ca.DM.zeros(N_X), ca.DM.zeros(1), pg, ps, pc)
    keep = LINEAR_STATES
    a, b, c = a[keep, keep], b[keep, :], c[:, keep]
    scale = ca.DM([STATE_SCALE[k] for k in keep])
    d, d_inv = ca.diag(scale), ca.diag(1.0 / scale)
    return ca.Function("flexjoint_closed_loop_linearization", [pg, ps, pc],
                       [ca.mtimes([d_inv, a, d]), ca.mtimes(d_inv, b), ca.mtimes(c, d)],
                       ["gen", "sim", "comp"], ["A", "B", "C"])


@lru_cache(maxsize=None)
def linear_response_function(n_steps: int) -> ca.Function:
    """(M, N, C, torque[1 x n]) -> monitored signals [len(MONITORED) x n] from rest, sample k before step k."""
    x = ca.SX.sym("x", N_LIN)
    u = ca.SX.sym("u", 1)
    m, nn, c = ca.SX.sym("M", N_LIN, N_LIN), ca.SX.sym("N", N_LIN, 1), ca.SX.sym("C", len(MONITORED), N_LIN)
    step = ca.Function("step", [x, u, m, nn, c], [ca.mtimes(m, x) + nn * u, ca.mtimes(c, x)])
    acc = step.mapaccum("linear_response", n_steps)
    mx, ux = ca.MX.sym("M", N_LIN, N_LIN), ca.MX.sym("u", 1, n_steps)
    nx, cx = ca.MX.sym("N", N_LIN, 1), ca.MX.sym("C", len(MONITORED), N_LIN)
    _, y = acc(ca.DM.zeros(N_LIN), ux, mx, nx, cx)
    return ca.Function("flexjoint_linear_response", [mx, nx, cx, ux], [y], ["M", "N", "C", "torque"], ["y"])


def torque_samples(signal: PulsePair, t_end_s: float, dt_s: float) -> np.ndarray:
    """The generator torque held over each step (value at mid-step), as simulate_tracking does."""
    n = int(round(t_end_s / dt_s))
    return signal.torque_at(np.arange(n) * dt_s + 0.5 * dt_s)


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
the requirements' peak_fraction), and a third of the 1 ms samples makes the NLP three times faster."""
RESPONSE_SUBSTEPS = 16
"""RK4 sub-steps per sample (0.19 ms at 3 ms: h omega = 0.13 at a 114 Hz valve)."""


def response_dt_s(req) -> float:
    """The sample time of the linear responses: the pulse width divided into steps of at most
    MAX_RESPONSE_DT_S."""
    n = max(1, math.ceil(req.pulse_width_s / MAX_RESPONSE_DT_S - 1e-9))
    return req.pulse_width_s / n


def smooth_peak(values, sharpness: float = PEAK_SHARPNESS):
    """Kreisselmeier-Steinhauser max of |values| (a row vector): >= the max, by <= log(2n)/sharpness."""
    return ks_max(ca.horzcat(values, -values), sharpness)


# --- decision variables -----------------------------------------------------------------------
HARDWARE_VARIABLES = ("valve_no_load_flow_m3_s", "valve_rated_pressure_pa", "supply_pressure_pa",
                      "motor_displacement_m3_rad")
COMPENSATOR_VARIABLES = {"comp_gain_s": "gain_s", "comp_time_constant_s": "time_constant_s",
                         "comp_pole_rad_s": "pole_rad_s", "lead_time_constant_s": "lead_time_constant_s",
                         "lead_filter_s": "lead_filter_s"}


def decision_variables(req) -> list[Variable]:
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


def peak_limits(sim: SimulatorParams, req) -> dict:
    """{limit key of PEAK_ROWS: limit}: motor and valve rated pressures [Pa], D/A range [V],
    supply pressure [Pa], accelerometer A/D range [V]."""
    inverse = flexjoint_sim.dead_band_inverse_offset_v(sim.with_values(dead_band_inverse_pa=max(req.inverse_estimates_pa())))
    return {"motor": sim.motor_rated_pressure_pa, "valve": sim.valve_rated_pressure_pa,
            "command": sim.command_limit_v - inverse,  # the linear loop's command leaves room for the inverse
            "supply": sim.supply_pressure_pa, "accelerometer": req.accelerometer_range_v}


def linear_responses(sim: SimulatorParams, comp: LeadInverseCompensator, req, family=None):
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




# --- the rows -------------------------------------------------------------------------------
def add_rows(cons, req, sim: SimulatorParams, comp: LeadInverseCompensator):
    """The NLP's constraint groups for ``req`` on the design (sim, comp) (symbols), each naming
    the check that re-verifies it in the nonlinear loop (design.systems.flexjoint_checks).

    ValueError when the dead zone's loss leaves no amplitude band."""
    grid = req.band_grid_rad_s()
    labels = [f"{w / 2 / math.pi:.3g} Hz" for w in grid]
    amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, comp, req.tracked_signal),
                                                 grid)
    a_tol, p_tol = req.amplitude_tolerance_db - req.amplitude_margin_db, req.phase_tolerance_deg - req.phase_margin_deg
    if req.dead_zone_loss_db >= 2.0 * a_tol:
        raise ValueError(f"Requirements.max_dead_band_fraction = {req.max_dead_band_fraction!r} loses "
                         f"{req.dead_zone_loss_db:.3g} dB in the dead zone, more than the amplitude band "
                         f"+-{a_tol:.3g} dB (tolerance less margin) holds; allowed: a fraction whose loss is "
                         f"below {2.0 * a_tol:.3g} dB")
    cons.add("amplitude error", ca.vertcat(*amp), -a_tol + req.dead_zone_loss_db, a_tol, "dB", 1.0, labels,
             f"20 log10 |T(jw)| of the {req.tracked_signal} signal over the band (lower bound raised by the "
             f"dead zone's loss, {req.dead_zone_loss_db:.2g} dB)", checked_by="amplitude error")
    cons.add("phase lag", ca.vertcat(*lag), -p_tol, p_tol, "deg", 10.0, labels, "-arg T(jw) over the band",
             checked_by="phase lag")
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
        cons.add(name, peaks[i, :].T, -np.inf, req.peak_fraction, "-", 1.0, member_labels,
                 f"smooth max over the pulse pair of |signal| / limit ({note}), linear loop", checked_by=name)
    if req.residual_dead_band_pa > 0.0:
        load = PEAK_ROWS.index(next(r for r in PEAK_ROWS if r[2] == "motor"))
        cons.add("dead band / peak load pressure", req.residual_dead_band_pa / (peaks[load, :].T * limits["motor"]),
                 -np.inf, req.max_dead_band_fraction, "-", 0.01, member_labels,
                 "the motor's dead zone a small part of every joint's signal (linear loop)",
                 checked_by=("amplitude error at the joint", "phase lag at the joint"))
    cons.add("lead ratio", comp.lead_time_constant_s - req.max_lead_ratio * comp.lead_filter_s, -np.inf, 0.0, "s",
             1e-3, ["tau_z - max_lead_ratio tau_p"], "sec. 3.3.2: high-frequency gain at most 10 times",
             checked_by="lead ratio")
