"""optimize/smsp_result.py: the result file round-trips, and a damaged one gets one clear line."""
import json

import pytest

from design.control.cartesian import FEEDBACK_ONLY
from design.systems.smsp import SMSPParams, paper_style_gains
from optimize.smsp_result import ResultFileError, load_result, result_dict, write_json_atomic
from design.systems.smsp_design import SMSPDuty, SMSPRequirements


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


# --- the tables params, requirements, duty: checked against the TOML schema's ranges ---------
@pytest.mark.parametrize("section, key, value, message", [
    ("requirements", "payloads_kg", 5, "field 'requirements.payloads_kg' = 5 must be a list of numbers"),
    ("requirements", "payloads_kg", [0, "a"], "field 'requirements.payloads_kg[1]' = 'a' must be a number (kg)"),
    ("requirements", "payloads_kg", [], "field 'requirements.payloads_kg' must not be empty"),
    ("requirements", "plant_offsets_m", [0.0, None], "field 'requirements.plant_offsets_m[1]' = null must be a number (m)"),
    ("requirements", "friction_factors", [1.0, float("inf")],
     "field 'requirements.friction_factors[1]' = inf must be a finite number"),
    ("requirements", "bulk_moduli_pa", [1e12],
     "field 'requirements.bulk_moduli_pa[0]' = 1e+12 is out of range; allowed 1e+08 to 2.5e+09 Pa"),
    ("requirements", "damping", "x", "field 'requirements.damping' = 'x' must be a number"),
    ("requirements", "damping", 5.0, "field 'requirements.damping' = 5 is out of range; allowed 0.05 to 2"),
    ("duty", "time_scale", None, "field 'duty.time_scale' = null must be a number"),
    ("duty", "sea_state", True, "field 'duty.sea_state' = true must be an integer"),
    ("duty", "ship", "cruiser", "field 'duty.ship' = 'cruiser' is not allowed; choose one of: carrier, destroyer, frigate"),
    ("params", "mast_spacing_m", 0, "field 'params.mast_spacing_m' = 0 is out of range; allowed 0.5 to 10 m"),
    ("params", "viscous_friction_ns_m", "nan", "field 'params.viscous_friction_ns_m' = 'nan' must be a number (N s/m)"),
    ("params", "bore_m", 10**400, "field 'params.bore_m' = 10000...000 (401 digits) is out of range; allowed 0.02 to 0.3 m"),
    ("params", "bore_mm", 83.0, "unknown field 'params.bore_mm'; did you mean 'params.bore_m'?"),
    ("requirements", "plant_offsets_m", [-3.0, 0.0],
     "plant_offsets_m = -3 m puts a plant outside the cylinder (stroke_m = 3.36 m); allowed -1.6128 to 1.6128 m"),
])
def test_damaged_table_value_names_file_and_field(paper_file, section, key, value, message):
    _damage(paper_file, lambda d: d[section].update({key: value}))
    with pytest.raises(ResultFileError) as info:
        load_result(paper_file)
    text = str(info.value)
    assert text.startswith(f"{paper_file}: {message}") and "\n" not in text, text


def test_duty_durations_may_be_null_and_ship_is_canonical(paper_file):
    _damage(paper_file, lambda d: d["duty"].update(ship=" Frigate ", verify_duration_s=None, design_duration_s=30))
    _, _, _, _, duty, _ = load_result(paper_file)
    assert duty.ship == "frigate" and duty.verify_duration_s is None and duty.design_duration_s == 30.0


def test_lists_become_tuples(paper_file):
    _, _, _, req, _, _ = load_result(paper_file)
    assert isinstance(req.payloads_kg, tuple) and isinstance(req.plant_offsets_m, tuple)


def test_design_value_beyond_float_range(paper_file):
    _damage(paper_file, lambda d: d["design"]["bore_m"].update(value=10**400))
    with pytest.raises(ResultFileError, match=r"design.bore_m.value must be a finite number$"):
        load_result(paper_file)


def test_directory_says_so_and_suggests_result_json(paper_file):
    with pytest.raises(ResultFileError) as info:
        load_result(paper_file.parent)
    assert str(info.value) == f"{paper_file.parent}: is a directory, not a result file; did you mean {paper_file}?"
    empty = paper_file.parent / "empty"
    empty.mkdir()
    with pytest.raises(ResultFileError, match=r"empty: is a directory, not a result file; expected a result file, "
                                              r"e\.g\. .*empty/result\.json"):
        load_result(empty)


def test_solver_diagnosis_is_stored():
    from types import SimpleNamespace

    p = SMSPParams()
    solve = SimpleNamespace(status="Invalid_Number_Detected", success=False, iterations=0, wall_time_s=0.1,
                            objective=0.0, at_bounds=[], constraints=[],
                            diagnosis="Ipopt status Invalid_Number_Detected; non-finite values or derivatives:\nat ...")
    data = result_dict(SimpleNamespace(solve=solve), p, paper_style_gains(p), FEEDBACK_ONLY, SMSPRequirements(),
                       SMSPDuty(), None)
    assert data["solver"]["diagnosis"] == solve.diagnosis


def test_a_file_from_before_the_per_payload_setting_means_one_setting(paper_file):
    """A design variable added after a file was written takes the value the file meant
    (optimize.smsp.IMPLIED_BEFORE); any other missing variable stays an error."""
    _damage(paper_file, lambda d: d["design"].pop("empty_table_supply_fraction"))
    p, *_ = load_result(paper_file)
    assert p.empty_table_supply_fraction == 1.0
    _damage(paper_file, lambda d: d["design"].pop("bore_m"))
    with pytest.raises(ResultFileError, match=r"design.bore_m is missing"):
        load_result(paper_file)
