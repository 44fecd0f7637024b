"""The flexible-joint simulator as a co-design problem (optimize.flexjoint, optimize.flexjoint_verify,
studies.flexjoint_app): it solves, its optimum passes the nonlinear verification, spoiled designs
fail the right requirement, the result file round-trips through ``hyde verify``, bad input is
refused with a message naming the field, the value and the range.

Source of the thesis's numbers: seeds/001_7f3e0f2b8837aec4.txt, cited per test.  One solve is
shared by the module (a modest band, 5-8 Hz, about 10 s).
"""
import dataclasses
import json
import math

import numpy as np
import pytest

from design.control.flexjoint_controllers import InverseCompensator
from design.systems import flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from optimize.flexjoint import (
    THESIS_HARDWARE, FlexJointProblem, FlexJointRequirements, LeadInverseCompensator, ValveSizeRule,
    hydraulic_power_w, linear_responses, optimize, split_values,
)
from optimize.flexjoint_verify import VerificationSettings, measured_response, simulate, verify
from studies import cli
from studies.flexjoint_app import load_result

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
    _, path, _ = solved
    problem, values, settings, _ = load_result(path)
    sim, comp = split_values(values, problem.params, problem.rule)
    return problem.requirements, sim, comp, settings


def _failed(v):
    return [c.requirement for c in v.failed]


def test_the_same_inputs_give_a_byte_identical_result_file(solved, tmp_path):
    """Issue 5, determinism: a second run of the same command writes the same bytes (the file
    holds no wall time, no date and no path)."""
    rc, path, _ = solved
    assert cli.main(["optimize", "flexjoint", *MODEST, "--out", str(tmp_path), "--max-time", "120"]) == rc
    assert (tmp_path / "result.json").read_bytes() == path.read_bytes()


def test_problem_solves_and_optimum_passes_verification(solved):
    rc, _, data = solved
    assert rc == 0
    assert data["system"] == "flexjoint"
    assert data["solver"]["success"]
    assert data["verification"]["passed"]
    names = [c["requirement"] for c in data["verification"]["checks"]]
    for requirement in ("amplitude error over the band", "phase lag over the band",
                        "amplitude error at the joint resonances", "phase lag at the joint resonances",
                        "peak load pressure / motor rating", "peak load pressure / valve rating",
                        "peak command / D/A range", "peak valve command / supply", "peak valve pressure / supply",
                        "peak accelerometer / A/D range"):
        assert sum(n.startswith(requirement) for n in names) == 1, requirement
    assert any("dead zone +-1.3 bar" in n for n in names)  # the verification runs with the dead zone on


def test_optimum_uses_less_power_than_the_thesis_rig(solved):
    """The thesis's rig: 902 cm^3/s at 86.25 bar = 7.78 kW (Table 4.1, sec. 4.2).  A 5-8 Hz family
    needs far less; the bound is loose (half) because the exact figure is hyde's own result."""
    _, _, data = solved
    assert hydraulic_power_w(THESIS_HARDWARE) == pytest.approx(902e-6 * 86.25e5)
    assert data["outputs"]["hydraulic_power_w"] < 0.5 * hydraulic_power_w(THESIS_HARDWARE)


def test_compensator_gain_five_times_fails_amplitude_and_command(design):
    """C(s) x 5 (its model gain K / 5): +14 dB, so the amplitude checks fail and the command
    overflows the D/A; a gain does not move the phase, so the linear phase check still passes."""
    req, sim, comp, settings = design
    v = verify(sim, dataclasses.replace(comp, gain_s=comp.gain_s / 5.0), req, settings)
    failed = _failed(v)
    assert any(f.startswith("amplitude error over the band") for f in failed)
    assert any(f.startswith("amplitude error at the joint resonances") for f in failed)
    assert any(f.startswith("peak command / D/A range") for f in failed)
    assert not any(f.startswith("phase lag over the band") for f in failed)
    amp = next(c for c in v.checks if c.requirement.startswith("amplitude error over the band"))
    assert amp.measured == pytest.approx(20 * math.log10(5.0), abs=1.0)


def test_valve_pressure_rating_ten_times_too_small_fails_tracking(design):
    """A valve rated for a tenth of the pressure: K_v = P_r / 10 mA (Table 4.1) drops 20 dB and the
    droop R_q = P_r / Q_r with it, so amplitude and phase leave the band; the load pressure falls
    with the gain, so the pressure ratings are not what fails."""
    req, sim, comp, settings = design
    v = verify(sim.with_values(valve_rated_pressure_pa=sim.valve_rated_pressure_pa / 10.0), comp, req, settings)
    failed = _failed(v)
    assert any(f.startswith("amplitude error over the band") for f in failed)
    assert any(f.startswith("phase lag over the band") for f in failed)
    assert not any(f.startswith("peak load pressure") for f in failed)


def test_supply_pressure_three_times_too_low_fails_only_in_the_nonlinear_loop(design):
    """A third of the supply: the linear model (saturations inactive at rest) still meets the band,
    but the valve is asked for more than P_s (sec. 4.2) and the saturated loop leaves the spec."""
    req, sim, comp, settings = design
    v = verify(sim.with_values(supply_pressure_pa=sim.supply_pressure_pa / 3.0), comp, req, settings)
    failed = _failed(v)
    assert any(f.startswith("peak valve command / supply") for f in failed)
    assert any(f.startswith("amplitude error at the joint resonances") for f in failed)
    assert not any("linearised loop" in f for f in failed)


def test_valve_flow_ten_times_too_small_fails(design):
    """A valve of a tenth of the flow: the droop R_q = P_r / Q_r grows tenfold and takes the
    motor's speed away (eq. 3.2's damping beta), so the tracking amplitude drops out of spec."""
    req, sim, comp, settings = design
    small = sim.with_values(valve_no_load_flow_m3_s=sim.valve_no_load_flow_m3_s / 10.0,
                            valve_natural_frequency_hz=ValveSizeRule().bandwidth_hz(sim.valve_no_load_flow_m3_s / 10.0))
    failed = _failed(verify(small, comp, req, settings))
    assert any(f.startswith("amplitude error") for f in failed)


def test_hyde_verify_round_trip(solved, capsys):
    rc, path, _ = solved
    assert cli.main(["verify", str(path)]) == 0
    out = capsys.readouterr().out
    assert "verification: PASSED" in out and "hydraulic power" in out


def test_hyde_verify_fails_a_spoiled_result_file(solved, tmp_path, capsys):
    _, path, data = solved
    spoiled = json.loads(json.dumps(data))
    spoiled["design"]["comp_gain_s"]["value"] /= 5.0
    target = tmp_path / "spoiled.json"
    target.write_text(json.dumps(spoiled))
    assert cli.main(["verify", str(target)]) == 1
    assert "FAIL  amplitude error over the band" in capsys.readouterr().out


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["requirements"].__setitem__("max_frequency_hz", 500.0),
     ["requirements", "max_frequency_hz", "500", "allowed range"]),
    (lambda d: d["requirements"].__setitem__("damping_low", "low"), ["requirements.damping_low", "'low'", "number"]),
    (lambda d: d["requirements"].__setitem__("wobble", 1.0), ["requirements.wobble", "not a field"]),
    (lambda d: d["parameters"]["simulator"].__setitem__("supply_pressure_pa", -1.0),
     ["parameters.simulator", "supply_pressure_pa", "-1", "allowed range"]),
    (lambda d: d["parameters"]["verification"].__setitem__("dt_s", 0.5), ["parameters.verification", "dt_s", "0.5"]),
    (lambda d: d["design"]["supply_pressure_pa"].__setitem__("value", 1e9), ["design.supply_pressure_pa", "out of range"]),
    (lambda d: d.pop("requirements"), ["missing field 'requirements'"]),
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
    (lambda: FlexJointRequirements(max_frequency_hz=150.0),
     r"FlexJointRequirements\.max_frequency_hz = 150\.0 is outside the allowed range \(5, 100\]"),
    (lambda: FlexJointRequirements(damping_low=0.3), r"FlexJointRequirements\.damping_high = 0\.2 is outside the allowed "
                                                     r"range \[0\.3, 1\]"),
    (lambda: FlexJointRequirements(tracked_signal="raw"), r"tracked_signal = 'raw' is not allowed; choose one of"),
    (lambda: FlexJointRequirements(max_dead_band_fraction=0.9),
     r"max_dead_band_fraction = 0\.9 is outside the allowed range \(0, 0\.3\]"),
    (lambda: FlexJointProblem(requirements=FlexJointRequirements(max_dead_band_fraction=0.2)).build(),
     r"FlexJointRequirements\.max_dead_band_fraction = 0\.2 loses .* dB in the dead zone, more than the amplitude band"),
    (lambda: VerificationSettings(dt_s=0.01), r"VerificationSettings\.dt_s = 0\.01 is outside the allowed range"),
    (lambda: ValveSizeRule(exponent=3.0), r"ValveSizeRule\.exponent = 3\.0 is outside the allowed range \[0, 2\]"),
    (lambda: LeadInverseCompensator(gain_s=-1.0), r"LeadInverseCompensator\.gain_s = -1\.0 is outside"),
    (lambda: FlexJointProblem(bounds={"pump": (0, 1)}).variables(), r"bounds: 'pump' is not a decision variable"),
    (lambda: FlexJointProblem(bounds={"supply_pressure_pa": (1e5, 2e5)}).variables(),
     r"bounds: supply_pressure_pa = \(100000, 200000\) is out of range; allowed 2e\+06 <= lower"),
])
def test_bad_input_names_field_value_and_range(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_cli_usage_error_exit_code(tmp_path, capsys):
    assert cli.main(["optimize", "flexjoint", "--max-frequency-hz", "3", "--out", str(tmp_path)]) == 2
    assert "max_frequency_hz = 3.0 is outside the allowed range" in capsys.readouterr().err


def test_nonlinear_measurement_equals_linear_model_without_dead_zone(design):
    """With the dead zone off and no limit reached, the Fourier ratio of the nonlinear simulation
    at a joint's resonance is the linearised T(jw) of the optimiser: within 0.05 dB and 0.5 deg
    (RK4 at 0.25 ms and a record settled to 1 %)."""
    req, sim, comp, settings = design
    req0 = dataclasses.replace(req, motor_dead_band_pa=0.0)
    gen = FlexJointParams.from_frequency(8.0, 0.1)
    tr = simulate(gen, sim, comp, req0, 4.6 / (2 * np.pi * 8.0 * 0.1), settings, single_pulse=True)
    w = 2 * np.pi * np.array([7.2, 8.0])
    ratio = measured_response(tr, w)
    amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, comp), w)
    assert 20 * np.log10(np.abs(ratio)) == pytest.approx(amp, abs=0.05)
    assert -np.degrees(np.angle(ratio)) == pytest.approx(lag, abs=0.5)


def test_verification_loop_agrees_with_the_tracking_simulator():
    """Two simulators built on the same physics: the verification's loop with the thesis's
    (s + 15.71)/(0.8 s) written as a LeadInverseCompensator (lead off) against
    design.systems.flexjoint_tracking's, Table 5.1's case at 10 Hz, zeta 0.1: MSE within 1 %
    (RK4 at 0.25 ms against 1 ms)."""
    tuned = InverseCompensator.tuned()
    comp = LeadInverseCompensator(tuned.gain_s, tuned.time_constant_s, 0.0, 1e-3, 1e-3)
    gen = FlexJointParams.from_frequency(10.0, 0.1)
    req = FlexJointRequirements(max_frequency_hz=15.0, motor_dead_band_pa=0.0)
    tr = simulate(gen, THESIS_HARDWARE, comp, req)
    mine = flexjoint_tracking.mean_squared_error(tr["t"], tr["error_v"])
    theirs = flexjoint_tracking.tracking_mse(gen, THESIS_HARDWARE, tuned)
    assert mine == pytest.approx(theirs, rel=0.01)


def test_optimiser_peaks_match_the_simulated_ones(design):
    """The NLP bounds the peaks of the linear loop sampled at 3 ms; the verification measures the
    nonlinear loop at 0.25 ms.  With the dead zone off and no limit reached they agree within
    3 % (a crest sampled every 3 ms, 42 samples a period at 8 Hz, is within 0.3 % of the true one;
    the peaks stay below every limit, so the two loops differ only in their time steps)."""
    req, sim, comp, settings = design
    req0 = dataclasses.replace(req, motor_dead_band_pa=0.0)
    joint = (8.0, 0.05)
    lin = linear_responses(sim, comp, req0, [joint])[joint]
    from optimize.flexjoint import MONITORED

    tr = simulate(FlexJointParams.from_frequency(*joint), sim, comp, req0, 2.0, settings)
    for signal in ("load_pressure_pa", "command_v", "raw_v"):
        k = MONITORED.index(signal)
        assert np.max(np.abs(lin[k])) == pytest.approx(np.max(np.abs(tr[signal])), rel=0.03), signal


def test_optimum_does_not_depend_on_the_variable_scales(solved):
    """Every nominal scale x 3: the same optimum (hydraulic power within 1e-5, each variable within
    1e-4 of its range; Ipopt's tolerance 1e-6 on the scaled problem)."""
    _, _, data = solved

    class Rescaled(FlexJointProblem):
        def variables(self):
            return [dataclasses.replace(v, nominal=3.0 * v.nominal) for v in super().variables()]

    problem = Rescaled(requirements=FlexJointRequirements(max_frequency_hz=8.0))
    outcome = optimize(problem)
    assert outcome.success
    assert outcome.outputs["hydraulic_power_w"] == pytest.approx(data["outputs"]["hydraulic_power_w"], rel=1e-5)
    for v in problem.variables():
        assert abs(outcome.solve.values[v.name] - data["design"][v.name]["value"]) <= 1e-4 * (v.upper - v.lower), v.name


def test_the_optimum_is_certified_on_unseen_joints_of_the_band(solved, design):
    """Issue "Calibrate models ...", item 5: beside the family's corners, the verification runs on
    50 joints drawn uniformly from the band (5-8 Hz) and the damping range (0.05-0.2), with the
    exact (Clopper-Pearson) bound; the same seeds give the same verdict."""
    from optimize.flexjoint_verify import certify_design, unseen_joint

    _, _, data = solved
    cert = data["certification"]
    assert cert["passed"] and cert["every_requirement"]["passed"] == cert["records"] == 50
    assert cert["every_requirement"]["lower_bound"] > 0.94
    req, sim, comp, settings = design
    f_n, zeta, inverse = unseen_joint(req, 2001)
    assert 5.0 <= f_n <= 8.0 and 0.05 <= zeta <= 0.2 and inverse == 0.0  # no inverse by default
    again = certify_design(sim, comp, req, settings, 29)
    assert [t.worst_value for t in again.tallies] == pytest.approx(
        [t.worst_value for t in certify_design(sim, comp, req, settings, 29).tallies])


def test_the_certification_target_is_the_one_asked_for(design):
    """--target reaches the flexjoint's certification: 5 records can certify 0.5 (5 of 5 give
    0.549) but not the default 0.9, which needs 29."""
    from optimize.flexjoint_verify import certify_design

    req, sim, comp, settings = design
    assert certify_design(sim, comp, req, settings, 5, target=0.5).target == 0.5
    with pytest.raises(ValueError, match="records = 5 cannot certify a pass probability of 0.9"):
        certify_design(sim, comp, req, settings, 5)
