"""Starting points for a multi-start co-design, and the verdict over the starts.

One Ipopt run finds a local optimum.  A multi-start solves from several hardware guesses
(the paper's design first, then seeded draws across the hardware bounds), keeps the best
*verified* optimum and reports the spread, so a user sees whether the design space has
several basins.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from design.systems.smsp_design import SMSPProblem

# hardware drawn log-uniformly within these ranges; the rest follows from rules
DRAW_RANGES = {
    "bore_m": (0.055, 0.12),
    "supply_pressure_pa": (10e6, 21e6),
    "accumulator_volume_m3": (0.01, 0.114),
    "pump_power_w": (30e3, 150e3),
}


def starting_point(problem: SMSPProblem, start: int, seed: int = 0) -> dict[str, float]:
    """Start 0 is the problem's own guess (the paper's hardware); start k > 0 draws the bore,
    supply pressure, accumulator and pump log-uniformly (seeded by ``seed`` and ``k``) and sets
    the pre-charge to 0.7 Ps, the valve to the duty's need and the gains by the family rule."""
    if start < 0:
        raise ValueError(f"start = {start} is not allowed; allowed 0 or more")
    if start == 0:
        return problem.initial_guess()
    rng = np.random.default_rng([seed, start])
    draw = {k: float(math.exp(rng.uniform(math.log(lo), math.log(hi)))) for k, (lo, hi) in DRAW_RANGES.items()}
    draw["supply_pressure_pa"] = min(draw["supply_pressure_pa"], problem.requirements.max_supply_pressure_pa)
    draw["accumulator_volume_m3"] = min(draw["accumulator_volume_m3"], problem.requirements.max_accumulator_volume_m3)
    draw["accumulator_precharge_pa"] = 0.7 * draw["supply_pressure_pa"]
    return problem.initial_guess(params=problem.params.with_values(**draw))


@dataclass(frozen=True)
class MultiStartVerdict:
    """Verdict over the starts of a multi-start: the best verified start and the spread of the
    verified objectives."""

    best_index: int | None  # index of the best verified start (None: none verified)
    n_starts: int
    n_verified: int
    objective_min: float
    objective_max: float
    distinct_optima: int  # verified optima differing by more than the tolerance in objective

    def line(self, unit: str = "kW") -> str:
        """One-line summary for the console and reports; ``unit`` is the objective's."""
        if self.best_index is None:
            return f"multi-start: none of {self.n_starts} starts gave a verified optimum"
        return (f"multi-start: {self.n_verified} of {self.n_starts} starts verified; objective {self.objective_min:.4g} to "
                f"{self.objective_max:.4g} {unit} ({self.distinct_optima} distinct optima); best is start {self.best_index}")


def verdict(rows: list[dict], relative_tolerance: float = 2e-3) -> MultiStartVerdict:
    """Best verified start (lowest objective) and the spread over the verified starts."""
    ok = [(r["objective"], i) for i, r in enumerate(rows) if r.get("solved") and r.get("verified")]
    if not ok:
        return MultiStartVerdict(None, len(rows), 0, math.nan, math.nan, 0)
    values = sorted(v for v, _ in ok)
    distinct = 1
    for a, b in zip(values, values[1:]):
        if b - a > relative_tolerance * max(abs(a), 1e-12):
            distinct += 1
    best = min(ok)[1]
    return MultiStartVerdict(best, len(rows), len(ok), values[0], values[-1], distinct)
