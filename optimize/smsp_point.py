"""One SMSP design point as studies need it: co-design solve, then the nonlinear verification,
flattened into one row (SI and display units in the column names)."""
from __future__ import annotations

import math
import time

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams
from optimize.smsp import (DesignMargins, HARDWARE_VARIABLES, InfeasibleRequirements, SMSPDuty, SMSPProblem, SMSPRequirements,
                           decision_variables, optimize)
from optimize.solve import SolverOptions
from optimize.verify import verify

DESIGN_PREFIX = "x."  # design values in a row: "x.bore_m", ... (SI)


def design_from_row(row: dict | None) -> dict | None:
    """The decision values stored in a row, for a warm start (None if the row has none)."""
    if not row:
        return None
    values = {k[len(DESIGN_PREFIX):]: v for k, v in row.items() if k.startswith(DESIGN_PREFIX)}
    if not values or any(v is None or not math.isfinite(v) for v in values.values()):
        return None
    return values


def codesign_point(params: SMSPParams, req: SMSPRequirements, duty: SMSPDuty, *, structure: str = WITH_FEEDFORWARD,
                   objective: str = "pump_power", bounds: dict | None = None, initial: dict | None = None,
                   options: SolverOptions | None = None, run_verification: bool = True,
                   margins: DesignMargins | None = None) -> dict:
    """Solve and verify one design point; never raises for an infeasible or failed design,
    the row says what happened (``status``, ``reason``, ``verified``, ``failed_checks``)."""
    options = options or SolverOptions(max_wall_time_s=300.0)
    problem = SMSPProblem(params, req, duty, structure, margins=margins or DesignMargins(), objective=objective,
                          bounds=dict(bounds or {}))
    row: dict = {"status": "", "solved": False, "verified": False, "reason": ""}
    start = time.perf_counter()
    try:
        problem.variables()  # bounds outside the design space raise ValueError here, before any work
        outcome = optimize(problem, options, initial)
    except (InfeasibleRequirements, ValueError) as exc:
        row.update(status="infeasible requirements", reason=str(exc))
        row.update({f"{DESIGN_PREFIX}{v.name}": math.nan for v in decision_variables(req, structure)})
        return row
    s = outcome.solve
    row.update(status=s.status, solved=bool(s.success), iterations=s.iterations, _solve_time_s=s.wall_time_s,
               attempts="; ".join(outcome.attempts))
    row["objective"] = s.objective
    row["pump_power_kw"] = outcome.params.pump_power_w / 1e3
    row["accumulator_volume_l"] = outcome.params.accumulator_volume_m3 * 1e3
    row["supply_pressure_mpa"] = outcome.params.supply_pressure_pa / 1e6
    row["bore_mm"] = outcome.params.bore_m * 1e3
    row["valve_rated_flow_l_min"] = outcome.params.valve_rated_flow_m3_s * 6e4
    row["energy_kwh_per_h"] = outcome.outputs.get("energy_kwh_per_h", math.nan)
    row["binding"] = "; ".join(c.name for c in s.constraints if c.binding)
    row["violated"] = "; ".join(f"{c.name} by {-c.worst_margin:.3g} {c.unit} at {c.worst_label}"
                                for c in s.constraints if c.violated)
    row["variables_at_bounds"] = "; ".join(s.at_bounds)
    for name, value in s.values.items():
        row[f"{DESIGN_PREFIX}{name}"] = value
    row["_multipliers"] = {c.name: c.multiplier_sum for c in s.constraints}
    row["_bound_multipliers"] = dict(s.bound_multipliers)
    if not s.success:
        row["reason"] = f"solver: {s.status}" + (f"; violated: {row['violated']}" if row["violated"] else "")
    if run_verification:
        v = verify(outcome.params, outcome.gains, structure, req, duty)
        row["verified"] = bool(v.passed)
        row["failed_checks"] = "; ".join(f"{c.requirement} ({c.measured:.4g} {c.unit}, limit {c.limit:.4g})" for c in v.failed)
        for c in v.checks:
            if c.requirement.startswith("heave tracking error"):
                row["verified_heave_error_mm"] = max(row.get("verified_heave_error_mm", 0.0), c.measured)
            if c.requirement.startswith("pitch tracking error"):
                row["verified_pitch_error_deg"] = max(row.get("verified_pitch_error_deg", 0.0), c.measured)
        if not v.passed and not row["reason"]:
            row["reason"] = "verification: " + row["failed_checks"]
    row["_wall_time_s"] = time.perf_counter() - start
    return row


def hardware_summary(row: dict) -> str:
    if not row.get("status") or row.get("status") == "infeasible requirements":
        return "-"
    return (f"{row['pump_power_kw']:.1f} kW, {row['accumulator_volume_l']:.1f} L, {row['supply_pressure_mpa']:.1f} MPa, "
            f"bore {row['bore_mm']:.1f} mm, valve {row['valve_rated_flow_l_min']:.0f} L/min")


__all__ = ["codesign_point", "design_from_row", "hardware_summary", "DESIGN_PREFIX", "HARDWARE_VARIABLES"]
