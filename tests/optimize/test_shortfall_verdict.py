"""optimize.relaxed.shortfall_verdict: after a solve that ended infeasible, the relaxed problem
says whether the requirements cannot be met (the SMSP batch's "cannot be met" beyond the
geometric travel bound) or the solve failed."""
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from optimize.relaxed import shortfall_verdict
from optimize.solve import ConstraintReport, SolveOutcome, SolverOptions, solve
from design.contract.variables import Variable, VariableSet


class _Problem:
    """min a^2 over a in [0, upper] with a >= 2 and a <= 4: a co-design problem in miniature."""

    solver_method = "slsqp"

    def __init__(self, upper):
        self.upper = upper

    def build(self):
        variables = VariableSet([Variable("a", 0.0, self.upper, 1.0, "a", "m")])
        x = variables.symbols()
        cons = ConstraintSet()
        cons.add("a above 2 m", x["a"], 2.0, np.inf, "m", 1.0, ["a"], "")
        cons.add("a below 4 m", x["a"], -np.inf, 4.0, "m", 1.0, ["a"], "")
        return variables, x["a"] ** 2, cons

    def initial_guess(self):
        return {"a": 0.5}


def _failed(problem, **options):
    variables, objective, cons = problem.build()
    out = solve(variables, objective, cons, problem.initial_guess(), SolverOptions(hard_limit_grace=None, **options))
    assert not out.success and out.violated
    return out


def test_a_requirement_beyond_the_bounds_is_reported_with_its_shortfall():
    problem = _Problem(upper=1.5)  # a <= 1.5 m: "a above 2 m" falls 0.5 m short whatever the design
    verdict = shortfall_verdict(problem, _failed(problem, method="slsqp"), SolverOptions(hard_limit_grace=None))
    assert verdict.startswith("cannot be met (the least shortfall found by the relaxed problem, a local optimum): ")
    assert verdict.endswith("a above 2 m short by 0.5 m")


def test_a_solve_stopped_short_is_not_called_infeasible():
    problem = _Problem(upper=5.0)  # feasible (a = 2 m): a solve that stopped at a = 0.5 m failed, not the rows
    stopped = SolveOutcome("Maximum_Iterations_Exceeded", False, 1, 0.0, {"a": 0.5}, 0.25,
                           [ConstraintReport("a above 2 m", "m", -1.5, "a", False, 0.0, violated=True)])
    assert shortfall_verdict(problem, stopped, SolverOptions(hard_limit_grace=None)) == ""


def test_nothing_violated_gives_no_verdict():
    problem = _Problem(upper=5.0)
    variables, objective, cons = problem.build()
    solved = solve(variables, objective, cons, {"a": 3.0}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert solved.success and solved.values["a"] == pytest.approx(2.0, abs=1e-6)
    assert shortfall_verdict(problem, solved) is None


def test_a_relaxed_problem_that_fails_from_the_failed_point_is_started_again_from_the_problems_start():
    problem = _Problem(upper=1.5)
    broken = SolveOutcome("Invalid_Number_Detected", False, 3, 0.0, {"a": float("nan")}, float("nan"),
                          [ConstraintReport("a above 2 m", "m", -1.5, "a", False, 0.0, violated=True)])
    verdict = shortfall_verdict(problem, broken, SolverOptions(hard_limit_grace=None))
    assert verdict.endswith("a above 2 m short by 0.5 m")


class _TwoWays:
    """a^2 >= 9 m^2 with a in [-2.5, 1.5] m: short whichever way, less on the negative side."""

    solver_method = "slsqp"

    def build(self):
        variables = VariableSet([Variable("a", -2.5, 1.5, 1.0, "a", "m")])
        x = variables.symbols()
        cons = ConstraintSet()
        cons.add("a squared above 9 m2", x["a"] ** 2, 9.0, np.inf, "m2", 1.0, ["a"], "")
        return variables, x["a"] ** 2, cons

    def initial_guess(self):
        return {"a": -1.0}


def test_the_lesser_shortfall_of_the_two_starts_is_the_verdict():
    # from the failed point (a = 1 m) the relaxed problem ends at a = 1.5 m, 6.75 m2 short; from the
    # problem's start at a = -2.5 m, 2.75 m2 short
    stopped = SolveOutcome("SLSQP_Failed", False, 5, 0.0, {"a": 1.0}, 1.0,
                           [ConstraintReport("a squared above 9 m2", "m2", -8.0, "a", False, 0.0, violated=True)])
    verdict = shortfall_verdict(_TwoWays(), stopped, SolverOptions(hard_limit_grace=None))
    assert verdict.endswith("a squared above 9 m2 short by 2.75 m2")
