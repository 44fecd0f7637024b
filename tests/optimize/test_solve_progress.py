"""`hyde optimize` prints a progress line every SolverOptions.progress_every Ipopt iterations."""
import casadi as ca
import numpy as np

from design.contract.constraints import ConstraintSet
from optimize.solve import SolverOptions, solve
from design.contract.variables import Variable, VariableSet


def _rosenbrock(options, capsys):
    variables = VariableSet([Variable("a", -5.0, 5.0, 1.0, "first", "-"), Variable("b", -5.0, 5.0, 1.0, "second", "-")])
    x = variables.symbols()
    cons = ConstraintSet()
    cons.add("inside the disc", 4.0 - x["a"] ** 2 - x["b"] ** 2, 0.0, np.inf, "-", 1.0, ["disc"], "a^2 + b^2 <= 4")
    out = solve(variables, (1 - x["a"]) ** 2 + 100 * (x["b"] - x["a"] ** 2) ** 2, cons, {"a": -1.2, "b": 1.0}, options,
                objective_scale=2.0)
    return out, capsys.readouterr().out


def test_a_line_every_n_iterations_with_the_objective_in_its_own_unit(capsys):
    out, printed = _rosenbrock(SolverOptions(progress_every=5, hard_limit_grace=None), capsys)
    lines = [l for l in printed.splitlines() if "Ipopt iteration" in l]
    assert out.success and len(lines) >= 2
    assert lines[0].startswith("    Ipopt iteration 0: objective 24.2")  # (1 + 1.2)^2 + 100 (1 - 1.44)^2 = 24.2
    assert lines[1].startswith("    Ipopt iteration 5: ")


def test_no_line_by_default(capsys):
    out, printed = _rosenbrock(SolverOptions(hard_limit_grace=None), capsys)
    assert out.success and "Ipopt iteration" not in printed
