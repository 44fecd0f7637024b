"""A design on its bound stays on it: the solve returns the bound exactly, and a result file's value
on a bound within rounding verifies (issue 23: ``hyde verify`` refused a system's own optimum,
precharge_fraction = 0.9500000000000001 against its bound 0.95)."""
from __future__ import annotations

import pytest

from design.contract.constraints import ConstraintSet
from design.contract.variables import Variable, VariableSet
from optimize.result_file import ResultFileError, design_values
from optimize.solve import SolverOptions, solve

# nominal 0.9: (0.95 / 0.9) * 0.9 == 0.9500000000000001 in floating point, the value
PRECHARGE = Variable("precharge_fraction", 0.5, 0.95, 0.9, "pre-charge fraction")


def test_the_rounding_this_guards_against_exists():
    assert (PRECHARGE.upper / PRECHARGE.nominal) * PRECHARGE.nominal != PRECHARGE.upper


def test_unscale_of_a_value_clipped_to_its_bound_is_the_bound():
    variables = VariableSet([PRECHARGE])
    assert variables.unscale(variables.scale({"precharge_fraction": 2.0})) == {"precharge_fraction": 0.95}
    assert variables.unscale(variables.scale({"precharge_fraction": 0.0})) == {"precharge_fraction": 0.5}
    assert variables.unscale([0.8 / 0.9])["precharge_fraction"] == pytest.approx(0.8, rel=1e-15)
    assert variables.unscale([2.0])["precharge_fraction"] == pytest.approx(1.8)  # no clipping: diagnose shows it


@pytest.mark.parametrize("method", ["ipopt", "slsqp"])
def test_a_solve_that_ends_on_a_bound_reports_the_bound_exactly(method):
    variables = VariableSet([PRECHARGE])
    x = variables.symbols()["precharge_fraction"]
    cons = ConstraintSet()
    cons.add("floor", x, lower=0.6, checked_by="floor")
    outcome = solve(variables, -x, cons, {"precharge_fraction": 0.7}, SolverOptions(method=method, max_iterations=50))
    assert outcome.success
    assert outcome.values["precharge_fraction"] == 0.95


def _file(value):
    return {"design": {"precharge_fraction": {"value": value}}}


def test_a_result_file_value_on_its_bound_within_rounding_is_put_on_it():
    assert design_values(_file(0.9500000000000001), [PRECHARGE], "f.json") == {"precharge_fraction": 0.95}
    assert design_values(_file(0.95 * (1 + 5e-10)), [PRECHARGE], "f.json") == {"precharge_fraction": 0.95}
    assert design_values(_file(0.5 * (1 - 5e-10)), [PRECHARGE], "f.json") == {"precharge_fraction": 0.5}
    assert design_values(_file(0.7), [PRECHARGE], "f.json") == {"precharge_fraction": 0.7}


def test_a_result_file_value_beyond_rounding_is_still_refused():
    with pytest.raises(ResultFileError, match=r"f.json: design.precharge_fraction = 0.95001 is out of range; "
                                              r"allowed 0.5 to 0.95"):
        design_values(_file(0.95001), [PRECHARGE], "f.json")
    with pytest.raises(ResultFileError, match="out of range"):
        design_values(_file(0.95 * (1 + 1e-8)), [PRECHARGE], "f.json")
