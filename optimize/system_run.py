"""The one path of any contract system (design.contract.system): from a case to a verdict.

:func:`design_and_certify` is the road every command takes (``hyde optimize``, ``hyde study``,
the demo):

1. the contract is checked before any compute: every constraint group of the model names the
   check that re-verifies it (:func:`check_contract`);
2. the solve, with the system's solver and no fallback;
3. if it failed with requirements violated, the relaxed problem (optimize.relaxed): a shortfall
   is the verdict "cannot be met", with each requirement's least shortfall, and the system's
   best compromise (``System.compromise_case``) is solved and certified instead;
4. otherwise the fallback solver (optimize.codesign.fallback_options); a solve that still fails
   is the verdict "failed", with the reason (a limit reached, or the solver's status);
5. the certification on unseen records; a design that fails it is solved again with the
   reserves its failed checks call for (``System.reserved_case``), at most ``retries`` times, and
   each retry is certified on records not used so far: a record whose failure shaped the design
   never counts in the P(pass) that certifies it.

Numbers only leave this module: a :class:`Design` carries SI values, the solver's report, the
certification and the verdict, never a CasADi symbol.
"""
from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass, field, replace
from functools import partial

from design.contract.checks import Verification
from design.contract.constraints import ConstraintSet
from design.contract.declarations import check_declarations
from design.contract.schema import ConfigError
from design.contract.system import Case, CannotBeMet, System
from design.contract.variables import VariableSet
from optimize.certify import Certification, certify, shortfall
from optimize.codesign import WALL_TIME_STATUSES, after_retry, fallback_options, run_codesign
from optimize.relaxed import least_shortfall, unmet
from optimize.result_file import ResultFileError, base_result, design_values, require
from optimize.solve import SolveOutcome, SolverOptions

CERTIFIED, NOT_CERTIFIED, CANNOT_BE_MET, FAILED = "certified", "not certified", "cannot be met", "failed"
VERDICTS = (CERTIFIED, NOT_CERTIFIED, CANNOT_BE_MET, FAILED)
EXIT_CODES = {CERTIFIED: 0, NOT_CERTIFIED: 1, CANNOT_BE_MET: 3, FAILED: 4}
"""The exit code of each verdict (2 is bad input, refused before any compute)."""


class ContractError(ValueError):
    """A system that breaks the contract; the message is one line naming the system and what."""


def load_system(module_name: str) -> System:
    """The ``SYSTEM`` of a contract module, e.g. ``design.systems.merritt_servo``."""
    module = importlib.import_module(module_name)
    system = getattr(module, "SYSTEM", None)
    if not isinstance(system, System):
        raise TypeError(f"{module_name}: SYSTEM must be a design.contract.system.System instance")
    check_declarations(system)  # a system whose declarations are wrong does not load
    return system


class _Problem:
    """A system's case in the form optimize.codesign.run_codesign solves."""

    def __init__(self, system: System, case: Case):
        self.system, self.case = system, case
        self.solver_method = system.solver_method
        self.outputs: dict = {}

    def build(self):
        variables = VariableSet(self.system.variables(self.case))
        model = self.system.model(self.case, variables.symbols())
        if not isinstance(model.constraints, ConstraintSet):
            raise ContractError(f"system {self.system.name}: model().constraints must be a "
                                f"design.contract.constraints.ConstraintSet")
        self.outputs = dict(model.outputs)
        return variables, model.objective, model.constraints

    def initial_guess(self):
        return self.system.initial_guess(self.case)


def check_contract(system: System, case: Case) -> ConstraintSet:
    """The model's constraint groups; refused, in one line, when a group names no check that
    re-verifies it (``ConstraintSet.add(..., checked_by=...)``): what the optimiser assumes must
    be tested in the nonlinear loop."""
    _, _, cons = _Problem(system, case).build()
    unchecked = [g.name for g in cons.groups if not g.checked_by]
    if unchecked:
        raise ContractError(f"system {system.name}: constraint group {unchecked[0]!r} names no check that re-verifies "
                            f"it (ConstraintSet.add(..., checked_by='<requirement of a static or record check>'))"
                            + (f"; {len(unchecked) - 1} more groups likewise" if len(unchecked) > 1 else ""))
    return cons


def unchecked_assumptions(constraints: ConstraintSet, checks) -> list[str]:
    """"group -> requirement" for each ``checked_by`` that no check in ``checks`` reports (a
    requirement matches a check whose ``requirement`` starts with it)."""
    reported = {c.requirement for c in checks}
    return [f"{g.name} -> {name}" for g in constraints.groups for name in g.checked_by
            if not any(r.startswith(name) for r in reported)]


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
    verdict: str = ""  # one of VERDICTS once the path has ended
    reason: str = ""  # why: the failed requirements, the shortfalls, the limit reached or the solver's status
    shortfalls: dict = field(default_factory=dict)  # "cannot be met": group -> (least shortfall, unit)
    shaping_seeds: list = field(default_factory=list)  # records that shaped the design: never certify it
    refined_case: Case | None = None  # the case of the last refined solve (System.refined_case), if any

    @property
    def solved(self) -> bool:
        """The solver reported a solution (or the design was given, not optimised)."""
        return self.solve is None or self.solve.success

    @property
    def passed(self) -> bool:
        """Solved and certified (a best compromise of "cannot be met" is not, whatever its records)."""
        if self.verdict:
            return self.verdict == CERTIFIED
        return self.solved and self.certification is not None and self.certification.passed

    @property
    def exit_code(self) -> int:
        """The exit code of the verdict (EXIT_CODES)."""
        return EXIT_CODES[self.verdict]


def codesign(system: System, case: Case, options: SolverOptions = SolverOptions(), initial: dict | None = None,
             fallback: bool = True) -> Design:
    """Solve the system's co-design problem for ``case`` (not yet certified); ``fallback``: a
    failed run is retried by the fallback solver straight away (no relaxed problem between)."""
    run = run_codesign(_Problem(system, case), options, initial=initial, fallback_exact=fallback,
                       objective_scale=system.objective_scale(case))
    return Design(system.name, case, dict(run.solve.values), run.solve, run.attempts, run.outputs)


def solve_to_verdict(system: System, case: Case, options: SolverOptions = SolverOptions(),
                     initial: dict | None = None, progress=None) -> Design:
    """Steps 2-4 of the path: the solve; on failure the relaxed problem ("cannot be met"), then the
    fallback solver ("failed" if it fails too).  A solved design has no verdict yet."""
    problem = _Problem(system, case)
    say = progress or (lambda line: None)
    design = codesign(system, case, options, initial, fallback=False)
    if design.solved:
        return refined(system, design, options, say)
    if design.solve.status in WALL_TIME_STATUSES:
        return _failed(design, f"stopped by the wall-time limit ({options.max_wall_time_s:g} s, --max-time)")
    relaxed, relaxed_note = False, "the relaxed problem was not asked (no requirement violated)"
    for attempt in range(2):
        if design.solve.violated and not relaxed:
            relaxed = True
            say(f"{design.solve.status} with {len(design.solve.violated)} requirement group(s) violated: "
                f"solving the relaxed problem for the least shortfall ...")
            relaxation = least_shortfall(problem, design.solve, options,
                                         system.relaxed_groups(case, [c.name for c in design.solve.violated]))
            short = unmet(relaxation) if relaxation is not None else {}
            if short:
                return _cannot_be_met(system, design, relaxation, short, options, progress)
            relaxed_note = ("the relaxed problem converged from neither start" if relaxation is None
                            else "the relaxed problem meets every requirement: the solve failed, not the requirements")
            if relaxation is not None:  # a point that meets every row: the fallback starts there
                initial = relaxation.values
        again = fallback_options(problem, options) if attempt == 0 else None
        if again is None:
            break
        say(f"{design.solve.status}: solving again with the fallback solver"
            + (" from the relaxed problem's optimum, which meets every requirement" if relaxed and initial else "") + " ...")
        retry = codesign(system, case, again, initial, fallback=False)
        retry.solve = after_retry(design.solve, retry.solve)
        retry.attempts = list(design.attempts) + list(retry.attempts)
        design = retry
        if design.solved:
            return refined(system, design, options, say)
        if design.solve.status in WALL_TIME_STATUSES:
            return _failed(design, f"stopped by the wall-time limit ({options.max_wall_time_s:g} s, --max-time)")
    violated = "; ".join(f"{c.name} by {-c.worst_margin:.4g}{' ' + c.unit if c.unit else ''}"
                         for c in design.solve.violated)
    return _failed(design, f"the solver ended {design.solve.status}" + (f" with {violated} violated" if violated else "")
                   + f"; {relaxed_note}")


def refined(system: System, design: Design, options: SolverOptions, say) -> Design:
    """A solved design re-solved warm on ``System.refined_case`` while the system names one, at
    most ``System.refinements`` times; a refined solve that fails leaves the design before it
    (its certification then names what the coarse samples missed).  Iterations and wall time are
    summed; ``design.case`` stays the case asked for."""
    asked = design.case
    for _ in range(system.refinements):
        finer = system.refined_case(design.case, design.values)
        if finer is None:
            break
        say("the optimum falls short between the model's samples: solving again on finer ones ...")
        again = codesign(system, finer, options, design.values, fallback=False)
        design.attempts = list(design.attempts) + ["refined samples"] + list(again.attempts)
        if not again.solved:
            break
        again.solve = after_retry(design.solve, again.solve)
        again.attempts = design.attempts
        design = again
    design.refined_case, design.case = design.case, asked
    return design


def _failed(design: Design, reason: str) -> Design:
    design.verdict, design.reason = FAILED, reason
    return design


def _cannot_be_met(system, design, relaxation, short: dict, options, progress) -> Design:
    """The verdict "cannot be met" with each shortfall; the system's compromise solved and
    certified when it names one (the caller certifies it: ``design.case`` is the compromise's)."""
    design.verdict = CANNOT_BE_MET
    design.shortfalls = {name: (value, relaxation.units[name]) for name, value in short.items()}
    design.reason = ("the least shortfall found by the relaxed problem (a local optimum): "
                     + "; ".join(f"{name} short by {value:.4g} {unit}" for name, (value, unit) in design.shortfalls.items()))
    design.values = dict(relaxation.values)
    design.attempts = list(design.attempts) + [f"relaxed problem: {relaxation.solve.status}, "
                                               f"{relaxation.solve.iterations} it"]
    compromise = system.compromise_case(design.case, dict(short))
    if compromise is not None:
        if progress is not None:
            progress("cannot be met: solving the best compromise (the unmet targets loosened by their shortfall) ...")
        best = codesign(system, compromise, options, initial=relaxation.values)
        if best.solved:
            best.verdict, best.reason, best.shortfalls = CANNOT_BE_MET, design.reason, design.shortfalls
            best.attempts = design.attempts + best.attempts
            return best
    return design


def unseen_seeds(case: Case, records: int | None, used: list[int]) -> list[int]:
    """``records`` seeds (default the duty's verify_records) from ``verify_seed`` on, skipping the
    design records and every record in ``used`` (records that shaped the design)."""
    duty = case.duty
    n = duty.verify_records if records is None else records
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"records = {n!r} must be a positive integer")
    duty.verify_seeds(n)  # refuses a verify range that overlaps the design records
    taken = set(used) | set(duty.design_seeds())
    seeds, seed = [], duty.verify_seed
    while len(seeds) < n:
        if seed not in taken:
            seeds.append(seed)
        seed += 1
    return seeds


def _record_checks(module_name: str, case: Case, values: dict, seed: int):
    """One record's checks, by module name so that Dask workers can import the system."""
    return load_system(module_name).record_checks(case, values, seed)


def _record_function(system: System, case: Case, values: dict):
    """``seed -> checks`` for the certification: by module name when ``system`` is its module's
    ``SYSTEM`` (a worker imports it), else the instance itself (a system made in a script or test)."""
    module = sys.modules.get(type(system).__module__)
    if getattr(module, "SYSTEM", None) is system:
        return partial(_record_checks, type(system).__module__, case, dict(values))
    return partial(system.record_checks, case, dict(values))


def certify_design(system: System, case: Case, values: dict, records: int | None = None, *,
                   target: float | None = None, workers: int = 1, scheduler: str | None = None,
                   progress=None, stop_early: bool = True, seeds: list[int] | None = None) -> Certification:
    """Certify ``values`` over ``records`` unseen records of the duty (default its verify_records;
    ``seeds`` names them instead): the static checks of the linear loops, then the nonlinear
    closed loop record by record, and the worst record's trace for the figure."""
    seeds = list(seeds) if seeds is not None else case.duty.verify_seeds(records)
    static = system.static_checks(case, values)
    check = _record_function(system, case, values)
    cert = certify(static, check, seeds, target=target, workers=workers, scheduler=scheduler, progress=progress,
                   stop_early=stop_early)
    if cert.worst_seed is not None:
        cert.worst_checks = system.record_checks(case, values, cert.worst_seed)
        cert.traces = {"worst record": system.record_trace(case, values, cert.worst_seed)}
    return cert


def not_certified_reason(cert: Certification) -> str:
    """The reason of the verdict "not certified": each failed static check and each requirement
    with the records that failed it and the worst record."""
    failed = [c.requirement for c in cert.static if not c.passed]
    failed += [f"{t.requirement} ({t.records - t.passed} of {t.records} records, worst {t.worst_seed})"
               for t in cert.tallies if t.passed < t.records]
    return "failed: " + "; ".join(failed) if failed else cert.summary()


def design_and_certify(system: System, case: Case, options: SolverOptions = SolverOptions(), *, records=None,
                       target: float | None = None, workers: int = 1, scheduler=None, retries: int = 2,
                       progress=None, initial: dict | None = None) -> Design:
    """The one path (the module docstring): a Design with its verdict, certified against the
    user's ``case``; ``Design.reserves`` keeps what the retries added, ``Design.shaping_seeds`` the
    records that shaped it (the design records and those whose failure led to a retry).
    ``initial`` ({name: SI value}) starts the first solve instead of ``System.initial_guess``
    (a warm start along a study's chain); the relaxed problem still tries the system's own too."""
    if not (isinstance(retries, int) and retries >= 0):
        raise ValueError(f"retries = {retries!r} must be a whole number, 0 or more")
    shaping = list(case.duty.design_seeds())
    try:
        groups = check_contract(system, case)
    except CannotBeMet as exc:  # shown before any solve, whatever the design
        return Design(system.name, case, {}, verdict=CANNOT_BE_MET, reason=f"shown before any solve: {exc}",
                      shaping_seeds=shaping)
    unseen_seeds(case, records, shaping)  # refuses a bad record count before any compute
    design_case, kept = case, None
    for attempt in range(retries + 1):
        design = solve_to_verdict(system, design_case, options, kept.values if kept else initial, progress)
        if design.refined_case is not None:  # the finer samples stay for the retries
            design_case = design.refined_case
        if kept is not None and design.verdict in (FAILED, CANNOT_BE_MET):
            kept.reason += f"; the retry with tighter reserves: {design.verdict} ({design.reason}), so the design " \
                           f"before it stands"
            return kept
        if design.verdict == FAILED or (design.verdict == CANNOT_BE_MET and design.case is design_case):
            design.shaping_seeds = shaping  # failed, or cannot be met with no compromise to certify
            return design
        compromise = design.verdict == CANNOT_BE_MET
        certify_case = design.case if compromise else case
        design.case = certify_case
        design.reserves = {k: getattr(design_case.requirements, k) - v for k, v in case.requirements.as_table().items()
                           if isinstance(v, (int, float)) and not isinstance(v, bool)
                           and getattr(design_case.requirements, k) != v}
        seeds = unseen_seeds(case, records, shaping)
        last = attempt == retries or compromise
        design.certification = certify_design(system, certify_case, design.values, target=target, workers=workers,
                                              scheduler=scheduler, progress=progress, stop_early=last, seeds=seeds)
        design.shaping_seeds = list(shaping)
        solved_groups = check_contract(system, certify_case) if compromise else groups  # a compromise's own rows
        missing = unchecked_assumptions(solved_groups, list(design.certification.static)
                                        + list(design.certification.worst_checks))
        if missing and design.certification.worst_checks:
            raise ContractError(f"system {system.name}: no check reports the requirement that re-verifies {missing[0]}"
                                + (f" ({len(missing) - 1} more)" if len(missing) > 1 else ""))
        if compromise:
            return design
        if design.certification.passed:
            design.verdict, design.reason = CERTIFIED, design.certification.summary()
            return design
        design.verdict, design.reason = NOT_CERTIFIED, not_certified_reason(design.certification)
        next_case = system.reserved_case(design_case, design.certification) if not last else None
        if next_case is None:
            return design
        shaping += design.certification.seeds  # these records shape the retry: it is certified on others
        design_case, kept = next_case, design
        if progress is not None:
            progress("not certified: solving again with reserves " + ", ".join(
                f"{k} {getattr(design_case.requirements, k):.4g}" for k in sorted(set(system.reserves.values()))
                if getattr(design_case.requirements, k) != getattr(case.requirements, k))
                + f"; it is certified on {len(seeds)} records not used so far")
    return design


def worst_verification(cert: Certification) -> Verification:
    """The static checks and the worst record's checks as one Verification (result.json)."""
    return Verification(list(cert.static) + sorted(cert.worst_checks, key=shortfall))


def result_data(system: System, design: Design, label: str = "co-designed optimum") -> dict:
    """The result file of a design: the shared sections plus its case, from which hyde verify
    rebuilds it, and the verdict with the seeds that shaped it and those that certified it."""
    cert = design.certification
    data = base_result(system.name, label, system.variables(design.case), design.values, design.solve,
                       worst_verification(cert) if cert else None, cert,
                       parameters=design.case.parameters.as_table(), requirements=design.case.requirements.as_table(),
                       duty=design.case.duty.as_table(), outputs=design.outputs, design_reserves=design.reserves)
    note = system.certification_note(design.case)
    if cert is not None and note:
        data["certification"]["covers"] = note
    if design.verdict:
        data["verdict"] = {"verdict": design.verdict, "reason": design.reason,
                           "shortfalls": {k: {"value": v, "unit": u} for k, (v, u) in design.shortfalls.items()},
                           "shaping_seeds": list(design.shaping_seeds),
                           "certification_seeds": list(cert.seeds) if cert else []}
    return data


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
