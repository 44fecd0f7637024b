"""Drawing a fitted parameter distribution per record, so that certification covers a rig's
calibrated uncertainty (issue 25, item 7).

A calibration (optimize/calibrate.py) gives each parameter an estimate and a 95 % interval, the
profile likelihood's, lopsided where the cost is not quadratic (the cabin's delay: 61 ms in 52 to
88 ms), and the parameters' correlation.  :class:`FittedDistribution` is that as a split normal
with a Gaussian copula: z ~ N(0, R) with R the correlation, and parameter i is
``median_i + z_i * sd_below_i`` for z_i < 0 and ``median_i + z_i * sd_above_i`` otherwise, so its
median is the estimate and its 2.5 % and 97.5 % quantiles are the interval's ends
(sd = half-width / 1.96 on each side).  Draws outside the parameters' physical ranges are drawn
again (the whole vector, so the correlation holds inside the range).

A record's draw depends on its seed alone (numpy's generator seeded by (seed, STREAM)), so a
certification gives the same verdict on any number of workers, and the stream is apart from the
one that draws the record's duty.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STREAM = 25
"""Second word of the draw's seed: the rig's draw is independent of the record's other draws."""
MAX_TRIES = 1000
"""Draws before a record whose ranges hold almost none of the distribution is refused."""


@dataclass(frozen=True)
class FittedDistribution:
    """The split-normal distribution of ``names``: medians, standard deviations below and above the
    median (each > 0), the correlation matrix of the copula (symmetric, unit diagonal, positive
    definite) and each parameter's physical range [low, high] the draws are kept in."""

    names: tuple
    median: tuple
    sd_below: tuple
    sd_above: tuple
    correlation: tuple  # rows
    low: tuple
    high: tuple

    def __post_init__(self):
        n = len(self.names)
        for field in ("median", "sd_below", "sd_above", "low", "high"):
            if len(getattr(self, field)) != n:
                raise ValueError(f"{field} has {len(getattr(self, field))} values for {n} parameters")
        for i, name in enumerate(self.names):
            for field in ("sd_below", "sd_above"):
                value = getattr(self, field)[i]
                if not (np.isfinite(value) and value > 0):
                    raise ValueError(f"{field} of {name} = {value!r} must be a number above 0")
            if not self.low[i] <= self.median[i] <= self.high[i]:
                raise ValueError(f"median of {name} = {self.median[i]!r} is outside its range {self.low[i]:g} to "
                                 f"{self.high[i]:g}")
        r = np.array(self.correlation, dtype=float)
        if r.shape != (n, n) or not np.allclose(r, r.T) or not np.allclose(np.diag(r), 1.0):
            raise ValueError(f"correlation must be a symmetric {n} x {n} matrix with a unit diagonal")
        smallest = float(np.linalg.eigvalsh(r).min())
        if smallest <= 1e-9:
            raise ValueError(f"the correlation of {', '.join(self.names)} is not positive definite (smallest "
                             f"eigenvalue {smallest:.3g}): no distribution has it")

    def draw(self, seed: int) -> dict:
        """{name: value} of record ``seed``: the same on every machine and worker."""
        rng = np.random.default_rng([int(seed), STREAM])
        chol = np.linalg.cholesky(np.array(self.correlation, dtype=float))
        median, below, above = (np.array(v, dtype=float) for v in (self.median, self.sd_below, self.sd_above))
        low, high = np.array(self.low, dtype=float), np.array(self.high, dtype=float)
        for _ in range(MAX_TRIES):
            z = chol @ rng.standard_normal(len(self.names))
            value = median + z * np.where(z < 0.0, below, above)
            if np.all((value >= low) & (value <= high)):
                return {name: float(v) for name, v in zip(self.names, value)}
        raise ValueError(f"seed {seed}: {MAX_TRIES} draws of {', '.join(self.names)} all fell outside their ranges")
