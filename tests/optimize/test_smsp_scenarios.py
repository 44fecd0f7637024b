"""The duty is the sea state: several design records at once, unseen verification records."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from design.systems.smsp import SMSPParams
from optimize.smsp import MAX_DESIGN_RECORDS, SMSPDuty, SMSPProblem, SMSPRequirements


def test_design_and_verification_records_have_the_same_length_and_differ():
    duty = SMSPDuty()
    design, unseen = duty.profile("design"), duty.profile("verify")
    # both 300 s of ship time at time scale 0.5: records of one duty, so a pass rate means something
    assert design.duration_s == unseen.duration_s == pytest.approx(150.0)
    assert design.seed != unseen.seed
    assert not np.allclose(design.components("heave").phase_rad, unseen.components("heave").phase_rad)


def test_verification_seeds_never_include_a_design_record():
    duty = SMSPDuty(design_seed=1, design_records=3, verify_seed=3)
    with pytest.raises(ValueError, match=r"verify_seed = 3 with 50 records includes design record seed 3"):
        duty.verify_seeds(50)
    assert SMSPDuty().verify_seeds(4) == [1001, 1002, 1003, 1004]


@pytest.mark.parametrize("bad", [0, MAX_DESIGN_RECORDS + 1, 2.0])
def test_design_records_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match=f"design_records = {bad!r} must be an integer from 1 to {MAX_DESIGN_RECORDS}"):
        SMSPDuty(design_records=bad)


def test_each_design_record_adds_its_own_duty_rows_and_tracking_samples():
    req, params = SMSPRequirements(), SMSPParams()
    short = {"design_duration_s": 30.0}
    one = SMSPProblem(params, req, replace(SMSPDuty(**short), design_records=1))
    two = SMSPProblem(params, req, replace(SMSPDuty(**short), design_records=2))
    assert [r.seed for r in two.profiles] == [1, 2]
    _, _, c1 = one.build()
    _, _, c2 = two.build()
    rows1 = {g.name: len(g.labels) for g in c1.groups}
    duty_groups = [g for g in c2.groups if g.name.startswith("supply pressure margin, mast 1")]
    assert len(duty_groups) == 2 and duty_groups[1].labels[0].startswith("record 2, t = ")
    # the tracking rows stay one per plant: the peak is taken over the samples of every record
    assert sum(len(g.labels) for g in c2.groups if "tracking" in g.name) == \
        sum(n for name, n in rows1.items() if "tracking" in name)
    assert sum(len(g.labels) for g in c2.groups) > sum(rows1.values()) + 2 * 200
