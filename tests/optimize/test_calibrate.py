"""Calibration (optimize/calibrate.py, hyde calibrate) on a model with a known answer, bad data,
and the cabin rig's measured damping (seeds/003, sec. 4.2: 63 / 48 / 19 / -6 % at 0.5-2 Hz)."""
import json
import casadi as ca
import numpy as np
import pytest

from optimize.calibrate import DataError, FitParameter, fit, read_measurements
from design.contract.schema import tomllib
from studies import cli

COLUMNS = {"x": "s", "y": "-"}


def write(tmp_path, text):
    path = tmp_path / "data.csv"
    path.write_text(text)
    return path


def test_measurements_are_read_in_si_and_bad_files_are_named(tmp_path):
    data = read_measurements(write(tmp_path, "# a comment\nx [ms],y [%]\n10,50\n20,25\n"), COLUMNS)
    assert np.allclose(data["x"], [0.01, 0.02]) and np.allclose(data["y"], [0.5, 0.25])
    with pytest.raises(DataError, match=r"missing column 'y \[-\]'"):
        read_measurements(write(tmp_path, "x [s]\n1\n"), COLUMNS)
    with pytest.raises(DataError, match=r"column 'x': unit \[furlong\] does not parse as a time; allowed: s, ms"):
        read_measurements(write(tmp_path, "x [furlong],y [-]\n1,2\n"), COLUMNS)
    with pytest.raises(DataError, match=r"line 3, column 'y': nan is not a finite number"):
        read_measurements(write(tmp_path, "x [s],y [-]\n1,2\n2,nan\n"), COLUMNS)
    with pytest.raises(DataError, match=r"line 2, column 'x': 'one' is not a number"):
        read_measurements(write(tmp_path, "x [s],y [-]\none,2\n"), COLUMNS)


def test_the_fit_recovers_known_parameters_and_states_their_uncertainty():
    x = np.linspace(0.0, 1.0, 9)
    truth = {"a": 0.3, "b": 2.0}
    noise = np.random.default_rng(1).normal(0.0, 0.01, x.size)
    y = truth["a"] + truth["b"] * x ** 2 + noise
    params = [FitParameter("a", "", -5, 5, 1.0, "offset"), FitParameter("b", "", -5, 5, 1.0, "gain")]
    result = fit(params, lambda th: th["a"] + th["b"] * ca.DM(x) ** 2, y, np.full(x.size, 0.01), [f"{v:g}" for v in x])
    for name, value in truth.items():
        assert abs(result.estimates[name] - value) < result.half_widths[name]  # inside its 95 % interval
        assert result.half_widths[name] < 0.05
    assert result.correlation[0, 1] < -0.5  # offset and gain trade against each other on x >= 0
    assert np.allclose(result.residuals, result.predicted - y)


def test_too_few_points_for_the_parameters_is_one_line():
    params = [FitParameter(n, "", 0, 1, 0.5, n) for n in "abc"]
    with pytest.raises(DataError, match="2 measured points cannot fit 3 parameters; allowed: at least 4 points"):
        fit(params, lambda th: ca.vertcat(th["a"], th["b"] + th["c"]), np.array([0.1, 0.2]), np.ones(2), ["1", "2"])


def test_the_cabin_calibrated_to_the_thesis_measurements(tmp_path, capsys):
    """seeds/003 sec. 4.2: the rig damped 63 / 48 / 19 / -6 %.  Before calibration the nonlinear
    simulation of the thesis's controller gives 72 / 43 / 8 / -40 %; fitted (delay and valve gains,
    priors 80 +- 10 ms and the eq. 10-11 gains +- 20 %), the design model (linear, less the
    friction reversal's loss at each test's amplitude) meets every point within 5 points (the
    issue's tolerance, item 6), and so does the nonlinear simulation of the same controller on the
    fitted rig (67.7 / 45.3 / 21.3 / -7.0 %: worst 4.7 points, at 0.5 Hz).  Without the reversal
    loss in the fit it was 6.9 points low at 1 Hz."""
    assert cli.main(["calibrate", "cabin", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "calibration.json").read_text())
    points = report["points"]
    assert all(abs(p["fitted"] - p["measured"]) <= 0.05 for p in points)
    assert all(abs(p["simulated"] - p["measured"]) <= 0.05 for p in points)
    assert points[3]["simulated_before"] < -0.30 and points[3]["simulated"] > -0.12  # 2 Hz: 30 points closer
    delay = report["parameters"]["command_delay_s"]
    assert 0.05 < delay["estimate"] < 0.075 and delay["half_width_95"] < 0.02
    params = tomllib.loads((tmp_path / "calibrated_params.toml").read_text())
    assert set(params["parameters"]) == {"command_delay_s", "valve_extend_gain", "valve_retract_gain"}
    assert params["calibration"]["data"] == "shipped: cabin_roll_damping_measured.csv"
    assert (tmp_path / "calibration.png").is_file()
    out = capsys.readouterr().out
    assert "hyde: the model explains the data (p = 0.028 >= 0.01)" in out  # chi2 10.9 on 4 degrees of freedom
    # four tests cannot tell three parameters apart without the thesis's identification: the report
    # says which interval holds when, and gives the data alone's (the hull over its valleys)
    assert "THE PRIOR DOMINATES: the interval holds if the prior does, the data alone's whether or not" in out
    low, high = delay["interval_95_data_alone"]
    assert low < delay["interval_95"][0] and high > delay["interval_95"][1]
    config = tomllib.loads((tmp_path / "calibrated_config.toml").read_text())  # hyde optimize cabin --config
    assert config["parameters"] == params["parameters"] and config["calibration"]["converged"] is True
    duty = config["duty"]  # the fitted distribution each certification record draws the rig from (issue 25, item 7)
    low, high = delay["interval_95"]
    assert duty["rig_uncertainty"] == "fitted"
    assert duty["command_delay_sd_below_s"] == pytest.approx((delay["estimate"] - low) / 1.959964)
    assert duty["command_delay_sd_above_s"] == pytest.approx((high - delay["estimate"]) / 1.959964)
    assert duty["extend_retract_gain_correlation"] == pytest.approx(report["correlation"][1][2])
    assert report["fitted_distribution"]["parameters"]["valve_extend_gain"]["sd_above"] == pytest.approx(
        duty["valve_extend_gain_sd_above"])


def test_the_calibrated_config_is_checked_where_hyde_optimize_cabin_reads_it(tmp_path):
    """``hyde optimize cabin --config calibrated_config.toml`` (written by hyde calibrate cabin) takes
    the calibrated [parameters], the cabin System's Parameters table; the delay is designed for
    in whole milliseconds (the simulation's step)."""
    from design.contract.schema import ConfigError
    from design.systems.cabin_system import SYSTEM, case_delays
    from optimize import cabin_calibration
    from optimize.calibrate import config_text
    from studies import system_app

    parser = system_app.build_parser(SYSTEM, "hyde optimize cabin")
    good = tmp_path / cabin_calibration.CONFIG_FILE
    converged = {"system": "cabin", "data": "shipped", "data_sha256": "0" * 64, "status": "Solve_Succeeded",
                 "converged": True, "p_value": 0.5, "model_explains_data": True}
    good.write_text(config_text(cabin_calibration, {"command_delay_s": 0.0635, "valve_extend_gain": 0.65}, converged))
    case = system_app.case_from_args(SYSTEM, parser.parse_args(["--config", str(good)]))
    assert case.parameters.valve_extend_gain == 0.65 and case_delays(case) == (0.054, 0.064, 0.074)
    bad = tmp_path / "bad.toml"
    bad.write_text("[parameters]\nvalve_gain = 0.65\n")
    with pytest.raises(ConfigError, match="valve_gain"):
        system_app.case_from_args(SYSTEM, parser.parse_args(["--config", str(bad)]))
    with pytest.raises(ValueError, match="name = 'smsp' has no calibration; choose one of: cabin"):
        from studies.calibrate_app import run

        run(["smsp"])
