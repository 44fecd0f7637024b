"""Is the SMSP co-design solve robust to its start?  The default problem (SS5 / destroyer /
time scale 0.5) solved cold from the default start (the baseline, measured in the same run) and
from ``--starts`` starts with every decision value perturbed by ``--spread`` (relative, normal,
seeded, clipped into the bounds); the table gives each solve's status, iterations, wall time and
objective, and the summary the median and worst time against the baseline's and the largest
objective difference (the issue's target: all converge, within 0.1 %).

    .venv/bin/python benchmarks/perturbed_starts.py [--starts 10] [--spread 0.03] [--seed 0]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design.control.cartesian import WITH_FEEDFORWARD  # noqa: E402
from design.systems.smsp import SMSPParams  # noqa: E402
from optimize.result_file import write_json_atomic  # noqa: E402
from optimize.smsp import SMSPDuty, SMSPProblem, SMSPRequirements, demand_mean_supply_velocity, optimize  # noqa: E402
from optimize.solve import SolverOptions  # noqa: E402

OUT = Path("results/benchmarks/perturbed_starts.json")


def perturbed(problem: SMSPProblem, spread: float, rng: np.random.Generator) -> dict[str, float]:
    """The default start with each decision value times (1 + spread N(0, 1)), inside its bounds."""
    start = problem.initial_guess()
    out = {}
    for v in problem.variables():
        x = start[v.name] * (1.0 + spread * rng.standard_normal())
        out[v.name] = min(max(x, v.lower), v.upper)
    return out


def solve(problem: SMSPProblem, initial: dict | None) -> dict:
    started = time.perf_counter()
    outcome = optimize(problem, SolverOptions(), initial)
    return {"status": outcome.solve.status, "success": bool(outcome.solve.success), "iterations": outcome.solve.iterations,
            "wall_s": time.perf_counter() - started, "objective": float(outcome.solve.objective),
            "pump_kw": outcome.params.pump_power_w / 1e3, "attempts": "; ".join(outcome.attempts)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=10)
    ap.add_argument("--spread", type=float, default=0.03)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty(), WITH_FEEDFORWARD)
    demand_mean_supply_velocity(problem.duty, problem.params.mast_spacing_m)  # the training records, once, untimed
    rng = np.random.default_rng(args.seed)
    rows = [{"start": "default", **solve(problem, None)}]
    print(f"default start: {rows[0]}", flush=True)
    for k in range(args.starts):
        rows.append({"start": f"perturbed {k + 1}", **solve(problem, perturbed(problem, args.spread, rng))})
        print(f"start {k + 1}: {rows[-1]}", flush=True)
    base, rest = rows[0], rows[1:]
    times = [r["wall_s"] for r in rest]
    spread = max(abs(r["objective"] / base["objective"] - 1.0) for r in rest if r["success"]) if any(
        r["success"] for r in rest) else float("nan")
    summary = {"converged": sum(r["success"] for r in rest), "starts": len(rest), "median_s": statistics.median(times),
               "worst_s": max(times), "baseline_s": base["wall_s"], "median_vs_baseline": statistics.median(times) / base["wall_s"],
               "largest_objective_difference": spread}
    write_json_atomic(OUT, {"rows": rows, "summary": summary, "spread": args.spread, "seed": args.seed})
    print("| start | status | iterations | wall s | objective | pump kW |\n|---|---|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['start']} | {r['status']} | {r['iterations']} | {r['wall_s']:.0f} | {r['objective']:.5f} | {r['pump_kw']:.2f} |")
    print(f"{summary['converged']}/{summary['starts']} perturbed starts converged; median {summary['median_s']:.0f} s, worst "
          f"{summary['worst_s']:.0f} s ({summary['median_vs_baseline']:.2f} x the default start's {base['wall_s']:.0f} s); "
          f"largest objective difference {100 * spread:.3f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
