"""optimize.smsp_point: an SMSP point whose solve ends infeasible gets the relaxed problem's verdict
(optimize.relaxed.shortfall_verdict) instead of "failed", and is not certified.  The relaxed
problem is asked before the fallback solver, which runs only when it finds no shortfall."""
from types import SimpleNamespace
from unittest import mock

from design.systems.smsp import SMSPParams, paper_style_gains
from optimize import smsp_point
from optimize.smsp import CodesignOutcome, SMSPDuty, SMSPRequirements
from optimize.solve import ConstraintReport, SolveOutcome


def _infeasible_outcome(problem, options, initial=None, fallback_exact=True):
    p = SMSPParams()
    short = ConstraintReport("load pressure above Ps fraction, mast 1", "Pa", -9e5, "t = 116.60 s", False, 0.0,
                             violated=True)
    status = "SLSQP_Failed (line search)" if options.method in (None, "slsqp") else "Infeasible_Problem_Detected"
    solve = SolveOutcome(status, False, 262, 1.0, {"pump_power_w": 42e3}, 40.0, [short])
    return CodesignOutcome(problem, solve, p, paper_style_gains(p), {}, [f"{options.method or 'SLSQP'}: {status}"])


def _certification(*args, **kwargs):
    return SimpleNamespace(passed=False, static=[], worst_checks=[], traces={}, seeds=[1001], worst_seed=None,
                           every=SimpleNamespace(passed=0, lower_bound=0.0), tallies=[])


def _point(verdict, margin_retries=0):
    certified, solvers, asked = [], [], []

    def certify(*args, **kwargs):
        certified.append(kwargs["stop_early"])
        return _certification()

    def solve(problem, options, initial=None, fallback_exact=True):
        assert not fallback_exact  # the point runs the fallback itself, after the relaxed problem
        solvers.append(options.method)
        return _infeasible_outcome(problem, options, initial)

    def relaxed(problem, failed, options):
        asked.append(failed.status)
        return verdict

    with mock.patch.object(smsp_point, "optimize", solve), \
            mock.patch.object(smsp_point, "shortfall_verdict", relaxed), \
            mock.patch.object(smsp_point, "certify_design", certify):
        row = smsp_point.codesign_point(SMSPParams(), SMSPRequirements(), SMSPDuty(), margin_retries=margin_retries)
    return row, SimpleNamespace(certified=certified, solvers=solvers, asked=asked)


def test_a_shortfall_makes_the_point_cannot_be_met_with_the_requirement_and_value():
    row, calls = _point("cannot be met (...): load pressure above Ps fraction, mast 1 short by 8.5e+05 Pa")
    assert row["status"] == "infeasible requirements" and not row["solved"] and not calls.certified
    assert row["reason"].startswith("cannot be met (...): load pressure above Ps fraction, mast 1 short by 8.5e+05 Pa")
    assert row["reason"].endswith("(the co-design solve: SLSQP_Failed (line search))")


def test_a_shortfall_found_after_slsqp_spares_the_fallback_solver():
    row, calls = _point("cannot be met (...): pitch phase margin (|T| <= 1.000) short by 0.01013 -")
    assert calls.solvers == [None] and calls.asked == ["SLSQP_Failed (line search)"]
    assert row["attempts"].endswith("; then the relaxed problem")


def test_without_a_shortfall_the_reason_blames_the_solve_not_the_requirements():
    row, calls = _point("")
    assert row["status"] == "Infeasible_Problem_Detected" and not row["verified"] and calls.certified
    assert calls.solvers == [None, "ipopt"] and calls.asked == ["SLSQP_Failed (line search)"]  # asked once, before
    assert row["iterations"] == 2 * 262 and row["attempts"] == "SLSQP: SLSQP_Failed (line search); ipopt: Infeasible_Problem_Detected"
    assert row["reason"].startswith("solver: Infeasible_Problem_Detected; violated: load pressure above Ps fraction")
    assert "; the relaxed problem meets every violated requirement: the solve failed, not the requirements" in row["reason"]


def test_a_relaxed_problem_that_does_not_converge_says_so():
    row, _ = _point(None)
    assert row["reason"].endswith("; the relaxed problem did not converge either")


def test_an_unsolved_design_is_certified_only_until_it_cannot_pass():
    # margin retries re-solve a solved design only, so an unsolved one stops at its first failed record
    row, calls = _point(None, margin_retries=2)
    assert not row["solved"] and calls.certified == [True]
