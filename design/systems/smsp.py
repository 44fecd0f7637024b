"""The ORNL ship motion simulation platform (SMSP): two heave/pitch masts (seeds/000).

Two single-acting cylinders in tension carry a rigid table (eq. 2).  Each is metered by a
critical-centre three-way servo valve (eqs. 12-14): supply to cylinder on the up stroke,
cylinder to tank on the down stroke, so gravity lowers the table for free (sec. 2.3).
An accumulator on the supply line, charged by a pressure-compensated, power-limited pump,
carries the peaks (sec. 2.4).

One nonlinear model, :func:`dynamics`, serves everything: the optimiser's linear plant
family is its exact Jacobian (:func:`linearization`), and the verification integrates it
with the smoothing switched off.

Values the paper does not give, chosen here and kept as parameters (see ``SMSPParams``):
table pitch inertia (through a radius of gyration), mast spacing, line volume, viscous
friction, valve rating, bandwidth and rated drop, accumulator pre-charge.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca

from design.components.accumulator import GasAccumulator
from design.components.cylinder import TensionCylinder
from design.components.fluid import Fluid
from design.components.pump import CompensatedPump
from design.components.valve import DOWN, UP, ThreeWayServoValve, land_leakage_m3_s
from design.control.cartesian import AxisGains, CartesianGains
from design.smooth import saturation, smooth_max, step
from design.vector_form import VectorForm

GRAVITY_M_S2 = 9.80665
LPM = 1e-3 / 60.0  # one litre per minute in m^3/s

STATE_NAMES = ("x1", "x2", "v1", "v2", "p1", "p2", "spool1", "spool2", "oil_volume")
N_STATES = len(STATE_NAMES)


@dataclass(frozen=True)
class SMSPParams(VectorForm):
    """Hardware of the heave/pitch masts and its supply, in SI units.

    Defaults are the paper's design (seeds/000) where it gives a value:
    bore 8.3 cm and rod 5.1 cm (33 cm^2, sec. 2.2), half stroke 1.68 m (so 3.36 m of stroke
    for the 3.0 m heave travel, sec. 2.1-2.2), table weight 22 kN (sec. 4), beta 690 MPa,
    379 L/min per mast (sec. 2.4), 13.8 MPa supply, 114 L accumulator, 90 kW pump (sec. 2.4).
    """

    bore_m: float = 0.083
    rod_to_bore: float = 5.1 / 8.3
    """Rod rule: the rod stays this fraction of the bore (the paper's 5.1/8.3 = 0.61, close to
    ISO's area ratio 1.6), so one number sizes the cylinder."""
    stroke_m: float = 3.36
    dead_volume_m3: float = 2.0e-3
    """Oil between valve and piston per mast: about 3 m of 1-inch hose plus the manifold."""
    mast_spacing_m: float = 2.0
    """Distance L between the two masts (eq. 8).  Not in the paper; a 2 m table is plausible
    for a 2.3 t payload."""
    table_mass_kg: float = 22.0e3 / GRAVITY_M_S2
    radius_of_gyration_m: float = 0.4
    """Pitch inertia J = m r_g^2.  Chosen so that the torsional (pitch) mode sits about 2.5
    times above the heave mode, as the paper measured (5-8 Hz heave, ~16 Hz pitch, sec. 3.1):
    omega_theta / omega_x = (L/2) / r_g."""
    viscous_friction_ns_m: float = 2.0e3
    """Seal and guide friction per mast: 3.8 kN at the 1.9 m/s peak, about 9 % of the 44 kN
    rod load (REFERENCE.md: seal friction is about 10 % of the maximum force)."""
    bulk_modulus_pa: float = 690e6
    density_kg_m3: float = 870.0
    valve_rated_flow_m3_s: float = 379.0 * LPM
    """Rating of each land at 35 bar; the paper's 379 L/min per mast taken as the rating."""
    valve_rated_drop_pa: float = 3.5e6
    valve_leakage_m3_s_pa: float = 1.6e-11
    """Laminar leakage past each land at centre: 6.7 L/min at 7 MPa, typical of a two-stage
    servo valve of this size.  With the friction it gives the heave mode a damping of
    0.07-0.13 over the family, near the 0.08-0.20 the paper measured (sec. 3.1)."""
    valve_bandwidth_hz: float = 50.0
    """First-order spool bandwidth of a valve of ``valve_reference_flow_m3_s``, a three-stage
    servo valve of this size (its -90 deg frequency, about 3x the highest pitch mode, follows
    the sizing habit in REFERENCE.md).  Larger valves are slower: the time constant grows
    with the square root of the rated flow."""
    valve_reference_flow_m3_s: float = 379.0 * LPM
    supply_pressure_pa: float = 13.8e6
    accumulator_volume_m3: float = 0.114
    accumulator_precharge_pa: float = 7.0e6
    """Not in the paper: about 0.9 x the lowest working pressure (REFERENCE.md habit)."""
    polytropic_index: float = 1.4
    pump_power_w: float = 90e3
    compensator_band_pa: float = 0.3e6
    empty_table_supply_fraction: float = 1.0
    """Compensator setting with no payload, as a fraction of ``supply_pressure_pa`` (the setting
    at ``rated_payload_kg``).  The paper sets the supply to the payload before each run (sec. 4:
    "the supply pressure was reduced or increased accordingly"), so that the load pressure stays
    above Ps/6; 1.0 is one setting for every payload."""
    rated_payload_kg: float = 22.0e3 / GRAVITY_M_S2
    """The payload ``supply_pressure_pa`` is set for (sec. 4: 22 kN); lighter payloads get a
    setting interpolated linearly down to ``empty_table_supply_fraction`` at none, heavier
    ones the full setting."""

    # --- components -------------------------------------------------------------------
    def fluid(self) -> Fluid:
        """The oil: bulk modulus and density of this design."""
        return Fluid(self.bulk_modulus_pa, self.density_kg_m3)

    def cylinder(self) -> TensionCylinder:
        """One mast's tension cylinder: bore, rod (bore times ``rod_to_bore``), stroke, dead volume."""
        return TensionCylinder(self.bore_m, self.rod_to_bore * self.bore_m, self.stroke_m, self.dead_volume_m3)

    def valve(self) -> ThreeWayServoValve:
        """One mast's three-way servo valve.

        Its time constant is 1 / (2 pi f_b) at the reference rating and grows with the square root of
        the rated flow over ``valve_reference_flow_m3_s`` (larger valves are slower).
        """
        tau = (self.valve_rated_flow_m3_s / self.valve_reference_flow_m3_s) ** 0.5 / (2 * math.pi * self.valve_bandwidth_hz)
        return ThreeWayServoValve(self.valve_rated_flow_m3_s, self.valve_rated_drop_pa, tau, self.valve_leakage_m3_s_pa)

    def accumulator(self) -> GasAccumulator:
        """The supply-line accumulator: volume, precharge and polytropic index."""
        return GasAccumulator(self.accumulator_volume_m3, self.accumulator_precharge_pa, self.polytropic_index)

    def pump(self) -> CompensatedPump:
        """The pressure-compensated, power-limited pump set to the design's supply pressure."""
        return CompensatedPump(self.pump_power_w, self.supply_pressure_pa, self.compensator_band_pa)

    @property
    def area_m2(self):
        """A mast's effective (annulus) area A [m^2]."""
        return self.cylinder().area_m2

    @property
    def mid_position_m(self):
        """Mid-stroke cylinder position [m], where the plant family's heave offsets are measured from."""
        return self.stroke_m / 2.0

    def masses(self, payload_kg):
        """Moving mass m [kg] and pitch inertia J [kg m^2] of table plus payload."""
        m = self.table_mass_kg + payload_kg
        return m, m * self.radius_of_gyration_m**2

    def at_payload(self, payload_kg: float) -> "SMSPParams":
        """The design as run with ``payload_kg`` on the table: the compensator set for that payload
        (``empty_table_supply_fraction``); ``payload_kg`` is a number, the design may be symbolic."""
        if not payload_kg >= 0.0:
            raise ValueError(f"payload_kg = {payload_kg!r} is not allowed; allowed 0 or more")
        fraction = self.empty_table_supply_fraction
        if isinstance(fraction, (int, float)) and fraction == 1.0:  # one setting for every payload
            return self
        share = min(payload_kg / self.rated_payload_kg, 1.0)
        fraction = fraction + (1.0 - fraction) * share
        return self.with_values(supply_pressure_pa=self.supply_pressure_pa * fraction)


# --- mechanics and hydraulics --------------------------------------------------------------
@dataclass(frozen=True)
class Smoothing:
    """Transition widths of the non-smooth physics (see design.smooth); zeros = exact."""

    spool: float = 0.0
    laminar: float = 1e-3  # fraction of the rated drop below which an orifice is laminar
    saturation: float = 0.0  # on (u + 1) / 2, the spool's range mapped to 0..1: twice this on the command u
    pump: float = 0.0


# The verification's physics: exact but for a land switch over 1e-5 of the spool stroke
# (a few tenths of a micron on a real spool, far below its lap tolerance), which spares the
# variable-step integrator a discontinuity at every zero crossing of the spool.
EXACT = Smoothing(spool=1e-5)
SMOOTH = Smoothing(spool=2e-3, laminar=1e-3, saturation=1e-2, pump=5e-3)


def _mast_mass_matrix(mass_kg, inertia_kg_m2, mast_spacing_m):
    """(alpha, delta) of eq. 2's M = [alpha, delta; delta, alpha] with the small-angle table:
    alpha = m/4 + J/L^2, delta = m/4 - J/L^2 (theta = (x1 - x2) / L)."""
    alpha = mass_kg / 4.0 + inertia_kg_m2 / mast_spacing_m**2
    delta = mass_kg / 4.0 - inertia_kg_m2 / mast_spacing_m**2
    return alpha, delta


def table_accelerations(p: SMSPParams, forces, payload_kg):
    """Mast accelerations from eq. 2 with the small-angle table: M [a1, a2] = [F1, F2]."""
    m, j = p.masses(payload_kg)
    alpha, delta = _mast_mass_matrix(m, j, p.mast_spacing_m)
    det = alpha * alpha - delta * delta
    f1, f2 = forces
    return (alpha * f1 - delta * f2) / det, (alpha * f2 - delta * f1) / det


def mast_forces(p: SMSPParams, pressures, velocities, payload_kg):
    """Net force on each mast: pressure times annulus, friction, half the weight [N]."""
    m, _ = p.masses(payload_kg)
    a = p.area_m2
    return tuple(pr * a - p.viscous_friction_ns_m * v - m * GRAVITY_M_S2 / 2.0 for pr, v in zip(pressures, velocities))


def load_pressures(p: SMSPParams, accelerations, velocities, payload_kg):
    """Cylinder pressures [Pa] that produce given mast motions (inverse of eq. 2-3)."""
    m, j = p.masses(payload_kg)
    alpha, delta = _mast_mass_matrix(m, j, p.mast_spacing_m)
    a1, a2 = accelerations
    forces = (alpha * a1 + delta * a2, delta * a1 + alpha * a2)
    return tuple(
        (f + p.viscous_friction_ns_m * v + m * GRAVITY_M_S2 / 2.0) / p.area_m2 for f, v in zip(forces, velocities)
    )


def static_load_pressure_pa(p: SMSPParams, payload_kg):
    """Cylinder pressure [Pa] that holds the table still, half the weight on each annulus."""
    m, _ = p.masses(payload_kg)
    return m * GRAVITY_M_S2 / (2.0 * p.area_m2)


def supply_draw(p: SMSPParams, flows_m3_s, supply_pa, load_pressures_pa, width=0.0):
    """What the two masts' valves draw from the supply [m^3/s]: the sum over the masts of
    ``ThreeWayServoValve.supply_draw_m3_s`` for the flow A v_i each passes to its cylinder at the
    load pressure p_i (quasi-static: the law the simulation's valves follow)."""
    valve = p.valve()
    return sum(valve.supply_draw_m3_s(flows_m3_s[i], supply_pa, load_pressures_pa[i], width) for i in range(2))


def supply_oil_rate(p: SMSPParams, oil_volume, supply_flow, pump_width=0.0):
    """d/dt of the accumulator oil volume: pump delivery minus what the valves take [m^3/s]."""
    ps = p.accumulator().pressure_pa(oil_volume)
    return p.pump().flow_m3_s(ps, pump_width) - supply_flow


def dynamics(p: SMSPParams, z, u, payload_kg, smoothing: Smoothing = EXACT, branch=None):
    """Right-hand side dz/dt of the nonlinear mast model.

    z = [x1, x2, v1, v2, p1, p2, spool1, spool2, oil_volume], u = [u1, u2] spool commands.
    Pressure dynamics per mast (eq. 4 with compressibility and the orifice law, eq. 13):
    V(x)/beta dp/dt = q_supply - q_tank - A v.
    """
    cyl, valve, acc = p.cylinder(), p.valve(), p.accumulator()
    beta = p.bulk_modulus_pa
    x, v, pr, spool = (z[0], z[1]), (z[2], z[3]), (z[4], z[5]), (z[6], z[7])
    ps = acc.pressure_pa(z[8])
    accel = table_accelerations(p, mast_forces(p, pr, v, payload_kg), payload_kg)
    dp, dspool, supply = [], [], 0.0
    for i in range(2):
        q_s, q_t = valve.flows(spool[i], ps, pr[i], spool_width=smoothing.spool, laminar_width=smoothing.laminar, branch=branch)
        supply = supply + q_s
        dp.append(beta / cyl.chamber_volume_m3(x[i]) * (q_s - q_t - cyl.area_m2 * v[i]))
        dspool.append((saturation(u[i], 1.0, 2.0 * smoothing.saturation) - spool[i]) / valve.time_constant_s)
    d_oil = supply_oil_rate(p, z[8], supply, smoothing.pump)
    return ca.vertcat(v[0], v[1], accel[0], accel[1], dp[0], dp[1], dspool[0], dspool[1], d_oil)


def scheduled_commands(p: SMSPParams, z, velocity_command, branch=None, land_width=1e-5):
    """Spool commands that make each valve pass A w_i at the measured pressures.

    This is the feedforward structure's valve inversion: the flow law of
    :class:`ThreeWayServoValve` solved for the opening, its land leakage included, so that
    the masts see a valve whose flow is the velocity command times the annulus, whatever
    the supply and load pressures.  The metering land is the one that passes the flow asked
    for (``branch`` overrides it for the one-sided linearisations); a drop below 1 % of Ps is
    floored so the inverse stays finite.
    """
    valve, area = p.valve(), p.area_m2
    ps = supply_pressure(p, z)
    floor = 0.01 * ps
    out = []
    for i in range(2):
        pr = z[4 + i]
        leak_in, leak_out = valve.leakage_flows(ps, pr)
        wanted = area * velocity_command[i] - (leak_in - leak_out)
        up = step(wanted, land_width * valve.rated_flow_m3_s) if branch is None else branch
        kq_up = valve.land_flow(1.0, smooth_max(ps - pr, floor, 0.0), 0.0)
        kq_down = valve.land_flow(1.0, smooth_max(pr, floor, 0.0), 0.0)
        out.append(wanted / (up * kq_up + (1.0 - up) * kq_down))
    return ca.vertcat(*out)


def supply_pressure(p: SMSPParams, z):
    """Supply pressure [Pa] of state ``z``: the accumulator's, at its oil volume z[8]."""
    return p.accumulator().pressure_pa(z[8])


def rest_spool(p: SMSPParams, payload_kg, smoothing: Smoothing = SMOOTH):
    """Spool opening that holds the masts still: it balances the land leakage at the static
    load through the land that has to open (tank side when the load is below Ps/2)."""
    p_static = static_load_pressure_pa(p, payload_kg)
    # in through the supply land, C_l (Ps - p), out through the tank land, C_l p
    net_leak_in = land_leakage_m3_s(p.valve_leakage_m3_s_pa, p.supply_pressure_pa - 2.0 * p_static)
    valve = p.valve()
    drop_up = p.supply_pressure_pa - p_static
    gain_tank = valve.land_flow(1.0, p_static, smoothing.laminar)
    gain_supply = valve.land_flow(1.0, drop_up, smoothing.laminar)
    return ca.if_else(net_leak_in > 0, -net_leak_in / gain_tank, -net_leak_in / gain_supply)


def static_state(p: SMSPParams, payload_kg, position_m):
    """Equilibrium at rest with both masts at ``position_m`` and the accumulator full."""
    p_static = static_load_pressure_pa(p, payload_kg)
    spool = rest_spool(p, payload_kg)
    oil = p.accumulator().oil_volume_m3(p.supply_pressure_pa)
    return ca.vertcat(position_m, position_m, 0.0, 0.0, p_static, p_static, spool, spool, oil)


# --- CasADi functions built once -----------------------------------------------------------
N_PARAMS = len(SMSPParams.names())


@lru_cache(maxsize=None)
def dynamics_function(smoothing: Smoothing = EXACT) -> ca.Function:
    """f(z, u, params, payload_kg) -> dz/dt as a CasADi Function."""
    z, u = ca.SX.sym("z", N_STATES), ca.SX.sym("u", 2)
    pv, payload = ca.SX.sym("params", N_PARAMS), ca.SX.sym("payload_kg")
    rhs = dynamics(SMSPParams.from_vector(pv), z, u, payload, smoothing)
    return ca.Function("smsp_dynamics", [z, u, pv, payload], [rhs], ["z", "u", "params", "payload_kg"], ["zdot"])


@lru_cache(maxsize=None)
def linearization_function(scheduled: bool = False) -> ca.Function:
    """(params, payload_kg, position_m, branch) -> (A, B), the exact Jacobian at rest.

    A critical-centre three-way valve has a different small-signal gain on each side of
    centre: ``branch`` 1 takes the up-stroke (supply land) flow gain, 0 the down-stroke one.
    Without scheduling the input is the spool command and everything but the flow gain is
    the Jacobian of the model as it is at rest (``static_state``).  With ``scheduled`` the
    input is the masts' velocity command w passed through :func:`scheduled_commands`, the
    valve inversion of the feedforward structure, linearised together with the plant.
    """
    z, u = ca.SX.sym("z", N_STATES), ca.SX.sym("u", 2)
    pv, payload = ca.SX.sym("params", N_PARAMS), ca.SX.sym("payload_kg")
    position, branch = ca.SX.sym("position_m"), ca.SX.sym("branch")
    p = SMSPParams.from_vector(pv)
    if scheduled:
        rhs = dynamics(p, z, scheduled_commands(p, z, u, branch), payload, SMOOTH, branch=branch)
        a, b = ca.jacobian(rhs, z), ca.jacobian(rhs, u)
        rest = static_state(p, payload, position)
        rest_spool_value = scheduled_commands(p, rest, ca.DM.zeros(2), branch)[0]
        z0 = ca.vertcat(rest[0:6], rest_spool_value, rest_spool_value, rest[8])
    else:
        # at rest the open land is known (rest_spool), so the land switch needs no smoothing
        at_rest = dynamics(p, z, u, payload, replace(SMOOTH, spool=0.0))
        directional = dynamics(p, z, u, payload, SMOOTH, branch=branch)
        jac_rest, jac_dir = ca.jacobian(at_rest, z), ca.jacobian(directional, z)
        a = ca.horzcat(jac_rest[:, 0:6], jac_dir[:, 6:8], jac_rest[:, 8:])
        b = ca.jacobian(directional, u)
        z0 = static_state(p, payload, position)
    jac = ca.Function("smsp_jacobian", [z, u, pv, payload, branch], [a, b])
    u0 = ca.DM.zeros(2) if scheduled else z0[6:8]
    a0, b0 = jac(z0, u0, pv, payload, branch)
    name = "smsp_scheduled_linearization" if scheduled else "smsp_linearization"
    return ca.Function(name, [pv, payload, position, branch], [a0, b0],
                       ["params", "payload_kg", "position_m", "branch"], ["A", "B"])


def cartesian_transform(mast_spacing_m):
    """T mapping each mast pair (q1, q2) to ((q1 + q2)/2, (q1 - q2)/L) (eq. 7, theta in rad),
    and its inverse, the command map of eq. 8: x_v = [1, L/2; 1, -L/2] [u_x, u_theta]."""
    L = mast_spacing_m
    pair = ca.vertcat(ca.horzcat(0.5, 0.5), ca.horzcat(1.0 / L, -1.0 / L))
    pair_inv = ca.vertcat(ca.horzcat(1.0, L / 2.0), ca.horzcat(1.0, -L / 2.0))
    return pair, pair_inv


def cartesian_plant(a, b, mast_spacing_m):
    """Transform the mast-space Jacobian to Cartesian heave/pitch coordinates (eqs. 7-9).

    Returns (A_cart, B_cart) over the eight mechanical/hydraulic states ordered
    [x, theta, v_x, omega, p_mean, p_diff, spool_x, spool_theta]; the accumulator state is left
    out: at rest it couples only through the supply land's leakage, a fraction of a percent
    of the response (tests/design/test_smsp_paper.py measures it).  For identical masts
    at equal positions the result is block diagonal: heave = rows 0, 2, 4, 6, pitch = 1, 3, 5, 7.
    """
    pair, pair_inv = cartesian_transform(mast_spacing_m)
    t = ca.diagcat(pair, pair, pair, pair)
    t_inv = ca.diagcat(pair_inv, pair_inv, pair_inv, pair_inv)
    a8 = a[0:8, 0:8]
    return ca.mtimes([t, a8, t_inv]), ca.mtimes([t, b[0:8, :], pair_inv])


HEAVE_INDEX = [0, 2, 4, 6]
PITCH_INDEX = [1, 3, 5, 7]


def axis_plants(a, b, mast_spacing_m):
    """(A, b) of the heave and of the pitch axis, each 4 x 4 with one input."""
    ac, bc = cartesian_plant(a, b, mast_spacing_m)
    heave = (ac[HEAVE_INDEX, HEAVE_INDEX], bc[HEAVE_INDEX, 0])
    pitch = (ac[PITCH_INDEX, PITCH_INDEX], bc[PITCH_INDEX, 1])
    return {"heave": heave, "pitch": pitch}


def hydraulic_mode(a_axis):
    """Natural frequency [rad/s] and damping of the (velocity, pressure) mode of one axis.

    The position column is zero at rest, so det(sI - A) = s (s^2 + 2 zeta w s + w^2) (valve
    lag aside): w^2 and 2 zeta w come from the 2 x 2 velocity/pressure block.
    """
    blk = a_axis[1:3, 1:3]
    w2 = blk[0, 0] * blk[1, 1] - blk[0, 1] * blk[1, 0]
    # w^2 > 0 for any physical rest state; the floor only keeps an optimiser's trial point
    # with the load above the supply (no rest state) from producing NaN
    w = ca.fmax(w2, 1e-6) ** 0.5
    return w, -(blk[0, 0] + blk[1, 1]) / (2.0 * w)


# --- the plant family and its operating conditions ------------------------------------------
@dataclass(frozen=True)
class Plant:
    """One linearisation point of the plant family.

    ``bulk_modulus_pa`` (None: the design's own) and ``friction_factor`` (times the design's
    viscous friction) make the family robust to the oil and the seals, not only to the load.
    """

    payload_kg: float
    heave_offset_m: float  # table position relative to mid-stroke
    direction: str  # "up" or "down": which valve land meters
    bulk_modulus_pa: float | None = None
    friction_factor: float = 1.0

    @property
    def name(self) -> str:
        """Label for reports: payload weight [kN], position (mid, high or low, offset [m]),
        direction, and the oil and friction factor when they are not the design's."""
        where = {True: "mid"}.get(abs(self.heave_offset_m) < 1e-9, "high" if self.heave_offset_m > 0 else "low")
        out = f"payload {self.payload_kg * GRAVITY_M_S2 / 1e3:.0f} kN, {where} ({self.heave_offset_m:+.2f} m), {self.direction}"
        if self.bulk_modulus_pa is not None:
            out += f", beta {self.bulk_modulus_pa / 1e6:.0f} MPa"
        if self.friction_factor != 1.0:
            out += f", friction x{self.friction_factor:g}"
        return out

    @property
    def branch(self) -> float:
        """Metering land as a number for the linearisation: 1.0 supply (up), 0.0 tank (down)."""
        return 1.0 if self.direction == UP else 0.0

    def plant_params(self, p: SMSPParams) -> SMSPParams:
        """The design's parameters as this plant sees them (works on CasADi symbols too)."""
        p = p.at_payload(self.payload_kg)
        changes = {}
        if self.bulk_modulus_pa is not None:
            changes["bulk_modulus_pa"] = self.bulk_modulus_pa
        if self.friction_factor != 1.0:
            changes["viscous_friction_ns_m"] = p.viscous_friction_ns_m * self.friction_factor
        return p.with_values(**changes) if changes else p


def plant_family(payloads_kg=(0.0, 22.0e3 / GRAVITY_M_S2), offsets_m=(-1.2, 0.0, 1.2), directions=(UP, DOWN),
                 bulk_moduli_pa=(None,), friction_factors=(1.0,)):
    """Payload x mast position x stroke direction (12 plants by default), times the optional
    bulk-modulus and friction spreads."""
    return tuple(Plant(m, o, d, b, f) for b in bulk_moduli_pa for f in friction_factors
                 for m in payloads_kg for o in offsets_m for d in directions)


def flow_gain_at(p: SMSPParams, payload_kg, branch):
    """Directional flow gain K_q [m^3/s] at the static load and full supply; ``branch`` 1 is
    the up stroke (supply land), 0 the down stroke (tank land)."""
    p_static = static_load_pressure_pa(p, payload_kg)
    valve = p.valve()
    return branch * valve.flow_gain(UP, p.supply_pressure_pa, p_static) + (1.0 - branch) * valve.flow_gain(
        DOWN, p.supply_pressure_pa, p_static)


# --- baseline controller -------------------------------------------------------------------
PAPER_VELOCITY_GAIN_1_S = 4.0
PAPER_LAG_POLE_RAD_S = 20.0
DESIGN_DAMPING = 0.7


def nominal_plant() -> Plant:
    """The plant the paper-style tuning is done on: full payload, mid stroke, up stroke."""
    return Plant(22.0e3 / GRAVITY_M_S2, 0.0, UP)


def paper_style_gains(p: SMSPParams) -> CartesianGains:
    """Feedback gains in the paper's structure and by the paper's procedure:
    acceleration feedback for damping 0.7 by eq. 1 on one plant (full payload, mid stroke),
    then the DC gain and lag pole chosen by hand for gain margin >= 10 dB and phase margin
    >= 60 deg on that plant (sec. 3, after eq. 11).  The plant family is not used: how far a single-point tuning
    carries over it is what the verification reports."""
    a, b = linearization_function()(p.to_list(), nominal_plant().payload_kg, p.mid_position_m, nominal_plant().branch)
    ratio = flow_gain_at(p, nominal_plant().payload_kg, nominal_plant().branch) / p.valve().nominal_flow_gain(p.supply_pressure_pa)
    gains = {}
    for axis, (a4, _) in axis_plants(a, b, p.mast_spacing_m).items():
        w, zeta = (float(v) for v in hydraulic_mode(a4))
        tau_a = 2.0 * (DESIGN_DAMPING - zeta) / (w * float(ratio))
        gains[axis] = AxisGains(PAPER_VELOCITY_GAIN_1_S, PAPER_LAG_POLE_RAD_S, max(tau_a, 0.0))
    return CartesianGains(**gains)


def with_unit_feedforward(gains: CartesianGains, p: SMSPParams) -> CartesianGains:
    """Add textbook feedforward to feedback gains: exact flow inversion (k_v = 1), the
    commanded acceleration through the acceleration feedback, and k_a = 2 zeta_h / w_h + tau_valve
    on the nominal plant (with the valve inversion), which cancels the first-order tracking
    error there."""
    a, b = linearization_function(True)(p.to_list(), nominal_plant().payload_kg, p.mid_position_m, nominal_plant().branch)
    out = {}
    for axis, (a4, _) in axis_plants(a, b, p.mast_spacing_m).items():
        w, zeta = (float(v) for v in hydraulic_mode(a4))
        k_a = 2.0 * zeta / w + p.valve().time_constant_s
        out[axis] = replace(getattr(gains, axis), ff_velocity=1.0, ff_accel_s=k_a, accel_error_feedback=1.0)
    return CartesianGains(**out)


