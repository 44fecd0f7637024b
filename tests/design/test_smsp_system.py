"""The SMSP on the system contract (design/systems/smsp_system.py): its declarations are the
model's own defaults, its model is the SMSP problem's, and its hooks refine the margin grid and
tighten the reserves as the SMSP's own road did (design.systems.smsp_reserves)."""
from dataclasses import replace
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from design.contract.checks import Check
from design.contract.variables import VariableSet
from design.systems.smsp import SMSPParams
from design.systems.smsp_design import DesignMargins, SMSPDuty, SMSPProblem, SMSPRequirements
from design.systems.smsp_system import (
    ONE_SETTING, OBJECTIVE_SCALE, SYSTEM, Duty, Parameters, Requirements, case_of, design_parts, problem,
)


def test_the_declared_defaults_are_the_models_defaults():
    """The paper's hardware (seeds/000 sec. 2.1-2.4), requirements, duty and reserves, unchanged
    by their declaration."""
    case = SYSTEM.case()
    assert case.parameters.hardware() == SMSPParams()
    assert case.requirements.smsp(SMSPParams()) == SMSPRequirements()
    assert case.requirements.margins() == DesignMargins()
    assert case.duty.smsp() == SMSPDuty()


def test_the_model_is_the_smsp_problems_at_a_point():
    """Objective and every row of the System's model equal SMSPProblem.build's at the initial guess,
    and the solver sees the objective over the scale optimize.smsp.optimize gave it (10)."""
    case = SYSTEM.case()
    variables = VariableSet(SYSTEM.variables(case))
    model = SYSTEM.model(case, variables.symbols())
    old_vars, old_objective, old_cons = SMSPProblem(SMSPParams(), SMSPRequirements(), SMSPDuty()).build()
    guess = SYSTEM.initial_guess(case)
    assert [v.name for v in old_vars.variables] == [v.name for v in variables.variables]
    at = ca.Function("new", [variables.scaled], [model.objective, model.constraints.vector()])
    before = ca.Function("old", [old_vars.scaled], [old_objective, old_cons.vector()])
    new_f, new_g = at(variables.scale(guess))
    old_f, old_g = before(old_vars.scale(guess))
    assert float(new_f) == pytest.approx(float(old_f), rel=1e-12)
    assert SYSTEM.objective_scale(case) == OBJECTIVE_SCALE == 10.0
    assert np.allclose(np.asarray(new_g), np.asarray(old_g), rtol=1e-12, atol=0)
    assert [g.name for g in model.constraints.groups] == [g.name for g in old_cons.groups]


def test_one_supply_setting_fixes_the_empty_table_fraction():
    case = SYSTEM.case(requirements=Requirements(supply_setting=ONE_SETTING))
    bounds = {v.name: (v.lower, v.upper) for v in SYSTEM.variables(case)}
    assert bounds["empty_table_supply_fraction"] == (1.0, 1.0)


def test_the_plant_family_follows_its_fields():
    req = Requirements(payload_kg=1000.0, plant_offset_m=0.5, bulk_modulus_low_pa=5e8, friction_factor_high=2.0)
    family = req.smsp(SMSPParams())
    assert family.payloads_kg == (0.0, 1000.0) and family.plant_offsets_m == (-0.5, 0.0, 0.5)
    assert family.bulk_moduli_pa == (5e8, SMSPParams().bulk_modulus_pa) and family.friction_factors == (1.0, 2.0)
    assert len(family.plants()) == 2 * 2 * 2 * 3 * 2


@pytest.mark.parametrize("text", ["1.5, x", "-2", "nan"])
def test_a_refined_grid_that_is_no_list_of_frequencies_is_refused(text):
    with pytest.raises(ValueError, match=r"^Requirements.margin_grid_refined_at_hz = .*allowed: positive frequencies"):
        Requirements(margin_grid_refined_at_hz=text)


def test_a_record_length_below_five_seconds_is_refused():
    with pytest.raises(ValueError, match=r"^Duty.verify_duration_s = 2.0 is too short; allowed 0"):
        Duty(verify_duration_s=2.0)


def test_the_unseen_records_never_overlap_the_pumps_training_records():
    with pytest.raises(ValueError, match="demand_seed = 501"):
        Duty(verify_seed=520).verify_seeds(5)


def test_the_reserves_round_trip_through_the_requirements():
    margins = DesignMargins(tracking_fraction=0.7, spool_reserve=0.1, margin_grid_refined_at_hz=(1.465, 2.25),
                            coincident_peaks=True, pump_reserve_m3_s=1e-4)
    assert Requirements().with_margins(margins).margins() == replace(margins, supply_reserve_pa=margins.supply_reserve_pa)


def _certification(*failed):
    return SimpleNamespace(static=[], worst_checks=list(failed), tallies=[])


def test_a_failed_tracking_check_tightens_the_tracking_fraction():
    """tightened_margins' rule: the fraction scales by limit / measured and 0.9 more."""
    case = SYSTEM.case()
    failed = Check("heave tracking error (payload 0 kN)", 8.0, 6.4, "mm", False)
    retry = SYSTEM.reserved_case(case, _certification(failed))
    assert retry.requirements.tracking_fraction == pytest.approx(0.8 * 6.4 / 8.0 * 0.9)
    assert retry.parameters == case.parameters and retry.duty == case.duty


def test_no_reserve_helps_a_failure_it_does_not_know():
    failed = Check("mast within travel (payload 0 kN)", 1.6, 1.5, "m", False)
    assert SYSTEM.reserved_case(SYSTEM.case(), _certification(failed)) is None


def test_a_margin_short_between_the_grid_frequencies_refines_the_case_there():
    """A heave gain five times too high leaves margins short off the grid: the refined case names
    those frequencies, and refined there already it names none."""
    case = SYSTEM.case()
    p, gains = design_parts(case, SYSTEM.initial_guess(case))
    values = {**SYSTEM.initial_guess(case), "heave_velocity_gain_1_s": 50 * gains.heave.velocity_gain_1_s}
    finer = SYSTEM.refined_case(case, values)
    assert finer is not None and finer.requirements.refined_at_hz()
    assert problem(finer).margins.margin_grid_refined_at_hz == finer.requirements.refined_at_hz()
    assert SYSTEM.refined_case(finer, values) is None


def test_the_models_own_objects_are_the_declared_case():
    """case_of (the SMSP's result files and studies before the contract) gives back the defaults,
    and a plant family the declarations cannot state is refused naming its field."""
    assert case_of(SMSPParams(), SMSPRequirements(), SMSPDuty()) == SYSTEM.case()
    spread = SMSPRequirements(bulk_moduli_pa=(5e8, 1e9), friction_factors=(0.5, 2.0), plant_offsets_m=(-1.0, 0.0, 1.0))
    case = case_of(SMSPParams(), spread, SMSPDuty(verify_duration_s=20.0), "feedback",
                   margins=DesignMargins(tracking_fraction=0.7))
    assert case.requirements.smsp(SMSPParams()) == spread and case.duty.smsp() == SMSPDuty(verify_duration_s=20.0)
    assert case.requirements.structure == "feedback" and case.requirements.tracking_fraction == 0.7
    with pytest.raises(ValueError, match=r"^plant_offsets_m = \(-1.0, 0.5\) cannot be declared"):
        case_of(SMSPParams(), SMSPRequirements(plant_offsets_m=(-1.0, 0.5)), SMSPDuty())


def test_fixed_hardware_holds_a_variable_at_its_parameter():
    """A catalogue part or a front's supply pressure: the variable's bounds close on the Parameters' value."""
    case = SYSTEM.case(Parameters(bore_m=0.1), Requirements(fixed_hardware="bore_m, pump_power_w"))
    bounds = {v.name: (v.lower, v.upper) for v in SYSTEM.variables(case)}
    assert bounds["bore_m"] == (0.1, 0.1) and bounds["pump_power_w"] == (90e3, 90e3)
    with pytest.raises(ValueError, match=r"^Requirements.fixed_hardware = 'bore': 'bore' is no hardware variable"):
        Requirements(fixed_hardware="bore")
