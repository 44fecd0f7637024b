"""The SMSP co-design solve with the accumulator step compiled to C (design.compiled) against the
same solve in CasADi's virtual machine (the baseline, ``HYDE_COMPILE=0``), in the same run.

Each solve runs in its own process (whether a process compiles is decided once in it), cold,
from the default start, with the default solver; the table gives iterations, wall time, the
model's evaluations and the objective, and the summary the speed-up and whether the two
optima are the same bit for bit.

    .venv/bin/python benchmarks/compiled_model.py
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_ONE_SOLVE = """
import json, sys
sys.path.insert(0, "benchmarks")
from design.compiled import is_compiling
from design.systems.smsp import SMSPParams
from design.systems.smsp_design import SMSPDuty, SMSPProblem, SMSPRequirements, demand_mean_supply_velocity
from solve_cost import cold_solve
problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty())
demand_mean_supply_velocity(problem.duty, problem.params.mast_spacing_m)  # the training records, untimed
print(json.dumps({**cold_solve(problem, "slsqp"), "compiled": is_compiling()}))
"""


def one_solve(compile_: bool) -> dict:
    env = {**os.environ, "HYDE_COMPILE": "1" if compile_ else "0"}
    done = subprocess.run([sys.executable, "-c", _ONE_SOLVE], cwd=ROOT, env=env, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    runs = {"baseline: CasADi's virtual machine (HYDE_COMPILE=0)": one_solve(False),
            "default: accumulator step compiled (design.compiled)": one_solve(True)}
    print("| model | compiled | status | iterations | wall s | evaluations s | objective |")
    print("|---|---|---|---:|---:|---:|---:|")
    for name, r in runs.items():
        print(f"| {name} | {r['compiled']} | {r['status']} | {r['iterations']} | {r['wall_s']:.1f} | "
              f"{r['evaluations_s']:.1f} | {r['objective']!r} |")
    base, default = runs.values()
    print(f"\nspeed-up of the solve: {base['wall_s'] / default['wall_s']:.2f}x, of the evaluations: "
          f"{base['evaluations_s'] / default['evaluations_s']:.2f}x; the same iterations and objective bit for bit: "
          f"{base['iterations'] == default['iterations'] and base['objective'] == default['objective']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
