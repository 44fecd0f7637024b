"""Calibrated uncertainty carried into the cabin's certification (issue 25, item 7): hyde calibrate
cabin writes the fitted distribution of the delay and the valve gains as calibrated_config.toml's
[duty] (design/systems/cabin_system.py's Duty), and each certification record draws its rig from
it (design/fitted_draw.py); a file without it certifies the nominal rig, and says so."""
from __future__ import annotations

import numpy as np
import pytest

from design.contract.checks import Check
from optimize.certify import tally

from design.contract.schema import ConfigError
from design.systems import cabin_system
from design.systems.cabin_design import design_values, thesis_design
from design.systems.cabin_system import SYSTEM, record_rig
from optimize import cabin_calibration
from optimize.calibrate import Fit, config_text
from optimize.system_run import Design, load_design, result_data
from studies import system_app

CONVERGED = {"system": "cabin", "data": "shipped", "data_sha256": "0" * 64, "status": "Solve_Succeeded",
             "converged": True, "p_value": 0.5, "model_explains_data": True}
ESTIMATES = {"command_delay_s": 0.0605, "valve_extend_gain": 0.745, "valve_retract_gain": 0.735}
INTERVALS = {"command_delay_s": (0.0519, 0.0881), "valve_extend_gain": (0.2, 1.888), "valve_retract_gain": (0.2, 1.545)}
CORRELATION = np.array([[1.0, -0.47, 0.66], [-0.47, 1.0, -0.69], [0.66, -0.69, 1.0]])
THESIS = design_values(thesis_design())


def fitted() -> Fit:
    """A converged cabin fit with the shipped data's estimates, profile intervals and correlation."""
    n = len(ESTIMATES)
    return Fit(list(cabin_calibration.PARAMETERS), dict(ESTIMATES), dict.fromkeys(ESTIMATES, 0.01), CORRELATION,
               np.zeros(4), np.zeros(4), np.ones(4), [""] * 4, "Solve_Succeeded", 1, 1.0,
               intervals=dict(INTERVALS), extra={"nominal": [1.0] * n})


def case_of(tmp_path, text: str, name: str = "config.toml"):
    path = tmp_path / name
    path.write_text(text)
    parser = system_app.build_parser(SYSTEM, "hyde optimize cabin")
    return system_app.case_from_args(SYSTEM, parser.parse_args(["--config", str(path)]))


@pytest.fixture
def fitted_case(tmp_path):
    return case_of(tmp_path, config_text(cabin_calibration, ESTIMATES, CONVERGED, fitted()))


def test_the_calibrated_config_carries_the_fitted_distribution(fitted_case):
    duty = fitted_case.duty
    assert duty.rig_uncertainty == "fitted"
    assert duty.command_delay_sd_below_s == pytest.approx((0.0605 - 0.0519) / 1.959964)
    assert duty.command_delay_sd_above_s == pytest.approx((0.0881 - 0.0605) / 1.959964)
    assert duty.valve_extend_gain_sd_above == pytest.approx((1.888 - 0.745) / 1.959964)
    assert np.allclose(cabin_system.fitted_correlation(duty), CORRELATION)
    assert fitted_case.parameters.valve_extend_gain == 0.745  # the median: the design is for the fitted mean rig


def test_record_checks_see_the_rig_each_seed_draws(fitted_case, tmp_path, monkeypatch):
    """Under the fitted rig each seed's checks run another delay and valve gains (and the same
    on a second call); without the distribution every record runs the gains of [parameters]."""
    seen = []

    def capture(design, req, delay, amplitudes):
        seen.append((delay, design.params.valve_extend_gain, design.params.valve_retract_gain))
        return [], {}

    monkeypatch.setattr(cabin_system.chk, "record_checks", capture)
    seeds = range(3001, 3011)
    for seed in seeds:
        SYSTEM.record_checks(fitted_case, THESIS, seed)
    assert len(set(seen)) == len(seeds)
    drawn = [record_rig(fitted_case, s) for s in seeds]
    assert seen == [(d["command_delay_s"], d["valve_extend_gain"], d["valve_retract_gain"]) for d in drawn]
    assert all(abs(1e3 * d - round(1e3 * d)) < 1e-9 for d, _, _ in seen)  # whole ms: the simulation's step
    SYSTEM.record_checks(fitted_case, THESIS, 3001)
    assert seen[-1] == seen[0]

    seen.clear()
    nominal = case_of(tmp_path, config_text(cabin_calibration, ESTIMATES, CONVERGED), "nominal.toml")
    assert nominal.duty.rig_uncertainty == "nominal" and record_rig(nominal, 3001) == {}
    for seed in seeds:
        SYSTEM.record_checks(nominal, THESIS, seed)
    assert {(e, r) for _, e, r in seen} == {(0.745, 0.735)}


def test_the_output_and_the_result_file_say_what_certified_covers(fitted_case, tmp_path):
    line = SYSTEM.certification_note(fitted_case)
    assert line.startswith("certification covers the rig's fitted uncertainty: each record draws command_delay_s "
                           "60.5 ms (-4.4 / +14), valve_extend_gain 0.745 (-0.28 / +0.58), valve_retract_gain")
    assert "correlations -0.47, +0.66, -0.69" in line
    data = result_data(SYSTEM, Design("cabin", fitted_case, SYSTEM.initial_guess(fitted_case)))
    assert data["duty"]["rig_uncertainty"] == "fitted"
    one_record = tally([], [(3001, [Check("x", 1.0, 2.0, "-", True)])], 0.01, 0.95, 1)
    certified = result_data(SYSTEM, Design("cabin", fitted_case, THESIS, certification=one_record))
    assert certified["certification"]["covers"] == line  # result.json says what "certified" covers
    again = load_design(SYSTEM, data, "result.json").case  # hyde verify draws the same records
    assert again.duty == fitted_case.duty and record_rig(again, 3005) == record_rig(fitted_case, 3005)
    nominal = case_of(tmp_path, config_text(cabin_calibration, ESTIMATES, CONVERGED), "nominal.toml")
    assert SYSTEM.certification_note(nominal) == (
        "certification covers the nominal rig ([parameters], no fitted distribution): valve gains 0.745 / 0.735, "
        "command delay 60 +- 10 ms on every record")
    assert result_data(SYSTEM, Design("cabin", nominal, THESIS))["duty"]["rig_uncertainty"] == "nominal"


DUTY = config_text(cabin_calibration, ESTIMATES, CONVERGED, fitted())


@pytest.mark.parametrize("old, new, message", [
    ("valve_retract_gain_sd_above = ", "# ", r"Duty.valve_retract_gain_sd_above = 0.0 must be above 0 when "
                                             r"rig_uncertainty = 'fitted'"),
    ("command_delay_sd_below_s = ", "command_delay_sd_below_s = 0.0 # ", r"Duty.command_delay_sd_below_s = 0.0 must "
                                                                       r"be above 0"),
    ("valve_extend_gain_sd_below = ", "valve_extend_gain_sd_below = -0.1 # ", r"valve_extend_gain_sd_below = -0.1 "
                                                                             r"is out of range"),
    ("extend_retract_gain_correlation = ", "extend_retract_gain_correlation = 0.95 # ",
     r"Duty.delay_extend_gain_correlation, delay_retract_gain_correlation, extend_retract_gain_correlation = "
     r".* are not the correlations of any distribution"),
    ('rig_uncertainty = "fitted"', 'rig_uncertainty = "nominal"', r"Duty.command_delay_sd_below_s = .* describes a "
                                                                   r"fitted distribution but rig_uncertainty = 'nominal'"),
])
def test_a_malformed_distribution_is_refused_in_one_line_naming_the_field(tmp_path, old, new, message):
    assert old in DUTY
    with pytest.raises(ConfigError, match=message) as info:
        case_of(tmp_path, DUTY.replace(old, new, 1))
    assert len(str(info.value).splitlines()) == 1
