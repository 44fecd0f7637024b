"""Run a call in a forked child process that is killed when it overruns a hard time limit.

Ipopt checks ``max_wall_time`` only between iterations.  A single MUMPS factorisation in the
restoration phase can run for many minutes and grow to gigabytes (seen on the SMSP problem
warm-started far from its optimum), so the solver's own limit cannot promise that a solve
ends.  Killing a child process can.

The child inherits the parent's memory (fork, copy-on-write), so the CasADi solver built in the
parent is called as it is; only the return value crosses back, pickled through a pipe.  Where
``os.fork`` does not exist the call runs in this process without the hard limit.
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import sys
import time
import traceback
import warnings
from dataclasses import dataclass
from typing import Any, Callable


class ChildFailed(RuntimeError):
    """The call raised in the child, or the child died without an answer."""


@dataclass
class LimitedResult:
    """What :func:`call_with_hard_limit` gives back: the call's value, whether the child was killed,
    and the wall time [s]."""

    value: Any
    killed: bool  # the child overran the limit and was killed; ``value`` is None
    wall_time_s: float


def can_fork() -> bool:
    """Whether this platform has ``os.fork``; without it the hard limit is not enforced."""
    return hasattr(os, "fork") and sys.platform != "win32"


def call_with_hard_limit(call: Callable[[], Any], limit_s: float) -> LimitedResult:
    """``call()`` in a forked child; after ``limit_s`` seconds the child is killed (SIGKILL).

    The return value must be picklable.  An exception in the child is raised here as
    :class:`ChildFailed` carrying the child's traceback.
    """
    if not (limit_s > 0):
        raise ValueError(f"limit_s = {limit_s!r}: the hard time limit must be a positive number of seconds")
    start = time.perf_counter()
    if not can_fork():
        return LimitedResult(call(), False, time.perf_counter() - start)
    read_end, write_end = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    with warnings.catch_warnings():
        # Python 3.12 warns on fork in a threaded process (Dask workers); the child runs only
        # the numerical call and exits with os._exit, so no lock another thread held is touched
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # the child: never returns
        _child(call, read_end, write_end)
    os.close(write_end)
    try:
        payload, killed = _read_until(read_end, pid, start + limit_s)
    finally:
        os.close(read_end)
        _reap(pid)
    wall = time.perf_counter() - start
    if killed:
        return LimitedResult(None, True, wall)
    if not payload:
        raise ChildFailed("the solver process died without an answer (killed by the system, out of memory?)")
    ok, value = pickle.loads(payload)
    if not ok:
        raise ChildFailed(f"the solver process raised:\n{value}")
    return LimitedResult(value, False, wall)


def _child(call, read_end, write_end):
    status = 0
    try:
        os.close(read_end)
        try:
            payload = pickle.dumps((True, call()))
        except BaseException:  # noqa: BLE001 - everything goes back to the parent
            payload = pickle.dumps((False, traceback.format_exc()))
        with os.fdopen(write_end, "wb") as out:
            out.write(payload)
        sys.stdout.flush()
        sys.stderr.flush()
        _flush_c_stdio()  # Ipopt's log is C stdio; os._exit would drop what is still buffered
    except BaseException:  # noqa: BLE001
        status = 1
    finally:
        os._exit(status)  # no atexit handlers, no test-runner teardown in the child


def _flush_c_stdio():
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


def _read_until(fd, pid, deadline) -> tuple[bytes, bool]:
    chunks = []
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 0:
            _kill(pid)
            return b"", True
        ready, _, _ = select.select([fd], [], [], remaining)
        if not ready:
            continue
        data = os.read(fd, 1 << 20)
        if not data:
            return b"".join(chunks), False
        chunks.append(data)


def _kill(pid):
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _reap(pid):
    """Wait for the child; if the parent is interrupted (Ctrl-C) while reading, kill it first."""
    try:
        done, _ = os.waitpid(pid, os.WNOHANG)
        if done == 0:
            _kill(pid)
            os.waitpid(pid, 0)
    except ChildProcessError:
        pass
