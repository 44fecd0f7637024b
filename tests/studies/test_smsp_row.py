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
