"""The system contract (design.contract.system) and the shared work on it (optimize.system_run,
studies.system_app), on the smallest system there is (tests/optimize/toy_system.py)."""
import json

import pytest

from optimize.result_file import ResultFileError, write_json_atomic
from design.contract.schema import ConfigError
from optimize.system_run import codesign, certify_design, design_and_certify, load_design, result_data
from studies import system_app
from tests.optimize.toy_system import SYSTEM, ToyDuty, ToyRequirements


def test_a_declared_value_out_of_range_names_the_table_field_value_and_range():
    with pytest.raises(ValueError, match=r"ToyRequirements.min_effect = -1.0 is out of range; allowed 0 to 100 N"):
        ToyRequirements(min_effect=-1.0)


def test_a_result_file_must_state_every_field_and_a_config_may_leave_some_out():
    assert ToyRequirements.from_table({}, "requirements", "config.toml") == ToyRequirements()
    with pytest.raises(ConfigError, match=r"result.json: \[requirements\] lacks min_effect"):
        ToyRequirements.from_table({}, "requirements", "result.json", complete=True)
    with pytest.raises(ConfigError, match="min_effect"):
        SYSTEM.case_from_tables({"requirements": {"min_effect": "large"}}, "config.toml")


def test_unseen_records_may_not_reuse_design_records():
    assert ToyDuty(verify_seed=10, verify_records=3).verify_seeds() == [10, 11, 12]
    with pytest.raises(ValueError, match="reuses design records 1..2"):
        ToyDuty(verify_seed=0, verify_records=5).verify_seeds()


def test_codesign_meets_the_requirement_at_least_cost():
    design = codesign(SYSTEM, SYSTEM.case())
    assert design.solved
    assert design.values["gain_n"] == pytest.approx(1.0, rel=1e-6)  # the floor binds: min gain^2 s.t. gain >= 1
    assert design.outputs["gain_n"] == pytest.approx(1.0, rel=1e-6)


def test_a_design_at_the_floor_fails_records_and_a_retry_adds_the_reserve_they_show():
    case = SYSTEM.case()
    at_floor = certify_design(SYSTEM, case, {"gain_n": 1.0}, 29)
    assert not at_floor.passed and at_floor.stopped_early and 0 < at_floor.every.passed  # scatter both ways
    tightened = SYSTEM.reserved_case(case, at_floor)
    worst = min(SYSTEM.effect(case, {"gain_n": 1.0}, s) for s in at_floor.seeds)
    assert tightened.requirements.min_effect == pytest.approx(1.0 + 1.5 * (1.0 - worst))
    design = design_and_certify(SYSTEM, case, records=29, retries=3)
    assert design.passed, design.certification.summary()
    assert design.case == case  # certified against the user's requirement, not the tightened one
    assert design.reserves["min_effect"] > 0.0


def test_a_result_file_round_trips_and_a_missing_requirement_is_an_error(tmp_path):
    design = design_and_certify(SYSTEM, SYSTEM.case(), records=29, retries=3)
    data = result_data(SYSTEM, design)
    assert data["certification"]["passed"] and data["design_reserves"]["min_effect"] > 0
    again = load_design(SYSTEM, json.loads(json.dumps(data)), "result.json")
    assert again.case == design.case and again.values == pytest.approx(design.values)
    del data["requirements"]["min_effect"]
    with pytest.raises(ResultFileError, match="lacks min_effect"):
        load_design(SYSTEM, data, "result.json")
    data["system"] = "cabin"
    with pytest.raises(ResultFileError, match="expected 'toy'"):
        load_design(SYSTEM, data, "result.json")


def test_the_command_line_is_derived_from_the_declared_fields(tmp_path, capsys):
    parser = system_app.build_parser(SYSTEM, "hyde optimize toy")
    text = " ".join(parser.format_help().split())
    assert "--min-effect" in text and "least effect on every record [N]" in text and "allowed 0 <= value <= 100" in text
    config = tmp_path / "toy.toml"
    config.write_text("[parameters]\nscatter = 0.0\n[requirements]\nmin_effect = 3.0\n")
    args = parser.parse_args(["--config", str(config), "--min-effect", "2.0", "--out", str(tmp_path / "out"),
                              "--workers", "1", "--records", "29"])
    case = system_app.case_from_args(SYSTEM, args)
    assert case.requirements.min_effect == 2.0 and case.parameters.scatter == 0.0  # the option overrides the file
    assert system_app.run_optimize(SYSTEM, args) == 0
    stored = json.loads((tmp_path / "out" / "result.json").read_text())
    assert stored["certification"]["passed"] and (tmp_path / "out" / "worst_record.png").is_file()
    verify_args = parser.parse_args(["--workers", "1", "--records", "29"])
    assert system_app.run_verify(SYSTEM, tmp_path / "out" / "result.json", verify_args) == 0
    write_json_atomic(tmp_path / "low.json", {**stored, "design": {"gain_n": {**stored["design"]["gain_n"], "value": 1.5}}})
    assert system_app.run_verify(SYSTEM, tmp_path / "low.json", verify_args) == 1  # below the 2 N floor on every record
    assert "NOT CERTIFIED" in capsys.readouterr().out


def test_the_study_sweeps_the_requirement_and_resumes(tmp_path, capsys):
    from studies import system_study

    out = tmp_path / "study"
    assert system_study.main(SYSTEM, ["--out", str(out)]) == 0
    rows = (out / "front.csv").read_text().splitlines()
    assert rows[0].startswith("min_effect,") and len(rows) == 3  # header + the sweep's two points
    assert "2 of 2 points certified on 50 unseen records each (target P(pass) >= 0.94" in (out / "summary.md").read_text()
    assert (out / "front.png").is_file() and (out / "worst_record.png").is_file()
    capsys.readouterr()
    assert system_study.main(SYSTEM, ["--out", str(out)]) == 0
    assert "2 resumed, 0 computed" in capsys.readouterr().out
