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


@lru_cache(maxsize=1)
def _compiler_directory() -> str | None:
    """A private directory for the generated sources and libraries, or None when no C compiler
    works here (no ``cc`` on the path, or a trial compilation fails)."""
    if os.environ.get(ENVIRONMENT_SWITCH, "1") == "0" or shutil.which("cc") is None:
        return None
    user = getattr(os, "getuid", lambda: "user")()  # one directory per user: /tmp is shared
    directory = os.path.join(tempfile.gettempdir(), f"hyde-compiled-{user}") + os.sep
    os.makedirs(directory, exist_ok=True)  # CasADi's names in it are unique to each Function and process
    x = ca.SX.sym("x")
    try:
        probe = ca.Function("hyde_compiler_probe", [x], [2.0 * x], _options(directory))
        if float(probe(1.5)) != 3.0:
            return None
    except RuntimeError:
        return None
    return directory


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
