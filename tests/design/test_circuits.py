"""Circuit alternatives for the SMSP duty (design.systems.circuits), quasi-static only: fast.

Every paper figure is from seeds/000_9d5aa348e19f5b2c.txt, cited by section next to the test:
abstract (line 5): Stewart designs "approaching 1.22 MW", the built SMSP "less than 100 kW";
sec. 2.3 (line 69): gravity-assisted three-way masts cut the power "in about half";
sec. 2.4 (line 73): 379 L/min per mast, 757 L/min net at 13.8 MPa, "approximately 174 kW".
"""
import math
from dataclasses import replace

import numpy as np
import pytest

from design.systems.circuits import (
    Motion, SizingRules, StewartGeometry, ThreeWayDuty, four_way_masts, four_way_supply_need_pa, lower_bound_w,
    mast_forces_n, max_drawdown_m3, mechanical_power_w, peak_valve_drop_pa, stewart_legs, stewart_platform,
    stewart_survey_rating, three_way_accumulator_bound, three_way_masts, three_way_paper_hardware, usable_fraction,
)
from design.systems.smsp import GRAVITY_M_S2, LPM, SMSPParams
from design.systems.smsp_design import SMSPDuty, SMSPRequirements

P = SMSPParams()
RULES = SizingRules()
BUILDERS = {"stewart": stewart_platform, "four_way_masts": four_way_masts, "three_way_masts": three_way_masts,
            "three_way_accumulator": three_way_accumulator_bound}


@pytest.fixture(scope="module")
def motions():
    """The design records of SMSPDuty at time scale 0.5 (the paper's 0.4 g case) and 1 (real time)."""
    out = {}
    for k in (0.5, 1.0):
        duty = SMSPDuty(time_scale=k)
        out[k] = Motion.from_profile(duty.profile("design"), duty.duty_dt_s)
    return out


@pytest.fixture(scope="module")
def rows(motions):
    out = {k: {key: build(P, RULES, m) for key, build in BUILDERS.items()} for k, m in motions.items()}
    for k, m in motions.items():
        out[k]["stewart_rated"] = stewart_survey_rating(P, RULES, m)
        out[k]["three_way_paper"] = three_way_paper_hardware(P, RULES, m)
    return out


# --- the table's claims -------------------------------------------------------------------------
@pytest.mark.parametrize("scale", [0.5, 1.0])
def test_lower_bound_is_below_every_installed_power(motions, rows, scale):
    bound = lower_bound_w(P, motions[scale], RULES.payload_kg)
    assert bound > 1e3  # a real number, not a degenerate zero
    for key, row in rows[scale].items():
        assert row.installed_power_w > bound, key
        assert row.mean_power_w > bound, key  # no circuit here recovers energy


@pytest.mark.parametrize("scale", [0.5, 1.0])
def test_ordering_stewart_four_way_three_way_accumulator(rows, scale):
    """The paper's argument in order (abstract, sec. 2.2-2.4): each step lowers the installed power."""
    r = {k: v.installed_power_w for k, v in rows[scale].items()}
    assert r["stewart_rated"] > r["stewart"] > r["four_way_masts"] > r["three_way_masts"] > r["three_way_accumulator"]


def test_three_way_on_paper_hardware_reproduces_174_kw(rows):
    """seeds/000 sec. 2.4: each mast "has a maximum flow rate of 379 l/min (net flow requirement
    from the power supply is 757 l/min) resulting in a peak power requirement of approximately
    174 kW" at 13.8 MPa.  On the paper's hardware and the time-scaled design record, each mast's
    peak flow (either stroke) is within 1 % of 379 L/min, and the paper's count (both peaks added,
    times 13.8 MPa) within 1 % of 174 kW.  Tolerance 3 %: the record matches Table 1's amplitude
    and acceleration exactly but not the velocity, whose peak moves the figure by -6 % to +2 %
    over design seeds 1-8; 3 % also covers the paper's rounding ("approximately")."""
    row = rows[0.5]["three_way_paper"]
    assert row.supply_pressure_pa == pytest.approx(13.8e6)
    assert row.rated_power_w == pytest.approx(174e3, rel=0.03)
    assert row.rated_power_w / row.supply_pressure_pa / LPM == pytest.approx(757.0, rel=0.03)


def test_the_pump_would_see_less_than_the_sum_of_the_two_peaks(rows, motions):
    """What the record gives beyond the paper's count: the pump without an accumulator sees the
    two masts' up strokes at once, which peak lower than the down strokes and not quite together
    (pitch), so its peak is 5-15 % below 174 kW: 158 kW on the design record.  Over design seeds
    1-8 it is 143-177 kW (on some draws the up strokes do peak together), so this is a property
    of the design record, not of every draw."""
    row = rows[0.5]["three_way_paper"]
    duty = ThreeWayDuty.of(P, RULES, motions[0.5])
    up_peaks = duty.up_m_s.max(axis=1)
    down_peaks = duty.down_m_s.max(axis=1)
    assert np.all(up_peaks < down_peaks)
    assert 0.85 * 174e3 < row.installed_power_w < 0.95 * 174e3


def test_174_kw_is_the_time_scaled_case_not_real_time(rows):
    """The paper's 379 L/min per mast is 1.9 m/s of mast speed, the peak of the record time-scaled
    by 0.5 (sec. 2.1); in real time every flow halves (frequencies halve at the same amplitude),
    so the paper's count would give about 87 kW, not 174 kW.  Tolerance 2 %: the two records are
    the same draw compressed in time, sampled on grids offset by the scaling."""
    ratio = rows[1.0]["three_way_paper"].rated_power_w / rows[0.5]["three_way_paper"].rated_power_w
    assert ratio == pytest.approx(0.5, rel=0.02)
    assert 379.0 * LPM / P.area_m2 == pytest.approx(1.88, abs=0.01)


def test_stewart_rated_as_surveyed_is_of_the_order_of_1_22_mw(rows):
    """seeds/000 abstract: surveyed Stewart designs "required hydraulic power supplies
    approaching 1.22 MW".  The documented geometry (StewartGeometry: legs 4.0-7.4 m for the 3.0 m
    heave, +-10 deg roll, +-2 deg pitch of sec. 2.1) with buckling-sized legs (sec. 2.2), rated
    the traditional way (21 MPa, every leg's peak flow added), gives 1.43 MW on the design
    record.  Only the order of magnitude is claimed (0.3-3 MW): the survey's geometry and rules
    are not in the paper."""
    assert 0.3e6 < rows[0.5]["stewart_rated"].installed_power_w < 3e6


def test_gravity_assistance_halves_the_energy_drawn(rows):
    """seeds/000 sec. 2.3: the three-way strategy needs power only on the up strokes, "thereby
    cutting the overall power requirements for the system in about half".  The mean power drawn
    (the energy per hour of sea state) of the optimum three-way masts is 0.50 of the four-way
    masts' on the design record (0.49-0.53 over seeds 1-8); tolerance 0.40-0.60 for "about half".
    The installed (peak) power falls far less: the up-stroke peak is still needed."""
    r = rows[0.5]
    assert 0.40 < r["three_way_masts"].mean_power_w / r["four_way_masts"].mean_power_w < 0.60
    assert r["three_way_masts"].installed_power_w / r["four_way_masts"].installed_power_w > 0.6


def test_the_accumulator_sizes_the_pump_on_the_mean_not_the_peak(rows):
    """seeds/000 sec. 2.4: the accumulator carries the up-stroke peaks.  The quasi-static bound's
    pump is at least the mean demand at the top of its band and well below the peak demand, and
    its accumulator fits the paper's 114 L; the built SMSP's 90 kW ("less than 100 kW", abstract)
    is above it."""
    row = rows[0.5]["three_way_accumulator"]
    assert row.mean_power_w <= row.installed_power_w * (1 + 1e-9)
    assert row.installed_power_w < 0.5 * row.supply_pressure_pa * row.peak_flow_m3_s
    assert row.accumulator_volume_m3 <= RULES.max_accumulator_volume_m3 * (1 + 1e-6)
    assert row.installed_power_w < 90e3


# --- invariants ---------------------------------------------------------------------------------
def test_doubling_the_payload_raises_the_lower_bound(motions):
    m = motions[0.5]
    assert lower_bound_w(P, m, 2.0 * RULES.payload_kg) > lower_bound_w(P, m, RULES.payload_kg) * 1.2


@pytest.mark.parametrize("key", list(BUILDERS) + ["stewart_rated", "three_way_paper"])
def test_time_scale_half_raises_the_power(rows, motions, key):
    """Time scale 0.5 doubles every speed at the same amplitude (sec. 2.1), so flows and installed
    power rise; so does the lower bound."""
    assert rows[0.5][key].installed_power_w > 1.3 * rows[1.0][key].installed_power_w
    assert lower_bound_w(P, motions[0.5], RULES.payload_kg) > 1.5 * lower_bound_w(P, motions[1.0], RULES.payload_kg)


def test_sizing_rules_match_the_co_design_requirements():
    """The quasi-static rows and the co-designed optimum answer the same question."""
    assert SizingRules.from_requirements(SMSPRequirements()) == SizingRules()


# --- the models behind the rows -------------------------------------------------------------------
def test_mast_forces_carry_the_power_of_the_heave_and_pitch_motion(motions):
    """Sum F_i v_i over the masts, friction aside, equals m (a + g) v + J alpha omega: the loads
    come from the one mast model (smsp.load_pressures), and the lower bound is its power."""
    m = motions[0.5]
    _, vel, _ = m.masts(P.mast_spacing_m)
    forces = mast_forces_n(P, m, RULES.payload_kg) - P.viscous_friction_ns_m * np.vstack(vel)
    power = (forces * np.vstack(vel)).sum(axis=0)
    np.testing.assert_allclose(power, mechanical_power_w(P, m, RULES.payload_kg), rtol=1e-9, atol=1e-6)


def test_mast_forces_at_rest_are_half_the_weight():
    still = Motion(np.array([0.0, 1.0]), *([(np.zeros(2),) * 3] * 3))
    mass, _ = P.masses(RULES.payload_kg)
    np.testing.assert_allclose(mast_forces_n(P, still, RULES.payload_kg), mass * GRAVITY_M_S2 / 2.0, rtol=1e-12)


def test_stewart_leg_forces_carry_the_same_power_as_the_rigid_body(motions):
    """The Jacobian transpose conserves power: sum f_i v_i (friction aside) equals
    m (a + g) . v + J alpha . omega, with roll, for every sample."""
    m = motions[0.5]
    legs = stewart_legs(P, StewartGeometry(), m, RULES.payload_kg)
    forces = legs.force_n - P.viscous_friction_ns_m * legs.velocity_m_s
    power = (forces * legs.velocity_m_s).sum(axis=0)
    np.testing.assert_allclose(power, mechanical_power_w(P, m, RULES.payload_kg, include_roll=True), rtol=1e-8,
                               atol=1e-3)


def test_stewart_leg_velocities_are_the_derivative_of_the_leg_lengths(motions):
    """Central differences of the inverse kinematics on a fine grid (dt = 1 ms) against the
    analytic leg rates; the difference error is O(dt^2 x third derivative), below 1e-5 m/s."""
    m = motions[0.5]
    t = m.t_s[200:210]
    fine = np.sort(np.concatenate([t - 1e-3, t + 1e-3]))
    profile = SMSPDuty(time_scale=0.5).profile("design")
    geom = StewartGeometry()
    lengths = geom.leg_lengths_m(*(profile.derivatives(a, fine)[0] for a in ("heave", "pitch", "roll")))
    numeric = (lengths[:, 1::2] - lengths[:, 0::2]) / 2e-3
    at = Motion(t, *(profile.derivatives(a, t) for a in ("heave", "pitch", "roll")))
    np.testing.assert_allclose(stewart_legs(P, geom, at, RULES.payload_kg).velocity_m_s, numeric, atol=1e-5)


def test_stewart_at_rest_shares_the_weight_equally():
    """Symmetric geometry, level table, no motion: six equal compressive leg forces whose vertical
    components add up to the weight."""
    still = Motion(np.array([0.0, 1.0]), *([(np.zeros(2),) * 3] * 3))
    geom = StewartGeometry()
    legs = stewart_legs(P, geom, still, RULES.payload_kg)
    mass, _ = P.masses(RULES.payload_kg)
    sin_elevation = geom.neutral_height_m / legs.length_m[0, 0]
    np.testing.assert_allclose(legs.force_n, mass * GRAVITY_M_S2 / 6.0 / sin_elevation, rtol=1e-9)


def test_stewart_geometry_holds_its_cylinders_and_buckling_rod_round_trips():
    geom = StewartGeometry()
    geom.check_fits()
    shortest, longest = geom.workspace_lengths_m()
    assert shortest >= geom.stroke_m + geom.dead_length_m
    rod = geom.buckling_rod_m(10e3)
    critical = math.pi**2 * geom.youngs_modulus_pa * (math.pi * rod**4 / 64.0) / longest**2
    assert critical == pytest.approx(geom.buckling_safety_factor * 10e3, rel=1e-12)


def test_stewart_legs_are_sized_by_buckling_not_force(motions, rows):
    """seeds/000 sec. 2.2: Stewart legs "in compression" are sized "on rod buckling limitations
    instead of force requirements": the buckling-sized area is several times the one the force
    needs at 21 MPa, and the supply then drops to what the big legs need."""
    row = rows[0.5]["stewart"]
    legs = stewart_legs(P, StewartGeometry(), motions[0.5], RULES.payload_kg)
    force_area = float(np.max(np.abs(legs.force_n))) / RULES.max_supply_pressure_pa
    assert row.actuator_area_m2 > 4.0 * force_area
    assert row.supply_pressure_pa < 0.5 * RULES.max_supply_pressure_pa


def test_four_way_need_covers_meter_in_and_the_overrunning_outlet():
    """Merritt's four-way valve (REFERENCE.md): lifting 10 MPa of load with 4 MPa across the
    lands needs 14 MPa; lowering it (overrunning) needs only that the outlet stays above tank,
    |P_L| = 10 MPa."""
    need = four_way_supply_need_pa(np.array([[1e4, 1e4]]), np.array([[1.0, -1.0]]), 1e-3, np.array([[4e6, 4e6]]))
    np.testing.assert_allclose(need, [[14e6, 10e6]])


def test_valve_drop_rule():
    """3.5 MPa per land (SMSPParams.valve_rated_drop_pa), capped at a third of the supply."""
    assert peak_valve_drop_pa(P, 2, 21e6) == pytest.approx(7e6)
    assert peak_valve_drop_pa(P, 1, 21e6) == pytest.approx(3.5e6)
    assert peak_valve_drop_pa(P, 2, 3e6) == pytest.approx(1e6)


def test_accumulator_helpers():
    """Usable oil: REFERENCE.md dV = V0 [(p0/p1)^(1/n) - (p0/p2)^(1/n)]; drawdown of a pump of
    1 L/s against 3 L/s for 2 s, then nothing: 4 L, however long the record runs afterwards."""
    assert usable_fraction(10e6, 20e6, 1.0) == pytest.approx(0.9 - 0.45)
    demand = np.concatenate([np.full(20, 3e-3), np.zeros(50)])
    assert max_drawdown_m3(demand, 1e-3, 0.1) == pytest.approx(4e-3)


# --- clear errors -------------------------------------------------------------------------------
def test_errors_name_the_field_the_value_and_the_range():
    with pytest.raises(ValueError, match=r"spool_headroom = 1\.5 is outside the allowed range \(0, 1\]"):
        SizingRules(spool_headroom=1.5)
    with pytest.raises(ValueError, match=r"light_payload_kg = 5000.* \[0, 2243"):
        SizingRules(light_payload_kg=5000.0)
    with pytest.raises(ValueError, match=r"neutral_height_m = 4: the shortest leg is .* allowed"):
        StewartGeometry(neutral_height_m=4.0).check_fits()
    with pytest.raises(ValueError, match=r"buckling_safety_factor = 0\.5 is outside the allowed range \[1, 20\]"):
        StewartGeometry(buckling_safety_factor=0.5)


def test_a_supply_too_low_for_the_down_stroke_is_reported(motions):
    """At 5 MPa the masts grow so large that gravity on the bare table no longer pushes the oil
    through the tank land: said, with the pressure."""
    with pytest.raises(ValueError, match=r"no supply band up to max_supply_pressure_pa = 5\.0 MPa meets the down-stroke"):
        three_way_accumulator_bound(P, replace(RULES, max_supply_pressure_pa=5e6), motions[0.5])


def test_accumulator_bound_tends_to_the_plain_three_way_as_the_accumulator_vanishes(motions, rows):
    """With no room for oil the pump must deliver the peak itself: the bound with a 0.1 L cap
    is the no-accumulator three-way optimum plus the land leakage the bound's pump always
    carries (the peak-sized row leaves it out, its spools being open at the peak).  Within 3 %:
    the leakage at the peak instant is below its mean (the loads are high then) and the band
    is not quite zero; a larger cap never needs a larger pump."""
    powers = [three_way_accumulator_bound(P, replace(RULES, max_accumulator_volume_m3=v), motions[0.5]).installed_power_w
              for v in (1e-4, 0.01, 0.114, 0.5)]
    plain = rows[0.5]["three_way_masts"]
    assert powers[0] == pytest.approx(plain.installed_power_w + plain.supply_pressure_pa * plain.leakage_m3_s, rel=0.03)
    assert all(a >= b for a, b in zip(powers, powers[1:]))
