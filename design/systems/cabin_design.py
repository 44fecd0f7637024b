"""The forwarder-cabin co-design model: decision variables, the design they describe, and the
constraint rows the optimiser holds for the roll damping targets (issue 4).

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis MMK 2016:13), "the thesis".
The rig and its controller are :mod:`design.systems.cabin` and
:mod:`design.control.cabin_controllers`; the contract System is :mod:`design.systems.cabin_system`.

The one model, two views:

* the optimiser's constraints are the closed loop's exact linearisation at rest
  (:func:`design.systems.cabin_linear.roll_design_function`, delay by a [3/3] Pade
  approximant, the extend/retract mean for a sine): damping 1 - |H| at each test frequency,
  the flow command and the oil-spring force per unit lower roll rate, the relative roll, and
  the input sensitivity |S| of the cylinder loops on a frequency grid;
* two first-principles corrections for what a linearisation at rest cannot see, each found
  by the verification failing without it: the seal friction's reversal ringing on the oil
  column (:func:`design.systems.cabin_linear.friction_ringing_loss`, subtracted from the
  damping: a 50 mm bore lost 6 points at 0.5 Hz to it) and the drift the direction switching
  rectifies out of unequal extend/retract responses (:func:`drift_offset_m`, added to the
  stroke: an optimum without it drifted 164 mm against a 100 mm half-stroke);
* the checks (:mod:`design.systems.cabin_checks`) simulate the same dynamics with the exact
  delay buffer, direction switches, low-flow map, command limit and Stribeck friction.

Objective (stated): ``"hydraulic_power"`` minimises the installed hydraulic power of the four
valves at their rating, 4 Ps Q_rated [W] (the pump must deliver the rated flow of every valve
at the supply pressure; the roll test drives all four at once, two extending and two
retracting).  ``"valve_flow"`` minimises Q_rated [L/min] with a tie-break on Ps; ``"damping"``
maximises the damping at ``objective_frequency_hz`` (the delay study).

Decision variables: bore and rod (ISO 6020/2 area ratios 1.25 to 2), valve rated flow,
supply pressure, the velocity loops' gains per direction in pole-placement units
(t0 k / A and s0 k / A: ``pole_placement_gains`` has 2 and 1), one integral rate, and the
compensator's numbers (prediction horizon and filter of ``"feedforward"``; the Smith
predictor's model is the identified plant with the nominal delay, nothing to choose).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from design.components.fluid import hydraulic_power_w
from design.contract.constraints import ConstraintSet
from design.contract.variables import Variable
from design.control import cabin_controllers as ctl
from design.systems import cabin_geometry as geo
from design.systems import cabin_linear as lin
from design.systems.cabin import LPM, CabinParams

PADE_ORDER = 3
SENSITIVITY_GRID_HZ = tuple(float(f) for f in np.concatenate([np.logspace(np.log10(0.1), np.log10(5.0), 60),
                                                                np.logspace(np.log10(5.0), np.log10(30.0), 150)[1:]]))
"""|S| rows: 0.1-5 Hz in 6.9 % steps (the loops cross over at 1-4 Hz, broad peaks), 5-30 Hz in
1.2 % steps: a small bore puts a sharp extend oil-column peak at 10-15 Hz (a 10 Hz grid missed
one, |S| = 4.5 measured; a 3.7 % grid missed another by 7 %).  The optimiser designs to
max_sensitivity less sensitivity_reserve for what falls between the rows."""

ROLL_TESTS = ((0.5, 6.0, "damping_0_5_hz"), (1.0, 4.0, "damping_1_hz"), (1.5, 2.0, "damping_1_5_hz"),
              (2.0, 2.0, "damping_2_hz"))
"""The Stewart rig's roll tests (sec. 4.2: 6 deg at 0.5 Hz, 4 deg at 1 Hz, 2 deg at 1.5 and 2 Hz):
(frequency [Hz], amplitude [deg], the Requirements field of its damping target)."""
FREQUENCIES_HZ = tuple(f for f, _, _ in ROLL_TESTS)
OBJECTIVES = ("hydraulic_power", "valve_flow", "damping")
SUPPLY_TIE_BREAK_L_MIN_PER_MPA = 0.01
OBJECTIVE_SCALE = 10.0
"""The valve-flow and damping objectives reach the solver divided by this, to order one
(cabin_system.CabinSystem.objective_scale); the model states them in their own unit."""
ROD_TO_BORE = (math.sqrt(1.0 - 1.0 / 1.25), math.sqrt(1.0 - 1.0 / 2.0))
"""ISO 6020/2 area ratios A_a / A_b from 1.25 to 2 (REFERENCE.md): rod / bore 0.447 to 0.707."""


def test_points(req) -> list[tuple[float, float, float]]:
    """(frequency [Hz], amplitude [deg], damping target [-]) of each roll test of ``req``."""
    return [(f, a, getattr(req, name)) for f, a, name in ROLL_TESTS]


def delays_s(nominal_s: float, spread_s: float) -> tuple[float, ...]:
    """The delays of the plant family: nominal - spread, nominal, nominal + spread (whole ms)."""
    out = (nominal_s - spread_s, nominal_s, nominal_s + spread_s) if spread_s > 0 else (nominal_s,)
    return tuple(round(x, 6) for x in out)


@dataclass(frozen=True)
class CabinDesign:
    """A complete design: rig parameters, loop gains, compensator and supply pressure [SI]."""

    params: CabinParams
    gains: ctl.RSTGains
    compensator: ctl.DelayCompensator
    supply_pressure_pa: float

    @property
    def hydraulic_power_w(self):
        """Installed hydraulic power of the four valves at their rating, 4 Ps Q_rated [W]."""
        return hydraulic_power_w(4.0 * self.params.valve_rated_flow_m3_s, self.supply_pressure_pa)


def decision_variables(req, kind: str) -> list[Variable]:
    """Bounds, scales and units of every decision variable for compensator ``kind``."""
    ctl.check_compensator_kind(kind)
    out = [
        Variable("bore_m", 0.04, 0.125, 0.08, "cylinder bore (ISO 3320 40-125 mm)", "mm", 1e3),
        Variable("rod_m", 0.02, 0.09, 0.045, "cylinder rod diameter", "mm", 1e3),
        Variable("valve_rated_flow_m3_s", 10.0 * LPM, req.max_valve_rated_flow_m3_s, 60.0 * LPM,
                 "valve rated flow (command limit)", "L/min", 1.0 / LPM),
        Variable("supply_pressure_pa", 3e6, req.max_supply_pressure_pa, 1e7, "supply pressure Ps", "MPa", 1e-6),
        Variable("extend_feedforward_gain", 0.2, 5.0, 2.0, "extend T = t0 k / A (pole placement: speedup)", "-"),
        Variable("extend_feedback_gain", 0.0, 5.0, 1.0, "extend S = s0 k / A (pole placement: speedup - 1)", "-"),
        Variable("retract_feedforward_gain", 0.2, 5.0, 2.0, "retract T = t0 k / A", "-"),
        Variable("retract_feedback_gain", 0.0, 5.0, 1.0, "retract S = s0 k / A", "-"),
        Variable("integral_rate_1_s", 0.05, 10.0, 1.0, "integral rate k_i k / A of both directions", "1/s"),
    ]
    if kind == ctl.FEEDFORWARD:
        out += [Variable("prediction_horizon_s", 0.0, 0.3, 0.05, "feedforward prediction horizon tau_p", "ms", 1e3),
                Variable("prediction_filter_s", 0.01, 0.3, 0.03, "prediction derivative filter T_f", "ms", 1e3)]
    return out


def rig_params(base: CabinParams, values: dict, delay_s: float | None = None) -> CabinParams:
    """The rig with the design's cylinders and valve (numbers or symbols).

    The valve family scales with its rating: the low-flow inaccuracy (2.5 L/min of the 90 L/min
    spool, sec. 4.1.2; cabin.py's 1 L/min dead band) and the meter-out conductance (half the
    rating at 1 MPa, cabin.py) are taken proportional to the rated flow.
    """
    ratio = values["valve_rated_flow_m3_s"] / base.valve_rated_flow_m3_s
    changes = {"bore_m": values["bore_m"], "rod_m": values["rod_m"],
               "valve_rated_flow_m3_s": values["valve_rated_flow_m3_s"],
               "low_flow_threshold_m3_s": base.low_flow_threshold_m3_s * ratio,
               "low_flow_deadband_m3_s": base.low_flow_deadband_m3_s * ratio,
               "meter_out_conductance_m3_s_pa": base.meter_out_conductance_m3_s_pa * ratio}
    if delay_s is not None:
        changes["command_delay_s"] = delay_s
    return base.with_values(**changes)


def loop_gains(p: CabinParams, values: dict) -> ctl.RSTGains:
    """RST gains from the pole-placement units: t0 = T A / k, s0 = S A / k, k_i = rate A / k."""
    ext = p.piston_area_m2 / p.valve_extend_gain
    ret = p.annulus_area_m2 / p.valve_retract_gain
    rate = values["integral_rate_1_s"]
    return ctl.RSTGains(values["extend_feedforward_gain"] * ext, values["extend_feedback_gain"] * ext, rate * ext,
                        values["retract_feedforward_gain"] * ret, values["retract_feedback_gain"] * ret, rate * ret)


def gain_values(p: CabinParams, gains: ctl.RSTGains) -> dict:
    """The inverse of :func:`loop_gains` (the integral rate is the extend one)."""
    ext = p.piston_area_m2 / p.valve_extend_gain
    ret = p.annulus_area_m2 / p.valve_retract_gain
    return {"extend_feedforward_gain": gains.extend_t0_m2 / ext, "extend_feedback_gain": gains.extend_s0_m2 / ext,
            "retract_feedforward_gain": gains.retract_t0_m2 / ret, "retract_feedback_gain": gains.retract_s0_m2 / ret,
            "integral_rate_1_s": gains.extend_ki_m2_s / ext}


def split_values(values: dict, base: CabinParams, kind: str) -> CabinDesign:
    """The design a dict of decision values describes, on ``base``'s (nominal) delay, which is
    also the compensator's model delay."""
    p = rig_params(base, values)
    comp = ctl.DelayCompensator(kind, values.get("prediction_horizon_s", 0.0), values.get("prediction_filter_s", 0.02),
                                base.command_delay_s)
    return CabinDesign(p, loop_gains(p, values), comp, values["supply_pressure_pa"])


def design_values(design: CabinDesign) -> dict[str, float]:
    """The design's decision values {name: value} [SI], the inverse of :func:`split_values`.

    Gains are in pole-placement units (:func:`gain_values`); the predictor's horizon and filter
    appear only for a ``"feedforward"`` compensator.
    """
    p, comp = design.params, design.compensator
    out = {"bore_m": p.bore_m, "rod_m": p.rod_m, "valve_rated_flow_m3_s": p.valve_rated_flow_m3_s,
           "supply_pressure_pa": design.supply_pressure_pa, **gain_values(p, design.gains)}
    if comp.kind == ctl.FEEDFORWARD:
        out.update(prediction_horizon_s=comp.prediction_horizon_s, prediction_filter_s=comp.prediction_filter_s)
    return {k: float(v) for k, v in out.items()}


def thesis_design(base: CabinParams | None = None, supply_pressure_pa: float = 16e6) -> CabinDesign:
    """hyde's model of the thesis's rig and controller: cabin.py's hardware, pole placement at
    twice the valve pole with integral rate 1 1/s (cabin_controllers.py), no compensator.  The
    thesis gives no supply pressure; 16 MPa is a guess marked as such wherever it is shown."""
    p = base or CabinParams()
    return CabinDesign(p, ctl.pole_placement_gains(p), ctl.DelayCompensator(ctl.NO_COMPENSATOR,
                       model_delay_s=p.command_delay_s), supply_pressure_pa)


def lower_rate_amplitude_rad_s(amplitude_deg, frequency_hz):
    """Peak lower-frame roll rate of the test sine a sin(w t): a w [rad/s]."""
    return math.radians(amplitude_deg) * 2.0 * math.pi * frequency_hz


def test_problems(req) -> list[str]:
    """Roll tests whose lower-frame roll alone is beyond the frames' limit: no design meets them."""
    return [f"requirements.max_roll_deg = {req.max_roll_deg:g} is below the {a:g} deg roll test at {f:g} Hz; "
            f"allowed: at least {a:g}" for f, a, _ in test_points(req) if a > req.max_roll_deg]


def reversal_loss(p: CabinParams, amplitude_deg, frequency_hz):
    """The damping a roll test of ``amplitude_deg`` at ``frequency_hz`` loses to the seal friction's
    reversal, :func:`design.systems.cabin_linear.friction_ringing_loss` at the test's lower roll-rate
    amplitude [-]: what the design model subtracts from the linear 1 - |H|, in the co-design and in
    the calibration to measured damping (optimize/cabin_calibration.py) alike."""
    return lin.friction_ringing_loss(p, lower_rate_amplitude_rad_s(amplitude_deg, frequency_hz))


def design_damping(p: CabinParams, linear_damping, req):
    """The damping the optimiser designs with (tests x delays): the linear 1 - |H| less
    :func:`reversal_loss` at each test's amplitude."""
    loss = ca.vertcat(*[reversal_loss(p, a, f) for f, a, _ in test_points(req)])
    return linear_damping - ca.repmat(loss, 1, linear_damping.shape[1])


def drift_offset_m(design: CabinDesign, values: dict, asymmetry_rate):
    """Cylinder offset the direction switching leaves against the integral action [m].

    Each cylinder spends half a period in each direction; when the two branches' relative
    velocities differ by dV = (w/2) |H_e - H_r| R (R the lower roll-rate amplitude), one period
    moves it by 2 dV / w net, a mean drift dV / pi.  The integral action pulls back at
    rate / (1 + S) per metre of offset (its flow passes the velocity feedback's static loop
    gain S, the mean of the two directions' in pole-placement units), so the offset settles at
    dV (1 + S) / (pi rate).  A first-harmonic estimate: the stroke constraint carries it, the
    checks measure the real drift.
    """
    feedback = 0.5 * (values["extend_feedback_gain"] + values["retract_feedback_gain"])
    velocity = design.params.frame_width_m / 2.0 * asymmetry_rate
    return velocity * (1.0 + feedback) / (math.pi * values["integral_rate_1_s"])


def damping_label(frequency_hz: float) -> str:
    """Name of the damping requirement at one roll test, shared by the constraint and its check.
    The target stays out of it: a best compromise lowers the target of the same requirement."""
    return f"roll damping at {frequency_hz:g} Hz"


def design_function(kind: str) -> ca.Function:
    """The linear roll responses the constraints read, at the test frequencies and the |S| grid
    (:func:`design.systems.cabin_linear.roll_design_function`)."""
    return lin.roll_design_function(FREQUENCIES_HZ, SENSITIVITY_GRID_HZ, PADE_ORDER, kind)


@dataclass
class Rows:
    """What :func:`build` gives the System's model: the objective, the constraints and the outputs."""

    objective: object
    constraints: ConstraintSet
    outputs: dict


def build(base: CabinParams, req, kind: str, delays: tuple, x: dict) -> Rows:
    """The NLP of the decision symbols ``x``: one plant per delay of ``delays`` (``base`` holds the
    nominal one); outputs: hydraulic power [kW], valve rating [L/min], linear and design damping
    per test frequency at the nominal delay."""
    design = split_values(x, base, kind)
    plants = [rig_params(base, x, d) for d in delays]
    fn = design_function(kind).map(len(plants))
    pv = ca.horzcat(*[ca.vertcat(*pl.to_list()) for pl in plants])
    gv = ca.repmat(ca.vertcat(*design.gains.to_list()), 1, len(plants))
    cv = ca.repmat(ca.vertcat(*design.compensator.to_list()), 1, len(plants))
    out = dict(zip(fn.name_out(), fn(pv, gv, cv)))
    cons = ConstraintSet()
    add_constraints(cons, req, design, out, delays, x)
    p = design.params
    power_w = design.hydraulic_power_w
    nominal = delays.index(round(base.command_delay_s, 6))
    outputs = {"hydraulic_power_kw": power_w / 1e3, "valve_rated_flow_l_min": p.valve_rated_flow_m3_s / LPM}
    damping = design_damping(p, out["damping"], req)
    for k, f in enumerate(FREQUENCIES_HZ):
        outputs[f"linear_damping_{f:g}_hz"] = out["damping"][k, nominal]
        outputs[f"design_damping_{f:g}_hz"] = damping[k, nominal]
    if req.objective == "hydraulic_power":
        objective = power_w
    elif req.objective == "valve_flow":
        objective = p.valve_rated_flow_m3_s / LPM + SUPPLY_TIE_BREAK_L_MIN_PER_MPA * design.supply_pressure_pa / 1e6
    else:
        # |H|^2 + loss^2 for 1 - damping = |H| + loss: the same optimum direction, but smooth
        # where a predictor drives |H| to zero (|H| itself has no derivative there; Ipopt
        # failed on the 20-60 ms feedforward designs, 94-96 % damping, with it)
        k = FREQUENCIES_HZ.index(req.objective_frequency_hz)
        loss = out["damping"][k, nominal] - damping[k, nominal]
        objective = 10.0 * ((1.0 - out["damping"][k, nominal]) ** 2 + loss**2) + 1e-7 * power_w
    return Rows(objective, cons, outputs)


def add_constraints(cons: ConstraintSet, req, design: CabinDesign, out: dict, delays, values: dict):
    """The rows of the co-design, each group named with the check that re-verifies it in the
    nonlinear loop (``checked_by``: design.systems.cabin_checks)."""
    p = design.params
    labels = [f"delay {1e3 * d:.0f} ms" for d in delays]
    damping = design_damping(p, out["damping"], req)
    tests = test_points(req)
    for k, (f, a, target) in enumerate(tests):
        cons.add(damping_label(f), damping[k, :], target + req.damping_reserve, np.inf, "-", 0.1,
                 labels, "1 - |H| of the linear closed loop (extend/retract mean) less the friction "
                 "reversal's ringing, per delay", checked_by=damping_label(f))
    rates = [lower_rate_amplitude_rad_s(a, f) for f, a, _ in tests]
    rate = ca.DM(rates)
    test_labels = [f"{f:g} Hz, {a:g} deg, {lab}" for lab in labels for f, a, _ in tests]
    allowed = req.command_fraction * p.valve_rated_flow_m3_s
    for branch in ("extend", "retract"):
        amplitude = req.harmonic_factor * out[f"command_{branch}"] * ca.repmat(rate, 1, len(delays))
        cons.add(f"valve flow within rating ({branch})", allowed - ca.vec(amplitude), 0.0, np.inf, "m^3/s", 1e-3,
                 test_labels, f"{req.command_fraction:g} x rated flow - {req.harmonic_factor:g} x first-harmonic "
                 "flow command", checked_by="valve flow within rating")
    load = p.breakaway_load_n
    force = req.harmonic_factor * out["force_extend"] * ca.repmat(rate, 1, len(delays))
    pressure = (load + ca.vec(force)) / p.piston_area_m2
    cons.add("supply pressure carries the load", design.supply_pressure_pa - req.compensator_margin_pa - pressure,
             0.0, np.inf, "Pa", 1e6, test_labels,
             "Ps - compensator margin - (m g / 4 + breakaway friction + dynamic oil-spring force) / A_a",
             checked_by="supply pressure carries the load")
    half_stroke = p.stroke_m / 2.0 - req.stroke_reserve_m
    angle = ca.DM([math.radians(a) for _, a, _ in tests])
    relative = out["relative"] * ca.repmat(angle, 1, len(delays))
    stroke = p.frame_width_m / 2.0 * ca.sin(ca.vec(relative))
    offset = drift_offset_m(design, values, out["asymmetry"] * ca.repmat(rate, 1, len(delays)))
    cons.add("stroke", half_stroke - stroke - ca.vec(offset), 0.0, np.inf, "m", 0.01, test_labels,
             "half stroke - reserve - cylinder amplitude (w/2) sin(relative roll) - drift offset", checked_by="stroke")
    max_roll = min(math.radians(req.max_roll_deg), float(geo.max_roll_rad(p.frame_width_m, p.stroke_m)))
    cons.add("relative roll within the frames' limit", max_roll - ca.vec(relative), 0.0, np.inf, "rad", 0.1,
             test_labels, "sec. 3.2.4: 11 deg", checked_by="relative roll within")
    s_labels = [f"{b}, {f:.3g} Hz, {lab}" for lab in labels for b in ("extend", "retract") for f in SENSITIVITY_GRID_HZ]
    ms2 = (req.max_sensitivity - req.sensitivity_reserve) ** 2
    sens = ca.vertcat(*[ca.vertcat(out["sensitivity_extend"][:, j], out["sensitivity_retract"][:, j])
                        for j in range(len(delays))])
    cons.add(f"loop sensitivity |S| <= {req.max_sensitivity:g}", ms2 - sens, 0.0, np.inf, "-", ms2, s_labels,
             "input sensitivity of the cylinder loops (roll pattern), squared; keeps the loops stable",
             checked_by=("loop sensitivity peak |S|", "closed loop stable"))
    cons.add("rod to bore ratio", ca.vertcat(p.rod_m - ROD_TO_BORE[0] * p.bore_m, ROD_TO_BORE[1] * p.bore_m - p.rod_m),
             0.0, np.inf, "m", 0.01, ["ISO 6020/2 ratio 1.25", "ISO 6020/2 ratio 2"], "area ratio 1.25 to 2",
             checked_by="rod to bore ratio")
    comp = design.compensator
    if comp.kind == ctl.FEEDFORWARD:
        cons.add("predictor noise gain", req.max_noise_gain * comp.prediction_filter_s - comp.prediction_filter_s
                 - comp.prediction_horizon_s, 0.0, np.inf, "s", 0.01, ["1 + tau_p / T_f"],
                 f"high-frequency gain 1 + tau_p / T_f <= {req.max_noise_gain:g}", checked_by="predictor noise gain")


def initial_guess(base: CabinParams, req, kind: str) -> dict[str, float]:
    """The thesis's hardware and pole-placement loops, a mild predictor, the valve and the supply
    sized for them (numbers from the same linear responses)."""
    values = design_values(thesis_design(base))
    if kind == ctl.FEEDFORWARD:
        # about the optimum's share of the delay at 80 ms (46.6 ms): a fixed 50 ms over-predicts
        # a 20 ms delay, a start Ipopt's restoration did not recover from
        values.update(prediction_horizon_s=0.6 * base.command_delay_s, prediction_filter_s=0.03)
    values["valve_rated_flow_m3_s"] = req.max_valve_rated_flow_m3_s
    des = split_values(values, base, kind)
    fn = design_function(kind)
    out = dict(zip(fn.name_out(), fn(des.params.to_list(), des.gains.to_list(), des.compensator.to_list())))
    rates = np.array([lower_rate_amplitude_rad_s(a, f) for f, a, _ in test_points(req)])
    flow = max(float(np.max(np.array(out[f"command_{b}"]).ravel() * rates)) for b in ("extend", "retract"))
    values["valve_rated_flow_m3_s"] = min(max(1.1 * req.harmonic_factor * flow / req.command_fraction, 10.0 * LPM),
                                          req.max_valve_rated_flow_m3_s)
    force = req.harmonic_factor * float(np.max(np.array(out["force_extend"]).ravel() * rates))
    p = des.params
    values["supply_pressure_pa"] = min(1.1 * ((p.breakaway_load_n + force) / p.piston_area_m2 + req.compensator_margin_pa),
                                       req.max_supply_pressure_pa)
    return values
