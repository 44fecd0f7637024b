"""The generic, resumable study runner behind every hyde study (Pareto fronts, case batches).

A study is a list of :class:`Chain` s of :class:`Point` s.  A chain is evaluated in order by one
worker, and each point's ``evaluate(spec, previous)`` receives the previous point's row, so a
sweep can warm-start each solve from its neighbour.  Chains are independent and may run in
parallel: serially in-process, or on a Dask distributed cluster (a local one the run starts and
stops, or an existing one).

Every finished point is stored at once, atomically, as ``out_dir/points/<key>.json`` holding
``{"spec": spec, "row": row}``.  Running the same study again reuses each stored point whose
spec is unchanged (and hands its stored row on as the next point's ``previous``), so an
interrupted or killed run resumes where it stopped and gives exactly the rows of an
uninterrupted run.  Rows always travel in their stored JSON form (numpy scalars become Python
numbers, tuples become lists, NaN becomes None, +-inf become "inf"/"-inf"), whether they were
computed in this run or read back from disk.

Only one run may use an ``out_dir`` at a time (an advisory lock on the directory enforces it).
"""
from __future__ import annotations

import copy
import fcntl
import json
import logging
import numbers
import os
import pickle
import re
import signal
import sys
import time
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

KEY_PATTERN = re.compile(r"[A-Za-z0-9_.=-]+")
MAX_KEY_LENGTH = 200
POINTS_DIR = "points"
POLL_S = 0.1


# --------------------------------------------------------------------------- the study description


@dataclass(frozen=True)
class Point:
    """One point of a study.

    key  -- unique within the study and filesystem-safe (letters, digits and ``_ . = -``, not
            starting with ``.``); names the stored file ``points/<key>.json``.
    spec -- the point's inputs, a dict of plain JSON values (str, int, finite float, bool, None,
            lists, dicts).  ``evaluate`` receives it in its JSON form, exactly as stored.
    """

    key: str
    spec: dict

    def __post_init__(self):
        if not isinstance(self.key, str) or not KEY_PATTERN.fullmatch(self.key):
            raise ValueError(f"Point key = {self.key!r} is not allowed; use letters, digits and '_', '.', '=', '-' "
                             f"(pattern [A-Za-z0-9_.=-]+)")
        if self.key.startswith("."):
            raise ValueError(f"Point key = {self.key!r} must not start with '.' (hidden and temporary files do)")
        if len(self.key) > MAX_KEY_LENGTH:
            raise ValueError(f"Point key = {self.key[:40]!r}... has {len(self.key)} characters; "
                             f"allowed: 1 to {MAX_KEY_LENGTH}")
        if not isinstance(self.spec, dict):
            raise TypeError(f"Point {self.key!r}: spec must be a dict, got {type(self.spec).__name__}")
        _json_form(self.spec, f"Point {self.key!r}: spec")


@dataclass(frozen=True)
class Chain:
    """Points evaluated in order by one worker; each gets the previous point's row (warm start)."""

    points: tuple[Point, ...]

    def __post_init__(self):
        points = tuple(self.points)
        if not points:
            raise ValueError("Chain.points is empty; a chain needs at least one Point")
        for i, p in enumerate(points):
            if not isinstance(p, Point):
                raise TypeError(f"Chain.points[{i}] must be a Point, got {type(p).__name__}")
        object.__setattr__(self, "points", points)


def _json_form(value, what: str):
    """The value as it reads back from strict JSON; a clear error if it is not plain JSON data."""
    try:
        return json.loads(json.dumps(value, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not plain JSON data ({exc}); use dicts, lists, str, int, finite float, "
                         f"bool and None") from None


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


# --------------------------------------------------------------------------- stored points


def _point_path(points_dir: Path, key: str) -> Path:
    return Path(points_dir) / f"{key}.json"


def _read_point(path: Path, row_keys=()) -> tuple[str, dict | None]:
    """("missing" | "unreadable" | "found", content) for a stored point file.  Unreadable: not
    UTF-8 JSON (or not a file one can read), not {"spec": {...}, "row": {...}}, an empty row (no
    evaluate returns one), or a row lacking one of ``row_keys``: damaged, so it is recomputed."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return "missing", None
    except OSError:  # a directory, no permission: what is there cannot be used, a new write replaces it
        return "unreadable", None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError):  # UnicodeDecodeError and JSONDecodeError are ValueErrors
        return "unreadable", None
    if not (isinstance(data, dict) and isinstance(data.get("spec"), dict) and isinstance(data.get("row"), dict)):
        return "unreadable", None
    if not data["row"] or any(key not in data["row"] for key in row_keys):
        return "unreadable", None
    return "found", data


def _stored_row(points_dir: Path, point: Point, row_keys=()) -> tuple[str, dict | None]:
    """("stored", row) if the point is stored with this spec, else ("missing"|"unreadable"|"changed", None)."""
    state, data = _read_point(_point_path(points_dir, point.key), row_keys)
    if state != "found":
        return state, None
    if _canonical(data["spec"]) != _canonical(_json_form(point.spec, f"Point {point.key!r}: spec")):
        return "changed", None
    return "stored", data["row"]


def _remove_temp_files(points_dir: Path) -> int:
    """Delete the temp files a killed run left behind (``.<key>.json.<random>``); return how many."""
    removed = 0
    for p in Path(points_dir).iterdir():
        if p.name.startswith(".") and ".json." in p.name and p.is_file():
            p.unlink(missing_ok=True)
            removed += 1
    return removed


class FolderInUse(RuntimeError):
    """Another running study holds the output folder; the message is one line naming it and its pid."""


PID_FILE = ".study.pid"  # the pid of the study holding the folder, for the message of a second one


@contextmanager
def _locked(directory: Path):
    """Hold an advisory lock on the directory so two runs cannot share it (released on any exit,
    even kill), with the holder's pid in PID_FILE for the message a second run gets."""
    fd = os.open(directory, os.O_RDONLY)
    pid_file = Path(directory) / PID_FILE
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = f"pid {int(pid_file.read_text().strip())}"
            except (OSError, ValueError):
                holder = "it holds the directory lock"
            raise FolderInUse(f"{directory} is in use by another running study ({holder}); wait for it to finish, "
                              f"stop it, or give another --out") from None
        pid_file.write_text(f"{os.getpid()}\n")
        try:
            yield
        finally:
            pid_file.unlink(missing_ok=True)
    finally:
        os.close(fd)


# --------------------------------------------------------------------------- the worker side


class _ChainStopped(Exception):
    """The study's process asked the chains to stop (Ctrl-C); the chain ends after its last stored point."""


def _run_chain(index: int, chain: Chain, evaluate, points_dir: str, channel, row_keys=()) -> list[dict]:
    """Evaluate one chain in order, storing each point as soon as it is finished.  Runs in a worker."""
    from optimize.result_file import write_json_atomic  # numpy only; imported once per worker

    points_dir = Path(points_dir)
    rows, previous = [], None
    try:
        for point in chain.points:
            if channel.should_stop():
                raise _ChainStopped(f"chain {index} stopped before point {point.key!r}")
            state, row = _stored_row(points_dir, point, row_keys)
            if state == "stored":
                channel.report({"chain": index, "key": point.key, "status": "resumed", "seconds": 0.0})
            else:
                started = time.perf_counter()
                row = _compute_point(point, previous, evaluate, points_dir, write_json_atomic)
                channel.report({"chain": index, "key": point.key, "status": "computed",
                                "seconds": time.perf_counter() - started})
            rows.append(row)
            previous = row
    finally:
        channel.close()
    return rows


def _compute_point(point: Point, previous: dict | None, evaluate, points_dir: Path, write_json_atomic) -> dict:
    """Evaluate one point, store it atomically and return the row exactly as stored."""
    spec = _json_form(point.spec, f"Point {point.key!r}: spec")
    row = evaluate(spec, copy.deepcopy(previous))
    if not isinstance(row, dict) or not row:
        what = "an empty dict" if isinstance(row, dict) else type(row).__name__
        raise TypeError(f"evaluate returned {what} for point {point.key!r}; it must return a dict holding the "
                        f"point's results (the row)")
    path = _point_path(points_dir, point.key)
    try:
        write_json_atomic(path, {"spec": spec, "row": row})
    except (TypeError, ValueError) as exc:
        raise TypeError(f"the row evaluate returned for point {point.key!r} cannot be stored as JSON: {exc}") from exc
    return _read_point(path)[1]["row"]


class _LocalChannel:
    """Serial runs: events go straight to the tracker."""

    def __init__(self, on_event):
        self.on_event = on_event

    def report(self, event):
        self.on_event(event)

    def should_stop(self):
        return False

    def close(self):
        pass


class _DaskChannel:
    """Dask workers: events through a distributed.Queue, stop on a distributed.Event."""

    def __init__(self, queue_name: str, stop_name: str):
        self.queue_name, self.stop_name, self._queue = queue_name, stop_name, None

    def __getstate__(self):
        return {"queue_name": self.queue_name, "stop_name": self.stop_name, "_queue": None}

    def report(self, event):
        import distributed

        if self._queue is None:
            self._queue = distributed.Queue(self.queue_name)
        self._queue.put(event)

    def should_stop(self):
        import distributed

        return distributed.Event(self.stop_name).is_set()

    def close(self):
        if self._queue is not None:
            self._queue.close()
            self._queue = None


# --------------------------------------------------------------------------- progress


def _duration(seconds: float) -> str:
    s = round(max(seconds, 0.0))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    if h:
        return f"{h}h{m:02d}m"
    return f"{m}m{s:02d}s" if m else f"{s}s"


def _say(line: str):
    print(line, flush=True)


class _Tracker:
    """Counts finished points, prints one line per computed point, collects rows and failures."""

    def __init__(self, label, say, out_dir, chains, states, row_keys=()):
        self.label, self.say, self.out_dir, self.chains = label, say, out_dir, chains
        self.row_keys = tuple(row_keys)
        self.total = sum(len(c.points) for c in chains)
        self.resumed = sum(s == "stored" for s in states.values())
        self.computed, self.seconds = 0, 0.0
        self.left_in_chain = {i: sum(states[p.key] != "stored" for p in c.points) for i, c in enumerate(chains)}
        self.running = {i for i, n in self.left_in_chain.items() if n}
        self.workers = 1
        self.rows: dict[int, list[dict]] = {}
        self.failures: list[tuple[int, str, BaseException]] = []
        self.started = time.perf_counter()

    def line(self, text: str):
        self.say(f"[{self.label}] {text}")

    def announce(self, points_dir: Path, where: str, removed: int, states: dict[str, str]):
        """The first lines: what is stored already, what is to compute and where, what is recomputed."""
        to_compute = self.total - self.resumed
        self.line(f"{self.total} points in {len(self.chains)} chains: {self.resumed} already stored in {points_dir}, "
                  f"{to_compute} to compute" + (f" {where}" if to_compute else ""))
        if removed:
            self.line(f"removed {removed} temp file(s) left by an interrupted run")
        redo = [k for k, s in states.items() if s in ("changed", "unreadable")]
        for key in redo[:10]:
            why = "stored spec differs" if states[key] == "changed" else "stored file is unreadable"
            self.line(f"point {key!r}: {why}, recomputing")
        if len(redo) > 10:
            self.line(f"... and {len(redo) - 10} more stored points to recompute")

    def on_event(self, event):
        if event["status"] != "computed":
            return  # resumed points were counted up front
        self.computed += 1
        self.seconds += event["seconds"]
        self.left_in_chain[event["chain"]] -= 1
        to_go = sum(self.left_in_chain[i] for i in self.running)
        active = max(1, min(self.workers, len(self.running)))
        left = self.seconds / self.computed * to_go / active
        self.line(f"{self.resumed + self.computed}/{self.total} points ({self.resumed} resumed) | "
                  f"{_duration(time.perf_counter() - self.started)} elapsed | ~{_duration(left)} left")

    def chain_done(self, index: int, rows: list[dict]):
        self.running.discard(index)
        self.rows[index] = rows

    def chain_failed(self, index: int, exc: BaseException):
        self.running.discard(index)
        chain = self.chains[index]
        key = self._first_unfinished(chain)
        self.failures.append((index, key, exc))
        if _worker_died(exc):
            self.line(f"chain {index + 1} of {len(self.chains)} lost: the worker processes it ran on died "
                      f"(killed, out of memory or crashed); its first unfinished point is {key!r}")
        else:
            self.line(f"point {key!r} failed: {type(exc).__name__}: {exc} "
                      f"(chain {index + 1} of {len(self.chains)} stops there; other chains go on)")

    def _first_unfinished(self, chain: Chain) -> str:
        points_dir = self.out_dir / POINTS_DIR
        for p in chain.points:
            if _stored_row(points_dir, p, self.row_keys)[0] != "stored":
                return p.key
        return chain.points[-1].key

    def stored_count(self) -> int:
        points_dir = self.out_dir / POINTS_DIR
        return sum(_stored_row(points_dir, p, self.row_keys)[0] == "stored" for c in self.chains for p in c.points)


# --------------------------------------------------------------------------- the two ways to run


def _run_serial(jobs, evaluate, points_dir, tracker):
    for index, chain in jobs:
        try:
            rows = _run_chain(index, chain, evaluate, str(points_dir), _LocalChannel(tracker.on_event), tracker.row_keys)
        except Exception as exc:  # noqa: BLE001 - recorded, re-raised once the other chains are done
            tracker.chain_failed(index, exc)
        else:
            tracker.chain_done(index, rows)


def _worker_died(exc: BaseException) -> bool:
    """True for Dask's KilledWorker: Dask gave up on a chain whose worker processes kept dying."""
    distributed = sys.modules.get("distributed")
    return distributed is not None and isinstance(exc, distributed.KilledWorker)


def dask_setup(worker):
    """Dask preload hook, run in each worker of the local cluster as it starts: leave Ctrl-C to the
    study's process, which stops the chains after their current point and then closes the cluster."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _dask_client(workers: int, scheduler: str | None):
    """A Dask client of the cluster at ``scheduler``, else of a new local cluster of ``workers``
    processes; closed (the local cluster with it) on the way out.

    The local workers need no watch for a killed study process: Dask's own worker processes exit
    at once when the process that started them dies."""
    import distributed

    if scheduler is not None:
        client = _connect(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=":0",  # a free port: two studies can run at once
                                  silence_logs=logging.ERROR, preload=[__name__]) as cluster:
        with distributed.Client(cluster, set_as_default=False) as client:
            yield client


def _connect(scheduler: str):
    import distributed

    try:
        return distributed.Client(scheduler, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConnectionError(f"cannot reach the Dask scheduler at scheduler = {scheduler!r}: {exc}") from exc


def _run_dask(jobs, evaluate, points_dir, client, tracker):
    import distributed

    tag = uuid.uuid4().hex[:12]
    queue = distributed.Queue(f"hyde-study-{tag}-events", client=client)
    stop = distributed.Event(f"hyde-study-{tag}-stop", client=client)
    channel = _DaskChannel(queue.name, stop.name)
    futures = {client.submit(_run_chain, i, chain, evaluate, str(points_dir), channel, tracker.row_keys,
                             key=f"hyde-study-{tag}-chain-{i}", pure=False): i for i, chain in jobs}
    pending = set(futures)
    try:
        while pending:
            done = {f for f in pending if f.done()}
            for event in queue.get(batch=True):  # events of a chain are queued before its result
                tracker.on_event(event)
            for future in done:
                try:
                    tracker.chain_done(futures[future], future.result())
                except Exception as exc:  # noqa: BLE001
                    tracker.chain_failed(futures[future], exc)
            pending -= done
            if not done:
                time.sleep(POLL_S)
    except BaseException:
        stop.set()  # running chains stop after their current point; queued ones are cancelled
        client.cancel(list(pending))
        raise
    finally:
        queue.close()


# --------------------------------------------------------------------------- the entry point


def _check_arguments(chains, evaluate, workers, scheduler, label, progress):
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be an integer >= 1")
    from studies.console import check_workers

    check_workers(workers, scheduler)  # not a million local processes
    if scheduler is not None:
        if not isinstance(scheduler, str):
            raise TypeError(f"scheduler = {scheduler!r} must be a Dask scheduler address string such as "
                            f"'tcp://host:8786', or None")
        if not re.fullmatch(r"[a-z][a-z0-9+.-]*://\S+", scheduler):
            raise ValueError(f"scheduler = {scheduler!r} is not a Dask scheduler address; "
                             f"expected e.g. 'tcp://host:8786'")
        if workers != 1:
            raise ValueError(f"workers = {workers} sizes a local Dask cluster; with scheduler = "
                             f"{scheduler!r} the cluster's workers are used, so leave workers at 1")
    if not isinstance(label, str):
        raise TypeError(f"label = {label!r} must be a string")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress = {progress!r} must be callable (it receives one line of text) or None")
    if not callable(evaluate):
        raise TypeError(f"evaluate = {evaluate!r} must be a function evaluate(spec, previous) -> dict")
    seen = set()
    for i, chain in enumerate(chains):
        if not isinstance(chain, Chain):
            raise TypeError(f"chains[{i}] must be a Chain, got {type(chain).__name__}")
        for point in chain.points:
            if point.key in seen:
                raise ValueError(f"Point key = {point.key!r} appears more than once; keys must be unique "
                                 f"(they name the stored files)")
            seen.add(point.key)
    if workers > 1:
        module = sys.modules.get(getattr(evaluate, "__module__", None) or "")
        try:
            pickle.dumps(evaluate)
        except Exception as exc:  # noqa: BLE001
            raise TypeError(f"evaluate = {evaluate!r} cannot be sent to worker processes ({exc}); with "
                            f"workers > 1 it must be a module-level function") from None
        if module is not None and module.__name__ == "__main__" and not getattr(module, "__file__", None):
            raise TypeError(f"evaluate = {evaluate!r} is defined in an interactive session, which worker "
                            f"processes cannot import; with workers > 1 put it in a module")


def run_study(out_dir: Path, chains: list[Chain], evaluate: Callable[[dict, dict | None], dict], *,
              workers: int = 1, scheduler: str | None = None, label: str = "study",
              progress: Callable[[str], None] | None = None, row_keys: tuple[str, ...] = ()) -> list[dict]:
    """Evaluate every point of every chain, reusing stored points; return the rows in chain and point order.

    ``evaluate(spec, previous) -> row`` gets the point's spec (JSON form) and the previous point's
    row in the chain (None for the first point); it must be a picklable module-level function for
    workers > 1 or a scheduler.  Each finished point is written atomically to
    ``out_dir/points/<key>.json`` as ``{"spec": spec, "row": row}`` the moment it finishes, by the
    process that computed it.  A point stored with the same spec is not recomputed: its stored row
    is returned and handed on as the next point's ``previous``, so a resumed chain warm-starts
    exactly as an uninterrupted one.  A point stored with a different spec (or an unreadable file) is
    recomputed, and the progress output says so; so is a damaged one (an empty row, or one lacking
    a key of ``row_keys``, the keys every row of the study holds).  Temp files left by a killed
    run are removed.

    How chains run:
      * ``workers=1``, no scheduler: in this process, one after the other (plain tracebacks);
      * ``workers=N > 1``: one task per chain on a Dask ``LocalCluster`` of N single-threaded
        worker processes (fewer if fewer chains are left to compute) that this call starts and
        closes; if this process is killed, the workers exit at once (the points they were on are
        computed again when the study runs again);
      * ``scheduler="tcp://host:port"``: one task per chain on that Dask distributed cluster.  The
        Dask workers write the point files, so ``out_dir`` must be on a filesystem they share with
        this process, at the same path, and hyde must be importable on them.

    A Dask worker that dies mid-chain (killed, out of memory) has its chain run again by Dask, from
    the chain's first unstored point; once the chain has taken down more workers than Dask's
    ``distributed.scheduler.allowed-failures``, the chain is reported lost.

    Progress (``progress(line)``, default print): a first line with how many points are stored
    already, then ``[label] 7/25 points (3 resumed) | 1m12s elapsed | ~2m40s left`` per computed
    point (the estimate: mean time of this run's points x points to go / active workers).

    If ``evaluate`` raises, that chain stops (its finished points stay stored), the other chains
    go on, and then the first exception is re-raised with a note naming the point's key.  On
    KeyboardInterrupt the chains stop after their current point (a local cluster is then closed,
    which gives a running point a few seconds to be stored), "interrupted: N of M points stored in
    <dir>; run the same command again to resume" is printed and the interrupt re-raised.
    """
    chains = list(chains)
    _check_arguments(chains, evaluate, workers, scheduler, label, progress)
    out_dir = Path(out_dir).resolve()
    points_dir = out_dir / POINTS_DIR
    try:
        points_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # bad input, found before any point is computed
        raise ValueError(f"{out_dir} cannot hold the study's points ({exc.strerror or exc}); give another --out") from None
    say = progress or _say

    with _locked(out_dir):
        removed = _remove_temp_files(points_dir)
        states, stored_rows = {}, {}
        for point in (p for c in chains for p in c.points):
            states[point.key], stored_rows[point.key] = _stored_row(points_dir, point, row_keys)
        tracker = _Tracker(label, say, out_dir, chains, states, row_keys)
        jobs = [(i, c) for i, c in enumerate(chains) if tracker.left_in_chain[i]]
        for i, chain in enumerate(chains):
            if not tracker.left_in_chain[i]:  # complete already: no worker needed
                tracker.chain_done(i, [stored_rows[p.key] for p in chain.points])

        try:
            _run_jobs(jobs, evaluate, points_dir, workers, scheduler, tracker,
                      lambda where: tracker.announce(points_dir, where, removed, states))
        except KeyboardInterrupt:  # a local cluster is closed by now: its workers store nothing more
            tracker.line(f"interrupted: {tracker.stored_count()} of {tracker.total} points stored in {out_dir}; "
                         f"run the same command again to resume")
            raise

    if tracker.failures:
        _raise_failure(tracker, out_dir)
    tracker.line(f"done: {tracker.total} points ({tracker.resumed} resumed, {tracker.computed} computed) in "
                 f"{_duration(time.perf_counter() - tracker.started)}")
    return [row for i in range(len(chains)) for row in tracker.rows[i]]


def _run_jobs(jobs, evaluate, points_dir, workers, scheduler, tracker, announce):
    """Run the chains still to compute, in this process or on Dask, after announcing where."""
    if not jobs or (workers == 1 and scheduler is None):
        announce("in this process")
        _run_serial(jobs, evaluate, points_dir, tracker)
        return
    if scheduler is None:
        tracker.workers = min(workers, len(jobs))
        announce(f"on a local Dask cluster of {tracker.workers} worker processes")
    with _dask_client(tracker.workers, scheduler) as client:
        if scheduler is not None:
            tracker.workers = max(1, sum(client.nthreads().values()))
            announce(f"on the Dask cluster at {scheduler} ({tracker.workers} worker threads)")
        _run_dask(jobs, evaluate, points_dir, client, tracker)


def _raise_failure(tracker: _Tracker, out_dir: Path):
    index, key, exc = tracker.failures[0]
    others = [k for _, k, _ in tracker.failures[1:]]
    what = ("a worker process died while the chains ran" if _worker_died(exc)
            else f"evaluating point {key!r} (chain {index + 1} of {len(tracker.chains)}) raised this")
    note = (f"[{tracker.label}] {what}; {tracker.stored_count()} of {tracker.total} points are stored in "
            f"{out_dir} and will not be recomputed when you run again")
    if others:
        note += f"; other failed points: {', '.join(repr(k) for k in others)}"
    if hasattr(exc, "add_note"):
        exc.add_note(note)
        raise exc
    raise RuntimeError(note) from exc  # Python 3.10: no exception notes


# --------------------------------------------------------------------------- CSV


def _cell(value, column: str, index: int) -> str:
    if type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0:
        value = value.item()  # numpy scalar -> Python number or bool
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))  # shortest string that reads back as exactly this float
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    raise TypeError(f"rows[{index}][{column!r}] = {value!r} ({type(value).__name__}) cannot be written to CSV; "
                    f"use str, int, float, bool, None, lists or dicts")


def _write_text_atomic(path: Path, text: str):
    """Write text atomically (optimize.result_file.write_bytes_atomic, fsync included), after
    removing the temps a killed writer of the same file left beside it."""
    from optimize.result_file import write_bytes_atomic

    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{path.name}.*"):
        stale.unlink(missing_ok=True)
    write_bytes_atomic(path, text.encode("utf-8"))


def write_csv_atomic(path: Path, rows: list[dict], columns: list[str] | None = None) -> None:
    """Write rows as a deterministic CSV, atomically (optimize.result_file.write_bytes_atomic).

    Columns: ``columns`` in that order if given (keys missing from a row give empty cells, other keys
    are left out), else every key in first-seen order.  Keys starting with ``_`` (timings etc.) are
    always left out.  Cells: floats as ``repr`` (they read back exactly), ints as ints, bools as
    True/False, None as empty, lists/dicts as compact JSON.  Identical rows give identical bytes.
    """
    import pandas as pd

    path, rows = Path(path), list(rows)
    for i, row in enumerate(rows):
        if not isinstance(row, dict):
            raise TypeError(f"rows[{i}] must be a dict, got {type(row).__name__}")
    if columns is None:
        columns = list(dict.fromkeys(k for row in rows for k in row if not str(k).startswith("_")))
    else:
        columns = list(columns)
        for c in columns:
            if not isinstance(c, str):
                raise TypeError(f"columns entry {c!r} must be a string")
            if c.startswith("_"):
                raise ValueError(f"columns entry {c!r} starts with '_'; such keys are never written to CSV")
        duplicated = sorted({c for c in columns if columns.count(c) > 1})
        if duplicated:
            raise ValueError(f"columns {duplicated} appear more than once; each column may appear once")
    cells = [[_cell(row.get(c), c, i) for c in columns] for i, row in enumerate(rows)]
    table = pd.DataFrame(cells, columns=columns, dtype=object)
    text = table.to_csv(index=False, lineterminator="\n") if columns else ""
    _write_text_atomic(path, text)


__all__ = ["Chain", "Point", "run_study", "write_csv_atomic"]
