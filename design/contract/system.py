"""The contract between a system and hyde's shared machinery, written once.

A system is one module holding a :class:`System` subclass and an instance of it named
``SYSTEM``.  The module declares

* three input tables, dataclasses deriving from :class:`Declared` whose fields are made with
  :func:`quantity` (the unit, the allowed range and the meaning, written once; the TOML schema,
  the command-line options, the result-file checks and every error message are derived from
  them): ``Parameters`` (fixed hardware and physics), ``Requirements`` (what the design must
  achieve) and ``Duty`` (the seeded records it must achieve it on, a :class:`DutyRecords`);
* its decision variables, :meth:`System.variables`;
* its model, :meth:`System.model`: CasADi expressions of the decision variables giving the
  objective, the constraints and named outputs;
* its linear loops, :meth:`System.static_checks` (stability, bandwidth, stiffness: no record);
* its nonlinear closed loop on one record, :meth:`System.record_checks` and
  :meth:`System.record_trace`.

Everything else is shared: the solve and the certification over unseen records
(:mod:`optimize.system_run`), the result file, ``hyde optimize NAME`` and ``hyde verify``
(:mod:`studies.system_app`), ``hyde study NAME`` with its front and figures
(:mod:`studies.system_study`).  docs/writing_a_system.md walks through a system.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from design.contract.schema import DIMENSIONLESS, ConfigError, Field, check_value, validate

SPEC = "hyde.spec"  # the dataclass-field metadata key that holds a quantity's Field


def quantity(default, unit: str, low=None, high=None, description: str = "", *, kind=float, choices=None):
    """A dataclass field with its unit, inclusive range [low, high] and one-line meaning.  A
    dimensionless number says so with the unit ``DIMENSIONLESS`` ("1"); text fields take ""."""
    if low is not None and high is not None and not low <= high:
        raise ValueError(f"quantity({default!r}, {unit!r}, low={low!r}, high={high!r}, {description!r}): the range "
                         f"is empty; low must be <= high")
    return field(default=default, metadata={SPEC: Field("", unit, kind, low, high, choices, description)})


class Declared:
    """Mixin of a frozen dataclass whose fields are :func:`quantity` s: each value is checked on
    construction, and an error names the table, the field, the value and the allowed range."""

    def __post_init__(self):
        for name, spec in self.fields().items():
            converted, problem = check_value(getattr(self, name), spec)
            if problem:
                raise ValueError(f"{type(self).__name__}.{name} = {getattr(self, name)!r} {problem}")
            object.__setattr__(self, name, converted)

    @classmethod
    def fields(cls) -> dict[str, Field]:
        """{name: Field} of every declared field, in declaration order."""
        return {f.name: dataclasses.replace(f.metadata[SPEC], name=f.name)
                for f in dataclasses.fields(cls) if SPEC in f.metadata}

    @classmethod
    def from_table(cls, table, section: str, where: str, *, complete: bool = False):
        """An instance from a TOML or JSON table, every problem listed at once (ConfigError);
        ``complete`` (result files) makes a missing field an error instead of its default."""
        checked = validate({section: table}, {section: cls.fields()}, source=where).get(section, {})
        missing = [name for name in cls.fields() if name not in checked]
        if complete and missing:
            raise ConfigError(f"{where}: [{section}] lacks {', '.join(missing)}: a result file must state every "
                              f"field it was designed with")
        try:
            return cls(**checked)
        except ValueError as exc:
            raise ConfigError(f"{where}: [{section}] {exc}") from None

    def as_table(self) -> dict:
        """{name: value} of every declared field, for result files."""
        return {name: getattr(self, name) for name in self.fields()}


@dataclass(frozen=True)
class DutyRecords(Declared):
    """The seeds of a duty's records: the optimiser designs on ``design_records`` records from
    ``design_seed``; certification uses ``verify_records`` other records from ``verify_seed``."""

    design_seed: int = quantity(1, DIMENSIONLESS, 0, 10**9, "first record the optimiser designs on", kind=int)
    design_records: int = quantity(4, DIMENSIONLESS, 1, 1000, "records the optimiser designs on", kind=int)
    verify_seed: int = quantity(1001, DIMENSIONLESS, 0, 10**9, "first unseen record of the certification", kind=int)
    verify_records: int = quantity(50, DIMENSIONLESS, 1, 100000, "unseen records the design is certified on", kind=int)

    def design_seeds(self) -> list[int]:
        """Seeds of the records the optimiser sees."""
        return list(range(self.design_seed, self.design_seed + self.design_records))

    def verify_seeds(self, records: int | None = None) -> list[int]:
        """Seeds of ``records`` (default ``verify_records``) unseen records; refused if they overlap
        the design records, which would not be unseen."""
        n = self.verify_records if records is None else records
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"records = {n!r} must be a positive integer")
        seeds = list(range(self.verify_seed, self.verify_seed + n))
        overlap = sorted(set(seeds) & set(self.design_seeds()))
        if overlap:
            raise ValueError(f"verify_seed = {self.verify_seed} with {n} records reuses design records "
                             f"{overlap[0]}..{overlap[-1]}; allowed: verify_seed >= "
                             f"{self.design_seed + self.design_records} or below {self.design_seed - n + 1}")
        return seeds


@dataclass(frozen=True)
class Case:
    """One problem of a system: its parameters, requirements and duty."""

    parameters: Declared
    requirements: Declared
    duty: DutyRecords


class CannotBeMet(ValueError):
    """Raised by a system's ``variables`` or ``model`` when its requirements are shown impossible
    before any solve, whatever the design (the SMSP's sea-state record moving a mast beyond its
    travel); the one path turns it into the verdict "cannot be met", the message its reason."""


@dataclass
class Model:
    """What :meth:`System.model` returns: CasADi expressions of the decision variables."""

    objective: object  # ca.MX [the objective's SI unit, System.objective]
    constraints: object  # design.contract.constraints.ConstraintSet
    outputs: dict = field(default_factory=dict)  # name -> ca.MX, evaluated at the optimum


@dataclass(frozen=True)
class Objective:
    """The quantity minimised: its name, SI unit, and the engineering unit reports show it in."""

    name: str
    unit: str
    display_unit: str
    display_factor: float = 1.0


@dataclass(frozen=True)
class Sweep:
    """The front ``hyde study NAME`` draws: the objective against one requirement, swept."""

    requirement: str
    values: tuple
    quick_values: tuple


@dataclass
class Trace:
    """A record's time series for the figure: ``t`` [s] and ``panels``, one axis each, every panel
    a tuple (axis label with its unit in brackets, [(line label, samples), ...],
    [(limit label, value), ...]), samples in the unit of the label."""

    t: object
    panels: list


class System:
    """The base of every system; see the module docstring for what a system declares."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Parameters: ClassVar[type] = Declared
    Requirements: ClassVar[type] = Declared
    Duty: ClassVar[type] = DutyRecords
    objective: ClassVar[Objective] = Objective("objective", "", "")
    sweep: ClassVar[Sweep | None] = None
    reserves: ClassVar[dict] = {}  # a record check's requirement -> the Requirements field (same unit) a retry tightens
    solver_method: ClassVar[str] = "ipopt"  # "slsqp" suits few variables against many rows (the SMSP)

    def case(self, parameters=None, requirements=None, duty=None) -> Case:
        """A Case with the defaults of whatever is not given."""
        return Case(parameters or self.Parameters(), requirements or self.Requirements(), duty or self.Duty())

    def case_from_tables(self, tables: dict, where: str, *, complete: bool = False) -> Case:
        """A Case from {"parameters": ..., "requirements": ..., "duty": ...} tables (TOML or JSON)."""
        problems, parts = [], {}
        for section, cls in (("parameters", self.Parameters), ("requirements", self.Requirements),
                             ("duty", self.Duty)):
            try:
                parts[section] = cls.from_table(tables.get(section, {}), section, where, complete=complete)
            except ConfigError as exc:
                problems.extend(exc.problems)
        unknown = sorted(set(tables) - {"parameters", "requirements", "duty"})
        if unknown:
            problems.append(f"{where}: unknown section [{unknown[0]}]; allowed: [parameters], [requirements], [duty]")
        if problems:
            raise ConfigError(problems)
        return Case(**parts)

    def variables(self, case: Case) -> list:
        """The decision variables (design.contract.variables.Variable), SI units, bounds and scales."""
        raise NotImplementedError

    def model(self, case: Case, x: dict) -> Model:
        """Objective, constraints and outputs as CasADi expressions of ``x`` (name -> MX, SI)."""
        raise NotImplementedError

    def initial_guess(self, case: Case) -> dict:
        """A starting point {name: SI value}; feasible and physically sized where it can be."""
        raise NotImplementedError

    def static_checks(self, case: Case, design: dict) -> list:
        """Checks (design.contract.checks.Check) of the design that need no record: its linear loops."""
        raise NotImplementedError

    def record_checks(self, case: Case, design: dict, seed: int) -> list:
        """Checks of the nonlinear closed loop on the duty's record ``seed``."""
        raise NotImplementedError

    def record_trace(self, case: Case, design: dict, seed: int) -> Trace:
        """The time series of the nonlinear closed loop on record ``seed``, for the figure."""
        raise NotImplementedError

    def design_lines(self, case: Case, design: dict) -> list[str]:
        """Lines describing a design for the console; by default each variable in its display unit."""
        return [f"{v.description}: {design[v.name] * v.display_factor:.4g} {v.display_unit}"
                for v in self.variables(case)]

    # --- hooks of the one path (optimize.system_run.design_and_certify); each has a default ---

    def relaxed_groups(self, case: Case, violated: list[str]) -> dict:
        """{constraint group: weight} the relaxed problem gives a slack after a failed solve, from
        the names of the groups that solve left violated; every other group stays hard.  The
        default relaxes exactly the violated groups, weighted alike; a system may put its
        requirements first (a larger weight is given up last)."""
        return {name: 1.0 for name in violated}

    refinements: ClassVar[int] = 2  # at most this many refined re-solves after a solve (refined_case)

    def objective_scale(self, case: Case) -> float:
        """What the solver divides the objective by, so that it sees an objective of order one
        (the model's objective, its multipliers and every report stay in the objective's unit);
        1 by default."""
        return 1.0

    def refined_case(self, case: Case, design: dict) -> Case | None:
        """After a successful solve: a case whose model samples the design's requirements more
        finely where the optimum falls short between the samples (e.g. a frequency grid refined
        where the exact margin dips), to be solved again warm from ``design``; None (the
        default) when the samples suffice."""
        return None

    def certification_note(self, case: Case) -> str | None:
        """What "certified" covers beyond the duty's records, in one line (e.g. a calibrated rig's
        fitted uncertainty, which the records draw from): printed under the certification and
        stored in result.json's certification as ``covers``; None (the default) says nothing more."""
        return None

    def compromise_case(self, case: Case, shortfalls: dict) -> Case | None:
        """After "cannot be met": the case of the best compromise to solve and certify instead
        ({group: least shortfall in its unit}), e.g. each unmet target loosened by its
        shortfall; None (the default) reports the shortfalls and certifies nothing."""
        return None

    def reserved_case(self, design_case: Case, certification) -> Case | None:
        """The case a margin retry solves after ``certification`` failed: by default each failed
        requirement that ``reserves`` maps to a Requirements field is tightened by
        RESERVE_FACTOR x the worst record's shortfall; None when no failure has a reserve."""
        from design.contract.reserves import tightened_by_reserves

        return tightened_by_reserves(self.reserves, design_case, certification)
