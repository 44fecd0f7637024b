"""The SMSP's duty model and the paper's energy argument (seeds/000, sec. 2.3-2.4)."""
import numpy as np
import pytest

from design.control.cartesian import FEEDBACK_ONLY, WITH_FEEDFORWARD
from design.systems.smsp import GRAVITY_M_S2, SMSPParams, load_pressures, paper_style_gains, with_unit_feedforward
from optimize.simulate import simulate
from optimize.smsp import (
    DutySamples, InfeasibleRequirements, SMSPDuty, SMSPProblem, SMSPRequirements, accumulator_trajectory, check_travel,
    decision_variables,
)

HEAVY = 22.0e3 / GRAVITY_M_S2
DUTY = SMSPDuty()  # sea state 5, destroyer, time scale 0.5: the paper's 0.4 g case (sec. 4)


@pytest.fixture(scope="module")
def samples():
    return DutySamples.from_profile(DUTY.profile("design"), DUTY.duty_dt_s, SMSPParams().mast_spacing_m)


def _supply_pressure(p, samples):
    up = sum(np.maximum(v, 0.0) for v in samples.velocity)
    loads = load_pressures(p, samples.acceleration, samples.velocity, 0.0)
    return np.asarray(accumulator_trajectory(p, up, np.asarray(loads[0] + loads[1]).reshape(-1, 1), DUTY.duty_dt_s, 0.0)).ravel()


def test_paper_supply_with_accumulator_carries_sea_state_5(samples):
    """seeds/000 sec. 2.4: "the combined energy storage capacity of the accumulator and three way
    control strategy enable a significant reduction": 90 kW at 13.8 MPa with 114 L carries a
    duty whose peak is about 174 kW.  On the design record the supply pressure must stay above
    every load pressure plus the drop the valve needs (spool at full opening) at full payload."""
    p = SMSPParams()
    ps = _supply_pressure(p, samples)
    valve = p.valve()
    loads = load_pressures(p, samples.acceleration, samples.velocity, HEAVY)
    for i in range(2):
        need = np.asarray(loads[i]) + valve.drop_needed(p.area_m2 * np.maximum(samples.velocity[i], 0.0), 1.0)
        assert np.min(ps - need) > 0.0
    peak_demand_w = np.max(p.area_m2 * sum(np.maximum(v, 0.0) for v in samples.velocity) * ps)
    assert peak_demand_w > p.pump_power_w * 1.5  # the pump alone could not: peak well above 90 kW
    assert np.min(ps) > 0.9 * p.supply_pressure_pa  # and the 114 L hardly notice it


def test_without_the_accumulator_the_same_pump_cannot(samples):
    """The counterfactual of sec. 2.4: with a 1 L accumulator the 90 kW pump alone lets the
    supply pressure collapse below the load during the up strokes."""
    p = SMSPParams().with_values(accumulator_volume_m3=0.001)
    ps = _supply_pressure(p, samples)
    loads = load_pressures(p, samples.acceleration, samples.velocity, HEAVY)
    assert np.min(ps - np.asarray(loads[0])) < 0.0


def test_gravity_lowers_the_table_for_free(samples):
    """Sec. 2.3: the down stroke takes no supply flow, so the supply delivers only during up
    strokes: the mean supply flow is about half the mean absolute cylinder flow."""
    v = samples.velocity[0]
    assert np.mean(np.maximum(v, 0.0)) == pytest.approx(0.5 * np.mean(np.abs(v)), rel=0.1)


def test_travel_beyond_the_stroke_is_reported():
    """Sea state 6 on a destroyer asks 8.9 ft = 2.7 m of heave amplitude (Table 1), beyond the
    3.0 m travel: reported before any solve, with the numbers."""
    duty = SMSPDuty(sea_state=6)
    s = DutySamples.from_profile(duty.profile("design"), duty.duty_dt_s, 2.0)
    with pytest.raises(InfeasibleRequirements, match=r"heave travel: the profile moves a mast 2\.\d+ m from mid stroke"):
        check_travel(SMSPRequirements(), s)


def test_feedback_alone_cannot_track_but_feedforward_can():
    """Issue 2's linear estimate, checked in the nonlinear closed loop: eq. 11 feedback alone
    leaves errors of the order of 0.1-0.5 m on the time-scaled SS5 heave (about 1 m at
    0.2-0.4 Hz), while flow-inverting feedforward with textbook gains, on the same feedback,
    brings them to the millimetre range (below 20 mm, more than 20 times smaller); meeting
    6.4 mm is the optimiser's job."""
    p = SMSPParams()
    fb = paper_style_gains(p)
    profile = DUTY.profile("verify")
    err_fb = np.max(np.abs(simulate(p, fb, FEEDBACK_ONLY, profile, HEAVY).heave_error_m))
    err_ff = np.max(np.abs(simulate(p, with_unit_feedforward(fb, p), WITH_FEEDFORWARD, profile, HEAVY).heave_error_m))
    assert 0.1 < err_fb < 1.0
    assert err_ff < 20e-3 and err_fb / err_ff > 20


def test_structure_is_checked():
    with pytest.raises(ValueError, match="structure = 'pid' is not allowed; choose one of: feedback, feedforward"):
        decision_variables(SMSPRequirements(), "pid")


def test_every_variable_has_bounds_scale_and_unit():
    for v in decision_variables(SMSPRequirements()):
        assert v.lower < v.upper and v.nominal > 0 and v.display_unit != "" and v.description


def test_initial_guess_is_inside_the_bounds():
    prob = SMSPProblem(SMSPParams(), SMSPRequirements(), DUTY)
    guess = prob.initial_guess()
    for v in decision_variables(prob.requirements):
        assert v.lower <= guess[v.name] <= v.upper, v.name
