"""The solver never hangs: an Ipopt call that stays inside one evaluation (as a MUMPS
factorisation in the restoration phase did on the SMSP problem) is killed at the hard limit and
reported, and a normal solve in the child process gives what it gives in this process."""
from __future__ import annotations

import os
import time
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from optimize.hard_limit import ChildFailed, call_with_hard_limit, can_fork
from optimize.solve import KILLED_STATUS, SolverOptions, solve
from design.contract.variables import Variable, VariableSet

pytestmark = pytest.mark.skipif(not can_fork(), reason="the hard limit needs os.fork (POSIX)")


class SlowSquare(ca.Callback):
    """x**2 that sleeps in every evaluation inside the solver's process: one evaluation longer
    than the solver's own wall-time limit, so Ipopt never reaches its check between iterations.
    (In this, the parent, process it is fast, as the model evaluation at the start is in the
    real case, where the time goes into a factorisation.)"""

    def __init__(self, sleep_s: float):
        ca.Callback.__init__(self)
        self.sleep_s = sleep_s
        self.parent_pid = os.getpid()
        self.construct("slow_square", {"enable_fd": True})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def eval(self, arg):
        if os.getpid() != self.parent_pid:
            time.sleep(self.sleep_s)
        return [arg[0] ** 2]


def one_variable_nlp(objective_of_x):
    variables = VariableSet([Variable("stroke_m", -2.0, 2.0, 1.0, "a stroke")])
    x = variables.symbols()["stroke_m"]
    cons = ConstraintSet()
    cons.add("stroke reserve", 2.0 - x, 0.0, np.inf, "m", 1.0, ["end stop"])
    return variables, objective_of_x(x), cons


def test_a_solve_stuck_inside_one_evaluation_is_killed_at_the_hard_limit():
    slow = SlowSquare(sleep_s=60.0)
    variables, objective, cons = one_variable_nlp(lambda x: slow(x - 0.5))
    options = SolverOptions(max_iterations=50, max_wall_time_s=0.5, hard_limit_grace=0.0, hard_limit_extra_s=2.0)
    start = time.perf_counter()
    outcome = solve(variables, objective, cons, {"stroke_m": 1.5}, options)
    took = time.perf_counter() - start
    assert outcome.status == KILLED_STATUS
    assert not outcome.success
    assert took < 2.5 + 5.0, f"the hard limit is 2.5 s, the call took {took:.1f} s"
    # the start is reported, evaluated, so a study records a failed point rather than nothing
    assert outcome.values["stroke_m"] == pytest.approx(1.5)
    assert outcome.constraints[0].worst_margin == pytest.approx(0.5)


def test_the_child_solve_matches_the_in_process_solve():
    variables, objective, cons = one_variable_nlp(lambda x: (x - 0.5) ** 2 + 0.1 * x ** 4)
    child = solve(variables, objective, cons, {"stroke_m": 1.5}, SolverOptions(max_wall_time_s=20.0))
    here = solve(variables, objective, cons, {"stroke_m": 1.5}, SolverOptions(max_wall_time_s=20.0, hard_limit_grace=None))
    assert child.status == here.status == "Solve_Succeeded"
    assert child.values["stroke_m"] == here.values["stroke_m"]
    assert child.objective == here.objective
    assert child.iterations == here.iterations > 0
    # Ipopt's statistics come back from the child (the benchmarks count evaluations from them)
    assert child.solver_stats[0]["n_call_nlp_f"] == here.solver_stats[0]["n_call_nlp_f"] > 0


def test_an_exception_in_the_child_is_raised_with_its_traceback():
    def broken():
        raise KeyError("missing_field")

    with pytest.raises(ChildFailed, match="missing_field"):
        call_with_hard_limit(broken, 10.0)


def test_a_child_that_dies_is_reported_not_waited_for():
    with pytest.raises(ChildFailed, match="died without an answer"):
        call_with_hard_limit(lambda: os._exit(3), 10.0)


def test_the_hard_limit_must_be_positive():
    with pytest.raises(ValueError, match="limit_s = 0"):
        call_with_hard_limit(lambda: 1, 0)


def test_options_name_the_hard_limit():
    options = SolverOptions(max_wall_time_s=120.0)
    assert options.hard_limit_s() == pytest.approx(160.0)
    assert replace(options, hard_limit_grace=None).hard_limit_s() is None
