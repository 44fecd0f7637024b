"""The resumable study runner: every finished point is stored, nothing stored is recomputed, and a
resumed, parallel, Dask or repeatedly killed run gives the same rows (and CSV bytes) as one
uninterrupted serial run."""
import csv
import fcntl
import itertools
import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import toy_study
from studies.runner import Chain, Point, _Tracker, run_study, write_csv_atomic

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PROGRESS = re.compile(r"\[toy\] \d+/\d+ points \(\d+ resumed\) \| \d+[hms0-9]* elapsed \| ~\d+[hms0-9]* left")


def fast_chains(**kwargs):
    return toy_study.chains(sleep_s=(0.0, 0.0), **kwargs)


def keys(chains):
    return [p.key for c in chains for p in c.points]


def public(rows):
    """Rows without their '_' entries (timings), which differ from run to run."""
    return [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]


def stored_keys(out: Path):
    return sorted(p.name[:-len(".json")] for p in (out / "points").glob("*.json") if not p.name.startswith("."))


def leftovers(out: Path):
    """Temp files anywhere under out (names starting with '.' or ending in .tmp)."""
    return sorted(str(p) for p in out.rglob("*") if p.name.startswith(".") or p.name.endswith(".tmp"))


def quiet(line):
    pass


@pytest.fixture
def evaluations(tmp_path, monkeypatch):
    """Point names (or process ids) the toy evaluate was called for, in every process (a counter file)."""
    path = tmp_path / "evaluations.log"
    monkeypatch.setenv(toy_study.COUNTER_ENV, str(path))

    def read(pids=False):
        lines = path.read_text().splitlines() if path.exists() else []
        return [int(line.split()[1]) if pids else line.split()[0] for line in lines]
    return read


# --------------------------------------------------------------------------- serial runs and resuming


def test_a_serial_run_stores_every_point_and_a_second_run_recomputes_nothing(tmp_path, evaluations):
    chains = fast_chains(n_chains=3, n_points=4)
    lines = []
    rows = run_study(tmp_path, chains, toy_study.evaluate, label="toy", progress=lines.append)

    assert [r["name"] for r in rows] == keys(chains)
    assert sorted(evaluations()) == sorted(keys(chains))
    for point, row in zip((p for c in chains for p in c.points), rows, strict=True):
        stored = json.loads((tmp_path / "points" / f"{point.key}.json").read_text())
        assert stored == {"spec": point.spec, "row": row}
    assert lines[0] == (f"[toy] 12 points in 3 chains: 0 already stored in {tmp_path.resolve() / 'points'}, "
                        f"12 to compute in this process")
    assert sum(bool(PROGRESS.fullmatch(line)) for line in lines) == 12
    assert lines[-2].startswith("[toy] 12/12 points (0 resumed) | ")
    assert lines[-1].startswith("[toy] done: 12 points (0 resumed, 12 computed) in ")

    again_lines = []
    again = run_study(tmp_path, chains, toy_study.evaluate, label="toy", progress=again_lines.append)
    assert again == rows
    assert len(evaluations()) == 12
    assert again_lines[0].startswith("[toy] 12 points in 3 chains: 12 already stored in ")
    assert not any(PROGRESS.fullmatch(line) for line in again_lines)
    assert leftovers(tmp_path) == []


def test_a_point_stored_with_a_different_spec_is_recomputed_and_the_output_says_so(tmp_path, evaluations):
    chains = fast_chains(n_chains=2, n_points=4)
    before = run_study(tmp_path, chains, toy_study.evaluate, progress=quiet)
    changed = list(chains)
    old = chains[1].points[2]
    new = Point(old.key, {**old.spec, "x": 1.5})
    changed[1] = Chain(chains[1].points[:2] + (new,) + chains[1].points[3:])
    lines = []

    after = run_study(tmp_path, changed, toy_study.evaluate, label="toy", progress=lines.append)

    assert evaluations()[8:] == ["c1.p02"]  # the later points' specs did not change: they are reused
    assert "[toy] point 'c1.p02': stored spec differs, recomputing" in lines
    assert lines[0].startswith("[toy] 8 points in 2 chains: 7 already stored in ")
    assert json.loads((tmp_path / "points" / "c1.p02.json").read_text())["spec"] == new.spec
    assert after[6]["x"] == 1.5 and after[6]["y"] != before[6]["y"]
    assert after[:6] == before[:6] and after[7] == before[7]


def test_previous_is_the_prior_row_of_the_chain_also_after_a_resume(tmp_path, evaluations):
    full = fast_chains(n_chains=2, n_points=5)
    whole = run_study(tmp_path / "whole", full, toy_study.evaluate, progress=quiet)
    for chain_rows in (whole[:5], whole[5:]):
        assert chain_rows[0]["previous"] is None and chain_rows[0]["steps"] == 1
        for prior, row in itertools.pairwise(chain_rows):
            assert row["previous"] == prior["name"] and row["steps"] == prior["steps"] + 1

    # a run that stopped after two points of each chain, then the full study in the same directory
    run_study(tmp_path / "resumed", [Chain(c.points[:2]) for c in full], toy_study.evaluate, progress=quiet)
    done_before = len(evaluations())
    resumed = run_study(tmp_path / "resumed", full, toy_study.evaluate, progress=quiet)

    assert sorted(evaluations()[done_before:]) == sorted(k for k in keys(full) if not k.endswith(("p00", "p01")))
    assert public(resumed) == public(whole)  # y depends on the whole chain history


def _odd_rows(spec, previous):
    """A row with a tuple, a NaN and a numpy float; it also tampers with the previous row it is given."""
    if previous is not None:
        previous["pair"].append(99)
    return {"pair": (1, 2), "nan": float("nan"), "big": np.float64(0.1), "spec_t": spec["t"], "seen": previous}


def test_rows_and_specs_travel_in_their_stored_json_form(tmp_path):
    chain = Chain((Point("a", {"t": (1, 2)}), Point("b", {"t": (3, 4)})))
    rows = run_study(tmp_path, [chain], _odd_rows, progress=quiet)

    first = {"pair": [1, 2], "nan": None, "big": 0.1, "spec_t": [1, 2], "seen": None}
    assert rows[0] == first and type(rows[0]["big"]) is float
    assert rows[1]["seen"] == {**first, "pair": [1, 2, 99]}  # evaluate got the stored form, as a copy
    assert rows == [json.loads((tmp_path / "points" / f"{k}.json").read_text())["row"] for k in "ab"]
    lines = []
    assert run_study(tmp_path, [chain], _odd_rows, progress=lines.append) == rows  # a tuple spec still matches
    assert lines[0].endswith("2 already stored in " + str(tmp_path.resolve() / "points") + ", 0 to compute")


def test_an_evaluate_that_raises_propagates_naming_the_point_and_finished_points_stay_stored(tmp_path, evaluations):
    bad = fast_chains(n_chains=3, n_points=4, fail=("c1.p02",))
    lines = []
    with pytest.raises(ValueError, match="toy failure requested at c1.p02") as info:
        run_study(tmp_path, bad, toy_study.evaluate, label="toy", progress=lines.append)

    note = "\n".join(getattr(info.value, "__notes__", []))
    assert "point 'c1.p02' (chain 2 of 3)" in note and "10 of 12 points are stored" in note
    assert stored_keys(tmp_path) == sorted(k for k in keys(bad) if k not in ("c1.p02", "c1.p03"))
    assert any(line.startswith("[toy] point 'c1.p02' failed: ValueError: toy failure") for line in lines)
    assert "c2.p03" in evaluations()  # the chain after the failing one still ran

    done_before = len(evaluations())
    rows = run_study(tmp_path, fast_chains(n_chains=3, n_points=4), toy_study.evaluate, progress=quiet)
    assert evaluations()[done_before:] == ["c1.p02", "c1.p03"]
    assert len(rows) == 12


def test_keyboard_interrupt_says_what_is_stored_and_how_to_resume(tmp_path, evaluations):
    chains = fast_chains(n_chains=2, n_points=4, interrupt=("c1.p01",))
    lines = []
    with pytest.raises(KeyboardInterrupt):
        run_study(tmp_path, chains, toy_study.evaluate, label="toy", progress=lines.append)
    assert lines[-1] == (f"[toy] interrupted: 5 of 8 points stored in {tmp_path.resolve()}; "
                         f"run the same command again to resume")
    assert stored_keys(tmp_path) == ["c0.p00", "c0.p01", "c0.p02", "c0.p03", "c1.p00"]


def test_temp_files_of_a_killed_run_are_removed_and_unreadable_points_recomputed(tmp_path, evaluations):
    points = tmp_path / "points"
    points.mkdir()
    (points / ".c0.p01.json.k3j4h5g6").write_text('{"spec": {"na')  # a write cut short by a kill
    (points / "c0.p02.json").write_text('{"spec": ')  # a damaged file under a final name
    lines = []
    run_study(tmp_path, fast_chains(n_chains=1, n_points=3), toy_study.evaluate, label="toy", progress=lines.append)
    assert sorted(evaluations()) == ["c0.p00", "c0.p01", "c0.p02"]
    assert "[toy] removed 1 temp file(s) left by an interrupted run" in lines
    assert "[toy] point 'c0.p02': stored file is unreadable, recomputing" in lines
    assert leftovers(tmp_path) == []


def test_a_second_run_on_the_same_directory_is_refused_while_the_first_holds_it(tmp_path):
    tmp_path.joinpath("points").mkdir()
    fd = os.open(tmp_path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # what a running study holds
        with pytest.raises(RuntimeError, match="is in use by another running study"):
            run_study(tmp_path, fast_chains(n_chains=1, n_points=1), toy_study.evaluate, progress=quiet)
    finally:
        os.close(fd)
    assert stored_keys(tmp_path) == []


def test_the_time_left_is_the_mean_point_time_spread_over_the_active_workers(tmp_path):
    chains = fast_chains(n_chains=3, n_points=4)
    lines = []
    states = {k: "missing" for k in keys(chains)} | {"c0.p00": "stored"}
    tracker = _Tracker("toy", lines.append, tmp_path, chains, states)
    tracker.workers = 2
    tracker.on_event({"chain": 0, "key": "c0.p01", "status": "computed", "seconds": 60.0})
    tracker.on_event({"chain": 1, "key": "c1.p00", "status": "computed", "seconds": 120.0})
    # mean 90 s, 9 points to go, 2 of 3 running chains can run at once: 405 s
    assert lines[-1].startswith("[toy] 3/12 points (1 resumed) | ") and lines[-1].endswith("| ~6m45s left")
    tracker.chain_done(0, [])
    tracker.chain_done(1, [])
    tracker.on_event({"chain": 2, "key": "c2.p00", "status": "computed", "seconds": 90.0})
    assert lines[-1].endswith("| ~4m30s left")  # one chain left: 3 points x 90 s on one worker


def _not_a_dict(spec, previous):
    return [spec]


def _not_json(spec, previous):
    return {"obj": object()}


@pytest.mark.parametrize("kwargs, error, message", [
    ({"workers": 0}, ValueError, "workers = 0 must be an integer >= 1"),
    ({"workers": 2.0}, ValueError, "workers = 2.0 must be an integer >= 1"),
    ({"workers": True}, ValueError, "workers = True must be an integer >= 1"),
    ({"scheduler": 8786}, TypeError, "scheduler = 8786 must be a Dask scheduler address string"),
    ({"scheduler": "localhost:8786"}, ValueError, "scheduler = 'localhost:8786' is not a Dask scheduler address"),
    ({"scheduler": "tcp://h:1", "workers": 2}, ValueError, "workers = 2 sizes a local Dask cluster"),
    ({"progress": "stdout"}, TypeError, "progress = 'stdout' must be callable"),
    ({"evaluate": lambda spec, previous: {}, "workers": 2}, TypeError, "cannot be sent to worker processes"),
    ({"chains": [fast_chains(n_chains=1, n_points=2)[0]] * 2}, ValueError,
     "Point key = 'c0.p00' appears more than once"),
    ({"chains": [[Point("a", {})]]}, TypeError, "chains[0] must be a Chain, got list"),
])
def test_bad_arguments_are_refused_with_the_field_and_value_before_anything_is_written(tmp_path, kwargs, error,
                                                                                        message):
    options = {"progress": quiet, **kwargs}
    chains = options.pop("chains", fast_chains(n_chains=1, n_points=2))
    evaluate = options.pop("evaluate", toy_study.evaluate)
    with pytest.raises(error) as info:
        run_study(tmp_path / "out", chains, evaluate, **options)
    assert message in str(info.value)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("build, error, message", [
    (lambda: Point("a/b", {}), ValueError, "Point key = 'a/b' is not allowed"),
    (lambda: Point("", {}), ValueError, "Point key = '' is not allowed"),
    (lambda: Point(".hidden", {}), ValueError, "must not start with '.'"),
    (lambda: Point("a", [1]), TypeError, "Point 'a': spec must be a dict, got list"),
    (lambda: Point("a", {"s": {1, 2}}), ValueError, "Point 'a': spec is not plain JSON data"),
    (lambda: Point("a", {"x": math.nan}), ValueError, "Point 'a': spec is not plain JSON data"),
    (lambda: Chain(()), ValueError, "Chain.points is empty"),
    (lambda: Chain(("a",)), TypeError, "Chain.points[0] must be a Point, got str"),
])
def test_bad_points_and_chains_are_refused(build, error, message):
    with pytest.raises(error) as info:
        build()
    assert message in str(info.value)


@pytest.mark.parametrize("evaluate, message", [
    (_not_a_dict, "evaluate returned list for point 'a'; it must return a dict"),
    (_not_json, "the row evaluate returned for point 'a' cannot be stored as JSON"),
])
def test_a_row_that_cannot_be_stored_is_an_error_naming_the_point(tmp_path, evaluate, message):
    with pytest.raises(TypeError) as info:
        run_study(tmp_path, [Chain((Point("a", {}),))], evaluate, progress=quiet)
    assert message in str(info.value)
    assert stored_keys(tmp_path) == [] and leftovers(tmp_path) == []


# --------------------------------------------------------------------------- parallel runs


def test_two_local_dask_workers_give_the_same_csv_bytes_as_a_serial_run(tmp_path, evaluations):
    chains = fast_chains(n_chains=4, n_points=5)
    write_csv_atomic(tmp_path / "serial.csv", run_study(tmp_path / "serial", chains, toy_study.evaluate,
                                                        progress=quiet))
    serial_count = len(evaluations())
    lines = []
    local = run_study(tmp_path / "local", chains, toy_study.evaluate, workers=2, label="toy", progress=lines.append)
    write_csv_atomic(tmp_path / "local.csv", local)

    assert (tmp_path / "local.csv").read_bytes() == (tmp_path / "serial.csv").read_bytes()
    assert sorted(evaluations()[serial_count:]) == sorted(keys(chains))  # each point once
    assert os.getpid() not in evaluations(pids=True)[serial_count:]  # ... in the worker processes
    assert lines[0].endswith("20 to compute on a local Dask cluster of 2 worker processes")
    assert sum(bool(PROGRESS.fullmatch(line)) for line in lines) == 20  # one line per point, from the workers

    # a point that raises in a worker: its exception comes back naming it; everything else is stored
    with pytest.raises(ValueError, match="toy failure requested at c2.p03") as info:
        run_study(tmp_path / "local_fail", fast_chains(n_chains=4, n_points=5, fail=("c2.p03",)),
                  toy_study.evaluate, workers=2, progress=quiet)
    assert "point 'c2.p03' (chain 3 of 4)" in "\n".join(info.value.__notes__)
    assert stored_keys(tmp_path / "local_fail") == sorted(k for k in keys(chains) if k not in ("c2.p03", "c2.p04"))
    write_csv_atomic(tmp_path / "resumed.csv", run_study(tmp_path / "local_fail", chains, toy_study.evaluate,
                                                         progress=quiet))
    assert (tmp_path / "resumed.csv").read_bytes() == (tmp_path / "serial.csv").read_bytes()


def test_a_dask_cluster_gives_the_same_csv_bytes_as_a_serial_run(tmp_path, evaluations):
    distributed = pytest.importorskip("distributed")
    chains = fast_chains(n_chains=4, n_points=5)
    write_csv_atomic(tmp_path / "serial.csv", run_study(tmp_path / "serial", chains, toy_study.evaluate,
                                                        progress=quiet))
    serial_count = len(evaluations())
    lines = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        rows = run_study(tmp_path / "dask", chains, toy_study.evaluate, scheduler=address, label="toy",
                         progress=lines.append)
        with pytest.raises(ValueError, match="toy failure requested at c1.p00") as info:
            run_study(tmp_path / "dask_fail", fast_chains(n_chains=2, n_points=2, fail=("c1.p00",)),
                      toy_study.evaluate, scheduler=address, progress=quiet)

        # Ctrl-C in the client (raised here from the progress callback): the running chains stop after
        # the point they are on instead of going on for another second
        interrupted = []

        def interrupt_at_first_point(line):
            interrupted.append(line)
            if PROGRESS.fullmatch(line):
                raise KeyboardInterrupt
        with pytest.raises(KeyboardInterrupt):
            run_study(tmp_path / "dask_int", toy_study.chains(n_chains=2, n_points=10, sleep_s=(0.1, 0.1)),
                      toy_study.evaluate, scheduler=address, label="toy", progress=interrupt_at_first_point)
        time.sleep(1.0)  # let the scheduler see the runner's clients disconnect, and the chains stop
        after_interrupt = len(stored_keys(tmp_path / "dask_int"))
        clients = {c for c in cluster.scheduler.clients  # the workers' own clients stay with the workers
                   if c != "fire-and-forget" and not c.startswith("Client-worker-")}
        queues = dict(cluster.scheduler.extensions["queues"].queues)
    write_csv_atomic(tmp_path / "dask.csv", rows)

    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "serial.csv").read_bytes()
    assert sorted(evaluations()[serial_count:serial_count + 20]) == sorted(keys(chains))
    assert lines[0].endswith(f"20 to compute on the Dask cluster at {address} (2 worker threads)")
    assert sum(bool(PROGRESS.fullmatch(line)) for line in lines) == 20
    assert "point 'c1.p00' (chain 2 of 2)" in "\n".join(info.value.__notes__)
    assert stored_keys(tmp_path / "dask_fail") == ["c0.p00", "c0.p01"]
    assert os.getpid() not in evaluations(pids=True)[serial_count:]  # the points really were computed in the workers
    assert clients == set() and queues == {}  # the runner closed its client and its event queue
    stored_at_interrupt = int(re.match(r"\[toy\] interrupted: (\d+) of 20 points stored in ", interrupted[-1])[1])
    assert after_interrupt <= stored_at_interrupt + 2  # at most the point each worker was on


def test_a_chain_whose_worker_dies_is_rerun_from_its_first_unstored_point_or_reported_lost(tmp_path, evaluations):
    distributed = pytest.importorskip("distributed")
    dask = pytest.importorskip("dask")
    lines = []
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # the first death loses the chain
        with pytest.raises(distributed.KilledWorker) as info:
            run_study(tmp_path / "lost", fast_chains(n_chains=2, n_points=4, die=("c1.p01",)), toy_study.evaluate,
                      workers=2, label="toy", progress=lines.append)
    assert ("[toy] chain 2 of 2 lost: the worker processes it ran on died (killed, out of memory or crashed); "
            "its first unfinished point is 'c1.p01'") in lines
    assert "a worker process died while the chains ran; 5 of 8 points are stored" in "\n".join(info.value.__notes__)
    assert stored_keys(tmp_path / "lost") == ["c0.p00", "c0.p01", "c0.p02", "c0.p03", "c1.p00"]

    # Dask's default: the chain goes on on another worker, from its first point not stored
    before = len(evaluations())
    retried = run_study(tmp_path / "retried", fast_chains(n_chains=2, n_points=4, die=("c1.p02",)),
                        toy_study.evaluate, workers=2, progress=quiet)
    chains = fast_chains(n_chains=2, n_points=4)
    assert sorted(evaluations()[before:]) == sorted(keys(chains) + ["c1.p02"])  # only the cut-off point twice
    serial = run_study(tmp_path / "serial", chains, toy_study.evaluate, progress=quiet)
    assert public(retried) == public(serial)


# --------------------------------------------------------------------------- killed runs


def _start(out: Path, log: Path):
    with open(log, "ab") as fh:
        return subprocess.Popen([sys.executable, str(HERE / "toy_study.py"), str(out), "--workers", "2"],
                                cwd=REPO, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)


def _group(pgid: int) -> list[int]:
    """The running processes of a process group (zombies do not count)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


def _semaphores(pgid: int) -> set[int]:
    """Inodes of the /dev/shm files (multiprocessing's named semaphores) the group's processes have mapped."""
    inodes = set()
    for pid in _group(pgid):
        try:
            maps = Path(f"/proc/{pid}/maps").read_text()
        except OSError:
            continue
        for line in maps.splitlines():
            fields = line.split(None, 5)
            if len(fields) == 6 and fields[5].startswith("/dev/shm/"):
                inodes.add(int(fields[4]))
    return inodes


def _remove_semaphores(inodes: set[int]):
    """SIGKILL of the group takes multiprocessing's resource tracker down with it, so the named semaphores
    of the Dask nannies' queues stay in /dev/shm; remove exactly those of the killed group (a shared machine
    should not fill up)."""
    for path in Path("/dev/shm").glob("sem.mp-*"):
        try:
            if path.stat().st_ino in inodes:
                path.unlink()
        except OSError:
            pass


def _wait_group_gone(pgid: int, timeout_s: float = 10.0):
    deadline = time.monotonic() + timeout_s
    while _group(pgid):
        assert time.monotonic() < deadline, f"processes of group {pgid} survived"
        time.sleep(0.02)


def _wait_for_new_points(proc, out: Path, count: int, timeout_s: float = 60.0):
    deadline = time.monotonic() + timeout_s
    while len(stored_keys(out)) < count:
        assert proc.poll() is None, "the toy study ended before it could be interrupted"
        assert time.monotonic() < deadline, "the toy study made no progress"
        time.sleep(0.01)


def test_a_study_killed_five_times_resumes_to_the_csv_of_an_uninterrupted_run(tmp_path, evaluations):
    rng = random.Random(20260513)
    total = len(keys(toy_study.chains()))
    # the uninterrupted reference: the same study, serially in this process, alongside the killed runs
    reference = {}
    thread = threading.Thread(target=lambda: reference.update(code=toy_study.main([str(tmp_path / "reference"),
                                                                                    "--workers", "1"])))
    thread.start()
    out, log = tmp_path / "killed", tmp_path / "killed.log"
    (out / "points").mkdir(parents=True)

    # Ctrl-C (SIGINT to the whole group, as a terminal sends it): the workers leave it to the parent,
    # which lets them store the point they are on, closes the local cluster and says so
    proc = _start(out, log)
    _wait_for_new_points(proc, out, 1)
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=30) != 0
    _wait_group_gone(proc.pid)
    interrupted = [line for line in log.read_text().splitlines() if line.startswith("[toy] interrupted: ")]
    assert interrupted == [(f"[toy] interrupted: {len(stored_keys(out))} of {total} points stored in "
                            f"{out.resolve()}; run the same command again to resume")]
    assert log.read_text().count("Traceback") == 1  # the parent's KeyboardInterrupt, none from the workers
    started = {name for name, pid in zip(evaluations(), evaluations(pids=True), strict=True) if pid != os.getpid()}
    assert started <= set(stored_keys(out))  # no point was cut off by the Ctrl-C

    # SIGKILL of the parent alone: Dask's worker processes see their parent die and exit at once
    proc = _start(out, log)
    _wait_for_new_points(proc, out, len(stored_keys(out)) + 1)
    os.kill(proc.pid, signal.SIGKILL)
    before = len(stored_keys(out))
    proc.wait(timeout=30)
    _wait_group_gone(proc.pid)
    assert len(stored_keys(out)) <= before + 2

    # SIGKILL of the whole group at a random moment, five times in a row
    for kill in range(5):
        proc = _start(out, log)
        _wait_for_new_points(proc, out, len(stored_keys(out)) + rng.randint(1, 2))
        time.sleep(rng.uniform(0.0, 0.15))  # possibly mid-point or mid-write
        assert proc.poll() is None, f"kill {kill + 1}: the run finished before it was killed"
        semaphores = _semaphores(proc.pid)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        _wait_group_gone(proc.pid)
        _remove_semaphores(semaphores)
        for path in (out / "points").glob("*.json"):
            if not path.name.startswith("."):
                json.loads(path.read_text())  # every file under a final name is complete
        if kill == 2:  # what a worker killed inside write_json_atomic leaves behind
            (out / "points" / ".c3.p05.json.x1y2z3w4").write_text('{"spec": {"name": "c3')
    stored_before_last = len(stored_keys(out))
    assert stored_before_last < total

    log.write_text("")
    proc = _start(out, log)
    assert proc.wait(timeout=60) == 0, log.read_text()
    thread.join(timeout=60)
    assert reference == {"code": 0}

    assert (out / "toy.csv").read_bytes() == (tmp_path / "reference" / "toy.csv").read_bytes()
    assert stored_keys(out) == sorted(keys(toy_study.chains()))
    assert leftovers(out) == [] and leftovers(tmp_path / "reference") == []
    first = log.read_text().splitlines()[0]
    assert first.startswith(f"[toy] {total} points in 4 chains: {stored_before_last} already stored in ")


# --------------------------------------------------------------------------- CSV


ROWS = [
    {"name": "a", "_seconds": 1.23, "x": 0.1, "n": 3, "ok": True, "none": None, "text": 'comma, "quoted"'},
    {"name": "b", "x": 1 / 3, "n": np.int64(4), "ok": False, "extra": [1, 2.5], "_t": 5, "text": "line\nbreak"},
    {"name": "c", "x": np.float64(5e-324), "n": -7, "none": 1.7976931348623157e308, "extra": {"k": "v"}},
]


def test_write_csv_atomic_leaves_out_underscore_keys_and_repeats_byte_for_byte(tmp_path):
    path = tmp_path / "table.csv"
    (tmp_path / ".table.csv.0123456789ab.tmp").write_text("half a tab")  # left by a killed writer
    write_csv_atomic(path, ROWS)
    first = path.read_bytes()
    columns = ["name", "x", "n", "ok", "none", "text", "extra"]
    write_csv_atomic(path, [dict(reversed(list(r.items()))) for r in ROWS], columns=columns)
    assert path.read_bytes() == first
    assert os.listdir(tmp_path) == ["table.csv"]

    back = list(csv.DictReader(first.decode().splitlines(keepends=True)))
    assert list(back[0]) == columns
    assert [float(r["x"]) for r in back] == [0.1, 1 / 3, 5e-324]
    assert [r["n"] for r in back] == ["3", "4", "-7"]  # ints stay ints, also next to floats
    assert [r["ok"] for r in back] == ["True", "False", ""]
    assert float(back[2]["none"]) == 1.7976931348623157e308 and back[0]["none"] == ""
    assert [r["text"] for r in back] == ['comma, "quoted"', "line\nbreak", ""]
    assert [r["extra"] for r in back] == ["", "[1,2.5]", '{"k":"v"}']

    write_csv_atomic(path, ROWS, columns=["x", "name", "missing"])
    assert path.read_text().splitlines()[:2] == ["x,name,missing", "0.1,a,"]
    with pytest.raises(ValueError, match="columns entry '_seconds' starts with '_'"):
        write_csv_atomic(path, ROWS, columns=["name", "_seconds"])
    with pytest.raises(TypeError, match=r"rows\[1\]\['o'\] = <object object"):
        write_csv_atomic(path, [{"o": 1}, {"o": object()}])
    assert path.read_text().splitlines()[0] == "x,name,missing"  # a failed write leaves the old file


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(allow_nan=False), min_size=1, max_size=20))
def test_write_csv_atomic_floats_read_back_exactly(values):
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "floats.csv"
        write_csv_atomic(path, [{"v": v, "i": i} for i, v in enumerate(values)])
        with open(path, newline="") as fh:
            back = [float(r["v"]) for r in csv.DictReader(fh)]
    assert [repr(b) for b in back] == [repr(v) for v in values]  # exact, down to the sign of zero
