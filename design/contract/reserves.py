"""The default margin retry of a contract system: tighten what the records failed, by a reserve."""
from __future__ import annotations

import math
from dataclasses import replace

from design.contract.checks import shortfall

RESERVE_FACTOR = 1.5
"""A retry asks the model for this many times the shortfall the failed records showed."""


def tightened_by_reserves(reserves: dict, design_case, certification):
    """``design_case`` with each requirement that failed (a static check, or the worst record's)
    tightened by RESERVE_FACTOR x its shortfall, for the requirements ``reserves`` maps to a
    Requirements field of the same unit; None when no failure maps to one."""
    cert = certification
    failed = [next((c for c in cert.worst_checks if c.requirement == t.requirement), None)
              for t in cert.tallies if t.passed < t.records]
    changes = {}
    for check in [c for c in cert.static if not c.passed] + failed:
        name = None if check is None else reserves.get(check.requirement)
        if name is None or name in changes or not math.isfinite(check.measured):
            continue
        gap = -shortfall(check) * RESERVE_FACTOR  # > 0: how far the worst record was beyond its limit
        upper = check.measured > check.limit  # a failing upper limit is above its limit
        value = getattr(design_case.requirements, name)
        changes[name] = value - gap if upper else value + gap
    if not changes:
        return None
    return replace(design_case, requirements=replace(design_case.requirements, **changes))
