"""Forwarder cabin on the active damping rig: upper frame on four flow-controlled cylinders.

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, "Active damping of a forwarder cabin", KTH
MSc thesis MMK 2016:13, for Komatsu Forest), cited as "the thesis" below.  The rig (secs. 2.3,
3.1.2): a lower frame bolted to a Stewart platform, an upper frame carrying the cabin, three
steel bars leaving only heave, roll and pitch between them, and four asymmetric cylinders of
0.2 m stroke at the corners, each metered by a pressure-compensated flow-command valve.

One nonlinear model, :func:`dynamics`, serves simulation and (by exact Jacobians,
:func:`linearization_function`) the frequency-domain work.  States: the upper frame's absolute
heave, roll and pitch and their rates (a rigid body with the cabin's mass, inertia and a centre
of gravity above the frame), the oil-spring force of each cylinder and the flow each valve
delivers.  Inputs: the four flow commands as they reach the valves (after the command delay,
which the simulation applies with a buffer and the linearisation with a Pade approximant),
and the lower frame's pose and rates, the disturbance.

The lower frame is taken to rotate about the same axes as the upper one (the Stewart rig's
roll in the thesis's tests, sec. 4.2), so the relative pose is the difference of the two poses
and the three bars carry every horizontal force.  Small-angle inertia (a constant mass matrix
about the frame centre O), exact gravity moment m g h sin(theta) of the raised centre of
gravity, exact cylinder kinematics (:mod:`design.systems.cabin_geometry`).

What the thesis does not give is a field of :class:`CabinParams` with the reason for its value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca

from design.components.fluid import Fluid
from design.contract.system import Declared, quantity
from design.smooth import step
from design.systems import cabin_geometry as geo
from design.systems import cabin_hydraulics as hyd
from design.vector_form import VectorForm

GRAVITY_M_S2 = 9.80665
LPM = 1e-3 / 60.0  # one litre per minute in m^3/s

STATE_NAMES = ("heave_m", "roll_rad", "pitch_rad", "heave_rate_m_s", "roll_rate_rad_s", "pitch_rate_rad_s",
               "force1_n", "force2_n", "force3_n", "force4_n",
               "flow1_m3_s", "flow2_m3_s", "flow3_m3_s", "flow4_m3_s")
INPUT_NAMES = ("command1_m3_s", "command2_m3_s", "command3_m3_s", "command4_m3_s",
               "lower_heave_m", "lower_roll_rad", "lower_pitch_rad",
               "lower_heave_rate_m_s", "lower_roll_rate_rad_s", "lower_pitch_rate_rad_s")
N_STATES, N_INPUTS = len(STATE_NAMES), len(INPUT_NAMES)
POSE, RATE, FORCE, FLOW = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 14)
COMMAND, LOWER_POSE, LOWER_RATE = slice(0, 4), slice(4, 7), slice(7, 10)

_STROKE_M = 0.2


@dataclass(frozen=True)
class CabinParams(VectorForm, Declared):
    """Hardware of the cabin damping rig in SI units (thesis values where it gives one).

    Each field is a declared quantity (design.contract.system): its unit, its plausible range (a
    value outside is a typo or a unit slip, not a design) and its meaning, so that the table is
    also the cabin system's ``Parameters``.  Fields may hold CasADi symbols (the co-design's
    rig); those are checked where they get a value.
    """

    stroke_m: float = quantity(_STROKE_M, "m", 0.02, 1.0, "cylinder stroke (sec. 2.3)")
    """0.2 m per cylinder (sec. 2.3)."""
    frame_width_m: float = quantity(_STROKE_M / math.sin(math.radians(11.0)), "m", 0.3, 3.0, "width between the cylinder axes, the roll lever")
    """w between cylinder axes (roll lever).  Not in the text: chosen so that one side fully out
    and the other fully in gives the thesis's 11 deg maximum roll (sec. 3.2.4, eq. 19):
    w = 0.2 / sin(11 deg) = 1.048 m, a plausible forwarder cab-mount spacing."""
    frame_length_m: float = quantity(_STROKE_M / math.sin(math.radians(6.0)), "m", 0.3, 4.0, "length between the cylinder axes, the pitch lever")
    """l between cylinder axes (pitch lever), from the 6 deg maximum pitch the same way
    (sec. 3.2.4, eq. 20): 0.2 / sin(6 deg) = 1.913 m."""
    cog_height_m: float = quantity(0.7, "m", 0.0, 2.0, "cabin centre of gravity above the upper frame (sec. 6)")
    """Cabin centre of gravity above the upper frame: "approximately 70 cm" (sec. 6)."""
    cabin_mass_kg: float = quantity(1300.0, "kg", 50.0, 5000.0, "cabin and upper frame")
    """Cabin and upper frame; not in the text (the rig carried a seat undercarriage, sec. 6).
    A forwarder cab weighs about 1000-1500 kg; the middle is taken."""
    roll_gyration_m: float = quantity(0.6, "m", 0.05, 2.0, "roll radius of gyration about the centre of gravity")
    """Roll radius of gyration about the centre of gravity: a 1.6 m wide, 1.8 m tall box has
    sqrt((1.6^2 + 1.8^2) / 12) = 0.7 m; a little less for a cab whose glass is light."""
    pitch_gyration_m: float = quantity(0.65, "m", 0.05, 2.0, "pitch radius of gyration about the centre of gravity")
    """Pitch radius of gyration about the centre of gravity (a 1.9 m long cab, same reasoning)."""
    bore_m: float = quantity(0.080, "m", 0.01, 0.3, "the rig's piston diameter (a design variable of the co-design)")
    """Piston diameter (A_a = 50.3 cm^2).  Not in the text (appendix A's drawing is lost): an
    ISO 3320 bore that makes the 90 L/min spool (x 1.1, eq. 10) extend at 0.33 m/s, so that
    fig. 12's 0.3 m/s fits and the 1 Hz test at 6 deg (0.35 m/s) would be "out of the range
    that the cylinders can reach with the current flow limitations" (sec. 4.2)."""
    rod_m: float = quantity(0.045, "m", 0.005, 0.25, "the rig's rod diameter (a design variable of the co-design)")
    """Rod diameter (A_b = 34.4 cm^2, alpha = A_b / A_a = 0.68), an ISO 3320 rod for the bore."""
    line_volume_m3: float = quantity(0.4e-3, "m^3", 0.0, 0.02, "oil between valve and each port")
    """Oil between valve and each port: 2 m of 16 mm hose."""
    bulk_modulus_pa: float = quantity(Fluid().bulk_modulus_pa, "Pa", 1e7, 2.5e9, "effective bulk modulus, hose compliance included")
    """Effective bulk modulus with hose compliance (hyde's default oil, design/components/fluid.py)."""
    meter_out_conductance_m3_s_pa: float = quantity(4.0e-10, "m^3/(s Pa)", 1e-13, 1e-7, "dQ/dp of the drained chamber's meter-out orifice")
    """K_out = dQ/dp of the drained chamber's meter-out orifice: 45 L/min (half the rating) at a
    1 MPa drop, linearised (Q / (2 dp)).  It damps the oil column: about 0.1-0.25 of critical
    on the roll mode (not in the thesis; typical of a compensated mobile valve)."""
    valve_rated_flow_m3_s: float = quantity(90.0 * LPM, "m^3/s", 1.0 * LPM, 1000.0 * LPM, "the rig's spool rating, the command limit (sec. 4.1.2)")
    """Spool rating 90 L/min (sec. 4.1.2), used as the command limit."""
    valve_extend_gain: float = quantity(1.1, "1", 0.1, 10.0, "valve gain k of G_ve, extending (eq. 10)")
    """k of G_ve = 1.1 / (0.09 s + 1), eq. 10 (four-cylinder rig, mean of the four valves)."""
    valve_extend_time_constant_s: float = quantity(0.09, "s", 1e-3, 5.0, "valve time constant of G_ve, extending (eq. 10)")
    valve_retract_gain: float = quantity(0.9, "1", 0.1, 10.0, "valve gain k of G_vr, retracting (eq. 11)")
    """k of G_vr = 0.9 / (0.08 s + 1), eq. 11."""
    valve_retract_time_constant_s: float = quantity(0.08, "s", 1e-3, 5.0, "valve time constant of G_vr, retracting (eq. 11)")
    command_delay_s: float = quantity(0.08, "s", 0.0, 1.0, "nominal command-to-motion delay (sec. 3.2.3), used in whole ms")
    """Command-to-motion delay, 80 +- 10 ms (sec. 3.2.3): CAN bus, spool start and dead band."""
    low_flow_threshold_m3_s: float = quantity(2.5 * LPM, "m^3/s", 1e-3 * LPM, 100.0 * LPM, "command below which the flow accuracy suffers (sec. 4.1.2)")
    """Below about 2.5 L/min "the flow accuracy suffered" (sec. 4.1.2)."""
    low_flow_deadband_m3_s: float = quantity(1.0 * LPM, "m^3/s", 0.0, 100.0 * LPM, "commands below this move nothing on average")
    """Commands below this move nothing on average; not in the text: fig. 20's 0.84 L/min
    command gave an oscillation, not a motion, and 2.04 L/min a poor one."""
    leakage_drift_m_s: float = quantity(0.015 / 55.0, "m/s", -0.01, 0.01, "rise of a cylinder behind a closed valve (sec. 5)")
    """A closed valve lets each cylinder rise about 15 mm in 55 s (sec. 5)."""
    friction_extend_viscous_ns_m: float = quantity(5000.0, "N s/m", 0.0, 1e6, "viscous friction sigma of eq. 31, extending")
    """sigma of eq. 31.  The fitted values of fig. 21 are lost from the text; its axes span
    +-2 kN at +-0.15 m/s.  The defaults give 0.8 kN at breakaway and 1.2 kN at 0.15 m/s."""
    friction_extend_coulomb_n: float = quantity(400.0, "N", 0.0, 1e5, "Coulomb friction F_c0 of eq. 31, extending")
    friction_extend_static_n: float = quantity(400.0, "N", 0.0, 1e5, "static friction F_s0 of eq. 31, extending")
    """F_s0 extend is "almost twice" F_s0 retract (sec. 4.1.3)."""
    friction_extend_stribeck_m_s: float = quantity(0.02, "m/s", 1e-5, 1.0, "Stribeck velocity of eq. 31, extending")
    friction_retract_viscous_ns_m: float = quantity(5000.0, "N s/m", 0.0, 1e6, "viscous friction sigma of eq. 31, retracting")
    friction_retract_coulomb_n: float = quantity(400.0, "N", 0.0, 1e5, "Coulomb friction F_c0 of eq. 31, retracting")
    friction_retract_static_n: float = quantity(200.0, "N", 0.0, 1e5, "static friction F_s0 of eq. 31, retracting")
    friction_retract_stribeck_m_s: float = quantity(0.02, "m/s", 1e-5, 1.0, "Stribeck velocity of eq. 31, retracting")

    def __post_init__(self):
        check(self)

    # --- derived quantities -----------------------------------------------------------
    def fluid(self) -> Fluid:
        """The oil, with this rig's effective bulk modulus (hose compliance included)."""
        return Fluid(bulk_modulus_pa=self.bulk_modulus_pa)

    @property
    def piston_area_m2(self):
        """Piston-side area A_a = pi bore^2 / 4 [m^2], the extending side."""
        return hyd.piston_area_m2(self)

    @property
    def annulus_area_m2(self):
        """Rod-side area A_b = pi (bore^2 - rod^2) / 4 [m^2], the retracting side."""
        return hyd.annulus_area_m2(self)

    @property
    def cylinder_weight_n(self):
        """The share of the cabin's weight each of the four cylinders carries at rest, m g / 4 [N]."""
        return self.cabin_mass_kg * GRAVITY_M_S2 / 4.0

    @property
    def breakaway_load_n(self):
        """Force one cylinder must give to start extending: its share of the weight plus the
        extend seals' breakaway friction F_c0 + F_s0 (eq. 31 at rest) [N]."""
        return self.cylinder_weight_n + self.friction_extend_coulomb_n + self.friction_extend_static_n

    def mass_matrix(self):
        """diag(m, J_roll, J_pitch) about the frame centre O: J = m (r_g^2 + h^2) [kg, kg m^2]."""
        m, h = self.cabin_mass_kg, self.cog_height_m
        return m, m * (self.roll_gyration_m**2 + h**2), m * (self.pitch_gyration_m**2 + h**2)


def _number(value):
    """float(value), or None for a CasADi symbol (checked where it gets a value)."""
    if isinstance(value, (ca.SX, ca.MX)) and not value.is_constant():
        return None
    return float(value)


def check(p: CabinParams):
    """Raise ValueError naming the field, its value and the allowed range (numbers only)."""
    values = {name: _number(getattr(p, name)) for name in p.names()}
    for name, spec in CabinParams.fields().items():
        v = values[name]
        if v is not None and not spec.low <= v <= spec.high:
            raise ValueError(f"CabinParams.{name} = {v!r} is outside the allowed range [{spec.low:g}, {spec.high:g}]")
    if None not in (values["rod_m"], values["bore_m"]) and values["rod_m"] >= values["bore_m"]:
        raise ValueError(f"CabinParams.rod_m = {values['rod_m']!r} must be smaller than bore_m = {values['bore_m']!r}")
    q_d, q_t = values["low_flow_deadband_m3_s"], values["low_flow_threshold_m3_s"]
    if None not in (q_d, q_t) and q_d >= q_t:
        raise ValueError(f"CabinParams.low_flow_deadband_m3_s = {q_d!r} must be below low_flow_threshold_m3_s = {q_t!r}")


def single_cylinder_rig_valve(valve: int) -> dict:
    """Valve fields identified on the single-cylinder rig (sec. 4.1.1), for ``with_values``.

    Valve 4 with cylinder 4: G_ve = 1.15 / (0.05 s + 1) (eq. 28; its garbled denominator read
    from the text's "the valve 4 has a time constant of 50 ms"), G_vr = 1 / (0.25 s + 1)
    (eq. 29).  Valve 3: time constants 100 ms and 550 ms; its gains are not given, valve 4's
    are kept.
    """
    if valve == 4:
        return {"valve_extend_gain": 1.15, "valve_extend_time_constant_s": 0.05, "valve_retract_gain": 1.0,
                "valve_retract_time_constant_s": 0.25}
    if valve == 3:
        return {"valve_extend_gain": 1.15, "valve_extend_time_constant_s": 0.10, "valve_retract_gain": 1.0,
                "valve_retract_time_constant_s": 0.55}
    raise ValueError(f"valve must be 3 or 4 (the single-cylinder rig's valves, sec. 4.1.1), got {valve!r}")


# --- smoothing -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Smoothing:
    """Transition widths of the non-smooth physics (design.smooth); zeros are exact.

    velocity_m_s : sign and |v| in eq. 31, and the controllers' switch on the reference [m/s]
    flow_m3_s : direction switches (eqs. 8, 10-11), dead band and command limit [m^3/s]
    """

    velocity_m_s: float = 0.0
    flow_m3_s: float = 0.0


EXACT = Smoothing()
SMOOTH = Smoothing(velocity_m_s=5e-3, flow_m3_s=0.2 * LPM)
# The linearisation's: friction exact (at rest its sign has zero slope, only the viscous term
# is left, as on a moving cylinder) and a tiny flow width, so the command limit and the dead
# zones have a defined unit slope at zero.
LINEAR = Smoothing(velocity_m_s=0.0, flow_m3_s=1e-3 * LPM)


# --- the model -------------------------------------------------------------------------------
def cylinder_kinematics(p: CabinParams, z, u):
    """Cylinder positions [m], velocities [m/s] and the Jacobian J (4 x 3) at a state.

    The relative pose is upper minus lower (eqs. 14-17); velocities are J (rates difference).
    """
    rel = z[POSE] - u[LOWER_POSE]
    rel_rate = z[RATE] - u[LOWER_RATE]
    jac = geo.cylinder_jacobian(p.frame_width_m, p.frame_length_m, rel[1], rel[2], exact=True)
    positions = geo.cylinder_positions(p.frame_width_m, p.frame_length_m, rel[0], rel[1], rel[2], exact=True)
    return positions, ca.mtimes(jac, rel_rate), jac


def cylinder_velocities(p: CabinParams, z, u):
    """The four cylinder velocities [m/s] (what the velocity controllers measure)."""
    return cylinder_kinematics(p, z, u)[1]


def dynamics(p: CabinParams, z, u, smoothing: Smoothing = EXACT, branch=None):
    """dz/dt of the cabin rig (states ``STATE_NAMES``, inputs ``INPUT_NAMES``).

    Per cylinder i (direction weights from the signs, or all equal to ``branch``, 1 extend / 0
    retract, for the one-sided linearisations):

        valve      dq/dt = (k g(sat(u)) - q) / tau          eqs. 10-11, sec. 4.1.2
        source     v_s = q / A(sign q) + v_leak             eq. 8, sec. 5
        oil spring dF/dt = (beta A^2 / V) (v_s - v_i)        eqs. 1-2
        force      f_i = F + (A_out^2 / K_out)(v_s - v_i) - F_friction(v_i)   eq. 3, eq. 31

    and the rigid upper frame M qddot = J^T f + (-m g, m g h sin(theta) cos(phi),
    m g h cos(theta) sin(phi)).
    """
    positions, v_cyl, jac = cylinder_kinematics(p, z, u)
    flow, spring = z[FLOW], z[FORCE]
    w_flow = smoothing.flow_m3_s
    d_flow, d_spring, force = [], [], []
    for i in range(geo.N_CYLINDERS):
        command = hyd.low_flow_map(p, hyd.saturate_command(p, u[i], w_flow), w_flow)
        spool_out = step(command, w_flow) if branch is None else branch
        fed_a = step(flow[i], w_flow) if branch is None else branch
        d_flow.append(hyd.valve_flow_rate(p, flow[i], command, spool_out))
        slip = hyd.source_velocity(p, flow[i], fed_a) - v_cyl[i]
        d_spring.append(hyd.oil_stiffness_n_m(p, positions[i], fed_a) * slip)
        friction = hyd.stribeck_friction_n(p, v_cyl[i], smoothing.velocity_m_s, branch)
        force.append(spring[i] + hyd.meter_out_damping_ns_m(p, fed_a) * slip - friction)
    m, j_roll, j_pitch = p.mass_matrix()
    roll, pitch = z[1], z[2]
    weight = m * GRAVITY_M_S2
    gravity = ca.vertcat(-weight, weight * p.cog_height_m * ca.sin(roll) * ca.cos(pitch),
                         weight * p.cog_height_m * ca.cos(roll) * ca.sin(pitch))
    generalised = ca.mtimes(jac.T, ca.vertcat(*force)) + gravity
    accel = ca.vertcat(generalised[0] / m, generalised[1] / j_roll, generalised[2] / j_pitch)
    return ca.vertcat(z[RATE], accel, *d_spring, *d_flow)


def rest_state(p: CabinParams):
    """Frames level, cylinders at mid-stroke, valves closed, each oil spring carrying m g / 4."""
    share = p.cylinder_weight_n
    return ca.vertcat(ca.DM.zeros(6), share, share, share, share, ca.DM.zeros(4))


N_PARAMS = len(CabinParams.names())


@lru_cache(maxsize=None)
def dynamics_function(smoothing: Smoothing = EXACT) -> ca.Function:
    """f(z, u, params) -> dz/dt as a CasADi Function (signs pick each direction)."""
    z, u, pv = ca.SX.sym("z", N_STATES), ca.SX.sym("u", N_INPUTS), ca.SX.sym("params", N_PARAMS)
    rhs = dynamics(CabinParams.from_vector(pv), z, u, smoothing)
    return ca.Function("cabin_dynamics", [z, u, pv], [rhs], ["z", "u", "params"], ["zdot"])


@lru_cache(maxsize=None)
def linearization_function() -> ca.Function:
    """(params, branch) -> (A, B): the exact Jacobian of :func:`dynamics` at :func:`rest_state`.

    ``branch`` 1 takes every valve, chamber and seal in its extend direction, 0 in its retract
    direction.  The dead band is left out (``low_flow_deadband_m3_s`` = 0): it has no slope at
    zero, while a moving cylinder crosses it in a few milliseconds (its describing-function gain
    is 0.984 for a 5 L/min sine and 0.99999 for 50 L/min); the leakage is left out too (:func:`large_signal`);
    the smoothing is :data:`LINEAR`.
    """
    z, u, pv, branch = ca.SX.sym("z", N_STATES), ca.SX.sym("u", N_INPUTS), ca.SX.sym("params", N_PARAMS), ca.SX.sym("branch")
    p = large_signal(CabinParams.from_vector(pv))
    rhs = dynamics(p, z, u, LINEAR, branch)
    jac = ca.Function("cabin_jacobian", [z, u, pv, branch], [ca.jacobian(rhs, z), ca.jacobian(rhs, u)])
    a0, b0 = jac(rest_state(p), ca.DM.zeros(N_INPUTS), pv, branch)
    return ca.Function("cabin_linearization", [pv, branch], [a0, b0], ["params", "branch"], ["A", "B"])


def large_signal(p: CabinParams) -> CabinParams:
    """The parameters the linear model uses: no low-flow dead band and no leakage, so that the
    rest state is an equilibrium (the leak is a constant flow the integral action cancels)."""
    return p.with_values(low_flow_deadband_m3_s=0.0, leakage_drift_m_s=0.0)
