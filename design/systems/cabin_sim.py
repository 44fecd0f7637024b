"""Closed-loop simulation of the cabin rig with the exact command delay (seeds/003).

Fixed-step, classical Runge-Kutta (RK4, design.integrate) on :func:`design.systems.cabin.dynamics`,
1 ms by default, with the controller run as a sampled-data law at the same step (zero-order hold on
its command, forward-Euler integral state).  The command delay is exact: each command goes into
a buffer and reaches the valves ``command_delay_s / step_s`` steps later, which must be an
integer.  Why fixed-step: a variable-step integrator cannot carry a delay buffer without
interpolation; the model's fastest mode (the heave oil column, about 240 rad/s, and the valve
lag) is well inside RK4's stability region at 1 ms (|lambda h| < 0.3), and the exact friction
and direction switches (``Smoothing`` widths 0) cost RK4 only a first-order local error on
the steps that straddle them (tests/design/test_cabin.py measures 1 ms against 0.5 ms).

One step is a CasADi Function; a run evaluates it with ``mapaccum`` in chunks of
``CHUNK_STEPS``, so a 10 s run costs a few tenths of a second.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from design.control import cabin_controllers as ctl
from design.integrate import held_input_step, step_samples_interpolant
from design.smooth import step
from design.systems import cabin
from design.systems import cabin_hydraulics as hyd
from design.systems.cabin import EXACT, N_PARAMS, N_STATES, CabinParams, Smoothing

CHUNK_STEPS = 1000
N_LOG = 2 + 4 * 4  # upper and lower roll rate; velocities, positions, references, commands


@dataclass(frozen=True)
class CabinRun:
    """A simulation's record, sampled at the start of every step (numbers only, SI units)."""

    t_s: np.ndarray
    states: np.ndarray  # (N, 14), cabin.STATE_NAMES
    lower: np.ndarray  # (N, 6): lower frame heave, roll, pitch and their rates
    upper_roll_rate_rad_s: np.ndarray
    lower_roll_rate_rad_s: np.ndarray
    cylinder_velocity_m_s: np.ndarray  # (N, 4)
    cylinder_position_m: np.ndarray  # (N, 4), from mid-stroke
    reference_m_s: np.ndarray  # (N, 4)
    command_m3_s: np.ndarray  # (N, 4), as sent (before the delay)
    frequency_hz: float | None = None


def roll_sine(amplitude_deg, frequency_hz, ramp_s=1.0):
    """Lower-frame roll theta_l = a s(t) sin(w t), the Stewart rig's test motion (sec. 4.2).

    s(t) is a raised-cosine ramp from 0 to 1 over ``ramp_s`` (so the rate starts at zero).
    Returns a function t [s] (array) -> (len(t), 6) lower pose and rates.
    """
    if frequency_hz <= 0:
        raise ValueError(f"frequency_hz must be positive, got {frequency_hz!r}")
    a, w = math.radians(amplitude_deg), 2.0 * math.pi * frequency_hz

    def motion(t):
        t = np.asarray(t, dtype=float)
        ramp = np.where(t < ramp_s, 0.5 * (1.0 - np.cos(np.pi * np.clip(t, 0.0, ramp_s) / ramp_s)), 1.0)
        d_ramp = np.where(t < ramp_s, 0.5 * np.pi / ramp_s * np.sin(np.pi * np.clip(t, 0.0, ramp_s) / ramp_s), 0.0)
        out = np.zeros((t.size, 6))
        out[:, 1] = a * ramp * np.sin(w * t)
        out[:, 4] = a * (d_ramp * np.sin(w * t) + ramp * w * np.cos(w * t))
        return out

    return motion


def delay_steps(delay_s, step_s) -> int:
    """Buffer length for an exact delay; the delay must be a whole number of steps."""
    n = round(delay_s / step_s)
    if abs(n * step_s - delay_s) > 1e-9 * max(1.0, delay_s):
        raise ValueError(f"command_delay_s = {delay_s!r} must be a whole number of step_s = {step_s!r} steps")
    return n


def compensator_state_size(kind: str, n_model_delay: int) -> int:
    """Controller states of a compensator in the sampled loop: 3 prediction filters
    ("feedforward"), or 4 model flows and a buffer of 4 x n_model_delay model velocities
    ("smith")."""
    ctl.check_compensator_kind(kind)
    return {ctl.NO_COMPENSATOR: 0, ctl.FEEDFORWARD: 3, ctl.SMITH: 4 + 4 * n_model_delay}[kind]


@cache
def step_function(n_delay: int, step_s: float, smoothing: Smoothing = EXACT, kind: str = ctl.NO_COMPENSATOR,
                  n_model_delay: int = 0) -> ca.Function:
    """One RK4 step of the closed loop: (x, lower samples, extra command, params, gains, mask,
    compensator) -> (x_next, log).  x = [plant (14), integral states (4), command buffer
    (4 n_delay), compensator states (:func:`compensator_state_size`)].

    The controller is sampled: its integral by forward Euler, the compensator's first-order
    filters and models exactly for a held input (``ctl.lag_step_factor``), the Smith model's
    delay by a buffer of ``n_model_delay`` steps."""
    n_comp = compensator_state_size(kind, n_model_delay)
    x = ca.SX.sym("x", N_STATES + 4 + 4 * n_delay + n_comp)
    lower = ca.SX.sym("lower", 6, 3)  # at t, t + h/2, t + h
    extra = ca.SX.sym("extra_command", 4)
    pv, gv, mask = ca.SX.sym("params", N_PARAMS), ca.SX.sym("gains", ctl.N_GAINS), ca.SX.sym("mask", 3)
    cv = ca.SX.sym("compensator", ctl.N_COMPENSATOR)
    p, gains = CabinParams.from_vector(pv), ctl.RSTGains.from_vector(gv)
    comp = ctl.DelayCompensator.from_vector(kind, cv)
    plant, integral = x[:N_STATES], x[N_STATES:N_STATES + 4]
    buffer = x[N_STATES + 4:N_STATES + 4 + 4 * n_delay]
    comp_state = x[N_STATES + 4 + 4 * n_delay:]
    h = step_s

    at_t = ca.vertcat(ca.DM.zeros(4), lower[:, 0])
    positions, measured, _ = cabin.cylinder_kinematics(p, plant, at_t)
    rates = mask * lower[3:6, 0]
    comp_next = comp_state
    if kind == ctl.FEEDFORWARD:
        predicted, d_filter = ctl.predicted_rates(comp, rates, comp_state[0:3])
        reference = ctl.reference_velocities(p, predicted)
        comp_next = comp_state + ctl.lag_step_factor(comp.prediction_filter_s, h) * d_filter
    else:
        reference = ctl.reference_velocities(p, rates)
    command, d_integral, model_next, model_now = [], [], [], []
    w_flow = smoothing.flow_m3_s
    for i in range(4):
        y_i = measured[i]
        if kind == ctl.SMITH:
            q_model = comp_state[i]
            v_model = ctl.smith_model(p, q_model, 0.0, w_flow)[0]
            v_delayed = comp_state[4 + i] if n_model_delay > 0 else v_model
            y_i = ctl.smith_measurement(y_i, v_model, v_delayed)
        u_i, du_i = ctl.velocity_control(gains, reference[i], y_i, integral[i], smoothing.velocity_m_s)
        if kind == ctl.SMITH:
            rate = ctl.smith_model(p, q_model, u_i, w_flow)[1]
            tau = hyd.directional(step(hyd.saturate_command(p, u_i, w_flow), w_flow), p.valve_extend_time_constant_s,
                                  p.valve_retract_time_constant_s)
            model_next.append(q_model + ctl.lag_step_factor(tau, h) * rate)
            model_now.append(v_model)
        command.append(u_i + extra[i])
        d_integral.append(du_i)
    if kind == ctl.SMITH:
        model_buffer = comp_state[4:]
        model_buffer_next = ca.vertcat(model_buffer[4:], *model_now) if n_model_delay > 0 else model_buffer
        comp_next = ca.vertcat(*model_next, model_buffer_next)
    command = ca.vertcat(*command)
    applied = buffer[0:4] if n_delay > 0 else command

    plant_next = _plant_step(step_s, smoothing)(plant, ca.vertcat(applied, ca.vec(lower)), pv)[0]
    buffer_next = ca.vertcat(buffer[4:], command) if n_delay > 0 else buffer
    x_next = ca.vertcat(plant_next, integral + h * ca.vertcat(*d_integral), buffer_next, comp_next)
    log = ca.vertcat(plant[4], lower[4, 0], measured, *positions, reference, command)
    return ca.Function("cabin_step", [x, lower, extra, pv, gv, mask, cv], [x_next, log])


@cache
def _plant_step(step_s: float, smoothing: Smoothing) -> ca.Function:
    """(plant, [applied command (4), lower samples at t, t + h/2, t + h (6 each)], params) -> plant
    after one RK4 step (design.integrate); the command is held, the lower frame's motion reaches
    the RK4 stages at their own times through its three samples."""
    z, held, pv = ca.SX.sym("plant", N_STATES), ca.SX.sym("held", 4 + 18), ca.SX.sym("params", N_PARAMS)
    t = ca.SX.sym("t")
    lower = step_samples_interpolant(held[4:10], held[10:16], held[16:22], t, step_s)
    zdot = cabin.dynamics(CabinParams.from_vector(pv), z, ca.vertcat(held[0:4], lower), smoothing)
    return held_input_step("cabin_plant", z, held, pv, zdot, dt_s=step_s, t=t)


@cache
def _chunk_function(n_delay: int, step_s: float, smoothing: Smoothing, kind: str = ctl.NO_COMPENSATOR,
                    n_model_delay: int = 0) -> ca.Function:
    return step_function(n_delay, step_s, smoothing, kind, n_model_delay).mapaccum("cabin_run", CHUNK_STEPS)


def simulate(p: CabinParams, gains: ctl.RSTGains, lower_motion, duration_s, *, step_s=1e-3, smoothing=EXACT,
             measured=(False, True, False), command=None, frequency_hz=None,
             compensator: ctl.DelayCompensator = ctl.NONE) -> CabinRun:
    """Run the closed loop from rest for ``duration_s``.

    Parameters
    ----------
    p, gains : rig and velocity-loop gains (``gains.scaled(0)`` locks the loop: open loop)
    lower_motion : t [s] (array) -> (len(t), 6) lower-frame pose and rates (e.g. :func:`roll_sine`)
    duration_s, step_s : run length and RK4 step [s]; the delay must be a whole number of steps
    smoothing : widths of the non-smooth physics (EXACT for verification)
    measured : which lower-frame rates (heave, roll, pitch) the reference uses; the thesis's
        IMU gave the roll rate only (sec. 4.2)
    command : optional t -> (len(t), 4) flow commands [m^3/s] added to the controller's
        (open-loop tests of the valves)
    frequency_hz : stored with the run for :func:`roll_rate_damping`
    compensator : a delay compensator (default none: the thesis's controller); a Smith
        predictor's model delay must be a whole number of steps too
    """
    if duration_s <= 0 or step_s <= 0:
        raise ValueError(f"duration_s and step_s must be positive, got {duration_s!r} and {step_s!r}")
    n_delay = delay_steps(p.command_delay_s, step_s)
    n_model = delay_steps(compensator.model_delay_s, step_s) if compensator.kind == ctl.SMITH else 0
    n = round(duration_s / step_s)
    t = np.arange(n) * step_s
    lower = np.stack([lower_motion(t), lower_motion(t + step_s / 2), lower_motion(t + step_s)], axis=1)  # (n, 3, 6)
    extra = np.zeros((n, 4)) if command is None else np.asarray(command(t), dtype=float)
    if extra.shape != (n, 4):
        raise ValueError(f"command(t) must return an array of shape ({n}, 4), got {extra.shape}")
    run = _chunk_function(n_delay, float(step_s), smoothing, compensator.kind, n_model)
    n_comp = compensator_state_size(compensator.kind, n_model)
    x = np.concatenate([np.array(cabin.rest_state(p)).ravel(), np.zeros(4 + 4 * n_delay + n_comp)])
    pv, gv, mask = p.to_list(), gains.to_list(), [float(m) for m in measured]
    cv = [float(c) for c in compensator.to_list()]
    states, logs = np.zeros((n, N_STATES)), np.zeros((n, N_LOG))
    for start in range(0, n, CHUNK_STEPS):
        stop = min(start + CHUNK_STEPS, n)
        pad = CHUNK_STEPS - (stop - start)
        chunk = np.concatenate([lower[start:stop], np.repeat(lower[stop - 1:stop], pad, axis=0)])
        ext = np.concatenate([extra[start:stop], np.zeros((pad, 4))])
        xs, log = run(x, _lower_columns(chunk), ext.T, pv, gv, mask, cv)
        xs, log = np.array(xs), np.array(log)
        states[start] = x[:N_STATES]
        states[start + 1:stop] = xs[:N_STATES, :stop - start - 1].T
        logs[start:stop] = log[:, :stop - start].T
        x = xs[:, stop - start - 1]
    return CabinRun(t, states, lower[:, 0, :], logs[:, 0], logs[:, 1], logs[:, 2:6], logs[:, 6:10], logs[:, 10:14],
                    logs[:, 14:18], frequency_hz)


def _lower_columns(chunk):
    """(steps, 3, 6) samples -> the (6, 3 steps) matrix mapaccum expects (6 x 3 per step)."""
    return chunk.transpose(2, 0, 1).reshape(6, 3 * chunk.shape[0])


def roll_test(p: CabinParams, gains: ctl.RSTGains, amplitude_deg, frequency_hz, *, settle_s=3.0, periods=2,
              step_s=1e-3, smoothing=EXACT, compensator: ctl.DelayCompensator = ctl.NONE) -> CabinRun:
    """The thesis's test (sec. 4.2): a roll sine on the lower frame, roll-rate reference only;
    ``settle_s`` of ramp and transient, then ``periods`` periods to measure on."""
    duration = settle_s + periods / frequency_hz
    return simulate(p, gains, roll_sine(amplitude_deg, frequency_hz), duration, step_s=step_s, smoothing=smoothing,
                    frequency_hz=frequency_hz, compensator=compensator)
