"""The main job behind ``make demo``: the paper's SMSP design against hyde's co-designed optimum.

Sea state 5, destroyer, time scaling 0.5 (the paper's 0.4 g case).  Three designs, each
verified in the nonlinear closed loop on a record the optimiser never saw:

1. the paper's hardware (90 kW, 114 L, 13.8 MPa, 8.3 cm bore) with eq. 11's feedback, tuned
   the paper's way;
2. the same hardware with hyde's feedforward controller;
3. hardware and controller co-designed by Ipopt.
"""
from __future__ import annotations

import time
from pathlib import Path

from design.control.cartesian import FEEDBACK_ONLY, WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams, paper_style_gains, with_unit_feedforward
from optimize.result import result_dict, write_json_atomic
from optimize.smsp import SMSPDuty, SMSPProblem, SMSPRequirements, optimize
from optimize.solve import SolverOptions
from optimize.verify import verify
from studies.plots import tracking_figure


def say(msg=""):
    print(msg, flush=True)


def _row(name, p, v, extra=""):
    heave = max(c.measured for c in v.checks if c.requirement.startswith("heave tracking"))
    pitch = max(c.measured for c in v.checks if c.requirement.startswith("pitch tracking"))
    return (f"{name:34s} {p.pump_power_w / 1e3:7.1f} {p.accumulator_volume_m3 * 1e3:7.1f} "
            f"{p.supply_pressure_pa / 1e6:7.2f} {p.bore_m * 1e3:6.1f} {p.valve_rated_flow_m3_s * 6e4:7.0f} "
            f"{heave:9.2f} {pitch:8.4f}  {'PASS' if v.passed else 'FAIL (' + str(len(v.failed)) + ')'}{extra}")


def main(out: Path, max_time_s: float = 120.0) -> int:
    out = Path(out)
    req, duty, paper = SMSPRequirements(), SMSPDuty(), SMSPParams()
    say("hyde demo: SMSP heave/pitch masts, sea state 5, destroyer, time scale 0.5 (seeds/000)")
    designs = []
    started = time.perf_counter()
    say("  [1/3] verifying the paper's design with eq. 11 feedback ...")
    fb = paper_style_gains(paper)
    designs.append(("paper design, eq. 11 feedback", paper, fb, FEEDBACK_ONLY, None))
    say("  [2/3] verifying the paper's hardware with hyde's feedforward ...")
    designs.append(("paper hardware, feedforward", paper, with_unit_feedforward(fb, paper), WITH_FEEDFORWARD, None))
    say(f"  [3/3] co-designing with Ipopt (limit {max_time_s:g} s) ...")
    outcome = optimize(SMSPProblem(paper, req, duty, WITH_FEEDFORWARD), SolverOptions(max_wall_time_s=max_time_s))
    s = outcome.solve
    say(f"        Ipopt: {s.status}, {s.iterations} iterations, {s.wall_time_s:.1f} s")
    designs.append(("co-designed optimum", outcome.params, outcome.gains, WITH_FEEDFORWARD, outcome))

    say("")
    say(f"{'design':34s} {'pump':>7s} {'accum':>7s} {'supply':>7s} {'bore':>6s} {'valve':>7s} {'heave':>9s} {'pitch':>8s}  verified")
    say(f"{'':34s} {'kW':>7s} {'L':>7s} {'MPa':>7s} {'mm':>6s} {'L/min':>7s} {'err mm':>9s} {'err deg':>8s}")
    traces, summary, verified = {}, [], {}
    for name, p, gains, structure, oc in designs:
        v = verify(p, gains, structure, req, duty)
        verified[name] = v
        say(_row(name, p, v))
        if v.traces:
            traces[name] = v.traces[max(v.traces)]
        slug = name.split(",")[0].replace(" ", "_") + "_" + structure
        write_json_atomic(out / f"{slug}.json", result_dict(oc, p, gains, structure, req, duty, v, name))
        summary.append({"design": name, "structure": structure, "pump_power_kw": p.pump_power_w / 1e3,
                        "accumulator_volume_l": p.accumulator_volume_m3 * 1e3, "verified": v.passed,
                        "failed": [c.requirement for c in v.failed], "result_file": f"{slug}.json"})
    say("")
    for name, v in verified.items():
        if v.failed:
            say(f"{name} fails:")
            for c in v.failed:
                say("  " + c.line())
    fig = tracking_figure(traces, req.heave_tolerance_m, req.pitch_tolerance_rad, out / "tracking.png",
                          "SMSP, sea state 5, destroyer, time scale 0.5: verification record, 22 kN payload")
    write_json_atomic(out / "summary.json", {"designs": summary, "wall_time_s": time.perf_counter() - started})
    say(f"wrote {fig}, {out / 'summary.json'} and one result file per design in {out}/")
    optimum = verified["co-designed optimum"]
    say(f"co-designed optimum: {'verified' if optimum.passed else 'NOT verified'}, "
        f"{outcome.params.pump_power_w / 1e3:.1f} kW against the paper's 90 kW")
    return 0 if (optimum.passed and s.success) else 1
