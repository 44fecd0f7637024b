"""Tests of the flexible-joint robot simulator models against the MSc thesis.

Source of every number: seeds/001_7f3e0f2b8837aec4.txt ("A hydraulic flexible joint robot
simulator"), cited by equation, table or section.  The text is extracted from a PDF and some
equations are garbled; where a test relies on a reading, the comment says which.  Each test
states its tolerance and where it comes from.
"""
import casadi as ca
import control
import numpy as np
import pytest

from design.control.flexjoint_controllers import (
    FeedforwardGain, InverseCompensator, PIController, ProportionalController, identified_plant_coefficients,
    loop_coefficients,
)
from design.linear import tf_at_jw
from design.systems import flexjoint, flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams, PulsePair
from design.systems.flexjoint_sim import SMOOTH, SimulatorParams, Smoothing

TABLE_2_1 = FlexJointParams()
SIM = SimulatorParams()
K_CON = 0.0435  # eq. 3.13


def _floats(coeffs):
    return [float(c) for c in coeffs]


def _response(num, den, omega):
    re, im = tf_at_jw(_floats(num), _floats(den), np.asarray(omega, dtype=float))
    return re + 1j * im


# --- chapter 2: function generator ------------------------------------------------------------
def test_table_2_1_natural_frequency_and_damping():
    """Under eq. 2.15: omega_n = sqrt(4000) = 63.25 rad/s "= 10.00 Hz" and zeta = 0.10.
    63.25 rad/s is 10.07 Hz: the thesis's 10.00 Hz holds to its 2 significant figures only
    (tolerance 0.1 Hz); omega_n to the 4 figures printed (0.005 rad/s); zeta to the 4 figures
    of D = 31.63 (5e-4)."""
    assert TABLE_2_1.natural_frequency_rad_s == pytest.approx(63.25, abs=0.005)
    assert TABLE_2_1.natural_frequency_hz == pytest.approx(10.00, abs=0.1)
    assert TABLE_2_1.damping_ratio == pytest.approx(0.10, abs=5e-4)


def test_eq_2_14_transfer_function_from_jacobian():
    """Eq. 2.14: 400 (0.00316 s + 1) / (s^2 + 12.65 s + 4000), from the exact Jacobian of
    dynamics().  Tolerance 1e-3 relative: the thesis prints 3-4 significant figures
    (400 x 0.00316 = 1.264 against D/(IJ) = 1.2652)."""
    num, den = flexjoint.acceleration_coefficients(TABLE_2_1)
    assert _floats(num) == pytest.approx([400 * 0.00316, 400.0], rel=1e-3)
    assert _floats(den) == pytest.approx([1.0, 12.65, 4000.0], rel=1e-3)


@pytest.mark.parametrize("f_hz", [5.0, 10.0, 15.0])
@pytest.mark.parametrize("zeta", [0.05, 0.1, 0.2])
def test_from_frequency_round_trip(f_hz, zeta):
    """from_frequency inverts eq. 2.14's definitions over the thesis's range (sec. 1.3: 5-15 Hz,
    damping up to about 0.1; the brief's 0.05-0.2).  Round-off only: 1e-12."""
    p = FlexJointParams.from_frequency(f_hz, zeta)
    assert p.natural_frequency_hz == pytest.approx(f_hz, rel=1e-12)
    assert p.damping_ratio == pytest.approx(zeta, rel=1e-12)


def test_eqs_2_24_to_2_26_partial_fractions():
    """a1 = 300, a2 = -300, a3 = 0 for a 3000 N m step (after eq. 2.26).  Round-off: 1e-9."""
    a1, a2, a3 = flexjoint.step_partial_fractions(TABLE_2_1, 3000.0)
    assert a1 == pytest.approx(300.0, abs=1e-9)
    assert a2 == pytest.approx(-300.0, abs=1e-9)
    assert a3 == pytest.approx(0.0, abs=1e-9)


def test_eq_2_20_poles():
    """Eq. 2.20: s = -6.325 +- j 62.9285.  The model gives -6.326 (12.652/2, from D = 31.63);
    tolerance 2e-3 on the real part, 1e-3 on the imaginary part (the thesis's 12.65/2)."""
    upper, lower = flexjoint.poles(TABLE_2_1)
    assert upper.real == pytest.approx(-6.325, abs=2e-3)
    assert upper.imag == pytest.approx(62.9285, abs=1e-3)
    assert lower == upper.conjugate()


def _eq_2_29_as_printed(t):
    """Eq. 2.29 with the thesis's numbers, read as f(t) u(t) - f(t - 0.003) u(t - 0.003)."""
    def f(tt):
        return np.where(tt >= 0, 300 - 300 * np.exp(-6.325 * tt) * (np.cos(62.9285 * tt) - 0.1 * np.sin(62.9285 * tt)), 0.0)
    return f(t) - f(t - 0.003)


def test_closed_form_matches_eq_2_29_as_printed():
    """hyde's closed form against eq. 2.29 with its rounded numbers (sigma/omega_d = 0.1005
    printed as 0.1, 6.326 as 6.325).  Tolerance 1e-3 of the peak: what those roundings allow."""
    t = np.linspace(0.0, 1.0, 20001)
    ours = flexjoint.pulse_acceleration(TABLE_2_1, t)
    assert np.max(np.abs(ours - _eq_2_29_as_printed(t))) < 1e-3 * np.max(np.abs(ours))
    assert np.max(ours) > 40.0  # a real pulse response, not two zeros (peak 50 rad/s^2)


def _cvodes_pulse(p: FlexJointParams, t_out, torque=3000.0, width=0.003):
    """Integrate flexjoint.dynamics with cvodes: torque over [0, width), then free."""
    z, u = ca.SX.sym("z", flexjoint.N_STATES), ca.SX.sym("u")
    dae = {"x": z, "p": u, "ode": flexjoint.dynamics(p, z, u)}
    opts = {"abstol": 1e-12, "reltol": 1e-10}
    z1 = ca.integrator("pulse", "cvodes", dae, 0.0, width, opts)(x0=np.zeros(4), p=torque)["xf"]
    free = ca.integrator("free", "cvodes", dae, width, list(t_out), opts)(x0=z1, p=0.0)["xf"]
    zs = np.array(free)
    return np.array([float(flexjoint.link_acceleration(p, zs[:, k])) for k in range(zs.shape[1])])


@pytest.mark.parametrize("f_hz, zeta", [(None, None), (5.0, 0.05), (15.0, 0.2)])
def test_closed_form_matches_cvodes_simulation(f_hz, zeta):
    """Sec. 2.2: "the two solutions ... yield the same results".  The pulse simulated through
    hyde's own dynamics() by cvodes (tolerances 1e-10) against the closed form of eq. 2.29;
    agreement 1e-6 of the peak (integrator tolerance, with margin)."""
    p = TABLE_2_1 if f_hz is None else FlexJointParams.from_frequency(f_hz, zeta)
    t = np.linspace(0.004, 1.0, 997)
    ours = flexjoint.pulse_acceleration(p, t)
    assert np.max(np.abs(_cvodes_pulse(p, t) - ours)) < 1e-6 * np.max(np.abs(ours))


def test_thesis_solver_rk4_1ms_reproduces_pulse_train():
    """Sec. 2.2 / Table 4.4: fixed-step Runge-Kutta (ode4) at 1 ms.  The tracking simulator's
    generator, integrated that way, against the closed form of the whole pulse train (+3000 N m
    at 0 s, -3000 N m at 1.5 s, 3 s period); 1e-3 of the peak (RK4 at omega h = 0.063)."""
    res = flexjoint_tracking.simulate_tracking(TABLE_2_1, SIM, FeedforwardGain(), t_end_s=3.5)
    exact = PulsePair().acceleration(TABLE_2_1, res["t"])
    assert np.max(np.abs(res["reference_accel_rad_s2"] - exact)) < 1e-3 * np.max(np.abs(exact))
    assert np.min(exact[res["t"] > 1.5]) < -40.0  # the negative pulse is there


def test_generator_parameter_errors_name_field():
    with pytest.raises(ValueError, match=r"FlexJointParams\.joint_stiffness_nm_rad = -1.0 .*\(0, inf\]"):
        FlexJointParams(joint_stiffness_nm_rad=-1.0)


# --- chapters 3-4: hydraulic simulator --------------------------------------------------------
def test_eq_3_9_servo_amplifier():
    """Eq. 3.9: R = 2000 ohm, L = 9.7 H -> K_a = 0.0005 A/V, tau_a = 0.00485 s.  Round-off: 1e-12."""
    assert SIM.amplifier_gain_a_v == pytest.approx(0.0005, rel=1e-12)
    assert SIM.amplifier_time_constant_s == pytest.approx(0.00485, rel=1e-12)


def test_eq_3_13_conversion_gain_and_sec_5_4_volts():
    """Eq. 3.13: K_con = 0.1 x 0.435 = 0.0435 V/(rad/s^2); sec. 5.4.1-5.4.3 quote 1 V = 23.0,
    0.5 V = 11.5 and 0.1 V = 2.3 rad/s^2 (3 figures: 0.05 rad/s^2)."""
    assert SIM.conversion_gain_v_s2_rad == pytest.approx(K_CON, rel=1e-12)
    for volts, rad_s2 in ((1.0, 23.0), (0.5, 11.5), (0.1, 2.3)):
        assert volts / SIM.conversion_gain_v_s2_rad == pytest.approx(rad_s2, abs=0.05)


def test_table_4_1_valve_gain():
    """Table 4.1: 207 bar at the rated 10 mA -> K_v = 20.7 bar/mA = 2.07e9 Pa/A.  Round-off."""
    assert SIM.valve_gain_pa_a == pytest.approx(207e5 / 10e-3, rel=1e-12)


def test_sec_3_3_1_defaults_reproduce_identified_model():
    """Sec. 3.3.1: K_OL = 0.025 s and tau_o = 0.064 s, from K_OL = K_a K_e K_v K_1 K_con and
    tau_o = I_L / beta (eqs. 3.12-3.14).  The defaults are rounded to 5 figures: 1e-4."""
    assert SIM.open_loop_gain_s == pytest.approx(0.025, rel=1e-4)
    assert SIM.open_loop_time_constant_s == pytest.approx(0.064, rel=1e-4)
    q = SimulatorParams.from_identified(0.4 / 15.71, 1.0 / 15.71)  # sec. 5.4.3's model
    assert q.open_loop_gain_s == pytest.approx(0.4 / 15.71, rel=1e-12)
    assert q.open_loop_time_constant_s == pytest.approx(1.0 / 15.71, rel=1e-12)
    with pytest.raises(ValueError, match="open_loop_gain_s"):
        SimulatorParams.from_identified(1.0, 0.064)  # needs less damping than the valve droop


def test_eq_3_12_reduction_holds_below_2_hz():
    """Eq. 3.12: with omega_nv >> 1/tau_1 and tau_1 >> tau_a the chain reduces to
    K_OL s / (tau_o s + 1).  The full linearisation (K_con x link acceleration) agrees within
    0.05 dB up to 2 Hz; the phase it drops is the amplifier and valve lag, under 3 deg at 1 Hz."""
    f = np.geomspace(0.1, 2.0, 30)
    w = 2 * np.pi * f
    num, den = flexjoint_sim.transfer_coefficients(SIM, "link")
    ratio = K_CON * _response(num, den, w) / (0.025 * 1j * w / (0.064 * 1j * w + 1))
    assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) < 0.05
    assert np.max(np.abs(np.degrees(np.angle(ratio[f <= 1.0])))) < 3.0


def test_eq_4_1_accelerometer_and_compensator():
    """Eq. 4.1: accelerometer G_ac = s/(s + 7.85); sec. 4.9: compensator (s + 7.85)/(s + 5), so
    measured/true = s/(s + 5).  All outputs on one state set (shared denominator).  1e-6: the
    Leverrier coefficients span ten decades, and at 0.1 Hz their round-off shows at 5e-9."""
    states = [1, 2, 3, 4, 5, 6]
    link, den = flexjoint_sim.transfer_coefficients(SIM, "link", states=states)
    raw, _ = flexjoint_sim.transfer_coefficients(SIM, "raw", states=states)
    comp, _ = flexjoint_sim.transfer_coefficients(SIM, "compensated", states=states)
    s = 1j * 2 * np.pi * np.geomspace(0.1, 100.0, 25)
    true_v = K_CON * _response(link, den, s.imag)
    assert _response(raw, den, s.imag) / true_v == pytest.approx(s / (s + 7.85), rel=1e-6)
    assert _response(comp, den, s.imag) / true_v == pytest.approx(s / (s + 5.0), rel=1e-6)


def _valve_chain(loaded: bool):
    """Load pressure / v_e: P_L = p_v - R_q D_m omega (loaded), or p_v alone (ports blocked)."""
    a, b, _, _ = (np.array(m) for m in flexjoint_sim.linearization(SIM))
    c = np.zeros(flexjoint_sim.N_STATES)
    c[3] = 1.0
    if loaded:
        c[1] = -SIM.valve_droop_pa_s_m3 * SIM.motor_displacement_m3_rad
    keep = [1, 2, 3, 4]
    sys = control.ss(a[np.ix_(keep, keep)], b[keep], c[keep][None, :], 0.0)
    return lambda f_hz: np.array([complex(sys(2j * np.pi * f)) for f in np.atleast_1d(f_hz)])


def test_sec_5_2_valve_bandwidth_and_order():
    """Sec. 5.2: servovalve pressure response "about 40 Hz" on the load (Fig. 5.2), -60 dB/decade
    (third order, Fig. 5.1).  hyde's chain (eqs. 3.9 and 3.1) is -3 dB, relative to 5 Hz, at
    43-45 Hz: tolerance 15 % (the thesis reads the bandwidth off a straight-line sketch).
    Slope between 300 and 1000 Hz: -60 dB/decade within 1 dB/decade."""
    for loaded in (False, True):
        h = _valve_chain(loaded)
        f = np.linspace(5.0, 100.0, 1901)
        mag = 20 * np.log10(np.abs(h(f)) / np.abs(h(5.0)))
        f_3db = f[np.argmax(mag < -3.0)]
        assert f_3db == pytest.approx(40.0, rel=0.15)
        slope = 20 * np.log10(np.abs(h(1000.0)) / np.abs(h(300.0))) / np.log10(1000.0 / 300.0)
        assert slope == pytest.approx(-60.0, abs=1.0)


def test_linearization_is_the_jacobian_of_dynamics():
    """The A, B of linearization() against central differences of the nonlinear dynamics()
    around rest (steps 1e-6 of each state's scale): relative 1e-6."""
    a, b, _, _ = (np.array(m) for m in flexjoint_sim.linearization(SIM))
    fn = flexjoint_sim.dynamics_function()
    scale = np.array([1.0, 1.0, 1e-3, 1e6, 4e8, 1.0, 1.0, 1.0])
    for k in range(flexjoint_sim.N_STATES):
        dz = np.zeros(flexjoint_sim.N_STATES)
        dz[k] = 1e-6 * scale[k]
        col = (np.array(fn(dz, 0.0, SIM.to_list())[0]) - np.array(fn(-dz, 0.0, SIM.to_list())[0])).ravel() / (2 * dz[k])
        assert col == pytest.approx(a[:, k], rel=1e-6, abs=1e-9 * np.max(np.abs(a[:, k])))
    du = 1e-6
    col = (np.array(fn(np.zeros(flexjoint_sim.N_STATES), du, SIM.to_list())[0]) - np.array(fn(np.zeros(flexjoint_sim.N_STATES), -du, SIM.to_list())[0])).ravel() / (2 * du)
    assert col == pytest.approx(b[:, 0], rel=1e-6)


def test_supply_and_command_limits():
    """Sec. 4.2: the load pressure is limited at the supply, 86.25 bar; Table 4.4: +-10 V D/A.
    At p_v = P_s with the coil at its rated 10 mA the valve has nothing left to push (zero second
    derivative); a 20 V command drives the coil like 10 V.  Exact limits: round-off."""
    fn = flexjoint_sim.dynamics_function()
    z = np.zeros(flexjoint_sim.N_STATES)
    z[2], z[3] = 10e-3, SIM.supply_pressure_pa
    assert float(fn(z, 0.0, SIM.to_list())[0][4]) == pytest.approx(0.0, abs=1e-6)
    assert float(fn(np.zeros(flexjoint_sim.N_STATES), 20.0, SIM.to_list())[0][2]) == pytest.approx(10.0 / 9.7, rel=1e-12)


def test_motor_dead_zone():
    """Motor dead zone (sec. 5.4.5, [13]): no torque inside the band, shifted outside; the
    smooth version is within its width of the exact one; the linearisation leaves it out."""
    band = 1.31e5
    p = SIM.with_values(motor_dead_band_pa=band)
    z = np.zeros(flexjoint_sim.N_STATES)
    for p_l, torque in ((1.0e5, 0.0), (-1.0e5, 0.0), (2.0e5, SIM.motor_displacement_m3_rad * (2.0e5 - band))):
        z[3] = p_l
        assert float(flexjoint_sim.signals(p, z)["motor_torque_nm"]) == pytest.approx(torque, abs=1e-12)
        smooth = float(flexjoint_sim.signals(p, z, SMOOTH)["motor_torque_nm"])
        assert smooth == pytest.approx(torque, abs=SIM.motor_displacement_m3_rad * SMOOTH.dead_band_pa)
    for m_with, m_without in zip(flexjoint_sim.linearization(p), flexjoint_sim.linearization(SIM)):
        assert np.array(m_with) == pytest.approx(np.array(m_without), rel=1e-12)


def test_table_4_2_stall_torque_line():
    """Table 4.2's stall torques lie on T = k dP - T0 (k = 11.34e-6 m^3/rad, T0 = 1.49 N m,
    the 1.3 bar breakaway the dead-band docstring suggests); the middle point within 0.05 N m."""
    dp = np.array([6.90, 34.5, 69.0]) * 1e5
    torque = np.array([6.330, 37.63, 76.73])
    k = (torque[2] - torque[0]) / (dp[2] - dp[0])
    t0 = k * dp[0] - torque[0]
    assert k * dp[1] - t0 == pytest.approx(torque[1], abs=0.05)
    assert t0 / k == pytest.approx(1.31e5, rel=0.01)


def test_symbolic_coefficients_evaluate_to_numbers():
    """The transfer-function route works on CasADi symbols (for the optimiser's constraints):
    the symbolic tracking response, evaluated at the defaults, equals the numeric one (1e-9)."""
    pv = ca.SX.sym("sim", flexjoint_sim.N_PARAMS)
    kp = ca.SX.sym("kp")
    num, den = flexjoint_tracking.tracking_coefficients(SimulatorParams.from_vector(pv), ProportionalController(kp))
    omega = flexjoint_tracking.band_grid_rad_s(n=5)
    amp, lag = flexjoint_tracking.tracking_error(num, den, omega)
    fn = ca.Function("tracking", [pv, kp], [ca.vertcat(*amp), ca.vertcat(*lag)])
    amp_s, lag_s = fn(SIM.to_list(), 2.0)
    num0, den0 = flexjoint_tracking.tracking_coefficients(SIM, ProportionalController(2.0))
    amp0, lag0 = flexjoint_tracking.tracking_error(num0, den0, omega)
    assert np.array(amp_s).ravel() == pytest.approx(amp0, rel=1e-9)
    assert np.array(lag_s).ravel() == pytest.approx(lag0, rel=1e-9)


def test_symbolic_energy_measure_and_resonance_grid():
    """relative_error_energy with symbolic joint and compensator parameters (an optimiser's
    variables) equals the numeric value at the same point (1e-9); the resonance grid spans
    omega_n (1 +- 3 zeta)."""
    gv = ca.SX.sym("gen", flexjoint.N_PARAMS)
    k = ca.SX.sym("k_ol")
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    omega = np.geomspace(1e-2, 2 * np.pi * 300.0, 400)
    num, den = flexjoint_tracking.tracking_coefficients(SIM, InverseCompensator(k, 0.064))
    e_sym = flexjoint_tracking.relative_error_energy(num, den, FlexJointParams.from_vector(gv), omega)
    e_num = flexjoint_tracking.relative_error_energy(
        *flexjoint_tracking.tracking_coefficients(SIM, InverseCompensator(0.03, 0.064)), gen, omega)
    assert float(ca.Function("energy", [gv, k], [e_sym])(gen.to_list(), 0.03)) == pytest.approx(e_num, rel=1e-9)
    grid = flexjoint_tracking.resonance_grid_rad_s(gen, n=5)
    assert grid[[0, -1]] == pytest.approx([gen.natural_frequency_rad_s * 0.7, gen.natural_frequency_rad_s * 1.3])


def test_simulator_parameter_errors_name_field():
    with pytest.raises(ValueError, match=r"SimulatorParams\.valve_damping_ratio = -0.1 .*\(0, 5\]"):
        SimulatorParams(valve_damping_ratio=-0.1)
    with pytest.raises(ValueError, match=r"motor_dead_band_pa = -1.0 .*\[0, inf\]"):
        SimulatorParams(motor_dead_band_pa=-1.0)


# --- sec. 3.3: controllers on the identified model (eq. 3.14) ----------------------------------
PLANT = identified_plant_coefficients()  # 0.025 s / (0.064 s + 1)


def test_eq_3_16_table_3_1_proportional():
    """Eq. 3.16 and Table 3.1: K_CL1 = K_p K_OL, tau_CL1 = tau_o + K_p K_OL; with K_p = 2
    (Fig. 3.11): 0.05 s and 0.114 s.  Exact algebra: 1e-12."""
    num, den = loop_coefficients(ProportionalController(2.0).law(), *PLANT)
    assert _floats(num) == pytest.approx([0.05, 0.0], abs=1e-12)
    assert _floats(den) == pytest.approx([0.114, 1.0], rel=1e-12)


def test_eq_3_18_proportional_integral():
    """Eq. 3.18: K_OL (K_p s + K_I) / ((K_p K_OL + tau_o) s + (K_I K_OL + 1)), K_p = 2, K_I = 10
    (Fig. 3.14).  hyde's loop carries a cancelling s; compared on a grid, round-off 1e-12."""
    num, den = loop_coefficients(PIController(2.0, 10.0).law(), *PLANT)
    w = np.geomspace(0.1, 1000.0, 50)
    s = 1j * w
    eq_3_18 = 0.025 * (2.0 * s + 10.0) / ((2.0 * 0.025 + 0.064) * s + (10.0 * 0.025 + 1.0))
    assert _response(num, den, w) == pytest.approx(eq_3_18, rel=1e-12)


def test_figs_3_10_and_3_13_claims():
    """Figs. 3.10/3.13 and text: P "increased the bandwidth ... but only marginally improved the
    magnitude ratio"; PI improves "the response at lower frequencies better than" P.  With the
    gains of Figs. 3.11/3.14: the lower corner drops from 15.6 to 8.8 rad/s, the 10 Hz magnitude
    rises by less than 1.5 dB, PI beats P at 1 Hz, and neither reaches 0 dB at 10 Hz."""
    w10, w1 = 2 * np.pi * 10.0, 2 * np.pi * 1.0
    open_loop = _response(*PLANT, [w1, w10])
    p_loop = _response(*loop_coefficients(ProportionalController(2.0).law(), *PLANT), [w1, w10])
    pi_loop = _response(*loop_coefficients(PIController(2.0, 10.0).law(), *PLANT), [w1, w10])
    assert 0.0 < 20 * np.log10(abs(p_loop[1] / open_loop[1])) < 1.5
    assert abs(pi_loop[0]) > abs(p_loop[0]) > abs(open_loop[0])
    assert abs(p_loop[1]) < 0.5 and abs(pi_loop[1]) < 0.5
    _, den = loop_coefficients(ProportionalController(2.0).law(), *PLANT)
    assert float(den[1] / den[0]) == pytest.approx(1 / 0.114, rel=1e-12)


def test_sec_3_3_2_inverse_compensator_is_exact_and_eps():
    """Sec. 3.3.2: with (tau_o s + 1)/(K_OL s) "the transfer function ... becomes 1".  Exact
    polynomial identity (1e-15).  With eps = 0.1/tau_o the DC gain is 10 times the high-
    frequency gain, the "not more than 10 times" of the text (1e-12)."""
    num, den = loop_coefficients(InverseCompensator().law(), *PLANT)
    assert _floats(num) == pytest.approx(_floats(den), abs=1e-15)
    c_num, c_den = InverseCompensator(pole_rad_s=0.1 / 0.064).coefficients()
    dc, hf = float(c_num[1] / c_den[1]), float(c_num[0] / c_den[0])
    assert dc / hf == pytest.approx(10.0, rel=1e-12)


def test_sec_3_3_2_corner_frequency():
    """Sec. 3.3.2: 1/tau_o is "2.5 Hz or 15.71 rad/s"; 1/0.064 = 15.625 rad/s: 1 %, the thesis's
    rounding of 2.49 Hz to 2.5 Hz."""
    assert 1.0 / SIM.open_loop_time_constant_s == pytest.approx(15.71, rel=0.01)


def test_sec_5_4_3_compensator_forms():
    """Sec. 5.4.3: the inverse of 0.4 s/(s + 15.71) is 2.50 + 39.28/s, the tuned (s + 15.71)/(0.8 s)
    is 1.25 + 19.64/s (printed to two decimals: half a unit, 0.005, plus round-off; 15.71/0.4 is
    39.275).  0.4/15.71 = 0.0255 and 1/15.71 = 0.0637 are the
    chapter-3 K_OL and tau_o within 2 % and 1 %; 20 log10 0.4 is sec. 5.4.1's -8 dB (0.05 dB)."""
    ideal, tuned = InverseCompensator.of_model().law(), InverseCompensator.tuned().law()
    assert (ideal.direct_gain, ideal.integral_gain_1_s) == pytest.approx((2.50, 39.28), abs=0.005 + 1e-9)
    assert (tuned.direct_gain, tuned.integral_gain_1_s) == pytest.approx((1.25, 19.64), abs=0.005 + 1e-9)
    model = InverseCompensator.of_model()
    assert model.gain_s == pytest.approx(0.025, rel=0.02)
    assert model.time_constant_s == pytest.approx(0.064, rel=0.01)
    assert 20 * np.log10(0.4) == pytest.approx(-8.0, abs=0.05)


# --- tracking measure -------------------------------------------------------------------------
@pytest.mark.parametrize("controller", [ProportionalController(2.0), PIController(2.0, 10.0),
                                        InverseCompensator.tuned(), FeedforwardGain()],
                         ids=["P", "PI", "tuned", "none"])
def test_time_law_matches_transfer_function(controller):
    """The time-domain laws in the nonlinear RK4 simulation against python-control's simulation of
    tracking_coefficients() (no limit reached, dead zone off): the same system, so only RK4 at
    1 ms and input interpolation differ; 0.5 % of the peak (0.1 % seen)."""
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    res = flexjoint_tracking.simulate_tracking(gen, SIM, controller)
    num, den = flexjoint_tracking.tracking_coefficients(SIM, controller)
    lin = control.forced_response(control.tf(_floats(num), _floats(den)), res["t"], res["reference_v"]).outputs
    assert np.max(np.abs(lin - res["output_v"])) < 5e-3 * np.max(np.abs(res["output_v"]))


@pytest.mark.parametrize("controller", [FeedforwardGain(), InverseCompensator.of_model()], ids=["none", "inverse"])
def test_relative_error_energy_is_parseval_of_simulation(controller):
    """relative_error_energy (frequency domain, what an optimiser can constrain) against the
    simulated error energy over the reference energy for the first pulse (0 to 1.5 s, where the
    10 Hz response has decayed to 1e-4).  5 % relative: trapezoid grid and RK4/ZOH."""
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    res = flexjoint_tracking.simulate_tracking(gen, SIM, controller, t_end_s=1.5)
    time_ratio = np.sum(res["error_v"] ** 2) / np.sum(res["reference_v"] ** 2)
    num, den = flexjoint_tracking.tracking_coefficients(SIM, controller)
    omega = np.geomspace(1e-3, 2 * np.pi * 500.0, 4000)
    assert flexjoint_tracking.relative_error_energy(num, den, gen, omega) == pytest.approx(time_ratio, rel=0.05)


def test_band_amplitude_and_phase():
    """Sec. 3.3.2: the pure inverse "worked properly in the frequency range of interest, 5 to 15
    Hz": hyde's amplitude error stays within 1 dB there, with the identified inverse of 0.4 s/
    (s + 15.71).  Without compensation the error is the -8 dB of sec. 5.4.1 (-8 to -10 dB
    here).  What the thesis does not discuss, the phase: the amplifier and valve leave 18 deg
    of lag at 10 Hz and 36 deg at 15 Hz (bounds +-5 deg around the model's values, so that a
    lost lag source fails the test: the amplifier alone is 17 deg at 10 Hz)."""
    omega = flexjoint_tracking.band_grid_rad_s()
    inverse = flexjoint_tracking.tracking_coefficients(SIM, InverseCompensator.of_model())
    amp, _ = flexjoint_tracking.tracking_error(*inverse, omega)
    assert np.max(np.abs(amp)) < 1.0
    _, (lag_10, lag_15) = flexjoint_tracking.tracking_error(*inverse, 2 * np.pi * np.array([10.0, 15.0]))
    assert 13.0 < lag_10 < 23.0
    assert 31.0 < lag_15 < 41.0
    amp0, _ = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(SIM, FeedforwardGain()), omega)
    assert np.all((amp0 < -8.0) & (amp0 > -10.0))


def test_sine_reference_steady_amplitude():
    """Sec. 5.4.3 sine tests (Figs. 5.13-5.14): a 1 V, 5 Hz sine through (s + 15.71)/(0.8 s).  The
    steady amplitude over the last second equals |T(j w)| of tracking_error within 2 %
    (ZOH at 1 ms plus a sampled peak)."""
    w = 2 * np.pi * 5.0
    res = flexjoint_tracking.simulate_tracking(TABLE_2_1, SIM, InverseCompensator.tuned(), t_end_s=4.0, signal=None,
                                               reference_v=lambda t: np.sin(w * t))
    amp_db, _ = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(SIM, InverseCompensator.tuned()), [w])
    late = res["t"] > 3.0
    assert np.max(np.abs(res["output_v"][late])) == pytest.approx(10 ** (amp_db[0] / 20), rel=0.02)


# Table 5.1: MSE [V^2] of the rig over 1.4-2.0 s, zeta = 0.1
TABLE_5_1 = {5: {"1": 0.162, "s+15.71": 0.240}, 10: {"1": 0.253, "s+15.71": 0.321}, 15: {"1": 0.238, "s+15.71": 0.276}}


@pytest.mark.parametrize("f_hz", [5, 10, 15])
def test_table_5_1_situation(f_hz):
    """Table 5.1, MSE over 1.4-2.0 s of the pulse-pair response at 5, 10, 15 Hz, zeta 0.1.

    The rig: compensation *raised* the MSE (0.162 -> 0.240 at 5 Hz); the thesis blames the motor's
    dead zone and over-compensation.  hyde's model (linear but for limits) predicts the opposite
    trend, which this test asserts: (s + 15.71)/(0.8 s) lowers the MSE, the full inverse of the
    identified model lowers it further; the uncompensated MSE is within a factor 2 of the rig's
    (same signal scale: 3000 N m pulses on Table 2.1's inertias, volts through K_con)."""
    gen = FlexJointParams.from_frequency(f_hz, 0.1)
    mse = {name: flexjoint_tracking.tracking_mse(gen, SIM, c) for name, c in
           (("1", FeedforwardGain()), ("s+15.71", InverseCompensator.tuned()), ("inverse", InverseCompensator.of_model()))}
    assert mse["inverse"] < mse["s+15.71"] < mse["1"]
    assert 0.5 < mse["1"] / TABLE_5_1[f_hz]["1"] < 2.0


def test_mse_window_error():
    with pytest.raises(ValueError, match="window"):
        flexjoint_tracking.mean_squared_error(np.linspace(0, 1, 11), np.zeros(11), window=(2.0, 3.0))


def test_smoothing_is_a_small_perturbation():
    """The optimiser's smoothed model (SMOOTH) against the exact one in the Table 5.1 case at
    10 Hz, no limit reached: MSE within 1 % (softplus offsets cancel at rest)."""
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    exact = flexjoint_tracking.tracking_mse(gen, SIM, InverseCompensator.tuned())
    smooth = flexjoint_tracking.tracking_mse(gen, SIM, InverseCompensator.tuned(), smoothing=SMOOTH)
    assert smooth == pytest.approx(exact, rel=0.01)
    assert Smoothing() == flexjoint_sim.EXACT
