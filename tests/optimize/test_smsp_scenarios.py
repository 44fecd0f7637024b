"""The duty is the sea state: several design records at once, unseen verification records."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from design.systems.smsp import SMSPParams
from design.systems.smsp_design import MAX_DESIGN_RECORDS, SMSPDuty, SMSPProblem, SMSPRequirements


def test_design_and_verification_records_have_the_same_length_and_differ():
    duty = SMSPDuty()
    design, unseen = duty.profile("design"), duty.profile("verify")
    # both 300 s of ship time at time scale 0.5: records of one duty, so a pass rate means something
    assert design.duration_s == unseen.duration_s == pytest.approx(150.0)
    assert design.seed != unseen.seed
    assert not np.allclose(design.components("heave").phase_rad, unseen.components("heave").phase_rad)


def test_verification_seeds_never_include_a_design_record():
    duty = SMSPDuty(design_seed=1, design_records=3, verify_seed=3)
    with pytest.raises(ValueError, match=r"verify_seed = 3 with 50 records includes seed 3, a record the optimiser saw"):
        duty.verify_seeds(50)
    assert SMSPDuty().verify_seeds(4) == [1001, 1002, 1003, 1004]


def test_verification_seeds_never_include_a_record_the_pump_was_sized_for():
    duty = SMSPDuty(demand_seed=990, demand_records=20)
    assert duty.demand_seeds() == list(range(990, 1010))
    with pytest.raises(ValueError, match=r"includes seed 1001, a record the optimiser saw .*demand_seed = 990"):
        duty.verify_seeds(50)


def test_the_pump_row_asks_the_sea_states_demand_quantile_not_the_design_records():
    """The training records' mean demand at the duty's quantile is above the design record's
    own (the record is one draw; its mean demand spreads by a CV of about 0.10), and a
    higher quantile asks more."""
    from design.systems.smsp_design import DutySamples, demand_mean_supply_velocity

    duty = SMSPDuty(design_duration_s=30.0, demand_records=10)
    s = DutySamples.from_profile(duty.profile("design"), duty.duty_dt_s, 2.0)
    own = float(np.mean(np.maximum(s.velocity[0], 0.0) + np.maximum(s.velocity[1], 0.0)))
    q999 = demand_mean_supply_velocity(duty, 2.0)
    q9 = demand_mean_supply_velocity(replace(duty, demand_quantile=0.9), 2.0)
    assert own < q999 and q9 < q999
    assert demand_mean_supply_velocity(replace(duty, demand_records=0), 2.0) == 0.0


def test_training_records_computed_elsewhere_give_the_same_demand():
    """The demo computes the training records on its cluster (prefetch_demand with the cluster's
    map); the demand is the same, each record is computed once, and what is kept is not asked again."""
    from statistics import NormalDist

    from design.systems.smsp_design import demand_mean_supply_velocity, prefetch_demand, record_mean_supply_velocity

    duty = SMSPDuty(design_duration_s=20.0, demand_records=4)
    asked = []

    def mapper(function, *columns):
        asked.append(list(columns[2]))
        return [function(*args) for args in zip(*columns)]

    prefetch_demand(duty, 2.25, mapper)
    prefetch_demand(duty, 2.25, mapper)
    assert asked == [duty.demand_seeds(), []]
    means = [record_mean_supply_velocity(duty, 2.25, seed) for seed in duty.demand_seeds()]
    expected = np.mean(means) + NormalDist().inv_cdf(duty.demand_quantile) * np.std(means, ddof=1)
    assert demand_mean_supply_velocity(duty, 2.25) == pytest.approx(expected, rel=1e-12)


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
    duty_groups = [g for g in c2.groups if g.name == "supply pressure margin, mast 1"]
    assert len(duty_groups) == 2 and duty_groups[1].labels[0].startswith("record 2, t = ")
    # the tracking rows stay one per plant: the peak is taken over the samples of every record
    assert sum(len(g.labels) for g in c2.groups if "tracking" in g.name) == \
        sum(n for name, n in rows1.items() if "tracking" in name)
    assert sum(len(g.labels) for g in c2.groups) > sum(rows1.values()) + 2 * 200


def test_the_pump_objective_prefers_the_higher_lowest_supply_at_the_same_pump():
    """SUPPLY_TIE_BREAK_KW_PER_MPA: of two designs with the same pump, the larger accumulator (less
    sag on the design record) has the lower objective, by 0.01 kW per MPa of lowest supply."""
    import casadi as ca

    from design.systems.smsp_design import SUPPLY_TIE_BREAK_KW_PER_MPA

    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty(design_duration_s=30.0))
    variables, objective, _ = problem.build()
    f = ca.Function("f", [variables.scaled], [objective, problem.outputs["lowest_supply_pressure_mpa"]])
    start = problem.initial_guess()
    small, large = ({**start, "accumulator_volume_m3": v} for v in (0.014, 0.060))
    f_small, low_small = (float(v) for v in f(variables.scale(small)))
    f_large, low_large = (float(v) for v in f(variables.scale(large)))
    assert low_large > low_small + 0.5  # MPa: the larger accumulator sags less
    assert f_small - f_large == pytest.approx(SUPPLY_TIE_BREAK_KW_PER_MPA * (low_large - low_small), rel=1e-9)


def test_coincident_peaks_add_rows_against_the_records_extremes():
    from design.systems.smsp_design import DesignMargins

    duty = SMSPDuty(design_duration_s=30.0)
    plain = SMSPProblem(SMSPParams(), SMSPRequirements(), duty)
    strict = SMSPProblem(SMSPParams(), SMSPRequirements(), duty, margins=DesignMargins(coincident_peaks=True))
    names = {g.name for g in strict.build()[2].groups} - {g.name for g in plain.build()[2].groups}
    assert names == {f"supply above the record's highest load pressure, mast {i}" for i in (1, 2)} | \
        {f"load pressure above the record's highest Ps fraction, mast {i}" for i in (1, 2)}


def test_each_payload_gets_its_own_supply_rows_with_the_reserves_of_design_margins():
    """Each payload runs at its own setting, so the supply margin, the Ps/6 guard, the pre-charge
    rule and the pump row are imposed per payload, each with its reserve."""
    from design.systems.smsp_design import PRECHARGE_RESERVE_PA, SUPPLY_RESERVE_PA, DesignMargins

    problem = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty(design_duration_s=30.0, demand_records=0))
    _, _, cons = problem.build()
    groups = {g.name: g for g in cons.groups}
    for name in ("supply pressure margin, mast 1", "supply pressure margin, mast 1 (lightest payload)"):
        assert np.all(groups[name].lower == SUPPLY_RESERVE_PA)
    for name in ("load pressure above Ps fraction, mast 2", "load pressure above Ps fraction, mast 2 (heaviest payload)"):
        assert np.all(groups[name].lower == DesignMargins().pressure_reserve_pa)
    for payload in ("lightest", "heaviest"):
        assert np.all(groups[f"pre-charge below working pressure ({payload} payload)"].lower == PRECHARGE_RESERVE_PA)
        assert f"pump capacity over the record ({payload} payload)" in groups
