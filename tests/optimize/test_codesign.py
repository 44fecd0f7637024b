"""The SMSP co-design end to end on the one path: the solver's optimum verified in the nonlinear
closed loop.

Issue 2's target: a design that meets the paper's tracking specification (6.4 mm, 0.1 deg,
seeds/000 sec. 2.1) with clearly less installed pump power than the paper's 90 kW
(sec. 2.4), at sea state 5, destroyer, time scaling 0.5, certified on 50 records the optimiser
never saw.  The design is ``optimize.system_run.design_and_certify(SYSTEM, SYSTEM.case())``,
the road of hyde optimize smsp, the demo and the studies.
"""
from dataclasses import replace

import pytest

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams, paper_style_gains, with_unit_feedforward
from design.systems.smsp_checks import linear_checks
from design.systems.smsp_design import SMSPDuty, SMSPProblem, SMSPRequirements, margins_short_off_the_grid
from design.systems.smsp_system import SYSTEM, design_parts, problem
from optimize.solve import SolverOptions
from optimize.system_run import CERTIFIED, design_and_certify


@pytest.fixture(scope="module")
def design():
    """The one path with one unseen record and no retry: the solve (about 15 s with SLSQP) and
    the nonlinear loop on record 1001 (one record shows P(pass) >= 0.05 at best: the target is below)."""
    return design_and_certify(SYSTEM, SYSTEM.case(), SolverOptions(), records=1, retries=0, target=0.04)


@pytest.fixture(scope="module")
def outcome(design):
    """(params, gains) of the optimum."""
    return design_parts(design.case, design.values)


def test_slsqp_converges_without_the_ipopt_fallback(design):
    """One co-design solve in the fast suite: the main job's optimum, on its first unseen record."""
    assert design.solve.success, design.solve.status
    assert not design.solve.violated
    solver_runs = [a for a in design.attempts if a != "refined samples"]
    assert solver_runs and all(a.startswith("SLSQP: SLSQP_Converged") for a in solver_runs), design.attempts
    assert len(solver_runs) <= 3, design.attempts  # the first solve and at most System.refinements warm ones
    assert design.certification.seeds == [1001] and design.certification.every.passed == 1
    assert design.shaping_seeds == [1]


def test_the_default_optimum_is_the_baseline_sizing(design, outcome):
    """A regression baseline, not a paper number: the optimum measured at the commit that made
    the valves' supply draw the simulation's law (2026-12-18): objective 26.690 (pump 26.84 kW
    plus the accumulator and supply terms), 103 L.  Ipopt reaches the same objective to 1e-6
    (BENCHMARKS.md, "The solve's cost"); 0.1 % is the issue's spread between perturbed starts."""
    params, _ = outcome
    assert design.solve.objective == pytest.approx(26.690, rel=1e-3)
    assert params.pump_power_w == pytest.approx(26.84e3, rel=2e-3)


def test_optimum_uses_clearly_less_pump_than_the_paper(outcome):
    # "clearly less": at most two thirds of the paper's 90 kW, and no larger accumulator
    params, _ = outcome
    assert params.pump_power_w <= 60e3
    assert params.accumulator_volume_m3 <= 0.114 + 1e-9


@pytest.mark.slow  # a full co-design solve and 50 records in the nonlinear loop
def test_optimum_passes_verification():
    design = design_and_certify(SYSTEM, SYSTEM.case(), SolverOptions(), workers=2)
    cert = design.certification
    # all 50 unseen records: the exact one-sided 95 % bound is 0.05 ** (1 / 50) = 0.942
    assert design.verdict == CERTIFIED and cert.every.passed == 50 and cert.every.lower_bound > 0.94, \
        "\n".join(cert.lines())


def test_binding_constraints_are_named(design):
    names = [c.name for c in design.solve.constraints if c.binding]
    assert names and all(isinstance(n, str) and n for n in names)


def test_spoiled_gain_fails_the_margin_checks():
    """A heave velocity gain five times too high must fail verification on the margins."""
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    spoiled = replace(gains, heave=replace(gains.heave, velocity_gain_1_s=50 * gains.heave.velocity_gain_1_s))
    failed = [c.requirement for c in linear_checks(p, spoiled, WITH_FEEDFORWARD, SMSPRequirements()) if not c.passed]
    assert any(r.startswith("heave") and "margin" in r for r in failed), failed


def test_the_optimum_holds_its_margins_between_the_grid_frequencies(design, outcome):
    """The |S| and |T| rows hold at the margin grid only; the one path refines the grid where the
    exact analysis finds a margin short (SMSPSystem.refined_case, at most GRID_REFINEMENTS
    times), so the optimum it returns meets every margin of the linear checks, and nothing is
    left to refine."""
    params, gains = outcome
    checks = linear_checks(params, gains, WITH_FEEDFORWARD, SMSPRequirements())
    assert all(c.passed for c in checks if "margin" in c.requirement), [c for c in checks if not c.passed]
    assert margins_short_off_the_grid(problem(design.refined_case or design.case), params, gains) == []


def test_a_margin_short_off_the_grid_names_its_frequency_once():
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    spoiled = replace(gains, heave=replace(gains.heave, velocity_gain_1_s=50 * gains.heave.velocity_gain_1_s))
    problem = SMSPProblem(p, SMSPRequirements(), SMSPDuty())
    short = margins_short_off_the_grid(problem, p, spoiled)
    assert short and all(f > 0 for f in short)
    refined = replace(problem, margins=replace(problem.margins, margin_grid_refined_at_hz=tuple(short)))
    assert margins_short_off_the_grid(refined, p, spoiled) == []  # refined there already: a reserve must answer it
