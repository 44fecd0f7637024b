"""How well the hydraulic simulator reproduces the function generator (seeds/001 sec. 1.3, 3.3, 5.4).

The reference is the generator's link acceleration alpha_d (chapter 2) in volts, K_con alpha_d
(eq. 3.13); the simulator's output is the compensated accelerometer signal alpha_vc (sec. 4.9)
or, for analysis, the true link acceleration in the same volts.  Two measures, one system:

* frequency domain, CasADi-friendly: T(s) = output / reference (:func:`tracking_coefficients`),
  its amplitude error 20 log10 |T| [dB] and phase lag -arg T [deg] on a grid
  (:func:`tracking_error`), and the generator-weighted relative error energy
  int |T - 1|^2 |A|^2 dw / int |A|^2 dw with A the generator's pulse response
  (:func:`relative_error_energy`; by Parseval the time-domain error energy over the
  reference's, for one pulse);
* time domain: the generator, the simulator and the controller integrated together by
  fixed-step RK4 (design.integrate, :func:`simulate_tracking`; the thesis's rig ran Simulink
  ode4 at 1 ms, Table 4.4) and the MSE of eq. 5.1 over a window (:func:`mean_squared_error`; Table 5.1 uses
  1.4-2.0 s, the response to the second, negative pulse at 1.5 s).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from design.control.flexjoint_controllers import FirstOrderLaw, loop_coefficients
from design.integrate import held_input_step
from design.linear import cabs2, tf_at_jw
from design.systems import flexjoint, flexjoint_sim
from design.systems.flexjoint import FlexJointParams, PulsePair, numeric_or_none
from design.systems.flexjoint_sim import EXACT, SimulatorParams, Smoothing

THESIS_SIGNAL = PulsePair()
"""+-3000 N m, 3 ms pulses at 0 and 1.5 s, period 3 s (sec. 2.2)."""
TABLE_5_1_WINDOW_S = (1.4, 2.0)
"""MSE window of Table 5.1."""
_ALL_SENSOR_STATES = [1, 2, 3, 4, 5, 6]


def band_grid_rad_s(f_low_hz: float = 5.0, f_high_hz: float = 15.0, n: int = 21) -> np.ndarray:
    """Log-spaced grid [rad/s] over the band of interest, 5-15 Hz by default (sec. 1.3, 6.1)."""
    return 2.0 * np.pi * np.geomspace(f_low_hz, f_high_hz, n)


def tracking_coefficients(sim: SimulatorParams, controller, output: str = "compensated"):
    """(num, den) of T(s) = output / K_con alpha_d, with ``controller`` driving the simulator.

    ``output`` "compensated" (what the rig measured) or "raw" [V/V]; "link" is the true link
    acceleration, scaled by K_con so that T = alpha / alpha_d.  Feedback controllers close
    the loop on the compensated signal (Figs. 3.9, 3.12, 4.7).  Numbers or CasADi symbols.
    """
    law = controller.law()
    k_con = sim.conversion_gain_v_s2_rad
    if not law.feedback:
        num, den = flexjoint_sim.transfer_coefficients(sim, output)
        measured = None
    else:
        measured, den = flexjoint_sim.transfer_coefficients(sim, "compensated")
        num, _ = flexjoint_sim.transfer_coefficients(sim, output, states=_ALL_SENSOR_STATES)
    if output == "link":
        num = [k_con * c for c in num]
    return loop_coefficients(law, num, den, measured)


def _all_numeric(coeffs) -> bool:
    return all(numeric_or_none(c) is not None for c in coeffs)


def tracking_error(num, den, omega_rad_s):
    """(amplitude error [dB], phase lag [deg]) of T = num/den at each frequency.

    Numbers give numpy arrays; CasADi symbols give lists of expressions (one per frequency).
    The lag is -atan2(Im T, Re T), in (-180, 180].
    """
    if _all_numeric(num) and _all_numeric(den):
        re, im = tf_at_jw([float(c) for c in num], [float(c) for c in den], np.asarray(omega_rad_s, dtype=float))
        return 10.0 * np.log10(re * re + im * im), -np.degrees(np.arctan2(im, re))
    amp, lag = [], []
    for w in np.asarray(omega_rad_s, dtype=float):
        re, im = tf_at_jw(num, den, float(w))
        amp.append(10.0 * ca.log10(re * re + im * im))
        lag.append(-ca.atan2(im, re) * 180.0 / np.pi)
    return amp, lag


def resonance_grid_rad_s(gen: FlexJointParams, n: int = 11, half_widths: float = 3.0) -> np.ndarray:
    """Linear grid [rad/s] over omega_n (1 +- half_widths zeta): the generator's resonance, whose
    half-power band is omega_n (1 +- zeta).  Numbers only (a grid is data, not a variable)."""
    w, zeta = float(gen.natural_frequency_rad_s), float(gen.damping_ratio)
    return np.linspace(w * max(1.0 - half_widths * zeta, 0.05), w * (1.0 + half_widths * zeta), n)


def reference_energy_spectrum(gen: FlexJointParams, omega_rad_s, signal: PulsePair = THESIS_SIGNAL):
    """|A(j w)|^2 of one generator pulse: |alpha_d / U|^2 |U0 2 sin(w h/2) / w|^2 [(rad/s)^2]."""
    num, den = flexjoint.acceleration_coefficients(gen)
    w = np.asarray(omega_rad_s, dtype=float)
    pulse2 = (signal.torque_nm * 2.0 * np.sin(w * signal.width_s / 2.0) / w) ** 2
    if _all_numeric(num) and _all_numeric(den):
        return cabs2(tf_at_jw([float(c) for c in num], [float(c) for c in den], w)) * pulse2
    return [cabs2(tf_at_jw(num, den, float(wk))) * pk for wk, pk in zip(w, pulse2)]


def relative_error_energy(num, den, gen: FlexJointParams, omega_rad_s, signal: PulsePair = THESIS_SIGNAL):
    """int |T - 1|^2 |A|^2 dw / int |A|^2 dw (trapezoid on ``omega_rad_s``).

    By Parseval, the energy of the tracking error over that of the reference for one pulse of
    ``signal``; a smooth scalar an optimiser can bound (T and the generator may be symbolic).
    The grid must cover the reference's spectrum: about 1e-3 rad/s (the pulse leaves the
    generator's link moving, so A(0) != 0) to a few hundred Hz.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    weight = reference_energy_spectrum(gen, w, signal)
    if _all_numeric(num) and _all_numeric(den) and not isinstance(weight, list):
        re, im = tf_at_jw([float(c) for c in num], [float(c) for c in den], w)
        err2 = (re - 1.0) ** 2 + im ** 2
        return float(np.trapezoid(err2 * weight, w) / np.trapezoid(weight, w))
    err2 = []
    for wk in w:
        re, im = tf_at_jw(num, den, float(wk))
        err2.append((re - 1.0) ** 2 + im ** 2)
    top, bottom = 0.0, 0.0
    for k in range(len(w) - 1):
        half_dw = 0.5 * (w[k + 1] - w[k])
        top = top + half_dw * (err2[k] * weight[k] + err2[k + 1] * weight[k + 1])
        bottom = bottom + half_dw * (weight[k] + weight[k + 1])
    return top / bottom


# --- time domain -----------------------------------------------------------------------------
N_X = flexjoint.N_STATES + flexjoint_sim.N_STATES + 1
MONITORED = ("reference_accel_rad_s2", "reference_v", "output_v", "raw_v", "link_accel_rad_s2", "command_v",
             "load_pressure_pa", "link_angle_rad")


def _closed_loop(gen: FlexJointParams, sim: SimulatorParams, law_vec, x, u, smoothing: Smoothing):
    """d/dt of [generator, simulator, controller] states and the monitored signals."""
    gz, sz, xc = x[0:flexjoint.N_STATES], x[flexjoint.N_STATES:N_X - 1], x[N_X - 1]
    alpha_d = flexjoint.link_acceleration(gen, gz)
    v_d = sim.conversion_gain_v_s2_rad * alpha_d + u[1]
    sig = flexjoint_sim.signals(sim, sz, smoothing)
    y = sig["accel_compensated_v"]
    law = FirstOrderLaw(law_vec[0], law_vec[1], law_vec[2])
    e = v_d - law_vec[3] * y
    v_e = law.output(xc, e)
    dx = ca.vertcat(flexjoint.dynamics(gen, gz, u[0]), flexjoint_sim.dynamics(sim, sz, v_e, smoothing),
                    law.state_derivative(xc, e))
    mon = ca.vertcat(alpha_d, v_d, y, sig["accel_raw_v"], sig["link_accel_rad_s2"], v_e,
                     sig["load_pressure_pa"], sz[0])
    return dx, mon


@lru_cache(maxsize=None)
def tracking_simulator(n_steps: int, dt_s: float, smoothing: Smoothing = EXACT) -> ca.Function:
    """(x0, U[2 x N], gen params, sim params, law vector) -> (X[N_X x N], monitored[8 x N]).

    Classical RK4 (design.integrate) with the inputs (torque, extra reference volts) held over
    each step; the monitored signals at each step's start.
    """
    x, u = ca.SX.sym("x", N_X), ca.SX.sym("u", 2)
    pg, ps = ca.SX.sym("gen", flexjoint.N_PARAMS), ca.SX.sym("sim", flexjoint_sim.N_PARAMS)
    lv = ca.SX.sym("law", 4)
    gen, sim = FlexJointParams.from_vector(pg), SimulatorParams.from_vector(ps)
    dx, mon = _closed_loop(gen, sim, lv, x, u, smoothing)
    p = ca.vertcat(pg, ps, lv)
    step = held_input_step("flexjoint_rk4", x, u, p, dx, mon, dt_s=dt_s)
    step = ca.Function("flexjoint_rk4", [x, u, pg, ps, lv], step(x, u, p))
    return step.mapaccum("flexjoint_tracking", n_steps)


def simulate_tracking(gen: FlexJointParams, sim: SimulatorParams, controller, t_end_s: float = 2.0,
                      dt_s: float = 1e-3, signal: PulsePair | None = THESIS_SIGNAL, reference_v=None,
                      smoothing: Smoothing = EXACT) -> dict:
    """Simulate generator -> controller -> simulator from rest; numpy arrays keyed by ``MONITORED``
    plus "t" [s] (sample k at t = k dt, before step k) and "error_v" = output - reference.

    ``signal`` drives the generator (None: no torque); ``reference_v(t)`` adds a reference in
    volts directly (e.g. the sine tests of sec. 5.4.3).  Pulse edges should fall on the grid
    (the defaults do: 3 ms pulses, 1 ms steps).
    """
    n = int(round(t_end_s / dt_s))
    t = np.arange(n) * dt_s
    mid = t + 0.5 * dt_s
    torque = np.zeros(n) if signal is None else signal.torque_at(mid)
    extra = np.zeros(n) if reference_v is None else np.asarray(reference_v(mid), dtype=float)
    fn = tracking_simulator(n, float(dt_s), smoothing)
    _, mon = fn(np.zeros(N_X), np.vstack([torque, extra]), gen.to_list(), sim.to_list(), controller.law().vector())
    mon = np.array(mon)
    out = {name: mon[i] for i, name in enumerate(MONITORED)}
    out["t"] = t
    out["error_v"] = out["output_v"] - out["reference_v"]
    return out


def mean_squared_error(t, error, window=TABLE_5_1_WINDOW_S) -> float:
    """Eq. 5.1, MSE = (1/n) sum e_i^2, over the samples with window[0] <= t < window[1]."""
    t, error = np.asarray(t), np.asarray(error)
    mask = (t >= window[0]) & (t < window[1])
    if not mask.any():
        raise ValueError(f"window = {window!r} holds no sample of t in [{t.min():g}, {t.max():g}] s")
    return float(np.mean(error[mask] ** 2))


def tracking_mse(gen: FlexJointParams, sim: SimulatorParams, controller, window=TABLE_5_1_WINDOW_S,
                 dt_s: float = 1e-3, signal: PulsePair = THESIS_SIGNAL, smoothing: Smoothing = EXACT) -> float:
    """MSE [V^2] of output - reference over ``window`` for the generator's pulse train (Table 5.1)."""
    res = simulate_tracking(gen, sim, controller, window[1], dt_s, signal, smoothing=smoothing)
    return mean_squared_error(res["t"], res["error_v"], window)
