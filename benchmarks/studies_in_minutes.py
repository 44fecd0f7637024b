"""Studies in minutes (issue 24): the solve, a record's certification, `hyde verify` and the SMSP
studies, each against a baseline measured in the same run.

    .venv/bin/python benchmarks/studies_in_minutes.py [--out results/benchmarks] [--skip-studies] [--quick]

1. **Ipopt first-class.** The default SMSP case (sea state 5, destroyer, time scale 0.5) solved
   cold from the default start by SLSQP (the default solver), by Ipopt with the row exchange
   (optimize.ipopt_exchange, the Ipopt path now) and by Ipopt on every row (the Ipopt path
   before, the baseline).
2. **A record's certification.** The default optimum (tests/data/smsp_demo_optimum.json) on
   unseen records, both payloads, by the current code and by the code at :data:`BASELINE_COMMIT`
   (design/systems/smsp_simulate.py and design/profiles/seastate.py as they were, loaded from
   git into this process); CPU seconds per record, and CVODES's steps per record against the
   closed loop's 11 states.
3. **`hyde verify`** of that optimum on 50 records and at target 0.99 on 299, and the 50-record
   run at the baseline commit (a git worktree), each a fresh process with the default workers.
4. **The SMSP studies** (``hyde study smsp-batch``, ``smsp-pareto`` and ``smsp-pareto --quick``,
   two workers, fresh output folders): wall time and every point's verdict.

Every figure is stored with its command, the commit, the machine and the load average around it.
"""
from __future__ import annotations

import argparse
import csv
import datetime as dt
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import DEFAULT_OUT, ROOT, default_smsp_problem, machine
from optimize.result_file import write_json_atomic

BASELINE_COMMIT = "503dbb0"  # main before issue 24's work
DEMO_OPTIMUM = ROOT / "tests" / "data" / "smsp_demo_optimum.json"
HYDE = str(ROOT / ".venv" / "bin" / "hyde")


def commit() -> str:
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()


def stamp() -> dict:
    return {"date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commit": commit(),
            "loadavg": [round(x, 2) for x in os.getloadavg()]}


def figure(name, value, unit, target, met, command, note, started: dict) -> dict:
    end = stamp()
    return {"name": name, "value": value, "unit": unit, "target": target, "met": met, "command": command, "note": note,
            "date": started["date"], "commit": started["commit"],
            "load": {"start": started["loadavg"], "end": end["loadavg"]}}


# --------------------------------------------------------------------------- 1. the solve


def solves() -> list[dict]:
    from optimize.solve import SolverOptions, solve

    system, case, variables, objective, constraints = default_smsp_problem()
    x0 = system.initial_guess(case)
    runs = {}
    for label, options in (("SLSQP (default)", SolverOptions(method="slsqp")),
                           ("Ipopt, row exchange", SolverOptions(method="ipopt")),
                           ("Ipopt, every row (before)", SolverOptions(method="ipopt", row_exchange=False))):
        started = time.perf_counter()
        out = solve(variables, objective, constraints, x0, replace_limit(options), objective_scale=system.objective_scale(case))
        wall = time.perf_counter() - started
        stats = out.solver_stats[0]
        model = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
        runs[label] = {"status": out.status, "iterations": out.iterations, "wall_s": wall, "pump_kw": out.values["pump_power_w"] / 1e3,
                       "objective": out.objective, "model_s": model, "rows": stats.get("rows_in_subproblem", len(constraints.vector().nz))}
        print(f"  {label:28s} {out.status:28s} {out.iterations:4d} it {wall:7.2f} s (model {model:.2f} s) "
              f"pump {runs[label]['pump_kw']:.4f} kW", flush=True)
    return runs


def replace_limit(options):
    from dataclasses import replace

    return replace(options, hard_limit_grace=None, max_wall_time_s=600.0)


# --------------------------------------------------------------------------- 2. one record


def baseline_modules(tmp: Path):
    """design.profiles.seastate and design.systems.smsp_simulate as at BASELINE_COMMIT, as the
    throwaway modules (seastate_base, smsp_simulate_base)."""
    modules = {}
    for name, path in (("seastate_base", "design/profiles/seastate.py"),
                       ("smsp_simulate_base", "design/systems/smsp_simulate.py")):
        text = subprocess.run(["git", "show", f"{BASELINE_COMMIT}:{path}"], capture_output=True, text=True, cwd=ROOT,
                              check=True).stdout
        file = tmp / f"{name}.py"
        file.write_text(text.replace("from design.profiles.seastate import", "from seastate_base import"))
        spec = importlib.util.spec_from_file_location(name, file)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        modules[name] = module
    return modules["seastate_base"], modules["smsp_simulate_base"]


def records(count: int) -> dict:
    import numpy as np

    import design.systems.smsp_simulate as current
    from design.profiles import seastate
    from design.systems.smsp_system import SYSTEM, design_parts, problem
    from optimize.result_file import read_result_file
    from optimize.system_run import load_design

    data, where = read_result_file(DEMO_OPTIMUM)
    design = load_design(SYSTEM, data, where)
    p, gains = design_parts(design.case, design.values)
    prob = problem(design.case)
    duty, req, structure = prob.duty, prob.requirements, design.case.requirements.structure
    payloads = (min(req.payloads_kg), max(req.payloads_kg))
    seeds = [duty.verify_seed + 100 + k for k in range(count)]  # records neither run has cached
    with tempfile.TemporaryDirectory() as tmp:
        base_seastate, base_simulate = baseline_modules(Path(tmp))

        def run(profile_module, simulate_module, seed):
            profile = profile_module.sea_state_profile(duty.sea_state, duty.ship, duty.time_scale, seed=seed,
                                                       duration_s=duty.verify_duration_s or 300.0 * duty.time_scale,
                                                       n_components=duty.n_components)
            if hasattr(simulate_module, "simulate_payloads"):  # as smsp_checks.record_checks runs them
                return simulate_module.simulate_payloads(p, gains, structure, profile, payloads)
            return [simulate_module.simulate(p, gains, structure, profile, payload) for payload in payloads]

        out = {}
        for label, (prof_mod, sim_mod) in (("current", (seastate, current)), ("baseline", (base_seastate, base_simulate))):
            run(prof_mod, sim_mod, seeds[0] - 50)  # builds and caches what a certification builds once
            cpu, wall = time.process_time(), time.perf_counter()
            traces = [run(prof_mod, sim_mod, s) for s in seeds]
            out[label] = {"cpu_s_per_record": (time.process_time() - cpu) / count,
                          "wall_s_per_record": (time.perf_counter() - wall) / count,
                          "worst_heave_mm": max(float(np.max(np.abs(t.heave_error_m))) * 1e3 for ts in traces for t in ts)}
            print(f"  {label:9s} {out[label]['cpu_s_per_record']:.3f} s CPU per record (both payloads), worst heave "
                  f"{out[label]['worst_heave_mm']:.3f} mm", flush=True)
        steps = current_steps(p, gains, structure, duty, seeds[0], payloads[-1])
        out["cvodes"] = steps
    return out


def current_steps(p, gains, structure, duty, seed, payload) -> dict:
    """CVODES's steps and right-hand-side calls over one record (the heavy payload), chunk by
    chunk as design.systems.smsp_simulate.simulate runs it."""
    import numpy as np

    import design.systems.smsp_simulate as sim

    profile = duty.profile("verify", seed)
    loop = sim._loop(p, gains, structure, (float(payload),), profile.heave.omega_rad_s.size,
                     profile.pitch.omega_rad_s.size, float(profile.fade_s), 0.01, 10.0, 1e-6, sim.ABSOLUTE_TOLERANCE)
    grid, components = sim._grid(profile, 0.01), sim._record_parameters(profile)
    x, k, steps, calls = loop.x0, 0, 0, 0
    while k < len(grid) - 1:
        n = min(loop.per_chunk, len(grid) - 1 - k)
        xf = np.asarray(loop.integrator(x0=x, p=np.append(grid[k], components))["xf"])
        stats = loop.integrator.stats()
        steps, calls = steps + int(stats["nsteps"]), calls + int(stats["nfevals"])
        x, k = xf[:, n - 1], k + n
    return {"record_s": float(grid[-1]), "states": int(loop.x0.size), "steps": steps, "rhs_calls": calls}


# --------------------------------------------------------------------------- 3. hyde verify


def timed(command: list[str], env=None, cwd=None) -> tuple[float, int, str]:
    started = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, env=env, cwd=cwd)
    return time.perf_counter() - started, proc.returncode, (proc.stdout + proc.stderr).strip().splitlines()[-1:]


def verifies() -> list[dict]:
    out = []
    runs = (("50 records", [], 20.0, "certified"),
            # the verdict at 0.99, which stops once a failed record decides it (a sequential test)
            ("299 records, target 0.99, to its verdict", ["--records", "299", "--target", "0.99"], 120.0, "a verdict"),
            # every one of 299 records run: at target 0.9 no few failures decide the verdict early
            ("299 records, every record run (target 0.9)", ["--records", "299", "--target", "0.9"], 120.0, "a verdict"))
    for label, extra, target, needs in runs:
        command = [HYDE, "verify", str(DEMO_OPTIMUM.relative_to(ROOT)), *extra]
        started = stamp()
        wall, code, last = timed(command, cwd=ROOT)
        print(f"  hyde verify, {label}: exit {code} in {wall:.1f} s: {last}", flush=True)
        ok = code == 0 if needs == "certified" else code in (0, 1)
        out.append(figure(f"hyde verify of the default optimum, {label}", wall, "s", f"<= {target:g} s, {needs}",
                          wall <= target and ok, "hyde " + " ".join(command[1:]), f"exit {code}; {last[0] if last else ''}",
                          started))
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), BASELINE_COMMIT], capture_output=True, cwd=ROOT,
                       check=True)
        try:
            env = {**os.environ, "PYTHONPATH": str(tree)}
            command = [str(ROOT / ".venv" / "bin" / "python"), "-m", "studies.cli", "verify", str(DEMO_OPTIMUM)]
            started = stamp()
            wall, code, last = timed(command, env=env, cwd=tree)
            print(f"  hyde verify at {BASELINE_COMMIT}, 50 records: exit {code} in {wall:.1f} s", flush=True)
            out.append(figure(f"hyde verify of the default optimum, 50 records, at {BASELINE_COMMIT} (baseline)", wall, "s",
                              "reported", None, f"PYTHONPATH=<worktree of {BASELINE_COMMIT}> python -m studies.cli verify "
                              f"{DEMO_OPTIMUM.relative_to(ROOT)}", f"exit {code}", started))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], capture_output=True, cwd=ROOT)
    return out


# --------------------------------------------------------------------------- 4. the studies


def studies(quick_only: bool) -> list[dict]:
    out = []
    runs = [("smsp-pareto --quick", ["smsp-pareto", "--quick"], 300.0)]
    if not quick_only:
        runs += [("smsp-batch", ["smsp-batch"], 600.0), ("smsp-pareto", ["smsp-pareto"], 600.0)]
    for label, args, target in runs:
        with tempfile.TemporaryDirectory() as tmp:
            command = [HYDE, "study", *args, "--workers", "2", "--out", tmp]
            started = stamp()
            wall, code, last = timed(command, cwd=ROOT)
            outcomes = verdicts(Path(tmp))
            failed = outcomes.get("failed", 0)
            text = ", ".join(f"{n} {k}" for k, n in sorted(outcomes.items())) + (f" ({last[0].split('; ', 1)[-1]})" if last else "")
            print(f"  hyde study {label}: exit {code} in {wall / 60:.1f} min: {text}", flush=True)
            out.append(figure(f"hyde study {label}", wall / 60.0, "min", f"<= {target / 60:g} min, no point failed",
                              wall <= target and failed == 0 and sum(outcomes.values()) > 0,
                              f"hyde study {' '.join(args)} --workers 2 --out <fresh folder>", f"exit {code}; {text}", started))
            if label == "smsp-batch":
                solves_s = point_solve_times(Path(tmp))
                slowest = max(solves_s, key=solves_s.get)
                over = sorted(f"{k} {v:.0f} s" for k, v in solves_s.items() if v > 15.0)
                out.append(figure("slowest SMSP batch case's solve (every solve, relaxed and retries included)",
                                  solves_s[slowest], "s", "<= 15 s", solves_s[slowest] <= 15.0,
                                  f"hyde study {' '.join(args)} --workers 2 (the points' _solve_time_s)",
                                  f"{slowest}; over 15 s: {', '.join(over) or 'none'}; median "
                                  f"{sorted(solves_s.values())[len(solves_s) // 2]:.1f} s over the {len(solves_s)} cases "
                                  f"that solve (the rest are refused before any solve)", started))
    return out


def point_solve_times(folder: Path) -> dict:
    """{point: seconds its solves took} of the cases that were solved (a case refused before any
    solve has none)."""
    import json

    out = {}
    for path in sorted((folder / "points").glob("*.json")):
        row = json.loads(path.read_text()).get("row", {})
        if row.get("attempts"):
            out[path.stem] = float(row.get("_solve_time_s") or 0.0)
    return out


def verdicts(folder: Path) -> dict:
    """{outcome: count} over the study's CSV rows (batch: ``outcome``; Pareto: ``verdict`` or ``status``)."""
    counts: dict = {}
    for path in folder.glob("*.csv"):
        with path.open() as handle:
            for row in csv.DictReader(handle):
                if row.get("outcome"):  # the batch
                    key = row["outcome"]
                else:  # a Pareto point (studies.smsp_pareto.mark_fronts): failed, beyond its front's end, or verified
                    key = row.get("point") if row.get("point") in ("failed", "beyond the front's end") else "verified"
                counts[key] = counts.get(key, 0) + 1
    return counts


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    parser.add_argument("--quick", action="store_true", help="5 records, and only the quick Pareto of the studies")
    parser.add_argument("--skip-studies", action="store_true", help="leave out part 4 (the studies, about 20 minutes)")
    args = parser.parse_args(argv)
    out_dir = Path(args.out)
    result = {"machine": machine(), "baseline_commit": BASELINE_COMMIT, "figures": []}
    figures = result["figures"]

    print("== 1. the default SMSP solve", flush=True)
    started = stamp()
    runs = solves()
    result["solves"] = runs
    slsqp, ipopt, before = runs["SLSQP (default)"], runs["Ipopt, row exchange"], runs["Ipopt, every row (before)"]
    ratio = ipopt["wall_s"] / slsqp["wall_s"]
    gap = abs(ipopt["pump_kw"] - slsqp["pump_kw"]) / slsqp["pump_kw"]
    figures.append(figure("Ipopt / SLSQP wall time, default SMSP case", ratio, "x", "<= 1.5x", ratio <= 1.5,
                          "benchmarks/studies_in_minutes.py (part 1)",
                          f"Ipopt {ipopt['iterations']} it {ipopt['wall_s']:.1f} s (model {ipopt['model_s']:.1f} s, "
                          f"{ipopt['rows']} rows); SLSQP {slsqp['iterations']} it {slsqp['wall_s']:.1f} s; Ipopt on every "
                          f"row (before): {before['status']}, {before['iterations']} it, {before['wall_s']:.1f} s. SLSQP "
                          f"stays the SMSP's default solver (System.solver_method) because it is the faster here; Ipopt "
                          f"is its fallback and the other systems' solver", started))
    figures.append(figure("Ipopt pump power against SLSQP's", 100 * gap, "%", "<= 1 %", gap <= 0.01,
                          "benchmarks/studies_in_minutes.py (part 1)",
                          f"{ipopt['pump_kw']:.4f} kW against {slsqp['pump_kw']:.4f} kW", started))

    print("== 2. one record's certification, both payloads", flush=True)
    started = stamp()
    count = 5 if args.quick else 20
    rec = records(count)
    result["records"] = rec
    speedup = rec["baseline"]["cpu_s_per_record"] / rec["current"]["cpu_s_per_record"]
    figures.append(figure("certification: a record's cost, baseline / current", speedup, "x", ">= 3x", speedup >= 3.0,
                          "benchmarks/studies_in_minutes.py (part 2)",
                          f"{count} records of the default optimum, both payloads: {rec['current']['cpu_s_per_record']:.3f} s "
                          f"CPU against {rec['baseline']['cpu_s_per_record']:.3f} s at {BASELINE_COMMIT}; worst heave "
                          f"{rec['current']['worst_heave_mm']:.3f} / {rec['baseline']['worst_heave_mm']:.3f} mm; CVODES "
                          f"{rec['cvodes']['steps']} steps and {rec['cvodes']['rhs_calls']} right-hand sides of "
                          f"{rec['cvodes']['states']} states per {rec['cvodes']['record_s']:g} s payload run", started))

    print("== 3. hyde verify", flush=True)
    figures.extend(verifies())

    if not args.skip_studies:
        print("== 4. the SMSP studies", flush=True)
        figures.extend(studies(args.quick))

    path = out_dir / f"studies_in_minutes{'_quick' if args.quick else ''}.json"
    write_json_atomic(path, result)
    print(f"wrote {path}")
    for f in figures:
        print(f"  {f['name']}: {f['value']:.3g} {f['unit']} (target {f['target']}: "
              f"{'met' if f['met'] else ('reported' if f['met'] is None else 'missed')})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
