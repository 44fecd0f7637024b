"""The shared work on any contract system (design.contract.system): co-design, certification, result file.

Numbers only leave this module: a :class:`Design` carries SI values, Ipopt's report and the
certification, never a CasADi symbol.
"""
from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field, replace
from functools import partial

from optimize.certify import Certification, certify, shortfall
from design.contract.checks import Verification
from optimize.codesign import run_codesign
from design.contract.constraints import ConstraintSet
from optimize.result_file import ResultFileError, base_result, design_values, require
from design.contract.schema import ConfigError
from optimize.solve import SolveOutcome, SolverOptions
from design.contract.system import Case, System
from design.contract.variables import VariableSet


def load_system(module_name: str) -> System:
    """The ``SYSTEM`` of a contract module, e.g. ``design.systems.merritt_servo``."""
    module = importlib.import_module(module_name)
    system = getattr(module, "SYSTEM", None)
    if not isinstance(system, System):
        raise TypeError(f"{module_name}: SYSTEM must be an design.contract.system.System instance")
    return system


class _Problem:
    """A system's case in the form optimize.codesign.run_codesign solves."""

    def __init__(self, system: System, case: Case):
        self.system, self.case = system, case
        self.outputs: dict = {}

    def build(self):
        variables = VariableSet(self.system.variables(self.case))
        model = self.system.model(self.case, variables.symbols())
        if not isinstance(model.constraints, ConstraintSet):
            raise TypeError(f"{self.system.name}: model().constraints must be an design.contract.constraints.ConstraintSet")
        self.outputs = dict(model.outputs)
        return variables, model.objective, model.constraints

    def initial_guess(self):
        return self.system.initial_guess(self.case)


@dataclass
class Design:
    """A design of a system and what is known of it, in numbers."""

    system: str
    case: Case
    values: dict
    solve: SolveOutcome | None = None
    attempts: list = field(default_factory=list)
    outputs: dict = field(default_factory=dict)
    certification: Certification | None = None
    reserves: dict = field(default_factory=dict)  # requirement field -> what the model was given beyond it

    @property
    def solved(self) -> bool:
        """Ipopt reported a solution (or the design was given, not optimised)."""
        return self.solve is None or self.solve.success

    @property
    def passed(self) -> bool:
        """Solved and certified."""
        return self.solved and self.certification is not None and self.certification.passed


def codesign(system: System, case: Case, options: SolverOptions = SolverOptions(), initial: dict | None = None) -> Design:
    """Solve the system's co-design problem for ``case`` (not yet certified)."""
    run = run_codesign(_Problem(system, case), options, initial=initial)
    return Design(system.name, case, dict(run.solve.values), run.solve, run.attempts, run.outputs)


def _record_checks(module_name: str, case: Case, values: dict, seed: int):
    """One record's checks, by module name so that Dask workers can import the system."""
    return load_system(module_name).record_checks(case, values, seed)


def certify_design(system: System, case: Case, values: dict, records: int | None = None, *,
                   target: float | None = None, workers: int = 1, scheduler: str | None = None,
                   progress=None, stop_early: bool = True) -> Certification:
    """Certify ``values`` over ``records`` unseen records of the duty (default its verify_records):
    the static checks of the linear loops, then the nonlinear closed loop record by record, and
    the worst record's trace for the figure."""
    seeds = case.duty.verify_seeds(records)
    static = system.static_checks(case, values)
    check = partial(_record_checks, type(system).__module__, case, dict(values))
    cert = certify(static, check, seeds, target=target, workers=workers, scheduler=scheduler, progress=progress,
                   stop_early=stop_early)
    if cert.worst_seed is not None:
        cert.worst_checks = system.record_checks(case, values, cert.worst_seed)
        cert.traces = {"worst record": system.record_trace(case, values, cert.worst_seed)}
    return cert


RESERVE_FACTOR = 1.5
"""A retry asks the model for this many times the shortfall the failed records showed."""


def reserved_case(system: System, design_case: Case, cert: Certification) -> Case | None:
    """``design_case`` with each requirement that failed (a static check, or the worst record's)
    tightened by RESERVE_FACTOR x its shortfall, for the requirements the system maps to a field
    of the same unit (``System.reserves``); None when no failure maps to one."""
    failed = [next((c for c in cert.worst_checks if c.requirement == t.requirement), None)
              for t in cert.tallies if t.passed < t.records]
    changes = {}
    for check in [c for c in cert.static if not c.passed] + failed:
        field = None if check is None else system.reserves.get(check.requirement)
        if field is None or field in changes or not math.isfinite(check.measured):
            continue
        gap = -shortfall(check) * RESERVE_FACTOR  # > 0: how far the worst record was beyond its limit
        upper = check.measured > check.limit  # a failing upper limit is above its limit
        value = getattr(design_case.requirements, field)
        changes[field] = value - gap if upper else value + gap
    if not changes:
        return None
    return replace(design_case, requirements=replace(design_case.requirements, **changes))


def design_and_certify(system: System, case: Case, options: SolverOptions = SolverOptions(), *, records=None,
                       target: float | None = None, workers: int = 1, scheduler=None, retries: int = 2,
                       progress=None) -> Design:
    """Co-design and certify against ``case``; a design the records fail is solved again (up to
    ``retries`` times) with reserves on the failed requirements (:func:`reserved_case`), and
    certified against the user's ``case`` every time.  ``Design.reserves`` keeps what was added.
    A design that can still be solved again is certified on every record (no early stop), so
    that its reserves answer the worst of them, not the first that failed."""
    design_case, design = case, None
    for attempt in range(retries + 1):
        design = codesign(system, design_case, options, initial=design.values if design else None)
        design.case = case
        design.reserves = {k: getattr(design_case.requirements, k) - v for k, v in case.requirements.as_table().items()
                           if getattr(design_case.requirements, k) != v}
        if not design.solved:
            return design
        design.certification = certify_design(system, case, design.values, records, target=target, workers=workers,
                                              scheduler=scheduler, progress=progress, stop_early=attempt == retries)
        if design.certification.passed or attempt == retries:
            return design
        design_case = reserved_case(system, design_case, design.certification)
        if design_case is None:
            return design
        if progress is not None:
            progress("not certified: solving again with reserves " + ", ".join(
                f"{k} {getattr(design_case.requirements, k):.4g}" for k in system.reserves.values()
                if getattr(design_case.requirements, k) != getattr(case.requirements, k)))
    return design


def worst_verification(cert: Certification) -> Verification:
    """The static checks and the worst record's checks as one Verification (result.json)."""
    return Verification(list(cert.static) + sorted(cert.worst_checks, key=shortfall))


def result_data(system: System, design: Design, label: str = "co-designed optimum") -> dict:
    """The result file of a design: the shared sections plus its case, from which hyde verify rebuilds it."""
    cert = design.certification
    return base_result(system.name, label, system.variables(design.case), design.values, design.solve,
                       worst_verification(cert) if cert else None, cert,
                       parameters=design.case.parameters.as_table(), requirements=design.case.requirements.as_table(),
                       duty=design.case.duty.as_table(), outputs=design.outputs, design_reserves=design.reserves)


def load_design(system: System, data: dict, where: str) -> Design:
    """The Design stored in a result file's data: every section present and in range."""
    if data.get("system") != system.name:
        raise ResultFileError(f"{where}: field 'system' = {data.get('system')!r}; expected {system.name!r}")
    tables = {section: require(data, section, dict, where) for section in ("parameters", "requirements", "duty")}
    try:
        case = system.case_from_tables(tables, where, complete=True)
    except ConfigError as exc:
        raise ResultFileError(str(exc)) from None
    return Design(system.name, case, design_values(data, system.variables(case), where))

