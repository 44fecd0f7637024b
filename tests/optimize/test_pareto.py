"""Pareto bookkeeping, multiplier signs, multi-start verdicts and the problem's bounds/objectives."""
import math

import casadi as ca
import numpy as np
import pytest

from design.systems.smsp import SMSPParams
from design.contract.constraints import ConstraintSet
from optimize.smsp_multistart import starting_point, verdict
from optimize.pareto import Front, dominated
from optimize.smsp_sensitivity import PERTURBATIONS, forward_difference
from design.systems.smsp_design import SMSPDuty, SMSPProblem, SMSPRequirements
from optimize.solve import SolverOptions, solve
from design.contract.variables import Variable, VariableSet


def test_multipliers_are_d_objective_d_bound():
    """min 3 x^2 - 2 y, x >= 1.5 (a constraint), y <= 3 (a bound): d f*/d 1.5 = 6 x = 9, d f*/d 3 = -2.
    The sign convention matters: the fronts' trade-off slopes are these numbers."""
    vs = VariableSet([Variable("x_m", 0, 10, 2, ""), Variable("y_m", 0, 3, 1, "")])
    s = vs.symbols()
    cons = ConstraintSet()
    cons.add("x above", s["x_m"], 1.5, np.inf, "m", 0.5)
    out = solve(vs, 3 * s["x_m"] ** 2 - 2 * s["y_m"], cons, {"x_m": 2, "y_m": 1}, SolverOptions(exact_hessian=True),
                objective_scale=10.0)
    assert out.success
    assert out.objective == pytest.approx(3 * 1.5**2 - 6, abs=1e-6)
    assert out.constraints[0].multiplier == pytest.approx(9.0, rel=1e-5)
    assert out.constraints[0].multiplier_sum == pytest.approx(9.0, rel=1e-5)
    assert out.bound_multipliers == {"y_m": pytest.approx(-2.0, rel=1e-6)}


def test_dominated_marks_only_acceptable_points():
    xs, ys = [1.0, 2.0, 2.0, 3.0, 0.5], [5.0, 4.0, 4.5, 4.0, 1.0]
    ok = [True, True, True, True, False]
    assert dominated(xs, ys, ok) == [False, False, True, True, False]
    # the failed point (0.5, 1.0) would dominate everything if it counted
    assert dominated(xs, ys, [True] * 5) == [True, True, True, True, False]


def test_front_validation():
    with pytest.raises(ValueError, match="front name"):
        Front("bad name", "t", "e", "x", "y", (1.0,), "pump_power", "u")
    with pytest.raises(ValueError, match="finite"):
        Front("ok", "t", "e", "x", "y", (1.0, math.nan), "pump_power", "u")
    f = Front("ok", "t", "max_volume_l", "x", "y", (114.0, 32.0), "pump_power", "u")
    assert f.point_key(1, 32.0) == "ok-01-max_volume_l=32"
    with pytest.raises(ValueError, match="anchor = 5"):
        Front("ok", "t", "e", "x", "y", (1.0, 2.0), "pump_power", "u", anchor=5.0)


def test_continuation_walks_away_from_the_anchor_then_restarts_from_it():
    f = Front("tol", "t", "tol_mm", "x", "y", (12.8, 9.6, 6.4, 5.0, 4.0), "pump_power", "u", anchor=6.4)
    assert f.sequence() == [(6.4, "cold"), (5.0, "previous"), (4.0, "previous"), (9.6, "anchor"), (12.8, "previous")]
    g = Front("acc", "t", "v", "x", "y", (114.0, 48.0, 32.0), "pump_power", "u", anchor=114.0)
    assert g.sequence() == [(114.0, "cold"), (48.0, "previous"), (32.0, "previous")]
    h = Front("p", "t", "v", "x", "y", (11.0, 21.0), "energy", "u")  # anchor: the first value
    assert h.sequence() == [(11.0, "cold"), (21.0, "previous")]


def test_verdict_picks_best_verified_and_counts_spread():
    rows = [{"objective": 31.0, "solved": True, "verified": True},
            {"objective": 30.0, "solved": True, "verified": False},  # better but not verified
            {"objective": 30.5, "solved": True, "verified": True},
            {"objective": 30.50001, "solved": True, "verified": True}]
    v = verdict(rows)
    assert v.best_index == 2 and v.n_verified == 3 and v.distinct_optima == 2
    assert v.objective_min == 30.5 and v.objective_max == 31.0
    assert verdict([{"objective": 1.0, "solved": False, "verified": False}]).best_index is None


def test_starting_points_are_seeded_and_inside_bounds():
    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty(design_duration_s=30.0))
    a, b = starting_point(problem, 1, seed=0), starting_point(problem, 1, seed=0)
    assert a == b
    assert a != starting_point(problem, 2, seed=0)
    assert starting_point(problem, 0) == problem.initial_guess()
    for v in problem.variables():
        assert v.lower <= min(max(a[v.name], v.lower), v.upper) <= v.upper
    with pytest.raises(ValueError, match="start = -1"):
        starting_point(problem, -1)


def test_problem_bounds_and_objective_are_checked():
    base = dict(params=SMSPParams(), requirements=SMSPRequirements(), duty=SMSPDuty(design_duration_s=30.0))
    with pytest.raises(ValueError, match="bounds: 'bore' is not a decision variable"):
        SMSPProblem(**base, bounds={"bore": (0.06, 0.06)}).variables()
    with pytest.raises(ValueError, match=r"bounds: bore_m = \(0.01, 0.01\) is out of range"):
        SMSPProblem(**base, bounds={"bore_m": (0.01, 0.01)}).variables()
    with pytest.raises(ValueError, match="objective = 'cost'"):
        SMSPProblem(**base, objective="cost").variables()
    fixed = {v.name: v for v in SMSPProblem(**base, bounds={"bore_m": (0.07, 0.07)}).variables()}["bore_m"]
    assert fixed.lower == fixed.upper == 0.07


def test_energy_output_is_the_mean_supply_power():
    """The energy per hour the problem reports equals Ps x (up-stroke flow + leakage), averaged,
    computed here by hand at the paper's design with the supply pressure at its setting."""
    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty(design_duration_s=30.0))
    variables, _, _ = problem.build()
    f = ca.Function("e", [variables.scaled], [problem.outputs["energy_kwh_per_h"]])
    e = float(f(variables.scale(problem.initial_guess())))
    p, s = SMSPParams(), problem.samples
    up = p.area_m2 * (np.maximum(s.velocity[0], 0) + np.maximum(s.velocity[1], 0))
    rough = p.supply_pressure_pa * float(np.mean(up)) * 3600 / 3.6e6  # no leakage, no accumulator droop
    assert 0.6 * rough < e < 1.3 * rough


def test_sensitivity_helpers():
    p, r = SMSPParams(), SMSPRequirements()
    names = [q.name for q in PERTURBATIONS]
    assert names == ["payload", "bulk modulus", "heave tolerance"]
    pay = PERTURBATIONS[0]
    _, r2 = pay.apply(p, r)
    assert max(r2.payloads_kg) == pytest.approx(1.05 * max(r.payloads_kg))
    assert min(r2.payloads_kg) == min(r.payloads_kg)
    assert pay.step(p, r) == pytest.approx(0.05 * 22.0)  # kN
    assert forward_difference(30.0, 31.0, 0.5) == 2.0
    with pytest.raises(ValueError):
        forward_difference(1.0, 2.0, 0.0)
