"""The forwarder cabin's active damping rig on the system contract (``hyde optimize cabin``).

Source: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis MMK 2016:13), "the thesis".
The rig (design.systems.cabin), its co-design rows (design.systems.cabin_design) and its
checks (design.systems.cabin_checks) are declared here once: the rig's parameters
(:class:`design.systems.cabin.CabinParams`), the damping targets of issue 4 with the compensator
and the objective as choices, and the duty, whose records are the thesis's four roll tests
(sec. 4.2: 6 / 4 / 2 / 2 deg at 0.5 / 1 / 1.5 / 2 Hz) with the command delay drawn from the
spread (sec. 3.2.3: 80 +- 10 ms, whole milliseconds) and each amplitude within +-20 %; or, for a
rig calibrated by hyde calibrate cabin, the delay and the valve gains drawn per record from the
fit's distribution (``Duty.rig_uncertainty = "fitted"``, :func:`record_rig`), so that "certified"
covers the rig's fitted uncertainty (:func:`certification_note` says which).

When the damping targets cannot all be met, the relaxed problem gives each damping target the
least shortfall it needs, the 0.5 and 1 Hz targets first (:meth:`CabinSystem.relaxed_groups`),
and the best compromise is the least-power design for the targets it reached
(:meth:`CabinSystem.compromise_case`).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from design.contract.checks import shortfall
from design.contract.system import Declared, DutyRecords, Model, Objective, System, Trace, quantity
from design.control import cabin_controllers as ctl
from design.fitted_draw import FittedDistribution
from design.systems import cabin_checks as chk
from design.systems import cabin_design as cd
from design.systems.cabin import LPM, CabinParams

DESCRIPTION = ("forwarder cabin active damping rig: cylinders, valves, supply, velocity loops, delay "
               "compensator (seeds/003)")
TARGET_PRIORITY = 10.0
"""Weight of the damping targets (> 0: the rig's main task, 0.5 and 1 Hz) against the no-amplification
targets (= 0, weight 1) in the relaxed problem: a shortfall goes where it costs the rig least."""
LIMIT_PRIORITY = 100.0
"""Weight of a violated limit of the rig (valve rating, stroke, |S|, ...) in the relaxed problem
when no damping target was violated: dearer than every target."""
COMPROMISE_ALLOWANCE = 0.005
"""A compromise target sits this far below the relaxed optimum's damping, so that the re-solve
for least power starts feasible (half a point)."""


@dataclass(frozen=True)
class Requirements(Declared):
    """What the rig must do: issue 4's damping targets at the thesis's roll tests (the thesis
    measured 63 / 48 / 19 / -6 %, sec. 5), the frames' limits, the hardware's ratings, the
    loops' robustness; and the structure of the design (compensator) and what it minimises."""

    damping_0_5_hz: float = quantity(0.70, "1", -1.0, 0.99, "least roll damping at the 0.5 Hz, 6 deg test (issue 4)")
    damping_1_hz: float = quantity(0.55, "1", -1.0, 0.99, "least roll damping at the 1 Hz, 4 deg test (issue 4)")
    damping_1_5_hz: float = quantity(0.0, "1", -1.0, 0.99, "least roll damping at the 1.5 Hz, 2 deg test: no amplification")
    damping_2_hz: float = quantity(0.0, "1", -1.0, 0.99, "least roll damping at the 2 Hz, 2 deg test: no amplification")
    compensator: str = quantity(ctl.FEEDFORWARD, "", kind=str, choices=ctl.COMPENSATORS,
                                description="delay compensator added to the velocity loops (none: the thesis's loops)")
    objective: str = quantity("hydraulic_power", "", kind=str, choices=cd.OBJECTIVES,
                              description="minimised: installed power 4 Ps Q, valve flow, or 1 - damping at "
                                          "objective_frequency_hz")
    objective_frequency_hz: float = quantity(1.0, "Hz", choices=cd.FREQUENCIES_HZ,
                                             description="the test whose damping the damping objective maximises")
    max_roll_deg: float = quantity(11.0, "deg", 0.5, 30.0, "relative roll the frames allow (sec. 3.2.4)")
    max_pitch_deg: float = quantity(6.0, "deg", 0.5, 30.0, "relative pitch the frames allow (sec. 3.2.4)")
    max_valve_rated_flow_m3_s: float = quantity(90.0 * LPM, "m^3/s", 5.0 * LPM, 500.0 * LPM,
                                                "largest valve rating: the rig's 90 L/min spool (sec. 4.1.2)")
    command_fraction: float = quantity(0.9, "1", 0.3, 1.0, "share of the rating the first-harmonic command may use")
    max_supply_pressure_pa: float = quantity(21e6, "Pa", 3e6, 42e6, "largest supply setting (a common mobile rating)")
    compensator_margin_pa: float = quantity(2e6, "Pa", 0.0, 5e6, "pressure the valves' compensators need above the load")
    max_sensitivity: float = quantity(2.0, "1", 1.1, 10.0, "peak |S| of the cylinder loops (2: GM >= 6 dB, PM >= 29 deg)")
    max_noise_gain: float = quantity(4.0, "1", 1.0, 100.0, "high-frequency gain allowed to the feedforward predictor")
    damping_reserve: float = quantity(0.03, "1", 0.0, 0.2, "the optimiser designs to each target + this")
    sensitivity_reserve: float = quantity(0.1, "1", 0.0, 1.0, "the optimiser keeps |S| below max_sensitivity - this")
    stroke_reserve_m: float = quantity(0.02, "m", 0.0, 0.1, "stroke kept free for the transient")
    harmonic_factor: float = quantity(1.4, "1", 1.0, 3.0, "peak over first-harmonic amplitude of command and force")


NOMINAL_RIG, FITTED_RIG = "nominal", "fitted"
FITTED = ("command_delay_s", "valve_extend_gain", "valve_retract_gain")
"""The rig parameters hyde calibrate cabin fits, and a record draws under rig_uncertainty = "fitted"."""
PAIRS = (("delay_extend_gain_correlation", 0, 1), ("delay_retract_gain_correlation", 0, 2),
         ("extend_retract_gain_correlation", 1, 2))
"""The Duty's correlation fields and the pair of FITTED each one correlates."""
SD_FIELDS = {"command_delay_s": ("command_delay_sd_below_s", "command_delay_sd_above_s"),
             "valve_extend_gain": ("valve_extend_gain_sd_below", "valve_extend_gain_sd_above"),
             "valve_retract_gain": ("valve_retract_gain_sd_below", "valve_retract_gain_sd_above")}
"""The Duty's standard-deviation fields of each parameter of FITTED: (below, above) its estimate."""


def _sd(parameter: str, side: str):
    unit, high = ("s", 0.5) if parameter == "command_delay_s" else ("1", 10.0)
    return quantity(0.0, unit, 0.0, high, f"fitted rig: standard deviation of {parameter} {side} its estimate "
                                          f"(the 95 % interval's {'lower' if side == 'below' else 'upper'} half / 1.96)")


@dataclass(frozen=True)
class Duty(DutyRecords):
    """The records: the four roll tests, the delay drawn from the spread, the amplitudes within
    +-amplitude_spread.  The optimiser designs on the plant family (the nominal delay and its
    ends at the nominal amplitudes), not on drawn records.

    ``rig_uncertainty`` says what rig each record runs: "nominal", the [parameters] as given
    (the delay drawn within delay_spread_ms); "fitted", the command delay and both valve gains
    drawn per record from the calibration's fitted distribution (hyde calibrate cabin writes it
    into calibrated_config.toml's [duty]): a split normal about the [parameters] values, the
    standard deviations below and above, the three correlations, kept within CabinParams'
    ranges (design.fitted_draw).  The delay then comes from the draw, not from the spread."""

    design_records: int = quantity(1, "1", 1, 1000, "records the optimiser designs on (none are drawn: it holds the "
                                                   "plant family at nominal - spread, nominal, nominal + spread)", kind=int)
    verify_seed: int = quantity(3001, "1", 0, 10**9, "first unseen record of the certification", kind=int)
    delay_spread_ms: int = quantity(10, "ms", 0, 50, "the delay is nominal +- this, whole ms (sec. 3.2.3: 80 +- 10)",
                                    kind=int)
    amplitude_spread: float = quantity(0.2, "1", 0.0, 0.5, "each roll test's amplitude within +- this share of its own")
    rig_uncertainty: str = quantity(NOMINAL_RIG, "", kind=str, choices=(NOMINAL_RIG, FITTED_RIG),
                                    description="each record's rig: nominal ([parameters]) or fitted (drawn from the "
                                                "calibration's distribution of delay and valve gains)")
    command_delay_sd_below_s: float = _sd("command_delay_s", "below")
    command_delay_sd_above_s: float = _sd("command_delay_s", "above")
    valve_extend_gain_sd_below: float = _sd("valve_extend_gain", "below")
    valve_extend_gain_sd_above: float = _sd("valve_extend_gain", "above")
    valve_retract_gain_sd_below: float = _sd("valve_retract_gain", "below")
    valve_retract_gain_sd_above: float = _sd("valve_retract_gain", "above")
    delay_extend_gain_correlation: float = quantity(0.0, "1", -1.0, 1.0, "fitted rig: correlation of the delay and "
                                                                         "the extend valve gain")
    delay_retract_gain_correlation: float = quantity(0.0, "1", -1.0, 1.0, "fitted rig: correlation of the delay and "
                                                                          "the retract valve gain")
    extend_retract_gain_correlation: float = quantity(0.0, "1", -1.0, 1.0, "fitted rig: correlation of the two valve "
                                                                           "gains")

    def __post_init__(self):
        super().__post_init__()
        sds = [name for pair in SD_FIELDS.values() for name in pair]
        spread = sds + [name for name, _, _ in PAIRS]
        if self.rig_uncertainty == NOMINAL_RIG:
            given = [name for name in spread if getattr(self, name) != 0.0]
            if given:
                raise ValueError(f"Duty.{given[0]} = {getattr(self, given[0])!r} describes a fitted distribution but "
                                 f"rig_uncertainty = 'nominal'; set rig_uncertainty = 'fitted', or leave it 0")
            return
        for name in sds:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"Duty.{name} = {getattr(self, name)!r} must be above 0 when rig_uncertainty = "
                                 f"'fitted' (the fitted distribution needs every standard deviation; "
                                 f"hyde calibrate cabin writes them)")
        matrix = fitted_correlation(self)
        if float(np.linalg.eigvalsh(matrix).min()) <= 1e-9:
            raise ValueError(f"Duty.{PAIRS[0][0]}, {PAIRS[1][0]}, {PAIRS[2][0]} = "
                             f"{', '.join(f'{getattr(self, n)!r}' for n, _, _ in PAIRS)} are not the correlations of "
                             f"any distribution (the matrix is not positive definite); allowed: a matrix with "
                             f"eigenvalues above 0, as hyde calibrate cabin writes")


def fitted_correlation(duty: Duty) -> np.ndarray:
    """The correlation matrix of FITTED that ``duty``'s three correlation fields make."""
    matrix = np.eye(len(FITTED))
    for name, i, j in PAIRS:
        matrix[i, j] = matrix[j, i] = getattr(duty, name)
    return matrix


def fitted_distribution(case) -> FittedDistribution | None:
    """The distribution a record's rig is drawn from (medians: the case's [parameters]), or None
    for the nominal rig."""
    duty = case.duty
    if duty.rig_uncertainty == NOMINAL_RIG:
        return None
    ranges = CabinParams.fields()
    return FittedDistribution(FITTED, tuple(float(getattr(case.parameters, n)) for n in FITTED),
                              tuple(getattr(duty, SD_FIELDS[n][0]) for n in FITTED),
                              tuple(getattr(duty, SD_FIELDS[n][1]) for n in FITTED),
                              tuple(map(tuple, fitted_correlation(duty))), tuple(ranges[n].low for n in FITTED),
                              tuple(ranges[n].high for n in FITTED))


def record_rig(case, seed: int) -> dict:
    """The rig values record ``seed`` draws ({} for the nominal rig): the delay in whole
    milliseconds (the simulation's step), the valve gains as drawn."""
    dist = fitted_distribution(case)
    if dist is None:
        return {}
    drawn = dist.draw(seed)
    return {**drawn, "command_delay_s": max(round(drawn["command_delay_s"], 3), 1e-3)}


def certification_note(case) -> str:
    """What "certified" covers, in one line: the rig's fitted uncertainty (the parameters and the
    distribution) or the nominal rig."""
    p, duty = case.parameters, case.duty
    if duty.rig_uncertainty == NOMINAL_RIG:
        spread = f" +- {duty.delay_spread_ms}" if duty.delay_spread_ms else ""
        return (f"certification covers the nominal rig ([parameters], no fitted distribution): valve gains "
                f"{p.valve_extend_gain:.3g} / {p.valve_retract_gain:.3g}, command delay "
                f"{1e3 * nominal_delay_s(p):.0f}{spread} ms on every record")
    dist = fitted_distribution(case)
    shown = {"command_delay_s": (1e3, " ms")}
    parts = []
    for i, name in enumerate(dist.names):
        k, unit = shown.get(name, (1.0, ""))
        parts.append(f"{name} {k * dist.median[i]:.3g}{unit} (-{k * dist.sd_below[i]:.2g} / +{k * dist.sd_above[i]:.2g})")
    corr = ", ".join(f"{getattr(duty, n):+.2f}" for n, _, _ in PAIRS)
    return (f"certification covers the rig's fitted uncertainty: each record draws {', '.join(parts)} from the "
            f"calibration's split normal (median, sd below / above; correlations {corr}), within CabinParams' ranges")


def nominal_delay_s(p: CabinParams) -> float:
    """The rig's nominal command delay in whole milliseconds (the simulation's 1 ms step): a
    calibrated 63.5 ms is designed for as 64 ms."""
    return round(float(p.command_delay_s), 3)


def rig(case) -> CabinParams:
    """The case's rig at its nominal delay."""
    return case.parameters.with_values(command_delay_s=nominal_delay_s(case.parameters))


def case_delays(case) -> tuple[float, ...]:
    """The plant family's delays [s]: nominal - spread, nominal, nominal + spread."""
    return cd.delays_s(nominal_delay_s(case.parameters), case.duty.delay_spread_ms * 1e-3)


def design_of(case, values: dict) -> cd.CabinDesign:
    """The design ``values`` describe on the case's rig."""
    return cd.split_values(values, rig(case), case.requirements.compensator)


def check_case(case):
    """ValueError, one line naming the field, the value and what is allowed, for a case no design meets."""
    problems = cd.test_problems(case.requirements)
    spread, delay = case.duty.delay_spread_ms, 1e3 * nominal_delay_s(case.parameters)
    if spread > 0 and spread >= delay:
        problems.append(f"duty.delay_spread_ms = {spread} must be below the nominal delay parameters.command_delay_s "
                        f"= {delay:g} ms")
    if problems:
        raise ValueError(problems[0])


class CabinSystem(System):
    """The contract's methods for the cabin rig; see the module docstring."""

    name = "cabin"
    description = DESCRIPTION
    Parameters, Requirements, Duty = CabinParams, Requirements, Duty
    objective = Objective("installed hydraulic power 4 Ps Q_rated", "W", "kW", 1e-3)

    def objective_scale(self, case):
        return 1.0 if case.requirements.objective == "hydraulic_power" else cd.OBJECTIVE_SCALE

    def variables(self, case):
        check_case(case)
        return cd.decision_variables(case.requirements, case.requirements.compensator)

    def model(self, case, x):
        check_case(case)
        rows = cd.build(rig(case), case.requirements, case.requirements.compensator, case_delays(case), x)
        return Model(rows.objective, rows.constraints, rows.outputs)

    def initial_guess(self, case):
        return cd.initial_guess(rig(case), case.requirements, case.requirements.compensator)

    def static_checks(self, case, design):
        return chk.design_checks(design_of(case, design), case.requirements)

    def record(self, case, seed: int):
        """(delay [s], amplitudes [deg]) of record ``seed``; under a fitted rig the delay is the draw's."""
        delay, amplitudes = chk.unseen_record(nominal_delay_s(case.parameters), case.duty.delay_spread_ms * 1e-3,
                                              case.duty.amplitude_spread, seed)
        return record_rig(case, seed).get("command_delay_s", delay), amplitudes

    def record_design(self, case, design, seed: int) -> cd.CabinDesign:
        """The design on record ``seed``'s rig: its loops, valve and cylinders as designed on the
        case's [parameters], the rig's valve gains as the record draws them (a fitted rig; the
        delay is :meth:`record`'s)."""
        d = design_of(case, design)
        gains = {k: v for k, v in record_rig(case, seed).items() if k != "command_delay_s"}
        return replace(d, params=d.params.with_values(**gains)) if gains else d

    def record_checks(self, case, design, seed):
        return chk.record_checks(self.record_design(case, design, seed), case.requirements, *self.record(case, seed))[0]

    def record_trace(self, case, design, seed):
        """The record's roll test with the least damping margin [points]: roll rates and flow commands."""
        delay, amplitudes = self.record(case, seed)
        checks, runs = chk.record_checks(self.record_design(case, design, seed), case.requirements, delay, amplitudes)
        damping = {f: c for f, c in zip(cd.FREQUENCIES_HZ, [c for c in checks if c.requirement.startswith("roll damping")])}
        f = min(damping, key=lambda k: shortfall(damping[k]))
        run, amplitude = runs[f], amplitudes[cd.FREQUENCIES_HZ.index(f)]
        rating = design_of(case, design).params.valve_rated_flow_m3_s / LPM
        title = f"{f:g} Hz, {amplitude:.2f} deg roll test, delay {1e3 * delay:.0f} ms"
        return Trace(run.t_s, [
            (f"roll rate, {title} [rad/s]", [("upper frame (cabin)", run.upper_roll_rate_rad_s),
                                              ("lower frame (disturbance)", run.lower_roll_rate_rad_s)], []),
            ("flow command [L/min]", [(f"cylinder {i + 1}", run.command_m3_s[:, i] / LPM) for i in range(4)],
             [("valve rating", rating), ("valve rating", -rating)])])

    def design_lines(self, case, design):
        d = design_of(case, design)
        p, g, comp = d.params, d.gains, d.compensator
        lines = [f"bore {p.bore_m * 1e3:.1f} mm, rod {p.rod_m * 1e3:.1f} mm | valve {p.valve_rated_flow_m3_s / LPM:.1f} "
                 f"L/min | supply {d.supply_pressure_pa / 1e6:.2f} MPa | installed {d.hydraulic_power_w / 1e3:.1f} kW",
                 f"loops: extend t0 {g.extend_t0_m2 * 1e4:.2f} cm^2, s0 {g.extend_s0_m2 * 1e4:.2f} cm^2; retract t0 "
                 f"{g.retract_t0_m2 * 1e4:.2f} cm^2, s0 {g.retract_s0_m2 * 1e4:.2f} cm^2; ki {g.extend_ki_m2_s * 1e4:.3f} cm^2/s"]
        if comp.kind == ctl.FEEDFORWARD:
            lines.append(f"compensator: disturbance feedforward, horizon {comp.prediction_horizon_s * 1e3:.1f} ms, filter "
                         f"{comp.prediction_filter_s * 1e3:.1f} ms (noise gain {comp.noise_gain:.2f})")
        elif comp.kind == ctl.SMITH:
            lines.append(f"compensator: Smith predictor, model delay {comp.model_delay_s * 1e3:.0f} ms")
        else:
            lines.append("compensator: none (the thesis's loops)")
        return lines

    # --- the one path's hooks ---------------------------------------------------------------
    def certification_note(self, case) -> str:
        return certification_note(case)

    def damping_groups(self, case) -> dict:
        """{constraint group: Requirements field} of the damping targets."""
        return {cd.damping_label(f): name for f, _, name in cd.ROLL_TESTS}

    def relaxed_groups(self, case, violated):
        """Every damping target, the 0.5 and 1 Hz ones (> 0) TARGET_PRIORITY times dearer than the
        no-amplification ones: the targets are what a compromise gives up.  When no damping target
        is among ``violated`` (the solve stopped against one of the rig's limits), the violated
        groups are relaxed too, LIMIT_PRIORITY times dearer: a limit is given up only when no
        lower target makes it hold."""
        groups = self.damping_groups(case)
        relaxed = {group: TARGET_PRIORITY if getattr(case.requirements, name) > 0 else 1.0
                   for group, name in groups.items()}
        if not any(name in groups for name in violated):
            relaxed.update({name: LIMIT_PRIORITY for name in violated})
        return relaxed

    def compromise_case(self, case, shortfalls):
        """``case`` with each damping target the relaxed problem could not meet lowered to what it
        reached, less COMPROMISE_ALLOWANCE; the others unchanged.  None when no damping target is
        short (the shortfall is elsewhere: nothing to compromise on)."""
        changes = {}
        for group, name in self.damping_groups(case).items():
            short = shortfalls.get(group, 0.0)
            if short > 1e-6:
                changes[name] = round(getattr(case.requirements, name) - short - COMPROMISE_ALLOWANCE, 4)
        if not changes:
            return None
        return replace(case, requirements=replace(case.requirements, **changes))


SYSTEM = CabinSystem()
