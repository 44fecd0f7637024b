"""The flexible-joint simulator on the system contract (design.systems.flexjoint_system, through
the one path optimize.system_run): it solves, its optimum is certified, spoiled designs fail the
right requirement, the result file round-trips through ``hyde verify``, bad input is refused with
a message naming the field, the value and the range.

Source of the thesis's numbers: seeds/001_7f3e0f2b8837aec4.txt, cited per test.  One solve is
shared by the module (a modest band, 5-8 Hz, about 10 s).
"""
import dataclasses
import json
import math

import numpy as np
import pytest

from design.contract.schema import ConfigError
from design.control.flexjoint_controllers import InverseCompensator, LeadInverseCompensator
from design.systems import flexjoint_model, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from design.systems.flexjoint_checks import measured_response, simulate, unseen_joint
from design.systems.flexjoint_model import MONITORED, THESIS_HARDWARE, hydraulic_power_w, linear_responses
from design.systems.flexjoint_system import SYSTEM, Duty, Parameters, Requirements, design_parts
from optimize.result_file import read_result_file
from optimize.system_run import certify_design, codesign, load_design, unchecked_assumptions
from studies import cli

MODEST = ["--max-frequency-hz", "8"]


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """``hyde optimize flexjoint --max-frequency-hz 8``: exit code and the result file."""
    out = tmp_path_factory.mktemp("flexjoint-opt")
    rc = cli.main(["optimize", "flexjoint", *MODEST, "--out", str(out), "--max-time", "120"])
    path = out / "result.json"
    return rc, path, json.loads(path.read_text())


@pytest.fixture(scope="module")
def design(solved):
    """(case, values) of the stored optimum."""
    _, path, _ = solved
    data, where = read_result_file(path)
    stored = load_design(SYSTEM, data, where)
    return stored.case, stored.values


def _failed(case, values):
    """The requirements the static checks (linearised band, the family's corners) fail."""
    return [c.requirement for c in SYSTEM.static_checks(case, values) if not c.passed]


def test_the_same_inputs_give_a_byte_identical_result_file(solved, tmp_path):
    """Issue 5, determinism: a second run of the same command writes the same bytes (the file
    holds no wall time, no date and no path)."""
    rc, path, _ = solved
    assert cli.main(["optimize", "flexjoint", *MODEST, "--out", str(tmp_path), "--max-time", "120"]) == rc
    assert (tmp_path / "result.json").read_bytes() == path.read_bytes()


def test_problem_solves_and_optimum_is_certified(solved):
    rc, _, data = solved
    assert rc == 0
    assert data["system"] == "flexjoint"
    assert data["solver"]["success"]
    assert data["verdict"]["verdict"] == "certified"
    names = [c["requirement"] for c in data["verification"]["checks"]]
    for requirement in ("amplitude error over the band", "phase lag over the band", "lead ratio",
                        "amplitude error at the joint resonances", "phase lag at the joint resonances",
                        "amplitude error at the joint's resonance", "phase lag at the joint's resonance",
                        "peak load pressure / motor rating", "peak load pressure / valve rating",
                        "peak command / D/A range", "peak valve command / supply", "peak valve pressure / supply",
                        "peak accelerometer / A/D range"):
        assert any(n.startswith(requirement) for n in names), requirement
    assert any("dead zone +-1.3 bar" in n for n in names)  # the corners run with the dead zone on


def test_optimum_uses_less_power_than_the_thesis_rig(solved):
    """The thesis's rig: 902 cm^3/s at 86.25 bar = 7.78 kW (Table 4.1, sec. 4.2).  A 5-8 Hz family
    needs far less; the bound is loose (half) because the exact figure is hyde's own result."""
    _, _, data = solved
    assert hydraulic_power_w(THESIS_HARDWARE) == pytest.approx(902e-6 * 86.25e5)
    assert data["outputs"]["hydraulic_power_w"] < 0.5 * hydraulic_power_w(THESIS_HARDWARE)


def test_every_constraint_group_is_reverified_by_a_check(design):
    """Issue 23 item 4: each group's ``checked_by`` names a requirement the static or record checks report."""
    case, values = design
    from design.contract.variables import VariableSet

    groups = SYSTEM.model(case, VariableSet(SYSTEM.variables(case)).symbols()).constraints
    checks = SYSTEM.static_checks(case, values) + SYSTEM.record_checks(case, values, case.duty.verify_seed)
    assert all(g.checked_by for g in groups.groups)
    assert unchecked_assumptions(groups, checks) == []


def test_compensator_gain_five_times_fails_amplitude_and_command(design):
    """C(s) x 5 (its model gain K / 5): +14 dB, so the amplitude checks fail and the command
    overflows the D/A; a gain does not move the phase, so the linear phase check still passes."""
    case, values = design
    spoiled = {**values, "comp_gain_s": values["comp_gain_s"] / 5.0}
    failed = _failed(case, spoiled)
    assert any(f.startswith("amplitude error over the band") for f in failed)
    assert any(f.startswith("amplitude error at the joint resonances") for f in failed)
    assert any(f.startswith("peak command / D/A range") for f in failed)
    assert not any(f.startswith("phase lag over the band") for f in failed)
    amp = next(c for c in SYSTEM.static_checks(case, spoiled) if c.requirement.startswith("amplitude error over the band"))
    assert amp.measured == pytest.approx(20 * math.log10(5.0), abs=1.0)


def test_valve_pressure_rating_ten_times_too_small_fails_tracking(design):
    """A valve rated for a tenth of the pressure: K_v = P_r / 10 mA (Table 4.1) drops 20 dB and the
    droop R_q = P_r / Q_r with it, so amplitude and phase leave the band; the load pressure falls
    with the gain, so the pressure ratings are not what fails."""
    case, values = design
    failed = _failed(case, {**values, "valve_rated_pressure_pa": values["valve_rated_pressure_pa"] / 10.0})
    assert any(f.startswith("amplitude error over the band") for f in failed)
    assert any(f.startswith("phase lag over the band") for f in failed)
    assert not any(f.startswith("peak load pressure") for f in failed)


def test_supply_pressure_three_times_too_low_fails_only_in_the_nonlinear_loop(design):
    """A third of the supply: the linear model (saturations inactive at rest) still meets the band,
    but the valve is asked for more than P_s (sec. 4.2) and the saturated loop leaves the spec."""
    case, values = design
    failed = _failed(case, {**values, "supply_pressure_pa": values["supply_pressure_pa"] / 3.0})
    assert any(f.startswith("peak valve command / supply") for f in failed)
    assert any(f.startswith("amplitude error at the joint resonances") for f in failed)
    assert not any("linearised loop" in f for f in failed)


def test_valve_flow_ten_times_too_small_fails(design):
    """A valve of a tenth of the flow (its bandwidth follows by the size rule): the droop R_q = P_r /
    Q_r grows tenfold and takes the motor's speed away (eq. 3.2's damping beta), so the tracking
    amplitude drops out of spec."""
    case, values = design
    failed = _failed(case, {**values, "valve_no_load_flow_m3_s": values["valve_no_load_flow_m3_s"] / 10.0})
    assert any(f.startswith("amplitude error") for f in failed)


def test_hyde_verify_round_trip(solved, capsys):
    rc, path, _ = solved
    capsys.readouterr()
    assert cli.main(["verify", str(path)]) == 0
    out = capsys.readouterr().out
    assert "CERTIFIED" in out and "hydraulic power" in out


def test_hyde_verify_fails_a_spoiled_result_file(solved, tmp_path, capsys):
    _, path, data = solved
    spoiled = json.loads(json.dumps(data))
    spoiled["design"]["comp_gain_s"]["value"] /= 5.0
    target = tmp_path / "spoiled.json"
    target.write_text(json.dumps(spoiled))
    capsys.readouterr()
    assert cli.main(["verify", str(target)]) == 1
    assert "FAIL  amplitude error over the band" in capsys.readouterr().out


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["requirements"].__setitem__("max_frequency_hz", 500.0),
     ["requirements", "max_frequency_hz", "500", "100"]),
    (lambda d: d["requirements"].__setitem__("damping_low", "low"), ["damping_low", "'low'", "number"]),
    (lambda d: d["requirements"].__setitem__("wobble", 1.0), ["wobble"]),
    (lambda d: d["parameters"].__setitem__("link_inertia_kg_m2", -1.0), ["parameters", "link_inertia_kg_m2", "-1"]),
    (lambda d: d["duty"].__setitem__("dt_s", 0.5), ["duty", "dt_s", "0.5"]),
    (lambda d: d["design"]["supply_pressure_pa"].__setitem__("value", 1e9), ["design.supply_pressure_pa", "out of range"]),
    (lambda d: d.pop("requirements"), ["requirements"]),
])
def test_bad_result_file_is_refused_naming_the_field(solved, tmp_path, capsys, edit, words):
    _, _, data = solved
    bad = json.loads(json.dumps(data))
    edit(bad)
    target = tmp_path / "bad.json"
    target.write_text(json.dumps(bad))
    assert cli.main(["verify", str(target)]) == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("make, pattern", [
    (lambda: Requirements(max_frequency_hz=150.0), r"Requirements\.max_frequency_hz = 150\.0 is out of range; allowed "
                                                   r"0\.1 to 100 Hz"),
    (lambda: Requirements(damping_low=0.3), r"Requirements\.damping_high = 0\.2 is below damping_low = 0\.3; allowed: "
                                            r"damping_high >= damping_low"),
    (lambda: Requirements(tracked_signal="raw"), r"Requirements\.tracked_signal = 'raw'"),
    (lambda: Requirements(max_dead_band_fraction=0.9), r"Requirements\.max_dead_band_fraction = 0\.9 is out of range"),
    (lambda: SYSTEM.model(SYSTEM.case(requirements=Requirements(max_dead_band_fraction=0.2)),
                          SYSTEM.initial_guess(SYSTEM.case())),
     r"Requirements\.max_dead_band_fraction = 0\.2 loses .* dB in the dead zone, more than the amplitude band"),
    (lambda: Duty(dt_s=0.01), r"Duty\.dt_s = 0\.01 is out of range"),
    (lambda: Parameters(valve_size_exponent=3.0), r"Parameters\.valve_size_exponent = 3\.0 is out of range; allowed 0 to 2"),
    (lambda: LeadInverseCompensator(gain_s=-1.0), r"LeadInverseCompensator\.gain_s = -1\.0 is outside"),
])
def test_bad_input_names_field_value_and_range(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_cli_usage_error_exit_code(tmp_path, capsys):
    assert cli.main(["optimize", "flexjoint", "--max-frequency-hz", "3", "--out", str(tmp_path)]) == 2
    assert "max_frequency_hz = 3.0 is below min_frequency_hz = 5.0" in capsys.readouterr().err


def test_nonlinear_measurement_equals_linear_model_without_dead_zone(design):
    """With the dead zone off and no limit reached, the Fourier ratio of the nonlinear simulation
    at a joint's resonance is the linearised T(jw) of the optimiser: within 0.05 dB and 0.5 deg
    (RK4 at 0.25 ms and a record settled to 1 %)."""
    case, values = design
    sim, comp = design_parts(case, values)
    req0 = dataclasses.replace(case.requirements, motor_dead_band_pa=0.0)
    gen = FlexJointParams.from_frequency(8.0, 0.1)
    tr = simulate(gen, sim, comp, req0, 4.6 / (2 * np.pi * 8.0 * 0.1), case.duty.dt_s, single_pulse=True)
    w = 2 * np.pi * np.array([7.2, 8.0])
    ratio = measured_response(tr, w)
    amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, comp), w)
    assert 20 * np.log10(np.abs(ratio)) == pytest.approx(amp, abs=0.05)
    assert -np.degrees(np.angle(ratio)) == pytest.approx(lag, abs=0.5)


def test_verification_loop_agrees_with_the_tracking_simulator():
    """Two simulators built on the same physics: the checks' loop with the thesis's
    (s + 15.71)/(0.8 s) written as a LeadInverseCompensator (lead off) against
    design.systems.flexjoint_tracking's, Table 5.1's case at 10 Hz, zeta 0.1: MSE within 1 %
    (RK4 at 0.25 ms against 1 ms)."""
    tuned = InverseCompensator.tuned()
    comp = LeadInverseCompensator(tuned.gain_s, tuned.time_constant_s, 0.0, 1e-3, 1e-3)
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    req = Requirements(max_frequency_hz=15.0, motor_dead_band_pa=0.0)
    tr = simulate(gen, THESIS_HARDWARE, comp, req)
    mine = flexjoint_tracking.mean_squared_error(tr["t"], tr["error_v"])
    theirs = flexjoint_tracking.tracking_mse(gen, THESIS_HARDWARE, tuned)
    assert mine == pytest.approx(theirs, rel=0.01)


def test_optimiser_peaks_match_the_simulated_ones(design):
    """The NLP bounds the peaks of the linear loop sampled at 3 ms; the checks measure the
    nonlinear loop at 0.25 ms.  With the dead zone off and no limit reached they agree within
    3 % (a crest sampled every 3 ms, 42 samples a period at 8 Hz, is within 0.3 % of the true one;
    the peaks stay below every limit, so the two loops differ only in their time steps)."""
    case, values = design
    sim, comp = design_parts(case, values)
    req0 = dataclasses.replace(case.requirements, motor_dead_band_pa=0.0)
    joint = (8.0, 0.05)
    lin = linear_responses(sim, comp, req0, [joint])[joint]
    tr = simulate(FlexJointParams.from_frequency(*joint), sim, comp, req0, 2.0, case.duty.dt_s)
    for signal in ("load_pressure_pa", "command_v", "raw_v"):
        k = MONITORED.index(signal)
        assert np.max(np.abs(lin[k])) == pytest.approx(np.max(np.abs(tr[signal])), rel=0.03), signal


def test_optimum_does_not_depend_on_the_variable_scales(solved, design):
    """Every nominal scale x 3: the same optimum (hydraulic power within 1e-5, each variable within
    1e-4 of its range; Ipopt's tolerance 1e-6 on the scaled problem)."""
    _, _, data = solved
    case, _ = design

    class Rescaled(type(SYSTEM)):
        def variables(self, case):
            return [dataclasses.replace(v, nominal=3.0 * v.nominal) for v in super().variables(case)]

    system = Rescaled()
    outcome = codesign(system, case)
    assert outcome.solved
    assert outcome.outputs["hydraulic_power_w"] == pytest.approx(data["outputs"]["hydraulic_power_w"], rel=1e-5)
    for v in system.variables(case):
        assert abs(outcome.values[v.name] - data["design"][v.name]["value"]) <= 1e-4 * (v.upper - v.lower), v.name


def test_the_optimum_is_certified_on_unseen_joints_of_the_band(solved, design):
    """Issue "Calibrate models ...", item 5: beside the family's corners, the certification runs on
    50 joints drawn uniformly from the band (5-8 Hz) and the damping range (0.05-0.2), with the
    exact (Clopper-Pearson) bound; the same seeds give the same verdict."""
    _, _, data = solved
    cert = data["certification"]
    assert cert["passed"] and cert["every_requirement"]["passed"] == cert["records"] == 50
    assert cert["every_requirement"]["lower_bound"] > 0.94
    assert data["verdict"]["certification_seeds"] == list(range(2001, 2051))
    case, values = design
    f_n, zeta, inverse = unseen_joint(case.requirements, 2001)
    assert 5.0 <= f_n <= 8.0 and 0.05 <= zeta <= 0.2 and inverse == 0.0  # no inverse by default
    again = certify_design(SYSTEM, case, values, 29)
    assert [t.worst_value for t in again.tallies] == pytest.approx(
        [t.worst_value for t in certify_design(SYSTEM, case, values, 29).tallies])


def test_the_certification_target_is_the_one_asked_for(design):
    """--target reaches the flexjoint's certification: 5 records can certify 0.5 (5 of 5 give
    0.549) but not the default 0.9, which needs 29."""
    case, values = design
    assert certify_design(SYSTEM, case, values, 5, target=0.5).target == 0.5
    with pytest.raises(ValueError, match="records = 5 cannot certify a pass probability of 0.9"):
        certify_design(SYSTEM, case, values, 5)


def test_the_family_and_the_rows_follow_the_band():
    """The family's natural frequencies are the band edges and the multiples of 5 Hz inside (Table
    5.1's 5, 10, 15 Hz); the NLP holds one peak row per joint of the family at the damping extremes."""
    assert Requirements().frequencies_hz() == (5.0, 10.0, 15.0)
    assert Requirements(max_frequency_hz=8.0).frequencies_hz() == (5.0, 8.0)
    assert Requirements(max_frequency_hz=18.0).frequencies_hz() == (5.0, 10.0, 15.0, 18.0)
    case = SYSTEM.case(requirements=Requirements(max_frequency_hz=12.0))
    from design.contract.variables import VariableSet

    cons = SYSTEM.model(case, VariableSet(SYSTEM.variables(case)).symbols()).constraints
    motor = next(g for g in cons.groups if g.name == "peak load pressure / motor rating")
    assert motor.labels == [f"{f:g} Hz, zeta {z:g}" for f in (5, 10, 12) for z in (0.05, 0.2)]
    assert flexjoint_model.response_dt_s(case.requirements) == pytest.approx(3e-3)


def test_a_config_file_sets_parameters_and_is_checked(tmp_path):
    """--config FILE sets the fixed hardware (here the motor's rating, Table 4.2's 69 bar doubled);
    an unknown key is refused naming the section and the key."""
    from studies import system_app

    good = tmp_path / "flex.toml"
    good.write_text("[parameters]\nmotor_rated_pressure_pa = 138e5\n[requirements]\nmotor_dead_band_pa = 1.38e5\n")
    args = system_app.build_parser(SYSTEM, "hyde optimize flexjoint").parse_args(["--config", str(good)])
    case = system_app.case_from_args(SYSTEM, args)
    assert case.parameters.simulator().motor_rated_pressure_pa == 138e5
    assert case.requirements.motor_dead_band_pa == 1.38e5
    bad = tmp_path / "bad.toml"
    bad.write_text("[parameters]\nwobble = 1.0\n")
    args = system_app.build_parser(SYSTEM, "hyde optimize flexjoint").parse_args(["--config", str(bad)])
    with pytest.raises(ConfigError, match="wobble"):
        system_app.case_from_args(SYSTEM, args)


def test_the_default_band_with_the_rigs_dead_zone_cannot_be_met_and_says_by_how_much(tmp_path, capsys):
    """Issue 23, done when: ``hyde optimize flexjoint`` with no options (5-15 Hz, the rig's 1.3 bar
    dead zone, no inverse) ends "cannot be met" (exit 3), naming the requirement and its shortfall:
    the 15 Hz, zeta 0.05 joint's peak load pressure, 0.95 + 0.184 of the motor's 69 bar rating
    (Table 4.2; before the one path it ended Infeasible_Problem_Detected at 1.139).  The README
    states the same figure."""
    from pathlib import Path

    assert cli.main(["optimize", "flexjoint", "--out", str(tmp_path)]) == 3
    verdict = json.loads((tmp_path / "result.json").read_text())["verdict"]
    assert verdict["verdict"] == "cannot be met"
    assert list(verdict["shortfalls"]) == ["peak load pressure / motor rating"]
    short = verdict["shortfalls"]["peak load pressure / motor rating"]["value"]
    assert short == pytest.approx(0.184, abs=0.005)
    assert "peak load pressure / motor rating short by" in capsys.readouterr().out
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert f"short by {short:.3f} of the motor's 69 bar rating" in readme
