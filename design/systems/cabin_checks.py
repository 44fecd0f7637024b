"""The checks of a cabin design: the nonlinear closed loop on the thesis's roll tests, and the
exact closed-loop linearisation's poles and sensitivity.  Pass or fail per requirement.

The simulation (:func:`design.systems.cabin_sim.roll_test`) is the one model with nothing left
out: the exact command delay buffer (80 +- 10 ms, sec. 3.2.3), the direction-dependent valve
lags (eqs. 10-11), the low-flow dead band and ramp (sec. 4.1.2), the command limit, the leakage
(sec. 5), the oil column and Stribeck friction (eq. 31), unsmoothed.  Damping is the thesis's
peak-to-peak measure (sec. 4.2) over the last two periods.
"""
from __future__ import annotations

import math

import numpy as np

from design.contract.checks import Check, Verification
from design.control import cabin_controllers as ctl
from design.systems import cabin_linear as lin
from design.systems import cabin_sim as sim
from design.systems.cabin import FORCE
from design.systems.cabin_design import PADE_ORDER, ROD_TO_BORE, ROLL_TESTS, CabinDesign, damping_label, test_points

VERIFY_GRID_HZ = tuple(float(f) for f in np.logspace(np.log10(0.05), np.log10(50.0), 600))
"""1.2 % steps up to 50 Hz: the sharp oil-column peaks of small bores sit at 10-15 Hz."""
BOUND_TOLERANCE = 1e-6
"""Relative slack on a design bound met by the solver (Ipopt meets its constraints to ~1e-8)."""
CONSERVED_EIGENVALUE = 1e-6
"""Eigenvalues this close to zero are the loop's conserved combinations (the lower frame's pose,
integral states against the absolute pose, the kinematically locked warp pattern), not modes."""


def at_delay(design: CabinDesign, delay_s: float) -> CabinDesign:
    """The same design on a plant with another command delay (the compensator's model keeps its own)."""
    return CabinDesign(design.params.with_values(command_delay_s=delay_s), design.gains, design.compensator,
                       design.supply_pressure_pa)


def linear_checks(design: CabinDesign, req, delay_s: float, suffix: str | None = None) -> list[Check]:
    """Closed-loop stability (largest real part of the full linearisation's non-conserved
    eigenvalues, both branches) and the peak input sensitivity on a fine grid; ``suffix`` ends
    the checks' names (default: the delay)."""
    d = at_delay(design, delay_s)
    where = f"delay {1e3 * delay_s:.0f} ms"
    suffix = f" ({where})" if suffix is None else suffix
    fn = lin.loop_linearization_function(PADE_ORDER, d.compensator.kind)
    worst_pole = -math.inf
    for branch in (1.0, 0.0):
        a = np.array(fn(d.params.to_list(), d.gains.to_list(), d.compensator.to_list(), branch)[0])
        lam = np.linalg.eigvals(a)
        lam = lam[np.abs(lam) > CONSERVED_EIGENVALUE]
        worst_pole = max(worst_pole, float(np.max(lam.real)))
    sens = lin.roll_design_function((1.0,), VERIFY_GRID_HZ, PADE_ORDER, d.compensator.kind)
    out = sens(d.params.to_list(), d.gains.to_list(), d.compensator.to_list())
    peak = float(np.sqrt(max(np.max(np.array(out[6])), np.max(np.array(out[7])))))
    return [Check(f"closed loop stable, largest pole real part{suffix}", worst_pole, 0.0, "1/s", worst_pole < 0.0, where),
            Check(f"loop sensitivity peak |S|{suffix}", peak, req.max_sensitivity, "-", peak <= req.max_sensitivity, where)]


def roll_test_checks(d: CabinDesign, req, test: tuple[float, float, float], label: str, damping_suffix: str,
                     suffix: str):
    """(checks, run) of one roll test (frequency [Hz], amplitude [deg], damping target) in the
    nonlinear simulation: damping against its target, the flow command within the valve rating,
    the cylinders within their stroke, the frames within their roll and pitch limits, the supply
    above the chamber pressure plus the compensator's margin.  The suffixes end the checks' names
    (a certification's names must not depend on the record)."""
    f, a, target = test
    p = d.params
    run = sim.roll_test(p, d.gains, a, f, compensator=d.compensator)
    damping = ctl.roll_rate_damping(run)
    window = run.t_s >= run.t_s[-1] - 2.0 / f
    command = float(np.max(np.abs(run.command_m3_s[window])))
    stroke = float(np.max(np.abs(run.cylinder_position_m)))
    rel_roll = float(np.max(np.abs(run.states[:, 1] - run.lower[:, 1])))
    rel_pitch = float(np.max(np.abs(run.states[:, 2] - run.lower[:, 2])))
    force = float(np.max(run.states[window, FORCE]))
    pressure = force / p.piston_area_m2 + req.compensator_margin_pa
    return [
        Check(f"{damping_label(f)}{damping_suffix}", 100 * damping, 100 * target, "%", damping >= target, label),
        Check(f"valve flow within rating{suffix}", command / 1e-3 * 60, p.valve_rated_flow_m3_s / 1e-3 * 60, "L/min",
              command <= p.valve_rated_flow_m3_s, label),
        Check(f"stroke{suffix}", stroke * 1e3, p.stroke_m / 2 * 1e3, "mm", stroke <= p.stroke_m / 2, label),
        Check(f"relative roll within {req.max_roll_deg:g} deg{suffix}", math.degrees(rel_roll), req.max_roll_deg,
              "deg", math.degrees(rel_roll) <= req.max_roll_deg, label),
        Check(f"relative pitch within {req.max_pitch_deg:g} deg{suffix}", math.degrees(rel_pitch),
              req.max_pitch_deg, "deg", math.degrees(rel_pitch) <= req.max_pitch_deg, label),
        Check(f"supply pressure carries the load{suffix}", pressure / 1e6, d.supply_pressure_pa / 1e6, "MPa",
              pressure <= d.supply_pressure_pa, label),
    ], run


def simulation_checks(design: CabinDesign, req, delay_s: float, traces: dict) -> list[Check]:
    """Each roll test at its nominal amplitude in the nonlinear simulation at ``delay_s`` (names
    carry the delay and the test); each run in ``traces``, keyed (delay [s], frequency [Hz])."""
    d = at_delay(design, delay_s)
    checks = []
    where = f"delay {1e3 * delay_s:.0f} ms"
    for f, a, target in test_points(req):
        label = f"{f:g} Hz, {a:g} deg, {where}"
        test_checks, traces[(round(delay_s, 6), f)] = roll_test_checks(d, req, (f, a, target), label, f" ({where})",
                                                                       f" ({label})")
        checks += test_checks
    return checks


def unseen_record(nominal_delay_s: float, spread_s: float, amplitude_spread: float, seed: int
                  ) -> tuple[float, tuple[float, ...]]:
    """(command delay [s], each roll test's amplitude [deg]) of record ``seed``: the delay uniform
    over the whole milliseconds of nominal +- spread (80 +- 10 ms, sec. 3.2.3; the nominal when
    the spread is 0; the simulation's delay buffer holds whole 1 ms steps), each amplitude uniform
    within +-amplitude_spread of its test's (the terrain does not repeat the rig's amplitudes, and
    the valve rating, the low-flow map and the friction make the damping depend on it)."""
    rng = np.random.default_rng(seed)
    low, high = (round(1e3 * (nominal_delay_s + s * spread_s)) for s in (-1, 1))
    delay = int(rng.integers(low, high + 1)) * 1e-3
    amplitudes = tuple(float(a * rng.uniform(1.0 - amplitude_spread, 1.0 + amplitude_spread))
                       for _, a, _ in ROLL_TESTS)
    return delay, amplitudes


def record_checks(design: CabinDesign, req, delay_s: float, amplitudes: tuple) -> tuple[list[Check], dict]:
    """(checks, {frequency [Hz]: run}) of one record (:func:`unseen_record`): the closed loop's
    stability and |S| at its delay, and the four roll tests at its amplitudes in the nonlinear
    simulation; names independent of the record, so that a certification can count them over
    records."""
    d = at_delay(design, delay_s)
    where = f"delay {1e3 * delay_s:.0f} ms"
    checks, runs = linear_checks(design, req, delay_s, " (unseen record)"), {}
    for (f, _, target), a in zip(test_points(req), amplitudes):
        test, runs[f] = roll_test_checks(d, req, (f, a, target), f"{f:g} Hz, {a:.2f} deg, {where}", " (unseen record)",
                                         f" ({f:g} Hz, unseen record)")
        checks += test
    return checks, runs


def design_checks(design: CabinDesign, req) -> list[Check]:
    """Checks on the design itself, no simulation: valve rating and supply pressure within their
    limits, the ISO rod-to-bore ratio and, for the feedforward predictor, its noise gain."""
    checks = []
    comp = design.compensator
    if comp.kind == ctl.FEEDFORWARD:
        checks.append(Check("predictor noise gain 1 + tau_p / T_f", comp.noise_gain, req.max_noise_gain, "-",
                            comp.noise_gain <= req.max_noise_gain * (1 + BOUND_TOLERANCE)))
    q_max = req.max_valve_rated_flow_m3_s
    checks.append(Check("valve rating within the allowed valve", design.params.valve_rated_flow_m3_s * 6e4, q_max * 6e4,
                        "L/min", design.params.valve_rated_flow_m3_s <= q_max * (1 + BOUND_TOLERANCE)))
    checks.append(Check("supply pressure within its rating", design.supply_pressure_pa / 1e6,
                        req.max_supply_pressure_pa / 1e6, "MPa",
                        design.supply_pressure_pa <= req.max_supply_pressure_pa * (1 + BOUND_TOLERANCE)))
    ratio = design.params.rod_m / design.params.bore_m
    low, high = ROD_TO_BORE
    nearer = high if ratio > 0.5 * (low + high) else low  # the bound the ratio is measured against
    checks.append(Check("rod to bore ratio within ISO 6020/2 (area ratio 1.25 to 2)", ratio, nearer,
                        "-", low * (1 - BOUND_TOLERANCE) <= ratio <= high * (1 + BOUND_TOLERANCE)))
    return checks


def verify(design: CabinDesign, req, delays_s) -> Verification:
    """Every requirement, measured at the nominal amplitudes, at each of ``delays_s``: the design
    checks, the linear loop's and each roll test's.  ``traces`` holds each simulation run, keyed
    (delay [s], frequency [Hz])."""
    checks = design_checks(design, req)
    traces: dict = {}
    for delay in delays_s:
        checks += linear_checks(design, req, delay)
        checks += simulation_checks(design, req, delay, traces)
    return Verification(checks, traces)


def linear_damping(design: CabinDesign, frequencies_hz, delay_s: float | None = None) -> np.ndarray:
    """The linear estimate 1 - |H| at ``frequencies_hz`` (the optimiser's model) [-]."""
    d = design if delay_s is None else at_delay(design, delay_s)
    fn = lin.roll_design_function(tuple(frequencies_hz), (1.0,), PADE_ORDER, d.compensator.kind)
    return np.array(fn(d.params.to_list(), d.gains.to_list(), d.compensator.to_list())[0]).ravel()
