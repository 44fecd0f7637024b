"""The result file: everything needed to recheck a design, written atomically, read with checks."""
from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from design.control.cartesian import STRUCTURES
from design.systems.smsp import SMSPParams
from optimize.smsp import CodesignOutcome, SMSPDuty, SMSPRequirements, decision_variables, split_values
from optimize.verify import Verification, plant_loops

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


def write_json_atomic(path: Path, data: dict):
    """Write JSON so that a reader never sees a half-written file (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(_clean(data), fh, indent=2, sort_keys=False)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def design_table(values: dict, req: SMSPRequirements, structure: str) -> dict:
    out = {}
    for v in decision_variables(req, structure):
        if v.name in values:
            out[v.name] = {"value": values[v.name], "display_value": values[v.name] * v.display_factor,
                           "display_unit": v.display_unit, "lower": v.lower, "upper": v.upper,
                           "description": v.description}
    return out


def loops_table(p: SMSPParams, gains, structure: str, req: SMSPRequirements) -> list:
    rows = []
    for plant in req.plants():
        for axis, lp in plant_loops(p, gains, structure, plant).items():
            rows.append({"plant": plant.name, "axis": axis,
                         "loop_numerator": list(lp["loop_num"]), "loop_denominator": list(lp["loop_den"]),
                         "note": "L(s) = num(s)/den(s), coefficients highest power first; break at the valve command"})
    return rows


def result_dict(outcome: CodesignOutcome | None, p: SMSPParams, gains, structure: str, req: SMSPRequirements,
                duty: SMSPDuty, verification: Verification | None, label: str = "") -> dict:
    from optimize.smsp import design_values

    values = design_values(p, gains)
    data = {
        "format": FORMAT,
        "system": "smsp",
        "label": label,
        "structure": structure,
        "duty": asdict(duty),
        "requirements": asdict(req),
        "params": asdict(p),
        "design": design_table(values, req, structure),
        "objective": {"pump_power_kw": p.pump_power_w / 1e3, "accumulator_volume_l": p.accumulator_volume_m3 * 1e3},
        "loops": loops_table(p, gains, structure, req),
    }
    if outcome is not None:
        s = outcome.solve
        data["solver"] = {"status": s.status, "success": s.success, "iterations": s.iterations,
                          "wall_time_s": s.wall_time_s, "objective": s.objective, "variables_at_bounds": s.at_bounds}
        data["constraints"] = [asdict(c) for c in s.constraints]
    if verification is not None:
        data["verification"] = verification.as_dict()
    return data


def _require(data, key, kind, where):
    if key not in data:
        raise ResultFileError(f"{where}: missing field '{key}'")
    if not isinstance(data[key], kind):
        raise ResultFileError(f"{where}: field '{key}' must be {kind.__name__ if isinstance(kind, type) else 'a table'}")
    return data[key]


def load_result(path) -> tuple[SMSPParams, object, str, SMSPRequirements, SMSPDuty, dict]:
    """Read and check a result file; returns (params, gains, structure, requirements, duty, raw)."""
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise ResultFileError(f"{where}: no such file")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{where}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ResultFileError(f"{where}: must hold a JSON object")
    if data.get("format") != FORMAT:
        raise ResultFileError(f"{where}: field 'format' = {data.get('format')!r}; expected {FORMAT!r}")
    structure = _require(data, "structure", str, where)
    if structure not in STRUCTURES:
        raise ResultFileError(f"{where}: structure = {structure!r} is not allowed; choose one of: {', '.join(STRUCTURES)}")
    raw_params = _require(data, "params", dict, where)
    try:
        params = SMSPParams(**{k: float(v) for k, v in raw_params.items()})
    except (TypeError, ValueError) as exc:
        raise ResultFileError(f"{where}: field 'params' is not a valid parameter set ({exc})") from None
    req_raw = _require(data, "requirements", dict, where)
    duty_raw = _require(data, "duty", dict, where)
    try:
        req = SMSPRequirements(**{k: tuple(v) if isinstance(v, list) else v for k, v in req_raw.items()})
        duty = SMSPDuty(**duty_raw)
    except TypeError as exc:
        raise ResultFileError(f"{where}: field 'requirements' or 'duty' has unknown keys ({exc})") from None
    design = _require(data, "design", dict, where)
    values = {}
    for name, entry in design.items():
        if not isinstance(entry, dict) or not isinstance(entry.get("value"), (int, float)) or isinstance(entry.get("value"), bool):
            raise ResultFileError(f"{where}: design.{name}.value must be a number")
        values[name] = float(entry["value"])
    for v in decision_variables(req, structure):
        if v.name not in values:
            raise ResultFileError(f"{where}: design.{v.name} is missing")
        if not (v.lower <= values[v.name] <= v.upper):
            raise ResultFileError(f"{where}: design.{v.name} = {values[v.name]:g} is out of range; allowed {v.lower:g} to {v.upper:g}")
    p, gains = split_values(values, params, structure)
    return p, gains, structure, req, duty, data
