"""The result file: everything needed to recheck a design, written atomically, read with checks."""
from __future__ import annotations

import difflib
from dataclasses import asdict


from design.control.cartesian import STRUCTURES
from design.systems.smsp import SMSPParams
from optimize.smsp import (IMPLIED_BEFORE, 
    CodesignOutcome, SMSPDuty, SMSPRequirements, check_plant_family, decision_variables, split_values,
)
from design.systems.smsp_checks import Verification, plant_loops

from optimize.result_file import (  # noqa: F401  (re-exported: the SMSP's callers import them from here)
    FORMAT, ResultFileError, base_result, design_values, read_result_file, require, write_json_atomic,
)


def loops_table(p: SMSPParams, gains, structure: str, req: SMSPRequirements) -> list:
    """One row per plant of the family and axis: the open loop L(s), broken at the valve command, as
    numerator and denominator coefficients (highest power first), for result.json."""
    rows = []
    for plant in req.plants():
        for axis, lp in plant_loops(p, gains, structure, plant).items():
            rows.append({"plant": plant.name, "axis": axis,
                         "loop_numerator": list(lp["loop_num"]), "loop_denominator": list(lp["loop_den"]),
                         "note": "L(s) = num(s)/den(s), coefficients highest power first; break at the valve command"})
    return rows


def result_dict(outcome: CodesignOutcome | None, p: SMSPParams, gains, structure: str, req: SMSPRequirements,
                duty: SMSPDuty, verification: Verification | None, label: str = "", certification=None) -> dict:
    """The SMSP result file's contents: the design, Ipopt's report (when ``outcome`` is given), the
    verification and the certification, and the sections :func:`load_result` rebuilds the case
    from (structure, duty, requirements, params), with the objective (pump kW, accumulator L),
    :func:`loops_table` and the reserves the optimiser kept (``design_margins``)."""
    from optimize.smsp import design_values as smsp_values

    return base_result(
        "smsp", label, decision_variables(req, structure), smsp_values(p, gains),
        outcome.solve if outcome is not None else None, verification, certification,
        structure=structure, duty=asdict(duty), requirements=asdict(req), params=asdict(p),
        objective={"pump_power_kw": p.pump_power_w / 1e3, "accumulator_volume_l": p.accumulator_volume_m3 * 1e3},
        loops=loops_table(p, gains, structure, req),
        **_margins_section(outcome))


def _margins_section(outcome) -> dict:
    """{"design_margins": the problem's DesignMargins as a table}, or nothing for an outcome without a problem."""
    margins = getattr(getattr(outcome, "problem", None), "margins", None)
    return {"design_margins": asdict(margins)} if margins is not None else {}


_require = require


# requirements held as tuples, and the schema field (optimize/smsp_config.py) whose range
# each element must satisfy (None: any finite number); empty allowed or not
_TUPLE_FIELDS = {
    "payloads_kg": ("payload_kg", False),
    "plant_offsets_m": (None, False),
    "bulk_moduli_pa": ("bulk_modulus_low_pa", True),
    "friction_factors": ("friction_factor_low", True),
}


# tables a result file must state in full: a verification against a default the file never
# named would pass or fail a requirement nobody set
_COMPLETE_TABLES = {"requirements": "requirement"}  # table: what one of its fields is


def _check_table(raw: dict, section: str, cls, where: str) -> dict:
    """The values of one of the tables 'params', 'requirements', 'duty', checked.

    Every key must be a field of ``cls``; scalars are checked against the TOML schema's
    field (type, finiteness, range, choices: :data:`optimize.smsp_config.SCHEMA`), the
    requirements' tuples as lists of finite numbers, each element in the range of the
    schema field it comes from.  A ``None`` is accepted where the dataclass's default is
    ``None`` (the duty's durations).  A key missing from 'requirements' is an error
    (:data:`_COMPLETE_TABLES`); missing keys of 'params' and 'duty' take the dataclass's default.
    """
    from dataclasses import fields

    # imported here: optimize.smsp_config imports optimize.smsp; the result file reuses the
    # configuration's ranges, so a value is held to the same range wherever it comes from
    from design.contract.schema import Field, check_value
    from optimize.smsp_config import SCHEMA

    schema = SCHEMA[section]
    defaults = {f.name: f.default for f in fields(cls)}
    out = {}
    for key, value in raw.items():
        name = f"{section}.{key}"
        if key not in defaults:
            close = difflib.get_close_matches(str(key), list(defaults), n=1)
            tail = f"did you mean '{section}.{close[0]}'?" if close else f"valid fields: {', '.join(defaults)}"
            raise ResultFileError(f"{where}: unknown field {name!r}; {tail}")
        if value is None and defaults[key] is None:
            out[key] = None
            continue
        if key in _TUPLE_FIELDS:
            out[key] = _check_tuple(value, name, key, schema, where)
            continue
        field = schema.get(key) or Field(key, "", float)  # a field the TOML cannot set: finite, any value
        converted, problem = check_value(value, field)
        if problem is not None:
            raise ResultFileError(f"{where}: field '{name}' = {_json_value(value)} {problem}")
        out[key] = converted
    if section in _COMPLETE_TABLES:
        for key in defaults:
            if key not in raw:
                raise ResultFileError(f"{where}: field '{section}.{key}' is missing; a result file must state every "
                                      f"{_COMPLETE_TABLES[section]}")
    return out


def _json_value(value) -> str:
    """A value as the message shows it: JSON's null, true and false; numbers %g-style; repr otherwise."""
    from design.contract.schema import format_value

    text = "null" if value is None else format_value(value)
    return text if len(text) <= 60 else text[:50] + "... (abbreviated)"


def _check_tuple(value, name: str, key: str, schema: dict, where: str) -> tuple:
    from design.contract.schema import Field, check_value

    schema_key, may_be_empty = _TUPLE_FIELDS[key]
    if not isinstance(value, list):
        raise ResultFileError(f"{where}: field '{name}' = {_json_value(value)} must be a list of numbers")
    if not value and not may_be_empty:
        raise ResultFileError(f"{where}: field '{name}' must not be empty")
    element = schema[schema_key] if schema_key else Field(key, "m", float)
    element = Field(key, element.unit, float, element.low, element.high)
    out = []
    for i, item in enumerate(value):
        converted, problem = check_value(item, element)
        if problem is not None:
            raise ResultFileError(f"{where}: field '{name}[{i}]' = {_json_value(item)} {problem}")
        out.append(converted)
    return tuple(out)


def load_result(path) -> tuple[SMSPParams, object, str, SMSPRequirements, SMSPDuty, dict]:
    """Read and check a result file; returns (params, gains, structure, requirements, duty, raw).

    Every failure is a :class:`ResultFileError` whose one-line message names the file and
    the field: the values in 'params', 'requirements' and 'duty' are held to the ranges of
    the TOML configuration (:data:`optimize.smsp_config.SCHEMA`), the design values to the
    decision variables' bounds, and the plant family to the cylinder's stroke.
    """
    data, where = read_result_file(path)
    if data.get("system", "smsp") != "smsp":
        raise ResultFileError(f"{where}: system = {data.get('system')!r}; this loader reads smsp results")
    structure = _require(data, "structure", str, where)
    if structure not in STRUCTURES:
        raise ResultFileError(f"{where}: structure = {structure!r} is not allowed; choose one of: {', '.join(STRUCTURES)}")
    raw_params = _require(data, "params", dict, where)
    req_raw = _require(data, "requirements", dict, where)
    duty_raw = _require(data, "duty", dict, where)
    params = SMSPParams(**_check_table(raw_params, "params", SMSPParams, where))
    req = SMSPRequirements(**_check_table(req_raw, "requirements", SMSPRequirements, where))
    duty = SMSPDuty(**_check_table(duty_raw, "duty", SMSPDuty, where))
    try:
        check_plant_family(params, req)
    except ValueError as exc:
        raise ResultFileError(f"{where}: " + "; ".join(str(exc).splitlines())) from None
    values = design_values(data, decision_variables(req, structure), where, IMPLIED_BEFORE)
    p, gains = split_values(values, params, structure)
    return p, gains, structure, req, duty, data
