"""The smallest contract system: one gain, a floor on it, and records that scatter its effect."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from design.contract.checks import Check
from design.contract.constraints import ConstraintSet
from design.contract.system import DIMENSIONLESS, Declared, DutyRecords, Model, Objective, Sweep, System, Trace, quantity
from design.contract.variables import Variable


@dataclass(frozen=True)
class ToyParameters(Declared):
    scatter: float = quantity(0.05, DIMENSIONLESS, 0.0, 1.0, "relative scatter of the gain's effect between records")


@dataclass(frozen=True)
class ToyRequirements(Declared):
    min_effect: float = quantity(1.0, "N", 0.0, 100.0, "least effect on every record")


@dataclass(frozen=True)
class ToyDuty(DutyRecords):
    design_records: int = quantity(2, DIMENSIONLESS, 1, 100, "records the optimiser designs on", kind=int)


class ToySystem(System):
    """A gain whose effect on record ``seed`` is gain x (1 + scatter x N(0, 1))."""

    name = "toy"
    description = "the smallest contract system"
    Parameters, Requirements, Duty = ToyParameters, ToyRequirements, ToyDuty
    objective = Objective("gain squared", "N^2", "N^2")
    sweep = Sweep("min_effect", (1.0, 2.0), (1.0,))
    reserves = {"effect": "min_effect"}

    def variables(self, case):
        return [Variable("gain_n", 0.0, 100.0, 1.0, "gain", "N", 1.0)]

    def model(self, case, x):
        cons = ConstraintSet()
        cons.add("effect", x["gain_n"], lower=case.requirements.min_effect, unit="N", checked_by="effect")
        return Model(x["gain_n"] ** 2, cons, {"gain_n": x["gain_n"]})

    def initial_guess(self, case):
        return {"gain_n": 5.0}

    def effect(self, case, design, seed):
        return design["gain_n"] * (1.0 + case.parameters.scatter * np.random.default_rng(seed).standard_normal())

    def static_checks(self, case, design):
        return [Check("gain positive", design["gain_n"], 0.0, "N", design["gain_n"] > 0.0)]

    def record_checks(self, case, design, seed):
        value = self.effect(case, design, seed)
        return [Check("effect", value, case.requirements.min_effect, "N", value >= case.requirements.min_effect)]

    def record_trace(self, case, design, seed):
        t = np.linspace(0.0, 1.0, 11)
        return Trace(t, [("effect [N]", [("effect", np.full_like(t, self.effect(case, design, seed)))],
                          [("least", case.requirements.min_effect)])])


SYSTEM = ToySystem()
