"""Roll, sway and surge sizing of the SMSP (design/systems/smsp_other_dofs.py).

Numbers from the paper cite seeds/000_9d5aa348e19f5b2c.txt by line or table: Table 1 (lines
19-37, roll against beam, pitch against length), line 51 (travel and tolerances), line 57
(heave power "> 10 times all other joints"), line 59 (3.9 Hz masts), line 262 (GM 10 dB,
PM 60 deg).  The ships' bands: destroyer 66 ft beam (50-75 ft), 505 ft long (500-700 ft);
frigate 45 ft beam (< 50 ft); carrier 134 ft beam (> 105 ft) (design/profiles/seastate.py).
"""
import csv
import io
import math
from functools import lru_cache

import control
import numpy as np
import pytest

from design.components.cylinder import TensionCylinder
from design.profiles.seastate import sea_state_profile
from design.systems.smsp import GRAVITY_M_S2, SMSPParams
from design.systems.smsp_other_dofs import (
    DOFS, OtherDofParams, as_rows, buckling_rod_m, loop_transfer_polynomials, mast_mean_positive_power_w,
    size_other_dofs,
)

BETA_PA = 690e6  # seeds/000 line 59 (and SMSPParams.bulk_modulus_pa)
PS_PA = 13.8e6  # seeds/000 sec. 2.4


@lru_cache(maxsize=None)
def sized(sea_state=5, ship="destroyer", time_scale=1.0, dof_params=None):
    return {s.dof: s for s in size_other_dofs(sea_state, ship, time_scale, dof_params=dof_params)}


# --- Table 1 reaches the sizing --------------------------------------------------------------
@pytest.mark.parametrize("sea_state, ship, roll_deg, roll_period_s", [
    (5, "destroyer", 10.0, 11.5),  # Table 1, SS5, beam 50-75 ft
    (5, "frigate", 12.0, 7.1),  # Table 1, SS5, beam < 50 ft
    (4, "carrier", 5.0, 14.8),  # Table 1, SS4, beam > 105 ft
])
def test_table1_roll_angle_and_period_reach_the_sizing(sea_state, ship, roll_deg, roll_period_s):
    """The roll duty's peak is Table 1's roll angle (the generator matches it to 1e-6) and its
    period the table's; the sway stage follows the same angle times h_d - h_c."""
    s = sized(sea_state, ship)
    dof = OtherDofParams()
    assert s["roll"].motion_unit == "deg"
    assert s["roll"].required_motion == pytest.approx(roll_deg, rel=1e-5)
    assert s["roll"].motion_period_s == pytest.approx(roll_period_s, rel=1e-12)
    assert s["roll"].stroke_required_m == pytest.approx(2 * dof.roll_lever_arm_m * math.radians(roll_deg), rel=1e-5)
    assert s["sway"].required_motion == pytest.approx((dof.deck_point_height_m - dof.stage_cg_height_m)
                                                      * math.radians(roll_deg), rel=1e-5)
    assert s["sway"].motion_period_s == pytest.approx(roll_period_s, rel=1e-12)


def test_surge_follows_table1_pitch():
    """Surge is driven by the pitch channel: SS5 destroyer, length 500-700 ft, pitch 2 deg,
    period 7 s (Table 1)."""
    surge = sized()["surge"]
    dof = OtherDofParams()
    assert surge.required_motion == pytest.approx((dof.deck_point_height_m - dof.stage_cg_height_m)
                                                  * math.radians(2.0), rel=1e-5)
    assert surge.motion_period_s == pytest.approx(7.0, rel=1e-12)


def test_time_scale_halves_the_periods():
    """Sec. 2.1 (line 53): a time scale of 0.5 doubles every frequency; amplitudes unchanged."""
    slow, fast = sized(time_scale=1.0), sized(time_scale=0.5)
    for name in DOFS:
        assert fast[name].motion_period_s == pytest.approx(0.5 * slow[name].motion_period_s, rel=1e-12)
        assert fast[name].required_motion == pytest.approx(slow[name].required_motion, rel=1e-9)


# --- power: heave/pitch dominate (line 57) -----------------------------------------------------
@pytest.mark.parametrize("time_scale", [1.0, 0.5])
def test_heave_power_exceeds_ten_times_all_other_joints(time_scale):
    """Line 57: heave "had the greatest power demand (> 10 times all other joints)".  Heave's
    mean positive mechanical power, computed here from smsp masses on the same record as the
    sizing (same seed), against the sum of roll, sway and surge's: > 10 x, read as "all other
    joints together" (the stricter reading).  The masts' own function (heave + pitch) must
    agree."""
    dof = OtherDofParams()
    profile = sea_state_profile(5, "destroyer", time_scale, seed=dof.seed, n_components=dof.n_components)
    t = np.arange(0.0, profile.duration_s, 0.02 * time_scale)
    _, z_dot, z_ddot = profile.derivatives("heave", t)
    m, _ = SMSPParams().masses(dof.payload_kg)
    heave_w = float(np.mean(np.maximum(m * (z_ddot + GRAVITY_M_S2) * z_dot, 0.0)))
    masts_w = mast_mean_positive_power_w(profile, SMSPParams(), dof.payload_kg)
    others_w = sum(s.mean_positive_mechanical_power_w for s in sized(time_scale=time_scale).values())
    assert others_w > 0.0
    assert heave_w == pytest.approx(masts_w, rel=0.05)  # pitch adds little (2 deg, J = m 0.4^2)
    assert heave_w > 10.0 * others_w
    assert masts_w > 10.0 * others_w


def test_time_scaling_raises_speed_and_power():
    """Line 53: time scale 0.5 on the same record: actuator speeds exactly double (same samples,
    compressed), mechanical power grows between 2x (gravity terms, ~ speed) and 8x (inertia,
    ~ speed^3), peak hydraulic power at least doubles."""
    slow, fast = sized(time_scale=1.0), sized(time_scale=0.5)
    for name in DOFS:
        assert fast[name].peak_velocity_m_s == pytest.approx(2.0 * slow[name].peak_velocity_m_s, rel=1e-9)
        ratio = fast[name].mean_positive_mechanical_power_w / slow[name].mean_positive_mechanical_power_w
        assert 2.0 < ratio < 8.0, name
        assert fast[name].peak_hydraulic_power_w >= 2.0 * slow[name].peak_hydraulic_power_w * (1 - 1e-9), name
        assert fast[name].peak_force_n > slow[name].peak_force_n, name


# --- sizing rules --------------------------------------------------------------------------------
def test_bore_from_peak_force_at_two_thirds_supply():
    """Standard rule: P_L = F_peak / A <= 2/3 Ps.  Roll is force-limited (its bore meets the rule
    exactly); the stages are at or below it.  The annulus is TensionCylinder's."""
    s = sized()
    for name in DOFS:
        x = s[name]
        assert TensionCylinder(x.bore_m, x.rod_m, 1.0).area_m2 == pytest.approx(x.annulus_area_m2, rel=1e-12)
        assert x.peak_force_n / x.annulus_area_m2 <= 2.0 / 3.0 * PS_PA * (1 + 1e-9)
    assert s["roll"].sizing_rule.startswith("bore: force")
    assert s["roll"].peak_load_pressure_pa == pytest.approx(2.0 / 3.0 * PS_PA, rel=1e-9)


def test_natural_frequencies_by_hand():
    """Hydraulic natural frequency from the two chambers' oil columns at mid stroke
    (REFERENCE.md: w^2 = (beta / m)(A_a^2 / V_a + A_b^2 / V_b)), written out here independently.
    Roll: torsional stiffness r^2 (k_a + k_b) less the gravity moment m g h_cg, over J."""
    s, dof, p = sized(), OtherDofParams(), SMSPParams()
    for name, mass in (("sway", dof.sway_mass_kg()), ("surge", dof.surge_mass_kg())):
        x = s[name]
        v = x.annulus_area_m2 * x.actuator_stroke_m / 2 + dof.dead_volume_m3
        w = math.sqrt(2 * BETA_PA * x.annulus_area_m2**2 / v / mass)
        assert x.natural_frequency_hz == pytest.approx(w / (2 * math.pi), rel=1e-9)
        # force alone gives these light stages a soft cylinder: the 3.9 Hz floor (line 59) sizes them
        assert x.natural_frequency_hz == pytest.approx(3.9, rel=1e-6)
    roll, r = s["roll"], dof.roll_lever_arm_m
    m = p.masses(dof.payload_kg)[0]
    v = roll.annulus_area_m2 * r * math.radians(10.0) + dof.dead_volume_m3
    k_theta = r**2 * 2 * BETA_PA * roll.annulus_area_m2**2 / v - m * GRAVITY_M_S2 * dof.roll_cg_height_m
    j = m * dof.roll_radius_of_gyration_m**2
    assert roll.moving_inertia == pytest.approx(j, rel=1e-12)
    assert roll.natural_frequency_hz == pytest.approx(math.sqrt(k_theta / j) / (2 * math.pi), rel=1e-9)
    assert roll.natural_frequency_hz > 3.9


def test_pushing_rods_do_not_buckle():
    """The stages push (the paper's reason to keep the masts in tension, line 57): Euler case 2
    over stroke + 0.2 m with steel E = 210 GPa holds 3 x the peak force."""
    s, dof = sized(time_scale=0.5), OtherDofParams()
    for name in ("sway", "surge"):
        x = s[name]
        length = x.actuator_stroke_m + dof.rod_free_length_extra_m
        euler_n = math.pi**2 * 210e9 * (math.pi * x.rod_m**4 / 64) / length**2
        assert euler_n >= 3.0 * x.peak_force_n * (1 - 1e-9)
        assert x.rod_m >= buckling_rod_m(x.peak_force_n, length, 3.0) * (1 - 1e-12)
    assert "rod: buckling" in s["sway"].sizing_rule  # 1.2 m stroke: buckling governs


def test_valve_rating_brackets_peak_flow():
    """Rated at 35 bar per land (SMSPParams.valve_rated_drop_pa), a four-way valve passes A v
    with Ps - P_L sgn(v) over its two lands; with |P_L| <= 2/3 Ps the rating lies between
    A v_peak sqrt(7 MPa / (5/3 Ps)) and A v_peak sqrt(7 MPa / (Ps / 3))."""
    for name, x in sized(time_scale=0.5).items():
        q_peak = x.annulus_area_m2 * x.peak_velocity_m_s
        assert q_peak * math.sqrt(7e6 / (5.0 / 3.0 * PS_PA)) <= x.valve_rated_flow_m3_s <= \
            q_peak * math.sqrt(7e6 / (PS_PA / 3.0)) * (1 + 1e-9), name
        assert x.peak_hydraulic_power_w == pytest.approx(PS_PA * q_peak, rel=1e-12)


# --- loops ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("time_scale", [1.0, 0.5])
def test_margins_meet_the_paper_and_python_control_agrees(time_scale):
    """Line 262: GM 10 dB, PM 60 deg.  Rechecked with python-control on the full-payload loop
    (the reported margins are the worst of full and no payload, so control's are at least
    those, to the grid's interpolation), and the closed loop is stable."""
    for name, x in sized(time_scale=time_scale).items():
        assert x.closed_loop_stable, name
        assert x.gain_margin_db >= 10.0 and x.phase_margin_deg >= 60.0, name
        num, den = loop_transfer_polynomials(x)
        loop = control.tf(num, den)
        gm, pm, _, _ = control.margin(loop)
        assert 20 * math.log10(gm) >= x.gain_margin_db - 0.05, name
        assert pm >= x.phase_margin_deg - 0.2, name
        assert np.all(control.feedback(loop, 1).poles().real < 0.0), name


def test_acceleration_feedback_gives_design_damping():
    """Eq. 1 with K_a in velocity units (design/control/cartesian.py): 0.1 + w_h tau_a / 2 = 0.7
    at full payload (line 262)."""
    for name, x in sized().items():
        w_h = 2 * math.pi * x.natural_frequency_hz
        assert x.hydraulic_damping + w_h * x.accel_feedback_s / 2 == pytest.approx(0.7, rel=1e-12), name


def test_tracking_with_feedforward_meets_the_paper_feedback_alone_does_not():
    """Line 51: 6.4 mm and 0.1 deg.  With feedforward the linear bound holds them at time scale
    0.5; eq. 11's feedback alone leaves far more (the type-1 limit of REFERENCE.md), and the
    sizing says so instead of raising."""
    ff = sized(time_scale=0.5)
    fb = sized(time_scale=0.5, dof_params=OtherDofParams(structure="feedback"))
    for name in DOFS:
        assert ff[name].feasible, (name, ff[name].reason)
        assert ff[name].peak_tracking_error <= ff[name].tracking_tolerance
        assert fb[name].peak_tracking_error > 10.0 * ff[name].peak_tracking_error
        assert not fb[name].feasible and "tracking" in fb[name].reason and "feedback" in fb[name].reason
    assert ff["roll"].tracking_tolerance == pytest.approx(0.1)  # deg
    assert ff["sway"].tracking_tolerance == pytest.approx(6.4e-3)  # m


# --- travel and infeasible duties ----------------------------------------------------------------
def test_travel_checks():
    """Line 51: sway 1.2 m and surge 0.6 m in total (+/-0.6, +/-0.3 m).  At the default 3 m of
    stage lever (h_d - h_c) the SS5 destroyer fits; a deck point 10 m up needs 9.5 m x 10 deg
    = 1.66 m of sway and 9.5 m x 2 deg = 0.33 m of surge: both reported infeasible."""
    s = sized()
    assert s["sway"].travel_limit == pytest.approx(0.6) and s["surge"].travel_limit == pytest.approx(0.3)
    for name in DOFS:
        assert s[name].feasible, (name, s[name].reason)
        assert s[name].stroke_required_m <= s[name].actuator_stroke_m * (1 + 1e-6)
    high = sized(dof_params=OtherDofParams(deck_point_height_m=10.0))
    assert high["roll"].feasible
    for name, need_m in (("sway", 9.5 * math.radians(10.0)), ("surge", 9.5 * math.radians(2.0))):
        assert high[name].required_motion == pytest.approx(need_m, rel=1e-5)
        assert not high[name].feasible
        assert name in high[name].reason and "exceeds" in high[name].reason


@pytest.mark.parametrize("sea_state, ship, roll_deg", [
    (5, "frigate", 12.0),  # Table 1, SS5, beam < 50 ft
    (6, "destroyer", 16.0),  # Table 1, SS6, beam 50-75 ft
])
def test_roll_beyond_ten_degrees_is_reported_not_raised(sea_state, ship, roll_deg):
    """Line 51: +/-10 deg of roll.  A duty beyond it is still sized, with feasible False and a
    reason naming the angle and the limit."""
    roll = sized(sea_state, ship)["roll"]
    assert not roll.feasible
    assert f"{roll_deg:.4g} deg" in roll.reason and "10 deg" in roll.reason
    assert roll.bore_m > 0.0 and math.isfinite(roll.peak_hydraulic_power_w)


# --- API -----------------------------------------------------------------------------------------
def test_rows_are_flat_with_units_and_write_a_csv():
    rows = as_rows(list(sized().values()))
    assert [r["dof"] for r in rows] == list(DOFS)
    assert all(r.keys() == rows[0].keys() for r in rows)
    roll, sway = rows[0], rows[1]
    assert roll["required_motion_deg"] == pytest.approx(10.0, rel=1e-5) and roll["required_motion_m"] is None
    assert sway["required_motion_deg"] is None and sway["peak_tracking_error_deg"] is None
    assert sway["peak_tracking_error_mm"] == pytest.approx(sized()["sway"].peak_tracking_error * 1e3)
    assert sway["bore_mm"] == pytest.approx(sized()["sway"].bore_m * 1e3)
    assert "motion_unit" not in roll
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    assert len(buffer.getvalue().strip().splitlines()) == 4


@pytest.mark.parametrize("kwargs, field", [
    ({"supply_pressure_pa": -1.0}, "supply_pressure_pa"),
    ({"supply_pressure_pa": 50e6}, "supply_pressure_pa"),
    ({"sea_state": 9}, "sea_state"),
    ({"ship": "canoe"}, "ship"),
    ({"time_scale": 0.0}, "time_scale"),
])
def test_bad_arguments_name_the_field(kwargs, field):
    args = {"sea_state": 5, "ship": "destroyer", "time_scale": 1.0, **kwargs}
    with pytest.raises(ValueError, match=field):
        size_other_dofs(**args)


@pytest.mark.parametrize("kwargs, field", [
    ({"load_pressure_fraction": 0.8}, "load_pressure_fraction"),
    ({"roll_lever_arm_m": 0.0}, "roll_lever_arm_m"),
    ({"structure": "pid"}, "structure"),
    ({"design_damping": 0.05}, "design_damping"),
])
def test_bad_dof_params_name_field_and_value(kwargs, field):
    with pytest.raises(ValueError, match=field) as info:
        OtherDofParams(**kwargs)
    assert str(list(kwargs.values())[0]) in str(info.value)
