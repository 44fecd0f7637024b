"""Merritt's position servo: a valve-controlled single-rod cylinder moving a mass, pump and accumulator supply.

The textbook servo (H. E. Merritt, Hydraulic Control Systems, 1967, ch. 5-7), written only against
hyde's system contract (design.contract.system; docs/writing_a_system.md): a critical-centre four-way
valve (two three-way valves on opposite spools), a single-rod cylinder, a mass with viscous friction
and a load force, a compensated pump and a gas accumulator; proportional position feedback with
load-force feedback (damping the oil column at the cost of stiffness).  Pressures are gauge.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from design.components.accumulator import GasAccumulator
from design.components.cylinder import annulus_area_m2, chamber_volume_m3, moving_chamber_pressures, piston_area_m2
from design.components.fluid import hydraulic_power_w
from design.components.pump import CompensatedPump
from design.components.valve import ThreeWayServoValve, orifice_drop_pa, supply_leakage_m3_s
from design.integrate import held_input_step
from design.linear import siso_coefficients
from design.profiles.moves import PEAK_ACCELERATION, PEAK_VELOCITY, minimum_jerk
from design.smooth import saturation
from design.contract.checks import Check
from design.contract.constraints import ConstraintSet
from design.control.loop_shaping import add_loop_rows, loop_checks
from design.contract.system import DIMENSIONLESS, Declared, DutyRecords, Model, Objective, Sweep, System, Trace, quantity
from design.contract.variables import Variable

DESCRIPTION = ("Merritt's position servo: a valve-controlled single-rod cylinder moving a mass, pump and "
               "accumulator supply (a fourth system, written only against the contract)")
ATMOSPHERE_PA = 1.0e5  # the accumulator's gas law takes absolute pressures
PUMP_CHECK = "pump covers the record's mean draw"
LAMINAR = 1e-3  # orifice drops below 0.1 % of the rated drop are laminar: no infinite slope at zero flow


@dataclass(frozen=True)
class Parameters(Declared):
    """The fixed machine: load, cylinder geometry, oil, valve dynamics, accumulator gas."""

    mass_kg: float = quantity(500.0, "kg", 1.0, 1e5, "moving mass")
    stroke_m: float = quantity(0.3, "m", 0.05, 3.0, "cylinder stroke; the piston works about mid-stroke")
    rod_to_bore: float = quantity(0.5, DIMENSIONLESS, 0.2, 0.8, "rod diameter / bore")
    dead_volume_m3: float = quantity(2e-4, "m^3", 1e-6, 0.01, "oil between valve and piston at the end of each chamber")
    friction_n_s_m: float = quantity(2000.0, "N s/m", 0.0, 1e6, "viscous friction of piston, rod seals and guide")
    bulk_modulus_pa: float = quantity(690e6, "Pa", 1e8, 2e9, "effective bulk modulus of the oil, hoses included")
    valve_rated_drop_pa: float = quantity(3.5e6, "Pa", 1e5, 2e7, "drop per land at which the valve's flow is rated")
    valve_time_constant_s: float = quantity(1 / (2 * math.pi * 60), "s", 1e-4, 0.1, "spool first-order lag")
    valve_leakage_m3_s_pa: float = quantity(1e-13, "m^3/(s Pa)", 0.0, 1e-10, "laminar leakage per land at centre")
    precharge_fraction: float = quantity(0.9, DIMENSIONLESS, 0.25, 0.95, "accumulator pre-charge / lowest working pressure")
    polytropic_index: float = quantity(1.4, DIMENSIONLESS, 1.0, 1.67, "accumulator gas: 1 isothermal, 1.4 adiabatic")


@dataclass(frozen=True)
class Requirements(Declared):
    """What the servo must achieve: linear loops (bandwidth, stiffness, |S| peak) and records."""

    bandwidth_hz: float = quantity(4.0, "Hz", 0.1, 100.0, "closed-loop -3 dB bandwidth of position")
    stiffness_n_m: float = quantity(2e6, "N/m", 0.0, 1e10, "static stiffness against the load force")
    sensitivity_peak: float = quantity(2.0, DIMENSIONLESS, 1.1, 10.0, "peak of |S(jw)|: 2 keeps >= 6 dB and >= 29 deg margins")
    tracking_error_m: float = quantity(0.02, "m", 1e-5, 1.0, "largest |reference - position| on a record")
    supply_sag: float = quantity(0.15, DIMENSIONLESS, 0.01, 0.6, "largest fall of the supply below its setting, fraction")
    min_chamber_pa: float = quantity(0.3e6, "Pa", 0.0, 1e7, "lowest chamber pressure (no cavitation)")


@dataclass(frozen=True)
class Duty(DutyRecords):
    """Random point-to-point moves under random load changes, and the records' seeds."""

    design_records: int = quantity(8, DIMENSIONLESS, 2, 1000, "records the optimiser designs on", kind=int)
    duration_s: float = quantity(8.0, "s", 1.0, 600.0, "length of a record")
    move_m: float = quantity(0.1, "m", 1e-3, 1.0, "moves go to targets uniform in +-move_m about mid-stroke")
    move_time_s: float = quantity(0.8, "s", 0.01, 60.0, "a move lasts 1-2 x this (minimum-jerk profile)")
    dwell_s: float = quantity(0.5, "s", 0.0, 60.0, "mean rest between moves (exponential)")
    load_force_n: float = quantity(5000.0, "N", 0.0, 1e7, "load force levels uniform in +-load_force_n")
    load_change_s: float = quantity(1.0, "s", 0.01, 600.0, "mean time between load changes (exponential)")
    load_ramp_s: float = quantity(0.1, "s", 0.0, 10.0, "a load change ramps over this time (minimum-jerk)")
    demand_z: float = quantity(3.0, DIMENSIONLESS, 0.0, 10.0, "accumulator sizing: mean + z std of the design records' demand")
    dt_s: float = quantity(5e-4, "s", 1e-5, 5e-3, "simulation step (classical RK4, inputs held)")


def _design(x):
    """The decision variables in a fixed order, numbers or symbols."""
    return [x[n] for n in ("bore_m", "valve_rated_flow_m3_s", "supply_pressure_pa", "pump_flow_m3_s",
                           "accumulator_volume_m3", "position_gain_1_m", "force_feedback")]


def accumulator(p: Parameters, volume_m3, supply_pa, sag):
    """The gas accumulator, pre-charged to precharge_fraction x the lowest working pressure (absolute)."""
    low = (1.0 - sag) * supply_pa + ATMOSPHERE_PA
    return GasAccumulator(volume_m3, p.precharge_fraction * low, p.polytropic_index)


def dynamics(p: Parameters, sag: float, d, s, reference_m, force_n, spool_limit=1.0):
    """(state derivative, spool command, supply pressure, the valve's draw on the supply) of the
    closed loop; numbers or CasADi."""
    bore, qr, ps, qp, vacc, kp, kf = d
    a1, a2 = piston_area_m2(bore), annulus_area_m2(bore, p.rod_to_bore * bore)
    valve = ThreeWayServoValve(qr, p.valve_rated_drop_pa, p.valve_time_constant_s, p.valve_leakage_m3_s_pa)
    x, v, p1, p2, xv, oil = (s[i] for i in range(6))
    half = p.stroke_m / 2
    supply = accumulator(p, vacc, ps, sag).pressure_pa(oil) - ATMOSPHERE_PA
    q1_in, q1_out = valve.flows(xv, supply, p1, laminar_width=LAMINAR)
    q2_in, q2_out = valve.flows(-xv, supply, p2, laminar_width=LAMINAR)
    command = kp * (reference_m - x) - kf * (p1 * a1 - p2 * a2) / (a1 * ps)
    pump = CompensatedPump(hydraulic_power_w(qp, ps), ps, corner_fraction=1.0).flow_m3_s(supply)
    ds = ca.vertcat(v, (p1 * a1 - p2 * a2 - p.friction_n_s_m * v - force_n) / p.mass_kg,
                    p.bulk_modulus_pa / chamber_volume_m3(p.dead_volume_m3, a1, half + x) * (q1_in - q1_out - a1 * v),
                    p.bulk_modulus_pa / chamber_volume_m3(p.dead_volume_m3, a2, half - x) * (q2_in - q2_out + a2 * v),
                    (saturation(command, spool_limit, 0.0) - xv) / p.valve_time_constant_s, pump - q1_in - q2_in)
    return ds, command, supply, q1_in + q2_in


@lru_cache(maxsize=None)
def _linear_function(p: Parameters, sag: float, position_m: float) -> ca.Function:
    """d -> (A, B_u, B_F): the Jacobians of :func:`dynamics` with the gains at zero, at rest at
    ``position_m`` with the spool at centre and the single rod's rest pressures (p1 A1 = p2 A2,
    p1 + p2 = P_s), Merritt's null point, where the flow gain is largest and the flow-pressure
    coefficient least: the critical point for stability.  The accumulator stays out: its
    pressure barely moves within the loop's bandwidth."""
    d = ca.SX.sym("d", 7)
    s, u, f = ca.SX.sym("s", 6), ca.SX.sym("u"), ca.SX.sym("f")
    ds, _, _, _ = dynamics(p, sag, ca.vertsplit(ca.vertcat(d[:5], 0.0, 0.0)), s, 0.0, f, spool_limit=1e9)
    ds[4] += u / p.valve_time_constant_s  # the spool command, once the gains are zero
    rest = ca.vertcat(_rest_pressures(p, d[2]), 0.0)
    at = ca.vertcat(position_m, 0.0, rest, _oil_at_supply(p, sag, d[4], d[2]))
    jac = [ca.substitute(ca.jacobian(ds[:5], w), ca.vertcat(s, u, f), ca.vertcat(at, 0.0, 0.0)) for w in (s[:5], u, f)]
    return ca.Function("servo_linear", [d], jac)


def _rest_pressures(p: Parameters, supply):
    return ca.vertcat(supply * (1 - p.rod_to_bore ** 2), supply) / (2 - p.rod_to_bore ** 2)  # A2 : A1


def _oil_at_supply(p: Parameters, sag, volume, supply):
    return accumulator(p, volume, supply, sag).oil_volume_m3(supply + ATMOSPHERE_PA)


def rest_state(case, design) -> np.ndarray:
    """The state a record starts from: at mid-stroke, at rest, at the rest pressures, accumulator full."""
    p, d = case.parameters, _design(design)
    return np.concatenate([[0.0, 0.0], np.array(_rest_pressures(p, d[2])).ravel(), [0.0],
                           [float(_oil_at_supply(p, case.requirements.supply_sag, d[4], d[2]))]])


def simulate(case, design, reference_m, force_n, start) -> np.ndarray:
    """Rows position [m], piston and rod pressure [Pa], accumulator oil [m^3], spool command,
    supply pressure [Pa] and the valve's draw on the supply [m^3/s] of the nonlinear closed loop,
    sampled at the start of each dt_s step."""
    run = _record_function(case.parameters, case.requirements.supply_sag, case.duty.dt_s, len(reference_m))
    _, out = run(start, np.vstack([reference_m, force_n]), _design(design))
    return np.array(out)


def linear_loops(case, design, position_m: float):
    """(A_closed, loop coefficients) at ``position_m``: the closed loop's 5 x 5 matrix, and the
    numerator and denominator of K_p G_v(s) (position-free, the loop is L(s) = that / s)."""
    p, sag = case.parameters, case.requirements.supply_sag
    d = ca.vertcat(*_design(design))
    a, bu, bf = _linear_function(p, sag, position_m)(d)
    a1, a2 = piston_area_m2(d[0]), annulus_area_m2(d[0], p.rod_to_bore * d[0])
    force_row = ca.horzcat(0, 0, a1, -a2, 0) / (a1 * d[2])
    inner = a - d[6] * ca.mtimes(bu, force_row)  # the force feedback closes inside the position loop
    closed = inner - d[5] * ca.mtimes(bu, ca.horzcat(1, 0, 0, 0, 0))
    num, den = siso_coefficients(inner[1:, 1:], bu[1:], ca.horzcat(1, 0, 0, 0), scale=[1, 1e6, 1e6, 1])
    return closed, bf, [d[5] * c for c in num], den


def record(duty: Duty, seed: int):
    """(t, reference [m], reference velocity [m/s], load force [N]) of record ``seed``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duty.duration_s / duty.dt_s))) * duty.dt_s
    ref, vel, force = np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)
    now, here = rng.exponential(duty.dwell_s), 0.0
    while now < duty.duration_s:
        length, target = rng.uniform(1.0, 2.0) * duty.move_time_s, rng.uniform(-duty.move_m, duty.move_m)
        on = t >= now
        fraction, speed = minimum_jerk((t[on] - now) / length)
        ref[on], vel[on] = here + (target - here) * fraction, (target - here) / length * speed
        now, here = now + length + rng.exponential(duty.dwell_s), target
    change, level = 0.0, 0.0
    while change < duty.duration_s:
        new = rng.uniform(-1.0, 1.0) * duty.load_force_n
        on = t >= change
        force[on] = level + (new - level) * minimum_jerk((t[on] - change) / max(duty.load_ramp_s, duty.dt_s))[0]
        change, level = change + max(rng.exponential(duty.load_change_s), duty.load_ramp_s), new
    return t, ref, vel, force


def duty_peaks(duty: Duty):
    """Bounds every record of the duty keeps: the largest velocity and acceleration (a move of
    2 move_m in move_time_s) and the load force."""
    distance = 2 * duty.move_m
    return (PEAK_VELOCITY * distance / duty.move_time_s, PEAK_ACCELERATION * distance / duty.move_time_s ** 2,
            duty.load_force_n)


@lru_cache(maxsize=None)
def window_demand(duty: Duty, n: int = 16):
    """(windows [s], swept piston travel [m], mean piston speed [m/s]): over each window length the
    largest integral of |v| a record needs (the accumulator's rows), and the record's mean |v|
    (the pump's: the machine runs on, so the accumulator may not end a record emptier than it
    began), each the mean + demand_z std over the design records."""
    windows = np.geomspace(0.05, duty.duration_s, n)
    per_record = []
    for seed in duty.design_seeds():
        travel = np.concatenate([[0.0], np.cumsum(np.abs(record(duty, seed)[2]) * duty.dt_s)])
        k = np.maximum(1, np.round(windows / duty.dt_s).astype(int))
        per_record.append([np.max(travel[j:] - travel[:-j]) for j in k] + [travel[-1] / duty.duration_s])
    per_record = np.array(per_record)
    quantile = per_record.mean(axis=0) + duty.demand_z * per_record.std(axis=0, ddof=1)
    return windows, quantile[:-1], float(quantile[-1])


class MerrittServo(System):
    """The contract's methods for the servo; see the module docstring."""

    name = "servo"
    description = DESCRIPTION
    Parameters, Requirements, Duty = Parameters, Requirements, Duty
    objective = Objective("pump power P_s Q_p", "W", "kW", 1e-3)
    sweep = Sweep("tracking_error_m", (0.02, 0.01, 0.005, 0.003), (0.02, 0.005))
    reserves = {"lowest chamber pressure": "min_chamber_pa", "tracking error": "tracking_error_m",
                "sensitivity peak": "sensitivity_peak"}
    positions = (-0.4, 0.0, 0.4)  # fractions of the half stroke the linear rows hold at

    def variables(self, case):
        return [Variable("bore_m", 0.02, 0.2, 0.05, "cylinder bore", "mm", 1e3),
                Variable("valve_rated_flow_m3_s", 1e-5, 5e-3, 5e-4, "valve flow per land at the rated drop", "L/min", 6e4),
                Variable("supply_pressure_pa", 3e6, 28e6, 1e7, "supply (pump compensator) pressure", "MPa", 1e-6),
                Variable("pump_flow_m3_s", 1e-6, 5e-3, 5e-4, "pump flow", "L/min", 6e4),
                Variable("accumulator_volume_m3", 1e-4, 0.05, 5e-3, "accumulator gas volume", "L", 1e3),
                Variable("position_gain_1_m", 0.1, 500.0, 20.0, "position gain: spool per m of error", "1/m", 1.0),
                Variable("force_feedback", 0.0, 5.0, 0.5, "spool per unit load force / (A_1 P_s)", "", 1.0)]

    def model(self, case, x):
        p, req, duty = case.parameters, case.requirements, case.duty
        a1 = piston_area_m2(x["bore_m"])
        ps, qp, qr = x["supply_pressure_pa"], x["pump_flow_m3_s"], x["valve_rated_flow_m3_s"]
        v_max, acc_max, load = duty_peaks(duty)
        cons = ConstraintSet()
        force = p.mass_kg * acc_max + p.friction_n_s_m * v_max + load
        a2 = annulus_area_m2(x["bore_m"], p.rod_to_bore * x["bore_m"])
        low = (1 - req.supply_sag) * ps  # the rules hold at the lowest supply a record may see
        cons.add("load pressure within 2/3 of the supply", force / a2 - 2 / 3 * low, upper=0.0, unit="Pa", scale=1e6,
                 checked_by=("tracking error", "spool command"))
        moving = [moving_chamber_pressures(low, a1, a2, f) for f in (force, -force)]
        cons.add("chamber pressure while moving", ca.vertcat(*moving[0], *moving[1]), lower=req.min_chamber_pa,
                 unit="Pa", scale=1e6, labels=[f"{c}, load {f}" for f in ("+", "-")
                                               for c in ("p1 out", "p2 out", "p1 in", "p2 in")],
                 checked_by="lowest chamber pressure")
        (p1_out, _, _, p2_in), _ = moving  # the resisting load: the least drop across the metering lands
        cons.add("valve flow at the peak velocity",
                 ca.vertcat(orifice_drop_pa(a1 * v_max, 1.0, qr, p.valve_rated_drop_pa) - (low - p1_out),
                            orifice_drop_pa(a2 * v_max, 1.0, qr, p.valve_rated_drop_pa) - (low - p2_in)),
                 upper=0.0, unit="Pa", scale=1e6, labels=["extending", "retracting"],
                 checked_by=("spool command", "tracking error"))
        windows, travel, mean_speed = window_demand(duty)
        store = accumulator(p, x["accumulator_volume_m3"], ps, req.supply_sag)
        usable = store.usable_volume_m3((1 - req.supply_sag) * ps + ATMOSPHERE_PA, ps + ATMOSPHERE_PA)
        leak = supply_leakage_m3_s(p.valve_leakage_m3_s_pa, ps, ps, 2)
        cons.add("accumulator covers the demand over a window", a1 * travel + (leak - qp) * windows - usable,
                 upper=0.0, unit="m^3", scale=1e-4, labels=[f"{w:.3g} s" for w in windows],
                 checked_by=("supply pressure", "accumulator oil"))
        cons.add("pump covers the mean demand", a1 * mean_speed + leak - qp, upper=0.0, unit="m^3/s", scale=1e-4,
                 checked_by=PUMP_CHECK)
        for frac in self.positions:
            closed, bf, num, den = linear_loops(case, x, frac * p.stroke_m / 2)
            at = f"position {frac:+.1f} half-stroke"
            add_loop_rows(cons, num, den, bandwidth_rad_s=2 * math.pi * req.bandwidth_hz,
                          sensitivity_peak=req.sensitivity_peak, at=at)
            compliance = ca.solve(closed, bf)[0]  # deflection per newton of load
            cons.add(f"static stiffness, {at}", compliance * req.stiffness_n_m, upper=1.0, checked_by="static stiffness")
            kv = num[-1] / den[-1]
            cons.add(f"tracking error estimate, {at}", v_max / kv + load * compliance, upper=req.tracking_error_m,
                     unit="m", scale=req.tracking_error_m, checked_by="tracking error")
        power = hydraulic_power_w(qp, ps)
        return Model(power, cons,
                     {"pump_power_w": power, "usable_accumulator_volume_m3": usable})

    def relaxed_groups(self, case, violated):
        """The requirements' rows at every position (bandwidth, |S| peak, stiffness, tracking), so
        that what cannot be met is a requirement; stability and the sizing rules stay hard."""
        wanted = ("bandwidth", "sensitivity peak", "static stiffness", "tracking error estimate")
        return {f"{name}, position {frac:+.1f} half-stroke": 1.0 for name in wanted for frac in self.positions}

    def initial_guess(self, case):
        return {"bore_m": 0.08, "valve_rated_flow_m3_s": 2e-3, "supply_pressure_pa": 2.1e7, "pump_flow_m3_s": 1e-3,
                "accumulator_volume_m3": 0.01, "position_gain_1_m": 10.0, "force_feedback": 0.5}

    def static_checks(self, case, design):
        req, checks = case.requirements, []
        for frac in self.positions:
            closed, bf, num, den = linear_loops(case, design, frac * case.parameters.stroke_m / 2)
            at = f"position {frac:+.1f} half-stroke"
            checks += loop_checks(num, den, bandwidth_hz=req.bandwidth_hz, sensitivity_peak=req.sensitivity_peak, at=at)
            stiffness = 1 / np.linalg.solve(np.array(closed), np.array(bf))[0, 0]
            checks.append(Check.at_least("static stiffness", stiffness, req.stiffness_n_m, "N/m", at, tolerance=1e-3))
        return checks

    def _simulate(self, case, design, seed):
        t, ref, _, force = record(case.duty, seed)
        return t, ref, force, simulate(case, design, ref, force, rest_state(case, design))

    def record_checks(self, case, design, seed):
        req, half = case.requirements, case.parameters.stroke_m / 2
        t, ref, _, out = self._simulate(case, design, seed)
        x, p1, p2, oil, command, supply, draw = out
        low = (1 - req.supply_sag) * design["supply_pressure_pa"]
        return [Check.at_most("tracking error", np.abs(ref - x), req.tracking_error_m, "m", t=t),
                Check.at_most("spool command", np.abs(command), 1.0, "", t=t),
                Check.at_most("travel", np.abs(x), half, "m", t=t),
                Check.at_least("lowest chamber pressure", np.minimum(p1, p2), req.min_chamber_pa, "Pa", t=t),
                Check.at_least("supply pressure", supply, low, "Pa", t=t),
                Check.at_least("accumulator oil", oil, 1e-9, "m^3", t=t),
                # the model's pump rule restated on the record: an accumulator hides a short pump
                # for as long as its oil lasts, the record's mean draw does not
                Check.at_least(PUMP_CHECK, design["pump_flow_m3_s"], float(np.mean(draw)), "m^3/s")]

    def record_trace(self, case, design, seed):
        t, ref, force, out = self._simulate(case, design, seed)
        x, p1, p2, oil, command, supply, _ = out
        req, ps = case.requirements, design["supply_pressure_pa"]
        return Trace(t, [("position [mm]", [("reference", ref * 1e3), ("position", x * 1e3)], []),
                         ("tracking error [mm]", [("error", (ref - x) * 1e3)],
                          [("limit", req.tracking_error_m * 1e3), ("", -req.tracking_error_m * 1e3)]),
                         ("spool command", [("command", command)], [("saturation", 1.0), ("", -1.0)]),
                         ("pressure [MPa]", [("supply", supply / 1e6), ("piston side", p1 / 1e6), ("rod side", p2 / 1e6)],
                          [("lowest supply", (1 - req.supply_sag) * ps / 1e6)]),
                         ("load force [kN]", [("load", force / 1e3)], [])])


@lru_cache(maxsize=None)
def _step_function(p: Parameters, sag: float, dt_s: float) -> ca.Function:
    """(state, [reference, force], design) -> (next state, monitored at the step's start)."""
    s, u, d = ca.SX.sym("s", 6), ca.SX.sym("u", 2), ca.SX.sym("d", 7)
    ds, command, supply, draw = dynamics(p, sag, ca.vertsplit(d), s, u[0], u[1])
    return held_input_step("servo_step", s, u, d, ds, ca.vertcat(s[0], s[2], s[3], s[5], command, supply, draw),
                           dt_s=dt_s)


@lru_cache(maxsize=None)
def _record_function(p: Parameters, sag: float, dt_s: float, steps: int) -> ca.Function:
    """The step over a whole record (mapaccum), built once per record length, not per record."""
    return _step_function(p, sag, dt_s).mapaccum(steps)


SYSTEM = MerrittServo()
