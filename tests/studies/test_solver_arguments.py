"""The solver switches every `hyde optimize` shares (studies.console.add_solver_arguments)."""
import argparse

import pytest

from studies.console import add_solver_arguments, solver_options


def _options(*argv):
    parser = argparse.ArgumentParser()
    add_solver_arguments(parser)
    return solver_options(parser.parse_args(list(argv)))


def test_the_default_leaves_the_solver_to_the_system():
    assert _options().method is None  # run_codesign then takes the problem's solver_method


def test_solver_names_the_method_and_exact_hessian_means_ipopt():
    assert _options("--solver", "slsqp").method == "slsqp"
    assert _options("--solver", "ipopt").method == "ipopt"
    options = _options("--exact-hessian")
    assert options.method == "ipopt" and options.exact_hessian


def test_an_unknown_solver_is_refused_with_the_choices(capsys):
    with pytest.raises(SystemExit):
        _options("--solver", "newton")
    assert "invalid choice: 'newton' (choose from" in capsys.readouterr().err
