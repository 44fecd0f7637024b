"""The cabin System's co-design (design/systems/cabin_system.py, cabin_design.py) and its checks
(design/systems/cabin_checks.py), through the one path (optimize.system_run).

Source of the targets and baselines: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis
MMK 2016:13).  The targets (70 % at 0.5 Hz, 55 % at 1 Hz, positive at 1.5 and 2 Hz, 80 ms delay)
are the issue's; the thesis measured 63 / 48 / 19 / -6 % (sec. 5) with its controller.
"""
import json
import math
from dataclasses import replace

import pytest

from design.contract.declarations import declaration_problems
from design.control import cabin_controllers as ctl
from design.systems.cabin import LPM, CabinParams
from design.systems.cabin_checks import verify
from design.systems.cabin_design import CabinDesign, damping_label, design_values, thesis_design
from design.systems.cabin_system import (COMPROMISE_ALLOWANCE, LIMIT_PRIORITY, SYSTEM, TARGET_PRIORITY, case_delays,
                                         design_of)
from optimize.solve import SolverOptions
from optimize.system_run import CANNOT_BE_MET, Design, check_contract, codesign, result_data
from studies import cli

CASE = SYSTEM.case(duty=SYSTEM.Duty(delay_spread_ms=0))  # the targets at exactly 80 ms
REQ = CASE.requirements
OPTIONS = SolverOptions(max_iterations=300, max_wall_time_s=120.0)


def _case(**requirements):
    return replace(CASE, requirements=replace(REQ, **requirements))


@pytest.fixture(scope="module")
def feedforward():
    solved = codesign(SYSTEM, CASE, OPTIONS)
    design = design_of(CASE, solved.values)
    return solved, design, verify(design, REQ, case_delays(CASE))


def _damping(v, f):
    return next(c.measured for c in v.checks if c.requirement.startswith(f"roll damping at {f:g} Hz"))


def test_the_system_loads_and_every_group_names_its_check():
    assert declaration_problems(SYSTEM) == []
    groups = check_contract(SYSTEM, SYSTEM.case())
    assert all(g.checked_by for g in groups.groups)
    assert {g.name for g in groups.groups} >= {damping_label(0.5), "stroke", "rod to bore ratio"}


def test_feedforward_problem_solves_and_passes_verification(feedforward):
    """With the disturbance feedforward the co-design meets every target in the nonlinear
    simulation (exact 80 ms delay, valve lags, low-flow map, friction).  hyde measured
    77.4 / 65.4 / 45.8 / 7.0 %; the thesis's controller measured 63 / 48 / 19 / -6 % on the rig
    (sec. 5).  The assertions are the targets themselves, plus: better than the thesis's
    measurement at every frequency (a trend, the rig's values being a measurement and hyde's a
    model)."""
    solved, design, v = feedforward
    assert solved.solved, solved.solve.status
    assert v.passed, [c.line() for c in v.failed]
    for f, target, measured in zip((0.5, 1.0, 1.5, 2.0), (70, 55, 0, 0), (63, 48, 19, -6)):
        assert _damping(v, f) >= target
        assert _damping(v, f) > measured
    # the predictor is what beats the pure-delay cap 1 - sin(w tau) = 51.8 % at 1 Hz (REFERENCE.md)
    assert _damping(v, 1.0) > 100 * (1 - math.sin(2 * math.pi * 0.08))
    assert design.params.valve_rated_flow_m3_s <= REQ.max_valve_rated_flow_m3_s * (1 + 1e-6)
    assert solved.outputs["hydraulic_power_kw"] == pytest.approx(design.hydraulic_power_w / 1e3, rel=1e-9)


def test_without_compensator_the_targets_are_out_of_reach():
    """REFERENCE.md: feedback through an 80 ms delay cannot damp a 1 Hz sine by more than
    1 - sin(w tau) = 51.8 %, below the 55 % target: the solver must not claim success, and the
    1 Hz damping target must be among the constraints it could not meet."""
    solved = codesign(SYSTEM, _case(compensator=ctl.NO_COMPENSATOR),
                      SolverOptions(max_iterations=150, max_wall_time_s=60.0), fallback=False)
    assert not solved.solved
    assert "roll damping at 1 Hz" in [c.name for c in solved.solve.violated]


def test_thesis_design_fails_naming_the_1_hz_target():
    """The thesis's controller on hyde's rig: 42.5 % at 1 Hz (sec. 5 measured 48 %), below 55 %."""
    v = verify(thesis_design(), REQ, (0.08,))
    failed = [c.requirement for c in v.failed]
    assert "roll damping at 1 Hz (delay 80 ms)" in failed
    assert "roll damping at 0.5 Hz (delay 80 ms)" not in failed  # 71.8 %


def test_spoiled_gain_fails_on_stability(feedforward):
    """Feedback gains x5: the loop through the 80 ms delay goes unstable; the verification must
    say so by name (the linearised closed loop's poles and its sensitivity peak)."""
    _, d, _ = feedforward
    g = d.gains.with_values(extend_s0_m2=5 * d.gains.extend_s0_m2, retract_s0_m2=5 * d.gains.retract_s0_m2)
    v = verify(CabinDesign(d.params, g, d.compensator, d.supply_pressure_pa), REQ, (0.08,))
    names = [c.requirement for c in v.failed]
    assert any(n.startswith("closed loop stable") for n in names)
    assert any(n.startswith("loop sensitivity peak") for n in names)


def test_spoiled_valve_fails_on_flow_and_damping(feedforward):
    """A 15 L/min valve (a sixth of the optimum's): the commands exceed the rating and the
    saturated valve cannot damp 0.5 Hz by 70 %."""
    _, d, _ = feedforward
    p = d.params.with_values(valve_rated_flow_m3_s=15 * LPM)
    v = verify(CabinDesign(p, d.gains, d.compensator, d.supply_pressure_pa), REQ, (0.08,))
    names = [c.requirement for c in v.failed]
    assert any(n.startswith("valve flow within rating") for n in names)
    assert "roll damping at 0.5 Hz (delay 80 ms)" in names


def test_result_round_trip_through_hyde_verify(feedforward, tmp_path, capsys):
    """The result file rebuilds the design: ``hyde verify`` certifies it (exit 0) and fails it once
    a value is spoiled inside its bounds (exit 1, naming the valve flow), and refuses one outside
    its bounds (exit 2, naming the field, the value and the range).  The certification runs on 5
    unseen records against a 0.5 target here (5 of 5 give a bound of 0.549): the round trip is
    what is tested, test_cabin_certify.py tests the certification."""
    few = ["--records", "5", "--target", "0.5", "--workers", "1"]  # one worker: no pool to start
    solved, _, _ = feedforward
    path = tmp_path / "result.json"
    path.write_text(json.dumps(result_data(SYSTEM, solved)))
    assert cli.main(["verify", str(path), *few]) == 0
    assert "CERTIFIED: 5/5 unseen records" in capsys.readouterr().out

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
    solved, _, _ = feedforward
    data = result_data(SYSTEM, Design(SYSTEM.name, CASE, dict(solved.values)))
    data["requirements"]["compensator"] = "kalman"
    path = tmp_path / "result.json"
    path.write_text(json.dumps(data))
    assert cli.main(["verify", str(path)]) == 2
    assert "[requirements] compensator = 'kalman' is not allowed; choose one of: none, smith, feedforward" in \
        capsys.readouterr().err
    data["requirements"]["compensator"] = "feedforward"
    data["parameters"]["cabin_mass_kg"] = -3.0
    path.write_text(json.dumps(data))
    assert cli.main(["verify", str(path)]) == 2
    assert "cabin_mass_kg = -3" in capsys.readouterr().err


def test_bad_inputs_name_field_value_and_range():
    with pytest.raises(ValueError, match=r"Requirements.command_fraction = 2 is out of range"):
        replace(REQ, command_fraction=2)
    with pytest.raises(ValueError, match=r"Requirements.objective = 'cost'"):
        replace(REQ, objective="cost")
    with pytest.raises(ValueError, match=r"Duty.delay_spread_ms = 10.5"):
        SYSTEM.Duty(delay_spread_ms=10.5)
    with pytest.raises(ValueError, match=r"max_roll_deg = 5 is below the 6 deg roll test at 0.5 Hz"):
        SYSTEM.variables(_case(max_roll_deg=5.0))
    short = SYSTEM.case(CabinParams(command_delay_s=0.01), duty=SYSTEM.Duty(delay_spread_ms=10))
    with pytest.raises(ValueError, match=r"duty.delay_spread_ms = 10 must be below the nominal delay"):
        SYSTEM.variables(short)


def test_cli_usage_errors_exit_2(capsys):
    assert cli.main(["optimize", "cabin", "--compensator", "kalman"]) == 2
    assert "--compensator: 'kalman' is not allowed; choose one of: none, smith, feedforward" in capsys.readouterr().err
    assert cli.main(["optimize", "cabin", "--delay-spread-ms", "80"]) == 2
    assert "--delay-spread-ms: 80 is out of range; allowed 0 to 50 ms" in capsys.readouterr().err
    assert cli.main(["optimize", "cabin", "--max-roll-deg", "5"]) == 2  # refused before any compute
    assert "requirements.max_roll_deg = 5 is below the 6 deg roll test at 0.5 Hz" in capsys.readouterr().err


def test_the_delay_is_designed_for_in_whole_milliseconds():
    """The simulation's delay buffer holds whole 1 ms steps: a calibrated 63.5 ms rig is designed
    and certified at 64 ms, the plant family at 54, 64 and 74 ms."""
    case = SYSTEM.case(CabinParams(command_delay_s=0.0635))
    assert case_delays(case) == (0.054, 0.064, 0.074)
    assert {round(1e3 * SYSTEM.record(case, seed)[0]) for seed in range(3001, 3101)} <= set(range(54, 75))


def test_the_relaxed_problem_puts_the_0_5_and_1_hz_targets_first():
    targets = {damping_label(0.5): TARGET_PRIORITY, damping_label(1.0): TARGET_PRIORITY,
               damping_label(1.5): 1.0, damping_label(2.0): 1.0}
    assert SYSTEM.relaxed_groups(SYSTEM.case(), [damping_label(2.0), "stroke"]) == targets
    # a solve that stopped against a limit (the calibrated rig's first solve: the extend valve flow)
    # relaxes the targets first and the limit only when no lower target makes it hold
    limit = SYSTEM.relaxed_groups(SYSTEM.case(), ["valve flow within rating (extend)"])
    assert limit == {**targets, "valve flow within rating (extend)": LIMIT_PRIORITY} and LIMIT_PRIORITY > TARGET_PRIORITY


def test_a_compromise_lowers_only_the_targets_the_relaxed_problem_missed():
    short = {damping_label(2.0): 0.2, damping_label(1.0): 0.0, "stroke": 0.01}
    relaxed = SYSTEM.compromise_case(CASE, short)
    assert (relaxed.requirements.damping_0_5_hz, relaxed.requirements.damping_1_hz) == (0.70, 0.55)
    assert relaxed.requirements.damping_2_hz == round(-0.2 - COMPROMISE_ALLOWANCE, 4)
    assert relaxed.parameters == CASE.parameters and relaxed.duty == CASE.duty
    assert SYSTEM.compromise_case(CASE, {"stroke": 0.01}) is None


def test_the_design_lines_name_the_compensator(feedforward):
    solved, design, _ = feedforward
    lines = SYSTEM.design_lines(CASE, solved.values)
    assert "disturbance feedforward" in lines[-1] and f"{design.hydraulic_power_w / 1e3:.1f} kW" in lines[0]
    assert SYSTEM.certification_note(CASE).startswith("certification covers the nominal rig")  # what "certified" covers
    assert design_values(design_of(CASE, solved.values)) == pytest.approx(solved.values)


@pytest.mark.slow
def test_the_default_80_plus_minus_10_ms_gives_a_certified_best_compromise(tmp_path, capsys):
    """Issue "Calibrate models ...", item 4: ``hyde optimize cabin`` with its defaults (feedforward,
    80 +- 10 ms, sec. 3.2.3): the 2 Hz no-amplification target cannot be met with 70 % at 0.5 Hz
    and 55 % at 1 Hz (the relaxed problem's least shortfall, about 22 points in the linear
    estimate at 90 ms), so the verdict is "cannot be met" (exit 3) and the best compromise meets
    the other targets on 50 unseen records.  About 4 min."""
    assert cli.main(["optimize", "cabin", "--out", str(tmp_path), "--workers", "1"]) == 3
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["verdict"]["verdict"] == CANNOT_BE_MET
    assert list(data["verdict"]["shortfalls"]) == ["roll damping at 2 Hz"]
    # README: short by 0.2455 of target + reserve (21.6 points below 0 in the linear estimate at 90 ms)
    assert data["verdict"]["shortfalls"]["roll damping at 2 Hz"]["value"] == pytest.approx(0.2455, abs=0.005)
    assert data["requirements"]["damping_2_hz"] == pytest.approx(-0.2505, abs=0.005)  # the compromise's target
    assert data["certification"]["passed"] and data["certification"]["records"] == 50
    tallies = {t["requirement"]: t for t in data["certification"]["requirements"]}
    assert tallies["roll damping at 0.5 Hz (unseen record)"]["worst_value"] >= 70.0
    assert tallies["roll damping at 1 Hz (unseen record)"]["worst_value"] >= 55.0
    assert "cannot be met" in capsys.readouterr().out
