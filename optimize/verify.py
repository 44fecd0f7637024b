"""Verification of an SMSP design: the nonlinear closed loop on an unseen record, plus exact
linear margins and closed-loop poles of every plant.  Pass or fail per requirement."""
from __future__ import annotations

import math

import numpy as np

from design.control.cartesian import WITH_FEEDFORWARD, CartesianGains
from design.systems.smsp import SMSPParams, Plant
from design.systems.smsp_loops import (
    ANALYSIS_GRID, AXES, closed_loop_poles, effective_damping, loop_polynomials, loop_response, margins,
    numeric_coefficients,
)
from optimize.checks import Check, Verification  # noqa: F401  (re-exported)
from optimize.simulate import SimulationError, Trace, simulate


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


def simulation_checks(p: SMSPParams, trace: Trace, req, label: str) -> list[Check]:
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


def verify(p: SMSPParams, gains: CartesianGains, structure: str, req, duty, payloads_kg=None) -> Verification:
    """Every requirement, measured: linear checks on the plant family, nonlinear simulation
    of the unseen verification record for the lightest and the heaviest payload."""
    profile = duty.profile("verify")
    checks = linear_checks(p, gains, structure, req)
    traces = {}
    for payload in payloads_kg or (min(req.payloads_kg), max(req.payloads_kg)):
        label = f"payload {payload * 9.80665 / 1e3:.0f} kN"
        try:
            trace = simulate(p, gains, structure, profile, payload)
        except SimulationError as exc:
            checks.append(Check(f"closed-loop simulation completes ({label})", exc.t_reached_s, profile.duration_s, "s",
                                False, str(exc)))
            continue
        traces[label] = trace
        checks += simulation_checks(p, trace, req, label)
    return Verification(checks, traces)
