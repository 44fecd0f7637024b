"""Hydraulic simulator of the flexible-joint robot (seeds/001, chapters 3-4).

Signal chain (eq. 3.11, Figs. 3.2 and 4.7), one nonlinear model :func:`dynamics`:

    v_e --D/A +-10 V--> servo-amplifier L di/dt + R i = v_e            (eqs. 3.7-3.10)
        --> pressure-control servovalve, 2nd order, K_v i -> p_v         (eq. 3.1, Table 4.1)
            limited to the supply, |K_v i| <= P_s = 86.25 bar            (sec. 4.2)
        --> load pressure P_L = p_v - R_q D_m omega (the valve's pressure-flow droop)
        --> vane motor and link: I_L alpha = D_m dz(P_L) - beta_m omega  (eqs. 3.2-3.5, Table 4.2)
        --> accelerometer K_con s/(s + 7.85) and compensator (s + 7.85)/(s + 5)  (eqs. 3.13, 4.1)

Modelling choices where the thesis is silent or inconsistent (all kept as parameters):

* The valve's pressure-flow droop R_q = 207 bar / 902 cm^3/s (Table 4.1: rated load pressure over
  no-load flow) makes part of the thesis's "motor viscous damping" beta: the total
  beta = beta_m + R_q D_m^2.  With it and the rest of the chain, beta and I_L follow from the
  identified K_OL = 0.025 s and tau_o = 0.064 s (sec. 3.3.1, eq. 3.14): beta = 24.06 N m s/rad,
  I_L = 1.540 kg m^2, a plausible inertia for the 8.6 kg, 0.46 m elbow link with the wrist
  actuator at its end (Table 4.3: the link alone about its end is 0.61 kg m^2).
* Oil compressibility between valve and motor is left out, as in eq. 3.2: behind the valve's
  droop R_q, 100 cm^3 of oil at 1 GPa gives a lag R_q V_t / (4 beta_e) of about 0.6 ms, well
  above the band of the valve.  (This is why a pressure-control valve shows no hydraulic
  resonance: a flow-control valve would put one near 11 Hz with this inertia.)
* Eq. 3.1's omega_nv is taken as the valve's own 60 Hz (sec. 5.2, Fig. 5.1, blocked load); zeta_v
  = 0.5 (not given) makes the amplifier-plus-valve chain's -3 dB bandwidth about 40 Hz, the
  loaded bandwidth of Fig. 5.2.  The thesis's "third order blocked, second order loaded" is not
  reproduced: in this model the chain is third order in both cases.
* The motor dead band (default 0 = off) is for verification only; Table 4.2's stall torques
  fit T = 11.34e-6 m^3/rad * dP - 1.49 N m almost exactly, i.e. a breakaway of about 1.3 bar,
  a plausible value to try.  The linearisation always leaves it out (at rest its gain is zero).
* The motor's stiction (sec. 6.1: "dead-zone and quite possibly, the presence of stiction,
  hysteresis or material damping in the rotary motor"), default 0 = off: Dahl's friction, one
  state q in (-1, 1), :func:`friction_rate`.  Below a slip of ``motor_presliding_rad`` the vane
  sticks elastically (stiffness F_c / presliding), beyond it the friction torque saturates at the
  Coulomb level F_c; torque against angle is a hysteresis loop of height 2 F_c.  The
  linearisation leaves it out with the dead zone.  A friction, any friction, cannot give the rig's
  lag of Table 5.1 (optimize/flexjoint_calibration.py): it is passive, so the link acceleration
  leads the valve pressure by 0-180 deg, more than the frictionless model's lead, never less.
* No leakage and no valve null offset (sec. 5.4.3's "drifting in the motor due to leakage"):
  behind a pressure-control valve the vane's cross-port leak C_l only scales the valve gain and
  the droop's damping by 1/(1 + R_q C_l), and an offset only adds a slow drift that the joint's
  response superposes on.  Both were measured against Table 5.1 and did not help
  (docs/calibration.md), so neither is here.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca

from design.linear import rest_linearization, siso_coefficients
from design.smooth import dead_zone, positive_part, saturation
from design.systems.flexjoint import check_range, numeric_or_none
from design.vector_form import VectorForm

STATE_NAMES = ("link_angle_rad", "link_rate_rad_s", "coil_current_a", "valve_pressure_pa",
               "valve_pressure_rate_pa_s", "accel_lowpass_v", "compensator_v", "friction_state")
N_STATES = len(STATE_NAMES)
OUTPUTS = ("link", "raw", "compensated")
"""Outputs: link acceleration [rad/s^2], accelerometer signal and compensated signal [V]."""

# states each output needs (the link angle never feeds back, the sensor states feed nothing
# upstream), so the transfer functions below come from a minimal realisation
_OUTPUT_STATES = {"link": [1, 2, 3, 4], "raw": [1, 2, 3, 4, 5], "compensated": [1, 2, 3, 4, 5, 6]}
# state scales for the Leverrier recursion (see design.linear.siso_coefficients), all states
_SCALE = [1.0, 1.0, 1e-3, 1e6, 4e8, 1.0, 1.0, 1.0]


@dataclass(frozen=True)
class SimulatorParams(VectorForm):
    """Hardware of the hydraulic simulator, SI units.  Sources per field below."""

    amplifier_resistance_ohm: float = 2000.0
    """R of eq. 3.7 (from [11]); K_a = 1/R = 0.0005 A/V (eq. 3.9)."""
    amplifier_inductance_h: float = 9.7
    """L of eq. 3.7 (from [11]); tau_a = L/R = 4.85 ms (eq. 3.9)."""
    command_limit_v: float = 10.0
    """D/A output range +-10 V (Table 4.4)."""
    valve_rated_current_a: float = 10.0e-3
    """Moog 15-010 rated input current +-10 mA (Table 4.1)."""
    valve_rated_pressure_pa: float = 207.0e5
    """Rated load differential pressure +-207 bar (Table 4.1); K_v = 207 bar / 10 mA."""
    valve_no_load_flow_m3_s: float = 902.0e-6
    """Rated no-load flow +-902 cm^3/s (Table 4.1); sets the droop R_q = 207 bar / 902 cm^3/s."""
    valve_natural_frequency_hz: float = 60.0
    """omega_nv of eq. 3.1: the blocked-load bandwidth, about 60 Hz (sec. 5.2, Fig. 5.1)."""
    valve_damping_ratio: float = 0.5
    """zeta_v of eq. 3.1; not given.  0.5 puts the -3 dB bandwidth of amplifier and valve near
    the loaded 40 Hz of Fig. 5.2."""
    supply_pressure_pa: float = 86.25e5
    """Downstream of the reducing valve, 86.25 bar (1250 psi, sec. 4.2)."""
    motor_displacement_m3_rad: float = 13.36e-6
    """Micromatic MPJ-22-1V, 13.36 cm^3/rad (Table 4.2)."""
    motor_rated_pressure_pa: float = 69.0e5
    """Maximum operating pressure 69 bar (Table 4.2); a rating for constraints, the model
    itself limits the pressure at the supply."""
    motor_damping_nms_rad: float = 19.964
    """beta_m: the motor's own viscous damping; with R_q D_m^2 = 4.096 it makes the total
    beta = 24.06 N m s/rad that reproduces K_OL = 0.025 s (sec. 3.3.1), see from_identified."""
    link_inertia_kg_m2: float = 1.5398
    """I_L = tau_o beta with tau_o = 0.064 s (sec. 3.3.1), see from_identified."""
    motor_dead_band_pa: float = 0.0
    """Half-width of the motor's dead zone on the load pressure; 0 = off.  Verification only."""
    accel_sensitivity_v_s2_m: float = 0.1
    """S_l, charge amplifier set to 0.1 V/(m/s^2) (sec. 3.2, 4.8)."""
    accel_arm_m: float = 0.435
    """l, accelerometer distance to the axis; K_con = S_l l = 0.0435 V/(rad/s^2) (eq. 3.13)."""
    accel_corner_rad_s: float = 7.85
    """High-pass corner of the accelerometer, G_ac = s/(s + 7.85) (eq. 4.1, 1.25 Hz)."""
    compensator_zero_rad_s: float = 7.85
    """Accelerometer compensator (s + 7.85)/(s + 5.00) (sec. 4.9, 5.3); set zero = pole to
    switch it off."""
    compensator_pole_rad_s: float = 5.0
    dead_band_inverse_pa: float = 0.0
    """The controller's estimate of the motor's dead band, which a dead-zone inverse adds to the
    command in the command's sign (:func:`dead_band_inverse_v`); 0 = no inverse (the thesis's loop)."""
    motor_friction_nm: float = 0.0
    """F_c: the Coulomb level of the motor's Dahl friction [N m]; 0 = off (the thesis's model).  The
    thesis gives no value: Table 4.2's 1.49 N m stall-torque offset is the dead band's (1.3 bar at
    its 11.34 cm^3/rad)."""
    motor_presliding_rad: float = 1e-3
    """The slip over which the friction builds up to F_c (Dahl's F_c / sigma_0) [rad]: below it the
    vane sticks elastically.  Not given; 1 mrad (0.06 deg) is hyde's default, fitted by hyde calibrate."""

    def __post_init__(self):
        for name in self.names():
            if name in ("motor_damping_nms_rad", "motor_dead_band_pa", "dead_band_inverse_pa", "motor_friction_nm"):
                check_range("SimulatorParams", name, getattr(self, name), low=0.0, low_inclusive=True)
            elif name == "valve_damping_ratio":
                check_range("SimulatorParams", name, getattr(self, name), low=0.0, high=5.0)
            else:
                check_range("SimulatorParams", name, getattr(self, name), low=0.0)

    # --- derived quantities of chapter 3 -------------------------------------------------------
    @property
    def amplifier_gain_a_v(self):
        """K_a = 1/R (eq. 3.9).  The thesis's K_e = 1000 mA/A is only a unit change here."""
        return 1.0 / self.amplifier_resistance_ohm

    @property
    def amplifier_time_constant_s(self):
        """tau_a = L/R (eq. 3.9)."""
        return self.amplifier_inductance_h / self.amplifier_resistance_ohm

    @property
    def valve_gain_pa_a(self):
        """K_v of eq. 3.1 in Pa/A (the thesis's Pa/mA times 1000)."""
        return self.valve_rated_pressure_pa / self.valve_rated_current_a

    @property
    def valve_droop_pa_s_m3(self):
        """R_q: load-pressure drop per unit load flow, rated pressure over no-load flow."""
        return self.valve_rated_pressure_pa / self.valve_no_load_flow_m3_s

    @property
    def total_damping_nms_rad(self):
        """beta of eq. 3.2: motor viscous damping plus the valve droop seen at the shaft."""
        return self.motor_damping_nms_rad + self.valve_droop_pa_s_m3 * self.motor_displacement_m3_rad ** 2

    @property
    def conversion_gain_v_s2_rad(self):
        """K_con = S_l l [V/(rad/s^2)] (eq. 3.13)."""
        return self.accel_sensitivity_v_s2_m * self.accel_arm_m

    @property
    def open_loop_gain_s(self):
        """K_OL = K_a K_e K_v K_1 K_con with K_1 = D_m / beta (eqs. 3.5, 3.12, 3.14) [s]."""
        return (self.amplifier_gain_a_v * self.valve_gain_pa_a * self.motor_displacement_m3_rad
                / self.total_damping_nms_rad * self.conversion_gain_v_s2_rad)

    @property
    def open_loop_time_constant_s(self):
        """tau_o = tau_1 = I_L / beta (eqs. 3.5, 3.12)."""
        return self.link_inertia_kg_m2 / self.total_damping_nms_rad

    @classmethod
    def from_identified(cls, open_loop_gain_s=0.025, open_loop_time_constant_s=0.064, **values) -> "SimulatorParams":
        """Parameters whose reduced model K_OL s / (tau_o s + 1) (eq. 3.14) has the given values.

        Solves beta = K_a K_v D_m K_con / K_OL and I_L = tau_o beta for beta_m and I_L; the
        rest of the hardware comes from ``values`` (defaults otherwise).  The default pair is the
        thesis's identification from Fig. 3.6 (sec. 3.3.1); sec. 5.4.3's 0.4 s/(s + 15.71) is
        K_OL = 0.02546 s, tau_o = 0.06365 s.
        """
        base = cls(**values)
        k_ol_per_beta = base.open_loop_gain_s * base.total_damping_nms_rad
        beta = k_ol_per_beta / open_loop_gain_s
        droop = base.total_damping_nms_rad - base.motor_damping_nms_rad
        if numeric_or_none(beta - droop) is not None and float(beta - droop) < 0.0:
            raise ValueError(f"SimulatorParams.from_identified: open_loop_gain_s = {open_loop_gain_s!r} needs a total "
                             f"damping {float(beta):.4g} N m s/rad below the valve droop's {float(droop):.4g}; "
                             f"allowed range (0, {float(k_ol_per_beta / droop):.4g}] s")
        return base.with_values(motor_damping_nms_rad=beta - droop, link_inertia_kg_m2=open_loop_time_constant_s * beta)


@dataclass(frozen=True)
class Smoothing:
    """Transition widths of the saturations and the dead zone (design.smooth); 0 = exact."""

    command_v: float = 0.0
    pressure_pa: float = 0.0
    dead_band_pa: float = 0.0
    friction_rad_s: float = 0.0
    """|omega| of the friction's rate (:func:`friction_rate`) smoothed over this speed."""


EXACT = Smoothing()
SMOOTH = Smoothing(command_v=0.05, pressure_pa=0.5e5, dead_band_pa=0.05e5, friction_rad_s=1e-3)


def _friction_on(p: SimulatorParams, with_motor_nonlinearity: bool) -> bool:
    return with_motor_nonlinearity and numeric_or_none(p.motor_friction_nm) != 0.0


def friction_rate(p: SimulatorParams, omega, q, smoothing: Smoothing = EXACT):
    """dq/dt of the motor's Dahl friction, torque F_c q: (omega - |omega| q) / presliding.

    Rate-independent: q follows the slip angle, reaches +-1 (the Coulomb level) after a slip of a
    few ``motor_presliding_rad`` in one direction and starts back from there when the motion
    reverses, so that the torque against the angle traces a hysteresis loop of height 2 F_c.
    |omega| is smoothed over ``smoothing.friction_rad_s`` (exact at 0, design.smooth).  The rate
    |omega| / presliding is stiff: fixed-step RK4 needs a step below about 2.8 presliding / |omega|
    (1 ms at 1.5 mrad holds to 4 rad/s; the joints here stay below 1 rad/s)."""
    w = smoothing.friction_rad_s
    speed = positive_part(omega, w) + positive_part(-omega, w)
    return (omega - speed * q) / p.motor_presliding_rad


def signals(p: SimulatorParams, z, smoothing: Smoothing = EXACT, with_dead_zone: bool = True):
    """The chain's internal signals at state z (they do not depend on the command directly).

    ``with_dead_zone`` switches the motor's nonlinearities, dead zone and friction, together
    (both off in the linearisation: at rest neither has a gain worth keeping).

    Returns a dict: load_pressure_pa, motor_torque_nm, link_accel_rad_s2, accel_raw_v,
    accel_compensated_v.
    """
    omega, p_v, x_acc, x_comp = z[1], z[3], z[5], z[6]
    d_m = p.motor_displacement_m3_rad
    load_pressure = p_v - p.valve_droop_pa_s_m3 * d_m * omega
    band = numeric_or_none(p.motor_dead_band_pa)
    if with_dead_zone and band != 0.0:
        effective = dead_zone(load_pressure, p.motor_dead_band_pa, smoothing.dead_band_pa)
    else:
        effective = load_pressure
    torque = d_m * effective
    resisting = p.motor_damping_nms_rad * omega
    if _friction_on(p, with_dead_zone):
        resisting = resisting + p.motor_friction_nm * z[7]
    accel = (torque - resisting) / p.link_inertia_kg_m2
    raw = p.conversion_gain_v_s2_rad * accel - x_acc  # K_con s/(s + a) alpha, x_acc = K_con a/(s + a) alpha
    return {
        "load_pressure_pa": load_pressure,
        "motor_torque_nm": torque,
        "link_accel_rad_s2": accel,
        "accel_raw_v": raw,
        "accel_compensated_v": raw + x_comp,  # (s + b)/(s + c) raw, x_comp = (b - c)/(s + c) raw
    }


INVERSE_RAMP = 0.1
"""A dead-zone inverse reaches its full offset within +-10 % of that offset of command (tanh): a
jump at zero would chatter the fixed-step simulation and has no derivative for the optimiser."""


def dead_band_inverse_offset_v(p: SimulatorParams):
    """The largest command [V] a dead-zone inverse adds: the estimated band (``dead_band_inverse_pa``)
    at the valve's static gain (valve gain / amplifier resistance)."""
    return p.dead_band_inverse_pa * p.amplifier_resistance_ohm / p.valve_gain_pa_a


def dead_band_inverse_v(p: SimulatorParams, command_v):
    """The command [V] a dead-zone inverse adds to ``command_v``: :func:`dead_band_inverse_offset_v`
    in the command's sign, ramped over INVERSE_RAMP of the offset."""
    offset = dead_band_inverse_offset_v(p)
    if numeric_or_none(offset) == 0.0:  # no inverse: leave the expression graph as it was without one
        return 0.0 * command_v
    # a symbolic offset may be 0 at run time (no inverse): the floor keeps 0 * tanh(v / ramp) finite
    return offset * ca.tanh(command_v / ca.fmax(INVERSE_RAMP * offset, 1e-12))


def outputs(p: SimulatorParams, z, smoothing: Smoothing = EXACT, with_dead_zone: bool = True):
    """[link acceleration rad/s^2, accelerometer V, compensated accelerometer V] (``OUTPUTS``)."""
    s = signals(p, z, smoothing, with_dead_zone)
    return ca.vertcat(s["link_accel_rad_s2"], s["accel_raw_v"], s["accel_compensated_v"])


def dynamics(p: SimulatorParams, z, u, smoothing: Smoothing = EXACT, with_dead_zone: bool = True):
    """dz/dt of the simulator; z as ``STATE_NAMES``, u = [v_e] servo-amplifier input [V]."""
    v_e = saturation(u[0] if hasattr(u, "__getitem__") else u, p.command_limit_v, smoothing.command_v)
    current, p_v, dp_v, x_acc, x_comp = z[2], z[3], z[4], z[5], z[6]
    s = signals(p, z, smoothing, with_dead_zone)
    w_v = 2.0 * ca.pi * p.valve_natural_frequency_hz
    command_pa = saturation(p.valve_gain_pa_a * current, p.supply_pressure_pa, smoothing.pressure_pa)
    a_acc = p.accel_corner_rad_s
    b_c, c_c = p.compensator_zero_rad_s, p.compensator_pole_rad_s
    return ca.vertcat(
        z[1],
        s["link_accel_rad_s2"],
        (v_e - p.amplifier_resistance_ohm * current) / p.amplifier_inductance_h,
        dp_v,
        w_v * w_v * (command_pa - p_v) - 2.0 * p.valve_damping_ratio * w_v * dp_v,
        a_acc * (p.conversion_gain_v_s2_rad * s["link_accel_rad_s2"] - x_acc),
        (b_c - c_c) * s["accel_raw_v"] - c_c * x_comp,
        # a symbolic F_c may be 0 at run time: the state then stays at rest
        ca.if_else(p.motor_friction_nm > 0.0, friction_rate(p, z[1], z[7], smoothing), 0.0)
        if _friction_on(p, with_dead_zone) else 0.0 * z[7],
    )


# --- linearisation and transfer functions -------------------------------------------------------
N_PARAMS = len(SimulatorParams.names())


@lru_cache(maxsize=None)
def dynamics_function(smoothing: Smoothing = EXACT) -> ca.Function:
    """f(z, u, params) -> (dz/dt, outputs) as a CasADi Function (dead zone included)."""
    z, u, pv = ca.SX.sym("z", N_STATES), ca.SX.sym("u", 1), ca.SX.sym("params", N_PARAMS)
    p = SimulatorParams.from_vector(pv)
    return ca.Function("flexjoint_sim_dynamics", [z, u, pv], [dynamics(p, z, u, smoothing), outputs(p, z, smoothing)],
                       ["z", "u", "params"], ["zdot", "y"])


@lru_cache(maxsize=None)
def linearization_function() -> ca.Function:
    """params -> (A, B, C, D): exact Jacobians of :func:`dynamics` and :func:`outputs` at rest.

    Rest is z = 0, u = 0 (no gravity, no load).  The saturations are exact and inactive there;
    the dead zone is left out (its gain at rest would be zero).
    """
    def model(p, z, u):
        return dynamics(p, z, u, EXACT, with_dead_zone=False), outputs(p, z, EXACT, with_dead_zone=False)

    return rest_linearization("flexjoint_sim", SimulatorParams, N_STATES, model)


def linearization(p: SimulatorParams):
    """(A, B, C, D) at rest; C's rows follow ``OUTPUTS``.  Numbers give DM, symbols SX/MX."""
    return linearization_function()(ca.vertcat(*p.to_list()))


def transfer_coefficients(p: SimulatorParams, output: str = "compensated", states=None):
    """(num, den), highest power first, of ``output`` / v_e from the exact Jacobian.

    ``output`` is one of ``OUTPUTS``: "link" [rad/s^2 per V], "raw" or "compensated" [V/V].
    ``states`` overrides the minimal state set (indices into ``STATE_NAMES``); two outputs
    computed on the same set share the denominator.  Works on numbers and CasADi symbols.
    """
    if output not in OUTPUTS:
        raise ValueError(f"output = {output!r} is not allowed; choose one of: {', '.join(OUTPUTS)}")
    keep = _OUTPUT_STATES[output] if states is None else list(states)
    a, b, c, _ = linearization(p)
    row = OUTPUTS.index(output)
    return siso_coefficients(a[keep, keep], b[keep, 0], c[row, keep], scale=[_SCALE[k] for k in keep])
