"""Properties of the physics written once (issue 13, item 2) and shared by every model.

Each function is checked on plain floats and, where a model uses it symbolically, through
CasADi SX (the path the optimiser's derivatives take): the SX graph is built, turned into a
Function and evaluated at the same numbers, which must agree with the float result.
"""
import math

import casadi as ca
import numpy as np
import pytest

from design.components import cylinder
from design.components.accumulator import GasAccumulator
from design.components.fluid import hydraulic_power_w
from design.components.valve import (
    ThreeWayServoValve, land_leakage_m3_s, orifice_drop_pa, orifice_rated_flow_m3_s, supply_leakage_m3_s,
)
from design.smooth import clip01, dead_zone, saturation
from design.profiles.seastate import sea_state_profile
from design.systems import cabin, smsp
from design.systems import cabin_hydraulics as hyd
from design.systems.circuits import Motion, lower_bound_w, mechanical_power_w
from design.systems.smsp_other_dofs import mast_mean_positive_power_w


def via_sx(fn, *args):
    """``fn(*args)`` computed through CasADi SX symbols (one per argument) [float]."""
    symbols = [ca.SX.sym(f"a{i}") for i in range(len(args))]
    return float(ca.Function("f", symbols, [fn(*symbols)])(*args))


def slope_sx(fn, x, *rest):
    """d fn / d(first argument) at ``x`` from CasADi's exact derivative of the SX graph."""
    symbols = [ca.SX.sym(f"a{i}") for i in range(1 + len(rest))]
    expr = fn(*symbols)
    return float(ca.Function("df", symbols, [ca.jacobian(expr, symbols[0])])(x, *rest))


XS = (-7.5, -3.0, -2.0 - 1e-9, -1.0, -1e-12, 0.0, 1e-12, 0.5, 2.0, 2.0 + 1e-9, 3.0, 1e6)


# --- dead zone (the cabin valve's low-flow band, the vane motor's breakaway) ------------------
@pytest.mark.parametrize("x", XS)
@pytest.mark.parametrize("path", ["float", "sx"])
def test_dead_zone_is_zero_inside_the_band_and_shifts_by_it_outside(x, path):
    half = 2.0
    value = float(dead_zone(x, half, 0.0)) if path == "float" else via_sx(lambda a, b: dead_zone(a, b, 0.0), x, half)
    expected = 0.0 if abs(x) <= half else x - math.copysign(half, x)
    assert value == pytest.approx(expected, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("x", [-5.0, -2.5, -1.0, 0.0, 1.5, 2.5, 40.0])
def test_dead_zone_slope_is_zero_inside_and_one_outside(x):
    assert slope_sx(lambda a: dead_zone(a, 2.0, 0.0), x) == (0.0 if abs(x) < 2.0 else 1.0)


@pytest.mark.parametrize("width", [1e-3, 0.05, 0.5])
def test_smooth_dead_zone_is_odd_and_within_its_width_of_the_exact_one(width):
    xs = np.linspace(-6.0, 6.0, 241)
    smooth = np.array([via_sx(lambda a: dead_zone(a, 2.0, width), x) for x in xs])
    exact = np.array([float(dead_zone(x, 2.0, 0.0)) for x in xs])
    np.testing.assert_allclose(smooth, -smooth[::-1], atol=1e-14)
    # each of the two softplus terms is within width ln 2 of its max(., 0)
    assert np.max(np.abs(smooth - exact)) <= 2.0 * width * math.log(2.0) * (1 + 1e-12)
    assert np.all(np.diff(smooth) >= -1e-15)  # monotone, like the exact one


# --- saturation (the SMSP spool, the cabin's flow command, the flexjoint's D/A and valve) -----
@pytest.mark.parametrize("limit", [1.0, 90.0 / 6e4, 86.25e5])
@pytest.mark.parametrize("path", ["float", "sx"])
def test_exact_saturation_is_the_identity_inside_and_the_limit_outside(limit, path):
    for x in np.array(XS) * limit:
        value = float(saturation(x, limit, 0.0)) if path == "float" else via_sx(
            lambda a, b: saturation(a, b, 0.0), x, limit)
        # written through x / limit, so inside it is x to round-off of the limit, not of x
        assert value == pytest.approx(min(max(x, -limit), limit), rel=1e-15, abs=4e-16 * limit)


@pytest.mark.parametrize("x", [-5.0, -1.5, -0.5, 0.0, 0.25, 0.99, 1.01, 30.0])
def test_exact_saturation_slope_is_one_inside_and_zero_outside(x):
    assert slope_sx(lambda a: saturation(a, 1.0, 0.0), x) == pytest.approx(1.0 if abs(x) < 1.0 else 0.0, abs=1e-15)


@pytest.mark.parametrize("width", [1e-3, 0.02, 0.3])
def test_smooth_saturation_is_odd_monotone_and_strictly_bounded(width):
    limit = 2.0
    xs = np.concatenate([np.linspace(-8.0, 8.0, 321), [-1e9, 1e9]])
    smooth = np.array([via_sx(lambda a: saturation(a, limit, width), x) for x in xs])
    assert np.all(np.abs(smooth) <= limit)
    np.testing.assert_allclose(smooth[:321], -smooth[:321][::-1], atol=1e-14)
    assert np.all(np.diff(smooth[:321]) >= -1e-15)
    exact = np.clip(xs, -limit, limit)
    assert np.max(np.abs(smooth - exact)) <= 2.0 * width * math.log(2.0) * (1 + 1e-12)


@pytest.mark.parametrize("width", [0.0, 1e-2])
def test_saturation_is_clip01_of_the_unit_interval(width):
    """The SMSP's spool limit: 2 clip01((u + 1) / 2, w) - 1 is saturation(u, 1, 2 w), to the bit."""
    for u in np.linspace(-1.7, 1.7, 69):
        assert float(saturation(u, 1.0, 2.0 * width)) == float(2.0 * clip01((u + 1.0) / 2.0, width) - 1.0)


# --- cylinder: areas, oil column, rod buckling (the masts, the cabin, the Stewart legs) -------
@pytest.mark.parametrize("bore, rod", [(0.083, 0.051), (0.05, 0.025), (0.3, 0.0)])
@pytest.mark.parametrize("path", ["float", "sx"])
def test_annulus_is_the_piston_area_less_the_rod_area(bore, rod, path):
    if path == "float":
        piston, annulus, rod_area = (cylinder.piston_area_m2(bore), cylinder.annulus_area_m2(bore, rod),
                                     cylinder.piston_area_m2(rod))
    else:
        piston, annulus = via_sx(cylinder.piston_area_m2, bore), via_sx(cylinder.annulus_area_m2, bore, rod)
        rod_area = via_sx(cylinder.piston_area_m2, rod)
    assert piston == pytest.approx(math.pi * (bore / 2.0) ** 2, rel=1e-15)
    assert annulus == pytest.approx(piston - rod_area, rel=1e-14)


@pytest.mark.parametrize("area", [1e-4, 3.3e-3, 0.05])
@pytest.mark.parametrize("ratio", [0.0, 0.5, 5.1 / 8.3])
def test_bore_for_an_annulus_inverts_the_annulus_area(area, ratio):
    bore = cylinder.bore_for_annulus_m(area, ratio)
    assert cylinder.annulus_area_m2(bore, ratio * bore) == pytest.approx(area, rel=1e-14)
    rod = 0.4 * bore
    assert cylinder.annulus_area_m2(cylinder.bore_for_annulus_and_rod_m(area, rod), rod) == pytest.approx(area, rel=1e-14)


@pytest.mark.parametrize("path", ["float", "sx"])
def test_oil_stiffness_is_the_force_per_displacement_of_the_compressed_column(path):
    """Push the piston dx into V: dp = beta ln(V / (V - A dx)) (constant bulk modulus), force A dp."""
    beta, area, dead = 690e6, 3.3e-3, 2e-3
    for extension in (0.0, 0.5, 1.68, 3.36):
        volume = cylinder.chamber_volume_m3(dead, area, extension)
        assert volume == pytest.approx(dead + area * extension, rel=1e-15)
        k = (float(cylinder.oil_stiffness_n_m(beta, area, volume)) if path == "float"
             else via_sx(cylinder.oil_stiffness_n_m, beta, area, volume))
        dx = 1e-7 * volume / area
        force = area * beta * math.log(volume / (volume - area * dx))
        assert k == pytest.approx(force / dx, rel=1e-6)


@pytest.mark.parametrize("force, length, factor", [(1e4, 1.5, 3.0), (3.3e5, 6.1, 3.5), (50.0, 0.2, 1.0)])
def test_euler_rod_carries_the_force_times_the_safety_factor(force, length, factor):
    d = cylinder.euler_buckling_rod_m(force, length, factor)
    critical = math.pi**2 * cylinder.STEEL_YOUNGS_MODULUS_PA * (math.pi * d**4 / 64.0) / length**2
    assert critical == pytest.approx(factor * force, rel=1e-13)


# --- orifice law and land leakage (the SMSP valves, the circuits' sizing) ----------------------
RATED_FLOW, RATED_DROP = 379.0 / 6e4, 3.5e6


@pytest.mark.parametrize("opening", [0.05, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("flow", [1e-5, 2e-3, 6.3e-3, 2e-2])
@pytest.mark.parametrize("path", ["float", "sx"])
def test_orifice_drop_is_the_inverse_of_the_land_flow(opening, flow, path):
    valve = ThreeWayServoValve(RATED_FLOW, RATED_DROP)
    drop = (float(orifice_drop_pa(flow, opening, RATED_FLOW, RATED_DROP)) if path == "float"
            else via_sx(orifice_drop_pa, flow, opening, RATED_FLOW, RATED_DROP))
    assert float(valve.land_flow(opening, drop, 0.0)) == pytest.approx(flow, rel=1e-14)
    assert float(valve.drop_needed(flow, opening)) == pytest.approx(drop, rel=1e-15)


@pytest.mark.parametrize("opening, drop", [(0.8, 3.5e6), (0.8, 1e6), (1.0, 7e6), (0.3, 2e5)])
def test_orifice_rating_passes_the_flow_at_the_drop(opening, drop):
    flow = 6.3e-3
    rating = orifice_rated_flow_m3_s(flow, opening, drop, RATED_DROP)
    assert float(ThreeWayServoValve(rating, RATED_DROP).land_flow(opening, drop, 0.0)) == pytest.approx(flow, rel=1e-14)
    assert orifice_drop_pa(flow, opening, rating, RATED_DROP) == pytest.approx(drop, rel=1e-14)


@pytest.mark.parametrize("path", ["float", "sx"])
def test_land_leakage_is_linear_in_the_drop(path):
    c_l = 1.6e-11
    leak = land_leakage_m3_s if path == "float" else (lambda c, d: via_sx(land_leakage_m3_s, c, d))
    for a, b in [(7e6, 0.0), (13.8e6, -2e6), (1e5, 4e6)]:
        assert float(leak(c_l, a + b)) == pytest.approx(float(leak(c_l, a)) + float(leak(c_l, b)), rel=1e-14)
        assert float(leak(c_l, 3.0 * a)) == pytest.approx(3.0 * float(leak(c_l, a)), rel=1e-14)
    assert float(leak(c_l, 0.0)) == 0.0
    assert float(leak(c_l, 7e6)) * 6e4 == pytest.approx(6.7, rel=0.01)  # SMSPParams: 6.7 L/min at 7 MPa


@pytest.mark.parametrize("path", ["float", "sx"])
def test_supply_leakage_is_the_sum_of_the_supply_lands(path):
    c_l, ps = 1.6e-11, 13.8e6
    valve = ThreeWayServoValve(RATED_FLOW, RATED_DROP, leakage_m3_s_pa=c_l)
    for p1, p2 in [(5e6, 7e6), (0.0, 13.8e6), (2.3e6, 2.3e6)]:
        lands = valve.leakage_flows(ps, p1)[0] + valve.leakage_flows(ps, p2)[0]
        total = (float(supply_leakage_m3_s(c_l, ps, p1 + p2, 2)) if path == "float"
                 else via_sx(lambda c, s_, q: supply_leakage_m3_s(c, s_, q, 2), c_l, ps, p1 + p2))
        assert total == pytest.approx(float(lands), rel=1e-14)
    # a four-way valve at centre: p_A + p_B = Ps, so its two supply lands leak C_l Ps
    assert float(supply_leakage_m3_s(c_l, ps, ps, 2)) == pytest.approx(c_l * ps, rel=1e-15)


@pytest.mark.parametrize("path", ["float", "sx"])
def test_supply_draw_is_what_the_valve_passes_at_the_spool_that_holds_continuity(path):
    """ThreeWayServoValve.supply_draw_m3_s (the optimiser's supply demand) against the valve's own
    flows: for a cylinder taking A v at pressure p, the spool with q_supply - q_tank = A v (found
    by bisection on ``flows``, exact lands) draws q_supply; on the up stroke that is A v plus the
    leak to tank, going down (or holding, when the leaks balance) the supply land's leak alone."""
    from scipy.optimize import brentq

    c_l, ps = 1.6e-11, 13.0e6
    valve = ThreeWayServoValve(RATED_FLOW, RATED_DROP, leakage_m3_s_pa=c_l)
    for flow, p in [(2e-3, 9e6), (-2e-3, 9e6), (0.0, 9e6), (0.0, 4e6), (1e-5, 3e6), (5e-4, 12.5e6)]:
        def net(spool):
            q_s, q_t = valve.flows(spool, ps, p)
            return float(q_s - q_t) - flow
        spool = brentq(net, -1.0, 1.0, xtol=1e-14)
        expected = float(valve.flows(spool, ps, p)[0])
        draw = (float(valve.supply_draw_m3_s(flow, ps, p)) if path == "float"
                else via_sx(lambda q, s_, pr: valve.supply_draw_m3_s(q, s_, pr), flow, ps, p))
        assert draw == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert float(valve.supply_draw_m3_s(2e-3, ps, 9e6)) == pytest.approx(2e-3 + c_l * 9e6, rel=1e-12)
    assert float(valve.supply_draw_m3_s(-2e-3, ps, 9e6)) == pytest.approx(c_l * 4e6, rel=1e-12)


# --- hydraulic power (the circuits' rows, the cabin's and the flexjoint's objectives) ---------
@pytest.mark.parametrize("path", ["float", "sx"])
def test_hydraulic_power_is_the_work_rate_on_the_piston(path):
    """p Q with Q = A v is the rate of work F v of the force F = p A on the piston."""
    power = hydraulic_power_w if path == "float" else (lambda q, p: via_sx(hydraulic_power_w, q, p))
    for area, velocity, pressure in [(3.3e-3, 1.9, 13.8e6), (1e-3, -0.4, 21e6), (2e-2, 0.0, 5e6)]:
        assert float(power(area * velocity, pressure)) == pytest.approx((pressure * area) * velocity, rel=1e-15, abs=0.0)
    assert float(power(379.0 / 6e4 * 2.0, 13.8e6)) / 1e3 == pytest.approx(174.0, abs=1.0)  # seeds/000 sec. 2.4


# --- the SMSP table: eq. 2's mass matrix, the static load, the mechanical power -------------
@pytest.mark.parametrize("payload_kg", [0.0, 2268.0])
@pytest.mark.parametrize("path", ["float", "sx"])
def test_static_load_pressure_holds_the_table_still(payload_kg, path):
    p = smsp.SMSPParams()
    held = (float(smsp.static_load_pressure_pa(p, payload_kg)) if path == "float"
            else via_sx(lambda m: smsp.static_load_pressure_pa(p, m), payload_kg))
    forces = smsp.mast_forces(p, (held, held), (0.0, 0.0), payload_kg)
    assert all(abs(float(f)) <= 1e-9 * held * p.area_m2 for f in forces)
    assert [float(x) for x in smsp.load_pressures(p, (0.0, 0.0), (0.0, 0.0), payload_kg)] == pytest.approx([held, held],
                                                                                                          rel=1e-15)


@pytest.mark.parametrize("accelerations", [(0.0, 0.0), (4.0, 4.0), (3.0, -2.5), (-9.0, 0.5)])
def test_table_accelerations_invert_the_load_pressures(accelerations):
    """Eq. 2 both ways (one mass matrix): the pressures that give these accelerations give them back."""
    p, velocities = smsp.SMSPParams(), (0.7, -1.1)
    pressures = smsp.load_pressures(p, accelerations, velocities, 1500.0)
    back = smsp.table_accelerations(p, smsp.mast_forces(p, pressures, velocities, 1500.0), 1500.0)
    assert [float(a) for a in back] == pytest.approx(list(accelerations), rel=1e-12, abs=1e-12)


def test_mechanical_power_is_the_rate_of_change_of_the_table_energy():
    """Integral of m (a + g) v + J alpha w over the record = change of 1/2 m v^2 + m g z + 1/2 J w^2."""
    p, payload = smsp.SMSPParams(), 2268.0
    profile = sea_state_profile(5, "destroyer", 0.5, seed=0)
    motion = Motion.from_profile(profile, 0.02 * profile.time_scale)  # mast_mean_positive_power_w's sampling
    m, j = p.masses(payload)
    (z, v, _), (_, w, _) = motion.heave, motion.pitch
    energy = 0.5 * m * v**2 + m * smsp.GRAVITY_M_S2 * z + 0.5 * j * w**2
    power = mechanical_power_w(p, motion, payload)
    work = np.sum(0.5 * (power[1:] + power[:-1])) * motion.dt_s
    assert work == pytest.approx(energy[-1] - energy[0], abs=1e-4 * np.max(np.abs(energy)))
    assert mast_mean_positive_power_w(profile, p, payload) == lower_bound_w(p, motion, payload)


# --- gas law (the SMSP accumulator; circuits.usable_fraction sizes with the same class) ------
@pytest.mark.parametrize("index", [1.0, 1.4])
@pytest.mark.parametrize("path", ["float", "sx"])
def test_gas_law_keeps_p_v_to_the_n_constant(index, path):
    acc = GasAccumulator(0.114, 7e6, index)
    invariant = acc.precharge_pa * acc.volume_m3**index
    for oil in np.linspace(0.0, 0.09, 10):
        pressure = float(acc.pressure_pa(oil)) if path == "float" else via_sx(acc.pressure_pa, oil)
        assert pressure * (acc.volume_m3 - oil) ** index == pytest.approx(invariant, rel=1e-13)
        assert float(acc.oil_volume_m3(pressure)) == pytest.approx(oil, rel=1e-12, abs=1e-15)


# --- the cabin's static loads (its rest state, the co-design's supply-pressure rows) ---------
def test_cylinder_weight_holds_the_cabin_at_rest():
    p = cabin.CabinParams(leakage_drift_m_s=0.0)  # the leak would lift the cylinders off rest
    assert 4.0 * p.cylinder_weight_n == pytest.approx(p.cabin_mass_kg * cabin.GRAVITY_M_S2, rel=1e-15)
    rate = cabin.dynamics(p, cabin.rest_state(p), ca.DM.zeros(cabin.N_INPUTS), cabin.EXACT)
    assert np.max(np.abs(np.array(rate[3:6]))) < 1e-12  # no acceleration of the frame


def test_breakaway_load_is_the_weight_share_plus_eq_31_at_rest():
    p = cabin.CabinParams()
    friction = float(hyd.stribeck_friction_n(p, 1e-12, 0.0, extend=1.0))  # v -> 0+, extend seals
    assert p.breakaway_load_n == pytest.approx(p.cylinder_weight_n + friction, rel=1e-9)


# --- the helpers the system contract's fourth system is built from ------------------------------
def test_hurwitz_minors_agree_with_the_roots():
    """Routh-Hurwitz: every coefficient and minor > 0 exactly when every root is in the left half-plane."""
    from design.linear import hurwitz_minors

    rng = np.random.default_rng(7)
    for _ in range(200):
        roots = rng.normal(size=5) + 1j * 0.0
        pairs = rng.normal(size=2) + 1j * rng.normal(size=2)
        coeffs = np.real(np.poly(np.concatenate([roots[:3], pairs, pairs.conj()])))
        stable = bool(np.all(np.roots(coeffs).real < 0))
        hurwitz = all(c > 0 for c in coeffs[1:]) and all(float(m) > 0 for m in hurwitz_minors(list(coeffs)))
        assert hurwitz == stable


def test_moving_chamber_pressures_balance_the_force_and_the_orifice_ratio():
    from design.components.cylinder import moving_chamber_pressures

    a1, a2, ps = 2.0e-3, 1.5e-3, 10e6
    for force in (-5e3, 0.0, 3e3, 8e3):
        p1, p2, q1, q2 = moving_chamber_pressures(ps, a1, a2, force)
        r2 = (a1 / a2) ** 2
        assert p1 * a1 - p2 * a2 == pytest.approx(force, abs=1e-6)  # extending
        assert q1 * a1 - q2 * a2 == pytest.approx(force, abs=1e-6)  # retracting
        assert (ps - p1) / p2 == pytest.approx(r2)  # drops in (A1 v / A2 v)^2: orifice law, same valve
        assert q1 / (ps - q2) == pytest.approx(r2)


def test_minimum_jerk_move_peaks():
    from design.profiles.moves import PEAK_ACCELERATION, PEAK_VELOCITY, minimum_jerk

    tau = np.linspace(0.0, 1.0, 200001)
    position, velocity = minimum_jerk(tau)
    assert position[0] == 0.0 and position[-1] == 1.0 and velocity[0] == 0.0 and velocity[-1] == 0.0
    assert velocity.max() == pytest.approx(PEAK_VELOCITY, rel=1e-6)
    assert np.max(np.abs(np.gradient(velocity, tau))) == pytest.approx(PEAK_ACCELERATION, rel=1e-4)
    assert np.allclose(np.gradient(position, tau), velocity, atol=1e-4)


@pytest.mark.parametrize("values, sharpness", [([1.0], 5.0), ([1.0, 3.0, 2.5], 20.0), ([-4.0, -4.0, -4.0, 7.0], 0.5),
                                               (list(np.linspace(-1e3, 1e3, 40)), 100.0)])
def test_ks_max_is_above_the_max_by_at_most_log_n_over_the_sharpness_and_ks_min_mirrors_it(values, sharpness):
    from design.smooth import ks_max, ks_min

    x = ca.DM(values)
    top, low = float(ks_max(x, sharpness)), float(ks_min(x, sharpness))
    slack = math.log(len(values)) / sharpness
    assert max(values) - 1e-9 <= top <= max(values) + slack + 1e-9
    assert min(values) - slack - 1e-9 <= low <= min(values) + 1e-9
    assert float(ks_max(ca.DM([[v] for v in values]).T, sharpness)) == top  # a row: every entry, like a column
