"""Benchmark 2: hyde's verification integrator against scipy.integrate.solve_ivp on the same RHS.

The SMSP closed loop (paper hardware with textbook feedforward, 22 kN payload) over a
sea-state-5 verification record of ``--duration`` seconds (default 600 s, the issue's 10-minute
record; --quick 60 s).  hyde: ``design.systems.smsp_simulate.simulate`` (CVODES, BDF, in 1 s chunks).
Baselines: ``solve_ivp`` with Radau and LSODA, given the CasADi right-hand side of the same
closed loop (``design.systems.smsp_simulate.closed_loop``, states scaled as hyde scales them) and its
exact Jacobian.  Accuracy: the outputs hyde's trace carries (heave, pitch, mast positions,
load pressures, supply pressure) at 60 checkpoints spread over the record (the largest
difference, each output relative to its peak over the record), against a tight CVODES
reference (rtol 1e-11).  Each integrator's tolerance is
tightened from loose until that error is below 1e-6 ("matched accuracy"); the benchmark
compares the wall times at those tolerances, each timed from the model (building the CasADi
closed loop and functions included, as ``simulate`` does it) to the end of the record.

    python benchmarks/verification_simulation.py [--quick] [--duration S] [--cap S]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from _common import DEFAULT_OUT, print_header, write_result
from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import GRAVITY_M_S2, SMSPParams, paper_style_gains, static_state, with_unit_feedforward
from design.systems.smsp_simulate import closed_loop, simulate
from design.systems.smsp_design import SMSPDuty

STATE_SCALE = np.array([1, 1, 1, 1, 1e7, 1e7, 1, 1, 1e-2, 1, 1])  # the scaling design.systems.smsp_simulate uses
ACCURACY = 1e-6
OUTPUT_ROWS = (1, 3, 4, 5, 6, 7, 8)  # of closed_loop's outputs: heave, pitch, mast offsets, loads, supply
TOLERANCES = {  # rtol, loose to tight; atol = rtol / 100 on the scaled states
    "hyde": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10),
    "Radau": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8),
    "LSODA": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10),
}


class OutOfTime(Exception):
    pass


def checkpoints(duration_s: float) -> np.ndarray:
    """Where the outputs are compared: 60 times spread over the record, its end included (on hyde's 0.01 s grid)."""
    return np.round(np.linspace(duration_s / 60.0, duration_s, 60), 2)


def hyde_run(case, rtol):
    p, gains, profile, payload = case
    start = time.perf_counter()
    tr = simulate(p, gains, WITH_FEEDFORWARD, profile, payload, rtol=rtol, atol=rtol / 100, max_wall_time_s=1e5)
    wall = time.perf_counter() - start
    rows = np.vstack([tr.heave_m, tr.pitch_rad, *tr.mast_offset_m, *tr.load_pressure_pa, tr.supply_pressure_pa])
    at = np.searchsorted(tr.t_s, checkpoints(profile.duration_s) - 1e-9)
    return wall, rows[:, at], np.max(np.abs(rows), axis=1, keepdims=True), {}


def scipy_run(case, method, rtol, cap_s):
    """solve_ivp on the scaled closed loop; the same output expressions give the end values.
    Timed from the model, as hyde's ``simulate`` is (building the CasADi functions included)."""
    p, gains, profile, payload = case
    start = time.perf_counter()
    t, x, rhs, outputs = closed_loop(p, gains, WITH_FEEDFORWARD, profile, payload)
    xs = ca.SX.sym("xs", x.numel())
    scale = ca.DM(STATE_SCALE)
    f_scaled = ca.substitute(rhs, x, xs * scale) / scale
    f = ca.Function("f", [t, xs], [f_scaled])
    jac = ca.Function("j", [t, xs], [ca.jacobian(f_scaled, xs)])
    out = ca.Function("y", [t, xs], [ca.substitute(outputs, x, xs * scale)])
    x0 = np.concatenate([np.asarray(static_state(p, payload, p.mid_position_m)).ravel(), [0.0, 0.0]]) / STATE_SCALE
    counts = {"rhs": 0, "jac": 0}
    deadline = start + cap_s

    def fun(tt, y):
        counts["rhs"] += 1
        if counts["rhs"] % 200 == 0 and time.perf_counter() > deadline:
            raise OutOfTime()
        return np.asarray(f(tt, y)).ravel()

    def jacobian(tt, y):
        counts["jac"] += 1
        return np.asarray(jac(tt, y))

    try:
        sol = solve_ivp(fun, (0.0, profile.duration_s), x0, method=method, rtol=rtol, atol=rtol / 100, jac=jacobian,
                        t_eval=checkpoints(profile.duration_s))
    except OutOfTime:
        return time.perf_counter() - start, None, None, {**counts, "status": f"cap of {cap_s:g} s reached"}
    wall = time.perf_counter() - start
    if not sol.success:
        return wall, None, None, {**counts, "status": sol.message}
    values = np.asarray(out.map(sol.t.size)(sol.t.reshape(1, -1), sol.y))[list(OUTPUT_ROWS), :]
    return wall, values, None, {**counts, "status": sol.message}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="60 s record")
    parser.add_argument("--duration", type=float, default=None, help="record length [s] (default 600, quick 60)")
    parser.add_argument("--cap", type=float, default=None, help="wall-time cap per scipy run [s] (default 300, quick 60)")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    duration = args.duration or (60.0 if args.quick else 600.0)
    cap = args.cap or (60.0 if args.quick else 300.0)
    m = print_header("benchmark 2: verification simulation (hyde CVODES vs scipy solve_ivp Radau / LSODA)",
                     {"record [s]": duration, "accuracy asked": ACCURACY, "cap per scipy run [s]": cap})
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    case = (p, gains, replace(SMSPDuty().profile("verify"), duration_s=duration), 22.0e3 / GRAVITY_M_S2)

    ref_wall, reference, peak, _ = hyde_run(case, 1e-11)
    _, check, _, _ = hyde_run(case, 1e-12)
    ref_error = float(np.max(np.abs(check - reference) / peak))
    print(f"reference: CVODES rtol 1e-11 ({ref_wall:.1f} s); against rtol 1e-12 it differs by {ref_error:.1e}", flush=True)

    runs, best = [], {}
    for name in ("hyde", "Radau", "LSODA"):
        for rtol in TOLERANCES[name]:
            wall, end, _, info = hyde_run(case, rtol) if name == "hyde" else scipy_run(case, name, rtol, cap)
            error = None if end is None else float(np.max(np.abs(end - reference) / peak))
            runs.append({"integrator": name, "rtol": rtol, "wall_s": wall, "error": error, **info})
            print(f"  {name:6s} rtol {rtol:.0e}: {wall:8.2f} s, error {error if error is None else f'{error:.2e}'} "
                  f"{info.get('status', '')}", flush=True)
            if error is None:
                break  # capped: tighter tolerances only take longer
            if error < ACCURACY:
                best[name] = runs[-1]
                break

    print()
    print(f"{'integrator':10s} {'rtol':>7s} {'wall [s]':>9s} {'error':>9s} {'x hyde':>7s}")
    for r in runs:
        mark = " <- matched" if best.get(r["integrator"]) is r else ""
        ratio = r["wall_s"] / best["hyde"]["wall_s"] if "hyde" in best else float("nan")
        err = "capped" if r["error"] is None else f"{r['error']:.2e}"
        print(f"{r['integrator']:10s} {r['rtol']:7.0e} {r['wall_s']:9.2f} {err:>9s} {ratio:7.1f}{mark}")
    summary = {}
    for name in ("Radau", "LSODA"):
        summary[name] = speedup_figure(name, best, runs, cap)
        f = summary[name]
        print(f"{f['name']}: {f['figure']} (target {f['target']}): {'met' if f['met'] else 'missed'}; {f['note']}")
    write_result(args.out, "verification_simulation" + ("_quick" if args.quick else ""),
                 {"benchmark": "verification_simulation", "quick": args.quick, "machine": m, "duration_s": duration,
                  "reference": {"rtol": 1e-11, "wall_s": ref_wall, "error_vs_1e-12": ref_error},
                  "runs": runs, "summary": summary})


def speedup_figure(name: str, best: dict, runs: list, cap_s: float) -> dict:
    out = {"name": f"speed-up vs solve_ivp {name} at matched accuracy", "target": ">= 10x", "target_value": 10.0}
    if "hyde" not in best:
        return {**out, "figure": "n/a", "value": None, "met": False, "note": f"hyde did not reach {ACCURACY:g}"}
    hyde = best["hyde"]
    if name in best:
        ratio = best[name]["wall_s"] / hyde["wall_s"]
        return {**out, "figure": f"{ratio:.1f}x", "value": ratio, "met": ratio >= 10.0,
                "note": f"hyde {hyde['wall_s']:.2f} s at rtol {hyde['rtol']:.0e}, {name} {best[name]['wall_s']:.2f} s "
                        f"at rtol {best[name]['rtol']:.0e} (errors {hyde['error']:.1e} / {best[name]['error']:.1e})"}
    last = [r for r in runs if r["integrator"] == name][-1]
    ratio = last["wall_s"] / hyde["wall_s"]
    return {**out, "figure": f">= {ratio:.1f}x", "value": ratio, "met": ratio >= 10.0,
            "note": f"{name} did not reach {ACCURACY:g} (last run rtol {last['rtol']:.0e}: {last.get('status')}); "
                    f"the ratio is a lower bound"}


if __name__ == "__main__":
    main()
