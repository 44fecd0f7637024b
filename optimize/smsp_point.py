"""One SMSP design point as studies need it: co-design solve, then the nonlinear verification,
flattened into one row (SI and display units in the column names)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams
from optimize.smsp import (CodesignOutcome, DesignMargins, HARDWARE_VARIABLES, InfeasibleRequirements, SMSPDuty, SMSPProblem,
                           SMSPRequirements, decision_variables, optimize)
from design.systems.smsp_reserves import SPOOL_RESERVE_PER_EXCESS, describe_margins, tightened_margins  # noqa: F401
from optimize.codesign import WALL_TIME_STATUSES, after_retry, fallback_options
from optimize.relaxed import shortfall_verdict
from optimize.solve import SolverOptions
from optimize.smsp_certify import certify_design

DESIGN_PREFIX = "x."  # design values in a row: "x.bore_m", ... (SI)


def design_from_row(row: dict | None) -> dict | None:
    """The decision values stored in a row, for a warm start (None if the row has none)."""
    if not row:
        return None
    values = {k[len(DESIGN_PREFIX):]: v for k, v in row.items() if k.startswith(DESIGN_PREFIX)}
    if not values or any(v is None or not math.isfinite(v) for v in values.values()):
        return None
    return values


SMSP_MAX_ITERATIONS = 600
"""The SMSP co-design's iteration limit, the same for hyde optimize smsp and every SMSP study, so
that a case gives one answer whichever command asks (SLSQP's hardest batch case took 208)."""
MARGIN_RETRIES = 2  # re-solves with tightened margins after a failed verification
QUICK_MARGIN_RETRIES = 0  # a study's --quick run is a smoke run: each retry costs a solve and a certification


def codesign_point(params: SMSPParams, req: SMSPRequirements, duty: SMSPDuty, *, structure: str = WITH_FEEDFORWARD,
                   objective: str = "pump_power", bounds: dict | None = None, initial: dict | None = None,
                   options: SolverOptions | None = None, run_verification: bool = True,
                   margins: DesignMargins | None = None, margin_retries: int = MARGIN_RETRIES,
                   records: int | None = None, certify_options: dict | None = None, keep_objects: bool = False) -> dict:
    """Solve and certify one design point; never raises for an infeasible or failed design,
    the row says what happened (``status``, ``reason``, ``verified``, ``failed_checks``).

    ``verified`` means certified on ``records`` unseen records (default: the duty's
    ``verify_records``; ``optimize.certify``); the row
    carries the records passed, the bound and the worst record.  A solved design that fails is
    solved again, from itself, with the margins the failed checks of its worst record call for
    (:func:`tightened_margins`), at most ``margin_retries`` times; the row is the last
    attempt's and ``margin_retries`` / ``margins`` say what was used.  A retry is certified on
    records after those of the certifications before it: a record whose failure shaped the design
    never counts in the P(pass) that certifies it (``_shaping_seeds`` with ``keep_objects``).

    ``certify_options`` (target, workers, scheduler, progress) go to the certification;
    ``keep_objects`` keeps the last attempt's ``_outcome`` (the CodesignOutcome) and ``_cert``
    (the Certification) in the row, for a caller that writes a result file (hyde optimize smsp).
    """
    margins = margins or DesignMargins()
    # a design that can still be solved again is certified on every record: its reserves then
    # answer the worst of them, not the first that failed (at the default target that is one)
    certify_options = dict(certify_options or {})
    row = _solve_and_verify(params, req, duty, structure, objective, bounds, initial, options, run_verification, margins,
                            records, stop_early=margin_retries == 0, certify_options=certify_options)
    history = [row.get("failed_checks", "")]
    shaping = []  # seeds of the certifications whose failure led to a retry
    for attempt in range(1, margin_retries + 1):
        if row["verified"] or not row["solved"] or not run_verification:
            break
        margins = tightened_margins(margins, row["_failed"])
        if margins is None:
            break
        if certify_options.get("progress"):
            certify_options["progress"](f"re-solving from this optimum with {describe_margins(margins)}; it is certified "
                                        f"on records not used so far")
        shaping += row.get("_cert_seeds", [])
        retry = _solve_and_verify(params, req, duty, structure, objective, bounds, design_from_row(row), options, True,
                                  margins, records, stop_early=attempt == margin_retries,
                                  certify_options=certify_options, verify_offset=len(shaping))
        retry["_wall_time_s"] += row["_wall_time_s"]
        history.append(retry.get("failed_checks", "") if retry["solved"] else f"not solved ({retry['status']})")
        summary = " | ".join(f"attempt {i + 1}: {h or 'verified'}" for i, h in enumerate(history))
        if not retry["solved"]:  # the tighter problem has no solution: keep the solved design
            row.update(margin_history=summary, _wall_time_s=retry["_wall_time_s"])
            break
        retry.update(margin_retries=attempt, margin_history=summary)
        row = retry
    row.pop("_failed", None)
    row.pop("_cert_seeds", None)
    if keep_objects:
        row["_shaping_seeds"] = duty.design_seeds_list() + shaping
    else:
        row.pop("_outcome", None)
        row.pop("_cert", None)
    return row


@dataclass
class _Solved:
    """The co-design solve of a point and, when it failed with requirements violated, the relaxed
    problem's answer (``optimize.relaxed.shortfall_verdict``: a shortfall, "" when it meets every
    requirement, None when it did not converge)."""

    outcome: CodesignOutcome
    verdict: str | None = None
    relaxed: bool = False  # whether the relaxed problem was asked


def _solve(problem: SMSPProblem, options: SolverOptions, initial: dict | None) -> _Solved:
    """The solver of ``options`` alone; when it fails with requirements violated, the relaxed
    problem from where it stopped, and the fallback solver (``optimize.codesign.fallback_options``)
    only if that finds no shortfall.  The relaxed problem goes first because it is cheap and the
    fallback is not: at the energy front's 17 MPa point SLSQP failed in 19 s, the relaxed problem
    found the shortfall in 16 s, and Ipopt's limited-memory fallback ran past the 900 s safety
    limit (BENCHMARKS.md, "The SMSP Pareto study rerun")."""
    first = optimize(problem, options, initial, fallback_exact=False)
    s = first.solve
    if s.success or s.status in WALL_TIME_STATUSES:
        return _Solved(first)
    solved = _Solved(first)
    if s.violated:
        solved = _Solved(first, shortfall_verdict(problem, s, options), True)
    again = fallback_options(problem, options)
    if solved.verdict or again is None:
        return solved
    retry = optimize(problem, again, initial, fallback_exact=False)
    retry = replace(retry, solve=after_retry(s, retry.solve), attempts=list(first.attempts) + list(retry.attempts))
    r = retry.solve
    if not solved.relaxed and not r.success and r.status not in WALL_TIME_STATUSES and r.violated:
        return _Solved(retry, shortfall_verdict(problem, r, options), True)
    return _Solved(retry, solved.verdict, solved.relaxed)


def _solve_and_verify(params, req, duty, structure, objective, bounds, initial, options, run_verification,
                      margins: DesignMargins, records: int | None = None, stop_early: bool = True,
                      certify_options: dict | None = None, verify_offset: int = 0) -> dict:
    options = options or SolverOptions()
    problem = SMSPProblem(params, req, duty, structure, margins=margins, objective=objective,
                          bounds=dict(bounds or {}))
    row: dict = {"status": "", "solved": False, "verified": False, "reason": "", "margin_retries": 0,
                 "margins": describe_margins(margins), "margin_history": "", "_tracking_fraction": margins.tracking_fraction,
                 "_failed": []}
    start = time.perf_counter()
    try:
        problem.variables()  # bounds outside the design space raise ValueError here, before any work
        solved = _solve(problem, options, initial)
    except (InfeasibleRequirements, ValueError) as exc:
        row.update(status="infeasible requirements", reason=str(exc))
        row.update({f"{DESIGN_PREFIX}{v.name}": math.nan for v in decision_variables(req, structure)})
        row["_wall_time_s"] = time.perf_counter() - start
        return row
    outcome, s = solved.outcome, solved.outcome.solve
    row["_outcome"] = outcome
    row.update(status=s.status, solved=bool(s.success), iterations=s.iterations, _solve_time_s=s.wall_time_s,
               attempts="; ".join(outcome.attempts))
    row["objective"] = s.objective
    row["pump_power_kw"] = outcome.params.pump_power_w / 1e3
    row["accumulator_volume_l"] = outcome.params.accumulator_volume_m3 * 1e3
    row["supply_pressure_mpa"] = outcome.params.supply_pressure_pa / 1e6
    row["empty_table_supply_mpa"] = outcome.params.at_payload(0.0).supply_pressure_pa / 1e6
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
        if solved.verdict:  # infeasible here, and the relaxed problem says it is the requirements
            row.update(status="infeasible requirements", reason=f"{solved.verdict} (the co-design solve: {s.status})",
                       attempts=row["attempts"] + "; then the relaxed problem")
            row["_wall_time_s"] = time.perf_counter() - start
            return row
        if solved.relaxed:
            row["reason"] += ("; the relaxed problem meets every violated requirement: the solve failed, not the "
                              "requirements" if solved.verdict == "" else "; the relaxed problem did not converge either")
    if run_verification:
        # an unsolved design is not solved again with other margins: its first failed record decides
        cert_duty = replace(duty, verify_seed=duty.verify_seed + verify_offset)
        cert = certify_design(outcome.params, outcome.gains, structure, req, cert_duty, records,
                              stop_early=stop_early or not s.success, **(certify_options or {}))
        row["_cert"], row["_cert_seeds"] = cert, list(cert.seeds)
        failed = [c for c in list(cert.static) + list(cert.worst_checks) if not c.passed]
        row["verified"] = bool(cert.passed)
        row.update(records=len(cert.seeds), records_passed=cert.every.passed,
                   pass_probability_lower_bound=cert.every.lower_bound, worst_record_seed=cert.worst_seed)
        row["failed_checks"] = "; ".join(f"{c.requirement} ({c.measured:.4g} {c.unit}{_at_frequency(c)}, limit {c.limit:.4g})"
                                         for c in failed)
        for t in cert.tallies:
            if t.requirement.startswith("heave tracking error"):
                row["verified_heave_error_mm"] = max(row.get("verified_heave_error_mm", 0.0), t.worst_value)
            if t.requirement.startswith("pitch tracking error"):
                row["verified_pitch_error_deg"] = max(row.get("verified_pitch_error_deg", 0.0), t.worst_value)
        row["_failed"] = failed
        if not cert.passed and not row["reason"]:
            row["reason"] = "verification: " + row["failed_checks"]
    row["_wall_time_s"] = time.perf_counter() - start
    return row


def _at_frequency(check) -> str:
    return f" at {check.frequency_hz:.3g} Hz" if check.frequency_hz is not None else ""


def margin_note(row: dict) -> str:
    """What a summary table says about the reserves of a point: nothing for the defaults."""
    n = int(row.get("margin_retries") or 0)
    history = row.get("margin_history") or ""
    if n == 0 and not history:
        return ""
    head = f"re-solved {n}x with {row.get('margins', '')}" if n else "tighter reserves had no solution"
    return f"{head} ({history})"


def hardware_summary(row: dict) -> str:
    """A row's hardware in one line (pump kW, accumulator L, supply MPa, bore mm, valve L/min); "-"
    for a row with no solve (no status, or infeasible requirements)."""
    if not row.get("status") or row.get("status") == "infeasible requirements":
        return "-"
    return (f"{row['pump_power_kw']:.1f} kW, {row['accumulator_volume_l']:.1f} L, {row['supply_pressure_mpa']:.1f} MPa, "
            f"bore {row['bore_mm']:.1f} mm, valve {row['valve_rated_flow_l_min']:.0f} L/min")


__all__ = ["codesign_point", "design_from_row", "hardware_summary", "margin_note", "DESIGN_PREFIX", "HARDWARE_VARIABLES"]
