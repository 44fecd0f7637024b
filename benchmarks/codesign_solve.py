"""Benchmark 1: the SMSP co-design solve, hyde against two scipy baselines on hyde's own model.

The default problem (sea state 5, destroyer, time scale 0.5, the 12-plant family):

* hyde: ``optimize.smsp.optimize`` (Ipopt, exact first derivatives, L-BFGS with an
  exact-Hessian retry), wall time of the whole call (build, solver construction, solve);
* ``scipy.optimize.minimize(method="SLSQP")`` with finite-difference gradients (no jac given);
* ``scipy.optimize.differential_evolution`` (bounds = the variable bounds, the constraints as a
  NonlinearConstraint on the same g, fixed seed, no polish, capped generations and wall time).

The baselines get the NLP exactly as Ipopt sees it: the scaled decision vector, the objective
divided by hyde's objective scale, the scaled constraint vector, as CasADi Functions called
from numpy.  All three start from ``problem.initial_guess()`` (DE: as one member of its
initial population).  Model evaluations: for the baselines every objective and every
constraint-vector call (their finite differences included); for hyde Ipopt's own counts
(n_call_nlp_f, _g, _grad_f, _jac_g, _hess_l), reported as raw calls and with a gradient or
Jacobian counted as n_x evaluations (see ``_common.ipopt_counts``).

Figures: speed-up = SLSQP's time to its first feasible iterate within 0.5 % of hyde's
objective / hyde's wall time; evaluations = DE's evaluations to its first feasible generation
best at least as good as hyde's / hyde's.  A baseline that never gets there within its cap
gives a lower bound (">= X"); the trace's own bookkeeping evaluations are not counted or timed.

    python benchmarks/codesign_solve.py [--quick] [--slsqp-cap S] [--de-cap S] [--de-maxiter N]
"""
from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, differential_evolution, minimize

from _common import DEFAULT_OUT, CountedNLP, OutOfTime, fmt, ipopt_counts, print_header, write_result
from optimize.smsp import SMSPProblem, optimize, split_values
from optimize.solve import SolverOptions
from design.systems.smsp_checks import verify
from optimize.smsp_config import apply_config

OBJECTIVE_SCALE = 10.0  # what optimize.smsp.optimize hands run_codesign
FEASIBLE = 1e-4  # largest scaled constraint violation counted as feasible (Ipopt's constr_viol_tol)


def make_problem(quick: bool) -> SMSPProblem:
    params, req, duty = apply_config({})
    if quick:  # a smoke run: 30 s design record, 4-plant family (both payloads at mid stroke)
        req = replace(req, plant_offsets_m=(0.0,))
        duty = replace(duty, design_duration_s=30.0, verify_duration_s=20.0)
    return SMSPProblem(params, req, duty)


def verdict(problem, values: dict) -> tuple[bool | None, str]:
    """Whether the design passes ``verify`` (None when the simulation could not be run at all)."""
    try:
        p, g = split_values(values, problem.params, problem.structure)
        v = verify(p, g, problem.structure, problem.requirements, problem.duty)
    except Exception as exc:  # noqa: BLE001 - a baseline's point may be far outside the model's range
        return None, f"{type(exc).__name__}: {exc}"[:160]
    return bool(v.passed), "; ".join(c.requirement for c in v.failed)[:300]


class Trace:
    """Per iteration (SLSQP) or generation (DE): time, evaluations, objective, violation."""

    def __init__(self, nlp: CountedNLP):
        self.nlp, self.rows, self.overhead = nlp, [], 0.0
        self.started = time.perf_counter()
        self.last_x = None

    def record(self, x):
        t0 = time.perf_counter()
        x = np.array(x, dtype=float)
        self.last_x = x
        self.rows.append((t0 - self.started - self.overhead, self.nlp.evaluations, self.nlp.objective_value(x),
                          self.nlp.violation(x)))
        self.overhead += time.perf_counter() - t0  # the trace's own (uncounted) evaluations



def first_reaching(rows, target: float, rel: float):
    """(seconds, evaluations) at the first traced feasible point within ``rel`` of ``target``
    (or at least as good when ``rel`` is 0); (None, None) if there is none."""
    for t, n, f, viol in rows:
        if viol <= FEASIBLE and f <= target * (1.0 + rel):
            return t, n
    return None, None


def run_hyde(problem, quick: bool):
    """hyde as a user runs it (default options); --quick: a short iteration cap, smoke test only."""
    options = SolverOptions(max_iterations=40, max_wall_time_s=30.0) if quick else SolverOptions()
    start = time.perf_counter()
    outcome = optimize(problem, options, fallback_exact=not quick)
    wall = time.perf_counter() - start
    return outcome, wall, outcome.solve.solver_stats


def run_slsqp(nlp: CountedNLP, x0, cap_s: float, maxiter: int):
    c, m = nlp.one_sided()
    trace = Trace(nlp)
    trace.record(x0)
    nlp.n_f = nlp.n_g = 0
    nlp.deadline = time.perf_counter() + cap_s
    start = time.perf_counter()
    trace.started = start
    status = ""
    try:
        res = minimize(nlp.f, x0, method="SLSQP", bounds=Bounds(nlp.lbx, nlp.ubx),
                       constraints=[{"type": "ineq", "fun": c}], callback=trace.record,
                       options={"maxiter": maxiter, "ftol": 1e-6})
        x, status, iterations = res.x, f"{res.message} (status {res.status})", int(res.nit)
    except OutOfTime:
        x, iterations = trace.last_x, len(trace.rows) - 1
        status = f"wall-time cap of {cap_s:g} s reached; last iterate reported"
    wall = time.perf_counter() - start - trace.overhead
    nlp.deadline = math.inf
    return {"x": x, "wall_s": wall, "evaluations": nlp.evaluations, "n_f": nlp.n_f, "n_g": nlp.n_g,
            "iterations": iterations, "status": status, "rows": m, "trace": trace}


def run_de(nlp: CountedNLP, x0, cap_s: float, maxiter: int, seed: int, popsize: int):
    trace = Trace(nlp)
    nlp.n_f = nlp.n_g = 0
    start = time.perf_counter()
    trace.started = start
    capped = {"hit": False}

    def callback(intermediate_result):
        trace.record(intermediate_result.x)
        if time.perf_counter() - start - trace.overhead > cap_s:
            capped["hit"] = True
            return True
        return False

    res = differential_evolution(nlp.f, Bounds(nlp.lbx, nlp.ubx), constraints=NonlinearConstraint(nlp.g, nlp.lbg, nlp.ubg),
                                 x0=x0, seed=seed, maxiter=maxiter, popsize=popsize, polish=False, callback=callback,
                                 init="latinhypercube", tol=1e-6)
    wall = time.perf_counter() - start - trace.overhead
    status = f"wall-time cap of {cap_s:g} s reached after {res.nit} generations" if capped["hit"] else \
        f"{res.message} ({res.nit} generations)"
    return {"x": res.x, "wall_s": wall, "evaluations": nlp.evaluations, "n_f": nlp.n_f, "n_g": nlp.n_g,
            "iterations": int(res.nit), "status": status, "trace": trace}


def slsqp_figure(hyde: dict, sl: dict, reached_s, cap_s: float) -> dict:
    """Speed-up of hyde over SLSQP-FD to a feasible objective within 0.5 % of hyde's.

    SLSQP's time is that of its first such iterate; if it never got there the ratio is a lower
    bound (capped) or undefined (SLSQP stopped on its own), and the note says which."""
    out = {"name": "speed-up vs SLSQP-FD", "target": ">= 20x at an objective within 0.5 %", "target_value": 20.0}
    if not hyde["verified"] or hyde["max_violation"] > FEASIBLE:
        return {**out, "figure": "n/a", "value": None, "met": False,
                "note": "hyde's own optimum is not feasible and verified in this run"}
    if reached_s is not None:
        ratio = reached_s / hyde["wall_s"]
        return {**out, "figure": f"{ratio:.1f}x", "value": ratio, "met": ratio >= 20.0,
                "note": f"SLSQP first within 0.5 % after {reached_s:.1f} s, hyde {hyde['wall_s']:.1f} s"}
    ratio = sl["wall_s"] / hyde["wall_s"]
    if "cap" in sl["status"]:
        return {**out, "figure": f">= {ratio:.1f}x", "value": ratio, "met": ratio >= 20.0,
                "note": f"SLSQP did not reach within 0.5 % in its {cap_s:g} s cap (ratio is a lower bound)"}
    return {**out, "figure": "no ratio: SLSQP failed", "value": None, "met": None, "verdict": "baseline failed",
            "note": f"SLSQP stopped on its own after {sl['wall_s']:.1f} s without a feasible point within 0.5 % ({sl['status']}); "
                    f"objective {sl['objective_kw']:.2f} kW, violation {sl['max_violation']:.2g}"}


def de_figure(hyde: dict, dr: dict, reached_evals, cap_s: float) -> dict:
    """Ratio of DE's model evaluations (to a feasible objective at least as good as hyde's) to
    hyde's (a gradient or Jacobian counted as n_x evaluations); a lower bound when DE never got there."""
    out = {"name": "evaluations vs DE", "target": ">= 100x fewer for an objective at least as good", "target_value": 100.0}
    if not hyde["verified"] or hyde["max_violation"] > FEASIBLE:
        return {**out, "figure": "n/a", "value": None, "met": False,
                "note": "hyde's own optimum is not feasible and verified in this run"}
    if reached_evals is not None:
        ratio = reached_evals / hyde["evaluations"]
        return {**out, "figure": f"{ratio:.1f}x", "value": ratio, "met": ratio >= 100.0,
                "note": f"DE reached hyde's objective after {reached_evals} evaluations, hyde used {hyde['evaluations']}"}
    ratio = dr["evaluations"] / hyde["evaluations"]
    needed = 100.0 * hyde["evaluations"]
    hours = needed / dr["evaluations"] * dr["wall_s"] / 3600.0
    return {**out, "figure": f">= {ratio:.1f}x", "value": ratio, "met": ratio >= 100.0,
            "note": f"DE did not reach a feasible objective as good as hyde's in {dr['evaluations']} evaluations "
                    f"({dr['status']}; best {dr['objective_kw']:.2f} kW, violation {dr['max_violation']:.2g}): "
                    f"the ratio is a lower bound ({dr['evaluations'] / hyde['calls']['calls']:.1f}x against hyde's "
                    f"{hyde['calls']['calls']} raw calls); showing 100x would need DE to run {needed:.0f} evaluations "
                    f"without reaching, about {hours:.1f} h at its rate here"}


def summarise(results: list[dict], slsqp_rows, de_rows, caps: dict, hyde_raw_calls: int) -> dict:
    """The figures against the targets, from the three methods' results and the baselines' traces."""
    hyde, sl, dr = results
    sl_t, sl_n = first_reaching(slsqp_rows, hyde["objective_kw"], 0.005)
    de_t, de_n = first_reaching(de_rows, hyde["objective_kw"], 0.0)
    return {"slsqp": slsqp_figure(hyde, sl, sl_t, caps["slsqp_s"]), "de": de_figure(hyde, dr, de_n, caps["de_s"]),
            "hyde_verified": hyde["verified"], "hyde_objective_kw": hyde["objective_kw"],
            "slsqp_time_to_half_percent_s": sl_t, "slsqp_evals_to_half_percent": sl_n,
            "de_evals_to_hyde_objective": de_n, "de_time_to_hyde_objective_s": de_t,
            "evaluation_ratio_vs_de_raw_calls": dr["evaluations"] / hyde_raw_calls}


def resummarise(path: Path):
    """Recompute the figures of a stored result (after a change to how they are judged)."""
    data = json.loads(Path(path).read_text())
    calls = data["results"][0]["calls"]["calls"]
    data["summary"] = summarise(data["results"], data["slsqp_trace"], data["de_trace"], data["caps"], calls)
    write_result(Path(path).parent, Path(path).stem, data)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: small problem, short caps")
    parser.add_argument("--slsqp-cap", type=float, default=None, help="SLSQP wall-time cap [s] (default 480, quick 20)")
    parser.add_argument("--slsqp-maxiter", type=int, default=1000)
    parser.add_argument("--de-cap", type=float, default=None, help="DE wall-time cap [s] (default 480, quick 20)")
    parser.add_argument("--de-maxiter", type=int, default=None, help="DE generations (default 1000, quick 3)")
    parser.add_argument("--de-popsize", type=int, default=15, help="DE population per variable (scipy's default 15)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    parser.add_argument("--resummarise", metavar="JSON", help="recompute the figures of a stored result; run nothing")
    args = parser.parse_args(argv)
    if args.resummarise:
        return resummarise(args.resummarise)
    slsqp_cap = args.slsqp_cap or (20.0 if args.quick else 480.0)
    de_cap = args.de_cap or (20.0 if args.quick else 480.0)
    de_maxiter = args.de_maxiter or (3 if args.quick else 1000)

    problem = make_problem(args.quick)
    plants = len(problem.requirements.plants())
    m = print_header("benchmark 1: co-design solve (hyde Ipopt vs SLSQP-FD vs differential evolution)",
                     {"plants": plants, "design record [s]": problem.profile.duration_s, "SLSQP cap [s]": slsqp_cap,
                      "DE cap [s]": de_cap, "DE maxiter": de_maxiter, "DE popsize": args.de_popsize, "seed": args.seed})

    outcome, hyde_wall, ipopt_stats = run_hyde(problem, args.quick)
    variables, objective, constraints = problem.build()
    nlp = CountedNLP(variables, objective, constraints, OBJECTIVE_SCALE)
    n_x = nlp.n
    counts = ipopt_counts(ipopt_stats, n_x)
    x_hyde = variables.scale(outcome.solve.values)
    x0 = variables.scale(problem.initial_guess())
    print(f"NLP: {n_x} variables, {nlp.lbg.size} constraint rows; start: objective {nlp.objective_value(x0):.3f} kW, "
          f"violation {nlp.violation(x0):.3g}", flush=True)
    print(f"hyde: {outcome.solve.status}, {outcome.solve.iterations} it, {hyde_wall:.1f} s, "
          f"objective {outcome.solve.objective:.4f} kW, calls {counts}", flush=True)

    slsqp = run_slsqp(nlp, x0, slsqp_cap, args.slsqp_maxiter)
    print(f"SLSQP: {slsqp['status']}, {slsqp['iterations']} it, {slsqp['wall_s']:.1f} s, {slsqp['evaluations']} evaluations",
          flush=True)
    de = run_de(nlp, x0, de_cap, de_maxiter, args.seed, args.de_popsize)
    print(f"DE: {de['status']}, {de['wall_s']:.1f} s, {de['evaluations']} evaluations", flush=True)

    f_hyde = nlp.objective_value(x_hyde)
    results = []
    for name, x, wall, evals, status, extra in (
            ("hyde (Ipopt, exact derivatives)", x_hyde, hyde_wall, counts["equivalent"],
             f"{outcome.solve.status}; {'; '.join(outcome.attempts)}", {"calls": counts}),
            ("scipy SLSQP, finite differences", slsqp["x"], slsqp["wall_s"], slsqp["evaluations"], slsqp["status"],
             {"n_f": slsqp["n_f"], "n_g": slsqp["n_g"], "iterations": slsqp["iterations"]}),
            ("scipy differential_evolution", de["x"], de["wall_s"], de["evaluations"], de["status"],
             {"n_f": de["n_f"], "n_g": de["n_g"], "generations": de["iterations"]})):
        values = variables.unscale(np.clip(x, nlp.lbx, nlp.ubx))
        passed, failed = verdict(problem, values)
        f_val, viol = nlp.objective_value(x), nlp.violation(x)
        results.append({"method": name, "wall_s": wall, "evaluations": evals, "objective_kw": f_val,
                        "objective_vs_hyde": f_val / f_hyde - 1.0, "max_violation": viol, "verified": passed,
                        "failed_checks": failed, "status": status, **extra})

    hyde = results[0]
    caps = {"slsqp_s": slsqp_cap, "de_s": de_cap, "de_maxiter": de_maxiter}
    summary = summarise(results, slsqp["trace"].rows, de["trace"].rows, caps, counts["calls"])
    sl_t, sl_n = summary["slsqp_time_to_half_percent_s"], summary["slsqp_evals_to_half_percent"]
    de_t, de_n = summary["de_time_to_hyde_objective_s"], summary["de_evals_to_hyde_objective"]

    print()
    print(f"{'method':34s} {'wall [s]':>9s} {'ratio':>7s} {'evaluations':>12s} {'ratio':>8s} {'objective [kW]':>15s} "
          f"{'vs hyde':>8s} {'max viol.':>10s} {'verify':>7s}")
    for r in results:
        print(f"{r['method']:34s} {r['wall_s']:9.1f} {r['wall_s'] / hyde['wall_s']:7.1f} {r['evaluations']:12d} "
              f"{r['evaluations'] / hyde['evaluations']:8.1f} {r['objective_kw']:15.4f} {100 * r['objective_vs_hyde']:+7.2f}% "
              f"{r['max_violation']:10.2e} {str(r['verified']):>7s}")
        print(f"    {r['status']}")
    print(f"hyde model evaluations: {counts['calls']} calls (f {counts['n_call_nlp_f']}, g {counts['n_call_nlp_g']}, "
          f"grad_f {counts['n_call_nlp_grad_f']}, jac_g {counts['n_call_nlp_jac_g']}, hess_l {counts['n_call_nlp_hess_l']}); "
          f"{counts['equivalent']} with a gradient/Jacobian counted as n_x = {n_x} evaluations")
    print(f"SLSQP: first feasible iterate within 0.5 % of hyde's objective after {fmt(sl_t, '.1f')} s, {sl_n} evaluations")
    print(f"DE: first feasible generation at least as good as hyde after {fmt(de_t, '.1f')} s, {de_n} evaluations")
    for key in ("slsqp", "de"):
        f = summary[key]
        print(f"{f['name']}: {f['figure']} (target {f['target']}): {f.get('verdict') or ('met' if f['met'] else 'missed')}; "
              f"{f['note']}")
    write_result(args.out, "codesign_solve" + ("_quick" if args.quick else ""),
                 {"benchmark": "codesign_solve", "quick": args.quick, "machine": m, "n_x": n_x, "n_g": int(nlp.lbg.size),
                  "plants": plants, "caps": caps,
                  "results": results, "summary": summary,
                  "slsqp_trace": slsqp["trace"].rows, "de_trace": de["trace"].rows})


if __name__ == "__main__":
    main()
