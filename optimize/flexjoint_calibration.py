"""The flexible-joint simulator's model fitted to the rig's tracking errors, seeds/001 Table 5.1 (hyde calibrate flexjoint).

The prediction is the MSE of eq. 5.1 over 1.4-2.0 s of the shared simulator (design/systems/
flexjoint_sim.py ``dynamics``, RK4 at the rig's 1 ms through a CasADi mapaccum, exact
derivatives; smoothed dead zone and friction) driven by the generator (zeta 0.1, 5/10/15 Hz) through each of
Table 5.1's compensators 1, (s + 4)/(0.8 s), (s + 8)/(0.8 s), (s + 15.71)/(0.8 s), the thesis
hardware ``design.systems.flexjoint_model.THESIS_HARDWARE``.  The generator and the open-loop compensator do
not depend on the fitted hardware, so their command is computed once and held over each step, as
the rig's D/A holds it; against flexjoint_tracking.tracking_mse (one RK4 loop, exact dead zone)
the two agree within 1 % (0.1251 / 0.1251, 0.3363 / 0.3362 V^2 at 5 / 15 Hz, dead band 1.3 bar).

Fitted, chosen by measuring how each candidate the thesis points to moves the sign of MSE(s +
15.71) - MSE(1), which Table 5.1 has at +0.078 / +0.068 / +0.038 V^2 at 5 / 10 / 15 Hz:

* the motor dead band (prior 1.3 +- 0.4 bar: Table 4.2's stall torques, sec. 5.4.5 "severe
  dead-zone"); 0-5 bar keeps the 5 Hz sign at -0.049 .. -0.035 V^2;
* the valve bandwidth omega_nv (prior 60 +- 10 Hz, sec. 5.2) and gain K_v (prior 207 +- 41 bar
  per 10 mA, Table 4.1): a slow valve (15 Hz) or a gain of 600 bar flips 10 and 15 Hz (25 Hz or
  400 bar: 15 Hz only) but never 5 Hz (-0.032 .. -0.061 V^2);
* the motor's stiction (sec. 6.1), Dahl's friction of flexjoint_sim: its Coulomb level F_c (0-40
  N m, no prior: the thesis gives none) and presliding slip (0.5-5 mrad).

Not fitted, measured the same way: the accelerometer corner (3-25 rad/s: 5 Hz sign -0.041 ..
-0.051), link inertia (0.5-6 kg m^2) and motor damping (5-80 N m s/rad), all negative at 5 Hz;
a transport delay on the command (10 ms: 15 Hz MSE 0.60 V^2 against the rig's 0.24; 40 ms turns
5 Hz positive, +0.035, but 10 Hz reaches 0.62-0.73 V^2); a backlash-type hysteresis (a play of
half-width 1-8 bar on the load pressure or on the valve's pressure, K_v 207-400 bar: 5 Hz sign
-0.036 .. -0.047 V^2); a constant noise floor (it fits to 0, its bound, once the friction is in);
the motor's drift of sec. 5.4.3 in three forms (a servovalve null offset of -3..3 bar, the vane's
cross-port leakage R_q C_l 0.25-3, a damping low for a held command), each negative at 5 Hz, and
no combination with the friction, dead band and gain positive at all three frequencies
(docs/calibration.md).

Result (5 parameters, 12 points, sigma 0.015 V^2 assumed; 6 starts, 2 min): dead band 1.36 bar,
omega_nv 50 Hz, K_v 182 bar (each within 1 prior sd), F_c 17.7 +- 17 N m, presliding 1.5 +- 5.5
mrad; chi^2 110 on 12 points + 3 priors - 5 parameters = 10 degrees of freedom (p = 5.8e-19; the
frictionless fit: 270 on 11), residuals up to 0.093 V^2 (6.2 sigma, 10 Hz uncompensated).  The
direction is still not the rig's: MSE(s + 15.71) - MSE(1) = -0.004 / -0.086 / -0.042 V^2.  The
friction lowers chi^2 by stopping the 5 Hz joint: its compensated accelerometer is uncorrelated
with the reference (r = -0.19; the frictionless model 0.88, peak speed 0.06 rad/s against 0.29),
and every 5 Hz row reads about the reference's own mean square; the rig's joint followed (sec.
5.4.4.1).

Why no friction can give the direction (:func:`equivalent_response`): read each frequency's four
rows as one complex response T at the generator's frequency, MSE = |T C(jw) - 1|^2 times the
reference's mean square in the window (0.203 / 0.415 / 0.621 V^2).  The rig's rows give T =
0.345 at -60 deg (5 Hz, all four rows within 0.005 V^2), 0.37 at -50.5 deg (10 Hz, within
0.031), 0.525 at -33.5 deg (15 Hz, within 0.019); the linearised model's T is 0.343 at +22 deg,
0.366 at -8 deg, 0.361 at -27 deg.  The gain agrees at 5 and 10 Hz; the rig LAGS the model by 82
deg at 5 Hz, 42 deg at 10 Hz and 7 deg at 15 Hz.  The compensator's integral part adds lag
(26.6 deg at 5 Hz), which helps a model that leads and hurts a rig that lags.  Downstream of the
valve's pressure everything (droop, vane, link, any friction) is passive, so the link
acceleration leads that pressure by 0 to 180 deg; friction only adds lead.  A backlash between
pressure and torque does lag, but a lag of 82 deg needs a play nearly as wide as the signal, which
leaves less than a tenth of the gain (describing function), where the rig kept the model's.  What else differs between the rows:
the integral part of (s + z)/(0.8 s) holds the command 0.20 / 0.39 / 0.77 V (z = 4 / 8 / 15.71)
above zero between the pulses (the generator's link keeps moving after the first), so the
compensated motor turns at up to 0.37 rad/s when the second pulse comes and the uncompensated one
is at rest; the 5 Hz rows' rise over "1" (0.007 / 0.031 / 0.078 V^2) grows about as z^2, like an
error in proportion to that drift (sec. 5.4.3 names "drifting in the motor due to leakage and
open-loop control").  Measured, it is not: a damping low for a held command doubles the
compensated motor's drift at the second pulse and moves the 5 Hz difference by less than 0.001
V^2; an offset that drifts the uncompensated motor too moves it by 0.006 at most (the slow drift
and the joint's response superpose); a leak only lowers the gain.  The rise is an error at the
generator's frequency, the lag above.
"""
from __future__ import annotations

from functools import lru_cache
from importlib import resources

import casadi as ca
import numpy as np

from design.control.flexjoint_controllers import FeedforwardGain, InverseCompensator
from design.integrate import held_input_step
from design.systems import flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from design.systems.flexjoint_sim import SMOOTH, SimulatorParams
from design.systems.flexjoint_model import THESIS_HARDWARE
from optimize.calibrate import FitParameter, Limits, read_measurements

NAME = "flexjoint"
COLUMNS = {"frequency": "Hz", "damping": "-", "compensator_zero": "1/s", "mse": "V^2", "sigma": "V^2"}
SHIPPED_DATA = "flexjoint_table_5_1.csv"
DT_S = 1e-3
"""The rig's Simulink step, ode4 at 1 ms (Table 4.4), and the simulation's."""
WINDOW_S = flexjoint_tracking.TABLE_5_1_WINDOW_S
PARAMETERS = (
    FitParameter("motor_dead_band_pa", "Pa", 0.0, 5.0e5, 1.3e5,
                 "motor dead band (half-width on the load pressure)", 1.3e5, 0.4e5),
    FitParameter("valve_natural_frequency_hz", "Hz", 10.0, 150.0, 60.0,
                 "valve bandwidth omega_nv of eq. 3.1", 60.0, 10.0),
    FitParameter("valve_rated_pressure_pa", "Pa", 50.0e5, 600.0e5, 207.0e5,
                 "valve gain K_v = rated pressure / 10 mA (Table 4.1)", 207.0e5, 41.0e5),
    FitParameter("motor_friction_nm", "N m", 0.0, 40.0, 5.0,
                 "motor stiction: Coulomb level F_c of the Dahl friction (sec. 6.1; no prior, the thesis gives none)"),
    FitParameter("motor_presliding_rad", "rad", 5e-4, 5e-3, 2e-3,
                 "motor stiction: the slip over which the friction builds up (F_c / sigma_0)"),
)
HESSIAN = "limited-memory"
"""Second derivatives through 12 x 2000 RK4 steps are costly: exact, 27 s a start with 2 of the
parameters; limited-memory, 13 s a start with 4, 15-20 s with the 5 of today (measured).
Gradients and the intervals' Jacobian stay exact."""
PROFILE = False
"""No profile-likelihood intervals (optimize.calibrate.profile_intervals): some 30 more fits of 15 s;
the Gauss-Newton intervals are reported, of a fit whose physics is missing."""


def shipped_data_path():
    """The thesis's Table 5.1, shipped with hyde (design/systems/data)."""
    return resources.files("design.systems.data").joinpath(SHIPPED_DATA)


LIMITS = {
    "frequency": Limits(1.0, 30.0, why="the generator's joints, sec. 1.3"),
    "damping": Limits(0.0, 1.0, low_open=True, high_open=True, why="the generator's damping ratio, underdamped"),
    "compensator_zero": Limits(0.0, why="0 = not compensated, else the zero z of (s + z)/(0.8 s)"),
    "mse": Limits(0.0, low_open=True, why="a mean squared error"),
    "sigma": Limits(0.0, low_open=True, why="the MSE's standard uncertainty"),
}
"""Each column's physical range (SI), checked row by row as the file is read."""


def load(path) -> dict:
    """The measurements of ``path``: generator frequency [Hz] and damping, the compensator's zero
    z of (s + z)/(0.8 s) [read as 1/s; 0 = not compensated], MSE and sigma [V^2], each within its
    LIMITS (DataError naming the file, the line and the column)."""
    return read_measurements(path, COLUMNS, LIMITS)


def controller(zero_1_s: float):
    """Table 5.1's compensator: 1 (FeedforwardGain) for zero 0, else (s + zero)/(0.8 s)."""
    return FeedforwardGain() if zero_1_s == 0.0 else InverseCompensator.tuned(float(zero_1_s))


def drive(frequency_hz: float, damping: float, zero_1_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(reference K_con alpha_d [V], command v_e [V]) at each 1 ms step over 0-2 s: the generator
    and the compensator, integrated by flexjoint_tracking's simulator (they do not depend on the
    simulator's hardware: the compensator is open loop).  The command is the step's mean (the
    average of its two ends), held over the step as the rig's D/A holds it."""
    gen = FlexJointParams.from_frequency(frequency_hz, damping)
    n = int(round(WINDOW_S[1] / DT_S))
    res = flexjoint_tracking.simulate_tracking(gen, THESIS_HARDWARE, controller(zero_1_s), (n + 1) * DT_S, DT_S)
    cmd = res["command_v"]
    return res["reference_v"][:n], 0.5 * (cmd[:n] + cmd[1:n + 1])


@lru_cache(maxsize=None)
def _simulator(n_steps: int) -> ca.Function:
    """(z0, [command; reference] 2 x N, sim params) -> compensated accelerometer minus
    the reference at each step's start [V], RK4 at DT_S, smoothed dead zone (SMOOTH)."""
    z, u = ca.SX.sym("z", flexjoint_sim.N_STATES), ca.SX.sym("u", 2)
    ps = ca.SX.sym("sim", flexjoint_sim.N_PARAMS)
    sim = SimulatorParams.from_vector(ps)
    dz = flexjoint_sim.dynamics(sim, z, u[0], SMOOTH)
    err = flexjoint_sim.signals(sim, z, SMOOTH)["accel_compensated_v"] - u[1]
    step = held_input_step("flexjoint_cal_rk4", z, u, ps, dz, err, dt_s=DT_S)
    return step.mapaccum("flexjoint_cal", n_steps)


def _simulator_params(theta: dict, base: SimulatorParams) -> SimulatorParams:
    """``base`` with the fitted fields of ``theta`` (numbers or symbols)."""
    bounds = {p.name: (p.lower, p.upper) for p in PARAMETERS}
    # Ipopt may end a hair outside a bound (its bound relaxation): numbers are put back inside
    return base.with_values(**{k: (min(max(v, bounds[k][0]), bounds[k][1]) if isinstance(v, (int, float))
                                   and k in bounds else v) for k, v in theta.items()})


def predictor(data: dict, base: SimulatorParams = THESIS_HARDWARE):
    """theta (name -> MX) -> the MSE [V^2] over Table 5.1's window of every measured case."""
    n = int(round(WINDOW_S[1] / DT_S))
    t = np.arange(n) * DT_S
    mask = ca.DM(((t >= WINDOW_S[0]) & (t < WINDOW_S[1])).astype(float) / np.count_nonzero(
        (t >= WINDOW_S[0]) & (t < WINDOW_S[1])))
    drives = [drive(f, z, c) for f, z, c in zip(data["frequency"], data["damping"], data["compensator_zero"])]
    fn = _simulator(n)

    def predict(theta):
        sim = _simulator_params(theta, base)
        out = []
        for ref, cmd in drives:
            u = ca.vertcat(ca.DM(cmd).T, ca.DM(ref).T)
            err = fn(ca.DM.zeros(flexjoint_sim.N_STATES), u, ca.vertcat(*sim.to_list()))[1]
            out.append(ca.mtimes(err ** 2, mask))
        return ca.vertcat(*out)

    return predict


def simulated(data: dict, values: dict, base: SimulatorParams = THESIS_HARDWARE) -> np.ndarray:
    """The cross-check: flexjoint_tracking.tracking_mse (generator, compensator and simulator in one
    RK4 loop, exact dead zone and friction) with the fitted fields of ``values``."""
    sim = _simulator_params(values, base)
    return np.array([flexjoint_tracking.tracking_mse(FlexJointParams.from_frequency(float(f), float(z)), sim,
                                                     controller(float(c)), WINDOW_S)
                     for f, z, c in zip(data["frequency"], data["damping"], data["compensator_zero"])])


def equivalent_response(data: dict, frequency_hz: float) -> tuple[float, float, float]:
    """(gain, phase [deg], worst residual [V^2]) of the one complex number T that, read as the
    response at ``frequency_hz`` and multiplied by each compensator's C(j w), best reproduces the
    measured MSEs of that frequency as |T C - 1|^2 times the reference's mean square in the
    window (a single-frequency reading of Table 5.1; grid search, 0.005 in gain, 0.5 deg)."""
    rows = np.isclose(data["frequency"], frequency_hz)
    ref, _ = drive(frequency_hz, float(data["damping"][rows][0]), 0.0)
    t = np.arange(ref.size) * DT_S
    power = float(np.mean(ref[(t >= WINDOW_S[0]) & (t < WINDOW_S[1])] ** 2))
    w = 2.0 * np.pi * frequency_hz
    comp = np.array([1.0 if z == 0.0 else (1j * w + z) / (0.8j * w) for z in data["compensator_zero"][rows]])
    gain, phase = np.meshgrid(np.arange(0.0, 2.0, 0.005), np.radians(np.arange(-180.0, 180.0, 0.5)), indexing="ij")
    t_jw = (gain * np.exp(1j * phase))[..., None]
    pred = np.abs(t_jw * comp - 1.0) ** 2 * power
    cost = np.sum(((pred - data["mse"][rows]) / data["sigma"][rows]) ** 2, axis=-1)
    i, j = np.unravel_index(np.argmin(cost), cost.shape)
    return float(gain[i, j]), float(np.degrees(phase[i, j])), float(np.max(np.abs(pred[i, j] - data["mse"][rows])))


def model_response(frequency_hz: float, sim: SimulatorParams = THESIS_HARDWARE) -> tuple[float, float]:
    """(gain, phase [deg]) of the linearised model's T(j w), not compensated (compensated accelerometer)."""
    amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, FeedforwardGain()),
                                                 [2.0 * np.pi * frequency_hz])
    return float(10.0 ** (amp[0] / 20.0)), float(-lag[0])


def labels(data: dict) -> list[str]:
    """One label per case: the frequency and the compensator ("1", or s+z for (s + z)/(0.8 s)), short for the figure."""
    return [f"{f:g} Hz " + ("1" if c == 0.0 else f"s+{c:g}") for f, c in zip(data["frequency"], data["compensator_zero"])]


def observations(data: dict):
    """(measured, sigma) the fit weighs: the MSE and its uncertainty [V^2]."""
    return data["mse"], data["sigma"]


DISPLAY = ("tracking MSE 1.4-2.0 s", "V^2", 1.0)


CONFIG_FILE = "calibrated_config.toml"


def config_toml(estimates: dict, calibration: dict) -> str:
    """The calibrated rig as a ``hyde optimize flexjoint --config`` file (hyde calibrate writes it as
    CONFIG_FILE): the fitted dead band and stiction become what the design must tolerate, [requirements]
    motor_dead_band_pa, motor_friction_nm and motor_presliding_rad (the nonlinear checks simulate
    them).  The fitted valve bandwidth and gain describe the thesis's valve, which the co-design
    replaces by its own: they are kept as comments, with where the fit came from."""
    told = {k: v for k, v in estimates.items() if k not in MOTOR}
    lines = ["# written by hyde calibrate flexjoint; read by hyde optimize flexjoint --config FILE",
             "# " + ", ".join(f"{k} = {v}" for k, v in calibration.items()),
             "# fitted, not used by the co-design (it sizes its own valve): "
             + ", ".join(f"{k} = {float(v)!r}" for k, v in told.items()),
             "[requirements]"] + [f"{k} = {float(estimates[k])!r}" for k in MOTOR if k in estimates]
    return "\n".join(lines) + "\n"


MOTOR = ("motor_dead_band_pa", "motor_friction_nm", "motor_presliding_rad")
"""The fitted motor's nonlinearities: Requirements of the flexible-joint System, read by its checks."""
