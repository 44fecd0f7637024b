"""Benchmark 4: solve time and memory of the SMSP co-design against problem size.

Two sweeps from the default problem (sea state 5, destroyer, time scale 0.5):

* design-record length (30 s to 600 s of time-scaled record, the 12-plant family);
* plant-family size (1 to 24 plants, the default 150 s record): 1 = the heavy payload at mid
  stroke, up stroke only; 2 = both strokes; 4 = both payloads; 6 = one payload at three
  positions; 12 = the default family; 24 = the default family at two bulk moduli.

Each case runs in its own subprocess (``--case``), so that its peak resident memory is its
own: the problem is built and Ipopt (L-BFGS, as the default) runs a fixed number of iterations
(``--iterations``), because the number of iterations to convergence is not a function of the
size (shorter records converge more slowly) and a fixed count measures what one iteration
costs.  Reported per case: wall time of the whole call, Ipopt's time per iteration, peak RSS
beyond that of a process that only imports hyde; the exponent of each against the size by a
log-log fit (``_common.fit_exponent``).  Target (issue 5): at most linear growth (exponent <= 1).

    python benchmarks/scaling.py [--quick] [--iterations N]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from _common import DEFAULT_OUT, capture_nlpsol, fit_exponent, peak_rss_mib, print_header, write_result

RECORDS_S = (30.0, 60.0, 150.0, 300.0, 600.0)
FAMILIES = (1, 2, 4, 6, 12, 24)
QUICK_RECORDS_S, QUICK_FAMILIES = (30.0, 60.0), (1, 2)


def requirements_for_family(req, size: int, bulk_modulus_pa: float):
    """Requirements whose plant family has ``size`` plants (see the module docstring)."""
    from design.systems.smsp import UP, plant_family
    from optimize.smsp import SMSPRequirements

    heavy = max(req.payloads_kg)

    @dataclass(frozen=True)
    class UpStrokeOnly(SMSPRequirements):
        def plants(self):
            return plant_family(self.payloads_kg, self.plant_offsets_m, directions=(UP,))

    if size == 1:
        return UpStrokeOnly(**{**req.__dict__, "payloads_kg": (heavy,), "plant_offsets_m": (0.0,)})
    shapes = {2: {"payloads_kg": (heavy,), "plant_offsets_m": (0.0,)}, 4: {"plant_offsets_m": (0.0,)},
              6: {"payloads_kg": (heavy,)}, 12: {},
              24: {"bulk_moduli_pa": (0.8 * bulk_modulus_pa, bulk_modulus_pa)}}
    if size not in shapes:
        raise ValueError(f"family size = {size} is not one of {sorted((1, *shapes))}")
    return replace(req, **shapes[size])


def run_case(kind: str, value: float, iterations: int) -> dict:
    """One case, in this process: build and a fixed number of Ipopt iterations."""
    from optimize.smsp import SMSPProblem, optimize
    from optimize.solve import SolverOptions
    from optimize.smsp_config import apply_config

    params, req, duty = apply_config({})
    if kind == "imports":
        return {"peak_rss_mib": peak_rss_mib()}
    if kind == "record":
        duty = replace(duty, design_duration_s=value)
    else:
        req = requirements_for_family(req, int(value), params.bulk_modulus_pa)
    problem = SMSPProblem(params, req, duty)
    start = time.perf_counter()
    with capture_nlpsol() as solvers:
        outcome = optimize(problem, SolverOptions(max_iterations=iterations, max_wall_time_s=3600.0),
                           fallback_exact=False)
    end = time.perf_counter()
    stats = outcome.solve.solver_stats[0]
    n_it = max(int(stats.get("iter_count", 0)), 1)
    setup = solvers.created_at[0] - start  # build the NLP and construct the solver
    ipopt = end - solvers.created_at[0]  # the Ipopt run and hyde's report of it
    return {"kind": kind, "size": value, "plants": len(req.plants()), "wall_s": end - start,
            "ipopt_s": ipopt, "iterations": n_it, "s_per_iteration": ipopt / n_it,
            "setup_s": setup, "status": outcome.solve.status,
            "constraint_rows": int(solvers[0].size_out("g")[0]), "peak_rss_mib": peak_rss_mib()}


def in_subprocess(kind: str, value: float, iterations: int, timeout_s: float) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--case", kind, str(value), "--iterations", str(iterations)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {"kind": kind, "size": value, "error": f"timed out after {timeout_s:g} s"}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode or not lines:
        return {"kind": kind, "size": value, "error": (done.stderr.strip().splitlines() or ["no output"])[-1][:300]}
    return json.loads(lines[-1])


def exponent_figure(name: str, rows: list[dict], base_rss: float) -> dict:
    ok = [r for r in rows if "error" not in r]
    out = {"name": f"growth exponent, {name}", "target": "<= 1 (at most linear)", "target_value": 1.0}
    if len(ok) < 2:
        return {**out, "figure": "n/a", "value": None, "met": False, "note": "fewer than two cases finished"}
    size = [r["size"] for r in ok]
    e_iter = fit_exponent(size, [r["s_per_iteration"] for r in ok])
    e_wall = fit_exponent(size, [r["wall_s"] for r in ok])
    e_mem = fit_exponent(size, [max(r["peak_rss_mib"] - base_rss, 1.0) for r in ok])
    worst = max(e_iter, e_wall)
    return {**out, "figure": f"{e_iter:.2f} per iteration, {e_wall:.2f} whole call, {e_mem:.2f} memory",
            "value": worst, "met": bool(worst <= 1.0 and e_mem <= 1.0), "exponent_s_per_iteration": e_iter,
            "exponent_wall": e_wall, "exponent_memory": e_mem,
            "note": f"sizes {size[0]:g}-{size[-1]:g}; {len(ok)}/{len(rows)} cases finished; fixed "
                    f"{ok[0]['iterations']} iterations per case; memory above a bare import ({base_rss:.0f} MiB)"}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="two sizes per sweep, 5 iterations")
    parser.add_argument("--iterations", type=int, default=None, help="Ipopt iterations per case (default 40, quick 5)")
    parser.add_argument("--case", nargs=2, metavar=("KIND", "SIZE"), help=argparse.SUPPRESS)
    parser.add_argument("--timeout", type=float, default=900.0, help="per case [s]")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    iterations = args.iterations or (5 if args.quick else 40)
    if args.case:
        print(json.dumps(run_case(args.case[0], float(args.case[1]), iterations)), flush=True)
        return
    records = QUICK_RECORDS_S if args.quick else RECORDS_S
    families = QUICK_FAMILIES if args.quick else FAMILIES
    m = print_header("benchmark 4: scaling with record length and plant-family size",
                     {"records [s]": list(records), "plant families": list(families), "iterations per case": iterations})
    base = in_subprocess("imports", 0, iterations, args.timeout)
    base_rss = base.get("peak_rss_mib", 0.0)
    sweeps = {"record": [], "plants": []}
    for kind, sizes in (("record", records), ("plants", families)):
        for size in sizes:
            r = in_subprocess(kind, size, iterations, args.timeout)
            sweeps[kind].append(r)
            if "error" in r:
                print(f"  {kind} {size:g}: {r['error']}", flush=True)
            else:
                print(f"  {kind} {size:6g}: {r['plants']:3d} plants, {r['constraint_rows']:6d} rows, {r['wall_s']:7.1f} s "
                      f"(setup {r['setup_s']:5.1f} s, {r['s_per_iteration']:.3f} s/it), {r['peak_rss_mib']:6.0f} MiB",
                      flush=True)
    summary = {"record": exponent_figure("record length", sweeps["record"], base_rss),
               "plants": exponent_figure("plant-family size", sweeps["plants"], base_rss),
               "import_rss_mib": base_rss}
    print()
    for key in ("record", "plants"):
        f = summary[key]
        print(f"{f['name']}: {f['figure']} (target {f['target']}): {'met' if f['met'] else 'missed'}; {f['note']}")
    write_result(args.out, "scaling" + ("_quick" if args.quick else ""),
                 {"benchmark": "scaling", "quick": args.quick, "machine": m, "iterations": iterations,
                  "cases": sweeps, "summary": summary})


if __name__ == "__main__":
    main()
