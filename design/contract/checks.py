"""Pass/fail verdicts of a verification, shared by every system."""
from __future__ import annotations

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
