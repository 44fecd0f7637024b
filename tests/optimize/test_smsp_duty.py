"""The SMSP's duty model and the paper's energy argument (seeds/000, sec. 2.3-2.4)."""
import numpy as np
import pytest

from design.control.cartesian import FEEDBACK_ONLY, WITH_FEEDFORWARD
from design.systems.smsp import GRAVITY_M_S2, SMSPParams, load_pressures, paper_style_gains, with_unit_feedforward
from design.systems.smsp_simulate import simulate
from design.systems.smsp_design import (
    DutySamples, InfeasibleRequirements, SMSPDuty, SMSPProblem, SMSPRequirements, accumulator_trajectory, check_travel,
    decision_variables,
)

HEAVY = 22.0e3 / GRAVITY_M_S2
DUTY = SMSPDuty()  # sea state 5, destroyer, time scale 0.5: the paper's 0.4 g case (sec. 4)


@pytest.fixture(scope="module")
def samples():
    return DutySamples.from_profile(DUTY.profile("design"), DUTY.duty_dt_s, SMSPParams().mast_spacing_m)


def _supply_pressure(p, samples):
    loads = load_pressures(p, samples.acceleration, samples.velocity, 0.0)
    return np.asarray(accumulator_trajectory(p, samples.velocity, loads, DUTY.duty_dt_s, 0.0)).ravel()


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
    """The counterfactual of sec. 2.4, on the test above's criterion: with a 1 L accumulator the
    90 kW pump cannot keep the supply pressure above the heavy load plus the drop the valve needs
    at full opening during the up strokes (2.3-2.6 MPa short on this record).  The pump alone
    does keep it above the bare load pressure: at constant power it delivers more flow as the
    pressure falls."""
    p = SMSPParams().with_values(accumulator_volume_m3=0.001)
    ps = _supply_pressure(p, samples)
    valve = p.valve()
    loads = load_pressures(p, samples.acceleration, samples.velocity, HEAVY)
    shortfall = [np.min(ps - np.asarray(loads[i]) - valve.drop_needed(p.area_m2 * np.maximum(samples.velocity[i], 0.0), 1.0))
                 for i in range(2)]
    assert max(shortfall) < -1.0e6


# a small accumulator on a pump near the optimum's size: the supply balance is stiff at the
# compensator, and the supply pressure falls 2 MPa in one 0.1 s duty sample off it
SMALL_ACCUMULATOR = dict(accumulator_volume_m3=0.016, accumulator_precharge_pa=5.25e6, pump_power_w=30e3,
                         supply_pressure_pa=21e6)


def test_supply_pressure_follows_a_fine_integration_of_the_same_balance(samples):
    """The duty grid's supply pressure against LSODA on the same balance (model.supply_oil_rate,
    the valves' supply draw, flows from the profile's exact derivatives, 10 ms steps).  Measured 2026-12-17 for 16 L: 0.085
    MPa worst error with four sub-steps per sample, 0.79 MPa with one; 0.2 MPa is well inside
    the 0.5 MPa pressure reserve the optimiser keeps (DesignMargins)."""
    from scipy.integrate import solve_ivp

    from design.systems.smsp import supply_oil_rate

    p = SMSPParams().with_values(**SMALL_ACCUMULATOR)
    profile, arm, acc = DUTY.profile("design"), p.mast_spacing_m / 2.0, p.accumulator()

    def rate(t, oil):
        (_, hv, ha), (_, pv, pa) = (profile.derivatives(axis, np.array([t])) for axis in ("heave", "pitch"))
        v, a = (hv + arm * pv, hv - arm * pv), (ha + arm * pa, ha - arm * pa)
        loads = load_pressures(p, a, v, 0.0)
        ps = acc.pressure_pa(oil[0])
        supply = sum(float(p.valve().supply_draw_m3_s(p.area_m2 * v[i][0], ps, float(loads[i][0]))) for i in range(2))
        return [float(supply_oil_rate(p, oil[0], supply))]

    fine = solve_ivp(rate, (0.0, samples.t_s[-1]), [acc.oil_volume_m3(p.supply_pressure_pa)], method="LSODA",
                     t_eval=samples.t_s, max_step=0.01, rtol=1e-8, atol=1e-12)
    ps_fine = np.array([float(acc.pressure_pa(oil)) for oil in fine.y[0]])
    ps = _supply_pressure(p, samples)
    assert np.min(ps_fine) < 0.4 * p.supply_pressure_pa  # the record does drain this accumulator
    assert np.max(np.abs(ps - ps_fine)) < 0.2e6


def test_supply_pressure_sensitivities_stay_bounded_for_a_small_accumulator(samples):
    """d Ps(t) / d V_acc along the record, relative (V / Ps), at a 16 L accumulator.  Explicit
    Euler at the compensator, where h |d rate / d oil| > 2, made these grow step after step to
    1e34 (2026-12-17), which stalled MUMPS on front (a)'s small-accumulator points; the
    linearly implicit step keeps them of the order of one."""
    import casadi as ca

    p = SMSPParams().with_values(**SMALL_ACCUMULATOR)
    volume = ca.MX.sym("accumulator_volume_m3")
    symbolic = p.with_values(accumulator_volume_m3=volume)
    loads = load_pressures(p, samples.acceleration, samples.velocity, 0.0)
    ps = accumulator_trajectory(symbolic, samples.velocity, loads, DUTY.duty_dt_s, 0.0)
    sensitivity = ca.Function("s", [volume], [ca.jacobian(ps, volume) * volume / ps])(p.accumulator_volume_m3)
    relative = np.abs(np.asarray(sensitivity)).ravel()
    assert np.all(np.isfinite(relative)) and relative.max() < 10.0
    assert relative.max() > 0.01  # the accumulator does set the pressure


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
