"""optimize.baseline.check on the servo's stored optimum (a solve and 29 records: seconds): the
stored optimum passes, an edited design or a tightened requirement fails naming what moved, bad
input is exit 2 with one line; on the SMSP demo's optimum in the slow suite.

tests/data/servo_baseline.json is the servo's default optimum as

    .venv/bin/hyde optimize servo --records 29 --out DIR

wrote it at 8b53e01 (byte for byte the file written at 7357ade): certified 29/29 (P(pass) >=
0.902, target 0.9) after one margin retry, pump 4.831 L/min at 18.09 MPa.  A change to the
servo's model or to the one path that moves it fails here first; refresh the file with that
command when the move is meant.
"""
import json
from pathlib import Path

import pytest

from design.systems.merritt_servo import SYSTEM
from optimize.baseline import EXIT_BAD_INPUT, EXIT_DRIFT, EXIT_OK, load_tolerances, parse_tolerance, BaselineError
from optimize.result_file import write_json_atomic
from optimize.system_run import result_data

RECORDS = 29  # the fewest records that can show the quick target 0.9 (optimize.certify.QUICK_RECORDS)
BASELINE = Path(__file__).parents[1] / "data" / "servo_baseline.json"


@pytest.fixture
def baseline():
    """The servo's stored default optimum (the module docstring)."""
    return BASELINE


def _edited(baseline, tmp_path, edit):
    data = json.loads(baseline.read_text())
    edit(data)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    return path


def test_the_stored_optimum_passes_in_three_lines(capsys):
    from optimize.baseline import check
    result = check(BASELINE)
    assert result.ok, result.report
    assert capsys.readouterr().out == ""  # no progress asked for: nothing printed
    assert result.exit_code == EXIT_OK and result.report.splitlines()[-1] == (
        "check: PASSED: the stored design still holds; the optimum has not moved beyond the tolerances")
    drifts = {d.name: d for d in result.drifts}
    # the solve is deterministic: the same inputs give the same optimum, and the same records the same tallies
    assert abs(drifts["objective"].percent) < 1e-6 and drifts["objective"].tolerance == 1.0
    assert drifts["pump_flow_m3_s"].unit == "L/min" and drifts["pump_flow_m3_s"].tolerance == 2.0
    assert drifts["verdict"].new == "certified" and drifts["verdict of the re-solve"].new == "certified"
    assert drifts["tracking error: records passed"].stored == drifts["tracking error: records passed"].new == RECORDS
    assert drifts["records passed"].new == RECORDS


def test_a_pump_flow_edited_by_5_percent_fails_naming_the_pump(baseline, tmp_path):
    from optimize.baseline import check

    def more_pump(data):
        data["design"]["pump_flow_m3_s"]["value"] *= 1.05

    result = check(_edited(baseline, tmp_path, more_pump))
    assert not result.ok and result.exit_code == EXIT_DRIFT
    assert [d.name for d in result.failed] == ["pump_flow_m3_s"], result.report
    # the re-solve finds the optimum again: the drift is new against the edited value
    assert result.failed[0].percent == pytest.approx(100 * (1 / 1.05 - 1), rel=1e-6)
    assert "pump_flow_m3_s (moved by -4.76 %)" in result.report.splitlines()[-1]


def test_a_tightened_requirement_fails_naming_the_requirement(baseline, tmp_path):
    """The stored design's worst record leaves about 15.5 mm of the 20 mm allowed; at 12 mm some
    of the same records fail it: the stored design's verdict is lost."""
    from optimize.baseline import check

    def tighter(data):
        data["requirements"]["tracking_error_m"] = 0.012

    result = check(_edited(baseline, tmp_path, tighter))
    failed = {d.name: d for d in result.failed}
    assert result.exit_code == EXIT_DRIFT
    assert "tracking error: records passed" in failed and "verdict" in failed, result.report
    assert "tracking error" in failed["verdict"].note
    worst = next(d for d in result.drifts if d.name == "tracking error: worst")
    assert "limit 0.02 -> 0.012" in worst.note
    assert "spool command: records passed" not in failed


def test_a_tightened_linear_requirement_fails_its_static_checks_by_position(baseline, tmp_path):
    """The stored design's bandwidth is 15.2-15.3 Hz at the three positions; asked for 16 Hz, its
    static checks fail at each position, named with it."""
    from optimize.baseline import check

    def faster(data):
        data["requirements"]["bandwidth_hz"] = 16.0

    result = check(_edited(baseline, tmp_path, faster))
    failed = {d.name: d for d in result.failed}
    assert result.exit_code == EXIT_DRIFT and "verdict" in failed, result.report
    for position in ("-0.4", "+0.0", "+0.4"):
        row = failed[f"bandwidth at position {position} half-stroke"]
        # the bandwidth is measured on a frequency grid about the requirement's: a little off the stored value
        assert row.note.startswith("fails now: ") and "(limit 16)" in row.note
        assert row.new == pytest.approx(row.stored, rel=0.01)


def test_one_record_more_than_the_baseline_is_compared_as_a_share(baseline):
    """--records 30: the 29 stored seeds and the next one; each requirement's records passed is
    compared as the share of records, 29/29 against 30/30."""
    from optimize.baseline import check

    result = check(baseline, records=30)
    assert result.ok, result.report
    row = next(d for d in result.drifts if d.name == "tracking error: records passed")
    assert row.unit == "share" and row.stored == row.new == 1.0 and row.note == "29/29 -> 30/30"
    assert "the stored design certified again on 30 records" in result.report.splitlines()[0]


def test_a_given_design_that_failed_keeps_its_verdict_on_the_records_it_ran(baseline, tmp_path):
    """A design not solved by hyde (no solver section, as the demo's paper designs) is certified
    again, not solved again; one whose certification stopped at the record that decided it (half
    the optimum's pump: every record draws more than it gives) stops there again, and passes the
    check: nothing moved, and it had no verdict to lose."""
    from optimize.baseline import check
    from optimize.system_run import Design, certify_design, load_design

    stored = load_design(SYSTEM, json.loads(baseline.read_text()), "baseline")
    values = dict(stored.values, pump_flow_m3_s=stored.values["pump_flow_m3_s"] / 2)
    cert = certify_design(SYSTEM, stored.case, values, RECORDS)
    assert not cert.passed and cert.stopped_early and len(cert.seeds) < RECORDS
    path = tmp_path / "given.json"
    write_json_atomic(path, result_data(SYSTEM, Design(SYSTEM.name, stored.case, values, certification=cert),
                                        "half the pump"))
    result = check(path)
    assert result.ok, result.report
    drifts = {d.name: d for d in result.drifts}
    assert "objective" not in drifts and "verdict of the re-solve" not in drifts and "pump_flow_m3_s" not in drifts
    assert drifts["verdict"].stored == drifts["verdict"].new == "not certified"
    assert drifts["records passed"].stored == drifts["records passed"].new == 0
    assert "the case is not solved again" in result.report.splitlines()[0]
    assert result.report.splitlines()[-1] == ("check: PASSED: the stored design was not certified and still is not; "
                                              "nothing moved beyond the tolerances")
    refused = check(path, tolerances={"pump_flow_m3_s": 5})  # a given design has no variables to drift
    assert refused.exit_code == EXIT_BAD_INPUT and "is not a quantity of this baseline" in refused.report


@pytest.mark.parametrize("text, line", [
    ('{"format": "hyde-result/1", "system": "servo", "design": {', "not valid JSON"),
    ('{"name": "my rig", "values": [1, 2]}', "missing field 'format': not a hyde result file"),
    ("[1, 2]", "must hold a JSON object"),
    ('{"format": "hyde-result/2", "system": "servo"}', "field 'format' = 'hyde-result/2'; expected 'hyde-result/1' "
                                                       "(written by another version of hyde"),
    ('{"format": "hyde-result/1", "system": "rig", "design": {}}', "field 'system' = 'rig' is not a known system"),
])
def test_a_truncated_or_foreign_json_is_one_line(tmp_path, text, line):
    from optimize.baseline import check

    path = tmp_path / "baseline.json"
    path.write_text(text)
    result = check(path)
    assert result.exit_code == EXIT_BAD_INPUT and not result.ok and result.drifts == []
    assert len(result.report.splitlines()) == 1 and line in result.report and str(path) in result.report


def test_the_truncated_baseline_itself_is_one_line(baseline, tmp_path):
    from optimize.baseline import check

    path = tmp_path / "cut.json"
    path.write_text(baseline.read_text()[:len(baseline.read_text()) // 2])
    result = check(path)
    assert result.exit_code == EXIT_BAD_INPUT and result.report.startswith(f"{path}: not valid JSON")


@pytest.mark.parametrize("edit, line", [
    (lambda d: d.pop("certification"), "missing field 'certification' (written before hyde certified designs"),
    (lambda d: d.pop("format"), "missing field 'format' (written by a hyde before result files carried"),
    (lambda d: d["certification"].pop("seeds"), "missing field 'certification.seeds'"),
    (lambda d: d["duty"].pop("dt_s"), "[duty] lacks dt_s"),
])
def test_an_older_baseline_names_the_missing_field_and_the_refresh(baseline, tmp_path, edit, line):
    from optimize.baseline import check

    result = check(_edited(baseline, tmp_path, edit))
    assert result.exit_code == EXIT_BAD_INPUT and len(result.report.splitlines()) == 1
    assert line in result.report
    assert result.report.endswith("rerun hyde optimize servo --config FILE --out DIR")


def test_the_smsp_baseline_of_an_older_hyde_names_its_missing_certification():
    """tests/data/smsp_ss5_baseline.json was written at b8a73f6, before designs were certified on
    unseen records: one line, the field and how to refresh the file (nothing is solved)."""
    from pathlib import Path

    from optimize.baseline import check

    path = Path(__file__).parents[1] / "data" / "smsp_ss5_baseline.json"
    result = check(path)
    assert result.exit_code == EXIT_BAD_INPUT and len(result.report.splitlines()) == 1
    assert result.report.startswith(f"{path}: missing field 'certification' (written before hyde certified designs on "
                                    f"unseen records); refresh it: put the file's ")
    assert result.report.endswith("requirements and duty tables in a TOML file and rerun hyde optimize smsp --config "
                                  "FILE --out DIR")


def test_a_baseline_without_the_verdict_section_loads(baseline, tmp_path):
    """The demo's result files have no verdict section: the certification's pass is the verdict.
    Loading is all that is asked here: an unknown tolerance is refused before any compute."""
    from optimize.baseline import check

    result = check(_edited(baseline, tmp_path, lambda d: d.pop("verdict")), tolerances={"pump_flow": 3})
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.report == "tolerance 'pump_flow' is not a quantity of this baseline; did you mean 'pump_flow_m3_s'?"


@pytest.mark.parametrize("tolerances, line", [
    ({"verdict": 1}, "tolerance 'verdict': a verdict takes no tolerance (it is kept or lost)"),
    ({"objective": -1}, "tolerance 'objective' = -1 is out of range; allowed 0 to 1000 (percent)"),
    ({"objective": float("nan")}, "tolerance 'objective' = nan is out of range; allowed 0 to 1000 (percent)"),
])
def test_bad_tolerances_are_refused_before_any_compute(baseline, tolerances, line):
    from optimize.baseline import check

    result = check(baseline, tolerances=tolerances)
    assert result.exit_code == EXIT_BAD_INPUT and result.report == line


def test_too_few_records_for_the_target_are_refused(baseline):
    from optimize.baseline import check

    result = check(baseline, records=5)
    assert result.exit_code == EXIT_BAD_INPUT and "at least 29 records" in result.report


def test_tolerances_from_the_command_line_and_a_toml_file(tmp_path):
    assert parse_tolerance("tracking error: worst=5") == ("tracking error: worst", 5.0)
    assert parse_tolerance("objective = 0.5 %") == ("objective", 0.5)
    with pytest.raises(BaselineError, match="must be NAME=PERCENT"):
        parse_tolerance("objective")
    toml = tmp_path / "tolerances.toml"
    toml.write_text('[tolerances]\nobjective = 0.5\n"tracking error: worst" = 10\n')
    assert load_tolerances(toml) == {"objective": 0.5, "tracking error: worst": 10.0}
    toml.write_text('[tolerance]\nobjective = 0.5\n')
    with pytest.raises(BaselineError, match="unknown table or key 'tolerance'; the file holds one"):
        load_tolerances(toml)
    toml.write_text('[tolerances]\nobjective = "small"\n')
    with pytest.raises(BaselineError, match="'objective' = 'small' is not a number"):
        load_tolerances(toml)


@pytest.mark.slow  # three checks of the SMSP optimum: each a solve and two certifications on 29 records
def test_the_demos_stored_optimum_passes_and_its_edits_fail(tmp_path):
    """The issue's end, on the demo's optimum as stored (tests/data/smsp_demo_optimum.json, hyde
    demo's optimum certified 29/29): it passes; its pump power edited by 5 % fails naming the pump;
    its heave tolerance tightened to 3.5 mm (its worst record leaves 4.32 mm of the 6.4 allowed)
    fails naming the heave tracking error."""
    from pathlib import Path

    from optimize.baseline import check

    path = Path(__file__).parents[1] / "data" / "smsp_demo_optimum.json"
    result = check(path, workers=2)
    assert result.ok, result.report

    def more_pump(data):
        data["design"]["pump_power_w"]["value"] *= 1.05

    result = check(_edited(path, tmp_path, more_pump), workers=2)
    assert [d.name for d in result.failed] == ["pump_power_w"], result.report

    def tighter(data):
        data["requirements"]["heave_tolerance_m"] = 0.0035

    result = check(_edited(path, tmp_path, tighter), workers=2)
    failed = [d.name for d in result.failed]
    assert "verdict" in failed and any(name.startswith("heave tracking error") for name in failed), result.report


def test_the_papers_90_kw_design_is_a_baseline_that_stays_not_certified(tmp_path):
    """The paper's published design (seeds/000: 90 kW, 114 L, 13.8 MPa, eq. 11's feedback), as
    make demo stores it, checked on every make test through the API a user's baseline test uses:
    it is certified again only (hyde did not solve it), fails on its first record as it did, and
    nothing moved.  (The demo's optimum, which needs a solve, is checked in the slow suite.)"""
    from design.control.cartesian import FEEDBACK_ONLY
    from design.systems.smsp_system import SYSTEM as SMSP
    from optimize.baseline import check
    from optimize.system_run import certify_design
    from studies.demo import paper_design

    design = paper_design(FEEDBACK_ONLY)
    design.certification = certify_design(SMSP, design.case, design.values)
    assert not design.certification.passed and design.certification.stopped_early
    path = tmp_path / "paper_design_feedback.json"
    write_json_atomic(path, result_data(SMSP, design, "paper design, eq. 11 feedback"))
    result = check(path)
    assert result.ok and result.exit_code == 0, result.report
    drifts = {d.name: d for d in result.drifts}
    assert drifts["verdict"].stored == drifts["verdict"].new == "not certified"
    assert json.loads(path.read_text())["parameters"]["pump_power_w"] == 90e3
