"""Where the default SMSP co-design solve spends its time (issue 12, "a solve that is fast").

The default SS5 / destroyer / time-scale-0.5 problem, solved cold from the default start by the
default solver (SLSQP, ``optimize.slsqp``, with its row exchange) and by the baseline, Ipopt
with the limited-memory Hessian (the solver before it), and by SLSQP on every row (before the
exchange), in the same run.  For each: status and iterations, the wall
time split into the model's evaluations (the t_wall_nlp_* counters) and the rest (the solver's
own work on the constraint rows), and the cost of one evaluation of g, its Jacobian and the
objective's gradient at the start, per constraint kind.

    .venv/bin/python benchmarks/solve_cost.py
"""
from __future__ import annotations

import sys
import time
import casadi as ca

from design.systems.smsp import SMSPParams
from design.systems.smsp_design import SMSPDuty, SMSPProblem, SMSPRequirements, demand_mean_supply_velocity
from optimize.solve import SolverOptions, solve


def _per_call_ms(fn, x0, repeats: int = 5) -> float:
    fn(x0)
    started = time.perf_counter()
    for _ in range(repeats):
        fn(x0)
    return (time.perf_counter() - started) / repeats * 1e3


def _kind(name: str) -> str:
    if "margin (|" in name:
        return "loop |S| and |T| grid"
    if "tracking" in name:
        return "tracking (smooth max over the record)"
    if "damping" in name:
        return "damping (eq. 1)"
    return "duty over the record (accumulator, pressures, pump)"


def evaluation_costs(problem: SMSPProblem) -> list[tuple[str, int, float, float]]:
    """(kind, rows, one evaluation [ms], one Jacobian [ms]) per constraint kind, and the objective."""
    variables, objective, cons = problem.build()
    x, x0 = variables.scaled, variables.scale(problem.initial_guess())
    kinds: dict[str, list] = {}
    for group, _ in cons.slices():
        kinds.setdefault(_kind(group.name), []).append(group.expr / group.scale)
    out = []
    for kind, exprs in kinds.items():
        e = ca.vertcat(*exprs)
        out.append((kind, int(e.numel()), _per_call_ms(ca.Function("g", [x], [e]), x0),
                    _per_call_ms(ca.Function("j", [x], [ca.jacobian(e, x)]), x0)))
    out.append(("objective (value, gradient)", 1, _per_call_ms(ca.Function("f", [x], [objective]), x0),
                _per_call_ms(ca.Function("df", [x], [ca.gradient(objective, x)]), x0)))
    return out


def cold_solve(problem: SMSPProblem, method: str, row_exchange: bool = True) -> dict:
    """One cold solve in this process (no hard limit): status, iterations, wall, evaluations, the rest."""
    variables, objective, cons = problem.build()
    outcome = solve(variables, objective, cons, problem.initial_guess(),
                    SolverOptions(method=method, max_iterations=1000, hard_limit_grace=None, row_exchange=row_exchange), objective_scale=10.0)
    stats = outcome.solver_stats[0]
    evaluations = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
    return {"status": outcome.status, "iterations": outcome.iterations, "wall_s": outcome.wall_time_s,
            "evaluations_s": evaluations, "rest_s": outcome.wall_time_s - evaluations,
            "pump_kw": outcome.values["pump_power_w"] / 1e3, "objective": outcome.objective,
            "rows": stats.get("rows_in_subproblem", int(cons.vector().numel()))}


def main() -> int:
    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty())
    demand_mean_supply_velocity(problem.duty, problem.params.mast_spacing_m)  # the training records, once, untimed
    print("| constraint kind | rows | evaluation ms | Jacobian ms |\n|---|---:|---:|---:|")
    for kind, rows, g_ms, j_ms in evaluation_costs(problem):
        print(f"| {kind} | {rows} | {g_ms:.1f} | {j_ms:.1f} |")
    runs = {"default: SLSQP (optimize.slsqp), rows exchanged": cold_solve(problem, "slsqp"),
            "baseline: Ipopt, limited-memory Hessian": cold_solve(problem, "ipopt"),
            "SLSQP on every row (before the exchange)": cold_solve(problem, "slsqp", row_exchange=False)}
    print("\n| solver | status | iterations | wall s | evaluations s | rest s | rest per iteration s | objective | pump kW "
          "| rows in the subproblem |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in runs.items():
        print(f"| {name} | {r['status']} | {r['iterations']} | {r['wall_s']:.1f} | {r['evaluations_s']:.1f} | "
              f"{r['rest_s']:.1f} | {r['rest_s'] / max(r['iterations'], 1):.3f} | {r['objective']:.6f} | "
              f"{r['pump_kw']:.3f} | {r['rows']} |")
    default, base, every_row = runs.values()
    print(f"\nspeed-up of the exchange over SLSQP on every row: {every_row['wall_s'] / default['wall_s']:.2f}x; "
          f"objectives differ by {100 * abs(default['objective'] / every_row['objective'] - 1):.4f} %")
    print(f"speed-up of the default over the baseline: {base['wall_s'] / default['wall_s']:.1f}x; iterations "
          f"{default['iterations']} / {base['iterations']}; objectives differ by "
          f"{100 * abs(default['objective'] / base['objective'] - 1):.4f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
