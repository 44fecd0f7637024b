"""Verification of an SMSP design: the nonlinear closed loop on an unseen record, plus exact
linear margins and closed-loop poles of every plant.  Pass or fail per requirement.

Everything the optimiser assumed is checked here again: the design rules that need no
record (:func:`static_checks`: the linear analysis, the bladder's pressure ratio and the
pre-charge below the setting) and, on one record, what the simulated physics did
(:func:`record_checks`: tracking, pressures, spool, travel, the accumulator never empty, the
pre-charge below the working pressure, the pump's capacity over the record)."""
from __future__ import annotations

import math

import numpy as np

from design.control.cartesian import WITH_FEEDFORWARD, CartesianGains
from design.profiles.seastate import SeaStateProfile
from design.systems.circuits import BLADDER_MAX_RATIO, PRECHARGE_FRACTION
from design.systems.smsp import GRAVITY_M_S2, LPM, SMSPParams, Plant
from design.systems.smsp_loops import (
    ANALYSIS_GRID, AXES, closed_loop_poles, effective_damping, loop_polynomials, loop_response, margins,
    numeric_coefficients,
)
from design.contract.checks import Check, Verification  # noqa: F401  (re-exported)
from design.systems.smsp_simulate import SimulationError, Trace, simulate, simulate_payloads


def plant_loops(p: SMSPParams, gains: CartesianGains, structure: str, plant: Plant):
    """{axis: (loop numerator, loop denominator, gains, kq_ratio, w_h, zeta_h)} of one plant, numbers."""
    out = {}
    scheduled = structure == WITH_FEEDFORWARD  # the valve inversion is part of the loop
    for axis, (num, den, w_h, zeta_h, ratio) in numeric_coefficients(p, plant, scheduled).items():
        g = getattr(gains, axis)
        l_num, l_den = loop_polynomials(num, den, g)
        out[axis] = {"num": num, "den": den, "gains": g, "kq_ratio": ratio, "w_h": w_h, "zeta_h": zeta_h,
                     "loop_num": l_num, "loop_den": l_den}
    return out


def linear_checks(p: SMSPParams, gains: CartesianGains, structure: str, req) -> list[Check]:
    """Gain and phase margins, closed-loop stability and eq. 1's damping of each axis, the
    worst over the plant family (exact linear analysis)."""
    worst = {}
    for plant in req.plants():
        for axis, lp in plant_loops(p, gains, structure, plant).items():
            loop, _ = loop_response(lp["num"], lp["den"], lp["gains"], lp["kq_ratio"], ANALYSIS_GRID)
            gm, pm, w_180, w_c = margins(loop, ANALYSIS_GRID)
            poles = closed_loop_poles(lp["num"], lp["den"], lp["gains"])
            damp = effective_damping(lp["zeta_h"], lp["w_h"], lp["kq_ratio"], lp["gains"])
            for key, value, w in (("gm", gm, w_180), ("pm", pm, w_c), ("pole", float(np.max(poles.real)), math.nan),
                                  ("damp", damp, math.nan)):
                better = value > worst.get((axis, key), (math.inf,))[0] if key == "pole" else value < worst.get((axis, key), (math.inf,))[0]
                if (axis, key) not in worst or better:
                    worst[(axis, key)] = (value, plant.name, w / (2.0 * math.pi) if math.isfinite(w) else None)
    checks = []
    for axis in AXES:
        v, w, f = worst[(axis, "gm")]
        checks.append(Check(f"{axis} gain margin, all plants", v, req.gain_margin_db, "dB", v >= req.gain_margin_db, w, f))
        v, w, f = worst[(axis, "pm")]
        checks.append(Check(f"{axis} phase margin, all plants", v, req.phase_margin_deg, "deg", v >= req.phase_margin_deg, w, f))
        v, w, _ = worst[(axis, "pole")]
        checks.append(Check(f"{axis} closed loop stable (largest pole real part)", v, 0.0, "1/s", v < 0.0, w))
        v, w, _ = worst[(axis, "damp")]
        checks.append(Check(f"{axis} damping with acceleration feedback (eq. 1)", v, req.damping, "-", v >= req.damping, w))
    return checks


DESIGN_RULE_TOLERANCE_PA = 100.0
"""A design rule holds to this much: the optimiser meets its constraints only to its
feasibility tolerance, and optimize.solve counts these rules (scale 1 MPa) violated beyond
1e-4 of their scale.  An optimum that sits on a rule's bound must not fail by a few pascal."""


def design_rule_checks(p: SMSPParams) -> list[Check]:
    """The accumulator's rules the optimiser imposes at the supply setting (design.systems.smsp_design
    add_duty_constraints): a bladder takes at most BLADDER_MAX_RATIO between its pre-charge and
    the highest pressure, and the pre-charge stays below PRECHARGE_FRACTION x the setting, the
    empty table's where the setting follows the payload (the record's own working pressure is
    checked by :func:`record_checks`)."""
    p0, ps = p.accumulator_precharge_pa, p.supply_pressure_pa
    lowest = p.at_payload(0.0).supply_pressure_pa  # the empty table's setting is the lowest
    return [
        Check(f"bladder pressure ratio (p_max <= {BLADDER_MAX_RATIO:g} p0)", ps / p0, BLADDER_MAX_RATIO, "-",
              BLADDER_MAX_RATIO * p0 - ps >= -DESIGN_RULE_TOLERANCE_PA),
        Check(f"pre-charge below the supply setting (p0 <= {PRECHARGE_FRACTION:g} Ps)", p0 / 1e6,
              PRECHARGE_FRACTION * lowest / 1e6, "MPa", PRECHARGE_FRACTION * lowest - p0 >= -DESIGN_RULE_TOLERANCE_PA),
    ]


def static_checks(p: SMSPParams, gains: CartesianGains, structure: str, req) -> list[Check]:
    """Every check that needs no record: :func:`linear_checks` and :func:`design_rule_checks`."""
    return linear_checks(p, gains, structure, req) + design_rule_checks(p)


def simulation_checks(p: SMSPParams, trace: Trace, req, label: str) -> list[Check]:
    """Tracking, load pressures, spool and travel of one simulated payload."""
    heave = float(np.max(np.abs(trace.heave_error_m)))
    pitch = float(np.max(np.abs(trace.pitch_error_rad)))
    ps = trace.supply_pressure_pa
    load_low = float(np.min(trace.load_pressure_pa - req.min_load_pressure_fraction * ps))
    load_high = float(np.min(ps - trace.load_pressure_pa))
    spool = float(np.max(np.abs(trace.spool_command)))
    travel = float(np.max(np.abs(trace.mast_offset_m)))
    return [
        Check(f"heave tracking error ({label})", heave * 1e3, req.heave_tolerance_m * 1e3, "mm", heave <= req.heave_tolerance_m),
        Check(f"pitch tracking error ({label})", math.degrees(pitch), math.degrees(req.pitch_tolerance_rad), "deg",
              pitch <= req.pitch_tolerance_rad),
        Check(f"load pressure above Ps/6 ({label}), smallest margin", load_low / 1e6, 0.0, "MPa", load_low >= 0.0),
        Check(f"load pressure below Ps ({label}), smallest margin", load_high / 1e6, 0.0, "MPa", load_high >= 0.0),
        Check(f"valve within rating, largest spool command ({label})", spool, 1.0, "-", spool <= 1.0),
        Check(f"mast within travel ({label})", travel, req.heave_travel_m / 2.0, "m", travel <= req.heave_travel_m / 2.0),
    ]


def supply_checks(p: SMSPParams, trace: Trace, label: str) -> list[Check]:
    """The supply the optimiser assumed, as the simulation found it.

    * accumulator never empty: the smallest oil volume it held [L] stays above 0 (at 0 the
      bladder is fully expanded; below it the supply line decompresses, GasAccumulator);
    * pre-charge below the lowest working pressure: min over the record of
      PRECHARGE_FRACTION Ps(t) - p0 [MPa] >= 0, the optimiser's rule along its record;
    * pump capacity over the record: the mean over the record of the pump's full-power flow
      at the supply pressure of the moment (compensator open) less what the valves drew from
      the supply then (metered flow and land leakage) [L/min] >= 0.  It is the optimiser's
      "mean full-power pump flow minus land leakage >= mean supply demand" on the simulated
      pressures and flows: below 0 the pump could not sustain this duty however large the
      accumulator.
    """
    oil = float(np.min(trace.accumulator_oil_m3))
    precharge = float(np.min(PRECHARGE_FRACTION * trace.supply_pressure_pa - p.accumulator_precharge_pa))
    capacity = np.asarray(p.pump().capacity_m3_s(trace.supply_pressure_pa), dtype=float).ravel()
    surplus = float(np.mean(capacity - trace.valve_supply_flow_m3_s))
    return [
        Check(f"accumulator never empty ({label})", oil * 1e3, 0.0, "L", oil > 0.0),
        Check(f"pre-charge below the lowest working pressure ({label})", precharge / 1e6, 0.0, "MPa", precharge >= 0.0),
        Check(f"pump capacity over the record ({label})", surplus / LPM, 0.0, "L/min", surplus >= 0.0),
    ]


def payload_label(payload_kg: float) -> str:
    """The name of a payload in the checks and traces, its weight: 'payload 22 kN'."""
    return f"payload {payload_kg * GRAVITY_M_S2 / 1e3:.0f} kN"


def record_checks(p: SMSPParams, gains: CartesianGains, structure: str, req, profile: SeaStateProfile,
                  payloads_kg=None) -> tuple[list[Check], dict]:
    """The nonlinear closed loop on one record, for each payload (default: the lightest and
    the heaviest of ``req``): ([checks], {payload label: Trace}).

    The checks are :func:`simulation_checks` and :func:`supply_checks` per payload; their names
    do not depend on the record, so checks of many records can be gathered by name.  A
    simulation that does not finish gives one failed check, "closed-loop simulation completes",
    instead of that payload's checks.
    """
    checks, traces = [], {}
    payloads = payloads_kg or (min(req.payloads_kg), max(req.payloads_kg))
    try:  # every payload in one integration; a failure is run again payload by payload, to name it
        together = dict(zip(payloads, simulate_payloads(p, gains, structure, profile, payloads)))
    except SimulationError:
        together = {}
    for payload in payloads:
        label = payload_label(payload)
        try:
            trace = together[payload] if payload in together else simulate(p, gains, structure, profile, payload)
        except SimulationError as exc:
            checks.append(Check(f"closed-loop simulation completes ({label})", exc.t_reached_s, profile.duration_s, "s",
                                False, str(exc)))
            continue
        traces[label] = trace
        run = p.at_payload(payload)  # as simulate ran it: the compensator set for the payload
        checks += simulation_checks(run, trace, req, label) + supply_checks(run, trace, label)
    return checks, traces


def verify(p: SMSPParams, gains: CartesianGains, structure: str, req, duty, payloads_kg=None) -> Verification:
    """Every requirement, measured: :func:`static_checks`, and :func:`record_checks` on the
    unseen verification record (``duty.profile("verify")``) for the lightest and the heaviest
    payload (or ``payloads_kg``)."""
    checks = static_checks(p, gains, structure, req)
    more, traces = record_checks(p, gains, structure, req, duty.profile("verify"), payloads_kg)
    return Verification(checks + more, traces)
