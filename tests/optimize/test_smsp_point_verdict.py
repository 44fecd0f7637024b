"""optimize.smsp_point: an SMSP point whose solve ends infeasible gets the relaxed problem's verdict
(optimize.relaxed.shortfall_verdict) instead of "failed", and is not certified."""
from types import SimpleNamespace
from unittest import mock

from design.systems.smsp import SMSPParams, paper_style_gains
from optimize import smsp_point
from optimize.smsp import SMSPDuty, SMSPRequirements
from optimize.solve import ConstraintReport


def _infeasible_outcome(problem, options, initial=None):
    p = SMSPParams()
    short = ConstraintReport("load pressure above Ps fraction, mast 1", "Pa", -9e5, "t = 116.60 s", False, 0.0,
                             violated=True)
    solve = SimpleNamespace(status="Infeasible_Problem_Detected", success=False, iterations=262, wall_time_s=1.0,
                            objective=40.0, constraints=[short], at_bounds=[], values={"pump_power_w": 42e3},
                            bound_multipliers={}, violated=[short])
    return SimpleNamespace(solve=solve, params=p, gains=paper_style_gains(p), outputs={}, attempts=["stub"])


def _certification(*args, **kwargs):
    return SimpleNamespace(passed=False, static=[], worst_checks=[], traces={}, seeds=[1001], worst_seed=None,
                           every=SimpleNamespace(passed=0, lower_bound=0.0), tallies=[])


def _point(verdict):
    certified = []

    def certify(*args, **kwargs):
        certified.append(1)
        return _certification()

    with mock.patch.object(smsp_point, "optimize", _infeasible_outcome), \
            mock.patch.object(smsp_point, "shortfall_verdict", lambda *a, **k: verdict), \
            mock.patch.object(smsp_point, "certify_design", certify):
        row = smsp_point.codesign_point(SMSPParams(), SMSPRequirements(), SMSPDuty(), margin_retries=0)
    return row, certified


def test_a_shortfall_makes_the_point_cannot_be_met_with_the_requirement_and_value():
    row, certified = _point("cannot be met (...): load pressure above Ps fraction, mast 1 short by 8.5e+05 Pa")
    assert row["status"] == "infeasible requirements" and not row["solved"] and not certified
    assert row["reason"].startswith("cannot be met (...): load pressure above Ps fraction, mast 1 short by 8.5e+05 Pa")
    assert row["reason"].endswith("(the co-design solve: Infeasible_Problem_Detected)")


def test_without_a_shortfall_the_reason_blames_the_solve_not_the_requirements():
    row, certified = _point("")
    assert row["status"] == "Infeasible_Problem_Detected" and not row["verified"] and certified
    assert row["reason"].startswith("solver: Infeasible_Problem_Detected; violated: load pressure above Ps fraction")
    assert "; the relaxed problem meets every violated requirement: the solve failed, not the requirements" in row["reason"]


def test_a_relaxed_problem_that_does_not_converge_says_so():
    row, _ = _point(None)
    assert row["reason"].endswith("; the relaxed problem did not converge either")
