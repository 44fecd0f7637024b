"""The SMSP co-design end to end: the solver's optimum verified in the nonlinear closed loop.

Issue 2's target: a design that meets the paper's tracking specification (6.4 mm, 0.1 deg,
seeds/000 sec. 2.1) with clearly less installed pump power than the paper's 90 kW
(sec. 2.4), at sea state 5, destroyer, time scaling 0.5, certified on 50 records the optimiser
never saw.
"""
from dataclasses import replace

import pytest

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams, paper_style_gains, with_unit_feedforward
from optimize.smsp import SMSPDuty, SMSPProblem, SMSPRequirements, margins_short_off_the_grid, optimize
from optimize.solve import SolverOptions
from optimize.smsp_certify import certify_design
from optimize.smsp_verify import linear_checks


@pytest.fixture(scope="module")
def outcome():
    return optimize(SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty()), SolverOptions())


def test_slsqp_converges_without_the_ipopt_fallback(outcome):
    """One co-design solve (about 20 s with SLSQP) in the fast suite: the main job's optimum."""
    assert outcome.solve.success, outcome.solve.status
    assert not outcome.solve.violated
    solver_runs = [a for a in outcome.attempts if not a.startswith("margin grid refined")]
    assert solver_runs and all(a.startswith("SLSQP: SLSQP_Converged") for a in solver_runs), outcome.attempts
    assert len(solver_runs) <= 3, outcome.attempts  # the first solve and at most GRID_REFINEMENTS warm ones


def test_the_default_optimum_is_the_baseline_sizing(outcome):
    """A regression baseline, not a paper number: the optimum measured at the commit that made
    the valves' supply draw the simulation's law (2026-12-18): objective 26.690 (pump 26.84 kW
    plus the accumulator and supply terms), 103 L.  Ipopt reaches the same objective to 1e-6
    (BENCHMARKS.md, "The solve's cost"); 0.1 % is the issue's spread between perturbed starts."""
    assert outcome.solve.objective == pytest.approx(26.690, rel=1e-3)
    assert outcome.params.pump_power_w == pytest.approx(26.84e3, rel=2e-3)


def test_optimum_uses_clearly_less_pump_than_the_paper(outcome):
    # "clearly less": at most two thirds of the paper's 90 kW, and no larger accumulator
    assert outcome.params.pump_power_w <= 60e3
    assert outcome.params.accumulator_volume_m3 <= 0.114 + 1e-9


@pytest.mark.slow  # shares the full co-design solve of the module fixture
def test_optimum_passes_verification(outcome):
    cert = certify_design(outcome.params, outcome.gains, WITH_FEEDFORWARD, SMSPRequirements(), SMSPDuty(), 50, workers=2)
    # all 50 unseen records: the exact one-sided 95 % bound is 0.05 ** (1 / 50) = 0.942
    assert cert.passed and cert.every.passed == 50 and cert.every.lower_bound > 0.94, "\n".join(cert.lines())


def test_binding_constraints_are_named(outcome):
    names = [c.name for c in outcome.solve.constraints if c.binding]
    assert names and all(isinstance(n, str) and n for n in names)


def test_spoiled_gain_fails_the_margin_checks():
    """A heave velocity gain five times too high must fail verification on the margins."""
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    spoiled = replace(gains, heave=replace(gains.heave, velocity_gain_1_s=50 * gains.heave.velocity_gain_1_s))
    failed = [c.requirement for c in linear_checks(p, spoiled, WITH_FEEDFORWARD, SMSPRequirements()) if not c.passed]
    assert any(r.startswith("heave") and "margin" in r for r in failed), failed


def test_the_optimum_holds_its_margins_between_the_grid_frequencies(outcome):
    """The |S| and |T| rows hold at the margin grid only; optimize() refines the grid where the
    exact analysis finds a margin short (optimize.smsp.GRID_REFINEMENTS), so the optimum it
    returns meets every margin of the linear checks, and nothing is left to refine."""
    checks = linear_checks(outcome.params, outcome.gains, WITH_FEEDFORWARD, SMSPRequirements())
    assert all(c.passed for c in checks if "margin" in c.requirement), [c for c in checks if not c.passed]
    assert margins_short_off_the_grid(outcome.problem, outcome.params, outcome.gains) == []


def test_a_margin_short_off_the_grid_names_its_frequency_once():
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    spoiled = replace(gains, heave=replace(gains.heave, velocity_gain_1_s=50 * gains.heave.velocity_gain_1_s))
    problem = SMSPProblem(p, SMSPRequirements(), SMSPDuty())
    short = margins_short_off_the_grid(problem, p, spoiled)
    assert short and all(f > 0 for f in short)
    refined = replace(problem, margins=replace(problem.margins, margin_grid_refined_at_hz=tuple(short)))
    assert margins_short_off_the_grid(refined, p, spoiled) == []  # refined there already: a reserve must answer it
