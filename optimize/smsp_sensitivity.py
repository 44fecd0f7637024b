"""Post-optimal sensitivities: how the optimum's objective moves with the problem's data.

d J* / d p by a forward difference of two optima: the base optimum and a re-solve, warm
started from it, with p moved by a small relative step.  For data that enter only through a
constraint bound (the tracking tolerance) the bound's Lagrange multiplier gives the same
derivative without a re-solve; the study reports both as a cross-check.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from design.systems.smsp import GRAVITY_M_S2, SMSPParams
from design.systems.smsp_design import SMSPRequirements


@dataclass(frozen=True)
class Perturbation:
    """Parameters
    ----------
    name : the problem datum, for tables
    unit : the display unit of the datum; the sensitivity is in objective unit per this unit
    relative_step : forward-difference step as a fraction of the base value
    """

    name: str
    unit: str
    relative_step: float

    def base_value(self, params: SMSPParams, req: SMSPRequirements) -> float:
        """The datum's value in the base problem, in ``unit``: the heaviest payload's weight [kN], the
        bulk modulus [MPa] or the heave tolerance [mm]."""
        if self.name == "payload":
            return max(req.payloads_kg) * GRAVITY_M_S2 / 1e3
        if self.name == "bulk modulus":
            return params.bulk_modulus_pa / 1e6
        if self.name == "heave tolerance":
            return req.heave_tolerance_m * 1e3
        raise ValueError(f"perturbation = {self.name!r} is not known; choose one of: {', '.join(p.name for p in PERTURBATIONS)}")

    def apply(self, params: SMSPParams, req: SMSPRequirements) -> tuple[SMSPParams, SMSPRequirements]:
        """The perturbed problem data (the step taken upward)."""
        k = 1.0 + self.relative_step
        if self.name == "payload":
            heavy = max(req.payloads_kg)
            return params, replace(req, payloads_kg=tuple(m * k if m == heavy else m for m in req.payloads_kg))
        if self.name == "bulk modulus":
            return params.with_values(bulk_modulus_pa=params.bulk_modulus_pa * k), req
        if self.name == "heave tolerance":
            return params, replace(req, heave_tolerance_m=req.heave_tolerance_m * k)
        raise ValueError(f"perturbation = {self.name!r} is not known; choose one of: {', '.join(p.name for p in PERTURBATIONS)}")

    def step(self, params: SMSPParams, req: SMSPRequirements) -> float:
        """The forward-difference step in ``unit``: base value times ``relative_step``."""
        return self.base_value(params, req) * self.relative_step


PERTURBATIONS = (
    Perturbation("payload", "kN", 0.05),
    Perturbation("bulk modulus", "MPa", 0.05),
    Perturbation("heave tolerance", "mm", 0.05),
)


def forward_difference(base_objective: float, perturbed_objective: float, step: float) -> float:
    """(J(p + h) - J(p)) / h, in objective unit per unit of the datum; ValueError for h = 0."""
    if step == 0.0:
        raise ValueError("step = 0 is not allowed; a forward difference needs a non-zero step")
    return (perturbed_objective - base_objective) / step
