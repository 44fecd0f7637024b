"""Closed-loop nonlinear simulation of the SMSP masts: the physics unsmoothed, variable step.

The plant is :func:`design.systems.smsp.dynamics` with ``EXACT`` smoothing (orifice law,
valve-land switch, spool saturation, gas law, compensator), the controller is
:mod:`design.control.cartesian`, the references are the sea-state record's own CasADi
expressions, differentiated exactly for the feedforward.  CVODES (BDF, variable step)
integrates the whole record in one call.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from design.control.cartesian import (
    WITH_FEEDFORWARD, CartesianGains, feedback_velocity_command, feedforward_velocity_command, lag_state_derivative,
)
from design.profiles.seastate import SeaStateProfile, component_position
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


AXES = ("heave", "pitch")
COMPONENT_FIELDS = ("omega_rad_s", "amplitude", "phase_rad")  # of seastate.AxisComponents, in component_position's order


def exact_references(components: dict, fade_s: float, t, wrt) -> ca.SX:
    """The heave and pitch (x, v, a) the controller follows, stacked, as CasADi expressions of
    ``t`` differentiated exactly with respect to ``wrt`` (``t`` itself, or the time since a chunk's
    start); ``components`` is {axis: (omega, amplitude, phase)} as CasADi columns, the record's
    numbers or symbols standing for any record's (seastate.component_position)."""
    out = []
    for axis in AXES:
        x = component_position(*components[axis], fade_s, t)
        v = ca.jacobian(x, wrt)
        out += [x, v, ca.jacobian(v, wrt)]
    return ca.vertcat(*out)


def sampled_references(profile: SeaStateProfile, t_s: np.ndarray) -> np.ndarray:
    """(6, n): heave and pitch (x, v, a) of the record at the times ``t_s``, the same exact values
    as :func:`exact_references` (SeaStateProfile.derivatives), evaluated by numpy on the whole grid."""
    return np.vstack([row for axis in AXES for row in profile.derivatives(axis, t_s)])


@lru_cache(maxsize=4)  # the record's payloads share one sampling
def _sampled_on_grid(profile: SeaStateProfile, dt_out_s: float) -> np.ndarray:
    return sampled_references(profile, _grid(profile, dt_out_s))


def _grid(profile: SeaStateProfile, dt_out_s: float) -> np.ndarray:
    return np.arange(0.0, profile.duration_s + 0.5 * dt_out_s, dt_out_s)


def closed_loop(p: SMSPParams, gains: CartesianGains, structure: str, profile: SeaStateProfile, payload_kg: float):
    """(t, state, rhs, outputs) of the closed loop as CasADi SX expressions."""
    t = ca.SX.sym("t")
    state, references, rhs, outputs = loop_of_references(p, gains, structure, payload_kg)
    record = {axis: [ca.DM(getattr(profile.components(axis), field)) for field in COMPONENT_FIELDS] for axis in AXES}
    exact = exact_references(record, profile.fade_s, t, t)
    rhs, outputs = ca.substitute([rhs, outputs], [references], [exact])
    return t, state, rhs, outputs


def loop_of_references(p: SMSPParams, gains: CartesianGains, structure: str, payload_kg: float):
    """(state, references, rhs, outputs) of the closed loop as CasADi SX expressions of its state
    and of ``references``, the 6 symbols of the heave and pitch (x, v, a) the controller follows
    (the order of :func:`sampled_references`)."""
    z = ca.SX.sym("z", N_STATES)
    lag = ca.SX.sym("lag", 2)
    references = ca.SX.sym("references", 2 * 3)
    refs = {axis: (references[3 * k], references[3 * k + 1], references[3 * k + 2]) for k, axis in enumerate(AXES)}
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
    return state, references, rhs, outputs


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
# CVODES's absolute tolerance on the scaled states.  1e-6 (1 um, 10 Pa) takes half the steps of
# 1e-8 and moves every check of a record by 0.01 % of its limit (1e-5 would: 0.17 %; the demo optimum on a
# SS5 record; tests/design/test_smsp_simulate_accuracy.py allows 0.1 %)
ABSOLUTE_TOLERANCE = 1e-6


def _dae_function(t, x, p, ode) -> ca.Function:
    """The ODE as the SX Function CVODES calls (CasADi's dynamics signature), its shared
    subexpressions merged (ca.cse: the record's sinusoids and their derivatives share their sines).

    Given as a Function rather than an expression dict, CVODES calls it and its Jacobian as they
    are: measured on a 150 s SS5 record, 0.13 s against 0.52 s, the same steps and the same
    trajectory to the last bit (benchmarks/verification_simulation.py)."""
    empty = ca.SX(0, 1)
    return ca.Function("smsp_closed_loop_ode", [t, x, ca.SX.sym("z", 0), p, ca.SX.sym("u", 0)],
                       [ca.cse(ode), empty, empty, empty], ca.dyn_in(), ca.dyn_out())


def simulate(p: SMSPParams, gains: CartesianGains, structure: str, profile: SeaStateProfile, payload_kg: float,
             dt_out_s: float = 0.01, rtol: float = 1e-6, atol: float = ABSOLUTE_TOLERANCE,
             max_wall_time_s: float | None = None, chunk_s: float = 10.0) -> Trace:
    """Integrate the closed loop over the profile's record, starting at rest at mid stroke.

    ``atol`` applies to the scaled states (:data:`STATE_SCALE`: 1 um, 1 um/s, 10 Pa, 0.01 L).
    The record is integrated in chunks of ``chunk_s`` (10 s: 15 % faster than 1 s chunks, each a
    restart of CVODES; the tracking errors agree to 2e-5 relative); a design the integrator cannot get
    through stops with :class:`SimulationError` at CVODES's step limit (MAX_STEPS_PER_CHUNK), a
    count, so the verdict is the same on any machine under any load.  ``max_wall_time_s`` (off
    by default) adds a clock as a safety net for interactive use.

    The loop is built once per design, payload and duty (:func:`_loop`, the record's components
    its parameters) and serves every record of a certification.
    """
    return simulate_payloads(p, gains, structure, profile, (payload_kg,), dt_out_s, rtol, atol, max_wall_time_s,
                             chunk_s)[0]


def simulate_payloads(p: SMSPParams, gains: CartesianGains, structure: str, profile: SeaStateProfile, payloads_kg,
                      dt_out_s: float = 0.01, rtol: float = 1e-6, atol: float = ABSOLUTE_TOLERANCE,
                      max_wall_time_s: float | None = None, chunk_s: float = 10.0) -> list[Trace]:
    """:func:`simulate` of each payload, all in one integration: one step sequence serves them
    (a record of both payloads: 25 % cheaper than one after the other), each payload's error
    held to the same tolerances.  Raises :class:`SimulationError` if any payload cannot be got
    through; :func:`simulate` then says which."""
    payloads = tuple(float(m) for m in payloads_kg)
    loop = _loop(p, gains, structure, payloads, profile.heave.omega_rad_s.size, profile.pitch.omega_rad_s.size,
                 float(profile.fade_s), float(dt_out_s), float(chunk_s), float(rtol), float(atol))
    grid = _grid(profile, dt_out_s)
    components = _record_parameters(profile)
    x = loop.x0
    columns = [x.reshape(-1, 1)]
    started = time.perf_counter()
    k = 0
    while k < len(grid) - 1:
        n = min(loop.per_chunk, len(grid) - 1 - k)
        try:
            xf = np.asarray(loop.integrator(x0=x, p=np.append(grid[k], components))["xf"])[:, :n]
        except RuntimeError as exc:
            if len(payloads) > 1:  # simulate, payload by payload, says which and why
                raise SimulationError(f"integrator failed at t = {grid[k]:.2f} s", grid[k]) from None
            x_phys = x * loop.scale
            rhs_fn = lambda t_s, state: loop.rhs(state / loop.scale, np.append(t_s, components), 0.0) * loop.scale  # noqa: E731
            reason = _explain_failure(rhs_fn, float(grid[k]), x_phys, str(exc))
            raise SimulationError(f"integrator failed at t = {grid[k]:.2f} s: {reason}", grid[k]) from None
        if not np.all(np.isfinite(xf)):
            raise SimulationError(f"state became non-finite after t = {grid[k]:.2f} s", grid[k])
        columns.append(xf)
        x = xf[:, -1]
        k += n
        if max_wall_time_s is not None and time.perf_counter() - started > max_wall_time_s:
            raise SimulationError(f"time limit {max_wall_time_s:g} s reached at t = {grid[k]:.2f} s", grid[k])
    xs_traj = np.hstack(columns)
    # the outputs on the grid from the record's references sampled there (numpy, the whole grid at
    # once) rather than from their expressions, which are most of the loop's instructions
    references = _sampled_on_grid(profile, dt_out_s)
    traces = []
    for i in range(len(payloads)):
        out = np.asarray(loop.outputs_on(i, len(grid))(xs_traj[i * N_CLOSED_LOOP:(i + 1) * N_CLOSED_LOOP], references))
        traces.append(Trace(grid, out[0], out[1], out[2], out[3], out[4:6], out[6:8], out[8], out[9:11], out[11],
                            out[12], out[13]))
    return traces


# scale of each closed-loop state, so that CVODES's absolute tolerance means the same thing for each
STATE_SCALE = np.array([1, 1, 1, 1, 1e7, 1e7, 1, 1, 1e-2, 1, 1], dtype=float)
N_CLOSED_LOOP = STATE_SCALE.size  # the plant's states and the two lag states


@dataclass(frozen=True)
class _Loop:
    integrator: ca.Function  # (x0, p = [chunk start, record components]) -> xf on the chunk's grid
    rhs: ca.Function  # (scaled state, p, time since the chunk's start) -> scaled derivative
    outputs: tuple  # per payload: (its scaled state, the 6 references) -> the Trace's rows
    x0: np.ndarray  # scaled: at rest at mid stroke
    scale: np.ndarray
    per_chunk: int
    _mapped: dict = field(default_factory=dict)

    def outputs_on(self, payload: int, samples: int) -> ca.Function:
        """The outputs of the ``payload``-th payload mapped over ``samples`` grid points (made once
        per length)."""
        if (payload, samples) not in self._mapped:
            self._mapped[payload, samples] = self.outputs[payload].map(samples)
        return self._mapped[payload, samples]


def _record_parameters(profile: SeaStateProfile) -> np.ndarray:
    """The components a loop of :func:`_loop` takes for a record: heave, then pitch (omega,
    amplitude, phase)."""
    return np.concatenate([getattr(profile.components(axis), field) for axis in AXES for field in COMPONENT_FIELDS])


@lru_cache(maxsize=8)  # a certification runs one design on its two payloads over many records
def _loop(p: SMSPParams, gains: CartesianGains, structure: str, payloads_kg: tuple, heave_components: int,
          pitch_components: int, fade_s: float, dt_out_s: float, chunk_s: float, rtol: float, atol: float) -> _Loop:
    """The closed loop of each payload, stacked (their states one after the other), its
    integrator and outputs; ``p`` is the design, set for each payload here (SMSPParams.at_payload)."""
    t0 = ca.SX.sym("t0")
    tau = ca.SX.sym("tau")  # time since the chunk's start, so one integrator serves every chunk
    record = {axis: [ca.SX.sym(f"{axis}_{field}", n) for field in COMPONENT_FIELDS]
              for axis, n in (("heave", heave_components), ("pitch", pitch_components))}
    exact = exact_references(record, fade_s, t0 + tau, tau)
    scale = ca.DM(STATE_SCALE)
    parameters = ca.vertcat(t0, *(sym for axis in AXES for sym in record[axis]))
    states, odes, x0s, outputs = [], [], [], []
    for payload in payloads_kg:
        run = p.at_payload(payload)  # the compensator is set for the payload before the run (sec. 4)
        state, references, rhs_of_references, outs = loop_of_references(run, gains, structure, payload)
        xs = ca.SX.sym("xs", state.numel())
        states.append(xs)
        odes.append(ca.substitute(ca.substitute(rhs_of_references, references, exact), state, xs * scale)
                    / scale)
        z0 = static_state(run, payload, run.mid_position_m)
        x0s.append(np.asarray(ca.vertcat(z0, 0.0, 0.0), dtype=float).ravel() / STATE_SCALE)
        outputs.append(ca.Function("smsp_outputs", [xs, references], [ca.cse(ca.substitute(outs, state, xs * scale))]))
    xs, ode = ca.vertcat(*states), ca.vertcat(*odes)
    per_chunk = max(1, int(round(chunk_s / dt_out_s)))
    local = dt_out_s * np.arange(1, per_chunk + 1)
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": MAX_STEPS_PER_CHUNK}
    integrator = ca.integrator("smsp_closed_loop", "cvodes", _dae_function(tau, xs, parameters, ode), 0.0, local, opts)
    rhs = ca.Function("smsp_rhs", [xs, parameters, tau], [ode])
    return _Loop(integrator, rhs, tuple(outputs), np.concatenate(x0s), np.tile(STATE_SCALE, len(payloads_kg)), per_chunk)
