"""The hyde command line: bad input gets one clear line and exit code 2; results have exit codes."""
import pytest

from design.control.cartesian import FEEDBACK_ONLY
from design.systems.smsp import SMSPParams, paper_style_gains
from design.systems.smsp_design import design_values
from design.systems.smsp_system import SYSTEM as SMSP
from design.systems.smsp_system import Requirements as SMSPRequirements
from optimize.result_file import write_json_atomic
from optimize.system_run import Design, result_data
from studies.cli import main
from optimize.registry import SYSTEMS


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_an_unknown_system_is_refused_naming_the_registry(capsys):
    # the registry, not a list written here: a system added by its registry line passes this test
    code, _, err = _run(capsys, "optimize", "rocket")
    assert code == 2
    assert err.strip() == f"hyde: error: system = 'rocket' is not available; choose one of: {', '.join(SYSTEMS)}"


@pytest.mark.parametrize("argv, message", [
    (["--ship", "cruiser"], "argument --ship: 'cruiser' is not allowed; choose one of: carrier, destroyer, frigate"),
    (["--sea-state", "9"], "argument --sea-state: 9 is not allowed; choose one of: 4, 5, 6"),
    (["--time-scale", "0"], "argument --time-scale: 0 is out of range; allowed 0.1 to 2"),
    (["--structure", "pid"], "argument --structure: 'pid' is not allowed; choose one of: feedback, feedforward"),
])
def test_bad_smsp_arguments_are_refused_as_they_are_parsed(capsys, argv, message):
    """The SMSP's options are its declarations (design/systems/smsp_system.py), checked by argparse."""
    code, _, err = _run(capsys, "optimize", "smsp", *argv)
    assert code == 2
    assert err.strip().splitlines()[-1] == f"hyde optimize smsp: error: {message}"


def test_bad_config(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[parameters]\nbore_m = -0.1\n[duty]\nship = 'cruiser'\n[requirments]\nx = 1\n")
    code, _, err = _run(capsys, "optimize", "smsp", "--config", str(cfg))
    assert code == 2
    lines = err.strip().splitlines()
    assert lines[0] == f"hyde: error: {cfg}: [parameters] bore_m = -0.1 is out of range; allowed 0.02 to 0.3 m"
    assert f"{cfg}: [duty] ship = 'cruiser' is not allowed; choose one of: carrier, destroyer, frigate" in lines
    assert f"{cfg}: unknown section [requirments]; did you mean [requirements]?" in lines


def test_corrupt_result(capsys, tmp_path):
    bad = tmp_path / "result.json"
    bad.write_text("{ not json")
    code, _, err = _run(capsys, "verify", str(bad))
    assert code == 2
    assert err.startswith(f"hyde: error: {bad}: not valid JSON")


def test_infeasible_sea_state_is_cannot_be_met_before_any_solve(capsys, tmp_path):
    """Sea state 6 on a destroyer needs 2.7 m of heave amplitude (Table 1): beyond the travel.  The
    model shows it before any row is built (smsp_design.check_travel raises CannotBeMet), and the
    one path gives the verdict "cannot be met" (exit 3) with that reason, solving nothing."""
    code, out, err = _run(capsys, "optimize", "smsp", "--sea-state", "6", "--out", str(tmp_path))
    assert code == 3 and err == ""
    assert out.splitlines()[-1] == ("  verdict: CANNOT BE MET (exit 3): shown before any solve: heave travel: the profile "
                                    "moves a mast 2.726 m from mid stroke, beyond the +-1.500 m of the 3.00 m travel")
    assert "SLSQP" not in out and "certifying" not in out


def test_verify_fails_the_papers_feedback_design(capsys, tmp_path):
    """The paper's hardware with eq. 11 feedback alone cannot hold 6.4 mm on the time-scaled
    sea-state-5 record (0.1-0.5 m of error): hyde verify names the requirement and exits 1."""
    p = SMSPParams()
    case = SMSP.case(requirements=SMSPRequirements(structure=FEEDBACK_ONLY))
    names = {v.name for v in SMSP.variables(case)}
    values = {k: v for k, v in design_values(p, paper_style_gains(p)).items() if k in names}
    path = tmp_path / "result.json"
    write_json_atomic(path, result_data(SMSP, Design(SMSP.name, case, values), "paper design, eq. 11 feedback"))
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
    assert list(tmp_path.glob("worst_record.*"))
    again, out, _ = _run(capsys, "verify", str(tmp_path / "result.json"), "--workers", "2")
    assert again == code
    verdict = "CERTIFIED" if cert["passed"] else "NOT CERTIFIED"
    assert f"{verdict}: {cert['every_requirement']['passed']}/{cert['records']} unseen records" in out