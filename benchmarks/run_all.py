"""Run hyde's benchmarks (issue 5), each in its own subprocess, and summarise figure against target.

    python benchmarks/run_all.py [--quick] [--only NAME ...] [--write-md] [--render]

Each benchmark script writes ``results/benchmarks/<name>[_quick].json``; this script reads them
back, prints one table of every figure against its target (met / missed), writes
``results/benchmarks/summary.json`` and, with ``--write-md``, rewrites ``BENCHMARKS.md``.
``--render`` runs nothing: it rebuilds the summary (and BENCHMARKS.md) from the stored files.
The machine's load average is sampled every 15 s while the benchmarks run (wall times depend
on it; evaluation counts do not).
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from _common import DEFAULT_OUT, ROOT, fit_exponent, fmt, machine
from optimize.result_file import write_json_atomic
from studies.reporting import write_text_atomic

HERE = Path(__file__).resolve().parent

# name, script, timeout quick [s], timeout full [s], what the issue asks
BENCHMARKS = (
    ("codesign_solve", "codesign_solve.py", 240, 2400, "co-design solve: hyde vs SLSQP-FD and differential evolution"),
    ("verification_simulation", "verification_simulation.py", 180, 1500, "verification simulation vs solve_ivp"),
    ("pareto_continuation", "pareto_continuation.py", 300, 3000, "Pareto front: warm continuation vs cold solves"),
    ("scaling", "scaling.py", 180, 1800, "solve time and memory vs record length and plant-family size"),
    ("study_throughput", "study_throughput.py", 180, 900, "study throughput: serial, Dask LocalCluster (2 workers)"),
    ("studies_in_minutes", "studies_in_minutes.py", 900, 3600, "studies in minutes: the solve, certification, hyde verify "
                                                               "and the SMSP studies (issue 24)"),
)
CURRENT = "studies_in_minutes"  # the benchmark whose figures head BENCHMARKS.md

# What limits a figure when it misses its target: the mechanism, checked against the run's
# own numbers in each benchmark's JSON (the per-figure note) before it is written down.
LIMITS = {
    "speed-up vs SLSQP-FD": "SLSQP with finite differences, started where hyde starts (the initial guess, "
                            "infeasible), ends in a line-search failure within seconds, still infeasible: there is "
                            "no time-to-objective to divide. A ratio would need a start SLSQP can work from, which "
                            "is not the same-start comparison the issue asks for, so the target is neither shown "
                            "met nor missed.",
    "evaluations vs DE": "the wall-time cap on DE bounds the ratio that can be shown (see the note: DE had no "
                         "feasible point yet when stopped). hyde's count is an upper one: each exact-Hessian call is "
                         "counted as n_x (n_x + 1) / 2 evaluations and each gradient or Jacobian as n_x; "
                         "against hyde's raw calls the lower bound is the second figure in the note.",
    "speed-up vs solve_ivp Radau at matched accuracy": "Radau reaches the accuracy at a loose tolerance on this "
                                                       "record (see the table); not analysed further.",
    "speed-up vs solve_ivp LSODA at matched accuracy": "probably (not measured): LSODA needs few steps on this "
                                                       "smooth record (it switches to its non-stiff Adams method "
                                                       "where it can), so the Python "
                                                       "overhead per right-hand-side call that slows solve_ivp is "
                                                       "small. Not the cause (checked): CVODES's restart at each 1 s "
                                                       "chunk of hyde's simulate (60 s record: 0.70 s with 1 s "
                                                       "chunks, 0.61 s in one chunk) and building the closed loop "
                                                       "(0.04 s). Counting CVODES's steps against LSODA's was not done.",
    "whole front / one cold solve": "a warm start gives Ipopt the neighbour's design but not its multipliers, "
                                    "barrier parameter or L-BFGS memory, so each point is a full (shorter) solve; "
                                    "and a point below the front's end (12.7 L in the full study) has no feasible "
                                    "design, so its solve runs to its limits (at most 2 x 160 s, optimize/hard_limit.py). "
                                    "Until 2026-12-17 the benchmark's front went down to 6 L, beyond that end.",
    "Ipopt / SLSQP wall time, default SMSP case": (
        "the interior point's iterations: 139 against SLSQP's 58, each about 104 ms of CPU against 60 (the Jacobian "
        "of the 8,794 rows is 34 ms of both; Ipopt's limited-memory Hessian costs it 2 x 20 back solves with the KKT "
        "matrix an iteration). Near the optimum 96 rows lie within 1e-3 of their bounds and their Jacobian has rank "
        "11 in the 17 variables, most of them the |T| <= 1 rows of the phase margins at the grid's lowest "
        "frequencies, where |T| tends to 1 on every plant whatever the gains: SLSQP's active set works on a basis of "
        "them, the interior point drives all of them to their bounds at once. From SLSQP's optimum perturbed by 1 %, "
        "SLSQP converges in 9 iterations and Ipopt does not in 400. benchmarks/ipopt_variants.py measures 20 "
        "variants against SLSQP in one run (BENCHMARKS.md log, \"Ipopt variants\"): histories of 6, 10 and 30, SR1, "
        "the exact Hessian (198 iterations, 60 s), barrier strategies, correctors, scalings, the start, SPRAL for "
        "MUMPS (HSL's solvers are not in this CasADi build), and a dense BFGS in the 17 variables given to Ipopt "
        "as its Hessian, which brings Ipopt's own work to 67 ms an iteration but takes 309 iterations. None "
        "takes fewer than 138 iterations. The row exchange itself took Ipopt from 400 iterations without "
        "converging (74 s, at 503dbb0's records) to 139 and 15 s."),
    "slowest SMSP batch case's solve (every solve, relaxed and retries included)": (
        "the cases that cannot be met: SLSQP's first solve must show that the rows cannot all hold before the relaxed "
        "problem gives the shortfalls. The frigate at sea state 5 and time scale 0.5 crawled at a violation of 0.746 "
        "to the 400-iteration limit (32 s); a run whose exact-penalty merit has not fallen by 1e-6 (relative) in 40 "
        "iterations while infeasible now stops as infeasible, without the penalty raises (an earlier try that raised "
        "the penalty after the stall made it slower, 61 s against 57 s), and the case takes 9.4 s with the same "
        "shortfalls. Every case that can be met solves in 4-11 s; the carrier at sea state 4 and time scale 0.5 is "
        "11 s since SLSQP lets a diverging run go on once its restarts are used up (23dad1d)."),
    "study throughput": "the 2 workers share the machine's 2 cores with other processes (see the "
                        "load average at the benchmark's start), so a second worker adds little CPU; the points are short "
                        "(about half a second), so starting the local Dask cluster's worker processes and importing "
                        "CasADi in them weighs on the Dask figure.",
}


class LoadSampler(threading.Thread):
    def __init__(self, every_s: float = 15.0):
        super().__init__(daemon=True)
        self.every_s, self.samples, self.stopped = every_s, [], threading.Event()

    def run(self):
        while not self.stopped.is_set():
            self.samples.append(os.getloadavg()[0])
            self.stopped.wait(self.every_s)

    def summary(self) -> dict:
        s = self.samples or [os.getloadavg()[0]]
        return {"min": round(min(s), 2), "mean": round(sum(s) / len(s), 2), "max": round(max(s), 2), "samples": len(s)}


def run_one(script: str, quick: bool, out: Path, timeout_s: float) -> dict:
    """Run a benchmark script, echoing its output; wall time, exit code and its peak RSS."""
    cmd = [sys.executable, str(HERE / script), "--out", str(out)] + (["--quick"] if quick else [])
    env = {**os.environ, "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=HERE)
    timer = threading.Timer(timeout_s, proc.kill)
    timer.start()
    for line in proc.stdout:
        print("    " + line.rstrip(), flush=True)
    _, status, usage = os.wait4(proc.pid, 0)
    timer.cancel()
    proc.returncode = os.waitstatus_to_exitcode(status)
    return {"command": " ".join([".venv/bin/python", f"benchmarks/{script}"] + (["--quick"] if quick else [])),
            "wall_s": time.perf_counter() - start, "returncode": proc.returncode,
            "timed_out": proc.returncode == -9, "peak_rss_mib": usage.ru_maxrss / 1024.0}


def figures_of(result: dict) -> list[dict]:
    """Every figure a benchmark's summary holds (a dict with 'figure' and 'target'); a benchmark
    that lists its ``figures`` (:data:`CURRENT`) gives them with their value and unit as the figure."""
    if isinstance(result.get("figures"), list):
        return [{**f, "figure": f"{f['value']:.3g} {f['unit']}"} for f in result["figures"]]
    return [v for v in result.get("summary", {}).values() if isinstance(v, dict) and "figure" in v]


def stopped_front_figure(result: dict, run: dict) -> dict | None:
    """The Pareto figure as a lower bound when the run was stopped inside the warm chain: the
    unfinished point had run for at least the subprocess's wall time less the finished solves
    and a 10 s allowance for start-up."""
    warm, cold, n = result["warm"], result["cold"], len(result["values_l"])
    if result.get("summary") or not run or not warm or len(warm) == n:
        return None
    finished = sum(r["wall_s"] for r in warm) + sum(r["wall_s"] for r in cold[1:])
    unfinished = max(run["wall_s"] - finished - 10.0, 0.0)
    ratio = (sum(r["wall_s"] for r in warm) + unfinished) / warm[0]["wall_s"]
    done = ", ".join(f"{r['epsilon']:g} L in {r['wall_s']:.0f} s" for r in warm) + " (the first is the cold anchor)"
    return {"name": "whole front / one cold solve", "target": "<= 3x", "target_value": 3.0, "value": ratio,
            "figure": f">= {ratio:.1f}x", "met": False if ratio > 3.0 else None,
            "verdict": "missed" if ratio > 3.0 else "incomplete",
            "note": f"the run was stopped while point {len(warm) + 1} of {n} of the warm chain "
                    f"({result['values_l'][len(warm)]:g} L) was still solving after at least {unfinished:.0f} s; "
                    f"finished: {done}; the ratio is a lower bound"}


def verdict(f: dict) -> str:
    if f.get("verdict"):
        return f["verdict"]
    return "reported" if f.get("met") is None else ("met" if f["met"] else "missed")


def collect(out: Path, quick: bool, runs: dict) -> list[dict]:
    entries = []
    for name, _, _, _, title in BENCHMARKS:
        path = out / f"{name}{'_quick' if quick else ''}.json"
        result = json.loads(path.read_text()) if path.exists() else None
        figures = figures_of(result) if result else []
        if name == "pareto_continuation" and result and not figures:
            figures = [f for f in [stopped_front_figure(result, runs.get(name))] if f]
        entries.append({"name": name, "title": title, "run": runs.get(name), "path": str(path.relative_to(ROOT))
                        if path.is_relative_to(ROOT) else str(path), "result": result, "figures": figures})
    return entries


def print_summary(entries: list[dict]):
    print()
    print(f"{'benchmark':24s} {'figure':58s} {'target':34s} {'verdict':8s}")
    for e in entries:
        if not e["figures"]:
            run = e["run"] or {}
            print(f"{e['name']:24s} {'no result' + (' (timed out)' if run.get('timed_out') else ''):58s}")
        for f in e["figures"]:
            print(f"{e['name']:24s} {f['name'] + ': ' + f['figure']:58.58s} {f['target']:34.34s} {verdict(f):8s}")


# --------------------------------------------------------------------------- BENCHMARKS.md


KEPT_MARKER = "<!-- sections below are written by their own benchmark scripts; run_all.py keeps them -->"


def kept_sections(path: Path) -> str:
    """The part of BENCHMARKS.md after KEPT_MARKER (figures of benchmarks run_all.py does not run,
    e.g. benchmarks/robustness.py), the marker included; empty when there is none."""
    text = path.read_text() if path.exists() else ""
    return "\n" + text[text.index(KEPT_MARKER):] if KEPT_MARKER in text else ""


def current_figures(entries: list[dict]) -> list[str]:
    """The head of BENCHMARKS.md: the figures of :data:`CURRENT`, each with its command, commit,
    date and the load around it."""
    entry = next((e for e in entries if e["name"] == CURRENT), None)
    result = entry and entry["result"]
    if not result:
        return ["## Current figures", "", f"No result of `benchmarks/{CURRENT}.py` yet.", ""]
    m = result["machine"]
    lines = ["## Current figures", "",
             f"From `benchmarks/{CURRENT}.py` (`.venv/bin/python benchmarks/run_all.py --only {CURRENT} --write-md`), "
             f"on {m['cores']} cores, {m['memory_gib']} GiB, {m['cpu']}; Python {m['python']}, CasADi {m['casadi']}. "
             f"Baselines are measured in the same run: the Ipopt path before the row exchange, and the code at "
             f"{result['baseline_commit']} (before issue 24). Load is the 1, 5 and 15 minute load average at the "
             f"figure's start and end.", "",
             "| figure | value | target | verdict | commit | date | load (start / end) | command |",
             "| --- | ---: | --- | --- | --- | --- | --- | --- |"]
    for f in result["figures"]:
        verdict_ = "reported" if f["met"] is None else ("met" if f["met"] else "missed")
        lines.append(f"| {f['name']} | **{f['value']:.3g} {f['unit']}** | {f['target']} | {verdict_} | {f['commit']} | "
                     f"{f['date']} | {f['load']['start']} / {f['load']['end']} | `{f['command']}` |")
    lines.append("")
    for f in result["figures"]:
        lines.append(f"- {f['name']}: {f['note']}.")
        if f["met"] is False and f["name"] in LIMITS:
            lines.append(f"  What limits it: {LIMITS[f['name']]}")
    return lines + [""]


LOG_HEADING = "## Log"
LOG_INTRO = ("Earlier runs: every section says when, on what and with which command it was measured. None of it is "
             "a current figure unless the table above repeats it.")


def head(entries: list[dict]) -> list[str]:
    """The title, how the file is written, and the current figures."""
    return ["# Benchmarks", "",
            "hyde against a named baseline on the same problem, in the same run, from the same starting point "
            "(issue 5). Written by `benchmarks/run_all.py --write-md` from the JSON files in `results/benchmarks/`; "
            "rerun with `make bench` (then `.venv/bin/python benchmarks/run_all.py --render --write-md`), "
            "or one benchmark with `--only NAME`.", "",
            *current_figures(entries)]


def previous_log(path: Path) -> str:
    """The log of the BENCHMARKS.md at ``path``, kept as it is when only the current figures were
    measured again: from its log heading on, or (a file from before the heading) everything after
    its first paragraph."""
    text = path.read_text() if path.exists() else ""
    if LOG_HEADING + "\n" in text:
        return text[text.index(LOG_HEADING + "\n"):]
    body = text.split("\n\n", 2)[2] if text.count("\n\n") >= 2 else ""
    return f"{LOG_HEADING}\n\n{LOG_INTRO}\n\n{body}"


def markdown(entries: list[dict], meta: dict) -> str:
    m = meta["machine"]
    load = meta.get("load_during_run") or {}
    lines = [*head(entries), LOG_HEADING, "", LOG_INTRO, "",
             f"- {'Started' if meta.get('date_is_start') else 'Date (end of the run)'}: {meta['date']}; command: `{meta['command']}`{' (quick sizes: smoke figures only)' if meta['quick'] else ''}; "
             f"total {meta.get('total_s', 0) / 60:.0f} min.",
             f"- Machine: {m['cores']} cores, {m['memory_gib']} GiB, {m['cpu']}; Python {m['python']}, "
             f"CasADi {m['casadi']}, SciPy {m['scipy']}.",
             f"- Load average (1 min) during the run: min {load.get('min', '-')}, mean {load.get('mean', '-')}, "
             f"max {load.get('max', '-')} on {m['cores']} cores. **The machine was shared**: other solves "
             "and test runs were using the CPU, so wall times (and ratios of wall times) are pessimistic and noisy; "
             "model-evaluation counts and growth exponents are less affected. A rerun on a quiet machine "
             "may give different wall-time figures.",
             *[f"- Rerun later: `{r['command']}`, started {r['date']} ({r['total_s'] / 60:.0f} min, load average min "
               f"{r['load_during_run']['min']}, mean {r['load_during_run']['mean']}, max {r['load_during_run']['max']}); "
               f"its figures replace the full run's." for r in meta.get("reruns", [])],
             "",
             "## Summary", "", "| benchmark | figure | target | verdict |", "| --- | --- | --- | --- |"]
    for e in entries:
        if e["name"] == CURRENT:
            continue
        if not e["figures"]:
            lines.append(f"| {e['name']} | no result{' (timed out)' if (e['run'] or {}).get('timed_out') else ''} | | missed |")
        for f in e["figures"]:
            lines.append(f"| {e['name']} | {f['name']}: **{f['figure']}** | {f['target']} | {verdict(f)} |")
    lines.append("")
    for e in entries:
        if e["name"] != CURRENT:
            lines += section(e)
    return "\n".join(lines) + "\n"


def section(e: dict) -> list[str]:
    run, result = e["run"] or {}, e["result"]
    out = [f"## {e['title']}", ""]
    if run:
        out.append(f"Command: `{run['command']}` ({run['wall_s'] / 60:.1f} min, peak RSS {run['peak_rss_mib']:.0f} MiB). "
                   f"Result: `{e['path']}`.")
    elif result:
        out.append(f"Result: `{e['path']}`.")
    if result is None:
        return out + ["", "No result file: the benchmark did not finish.", ""]
    load = result.get("machine", {}).get("load", {})
    out += [f"Load average at its start: {load.get('loadavg')}.", ""]
    out += DETAILS[e["name"]](result)
    for f in e["figures"]:
        out.append(f"- **{f['name']}: {f['figure']}** (target {f['target']}, {verdict(f)}): {f['note']}.")
        if f.get("met") is not True and f["name"] in LIMITS:
            out.append(f"  What limits it: {LIMITS[f['name']]}")
    return out + [""]


def details_codesign(r: dict) -> list[str]:
    out = [f"{r['n_x']} decision variables, {r['n_g']} constraint rows, {r['plants']} plants; caps: SLSQP "
           f"{r['caps']['slsqp_s']:g} s, DE {r['caps']['de_s']:g} s / {r['caps']['de_maxiter']} generations.", "",
           "| method | wall [s] | model evaluations | objective [kW] | vs hyde | max violation | verified | status |",
           "| --- | ---: | ---: | ---: | ---: | ---: | --- | --- |"]
    for x in r["results"]:
        out.append(f"| {x['method']} | {x['wall_s']:.1f} | {x['evaluations']} | {x['objective_kw']:.3f} | "
                   f"{100 * x['objective_vs_hyde']:+.2f} % | {x['max_violation']:.2g} | {x['verified']} | {x['status']} |")
    calls = r["results"][0].get("calls", {})
    out += ["", f"hyde's evaluations: {calls.get('calls')} raw calls (f {calls.get('n_call_nlp_f')}, g "
                f"{calls.get('n_call_nlp_g')}, grad f {calls.get('n_call_nlp_grad_f')}, jac g {calls.get('n_call_nlp_jac_g')}, "
                f"Hessian {calls.get('n_call_nlp_hess_l')}), counted in the table with each gradient/Jacobian as n_x "
                f"evaluations and each Hessian as n_x (n_x + 1) / 2. The baselines' counts are every objective and "
                f"constraint-vector call, their finite differences included.", ""]
    return out


def details_simulation(r: dict) -> list[str]:
    ref = r["reference"]
    out = [f"{r['duration_s']:g} s record; reference CVODES rtol {ref['rtol']:g} ({ref['wall_s']:.1f} s; it differs "
           f"from rtol 1e-12 by {ref['error_vs_1e-12']:.1e}). Error: largest difference over 60 checkpoints of heave, pitch, "
           "mast positions, load and supply pressures, each relative to its peak over the record.", "",
           "| integrator | rtol | wall [s] | error |", "| --- | ---: | ---: | ---: |"]
    for x in r["runs"]:
        err = "capped" if x["error"] is None else f"{x['error']:.2e}"
        out.append(f"| {x['integrator']} | {x['rtol']:.0e} | {x['wall_s']:.2f} | {err} |")
    return out + [""]


def details_pareto(r: dict) -> list[str]:
    out = ["| accumulator allowed [L] | warm [s] | warm it | warm kW | cold [s] | cold it | cold kW |",
           "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for i, w in enumerate(r["warm"]):
        c = r["cold"][i] if i < len(r["cold"]) else None
        if c:
            cold = f"{c['wall_s']:.1f} | {c.get('iterations')} | {fmt(c.get('objective'), '.3f')}"
        else:
            cold = "the same solve (cold anchor) | |" if i == 0 else "not run | |"
        out.append(f"| {w['epsilon']:g} | {w['wall_s']:.1f} | {w.get('iterations')} | {fmt(w.get('objective'), '.3f')} | "
                   f"{cold} |")
    n = len(r["values_l"])
    if not r.get("complete", True):
        out += ["", f"**Incomplete**: the run was stopped after {len(r['warm'])} of the {n} warm-chain solves (the "
                    f"first, the anchor, is the cold reference) and {max(len(r['cold']) - 1, 0)} of the {n - 1} "
                    "other cold solves."]
    out += ["", f"{n} points (the issue asks for 25). The full size: "
                f"`.venv/bin/python benchmarks/pareto_continuation.py --points 25`.", ""]
    return out


def details_scaling(r: dict) -> list[str]:
    out = [f"Fixed {r['iterations']} Ipopt iterations per case (L-BFGS), each case in its own process.", "",
           "| sweep | size | plants | constraint rows | whole call [s] | setup [s] | s per iteration | peak RSS [MiB] |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for kind, rows in r["cases"].items():
        for x in rows:
            if "error" in x:
                out.append(f"| {kind} | {x['size']:g} | | | {x['error']} | | | |")
            else:
                out.append(f"| {kind} | {x['size']:g} | {x['plants']} | {x['constraint_rows']} | {x['wall_s']:.1f} | "
                           f"{x['setup_s']:.1f} | {x['s_per_iteration']:.3f} | {x['peak_rss_mib']:.0f} |")
    out.append("")
    for kind, rows in r["cases"].items():  # a least-squares slope can hide a steeper end: show each step's
        ok = [x for x in rows if "error" not in x]
        steps = [f"{a['size']:g}->{b['size']:g}: {fit_exponent([a['size'], b['size']], [a['s_per_iteration'], b['s_per_iteration']]):.2f}"
                 for a, b in zip(ok, ok[1:])]
        out.append(f"Exponent of the time per iteration between neighbouring sizes ({kind}): {', '.join(steps)}.")
    out += ["", "Each case is one run on a shared machine whose load changed during the sweep, so the steps between "
                "neighbouring sizes are noisy; the figure is the least-squares exponent over the whole range."]
    return out + [""]


def details_throughput(r: dict) -> list[str]:
    out = ["| mode | wall [s] | points/s | x serial | efficiency | processes |", "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for x in r["modes"]:
        out.append(f"| {x['mode']} | {x['wall_s']:.1f} | {x['points_per_s']:.2f} | {x['speedup']:.2f} | "
                   f"{x['efficiency']:.2f} | {x['processes']} |")
    return out + ["", f"Same results in every mode: {r['same_results']}.", ""]


DETAILS = {"codesign_solve": details_codesign, "verification_simulation": details_simulation,
           "pareto_continuation": details_pareto, "scaling": details_scaling, "study_throughput": details_throughput}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes and short caps (a few minutes)")
    parser.add_argument("--only", nargs="+", choices=[b[0] for b in BENCHMARKS], help="run only these benchmarks")
    parser.add_argument("--write-md", action="store_true", help="rewrite BENCHMARKS.md from the results")
    parser.add_argument("--render", action="store_true", help="run nothing; summarise the stored results")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    out = Path(args.out).resolve()
    summary_path = out / f"summary{'_quick' if args.quick else ''}.json"
    previous = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    runs = {e["name"]: e["run"] for e in previous.get("benchmarks", []) if e.get("run")}
    meta = previous.get("meta", {}) if args.render else {}

    if not args.render:
        sampler = LoadSampler()
        sampler.start()
        started, started_date = time.perf_counter(), dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        m = machine()
        print(f"hyde benchmarks{' (quick)' if args.quick else ''}: {m['cores']} cores, {m['cpu']}, load {m['load']['loadavg']}",
              flush=True)
        for name, script, t_quick, t_full, title in BENCHMARKS:
            if args.only and name not in args.only:
                continue
            print(f"== {name}: {title}", flush=True)
            runs[name] = run_one(script, args.quick, out, t_quick if args.quick else t_full)
            print(f"== {name}: exit {runs[name]['returncode']}, {runs[name]['wall_s']:.0f} s", flush=True)
        sampler.stopped.set()
        this = {"date": started_date, "date_is_start": True, "quick": args.quick,
                "command": ".venv/bin/python benchmarks/run_all.py" + (" --quick" if args.quick else "")
                           + (f" --only {' '.join(args.only)}" if args.only else ""),
                "total_s": time.perf_counter() - started, "machine": m, "load_during_run": sampler.summary()}
        if args.only and previous.get("meta"):  # a partial rerun: the full run's description stays, the rerun is noted
            meta = {**previous["meta"], "reruns": previous["meta"].get("reruns", []) + [this]}
        else:
            meta = this
    meta.setdefault("machine", machine())
    meta.setdefault("date", "-")
    meta.setdefault("command", "-")
    meta.setdefault("quick", args.quick)
    entries = collect(out, args.quick, runs)
    print_summary(entries)
    write_json_atomic(summary_path, {"meta": meta, "benchmarks": [
        {"name": e["name"], "run": e["run"], "figures": e["figures"]} for e in entries]})
    print(f"wrote {summary_path}")
    if args.write_md:
        path = ROOT / "BENCHMARKS.md"
        if any(e["result"] for e in entries if e["name"] != CURRENT):
            text = markdown(entries, meta) + kept_sections(path)
        else:  # only the current figures were measured: the log stays as it was
            text = "\n".join(head(entries)) + "\n" + previous_log(path)
        write_text_atomic(path, text)
        print(f"wrote {path}")
    failed = [n for n, r in runs.items() if r and r["returncode"] != 0 and (not args.only or n in args.only)]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
