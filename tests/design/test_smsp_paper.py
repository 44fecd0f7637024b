"""Regression tests of the SMSP model against the ORNL paper's baseline sizing.

Source of every number: seeds/000_9d5aa348e19f5b2c.txt ("Design and control of a ship motion
simulation platform from an energy efficiency perspective"), cited below by section and
equation.  The text is extracted from a PDF and its equations are garbled; where a test
relies on a reading of a garbled equation, the comment says which reading and why.
Each test states its tolerance and where the tolerance comes from.
"""
import math

import casadi as ca
import control
import numpy as np
import pytest

from design.components.cylinder import TensionCylinder
from design.components.fluid import Fluid
from design.components.valve import peak_hydraulic_power_w
from design.systems import smsp
from design.systems.smsp import GRAVITY_M_S2, SMSPParams
from design.systems import smsp_loops
from design.systems.smsp_loops import ANALYSIS_GRID

LPM = 1e-3 / 60.0
PLANTS = smsp.plant_family()
PLANT_IDS = [pl.name for pl in PLANTS]


def _linearize(p: SMSPParams, plant: smsp.Plant):
    a, b = smsp.linearization_function()(p.to_list(), plant.payload_kg, p.mid_position_m + plant.heave_offset_m,
                                         plant.branch)
    return np.array(a), np.array(b)


def _axis_plants(p: SMSPParams, plant: smsp.Plant):
    a, b = _linearize(p, plant)
    return {k: (np.array(a4), np.array(b4).ravel())
            for k, (a4, b4) in smsp.axis_plants(ca.DM(a), ca.DM(b), p.mast_spacing_m).items()}


def _frequency_response(a, b, c, omega):
    n = a.shape[0]
    return np.array([(c @ np.linalg.solve(1j * w * np.eye(n) - a, b)).item() for w in omega])


# --- sec. 2.2: hydraulic natural frequency of one mast ---------------------------------------
# seeds/000 sec. 2.2: bore 8.3 cm, rod 5.1 cm, "effective area is 33 cm^2", half stroke 1.68 m,
# 22.2 kN per cylinder, beta = 690 MPa, fluid in the lines ignored -> "approximately 3.9 Hz".
PAPER_PER_CYLINDER_N = 22.2e3


def test_sec_2_2_annulus_area():
    """seeds/000 sec. 2.2.  The exact annulus is 33.68 cm^2; the paper writes 33 cm^2 (truncated
    to 2 significant figures, so up to 3 % off).  The model's defaults must give that cylinder."""
    p = SMSPParams()
    cyl = p.cylinder()
    assert cyl.rod_m == pytest.approx(0.051, rel=1e-12)
    assert cyl.area_m2 * 1e4 == pytest.approx(33.7, rel=1e-3)  # 3 significant figures
    assert cyl.area_m2 * 1e4 == pytest.approx(33.0, rel=0.03)  # the paper's rounded figure
    assert p.mid_position_m == pytest.approx(1.68, rel=1e-12)


def test_sec_2_2_natural_frequency_3_9_hz():
    """seeds/000 sec. 2.2: 3.9 Hz.  k = A beta / L (no line volume) with L = 1.68 m, mass
    22.2 kN / g on each cylinder.  Tolerance +/-0.05 Hz: the paper gives 2 significant figures
    (the model gives 3.934 Hz)."""
    p = SMSPParams()
    cyl = TensionCylinder(p.bore_m, p.rod_to_bore * p.bore_m, p.stroke_m, dead_volume_m3=0.0)
    fluid = Fluid(bulk_modulus_pa=690e6)
    w = cyl.natural_frequency_rad_s(PAPER_PER_CYLINDER_N / GRAVITY_M_S2, p.mid_position_m, fluid)
    assert w / (2 * math.pi) == pytest.approx(3.9, abs=0.05)


def test_sec_2_2_full_model_heave_mode_3_9_hz():
    """seeds/000 sec. 2.2, through the whole model: the heave mode of the Jacobian, with the line
    volume removed and the load set to the paper's 2 x 22.2 kN, is the same 3.9 Hz (+/-0.05 Hz,
    2 significant figures).  Friction only damps; it does not move the frequency (see eq. 10)."""
    p = SMSPParams().with_values(dead_volume_m3=0.0)
    payload = 2 * PAPER_PER_CYLINDER_N / GRAVITY_M_S2 - p.table_mass_kg
    a4, _ = _axis_plants(p, smsp.Plant(payload, 0.0, smsp.UP))["heave"]
    w, _ = smsp.hydraulic_mode(a4)
    assert w / (2 * math.pi) == pytest.approx(3.9, abs=0.05)


# --- sec. 3.1: Merritt's rule and eq. 1 ------------------------------------------------------
def test_sec_3_1_merritt_bandwidth_rule():
    """seeds/000 sec. 3.1: closed-loop bandwidth ~ 2 delta_h omega_h (Merritt p. 240), with the
    lowest measured delta_h = 0.08 and omega_h = 5 Hz: 2 x 0.08 x 5 = 0.8 Hz, short of the 1 Hz
    wanted.  hyde has no helper for this rule, so it is computed here.  Tolerance 1e-12:
    plain arithmetic."""
    bandwidth_hz = 2.0 * 0.08 * 5.0
    assert bandwidth_hz == pytest.approx(0.8, abs=1e-12)
    assert bandwidth_hz < 2 * 0.5  # the 1 Hz needed for 2x time scaling of 0.5 Hz content


@pytest.mark.parametrize("axis", smsp_loops.AXES)
def test_eq_1_effective_damping_is_design_value(axis):
    """seeds/000 eq. 1: delta_bar = delta_h + omega_h K_q K_a / (2 A), and sec. 3 (after eq. 11):
    the acceleration gains are "based on a desired damping ratio of 0.7".  paper_style_gains
    constructs K_a so that eq. 1 gives 0.7 on the nominal plant; tolerance 1e-9 (round-off)."""
    p = SMSPParams()
    gains = getattr(smsp.paper_style_gains(p), axis)
    _, _, w_h, zeta_h, kq_ratio = smsp_loops.numeric_coefficients(p, smsp.nominal_plant())[axis]
    assert smsp_loops.effective_damping(zeta_h, w_h, kq_ratio, gains) == pytest.approx(0.7, abs=1e-9)


def _inner_loop(p: SMSPParams, plant: smsp.Plant, axis: str):
    """Closed inner acceleration loop of one axis, with design/control/cartesian.py's convention:
    velocity command -tau_a * accel (feedback_velocity_command with no lag state and no
    reference), spool command u = (A / K_q0) * velocity command (K_a = tau_a A / K_q0), and the
    axis acceleration accel = A4[1, :] @ z (row of d(velocity)/dt)."""
    a4, b4 = _axis_plants(p, plant)[axis]
    gains = getattr(smsp.paper_style_gains(p), axis)
    k_q0 = float(p.valve().nominal_flow_gain(p.supply_pressure_pa))
    a_cl = a4 - np.outer(b4, (p.area_m2 / k_q0) * gains.accel_feedback_s * a4[1, :])
    return a_cl, gains


def test_inner_loop_matches_normalised_plant_convention():
    """Check of the convention above: the eigenvalues of A_cl are the roots of
    den(s) + tau_a s^2 num(s), i.e. of 1 + G_n tau_a s^2 with smsp_loops' G_n = G A / K_q0.
    Tolerance 1e-6 relative (two different root finders on a 4th-order polynomial)."""
    p = SMSPParams()
    for axis in smsp_loops.AXES:
        a_cl, gains = _inner_loop(p, smsp.nominal_plant(), axis)
        num, den, *_ = smsp_loops.numeric_coefficients(p, smsp.nominal_plant())[axis]
        roots = np.roots(np.polyadd(den, np.polymul(num, [gains.accel_feedback_s, 0.0, 0.0])))
        eig = np.linalg.eigvals(a_cl)
        for r in roots:
            assert np.min(np.abs(eig - r)) <= 1e-6 * max(abs(r), 1.0)


def test_eq_1_inner_loop_pole_damping_heave():
    """seeds/000 eq. 1 on the real loop: the dominant complex pole pair of the closed inner
    acceleration loop of the heave axis (nominal plant) has damping 0.7 within 0.06.

    Eq. 1 is exact for Merritt's third-order actuator with an ideal valve (Fig. 6-7); the model
    adds the first-order spool lag tau_v.  To first order in tau_v the loop's quadratic becomes
    s^2 (1/w^2 - k tau_v) + (2 zeta/w + k) s + 1 with k = 2 (delta_bar - zeta)/w, so the damping
    is delta_bar / sqrt(1 - k tau_v w^2): the lag *raises* it, by 0.054 at the defaults
    (k tau_v w^2 = 0.14).  The loop gives 0.751, so a tolerance of 0.05 would fail by 0.001;
    0.06 covers the lag shift.  The first-order estimate itself is checked to within its own
    neglected term, delta_bar (k tau_v w^2)^2 (0.013; observed 0.004).
    """
    p = SMSPParams()
    a_cl, gains = _inner_loop(p, smsp.nominal_plant(), "heave")
    eig = np.linalg.eigvals(a_cl)
    pair = eig[eig.imag > 1e-6]
    assert len(pair) == 1, eig
    dominant = pair[0]
    zeta_cl = -dominant.real / abs(dominant)
    assert zeta_cl == pytest.approx(0.7, abs=0.06)

    _, _, w_h, zeta_h, kq_ratio = smsp_loops.numeric_coefficients(p, smsp.nominal_plant())["heave"]
    delta_bar = smsp_loops.effective_damping(zeta_h, w_h, kq_ratio, gains)
    eps = 2.0 * (delta_bar - zeta_h) / w_h * p.valve().time_constant_s * w_h**2
    estimate = delta_bar / math.sqrt(1.0 - eps)
    assert zeta_cl == pytest.approx(estimate, abs=delta_bar * eps**2)


# --- sec. 4: supply pressure bias -----------------------------------------------------------
def test_sec_4_supply_pressure_bias_9_4_mpa():
    """seeds/000 sec. 4: Ps = (22,000 + 9,000) / 0.0033 = 9.4 MPa (22 kN bias per mast plus the
    8.9 kN of 0.4 g, over the paper's rounded 33 cm^2).  Tolerance 0.05 MPa: the paper rounds
    (the expression is 9.39 MPa)."""
    ps = (22.0e3 + 9.0e3) / 33e-4
    assert ps / 1e6 == pytest.approx(9.4, abs=0.05)


def test_sec_4_load_pressure_above_ps_over_6():
    """seeds/000 sec. 4: "maintain this load pressure above Ps/6": the lightest load, 22 kN less
    the 8.9 kN of -0.4 g, over 33 cm^2 is 3.97 MPa > 9.4 / 6 = 1.57 MPa (no tolerance: an
    inequality with a factor 2.5 to spare)."""
    assert (22.0e3 - 8.9e3) / 33e-4 > 9.4e6 / 6.0


def test_sec_4_model_load_pressures_match_paper_loads():
    """seeds/000 sec. 4 through the model: with the 22 kN table and the 22 kN payload, each mast
    carries 22 kN at rest and 22 kN x (1 +/- 0.4) at +/-0.4 g (the paper's "22 kN with a 8.9 kN
    variation", 8.9 = 0.4 x 22.2 rounded).  Tolerance 1e-9 relative on the model's own force
    (exact arithmetic); the paper's 8.9 kN is met within its rounding, 0.1 kN."""
    p = SMSPParams()
    payload = 22.0e3 / GRAVITY_M_S2
    for g_factor in (0.0, 0.4, -0.4):
        acc = g_factor * GRAVITY_M_S2
        p1, p2 = smsp.load_pressures(p, (acc, acc), (0.0, 0.0), payload)
        for pr in (p1, p2):
            force = float(pr) * p.area_m2
            assert force == pytest.approx(22.0e3 * (1.0 + g_factor), rel=1e-9)
            assert abs(force - 22.0e3) == pytest.approx(8.9e3 * abs(g_factor) / 0.4, abs=0.1e3)
    # and the lightest of them keeps above Ps/6 of the paper's 9.4 MPa bias
    low, _ = smsp.load_pressures(p, (-0.4 * GRAVITY_M_S2,) * 2, (0.0, 0.0), payload)
    assert float(low) > 9.4e6 / 6.0


# --- sec. 2.4: peak hydraulic power --------------------------------------------------------
def test_sec_2_4_peak_power_174_kw():
    """seeds/000 sec. 2.4: 379 L/min per heave actuator (757 L/min net) at 13.8 MPa gives
    "approximately 174 kW".  Tolerance 1 kW: the paper rounds (the product is 174.3 kW; 2 x 379
    is 758, the paper's 757 is its own rounding, so 1 L/min there)."""
    p = SMSPParams()
    flow = 2.0 * p.valve_rated_flow_m3_s
    assert flow / LPM == pytest.approx(757.0, abs=1.0)
    assert peak_hydraulic_power_w(flow, p.supply_pressure_pa) / 1e3 == pytest.approx(174.0, abs=1.0)


# --- eqs. 7-10: Cartesian decoupling and the two hydraulic modes ----------------------------
@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_eqs_7_9_cartesian_plant_is_block_diagonal(plant):
    """seeds/000 eqs. 7-9: transforming positions by eq. 7 and commands by eq. 8 decouples heave
    from pitch.  For identical masts at equal positions the coupling is zero up to round-off:
    off-diagonal blocks below 1e-9 of the matrix norm.  (The model's eq. 7 uses theta =
    (x1 - x2) / L, the inverse of its eq. 8; the garbled eq. 7 in the seed shows 1/2, -1/2.)"""
    p = SMSPParams()
    a, b = _linearize(p, plant)
    ac, bc = (np.array(m) for m in smsp.cartesian_plant(ca.DM(a), ca.DM(b), p.mast_spacing_m))
    h, t = smsp.HEAVE_INDEX, smsp.PITCH_INDEX
    norm = np.linalg.norm(ac)
    assert np.max(np.abs(ac[np.ix_(h, t)])) <= 1e-9 * norm
    assert np.max(np.abs(ac[np.ix_(t, h)])) <= 1e-9 * norm
    assert np.max(np.abs(bc[h, 1])) <= 1e-9 * np.linalg.norm(bc)
    assert np.max(np.abs(bc[t, 0])) <= 1e-9 * np.linalg.norm(bc)


def _axis_vs_full_response(p: SMSPParams, plant: smsp.Plant, omega):
    """Largest relative gap, over omega, between the position response of each 4-state axis
    plant and that of the full 9-state mast model (accumulator included) driven through eq. 8."""
    a, b = _linearize(p, plant)
    pair, pair_inv = (np.array(m) for m in smsp.cartesian_transform(p.mast_spacing_m))
    axes = _axis_plants(p, plant)
    worst = 0.0
    for k, axis in enumerate(smsp_loops.AXES):
        c9 = np.zeros((1, smsp.N_STATES))
        c9[0, 0:2] = pair[k]
        full = _frequency_response(a, b @ pair_inv[:, k:k + 1], c9, omega)
        a4, b4 = axes[axis]
        reduced = _frequency_response(a4, b4.reshape(4, 1), np.array([[1.0, 0.0, 0.0, 0.0]]), omega)
        worst = max(worst, float(np.max(np.abs(full - reduced) / np.abs(reduced))))
    return worst


COARSE_GRID = ANALYSIS_GRID[::20]


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_accumulator_does_not_couple_at_rest_without_leakage(plant):
    """cartesian_plant drops the accumulator state "since at rest the valves draw no supply
    flow".  With a leak-free valve that is exact: no mechanical or hydraulic state depends on
    the oil volume (column zero), the command does not reach it directly, and the 4-state axis
    responses equal the 9-state model's (1e-9 relative, round-off of the two solves)."""
    p = SMSPParams().with_values(valve_leakage_m3_s_pa=0.0)
    a, b = _linearize(p, plant)
    assert np.all(a[0:8, 8] == 0.0)
    assert np.all(b[8, :] == 0.0)
    assert _axis_vs_full_response(p, plant, COARSE_GRID) <= 1e-9


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_accumulator_coupling_at_rest_is_small_with_leakage(plant):
    """With the default land leakage C_l the supply leaks C_l (Ps - P) into each cylinder at rest,
    so the cylinder pressures do see the accumulator (d(dp/dt)/dV_oil = beta/V C_l dPs/dV_oil).
    The effect on the loops is a weak, slow (accumulator pole ~3 rad/s) correction: the axis
    responses stay within 1 % of the full model's over the analysis grid (0.3 % at the defaults).
    """
    p = SMSPParams()
    a, b = _linearize(p, plant)
    assert np.all(b[8, :] == 0.0)
    assert _axis_vs_full_response(p, plant, COARSE_GRID) <= 1e-2


def _eq_10(p: SMSPParams, plant: smsp.Plant):
    """seeds/000 eq. 10 in the paper's symbols: omega_hx = sqrt(2 beta A^2 / (V m)),
    omega_htheta = sqrt(2 beta A^2 l^2 / (V J)), V = one chamber's volume V_dead + A x.

    Reading of l: the model's pitch is theta = (x1 - x2) / L with L the mast spacing, whose
    kinetic energy gives exactly the eq. 2 mass matrix (alpha, delta = m/4 +/- J/L^2).  With
    that mass matrix the pitch stiffness is 2 (beta A^2 / V) (L/2)^2, so l in eq. 10 is the
    moment arm L/2; with l = L, eqs. 2 and 10 disagree by a factor 4 in omega_htheta^2.
    """
    m, j = p.masses(plant.payload_kg)
    area, beta = p.area_m2, p.bulk_modulus_pa
    v = p.dead_volume_m3 + area * (p.mid_position_m + plant.heave_offset_m)
    arm = p.mast_spacing_m / 2.0
    return math.sqrt(2 * beta * area**2 / (v * m)), math.sqrt(2 * beta * area**2 * arm**2 / (v * j))


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_eq_10_hydraulic_mode_frequencies_without_friction(plant):
    """seeds/000 eq. 10 (reading l = L/2, see _eq_10).  Without friction the velocity row of the
    axis Jacobian has no velocity term, so det of the velocity/pressure block is exactly
    omega_h^2: tolerance 1e-9 relative (round-off; tighter than the 1e-6 asked for)."""
    p = SMSPParams().with_values(viscous_friction_ns_m=0.0)
    w_x, w_theta = _eq_10(p, plant)
    axes = _axis_plants(p, plant)
    assert float(smsp.hydraulic_mode(axes["heave"][0])[0]) == pytest.approx(w_x, rel=1e-9)
    assert float(smsp.hydraulic_mode(axes["pitch"][0])[0]) == pytest.approx(w_theta, rel=1e-9)


def _flow_pressure_coefficient(p: SMSPParams, plant: smsp.Plant, a4):
    """K_p + C_ep of eq. 4-5 read from an axis Jacobian: -V/beta d(dp/dt)/dp [m^3/(s Pa)]."""
    v = p.dead_volume_m3 + p.area_m2 * (p.mid_position_m + plant.heave_offset_m)
    return -a4[2, 2] * v / p.bulk_modulus_pa


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_eq_10_hydraulic_mode_frequencies_with_friction(plant):
    """seeds/000 eq. 10 with the default friction B (per mast): hydraulic_mode returns the
    undamped natural frequency of the velocity/pressure block, which Merritt's correction puts
    at omega_h sqrt(1 + K_ce B / A^2) -- for both axes, since each is two identical masts.
    With K_ce read from the Jacobian that holds to round-off (1e-9); the plain eq. 10 is off by
    K_ce B / (2 A^2) ~ 0.3-0.5 % at the defaults (B = 2 kN s/m, K_ce ~ 3-5e-11 m^3/(s Pa)),
    hence 1 % for the uncorrected formula."""
    p = SMSPParams()
    w_x, w_theta = _eq_10(p, plant)
    axes = _axis_plants(p, plant)
    w_heave = float(smsp.hydraulic_mode(axes["heave"][0])[0])
    w_pitch = float(smsp.hydraulic_mode(axes["pitch"][0])[0])
    assert w_heave == pytest.approx(w_x, rel=1e-2)
    assert w_pitch == pytest.approx(w_theta, rel=1e-2)
    k_ce = _flow_pressure_coefficient(p, plant, axes["heave"][0])
    merritt = math.sqrt(1.0 + k_ce * p.viscous_friction_ns_m / p.area_m2**2)
    assert w_heave == pytest.approx(w_x * merritt, rel=1e-9)
    assert w_pitch == pytest.approx(w_theta * merritt, rel=1e-9)


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_eq_10_damping_formulas_share_one_flow_pressure_coefficient(plant):
    """seeds/000 eq. 10: delta_x = (K_p + C_ep)/(2A) sqrt(beta m / (2V)) and
    delta_theta = (K_p + C_ep)/(2A) sqrt(beta J / (2 V l^2)) with l = L/2, one coefficient for
    both axes.  Without friction, K_p + C_ep read from the heave Jacobian (-V/beta dp/dt/dp)
    reproduces both dampings; tolerance 1e-9 relative (round-off)."""
    p = SMSPParams().with_values(viscous_friction_ns_m=0.0)
    axes = _axis_plants(p, plant)
    m, j = p.masses(plant.payload_kg)
    area, beta = p.area_m2, p.bulk_modulus_pa
    v = p.dead_volume_m3 + area * (p.mid_position_m + plant.heave_offset_m)
    k_ce = _flow_pressure_coefficient(p, plant, axes["heave"][0])
    assert k_ce > 0.0
    assert _flow_pressure_coefficient(p, plant, axes["pitch"][0]) == pytest.approx(k_ce, rel=1e-9)
    arm = p.mast_spacing_m / 2.0
    delta_x = k_ce / (2 * area) * math.sqrt(beta * m / (2 * v))
    delta_theta = k_ce / (2 * area) * math.sqrt(beta * j / (2 * v * arm**2))
    assert float(smsp.hydraulic_mode(axes["heave"][0])[1]) == pytest.approx(delta_x, rel=1e-9)
    assert float(smsp.hydraulic_mode(axes["pitch"][0])[1]) == pytest.approx(delta_theta, rel=1e-9)


@pytest.mark.parametrize("plant", PLANTS, ids=PLANT_IDS)
def test_eq_10_each_axis_is_type_1_with_velocity_gain_kq_over_a(plant):
    """seeds/000 eq. 10 and after: two uncoupled "type 1, 3rd order" systems with gain K_q / A.
    Per axis: one free integrator (|eigenvalue| < 1e-6 rad/s; the rest state's small residual
    dp/dt leaves it at ~1e-9 instead of 0), the other poles stable, and the normalised plant
    G_n = G A / K_q0 has s G_n(0) = K_q / K_q0.  Without friction that is exact but for the
    Jacobian's laminar smoothing of the orifice, (1 + w^2/z^2)^(-1/4) - 1 ~ 6e-8, so 1e-6."""
    p = SMSPParams().with_values(viscous_friction_ns_m=0.0)
    axes = _axis_plants(p, plant)
    coefficients = smsp_loops.numeric_coefficients(p, plant)
    for axis in smsp_loops.AXES:
        eig = np.linalg.eigvals(axes[axis][0])
        eig = eig[np.argsort(np.abs(eig))]
        assert abs(eig[0]) < 1e-6
        assert np.all(eig[1:].real < 0.0)
        num, den, _, _, kq_ratio = coefficients[axis]
        assert num[-1] / den[-2] == pytest.approx(kq_ratio, rel=1e-6)


# The rest state opens the land that must hold the leakage balance (smsp.rest_spool): a
# land opened at rest can only add to the leakage's flow-pressure coefficient.
KCE_CASES = [pytest.param(pl, id=pl.name) for pl in PLANTS]


@pytest.mark.parametrize("plant", KCE_CASES)
def test_flow_pressure_coefficient_at_rest_at_least_land_leakage(plant):
    """design/components/valve.py: the land leakage C_l "gives the flow-pressure coefficient
    K_c = 2 C_l that damps the actuator at rest" (eqs. 4-5: K_p + C_ep).  A land opened to hold
    the rest state can only add to it: through a physical orifice the flow follows the drop, so
    the supply land's inflow falls and the tank land's outflow rises with P.  So K_ce >= 2 C_l
    (1e-9 relative: round-off).  At payload 0 the tank land is open by ~2 % at rest, which adds
    about 55 %."""
    p = SMSPParams().with_values(viscous_friction_ns_m=0.0)
    k_ce = _flow_pressure_coefficient(p, plant, _axis_plants(p, plant)["heave"][0])
    assert k_ce >= 2 * p.valve_leakage_m3_s_pa * (1.0 - 1e-9)


# --- python-control cross-check of hyde's loop analysis ------------------------------------
GAINS = smsp.paper_style_gains(SMSPParams())
AXIS_CASES = [(pl, axis) for pl in PLANTS for axis in smsp_loops.AXES]
AXIS_IDS = [f"{pl.name} / {axis}" for pl, axis in AXIS_CASES]


@pytest.fixture(scope="module")
def coefficients():
    p = SMSPParams()
    return {pl: smsp_loops.numeric_coefficients(p, pl) for pl in PLANTS}


def _loop(coefficients, plant, axis):
    num, den, _, _, kq_ratio = coefficients[plant][axis]
    gains = getattr(GAINS, axis)
    l_num, l_den = smsp_loops.loop_polynomials(num, den, gains)
    return num, den, kq_ratio, gains, control.tf(l_num, l_den)


@pytest.mark.parametrize("plant, axis", AXIS_CASES, ids=AXIS_IDS)
def test_loop_polynomials_describe_loop_response(coefficients, plant, axis):
    """smsp_loops.loop_polynomials (for python-control) and loop_response (hyde's margins) are the
    same L(j omega): 1e-9 relative over the analysis grid (round-off of two evaluations)."""
    num, den, kq_ratio, gains, loop_tf = _loop(coefficients, plant, axis)
    hyde, _ = smsp_loops.loop_response(num, den, gains, kq_ratio, ANALYSIS_GRID)
    ctl = loop_tf(1j * ANALYSIS_GRID)
    np.testing.assert_allclose(hyde, ctl, rtol=1e-9)


@pytest.mark.parametrize("plant, axis", AXIS_CASES, ids=AXIS_IDS)
def test_margins_match_python_control(coefficients, plant, axis):
    """hyde's margins (linear interpolation on a 4000-point log grid, 0.01-300 Hz) against
    python-control's polynomial crossings.  Tolerances 0.05 dB and 0.1 deg: the grid step is
    d ln(omega) = ln(3e4)/3999 = 2.6e-3, and interpolating across it errs by ~step^2/8 times the
    curvature of gain and phase in ln(omega), ~1e-4 dB and deg for these loops (observed ~1e-5).

    control.margin returns the gain margin closest to 0 dB in |dB| and the smallest |phase
    margin|; hyde returns the smallest gain margin in dB and the smallest |phase margin| over
    crossings inside its grid.  When they differ, the comparison is made with every crossing
    (control.stability_margins, returnall=True) inside the grid, taking hyde's minimum.
    """
    num, den, kq_ratio, gains, loop_tf = _loop(coefficients, plant, axis)
    loop, _ = smsp_loops.loop_response(num, den, gains, kq_ratio, ANALYSIS_GRID)
    gm_h, pm_h, _, _ = smsp_loops.margins(loop, ANALYSIS_GRID)

    gm, pm, _, _ = control.margin(loop_tf)
    gm_c = 20.0 * math.log10(gm)
    if abs(gm_c - gm_h) > 0.05 or abs(pm - pm_h) > 0.1:
        gms, pms, _, w_180, w_c, _ = control.stability_margins(loop_tf, returnall=True, epsw=ANALYSIS_GRID[0])
        in_grid = lambda w: (w >= ANALYSIS_GRID[0]) & (w <= ANALYSIS_GRID[-1])
        gm_c = float(np.min(20.0 * np.log10(gms[in_grid(w_180)])))
        pms = pms[in_grid(w_c)]
        pm = float(pms[np.argmin(np.abs(pms))])
    assert gm_h == pytest.approx(gm_c, abs=0.05)
    assert pm_h == pytest.approx(pm, abs=0.1)


@pytest.mark.parametrize("plant, axis", AXIS_CASES, ids=AXIS_IDS)
def test_closed_loop_poles_match_python_control(coefficients, plant, axis):
    """smsp_loops.closed_loop_poles against control.feedback(L, 1).poles(); each pole matched to
    its nearest counterpart, 1e-6 relative (two root finders on a 5th-order polynomial)."""
    num, den, _, gains, loop_tf = _loop(coefficients, plant, axis)
    hyde = np.sort_complex(smsp_loops.closed_loop_poles(num, den, gains))
    ctl = list(np.sort_complex(control.feedback(loop_tf, 1).poles()))
    assert len(hyde) == len(ctl)
    for pole in hyde:
        k = int(np.argmin([abs(pole - c) for c in ctl]))
        assert abs(pole - ctl[k]) <= 1e-6 * abs(pole)
        ctl.pop(k)
