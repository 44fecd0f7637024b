"""The main job behind ``make demo``: the paper's SMSP design against hyde's co-designed optimum.

Sea state 5, destroyer, time scaling 0.5 (the paper's 0.4 g case).  Three designs, each
certified in the nonlinear closed loop on ``records`` sea-state records the optimiser never
saw (``optimize.certify``: records passed, the worst record, the exact 95 % lower bound on
the probability that a record of this duty passes):

1. the paper's hardware (90 kW, 114 L, 13.8 MPa, 8.3 cm bore) with eq. 11's feedback, tuned
   the paper's way;
2. the same hardware with hyde's feedforward controller;
3. hardware and controller co-designed and certified on the one path
   (optimize.system_run.design_and_certify with design.systems.smsp_system: SLSQP, the margin
   grid refined, the relaxed problem if it fails, margin retries), as ``hyde optimize smsp``.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

from design.control.cartesian import FEEDBACK_ONLY, WITH_FEEDFORWARD
from design.systems.smsp import paper_style_gains, with_unit_feedforward
from design.systems.smsp_design import design_values, prefetch_demand
from design.systems.smsp_system import SYSTEM, Requirements, design_parts
from optimize.certify import DEFAULT_RECORDS, default_target, scheduler_map, shared_workers
from optimize.result_file import write_json_atomic
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
from optimize.system_run import CANNOT_BE_MET, FAILED, Design, certify_design, design_and_certify, result_data
from studies.console import check_workers, preflight
from studies.plots import tracking_figure


def say(msg=""):
    """Print a line at once."""
    print(msg, flush=True)


def _worst(cert, prefix: str) -> float:
    tallies = [t for t in cert.tallies if t.requirement.startswith(prefix)]
    return max(t.worst_value for t in tallies) if tallies else float("nan")


def _row(name, p, cert):
    verdict = "PASS" if cert.passed else "FAIL"
    return (f"{name:34s} {p.pump_power_w / 1e3:7.1f} {p.accumulator_volume_m3 * 1e3:7.1f} "
            f"{p.supply_pressure_pa / 1e6:7.2f} {p.bore_m * 1e3:6.1f} {p.valve_rated_flow_m3_s * 6e4:7.0f} "
            f"{_worst(cert, 'heave tracking'):9.2f} {_worst(cert, 'pitch tracking'):8.4f} "
            f"{cert.every.passed:3d}/{len(cert.seeds):<3d} {cert.every.lower_bound:6.3f}  {verdict}")


def paper_design(structure: str) -> Design:
    """The paper's hardware with eq. 11's gains (feedback) or with hyde's feedforward added."""
    case = SYSTEM.case(requirements=Requirements(structure=structure))
    paper = case.parameters.hardware()
    gains = paper_style_gains(paper)
    if structure == WITH_FEEDFORWARD:
        gains = with_unit_feedforward(gains, paper)
    names = {v.name for v in SYSTEM.variables(case)}
    return Design(SYSTEM.name, case, {k: v for k, v in design_values(paper, gains).items() if k in names})


def main(out: Path, max_time_s: float = SAFETY_WALL_TIME_S, records: int = DEFAULT_RECORDS,
         workers: int | None = None) -> int:
    """Run the demo into out: exit code 0 when the co-design solve converged and every design was
    certified or refused; the verdicts themselves are printed and stored, not hidden in the code."""
    out = Path(out)
    workers = check_workers(workers or min(4, os.cpu_count() or 1), None)
    preflight(out, records, default_target(records))
    case = SYSTEM.case()
    say("hyde demo: SMSP heave/pitch masts, sea state 5, destroyer, time scale 0.5 (seeds/000)")
    designs = [("paper design, eq. 11 feedback", paper_design(FEEDBACK_ONLY)),
               ("paper hardware, feedforward", paper_design(WITH_FEEDFORWARD))]
    started = time.perf_counter()
    with shared_workers(workers) as scheduler:
        say(f"  [1/2] co-designing on {case.duty.design_records} design record(s) ...")
        # the pump rows' training records, on the workers
        prefetch_demand(case.duty.smsp(), case.parameters.mast_spacing_m, scheduler_map(scheduler, workers))
        options = SolverOptions(max_wall_time_s=max_time_s, progress_every=10)
        optimum = design_and_certify(SYSTEM, case, options, records=records, workers=workers, scheduler=scheduler,
                                     progress=lambda line: say(f"        {line}"))
        say(f"        {'; '.join(optimum.attempts)}; {optimum.solve.wall_time_s:.1f} s")
        if optimum.verdict in (FAILED, CANNOT_BE_MET) or optimum.certification is None:
            say(f"        verdict: {optimum.verdict.upper()}: {optimum.reason}")
            return 1
        designs.append(("co-designed optimum", optimum))
        say(f"  [2/2] certifying each design on {records} unseen records (seeds {case.duty.verify_seed}-"
            f"{case.duty.verify_seed + records - 1}, {workers} workers; the paper's designs stop once they cannot pass, "
            f"the optimum runs every record) ...")
        for name, design in designs:
            if design.certification is None:  # the optimum was certified on its road, retries included
                design.certification = certify_design(SYSTEM, design.case, design.values, records, workers=workers,
                                                      scheduler=scheduler)
            say(f"        {name}: {design.certification.summary()}")

    say("")
    say(f"{'design':34s} {'pump':>7s} {'accum':>7s} {'supply':>7s} {'bore':>6s} {'valve':>7s} {'heave':>9s} "
        f"{'pitch':>8s} {'records':>7s} {'P(pass)':>6s}  certified")
    say(f"{'':34s} {'kW':>7s} {'L':>7s} {'MPa':>7s} {'mm':>6s} {'L/min':>7s} {'worst mm':>9s} {'worst deg':>8s} "
        f"{'passed':>7s} {'>=':>6s}")
    traces, summary = {}, []
    for name, design in designs:
        cert, structure = design.certification, design.case.requirements.structure
        p, _ = design_parts(design.case, design.values)
        say(_row(name, p, cert))
        if cert.worst_seed is not None:  # the worst record's 22 kN payload, as the figure always showed it
            trace = SYSTEM.simulate_record(design.case, design.values, cert.worst_seed)[1]
            if trace:
                traces[f"{name} (record {cert.worst_seed})"] = trace[max(trace)]
        slug = name.split(",")[0].replace(" ", "_") + "_" + structure
        write_json_atomic(out / f"{slug}.json", result_data(SYSTEM, design, name))
        summary.append({"design": name, "structure": structure, "pump_power_kw": p.pump_power_w / 1e3,
                        "accumulator_volume_l": p.accumulator_volume_m3 * 1e3, "certified": cert.passed,
                        "records_passed": cert.every.passed, "records": len(cert.seeds),
                        "pass_probability_lower_bound": cert.every.lower_bound, "worst_seed": cert.worst_seed,
                        "failed": [getattr(f, "requirement") for f in cert.failed], "result_file": f"{slug}.json"})
    say("")
    for name, design in designs:
        cert = design.certification
        if not cert.passed:
            say(f"{name}: {cert.summary()}")
            for line in cert.lines()[1:]:
                if line.startswith("FAIL"):
                    say("  " + line)
    req = case.requirements
    fig = tracking_figure(traces, req.heave_tolerance_m, req.pitch_tolerance_rad, out / "tracking.png",
                          "SMSP, sea state 5, destroyer, time scale 0.5: each design's worst unseen record")
    write_json_atomic(out / "summary.json", {"designs": summary, "records": records,
                                             "wall_time_s": time.perf_counter() - started})
    say(f"wrote {fig}, {out / 'summary.json'} and one result file per design in {out}/")
    cert = optimum.certification
    p, _ = design_parts(optimum.case, optimum.values)
    say(f"co-designed optimum: {'certified' if cert.passed else 'NOT certified'} "
        f"({cert.every.passed}/{len(cert.seeds)} records, P(pass) >= {cert.every.lower_bound:.3f}, "
        f"target {cert.target:g}), {p.pump_power_w / 1e3:.1f} kW against the paper's 90 kW")
    return 0 if optimum.solve.success else 1
