"""studies.smsp_row: an SMSP study point on the one path, as a row of the studies' CSV columns."""
import pytest

from design.systems.smsp import SMSPParams
from design.systems.smsp_design import SMSPDuty, SMSPRequirements
from studies.smsp_row import INFEASIBLE, hardware_summary, solve_point


def test_a_case_shown_infeasible_before_the_solve_is_a_row_with_the_reason():
    """Sea state 6 on a destroyer moves a mast 2.73 m from mid stroke (Table 1): beyond the 3 m
    travel; the row says so and nothing is solved or certified."""
    row = solve_point(SMSPParams(), SMSPRequirements(), SMSPDuty(sea_state=6))
    assert row["status"] == INFEASIBLE and not row["solved"] and not row["verified"]
    assert row["reason"].startswith("heave travel: the profile moves a mast 2.726 m from mid stroke")
    assert hardware_summary(row) == "-" and "records" not in row


def test_a_point_may_fix_a_variable_but_not_narrow_it():
    with pytest.raises(ValueError, match=r"^bounds\['bore_m'\] = \(0.06, 0.08\): a study point may only fix"):
        solve_point(SMSPParams(), SMSPRequirements(), SMSPDuty(), bounds={"bore_m": (0.06, 0.08)})


def test_the_studies_read_the_tables_hyde_optimize_smsp_reads(tmp_path):
    """A study's --config is the SMSP's declared tables, as hyde optimize smsp --config; the old
    [params] table is refused with the name it has now."""
    from design.contract.schema import ConfigError
    from studies.smsp_row import load_config_dict, parts_of_config

    good = tmp_path / "good.toml"
    good.write_text('[parameters]\nbulk_modulus_pa = 1.0e9\n[requirements]\npayload_kg = 2268.0\n[duty]\nship = "frigate"\n')
    params, req, duty = parts_of_config(load_config_dict(good))
    assert params.bulk_modulus_pa == 1e9 and req.payloads_kg == (0.0, 2268.0) and duty.ship == "frigate"
    old = tmp_path / "old.toml"
    old.write_text("[params]\nbore_m = 0.07\n")
    with pytest.raises(ConfigError, match=r"unknown section \[params\]; did you mean \[parameters\]\?"):
        load_config_dict(old)
