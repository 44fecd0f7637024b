"""Can Ipopt be made as fast as SLSQP on the default SMSP co-design (issue 24, item 1)?

SLSQP (the baseline, measured in the same run) and Ipopt through ``optimize.ipopt_exchange``
(the row exchange, the same 8,794 rows as SLSQP's subproblem) with one option changed at a
time: the Hessian (limited-memory histories and update, exact, and a dense damped BFGS in the
17 variables given to Ipopt as its Hessian), the barrier strategy, the corrector, the scaling,
the linear solver (this CasADi build has MUMPS and SPRAL; HSL's are not in it) and the
start.  Each row gives the status, iterations, CPU time, CPU per iteration, the pump power
and the CPU ratio against SLSQP's.  CPU time, so that the table holds on a loaded machine.

A second table starts both solvers at SLSQP's optimum, exactly and with every value perturbed
by 1, 3 and 10 % (seeded): how many iterations each needs near the answer.  A third counts the
rows nearly active at that optimum, by group, and the rank of their Jacobian: many nearly
active rows spanning few directions are what an interior point handles worst.

    .venv/bin/python benchmarks/ipopt_variants.py [--only SUBSTRING]
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _common import default_smsp_problem  # noqa: E402
from optimize.result_file import write_json_atomic  # noqa: E402
from optimize.slsqp import near_low_points, row_margins  # noqa: E402
from optimize.solve import SolverOptions, solve  # noqa: E402

OUT = ROOT / "results" / "benchmarks" / "ipopt_variants.json"

VARIANTS = [  # (label, SolverOptions changes, Ipopt options)
    ("Ipopt, the path's options (L-BFGS history 20)", {}, {}),
    ("L-BFGS history 6 (Ipopt's default)", {}, {"limited_memory_max_history": 6}),
    ("L-BFGS history 10", {}, {"limited_memory_max_history": 10}),
    ("L-BFGS history 30", {}, {"limited_memory_max_history": 30}),
    ("limited-memory SR1", {}, {"limited_memory_update_type": "sr1"}),
    ("L-BFGS initialisation scalar2", {}, {"limited_memory_initialization": "scalar2"}),
    ("exact Hessian", {"exact_hessian": True}, {}),
    ("monotone barrier", {}, {"mu_strategy": "monotone"}),
    ("mu oracle loqo", {}, {"mu_oracle": "loqo"}),
    ("adaptive mu globalisation kkt-error", {}, {"adaptive_mu_globalization": "kkt-error"}),
    ("adaptive mu never-monotone mode", {}, {"adaptive_mu_globalization": "never-monotone-mode"}),
    ("Mehrotra predictor-corrector", {}, {"mehrotra_algorithm": "yes"}),
    ("affine corrector", {}, {"corrector_type": "affine"}),
    ("multiplier step alpha_for_y full", {}, {"alpha_for_y": "full"}),
    ("no NLP scaling", {}, {"nlp_scaling_method": "none"}),
    ("objective scaled x10", {}, {"obj_scaling_factor": 10.0}),
    ("objective scaled x0.1", {}, {"obj_scaling_factor": 0.1}),
    ("bound_push and bound_frac 0.1", {}, {"bound_push": 0.1, "bound_frac": 0.1}),
    ("start in the restoration phase", {}, {"start_with_resto": "yes"}),
    ("linear solver SPRAL", {}, {"linear_solver": "spral"}),
]
STRUCTURED = "dense damped BFGS in the 17 variables as Ipopt's Hessian"


def run_solve(label, options, setup) -> dict:
    system, case, variables, objective, constraints = setup
    options = replace(options, hard_limit_grace=None, max_wall_time_s=600.0)
    cpu, wall = time.process_time(), time.perf_counter()
    out = solve(variables, objective, constraints, system.initial_guess(case), options,
                objective_scale=system.objective_scale(case))
    return {"variant": label, "status": out.status, "iterations": out.iterations, "cpu_s": time.process_time() - cpu,
            "wall_s": time.perf_counter() - wall, "pump_kw": out.values["pump_power_w"] / 1e3}


def run_structured(setup, damping: float = 0.2) -> dict:
    """Ipopt with its Hessian of the Lagrangian a dense 17 x 17 BFGS matrix (Powell-damped, as
    SLSQP's), updated from the gradients of the Lagrangian at the iterates Ipopt already
    evaluated: no 2 x history low-rank KKT solves an iteration.  On the initial row set."""
    system, case, variables, objective, constraints = setup
    x, n = variables.scaled, variables.scaled.numel()
    f = objective / system.objective_scale(case)
    g_all = ca.Function("g_all", [x], [constraints.vector()])
    lbx, ubx = variables.bounds_scaled()
    lbg, ubg = constraints.bounds()
    x0 = np.asarray(variables.scale(system.initial_guess(case)), dtype=float).ravel()
    rows = np.flatnonzero(near_low_points(np.asarray(g_all(x0)).ravel(), lbg, ubg,
                                          [slice(b.start, b.stop) for b in constraints.record_blocks()]))
    g = g_all(x)[rows.tolist()]
    gradient_f = ca.Function("grad_f", [x], [f, ca.gradient(f, x)])
    jacobian_g = ca.Function("jac_g", [x], [g, ca.jacobian(g, x)])
    seen: dict[bytes, dict] = {}
    quasi_newton = {"B": np.eye(n), "x": None}

    def at(key: bytes) -> dict:
        point = seen.setdefault(key, {})
        if "grad_f" not in point:
            point["grad_f"] = np.asarray(gradient_f(np.frombuffer(key))[1]).ravel()
        if "jac_g" not in point:
            point["jac_g"] = jacobian_g(np.frombuffer(key))[1].sparse()
        return point

    class Cached(ca.Callback):
        def __init__(self, name, function, store, outputs):
            ca.Callback.__init__(self)
            self.function, self.store, self.outputs = function, store, outputs
            self.construct(name, {})

        def get_n_in(self): return 2
        def get_n_out(self): return 2
        def get_name_in(self, i): return ("x", "p")[i]
        def get_name_out(self, i): return self.outputs[i]
        def get_sparsity_in(self, i): return ca.Sparsity.dense(n, 1) if i == 0 else ca.Sparsity(0, 0)
        def get_sparsity_out(self, i): return self.function.sparsity_out(i)

        def eval(self, args):
            xv = np.asarray(args[0], dtype=float).ravel()
            value, derivative = self.function(xv)
            seen.setdefault(xv.tobytes(), {})[self.store] = (np.asarray(derivative).ravel() if self.store == "grad_f"
                                                             else derivative.sparse())
            return [value, derivative]

    class Hessian(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("bfgs_hessian", {})

        def get_n_in(self): return 4
        def get_n_out(self): return 1
        def get_name_in(self, i): return ("x", "p", "lam_f", "lam_g")[i]
        def get_name_out(self, i): return "triu_hess_gamma_x_x"
        def get_sparsity_in(self, i):
            return (ca.Sparsity.dense(n, 1), ca.Sparsity(0, 0), ca.Sparsity.dense(1, 1), ca.Sparsity.dense(len(rows), 1))[i]
        def get_sparsity_out(self, i): return ca.Sparsity.upper(n)

        def eval(self, args):
            xv, sigma, lam = np.asarray(args[0], float).ravel(), float(args[2]), np.asarray(args[3], float).ravel()
            key, last = xv.tobytes(), quasi_newton["x"]

            def grad_lagrangian(k):
                point = at(k)
                return sigma * point["grad_f"] + point["jac_g"].T @ lam

            if last is not None and last != key:
                s = xv - np.frombuffer(last)
                y = grad_lagrangian(key) - grad_lagrangian(last)
                B = quasi_newton["B"]
                Bs = B @ s
                sBs, sy = float(s @ Bs), float(s @ y)
                if sBs > 1e-14:
                    theta = 1.0 if sy >= damping * sBs else (1.0 - damping) * sBs / (sBs - sy)
                    r = theta * y + (1.0 - theta) * Bs
                    B = B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / float(s @ r)
                    quasi_newton["B"] = 0.5 * (B + B.T)
            quasi_newton["x"] = key
            for k in [k for k in seen if k != key][:-2]:
                del seen[k]
            return [ca.triu(ca.DM(quasi_newton["B"]))]

    callbacks = [Cached("grad_f_cached", gradient_f, "grad_f", ("f", "grad_f_x")),
                 Cached("jac_g_cached", jacobian_g, "jac_g", ("g", "jac_g_x")), Hessian()]
    ipopt = {"max_iter": 400, "tol": 1e-6, "acceptable_tol": 1e-4, "acceptable_iter": 10, "sb": "yes",
             "mu_strategy": "adaptive", "nlp_scaling_method": "gradient-based", "print_level": 0}
    solver = ca.nlpsol("structured", "ipopt", {"x": x, "f": f, "g": g},
                       {"ipopt": ipopt, "print_time": False, "grad_f": callbacks[0], "jac_g": callbacks[1],
                        "hess_lag": callbacks[2]})
    cpu, wall = time.process_time(), time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg[rows], ubg=ubg[rows])
    stats = solver.stats()
    y = np.asarray(sol["x"], dtype=float).ravel()
    worst = float(np.min(row_margins(np.asarray(g_all(y)).ravel(), lbg, ubg)))
    return {"variant": STRUCTURED, "status": stats["return_status"], "iterations": int(stats["iter_count"]),
            "cpu_s": time.process_time() - cpu, "wall_s": time.perf_counter() - wall,
            "pump_kw": variables.unscale(y)["pump_power_w"] / 1e3, "worst_row_margin": worst}


def near_active_rows(setup, optimum: dict, within=(1e-4, 1e-3)) -> dict:
    """At ``optimum``: the rows within each scaled distance of their bound, by group, and the
    numerical rank of their Jacobian (rows normalised; singular values above 1e-6 of the largest)."""
    _, _, variables, _, constraints = setup
    x = variables.scaled
    y = variables.scale(optimum)
    g = np.asarray(ca.Function("g", [x], [constraints.vector()])(y), dtype=float).ravel()
    lbg, ubg = constraints.bounds()
    margins = row_margins(g, lbg, ubg)
    jacobian = ca.Function("jac_g", [x], [ca.jacobian(constraints.vector(), x)])(y)
    out = {"variables": int(x.numel()), "by_group": {}}
    for tol in within:
        rows = np.flatnonzero(margins < tol)
        jac = np.asarray(jacobian[rows.tolist(), :].full())
        singular = np.linalg.svd(jac / np.linalg.norm(jac, axis=1, keepdims=True), compute_uv=False)
        out[f"{tol:g}"] = {"rows": int(len(rows)), "rank": int((singular > 1e-6 * singular[0]).sum())}
        for group, sl in constraints.slices():
            count = int((margins[sl] < tol).sum())
            if count:
                out["by_group"].setdefault(group.name, {})[f"{tol:g}"] = count
    return out


def near_optimum(setup, spreads=(0.0, 0.01, 0.03, 0.1), seed: int = 0) -> list[dict]:
    """SLSQP and Ipopt (the path's options) from SLSQP's optimum, each value perturbed by
    ``spread`` (relative, normal, clipped into the bounds); the first entry counts the rows
    nearly active at the optimum (:func:`near_active_rows`)."""
    system, case, variables, objective, constraints = setup
    options = dict(hard_limit_grace=None, max_wall_time_s=600.0)
    optimum = solve(variables, objective, constraints, system.initial_guess(case), SolverOptions(method="slsqp", **options),
                    objective_scale=system.objective_scale(case)).values
    out = [{"spread": None, "near_active": near_active_rows(setup, optimum)}]
    rng = np.random.default_rng(seed)
    for spread in spreads:
        start = {v.name: min(max(optimum[v.name] * (1.0 + spread * rng.standard_normal()), v.lower), v.upper)
                 for v in variables.variables}
        row = {"spread": spread}
        for method in ("slsqp", "ipopt"):
            cpu = time.process_time()
            result = solve(variables, objective, constraints, start, SolverOptions(method=method, **options),
                           objective_scale=system.objective_scale(case))
            row[method] = {"status": result.status, "iterations": result.iterations, "cpu_s": time.process_time() - cpu,
                           "pump_kw": result.values["pump_power_w"] / 1e3}
        print(row, flush=True)
        out.append(row)
    return out


def tables(data: dict) -> str:
    """The run's tables in Markdown, with its command, commit, date and load."""
    rows, near, base = data["rows"], data["near_optimum"], data["rows"][0]
    lines = [f"`.venv/bin/python benchmarks/ipopt_variants.py` at {data['commit']}, {data['date']}; load {data['load_start']} "
             f"at the start, {data['load_end']} at the end.", "",
             "| variant | status | iterations | CPU s | wall s | CPU ms / iteration | pump kW | CPU / SLSQP's |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['variant']} | {r['status']} | {r['iterations']} | {r['cpu_s']:.1f} | {r['wall_s']:.1f} | "
                     f"{1e3 * r['cpu_s'] / max(r['iterations'], 1):.0f} | {r['pump_kw']:.4f} | "
                     f"{r['cpu_s'] / base['cpu_s']:.2f} |")
    if near:
        if data.get("near_date"):
            lines += ["", f"The starts near the optimum and the nearly active rows: `--near-only`, {data['near_date']}, "
                          f"load {data['near_load']} at its end."]
        lines += ["", "| start | SLSQP iterations | SLSQP CPU s | Ipopt status | Ipopt iterations | Ipopt CPU s | "
                      "Ipopt pump kW |", "|---|---:|---:|---|---:|---:|---:|"]
        for r in near:
            if r["spread"] is None:
                continue
            lines.append(f"| SLSQP's optimum, perturbed {100 * r['spread']:.0f} % | {r['slsqp']['iterations']} | "
                         f"{r['slsqp']['cpu_s']:.1f} | {r['ipopt']['status']} | {r['ipopt']['iterations']} | "
                         f"{r['ipopt']['cpu_s']:.1f} | {r['ipopt']['pump_kw']:.4f} |")
    for r in near:
        if r["spread"] is None:
            a = r["near_active"]
            tols = [k for k in a if k not in ("variables", "by_group")]
            lines += ["", "At SLSQP's optimum: " + "; ".join(
                f"{a[t]['rows']} rows within {t} of their bound, their Jacobian of rank {a[t]['rank']} in "
                f"{a['variables']} variables" for t in tols) + ".", "",
                "| group | " + " | ".join(f"rows within {t}" for t in tols) + " |", "|---|" + "---:|" * len(tols)]
            for name, counts in a["by_group"].items():
                lines.append(f"| {name.replace('|', chr(92) + '|')} | " + " | ".join(str(counts.get(t, 0)) for t in tols) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="run only the variants whose label contains this")
    ap.add_argument("--render", action="store_true", help=f"print the tables of the last run ({OUT.name})")
    ap.add_argument("--near-only", action="store_true",
                    help="run only the starts near the optimum and the count of nearly active rows, kept with the last run's variants")
    args = ap.parse_args(argv)
    if args.render:
        print(tables(json.loads(OUT.read_text())))
        return 0
    if args.near_only:
        data = json.loads(OUT.read_text())
        data.update(near_optimum=near_optimum(default_smsp_problem()), near_date=dt.datetime.now(dt.timezone.utc).strftime(
            "%Y-%m-%d %H:%M UTC"), near_load=[round(v, 2) for v in os.getloadavg()])
        write_json_atomic(OUT, data)
        print(tables(data))
        return 0
    started = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load_start = [round(v, 2) for v in os.getloadavg()]
    setup = default_smsp_problem()
    rows = [run_solve("SLSQP (baseline, hyde's default)", SolverOptions(method="slsqp"), setup)]
    print(rows[-1], flush=True)
    for label, changes, ipopt in VARIANTS:
        if args.only.lower() in label.lower():
            rows.append(run_solve(label, SolverOptions(method="ipopt", ipopt_options=ipopt, **changes), setup))
            print(rows[-1], flush=True)
    if args.only.lower() in STRUCTURED.lower():
        rows.append(run_structured(setup))
        print(rows[-1], flush=True)
    near = near_optimum(setup) if not args.only else []
    data = {"date": started, "load_start": load_start, "load_end": [round(v, 2) for v in os.getloadavg()],
            "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                     cwd=ROOT).stdout.strip(), "rows": rows, "near_optimum": near}
    if not args.only:  # a partial run does not replace the last whole one
        write_json_atomic(OUT, data)
    print("\n" + tables(data))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
