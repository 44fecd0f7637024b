"""A system's declarations, checked once when it loads (optimize.system_run.load_system).

What a declaration gets wrong passes silently otherwise: a plain dataclass field is left out of
the command line, the TOML and the result file; an empty unit leaves every message without one;
a misspelt initial-guess key or reserve is ignored until the solve or the margin retry needs it.
Each problem is one line naming the system, the table and the field.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
import weakref

from design.contract.schema import DIMENSIONLESS, format_value
from design.contract.system import SPEC, Declared, DutyRecords, System

TABLES = ("Parameters", "Requirements", "Duty")

_checked = weakref.WeakSet()  # systems already checked in this process (Dask workers load a system per record)


def check_declarations(system: System) -> None:
    """Refuse a system whose declarations are wrong: ValueError, one line (the first problem,
    and how many more there are)."""
    if system in _checked:
        return
    problems = declaration_problems(system)
    if problems:
        more = f" (and {len(problems) - 1} more problem{'s' * (len(problems) > 2)})" if len(problems) > 1 else ""
        raise ValueError(problems[0] + more)
    _checked.add(system)


def declaration_problems(system: System) -> list[str]:
    """Every problem of the system's declarations, one line each (empty when all is well)."""
    name = system.name or type(system).__name__
    problems = [p for table in TABLES for p in _table_problems(name, table, getattr(system, table))]
    if problems:
        return problems  # the case below cannot be built from broken tables
    try:
        case = system.case()
    except ValueError as exc:  # a default outside its own range
        return [f"{name}: {exc}"]
    return _guess_problems(name, system, case) + _reserve_problems(name, system)


def _table_problems(name: str, table: str, cls) -> list[str]:
    base = DutyRecords if table == "Duty" else Declared
    if not (isinstance(cls, type) and issubclass(cls, base) and dataclasses.is_dataclass(cls)):
        return [f"{name}: {table} = {getattr(cls, '__name__', cls)!r} must be a dataclass deriving from "
                f"design.contract.system.{base.__name__}"]
    problems = []
    for f in dataclasses.fields(cls):
        where = f"{name}: {table}.{f.name}"
        spec = f.metadata.get(SPEC)
        if spec is None:
            problems.append(f"{where} is a plain dataclass field; declare it with quantity(default, unit, low, high, "
                            f"description) so that the command line, the TOML and the result file carry it")
            continue
        if spec.kind in (int, float) and not spec.unit:
            problems.append(f"{where} has no unit; give its unit, or {DIMENSIONLESS!r} (schema.DIMENSIONLESS) "
                            f"for a dimensionless number")
        if spec.low is not None and spec.high is not None and not spec.low <= spec.high:
            problems.append(f"{where}: the range low = {format_value(spec.low)} to high = {format_value(spec.high)} "
                            f"is empty; low must be <= high")
    return problems


def _guess_problems(name: str, system: System, case) -> list[str]:
    variables = [v.name for v in system.variables(case)]
    guess = system.initial_guess(case)
    if not isinstance(guess, dict):
        return [f"{name}: initial_guess() returned {type(guess).__name__}; it must return {{variable name: SI value}}"]
    problems = []
    missing = [v for v in variables if v not in guess]
    if missing:
        problems.append(f"{name}: initial_guess() lacks {', '.join(missing)}; it must give every variable of "
                        f"variables(): {', '.join(variables)}")
    for key in (k for k in guess if k not in variables):
        problems.append(f"{name}: initial_guess() key {key!r} is not a decision variable; choose one of: "
                        f"{', '.join(variables)}")
    for key in (k for k in guess if k in variables):
        value = guess[key]
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            problems.append(f"{name}: initial_guess() {key} = {format_value(value)} must be a finite number")
    return problems


def _reserve_problems(name: str, system: System) -> list[str]:
    fields = list(system.Requirements.fields())
    return [f"{name}: reserves[{requirement!r}] = {target!r} names no field of Requirements; choose one of: "
            f"{', '.join(fields)}"
            for requirement, target in system.reserves.items() if target not in fields]
