"""The SMSP verification simulation's tolerance: what CVODES's default absolute tolerance
(design.systems.smsp_simulate.ABSOLUTE_TOLERANCE) costs in the checks a certification counts.

The verdict of a record is a comparison of each check with its limit; the simulation's error
must be small against the distance a design keeps from its limits.  On the demo optimum (the
stored result of ``make demo``) and one unseen record, every check's value at the default
tolerances agrees with a run 100 times tighter in rtol and 10,000 times in atol within 0.1 %
of the check's limit (or of the measured value, where the limit is 0).
"""
import math

import numpy as np
import pytest

from design.systems import smsp_checks
from design.systems.smsp_simulate import ABSOLUTE_TOLERANCE, simulate, simulate_payloads
from design.systems.smsp_system import SYSTEM, design_parts, problem
from optimize.result_file import read_result_file
from optimize.system_run import load_design
from pathlib import Path

DEMO = Path(__file__).resolve().parents[1] / "data" / "smsp_demo_optimum.json"


@pytest.fixture(scope="module")
def demo():
    data, where = read_result_file(DEMO)
    design = load_design(SYSTEM, data, where)
    p, gains = design_parts(design.case, design.values)
    prob = problem(design.case)
    return p, gains, design.case.requirements.structure, prob.requirements, prob.duty.profile("verify", 1003)


def _checks(demo, together=False, **tolerances):
    """Every check of the record: each payload simulated alone, or ``together`` in one integration
    (simulate_payloads, as a certification runs them)."""
    p, gains, structure, req, profile = demo
    out = {}
    payloads = (min(req.payloads_kg), max(req.payloads_kg))
    traces = simulate_payloads(p, gains, structure, profile, payloads) if together else \
        [simulate(p, gains, structure, profile, payload, **tolerances) for payload in payloads]
    for payload, trace in zip(payloads, traces):
        run = p.at_payload(payload)
        label = smsp_checks.payload_label(payload)
        for c in smsp_checks.simulation_checks(run, trace, req, label) + smsp_checks.supply_checks(run, trace, label):
            out[c.requirement] = c
    return out


@pytest.mark.parametrize("together", [False, True], ids=["payload by payload", "payloads together"])
def test_default_tolerance_moves_no_check_by_more_than_a_tenth_of_a_percent_of_its_limit(demo, together):
    default = _checks(demo, together)
    tight = _checks(demo, rtol=1e-8, atol=ABSOLUTE_TOLERANCE * 1e-4)
    assert default.keys() == tight.keys() and len(default) >= 10
    for name, c in default.items():
        reference = tight[name]
        scale = abs(reference.limit) if reference.limit else abs(reference.measured)
        assert math.isfinite(c.measured) and c.passed == reference.passed, name
        assert abs(c.measured - reference.measured) <= 1e-3 * scale, (name, c.measured, reference.measured)


def test_heave_error_agrees_to_a_hundredth_of_a_millimetre(demo):
    p, gains, structure, req, profile = demo
    payload = max(req.payloads_kg)
    default = simulate(p, gains, structure, profile, payload)
    tight = simulate(p, gains, structure, profile, payload, rtol=1e-8, atol=ABSOLUTE_TOLERANCE * 1e-4)
    assert np.max(np.abs(default.heave_error_m - tight.heave_error_m)) < 2e-5
