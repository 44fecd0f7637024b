"""The cost of robustness (issue "Designs that hold for the sea state"): each way of making the
SMSP optimum hold on records it never saw, against the one-record design it replaces.

For SS5 / destroyer / time scale 0.5 each method is solved cold from the default start and
certified on the same 50 unseen records (seeds 1001-1050, 150 s each, both payloads); the table
gives records passed, the exact 95 % lower bound, the hardware and the solve's time and
iterations, and each pump against the duty's physical lower bound.  The baseline is the
one-record design with one supply setting for both payloads, the 0.5 MPa reserves and no
secondary criterion (the formulation of 9ee7807), measured in the same run.

    .venv/bin/python benchmarks/robustness.py [--only NAME ...] [--records 50] [--workers 2]
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design.control.cartesian import WITH_FEEDFORWARD  # noqa: E402
from design.systems.smsp import SMSPParams  # noqa: E402
from optimize.result_file import write_json_atomic  # noqa: E402
from optimize.smsp import DesignMargins, SMSPDuty, SMSPProblem, SMSPRequirements, optimize  # noqa: E402
from optimize.smsp_certify import certify_design  # noqa: E402
from optimize.solve import SolverOptions  # noqa: E402

OUT = Path("results/benchmarks/robustness.json")

# the formulation before the supply followed the payload: one setting, the pump sized for the
# design record's own demand, the one pressure reserve on every pressure row
ONE_SETTING = {"bounds": {"empty_table_supply_fraction": (1.0, 1.0)}, "duty": {"demand_records": 0},
               "margins": {"supply_reserve_pa": None, "precharge_reserve_pa": 0.0}}

# name: (what it is, changes to the default problem: duty, margins, bounds, supply tie-break [kW/MPa])
METHODS = {
    "one_record": ("one design record, one supply setting, default reserves, no secondary criterion (the baseline)",
                   {**ONE_SETTING, "tie_break": 0.0}),
    "supply_tie_break": ("one record; of the least-pump designs the one with the highest lowest supply", ONE_SETTING),
    "scenarios_3": ("three design records at once (scenario constraints), supply tie-break",
                    {**ONE_SETTING, "duty": {"demand_records": 0, "design_records": 3}}),
    "coincident_peaks": ("one record; supply held above the record's highest load at every sample, tie-break",
                         {**ONE_SETTING, "margins": {"supply_reserve_pa": None, "precharge_reserve_pa": 0.0,
                                                     "coincident_peaks": True}}),
    "per_payload_setting": ("the supply set per payload (seeds/000 sec. 4), pump for the design record's demand",
                            {"duty": {"demand_records": 0},
                             "margins": {"supply_reserve_pa": None, "precharge_reserve_pa": 0.0}}),
    "per_payload_supply_reserve": ("per-payload setting and a 2 MPa supply reserve, pump for the design record's demand",
                                   {"duty": {"demand_records": 0}, "margins": {"precharge_reserve_pa": 0.0}}),
    "certified_default": ("per-payload setting, 2 MPa supply reserve, pump for the sea state's 0.999 demand "
                          "quantile, 1 MPa pre-charge reserve (the default)", {}),
}


def run_method(name: str, records: int, workers: int) -> dict:
    what, changes = METHODS[name]
    req, params = SMSPRequirements(), SMSPParams()
    duty = replace(SMSPDuty(), **changes.get("duty", {}))
    problem = SMSPProblem(params, req, duty, WITH_FEEDFORWARD, margins=replace(DesignMargins(), **changes.get("margins", {})),
                          bounds=dict(changes.get("bounds", {})))
    if "tie_break" in changes:
        problem = replace(problem, supply_tie_break_kw_per_mpa=changes["tie_break"])
    started = time.perf_counter()
    outcome = optimize(problem, SolverOptions(max_iterations=1000))
    solve_s = time.perf_counter() - started
    p = outcome.params
    row = {"method": name, "what": what, "status": outcome.solve.status, "iterations": outcome.solve.iterations,
           "solve_s": solve_s, "pump_kw": p.pump_power_w / 1e3, "accumulator_l": p.accumulator_volume_m3 * 1e3,
           "valve_l_min": p.valve_rated_flow_m3_s * 6e4, "supply_mpa": p.supply_pressure_pa / 1e6,
           "empty_table_supply_mpa": p.at_payload(0.0).supply_pressure_pa / 1e6, "bore_mm": p.bore_m * 1e3}
    started = time.perf_counter()
    cert = certify_design(p, outcome.gains, WITH_FEEDFORWARD, req, duty, records, workers=workers, stop_early=False)
    row.update(certify_s=time.perf_counter() - started, passed=cert.every.passed, records=len(cert.seeds),
               lower_bound=cert.every.lower_bound, certified=cert.passed, worst_seed=cert.worst_seed,
               failing=[t.requirement for t in cert.tallies if t.passed < t.records])
    return row


def physical_lower_bound_kw(records: int) -> float:
    """The duty's physical lower bound on pump power [kW]: the largest, over the certification
    records, of the mean positive mechanical power of the 22 kN table's heave and pitch
    (design.systems.circuits.lower_bound_w); no drive, however lossless, installs less and
    still moves every record."""
    from design.systems.circuits import Motion, lower_bound_w

    duty, req, p = SMSPDuty(), SMSPRequirements(), SMSPParams()
    heavy = max(req.payloads_kg)
    return max(lower_bound_w(p, Motion.from_profile(duty.profile("verify", s), duty.duty_dt_s), heavy)
               for s in duty.verify_seeds(records)) / 1e3


def table(rows: list[dict]) -> str:
    head = ("| method | records passed | P(pass) >= | pump kW | accumulator L | valve L/min | supply MPa (empty table) "
            "| bore mm | solve s | iterations | status |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    lines = [head]
    for r in rows:
        lines.append(f"| {r['method']} | {r['passed']}/{r['records']} | {r['lower_bound']:.3f} | {r['pump_kw']:.2f} | "
                     f"{r['accumulator_l']:.1f} | {r['valve_l_min']:.0f} | {r['supply_mpa']:.2f} ({r['empty_table_supply_mpa']:.2f}) | "
                     f"{r['bore_mm']:.1f} | {r['solve_s']:.0f} | "
                     f"{r['iterations']} | {r['status']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", choices=sorted(METHODS), default=None)
    ap.add_argument("--records", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    rows = []
    for name in args.only or list(METHODS):
        print(f"robustness: {name} ...", flush=True)
        rows.append(run_method(name, args.records, args.workers))
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    base = next((r for r in rows if r["method"] == "one_record"), None)
    if base is not None:
        for r in rows:
            r["pump_vs_one_record"] = r["pump_kw"] / base["pump_kw"]
            r["solve_time_vs_one_record"] = r["solve_s"] / base["solve_s"]
    bound = physical_lower_bound_kw(args.records)
    write_json_atomic(OUT, {"rows": rows, "physical_lower_bound_kw": bound})
    print(table(rows))
    print(f"duty's physical lower bound on pump power (largest mean positive mechanical power over the "
          f"{args.records} records, 22 kN): {bound:.2f} kW")
    for r in rows:
        print(f"  {r['method']}: pump {r['pump_kw'] / bound:.2f} x the lower bound"
              + (f", {r['pump_vs_one_record']:.2f} x the one-record design" if "pump_vs_one_record" in r else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
