"""Benchmark 3: a Pareto front by warm-started continuation against the same points solved cold.

The accumulator-volume epsilon front of ``studies/smsp_pareto.py`` (installed pump power
against the accumulator volume allowed), its points built by that study's own
``point_problem``, each solved by ``studies.smsp_row.solve_point`` (the one path) (Ipopt, L-BFGS with the
exact-Hessian retry, 120 s per Ipopt run as ``SolverOptions``' default) without the
verification simulation, which is the same cost either way.

* continuation: the study's chain (``Front.sequence``): the anchor (114 L) cold, then every
  smaller volume warm-started from its neighbour's optimum;
* cold: every point from ``problem.initial_guess()``.

Target (issue 5): the whole warm-started front in at most 3x the time of one cold solve (the
anchor's).  ``--points N``: N volumes spaced geometrically from 114 L down to 13 L
(the issue's size is 25; the default here is 3 because a cold solve takes minutes on a busy
machine).  The rows are stored after every solve, so a run stopped early keeps its measurements.

    python benchmarks/pareto_continuation.py [--quick] [--points N]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from _common import DEFAULT_OUT, print_header, write_result
from optimize.pareto import Front
from studies.smsp_row import design_from_row, solve_point as codesign_point
from optimize.solve import SolverOptions
from studies.smsp_pareto import FRONTS, point_problem

FRONT = FRONTS[0]  # pump_vs_accumulator
# the front ends at 12.7 L (the full study's end point since ea77280): below it Ipopt finds no design
# that meets the requirements, and timing it would measure how long a failure takes, not continuation
LARGEST_L, SMALLEST_L = 114.0, 13.0


def front_values(n: int) -> tuple[float, ...]:
    return tuple(float(v) for v in np.round(np.geomspace(LARGEST_L, SMALLEST_L, n), 2))


def solve_point(eps: float, initial: dict | None, max_time_s: float) -> dict:
    params, req, duty, objective, bounds, _ = point_problem({"config": {}, "epsilon": eps, "front": FRONT.name,
                                                            "objective": FRONT.objective})
    start = time.perf_counter()
    row = codesign_point(params, req, duty, objective=objective, bounds=bounds, initial=initial,
                         options=SolverOptions(max_wall_time_s=max_time_s), run_verification=False)
    row["wall_s"] = time.perf_counter() - start
    row["epsilon"] = eps
    return row


def brief(row: dict) -> dict:
    return {k: row.get(k) for k in ("epsilon", "wall_s", "status", "solved", "iterations", "objective", "attempts")}


def save_partial(args, m, values, warm, cold):
    """The rows so far, so that a run stopped by its time limit leaves its measurements (and the
    figure, once the warm chain is complete)."""
    data = {"benchmark": "pareto_continuation", "quick": args.quick, "complete": False, "machine": m,
            "values_l": list(values), "warm": [brief(r) for r in warm], "cold": [brief(r) for r in cold]}
    if len(warm) == len(values):
        data["summary"] = summarise(warm, cold, len(values))
    write_result(args.out, "pareto_continuation" + ("_quick" if args.quick else ""), data)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: 2 points, 15 s Ipopt limit (figures meaningless)")
    parser.add_argument("--points", type=int, default=None, help="points on the front (default 3, quick 2; issue: 25)")
    parser.add_argument("--max-time", type=float, default=None,
                        help="Ipopt wall-time limit per run [s] (default 120 as SolverOptions; the study uses 300)")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    n = args.points or (2 if args.quick else 3)
    args.max_time = args.max_time or (15.0 if args.quick else 120.0)
    values = front_values(n)
    front = Front(FRONT.name, FRONT.title, FRONT.epsilon, FRONT.epsilon_label, FRONT.objective_label, values,
                  FRONT.objective, FRONT.slope_unit, anchor=values[0])
    m = print_header("benchmark 3: Pareto continuation (warm chain vs cold solves)",
                     {"front": FRONT.name, "points": n, "accumulator volumes [L]": list(values),
                      "design record [s]": "default (150 s)", "Ipopt limit per run [s]": args.max_time})

    warm, previous = [], None
    for eps, start in front.sequence():
        initial = None if start == "cold" else design_from_row(previous if start == "previous" else warm[0])
        row = solve_point(eps, initial, args.max_time)
        warm.append(row)
        previous = row
        save_partial(args, m, values, warm, [])
        print(f"  warm chain {eps:7.2f} L ({start:8s}): {row['wall_s']:6.1f} s, {row['status']}, "
              f"{row.get('iterations')} it, {row.get('objective', float('nan')):.3f} kW", flush=True)
    cold = [warm[0]]  # the anchor is solved cold in the chain already
    for eps in values[1:]:
        row = solve_point(eps, None, args.max_time)
        cold.append(row)
        save_partial(args, m, values, warm, cold)
        print(f"  cold        {eps:7.2f} L           : {row['wall_s']:6.1f} s, {row['status']}, "
              f"{row.get('iterations')} it, {row.get('objective', float('nan')):.3f} kW", flush=True)

    summary = summarise(warm, cold, n)
    print()
    print(f"{'volume [L]':>10s} {'warm [s]':>9s} {'it':>5s} {'kW':>8s} {'cold [s]':>9s} {'it':>5s} {'kW':>8s}")
    for w, c in zip(warm, cold):
        print(f"{w['epsilon']:10.2f} {w['wall_s']:9.1f} {w.get('iterations', -1):5d} {w.get('objective', float('nan')):8.3f} "
              f"{c['wall_s']:9.1f} {c.get('iterations', -1):5d} {c.get('objective', float('nan')):8.3f}")
    figure = summary["front"]
    print(f"{figure['name']}: {figure['figure']} (target {figure['target']}): {'met' if figure['met'] else 'missed'}; "
          f"{figure['note']}")
    write_result(args.out, "pareto_continuation" + ("_quick" if args.quick else ""),
                 {"benchmark": "pareto_continuation", "quick": args.quick, "complete": True, "machine": m,
                  "values_l": list(values), "warm": [brief(r) for r in warm], "cold": [brief(r) for r in cold],
                  "summary": summary})


def summarise(warm: list[dict], cold: list[dict], n: int) -> dict:
    """The figure once the warm chain is complete (the cold solves beyond the anchor are for comparison)."""
    one_cold = warm[0]["wall_s"]
    front_s = sum(r["wall_s"] for r in warm)
    ratio = front_s / one_cold
    solved_warm = sum(bool(r["solved"]) for r in warm)
    solved_cold = sum(bool(r["solved"]) for r in cold)
    cold_s = sum(r["wall_s"] for r in cold)
    cold_note = (f"all cold {cold_s:.0f} s ({cold_s / front_s:.1f}x the warm front), solved {solved_cold}/{n}"
                 if len(cold) == n else f"only {len(cold)} of the {n} cold solves finished ({cold_s:.0f} s)")
    figure = {"name": "whole front / one cold solve", "target": "<= 3x", "target_value": 3.0, "value": ratio,
              "figure": f"{ratio:.1f}x", "met": bool(ratio <= 3.0 and solved_warm == n),
              "note": f"{n} points (issue: 25); warm front {front_s:.0f} s, one cold solve {one_cold:.0f} s; solved warm "
                      f"{solved_warm}/{n}; {cold_note}"}
    return {"front": figure, "warm_front_s": front_s, "all_cold_s": cold_s if len(cold) == n else None,
            "one_cold_s": one_cold}


if __name__ == "__main__":
    main()
