"""The nonlinear checks of a flexible-joint simulator design (seeds/001): what re-verifies the NLP.

The design (simulator hardware and its
:class:`design.control.flexjoint_controllers.LeadInverseCompensator`) is simulated with
:func:`design.systems.flexjoint_model.closed_loop` (the same model functions as the optimiser),
but nonlinear: the motor's dead zone ON (half-width the requirements' ``motor_dead_band_pa``,
1.3 bar by default) and its stiction (``motor_friction_nm``, none by default), the D/A and
valve-pressure saturations exact, fixed-step RK4 at the duty's ``dt_s`` (0.25 ms; the optimiser
samples its linear loop at 3 ms), driven by the thesis's pulse pair (sec. 2.2).

One Check per requirement:

* amplitude error and phase lag of the tracking T(jw) on a fine grid over the band, linearised
  loop (the optimiser holds only n_band_points rows), :func:`band_checks`;
* amplitude error and phase lag of the nonlinear loop at a joint's resonance: the ratio of the
  Fourier transforms of the compensated accelerometer and of the reference, K_con alpha_d, at
  f_n (1 - zeta), f_n and f_n (1 + zeta) (inside the band), where the reference's energy lies,
  from a record of one pulse that has settled (the pair's spectrum vanishes at multiples of
  1/1.5 s); with the dead zone on this is the describing-function view of T;
* the peaks over the pulse pair (2.0 s) of PEAK_ROWS (load pressure against motor and valve
  ratings, command against the +-10 V D/A, valve command and pressure against the supply,
  accelerometer against the +-10 V A/D), measured in the simulation.

The family's corners (:func:`family_checks`) are static checks; each record is one unseen joint
drawn from the band (:func:`record_checks`).  The Table 5.1 measure (MSE of eq. 5.1 over 1.4-2.0
s) is computed too and kept in the traces.
"""
from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from design.contract.checks import Check, Verification
from design.control.flexjoint_controllers import LeadInverseCompensator
from design.integrate import held_input_step
from design.systems import flexjoint, flexjoint_sim, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from design.systems.flexjoint_model import MONITORED, N_COMP, N_X, PEAK_ROWS, closed_loop, peak_limits, torque_samples
from design.systems.flexjoint_sim import EXACT, SimulatorParams

BAR = 1e5
DT_S = 2.5e-4
"""The nonlinear loop's default RK4 step [s]: it divides the 3 ms pulse, so the pulses fall on the grid."""


@lru_cache(maxsize=None)
def nonlinear_simulator(n_steps: int, dt_s: float) -> ca.Function:
    """(gen, sim, comp params, torque[1 x n]) -> monitored signals [len(MONITORED) x n] from rest,
    sample k at t = k dt before step k; RK4 (design.integrate) of :func:`design.systems.flexjoint_model.closed_loop`,
    dead zone on, saturations exact, torque held over each step."""
    x, u = ca.SX.sym("x", N_X), ca.SX.sym("u", 1)
    pg, ps, pc = ca.SX.sym("gen", flexjoint.N_PARAMS), ca.SX.sym("sim", flexjoint_sim.N_PARAMS), ca.SX.sym("comp", N_COMP)
    gen, sim, comp = FlexJointParams.from_vector(pg), SimulatorParams.from_vector(ps), LeadInverseCompensator.from_vector(pc)
    dx, mon = closed_loop(gen, sim, comp, x, u[0], EXACT, with_dead_zone=True)
    p = ca.vertcat(pg, ps, pc)
    step = held_input_step("flexjoint_rk4", x, u, p, dx, mon, dt_s=dt_s)
    step = ca.Function("flexjoint_rk4", [x, u, pg, ps, pc], step(x, u, p))
    return step.mapaccum("flexjoint_nonlinear", n_steps)


def settling_record_s(duty, family) -> float:
    """Record of a single pulse: until the slowest joint's envelope has decayed by e^-settle_decay
    (at most the duty's max_record_s), a whole number of the duty's dt_s steps."""
    slowest = min(2.0 * math.pi * f * z for f, z in family)
    t = min(duty.settle_decay / slowest, duty.max_record_s)
    return round(t / duty.dt_s) * duty.dt_s


PAIR_RECORD_S = flexjoint_tracking.TABLE_5_1_WINDOW_S[1]
"""The pulse pair is simulated to Table 5.1's 2.0 s: both pulses and the MSE window."""


def simulate(gen: FlexJointParams, sim: SimulatorParams, comp: LeadInverseCompensator, req,
             t_end_s: float = PAIR_RECORD_S, dt_s: float = DT_S, single_pulse: bool = False,
             inverse_pa: float | None = None) -> dict:
    """Nonlinear closed loop for the pulse pair of ``req`` (or its first pulse only): numpy arrays
    keyed by MONITORED, plus "t" [s] and "error_v" (compensated accelerometer - K_con alpha_d).
    The dead zone and the stiction of ``req`` (motor_dead_band_pa, motor_friction_nm,
    motor_presliding_rad) replace those in ``sim``, and the dead-zone inverse estimates
    ``inverse_pa`` (default: the lower of ``req.inverse_estimates_pa()``)."""
    inverse = min(req.inverse_estimates_pa()) if inverse_pa is None else inverse_pa
    sim = sim.with_values(motor_dead_band_pa=req.motor_dead_band_pa, dead_band_inverse_pa=inverse,
                          motor_friction_nm=req.motor_friction_nm, motor_presliding_rad=req.motor_presliding_rad)
    n = int(round(t_end_s / dt_s))
    t = np.arange(n) * dt_s
    torque = torque_samples(req.signal(), n * dt_s, dt_s)
    signal = req.signal()
    torque[t >= (signal.second_pulse_delay_s if single_pulse else signal.period_s)] = 0.0
    fn = nonlinear_simulator(n, float(dt_s))
    _, mon = fn(np.zeros(N_X), torque.reshape(1, -1), gen.to_list(), sim.to_list(), comp.to_list())
    mon = np.array(mon)
    out = {name: mon[i] for i, name in enumerate(MONITORED)}
    out["t"] = t
    out["error_v"] = out["output_v"] - out["reference_v"]
    return out


def measured_response(trace: dict, omega_rad_s) -> np.ndarray:
    """Y(jw) / R(jw): Fourier transforms (rectangle rule on the record) of the output and the
    reference at the frequencies ``omega_rad_s``.  The record must have settled and hold one
    pulse: the pair's spectrum is zero at multiples of 1 / 1.5 s (10 Hz, 12 Hz, ...)."""
    t = trace["t"]
    kernel = np.exp(-1j * np.outer(np.asarray(omega_rad_s, dtype=float), t))
    return (kernel @ trace["output_v"]) / (kernel @ trace["reference_v"])


def resonance_frequencies_hz(f_n: float, zeta: float, req) -> list[float]:
    """f_n (1 - zeta), f_n, f_n (1 + zeta): the joint's half-power band, clipped to the band."""
    pts = [f_n * (1.0 - zeta), f_n, f_n * (1.0 + zeta)]
    return [f for f in pts if req.min_frequency_hz - 1e-9 <= f <= req.max_frequency_hz + 1e-9]


def _worst(items):
    """(value, where) with the largest |value|; items are (value, where)."""
    return max(items, key=lambda vw: abs(vw[0]))


def _joint_run(sim, comp, req, duty, f_n, zeta, inverse, label, t_single, limits, traces, amps, lags, peaks):
    """One joint of the nonlinear loop: its pulse pair (traces, peaks) and, where its resonance
    lies in the band, the measured response there (amps, lags); appends to the lists given."""
    gen = FlexJointParams.from_frequency(f_n, zeta)
    tr = simulate(gen, sim, comp, req, PAIR_RECORD_S, duty.dt_s, inverse_pa=inverse)
    tr["mse_v2"] = flexjoint_tracking.mean_squared_error(tr["t"], tr["error_v"])
    traces[label] = tr
    freqs = resonance_frequencies_hz(f_n, zeta, req)
    if freqs:
        single = simulate(gen, sim, comp, req, t_single, duty.dt_s, single_pulse=True, inverse_pa=inverse)
        ratio = measured_response(single, 2.0 * math.pi * np.array(freqs))
        for f, r in zip(freqs, ratio):
            amps.append((20.0 * math.log10(abs(r)), f"{label}, {f:.3g} Hz"))
            lags.append((-math.degrees(math.atan2(r.imag, r.real)), f"{label}, {f:.3g} Hz"))
    for name, signal, key, _ in PEAK_ROWS:
        k = int(np.argmax(np.abs(tr[signal])))
        peaks[name].append((float(abs(tr[signal][k]) / limits[key]), f"{label}, t = {tr['t'][k]:.3f} s"))


def unseen_joint(req, seed: int) -> tuple[float, float, float]:
    """(natural frequency [Hz], damping, the inverse's band estimate [Pa]) of record ``seed``: a joint
    drawn uniformly from the requirement's band and damping range, and an estimate uniform between
    the inverse's two ends (0 without an inverse)."""
    rng = np.random.default_rng(seed)
    estimates = req.inverse_estimates_pa()
    return (float(rng.uniform(req.min_frequency_hz, req.max_frequency_hz)),
            float(rng.uniform(req.damping_low, req.damping_high)), float(rng.uniform(min(estimates), max(estimates))))


def record_checks(sim: SimulatorParams, comp: LeadInverseCompensator, req, duty, seed: int) -> list[Check]:
    """The nonlinear checks on an unseen joint (:func:`unseen_joint`): the response at its
    resonance (where in the band) and every peak; names independent of the seed, so that
    the certification can count them over records."""
    f_n, zeta, inverse = unseen_joint(req, seed)
    label = f"{f_n:.3f} Hz, zeta {zeta:.3f}" + (f", inverse {inverse / BAR:.3g} bar" if inverse else "")
    limits = {**peak_limits(sim, req), "command": sim.command_limit_v}
    traces, amps, lags, peaks = {}, [], [], {name: [] for name, *_ in PEAK_ROWS}
    t_single = settling_record_s(duty, [(f_n, zeta)])
    _joint_run(sim, comp, req, duty, f_n, zeta, inverse, label, t_single, limits, traces, amps, lags, peaks)
    checks = []
    if amps:
        a, a_at = _worst(amps)
        p, p_at = _worst(lags)
        checks.append(Check("amplitude error at the joint's resonance, nonlinear loop", float(abs(a)),
                            req.amplitude_tolerance_db, "dB", abs(a) <= req.amplitude_tolerance_db, a_at))
        checks.append(Check("phase lag at the joint's resonance, nonlinear loop", float(abs(p)),
                            req.phase_tolerance_deg, "deg", abs(p) <= req.phase_tolerance_deg, p_at))
    for name, _, _, note in PEAK_ROWS:
        value, where = max(peaks[name])
        checks.append(Check(f"{name}, nonlinear loop ({note})", value, 1.0, "-", value <= 1.0, where))
    return checks


def band_checks(sim: SimulatorParams, comp: LeadInverseCompensator, req, points: int) -> list[Check]:
    """The linearised loop's amplitude and phase over the band, on a fine grid of ``points``."""
    grid = req.band_grid_rad_s(points)
    amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, comp, req.tracked_signal),
                                                 grid)
    hz = grid / (2.0 * math.pi)
    a, a_at = _worst(zip(amp, (f"{f:.3g} Hz" for f in hz)))
    p, p_at = _worst(zip(lag, (f"{f:.3g} Hz" for f in hz)))
    return [Check(f"amplitude error over the band, linearised loop ({points} frequencies)",
                  float(abs(a)), req.amplitude_tolerance_db, "dB", abs(a) <= req.amplitude_tolerance_db, a_at),
            Check(f"phase lag over the band, linearised loop ({points} frequencies)",
                  float(abs(p)), req.phase_tolerance_deg, "deg", abs(p) <= req.phase_tolerance_deg, p_at)]


def family_checks(sim: SimulatorParams, comp: LeadInverseCompensator, req, duty) -> Verification:
    """The nonlinear loop on the family's corners (its natural frequencies x the extreme dampings
    and Table 5.1's 0.1, at both ends of a dead-zone inverse's estimate): the response at the
    resonances and every peak; traces {"f_n Hz, zeta z": simulation dict}."""
    checks = []

    family = req.family(req.verification_dampings())
    t_single = settling_record_s(duty, family)
    traces, amps, lags = {}, [], []
    peaks = {name: [] for name, *_ in PEAK_ROWS}
    limits = {**peak_limits(sim, req), "command": sim.command_limit_v}  # the simulated command includes the inverse
    estimates = req.inverse_estimates_pa()
    for (f_n, zeta), inverse in ((member, est) for member in family for est in estimates):
        label = f"{f_n:g} Hz, zeta {zeta:g}" + (f", inverse {inverse / BAR:.3g} bar" if len(estimates) > 1 else "")
        _joint_run(sim, comp, req, duty, f_n, zeta, inverse, label, t_single, limits, traces, amps, lags, peaks)
    dz = f"dead zone +-{req.motor_dead_band_pa / BAR:.3g} bar" + (
        f", inverse within +-{100 * req.dead_zone_inverse_error:.0f} %" if len(estimates) > 1 else "")
    if amps:
        a, a_at = _worst(amps)
        p, p_at = _worst(lags)
        checks.append(Check(f"amplitude error at the joint resonances, nonlinear loop ({dz})", float(abs(a)),
                            req.amplitude_tolerance_db, "dB", abs(a) <= req.amplitude_tolerance_db, a_at))
        checks.append(Check(f"phase lag at the joint resonances, nonlinear loop ({dz})", float(abs(p)),
                            req.phase_tolerance_deg, "deg", abs(p) <= req.phase_tolerance_deg, p_at))
    for name, _, _, note in PEAK_ROWS:
        value, where = max(peaks[name])
        checks.append(Check(f"{name}, nonlinear loop ({note})", value, 1.0, "-", value <= 1.0, where))
    return Verification(checks, traces)

