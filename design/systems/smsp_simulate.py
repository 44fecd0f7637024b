"""Closed-loop nonlinear simulation of the SMSP masts: the physics unsmoothed, variable step.

The plant is :func:`design.systems.smsp.dynamics` with ``EXACT`` smoothing (orifice law,
valve-land switch, spool saturation, gas law, compensator), the controller is
:mod:`design.control.cartesian`, the references are the sea-state record's own CasADi
expressions, differentiated exactly for the feedforward.  CVODES (BDF, variable step)
integrates the whole record in one call.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from design.control.cartesian import (
    WITH_FEEDFORWARD, CartesianGains, feedback_velocity_command, feedforward_velocity_command, lag_state_derivative,
)
from design.profiles.seastate import SeaStateProfile
from design.systems.smsp import (
    EXACT, N_STATES, STATE_NAMES, SMSPParams, dynamics, scheduled_commands, static_state, supply_pressure,
)


@dataclass
class Trace:
    """Sampled closed-loop response (SI units)."""

    t_s: np.ndarray
    heave_ref_m: np.ndarray
    heave_m: np.ndarray
    pitch_ref_rad: np.ndarray
    pitch_rad: np.ndarray
    mast_offset_m: np.ndarray  # (2, n) mast positions from mid stroke
    load_pressure_pa: np.ndarray  # (2, n)
    supply_pressure_pa: np.ndarray
    spool_command: np.ndarray  # (2, n) before saturation
    pump_flow_m3_s: np.ndarray
    accumulator_oil_m3: np.ndarray  # oil held by the accumulator; < 0: emptied, the supply line decompresses
    valve_supply_flow_m3_s: np.ndarray  # what the two valves draw from the supply, land leakage included

    @property
    def heave_error_m(self):
        """Heave tracking error, measured minus reference [m]."""
        return self.heave_m - self.heave_ref_m

    @property
    def pitch_error_rad(self):
        """Pitch tracking error, measured minus reference [rad]."""
        return self.pitch_rad - self.pitch_ref_rad


def _references(profile: SeaStateProfile, t):
    out = {}
    for axis in ("heave", "pitch"):
        x = profile.position(axis, t)
        v = ca.jacobian(x, t)
        out[axis] = (x, v, ca.jacobian(v, t))
    return out


def closed_loop(p: SMSPParams, gains: CartesianGains, structure: str, profile: SeaStateProfile, payload_kg: float):
    """(t, state, rhs, outputs) of the closed loop as CasADi SX expressions."""
    t = ca.SX.sym("t")
    z = ca.SX.sym("z", N_STATES)
    lag = ca.SX.sym("lag", 2)
    refs = _references(profile, t)
    L, mid = p.mast_spacing_m, p.mid_position_m
    ps = supply_pressure(p, z)

    # the accelerometers read the table's acceleration, i.e. the model's own dv/dt
    zdot_open = dynamics(p, z, ca.DM.zeros(2), payload_kg, EXACT)
    accel_mast = (zdot_open[2], zdot_open[3])
    measured = {
        "heave": ((z[0] + z[1]) / 2.0 - mid, (accel_mast[0] + accel_mast[1]) / 2.0),
        "pitch": ((z[0] - z[1]) / L, (accel_mast[0] - accel_mast[1]) / L),
    }
    command, dlag = {}, []
    for k, axis in enumerate(("heave", "pitch")):
        g = getattr(gains, axis)
        x_d, v_d, a_d = refs[axis]
        position, accel = measured[axis]
        dlag.append(lag_state_derivative(lag[k], x_d - position, g))
        command[axis] = feedback_velocity_command(lag[k], accel, a_d, g) + feedforward_velocity_command(v_d, a_d, g)
    mast_velocity_cmd = (command["heave"] + L / 2.0 * command["pitch"], command["heave"] - L / 2.0 * command["pitch"])
    w = ca.vertcat(*mast_velocity_cmd)
    if structure == WITH_FEEDFORWARD:
        u = scheduled_commands(p, z, w)
    else:
        u = p.area_m2 * w / p.valve().nominal_flow_gain(p.supply_pressure_pa)
    zdot = dynamics(p, z, u, payload_kg, EXACT)
    state = ca.vertcat(z, lag)
    rhs = ca.vertcat(zdot, ca.vertcat(*dlag))
    pump = p.pump().flow_m3_s(ps, 0.0)
    # the plant's supply balance, d oil / dt = pump - valves (supply_oil_rate), solved for the valves
    valves = pump - zdot[8]
    outputs = ca.vertcat(refs["heave"][0], measured["heave"][0], refs["pitch"][0], measured["pitch"][0],
                         z[0] - mid, z[1] - mid, z[4], z[5], ps, u, pump, z[8], valves)
    return t, state, rhs, outputs


# the closed loop's state: the plant's (design.systems.smsp.dynamics) and the two axes' lag states
CLOSED_LOOP_STATE_NAMES = (*STATE_NAMES, "heave_lag", "pitch_lag")


def _fmt_state(names, values) -> str:
    return ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, values))


def _explain_failure(rhs_fn, t_s: float, x_phys: np.ndarray, casadi_message: str) -> str:
    """Say in plain words why the integrator stopped at ``t_s``, from the last good state.

    The right-hand side is evaluated at that state: a NaN or Inf there is named with its
    component.  Otherwise the failure came from inside a step; CasADi's message is then
    reduced to its informative line (CVODES's flag, e.g. CV_CONV_FAILURE) rather than the
    first one, which only names the function and the source file.
    """
    state = _fmt_state(CLOSED_LOOP_STATE_NAMES, x_phys)
    try:
        dx = np.asarray(rhs_fn(t_s, x_phys), dtype=float).ravel()
    except RuntimeError:
        dx = None
    if dx is not None and not np.all(np.isfinite(dx)):
        bad = [i for i in range(dx.size) if not np.isfinite(dx[i])]
        first = bad[0]
        what = "NaN" if np.isnan(dx[first]) else ("+Inf" if dx[first] > 0 else "-Inf")
        more = f", and {len(bad) - 1} more" if len(bad) > 1 else ""
        return (f"the model returned a non-finite derivative at t = {t_s:.2f} s (the first non-finite component: "
                f"d{CLOSED_LOOP_STATE_NAMES[first]}/dt = {what}{more}); state: {state}")
    lines = [line.strip() for line in casadi_message.splitlines() if line.strip()]
    flagged = [line for line in lines if "CV_" in line or "failed" in line.lower() or "error" in line.lower()]
    cause = (flagged[-1] if flagged else (lines[-1] if lines else "no message"))[:200]
    return f"integrator failed at t = {t_s:.2f} s with a finite right-hand side at the last good state ({cause}); state: {state}"


class SimulationError(RuntimeError):
    """The integrator could not finish the record (stiffness it cannot resolve, or the time limit)."""

    def __init__(self, message: str, t_reached_s: float):
        super().__init__(message)
        self.t_reached_s = t_reached_s


MAX_STEPS_PER_CHUNK = 20000  # CVODES steps allowed per chunk_s of record


def simulate(p: SMSPParams, gains: CartesianGains, structure: str, profile: SeaStateProfile, payload_kg: float,
             dt_out_s: float = 0.01, rtol: float = 1e-6, atol: float = 1e-8, max_wall_time_s: float | None = None,
             chunk_s: float = 10.0) -> Trace:
    """Integrate the closed loop over the profile's record, starting at rest at mid stroke.

    The record is integrated in chunks of ``chunk_s`` (10 s: 15 % faster than 1 s chunks, each a
    restart of CVODES; the tracking errors agree to 2e-5 relative); a design the integrator cannot get
    through stops with :class:`SimulationError` at CVODES's step limit (MAX_STEPS_PER_CHUNK), a
    count, so the verdict is the same on any machine under any load.  ``max_wall_time_s`` (off
    by default) adds a clock as a safety net for interactive use.
    """
    p = p.at_payload(payload_kg)  # the compensator is set for the payload before the run (sec. 4)
    t, state, rhs, outputs = closed_loop(p, gains, structure, profile, payload_kg)
    grid = np.arange(0.0, profile.duration_s + 0.5 * dt_out_s, dt_out_s)
    # scale the states so that CVODES's absolute tolerance means the same thing for each
    scale = ca.DM([1, 1, 1, 1, 1e7, 1e7, 1, 1, 1e-2, 1, 1])
    xs = ca.SX.sym("xs", state.numel())
    sub = lambda e: ca.substitute(e, state, xs * scale)
    t0 = ca.SX.sym("t0")
    tau = ca.SX.sym("tau")  # time since the chunk's start, so one integrator serves every chunk
    ode = ca.substitute(sub(rhs) / scale, t, t0 + tau)
    per_chunk = max(1, int(round(chunk_s / dt_out_s)))
    local = dt_out_s * np.arange(1, per_chunk + 1)
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": MAX_STEPS_PER_CHUNK}
    integrator = ca.integrator("smsp_closed_loop", "cvodes", {"x": xs, "p": t0, "t": tau, "ode": ode}, 0.0, local, opts)
    z0 = static_state(p, payload_kg, p.mid_position_m)
    x = ca.vertcat(z0, 0.0, 0.0) / scale
    columns = [np.asarray(x)]
    started = time.perf_counter()
    k = 0
    while k < len(grid) - 1:
        n = min(per_chunk, len(grid) - 1 - k)
        try:
            xf = np.asarray(integrator(x0=x, p=grid[k])["xf"])[:, :n]
        except RuntimeError as exc:
            rhs_fn = ca.Function("smsp_rhs", [t, state], [rhs])
            x_phys = np.asarray(ca.DM(x) * scale, dtype=float).ravel()
            reason = _explain_failure(rhs_fn, float(grid[k]), x_phys, str(exc))
            raise SimulationError(f"integrator failed at t = {grid[k]:.2f} s: {reason}", grid[k]) from None
        if not np.all(np.isfinite(xf)):
            raise SimulationError(f"state became non-finite after t = {grid[k]:.2f} s", grid[k])
        columns.append(xf)
        x = ca.DM(xf[:, -1])
        k += n
        if max_wall_time_s is not None and time.perf_counter() - started > max_wall_time_s:
            raise SimulationError(f"time limit {max_wall_time_s:g} s reached at t = {grid[k]:.2f} s", grid[k])
    xs_traj = np.hstack(columns)
    out_fn = ca.Function("smsp_outputs", [t, xs], [sub(outputs)])
    out = np.asarray(out_fn.map(len(grid))(grid.reshape(1, -1), xs_traj))
    return Trace(grid, out[0], out[1], out[2], out[3], out[4:6], out[6:8], out[8], out[9:11], out[11], out[12],
                 out[13])
