"""Regression checks on a stored baseline sizing: ``hyde check BASELINE.json`` and :func:`check`.

A baseline is a result file that was reviewed and signed off.  From the file's own inputs (its
parameters, requirements, duty and seeds) :func:`check` does two things:

1. it certifies the stored design again, on the records that certified it (the
   certification's seeds, stopping where it stopped): does the design still hold under today's
   model?
2. it solves the case again on the road ``hyde optimize`` takes (the one path,
   optimize.system_run.design_and_certify): has the optimum moved?  A design hyde did not solve
   (no ``solver`` section: the demo's paper designs) is only certified again.

It compares, side by side, the objective (default tolerance 1 %), every design variable (2 %)
and every certification figure: each requirement's records passed and worst value, each static
check, the joint records passed and the 95 % bound.  A certification figure has no tolerance by
default: it is judged only by what it passed, so a verdict lost (certified before, not now), a
requirement that every record passed and some record fails now, or a static check that fails
now, is a failure.  A tolerance in percent can be given for any quantity by name.

A user's test is three lines::

    from optimize.baseline import check
    result = check("baselines/my_rig.json")
    assert result.ok, result.report
"""
from __future__ import annotations

import difflib
import importlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from optimize.result_file import FORMAT, ResultFileError, read_result_file, require

OBJECTIVE = "objective"
VERDICT, RESOLVE_VERDICT = "verdict", "verdict of the re-solve"
RECORDS_PASSED, BOUND = "records passed", "P(pass) bound"
DEFAULT_OBJECTIVE_TOLERANCE = 1.0  # percent
DEFAULT_VARIABLE_TOLERANCE = 2.0  # percent
EXIT_OK, EXIT_DRIFT, EXIT_BAD_INPUT = 0, 1, 2
CERTIFIED, NOT_CERTIFIED = "certified", "not certified"
PROGRESS_EVERY = 10  # solver iterations between progress lines, as hyde optimize prints them


class BaselineError(ValueError):
    """A baseline or a tolerance that cannot be used; the message is one line naming the field."""


@dataclass
class Drift:
    """One quantity, stored and new: a number (in ``unit``) or, for a verdict, its text."""

    name: str
    unit: str
    stored: float | str | None
    new: float | str | None
    tolerance: float | None  # percent; None: judged only by a pass lost
    ok: bool
    note: str = ""  # why it failed, or what changed beside the value (a requirement's limit)
    drift: float | None = None  # new - stored, in unit
    percent: float | None = None  # of |stored| (of the variable's range where stored is 0)


@dataclass
class CheckResult:
    """What :func:`check` found: ``ok`` when the design still holds and nothing drifted."""

    ok: bool
    report: str
    drifts: list[Drift] = field(default_factory=list)
    exit_code: int = EXIT_OK

    @property
    def failed(self) -> list[Drift]:
        """The quantities that moved beyond their tolerance, or lost a pass."""
        return [d for d in self.drifts if not d.ok]


# ---------------------------------------------------------------- tolerances

def parse_tolerance(text: str) -> tuple[str, float]:
    """``NAME=PERCENT`` (the command line's ``--tolerance``) as (name, percent)."""
    name, sep, value = str(text).rpartition("=")
    if not sep or not name.strip():
        raise BaselineError(f"--tolerance {text!r} must be NAME=PERCENT, e.g. objective=0.5 or pump_flow_m3_s=3")
    return name.strip(), _percent(value.strip().rstrip("%").strip(), f"--tolerance {name.strip()}")


def _percent(value, what: str) -> float:
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise BaselineError(f"{what} = {value!r} is not a number; allowed 0 to 1000 (percent)") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and 0 <= value <= 1000):
        raise BaselineError(f"{what} = {value!r} is out of range; allowed 0 to 1000 (percent)")
    return float(value)


def load_tolerances(path) -> dict[str, float]:
    """The ``[tolerances]`` table of a TOML file: quantity name = percent."""
    where = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BaselineError(f"{where}: no such file (--tolerances)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise BaselineError(f"{where}: not valid TOML ({' '.join(str(exc).split())})") from None
    except OSError as exc:
        raise BaselineError(f"{where}: cannot read: {exc.strerror or exc}") from None
    other = [k for k in data if k != "tolerances"]
    if other:
        raise BaselineError(f"{where}: unknown table or key {other[0]!r}; the file holds one [tolerances] table")
    table = data.get("tolerances", {})
    if not isinstance(table, dict):
        raise BaselineError(f"{where}: 'tolerances' must be a table of NAME = PERCENT")
    return {str(k): _percent(v, f"{where}: [tolerances] {k!r}") for k, v in table.items()}


def _checked_tolerances(given: dict, known: list[str]) -> dict[str, float]:
    """``given`` with every name a quantity of the baseline that takes a tolerance."""
    out = {}
    for name, value in (given or {}).items():
        if name in (VERDICT, RESOLVE_VERDICT):
            raise BaselineError(f"tolerance {name!r}: a verdict takes no tolerance (it is kept or lost)")
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
            hint = f"did you mean {close[0]!r}?" if close else "the names are the first column of the report"
            raise BaselineError(f"tolerance {name!r} is not a quantity of this baseline; {hint}")
        out[name] = _percent(value, f"tolerance {name!r}")
    return out


# ---------------------------------------------------------------- the system, on the one path

@dataclass
class _Solved:
    """A re-solve's answer, in numbers."""

    verdict: str
    reason: str
    values: dict
    objective: float | None


def _refresh(name: str) -> str:
    """How to refresh a result file of system ``name``: its case in a config file, solved again."""
    return (f"refresh it: put the file's parameters, requirements and duty tables in a TOML file and rerun "
            f"hyde optimize {name} --config FILE --out DIR")


class _Contract:
    """A contract system (design.contract.system) on the one path."""

    def __init__(self, system, data: dict, where: str):
        from optimize.system_run import load_design

        self.system, self.name = system, system.name
        self.design = load_design(system, data, where)
        self.values = self.design.values
        self.variables = system.variables(self.design.case)
        self.objective_unit = system.objective.display_unit
        self.objective_factor = system.objective.display_factor
        self.excluded = set(self.design.case.duty.design_seeds())

    def recertify(self, seeds, target, workers, scheduler, progress, stop_early):
        from optimize.system_run import certify_design

        return certify_design(self.system, self.design.case, self.design.values, target=target, workers=workers,
                              scheduler=scheduler, progress=progress, stop_early=stop_early, seeds=seeds)

    def resolve(self, records, target, workers, scheduler, progress) -> _Solved:
        from optimize.solve import SolverOptions
        from optimize.system_run import design_and_certify

        options = SolverOptions(progress_every=PROGRESS_EVERY if progress else 0)  # hyde optimize NAME's defaults
        design = design_and_certify(self.system, self.design.case, options, records=records, target=target,
                                    workers=workers, scheduler=scheduler, progress=progress)
        return _Solved(design.verdict, design.reason, dict(design.values),
                       design.solve.objective if design.solve is not None else None)


def _known_system(data: dict, where: str) -> str:
    from optimize.registry import SYSTEMS

    name = data.get("system")
    if not isinstance(name, str) or name not in SYSTEMS:
        raise BaselineError(f"{where}: field 'system' = {name!r} is not a known system; choose one of: "
                            f"{', '.join(SYSTEMS)}")
    return name


def _kind(data: dict, where: str):
    """The system of a result file, on the contract."""
    from optimize.system_run import load_system
    from optimize.registry import SYSTEMS

    name = _known_system(data, where)
    if getattr(importlib.import_module(SYSTEMS[name]), "SYSTEM", None) is None:
        raise BaselineError(f"{where}: system {name!r} is not on the contract (design.contract.system): hyde check "
                            f"cannot solve it again")
    return _Contract(load_system(SYSTEMS[name]), data, where)


# ---------------------------------------------------------------- reading the baseline

def _read(path) -> tuple[dict, str]:
    """The file's data: valid JSON of a hyde result file of this format."""
    try:
        return read_result_file(path)
    except ResultFileError as exc:
        if "field 'format' = 'hyde-result/" in str(exc):
            raise BaselineError(f"{exc} (written by another version of hyde: check it with that version, or refresh "
                                f"it with this one: rerun hyde optimize NAME --config FILE --out DIR)") from None
        if "field 'format' = null" not in str(exc):
            raise
    import json

    from optimize.registry import SYSTEMS

    data = json.loads(Path(path).read_text())
    where = str(path)
    if isinstance(data.get("system"), str) and data["system"] in SYSTEMS and "design" in data:
        raise BaselineError(f"{where}: missing field 'format' (written by a hyde before result files carried "
                            f"{FORMAT!r}); {_refresh(data['system'])}")
    raise BaselineError(f"{where}: missing field 'format': not a hyde result file (hyde optimize NAME --out DIR "
                        f"writes DIR/result.json)")


@dataclass
class _Baseline:
    """What the file says: its design, its objective, its certification and its verdict."""

    kind: object
    where: str
    objective: float | None  # None: the design was given, not solved by hyde (no solver section)
    certification: dict
    seeds: list[int]  # the records its certification asked for (those it ran, and after them)
    target: float
    verdict: str  # of the case's solve: certified, not certified, cannot be met, failed
    excluded: set  # records that may not certify it: those the optimiser saw, those that shaped it
    stopped_early: bool  # its certification stopped once the target could no longer be met: so does the check's


def _baseline(path) -> _Baseline:
    data, where = _read(path)
    _known_system(data, where)
    if "certification" not in data:
        raise BaselineError(f"{where}: missing field 'certification' (written before hyde certified designs on unseen "
                            f"records); {_refresh(data['system'])}")
    try:
        kind = _kind(data, where)
    except ValueError as exc:  # ResultFileError, ConfigError: a field of the file
        if not any(word in str(exc) for word in ("missing", "lacks")):
            raise
        raise BaselineError(f"{exc}; {_refresh(data['system'])}") from None
    objective = require(data, "solver", dict, where).get("objective") if "solver" in data else None
    if objective is not None and (isinstance(objective, bool) or not isinstance(objective, (int, float))
                                  or not math.isfinite(objective)):
        raise BaselineError(f"{where}: field 'solver.objective' must be a finite number; {_refresh(kind.name)}")
    cert = require(data, "certification", dict, where)
    for key, kind_of in (("seeds", list), ("target", (int, float)), ("every_requirement", dict),
                         ("requirements", list), ("static_checks", list)):
        if key not in cert:
            raise BaselineError(f"{where}: missing field 'certification.{key}'; {_refresh(kind.name)}")
        if not isinstance(cert[key], kind_of) or isinstance(cert[key], bool):
            raise BaselineError(f"{where}: field 'certification.{key}' has the wrong type; {_refresh(kind.name)}")
    seeds = cert["seeds"]
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise BaselineError(f"{where}: field 'certification.seeds' must be a non-empty list of whole numbers")
    if not 0 < cert["target"] < 1:
        raise BaselineError(f"{where}: field 'certification.target' = {cert['target']!r}; allowed above 0 and below 1")
    _entries(where, "certification.every_requirement", [cert["every_requirement"]], ("passed", "records", "lower_bound"))
    _entries(where, "certification.requirements", cert["requirements"], ("passed", "records"), ("requirement",))
    _entries(where, "certification.static_checks", cert["static_checks"], (), ("requirement",))
    stated = data.get("verdict") if isinstance(data.get("verdict"), dict) else {}
    verdict = stated.get("verdict")
    if verdict is None:  # a file written before the verdict section (the demo's): its certification says it
        verdict = CERTIFIED if cert.get("passed") else NOT_CERTIFIED
    shaping = {s for s in stated.get("shaping_seeds", []) if isinstance(s, int)}
    asked = cert.get("records_asked", len(seeds))  # a certification stopped early ran fewer than it asked for
    if isinstance(asked, bool) or not isinstance(asked, int) or asked < len(seeds):
        raise BaselineError(f"{where}: field 'certification.records_asked' = {asked!r} must be a whole number, at least "
                            f"the {len(seeds)} seeds it ran")
    seeds = _check_seeds(seeds, asked, kind.excluded | shaping)
    return _Baseline(kind, where, None if objective is None else float(objective), cert, seeds,
                     float(cert["target"]), str(verdict), kind.excluded | shaping, bool(cert.get("stopped_early")))


def _entries(where: str, section: str, entries: list, numbers: tuple, texts: tuple = ()):
    """Each entry of a certification list is a table with these number and text fields."""
    for i, entry in enumerate(entries):
        for key in numbers + texts:
            value = entry.get(key) if isinstance(entry, dict) else None
            kind = str if key in texts else (int, float)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise BaselineError(f"{where}: field '{section}[{i}].{key}' must be "
                                    f"{'text' if key in texts else 'a number'}")


def _check_seeds(stored: list[int], n: int, excluded: set) -> list[int]:
    """The first ``n`` of the stored seeds, continued past the last one (skipping records the
    optimiser saw) when ``n`` is more."""
    seeds, seed = list(stored[:n]), stored[-1] + 1
    while len(seeds) < n:
        if seed not in excluded and seed not in seeds:
            seeds.append(seed)
        seed += 1
    return seeds


# ---------------------------------------------------------------- the comparison

def _number(name, unit, stored, new, tolerance, zero_scale=None, note="") -> Drift:
    if stored is None or new is None:
        missing = "not in the baseline" if stored is None else "missing now"
        return Drift(name, unit, stored, new, tolerance, stored is None, note or missing)
    drift = new - stored
    base = abs(stored) or (zero_scale or 0.0)
    percent = 100.0 * drift / base if base else (0.0 if drift == 0 else math.inf)
    ok = tolerance is None or abs(percent) <= tolerance * (1 + 1e-12)
    return Drift(name, unit, stored, new, tolerance, ok, note, drift, percent)


def _lost(d: Drift, stored_passed: bool, new_passed: bool, what: str) -> Drift:
    """A pass lost is a failure whatever the tolerance."""
    if stored_passed and not new_passed:
        d.ok, d.note = False, what
    return d


def _verdict_row(name: str, stored: str, new: str, reason: str) -> Drift:
    ok = new == stored or new == CERTIFIED
    return Drift(name, "", stored, new, None, ok, "" if ok else f"verdict lost: {reason}")


def _static_names(checks: list) -> dict:
    """name -> static check: the requirement, and where it is checked when a requirement is
    checked at several places (the servo's three positions); a requirement checked once is named
    alone, as its ``where`` is then where its worst case fell (the SMSP's worst plant), which may move."""
    count = {}
    for c in checks:
        count[c.get("requirement")] = count.get(c.get("requirement"), 0) + 1
    return {(f"{c.get('requirement')} at {c.get('where')}" if count[c.get("requirement")] > 1
             else str(c.get("requirement"))): c for c in checks}


def _certification_rows(stored: dict, new: dict, tol: dict) -> list[Drift]:
    rows = []
    new_tallies = {t["requirement"]: t for t in new["requirements"]}
    for t in stored["requirements"]:
        req, now = t.get("requirement"), new_tallies.get(t.get("requirement"))
        name = f"{req}: {RECORDS_PASSED}"
        if now is None:
            rows.append(Drift(name, "records", t.get("passed"), None, tol.get(name), False, "requirement not reported now"))
            continue
        share = lambda x: x["passed"] / x["records"] if x["records"] else 0.0  # noqa: E731
        d = _number(name, "records", float(t["passed"]), float(now["passed"]), tol.get(name))
        if t["records"] != now["records"]:
            d = _number(name, "share", share(t), share(now), tol.get(name),
                        note=f"{t['passed']}/{t['records']} -> {now['passed']}/{now['records']}")
        rows.append(_lost(d, t["passed"] == t["records"], now["passed"] == now["records"],
                          f"{now['records'] - now['passed']} of {now['records']} records fail it now "
                          f"(worst {now['worst_value']:.4g} {now['unit']}, limit {now['limit']:.4g}, "
                          f"record {now['worst_seed']})"))
        limit = "" if t.get("limit") == now["limit"] else f"limit {_shown(t.get('limit'))} -> {_shown(now['limit'])}"
        worst = _number(f"{req}: worst", now["unit"], t.get("worst_value"), now["worst_value"], tol.get(f"{req}: worst"))
        if limit:
            worst.note = limit + (f"; {worst.note}" if worst.note else "")
        rows.append(worst)
    new_static = _static_names(new["static_checks"])
    for name, c in _static_names(stored["static_checks"]).items():
        now = new_static.get(name)
        if now is None:
            rows.append(Drift(name, c.get("unit", ""), c.get("measured"), None, tol.get(name), not c.get("passed"),
                              "check not reported now"))
            continue
        d = _number(name, now["unit"], c.get("measured"), now["measured"], tol.get(name))
        rows.append(_lost(d, bool(c.get("passed")), bool(now["passed"]),
                          f"fails now: {now['measured']:.4g} {now['unit']} (limit {now['limit']:.4g})"))
    s, n = stored["every_requirement"], new["every_requirement"]
    every = _number(RECORDS_PASSED, "records", float(s["passed"]), float(n["passed"]), tol.get(RECORDS_PASSED),
                    note="" if s["records"] == n["records"] else f"of {s['records']} -> of {n['records']} records")
    rows.append(every)
    rows.append(_number(BOUND, "", float(s["lower_bound"]), float(n["lower_bound"]), tol.get(BOUND)))
    return rows


def _names(base: _Baseline) -> list[str]:
    """Every quantity of the baseline that takes a tolerance."""
    cert = base.certification
    names = [OBJECTIVE] + [v.name for v in base.kind.variables] if base.objective is not None else []
    for t in cert["requirements"]:
        names += [f"{t.get('requirement')}: {RECORDS_PASSED}", f"{t.get('requirement')}: worst"]
    names += list(_static_names(cert["static_checks"])) + [RECORDS_PASSED, BOUND]
    return names


def _variable_rows(base: _Baseline, solved: _Solved, tol: dict) -> list[Drift]:
    rows = []
    stored = base.kind.values
    for v in base.kind.variables:
        f = v.display_factor
        new = solved.values.get(v.name)
        rows.append(_number(v.name, v.display_unit, stored[v.name] * f, None if new is None else new * f,
                            tol.get(v.name, DEFAULT_VARIABLE_TOLERANCE), zero_scale=(v.upper - v.lower) * f))
    return rows


# ---------------------------------------------------------------- the report

def _shown(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    return f"{value:.6g}"


def _table(drifts: list[Drift]) -> list[str]:
    width = max([len("quantity")] + [len(d.name) for d in drifts]) + 2
    head = (f"{'quantity':<{width}}{'unit':<8}{'stored':>14}{'new':>14}{'drift':>12}{'drift %':>10}"
            f"{'tolerance':>11}  ok")
    lines = [head]
    for d in drifts:
        tolerance = "-" if d.tolerance is None else f"{d.tolerance:g} %"
        drift = "" if d.drift is None else f"{d.drift:+.4g}"
        percent = "" if d.percent is None else ("inf" if math.isinf(d.percent) else f"{d.percent:+.3g}")
        line = (f"{d.name:<{width}}{d.unit:<8}{_shown(d.stored):>14}{_shown(d.new):>14}{drift:>12}{percent:>10}"
                f"{tolerance:>11}  {'ok' if d.ok else 'FAIL'}")
        lines.append(line + (f"  ({d.note})" if d.note else ""))
    return lines


def _summary(failed: list[Drift], certified: bool, solved: bool) -> str:
    if not failed:
        holds = "the stored design still holds" if certified else "the stored design was not certified and still is not"
        moved = "the optimum has not moved beyond the tolerances" if solved else "nothing moved beyond the tolerances"
        return f"check: PASSED: {holds}; {moved}"
    parts = [f"{d.name} ({d.note or f'moved by {d.percent:+.3g} %'})" for d in failed]
    return f"check: FAILED: {len(failed)} quantit{'y' if len(failed) == 1 else 'ies'} moved or lost: " + "; ".join(parts)


# ---------------------------------------------------------------- the check

def check(path, *, tolerances: dict | None = None, records: int | None = None, workers: int = 1,
          scheduler: str | None = None, progress=None) -> CheckResult:
    """Check the baseline result file at ``path`` (the module docstring): ``tolerances`` maps
    quantity names (the report's first column) to percent; ``records`` re-certifies on that many
    records instead of the baseline's own (its first ones, then the records after them).  Bad
    input is ``exit_code`` 2 with the one line in ``report``; nothing is computed then."""
    say = progress or (lambda line: None)
    try:
        base = _baseline(path)
        tol = _checked_tolerances(tolerances or {}, _names(base))
        n = len(base.seeds) if records is None else records
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise BaselineError(f"records = {n!r} must be a whole number, 1 or more")
        if not (isinstance(workers, int) and workers >= 1):
            raise BaselineError(f"workers = {workers!r} must be a whole number, 1 or more")
        from optimize.certify import default_target, passes_needed

        target = base.target if n == len(base.seeds) else default_target(n)
        passes_needed(n, target)  # refuses a record count that cannot show the target
        seeds = _check_seeds(base.seeds, n, base.excluded)
    except (ResultFileError, ValueError) as exc:  # BaselineError and ConfigError are ValueErrors
        line = " ".join(str(exc).split())
        return CheckResult(False, line, [], EXIT_BAD_INPUT)

    solving = base.objective is not None
    steps = 2 if solving else 1
    say(f"[1/{steps}] certifying the stored design again on {n} records (seeds {seeds[0]}-{seeds[-1]}, target "
        f"{target:g}) ...")
    cert = base.kind.recertify(seeds, target, workers, scheduler, progress, base.stopped_early)
    say(f"      {cert.summary()}")
    from optimize.system_run import not_certified_reason  # the one path's words for a failed certification

    stored_cert = CERTIFIED if base.certification.get("passed") else NOT_CERTIFIED
    drifts = [_verdict_row(VERDICT, stored_cert, CERTIFIED if cert.passed else NOT_CERTIFIED,
                           not_certified_reason(cert))]
    if solving:
        say(f"[2/2] solving the case again (hyde optimize {base.kind.name}'s road), certified on {n} records ...")
        solved = base.kind.resolve(n, target, workers, scheduler, progress)  # None: the solver prints nothing
        said = solved.reason.lower().startswith(solved.verdict)  # the one path's reason names its verdict
        say(f"      {solved.reason if said else f'{solved.verdict}: {solved.reason}'}")
        of = base.kind.objective_factor
        drifts = [_number(OBJECTIVE, base.kind.objective_unit, base.objective * of,
                          None if solved.objective is None else solved.objective * of,
                          tol.get(OBJECTIVE, DEFAULT_OBJECTIVE_TOLERANCE)),
                  *_variable_rows(base, solved, tol), *drifts,
                  _verdict_row(RESOLVE_VERDICT, base.verdict, solved.verdict, solved.reason)]
    drifts += _certification_rows(base.certification, cert.as_dict(), tol)
    failed = [d for d in drifts if not d.ok]
    what = ("the case solved again" if solving else
            "the design was given, not solved by hyde (no 'solver' section): the case is not solved again")
    stops = " (stopping, as its certification did, once the target could no longer be met)" if base.stopped_early else ""
    head = (f"hyde check {base.where} ({base.kind.name}): the stored design certified again on {n} records{stops}, "
            f"{what}; drift = new - stored")
    report = "\n".join([head, *_table(drifts), _summary(failed, cert.passed, solving)])
    return CheckResult(not failed, report, drifts, EXIT_OK if not failed else EXIT_DRIFT)

