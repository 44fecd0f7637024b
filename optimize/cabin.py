"""The forwarder-cabin co-design problem: size cylinders, valves and supply, tune the velocity
loops and (optionally) a delay compensator for the roll damping targets of issue 4.

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis MMK 2016:13), "the thesis".
The rig and its controller are :mod:`design.systems.cabin` and
:mod:`design.control.cabin_controllers`; this module only turns them into an NLP.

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
* the verification (:mod:`optimize.cabin_verify`) simulates the same dynamics with the exact
  delay buffer, direction switches, low-flow map, command limit and Stribeck friction.

Objective (stated): ``"hydraulic_power"`` minimises the installed hydraulic power of the four
valves at their rating, 4 Ps Q_rated [kW] (the pump must deliver the rated flow of every valve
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
from dataclasses import asdict, dataclass, field, replace

import casadi as ca
import numpy as np

from design.components.fluid import hydraulic_power_w
from design.control import cabin_controllers as ctl
from design.systems import cabin_geometry as geo
from design.systems import cabin_linear as lin
from design.systems.cabin import GRAVITY_M_S2, LPM, CabinParams
from optimize.codesign import SolvedRun, run_codesign
from design.contract.constraints import ConstraintSet
from optimize.solve import SolveOutcome, SolverOptions
from design.contract.variables import Variable, VariableSet, narrowed

PADE_ORDER = 3
SENSITIVITY_GRID_HZ = tuple(float(f) for f in np.concatenate([np.logspace(np.log10(0.1), np.log10(5.0), 60),
                                                                np.logspace(np.log10(5.0), np.log10(30.0), 150)[1:]]))
"""|S| rows: 0.1-5 Hz in 6.9 % steps (the loops cross over at 1-4 Hz, broad peaks), 5-30 Hz in
1.2 % steps: a small bore puts a sharp extend oil-column peak at 10-15 Hz (a 10 Hz grid missed
one, |S| = 4.5 measured; a 3.7 % grid missed another by 7 %).  The optimiser designs to
max_sensitivity less sensitivity_reserve for what falls between the rows."""

OBJECTIVES = ("hydraulic_power", "valve_flow", "damping")
SUPPLY_TIE_BREAK_L_MIN_PER_MPA = 0.01


class InfeasibleRequirements(ValueError):
    """The requirements cannot be met whatever the design (e.g. a test beyond the stroke)."""


@dataclass(frozen=True)
class CabinRequirements:
    """What the cabin rig must do: issue 4's damping targets at the thesis's roll tests.

    Parameters
    ----------
    frequencies_hz, amplitudes_deg : the Stewart rig's roll tests (sec. 4.2: 6 deg at 0.5 Hz,
        4 deg at 1 Hz, 2 deg at 1.5 and 2 Hz)
    min_damping : damping targets at each test [-]: 70 %, 55 % and no amplification (issue 4;
        the thesis measured 63 / 48 / 19 / -6 %, sec. 5)
    command_delay_s : nominal command delay, 80 ms (sec. 3.2.3)
    delay_spread_s : the delay's +- spread the design must also hold for (sec. 3.2.3 gives
        80 +- 10 ms).  Default 0 here, the targets stated at exactly 80 ms, as the study's
        reproductions of the thesis use them; ``hyde optimize cabin`` asks for the thesis's
        +- 10 ms by default, and when the 2 Hz target cannot hold at 90 ms it writes the best
        compromise (:func:`relax_damping`, :func:`compromise_requirements`)
    max_roll_deg, max_pitch_deg : relative roll and pitch the frames allow, 11 and 6 deg (sec. 3.2.4)
    stroke_m : cylinder stroke, 0.2 m (sec. 2.3)
    max_valve_rated_flow_m3_s : largest valve rating allowed: the rig's 90 L/min spool (sec. 4.1.2)
    command_fraction : fraction of the rating the linear first-harmonic command may use (the rest
        is left to the harmonics and the transient)
    max_supply_pressure_pa : largest supply setting (21 MPa; not in the thesis, a common mobile rating)
    compensator_margin_pa : pressure the valves' compensators need above the load (2 MPa; not in
        the thesis, typical of load-sensing mobile valves)
    max_sensitivity : peak |S| of the cylinder loops (2: GM >= 6 dB, PM >= 29 deg, REFERENCE.md)
    max_noise_gain : high-frequency gain allowed to the feedforward predictor (sensor noise)
    damping_reserve : the optimiser designs to target + reserve (the linear estimate is within a
        point of the simulation below the command limit, tests/design/test_cabin.py; a co-designed
        optimum measured 2.2 points below its linear value at 0.5 Hz and 90 ms)
    sensitivity_reserve : the optimiser keeps |S| below max_sensitivity - reserve on its grid
    stroke_reserve_m : stroke kept free for the transient
    harmonic_factor : peak over first-harmonic amplitude the flow command and the oil-spring
        force are taken to reach (the direction switching adds harmonics: the verification
        measured peaks 1.2-1.5 x the linear amplitude at 2 Hz)
    """

    frequencies_hz: tuple = (0.5, 1.0, 1.5, 2.0)
    amplitudes_deg: tuple = (6.0, 4.0, 2.0, 2.0)
    min_damping: tuple = (0.70, 0.55, 0.0, 0.0)
    command_delay_s: float = 0.08
    delay_spread_s: float = 0.0
    max_roll_deg: float = 11.0
    max_pitch_deg: float = 6.0
    stroke_m: float = 0.2
    max_valve_rated_flow_m3_s: float = 90.0 * LPM
    command_fraction: float = 0.9
    max_supply_pressure_pa: float = 21e6
    compensator_margin_pa: float = 2e6
    max_sensitivity: float = 2.0
    max_noise_gain: float = 4.0
    damping_reserve: float = 0.03
    sensitivity_reserve: float = 0.1
    stroke_reserve_m: float = 0.02
    harmonic_factor: float = 1.4

    def __post_init__(self):
        check_requirements(self)

    def delays_s(self) -> tuple[float, ...]:
        """The delays of the plant family: nominal - spread, nominal, nominal + spread (whole ms)."""
        d, s = self.command_delay_s, self.delay_spread_s
        out = (d - s, d, d + s) if s > 0 else (d,)
        return tuple(round(x, 6) for x in out)

    def test_points(self):
        """(frequency [Hz], amplitude [deg], target [-]) of each roll test."""
        return list(zip(self.frequencies_hz, self.amplitudes_deg, self.min_damping))


REQUIREMENT_RANGES = {
    "command_delay_s": (0.0, 0.3), "delay_spread_s": (0.0, 0.05), "max_roll_deg": (0.5, 30.0),
    "max_pitch_deg": (0.5, 30.0), "stroke_m": (0.02, 1.0), "max_valve_rated_flow_m3_s": (5.0 * LPM, 500.0 * LPM),
    "command_fraction": (0.3, 1.0), "max_supply_pressure_pa": (3e6, 42e6), "compensator_margin_pa": (0.0, 5e6),
    "max_sensitivity": (1.1, 10.0), "max_noise_gain": (1.0, 100.0), "damping_reserve": (0.0, 0.2), "sensitivity_reserve": (0.0, 1.0),
    "stroke_reserve_m": (0.0, 0.1), "harmonic_factor": (1.0, 3.0),
}


def check_requirements(r: CabinRequirements):
    """Raise ValueError naming the field, its value and the allowed range."""
    for name, (lo, hi) in REQUIREMENT_RANGES.items():
        v = getattr(r, name)
        if not (isinstance(v, (int, float)) and lo <= v <= hi):
            raise ValueError(f"CabinRequirements.{name} = {v!r} is outside the allowed range [{lo:g}, {hi:g}]")
    n = len(r.frequencies_hz)
    if n < 1 or len(r.amplitudes_deg) != n or len(r.min_damping) != n:
        raise ValueError(f"CabinRequirements: frequencies_hz, amplitudes_deg and min_damping must have the same "
                         f"length >= 1, got {len(r.frequencies_hz)}, {len(r.amplitudes_deg)}, {len(r.min_damping)}")
    for f in r.frequencies_hz:
        if not 0.05 <= f <= 5.0:
            raise ValueError(f"CabinRequirements.frequencies_hz = {f!r} is outside the allowed range [0.05, 5]")
    for a in r.amplitudes_deg:
        if not 0.1 <= a <= 15.0:
            raise ValueError(f"CabinRequirements.amplitudes_deg = {a!r} is outside the allowed range [0.1, 15]")
    for d in r.min_damping:
        if not -1.0 <= d <= 0.99:
            raise ValueError(f"CabinRequirements.min_damping = {d!r} is outside the allowed range [-1, 0.99]")
    if r.delay_spread_s >= r.command_delay_s and r.delay_spread_s > 0:
        raise ValueError(f"CabinRequirements.delay_spread_s = {r.delay_spread_s!r} must be below command_delay_s = "
                         f"{r.command_delay_s!r}")
    for d in (r.command_delay_s, r.delay_spread_s):
        if abs(d * 1e3 - round(d * 1e3)) > 1e-6:
            raise ValueError(f"CabinRequirements: delays must be whole milliseconds (the simulation's 1 ms step), "
                             f"got {d!r} s")


# --- the design ------------------------------------------------------------------------------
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


HARDWARE_VARIABLES = ("bore_m", "rod_m", "valve_rated_flow_m3_s", "supply_pressure_pa")
GAIN_VARIABLES = ("extend_feedforward_gain", "extend_feedback_gain", "retract_feedforward_gain",
                  "retract_feedback_gain", "integral_rate_1_s")
COMPENSATOR_VARIABLES = {ctl.NO_COMPENSATOR: (), ctl.SMITH: (),
                         ctl.FEEDFORWARD: ("prediction_horizon_s", "prediction_filter_s")}
ROD_TO_BORE = (math.sqrt(1.0 - 1.0 / 1.25), math.sqrt(1.0 - 1.0 / 2.0))
"""ISO 6020/2 area ratios A_a / A_b from 1.25 to 2 (REFERENCE.md): rod / bore 0.447 to 0.707."""


def decision_variables(req: CabinRequirements, kind: str = ctl.NO_COMPENSATOR) -> list[Variable]:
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


def split_values(values: dict, base: CabinParams, req: CabinRequirements, kind: str) -> CabinDesign:
    """The design a dict of decision values describes (nominal delay)."""
    p = rig_params(base, values, req.command_delay_s)
    comp = ctl.DelayCompensator(kind, values.get("prediction_horizon_s", 0.0), values.get("prediction_filter_s", 0.02),
                                req.command_delay_s)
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


# --- the test amplitudes ---------------------------------------------------------------------
def lower_rate_amplitude_rad_s(amplitude_deg, frequency_hz):
    """Peak lower-frame roll rate of the test sine a sin(w t): a w [rad/s]."""
    return math.radians(amplitude_deg) * 2.0 * math.pi * frequency_hz


def check_tests(req: CabinRequirements, base: CabinParams):
    """Refuse a test whose lower-frame roll alone is beyond the frames' limits or the stroke."""
    problems = []
    for f, a, _ in req.test_points():
        if a > req.max_roll_deg:
            problems.append(f"amplitudes_deg = {a:g} at {f:g} Hz is beyond max_roll_deg = {req.max_roll_deg:g}")
    if req.stroke_m != base.stroke_m:
        problems.append(f"stroke_m = {req.stroke_m:g} m differs from the rig's stroke_m = {base.stroke_m:g} m")
    if problems:
        raise InfeasibleRequirements("\n".join(problems))


def design_damping(p: CabinParams, linear_damping, req: CabinRequirements):
    """The damping the optimiser designs with (tests x delays): the linear 1 - |H| less
    :func:`design.systems.cabin_linear.friction_ringing_loss` at each test's amplitude."""
    loss = ca.vertcat(*[lin.friction_ringing_loss(p, lower_rate_amplitude_rad_s(a, f)) for f, a, _ in req.test_points()])
    return linear_damping - ca.repmat(loss, 1, linear_damping.shape[1])


def drift_offset_m(design: CabinDesign, values: dict, asymmetry_rate):
    """Cylinder offset the direction switching leaves against the integral action [m].

    Each cylinder spends half a period in each direction; when the two branches' relative
    velocities differ by dV = (w/2) |H_e - H_r| R (R the lower roll-rate amplitude), one period
    moves it by 2 dV / w net, a mean drift dV / pi.  The integral action pulls back at
    rate / (1 + S) per metre of offset (its flow passes the velocity feedback's static loop
    gain S, the mean of the two directions' in pole-placement units), so the offset settles at
    dV (1 + S) / (pi rate).  A first-harmonic estimate: the stroke constraint carries it, the
    verification measures the real drift.
    """
    feedback = 0.5 * (values["extend_feedback_gain"] + values["retract_feedback_gain"])
    velocity = design.params.frame_width_m / 2.0 * asymmetry_rate
    return velocity * (1.0 + feedback) / (math.pi * values["integral_rate_1_s"])


def damping_label(frequency_hz: float, target: float) -> str:
    """Name of the damping requirement at one roll test, shared by the constraint and its check."""
    return f"roll damping at {frequency_hz:g} Hz (target {100 * target:.0f} %)"


# --- problem ---------------------------------------------------------------------------------
@dataclass
class CabinProblem:
    """The co-design NLP of the cabin rig.

    ``compensator``: "none" (the thesis's loops), "smith" or "feedforward"
    (:class:`design.control.cabin_controllers.DelayCompensator`).  ``bounds`` narrows
    decision variables, {name: (lower, upper)} in SI; equal bounds fix one.
    """

    params: CabinParams = field(default_factory=CabinParams)
    requirements: CabinRequirements = field(default_factory=CabinRequirements)
    compensator: str = ctl.FEEDFORWARD
    objective: str = "hydraulic_power"
    objective_frequency_hz: float = 1.0
    bounds: dict = field(default_factory=dict)

    def variables(self) -> list[Variable]:
        """The decision variables of ``compensator``, narrowed by ``bounds``.

        ValueError for an unknown objective, or for a ``"damping"`` objective at a frequency that
        is not one of the tests.
        """
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective = {self.objective!r} is not allowed; choose one of: {', '.join(OBJECTIVES)}")
        if self.objective == "damping" and self.objective_frequency_hz not in self.requirements.frequencies_hz:
            raise ValueError(f"objective_frequency_hz = {self.objective_frequency_hz!r} must be one of the test "
                             f"frequencies {self.requirements.frequencies_hz}")
        return narrowed(decision_variables(self.requirements, self.compensator), self.bounds)

    def design_function(self) -> ca.Function:
        """The linear roll responses the constraints read, at the test frequencies and the |S| grid
        (:func:`design.systems.cabin_linear.roll_design_function`)."""
        return lin.roll_design_function(self.requirements.frequencies_hz, SENSITIVITY_GRID_HZ, PADE_ORDER,
                                        self.compensator)

    def build(self):
        """(VariableSet, objective, ConstraintSet) of the NLP, for :func:`optimize.codesign.run_codesign`.

        One plant per delay of the family; also sets ``outputs`` (hydraulic power [kW], valve rating
        [L/min], linear and design damping per test frequency at the nominal delay).
        """
        req, kind = self.requirements, self.compensator
        check_tests(req, self.params)
        variables = VariableSet(self.variables())
        sym = variables.symbols()
        design = split_values(sym, self.params, req, kind)
        delays = req.delays_s()
        plants = [rig_params(self.params, sym, d) for d in delays]
        fn = self.design_function().map(len(plants))
        pv = ca.horzcat(*[ca.vertcat(*pl.to_list()) for pl in plants])
        gv = ca.repmat(ca.vertcat(*design.gains.to_list()), 1, len(plants))
        cv = ca.repmat(ca.vertcat(*design.compensator.to_list()), 1, len(plants))
        out = dict(zip(fn.name_out(), fn(pv, gv, cv)))
        cons = ConstraintSet()
        self._add_constraints(cons, design, out, delays, sym)
        p = design.params
        power_kw = design.hydraulic_power_w / 1e3
        nominal = delays.index(round(req.command_delay_s, 6))
        self.outputs = {"hydraulic_power_kw": power_kw, "valve_rated_flow_l_min": p.valve_rated_flow_m3_s / LPM}
        damping = design_damping(p, out["damping"], req)
        for k, f in enumerate(req.frequencies_hz):
            self.outputs[f"linear_damping_{f:g}_hz"] = out["damping"][k, nominal]
            self.outputs[f"design_damping_{f:g}_hz"] = damping[k, nominal]
        if self.objective == "hydraulic_power":
            objective = power_kw
        elif self.objective == "valve_flow":
            objective = p.valve_rated_flow_m3_s / LPM + SUPPLY_TIE_BREAK_L_MIN_PER_MPA * design.supply_pressure_pa / 1e6
        else:
            # |H|^2 + loss^2 for 1 - damping = |H| + loss: the same optimum direction, but smooth
            # where a predictor drives |H| to zero (|H| itself has no derivative there; Ipopt
            # failed on the 20-60 ms feedforward designs, 94-96 % damping, with it)
            k = req.frequencies_hz.index(self.objective_frequency_hz)
            loss = out["damping"][k, nominal] - damping[k, nominal]
            objective = 10.0 * ((1.0 - out["damping"][k, nominal]) ** 2 + loss**2) + 1e-4 * power_kw
        return variables, objective, cons

    def _add_constraints(self, cons: ConstraintSet, design: CabinDesign, out: dict, delays, values: dict):
        req, p = self.requirements, design.params
        labels = [f"delay {1e3 * d:.0f} ms" for d in delays]
        damping = design_damping(p, out["damping"], req)
        for k, (f, a, target) in enumerate(req.test_points()):
            cons.add(damping_label(f, target), damping[k, :], target + req.damping_reserve, np.inf, "-", 0.1,
                     labels, "1 - |H| of the linear closed loop (extend/retract mean) less the friction "
                     "reversal's ringing, per delay")
        rates = [lower_rate_amplitude_rad_s(a, f) for f, a, _ in req.test_points()]
        rate = ca.DM(rates)
        test_labels = [f"{f:g} Hz, {a:g} deg, {lab}" for lab in labels for f, a, _ in req.test_points()]
        allowed = req.command_fraction * p.valve_rated_flow_m3_s
        for branch in ("extend", "retract"):
            amplitude = req.harmonic_factor * out[f"command_{branch}"] * ca.repmat(rate, 1, len(delays))
            cons.add(f"valve flow within rating ({branch})", allowed - ca.vec(amplitude), 0.0, np.inf, "m^3/s", 1e-3,
                     test_labels, f"{req.command_fraction:g} x rated flow - {req.harmonic_factor:g} x first-harmonic "
                     "flow command")
        load = p.breakaway_load_n
        force = req.harmonic_factor * out["force_extend"] * ca.repmat(rate, 1, len(delays))
        pressure = (load + ca.vec(force)) / p.piston_area_m2
        cons.add("supply pressure carries the load", design.supply_pressure_pa - req.compensator_margin_pa - pressure,
                 0.0, np.inf, "Pa", 1e6, test_labels,
                 "Ps - compensator margin - (m g / 4 + breakaway friction + dynamic oil-spring force) / A_a")
        half_stroke = req.stroke_m / 2.0 - req.stroke_reserve_m
        angle = ca.DM([math.radians(a) for _, a, _ in req.test_points()])
        relative = out["relative"] * ca.repmat(angle, 1, len(delays))
        stroke = p.frame_width_m / 2.0 * ca.sin(ca.vec(relative))
        offset = drift_offset_m(design, values, out["asymmetry"] * ca.repmat(rate, 1, len(delays)))
        cons.add("stroke", half_stroke - stroke - ca.vec(offset), 0.0, np.inf, "m", 0.01, test_labels,
                 "half stroke - reserve - cylinder amplitude (w/2) sin(relative roll) - drift offset")
        max_roll = min(math.radians(req.max_roll_deg), float(geo.max_roll_rad(self.params.frame_width_m, req.stroke_m)))
        cons.add("relative roll within the frames' limit", max_roll - ca.vec(relative), 0.0, np.inf, "rad", 0.1,
                 test_labels, "sec. 3.2.4: 11 deg")
        s_labels = [f"{b}, {f:.3g} Hz, {lab}" for lab in labels for b in ("extend", "retract") for f in SENSITIVITY_GRID_HZ]
        ms2 = (req.max_sensitivity - req.sensitivity_reserve) ** 2
        sens = ca.vertcat(*[ca.vertcat(out["sensitivity_extend"][:, j], out["sensitivity_retract"][:, j])
                            for j in range(len(delays))])
        cons.add(f"loop sensitivity |S| <= {req.max_sensitivity:g}", ms2 - sens, 0.0, np.inf, "-", ms2, s_labels,
                 "input sensitivity of the cylinder loops (roll pattern), squared; keeps the loops stable")
        cons.add("rod to bore ratio", ca.vertcat(p.rod_m - ROD_TO_BORE[0] * p.bore_m, ROD_TO_BORE[1] * p.bore_m - p.rod_m),
                 0.0, np.inf, "m", 0.01, ["ISO 6020/2 ratio 1.25", "ISO 6020/2 ratio 2"], "area ratio 1.25 to 2")
        comp = design.compensator
        if comp.kind == ctl.FEEDFORWARD:
            cons.add("predictor noise gain", req.max_noise_gain * comp.prediction_filter_s - comp.prediction_filter_s
                     - comp.prediction_horizon_s, 0.0, np.inf, "s", 0.01, ["1 + tau_p / T_f"],
                     f"high-frequency gain 1 + tau_p / T_f <= {req.max_noise_gain:g}")

    def initial_guess(self, design: CabinDesign | None = None) -> dict[str, float]:
        """The thesis's hardware and pole-placement loops, a mild predictor, the valve and the supply
        sized for them (numbers from the same linear responses)."""
        req = self.requirements
        d = design or thesis_design(self.params)
        values = design_values(d)
        if self.compensator == ctl.FEEDFORWARD and design is None:
            # about the optimum's share of the delay at 80 ms (46.6 ms): a fixed 50 ms over-predicts
            # a 20 ms delay, a start Ipopt's restoration did not recover from
            values.update(prediction_horizon_s=0.6 * req.command_delay_s, prediction_filter_s=0.03)
        values["valve_rated_flow_m3_s"] = req.max_valve_rated_flow_m3_s
        des = split_values(values, self.params, req, self.compensator)
        fn = self.design_function()
        out = dict(zip(fn.name_out(), fn(des.params.to_list(), des.gains.to_list(), des.compensator.to_list())))
        rates = np.array([lower_rate_amplitude_rad_s(a, f) for f, a, _ in req.test_points()])
        flow = max(float(np.max(np.array(out[f"command_{b}"]).ravel() * rates)) for b in ("extend", "retract"))
        values["valve_rated_flow_m3_s"] = min(max(1.1 * req.harmonic_factor * flow / req.command_fraction, 10.0 * LPM),
                                              req.max_valve_rated_flow_m3_s)
        force = req.harmonic_factor * float(np.max(np.array(out["force_extend"]).ravel() * rates))
        p = des.params
        load = p.breakaway_load_n
        values["supply_pressure_pa"] = min(1.1 * ((load + force) / p.piston_area_m2 + req.compensator_margin_pa),
                                           req.max_supply_pressure_pa)
        return values


@dataclass
class CabinOutcome(SolvedRun):
    """A cabin co-design run: the problem, Ipopt's outcome, the design it found and the outputs there."""

    problem: CabinProblem
    solve: SolveOutcome
    design: CabinDesign
    outputs: dict = field(default_factory=dict)
    attempts: list = field(default_factory=list)

    @property
    def infeasible(self) -> list[str]:
        """Names of the constraints the solver could not meet (the reason a target is out of reach)."""
        return [c.name for c in self.solve.constraints if c.violated]


def optimize(problem: CabinProblem, options: SolverOptions | None = None, initial: dict | None = None,
             fallback_exact: bool = True) -> CabinOutcome:
    """Solve the co-design NLP (``optimize.codesign.run_codesign``) and rebuild the design."""
    options = SolverOptions() if options is None else options
    run = run_codesign(problem, options, initial, fallback_exact, objective_scale=10.0)
    design = split_values(run.solve.values, problem.params, problem.requirements, problem.compensator)
    return CabinOutcome(problem, run.solve, design, run.outputs, run.attempts)


def requirements_dict(req: CabinRequirements) -> dict:
    """``req`` as a JSON-ready dict (tuples as lists), for result files."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(req).items()}


# --- when the targets cannot all be met --------------------------------------------------------
TARGET_PRIORITY = 10.0
"""Weight of the damping targets (> 0: the rig's main task, 0.5 and 1 Hz) against the no-amplification
targets (= 0, weight 1) in the relaxed problem: a shortfall goes where it costs the rig least."""
COMPROMISE_ALLOWANCE = 0.005
"""A compromise target sits this far below the relaxed optimum's damping, so that the re-solve
for least power starts feasible (half a point)."""


def relax_damping(problem: CabinProblem, options: SolverOptions | None = None, initial: dict | None = None):
    """The relaxed problem of ``problem`` (optimize.relaxed): every constraint hard but the damping
    targets, each given the least shortfall it needs; returns the Relaxation."""
    from optimize.relaxed import relax

    variables, _, cons = problem.build()
    groups = {damping_label(f, t): (TARGET_PRIORITY if t > 0 else 1.0) for f, _, t in problem.requirements.test_points()}
    return relax(variables, cons, groups, initial or problem.initial_guess(), options or SolverOptions())


def compromise_requirements(req: CabinRequirements, relaxation) -> CabinRequirements:
    """``req`` with each target the relaxed problem could not meet lowered to what it reached,
    less COMPROMISE_ALLOWANCE; the others unchanged."""
    targets = []
    for f, _, target in req.test_points():
        short = relaxation.shortfalls[damping_label(f, target)]
        targets.append(target if short <= 1e-6 else round(target - short - COMPROMISE_ALLOWANCE, 4))
    return replace(req, min_damping=tuple(targets))
