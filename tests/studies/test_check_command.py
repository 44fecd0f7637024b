"""``hyde check BASELINE.json`` on what ``hyde optimize servo`` wrote: exit 0 when it holds and
nothing moved, 1 on drift, 2 on bad input with one line and nothing on stdout."""
import json

import pytest

from studies.cli import main


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """hyde optimize servo's result.json on 29 records (the quick target, 0.9) of 4 s: check takes the file's duty."""
    out = tmp_path_factory.mktemp("servo")
    assert main(["optimize", "servo", "--duration-s", "4", "--records", "29", "--workers", "1", "--out", str(out)]) == 0
    return out / "result.json"


@pytest.fixture
def more_pump(baseline, tmp_path):
    """The baseline with its pump flow raised by 5 %: the re-solve's optimum is 4.76 % below it."""
    data = json.loads(baseline.read_text())
    data["design"]["pump_flow_m3_s"]["value"] *= 1.05
    path = tmp_path / "more_pump.json"
    path.write_text(json.dumps(data))
    return path


def test_help_names_the_defaults_and_the_exit_codes(capsys):
    code, out, _ = _run(capsys, "check", "--help")
    assert code == 0 and out.startswith("usage: hyde check ")
    flat = " ".join(out.split())
    for text in ("1 % on the objective", "2 % on each variable", "Exit 0", "2: bad input", "--tolerance NAME=PERCENT",
                 "--tolerances FILE", "--records"):
        assert text in flat


def test_a_tolerance_file_and_an_option_decide_the_pumps_drift(capsys, more_pump, tmp_path):
    """A 4 % tolerance from the file fails the pump's 4.76 % (exit 1, the pump named last); the
    option's 5 % overrides the file's and passes it (exit 0)."""
    toml = tmp_path / "tolerances.toml"
    toml.write_text("[tolerances]\npump_flow_m3_s = 4\n")
    code, out, err = _run(capsys, "check", more_pump, "--workers", "1", "--tolerances", toml)
    assert code == 1 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("  [1/2] certifying the stored design again on 29 records (seeds ")
    assert any(line.startswith("  [2/2] solving the case again (hyde optimize servo's road)") for line in lines)
    assert lines[-1] == "check: FAILED: 1 quantity moved or lost: pump_flow_m3_s (moved by -4.76 %)"
    row = next(line for line in lines if line.startswith("pump_flow_m3_s "))
    assert row.split()[1] == "L/min" and row.split()[-3:-1] == ["4", "%"] and row.split()[-1] == "FAIL"

    code, out, err = _run(capsys, "check", more_pump, "--workers", "1", "--tolerances", toml,
                          "--tolerance", "pump_flow_m3_s=5")
    assert code == 0 and err == "", out
    assert out.splitlines()[-1].startswith("check: PASSED")


def _one_line(capsys, *argv):
    code, out, err = _run(capsys, "check", *argv)
    assert code == 2 and out == "", out
    assert len(err.splitlines()) == 1 and err.startswith("hyde: error: ")
    return err.strip()[len("hyde: error: "):]


def test_a_truncated_and_a_foreign_json_exit_2_with_one_line(capsys, baseline, tmp_path):
    cut = tmp_path / "cut.json"
    cut.write_text(baseline.read_text()[:500])
    assert _one_line(capsys, cut).startswith(f"{cut}: not valid JSON")
    foreign = tmp_path / "package.json"
    foreign.write_text('{"name": "left-pad", "version": "1.3.0"}')
    assert _one_line(capsys, foreign) == (f"{foreign}: missing field 'format': not a hyde result file "
                                          f"(hyde optimize NAME --out DIR writes DIR/result.json)")


def test_a_missing_field_names_it_and_how_to_refresh_the_file(capsys, baseline, tmp_path):
    data = json.loads(baseline.read_text())
    del data["requirements"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    assert _one_line(capsys, old) == (f"{old}: missing field 'requirements'; refresh it: put the file's parameters, "
                                      f"requirements and duty tables in a TOML file and rerun hyde optimize servo "
                                      f"--config FILE --out DIR")


@pytest.mark.parametrize("argv, line", [
    (["--tolerance", "objective"], "--tolerance 'objective' must be NAME=PERCENT, e.g. objective=0.5 or pump_flow_m3_s=3"),
    (["--tolerance", "objective=lots"], "--tolerance objective = 'lots' is not a number; allowed 0 to 1000 (percent)"),
    (["--tolerance", "bore=1"], "tolerance 'bore' is not a quantity of this baseline; did you mean 'bore_m'?"),
    (["--workers", "100"], "--workers = 100 local processes is too many; allowed 1 to 64 (more with --scheduler, on a "
                           "cluster)"),
])
def test_bad_options_exit_2_with_one_line(capsys, baseline, argv, line):
    assert _one_line(capsys, baseline, *argv) == line


def test_a_bad_tolerance_file_is_one_line(capsys, baseline, tmp_path):
    toml = tmp_path / "tolerances.toml"
    toml.write_text("[tolerances]\nobjective = \n")
    assert _one_line(capsys, baseline, "--tolerances", toml).startswith(f"{toml}: not valid TOML")
    toml.write_text("[tolerances]\n\"tracking eror: worst\" = 5\n")
    assert _one_line(capsys, baseline, "--tolerances", toml) == (
        "tolerance 'tracking eror: worst' is not a quantity of this baseline; did you mean 'tracking error: worst'?")


def test_the_readme_states_the_defaults_and_exit_codes_of_the_code():
    from pathlib import Path

    from optimize.baseline import DEFAULT_OBJECTIVE_TOLERANCE, DEFAULT_VARIABLE_TOLERANCE, EXIT_BAD_INPUT, EXIT_DRIFT, EXIT_OK

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    prose = " ".join(readme.split())
    assert (f"The defaults are {DEFAULT_OBJECTIVE_TOLERANCE:g} % on the objective, {DEFAULT_VARIABLE_TOLERANCE:g} % "
            f"on each design variable, and no pass lost") in prose
    for code, words in ((EXIT_OK, "the stored design still holds"), (EXIT_DRIFT, "a quantity moved beyond its tolerance"),
                        (EXIT_BAD_INPUT, "bad input, one line")):
        assert f"| {code} | {words}" in readme
    assert 'from optimize.baseline import check\nresult = check("baselines/my_rig.json")' in readme
