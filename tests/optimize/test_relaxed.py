"""optimize/relaxed.py: the least shortfall of requirements that cannot all be met."""
import casadi as ca
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from optimize.relaxed import relax
from optimize.solve import SolverOptions
from design.contract.variables import Variable, VariableSet


def problem():
    variables = VariableSet([Variable("x_m", 0.0, 10.0, 1.0, "x", "m")])
    x = variables.symbols()["x_m"]
    cons = ConstraintSet()
    cons.add("reach at least 3 m", x, lower=3.0, unit="m")
    cons.add("stay below 1 m", x, upper=1.0, unit="m")
    cons.add("stay below 0.5 m", ca.vertcat(x, 0.5 * x), upper=0.5, unit="m", labels=["x", "x/2"])
    return variables, cons


def test_one_relaxed_group_falls_short_by_the_conflict():
    variables, cons = problem()
    cons.groups = [g for g in cons.groups if g.name != "stay below 0.5 m"]
    r = relax(variables, cons, {"reach at least 3 m": 1.0}, {"x_m": 5.0})
    assert r.solve.success
    assert r.shortfalls["reach at least 3 m"] == pytest.approx(2.0, abs=1e-6)  # 3 m asked, 1 m allowed
    assert r.values["x_m"] == pytest.approx(1.0, abs=1e-6)
    assert r.lines() == ["reach at least 3 m: short by 2 m"]


def test_the_weights_say_which_requirement_gives_way():
    variables, cons = problem()
    cons.groups = [g for g in cons.groups if g.name != "stay below 1 m"]
    first = relax(variables, cons, {"reach at least 3 m": 10.0, "stay below 0.5 m": 1.0}, {"x_m": 5.0})
    assert first.shortfalls["reach at least 3 m"] == pytest.approx(0.0, abs=1e-6)
    assert first.shortfalls["stay below 0.5 m"] == pytest.approx(2.5, abs=1e-6)  # one slack for both rows: x <= 0.5 + s
    second = relax(variables, cons, {"reach at least 3 m": 1.0, "stay below 0.5 m": 10.0}, {"x_m": 5.0})
    assert second.shortfalls["reach at least 3 m"] == pytest.approx(2.5, abs=1e-6)
    assert np.isclose(second.values["x_m"], 0.5, atol=1e-6)


def test_an_unknown_group_is_named():
    variables, cons = problem()
    with pytest.raises(ValueError, match="'reach 4 m' is not a constraint group; choose among: reach at least 3 m"):
        relax(variables, cons, {"reach 4 m": 1.0}, {"x_m": 5.0})


def test_rows_along_a_record_stay_marked_so_slsqp_carries_only_their_low_points():
    """A record's rows keep ``along_record`` in the relaxed problem: SLSQP's subproblem carries
    the rows near the record's low point (as in the problem itself), not all 200."""
    variables = VariableSet([Variable("x_m", 0.0, 10.0, 1.0, "x", "m")])
    x = variables.symbols()["x_m"]
    t = np.linspace(0.0, 1.0, 200)
    cons = ConstraintSet()
    cons.add("clearance along the record", x * (1.0 + (t - 0.3) ** 2), lower=3.0, unit="m", along_record=True)
    cons.add("stay below 1 m", x, upper=1.0, unit="m")
    r = relax(variables, cons, {"clearance along the record": 1.0}, {"x_m": 5.0}, SolverOptions(method="slsqp"))
    assert r.solve.success
    lowest = np.min(1.0 + (t - 0.3) ** 2)  # the sample nearest t = 0.3, where x = 1 m clears least
    assert r.shortfalls["clearance along the record"] == pytest.approx(3.0 - lowest, abs=1e-6)
    stats = r.solve.solver_stats[0]
    assert stats["rows_in_subproblem"] < 20  # of 201: the low point's neighbours and the one other row
