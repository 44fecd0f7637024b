"""The cabin co-design problem (optimize/cabin.py) and its verification (optimize/cabin_verify.py).

Source of the targets and baselines: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis
MMK 2016:13).  The targets (70 % at 0.5 Hz, 55 % at 1 Hz, positive at 1.5 and 2 Hz, 80 ms delay)
are the issue's; the thesis measured 63 / 48 / 19 / -6 % (sec. 5) with its controller.
"""
import json
import math
from dataclasses import replace

import pytest

from design.control import cabin_controllers as ctl
from design.systems.cabin import LPM, CabinParams
from optimize.cabin import (
    CabinDesign,
    CabinProblem,
    CabinRequirements,
    optimize,
    thesis_design,
)
from optimize.cabin_verify import verify
from optimize.solve import SolverOptions
from studies import cli
from studies.cabin_app import result_data

REQ = CabinRequirements()
OPTIONS = SolverOptions(max_iterations=300, max_wall_time_s=120.0)


@pytest.fixture(scope="module")
def feedforward():
    problem = CabinProblem(CabinParams(), REQ, ctl.FEEDFORWARD)
    outcome = optimize(problem, OPTIONS)
    return outcome, verify(outcome.design, REQ)


def _damping(v, f):
    return next(c.measured for c in v.checks if c.requirement.startswith(f"roll damping at {f:g} Hz"))


def test_feedforward_problem_solves_and_passes_verification(feedforward):
    """With the disturbance feedforward the co-design meets every target in the nonlinear
    simulation (exact 80 ms delay, valve lags, low-flow map, friction).  hyde measured
    77.4 / 65.4 / 45.8 / 7.0 %; the thesis's controller measured 63 / 48 / 19 / -6 % on the rig
    (sec. 5).  The assertions are the targets themselves, plus: better than the thesis's
    measurement at every frequency (a trend, the rig's values being a measurement and hyde's a
    model)."""
    outcome, v = feedforward
    assert outcome.success, outcome.solve.status
    assert v.passed, [c.line() for c in v.failed]
    for f, target, measured in zip((0.5, 1.0, 1.5, 2.0), (70, 55, 0, 0), (63, 48, 19, -6)):
        assert _damping(v, f) >= target
        assert _damping(v, f) > measured
    # the predictor is what beats the pure-delay cap 1 - sin(w tau) = 51.8 % at 1 Hz (REFERENCE.md)
    assert _damping(v, 1.0) > 100 * (1 - math.sin(2 * math.pi * 0.08))
    assert outcome.design.params.valve_rated_flow_m3_s <= REQ.max_valve_rated_flow_m3_s * (1 + 1e-6)


def test_without_compensator_the_targets_are_out_of_reach():
    """REFERENCE.md: feedback through an 80 ms delay cannot damp a 1 Hz sine by more than
    1 - sin(w tau) = 51.8 %, below the 55 % target: the solver must not claim success, and the
    1 Hz damping target must be among the constraints it could not meet."""
    problem = CabinProblem(CabinParams(), REQ, ctl.NO_COMPENSATOR)
    outcome = optimize(problem, SolverOptions(max_iterations=150, max_wall_time_s=60.0), fallback_exact=False)
    assert not outcome.success
    assert "roll damping at 1 Hz (target 55 %)" in outcome.infeasible


def test_thesis_design_fails_naming_the_1_hz_target():
    """The thesis's controller on hyde's rig: 42.5 % at 1 Hz (sec. 5 measured 48 %), below 55 %."""
    v = verify(thesis_design(), REQ)
    failed = [c.requirement for c in v.failed]
    assert "roll damping at 1 Hz (target 55 %) (delay 80 ms)" in failed
    assert "roll damping at 0.5 Hz (target 70 %) (delay 80 ms)" not in failed  # 71.8 %


def test_spoiled_gain_fails_on_stability(feedforward):
    """Feedback gains x5: the loop through the 80 ms delay goes unstable; the verification must
    say so by name (the linearised closed loop's poles and its sensitivity peak)."""
    outcome, _ = feedforward
    d = outcome.design
    g = d.gains.with_values(extend_s0_m2=5 * d.gains.extend_s0_m2, retract_s0_m2=5 * d.gains.retract_s0_m2)
    v = verify(CabinDesign(d.params, g, d.compensator, d.supply_pressure_pa), REQ)
    names = [c.requirement for c in v.failed]
    assert any(n.startswith("closed loop stable") for n in names)
    assert any(n.startswith("loop sensitivity peak") for n in names)


def test_spoiled_valve_fails_on_flow_and_damping(feedforward):
    """A 15 L/min valve (a sixth of the optimum's): the commands exceed the rating and the
    saturated valve cannot damp 0.5 Hz by 70 %."""
    outcome, _ = feedforward
    d = outcome.design
    p = d.params.with_values(valve_rated_flow_m3_s=15 * LPM)
    v = verify(CabinDesign(p, d.gains, d.compensator, d.supply_pressure_pa), REQ)
    names = [c.requirement for c in v.failed]
    assert any(n.startswith("valve flow within rating") for n in names)
    assert "roll damping at 0.5 Hz (target 70 %) (delay 80 ms)" in names


def test_result_round_trip_through_hyde_verify(feedforward, tmp_path, capsys):
    """The result file rebuilds the design: ``hyde verify`` passes it (exit 0) and fails it once
    a value is spoiled inside its bounds (exit 1), and refuses one outside its bounds (exit 2,
    naming the field, the value and the range).  The certification runs on 5 unseen records
    against a 0.5 target here (5 of 5 give a bound of 0.549): the round trip is what is tested,
    test_cabin_certify.py tests the certification."""
    few = ["--records", "5", "--target", "0.5", "--workers", "1"]  # one worker: no pool to start
    outcome, v = feedforward
    data = result_data(outcome.design, REQ, CabinParams(), "optimum", outcome.solve, v, "hydraulic_power")
    path = tmp_path / "result.json"
    path.write_text(json.dumps(data))
    assert cli.main(["verify", str(path), *few]) == 0
    out = capsys.readouterr().out
    assert "verification: PASSED" in out and "CERTIFIED: 5/5 unseen records" in out

    spoiled = json.loads(path.read_text())
    spoiled["design"]["valve_rated_flow_m3_s"]["value"] = 12 * LPM
    path.write_text(json.dumps(spoiled))
    assert cli.main(["verify", str(path), *few]) == 1
    assert "FAIL  valve flow within rating" in capsys.readouterr().out

    spoiled["design"]["valve_rated_flow_m3_s"]["value"] = 1e-6
    path.write_text(json.dumps(spoiled))
    assert cli.main(["verify", str(path), *few]) == 2
    assert "design.valve_rated_flow_m3_s = 1e-06 is out of range; allowed 0.000166667 to 0.0015" in capsys.readouterr().err


def test_bad_result_sections_are_named(feedforward, tmp_path, capsys):
    outcome, v = feedforward
    data = result_data(outcome.design, REQ, CabinParams(), "optimum", None, v)
    data["compensator"]["kind"] = "kalman"
    path = tmp_path / "result.json"
    path.write_text(json.dumps(data))
    assert cli.main(["verify", str(path)]) == 2
    assert "compensator.kind = 'kalman' is not allowed" in capsys.readouterr().err
    data["compensator"]["kind"] = "feedforward"
    data["parameters"]["cabin_mass_kg"] = -3.0
    path.write_text(json.dumps(data))
    assert cli.main(["verify", str(path)]) == 2
    assert "CabinParams.cabin_mass_kg = -3.0 is outside the allowed range [50, 5000]" in capsys.readouterr().err


def test_bad_inputs_name_field_value_and_range():
    with pytest.raises(ValueError, match=r"CabinRequirements.command_fraction = 2 is outside the allowed range \[0.3, 1\]"):
        replace(REQ, command_fraction=2)
    with pytest.raises(ValueError, match=r"CabinRequirements.frequencies_hz = 9.0 is outside the allowed range \[0.05, 5\]"):
        CabinRequirements(frequencies_hz=(0.5, 1.0, 1.5, 9.0))
    with pytest.raises(ValueError, match=r"delays must be whole milliseconds"):
        replace(REQ, command_delay_s=0.0805)
    with pytest.raises(ValueError, match=r"objective = 'cost' is not allowed; choose one of: hydraulic_power, valve_flow, damping"):
        CabinProblem(objective="cost").variables()
    with pytest.raises(ValueError, match=r"bounds: bore_m = \(0.01, 0.05\) is out of range; allowed 0.04 <= lower"):
        CabinProblem(bounds={"bore_m": (0.01, 0.05)}).variables()
    with pytest.raises(ValueError, match=r"compensator = 'kalman' is not allowed"):
        CabinProblem(compensator="kalman").variables()


def test_cli_usage_errors_exit_2(capsys):
    assert cli.main(["optimize", "cabin", "--compensator", "kalman"]) == 2
    assert "compensator = 'kalman' is not allowed; choose one of: none, smith, feedforward" in capsys.readouterr().err
    assert cli.main(["optimize", "cabin", "--delay-ms", "80.5"]) == 2
    assert "delays must be whole milliseconds" in capsys.readouterr().err
    assert cli.main(["optimize", "cabin", "--delay-ms", "500"]) == 2
    assert "CabinRequirements.command_delay_s = 0.5 is outside the allowed range [0, 0.3]" in capsys.readouterr().err


def test_a_compromise_lowers_only_the_targets_the_relaxed_problem_missed():
    from optimize.cabin import COMPROMISE_ALLOWANCE, compromise_requirements, damping_label
    from optimize.relaxed import Relaxation

    short = {damping_label(f, t): (0.2 if f == 2.0 else 0.0) for f, _, t in REQ.test_points()}
    relaxed = compromise_requirements(REQ, Relaxation(None, short))
    assert relaxed.min_damping == (0.70, 0.55, 0.0, round(-0.2 - COMPROMISE_ALLOWANCE, 4))
    assert relaxed.frequencies_hz == REQ.frequencies_hz and relaxed.delay_spread_s == REQ.delay_spread_s


@pytest.mark.slow
def test_the_default_80_plus_minus_10_ms_gives_a_verified_best_compromise(tmp_path, capsys):
    """Issue "Calibrate models ...", item 4: ``hyde optimize cabin`` with its defaults (feedforward,
    80 +- 10 ms, sec. 3.2.3) meets 70 % at 0.5 Hz and 55 % at 1 Hz at 70, 80 and 90 ms in the
    nonlinear simulation; the 2 Hz no-amplification target cannot be met with them (the relaxed
    problem's least shortfall, measured 21.6 points in the linear estimate at 90 ms), and the
    result says so; exit code 1 because a user's target is unmet.  About 2.5 min."""
    assert cli.main(["optimize", "cabin", "--out", str(tmp_path)]) == 1
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["label"] == "best compromise" and data["verification"]["passed"]
    assert [u["requirement"] for u in data["unmet_requirements"]] == ["roll damping at 2 Hz (target 0 %)"]
    checks = {c["requirement"]: c["measured"] for c in data["verification"]["checks"]}
    for delay in (70, 80, 90):
        assert checks[f"roll damping at 0.5 Hz (target 70 %) (delay {delay} ms)"] >= 70.0
        assert checks[f"roll damping at 1 Hz (target 55 %) (delay {delay} ms)"] >= 55.0
    assert "cannot be met: roll damping at 2 Hz" in capsys.readouterr().out
