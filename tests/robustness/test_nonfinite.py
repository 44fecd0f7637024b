"""NaN and Inf: the NLP diagnosis (optimize/diagnose.py, wired into optimize.solve.solve) and
what the closed-loop simulation says when its right-hand side stops being finite."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from design.contract.constraints import ConstraintSet
from optimize.diagnose import diagnose, nonfinite_report
from optimize.solve import SolverOptions, solve
from design.contract.variables import Variable, VariableSet

BASELINE = Path(__file__).parents[1] / "data" / "smsp_ss5_baseline.json"
QUIET = SolverOptions(max_iterations=50, max_wall_time_s=20.0)


def tiny_nlp(constraint, objective=None):
    """Two variables in SI with nominals far from one (so scaled and physical values differ),
    one labelled three-row constraint group built by ``constraint(gap, pressure)``."""
    variables = VariableSet([Variable("gap_m", -1.0, 1.0, 0.5, "a gap that may go negative"),
                             Variable("pressure_pa", 1e5, 1e7, 1e6, "a pressure")])
    sym = variables.symbols()
    gap, pressure = sym["gap_m"], sym["pressure_pa"]
    cons = ConstraintSet()
    cons.add("pressure margin", pressure - 2e5, 0.0, np.inf, "Pa", 1e6, ["setting"])
    cons.add("log of the gap", constraint(gap, pressure), -50.0, 50.0, "-", 1.0,
             ["t = 0.00 s", "t = 0.10 s", "t = 0.20 s"])
    obj = (gap - 0.3) ** 2 + (pressure / 1e6 - 2.0) ** 2 if objective is None else objective(gap, pressure)
    return variables, obj, cons


def log_rows(gap, pressure):
    return ca.vertcat(ca.log(gap), ca.log(2.0 * gap), ca.log(3.0 * gap))


def test_log_of_a_negative_start_is_named_by_group_row_and_variable():
    """log(gap) with the start at gap = -0.2 m: Ipopt stops with Invalid_Number_Detected (and
    returns a finite-looking objective of 0), the outcome's diagnosis names the group, its
    first row label, the decision variable the row depends on, and the values in SI."""
    variables, obj, cons = tiny_nlp(log_rows)
    out = solve(variables, obj, cons, {"gap_m": -0.2, "pressure_pa": 3e6}, QUIET)
    assert out.status == "Invalid_Number_Detected" and not out.success
    d = out.diagnosis
    assert d.startswith("Ipopt status Invalid_Number_Detected; non-finite values or derivatives:\n"
                        "at the starting point (which is also the final point: Ipopt did not move):\n")
    assert "constraint 'log of the gap' is NaN at t = 0.00 s, and in 2 more of its 3 rows (all NaN), " \
           "the last at t = 0.20 s; it depends on gap_m" in d
    assert "decision values: gap_m = -0.2, pressure_pa = 3e+06" in d  # SI, not the scaled -0.4 and 3
    assert "pressure margin" not in d  # the finite group is not mentioned


def test_sqrt_of_a_negative_start_in_the_objective():
    variables, obj, cons = tiny_nlp(lambda gap, pressure: ca.vertcat(gap, gap, gap),
                                    objective=lambda gap, pressure: ca.sqrt(gap) + pressure / 1e6)
    out = solve(variables, obj, cons, {"gap_m": -0.1, "pressure_pa": 1e6}, QUIET)
    assert out.status == "Invalid_Number_Detected"
    assert "objective is NaN" in out.diagnosis and "gap_m = -0.1" in out.diagnosis
    assert "constraint" not in out.diagnosis


def test_infinite_slope_with_finite_values_is_found_in_the_derivatives():
    """sqrt(gap) at gap = 0: every value is finite, the Jacobian is not (d sqrt / dx = inf at 0);
    this is the usual way Ipopt meets an invalid number, and the report says where."""
    variables, obj, cons = tiny_nlp(lambda gap, pressure: ca.vertcat(ca.sqrt(gap), gap, gap))
    x = variables.scale({"gap_m": 0.0, "pressure_pa": 1e6})
    text = nonfinite_report(variables, cons, obj, x)
    assert text.splitlines()[0] == ("the derivative of constraint 'log of the gap' at t = 0.00 s with respect to "
                                    "gap_m is +Inf")
    assert text.splitlines()[-1] == "decision values: gap_m = 0, pressure_pa = 1e+06"
    out = solve(variables, obj, cons, {"gap_m": 0.0, "pressure_pa": 1e6}, QUIET)
    assert out.status == "Invalid_Number_Detected"
    assert "with respect to gap_m is +Inf" in out.diagnosis


def test_infinite_second_derivative_only_says_so():
    """|gap|^1.5 at gap = 0: value and gradient finite, the exact Hessian infinite.  Ipopt stops
    with Invalid_Number_Detected; the diagnosis finds nothing in values or first derivatives
    and says where to look instead of staying silent."""
    variables, _, cons = tiny_nlp(lambda gap, pressure: ca.vertcat(gap, gap, gap))
    obj = ca.fabs(variables.symbols()["gap_m"]) ** 1.5 + (variables.symbols()["pressure_pa"] / 1e6 - 2.0) ** 2
    out = solve(variables, obj, cons, {"gap_m": 0.0, "pressure_pa": 1e6},
                SolverOptions(max_iterations=50, max_wall_time_s=20.0, exact_hessian=True))
    assert out.status == "Invalid_Number_Detected"
    assert out.diagnosis.startswith("Ipopt status Invalid_Number_Detected, but the objective, every constraint and "
                                    "their first derivatives are finite")
    assert "second derivatives" in out.diagnosis


def test_diagnosis_names_only_the_point_that_is_not_finite():
    variables, obj, cons = tiny_nlp(log_rows)
    from optimize.diagnose import diagnose_solve

    start, final = variables.scale({"gap_m": 0.5, "pressure_pa": 3e6}), variables.scale({"gap_m": -0.5, "pressure_pa": 3e6})
    text = diagnose_solve(variables, cons, obj, start, final, "Restoration_Failed")
    assert "at the starting point" not in text
    assert "at the final point:\n  constraint 'log of the gap' is NaN at t = 0.00 s" in text
    assert text.endswith("decision values: gap_m = -0.5, pressure_pa = 3e+06")


def test_infinity_and_index_labels():
    """1/gap at gap = 0 is +Inf; a group added without labels is reported by row number."""
    variables = VariableSet([Variable("gap_m", -1.0, 1.0, 0.5, "gap")])
    gap = variables.symbols()["gap_m"]
    cons = ConstraintSet()
    cons.add("inverse gap", ca.vertcat(gap + 1.0, 1.0 / gap))
    text = nonfinite_report(variables, cons, gap**2, variables.scale({"gap_m": 0.0}))
    assert text.splitlines()[0] == "constraint 'inverse gap' is +Inf in row 1; it depends on gap_m"


def test_finite_problem_has_an_empty_diagnosis():
    variables, obj, cons = tiny_nlp(log_rows)
    out = solve(variables, obj, cons, {"gap_m": 0.5, "pressure_pa": 3e6}, QUIET)
    assert out.success and out.values["gap_m"] == pytest.approx(0.3, abs=1e-6)
    assert out.diagnosis == ""
    x = variables.scale(out.values)
    assert nonfinite_report(variables, cons, obj, x) == ""
    assert diagnose(variables, cons, obj, {"starting point": variables.scale({"gap_m": 0.5, "pressure_pa": 3e6}),
                                           "final point": x}) == ""


@pytest.fixture(scope="module")
def smsp_nlp():
    from optimize.smsp_result import load_result
    from design.systems.smsp_design import SMSPProblem

    p, _, structure, req, duty, _ = load_result(BASELINE)
    problem = SMSPProblem(p, req, duty, structure)
    variables, objective, cons = problem.build()
    return problem, variables, objective, cons


def test_smsp_starting_point_is_finite(smsp_nlp):
    """The real co-design NLP at its own initial guess: finite values and first derivatives."""
    problem, variables, objective, cons = smsp_nlp
    assert nonfinite_report(variables, cons, objective, variables.scale(problem.initial_guess())) == ""


def test_smsp_negative_precharge_names_the_supply_pressure_margin(smsp_nlp):
    """A point outside the bounds (pre-charge -1 MPa: (p0/p)^(1/n) of a negative number) makes the
    accumulator trajectory's derivatives NaN (its values stay finite: an empty accumulator is held
    at the line's floor, design.components.accumulator); the report reads as the issue asks,
    group, row label, the variable, and the decision values in SI, flagging the one outside its
    bounds."""
    problem, variables, objective, cons = smsp_nlp
    x = variables.scale(problem.initial_guess())
    x[variables.names.index("accumulator_precharge_pa")] = -0.1  # scaled: -1 MPa
    text = nonfinite_report(variables, cons, objective, x)
    line = next(l for l in text.splitlines()
                if l.startswith("the derivative of constraint 'supply pressure margin, mast 1' at t = 0.00 s"))
    assert " is NaN (" in line and "accumulator_precharge_pa" in line.split("with respect to ", 2)[2]
    values = text.splitlines()[-1]
    assert values.startswith("decision values: bore_m = ")
    assert "accumulator_precharge_pa = -1e+06 (outside its bounds 1e+06 to 2e+07)" in values


# --- the closed-loop simulation -------------------------------------------------------------
@pytest.fixture(scope="module")
def baseline_design():
    from optimize.smsp_result import load_result

    p, gains, structure, _, duty, _ = load_result(BASELINE)
    return p, gains, structure, replace(duty, verify_duration_s=5.0).profile("verify")


def _nan_friction_run(baseline_design):
    from design.systems.smsp_simulate import SimulationError, simulate

    p, gains, structure, profile = baseline_design
    with pytest.raises(SimulationError) as info:
        simulate(p.with_values(viscous_friction_ns_m=math.nan), gains, structure, profile, 2000.0)
    return info.value


def test_simulation_with_a_nan_right_hand_side_stops_at_once(baseline_design):
    """What it does today: a NaN in the right-hand side (here the friction; a result file with
    "viscous_friction_ns_m": "nan" gets this far, since load_result only calls float() on the
    parameters) stops the simulation at t = 0 with SimulationError, which verify turns into a
    failed "closed-loop simulation completes" check: no hang, no other exception."""
    exc = _nan_friction_run(baseline_design)
    assert exc.t_reached_s == 0.0
    assert str(exc).startswith("integrator failed at t = 0.00 s: ")


def test_simulation_names_the_nonfinite_state(baseline_design):
    """Was a bug: only the first line of CasADi's error was kept ("Error in Function::call for
    'smsp_closed_loop' [CvodesInterface] at .../function.cpp:1655:"), saying neither that the
    right-hand side was NaN nor which state.  Now the right-hand side is evaluated at the last
    good state when the integrator fails: the friction's NaN is in dv1/dt (row 2), and the
    message lists the state."""
    message = str(_nan_friction_run(baseline_design))
    assert "NaN" in message or "non-finite" in message
    from design.systems.smsp import STATE_NAMES

    assert any(name in message for name in STATE_NAMES)
    assert message.startswith("integrator failed at t = 0.00 s: the model returned a non-finite derivative at "
                              "t = 0.00 s (the first non-finite component: dv1/dt = NaN")
    assert "; state: x1 = " in message and "oil_volume = " in message and "\n" not in message


def test_cli_prints_and_stores_the_diagnosis(tmp_path, capsys):
    """hyde optimize prints the solve's diagnosis (indented, line by line), result.json keeps it
    under solver.diagnosis, and the verdict is "failed" (exit 4).  The solver is stubbed (the
    one path's codesign: both the solve and its fallback fail); the ship given as " Frigate " is
    stored as the canonical "frigate"."""
    import json
    from unittest import mock

    from design.contract.constraints import ConstraintSet
    from design.systems.smsp_system import SYSTEM
    from optimize import system_run
    from optimize.solve import SolveOutcome
    from optimize.system_run import EXIT_CODES, FAILED
    from studies import cli

    diagnosis = ("Ipopt status Invalid_Number_Detected; non-finite values or derivatives:\n"
                 "at the starting point:\n  constraint 'x' is NaN at t = 0.00 s")

    def failed_solve(system, case, options=None, initial=None, fallback=True):
        values = SYSTEM.initial_guess(case)
        solve = SolveOutcome(status="Invalid_Number_Detected", success=False, iterations=0, wall_time_s=0.1,
                             values=values, objective=0.0, diagnosis=diagnosis)
        return system_run.Design(system.name, case, values, solve, ["stub"])

    with mock.patch.object(system_run, "codesign", failed_solve), \
            mock.patch.object(system_run, "check_contract", lambda system, case: ConstraintSet()):
        code = cli.main(["optimize", "smsp", "--ship", " Frigate ", "--structure", "feedback", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == EXIT_CODES[FAILED] and "verdict: FAILED" in out
    assert "  diagnosis:\n    Ipopt status Invalid_Number_Detected; non-finite values or derivatives:\n" \
           "    at the starting point:\n      constraint 'x' is NaN at t = 0.00 s\n" in out
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["solver"]["diagnosis"] == diagnosis and data["duty"]["ship"] == "frigate"
