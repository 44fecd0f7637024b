"""optimize/result.py: the result file round-trips, and a damaged one gets one clear line."""
import json

import pytest

from design.control.cartesian import FEEDBACK_ONLY
from design.systems.smsp import SMSPParams, paper_style_gains
from optimize.result import ResultFileError, load_result, result_dict, write_json_atomic
from optimize.smsp import SMSPDuty, SMSPRequirements


@pytest.fixture()
def paper_file(tmp_path):
    p = SMSPParams()
    data = result_dict(None, p, paper_style_gains(p), FEEDBACK_ONLY, SMSPRequirements(), SMSPDuty(), None, "paper")
    path = tmp_path / "result.json"
    write_json_atomic(path, data)
    return path


def test_round_trip(paper_file):
    p, gains, structure, req, duty, raw = load_result(paper_file)
    assert p == SMSPParams()
    assert gains == paper_style_gains(SMSPParams())
    assert structure == FEEDBACK_ONLY and req == SMSPRequirements() and duty == SMSPDuty()
    assert raw["design"]["pump_power_w"]["display_unit"] == "kW"
    assert len(raw["loops"]) == 2 * len(req.plants())


def test_atomic_write_leaves_no_temporary_files(paper_file):
    assert [f.name for f in paper_file.parent.iterdir()] == ["result.json"]


def _damage(path, edit):
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


def test_corrupt_json(paper_file):
    paper_file.write_text('{"format": "hyde-result/1", ')
    with pytest.raises(ResultFileError, match=r"result.json: not valid JSON"):
        load_result(paper_file)


def test_missing_file(tmp_path):
    with pytest.raises(ResultFileError, match=r"nothere.json: no such file"):
        load_result(tmp_path / "nothere.json")


def test_missing_field(paper_file):
    _damage(paper_file, lambda d: d.pop("design"))
    with pytest.raises(ResultFileError, match=r"result.json: missing field 'design'"):
        load_result(paper_file)


def test_value_out_of_range(paper_file):
    def edit(d):
        d["design"]["bore_m"]["value"] = -0.1
    _damage(paper_file, edit)
    with pytest.raises(ResultFileError, match=r"design.bore_m = -0.1 is out of range; allowed 0.05 to 0.16"):
        load_result(paper_file)


def test_value_not_a_number(paper_file):
    def edit(d):
        d["design"]["pump_power_w"]["value"] = "big"
    _damage(paper_file, edit)
    with pytest.raises(ResultFileError, match=r"design.pump_power_w.value must be a number"):
        load_result(paper_file)


def test_wrong_format(paper_file):
    _damage(paper_file, lambda d: d.update(format="other"))
    with pytest.raises(ResultFileError, match=r"field 'format' = 'other'; expected 'hyde-result/1'"):
        load_result(paper_file)
