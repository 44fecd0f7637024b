"""Pass/fail verdicts of a verification, shared by every system."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Check:
    """One requirement, measured: ``passed`` says whether ``measured`` meets ``limit``."""

    requirement: str
    measured: float
    limit: float
    unit: str
    passed: bool
    where: str = ""
    frequency_hz: float | None = None  # where in frequency a frequency-domain check is measured

    @classmethod
    def at_most(cls, requirement: str, measured, limit: float, unit: str = "", where: str = "", *, t=None,
                tolerance: float = 0.0) -> "Check":
        """``measured`` <= ``limit`` (1 + ``tolerance``); given samples, their largest, and with their
        times ``t`` [s] where it occurs."""
        value, where = _extreme(measured, max, where, t)
        return cls(requirement, value, limit, unit, bool(value <= limit * (1.0 + tolerance)), where)

    @classmethod
    def at_least(cls, requirement: str, measured, limit: float, unit: str = "", where: str = "", *, t=None,
                 tolerance: float = 0.0) -> "Check":
        """``measured`` >= ``limit`` (1 - ``tolerance``); given samples, their least (and where)."""
        value, where = _extreme(measured, min, where, t)
        return cls(requirement, value, limit, unit, bool(value >= limit - abs(limit) * tolerance), where)

    def line(self) -> str:
        """One line for the console and reports: PASS/FAIL, the measured value against the limit in
        ``unit``, and where (and at what frequency [Hz]) it was measured."""
        flag = "PASS" if self.passed else "FAIL"
        at = f"  at {self.where}" if self.where else ""
        if self.frequency_hz is not None:
            at += f" ({self.frequency_hz:.3g} Hz)" if self.where else f"  at {self.frequency_hz:.3g} Hz"
        return f"{flag}  {self.requirement}: {self.measured:.4g} {self.unit} (limit {self.limit:.4g} {self.unit}){at}"


def _extreme(measured, pick, where: str, t):
    """(the picked sample as a float, where): ``where`` or, with times ``t``, "t = ... s"."""
    samples = np.ravel(np.asarray(measured, dtype=float))
    index = int((np.argmax if pick is max else np.argmin)(samples))
    if t is not None:
        where = f"t = {float(np.ravel(t)[index]):.3f} s"
    return float(samples[index]), where


@dataclass
class Verification:
    """The checks of one verification, and the sampled responses behind them (``traces``, for figures)."""

    checks: list[Check]
    traces: dict = field(default_factory=dict)  # label -> the system's sampled response, for figures

    @property
    def passed(self) -> bool:
        """True when every check passes (so also when there are no checks)."""
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[Check]:
        """The checks that did not pass, in order."""
        return [c for c in self.checks if not c.passed]

    def as_dict(self) -> dict:
        """The verdict and every check as plain values, for result.json; the traces are left out."""
        return {"passed": self.passed, "checks": [asdict(c) for c in self.checks]}


def shortfall(check: Check) -> float:
    """How far ``check`` is from failing, in its unit: positive passes, negative fails.

    A check's sense (an upper or a lower limit) is read from the check itself: a passing check
    below its limit is an upper limit, and so on.
    """
    if check.measured == check.limit or not (math.isfinite(check.measured) and math.isfinite(check.limit)):
        return 0.0 if check.passed else -math.inf
    upper = (check.measured < check.limit) == check.passed
    return (check.limit - check.measured) if upper else (check.measured - check.limit)


def relative_shortfall(check: Check) -> float:
    """:func:`shortfall` relative to the limit (absolute where the limit is 0), so that checks of
    different units can be ranked: the record's worst check is the one with the least."""
    gap = shortfall(check)
    return gap / abs(check.limit) if math.isfinite(check.limit) and check.limit != 0.0 else gap
