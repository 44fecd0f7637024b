"""optimize.slsqp: the elastic SLSQP behind SolverOptions(method="slsqp").

Small NLPs whose answers are known in closed form: the same optimum and multipliers as Ipopt,
an infeasible start that plain SLSQP cannot leave (its linearised rows incompatible), an
infeasible problem reported so, and the limits deciding the status.
"""
import casadi as ca
import numpy as np
import pytest

from optimize import slsqp
from design.contract.constraints import ConstraintSet
from optimize.solve import SolverOptions, solve
from design.contract.variables import Variable, VariableSet


def _disc_problem(upper_b=5.0, radius_sq=4.0):
    """min (a - 3)^2 + (b - 3)^2 on a^2 + b^2 <= radius_sq, b <= upper_b: the optimum is the disc's
    point towards (3, 3), a = b = sqrt(radius_sq / 2), with the multiplier 3 / a - 1 on the disc row."""
    variables = VariableSet([Variable("a", -5.0, 5.0, 1.0, "first", "-"),
                             Variable("b", -5.0, upper_b, 2.0, "second", "-")])
    x = variables.symbols()
    cons = ConstraintSet()
    cons.add("inside the disc", radius_sq - x["a"] ** 2 - x["b"] ** 2, 0.0, np.inf, "-", 1.0, ["disc"], "")
    cons.add("a above -4", x["a"], -4.0, np.inf, "-", 1.0, ["a"], "never binding")
    return variables, (x["a"] - 3) ** 2 + (x["b"] - 3) ** 2, cons


def test_the_disc_optimum_and_its_multiplier_match_ipopt():
    variables, objective, cons = _disc_problem()
    out = solve(variables, objective, cons, {"a": 0.1, "b": -0.2}, SolverOptions(method="slsqp", hard_limit_grace=None))
    ipopt = solve(variables, objective, cons, {"a": 0.1, "b": -0.2}, SolverOptions(method="ipopt", hard_limit_grace=None))
    a = np.sqrt(2.0)
    assert out.status == slsqp.CONVERGED and out.success
    assert out.values["a"] == pytest.approx(a, abs=1e-6) and out.values["b"] == pytest.approx(a, abs=1e-6)
    disc = next(c for c in out.constraints if c.name == "inside the disc")
    # d f* / d (the lower bound 0 of r^2 - a^2 - b^2): raising it shrinks the disc, by 3 / a - 1
    assert disc.binding and disc.multiplier == pytest.approx(3.0 / a - 1.0, rel=1e-4)
    assert disc.multiplier == pytest.approx(next(c for c in ipopt.constraints if c.name == "inside the disc").multiplier,
                                            rel=1e-4)


def test_a_bound_multiplier_is_the_objective_per_unit_of_the_bound():
    variables, objective, cons = _disc_problem(upper_b=1.0, radius_sq=16.0)  # b stops at 1, a = 3 inside the disc
    out = solve(variables, objective, cons, {"a": 0.0, "b": 0.0}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert out.success and out.at_bounds == ["b"]
    assert out.values["a"] == pytest.approx(3.0, abs=1e-6)
    assert out.bound_multipliers["b"] == pytest.approx(-4.0, rel=1e-4)  # d/db (b - 3)^2 at b = 1, raising the bound


def test_an_infeasible_start_is_left_by_the_elastic_row():
    """Started where two rows are violated and one has no gradient in a (a^2 >= 1 at a = 0).
    (Plain SLSQP from the SMSP default start stops at "Inequality constraints incompatible" in
    13 iterations: the reason for the elastic row; too large a problem for this test.)"""
    variables, objective, cons = _disc_problem(radius_sq=16.0)
    x = variables.symbols()
    cons.add("a away from zero", x["a"] ** 2, 1.0, np.inf, "-", 1.0, ["a"], "a^2 >= 1")
    out = solve(variables, objective, cons, {"a": 0.0, "b": -4.9}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert out.success and out.values["a"] == pytest.approx(np.sqrt(8.0), abs=1e-6)
    assert out.values["b"] == pytest.approx(np.sqrt(8.0), abs=1e-6)


def test_an_infeasible_problem_is_reported_infeasible_not_solved():
    variables = VariableSet([Variable("a", -1.0, 1.0, 1.0, "a", "-")])
    x = variables.symbols()
    cons = ConstraintSet()
    cons.add("a above 2", x["a"], 2.0, np.inf, "-", 1.0, ["a"], "beyond a's bound")
    out = solve(variables, x["a"] ** 2, cons, {"a": 0.0}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert out.status == slsqp.INFEASIBLE and not out.success
    assert out.values["a"] == pytest.approx(1.0)  # as close as the bound allows
    assert [c.name for c in out.violated] == ["a above 2"]


def test_the_iteration_limit_decides_and_says_so():
    variables = VariableSet([Variable("a", -5.0, 5.0, 1.0, "first", "-"), Variable("b", -5.0, 5.0, 1.0, "second", "-")])
    x = variables.symbols()
    cons = ConstraintSet()
    cons.add("inside the disc", 4.0 - x["a"] ** 2 - x["b"] ** 2, 0.0, np.inf, "-", 1.0, ["disc"], "")
    rosenbrock = (1 - x["a"]) ** 2 + 100 * (x["b"] - x["a"] ** 2) ** 2
    out = solve(variables, rosenbrock, cons, {"a": -1.2, "b": 1.0},
                SolverOptions(method="slsqp", max_iterations=3, hard_limit_grace=None))
    assert out.status == slsqp.ITERATION_LIMIT and not out.success and out.iterations == 3
    full = solve(variables, rosenbrock, cons, {"a": -1.2, "b": 1.0}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert full.success and full.values["a"] == pytest.approx(1.0, abs=1e-4)


def test_progress_lines_name_the_solver(capsys):
    variables, objective, cons = _disc_problem()
    solve(variables, objective, cons, {"a": 0.1, "b": -0.2},
          SolverOptions(method="slsqp", progress_every=1, hard_limit_grace=None), objective_scale=2.0)
    lines = [line for line in capsys.readouterr().out.splitlines() if "SLSQP iteration" in line]
    assert lines and lines[0].startswith("    SLSQP iteration 1: objective ")


def test_an_unknown_method_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="method = 'newton' is not allowed; choose one of: ipopt, slsqp"):
        SolverOptions(method="newton")


def test_only_rows_near_a_records_low_points_enter_the_subproblem():
    # margins along a block: low points at rows 2 and 7 (a plateau 7-8 counts at its last row, 8)
    g = np.array([5.0, 4.0, 1.0, 4.0, 5.0, 6.0, 3.0, 2.0, 2.0, 4.0, 0.5])
    lbg, ubg = np.zeros(len(g)), np.full(len(g), np.inf)
    keep = slsqp.near_low_points(g, lbg, ubg, [slice(0, 10)], width=1)
    assert np.flatnonzero(keep).tolist() == [1, 2, 3, 7, 8, 9, 10]  # row 10 is outside the block: always kept


def _moving_low_point_problem():
    """max a - (b - 2)^2 on rows 2 + cos(t_k - b) - a >= 0 over t_k in [0, 2 pi): the lowest row,
    at t = b + pi, holds a <= 1 whatever b, so the optimum is a = 1, b = 2.  Started at b = 0,
    the low point moves from t = pi to t = 2 + pi - 2 pi = 5.14: the rows carried at the start
    (near t = pi) alone would allow a = 2 + cos(pi - 2) = 1.58."""
    variables = VariableSet([Variable("a", -5.0, 5.0, 1.0, "level", "-"), Variable("b", -5.0, 5.0, 1.0, "phase", "-")])
    x = variables.symbols()
    t = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    cons = ConstraintSet()
    cons.add("margin along the record", 2.0 + ca.cos(ca.DM(t) - x["b"]) - x["a"], 0.0, np.inf, "-", 1.0,
             [f"t = {v:.3f}" for v in t], "", along_record=True)
    return variables, -(x["a"] - (x["b"] - 2.0) ** 2), cons


def test_a_low_point_that_moves_is_exchanged_in_and_every_row_holds():
    variables, objective, cons = _moving_low_point_problem()
    out = solve(variables, objective, cons, {"a": 0.0, "b": 0.0}, SolverOptions(method="slsqp", hard_limit_grace=None))
    assert out.success and not out.violated
    # on the 200-row grid the lowest row can sit half a step off t = b + pi: a up to 2 - cos(pi / 200)
    assert 1.0 - 1e-6 <= out.values["a"] <= 2.0 - np.cos(np.pi / 200) + 1e-6
    assert out.values["b"] == pytest.approx(2.0, abs=1e-2)
    stats = out.solver_stats[0]
    assert stats["exchanges"] >= 1 and stats["rows_in_subproblem"] < 200
    row = next(c for c in out.constraints if c.name == "margin along the record")
    # raising every row's bound by e lowers a by e: d f* / d bound summed over the (two) active rows is +1
    assert row.binding and row.multiplier_sum == pytest.approx(1.0, rel=1e-3)


def test_a_run_crawling_at_a_stationary_violation_stops_as_infeasible():
    """The SMSP frigate at sea state 5, time scale 0.5 cannot be met: SLSQP's violation sits at
    0.746 from iteration 30 while the merit creeps down by 1e-6 an iteration, and it ran to the
    400-iteration limit (32 s of the batch's slowest case).  It stops once STALL_ITERATIONS pass
    without progress, as infeasible, and says so; the one path then solves the relaxed problem."""
    from optimize.system_run import _Problem, load_system

    system = load_system("design.systems.smsp_system")
    case = system.case(duty=system.Duty(sea_state=5, ship="frigate", time_scale=0.5))
    variables, objective, constraints = _Problem(system, case).build()
    out = solve(variables, objective, constraints, system.initial_guess(case),
                SolverOptions(method="slsqp", hard_limit_grace=None), objective_scale=system.objective_scale(case))
    stats = out.solver_stats[0]
    assert out.status == slsqp.INFEASIBLE and not out.success
    assert out.iterations < 200, out.iterations  # 109 here; 400, the limit, before the stall stop
    assert stats["message"].startswith(f"no progress in {slsqp.STALL_ITERATIONS} iterations at a violation of 0.7")
