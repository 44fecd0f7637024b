"""The main job behind ``make demo``: the paper's SMSP design against hyde's co-designed optimum.

Sea state 5, destroyer, time scaling 0.5 (the paper's 0.4 g case).  Three designs, each
certified in the nonlinear closed loop on ``records`` sea-state records the optimiser never
saw (``optimize.certify``: records passed, the worst record, the exact 95 % lower bound on
the probability that a record of this duty passes):

1. the paper's hardware (90 kW, 114 L, 13.8 MPa, 8.3 cm bore) with eq. 11's feedback, tuned
   the paper's way;
2. the same hardware with hyde's feedforward controller;
3. hardware and controller co-designed and certified on the study point's road
   (optimize.smsp_point.codesign_point: SLSQP, the relaxed problem if it fails, margin retries).
"""
from __future__ import annotations

import os
import time
from pathlib import Path

from design.control.cartesian import FEEDBACK_ONLY, WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams, paper_style_gains, with_unit_feedforward
from optimize.certify import DEFAULT_RECORDS, default_target, scheduler_map, shared_workers
from design.contract.checks import Verification
from optimize.smsp_result import result_dict, write_json_atomic
from optimize.smsp import SMSPDuty, SMSPRequirements, prefetch_demand
from optimize.smsp_certify import certify_design
from optimize.smsp_point import SMSP_MAX_ITERATIONS, codesign_point
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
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


def main(out: Path, max_time_s: float = SAFETY_WALL_TIME_S, records: int = DEFAULT_RECORDS,
         workers: int | None = None) -> int:
    """Run the demo into out: exit code 0 when the co-design solve converged and every design was
    certified or refused; the verdicts themselves are printed and stored, not hidden in the code."""
    out = Path(out)
    workers = check_workers(workers or min(4, os.cpu_count() or 1), None)
    preflight(out, records, default_target(records))
    req, duty, paper = SMSPRequirements(), SMSPDuty(), SMSPParams()
    say("hyde demo: SMSP heave/pitch masts, sea state 5, destroyer, time scale 0.5 (seeds/000)")
    designs = []
    started = time.perf_counter()
    fb = paper_style_gains(paper)
    designs.append(("paper design, eq. 11 feedback", paper, fb, FEEDBACK_ONLY, None))
    designs.append(("paper hardware, feedforward", paper, with_unit_feedforward(fb, paper), WITH_FEEDFORWARD, None))
    certs = {}
    with shared_workers(workers) as scheduler:
        say(f"  [1/2] co-designing on {duty.design_records} design record(s) ...")
        prefetch_demand(duty, paper.mast_spacing_m, scheduler_map(scheduler))  # the pump rows' training records
        options = SolverOptions(max_wall_time_s=max_time_s, max_iterations=SMSP_MAX_ITERATIONS, progress_every=10)
        row = codesign_point(paper, req, duty, structure=WITH_FEEDFORWARD, options=options, records=records,
                             keep_objects=True, certify_options={"workers": workers, "scheduler": scheduler})
        outcome = row.get("_outcome")
        if outcome is None:  # requirements shown infeasible before any solve
            say(f"        {row['reason']}")
            return 1
        s = outcome.solve
        say(f"        {'; '.join(outcome.attempts)}; {s.wall_time_s:.1f} s")
        if row.get("_cert") is not None:
            certs["co-designed optimum"] = row["_cert"]
        designs.append(("co-designed optimum", outcome.params, outcome.gains, WITH_FEEDFORWARD, outcome))
        say(f"  [2/2] certifying each design on {records} unseen records (seeds {duty.verify_seed}-"
            f"{duty.verify_seed + records - 1}, {workers} workers; the paper's designs stop once they cannot pass, "
            f"the optimum runs every record) ...")
        for name, p, gains, structure, oc in designs:
            if name not in certs:  # the optimum was certified on its road, retries included
                certs[name] = certify_design(p, gains, structure, req, duty, records, workers=workers,
                                             scheduler=scheduler, stop_early=oc is None)
            say(f"        {name}: {certs[name].summary()}")

    say("")
    say(f"{'design':34s} {'pump':>7s} {'accum':>7s} {'supply':>7s} {'bore':>6s} {'valve':>7s} {'heave':>9s} "
        f"{'pitch':>8s} {'records':>7s} {'P(pass)':>6s}  certified")
    say(f"{'':34s} {'kW':>7s} {'L':>7s} {'MPa':>7s} {'mm':>6s} {'L/min':>7s} {'worst mm':>9s} {'worst deg':>8s} "
        f"{'passed':>7s} {'>=':>6s}")
    traces, summary = {}, []
    for name, p, gains, structure, oc in designs:
        cert = certs[name]
        say(_row(name, p, cert))
        if cert.traces:
            traces[f"{name} (record {cert.worst_seed})"] = cert.traces[max(cert.traces)]
        slug = name.split(",")[0].replace(" ", "_") + "_" + structure
        worst = Verification(list(cert.static) + list(cert.worst_checks), cert.traces)
        write_json_atomic(out / f"{slug}.json", result_dict(oc, p, gains, structure, req, duty, worst, name,
                                                            certification=cert))
        summary.append({"design": name, "structure": structure, "pump_power_kw": p.pump_power_w / 1e3,
                        "accumulator_volume_l": p.accumulator_volume_m3 * 1e3, "certified": cert.passed,
                        "records_passed": cert.every.passed, "records": len(cert.seeds),
                        "pass_probability_lower_bound": cert.every.lower_bound, "worst_seed": cert.worst_seed,
                        "failed": [getattr(f, "requirement") for f in cert.failed], "result_file": f"{slug}.json"})
    say("")
    for name, cert in certs.items():
        if not cert.passed:
            say(f"{name}: {cert.summary()}")
            for line in cert.lines()[1:]:
                if line.startswith("FAIL"):
                    say("  " + line)
    fig = tracking_figure(traces, req.heave_tolerance_m, req.pitch_tolerance_rad, out / "tracking.png",
                          "SMSP, sea state 5, destroyer, time scale 0.5: each design's worst unseen record")
    write_json_atomic(out / "summary.json", {"designs": summary, "records": records,
                                             "wall_time_s": time.perf_counter() - started})
    say(f"wrote {fig}, {out / 'summary.json'} and one result file per design in {out}/")
    optimum = certs["co-designed optimum"]
    say(f"co-designed optimum: {'certified' if optimum.passed else 'NOT certified'} "
        f"({optimum.every.passed}/{len(optimum.seeds)} records, P(pass) >= {optimum.every.lower_bound:.3f}, "
        f"target {optimum.target:g}), {outcome.params.pump_power_w / 1e3:.1f} kW against the paper's 90 kW")
    return 0 if s.success else 1
