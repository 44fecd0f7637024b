"""One SMSP design point of a study on the one path, flattened into a row (SI and display units in
the column names): :func:`solve_point` builds the point's Case (design.systems.smsp_system.case_of)
and runs optimize.system_run.design_and_certify, the road of ``hyde optimize smsp``, so that a
study point and the command give one answer for one case."""
from __future__ import annotations

import math
import time

from design.contract.schema import load_config
from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp_design import InfeasibleRequirements
from design.systems.smsp_reserves import describe_margins
from design.systems.smsp_system import SYSTEM, case_of, design_parts
from optimize.solve import SolverOptions
from optimize.system_run import CANNOT_BE_MET, CERTIFIED, design_and_certify, solve_to_verdict

DESIGN_PREFIX = "x."  # design values in a row: "x.bore_m", ... (SI)
MAX_ITERATIONS = SolverOptions().max_iterations
"""The SMSP studies' iteration limit: hyde optimize's (400), so that a study point and the command
give one answer for one case (SLSQP's hardest batch case took 208)."""
MARGIN_RETRIES = 2  # re-solves with tightened margins after a failed certification
QUICK_MARGIN_RETRIES = 0  # a study's --quick run is a smoke run: each retry costs a solve and a certification
INFEASIBLE = "infeasible requirements"  # the status of a point that cannot be met


def load_config_dict(path) -> dict:
    """The tables of a TOML configuration checked against the SMSP's declarations ([parameters],
    [requirements], [duty]: the file ``hyde optimize smsp --config`` reads), as section -> key ->
    value; {} without a path."""
    if not path:
        return {}
    return load_config(path, {"parameters": SYSTEM.Parameters.fields(), "requirements": SYSTEM.Requirements.fields(),
                              "duty": SYSTEM.Duty.fields()})


def parts_of_config(config: dict, where: str = "configuration"):
    """(SMSPParams, SMSPRequirements, SMSPDuty) of a configuration's tables over the declared
    defaults; a study takes its structure, objective and reserves from its own points."""
    case = SYSTEM.case_from_tables(config, where)
    hardware = case.parameters.hardware()
    return hardware, case.requirements.smsp(hardware), case.duty.smsp()


def design_from_row(row: dict | None) -> dict | None:
    """The decision values stored in a row, for a warm start (None if the row has none)."""
    if not row:
        return None
    values = {k[len(DESIGN_PREFIX):]: v for k, v in row.items() if k.startswith(DESIGN_PREFIX)}
    if not values or any(v is None or not math.isfinite(v) for v in values.values()):
        return None
    return values


def solve_point(params, req, duty, *, structure: str = WITH_FEEDFORWARD, objective: str = "pump_power",
                bounds: dict | None = None, initial: dict | None = None, options: SolverOptions | None = None,
                run_verification: bool = True, margins=None, margin_retries: int = MARGIN_RETRIES,
                records: int | None = None, certify_options: dict | None = None) -> dict:
    """Solve and certify one point (design_and_certify; with ``run_verification`` False only the
    solve, its refinement, relaxed problem and fallback: solve_to_verdict); never raises for a
    case that cannot be met or a failed solve, the row says what happened (``status``, ``reason``,
    ``verified``, ``failed_checks``).  ``bounds`` may only fix hardware variables (equal bounds):
    they become the case's ``fixed_hardware`` at that value."""
    start = time.perf_counter()
    fixed = {}
    for name, (low, high) in (bounds or {}).items():
        if low != high:
            raise ValueError(f"bounds[{name!r}] = ({low!r}, {high!r}): a study point may only fix a hardware variable")
        fixed[name] = low
    row: dict = {"status": "", "solved": False, "verified": False, "reason": "", "margin_retries": 0, "margin_history": ""}
    try:
        case = case_of(params.with_values(**fixed), req, duty, structure, margins=margins, objective=objective,
                       fixed=tuple(fixed))
        options = options or SolverOptions(max_iterations=MAX_ITERATIONS)
        if run_verification:
            design = design_and_certify(SYSTEM, case, options, records=records, retries=margin_retries, initial=initial,
                                        **(certify_options or {}))
        else:
            design = solve_to_verdict(SYSTEM, case, options, initial)
    except (InfeasibleRequirements, ValueError) as exc:  # shown before any solve (solve_to_verdict raises it)
        row.update(status=INFEASIBLE, reason=str(exc), _wall_time_s=time.perf_counter() - start)
        return row
    if design.solve is None:  # the one path's "cannot be met" shown before any solve
        row.update(status=INFEASIBLE, verdict=design.verdict, reason=design.reason.removeprefix("shown before any solve: "),
                   _wall_time_s=time.perf_counter() - start)
        return row
    row.update(point_row(design))
    row["_wall_time_s"] = time.perf_counter() - start
    return row


def point_row(design) -> dict:
    """The row of a Design of the SMSP (optimize.system_run.Design)."""
    s, cert = design.solve, design.certification
    solved_case = design.refined_case or design.case  # the reserves and the refined grid it was solved with
    margins = solved_case.requirements.margins()
    p, _ = design_parts(design.case, design.values)
    retries = 0
    if cert is not None and cert.seeds:
        retries = (len(design.shaping_seeds) - design.case.duty.design_records) // len(cert.seeds)
    row = {"status": INFEASIBLE if design.verdict == CANNOT_BE_MET else s.status,
           "solved": bool(s.success) and design.verdict != CANNOT_BE_MET, "verified": design.verdict == CERTIFIED,
           "verdict": design.verdict, "reason": "" if design.verdict == CERTIFIED else design.reason,
           "margin_retries": retries, "margins": describe_margins(margins), "_tracking_fraction": margins.tracking_fraction,
           "iterations": s.iterations, "_solve_time_s": s.wall_time_s, "attempts": "; ".join(design.attempts),
           "objective": s.objective, "pump_power_kw": p.pump_power_w / 1e3,
           "accumulator_volume_l": p.accumulator_volume_m3 * 1e3, "supply_pressure_mpa": p.supply_pressure_pa / 1e6,
           "empty_table_supply_mpa": p.at_payload(0.0).supply_pressure_pa / 1e6, "bore_mm": p.bore_m * 1e3,
           "valve_rated_flow_l_min": p.valve_rated_flow_m3_s * 6e4,
           "energy_kwh_per_h": design.outputs.get("energy_kwh_per_h", math.nan),
           "binding": "; ".join(c.name for c in s.constraints if c.binding),
           "violated": "; ".join(f"{c.name} by {-c.worst_margin:.3g} {c.unit} at {c.worst_label}"
                                 for c in s.constraints if c.violated),
           "variables_at_bounds": "; ".join(s.at_bounds),
           "_multipliers": {c.name: c.multiplier_sum for c in s.constraints},
           "_bound_multipliers": dict(s.bound_multipliers)}
    row.update({f"{DESIGN_PREFIX}{name}": value for name, value in design.values.items()})
    if cert is not None:
        failed = [c for c in list(cert.static) + list(cert.worst_checks) if not c.passed]
        row.update(records=len(cert.seeds), records_passed=cert.every.passed,
                   pass_probability_lower_bound=cert.every.lower_bound, worst_record_seed=cert.worst_seed,
                   failed_checks="; ".join(f"{c.requirement} ({c.measured:.4g} {c.unit}{_at_frequency(c)}, "
                                           f"limit {c.limit:.4g})" for c in failed))
        for axis, unit in (("heave", "mm"), ("pitch", "deg")):
            worst = [t.worst_value for t in cert.tallies if t.requirement.startswith(f"{axis} tracking error")]
            if worst:
                row[f"verified_{axis}_error_{unit}"] = max(worst)
    return row


def _at_frequency(check) -> str:
    return f" at {check.frequency_hz:.3g} Hz" if check.frequency_hz is not None else ""


def margin_note(row: dict) -> str:
    """What a summary table says about the reserves of a point: nothing for the defaults."""
    n = int(row.get("margin_retries") or 0)
    return f"re-solved {n}x with {row.get('margins', '')}" if n else ""


def hardware_summary(row: dict) -> str:
    """A row's hardware in one line (pump kW, accumulator L, supply MPa, bore mm, valve L/min); "-"
    for a row with no solve (no status, or infeasible requirements)."""
    if not row.get("status") or row.get("status") == INFEASIBLE:
        return "-"
    return (f"{row['pump_power_kw']:.1f} kW, {row['accumulator_volume_l']:.1f} L, {row['supply_pressure_mpa']:.1f} MPa, "
            f"bore {row['bore_mm']:.1f} mm, valve {row['valve_rated_flow_l_min']:.0f} L/min")
