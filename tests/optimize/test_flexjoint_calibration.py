"""hyde calibrate flexjoint: the simulator fitted to the rig's tracking errors, seeds/001 Table 5.1.

Table 5.1 (seeds/001_7f3e0f2b8837aec4.txt sec. 5.4.5; MSE [V^2], 1.4-2.0 s, zeta 0.1): compensation by
(s + 15.71)/(0.8 s) RAISED the MSE at 5 / 10 / 15 Hz (0.162 -> 0.240, 0.253 -> 0.321, 0.238 -> 0.276).
Read as a response at the generator's frequency, the rig's rows give the model's gain (0.345 against
0.343 at 5 Hz) but 82 deg more lag at 5 Hz, 42 deg at 10 Hz and 7 deg at 15 Hz.  Fitted to all twelve
rows (dead band, valve bandwidth and gain with the thesis's priors, and the motor's stiction, sec.
6.1; sigma 0.015 V^2 assumed) the model does not give that direction: the fitted friction (17 N m)
all but stops the 5 Hz joint, which the thesis saw follow "in an acceptable fashion" (sec. 5.4.4.1),
and compensation still lowers the MSE at 10 and 15 Hz.  Tolerances: the data's assumed sigma,
0.015 V^2, and 10 deg on the phase (the grid reading's 0.5 deg steps and the 5 Hz rows' 0.005 V^2
residual)."""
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
    """The held-command, smoothed prediction agrees with tracking_mse (exact dead zone and friction)
    within 2 %, with the stiction on."""
    import casadi as ca

    values = {"motor_dead_band_pa": 1.3e5, "motor_friction_nm": 5.0, "motor_presliding_rad": 1.5e-3}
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


# The fit's estimates, from `hyde calibrate flexjoint` (6 starts) of the shipped Table 5.1 (docs/calibration.md)
FITTED = {"motor_dead_band_pa": 1.360e5, "valve_natural_frequency_hz": 49.95, "valve_rated_pressure_pa": 181.6e5,
          "motor_friction_nm": 17.66, "motor_presliding_rad": 1.468e-3}


def test_hyde_calibrate_flexjoint_names_the_missing_physics(tmp_path, capsys):
    """The fit (2 starts, about 40 s) converges at a stiction of some 17 N m, lowers chi2 from the
    frictionless model's 270 to 110 on 10 degrees of freedom (12 points + 3 priors - 5 parameters),
    but keeps the model's direction at 10 and 15 Hz (5 Hz flat) and misses by more than four sigma:
    p far below 0.01, exit 1, "physics is missing"; the fit converged off its bounds, so the
    parameter files are written, marked converged, and the --config file carries the motor's fitted
    dead band and stiction to hyde optimize flexjoint."""
    assert cli.main(["calibrate", "flexjoint", "--starts", "2", "--out", str(tmp_path)]) == 1
    report = json.loads((tmp_path / "calibration.json").read_text())
    fitted = np.array([p["fitted"] for p in report["points"]]).reshape(3, 4)
    measured = np.array([p["measured"] for p in report["points"]]).reshape(3, 4)
    assert np.all(measured[:, 3] > measured[:, 0])
    assert abs(fitted[0, 3] - fitted[0, 0]) < SIGMA and np.all(fitted[1:, 3] < fitted[1:, 0])
    assert report["worst_residual"] > 4 * SIGMA
    estimates = {k: v["estimate"] for k, v in report["parameters"].items()}
    assert abs(estimates["motor_dead_band_pa"] - 1.3e5) < 0.4e5  # stays at Table 4.2's 1.3 bar: not what is missing
    assert estimates["motor_friction_nm"] == pytest.approx(FITTED["motor_friction_nm"], rel=0.1)
    params = tomllib.loads((tmp_path / "calibrated_params.toml").read_text())
    assert set(params["parameters"]) == {p.name for p in cal.PARAMETERS}
    assert params["calibration"]["data"] == "shipped: flexjoint_table_5_1.csv"
    assert (tmp_path / "calibration.png").is_file()
    assert "hyde: physics is missing (p = " in capsys.readouterr().out
    assert report["converged"] is True and report["dof"] == 10 and report["p_value"] < 1e-15
    assert 90.0 < report["chi2"] < 130.0
    from design.systems.flexjoint_system import SYSTEM
    from studies import system_app

    args = system_app.build_parser(SYSTEM, "hyde optimize flexjoint").parse_args(
        ["--config", str(tmp_path / cal.CONFIG_FILE)])
    req = system_app.case_from_args(SYSTEM, args).requirements
    assert (req.motor_dead_band_pa, req.motor_friction_nm, req.motor_presliding_rad) == tuple(
        estimates[k] for k in cal.MOTOR)


def test_the_fitted_stiction_does_not_give_table_5_1s_direction(data):
    """Table 5.1's direction (seeds/001 sec. 5.4.5, Table 5.1: MSE(s + 15.71) - MSE(1) = +0.078 /
    +0.068 / +0.038 V^2 at 5 / 10 / 15 Hz) from the fitted parameters, in the nonlinear simulation:
    5 Hz flat (within sigma), 10 and 15 Hz still lowered by compensation; the frictionless thesis
    model lowers all three.  At 5 Hz the fitted friction leaves the compensated accelerometer
    uncorrelated with the reference (|r| < 0.3; the thesis model: 0.88): the fit buys its chi2 by
    stopping the joint, which the rig did not (sec. 5.4.4.1: "follows the desired acceleration in
    an acceptable fashion")."""
    from design.systems import flexjoint_tracking
    from design.systems.flexjoint import FlexJointParams

    rig = data["mse"].reshape(3, 4)
    fitted = cal.simulated(data, FITTED).reshape(3, 4)
    thesis = cal.simulated(data, {"motor_dead_band_pa": 1.3e5}).reshape(3, 4)
    assert np.all(rig[:, 3] - rig[:, 0] > 2 * SIGMA)
    assert np.all(thesis[:, 3] < thesis[:, 0])
    assert abs(fitted[0, 3] - fitted[0, 0]) < SIGMA and np.all(fitted[1:, 3] < fitted[1:, 0])
    for values, low, high in ((FITTED, -0.3, 0.3), ({"motor_dead_band_pa": 1.3e5}, 0.8, 1.0)):
        res = flexjoint_tracking.simulate_tracking(FlexJointParams.from_frequency(5.0, 0.1),
                                                   cal._simulator_params(values, cal.THESIS_HARDWARE),
                                                   cal.controller(0.0), 2.0)
        w = (res["t"] >= 1.4) & (res["t"] < 2.0)
        assert low < np.corrcoef(res["output_v"][w], res["reference_v"][w])[0, 1] < high


def test_the_calibrated_config_carries_the_motor_and_keeps_the_valve_out():
    """The --config file of a calibration: the motor's dead band and stiction are read (as the
    requirements the checks simulate); the fitted valve is the thesis's, which the co-design replaces."""
    text = cal.config_toml(FITTED, {"system": "flexjoint", "data": "shipped: flexjoint_table_5_1.csv"})
    assert tomllib.loads(text) == {"requirements": {k: FITTED[k] for k in cal.MOTOR}}
    assert "valve_rated_pressure_pa = 18160000.0" in text and "shipped: flexjoint_table_5_1.csv" in text


def test_bad_rows_are_named(tmp_path):
    """A negative compensator zero is refused with the column named."""
    path = tmp_path / "t.csv"
    path.write_text("frequency [Hz],damping [-],compensator_zero [1/s],mse [V^2],sigma [V^2]\n5,0.1,-4,0.2,0.01\n")
    with pytest.raises(DataError, match=r"line 2, column 'compensator_zero': -4 \[1/s\] is out of range; allowed: at least 0"):
        cal.load(path)
