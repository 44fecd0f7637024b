"""Checks of the hydraulic components (design/components) and of design/smooth.py.

Per component: the physics it states, then the three automatic checks of STYLE.md item 8:
float evaluation equals CasADi SX evaluation, the CasADi Jacobian equals central finite
differences, and a seeded fuzz (numpy default_rng(0), 200 draws) over plausible ranges gives
finite, physically signed outputs.
"""
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from design import smooth
from design.components.accumulator import GasAccumulator
from design.components.cylinder import TensionCylinder
from design.components.fluid import Fluid
from design.components.pump import CompensatedPump
from design.components.valve import DOWN, UP, ThreeWayServoValve, peak_hydraulic_power_w

LPM = 1e-3 / 60.0
N_FUZZ = 200


# --- helpers -------------------------------------------------------------------------------
def _floats(values):
    return [float(v) for v in values]


def assert_float_equals_sx(fun, x0, rtol=1e-12):
    """``fun(list_of_scalars) -> list_of_outputs`` gives the same numbers on floats and on SX.

    Every argument (parameters included) is made a symbol, so the component also works when
    the optimiser passes symbolic hardware parameters.
    """
    x = ca.SX.sym("x", len(x0))
    f = ca.Function("f", [x], [ca.vertcat(*fun([x[i] for i in range(len(x0))]))])
    symbolic = np.array(f(x0)).ravel()
    numeric = np.array(_floats(fun(list(x0))))
    np.testing.assert_allclose(symbolic, numeric, rtol=rtol, atol=0.0)


def assert_jacobian_matches_fd(fun, x0, rtol=1e-6):
    """CasADi's exact Jacobian equals central differences (step 1e-6 |x_j| per input).

    Central differences with a relative step h have a truncation error O(h^2) and a
    round-off error O(eps / h), both ~1e-11 relative here, so 1e-6 leaves ample room.
    Errors are compared in relative units: |dJ_ij x_j| against max(|f_i|, |J_ij x_j|).
    """
    x0 = np.asarray(x0, dtype=float)
    x = ca.SX.sym("x", len(x0))
    out = ca.vertcat(*fun([x[i] for i in range(len(x0))]))
    f = ca.Function("f", [x], [out])
    jac = np.array(ca.Function("j", [x], [ca.jacobian(out, x)])(x0))
    f0 = np.array(f(x0)).ravel()
    fd = np.zeros_like(jac)
    for j in range(len(x0)):
        h = 1e-6 * abs(x0[j])
        up, dn = x0.copy(), x0.copy()
        up[j] += h
        dn[j] -= h
        fd[:, j] = (np.array(f(up)).ravel() - np.array(f(dn)).ravel()) / (2.0 * h)
    err = np.abs(jac - fd) * np.abs(x0)[None, :]
    scale = np.maximum(np.abs(f0)[:, None], np.abs(jac) * np.abs(x0)[None, :])
    assert np.all(err <= rtol * scale + 1e-300), f"Jacobian mismatch:\n{jac}\nvs FD\n{fd}"


# --- TensionCylinder -----------------------------------------------------------------------
BETA = 690e6


def test_cylinder_annulus_area():
    cyl = TensionCylinder(0.083, 0.051, 3.36)
    r_bore, r_rod = 0.083 / 2.0, 0.051 / 2.0
    assert cyl.area_m2 == pytest.approx(math.pi * (r_bore**2 - r_rod**2), rel=1e-14)


def test_cylinder_chamber_volume():
    cyl = TensionCylinder(0.083, 0.051, 3.36, dead_volume_m3=2e-3)
    for x in (0.0, 0.5, 1.68, 3.36):
        assert cyl.chamber_volume_m3(x) == pytest.approx(2e-3 + cyl.area_m2 * x, rel=1e-14)


def test_cylinder_stiffness_is_column_stiffness_without_dead_volume():
    """seeds/000 sec. 3.1: an oil column has stiffness A beta / L (L = column length)."""
    fluid = Fluid(bulk_modulus_pa=BETA)
    cyl = TensionCylinder(0.083, 0.051, 3.36, dead_volume_m3=0.0)
    for length in (0.1, 1.68, 3.0):
        assert cyl.stiffness_n_m(length, fluid) == pytest.approx(cyl.area_m2 * BETA / length, rel=1e-14)
    # dead volume only softens the column
    soft = TensionCylinder(0.083, 0.051, 3.36, dead_volume_m3=2e-3)
    assert soft.stiffness_n_m(1.68, fluid) < cyl.stiffness_n_m(1.68, fluid)
    mass = 2000.0
    assert cyl.natural_frequency_rad_s(mass, 1.68, fluid) == pytest.approx(
        math.sqrt(cyl.area_m2 * BETA / 1.68 / mass), rel=1e-14)


def _cylinder_outputs(v):
    bore, rod, dead, x, beta, mass = v
    cyl = TensionCylinder(bore, rod, 3.36, dead)
    fluid = Fluid(bulk_modulus_pa=beta)
    return [cyl.area_m2, cyl.chamber_volume_m3(x), cyl.stiffness_n_m(x, fluid),
            cyl.natural_frequency_rad_s(mass, x, fluid)]


CYL_POINT = [0.083, 0.051, 2e-3, 1.68, 690e6, 2263.0]


def test_cylinder_float_equals_sx():
    assert_float_equals_sx(_cylinder_outputs, CYL_POINT)


def test_cylinder_jacobian_matches_fd():
    assert_jacobian_matches_fd(_cylinder_outputs, CYL_POINT)


def test_cylinder_fuzz():
    rng = np.random.default_rng(0)
    for _ in range(N_FUZZ):
        bore = rng.uniform(0.03, 0.25)
        rod = bore * rng.uniform(0.3, 0.8)
        stroke = rng.uniform(0.3, 4.0)
        dead = rng.uniform(0.0, 5e-3)
        x = rng.uniform(0.01, 1.0) * stroke
        beta = rng.uniform(300e6, 1.8e9)
        mass = rng.uniform(50.0, 2e4)
        area, vol, k, w = _floats(_cylinder_outputs([bore, rod, dead, x, beta, mass]))
        assert all(np.isfinite([area, vol, k, w]))
        assert 0.0 < area < math.pi / 4.0 * bore**2
        assert vol >= area * x > 0.0
        assert 0.0 < k <= area * beta / x * (1.0 + 1e-12)  # dead volume softens only
        assert w > 0.0


# --- ThreeWayServoValve --------------------------------------------------------------------
VALVE = ThreeWayServoValve(379.0 * LPM, 3.5e6)
PS, PCYL = 13.8e6, 6.5e6


def test_valve_up_stroke_takes_supply_down_stroke_none():
    """Three-way gravity circuit (seeds/000 sec. 2.3, eq. 13): the up stroke meters supply to
    cylinder, the down stroke meters cylinder to tank and draws nothing from the supply."""
    q_s, q_t = _floats(VALVE.flows(0.4, PS, PCYL))
    assert q_s == pytest.approx(0.4 * VALVE.rated_flow_m3_s * math.sqrt((PS - PCYL) / 3.5e6), rel=1e-14)
    assert q_t == 0.0
    q_s, q_t = _floats(VALVE.flows(-0.4, PS, PCYL))
    assert q_s == 0.0
    assert q_t == pytest.approx(0.4 * VALVE.rated_flow_m3_s * math.sqrt(PCYL / 3.5e6), rel=1e-14)
    assert _floats(VALVE.flows(0.0, PS, PCYL)) == [0.0, 0.0]


@pytest.mark.parametrize("spool, direction", [(0.3, UP), (-0.3, DOWN), (0.9, UP), (-0.9, DOWN)])
def test_valve_flow_gain_is_slope_on_each_side(spool, direction):
    """Eq. 16: K_q = d(cylinder flow)/d x_v on the metering side, from the CasADi derivative."""
    s = ca.SX.sym("s")
    q_s, q_t = VALVE.flows(s, PS, PCYL)
    slope = float(ca.Function("d", [s], [ca.jacobian(q_s - q_t, s)])(spool))
    assert slope == pytest.approx(float(VALVE.flow_gain(direction, PS, PCYL)), rel=1e-12)


def test_valve_leakage_is_laminar_across_both_lands():
    """At centre a leaky critical-centre valve passes C_l (Ps - P) in and C_l P out."""
    leaky = ThreeWayServoValve(379.0 * LPM, 3.5e6, leakage_m3_s_pa=1.6e-11)
    q_s, q_t = _floats(leaky.flows(0.0, PS, PCYL))
    assert q_s == pytest.approx(1.6e-11 * (PS - PCYL), rel=1e-14)
    assert q_t == pytest.approx(1.6e-11 * PCYL, rel=1e-14)
    # the leakage adds to the metered flow and leaves the flow gain alone
    q_s, _ = _floats(leaky.flows(0.4, PS, PCYL))
    assert q_s == pytest.approx(float(VALVE.flows(0.4, PS, PCYL)[0]) + 1.6e-11 * (PS - PCYL), rel=1e-14)


def test_valve_flow_gain_rejects_unknown_direction():
    with pytest.raises(ValueError, match="direction = 'sideways' is not allowed; choose one of: up, down"):
        VALVE.flow_gain("sideways", PS, PCYL)


def test_valve_nominal_flow_gain_at_half_supply():
    """Eqs. 15-17: at P = Ps/2 both lands see Ps/2 and the two gains agree."""
    k0 = float(VALVE.nominal_flow_gain(PS))
    assert k0 == pytest.approx(VALVE.rated_flow_m3_s * math.sqrt(PS / 2.0 / 3.5e6), rel=1e-14)
    assert k0 == pytest.approx(float(VALVE.flow_gain(UP, PS, PS / 2.0)), rel=1e-14)
    assert k0 == pytest.approx(float(VALVE.flow_gain(DOWN, PS, PS / 2.0)), rel=1e-14)


@pytest.mark.parametrize("opening", [0.05, 0.5, 1.0])
@pytest.mark.parametrize("drop", [0.1e6, 3.5e6, 20e6])
def test_valve_drop_needed_inverts_land_flow(opening, drop):
    flow = float(VALVE.land_flow(opening, drop, 0.0))
    assert float(VALVE.drop_needed(flow, opening)) == pytest.approx(drop, rel=1e-12)
    assert float(VALVE.land_flow(opening, VALVE.drop_needed(flow, opening), 0.0)) == pytest.approx(flow, rel=1e-12)


def test_peak_hydraulic_power_is_p_times_q():
    assert peak_hydraulic_power_w(0.01, 10e6) == pytest.approx(1e5, rel=1e-14)


def _valve_outputs(widths):
    spool_width, laminar_width = widths

    def outputs(v):
        rated_q, rated_dp, leak, spool, ps, pc = v
        valve = ThreeWayServoValve(rated_q, rated_dp, leakage_m3_s_pa=leak)
        q_s, q_t = valve.flows(spool, ps, pc, spool_width=spool_width, laminar_width=laminar_width)
        return [q_s, q_t, q_s - q_t,
                valve.flow_gain(UP, ps, pc, laminar_width), valve.flow_gain(DOWN, ps, pc, laminar_width),
                valve.nominal_flow_gain(ps), valve.drop_needed(0.3 * rated_q, 0.5 + 0.0 * spool)]

    return outputs


VALVE_WIDTHS = [(0.0, 0.0), (2e-3, 1e-3)]


@pytest.mark.parametrize("widths", VALVE_WIDTHS)
@pytest.mark.parametrize("spool", [0.4, -0.4])
def test_valve_float_equals_sx(widths, spool):
    assert_float_equals_sx(_valve_outputs(widths), [379 * LPM, 3.5e6, 1.6e-11, spool, PS, PCYL])


@pytest.mark.parametrize("widths", VALVE_WIDTHS)
@pytest.mark.parametrize("spool", [0.4, -0.4])
def test_valve_jacobian_matches_fd(widths, spool):
    assert_jacobian_matches_fd(_valve_outputs(widths), [379 * LPM, 3.5e6, 1.6e-11, spool, PS, PCYL])


@pytest.mark.parametrize("widths", VALVE_WIDTHS)
def test_valve_fuzz(widths):
    spool_width, _ = widths
    rng = np.random.default_rng(0)
    fun = _valve_outputs(widths)
    for _ in range(N_FUZZ):
        rated_q = rng.uniform(10.0, 1000.0) * LPM
        rated_dp = rng.uniform(1e6, 7e6)
        ps = rng.uniform(2e6, 35e6)
        pc = rng.uniform(0.02, 0.98) * ps
        spool = rng.uniform(-1.0, 1.0)
        leak = rng.choice([0.0, rng.uniform(0.0, 5e-11)])
        q_s, q_t, net, k_up, k_down, k0, drop = out = _floats(fun([rated_q, rated_dp, leak, spool, ps, pc]))
        assert all(np.isfinite(out))
        assert k_up > 0.0 and k_down > 0.0 and k0 > 0.0 and drop > 0.0
        if spool_width == 0.0:
            assert q_s >= 0.0  # no reverse flow into the supply while P < Ps
        # take the (positive) leakage off and check the metered part
        q_s, q_t = q_s - leak * (ps - pc), q_t - leak * pc
        net = q_s - q_t
        assert np.sign(net) == np.sign(spool)  # oil goes in on the up stroke, out on the down
        if spool_width == 0.0:
            assert q_s >= -1e-18 and q_t >= -1e-18
            assert (abs(q_s) <= 1e-18) if spool < 0.0 else (abs(q_t) <= 1e-18)  # one land at a time
        else:
            # The smooth spool switch lets a sliver of reverse flow through the land that
            # should be shut, near centre: |step(-s) s| <= w max_u 0.5 u (1 - tanh u) < 0.14 w,
            # times Q sqrt(drop / rated drop) of that land.
            assert q_s >= -0.15 * spool_width * rated_q * math.sqrt((ps - pc) / rated_dp)
            assert q_t >= -0.15 * spool_width * rated_q * math.sqrt(pc / rated_dp)


# --- GasAccumulator ------------------------------------------------------------------------
ACC = GasAccumulator(0.114, 7.0e6, 1.4)


def test_accumulator_pressure_and_oil_volume_are_inverse():
    for p in (7.0e6, 9.4e6, 13.8e6, 25e6):
        assert float(ACC.pressure_pa(ACC.oil_volume_m3(p))) == pytest.approx(p, rel=1e-12)
    for oil in (0.0, 0.01, 0.05, 0.08):
        assert float(ACC.oil_volume_m3(ACC.pressure_pa(oil))) == pytest.approx(oil, rel=1e-12, abs=1e-15)
    assert float(ACC.oil_volume_m3(7.0e6)) == 0.0  # empty at the pre-charge


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_accumulator_usable_volume_formula(n):
    """dV = V0 [(p0/p1)^(1/n) - (p0/p2)^(1/n)] between p1 (low) and p2 (high)."""
    acc = GasAccumulator(0.114, 7.0e6, n)
    p1, p2 = 9.0e6, 13.8e6
    expected = 0.114 * ((7.0e6 / p1) ** (1.0 / n) - (7.0e6 / p2) ** (1.0 / n))
    assert float(acc.usable_volume_m3(p1, p2)) == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize("n", [1.0, 1.2, 1.4])
def test_accumulator_stored_energy_is_integral_of_p_dv(n):
    """Work the gas returns expanding from p_high to p_low = int p dV over the gas volume,
    integrated numerically along p = p0 (V0 / V)^n (quad tolerance ~1e-12 relative)."""
    acc = GasAccumulator(0.114, 7.0e6, n)
    low, high = 8.0e6, 13.8e6
    v_high = acc.volume_m3 - acc.oil_volume_m3(high)
    v_low = acc.volume_m3 - acc.oil_volume_m3(low)
    numeric, _ = quad(lambda v: acc.precharge_pa * (acc.volume_m3 / v) ** n, v_high, v_low, epsabs=0.0, epsrel=1e-12)
    energy = acc.stored_energy_j(low, high)
    assert energy > 0.0
    assert energy == pytest.approx(numeric, rel=1e-9)


def test_accumulator_energy_continuous_at_isothermal_limit():
    """The n -> 1 branch (p V ln) joins the polytropic formula: n = 1 + 1e-6 is within 1e-5."""
    e1 = GasAccumulator(0.114, 7e6, 1.0).stored_energy_j(8e6, 13.8e6)
    e_near = GasAccumulator(0.114, 7e6, 1.0 + 1e-6).stored_energy_j(8e6, 13.8e6)
    assert e_near == pytest.approx(e1, rel=1e-5)


def _accumulator_outputs(n):
    def outputs(v):
        v0, p0, oil, low, high = v
        acc = GasAccumulator(v0, p0, n)
        return [acc.pressure_pa(oil), acc.oil_volume_m3(high), acc.usable_volume_m3(low, high),
                acc.stored_energy_j(low, high)]

    return outputs


# n stays a number: stored_energy_j branches on it with a Python ``if``, so a symbolic n
# raises ("Cannot compute the truth value of a CasADi SXElem").
ACC_POINT = [0.114, 7.0e6, 0.03, 9.0e6, 13.8e6]
# Known bug in design/components/accumulator.py: the isothermal branch (n == 1) of
# stored_energy_j uses math.log, and math.log of a CasADi SX silently returns nan, so the
# symbolic energy is nan.  ca.log would work on both.  strict: remove the mark once fixed.
ACC_INDICES = [1.0, 1.4]


@pytest.mark.parametrize("n", ACC_INDICES)
def test_accumulator_float_equals_sx(n):
    assert_float_equals_sx(_accumulator_outputs(n), ACC_POINT)


@pytest.mark.parametrize("n", ACC_INDICES)
def test_accumulator_jacobian_matches_fd(n):
    assert_jacobian_matches_fd(_accumulator_outputs(n), ACC_POINT)


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_accumulator_state_functions_symbolic(n):
    """pressure, oil volume and usable volume (what the dynamics use) are symbolic for any n."""
    fun = lambda v: _accumulator_outputs(n)(v)[:3]
    assert_float_equals_sx(fun, ACC_POINT)
    assert_jacobian_matches_fd(fun, ACC_POINT)


def test_accumulator_fuzz():
    rng = np.random.default_rng(0)
    for _ in range(N_FUZZ):
        v0 = rng.uniform(1e-3, 0.2)
        p0 = rng.uniform(1e6, 20e6)
        n = rng.uniform(1.0, 1.4)
        low = p0 * rng.uniform(1.0, 2.0)
        high = low * rng.uniform(1.01, 2.0)
        oil = rng.uniform(0.0, 0.7) * v0
        p_oil, oil_high, dv, energy = out = _floats(_accumulator_outputs(n)([v0, p0, oil, low, high]))
        assert all(np.isfinite(out))
        assert p_oil >= p0
        assert 0.0 <= oil_high < v0
        assert 0.0 < dv < v0
        # pressure falls during the expansion, so low dV <= E <= high dV
        assert low * dv * (1 - 1e-9) <= energy <= high * dv * (1 + 1e-9)


# --- GasAccumulator past empty --------------------------------------------------------------
def _plain_gas_law(acc, oil):
    """The gas law as it was written before the empty accumulator had its own law."""
    return acc.precharge_pa * (acc.volume_m3 / (acc.volume_m3 - oil)) ** acc.polytropic_index


def _plain_oil_volume(acc, pressure):
    return acc.volume_m3 * (1.0 - (acc.precharge_pa / pressure) ** (1.0 / acc.polytropic_index))


def test_accumulator_with_oil_is_the_plain_gas_law_bit_for_bit():
    """The optimiser's results rest on the gas law: for oil >= 0 (and pressure >= p0) the
    accumulator gives exactly the plain formula's numbers, on floats and on SX alike."""
    rng = np.random.default_rng(1)
    x = ca.SX.sym("x")
    for _ in range(N_FUZZ):
        acc = GasAccumulator(rng.uniform(1e-3, 0.2), rng.uniform(1e5, 20e6), rng.uniform(1.0, 1.67))
        oil = float(rng.uniform(0.0, 0.9)) * acc.volume_m3
        pressure = acc.precharge_pa * float(rng.uniform(1.0, 4.0))
        assert acc.pressure_pa(oil) == _plain_gas_law(acc, oil)
        assert acc.oil_volume_m3(pressure) == _plain_oil_volume(acc, pressure)
        symbolic = ca.Function("f", [x], [acc.pressure_pa(x), acc.oil_volume_m3(x)])
        assert float(symbolic(oil)[0]) == _plain_gas_law(acc, oil)
        assert float(symbolic(pressure)[1]) == _plain_oil_volume(acc, pressure)
    assert ACC.pressure_pa(0.0) == ACC.precharge_pa and ACC.oil_volume_m3(ACC.precharge_pa) == 0.0


def test_empty_accumulator_decompresses_the_supply_line():
    """Past empty (oil < 0) the line oil decompresses, p0 + oil K / V_line, down to the floor:
    continuous at 0, falling ~1000 times as steeply as the gas law there, never below the floor,
    and ``oil_volume_m3`` inverts it above the floor."""
    slope_line = ACC.line_bulk_modulus_pa / ACC.line_volume_m3
    slope_gas = ACC.polytropic_index * ACC.precharge_pa / ACC.volume_m3
    assert slope_line > 500 * slope_gas
    for oil in (-1e-7, -1e-6, -1e-5):
        assert float(ACC.pressure_pa(oil)) == pytest.approx(ACC.precharge_pa + oil * slope_line, rel=1e-12)
        assert float(ACC.oil_volume_m3(ACC.pressure_pa(oil))) == pytest.approx(oil, rel=1e-9)
    for h in (1e-9, 1e-12, 1e-15):  # continuous at 0: within the line's slope times the step
        assert abs(float(ACC.pressure_pa(-h)) - ACC.precharge_pa) <= 1.001 * slope_line * h + 1e-9
    for oil in (-0.01, -0.1, -10.0):  # the extrapolated gas law gave 6.2 MPa at -10 L
        assert float(ACC.pressure_pa(oil)) == ACC.empty_floor_pa
    emptied = (ACC.empty_floor_pa - ACC.precharge_pa) / slope_line  # where the floor is reached
    oil = np.concatenate([np.linspace(2.0 * emptied, 0.0, 200, endpoint=False), np.linspace(0.0, 0.9 * ACC.volume_m3, 200)])
    pressure = np.array([float(ACC.pressure_pa(v)) for v in oil])
    assert np.all(pressure > 0.0) and np.all(np.diff(pressure) >= 0.0)
    assert np.all(np.diff(pressure[oil > emptied]) > 0.0)  # strictly above the floor


@pytest.mark.parametrize("width", [0.0, 1e4])
def test_empty_accumulator_is_symbolic_and_stays_positive(width):
    """Float and SX give the same pressure on both sides of empty, the Jacobian is the line's
    slope past empty, and the smoothed floor stays above zero however deep the deficit."""
    for oil in (-1e-3, -2e-5, -1e-6, 0.0, 0.03):
        assert_float_equals_sx(lambda v: [GasAccumulator(v[0], v[1], 1.4).pressure_pa(v[2], width)], [0.114, 7e6, oil])
    assert_jacobian_matches_fd(lambda v: [GasAccumulator(v[0], v[1], 1.4).pressure_pa(v[2], width)], [0.114, 7e6, -1e-6])
    for oil in (-1e-4, -1.0, -1e3):
        assert 0.0 < float(ACC.pressure_pa(oil, width)) <= ACC.empty_floor_pa * (1.0 + 1e-9) + width


# --- CompensatedPump -----------------------------------------------------------------------
PUMP = CompensatedPump(90e3, 13.8e6, compensator_band_pa=0.3e6, corner_fraction=0.5)


@pytest.mark.parametrize("p", [7.0e6, 9.4e6, 12.0e6, 13.5e6])
def test_pump_constant_power_below_the_band(p):
    """Between the corner and the compensator band the pump delivers its power: Q = P / p."""
    assert float(PUMP.flow_m3_s(p)) == pytest.approx(90e3 / p, rel=1e-14)
    assert float(PUMP.capacity_m3_s(p)) == pytest.approx(90e3 / p, rel=1e-14)


def test_pump_compensator_band_and_cut_off():
    assert float(PUMP.flow_m3_s(13.8e6)) == 0.0
    assert float(PUMP.flow_m3_s(15e6)) == 0.0
    mid_band = 13.8e6 - 0.15e6
    assert float(PUMP.flow_m3_s(mid_band)) == pytest.approx(0.5 * 90e3 / mid_band, rel=1e-12)


@pytest.mark.parametrize("p", [0.0, 1e6, 6.0e6, 6.9e6])
def test_pump_flow_capped_below_the_corner(p):
    assert float(PUMP.flow_m3_s(p)) == pytest.approx(90e3 / (0.5 * 13.8e6), rel=1e-14)


def _pump_outputs(width):
    def outputs(v):
        power, setting, band, p = v
        pump = CompensatedPump(power, setting, band, 0.5)
        return [pump.flow_m3_s(p, width), pump.capacity_m3_s(p, width)]

    return outputs


# away from the kinks: below the corner, in the constant-power range, inside the band
PUMP_POINTS = [3e6, 10e6, 13.7e6]


@pytest.mark.parametrize("width", [0.0, 5e-3])
@pytest.mark.parametrize("p", PUMP_POINTS)
def test_pump_float_equals_sx(width, p):
    assert_float_equals_sx(_pump_outputs(width), [90e3, 13.8e6, 0.3e6, p])


@pytest.mark.parametrize("width", [0.0, 5e-3])
@pytest.mark.parametrize("p", PUMP_POINTS)
def test_pump_jacobian_matches_fd(width, p):
    assert_jacobian_matches_fd(_pump_outputs(width), [90e3, 13.8e6, 0.3e6, p])


@pytest.mark.parametrize("width", [0.0, 5e-3])
def test_pump_fuzz(width):
    rng = np.random.default_rng(0)
    for _ in range(N_FUZZ):
        power = rng.uniform(10e3, 500e3)
        setting = rng.uniform(5e6, 35e6)
        band = rng.uniform(0.1e6, 1e6)
        corner = rng.uniform(0.2, 0.8)
        p = rng.uniform(0.0, 1.2) * setting
        pump = CompensatedPump(power, setting, band, corner)
        q, cap = float(pump.flow_m3_s(p, width)), float(pump.capacity_m3_s(p, width))
        assert np.isfinite(q) and np.isfinite(cap)
        assert q >= 0.0
        assert q <= cap * (1 + 1e-12)
        assert cap <= power / (corner * setting) * (1 + 1e-12)  # full displacement caps the flow
        assert p * q <= power * (1 + 1e-12)  # never more than the installed power
        if width == 0.0 and p >= setting:
            assert q == 0.0


# --- design/smooth.py ----------------------------------------------------------------------
def _exact_ops():
    return {
        "step": (lambda z, w: smooth.step(z, w), lambda z: 1.0 if z >= 0 else 0.0, [0.0]),
        "positive_part": (lambda z, w: smooth.positive_part(z, w), lambda z: max(z, 0.0), [0.0]),
        "clip01": (lambda z, w: smooth.clip01(z, w), lambda z: min(max(z, 0.0), 1.0), [0.0, 1.0]),
        "signed_sqrt": (lambda z, w: smooth.signed_sqrt(z, w), lambda z: math.copysign(math.sqrt(abs(z)), z), [0.0]),
        "smooth_max": (lambda z, w: smooth.smooth_max(z, 0.3, w), lambda z: max(z, 0.3), [0.3]),
    }


SMOOTH_POINTS = np.linspace(-2.0, 2.0, 81)
WIDTHS = [1e-1, 1e-2, 1e-3, 1e-4]


@pytest.mark.parametrize("name", list(_exact_ops()))
def test_smooth_width_zero_is_exact(name):
    op, exact, _ = _exact_ops()[name]
    for z in SMOOTH_POINTS:
        assert float(op(float(z), 0.0)) == pytest.approx(exact(float(z)), abs=1e-15)


@pytest.mark.parametrize("name", list(_exact_ops()))
def test_smooth_converges_to_exact_away_from_kink(name):
    """At distance >= 0.05 from every kink the error shrinks with the width and is below 1e-6
    at width 1e-4 (signed_sqrt, the slowest, errs by ~sqrt|z| w^2 / (4 z^2) ~ 2e-7 there)."""
    op, exact, kinks = _exact_ops()[name]
    points = [float(z) for z in SMOOTH_POINTS if min(abs(z - k) for k in kinks) >= 0.05 - 1e-12]
    for z in points:
        errors = [abs(float(op(z, w)) - exact(z)) for w in WIDTHS]
        assert all(e2 <= e1 + 1e-15 for e1, e2 in zip(errors, errors[1:])), (name, z, errors)
        assert errors[-1] < 1e-6, (name, z, errors)


@pytest.mark.parametrize("name", ["positive_part", "clip01", "smooth_max"])
def test_smooth_error_bounded_by_width_everywhere(name):
    """Softplus errs by at most w ln 2 (at the kink), so these are within ``width`` everywhere."""
    op, exact, _ = _exact_ops()[name]
    for w in WIDTHS:
        for z in np.linspace(-2.0, 2.0, 401):
            assert abs(float(op(float(z), w)) - exact(float(z))) <= w


@pytest.mark.parametrize("name", list(_exact_ops()))
@pytest.mark.parametrize("width", [0.0, 1e-2])
def test_smooth_float_equals_sx(name, width):
    op, _, _ = _exact_ops()[name]
    for z in (-0.7, 0.2, 1.3):
        assert_float_equals_sx(lambda v: [op(v[0], width)], [z])


@pytest.mark.parametrize("name", list(_exact_ops()))
@pytest.mark.parametrize("width", [0.0, 1e-2])
def test_smooth_jacobian_matches_fd(name, width):
    op, _, _ = _exact_ops()[name]
    for z in (-0.7, 0.2, 1.3):
        assert_jacobian_matches_fd(lambda v: [op(v[0], width)], [z])
