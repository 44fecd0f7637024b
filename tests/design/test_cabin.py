"""Tests of the forwarder-cabin damping rig against the KTH thesis (seeds/003).

Source of every number: seeds/003_151758862a67d8c1.txt (Uzunoglu, "Active damping of a
forwarder cabin", MSc thesis MMK 2016:13), cited by section and equation.  The text is a PDF
extraction; where a test relies on a reading of a garbled passage the comment says which.
Values the thesis does not give are CabinParams defaults (design/systems/cabin.py says why);
tests of the reproduced damping therefore test the trend tightly and the numbers loosely,
with the tolerance argued beside each.
"""
import itertools
import math

import casadi as ca
import numpy as np
import pytest

from design.control import cabin_controllers as ctl
from design.systems import cabin
from design.systems import cabin_geometry as geo
from design.systems import cabin_hydraulics as hyd
from design.systems import cabin_linear as lin
from design.systems import cabin_sim as sim
from design.systems.cabin import LPM, CabinParams

P = CabinParams()
GAINS = ctl.pole_placement_gains(P)
W, L, STROKE = P.frame_width_m, P.frame_length_m, P.stroke_m

# sec. 4.2 / sec. 5: frequency [Hz] -> (Stewart-rig roll amplitude [deg], measured damping)
THESIS_TESTS = {0.5: (6.0, 0.63), 1.0: (4.0, 0.48), 1.5: (2.0, 0.19), 2.0: (2.0, -0.06)}
# sec. 5: the thesis's own simulation, 80 ms -> 40 ms ("from 70% to 78%", "40% to 56%",
# "5% to 34%", and at 2 Hz an amplification turned into 13% damping; its 80 ms value at 2 Hz is
# not given, only its sign)
THESIS_SIM_80MS = {0.5: 0.70, 1.0: 0.40, 1.5: 0.05}
THESIS_SIM_40MS = {0.5: 0.78, 1.0: 0.56, 1.5: 0.34, 2.0: 0.13}
FREQS = tuple(THESIS_TESTS)


def still(t):
    return np.zeros((np.size(t), 6))


# --- geometry: sec. 3.2.4, eqs. 17-27 ---------------------------------------------------------
def _poses(n=200, seed=3):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.03, 0.03, n), np.radians(rng.uniform(-8, 8, n)),
                            np.radians(rng.uniform(-4, 4, n))])


def test_exact_forward_and_inverse_round_trip():
    """Eqs. 17-20 (eqs. 14-16 rebuilt as the sine form of eqs. 21-23, see cabin_geometry):
    the inverse of the forward map is the identity to round-off (1e-12)."""
    for z, th, ph in _poses():
        zi = geo.cylinder_positions(W, L, z, th, ph)
        back = [float(v) for v in geo.relative_pose(W, L, [float(v) for v in zi])]
        assert back == pytest.approx([z, th, ph], abs=1e-12)
        zi = [float(v) for v in zi]
        assert zi[0] - zi[1] + zi[2] - zi[3] == pytest.approx(0.0, abs=1e-15)  # a rigid frame cannot warp


def test_small_angle_agrees_with_exact_within_the_angle_error():
    """Eqs. 21-27 against 17-20 over the envelope: the position gap is (w/2)(theta - sin theta)
    + (l/2)(phi - sin phi), 1.1 mm at the 11 deg / 6 deg limits; the small-angle inverse (eqs.
    25-27) misreads an exact pose by the relative error 1 - sin(x)/x, 0.6 % at 11 deg."""
    for th_deg, ph_deg in [(11.0, 0.0), (0.0, 6.0), (7.0, 4.0), (-11.0, 0.0), (3.0, -6.0)]:
        th, ph = math.radians(th_deg), math.radians(ph_deg)
        exact = np.array([float(v) for v in geo.cylinder_positions(W, L, 0.0, th, ph)])
        small = np.array([float(v) for v in geo.cylinder_positions(W, L, 0.0, th, ph, exact=False)])
        bound = W / 2 * abs(th - math.sin(th)) + L / 2 * abs(ph - math.sin(ph))
        assert np.abs(exact - small).max() <= bound + 1e-15
        assert np.abs(exact - small).max() < 1.2e-3
        _, th_s, ph_s = (float(v) for v in geo.relative_pose(W, L, list(exact), exact=False))
        assert th_s == pytest.approx(math.sin(th), abs=1e-15) and ph_s == pytest.approx(math.sin(ph), abs=1e-15)
    assert 1.0 - math.sin(math.radians(11)) / math.radians(11) < 0.0062


def test_roll_and_pitch_limits_11_and_6_deg():
    """Sec. 3.2.4: "Maximum roll angle of 11 degrees and maximum pitch angle of 6 degrees" within
    the 0.2 m stroke (sec. 2.3).  The default w, l are derived from them, so the limits come back
    exactly (1e-9 deg); the small-angle forms give stroke/w = 10.93 deg and 5.99 deg.  At the
    limit one side is at each end stop (margin 0); 0.1 deg further is outside."""
    assert math.degrees(float(geo.max_roll_rad(W, STROKE))) == pytest.approx(11.0, abs=1e-9)
    assert math.degrees(float(geo.max_pitch_rad(L, STROKE))) == pytest.approx(6.0, abs=1e-9)
    assert math.degrees(float(geo.max_roll_rad(W, STROKE, exact=False))) == pytest.approx(10.93, abs=0.01)
    th = float(geo.max_roll_rad(W, STROKE))
    assert float(geo.stroke_margin_m(W, L, STROKE, 0.0, th, 0.0)) == pytest.approx(0.0, abs=1e-12)
    assert float(geo.stroke_margin_m(W, L, STROKE, 0.0, th + math.radians(0.1), 0.0)) < 0
    assert float(geo.stroke_margin_m(W, L, STROKE, 0.0, 0.0, math.radians(6.1))) < 0
    assert float(geo.stroke_margin_m(W, L, STROKE, 0.0, math.radians(5.9), 0.0)) > 0


def test_cylinder_jacobian_is_the_derivative_of_the_positions():
    """J = d z_i / d(z, theta, phi) (used for velocities and, transposed, for forces) against
    central differences (step 1e-6, error ~1e-12)."""
    z, th, ph = 0.01, 0.1, -0.05
    jac = np.array(geo.cylinder_jacobian(W, L, th, ph))
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        up = np.array([float(v) for v in geo.cylinder_positions(W, L, *(np.array([z, th, ph]) + e))])
        dn = np.array([float(v) for v in geo.cylinder_positions(W, L, *(np.array([z, th, ph]) - e))])
        assert (up - dn) / (2 * h) == pytest.approx(jac[:, k], abs=1e-8)


# --- parameters -------------------------------------------------------------------------------
def test_parameter_errors_name_field_value_and_range():
    with pytest.raises(ValueError, match=r"CabinParams.bore_m = -0.08 is outside the allowed range \[0.01, 0.3\]"):
        CabinParams(bore_m=-0.08)
    with pytest.raises(ValueError, match=r"CabinParams.rod_m = 0.09 must be smaller than bore_m = 0.08"):
        CabinParams(rod_m=0.09)
    with pytest.raises(ValueError, match=r"low_flow_deadband_m3_s = .* must be below low_flow_threshold_m3_s"):
        CabinParams(low_flow_deadband_m3_s=3.0 * LPM)
    with pytest.raises(ValueError, match=r"command_delay_s = 0.0805 must be a whole number of step_s = 0.001 steps"):
        sim.simulate(P.with_values(command_delay_s=0.0805), GAINS, still, 0.1)
    with pytest.raises(ValueError, match=r"pade order must be an integer >= 1, got 0"):
        hyd.pade_realization(0.08, 0)
    with pytest.raises(ValueError, match=r"valve must be 3 or 4"):
        cabin.single_cylinder_rig_valve(2)


def test_vector_round_trip_and_symbolic_equals_numeric():
    assert CabinParams.from_vector(P.to_list()) == P
    assert ctl.RSTGains.from_vector(GAINS.to_list()) == GAINS
    rng = np.random.default_rng(0)
    z = np.array(cabin.rest_state(P)).ravel() + rng.normal(0, 1, cabin.N_STATES) * np.r_[
        [0.01, 0.02, 0.02, 0.05, 0.1, 0.1], [200.0] * 4, [1e-4] * 4]
    u = rng.normal(0, 1, cabin.N_INPUTS) * np.r_[[5e-4] * 4, [0.01, 0.05, 0.02, 0.05, 0.2, 0.1]]
    numeric = np.array(cabin.dynamics(P, ca.DM(z), ca.DM(u))).ravel()
    symbolic = np.array(cabin.dynamics_function()(z, u, P.to_list())).ravel()
    assert symbolic == pytest.approx(numeric, rel=1e-12, abs=1e-12)


# --- valve, friction and delay: secs. 3.2.3, 4.1 and 5 ---------------------------------------
VALVES = {  # name -> (CabinParams fields, extend (k, tau), retract (k, tau))
    "rig eqs. 10-11": ({}, (1.1, 0.09), (0.9, 0.08)),
    "valve 4 eqs. 28-29": (cabin.single_cylinder_rig_valve(4), (1.15, 0.05), (1.0, 0.25)),
}


@pytest.mark.parametrize("name", list(VALVES))
def test_open_loop_step_delay_gain_and_time_constant(name):
    """Sec. 3.2.3: no motion for 80 ms after the command, then the first-order lags of eqs. 12-13
    (four-cylinder rig) or 28-29 (single-cylinder rig, valve 4; eq. 28's lost denominator read
    from sec. 4.1.1's "50 ms").  A 30 L/min step to all four valves (pure heave): velocity 0 at
    79 ms; 63.2 % of k Q / A one time constant after the delay and 98.2 % after four.  Tolerance
    0.02: the delivered flow meets both to 1e-9, the piston departs from it through the oil
    column (about 240 rad/s, ~1 ms of lag) and the breakaway (the oil spring, loaded to the
    0.8 kN static friction, releases the 0.4 kN Stribeck drop: +1.3 % with the 50 ms valve)."""
    fields, ext, ret = VALVES[name]
    p = P.with_values(leakage_drift_m_s=0.0, **fields)
    q = 30.0 * LPM
    for sign, (k, tau), area in [(1.0, ext, p.piston_area_m2), (-1.0, ret, p.annulus_area_m2)]:
        run = sim.simulate(p, GAINS.scaled(0.0), still, 0.08 + 4 * tau,
                           command=lambda t, s=sign: s * q * np.ones((np.size(t), 4)))
        v = run.cylinder_velocity_m_s[:, 0] / (sign * k * q / area)
        flow = run.states[:, 10] / (sign * k * q)
        at_tau = round((0.08 + tau) / 1e-3)
        assert v[79] == pytest.approx(0.0, abs=1e-9)
        assert flow[at_tau] == pytest.approx(1.0 - math.exp(-1.0), abs=1e-9)
        assert v[at_tau] == pytest.approx(1.0 - math.exp(-1.0), abs=0.02)
        assert v[-1] == pytest.approx(1.0 - math.exp(-4.0), abs=0.02)


def test_low_flow_inaccuracy_below_2_5_l_min():
    """Sec. 4.1.2: accuracy suffers below about 2.5 L/min.  Model: dead band 1 L/min, a ramp to the
    identity at 2.5 L/min.  Exact checks; the smooth form is within its width (0.2 L/min) x ln 2
    of the exact one."""
    g = lambda q, w=0.0: float(hyd.low_flow_map(P, q * LPM, w * LPM)) / LPM
    assert g(0.84) == 0.0  # fig. 20a's command: no flow on average
    assert 0.0 < g(2.04) < 2.04  # fig. 20b's: some, too little
    assert g(2.5) == pytest.approx(2.5, abs=1e-12) and g(10.0) == pytest.approx(10.0, abs=1e-12)
    assert g(-2.04) == -g(2.04)
    for q in np.linspace(-6, 6, 61):
        assert abs(g(q, 0.2) - g(q)) < 0.2 * math.log(2) * 2.5 / 1.5 + 1e-12


def test_leakage_drift_15_mm_in_55_s():
    """Sec. 5: closed valves, pump on: "each cylinder moves approximately 15 mm in 55 seconds".
    11 s simulated (a fifth), 3.0 mm expected; +-0.05 mm for the start-up (the oil spring has to
    build the breakaway friction first)."""
    run = sim.simulate(P, GAINS.scaled(0.0), still, 11.0)
    assert run.cylinder_position_m[-1] * 1e3 == pytest.approx([3.0] * 4, abs=0.05)
    held = sim.simulate(P, GAINS, still, 11.0)  # the integral action holds the rig
    assert np.abs(held.cylinder_position_m).max() < 2e-3


def test_stribeck_friction_eq_31():
    """Eq. 31 as read: sigma v + sign(v) (F_c0 + F_s0 exp(-|v| / c_s)), per direction, F_s0 extend
    twice retract (sec. 4.1.3).  Values by hand; the smooth form (5 mm/s) approaches the exact
    one away from zero velocity (exp(-2 v / w) relative gap)."""
    f = lambda v, w=0.0: float(hyd.stribeck_friction_n(P, v, w))
    assert f(0.0) == 0.0
    assert f(1e-9) == pytest.approx(400.0 + 400.0, abs=1e-3)
    assert f(-1e-9) == pytest.approx(-(400.0 + 200.0), abs=1e-3)
    assert f(0.15) == pytest.approx(5000 * 0.15 + 400 + 400 * math.exp(-0.15 / 0.02), rel=1e-12)
    assert abs(f(0.15)) < 2000 and abs(f(-0.15)) < 2000  # inside fig. 21's axes
    assert f(0.05, 5e-3) == pytest.approx(f(0.05), rel=1e-7)


def test_pade_all_pass_and_phase():
    """The [n/n] Pade approximant of exp(-s tau) is all-pass (|H| = 1 to round-off) and its phase
    error at w tau = 1 (2 Hz at 80 ms) is below 1e-4 rad for n = 3 (the [3/3] error is
    ~(w tau)^7 / 100800)."""
    a, b, c, d = (np.array(m) for m in hyd.pade_realization(0.08, 3))
    for w in [1.0, 5.0, 12.5, 100.0]:
        h = (c @ np.linalg.solve(1j * w * np.eye(3) - a, b)).item() + d.item()
        assert abs(h) == pytest.approx(1.0, abs=1e-12)
        if w * 0.08 <= 1.0:
            assert abs(np.angle(h * np.exp(1j * w * 0.08))) < 1e-4


# --- linearisation -------------------------------------------------------------------------------
def test_linearization_is_the_exact_jacobian():
    """A, B of linearization_function against central differences of the same dynamics (branch
    1, linear smoothing) at rest, relative error 1e-6.  Coulomb and static friction are switched
    off for the differences (their sign jumps at zero velocity); a second check shows they have
    no slope in the Jacobian, which keeps the viscous term only, as on a moving cylinder."""
    no_stick = {f"friction_{d}_{k}_n": 0.0 for d in ("extend", "retract") for k in ("coulomb", "static")}
    p_num = P.with_values(**no_stick)
    z, u, pv = ca.SX.sym("z", cabin.N_STATES), ca.SX.sym("u", cabin.N_INPUTS), ca.SX.sym("p", cabin.N_PARAMS)
    p = cabin.large_signal(CabinParams.from_vector(pv))
    f = ca.Function("f", [z, u, pv], [cabin.dynamics(p, z, u, cabin.LINEAR, 1.0)])
    a, b = (np.array(m) for m in cabin.linearization_function()(p_num.to_list(), 1.0))
    a_full, b_full = (np.array(m) for m in cabin.linearization_function()(P.to_list(), 1.0))
    assert a_full == pytest.approx(a, rel=1e-12) and b_full == pytest.approx(b, rel=1e-12)
    x0, u0 = np.array(cabin.rest_state(P)).ravel(), np.zeros(cabin.N_INPUTS)
    for x_or_u, base, scale, jac in [(0, x0, np.r_[[1e-3] * 6, [10.0] * 4, [1e-5] * 4], a),
                                     (1, u0, np.r_[[1e-5] * 4, [1e-3] * 6], b)]:
        for k in range(base.size):
            e = np.zeros(base.size)
            e[k] = scale[k] * 1e-3
            args_up = [x0 + e, u0] if x_or_u == 0 else [x0, u0 + e]
            args_dn = [x0 - e, u0] if x_or_u == 0 else [x0, u0 - e]
            col = (np.array(f(*args_up, p_num.to_list())) - np.array(f(*args_dn, p_num.to_list()))).ravel()
            assert col / (2 * e[k]) == pytest.approx(jac[:, k], rel=1e-6, abs=1e-6 * np.abs(jac).max())


def test_roll_oil_column_mode_from_first_principles():
    """The roll eigenvalue of the rest Jacobian: |lambda| = sqrt(k_roll / J_roll) with
    k_roll = 4 (beta A_a^2 / V_a) (w/2)^2 (extend chambers at mid-stroke, eqs. 1-2 with constant
    volume) and J_roll = m (r_g^2 + h^2); gravity's m g h (9 kN m/rad against 21 MN m/rad)
    moves it by 0.02 %: 0.1 % tolerance.  The heave mode likewise, sqrt(4 k_a / m)."""
    a, _ = cabin.linearization_function()(P.to_list(), 1.0)
    lam = np.linalg.eigvals(np.array(a))
    oscillatory = np.abs(lam[np.abs(lam.imag) > 1.0])
    k_a = P.bulk_modulus_pa * P.piston_area_m2**2 / (P.line_volume_m3 + P.piston_area_m2 * STROKE / 2)
    w_roll = math.sqrt(4 * k_a * (W / 2) ** 2 / P.mass_matrix()[1])
    assert oscillatory.min() == pytest.approx(w_roll, rel=1e-3)  # the lowest mode is roll
    w_heave = math.sqrt(4 * k_a / P.cabin_mass_kg)
    assert np.min(np.abs(oscillatory - w_heave)) < 1e-3 * w_heave


def test_roll_block_is_exact_and_matches_the_full_loop():
    """Symmetry: the roll subspace is invariant under the closed-loop A (residual 0 to round-off),
    and the 9-state Leverrier response equals the full 33-state one (numpy solve) to 1e-8."""
    a, b = cabin_linear_ab(3)
    right = np.array(lin.roll_projection(3)[1])
    ar = np.array(lin.roll_block(ca.DM(a), ca.DM(b), 3)[0])
    assert np.abs(a @ right - right @ ar).max() <= 1e-9 * np.abs(a).max()
    # closed loop stable but for one conserved combination (integral state against the absolute
    # roll: the loop feeds back velocities only) besides the lower frame's roll itself
    lam = np.linalg.eigvals(ar)
    assert lam.real.max() < 1e-9 and np.sum(np.abs(lam) < 1e-9) == 2
    c = np.zeros(a.shape[0])
    c[4] = 1.0
    for f in FREQS:
        w = 2 * math.pi * f
        full = c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b[:, 1])
        re, im = lin.roll_transmissibility(P, GAINS, f, 3, 1.0)
        assert complex(float(re), float(im)) == pytest.approx(full, abs=1e-8)


def cabin_linear_ab(order, p=P, gains=GAINS, branch=1.0):
    a, b = lin.closed_loop_linearization_function(order)(p.to_list(), gains.to_list(), branch)
    return np.array(a), np.array(b)


# --- control: sec. 3.3 ------------------------------------------------------------------------
def test_pole_placement_through_the_whole_model():
    """RST pole placement on eqs. 12-13 with the pole at 2 / tau and integral rate 1 1/s: with the
    delay nearly gone (0.1 ms, Pade order 1) the closed-loop roll poles include the roots of
    s^2 + 2 a s + a w_i, a = 1 / tau: -21.7 and -0.51 1/s extend (tau = 90 ms), -24.5 and -0.51
    retract.  Tolerance 3 %: the oil column and the gravity moment are in the loop too."""
    p = P.with_values(command_delay_s=1e-4)
    for branch, tau in [(1.0, 0.09), (0.0, 0.08)]:
        a, b = cabin_linear_ab(1, p, ctl.pole_placement_gains(p), branch)
        ar = np.array(lin.roll_block(ca.DM(a), ca.DM(b), 1)[0])
        lam = np.linalg.eigvals(ar)
        aa = 1.0 / tau
        for root in (-aa - math.sqrt(aa * aa - aa), -aa + math.sqrt(aa * aa - aa)):
            assert np.min(np.abs(lam - root)) < 0.03 * abs(root)


def test_references_are_the_inverted_lower_rates_through_eqs_21_24():
    """Sec. 3.3 / fig. 16: lower rates times -1, mapped by eqs. 21-24."""
    r = np.array(ctl.reference_velocities(P, [0.0, 0.3, 0.0])).ravel()
    assert r == pytest.approx([-W / 2 * 0.3, -W / 2 * 0.3, W / 2 * 0.3, W / 2 * 0.3], rel=1e-12)
    r = np.array(ctl.reference_velocities(P, [0.1, 0.0, 0.2])).ravel()
    assert r == pytest.approx([-0.1 + L / 2 * 0.2, -0.1 - L / 2 * 0.2, -0.1 - L / 2 * 0.2, -0.1 + L / 2 * 0.2])


def test_direction_switch_zero_takes_extend():
    """Sec. 3.3: "If the sign is zero or positive, the extend direction controller values are used"."""
    u0, _ = ctl.velocity_control(GAINS, 0.0, -0.1, 0.0)
    assert float(u0) == pytest.approx(GAINS.extend_s0_m2 * 0.1, rel=1e-12)
    u1, _ = ctl.velocity_control(GAINS, -1e-6, -0.1, 0.0)
    assert float(u1) == pytest.approx(-GAINS.retract_t0_m2 * 1e-6 + GAINS.retract_s0_m2 * 0.1, rel=1e-12)


def test_damping_measure_on_known_signals():
    """Sec. 4.2: damping = the decrease of the peak-to-peak roll rate, upper against lower."""
    t = np.arange(0, 5, 1e-3)
    lower = 0.3 * np.cos(2 * math.pi * t)
    run = sim.CabinRun(t, None, None, 0.37 * 0.3 * np.cos(2 * math.pi * t - 0.4), lower, None, None, None, None, 1.0)
    assert ctl.roll_rate_damping(run) == pytest.approx(0.63, abs=1e-4)
    with pytest.raises(ValueError, match="periods = 9 .* is longer than the run"):
        ctl.roll_rate_damping(run, periods=9)


# --- sec. 4.2 and sec. 5: the damping trend ----------------------------------------------------
@pytest.fixture(scope="module")
def thesis_runs():
    """The thesis's four roll tests (sec. 4.2) with the 80 ms delay and with 40 ms (sec. 5)."""
    out = {}
    for delay in (0.08, 0.04):
        p = P.with_values(command_delay_s=delay)
        for f, (amp, _) in THESIS_TESTS.items():
            out[delay, f] = ctl.roll_rate_damping(sim.roll_test(p, GAINS, amp, f))
    return out


def test_damping_trend_falls_with_frequency_and_delay_matters(thesis_runs):
    """Secs. 4.2 and 5: damping falls with frequency; at 2 Hz and 80 ms the rig amplifies (-6 %
    measured); halving the delay helps at every frequency (sec. 5), most at high frequency."""
    for delay in (0.08, 0.04):
        d = [thesis_runs[delay, f] for f in FREQS]
        assert all(x > y for x, y in itertools.pairwise(d))
    assert thesis_runs[0.08, 2.0] < 0.0
    assert thesis_runs[0.04, 2.0] > 0.0  # "the rig managed to damp 13% of it"
    gains = [thesis_runs[0.04, f] - thesis_runs[0.08, f] for f in FREQS]
    assert all(g > 0 for g in gains) and gains[-1] > gains[0]


def test_damping_numbers_near_the_thesis_simulation(thesis_runs):
    """Sec. 5's simulated damping (80 ms: 70, 40, 5 %; 40 ms: 78, 56, 34, 13 %).  hyde gives
    72, 42, 8, -40 % and 79, 59, 38, 17 %.  Tolerance 8 points: the closed-loop pole, cylinder
    areas and cabin inertia are hyde's choices (the thesis gives none of them), and the
    thesis's own simulation and measurement differ by up to 11 points (63 vs 70 % at 0.5 Hz,
    19 vs 5 % at 1.5 Hz)."""
    for f, ref in THESIS_SIM_80MS.items():
        assert thesis_runs[0.08, f] == pytest.approx(ref, abs=0.08)
    for f, ref in THESIS_SIM_40MS.items():
        assert thesis_runs[0.04, f] == pytest.approx(ref, abs=0.08)


def test_damping_below_the_pure_delay_bound(thesis_runs):
    """REFERENCE.md: through a pure delay tau the residual |1 - k exp(-j w tau)| is at least
    sin(w tau), whatever the gain: damping <= 1 - sin(w tau) (75, 52, 31, 15 % at 80 ms).  The
    valve lag only adds to the phase, so the model must stay below, as the measurements do."""
    for (delay, f), d in thesis_runs.items():
        assert d < 1.0 - math.sin(2 * math.pi * f * delay)
        assert THESIS_TESTS[f][1] < 1.0 - math.sin(2 * math.pi * f * 0.08)


def test_linear_estimate_matches_the_simulation(thesis_runs):
    """The linear estimate (Pade order 3, extend/retract mean) against the exact-delay
    nonlinear simulation: within 6 points everywhere.  The gaps are 0.3-1.3 points but at 2 Hz
    and 80 ms (4.9 points), where the commands ask for up to 133 L/min against the 90 L/min
    limit the linear model does not have (1.7 points with the limit raised)."""
    for delay in (0.08, 0.04):
        p = P.with_values(command_delay_s=delay)
        est = np.array(lin.roll_damping_function(FREQS)(p.to_list(), GAINS.to_list())).ravel()
        for f, e in zip(FREQS, est):
            assert e == pytest.approx(thesis_runs[delay, f], abs=0.06)


def test_locked_cylinders_do_not_damp():
    """The thesis's reference (sec. 4.2): with no command the upper frame rolls with the lower one;
    only the oil column's compliance separates them (|D| < 1 %)."""
    run = sim.roll_test(P, GAINS.scaled(0.0), 4.0, 1.0, settle_s=1.5)
    assert abs(ctl.roll_rate_damping(run)) < 0.01


def test_step_size_and_smoothing_do_not_move_the_damping():
    """1 ms RK4 against 0.5 ms, and the optimiser's smoothing against the exact switches, at 1 Hz,
    80 ms: within 0.5 point (the step) and 1 point (smoothing)."""
    ref = ctl.roll_rate_damping(sim.roll_test(P, GAINS, 4.0, 1.0))
    fine = ctl.roll_rate_damping(sim.roll_test(P, GAINS, 4.0, 1.0, step_s=5e-4))
    smooth = ctl.roll_rate_damping(sim.roll_test(P, GAINS, 4.0, 1.0, smoothing=cabin.SMOOTH))
    assert fine == pytest.approx(ref, abs=0.005)
    assert smooth == pytest.approx(ref, abs=0.01)


def test_linear_damping_is_differentiable_in_params_and_gains():
    """The optimiser's constraint: exact derivatives of the damping at 1 Hz with respect to the
    delay and to a gain agree with central differences (rel. 1e-5), and a longer delay damps less."""
    fun = lin.roll_damping_function((1.0,))
    pv, gv = ca.MX.sym("p", cabin.N_PARAMS), ca.MX.sym("g", ctl.N_GAINS)
    jac = ca.Function("dj", [pv, gv], [ca.jacobian(fun(pv, gv), ca.vertcat(pv, gv))])
    grad = np.array(jac(P.to_list(), GAINS.to_list())).ravel()
    k_delay = P.names().index("command_delay_s")
    h = 1e-4 * 0.08  # relative 1e-4: the Leverrier evaluation carries ~1e-11 of round-off
    up = float(fun(P.with_values(command_delay_s=0.08 + h).to_list(), GAINS.to_list()))
    dn = float(fun(P.with_values(command_delay_s=0.08 - h).to_list(), GAINS.to_list()))
    assert grad[k_delay] == pytest.approx((up - dn) / (2 * h), rel=1e-5)
    assert grad[k_delay] < 0
    k_gain = cabin.N_PARAMS + ctl.RSTGains.names().index("extend_s0_m2")
    h = 1e-4 * GAINS.extend_s0_m2
    g_up = GAINS.with_values(extend_s0_m2=GAINS.extend_s0_m2 + h)
    g_dn = GAINS.with_values(extend_s0_m2=GAINS.extend_s0_m2 - h)
    fd = (float(fun(P.to_list(), g_up.to_list())) - float(fun(P.to_list(), g_dn.to_list()))) / (2 * h)
    assert grad[k_gain] == pytest.approx(fd, rel=1e-5)


# --- delay compensators (thesis sec. 6: "use predictors") --------------------------------------
FF = ctl.DelayCompensator(ctl.FEEDFORWARD, prediction_horizon_s=0.05, prediction_filter_s=0.015)
SMITH = ctl.DelayCompensator(ctl.SMITH, model_delay_s=0.08)


def test_compensator_kind_is_checked():
    with pytest.raises(ValueError, match=r"compensator = 'kalman' is not allowed; choose one of: none, smith, feedforward"):
        ctl.DelayCompensator("kalman")


def test_feedforward_predictor_is_the_lead_it_claims():
    """F(s) = 1 + tau_p s / (T_f s + 1) at 1 Hz: the function the loops use (predicted_rates),
    fed the filter's steady state 1 / (1 + j w T_f), gives the closed form of F(j w) to 1e-9."""
    w, tau_p, t_f = 2 * math.pi, FF.prediction_horizon_s, FF.prediction_filter_s
    expected = 1 + tau_p * 1j * w / (t_f * 1j * w + 1)
    # the steady state of dw_f/dt = (w - w_f) / T_f for input e^{j w t}: w_f = 1 / (1 + j w T_f)
    filtered = 1 / (1 + 1j * w * t_f)
    rate = np.array([1.0, 1.0, 1.0])
    pred, _ = ctl.predicted_rates(FF, ca.DM(rate), ca.DM(rate * filtered.real))
    pred_im, _ = ctl.predicted_rates(FF, ca.DM(np.zeros(3)), ca.DM(rate * filtered.imag))
    got = float(pred[1]) + 1j * float(pred_im[1])
    assert got == pytest.approx(expected, abs=1e-9)
    assert FF.noise_gain == pytest.approx(1 + 0.05 / 0.015)


def test_smith_with_zero_model_delay_is_the_plain_loop():
    """y + y_model - y_model(t - 0) = y: a Smith predictor whose model has no delay must give the
    thesis's loop exactly (to round-off, 1e-9 of damping) in the simulation."""
    plain = ctl.roll_rate_damping(sim.roll_test(P, GAINS, 4.0, 1.0, settle_s=2.0))
    smith0 = ctl.roll_rate_damping(sim.roll_test(P, GAINS, 4.0, 1.0, settle_s=2.0,
                                                 compensator=SMITH.with_values(model_delay_s=0.0)))
    assert smith0 == pytest.approx(plain, abs=1e-9)


@pytest.fixture(scope="module")
def compensated_runs():
    out = {}
    for comp in (FF, SMITH):
        for f, (amp, _) in THESIS_TESTS.items():
            if f in (0.5, 1.0):
                out[comp.kind, f] = ctl.roll_rate_damping(sim.roll_test(P, GAINS, amp, f, compensator=comp))
    return out


def test_feedforward_beats_the_pure_delay_bound_and_smith_does_not(compensated_runs):
    """REFERENCE.md: feedback through the 80 ms delay cannot damp beyond 1 - sin(w tau) (75 %,
    52 % at 0.5, 1 Hz); predicting the disturbance can.  On the thesis's rig and loops hyde
    measures 86.6 / 67.0 % with the 50 ms predictor; the Smith predictor takes the delay out of
    the loop, not out of the disturbance path, and stays below the bound (60.6 / 25.0 %: its
    faster loop, tuned without it, loses damping).  The 3-point margin asserted is well inside
    the measured gaps (11-15 points)."""
    for f in (0.5, 1.0):
        bound = 1.0 - math.sin(2 * math.pi * f * 0.08)
        assert compensated_runs[ctl.FEEDFORWARD, f] > bound + 0.03
        assert compensated_runs[ctl.SMITH, f] < bound
        assert compensated_runs[ctl.FEEDFORWARD, f] > compensated_runs[ctl.SMITH, f]


def test_compensated_linear_estimate_matches_the_simulation(compensated_runs):
    """The optimiser's linear model with each compensator (Pade 3, branch mean) against the
    exact-delay simulation at 0.5 and 1 Hz on the thesis's 80 mm bore (friction reversal
    ringing small, cabin_linear.friction_ringing_loss): within 3 points (measured gaps 0.05-0.9
    points)."""
    for comp in (FF, SMITH):
        fn = lin.roll_design_function((0.5, 1.0), (1.0,), 3, comp.kind)
        est = np.array(fn(P.to_list(), GAINS.to_list(), comp.to_list())[0]).ravel()
        for f, e in zip((0.5, 1.0), est):
            assert e == pytest.approx(compensated_runs[comp.kind, f], abs=0.03)
