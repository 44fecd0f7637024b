"""Benchmark 5: study throughput of ``studies.runner.run_study`` serially and with 2 workers
(``workers=2``: the local Dask cluster of 2 worker processes that run_study starts).

Until 2026-12-18 it also measured a ``concurrent.futures`` process pool, run_study's second
parallel path then; the pool and Dask had the same throughput (1.78 and 1.75 points/s), so Dask
became the only parallel path and the pool is gone.

The points are real and cheap: nonlinear closed-loop verification simulations of the SMSP
(``design.systems.smsp_simulate.simulate``: paper hardware with textbook feedforward) over a 60 s
sea-state-5 record (the default verification length), one point per (payload, record seed),
each point its own chain.  The same points run in each mode, each time into a fresh directory (nothing resumed).  Points per
second = points / wall time of the ``run_study`` call; with 2 workers that includes starting
and closing the local Dask cluster (spawning its worker processes, which import hyde on their
first task).

The issue names no target for this benchmark: the figures are reported, with the parallel
efficiency (rate on 2 workers / 2 x serial rate), which is limited by a machine whose 2 cores
are shared with other work.

    python benchmarks/study_throughput.py [--quick] [--points N]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _common import DEFAULT_OUT, load, print_header, write_result

HERE = Path(__file__).resolve().parent
RECORD_S = 60.0


def evaluate_point(spec: dict, previous: dict | None) -> dict:
    """One verification simulation (a runner task; module-level so workers can import it)."""
    from dataclasses import replace

    from design.control.cartesian import WITH_FEEDFORWARD
    from design.systems.smsp import GRAVITY_M_S2, SMSPParams, paper_style_gains, with_unit_feedforward
    from design.systems.smsp_simulate import simulate
    from design.systems.smsp_design import SMSPDuty

    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    profile = replace(SMSPDuty(verify_seed=spec["seed"]).profile("verify"), duration_s=spec["record_s"])
    start = time.perf_counter()
    trace = simulate(p, gains, WITH_FEEDFORWARD, profile, spec["payload_kn"] * 1e3 / GRAVITY_M_S2)
    return {"heave_error_mm": float(abs(trace.heave_error_m).max() * 1e3),
            "pitch_error_deg": float(abs(trace.pitch_error_rad).max() * 57.29577951308232),
            "seconds": time.perf_counter() - start, "pid": os.getpid()}


def make_chains(n: int):
    from studies.runner import Chain, Point

    payloads = (0.0, 5.5, 11.0, 16.5, 22.0)
    specs = [{"payload_kn": payloads[i % len(payloads)], "seed": 2 + i // len(payloads), "record_s": RECORD_S}
             for i in range(n)]
    return [Chain((Point(f"sim-{i:02d}-payload={s['payload_kn']:g}-seed={s['seed']}", s),)) for i, s in enumerate(specs)]


def timed_study(chains, evaluate, **mode) -> tuple[float, list[dict]]:
    from studies.runner import run_study

    with tempfile.TemporaryDirectory(prefix="hyde-bench-") as out:
        start = time.perf_counter()
        rows = run_study(Path(out), chains, evaluate, label="throughput", progress=lambda line: None, **mode)
        return time.perf_counter() - start, rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="6 points")
    parser.add_argument("--points", type=int, default=None, help="points (default 24, quick 6)")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    n = args.points or (6 if args.quick else 24)
    # Dask's worker processes must import this module by name
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))
    import study_throughput

    evaluate = study_throughput.evaluate_point
    m = print_header("benchmark 5: study throughput (run_study serial / Dask LocalCluster 2 workers)",
                     {"points": n, "point": f"closed-loop verification simulation, {RECORD_S:g} s record"})
    chains = make_chains(n)
    modes = []
    for label, workers in (("serial (workers=1)", 1), ("Dask LocalCluster (workers=2)", 2)):
        wall, rows = timed_study(chains, evaluate, workers=workers)
        modes.append(mode_row(label, wall, rows))
        print(f"  {label:30s}: {wall:6.1f} s, {n / wall:.2f} points/s, load {load()['loadavg']}", flush=True)

    same = all(sorted(round(r["heave_error_mm"], 6) for r in mm["rows"]) ==
               sorted(round(r["heave_error_mm"], 6) for r in modes[0]["rows"]) for mm in modes)
    serial = modes[0]["points_per_s"]
    print()
    print(f"{'mode':30s} {'wall [s]':>9s} {'points/s':>9s} {'x serial':>9s} {'efficiency':>11s} {'processes':>10s}")
    for mm in modes:
        mm["speedup"] = mm["points_per_s"] / serial
        mm["efficiency"] = mm["speedup"] / (1 if mm is modes[0] else 2)
        print(f"{mm['mode']:30s} {mm['wall_s']:9.1f} {mm['points_per_s']:9.2f} {mm['speedup']:9.2f} "
              f"{mm['efficiency']:11.2f} {mm['processes']:10d}")
    print(f"same results in every mode: {same}")
    figure = {"name": "study throughput", "target": "none named in the issue (reported)", "target_value": None,
              "value": modes[1]["points_per_s"], "met": None,
              "figure": ", ".join(f"{mm['points_per_s']:.2f}/s {mm['mode'].split(' (')[0]}" for mm in modes),
              "note": f"{n} points of {RECORD_S:g} s simulation; x serial: Dask {modes[1]['speedup']:.2f}; "
                      f"Dask time includes starting its local cluster; same results: {same}"}
    write_result(args.out, "study_throughput" + ("_quick" if args.quick else ""),
                 {"benchmark": "study_throughput", "quick": args.quick, "machine": m, "points": n,
                  "modes": [{k: v for k, v in mm.items() if k != "rows"} for mm in modes],
                  "same_results": same, "summary": {"throughput": figure}})


def mode_row(label: str, wall: float, rows: list[dict]) -> dict:
    return {"mode": label, "wall_s": wall, "points_per_s": len(rows) / wall, "processes": len({r["pid"] for r in rows}),
            "mean_point_s": sum(r["seconds"] for r in rows) / len(rows), "rows": rows}


if __name__ == "__main__":
    sys.exit(main())
