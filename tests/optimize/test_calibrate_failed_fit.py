"""Failed fits are not usable (issue 25, item 3): a fit that stopped at its iteration limit, did not
converge, or ends with a parameter on a bound writes calibration.json and its figure but no
parameter file, and `hyde calibrate` exits 4 (the verdict "failed") with one line saying why.  The
--config file of a fit that converged carries [calibration] converged = true; `hyde optimize`
refuses a calibration's file without it, or marked failed, with one line (exit 2)."""
import json
from dataclasses import replace
from functools import partial

import casadi as ca
import numpy as np
import pytest

import optimize.calibrate as calibrate_module
from design.contract.schema import ConfigError
from optimize import cabin_calibration, flexjoint_calibration
from optimize.calibrate import FitParameter, config_text, fit
from studies import cli

X = np.linspace(0.0, 1.0, 9)
RECORD = {"system": "flexjoint", "data": "shipped: flexjoint_table_5_1.csv", "data_sha256": "0" * 64,
          "status": "Solve_Succeeded", "converged": True, "p_value": 1e-50, "model_explains_data": False}


def test_a_fit_stopped_by_its_iteration_limit_did_not_converge():
    data = cabin_calibration.load(cabin_calibration.shipped_data_path())
    measured, sigma = cabin_calibration.observations(data)
    stopped = fit(list(cabin_calibration.PARAMETERS), cabin_calibration.predictor(data), measured, sigma,
                  cabin_calibration.labels(data), starts=1, max_iterations=2)
    assert stopped.status == "Maximum_Iterations_Exceeded" and not stopped.converged
    assert stopped.failure.startswith("the fit did not converge (Ipopt: Maximum_Iterations_Exceeded; the Gauss-Newton")
    full = fit(list(cabin_calibration.PARAMETERS), cabin_calibration.predictor(data), measured, sigma,
               cabin_calibration.labels(data), starts=1)
    assert full.converged and full.failure is None and full.step_sd < 1e-3


def test_a_fit_that_ends_on_a_bound_is_a_failure():
    """The truth a = 0.3 lies beyond the allowed -5 to 0.2: the estimate sits on the bound."""
    y = 0.3 + 2.0 * X ** 2 + np.random.default_rng(3).normal(0.0, 0.01, X.size)
    params = [FitParameter("a", "", -5.0, 0.2, 1.0, "offset"), FitParameter("b", "", -5, 5, 1.0, "gain")]
    result = fit(params, lambda th: th["a"] + th["b"] * ca.DM(X) ** 2, y, np.full(X.size, 0.01), [""] * X.size)
    assert [p.name for p in result.on_bound] == ["a"]
    assert result.failure.startswith("a = 0.2 ends on a bound of its range -5 to 0.2: the data ask for a value")
    assert any(line.endswith("AT A BOUND") for line in result.lines())


def run_failed(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("calibrated_params.toml", "calibrated_config.toml"):  # an earlier run's
        (out / name).write_text("[parameters]\ncommand_delay_s = 0.08\n")
    code = cli.main(["calibrate", "cabin", "--starts", "1", "--out", str(out)])
    return code, capsys.readouterr().out.strip().splitlines(), out


def test_hyde_calibrate_of_a_fit_on_a_bound_writes_its_report_and_no_parameter_file(tmp_path, capsys, monkeypatch):
    """The cabin's delay bounded below by 70 ms, where the data ask for 63.5 ms: exit 4, one line
    saying why, calibration.json (converged false, the reason) and the figure, and an earlier
    run's parameter files removed so that nothing in --out reads as this fit's."""
    bounded = (replace(cabin_calibration.PARAMETERS[0], lower=0.07),) + cabin_calibration.PARAMETERS[1:]
    monkeypatch.setattr(cabin_calibration, "PARAMETERS", bounded)
    code, lines, out = run_failed(tmp_path, capsys)
    assert code == 4
    assert lines[-1].startswith("hyde: calibration failed: command_delay_s = 0.07 s ends on a bound of its range "
                                "0.07 to 0.15 s") and lines[-1].endswith("; no parameter file written")
    report = json.loads((out / "calibration.json").read_text())
    assert report["converged"] is False and "ends on a bound" in report["failure"]
    assert (out / "calibration.png").is_file()
    assert not (out / "calibrated_params.toml").exists() and not (out / "calibrated_config.toml").exists()


def test_hyde_calibrate_of_a_fit_stopped_by_its_limit_writes_no_parameter_file(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(calibrate_module, "fit", partial(fit, max_iterations=2))
    code, lines, out = run_failed(tmp_path, capsys)
    assert code == 4
    assert lines[-1].startswith("hyde: calibration failed: the fit did not converge (Ipopt: Maximum_Iterations_Exceeded")
    assert json.loads((out / "calibration.json").read_text())["converged"] is False
    assert not (out / "calibrated_params.toml").exists() and not (out / "calibrated_config.toml").exists()


def flexjoint_case(path):
    from design.systems.flexjoint_system import SYSTEM
    from studies import system_app

    args = system_app.build_parser(SYSTEM, "hyde optimize flexjoint").parse_args(["--config", str(path)])
    return system_app.case_from_args(SYSTEM, args)


def test_a_converged_calibration_is_read_and_a_failed_or_unmarked_one_refused(tmp_path):
    estimates = {"motor_dead_band_pa": 1.38e5, "valve_natural_frequency_hz": 93.0, "valve_rated_pressure_pa": 356e5,
                 "noise_floor_v2": 0.155}
    good = tmp_path / "good.toml"
    good.write_text(config_text(flexjoint_calibration, estimates, RECORD))
    assert flexjoint_case(good).requirements.motor_dead_band_pa == 1.38e5
    plain = tmp_path / "plain.toml"  # a configuration a user wrote: no calibration, nothing to check
    plain.write_text("[requirements]\nmotor_dead_band_pa = 1.2e5\n")
    assert flexjoint_case(plain).requirements.motor_dead_band_pa == 1.2e5
    cases = {
        "failed": (config_text(flexjoint_calibration, estimates, {**RECORD, "converged": False,
                                                                  "status": "Maximum_Iterations_Exceeded"}),
                   r"failed.toml: calibration.converged = false \(Ipopt: Maximum_Iterations_Exceeded\); a fit that did "
                   r"not converge, or ended on a bound, is not usable"),
        "unmarked": (config_text(flexjoint_calibration, estimates, RECORD).replace("converged = true\n", ""),
                     r"unmarked.toml: \[calibration\] has no converged marker"),
        "old": (flexjoint_calibration.config_toml(estimates, RECORD),  # written before the marker existed
                r"old.toml: written by hyde calibrate without \[calibration\] converged = true"),
    }
    for name, (text, message) in cases.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=message) as err:
            flexjoint_case(path)
        assert len(err.value.problems) == 1


def test_hyde_optimize_refuses_a_failed_calibration_in_one_line_before_any_solve(tmp_path, capsys):
    path = tmp_path / "calibrated_config.toml"
    path.write_text(config_text(flexjoint_calibration, {"motor_dead_band_pa": 1.38e5},
                                {**RECORD, "converged": False}))
    assert cli.main(["optimize", "flexjoint", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.strip() == (
        f"hyde: error: {path}: calibration.converged = false (Ipopt: Solve_Succeeded); a fit that did not "
        f"converge, or ended on a bound, is not usable")
    assert not (tmp_path / "out").exists()


def test_a_fit_that_ends_in_nan_is_a_failure_not_a_traceback():
    """log(a) started at a = 0 (the bounds' midpoint): Ipopt stops at Invalid_Number_Detected; the fit
    is reported as not converged, with no intervals."""
    params = [FitParameter("a", "", -5, 5, 1.0, "a"), FitParameter("b", "", -5, 5, 1.0, "b", 1.0, 0.5)]
    result = fit(params, lambda th: ca.log(th["a"]) + th["b"] * ca.DM(X), np.ones(X.size), np.full(X.size, 0.1),
                 [""] * X.size, starts=1, profile=True)
    assert result.status == "Invalid_Number_Detected" and result.intervals == {} and result.valleys == []
    assert result.failure.startswith("the fit did not converge (Ipopt: Invalid_Number_Detected; the Gauss-Newton step "
                                     "from its end is inf standard deviations")
