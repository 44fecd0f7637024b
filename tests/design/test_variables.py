"""design/contract/variables.py and design/contract/constraints.py: scaling and bookkeeping."""
import casadi as ca
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from design.contract.variables import Variable, VariableSet


def test_scale_and_unscale_round_trip():
    vs = VariableSet([Variable("a_m", 0.0, 2.0, 0.5, "a"), Variable("b_pa", 1e6, 2e7, 1e7, "b")])
    y = vs.scale({"a_m": 1.5, "b_pa": 3e6})
    np.testing.assert_allclose(y, [3.0, 0.3])
    assert vs.unscale(y) == pytest.approx({"a_m": 1.5, "b_pa": 3e6})


def test_scale_clips_into_bounds():
    vs = VariableSet([Variable("a_m", 0.0, 2.0, 0.5, "a")])
    assert vs.scale({"a_m": 9.0})[0] == pytest.approx(4.0)


def test_symbols_are_physical():
    vs = VariableSet([Variable("b_pa", 1e6, 2e7, 1e7, "b")])
    f = ca.Function("f", [vs.scaled], [vs.symbols()["b_pa"]])
    assert float(f(0.25)) == pytest.approx(2.5e6)


def test_bad_variables_are_rejected():
    with pytest.raises(ValueError, match="lower bound 3 is above upper bound 1"):
        Variable("x", 3.0, 1.0, 1.0, "x")
    with pytest.raises(ValueError, match="nominal = 0 must be > 0"):
        Variable("x", 0.0, 1.0, 0.0, "x")
    with pytest.raises(ValueError, match="duplicate variable names"):
        VariableSet([Variable("x", 0, 1, 1, "x"), Variable("x", 0, 1, 1, "x")])


def test_constraint_set_keeps_names_and_scales():
    x = ca.MX.sym("x", 2)
    cs = ConstraintSet()
    cs.add("pressure", x * 1e6, 0.0, np.inf, "Pa", 1e6, ["a", "b"])
    lo, hi = cs.bounds()
    assert list(lo) == [0.0, 0.0] and np.all(np.isinf(hi))
    f = ca.Function("g", [x], [cs.vector()])
    np.testing.assert_allclose(np.asarray(f([1.0, 2.0])).ravel(), [1.0, 2.0])
    with pytest.raises(ValueError, match="constraint bad: 1 labels for 2 rows"):
        cs.add("bad", x, labels=["only one"])
