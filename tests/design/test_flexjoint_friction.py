"""The vane motor's stiction (seeds/001 sec. 6.1: "dead-zone and quite possibly, the presence of
stiction, hysteresis or material damping in the rotary motor"): Dahl's friction in
design/systems/flexjoint_sim.py, one state q, torque F_c q.

Exact checks (no paper figure): off, it leaves the frictionless model exactly; its torque against
the angle is a hysteresis loop whose height is 2 F_c once the slip exceeds the presliding range, and
that grows with F_c; a bad value is refused in one line."""
import casadi as ca
import numpy as np
import pytest

from design.control.flexjoint_controllers import FeedforwardGain
from design.systems import flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from design.systems.flexjoint_sim import SimulatorParams
from design.systems.flexjoint_system import Requirements

SIM = SimulatorParams(motor_dead_band_pa=1.3e5)
Q = flexjoint_sim.STATE_NAMES.index("friction_state")


def test_no_friction_is_the_frictionless_model_exactly():
    """F_c = 0: the torque balance ignores the friction state, and the state stays at rest, whether
    F_c is a number or a symbol that is 0 at run time (the calibration's case)."""
    z = np.zeros(flexjoint_sim.N_STATES)
    z[1], z[3], z[Q] = 0.4, 3e5, 0.7
    accel = float(flexjoint_sim.signals(SIM, z)["link_accel_rad_s2"])
    z[Q] = 0.0
    assert float(flexjoint_sim.signals(SIM, z)["link_accel_rad_s2"]) == accel
    sym = ca.SX.sym("p", flexjoint_sim.N_PARAMS)
    zs = ca.SX.sym("z", flexjoint_sim.N_STATES)
    f = ca.Function("f", [zs, sym], [flexjoint_sim.dynamics(SimulatorParams.from_vector(sym), zs, 1.0)])
    numeric = ca.Function("g", [zs], [flexjoint_sim.dynamics(SIM, zs, 1.0)])
    z[Q] = 0.0
    assert np.array_equal(np.array(f(z, SIM.to_list())), np.array(numeric(z)))
    assert float(f(z, SIM.to_list())[Q]) == 0.0
    gen = FlexJointParams.from_frequency(5.0, 0.1)
    a = flexjoint_tracking.simulate_tracking(gen, SIM, FeedforwardGain(), 0.5)
    b = flexjoint_tracking.simulate_tracking(gen, SIM.with_values(motor_presliding_rad=3e-3), FeedforwardGain(), 0.5)
    assert np.array_equal(a["output_v"], b["output_v"])


def _loop(friction_nm: float, amplitude_rad: float, presliding_rad: float = 1e-3):
    """(angle, friction torque) over the last two of three cycles of a 5 Hz sinusoidal slip."""
    p = SIM.with_values(motor_friction_nm=friction_nm, motor_presliding_rad=presliding_rad)
    q, t = ca.SX.sym("q"), ca.SX.sym("t")
    w = 2 * np.pi * 5.0
    rate = ca.Function("r", [q, t], [flexjoint_sim.friction_rate(p, amplitude_rad * w * ca.cos(w * t), q)])
    dt, qk, out = 2e-5, 0.0, []
    for k in range(int(0.6 / dt)):  # RK4 at 20 us: the rate's stiffness |omega| / presliding is up to 0.6 / us
        tk = k * dt
        k1 = float(rate(qk, tk))
        k2 = float(rate(qk + 0.5 * dt * k1, tk + 0.5 * dt))
        k3 = float(rate(qk + 0.5 * dt * k2, tk + 0.5 * dt))
        k4 = float(rate(qk + dt * k3, tk + dt))
        qk += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append((amplitude_rad * np.sin(w * (tk + dt)), friction_nm * qk))
    return np.array(out[len(out) // 3:]).T


def _height_at_zero_angle(angle, torque):
    """The loop's height where the angle crosses zero: the torque going up minus going down."""
    crossings = np.where(np.diff(angle > 0.0))[0]
    up = [torque[i] for i in crossings if angle[i + 1] > angle[i]]
    down = [torque[i] for i in crossings if angle[i + 1] < angle[i]]
    return np.mean(up) - np.mean(down)


def test_the_friction_loop_is_2_fc_high_and_grows_with_fc():
    """A slip of 20 presliding ranges: the torque opposes the motion (positive while the angle
    rises), never exceeds F_c, and the loop is 2 F_c high at zero angle (Dahl: 2 F_c tanh(A / phi)
    closes to within 1e-6 of 2 F_c; measured within 1 % at the RK4 step); the height scales with F_c."""
    heights = []
    for fc in (2.0, 5.0):
        angle, torque = _loop(fc, 20e-3)
        assert np.max(np.abs(torque)) <= fc * (1 + 1e-9)
        heights.append(_height_at_zero_angle(angle, torque))
        assert heights[-1] == pytest.approx(2 * fc, rel=0.01)
    assert heights[1] / heights[0] == pytest.approx(2.5, rel=1e-6)


def test_below_the_presliding_range_the_vane_sticks_elastically():
    """A slip of a tenth of the presliding range: the torque follows the angle as a spring of
    stiffness F_c / presliding (within 10 %: the loop opens by the square of the slip), a loop much
    thinner than 2 F_c."""
    fc, phi = 5.0, 1e-3
    angle, torque = _loop(fc, 0.1 * phi, phi)
    slope = np.polyfit(angle, torque, 1)[0]
    assert slope == pytest.approx(fc / phi, rel=0.1)
    assert _height_at_zero_angle(angle, torque) < 0.2 * fc


@pytest.mark.parametrize("owner, field, value, message", [
    (SimulatorParams, "motor_friction_nm", -1.0, r"SimulatorParams.motor_friction_nm = -1.0 is outside the allowed range \[0, inf\]"),
    (SimulatorParams, "motor_presliding_rad", 0.0, r"SimulatorParams.motor_presliding_rad = 0.0 is outside the allowed range \(0, inf\]"),
    (Requirements, "motor_friction_nm", -2.0, r"motor_friction_nm.*-2"),
])
def test_a_bad_friction_is_refused_in_one_line(owner, field, value, message):
    with pytest.raises(ValueError, match=message) as err:
        owner(**{field: value})
    assert "\n" not in str(err.value)


def test_a_shortfall_no_reserve_can_make_up_ends_the_retries():
    """The calibrated stiction stops a 5 Hz joint: 4 dB of amplitude error against a 1 dB tolerance.
    Tightening the tolerance by 1.5x that shortfall would leave it negative (out of its range): the
    System asks for no retry (None) rather than raising; a small shortfall is still tightened."""
    from types import SimpleNamespace

    from design.contract.checks import Check
    from design.systems.flexjoint_system import SYSTEM

    case = SYSTEM.case()

    def certification(measured_db):
        check = Check("amplitude error at the joint resonances, nonlinear loop (dead zone)", measured_db, 1.0, "dB",
                      False, "5 Hz, zeta 0.05")
        return SimpleNamespace(static=[check], worst_checks=[], tallies=[])

    assert SYSTEM.reserved_case(case, certification(4.0)) is None
    tightened = SYSTEM.reserved_case(case, certification(1.2))
    assert tightened.requirements.amplitude_tolerance_db == pytest.approx(1.0 - 1.5 * 0.2)
