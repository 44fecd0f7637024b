"""The flexible-joint robot simulator on the system contract (seeds/001): ``hyde optimize flexjoint``.

The co-design of a hydraulic simulator (servovalve size, supply, vane motor) and its lead-inverse
compensator, so that the compensated accelerometer reproduces the function generator's link
acceleration for a family of joints (5-15 Hz, damping 0.05-0.2).  The NLP's rows are
:mod:`design.systems.flexjoint_model`, the nonlinear checks :mod:`design.systems.flexjoint_checks`;
this module declares the inputs and joins them to the contract (design.contract.system):

* Parameters: the simulator's fixed hardware (Tables 4.1-4.4, sec. 3.3.1) and the valve size rule;
* Requirements: the band, the dampings, the tolerances, the motor's dead band and stiction (the
  nonlinear checks simulate both, the NLP's linear loop sees neither), the dead-zone inverse's
  error, and the reserves the optimiser keeps;
* Duty: the records are unseen joints drawn from the band (:func:`flexjoint_checks.unseen_joint`);
  the family's corners are static checks.  The optimiser designs on the corners, not on records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from design.contract.checks import Check
from design.contract.constraints import ConstraintSet
from design.contract.schema import DIMENSIONLESS
from design.contract.system import Declared, DutyRecords, Model, Objective, System, Trace, quantity
from design.control.flexjoint_controllers import LeadInverseCompensator
from design.systems import flexjoint_checks, flexjoint_model, flexjoint_tracking
from design.systems.flexjoint import FlexJointParams, PulsePair
from design.systems.flexjoint_model import (
    BAR, CM3, HARDWARE_VARIABLES, PEAK_ROWS, THESIS_HARDWARE, ValveSizeRule, hydraulic_power_w, split_values,
)
from design.systems.flexjoint_sim import SimulatorParams

DESCRIPTION = ("flexible-joint robot simulator: servovalve, supply, vane motor and compensator reproducing a "
               "function generator (seeds/001)")
TRACKED_SIGNALS = ("compensated", "link")
SIMULATOR_FIELDS = ("amplifier_resistance_ohm", "amplifier_inductance_h", "command_limit_v", "valve_rated_current_a",
                    "valve_damping_ratio", "motor_rated_pressure_pa", "motor_damping_nms_rad", "link_inertia_kg_m2",
                    "accel_sensitivity_v_s2_m", "accel_arm_m", "accel_corner_rad_s", "compensator_zero_rad_s",
                    "compensator_pole_rad_s")
"""The SimulatorParams the co-design keeps fixed; valve, supply and motor are designed, and the dead
band and its inverse come from the Requirements."""
_SIM = SimulatorParams()


@dataclass(frozen=True)
class Parameters(Declared):
    """The simulator's fixed hardware (design.systems.flexjoint_sim.SimulatorParams cites each
    default) and the rule that gives a valve's bandwidth from its size (flexjoint_model.ValveSizeRule)."""

    amplifier_resistance_ohm: float = quantity(_SIM.amplifier_resistance_ohm, "ohm", 1.0, 1e6, "servo-amplifier R (eq. 3.7)")
    amplifier_inductance_h: float = quantity(_SIM.amplifier_inductance_h, "H", 1e-3, 1e3, "servo-amplifier L (eq. 3.7)")
    command_limit_v: float = quantity(_SIM.command_limit_v, "V", 0.1, 100.0, "D/A output range +- (Table 4.4)")
    valve_rated_current_a: float = quantity(_SIM.valve_rated_current_a, "A", 1e-4, 1.0, "valve rated current (Table 4.1)")
    valve_damping_ratio: float = quantity(_SIM.valve_damping_ratio, DIMENSIONLESS, 0.05, 5.0,
                                          "valve damping zeta_v of eq. 3.1")
    motor_rated_pressure_pa: float = quantity(_SIM.motor_rated_pressure_pa, "Pa", 1e5, 1e8,
                                              "motor's maximum operating pressure (Table 4.2)")
    motor_damping_nms_rad: float = quantity(_SIM.motor_damping_nms_rad, "N m s/rad", 0.0, 1e4,
                                            "motor's own viscous damping beta_m (sec. 3.3.1)")
    link_inertia_kg_m2: float = quantity(_SIM.link_inertia_kg_m2, "kg m^2", 1e-3, 1e3, "link inertia I_L (sec. 3.3.1)")
    accel_sensitivity_v_s2_m: float = quantity(_SIM.accel_sensitivity_v_s2_m, "V s^2/m", 1e-4, 100.0,
                                               "charge amplifier sensitivity S_l (sec. 3.2)")
    accel_arm_m: float = quantity(_SIM.accel_arm_m, "m", 1e-3, 10.0, "accelerometer distance to the axis (eq. 3.13)")
    accel_corner_rad_s: float = quantity(_SIM.accel_corner_rad_s, "rad/s", 0.01, 1000.0,
                                         "accelerometer high-pass corner (eq. 4.1)")
    compensator_zero_rad_s: float = quantity(_SIM.compensator_zero_rad_s, "rad/s", 0.01, 1000.0,
                                             "accelerometer compensator zero (sec. 4.9)")
    compensator_pole_rad_s: float = quantity(_SIM.compensator_pole_rad_s, "rad/s", 0.01, 1000.0,
                                             "accelerometer compensator pole (sec. 4.9)")
    valve_reference_flow_m3_s: float = quantity(ValveSizeRule.reference_flow_m3_s, "m^3/s", 1e-6, 0.1,
                                                "size rule: the reference valve's rated flow (Table 4.1)")
    valve_reference_bandwidth_hz: float = quantity(ValveSizeRule.reference_bandwidth_hz, "Hz", 1.0, 1000.0,
                                                   "size rule: the reference valve's bandwidth (sec. 5.2)")
    valve_size_exponent: float = quantity(ValveSizeRule.exponent, DIMENSIONLESS, 0.0, 2.0,
                                          "size rule: bandwidth ~ flow^-exponent")

    def simulator(self) -> SimulatorParams:
        """The simulator with these fields, the thesis's valve, supply and motor, and no dead band
        (the design's own come from flexjoint_model.split_values, the dead band from the Requirements)."""
        return SimulatorParams(**{name: getattr(self, name) for name in SIMULATOR_FIELDS})

    def rule(self) -> ValveSizeRule:
        """The valve size rule of these fields."""
        return ValveSizeRule(self.valve_reference_flow_m3_s, self.valve_reference_bandwidth_hz, self.valve_size_exponent)


@dataclass(frozen=True)
class Requirements(Declared):
    """What the simulator must reproduce (seeds/001 sec. 1.3 and issue 4), and the optimiser's reserves."""

    min_frequency_hz: float = quantity(5.0, "Hz", 0.1, 100.0, "band start and lowest joint natural frequency (sec. 1.3)")
    max_frequency_hz: float = quantity(15.0, "Hz", 0.1, 100.0, "band end and highest joint natural frequency (sec. 1.3)")
    family_spacing_hz: float = quantity(5.0, "Hz", 0.5, 100.0, "the family's natural frequencies: the band edges and "
                                        "every multiple of this inside (Table 5.1: 5, 10, 15 Hz)")
    damping_low: float = quantity(0.05, DIMENSIONLESS, 0.001, 1.0, "lowest joint damping ratio")
    damping_high: float = quantity(0.2, DIMENSIONLESS, 0.001, 1.0, "highest joint damping ratio")
    amplitude_tolerance_db: float = quantity(1.0, "dB", 0.01, 20.0, "allowed |20 log10 |T(jw)|| over the band")
    phase_tolerance_deg: float = quantity(20.0, "deg", 0.1, 90.0, "allowed |phase lag| of T(jw) over the band")
    tracked_signal: str = quantity("compensated", "", kind=str, choices=TRACKED_SIGNALS,
                                   description="the signal that reproduces the generator: the compensated "
                                               "accelerometer (what the rig measured, sec. 4.9) or the link")
    accelerometer_range_v: float = quantity(10.0, "V", 0.1, 100.0, "accelerometer signal within the A/D range +- (Table 4.4)")
    pulse_torque_nm: float = quantity(3000.0, "N m", 1.0, 1e6, "generator pulse torque (sec. 2.2)")
    pulse_width_s: float = quantity(0.003, "s", 1e-4, 0.1, "generator pulse width (sec. 2.2: 0.1 % of the 3 s period)")
    n_band_points: int = quantity(16, DIMENSIONLESS, 2, 400, "frequency rows of the NLP's tracking constraints", kind=int)
    max_lead_ratio: float = quantity(10.0, DIMENSIONLESS, 1.0, 1000.0, "lead tau_z / tau_p at most this (sec. 3.3.2)")
    min_lead_filter_s: float = quantity(1e-3, "s", 1e-5, 0.1, "lead pole tau_p at least this (the rig's 1 ms, Table 4.4)")
    motor_dead_band_pa: float = quantity(1.3e5, "Pa", 0.0, 50e5, "half-width of the motor's dead zone the design must "
                                         "tolerate (Table 4.2's stall torques: 1.3 bar); the certification simulates it")
    motor_friction_nm: float = quantity(0.0, "N m", 0.0, 200.0, "Coulomb level F_c of the motor's stiction (Dahl "
                                        "friction, sec. 6.1) the certification simulates; 0: none (the thesis's model), "
                                        "hyde calibrate flexjoint fits it")
    motor_presliding_rad: float = quantity(1e-3, "rad", 1e-5, 0.1, "slip over which the motor's friction builds up "
                                           "to F_c (below it the vane sticks elastically)")
    max_dead_band_fraction: float = quantity(0.04, DIMENSIONLESS, 0.001, 0.3, "the dead band at most this fraction of every "
                                             "joint's peak load pressure (linear loop)")
    dead_zone_inverse_error: float = quantity(1.0, DIMENSIONLESS, 0.0, 1.0, "1: no dead-zone inverse (the thesis's loop); below "
                                              "1: the compensator inverts the dead band, its estimate off by up to "
                                              "this fraction")
    amplitude_margin_db: float = quantity(0.25, "dB", 0.0, 10.0, "reserve of the NLP's amplitude rows: 0.1 dB for the "
                                          "grid, 0.15 dB for the dead zone's loss beyond its first-order estimate")
    phase_margin_deg: float = quantity(2.5, "deg", 0.0, 45.0, "reserve of the NLP's phase rows (the dead zone adds "
                                       "about 1 deg at the resonance)")
    peak_fraction: float = quantity(0.95, DIMENSIONLESS, 0.1, 1.0, "the NLP's linear peaks at most this fraction of their "
                                    "limits")

    def __post_init__(self):
        super().__post_init__()
        for low, high in (("min_frequency_hz", "max_frequency_hz"), ("damping_low", "damping_high")):
            if getattr(self, high) < getattr(self, low):
                raise ValueError(f"Requirements.{high} = {getattr(self, high)!r} is below {low} = "
                                 f"{getattr(self, low)!r}; allowed: {high} >= {low}")

    @property
    def residual_dead_band_pa(self) -> float:
        """The part of the dead band the design must tolerate [Pa]: all of it without an inverse,
        the inverse's error with one."""
        return self.motor_dead_band_pa * self.dead_zone_inverse_error

    def inverse_estimates_pa(self) -> tuple[float, ...]:
        """The dead-zone inverse's band estimates the checks simulate: none without an inverse,
        else both ends of its error (under- and over-compensated) [Pa]."""
        if self.dead_zone_inverse_error >= 1.0 or self.motor_dead_band_pa == 0.0:
            return (0.0,)
        e = self.dead_zone_inverse_error
        return (self.motor_dead_band_pa * (1.0 - e), self.motor_dead_band_pa * (1.0 + e))

    @property
    def dead_zone_loss_db(self) -> float:
        """Gain lost in the dead zone at the largest allowed band fraction, in dB (>= 0).

        A sinusoid of amplitude A loses N = (4/pi) delta/A to first order (describing function);
        weighted by the energy of a decaying envelope A0 e^(-sigma t) the loss doubles,
        (8/pi) delta/A0, which is what the nonlinear check measures at the resonance (0.94 dB
        at 4 %, hyde's 5-10 Hz optimum)."""
        if self.residual_dead_band_pa == 0.0:
            return 0.0
        return -20.0 * math.log10(1.0 - 8.0 / math.pi * self.max_dead_band_fraction)

    def frequencies_hz(self) -> tuple[float, ...]:
        """The family's natural frequencies: the multiples of ``family_spacing_hz`` inside the band,
        plus both band edges."""
        k = np.arange(1, int(self.max_frequency_hz / self.family_spacing_hz) + 1)
        inside = {float(f) for f in k * self.family_spacing_hz if self.min_frequency_hz <= f <= self.max_frequency_hz}
        return tuple(sorted(inside | {float(self.min_frequency_hz), float(self.max_frequency_hz)}))

    def design_dampings(self) -> tuple[float, ...]:
        """The family's damping ratios in the NLP: ``damping_low`` and ``damping_high``."""
        return tuple(sorted({float(self.damping_low), float(self.damping_high)}))

    def verification_dampings(self) -> tuple[float, ...]:
        """The extremes and, when inside, Table 5.1's 0.1."""
        extra = {0.1} if self.damping_low <= 0.1 <= self.damping_high else set()
        return tuple(sorted(set(self.design_dampings()) | extra))

    def family(self, dampings=None) -> list[tuple[float, float]]:
        """[(natural frequency Hz, damping ratio), ...] of the joints to reproduce."""
        return [(f, z) for f in self.frequencies_hz() for z in (dampings or self.design_dampings())]

    def band_grid_rad_s(self, n: int | None = None) -> np.ndarray:
        """Log-spaced tracking rows [rad/s] over the band, ``n`` of them (default ``n_band_points``)."""
        return flexjoint_tracking.band_grid_rad_s(self.min_frequency_hz, self.max_frequency_hz, n or self.n_band_points)

    def signal(self) -> PulsePair:
        """The generator's pulse pair with this torque [N m] and width [s], the thesis's timing (sec. 2.2)."""
        thesis = flexjoint_tracking.THESIS_SIGNAL
        return PulsePair(self.pulse_torque_nm, self.pulse_width_s, thesis.period_s, thesis.second_pulse_delay_s)


@dataclass(frozen=True)
class Duty(DutyRecords):
    """Records are unseen joints, each drawn uniformly from the band and the damping range (and, with
    a dead-zone inverse, its band estimate uniform in its error), and how the checks simulate them."""

    design_records: int = quantity(0, DIMENSIONLESS, 0, 0, "records the optimiser designs on: none, it designs on the "
                                   "family's corners", kind=int)
    verify_seed: int = quantity(2001, DIMENSIONLESS, 0, 10**9, "first unseen joint of the certification", kind=int)
    dt_s: float = quantity(flexjoint_checks.DT_S, "s", 1e-5, 1e-3, "RK4 step of the nonlinear loop; must divide "
                           "the pulse width")
    check_band_points: int = quantity(200, DIMENSIONLESS, 2, 5000, "frequencies of the linearised band check", kind=int)
    settle_decay: float = quantity(4.6, DIMENSIONLESS, 0.1, 20.0, "a single-pulse record runs until the slowest joint's "
                                   "envelope has decayed by e^-settle_decay (4.6: to 1 %)")
    max_record_s: float = quantity(6.0, "s", 0.1, 60.0, "the longest single-pulse record")


def design_parts(case, design: dict):
    """(simulator, compensator) of a design (numbers or symbols); the valve bandwidth follows its size."""
    return split_values(design, case.parameters.simulator(), case.parameters.rule())


def _prefix(requirement: str) -> str:
    """A check's requirement without what says where or how: "peak load pressure / motor rating"."""
    return requirement.split(",")[0].split(" (")[0]


class FlexJointSystem(System):
    """The contract's methods for the flexible-joint simulator; see the module docstring."""

    name = "flexjoint"
    description = DESCRIPTION
    Parameters, Requirements, Duty = Parameters, Requirements, Duty
    objective = Objective("hydraulic power P_s Q_r", "kW", "kW", 1.0)  # kW: the NLP's objective near one
    reserves = {**{f"{what} {where}": field for what, field in (("amplitude error", "amplitude_tolerance_db"),
                                                                  ("phase lag", "phase_tolerance_deg"))
                   for where in ("over the band", "at the joint resonances", "at the joint's resonance")},
                **{name: "peak_fraction" for name, *_ in PEAK_ROWS}}
    """A failed check (named by its :func:`_prefix`) -> the Requirements field a retry tightens."""

    def variables(self, case):
        return flexjoint_model.decision_variables(case.requirements)

    def model(self, case, x):
        sim, comp = design_parts(case, x)
        cons = ConstraintSet()
        flexjoint_model.add_rows(cons, case.requirements, sim, comp)
        power = hydraulic_power_w(sim)
        return Model(power / 1e3, cons, {"hydraulic_power_w": power, "valve_bandwidth_hz": sim.valve_natural_frequency_hz,
                                         "valve_droop_bar_per_cm3_s": sim.valve_droop_pa_s_m3 * CM3 / BAR,
                                         "compensator_high_frequency_gain": comp.high_frequency_gain})

    def initial_guess(self, case):
        """The thesis's hardware (Tables 4.1-4.2, 86.25 bar) and sec. 5.4.3's full inverse of
        0.4 s / (s + 15.71), the lead off."""
        sim = case.parameters.simulator().with_values(**{k: getattr(THESIS_HARDWARE, k) for k in HARDWARE_VARIABLES})
        lead = max(LeadInverseCompensator().lead_filter_s, case.requirements.min_lead_filter_s)
        comp = replace(LeadInverseCompensator.thesis_inverse(), lead_time_constant_s=lead, lead_filter_s=lead)
        return flexjoint_model.design_values(sim, comp)

    def static_checks(self, case, design):
        """The linearised band on a fine grid, the lead ratio, and the nonlinear loop on the family's corners."""
        req, duty = case.requirements, case.duty
        sim, comp = design_parts(case, design)
        ratio = comp.lead_time_constant_s / comp.lead_filter_s
        return (flexjoint_checks.band_checks(sim, comp, req, duty.check_band_points)
                + [Check.at_most("lead ratio tau_z / tau_p (sec. 3.3.2)", ratio, req.max_lead_ratio, "-", tolerance=1e-4)]
                + flexjoint_checks.family_checks(sim, comp, req, duty).checks)

    def record_checks(self, case, design, seed):
        sim, comp = design_parts(case, design)
        return flexjoint_checks.record_checks(sim, comp, case.requirements, case.duty, seed)

    def record_trace(self, case, design, seed):
        req = case.requirements
        sim, comp = design_parts(case, design)
        f_n, zeta, inverse = flexjoint_checks.unseen_joint(req, seed)
        tr = flexjoint_checks.simulate(FlexJointParams.from_frequency(f_n, zeta), sim, comp, req,
                                       dt_s=case.duty.dt_s, inverse_pa=inverse)
        rating = sim.motor_rated_pressure_pa / BAR
        return Trace(tr["t"], [
            (f"acceleration, {f_n:.3g} Hz, zeta {zeta:.3g} [V]", [("reference K_con alpha_d", tr["reference_v"]),
                                                                   ("compensated accelerometer", tr["output_v"])], []),
            ("tracking error [V]", [("error", tr["error_v"])], []),
            ("command v_e [V]", [("command", tr["command_v"])], [("D/A range", sim.command_limit_v),
                                                                  ("", -sim.command_limit_v)]),
            ("load pressure [bar]", [("P_L", tr["load_pressure_pa"] / BAR)], [("motor rating", rating), ("", -rating)])])

    def design_lines(self, case, design):
        sim, comp = design_parts(case, design)
        return [f"valve {sim.valve_no_load_flow_m3_s / CM3:.0f} cm^3/s ({sim.valve_no_load_flow_m3_s * 6e4:.1f} L/min), "
                f"rated {sim.valve_rated_pressure_pa / BAR:.1f} bar, bandwidth {float(sim.valve_natural_frequency_hz):.0f} "
                f"Hz | supply {sim.supply_pressure_pa / BAR:.1f} bar | motor {sim.motor_displacement_m3_rad / CM3:.2f} "
                f"cm^3/rad | hydraulic power {hydraulic_power_w(sim) / 1e3:.3f} kW (thesis: "
                f"{hydraulic_power_w(THESIS_HARDWARE) / 1e3:.2f} kW)",
                f"compensator ({comp.time_constant_s * 1e3:.2f} ms s + 1) / ({comp.gain_s * 1e3:.2f} ms (s + "
                f"{comp.pole_rad_s:.2f})) x ({comp.lead_time_constant_s * 1e3:.2f} ms s + 1) / "
                f"({comp.lead_filter_s * 1e3:.2f} ms s + 1), high-frequency gain {comp.high_frequency_gain:.3g}"]

    def reserved_case(self, design_case, certification):
        """The default retry (tighten what failed by 1.5x its shortfall), with each check known by its
        :func:`_prefix`: the corners' and the records' checks name where they were measured.  None
        (no retry) when a shortfall is larger than its tolerance can be tightened by, e.g. a stuck
        joint's amplitude error of many dB against a 1 dB tolerance: no reserve makes that up."""
        from design.contract.reserves import tightened_by_reserves

        cert = certification
        named = SimpleNamespace(
            static=[replace(c, requirement=_prefix(c.requirement)) for c in cert.static],
            worst_checks=[replace(c, requirement=_prefix(c.requirement)) for c in cert.worst_checks],
            tallies=[SimpleNamespace(requirement=_prefix(t.requirement), passed=t.passed, records=t.records)
                     for t in cert.tallies])
        try:
            return tightened_by_reserves(self.reserves, design_case, named)
        except ValueError:  # a tightened tolerance out of its range
            return None


SYSTEM = FlexJointSystem()
