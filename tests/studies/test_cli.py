"""The hyde command line: bad input gets one clear line and exit code 2; results have exit codes."""
import pytest

from design.control.cartesian import FEEDBACK_ONLY
from design.systems.smsp import SMSPParams, paper_style_gains
from optimize.smsp_result import result_dict, write_json_atomic
from optimize.smsp import SMSPDuty, SMSPRequirements
from optimize.system_run import CANNOT_BE_MET, EXIT_CODES
from studies.cli import main
from studies.registry import SYSTEMS


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("argv, message", [
    (["optimize", "smsp", "--ship", "cruiser"], "ship = 'cruiser' is not a known ship; choose one of: carrier, destroyer, frigate"),
    (["optimize", "smsp", "--sea-state", "9"], "sea_state = 9 is not tabulated; allowed: 4, 5, 6"),
    (["optimize", "smsp", "--time-scale", "0"], "time_scale = 0.0 must be between 0.1 and 2.0"),
    # the registry, not a list written here: a system added by its registry line passes this test
    (["optimize", "rocket"], f"system = 'rocket' is not available; choose one of: {', '.join(SYSTEMS)}"),
    (["optimize", "smsp", "--structure", "pid"], "structure = 'pid' is not allowed; choose one of: feedback, feedforward"),
])
def test_bad_arguments(capsys, argv, message):
    code, _, err = _run(capsys, *argv)
    assert code == 2
    assert err.strip() == f"hyde: error: {message}"


def test_bad_config(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[params]\nbore_m = -0.1\n[duty]\nship = 'cruiser'\n[requirments]\nx = 1\n")
    code, _, err = _run(capsys, "optimize", "smsp", "--config", str(cfg))
    assert code == 2
    lines = err.strip().splitlines()
    assert lines[0] == f"hyde: error: {cfg}: [params] bore_m = -0.1 is out of range; allowed 0.02 to 0.3 m"
    assert f"{cfg}: [duty] ship = 'cruiser' is not allowed; choose one of: carrier, destroyer, frigate" in lines
    assert f"{cfg}: unknown section [requirments]; did you mean [requirements]?" in lines


def test_corrupt_result(capsys, tmp_path):
    bad = tmp_path / "result.json"
    bad.write_text("{ not json")
    code, _, err = _run(capsys, "verify", str(bad))
    assert code == 2
    assert err.startswith(f"hyde: error: {bad}: not valid JSON")


def test_infeasible_sea_state_is_reported_not_raised(capsys, tmp_path):
    """Sea state 6 on a destroyer needs 2.7 m of heave amplitude (Table 1): beyond the travel."""
    code, out, _ = _run(capsys, "optimize", "smsp", "--sea-state", "6", "--out", str(tmp_path))
    assert code == EXIT_CODES[CANNOT_BE_MET]
    assert "verdict: CANNOT BE MET (exit 3): heave travel: the profile moves a mast 2.726 m from mid stroke" in out


def test_verify_fails_the_papers_feedback_design(capsys, tmp_path):
    """The paper's hardware with eq. 11 feedback alone cannot hold 6.4 mm on the time-scaled
    sea-state-5 record (0.1-0.5 m of error): hyde verify names the requirement and exits 1."""
    p = SMSPParams()
    path = tmp_path / "result.json"
    write_json_atomic(path, result_dict(None, p, paper_style_gains(p), FEEDBACK_ONLY, SMSPRequirements(), SMSPDuty(), None))
    code, out, _ = _run(capsys, "verify", str(path), "--workers", "1")
    assert code == 1
    assert "FAIL  heave tracking error (payload 22 kN): 0/" in out
    # all 50 records must pass to show P(pass) >= 0.94 (the default target): the first failure decides
    assert "NOT CERTIFIED: 0/1 unseen records pass every requirement (stopped after 1 of 50" in out


@pytest.mark.slow  # a full co-design solve and two certifications
def test_optimize_then_verify_round_trip(capsys, tmp_path):
    """Issue 2's command: hyde optimize smsp --sea-state 5 --ship destroyer --time-scale 0.5, then
    hyde verify on the result it wrote: the stored certification names its 50 records, both
    commands reach the same verdict on them (the exit code says which), and the result names its
    units."""
    import json

    code, out, err = _run(capsys, "optimize", "smsp", "--sea-state", "5", "--ship", "destroyer", "--time-scale", "0.5",
                          "--out", str(tmp_path), "--workers", "2")
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["solver"]["success"], out + err
    cert = data["certification"]
    assert code == (0 if cert["passed"] else 1)
    assert cert["records_asked"] == 50 and cert["seeds"][0] == 1001 and cert["target"] == 0.94
    assert data["design"]["pump_power_w"]["display_unit"] == "kW"
    assert (tmp_path / "tracking.png").exists()
    again, out, _ = _run(capsys, "verify", str(tmp_path / "result.json"), "--workers", "2")
    assert again == code
    verdict = "CERTIFIED" if cert["passed"] else "NOT CERTIFIED"
    assert f"{verdict}: {cert['every_requirement']['passed']}/{cert['records']} unseen records" in out