"""CasADi SX Functions compiled to C, with their derivatives, when a C compiler is at hand.

CasADi evaluates an SX Function in its virtual machine, a few nanoseconds an instruction.  Two
thirds of the SMSP Jacobian was one such Function, the accumulator's step, called 6,000 times
along a record with five derivative directions each.  Compiled with the machine's C compiler
(CasADi's ``jit`` with the ``shell`` plugin), it and the derivative Functions CasADi makes of
it run about three times faster: the whole solve 1.6 times (BENCHMARKS.md, "The compiled
model").  Only small Functions pay: the loop's frequency response, 15,000 instructions, takes
``cc`` 28 s to compile with its derivatives.

The compiled code computes the same operations in the same order as the virtual machine:
``-O1`` without ``-ffast-math``, and ``-ffp-contract=off`` so that no compiler fuses a multiply
and an add (on aarch64 it would by default).  Its results are therefore bit-for-bit those of
the uncompiled Function (tests/design/test_compiled.py), and a machine without a compiler, or a run with
``HYDE_COMPILE=0``, gets the same answers, only slower.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from functools import lru_cache

import casadi as ca

FLAGS = ("-O1", "-ffp-contract=off", "-fno-fast-math")
ENVIRONMENT_SWITCH = "HYDE_COMPILE"  # "0" evaluates every Function in CasADi's virtual machine


def _compiler_directory() -> str | None:
    """This process's directory for the generated sources and libraries, or None when no C
    compiler works here (no ``cc`` on the path, or a trial compilation fails)."""
    return _directory_of_process(os.getpid())  # a forked child asks again: its parent's may go


@lru_cache(maxsize=4)
def _directory_of_process(pid: int) -> str | None:
    if os.environ.get(ENVIRONMENT_SWITCH, "1") == "0" or shutil.which("cc") is None:
        return None
    directory = os.path.join(_user_directory(), str(pid)) + os.sep
    os.makedirs(directory, exist_ok=True)
    x = ca.SX.sym("x")
    try:
        probe = ca.Function("hyde_compiler_probe", [x], [2.0 * x], _options(directory))
        if float(probe(1.5)) != 3.0:
            return None
    except RuntimeError:
        return None
    return directory


def _user_directory() -> str:
    """The compiled Functions' directory of this user, one subdirectory per process.  CasADi leaves
    a process's sources and libraries behind when the interpreter exits without collecting its
    Functions; the subdirectories of processes that no longer run are removed here."""
    user = getattr(os, "getuid", lambda: "user")()  # /tmp is shared between users
    parent = os.path.join(tempfile.gettempdir(), f"hyde-compiled-{user}")
    os.makedirs(parent, exist_ok=True)
    for entry in os.listdir(parent) if os.name == "posix" else ():  # os.kill(pid, 0) ends a process on Windows
        if entry.isdigit() and int(entry) != os.getpid() and not _running(int(entry)):
            shutil.rmtree(os.path.join(parent, entry), ignore_errors=True)
    return parent


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True  # someone else's, or cannot tell: leave it
    return True


def _options(directory: str) -> dict:
    compile_options = {"jit": True, "compiler": "shell", "jit_name": "hyde_jit",
                       "jit_options": {"compiler": "cc", "flags": list(FLAGS), "directory": directory,
                                       "verbose": False}}
    # der_options: the forward and reverse Functions CasADi derives from this one are compiled too
    return {**compile_options, "der_options": compile_options}


def compiled_options() -> dict:
    """The options that make ``ca.Function(name, inputs, outputs, options)`` (SX) compiled, with
    its derivatives; empty where nothing can be compiled."""
    directory = _compiler_directory()
    return {} if directory is None else _options(directory)


def is_compiling() -> bool:
    """Whether :func:`compiled_options` compiles on this machine, in this process."""
    return _compiler_directory() is not None
