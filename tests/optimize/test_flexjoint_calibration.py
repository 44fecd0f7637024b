"""hyde calibrate flexjoint: the simulator fitted to the rig's tracking errors, seeds/001 Table 5.1.

Table 5.1 (MSE [V^2], 1.4-2.0 s, zeta 0.1): compensation by (s + 15.71)/(0.8 s) RAISED the MSE at
5 / 10 / 15 Hz (0.162 -> 0.240, 0.253 -> 0.321, 0.238 -> 0.276).  Fitted to all twelve rows (dead
band, valve bandwidth and gain with the thesis's priors, a noise floor; sigma 0.015 V^2 assumed)
the model still predicts that compensation LOWERS it (-0.063 / -0.039 / -0.013 V^2), misses by up
to 0.10 V^2 and pulls the valve 3-4 prior sd away: no parameter explains the direction.  Read as a
response at the generator's frequency, the rig's rows give the model's gain (0.345 against 0.343 at
5 Hz) but 82 deg more lag at 5 Hz, 42 deg at 10 Hz and 7 deg at 15 Hz: the missing effect is a
lag that falls as frequency and amplitude rise (hysteresis or stiction in the motor, sec. 6.1), not
a delay and not the memoryless dead zone.  Tolerances: the data's assumed sigma, 0.015 V^2, and
10 deg on the phase (the grid reading's 0.5 deg steps and the 5 Hz rows' 0.005 V^2 residual)."""
import json

import numpy as np
import pytest

import optimize.flexjoint_calibration as cal
from optimize.calibrate import DataError
from design.contract.schema import tomllib
from studies import cli

SIGMA = 0.015  # V^2, the data file's stated assumption


@pytest.fixture(scope="module")
def data():
    return cal.load(cal.shipped_data_path())


def test_the_shipped_table_is_table_5_1(data):
    """Twelve rows, Table 5.1's order: 5, 10, 15 Hz, compensators 1, s+4, s+8, s+15.71."""
    assert np.allclose(data["frequency"], np.repeat([5.0, 10.0, 15.0], 4))
    assert np.allclose(data["compensator_zero"], np.tile([0.0, 4.0, 8.0, 15.71], 3))
    rig = data["mse"].reshape(3, 4)
    assert np.all(rig[:, 3] > rig[:, 0])  # the direction to explain: compensation raised the MSE


def test_the_calibration_predictor_is_the_tracking_simulation(data):
    """The held-command, smoothed-dead-zone prediction agrees with tracking_mse within 2 %."""
    import casadi as ca

    values = {"motor_dead_band_pa": 1.3e5, "noise_floor_v2": 0.0}
    fitted = np.array(ca.DM(cal.predictor(data)(values))).ravel()
    assert np.allclose(fitted, cal.simulated(data, values), rtol=0.02)


def test_the_rig_lags_the_model_at_low_frequency(data):
    """The single-frequency reading of Table 5.1: the model's gain at 5 and 10 Hz, but 82 / 42 / 7
    deg more lag at 5 / 10 / 15 Hz; the 5 Hz rows are read within sigma."""
    lags = []
    for f in (5.0, 10.0, 15.0):
        gain, phase, worst = cal.equivalent_response(data, f)
        model_gain, model_phase = cal.model_response(f)
        lags.append(model_phase - phase)
        if f < 12.0:
            assert abs(gain - model_gain) < 0.05
    assert cal.equivalent_response(data, 5.0)[2] < SIGMA
    assert lags[0] > 70.0 and lags[0] > lags[1] > lags[2] > 0.0  # falls with frequency: not a delay
    assert abs(lags[0] - 82.0) < 10.0 and abs(lags[1] - 42.0) < 10.0


def test_hyde_calibrate_flexjoint_names_the_missing_physics(tmp_path, capsys):
    """The fit (2 starts, about 30 s) converges but keeps the model's direction at every frequency and
    misses by more than four sigma: chi2 270 on 11 degrees of freedom (12 points + 3 priors - 4
    parameters), p far below 0.01, exit 1, "physics is missing"; the fit converged off its bounds, so
    the parameter files are written, marked converged."""
    assert cli.main(["calibrate", "flexjoint", "--starts", "2", "--out", str(tmp_path)]) == 1
    report = json.loads((tmp_path / "calibration.json").read_text())
    fitted = np.array([p["fitted"] for p in report["points"]]).reshape(3, 4)
    measured = np.array([p["measured"] for p in report["points"]]).reshape(3, 4)
    assert np.all(fitted[:, 3] < fitted[:, 0]) and np.all(measured[:, 3] > measured[:, 0])
    assert report["worst_residual"] > 4 * SIGMA
    band = report["parameters"]["motor_dead_band_pa"]
    assert abs(band["estimate"] - 1.3e5) < 0.4e5  # stays at Table 4.2's 1.3 bar: not what is missing
    params = tomllib.loads((tmp_path / "calibrated_params.toml").read_text())
    assert set(params["parameters"]) == {p.name for p in cal.PARAMETERS}
    assert params["calibration"]["data"] == "shipped: flexjoint_table_5_1.csv"
    assert (tmp_path / "calibration.png").is_file()
    assert "hyde: physics is missing (p = " in capsys.readouterr().out
    assert report["converged"] is True and report["dof"] == 11 and report["p_value"] < 1e-30
    # the calibrated rig goes to hyde optimize flexjoint --config: the fitted band is the one to tolerate
    from design.systems.flexjoint_system import SYSTEM
    from studies import system_app

    args = system_app.build_parser(SYSTEM, "hyde optimize flexjoint").parse_args(
        ["--config", str(tmp_path / cal.CONFIG_FILE)])
    assert system_app.case_from_args(SYSTEM, args).requirements.motor_dead_band_pa == band["estimate"]


def test_the_calibrated_config_keeps_the_noise_floor_and_the_valve_out_of_the_model():
    """The --config file of a calibration: only the dead band is read (as the requirement's band); the
    noise floor explains the data and the fitted valve is the thesis's, which the co-design replaces."""
    text = cal.config_toml({"motor_dead_band_pa": 1.38e5, "valve_natural_frequency_hz": 93.0,
                            "valve_rated_pressure_pa": 356e5, "noise_floor_v2": 0.155},
                           {"system": "flexjoint", "data": "shipped: flexjoint_table_5_1.csv"})
    assert tomllib.loads(text) == {"requirements": {"motor_dead_band_pa": 1.38e5}}
    assert "noise_floor_v2 = 0.155" in text and "shipped: flexjoint_table_5_1.csv" in text


def test_bad_rows_are_named(tmp_path):
    """A negative compensator zero is refused with the column named."""
    path = tmp_path / "t.csv"
    path.write_text("frequency [Hz],damping [-],compensator_zero [1/s],mse [V^2],sigma [V^2]\n5,0.1,-4,0.2,0.01\n")
    with pytest.raises(DataError, match=r"line 2, column 'compensator_zero': -4 \[1/s\] is out of range; allowed: at least 0"):
        cal.load(path)
