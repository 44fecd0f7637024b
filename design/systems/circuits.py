"""Circuit alternatives for the SMSP duty, side by side: the paper's energy argument.

Source: seeds/000_9d5aa348e19f5b2c.txt.  The abstract (line 5) reports that Stewart-platform
designs surveyed for the job "required hydraulic power supplies approaching 1.22 MW", and the
built SMSP "less than 100 kW"; sec. 2.2-2.4 (lines 57-73) give the three steps between them:
two heave/pitch masts in tension instead of six legs in compression (no buckling sizing),
three-way valves that let gravity lower the table (sec. 2.3), and an accumulator that carries
the up-stroke peaks (sec. 2.4: 90 kW, 13.8 MPa, 114 L against a 174 kW peak).

Every circuit here is sized quasi-statically for the same motion record (:class:`Motion`):

* loads come from the rigid body: for the masts through ``smsp.load_pressures`` (eq. 2-3,
  gravity, inertia, seal friction), for the Stewart legs through the Jacobian transpose of the
  same masses (``SMSPParams.masses``) and the same per-actuator seal friction;
* flows are A v per actuator;
* each actuator's servo valve follows the SMSP valve law (``ThreeWayServoValve``,
  Q = Q_rated x_v sqrt(dp / dp_rated)) and is sized for that actuator's peak flow: at the peak
  flow and the spool headroom each metering land drops its rated 3.5 MPa, or less if that
  would exceed a third of the supply (:func:`peak_valve_drop_pa`).  This is how the paper's
  own valve reads (379 L/min per mast, sec. 2.4, is both the mast's peak flow at time scale
  0.5 and the rating ``SMSPParams.valve_rated_flow_m3_s``);
* the supply pressure must cover the load pressure plus the valve drop at every sample;
  a four-way valve meters through two lands in series (Merritt's critical-centre valve,
  REFERENCE.md: Q_L = C_d w x_v sqrt((Ps - sgn(x_v) P_L) / rho)), a three-way valve through
  one;
* the installed power is the supply pressure times the peak, over the record, of the flow
  the pump must deliver at once (no accumulator), or the mean demand (accumulator);
* "optimum sizing" is the actuator area that minimises that power: the power grows with the
  area (the valve-drop share of Ps times the flow), so the optimum is the smallest area whose
  need just reaches the highest allowed supply pressure (``SizingRules.max_supply_pressure_pa``,
  the 21 MPa bound of the co-design), unless another condition sets a larger area (buckling
  of the Stewart legs: the supply is then lowered to what the larger area needs) or a lower
  pressure (the three-way down stroke).

Units are SI throughout; names carry them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from design.components.accumulator import GasAccumulator
from design.components.cylinder import (
    STEEL_YOUNGS_MODULUS_PA, annulus_area_m2, bore_for_annulus_m, euler_buckling_rod_m,
)
from design.components.fluid import hydraulic_power_w
from design.components.valve import orifice_drop_pa, orifice_rated_flow_m3_s, supply_leakage_m3_s
from design.systems.smsp import GRAVITY_M_S2, LPM, SMSPParams, cartesian_transform, load_pressures, supply_draw

SECONDS_PER_HOUR = 3600.0


def _check_range(name: str, value, low: float, high: float, unit: str, *, low_open=False, high_open=False) -> float:
    """``value`` as a float, or a ValueError naming the field, the value and the allowed range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    below = x <= low if low_open else x < low
    above = x >= high if high_open else x > high
    if not math.isfinite(x) or below or above:
        lo, hi = ("(" if low_open else "["), (")" if high_open else "]")
        raise ValueError(f"{name} = {value!r} is outside the allowed range {lo}{low:g}, {high:g}{hi} [{unit}]")
    return x


# --- rules shared by every circuit ------------------------------------------------------------
@dataclass(frozen=True)
class SizingRules:
    """How every circuit is sized.  Defaults equal ``optimize.smsp.SMSPRequirements()`` so the
    quasi-static rows and the co-designed optimum answer the same question
    (:meth:`from_requirements` copies them from a requirements object).

    Parameters
    ----------
    spool_headroom : fraction of full spool the duty may use (the rest is left to feedback) [-]
    max_supply_pressure_pa : highest supply setting allowed (servo-valve rating) [Pa]
    payload_kg : payload the supply is sized for, the heaviest of the family [kg]
    light_payload_kg : payload the three-way tank side is checked for (the gravity that lowers
        the table is smallest with it) [kg]
    min_load_pressure_fraction : a three-way mast's load pressure stays above this fraction of
        Ps (cavitation guard, seeds/000 sec. 4: Ps/6) [-]
    max_accumulator_volume_m3 : largest accumulator (the paper's 114 L, sec. 2.4) [m^3]
    """

    spool_headroom: float = 0.8
    max_supply_pressure_pa: float = 21e6
    payload_kg: float = 22.0e3 / GRAVITY_M_S2
    light_payload_kg: float = 0.0
    min_load_pressure_fraction: float = 1.0 / 6.0
    max_accumulator_volume_m3: float = 0.114

    def __post_init__(self):
        _check_range("spool_headroom", self.spool_headroom, 0.0, 1.0, "-", low_open=True)
        _check_range("max_supply_pressure_pa", self.max_supply_pressure_pa, 1e6, 50e6, "Pa")
        _check_range("payload_kg", self.payload_kg, 0.0, 1e5, "kg")
        _check_range("light_payload_kg", self.light_payload_kg, 0.0, self.payload_kg, "kg")
        _check_range("min_load_pressure_fraction", self.min_load_pressure_fraction, 0.0, 1.0, "-", high_open=True)
        _check_range("max_accumulator_volume_m3", self.max_accumulator_volume_m3, 0.0, 10.0, "m^3", low_open=True)

    @classmethod
    def from_requirements(cls, req) -> "SizingRules":
        """Rules from an ``optimize.smsp.SMSPRequirements`` (read by attribute, no import)."""
        return cls(req.spool_headroom, req.max_supply_pressure_pa, max(req.payloads_kg), min(req.payloads_kg),
                   req.min_load_pressure_fraction, req.max_accumulator_volume_m3)


# --- the motion record ------------------------------------------------------------------------
@dataclass(frozen=True)
class Motion:
    """Heave [m], pitch and roll [rad] of the table along one record, with their first two
    derivatives, sampled on ``t_s``."""

    t_s: np.ndarray
    heave: tuple[np.ndarray, np.ndarray, np.ndarray]
    pitch: tuple[np.ndarray, np.ndarray, np.ndarray]
    roll: tuple[np.ndarray, np.ndarray, np.ndarray]

    @classmethod
    def from_profile(cls, profile, dt_s: float) -> "Motion":
        """Sample a ``design.profiles.seastate.SeaStateProfile`` every ``dt_s`` (exact derivatives,
        ``SeaStateProfile.derivatives``)."""
        dt = _check_range("dt_s", dt_s, 0.0, profile.duration_s, "s", low_open=True)
        t = np.arange(0.0, profile.duration_s + 0.5 * dt, dt)
        return cls(t, *(tuple(np.asarray(x, dtype=float) for x in profile.derivatives(axis, t))
                        for axis in ("heave", "pitch", "roll")))

    @property
    def dt_s(self) -> float:
        """Sample step [s] (the record is sampled uniformly)."""
        return float(self.t_s[1] - self.t_s[0])

    @property
    def duration_s(self) -> float:
        """Length of the record [s], last sample minus first."""
        return float(self.t_s[-1] - self.t_s[0])

    def masts(self, mast_spacing_m: float):
        """(positions, velocities, accelerations) of the two masts, each a pair of arrays: the
        inverse Cartesian map of eq. 8, x_1,2 = heave +- (L/2) pitch (``smsp.cartesian_transform``)."""
        _, pair_inv = cartesian_transform(mast_spacing_m)
        m = np.array(pair_inv.full())
        out = []
        for h, th in zip(self.heave, self.pitch):
            out.append((m[0, 0] * h + m[0, 1] * th, m[1, 0] * h + m[1, 1] * th))
        return tuple(out)


# --- the physical lower bound -----------------------------------------------------------------
def mechanical_power_w(p: SMSPParams, motion: Motion, payload_kg: float, include_roll: bool = False) -> np.ndarray:
    """Mechanical power the table's motion demands at each sample [W].

    Heave: F v with F = m (a + g) (gravity included); pitch: J alpha omega.  m and J are the
    moving mass and pitch inertia of ``SMSPParams.masses`` (table + payload; SMSPParams carries
    no separate mast-rod mass, the 22 kN table weight of sec. 4 stands for all that moves).
    Friction is left out: it belongs to the hardware, not to the duty.  ``include_roll`` adds
    J alpha omega of roll with the same inertia (the SMSP moves roll with separate actuators,
    sec. 2.2, so the mast circuits do not see it).
    """
    m, j = p.masses(payload_kg)
    _, v, a = motion.heave
    _, w, alpha = motion.pitch
    power = m * (a + GRAVITY_M_S2) * v + j * alpha * w
    if include_roll:
        _, wr, ar = motion.roll
        power = power + j * ar * wr
    return power


def lower_bound_w(p: SMSPParams, motion: Motion, payload_kg: float, include_roll: bool = False) -> float:
    """Time average of the positive part of :func:`mechanical_power_w` [W].

    No circuit can supply less on average: a lossless drive that recovered every joule of
    negative power would still have to deliver this (one that also recovers it needs only
    the plain mean, close to zero over a long record).
    """
    return float(np.mean(np.maximum(mechanical_power_w(p, motion, payload_kg, include_roll), 0.0)))


# --- the result row ---------------------------------------------------------------------------
@dataclass(frozen=True)
class CircuitSizing:
    """One architecture sized for the duty.

    installed_power_w : pump power the sizing needs [W]
    supply_pressure_pa : supply (compensator) setting [Pa]
    peak_flow_m3_s : peak over the record of the flow the valves draw from the supply at once [m^3/s]
    rated_power_w : supply pressure times the sum of every actuator's own peak flow, the
        "valve ratings added up" count the paper's 174 kW uses (2 x 379 L/min, sec. 2.4) [W]
    mean_power_w : mean hydraulic power drawn from the pump over the record [W]
    leakage_m3_s : mean land leakage from the supply over the record, included in the mean power
        (and, with an accumulator, in the pump the mean demand needs) [m^3/s]
    """

    key: str
    name: str
    method: str
    n_actuators: int
    actuator_area_m2: float
    bore_m: float
    rod_m: float
    valve_rated_flow_m3_s: float
    supply_pressure_pa: float
    peak_flow_m3_s: float
    installed_power_w: float
    rated_power_w: float
    mean_power_w: float
    leakage_m3_s: float = 0.0
    accumulator_volume_m3: float = math.nan
    notes: str = ""

    @property
    def energy_per_hour_j(self) -> float:
        """Energy drawn from the pump per hour of sea state, mean power x 3600 s [J]."""
        return self.mean_power_w * SECONDS_PER_HOUR


def supply_row(key: str, name: str, method: str, area_m2: float, bore_m: float, rod_m: float,
               valve_rated_flow: float, supply_pa: float, valve_flows_m3_s: np.ndarray, actuator_flows_m3_s: np.ndarray,
               leak_m3_s: np.ndarray, notes: str = "") -> CircuitSizing:
    """A no-accumulator row at ``supply_pa``: the pump is sized for the peak of the valves'
    supply flows (actuators, samples) and draws, on average, those flows plus the land leakage
    at centre (samples).  Leakage is left out of the peak: at the peak flow the spools are near
    full opening, where the centre leakage paths are overlapped.  ``actuator_flows_m3_s``
    (|A v| per actuator) gives the count with every valve at its own peak, the paper's way."""
    flows = np.atleast_2d(valve_flows_m3_s).sum(axis=0)
    peaks = np.max(np.abs(np.atleast_2d(actuator_flows_m3_s)), axis=1)
    peak = float(np.max(flows))
    return CircuitSizing(key, name, method, np.atleast_2d(valve_flows_m3_s).shape[0], area_m2, bore_m, rod_m,
                         valve_rated_flow, supply_pa, peak, hydraulic_power_w(peak, supply_pa),
                         hydraulic_power_w(float(np.sum(peaks)), supply_pa),
                         hydraulic_power_w(float(np.mean(flows + leak_m3_s)), supply_pa),
                         float(np.mean(leak_m3_s)), notes=notes)


# --- valves and cylinders ---------------------------------------------------------------------
VALVE_DROP_SHARE_OF_SUPPLY = 1.0 / 3.0  # REFERENCE.md sizing habit: valve drop about Ps/3 at full speed
FOUR_WAY_LANDS = 2  # P->A and B->T in series
THREE_WAY_LANDS = 1  # supply->cylinder or cylinder->tank


def peak_valve_drop_pa(p: SMSPParams, lands: int, supply_pa: float) -> float:
    """Drop across the metering lands at an actuator's peak flow and the spool headroom [Pa].

    The valve is the smallest of the SMSP family (``ThreeWayServoValve``'s orifice law) that
    passes the actuator's peak flow with each land at its rated drop
    (``SMSPParams.valve_rated_drop_pa``, 3.5 MPa), or a larger one when that would take more
    than a third of the supply (REFERENCE.md: valve drop about Ps/3 at maximum speed).  At
    21 MPa both rules give the same four-way valve (2 x 3.5 MPa = 21 / 3).
    """
    return min(lands * p.valve_rated_drop_pa, VALVE_DROP_SHARE_OF_SUPPLY * supply_pa)


def valve_rated_flow_m3_s(peak_flow_m3_s: float, land_drop_at_peak_pa: float, rules: SizingRules,
                          p: SMSPParams) -> float:
    """Rated flow per land (at ``p.valve_rated_drop_pa``) of the valve that passes
    ``peak_flow_m3_s`` at the spool headroom with ``land_drop_at_peak_pa`` across a land: the
    inverse of ``ThreeWayServoValve.drop_needed``."""
    _check_range("land_drop_at_peak_pa", land_drop_at_peak_pa, 0.0, 1e9, "Pa", low_open=True)
    return orifice_rated_flow_m3_s(peak_flow_m3_s, rules.spool_headroom, land_drop_at_peak_pa, p.valve_rated_drop_pa)


def _flow_share_squared(v: np.ndarray) -> np.ndarray:
    """(|v| / max|v|)^2 per actuator row: the valve drop at each sample as a fraction of the
    drop at the peak (the orifice law at the fixed opening of the headroom, rated 1 at the peak)."""
    peak = np.max(np.abs(v), axis=1, keepdims=True)
    return orifice_drop_pa(np.abs(v), 1.0, np.where(peak > 0, peak, 1.0), 1.0)


def _min_area(load_n: np.ndarray, drop_pa: np.ndarray, supply_pa: float, what: str) -> float:
    """Smallest area A with load / A + drop <= supply at every sample [m^2]."""
    if np.any(drop_pa >= supply_pa):
        raise ValueError(f"{what}: the valve drop {np.max(drop_pa) / 1e6:.2f} MPa reaches the supply pressure "
                         f"{supply_pa / 1e6:.2f} MPa; allowed: below it")
    need = np.where(load_n > 0, load_n / (supply_pa - drop_pa), 0.0)
    return float(np.max(need))


def mast_forces_n(p: SMSPParams, motion: Motion, payload_kg: float) -> np.ndarray:
    """Force each mast must exert, up positive, (2, n) [N]: ``smsp.load_pressures`` (eq. 2-3
    with half the weight and the seal friction per mast) times the annulus.  It does not depend
    on the area."""
    _, vel, acc = motion.masts(p.mast_spacing_m)
    pr = load_pressures(p, acc, vel, payload_kg)
    return np.vstack([np.asarray(x, dtype=float) for x in pr]) * p.area_m2


def mast_bore_m(p: SMSPParams, area_m2: float) -> float:
    """Bore whose annulus is ``area_m2`` with the rod rule rod = rod_to_bore x bore."""
    return bore_for_annulus_m(area_m2, p.rod_to_bore)


# --- four-way circuits (both strokes powered) -------------------------------------------------
def four_way_supply_need_pa(force_n: np.ndarray, velocity_m_s: np.ndarray, area_m2: float, valve_drop_pa: np.ndarray):
    """Supply pressure a critical-centre four-way valve needs, per actuator and sample [Pa].

    Merritt (REFERENCE.md): Ps - sgn(x_v) P_L = 2 dp_land, with P_L = F / A the load pressure of
    a symmetric cylinder.  On an overrunning load (gravity lowering the table) the drop term
    can be small, but the outlet chamber must stay above tank: p_B = (Ps - |P_L|) / 2 >= 0.
    """
    p_load = force_n / area_m2
    return np.maximum(np.sign(velocity_m_s) * p_load + valve_drop_pa, np.abs(p_load))


def size_four_way(key: str, name: str, force_n: np.ndarray, velocity_m_s: np.ndarray, rules: SizingRules,
                  p: SMSPParams, min_area_m2: float = 0.0, notes: str = "") -> CircuitSizing:
    """Symmetric double-acting cylinders on four-way valves, no accumulator, optimum area.

    ``force_n`` (extension positive) and ``velocity_m_s`` are (actuators, samples).  The area is
    the smallest whose need fits under ``rules.max_supply_pressure_pa``, or ``min_area_m2`` if
    larger (buckling); the supply is then the need itself, found with the valve drop that goes
    with it (:func:`peak_valve_drop_pa`).  Every stroke draws A |v| from the supply (meter-in),
    so the pump sees the peak of the sum of |flows|.  The bore reported is that of a cylinder
    with the rod rule of ``p`` whose annulus is the area.
    """
    force_n, velocity_m_s = np.atleast_2d(force_n), np.atleast_2d(velocity_m_s)
    share = _flow_share_squared(velocity_m_s)
    top = rules.max_supply_pressure_pa
    forward = np.where(velocity_m_s >= 0, force_n, -force_n)
    by_force = max(_min_area(forward, peak_valve_drop_pa(p, FOUR_WAY_LANDS, top) * share, top, name),
                   _min_area(np.abs(force_n), 0.0 * share, top, name))
    area = max(by_force, min_area_m2)

    def excess(ps):
        drop = peak_valve_drop_pa(p, FOUR_WAY_LANDS, ps) * share
        return float(np.max(four_way_supply_need_pa(force_n, velocity_m_s, area, drop))) - ps

    hold = float(np.max(np.abs(force_n))) / area  # excess(hold) >= 0, excess(top) <= 0
    ps = top if area == by_force else brentq(excess, hold, top, xtol=1e3)
    flows = area * np.abs(velocity_m_s)
    land_drop = peak_valve_drop_pa(p, FOUR_WAY_LANDS, ps) / FOUR_WAY_LANDS
    bore = mast_bore_m(p, area)
    valve = valve_rated_flow_m3_s(float(np.max(flows)), land_drop, rules, p)
    leak = np.full(flows.shape[1], force_n.shape[0] * four_way_leakage_m3_s(p, ps))
    return supply_row(key, name, "quasi-static", area, bore, p.rod_to_bore * bore, valve, ps, flows, flows, leak, notes)


def four_way_leakage_m3_s(p: SMSPParams, supply_pa: float) -> float:
    """Supply leakage of one four-way valve at centre [m^3/s]: its two supply lands leak
    C_l ((Ps - p_A) + (Ps - p_B)) = C_l Ps, since p_A + p_B = Ps at centre; C_l is
    ``SMSPParams.valve_leakage_m3_s_pa`` per land, whatever the valve's size (as in the co-design)."""
    return supply_leakage_m3_s(p.valve_leakage_m3_s_pa, supply_pa, supply_pa, 2)


def four_way_masts(p: SMSPParams, rules: SizingRules, motion: Motion) -> CircuitSizing:
    """(2) The two heave masts as symmetric cylinders on four-way valves: no gravity assistance
    (the down stroke is powered too), no accumulator."""
    _, vel, _ = motion.masts(p.mast_spacing_m)
    return size_four_way("four_way_masts", "two masts, four-way", mast_forces_n(p, motion, rules.payload_kg),
                         np.vstack(vel), rules, p,
                         notes="symmetric cylinders, both strokes metered in from the supply")


# --- three-way gravity-assisted masts ---------------------------------------------------------
@dataclass(frozen=True)
class ThreeWayDuty:
    """What the three-way masts' sizing needs from the record, per mast (2, n)."""

    force_heavy_n: np.ndarray
    force_light_n: np.ndarray
    velocity_m_s: np.ndarray

    @classmethod
    def of(cls, p: SMSPParams, rules: SizingRules, motion: Motion) -> "ThreeWayDuty":
        """Duty of design ``p`` on ``motion``: mast forces at the rules' heavy and light payloads,
        and mast velocities."""
        _, vel, _ = motion.masts(p.mast_spacing_m)
        return cls(mast_forces_n(p, motion, rules.payload_kg), mast_forces_n(p, motion, rules.light_payload_kg),
                   np.vstack(vel))

    @property
    def up_m_s(self):
        """Upward mast velocity, zero going down (2, n) [m/s]: the supply-metered stroke."""
        return np.maximum(self.velocity_m_s, 0.0)

    @property
    def down_m_s(self):
        """Downward mast speed, zero going up (2, n) [m/s]: the tank-metered stroke."""
        return np.maximum(-self.velocity_m_s, 0.0)

    def supply_velocity_m_s(self) -> np.ndarray:
        """Sum of the masts' upward velocities: supply flow / area (sec. 2.3)."""
        return self.up_m_s.sum(axis=0)


def three_way_drop_pa(duty: ThreeWayDuty, p: SMSPParams, sizing_supply_pa: float) -> np.ndarray:
    """Drop of the metering land per mast and sample (2, n) [Pa]: one valve per mast, sized for
    the mast's peak |flow| (either stroke) at the spool headroom and a supply of
    ``sizing_supply_pa`` (:func:`peak_valve_drop_pa`)."""
    return peak_valve_drop_pa(p, THREE_WAY_LANDS, sizing_supply_pa) * _flow_share_squared(duty.velocity_m_s)


def three_way_area_m2(duty: ThreeWayDuty, p: SMSPParams, supply_pa: float, what: str = "three-way masts") -> float:
    """Smallest annulus whose up strokes fit under ``supply_pa`` [m^2]: on the up stroke the
    supply land meters, Ps >= F_heavy / A + dp_land (sec. 2.3), at the heaviest payload."""
    up = duty.velocity_m_s > 0
    drop = three_way_drop_pa(duty, p, supply_pa)
    return _min_area(np.where(up, duty.force_heavy_n, 0.0), np.where(up, drop, 0.0), supply_pa, what)


def three_way_down_stroke_margin_pa(duty: ThreeWayDuty, rules: SizingRules, area_m2: float, drop_pa: np.ndarray,
                                    supply_heavy_pa: float, band_ratio: float = 1.0) -> float:
    """Smallest pressure margin of the conditions a gravity-lowered mast must meet, >= 0 when
    all hold [Pa].

    * Tank land: on the down stroke gravity alone pushes the oil out, so the load pressure
      at the lightest payload must cover the land's drop, F_light / A >= dp_land (independent
      of the supply).
    * Cavitation guard (sec. 4): the load pressure stays above ``min_load_pressure_fraction``
      x Ps.  Each payload runs with its own supply setting (sec. 4: "the supply pressure was
      reduced or increased accordingly"): the heaviest at ``supply_heavy_pa``, the lightest at
      the lowest setting that still lifts it, times ``band_ratio`` when an accumulator lets
      the pressure float up to that much above its floor.
    ``drop_pa`` is the metering land's drop per mast and sample (:func:`three_way_drop_pa`).  A
    mast force that reaches zero (the table would lift off the rods) gives a negative margin.
    """
    drop = drop_pa
    p_heavy, p_light = duty.force_heavy_n / area_m2, duty.force_light_n / area_m2
    down, up = duty.velocity_m_s < 0, duty.velocity_m_s > 0
    tank = np.min(np.where(down, p_light - drop, np.inf))
    light_setting = band_ratio * float(np.max(np.where(up, p_light + drop, 0.0)))
    frac = rules.min_load_pressure_fraction
    guard_heavy = float(np.min(p_heavy)) - frac * supply_heavy_pa
    guard_light = float(np.min(p_light)) - frac * light_setting
    return float(min(tank, guard_heavy, guard_light, np.min(p_light)))


def _three_way_valve(duty: ThreeWayDuty, p: SMSPParams, rules: SizingRules, area_m2: float, sizing_supply_pa: float):
    """Rated flow of the three-way valve sized for the mast's peak |flow| [m^3/s]."""
    return valve_rated_flow_m3_s(float(np.max(area_m2 * np.abs(duty.velocity_m_s))),
                                 peak_valve_drop_pa(p, THREE_WAY_LANDS, sizing_supply_pa), rules, p)


def three_way_leakage_m3_s(duty: ThreeWayDuty, p: SMSPParams, area_m2: float, supply_pa: float) -> np.ndarray:
    """What the two valves draw from the supply beyond the metered up-stroke flow A sum_i v_i+,
    per sample [m^3/s], at the lightest payload: the supply land's leak, and on the up stroke
    the cylinder's leak to tank that the metering land makes up (``ThreeWayServoValve.supply_draw_m3_s``,
    the law ``optimize.smsp`` and the simulation use); C_l is ``SMSPParams.valve_leakage_m3_s_pa``
    whatever the valve's size."""
    draw = supply_draw(p, area_m2 * duty.velocity_m_s, supply_pa, duty.force_light_n / area_m2)
    return np.asarray(draw, dtype=float).ravel() - area_m2 * duty.supply_velocity_m_s()


def _three_way_row(key, name, method, duty: ThreeWayDuty, p: SMSPParams, area: float, supply_pa: float,
                   valve_rated_flow: float, notes: str) -> CircuitSizing:
    bore = mast_bore_m(p, area)
    leak = three_way_leakage_m3_s(duty, p, area, supply_pa)
    return supply_row(key, name, method, area, bore, p.rod_to_bore * bore, valve_rated_flow, supply_pa,
                      area * duty.up_m_s, area * duty.velocity_m_s, leak, notes)


def _highest_feasible_pa(margin, high_pa: float, low_pa: float, what: str, n_grid: int = 80) -> float:
    """Highest pressure in [low_pa, high_pa] where ``margin`` >= 0: a downward scan, then a
    bisection to 1 kPa between the first feasible grid point and the one above it."""
    grid = np.linspace(high_pa, low_pa, n_grid)
    values = [margin(x) for x in grid]
    if values[0] >= 0.0:
        return high_pa
    for k in range(1, n_grid):
        if values[k] >= 0.0:
            return brentq(margin, grid[k], grid[k - 1], xtol=1e3) if values[k] > 0 else float(grid[k])
    raise ValueError(f"{what}: no supply pressure between {low_pa / 1e6:.2f} and {high_pa / 1e6:.2f} MPa meets the "
                     f"down-stroke conditions (best margin {max(values) / 1e6:.2f} MPa; allowed: >= 0)")


def three_way_masts(p: SMSPParams, rules: SizingRules, motion: Motion) -> CircuitSizing:
    """(3) The gravity-assisted three-way masts (sec. 2.3), no accumulator, optimum sizing.

    pump = Ps x peak of the up-stroke supply flow.  The power falls as Ps rises (smaller
    annulus, so a smaller valve-drop share), so Ps is the highest allowed one at which the
    down-stroke conditions still hold (:func:`three_way_down_stroke_margin_pa`).
    """
    duty = ThreeWayDuty.of(p, rules, motion)
    what = "three-way masts"

    def margin(ps):
        area = three_way_area_m2(duty, p, ps, what)
        return three_way_down_stroke_margin_pa(duty, rules, area, three_way_drop_pa(duty, p, ps), ps)

    ps = _highest_feasible_pa(margin, rules.max_supply_pressure_pa, 0.1 * rules.max_supply_pressure_pa, what)
    area = three_way_area_m2(duty, p, ps, what)
    valve = _three_way_valve(duty, p, rules, area, ps)
    return _three_way_row("three_way_masts", "two masts, three-way", "quasi-static", duty, p, area, ps,
                          valve, "supply flow only on up strokes; down strokes throttled to tank")


def three_way_paper_hardware(p: SMSPParams, rules: SizingRules, motion: Motion) -> CircuitSizing:
    """(3) on the paper's hardware as given in ``p`` (8.3 cm bore, 13.8 MPa, 379 L/min valves,
    sec. 2.2-2.4): the pump the duty's peak supply flow would need without the accumulator.

    The note reports the supply pressure the duty needs on this hardware at the spool
    headroom (load plus the drop of the given valve), which may differ from the setting.
    """
    duty = ThreeWayDuty.of(p, rules, motion)
    valve = p.valve()
    need = duty.force_heavy_n / p.area_m2 + valve.drop_needed(p.area_m2 * duty.up_m_s, rules.spool_headroom)
    need = float(np.max(np.where(duty.velocity_m_s > 0, need, 0.0)))
    return _three_way_row("three_way_paper", "two masts, three-way, paper hardware", "quasi-static", duty, p,
                          p.area_m2, p.supply_pressure_pa, p.valve_rated_flow_m3_s,
                          f"bore {p.bore_m * 1e3:.0f} mm, Ps {p.supply_pressure_pa / 1e6:.1f} MPa and "
                          f"{p.valve_rated_flow_m3_s / LPM:.0f} L/min valves as built; the duty needs "
                          f"{need / 1e6:.1f} MPa at {rules.spool_headroom:.0%} spool")


# --- three-way masts with an accumulator: the quasi-static bound ------------------------------
def usable_fraction(p_low_pa: float, p_high_pa: float, polytropic_index: float, precharge_fraction: float = 0.9) -> float:
    """Oil delivered between p_high and p_low per unit of accumulator volume (REFERENCE.md:
    dV = V0 [(p0/p1)^(1/n) - (p0/p2)^(1/n)]) with the pre-charge at ``precharge_fraction`` x p_low;
    the gas law is :class:`GasAccumulator`'s."""
    unit = GasAccumulator(1.0, precharge_fraction * p_low_pa, polytropic_index)
    return float(unit.usable_volume_m3(p_low_pa, p_high_pa))


def max_drawdown_m3(demand_m3_s: np.ndarray, pump_m3_s: float, dt_s: float) -> float:
    """Largest oil deficit of an accumulator that starts full and is topped up by a pump of
    constant flow (the compensator spills the excess once full) [m^3].

    The deficit follows d_k = max(0, d_(k-1) + (q_k - Q_p) dt), whose solution is the
    cumulative sum S_k minus its running minimum (with S_0 = 0)."""
    s = np.concatenate([[0.0], np.cumsum((np.asarray(demand_m3_s, dtype=float) - pump_m3_s) * dt_s)])
    return float(np.max(s - np.minimum.accumulate(s)))


BLADDER_MAX_RATIO = 4.0  # p_max <= 4 p0 for a bladder accumulator (REFERENCE.md)
PRECHARGE_FRACTION = 0.9  # p0 = 0.9 p_min (REFERENCE.md)
_INFEASIBLE_W = 1e15


def three_way_accumulator_bound(p: SMSPParams, rules: SizingRules, motion: Motion) -> CircuitSizing:
    """(4, quick) Three-way masts with an accumulator: the quasi-static bound, not the optimum.

    The supply floats in a band [p_low, p_high], p_high <= ``rules.max_supply_pressure_pa``;
    the masts are sized so that p_low covers every up-stroke need (load + valve drop).  The
    demand is the valves' supply draw at the lightest payload and Ps = p_high (the metered flow
    and the leakage of :func:`three_way_leakage_m3_s`, as ``optimize.smsp`` counts it).
    A pump of constant flow Q_p at p_high (installed = p_high Q_p) and an accumulator (pre-charge 0.9 p_low, the
    polytropic index of ``p``) that holds the largest oil deficit of that pump over the record
    between p_high and p_low carry it.  Q_p is the mean demand (installed = the mean supply
    power at the top of the band plus leakage) or, if that needs an accumulator larger than
    ``rules.max_accumulator_volume_m3``, the smallest flow that fits it.  The band is the one
    that minimises p_high Q_p with the down-stroke conditions met: a narrow band lets the
    masts work nearer p_high (less flow), a wide one needs less accumulator, a low p_high
    leaks less.

    A quasi-static estimate, not a strict bound either way: optimistic because it ignores the
    controller and the optimiser's reserves; conservative because it holds every up stroke to
    the band's floor at any instant (the optimum lets the pressure's time course decide) and
    because a constant-power pump (the paper's and the co-design's) delivers more than
    P / p_high whenever the pressure sags.  On the design records it is within 3 % of the
    co-designed optimum at time scale 0.5 and 50 % above it at time scale 1.
    """
    duty = ThreeWayDuty.of(p, rules, motion)
    what = "three-way masts with accumulator"
    v_max, dt = rules.max_accumulator_volume_m3, motion.dt_s
    floor = 0.1 * rules.max_supply_pressure_pa

    def design(high, ratio):
        """(installed power, pump flow, area, demand, leak) for a band top and ratio; an infeasible
        band returns a power far above any design (finite, so the scalar search stays numeric)."""
        low = high / ratio
        if low <= floor:
            return _INFEASIBLE_W, None, None, None, None
        area = three_way_area_m2(duty, p, low, what)
        if three_way_down_stroke_margin_pa(duty, rules, area, three_way_drop_pa(duty, p, low), high, ratio) < 0.0:
            return _INFEASIBLE_W, None, None, None, None
        leak = three_way_leakage_m3_s(duty, p, area, high)
        q = area * duty.supply_velocity_m_s() + leak
        usable = usable_fraction(low, high, p.polytropic_index, PRECHARGE_FRACTION)
        mean = float(np.mean(q))
        if max_drawdown_m3(q, mean, dt) / usable <= v_max:
            pump = mean
        else:
            pump = brentq(lambda x: max_drawdown_m3(q, x, dt) / usable - v_max, mean, float(np.max(q)), xtol=1e-10)
        return hydraulic_power_w(pump, high), pump, area, q, float(np.mean(leak))

    top = rules.max_supply_pressure_pa
    highs = np.linspace(max(2.0 * floor, 0.3 * top), top, 15)
    ratios = 1.0 + np.geomspace(1e-3, BLADDER_MAX_RATIO * PRECHARGE_FRACTION - 1.0, 30)
    grid = np.array([[design(h, r)[0] for r in ratios] for h in highs])
    if np.min(grid) >= _INFEASIBLE_W:
        raise ValueError(f"{what}: no supply band up to max_supply_pressure_pa = {top / 1e6:.1f} MPa meets the "
                         "down-stroke conditions; allowed: a band whose margin is >= 0")
    i, j = np.unravel_index(np.argmin(grid), grid.shape)
    high, ratio = float(highs[i]), float(ratios[j])
    # one round of coordinate refinement between the neighbouring grid points
    r_lo, r_hi = ratios[max(j - 1, 0)], ratios[min(j + 1, len(ratios) - 1)]
    res = minimize_scalar(lambda r: design(high, r)[0], bounds=(r_lo, r_hi), method="bounded")
    ratio = float(res.x) if res.fun <= grid[i, j] else ratio
    h_lo, h_hi = highs[max(i - 1, 0)], highs[min(i + 1, len(highs) - 1)]
    res = minimize_scalar(lambda h: design(h, ratio)[0], bounds=(h_lo, h_hi), method="bounded")
    high = float(res.x) if res.fun <= design(high, ratio)[0] else high
    power, pump, area, q, _ = design(high, ratio)
    low, mean = high / ratio, float(np.mean(q))
    volume = max_drawdown_m3(q, pump, dt) / usable_fraction(low, high, p.polytropic_index, PRECHARGE_FRACTION)
    valve = _three_way_valve(duty, p, rules, area, low)
    row = _three_way_row("three_way_accumulator", "two masts, three-way + accumulator (bound)", "quasi-static bound",
                         duty, p, area, high, valve,
                         f"band {low / 1e6:.1f}-{high / 1e6:.1f} MPa; pump {pump / mean:.2f} x the mean demand")
    return replace(row, installed_power_w=power, mean_power_w=hydraulic_power_w(mean, high),
                   accumulator_volume_m3=volume)


def three_way_accumulator_hardware(p: SMSPParams, rules: SizingRules, motion: Motion, mean_power_w: float,
                                   key: str, name: str, method: str, notes: str = "") -> CircuitSizing:
    """Row for a given three-way + accumulator design, e.g. the co-designed optimum of
    ``optimize.smsp``: the hardware is ``p`` (bore, Ps, valve, accumulator) and the installed
    power its ``pump_power_w``; ``mean_power_w`` is what the pump delivers on average over the
    record (the caller integrates the supply pressure)."""
    duty = ThreeWayDuty.of(p, rules, motion)
    row = _three_way_row(key, name, method, duty, p, p.area_m2, p.supply_pressure_pa, p.valve_rated_flow_m3_s, notes)
    return replace(row, installed_power_w=p.pump_power_w, mean_power_w=mean_power_w,
                   accumulator_volume_m3=p.accumulator_volume_m3)


# --- the Stewart platform ---------------------------------------------------------------------
@dataclass(frozen=True)
class StewartGeometry:
    """A plausible 6-6 Stewart platform for the SMSP's job (not in the paper; chosen here).

    Joints sit in three pairs on a base circle and three pairs on a platform circle, the
    platform pairs turned 60 deg (the classic semi-regular hexagon); each leg joins a base joint
    to the nearest platform joint of the neighbouring pair.  Defaults: a 2.5 m base radius
    and a 1.5 m platform radius (a 3 m platform, a little larger than the 2 m SMSP table, for
    the 2.3 t payload), +-15 deg between the joints of a pair, and a neutral height of 5.5 m
    so that the shortest leg over the workspace (3.0 m heave, +-10 deg roll, +-2 deg pitch,
    sec. 2.1) still holds a cylinder whose closed length is its stroke plus ``dead_length_m``.

    The legs are below the platform, in compression, pinned at both ends (spherical or
    universal joints): Euler buckling with an effective length factor 1 at the longest leg,
    the rod alone taken as the column (the tube only stiffens it; conservative), with
    ``buckling_safety_factor`` (3.5, a usual figure in cylinder makers' buckling charts).
    The centre of mass is at the platform's joint plane (the mast model has no offset either)
    and the table's inertia isotropic, J = m r_g^2 with the SMSP's radius of gyration, so the
    gyroscopic term vanishes.  Leg masses are left out (the masts' are too).
    """

    base_radius_m: float = 2.5
    platform_radius_m: float = 1.5
    base_half_angle_deg: float = 15.0
    platform_half_angle_deg: float = 15.0
    neutral_height_m: float = 5.5
    dead_length_m: float = 0.5
    buckling_safety_factor: float = 3.5
    youngs_modulus_pa: float = STEEL_YOUNGS_MODULUS_PA
    heave_travel_m: float = 3.0
    roll_range_rad: float = math.radians(10.0)
    pitch_range_rad: float = math.radians(2.0)

    def __post_init__(self):
        _check_range("base_radius_m", self.base_radius_m, 0.1, 20.0, "m")
        _check_range("platform_radius_m", self.platform_radius_m, 0.1, 20.0, "m")
        _check_range("base_half_angle_deg", self.base_half_angle_deg, 0.0, 60.0, "deg", high_open=True)
        _check_range("platform_half_angle_deg", self.platform_half_angle_deg, 0.0, 60.0, "deg", high_open=True)
        _check_range("neutral_height_m", self.neutral_height_m, 0.1, 50.0, "m")
        _check_range("dead_length_m", self.dead_length_m, 0.0, 10.0, "m")
        _check_range("buckling_safety_factor", self.buckling_safety_factor, 1.0, 20.0, "-")
        _check_range("youngs_modulus_pa", self.youngs_modulus_pa, 1e9, 1e12, "Pa")

    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Base joints (world) and platform joints (platform frame, origin at the centre of mass),
        each (6, 3) [m]; row i of both is leg i."""
        gb, gp = math.radians(self.base_half_angle_deg), math.radians(self.platform_half_angle_deg)
        base, plat = [], []
        for k in range(3):
            c = math.radians(120.0 * k)
            for side in (-1.0, 1.0):
                ab = c + side * gb
                ap = c + side * (math.radians(60.0) - gp)  # nearest joint of the neighbouring platform pair
                base.append((self.base_radius_m * math.cos(ab), self.base_radius_m * math.sin(ab), 0.0))
                plat.append((self.platform_radius_m * math.cos(ap), self.platform_radius_m * math.sin(ap), 0.0))
        return np.array(base), np.array(plat)

    def leg_lengths_m(self, heave_m, pitch_rad, roll_rad) -> np.ndarray:
        """Leg lengths (6, n) for poses about the neutral one."""
        base, plat = self.joints()
        rot = rotation(np.atleast_1d(pitch_rad), np.atleast_1d(roll_rad))
        pos = np.stack([0 * np.atleast_1d(heave_m), 0 * np.atleast_1d(heave_m),
                        self.neutral_height_m + np.atleast_1d(heave_m)], axis=1)
        tips = pos[:, None, :] + np.einsum("nij,kj->nki", rot, plat)
        return np.linalg.norm(tips - base[None], axis=2).T

    def workspace_lengths_m(self) -> tuple[float, float]:
        """Shortest and longest leg over the corners of the workspace (heave +-travel/2, roll and
        pitch at their ranges) [m]."""
        h, r, q = self.heave_travel_m / 2.0, self.roll_range_rad, self.pitch_range_rad
        corners = np.array([(a, b, c) for a in (-h, 0.0, h) for b in (-q, 0.0, q) for c in (-r, 0.0, r)])
        lengths = self.leg_lengths_m(corners[:, 0], corners[:, 1], corners[:, 2])
        return float(lengths.min()), float(lengths.max())

    @property
    def stroke_m(self) -> float:
        """Cylinder stroke the workspace needs: longest minus shortest leg [m]."""
        lo, hi = self.workspace_lengths_m()
        return hi - lo

    def check_fits(self):
        """ValueError if the shortest leg cannot hold a cylinder of the needed stroke."""
        lo, _ = self.workspace_lengths_m()
        need = self.stroke_m + self.dead_length_m
        if lo < need:
            raise ValueError(f"neutral_height_m = {self.neutral_height_m:g}: the shortest leg is {lo:.2f} m but a cylinder "
                             f"of {self.stroke_m:.2f} m stroke is {need:.2f} m closed; allowed: a height whose shortest "
                             "leg is at least stroke + dead_length_m")

    def buckling_rod_m(self, force_n: float) -> float:
        """Rod diameter that carries ``force_n`` in compression at the longest leg with the
        safety factor: F_cr = pi^2 E I / L^2, I = pi d^4 / 64 (Euler, pinned-pinned)."""
        _, longest = self.workspace_lengths_m()
        return euler_buckling_rod_m(force_n, longest, self.buckling_safety_factor, self.youngs_modulus_pa)


def rotation(pitch_rad: np.ndarray, roll_rad: np.ndarray) -> np.ndarray:
    """R = R_y(pitch) R_x(roll), (n, 3, 3): pitch about the platform's y axis (the SMSP masts'
    axis, eq. 7), roll about x."""
    cp, sp, cr, sr = np.cos(pitch_rad), np.sin(pitch_rad), np.cos(roll_rad), np.sin(roll_rad)
    z, o = np.zeros_like(cp), np.ones_like(cp)
    ry = np.stack([np.stack([cp, z, sp], -1), np.stack([z, o, z], -1), np.stack([-sp, z, cp], -1)], -2)
    rx = np.stack([np.stack([o, z, z], -1), np.stack([z, cr, -sr], -1), np.stack([z, sr, cr], -1)], -2)
    return ry @ rx


@dataclass(frozen=True)
class LegDuty:
    """Leg lengths, extension velocities and actuator forces (extension positive), (6, n) [SI]."""

    length_m: np.ndarray
    velocity_m_s: np.ndarray
    force_n: np.ndarray


def stewart_legs(p: SMSPParams, geometry: StewartGeometry, motion: Motion, payload_kg: float) -> LegDuty:
    """Inverse kinematics and quasi-static leg forces along the record.

    Pose: platform centre at the neutral height + heave, R = R_y(pitch) R_x(roll).
    omega = pitch_dot y + R_y(pitch) roll_dot x; alpha its derivative.  Leg i runs from base
    joint b_i to platform joint p + R a_i, unit vector u_i; its extension rate is
    u_i . (p_dot + omega x R a_i).  Forces: the rigid-body wrench on the table,
    sum f_i u_i = m (p_ddot + g z) and sum (R a_i) x f_i u_i = J alpha (isotropic J), is solved
    for the six leg forces (the Jacobian transpose); each actuator adds its seal friction,
    ``p.viscous_friction_ns_m`` x its velocity, as the masts do.
    """
    m, j = p.masses(payload_kg)
    base, plat = geometry.joints()
    h, hv, ha = motion.heave
    th, thv, tha = motion.pitch
    ph, phv, pha = motion.roll
    n = len(motion.t_s)
    rot = rotation(th, ph)
    ey, ex = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    ry = rotation(th, np.zeros_like(th))
    ry_ex = ry @ ex  # (n, 3)
    omega = thv[:, None] * ey + phv[:, None] * ry_ex
    alpha = tha[:, None] * ey + pha[:, None] * ry_ex + np.cross(thv[:, None] * ey, phv[:, None] * ry_ex)
    pos = np.stack([np.zeros(n), np.zeros(n), geometry.neutral_height_m + h], axis=1)
    vel = np.stack([np.zeros(n), np.zeros(n), hv], axis=1)
    acc = np.stack([np.zeros(n), np.zeros(n), ha], axis=1)
    arms = np.einsum("nij,kj->nki", rot, plat)  # (n, 6, 3) platform joints from the centre, world axes
    legs = pos[:, None, :] + arms - base[None]
    length = np.linalg.norm(legs, axis=2)
    unit = legs / length[..., None]
    tip_vel = vel[:, None, :] + np.cross(omega[:, None, :], arms)
    leg_vel = np.einsum("nki,nki->nk", unit, tip_vel)
    jac_t = np.concatenate([unit, np.cross(arms, unit)], axis=2).transpose(0, 2, 1)  # (n, 6 wrench, 6 legs)
    wrench = np.concatenate([m * (acc + GRAVITY_M_S2 * np.array([0.0, 0.0, 1.0])), j * alpha], axis=1)
    force = np.linalg.solve(jac_t, wrench[..., None])[..., 0]
    force = force + p.viscous_friction_ns_m * leg_vel
    return LegDuty(length.T, leg_vel.T, force.T)


def stewart_leg_area(p: SMSPParams, geometry: StewartGeometry, legs: LegDuty) -> tuple[float, float, float]:
    """(area, bore, rod) of the buckling-sized symmetric leg cylinder [m^2, m, m].

    The rod carries the peak compressive leg force without buckling (StewartGeometry); the bore
    follows the SMSP's rod rule (rod = rod_to_bore x bore, ISO area ratio about 1.6), and the
    symmetric (double-rod) cylinder's effective area is the annulus.
    """
    peak_compression = float(np.max(legs.force_n))
    rod = geometry.buckling_rod_m(max(peak_compression, 0.0))
    bore = rod / p.rod_to_bore
    return annulus_area_m2(bore, rod), bore, rod


def stewart_platform(p: SMSPParams, rules: SizingRules, motion: Motion,
                     geometry: StewartGeometry = StewartGeometry()) -> CircuitSizing:
    """(1) Six symmetric legs on four-way valves, no accumulator, sized for the duty: the leg area
    is the larger of the buckling-sized one and the smallest the supply bound allows."""
    geometry.check_fits()
    legs = stewart_legs(p, geometry, motion, rules.payload_kg)
    area, bore, rod = stewart_leg_area(p, geometry, legs)
    return size_four_way("stewart", "Stewart platform, sized for the duty", legs.force_n, legs.velocity_m_s, rules, p,
                         min_area_m2=area,
                         notes=f"legs {legs.length_m.min():.2f}-{legs.length_m.max():.2f} m on the record; rod "
                               f"{rod * 1e3:.0f} mm, bore {bore * 1e3:.0f} mm for buckling")


def stewart_survey_rating(p: SMSPParams, rules: SizingRules, motion: Motion,
                          geometry: StewartGeometry = StewartGeometry()) -> CircuitSizing:
    """(1, as surveyed) The same buckling-sized Stewart rated the traditional way (abstract:
    "Pumps are selected based upon required peak power demands, valves are chosen primarily
    for their rated flow"): the supply at the rated pressure ``rules.max_supply_pressure_pa``
    and the pump for every leg's valve at its rated flow at once (the sum of the six legs' peak
    flows, leakage not counted, as in the paper's own 2 x 379 L/min).  The mean power is what
    the legs draw at that pressure, leakage included."""
    row = stewart_platform(p, rules, motion, geometry)
    ps = rules.max_supply_pressure_pa
    legs = stewart_legs(p, geometry, motion, rules.payload_kg)
    flows = row.actuator_area_m2 * np.abs(legs.velocity_m_s)
    total = float(np.sum(np.max(flows, axis=1)))
    leak = flows.shape[0] * four_way_leakage_m3_s(p, ps)
    rated = hydraulic_power_w(total, ps)
    return replace(row, key="stewart_rated", name="Stewart platform, rated as surveyed", method="valve ratings added",
                   supply_pressure_pa=ps, peak_flow_m3_s=total, installed_power_w=rated, rated_power_w=rated,
                   mean_power_w=hydraulic_power_w(float(np.mean(flows.sum(axis=0))) + leak, ps), leakage_m3_s=leak,
                   notes=f"Ps at the rated {ps / 1e6:.0f} MPa, every leg at its peak flow at once; " + row.notes)


__all__ = [
    "CircuitSizing", "LegDuty", "Motion", "SizingRules", "StewartGeometry", "ThreeWayDuty",
    "four_way_leakage_m3_s", "four_way_masts", "four_way_supply_need_pa", "lower_bound_w", "mast_bore_m",
    "mast_forces_n", "max_drawdown_m3", "mechanical_power_w", "peak_valve_drop_pa", "rotation", "size_four_way",
    "stewart_leg_area", "stewart_legs", "stewart_platform", "stewart_survey_rating", "supply_row",
    "three_way_accumulator_bound", "three_way_accumulator_hardware", "three_way_area_m2",
    "three_way_down_stroke_margin_pa", "three_way_drop_pa", "three_way_leakage_m3_s", "three_way_masts",
    "three_way_paper_hardware", "usable_fraction", "valve_rated_flow_m3_s",
]
