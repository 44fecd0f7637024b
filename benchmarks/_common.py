"""Helpers shared by the benchmarks: machine description, Ipopt statistics, the NLP as numpy
functions, result files.

Every benchmark runs hyde and its baseline in the same process, on the same problem, from the
same starting point, and reports ratios; counts of model evaluations are exact and do not
depend on the load of the machine, wall times do (the machine is shared).
"""
from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import numpy as np

from optimize.result_file import write_json_atomic

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "results" / "benchmarks"


# --------------------------------------------------------------------------- machine


def machine() -> dict:
    """Cores, memory, CPU model, versions and the load at the time of the call."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem_gib = math.nan
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem_gib = int(line.split()[1]) / 1024 ** 2
    except OSError:
        pass
    import scipy

    return {"cores": os.cpu_count(), "memory_gib": round(mem_gib, 1), "cpu": cpu, "python": platform.python_version(),
            "casadi": ca.__version__, "scipy": scipy.__version__, "load": load()}


def load() -> dict:
    """Load averages and the other processes using CPU now (ps), to note next to wall times."""
    out = {"loadavg": [round(x, 2) for x in os.getloadavg()]}
    try:
        ps = subprocess.run(["ps", "-eo", "pid,ppid,pcpu,etime,args", "--sort=-pcpu"], capture_output=True, text=True,
                            timeout=10).stdout.splitlines()[1:]
        mine = {os.getpid(), os.getppid()}
        busy = []
        for line in ps:
            parts = line.split(None, 4)
            if len(parts) < 5 or float(parts[2]) < 20.0 or int(parts[0]) in mine or int(parts[1]) in mine:
                continue
            busy.append(f"{parts[2]}% {parts[4][:90]}")
        out["busy_processes"] = busy[:6]
    except (OSError, ValueError, subprocess.SubprocessError):
        pass
    return out


def print_header(title: str, settings: dict):
    m = machine()
    print(f"== {title}", flush=True)
    print(f"machine: {m['cores']} cores, {m['memory_gib']} GiB, {m['cpu']}; python {m['python']}, casadi {m['casadi']}, "
          f"scipy {m['scipy']}")
    print(f"load average at start: {m['load']['loadavg']}; other busy processes: "
          f"{'; '.join(m['load'].get('busy_processes', [])) or 'none'}")
    print("settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()), flush=True)
    return m


# --------------------------------------------------------------------------- Ipopt statistics


EVAL_KEYS = ("n_call_nlp_f", "n_call_nlp_g", "n_call_nlp_grad_f", "n_call_nlp_jac_g", "n_call_nlp_hess_l")


class CreatedSolvers(list):
    """The solvers, and when each was constructed (perf_counter) in ``created_at``."""

    def __init__(self):
        super().__init__()
        self.created_at: list[float] = []


@contextmanager
def capture_nlpsol():
    """Every solver ``casadi.nlpsol`` creates inside the block and when it was created, so that
    setup and solve time can be told apart.  (Ipopt runs in a child process, so the statistics
    are read from ``SolveOutcome.solver_stats``, not from these objects.)"""
    created = CreatedSolvers()
    original = ca.nlpsol

    def recording(*args, **kwargs):
        solver = original(*args, **kwargs)
        created.append(solver)
        created.created_at.append(time.perf_counter())
        return solver

    ca.nlpsol = recording
    try:
        yield created
    finally:
        ca.nlpsol = original


def ipopt_counts(runs: list[dict], n_x: int) -> dict:
    """Model evaluations of the Ipopt runs, summed over the runs (L-BFGS and a possible exact retry).

    ``calls``: every call of the objective, the constraints, the objective's gradient, the
    constraints' Jacobian and the Lagrangian's Hessian counted as one.  ``equivalent``: a
    gradient or Jacobian counted as ``n_x`` evaluations (the n_x forward-mode directions, one
    per decision variable, which is also what a one-sided finite-difference Jacobian costs
    beyond its base point) and a Hessian as ``n_x * (n_x + 1) / 2``: an upper count that makes
    hyde's figures comparable with the finite-difference baselines' raw counts.
    """
    total = {k: 0 for k in EVAL_KEYS}
    iterations = 0
    for st in runs:
        for k in EVAL_KEYS:
            total[k] += int(st.get(k, 0))
        iterations += int(st.get("iter_count", 0))
    calls = sum(total.values())
    equivalent = (total["n_call_nlp_f"] + total["n_call_nlp_g"] + n_x * (total["n_call_nlp_grad_f"] + total["n_call_nlp_jac_g"])
                  + n_x * (n_x + 1) // 2 * total["n_call_nlp_hess_l"])
    return {**total, "calls": calls, "equivalent": equivalent, "iterations": iterations, "runs": len(runs)}


# --------------------------------------------------------------------------- the NLP as numpy functions


class CountedNLP:
    """hyde's own NLP (scaled decision vector, the objective as Ipopt sees it, the scaled
    constraint vector) as numpy functions that count their calls.

    ``deadline``: past this perf_counter time every call raises :class:`OutOfTime`, which is how
    a baseline without a wall-time option is capped; ``best`` keeps the last point evaluated
    and the feasible-or-least-violating one, so a capped run still reports what it reached.
    """

    def __init__(self, variables, objective, constraints, objective_scale: float = 1.0):
        self.n = len(variables)
        self.f_fn = ca.Function("f", [variables.scaled], [objective / objective_scale])
        self.g_fn = ca.Function("g", [variables.scaled], [constraints.vector()])
        self.lbg, self.ubg = constraints.bounds()
        self.lbx, self.ubx = variables.bounds_scaled()
        self.objective_scale = objective_scale
        self.n_f = self.n_g = 0
        self.deadline = math.inf
        self.started = time.perf_counter()

    def check_time(self):
        if time.perf_counter() > self.deadline:
            raise OutOfTime()

    def f(self, x):
        self.check_time()
        self.n_f += 1
        return float(self.f_fn(np.asarray(x, dtype=float)))

    def g(self, x):
        self.check_time()
        self.n_g += 1
        return np.asarray(self.g_fn(np.asarray(x, dtype=float)), dtype=float).ravel()

    @property
    def evaluations(self) -> int:
        return self.n_f + self.n_g

    def violation(self, x) -> float:
        """Largest violation of a constraint row or a variable bound, in the NLP's scaled units
        (each constraint group divided by its engineering scale, variables by their nominal)."""
        x = np.asarray(x, dtype=float)
        g = np.asarray(self.g_fn(x), dtype=float).ravel()
        rows = np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0)
        box = np.maximum(np.maximum(self.lbx - x, x - self.ubx), 0.0)
        return float(max(np.max(rows), np.max(box)))

    def objective_value(self, x) -> float:
        """Objective in its own unit (undo the scale Ipopt sees)."""
        return float(self.f_fn(np.asarray(x, dtype=float))) * self.objective_scale

    def one_sided(self):
        """The constraints as ``c(x) >= 0`` rows (finite lower and upper bounds stacked), for SLSQP."""
        lo, hi = np.isfinite(self.lbg), np.isfinite(self.ubg)
        lbg, ubg = self.lbg[lo], self.ubg[hi]

        def c(x):
            g = self.g(x)
            return np.concatenate([g[lo] - lbg, ubg - g[hi]])

        return c, int(lo.sum() + hi.sum())


class OutOfTime(Exception):
    """A baseline reached its wall-time cap."""


# --------------------------------------------------------------------------- results


def default_smsp_problem():
    """(system, case, variables, objective, constraints) of the default SMSP co-design, as the one
    path builds it (optimize.system_run._Problem)."""
    from optimize.system_run import _Problem, load_system

    system = load_system("design.systems.smsp_system")
    case = system.case()
    return (system, case, *_Problem(system, case).build())


def write_result(out_dir, name: str, data: dict) -> Path:
    """``out_dir/<name>.json``, atomically (hyde's own writer; numpy values made plain first)."""
    path = Path(out_dir) / f"{name}.json"
    write_json_atomic(path, json.loads(json.dumps(data, default=_plain)))
    print(f"wrote {path}", flush=True)
    return path


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON data")


def peak_rss_mib() -> float:
    """Peak resident memory [MiB] of this process or of the largest child it waited for,
    whichever is larger: Ipopt runs in a forked child (optimize.hard_limit), which starts
    with the parent's pages, so its peak is the solve's.  (Linux ru_maxrss is in KiB.)"""
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, children) / 1024.0


def fit_exponent(x, y) -> float:
    """Slope of log y against log x by least squares."""
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    return float(np.polyfit(lx, ly, 1)[0])


def fmt(value, spec=".3g") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)

