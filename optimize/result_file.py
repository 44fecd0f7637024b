"""The result file every hyde system writes: common layout, atomic write, checked read.

Layout ("hyde-result/1"): ``format``, ``system``, ``label``, ``design`` (each decision
variable: value, display value and unit, bounds, description), ``solver``, ``constraints``,
``verification`` (checks with measured value, limit and verdict), and the system's own
sections (its parameters, requirements, duty) from which ``hyde verify`` rebuilds the case.
This module is light on imports: study workers load it to store their points.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from design.contract.schema import snap_to_range

FORMAT = "hyde-result/1"


class ResultFileError(ValueError):
    """A result file that cannot be used; the message names the file and the field."""


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    return value


def write_bytes_atomic(path: Path, data: bytes):
    """Temp file in the same directory, fsync, rename: a reader sees the old file or the new
    one, never half of one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide results from other users of a shared disk
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path: Path, data: dict):
    """Write JSON so that a reader never sees a half-written file."""
    write_bytes_atomic(path, (json.dumps(_clean(data), indent=2) + "\n").encode("utf-8"))


def design_table(variables, values: dict) -> dict:
    """The design section: each decision variable's value with its unit, bounds and meaning."""
    out = {}
    for v in variables:
        if v.name in values:
            out[v.name] = {"value": values[v.name], "display_value": values[v.name] * v.display_factor,
                           "display_unit": v.display_unit, "lower": v.lower, "upper": v.upper,
                           "description": v.description}
    return out


def solver_sections(solve) -> dict:
    """The solver and constraints sections of a solved design (empty for a design not optimised here)."""
    if solve is None:
        return {}
    # no wall time here: the same inputs must give a byte-identical file (the console prints it)
    return {"solver": {"status": solve.status, "success": solve.success, "iterations": solve.iterations,
                       "objective": solve.objective,
                       "variables_at_bounds": solve.at_bounds, "diagnosis": getattr(solve, "diagnosis", "")},
            "constraints": [asdict(c) for c in solve.constraints]}


def base_result(system: str, label: str, variables, values: dict, solve=None, verification=None, certification=None,
                **sections) -> dict:
    """The result file's common sections; ``certification`` (an ``optimize.certify.Certification``)
    is the verdict over unseen records, ``verification`` the checks behind its worst record."""
    data = {"format": FORMAT, "system": system, "label": label, **sections,
            "design": design_table(variables, values), **solver_sections(solve)}
    if verification is not None:
        data["verification"] = verification.as_dict()
    if certification is not None:
        data["certification"] = certification.as_dict()
    return data


def read_result_file(path) -> tuple[dict, str]:
    """(data, where) of a result file whose JSON and format are valid; the system's own loader
    checks the rest."""
    path = Path(path)
    where = str(path)
    if path.is_dir():
        guess = path / "result.json"
        hint = (f"did you mean {guess}?" if guess.is_file()
                else f"expected a result file, e.g. {guess} as written by hyde optimize SYSTEM --out {path}")
        raise ResultFileError(f"{where}: is a directory, not a result file; {hint}")
    if not path.is_file():
        raise ResultFileError(f"{where}: no such file")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{where}: not valid JSON ({' '.join(str(exc).split())})") from None
    except RecursionError:
        raise ResultFileError(f"{where}: not valid JSON (nested too deeply)") from None
    except ValueError as exc:  # an integer past Python's str-conversion digit limit
        raise ResultFileError(f"{where}: not valid JSON ({' '.join(str(exc).split())[:200]})") from None
    except OSError as exc:
        raise ResultFileError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise ResultFileError(f"{where}: must hold a JSON object")
    if data.get("format") != FORMAT:
        value = data.get("format")
        shown = "null" if value is None else repr(value)
        shown = shown if len(shown) <= 60 else shown[:50] + "... (abbreviated)"
        raise ResultFileError(f"{where}: field 'format' = {shown}; expected {FORMAT!r}")
    return data, where


def require(data, key, kind, where):
    """``data[key]``, which must be an instance of ``kind``; otherwise a ResultFileError naming
    ``where`` and the field."""
    if key not in data:
        raise ResultFileError(f"{where}: missing field '{key}'")
    if not isinstance(data[key], kind):
        raise ResultFileError(f"{where}: field '{key}' must be {kind.__name__ if isinstance(kind, type) else 'a table'}")
    return data[key]


def design_values(data: dict, variables, where: str, implied: dict | None = None) -> dict[str, float]:
    """The design section's values, each a finite number inside its variable's bounds (a value on
    a bound within rounding, schema.ON_BOUND, is put on it, where the solve left it); ``implied``
    gives the value of a variable added after a file was written (what the file meant by leaving
    it out), any other missing variable is an error."""
    design = require(data, "design", dict, where)
    values = {}
    for name, entry in design.items():
        shown = name if name.isidentifier() else repr(name)  # a key with a newline stays on one line
        if not isinstance(entry, dict) or not isinstance(entry.get("value"), (int, float)) or isinstance(entry.get("value"), bool):
            raise ResultFileError(f"{where}: design.{shown}.value must be a number")
        try:
            values[name] = float(entry["value"])
        except OverflowError:  # an integer beyond the float range
            raise ResultFileError(f"{where}: design.{shown}.value must be a finite number") from None
    for name, value in (implied or {}).items():
        values.setdefault(name, value)
    for v in variables:
        if v.name not in values:
            raise ResultFileError(f"{where}: design.{v.name} is missing")
        values[v.name] = snap_to_range(values[v.name], v.lower, v.upper)
        if not (v.lower <= values[v.name] <= v.upper):
            raise ResultFileError(f"{where}: design.{v.name} = {values[v.name]:g} is out of range; allowed {v.lower:g} to {v.upper:g}")
    return values
