"""Roll, sway and surge of the SMSP: duty, actuator sizing and linear position loops.

Source: seeds/000_9d5aa348e19f5b2c.txt (the ORNL SMSP paper).  Line 51: five degrees of
freedom, 1.2 m of sway, 0.6 m of surge, +/-10 deg of roll, 2268 kg payload, tracking 6.4 mm
and 0.1 deg.  Line 61: "Two antagonistic actuators, located on one of the heave actuators,
provide the roll motion for the table.  Finally, the surge and sway motion are produced by
two orthogonal actuators located on the moving table".  Line 57: heave has "the greatest
power demand (> 10 times all other joints)".  Line 262: gain margin 10 dB, phase margin
60 deg, damping 0.7 with acceleration feedback.  Table 1 (lines 19-37): roll angle and
period by sea state and beam, pitch by sea state and length.  The paper sizes none of these
three axes; everything below is hyde's sizing with the paper's rules and requirements.

Arrangement (hyde's reading of line 61; every number not in the paper is a field of
:class:`OtherDofParams`, with the reason for its default):

* Roll: the table (with its stages and the payload) rolls about a horizontal axis at the
  head of a mast.  Two single-acting cylinders working in tension, like the masts
  (:class:`design.components.cylinder.TensionCylinder`), pull down on either side at a
  lever arm r: antagonistic, one four-way valve meters both, so the pair acts as one
  double-acting actuator, torque (p_a - p_b) A r, and each cylinder stays in tension
  (sized for force, not buckling: the paper's reason for tension, line 57).
* Sway and surge: two stacked carriages on the table; the lower (sway) carries the upper
  (surge) and the payload.  Each is driven by a double-rod cylinder (equal annuli, so the
  linear model is symmetric), metered by a four-way valve.

Duty.  Table 1 has no sway or surge column.  The simulated point is a deck point at height
h_d above the ship's roll (and pitch) centre: it moves laterally by h_d phi and
longitudinally by h_d theta (first order in the angles).  The table's own rotation already
moves the payload, whose centre of gravity sits h_c above the table's axes, by h_c phi; the
sway stage supplies the rest, s_y = (h_d - h_c) phi, and the surge stage
s_x = (h_d - h_c) theta.  The duties are therefore sums of the profile's roll and pitch
harmonics (``design.profiles.seastate``), so the linear loops' error bound is exact in form.
The ship's own sway and surge (not in Table 1) are left out.

Loads, first order in the angles with gravity kept as sin (signs: positive roll lowers the
+y side; the point above the roll centre moves toward +y):

* sway stage, mass m_y:  F_y = m_y (s_y'' + h_c phi'' - g sin phi)
* surge stage, mass m_x: F_x = m_x (s_x'' + h_c theta'' - g sin theta)
* roll, inertia J about the roll axis: T = J phi'' + m_y h_c s_y'' - m g h_cg sin phi
  - m_y g s_y cos phi (the stage reaction, the table's CG above the axis and the gravity
  moment of the stage held off-centre).  The surge stage's matching pitch moment goes to the
  masts and is not counted here.

Sizing, per axis: annulus A = F_peak (1 + seal friction fraction) / (f_L Ps), f_L <= 2/3 (the
standard rule), raised where needed until the hydraulic natural frequency reaches a floor
(by default the masts' 3.9 Hz, line 59: force alone gives the light surge stage a cylinder
of 15 mm bore and a 0.9 Hz mode); the stages' rods, which push, at least the Euler buckling
diameter (the roll pair is in tension, like the masts, and needs none); valve rated flow (70 bar total drop, the mast valves' 35 bar per land) so
that the valve passes A |v| at every sample with the drop Ps - P_L sgn(v) the load leaves;
hydraulic stiffness of the two chambers at mid stroke from ``TensionCylinder.stiffness_n_m``
(REFERENCE.md: w_h^2 = (beta / m)(A_a^2 / V_a + A_b^2 / V_b)).  Linear loop: the paper's
heave law (lag + acceleration feedback, eq. 11, ``design.control.cartesian``) on the
normalised plant 1 / (s (s^2 / w_h^2 + 2 zeta_h s / w_h + 1)(tau_v s + 1)), acceleration
feedback for damping 0.7 by eq. 1, the largest velocity gain that keeps GM >= 10 dB and
PM >= 60 deg (line 262) at full and at no payload; optionally hyde's velocity and
acceleration feedforward (``with_unit_feedforward``'s choice).  Tracking bound:
sum_i a_i |E(j w_i)| over the duty's harmonics, which bounds the linear loop's peak error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from design.components.cylinder import (
    STEEL_YOUNGS_MODULUS_PA, TensionCylinder, bore_for_annulus_and_rod_m, bore_for_annulus_m, euler_buckling_rod_m,
)
from design.components.valve import ThreeWayServoValve, peak_hydraulic_power_w
from design.control.cartesian import FEEDBACK_ONLY, STRUCTURES, WITH_FEEDFORWARD, AxisGains
from design.profiles.seastate import SeaStateProfile, sea_state_profile
from design.systems.circuits import Motion, lower_bound_w
from design.systems.smsp import DESIGN_DAMPING, GRAVITY_M_S2, PAPER_LAG_POLE_RAD_S, SMSPParams
from design.systems.smsp_loops import ANALYSIS_GRID, closed_loop_poles, loop_polynomials, loop_response, margins

ROLL, SWAY, SURGE = "roll", "sway", "surge"
DOFS = (ROLL, SWAY, SURGE)

# seeds/000 line 51
PAYLOAD_KG = 2268.0
ROLL_LIMIT_RAD = math.radians(10.0)
SWAY_TRAVEL_M = 1.2  # total displacement, so +/-0.6 m about centre
SURGE_TRAVEL_M = 0.6  # total, +/-0.3 m
TRANSLATION_TOLERANCE_M = 6.4e-3
ANGLE_TOLERANCE_RAD = math.radians(0.1)
# seeds/000 line 262
GAIN_MARGIN_DB = 10.0
PHASE_MARGIN_DEG = 60.0
# standard valve-controlled actuator rule: the load takes at most 2/3 of the supply
MAX_LOAD_PRESSURE_FRACTION = 2.0 / 3.0
# the profile generator matches Table 1 peaks to a relative 1e-6 (design/profiles/seastate.py)
LIMIT_RTOL = 1e-6
SUPPLY_PRESSURE_RANGE_PA = (1.0e6, 35.0e6)

_TRAVEL = {ROLL: ROLL_LIMIT_RAD, SWAY: SWAY_TRAVEL_M / 2.0, SURGE: SURGE_TRAVEL_M / 2.0}
_GAIN_SCAN_1_S = np.geomspace(0.05, 200.0, 160)


def _check_range(name: str, value, low: float, high: float, unit: str, low_open: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    below = x <= low if low_open else x < low
    if not math.isfinite(x) or below or x > high:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} = {value!r} is outside the allowed range {bracket}{low:g}, {high:g}] {unit}".rstrip())
    return x


@dataclass(frozen=True)
class OtherDofParams:
    """Geometry, masses and loop choices of roll, sway and surge (none of them in seeds/000).

    Parameters
    ----------
    payload_kg : payload carried [kg]; 2268 kg, the paper's capacity (line 51).
    roll_lever_arm_m : lever arm r of each roll cylinder about the roll axis [m].  0.5 m:
        a quarter of the 2 m table (``SMSPParams.mast_spacing_m``); the cylinders then need
        2 r x 10 deg = 0.17 m of stroke.
    roll_radius_of_gyration_m : radius of gyration of table + payload about the roll axis
        [m].  0.6 m: a 2 m wide table plate (2243 kg, r_g = 2 / sqrt(12) = 0.58 m) with the
        payload as a 1 m cube centred 0.5 m above the axis (r_g^2 = 1/6 + 0.25 m^2) gives
        sqrt((2243 x 0.333 + 2268 x 0.417) / 4511) = 0.61 m.
    roll_cg_height_m : height of the table + payload centre of gravity above the roll axis
        [m] (destabilising); 0.25 m, the same table and payload: 2268 x 0.5 / 4511.
    stage_cg_height_m : height h_c of the payload (and carriages) above the table's roll and
        pitch axes [m]; 0.5 m, the same 1 m payload.
    deck_point_height_m : height h_d above the ship's roll and pitch centre of the deck point
        simulated [m].  3.5 m, a weather-deck point; the stages move (h_d - h_c) x angle =
        3.0 m x angle, which at the platform's 10 deg roll fits the +/-0.6 m sway travel
        (it allows at most h_d - h_c = 0.6 / 0.1745 = 3.44 m).
    sway_carriage_kg, surge_carriage_kg : carriage masses [kg], part of the 22 kN table
        (seeds/000 line 331, ``SMSPParams.table_mass_kg``); 250 and 150 kg, steel frames
        for a 2.3 t payload.
    rod_to_bore : rod diameter / bore of every cylinder here [-]; 0.5 (annulus 75 % of the
        bore area, between the ISO area ratios 1.25 and 1.4).
    dead_volume_m3 : oil between valve and piston per chamber [m^3]; 0.3 L, a manifold-
        mounted valve and about 1 m of 3/4-inch hose (the masts' 2 L is 3 m of 1-inch hose).
    min_natural_frequency_hz : floor on each axis's hydraulic natural frequency at full
        payload [Hz]; 3.9 Hz, the masts' computed value (seeds/000 line 59), which the paper
        found an order of magnitude above the 0.2-0.5 Hz closed-loop bandwidth (line 103).
        0 sizes on force alone.
    rod_buckling_safety_factor : Euler buckling load over the peak force of the stages'
        pushing rods [-]; 3, inside the 2.5-4 usual for hydraulic cylinders.
    rod_free_length_extra_m : buckling length of a stage rod beyond its stroke (gland and
        clevis), Euler case 2, both ends pinned [m]; 0.2 m.
    load_pressure_fraction : f_L, peak load pressure over the supply [-]; at most 2/3.
    seal_friction_fraction : force allowance for seal friction [-]; 0.1 (REFERENCE.md:
        seal friction is about 10 % of the maximum force).
    hydraulic_damping : open-loop damping zeta_h of each axis [-]; 0.1, inside the 0.08-0.20
        the paper measured on the masts (seeds/000 line 103).
    design_damping : damping with acceleration feedback, by eq. 1 [-]; 0.7 (line 262).
    lag_pole_rad_s : lag-compensator pole [rad/s]; the masts' paper-style 20 rad/s.
    structure : "feedforward" (hyde's velocity and acceleration feedforward with exact flow
        inversion on the nominal plant) or "feedback" (the paper's eq. 11 alone).
    seed : seed of the sea-state record; 1, the masts' design record (``SMSPDuty``).
    n_components : harmonics per axis of the record.
    sample_dt_ship_s : sampling of the duty in ship time [s]; 0.02 s, 575 samples per
        11.5 s roll period, so a sampled peak is within 1 - cos(pi / 575) ~ 1.5e-5 of the
        true one.
    """

    payload_kg: float = PAYLOAD_KG
    roll_lever_arm_m: float = 0.5
    roll_radius_of_gyration_m: float = 0.6
    roll_cg_height_m: float = 0.25
    stage_cg_height_m: float = 0.5
    deck_point_height_m: float = 3.5
    sway_carriage_kg: float = 250.0
    surge_carriage_kg: float = 150.0
    rod_to_bore: float = 0.5
    dead_volume_m3: float = 0.3e-3
    min_natural_frequency_hz: float = 3.9
    rod_buckling_safety_factor: float = 3.0
    rod_free_length_extra_m: float = 0.2
    load_pressure_fraction: float = MAX_LOAD_PRESSURE_FRACTION
    seal_friction_fraction: float = 0.1
    hydraulic_damping: float = 0.1
    design_damping: float = DESIGN_DAMPING
    lag_pole_rad_s: float = PAPER_LAG_POLE_RAD_S
    structure: str = WITH_FEEDFORWARD
    seed: int = 1
    n_components: int = 40
    sample_dt_ship_s: float = 0.02

    def __post_init__(self):
        ranges = {
            "payload_kg": (0.0, 10.0e3, "kg", False),
            "roll_lever_arm_m": (0.0, 2.0, "m", True),
            "roll_radius_of_gyration_m": (0.0, 3.0, "m", True),
            "roll_cg_height_m": (-2.0, 2.0, "m", False),
            "stage_cg_height_m": (0.0, 2.0, "m", False),
            "deck_point_height_m": (0.0, 50.0, "m", False),
            "sway_carriage_kg": (0.0, 2.0e3, "kg", False),
            "surge_carriage_kg": (0.0, 2.0e3, "kg", False),
            "rod_to_bore": (0.0, 0.9, "", True),
            "dead_volume_m3": (0.0, 0.05, "m^3", False),
            "min_natural_frequency_hz": (0.0, 100.0, "Hz", False),
            "rod_buckling_safety_factor": (1.0, 10.0, "", False),
            "rod_free_length_extra_m": (0.0, 2.0, "m", False),
            "load_pressure_fraction": (0.0, MAX_LOAD_PRESSURE_FRACTION, "(standard rule: P_L <= 2/3 Ps)", True),
            "seal_friction_fraction": (0.0, 1.0, "", False),
            "hydraulic_damping": (0.0, 1.0, "", True),
            "lag_pole_rad_s": (0.0, 1.0e4, "rad/s", True),
            "sample_dt_ship_s": (0.0, 0.5, "s", True),
        }
        for name, (low, high, unit, low_open) in ranges.items():
            object.__setattr__(self, name, _check_range(name, getattr(self, name), low, high, unit, low_open))
        damping = _check_range("design_damping", self.design_damping, 0.0, 2.0, "", True)
        if damping <= self.hydraulic_damping:
            raise ValueError(f"design_damping = {damping!r} must exceed hydraulic_damping = {self.hydraulic_damping!r}: "
                             "acceleration feedback can only add damping (eq. 1)")
        object.__setattr__(self, "design_damping", damping)
        if self.structure not in STRUCTURES:
            raise ValueError(f"structure = {self.structure!r} is not allowed; choose one of: {', '.join(STRUCTURES)}")
        for name in ("seed", "n_components"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"{name} = {value!r} must be an integer")

    @property
    def stage_stroke_per_rad_m(self) -> float:
        """h_d - h_c: stage travel per radian of ship roll or pitch [m/rad]."""
        return self.deck_point_height_m - self.stage_cg_height_m

    def sway_mass_kg(self, payload_kg: float | None = None) -> float:
        """Mass the sway cylinder moves: payload, surge and sway carriages [kg]."""
        return (self.payload_kg if payload_kg is None else payload_kg) + self.surge_carriage_kg + self.sway_carriage_kg

    def surge_mass_kg(self, payload_kg: float | None = None) -> float:
        """Mass the surge cylinder moves: payload and surge carriage [kg]."""
        return (self.payload_kg if payload_kg is None else payload_kg) + self.surge_carriage_kg


# --- duty ------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DofDuty:
    """The motion and load of one axis along the record, at the actuator.

    ``motion`` is the axis coordinate (roll: rad, sway/surge: m); the actuator displacement is
    ``motion * lever_m`` (roll: r phi, small angle; translations: lever 1).  ``amplitudes`` and
    ``omega_rad_s`` are the harmonics of ``motion`` (for the tracking bound).
    """

    name: str
    t_s: np.ndarray
    motion: np.ndarray
    lever_m: float
    actuator_velocity_m_s: np.ndarray
    load_force_n: np.ndarray
    amplitudes: np.ndarray
    omega_rad_s: np.ndarray
    period_s: float


def _stage_duty(name, t, angle, ratio, mass, h_c, period_s, components):
    """Sway (from roll) or surge (from pitch): s = ratio * angle, F = m (s'' + h_c a'' - g sin a)."""
    a, a_dot, a_ddot = angle
    force = mass * (ratio * a_ddot + h_c * a_ddot - GRAVITY_M_S2 * np.sin(a))
    return DofDuty(name, t, ratio * a, 1.0, ratio * a_dot, force, np.abs(ratio) * components.amplitude,
                   components.omega_rad_s, period_s)


def other_dof_duties(profile: SeaStateProfile, params: SMSPParams, dof: OtherDofParams,
                     payload_kg: float | None = None) -> dict[str, DofDuty]:
    """Roll, sway and surge duties on ``profile`` (see the module docstring for the loads)."""
    payload = dof.payload_kg if payload_kg is None else payload_kg
    dt = dof.sample_dt_ship_s * profile.time_scale
    t = np.arange(0.0, profile.duration_s + 0.5 * dt, dt)
    roll, pitch = profile.derivatives("roll", t), profile.derivatives("pitch", t)
    ratio, h_c = dof.stage_stroke_per_rad_m, dof.stage_cg_height_m
    m_y = dof.sway_mass_kg(payload)
    sway = _stage_duty(SWAY, t, roll, ratio, m_y, h_c, profile.period_s("roll"), profile.components("roll"))
    surge = _stage_duty(SURGE, t, pitch, ratio, dof.surge_mass_kg(payload), h_c, profile.period_s("pitch"),
                        profile.components("pitch"))
    phi, phi_dot, phi_ddot = roll
    m, _ = params.masses(payload)
    inertia = m * dof.roll_radius_of_gyration_m**2
    s_y, s_y_ddot = ratio * phi, ratio * phi_ddot
    torque = (inertia * phi_ddot + m_y * h_c * s_y_ddot - m * GRAVITY_M_S2 * dof.roll_cg_height_m * np.sin(phi)
              - m_y * GRAVITY_M_S2 * s_y * np.cos(phi))
    r = dof.roll_lever_arm_m
    roll_duty = DofDuty(ROLL, t, phi, r, r * phi_dot, torque / r, profile.components("roll").amplitude,
                        profile.components("roll").omega_rad_s, profile.period_s("roll"))
    return {ROLL: roll_duty, SWAY: sway, SURGE: surge}


def mean_positive_power_w(force_n: np.ndarray, velocity_m_s: np.ndarray) -> float:
    """Mean over the record of max(F v, 0) [W]: the work the actuator must put in, none
    recovered (friction excluded)."""
    return float(np.mean(np.maximum(np.asarray(force_n) * np.asarray(velocity_m_s), 0.0)))


def mast_mean_positive_power_w(profile: SeaStateProfile, params: SMSPParams, payload_kg: float = PAYLOAD_KG,
                               sample_dt_ship_s: float = 0.02) -> float:
    """Mean positive mechanical power of the heave/pitch masts on ``profile`` [W].

    P = m (z'' + g) z' + J theta'' theta' with (m, J) = ``params.masses(payload_kg)``, the
    rigid table of eq. 2.  The three-way circuit recovers nothing on the down stroke
    (seeds/000 sec. 2.3), so the masts' supply must deliver at least this mean: a lower bound
    (friction, throttling and the surge stage's pitch moment left out).  The time average of
    the positive part of ``design.systems.circuits.mechanical_power_w``, sampled every
    ``sample_dt_ship_s`` of ship time.
    """
    return lower_bound_w(params, Motion.from_profile(profile, sample_dt_ship_s * profile.time_scale), payload_kg)


# --- sizing ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class DofSizing:
    """Sizing of one of roll, sway, surge.  Units are in the names; ``motion_unit`` gives the
    unit of ``required_motion`` and ``travel_limit`` (peak |.| about centre), and
    ``tracking_error_unit`` that of ``peak_tracking_error`` and ``tracking_tolerance``.
    Roll's force, velocity and stroke are those of the antagonistic pair at its lever arm
    (force = torque / r, the pair's differential force)."""

    dof: str
    required_motion: float
    travel_limit: float
    motion_unit: str
    motion_period_s: float
    stroke_required_m: float
    actuator_stroke_m: float
    moving_inertia: float
    moving_inertia_unit: str
    peak_force_n: float
    peak_velocity_m_s: float
    bore_m: float
    rod_m: float
    sizing_rule: str
    annulus_area_m2: float
    peak_load_pressure_pa: float
    supply_pressure_pa: float
    valve_rated_flow_m3_s: float
    valve_time_constant_s: float
    peak_hydraulic_power_w: float
    mean_positive_mechanical_power_w: float
    natural_frequency_hz: float
    hydraulic_damping: float
    structure: str
    velocity_gain_1_s: float
    lag_pole_rad_s: float
    accel_feedback_s: float
    gain_margin_db: float
    phase_margin_deg: float
    closed_loop_stable: bool
    peak_tracking_error: float
    tracking_tolerance: float
    tracking_error_unit: str
    feasible: bool
    reason: str

    @property
    def gains(self) -> AxisGains:
        """The position-loop gains, in the heave axes' velocity units."""
        return _gains(self.velocity_gain_1_s, self.lag_pole_rad_s, self.accel_feedback_s, self.structure,
                      self.hydraulic_damping, 2 * math.pi * self.natural_frequency_hz, self.valve_time_constant_s)


def _gains(k_v, w_p, tau_a, structure, zeta, w_h, tau_v) -> AxisGains:
    if structure == FEEDBACK_ONLY:
        return AxisGains(k_v, w_p, tau_a)
    # with_unit_feedforward's choice: exact flow inversion, k_a = 2 zeta / w_h + tau_v, feedback
    # of the acceleration error
    return AxisGains(k_v, w_p, tau_a, ff_velocity=1.0, ff_accel_s=2.0 * zeta / w_h + tau_v, accel_error_feedback=1.0)


def plant_polynomials(natural_frequency_rad_s: float, damping: float, valve_time_constant_s: float):
    """(num, den), highest power first, of the normalised plant (position per velocity command)
    1 / (s (s^2 / w_h^2 + 2 zeta s / w_h + 1)(tau_v s + 1))."""
    w = natural_frequency_rad_s
    den = np.polymul([1.0 / w**2, 2.0 * damping / w, 1.0, 0.0], [valve_time_constant_s, 1.0])
    return np.array([1.0]), den


def loop_transfer_polynomials(sizing: DofSizing):
    """(num, den) of the loop L(s) of ``sizing`` at full payload (the heave axes' law)."""
    num, den = plant_polynomials(2 * math.pi * sizing.natural_frequency_hz, sizing.hydraulic_damping,
                                 sizing.valve_time_constant_s)
    return loop_polynomials(num, den, sizing.gains)


def buckling_rod_m(force_n: float, length_m: float, safety_factor: float) -> float:
    """Smallest solid steel rod whose Euler load (case 2, pinned-pinned) is
    ``safety_factor`` x ``force_n``: pi^2 E (pi d^4 / 64) / L^2 = SF F [m]."""
    return euler_buckling_rod_m(force_n, length_m, safety_factor, STEEL_YOUNGS_MODULUS_PA)


def _cylinder(area_m2, stroke_m, dof: OtherDofParams, min_rod_m=0.0) -> TensionCylinder:
    """Cylinder of annulus ``area_m2``: rod = rod_to_bore x bore, or ``min_rod_m`` if larger."""
    rod = max(dof.rod_to_bore * bore_for_annulus_m(area_m2, dof.rod_to_bore), min_rod_m)
    return TensionCylinder(bore_for_annulus_and_rod_m(area_m2, rod), rod, stroke_m, dof.dead_volume_m3)


def _valve_rating(area_m2, duty: DofDuty, friction_n, supply_pa, rated_drop_pa):
    """Smallest rated flow (at ``rated_drop_pa`` per land) that passes A |v| at every sample.

    A four-way valve meters in and out through two lands in series; the load leaves them
    Ps - P_L sgn(v) between them, half each (matched lands).  The orifice law is
    ``ThreeWayServoValve.land_flow``, the one used for the masts.
    """
    v = duty.actuator_velocity_m_s
    p_load = (duty.load_force_n + friction_n * np.sign(v)) / area_m2
    drop_per_land = (supply_pa - p_load * np.sign(v)) / 2.0
    unit = ThreeWayServoValve(1.0, rated_drop_pa)
    flow_per_rating = np.array(unit.land_flow(1.0, ca.DM(np.maximum(drop_per_land, 1.0)), 0.0)).ravel()
    return float(np.max(area_m2 * np.abs(v) / flow_per_rating))


def _chamber_pair_stiffness_n_m(cylinder: TensionCylinder, params: SMSPParams) -> float:
    """Oil stiffness of two opposed chambers at mid stroke, k_a + k_b [N/m]."""
    return 2.0 * cylinder.stiffness_n_m(cylinder.stroke_m / 2.0, params.fluid())


def _analyse(plants, gains: AxisGains, amplitudes, omegas):
    """Worst GM, PM, stability and tracking bound over the plants (list of (num, den))."""
    gm, pm, stable, error = math.inf, math.inf, True, 0.0
    for num, den in plants:
        loop, _ = loop_response(num, den, gains, 1.0, ANALYSIS_GRID)
        g, p, _, _ = margins(loop, ANALYSIS_GRID)
        gm, pm = min(gm, float(g)), min(pm, float(p))
        stable = stable and bool(np.all(closed_loop_poles(num, den, gains).real < 0.0))
        _, e = loop_response(num, den, gains, 1.0, omegas)
        error = max(error, float(np.sum(amplitudes * np.abs(e))))
    return gm, pm, stable, error


def _tune(plants, w_h, zeta, tau_v, dof: OtherDofParams):
    """Acceleration feedback for ``design_damping`` by eq. 1 on the full-payload plant, then
    the largest velocity gain of a log scan (refined by bisection) below which every gain
    keeps GM >= 10 dB, PM >= 60 deg and a stable closed loop on every plant."""
    tau_a = 2.0 * (dof.design_damping - zeta) / w_h

    def ok(k_v):
        g = _gains(k_v, dof.lag_pole_rad_s, tau_a, FEEDBACK_ONLY, zeta, w_h, tau_v)
        gm, pm, stable, _ = _analyse(plants, g, np.zeros(0), np.zeros(0))
        return stable and gm >= GAIN_MARGIN_DB and pm >= PHASE_MARGIN_DEG

    good = None
    for k_v in _GAIN_SCAN_1_S:
        if not ok(k_v):
            break
        good = k_v
    if good is None:
        return _GAIN_SCAN_1_S[0], tau_a
    if good < _GAIN_SCAN_1_S[-1]:
        low, high = good, good * (_GAIN_SCAN_1_S[1] / _GAIN_SCAN_1_S[0])
        for _ in range(12):
            mid = math.sqrt(low * high)
            low, high = (mid, high) if ok(mid) else (low, mid)
        good = low
    return good, tau_a


def _size_one(duty: DofDuty, inertia_full, inertia_empty, gravity_stiffness, params: SMSPParams,
              dof: OtherDofParams, supply_pa) -> DofSizing:
    """Size one axis; ``inertia_*`` and ``gravity_stiffness`` are at the actuator (kg, N/m)."""
    is_roll = duty.name == ROLL
    lever = duty.lever_m
    required = float(np.max(np.abs(duty.motion)))
    limit = _TRAVEL[duty.name]
    stroke = 2.0 * limit * lever
    load_peak = float(np.max(np.abs(duty.load_force_n)))
    friction = dof.seal_friction_fraction * load_peak
    force_peak = load_peak + friction
    min_rod = 0.0 if is_roll else buckling_rod_m(force_peak, stroke + dof.rod_free_length_extra_m,
                                                  dof.rod_buckling_safety_factor)

    def w_squared(area_m2, which=0):
        k_oil = _chamber_pair_stiffness_n_m(_cylinder(area_m2, stroke, dof, min_rod), params)
        return (k_oil - gravity_stiffness[which]) / (inertia_full, inertia_empty)[which]

    area = force_peak / (dof.load_pressure_fraction * supply_pa)
    rules = ["bore: force"]
    target2 = (2 * math.pi * dof.min_natural_frequency_hz) ** 2
    if w_squared(area) < target2:
        high = 2.0 * area
        while w_squared(high) < target2:
            high *= 2.0
        area = brentq(lambda a: w_squared(a) - target2, area, high, xtol=1e-12, rtol=1e-10)
        rules = [f"bore: {dof.min_natural_frequency_hz:g} Hz floor"]
    cylinder = _cylinder(area, stroke, dof, min_rod)
    rules.append("rod: buckling" if cylinder.rod_m == min_rod and min_rod > 0 else "rod: ratio")
    v_peak = float(np.max(np.abs(duty.actuator_velocity_m_s)))
    q_rated = _valve_rating(cylinder.area_m2, duty, friction, supply_pa, params.valve_rated_drop_pa)
    tau_v = params.with_values(valve_rated_flow_m3_s=q_rated).valve().time_constant_s
    zeta = dof.hydraulic_damping
    w_full2, w_empty2 = w_squared(area, 0), w_squared(area, 1)
    failures = []
    if required > limit * (1.0 + LIMIT_RTOL):
        shown = (math.degrees(required), math.degrees(limit), "deg") if is_roll else (required, limit, "m")
        failures.append(f"required {duty.name} {shown[0]:.4g} {shown[2]} exceeds the platform's +/-{shown[1]:.4g} "
                        f"{shown[2]} (seeds/000 line 51)")
    tolerance = ANGLE_TOLERANCE_RAD if is_roll else TRANSLATION_TOLERANCE_M
    if w_full2 <= 0.0:
        failures.append(f"oil stiffness does not hold the gravity moment ({gravity_stiffness[0]:.4g} N/m at the actuator)")
        w_h = gm = pm = error = math.nan
        k_v = tau_a = math.nan
        stable = False
    else:
        w_h = math.sqrt(w_full2)
        plants = [plant_polynomials(w, zeta, tau_v) for w in (w_h, math.sqrt(max(w_empty2, w_full2)))]
        k_v, tau_a = _tune(plants, w_h, zeta, tau_v, dof)
        gains = _gains(k_v, dof.lag_pole_rad_s, tau_a, dof.structure, zeta, w_h, tau_v)
        gm, pm, stable, error = _analyse(plants, gains, duty.amplitudes, duty.omega_rad_s)
        if not (stable and gm >= GAIN_MARGIN_DB and pm >= PHASE_MARGIN_DEG):
            failures.append(f"no velocity gain meets GM >= {GAIN_MARGIN_DB:g} dB and PM >= {PHASE_MARGIN_DEG:g} deg "
                            f"(line 262): GM {gm:.3g} dB, PM {pm:.3g} deg")
        if error > tolerance:
            shown = (math.degrees(error), math.degrees(tolerance), "deg") if is_roll else (error * 1e3, tolerance * 1e3, "mm")
            failures.append(f"linear tracking bound {shown[0]:.4g} {shown[2]} exceeds the {shown[1]:.4g} {shown[2]} "
                            f"tolerance (seeds/000 line 51) with the {dof.structure} structure")
    angle = math.degrees if is_roll else (lambda x: x)
    return DofSizing(
        dof=duty.name,
        required_motion=angle(required), travel_limit=angle(limit), motion_unit="deg" if is_roll else "m",
        motion_period_s=duty.period_s,
        stroke_required_m=2.0 * required * lever, actuator_stroke_m=stroke,
        moving_inertia=inertia_full * lever**2, moving_inertia_unit="kg m^2" if is_roll else "kg",
        peak_force_n=force_peak, peak_velocity_m_s=v_peak,
        bore_m=cylinder.bore_m, rod_m=cylinder.rod_m, sizing_rule=", ".join(rules), annulus_area_m2=cylinder.area_m2,
        peak_load_pressure_pa=force_peak / cylinder.area_m2, supply_pressure_pa=supply_pa,
        valve_rated_flow_m3_s=q_rated, valve_time_constant_s=tau_v,
        peak_hydraulic_power_w=float(peak_hydraulic_power_w(cylinder.area_m2 * v_peak, supply_pa)),
        mean_positive_mechanical_power_w=mean_positive_power_w(duty.load_force_n, duty.actuator_velocity_m_s),
        natural_frequency_hz=w_h / (2 * math.pi), hydraulic_damping=zeta, structure=dof.structure,
        velocity_gain_1_s=k_v, lag_pole_rad_s=dof.lag_pole_rad_s, accel_feedback_s=tau_a,
        gain_margin_db=gm, phase_margin_deg=pm, closed_loop_stable=stable,
        peak_tracking_error=angle(error), tracking_tolerance=angle(tolerance),
        tracking_error_unit="deg" if is_roll else "m",
        feasible=not failures, reason="; ".join(failures) if failures else "ok",
    )


def size_other_dofs(sea_state: int, ship: str, time_scale: float, params: SMSPParams | None = None,
                    supply_pressure_pa: float = 13.8e6, dof_params: OtherDofParams | None = None) -> list[DofSizing]:
    """Size roll, sway and surge for one Table 1 duty (seeds/000), in that order.

    Parameters
    ----------
    sea_state, ship, time_scale : the duty, as for ``design.profiles.seastate.sea_state_profile``
        (time_scale 0.5 doubles every frequency, line 53).
    params : the masts' hardware; the table mass, bulk modulus and valve rules come from it.
    supply_pressure_pa : supply pressure the cylinders are sized at [Pa]; 13.8 MPa, the paper's
        (sec. 2.4).
    dof_params : geometry, masses and loop choices (see ``OtherDofParams``).

    A duty beyond the platform (roll above +/-10 deg, a stage beyond its travel) is still
    sized and comes back with ``feasible=False`` and the reason; bad arguments raise ValueError.
    """
    params = SMSPParams() if params is None else params
    if not isinstance(params, SMSPParams):
        raise ValueError(f"params = {params!r} must be an SMSPParams")
    dof = OtherDofParams() if dof_params is None else dof_params
    if not isinstance(dof, OtherDofParams):
        raise ValueError(f"dof_params = {dof_params!r} must be an OtherDofParams")
    supply = _check_range("supply_pressure_pa", supply_pressure_pa, *SUPPLY_PRESSURE_RANGE_PA, "Pa")
    profile = sea_state_profile(sea_state, ship, time_scale, seed=dof.seed, n_components=dof.n_components)
    full = other_dof_duties(profile, params, dof)
    r = dof.roll_lever_arm_m
    out = []
    for name in DOFS:
        if name == ROLL:
            masses = [params.masses(m)[0] for m in (dof.payload_kg, 0.0)]
            inertia = [m * dof.roll_radius_of_gyration_m**2 / r**2 for m in masses]  # at the actuator
            gravity = [m * GRAVITY_M_S2 * dof.roll_cg_height_m / r**2 for m in masses]
        elif name == SWAY:
            inertia, gravity = [dof.sway_mass_kg(), dof.sway_mass_kg(0.0)], [0.0, 0.0]
        else:
            inertia, gravity = [dof.surge_mass_kg(), dof.surge_mass_kg(0.0)], [0.0, 0.0]
        out.append(_size_one(full[name], inertia[0], inertia[1], gravity, params, dof, supply))
    return out


_ROW_SCALE = {"bore_m": ("bore_mm", 1e3), "rod_m": ("rod_mm", 1e3),
              "valve_rated_flow_m3_s": ("valve_rated_flow_l_min", 6e4),
              "valve_time_constant_s": ("valve_time_constant_ms", 1e3),
              "peak_load_pressure_pa": ("peak_load_pressure_mpa", 1e-6),
              "supply_pressure_pa": ("supply_pressure_mpa", 1e-6),
              "peak_hydraulic_power_w": ("peak_hydraulic_power_kw", 1e-3)}
# fields whose unit differs between roll and the stages: field -> (unit field, {unit: (column unit, scale)})
_SPLIT = {
    "required_motion": ("motion_unit", {"deg": ("deg", 1.0), "m": ("m", 1.0)}),
    "travel_limit": ("motion_unit", {"deg": ("deg", 1.0), "m": ("m", 1.0)}),
    "moving_inertia": ("moving_inertia_unit", {"kg m^2": ("kg_m2", 1.0), "kg": ("kg", 1.0)}),
    "peak_tracking_error": ("tracking_error_unit", {"deg": ("deg", 1.0), "m": ("mm", 1e3)}),
    "tracking_tolerance": ("tracking_error_unit", {"deg": ("deg", 1.0), "m": ("mm", 1e3)}),
}
_UNIT_COLUMNS = {unit_field for unit_field, _ in _SPLIT.values()}


def as_rows(sizings: list[DofSizing]) -> list[dict]:
    """Flat dicts for a CSV: every key names its unit and every row has the same keys.

    A quantity whose unit differs between roll and the stages gets one column per unit
    (``required_motion_deg`` / ``required_motion_m``, ``peak_tracking_error_deg`` /
    ``peak_tracking_error_mm``, ``moving_inertia_kg_m2`` / ``moving_inertia_kg``), None
    where it does not apply; bores in mm, flows in L/min, pressures in MPa, peak power in kW.
    """
    rows = []
    for s in sizings:
        row = {}
        for f in fields(s):
            name, value = f.name, getattr(s, f.name)
            if name in _UNIT_COLUMNS:
                continue
            if name in _SPLIT:
                unit_field, columns = _SPLIT[name]
                for unit, (suffix, scale) in columns.items():
                    row[f"{name}_{suffix}"] = value * scale if getattr(s, unit_field) == unit else None
            elif name in _ROW_SCALE:
                key, scale = _ROW_SCALE[name]
                row[key] = value * scale
            else:
                row[name] = value
        rows.append(row)
    return rows
