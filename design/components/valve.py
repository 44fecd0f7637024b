"""Critical-centre servo valve in the three-way, gravity-assisted circuit of the SMSP.

One land meters supply to cylinder (spool x_v > 0, the up stroke); the other meters
cylinder to tank (x_v < 0, the down stroke, which takes no supply flow).  Both follow the
orifice law of seeds/000 eq. 13, written with the valve's rating instead of C_d b:
``Q = Q_rated * x_v * sqrt(dp / dp_rated)`` with x_v the normalised spool (-1..1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from design.components.fluid import hydraulic_power_w
from design.smooth import positive_part, signed_sqrt, step

UP = "up"
DOWN = "down"


def orifice_drop_pa(flow_m3_s, opening, rated_flow_m3_s, rated_drop_pa):
    """Drop [Pa] a land rated ``rated_flow_m3_s`` at ``rated_drop_pa`` needs to pass ``flow_m3_s``
    at ``opening`` (0..1): the orifice law Q = Q_rated x_v sqrt(dp / dp_rated) solved for dp."""
    return rated_drop_pa * (flow_m3_s / (opening * rated_flow_m3_s)) ** 2


def orifice_rated_flow_m3_s(flow_m3_s, opening, drop_pa, rated_drop_pa):
    """Rating [m^3/s at ``rated_drop_pa``] of the land that passes ``flow_m3_s`` at ``opening`` with
    ``drop_pa`` across it: the orifice law solved for Q_rated; numbers."""
    return flow_m3_s / opening * math.sqrt(rated_drop_pa / drop_pa)


def land_leakage_m3_s(leakage_m3_s_pa, drop_pa):
    """Laminar leakage C_l dp past a land at centre [m^3/s]."""
    return leakage_m3_s_pa * drop_pa


def supply_leakage_m3_s(leakage_m3_s_pa, supply_pa, downstream_pa_sum, lands):
    """Leakage from the supply past ``lands`` supply lands at centre, C_l (lands Ps - sum p_i) [m^3/s].

    ``downstream_pa_sum`` is the sum of the pressures behind those lands (the cylinder
    pressures); with two three-way valves this is C_l (2 Ps - p_1 - p_2).  Floats, numpy
    arrays and CasADi symbols alike.
    """
    return land_leakage_m3_s(leakage_m3_s_pa, lands * supply_pa - downstream_pa_sum)


@dataclass(frozen=True)
class ThreeWayServoValve:
    """Parameters
    ----------
    rated_flow_m3_s : flow of one land at full spool and the rated drop [m^3/s]
    rated_drop_pa : pressure drop across one land at which the rating holds [Pa]; servo
        valves are rated at 70 bar total, 35 bar per land (REFERENCE.md).
    time_constant_s : first-order spool time constant [s]
    leakage_m3_s_pa : laminar leakage past each land at centre [m^3/(s Pa)]; a real critical-
        centre valve leaks a little across both lands, which gives the flow-pressure
        coefficient K_c = 2 C_l that damps the actuator at rest.
    """

    rated_flow_m3_s: float
    rated_drop_pa: float = 3.5e6
    time_constant_s: float = 1.0 / (2.0 * 3.141592653589793 * 30.0)
    leakage_m3_s_pa: float = 0.0

    def land_flow(self, opening, drop_pa, laminar_width):
        """Orifice law of one land: flow [m^3/s] for an opening 0..1 and a drop [Pa]."""
        return self.rated_flow_m3_s * opening * signed_sqrt(drop_pa / self.rated_drop_pa, laminar_width)

    def flows(self, spool, supply_pa, cylinder_pa, *, spool_width=0.0, laminar_width=0.0, branch=None):
        """Supply-to-cylinder and cylinder-to-tank flows [m^3/s] for a spool position.

        ``branch`` (1 = supply land, 0 = tank land) replaces the spool-sign switch; the
        linearisation uses it to take the one-sided flow gains of each stroke direction.
        Returns ``(q_from_supply, q_to_tank)``; the cylinder receives their difference.
        """
        up = step(spool, spool_width) if branch is None else branch
        q_supply = up * self.land_flow(spool, supply_pa - cylinder_pa, laminar_width)
        q_tank = -(1.0 - up) * self.land_flow(spool, cylinder_pa, laminar_width)
        leak_in, leak_out = self.leakage_flows(supply_pa, cylinder_pa)
        return q_supply + leak_in, q_tank + leak_out

    def leakage_flows(self, supply_pa, cylinder_pa):
        """Land leakage at centre: supply to cylinder and cylinder to tank [m^3/s]."""
        return (land_leakage_m3_s(self.leakage_m3_s_pa, supply_pa - cylinder_pa),
                land_leakage_m3_s(self.leakage_m3_s_pa, cylinder_pa))

    def supply_draw_m3_s(self, flow_to_cylinder_m3_s, supply_pa, cylinder_pa, width=0.0):
        """What the valve draws from the supply [m^3/s] while it passes ``flow_to_cylinder_m3_s``
        (A v, signed: up is positive) into its cylinder, quasi-statically.

        The cylinder's continuity without compressibility, q_supply - q_tank = A v, with the
        land leakages of :meth:`leakage_flows`: when A v + leak_out > leak_in the supply land
        meters, and the supply gives A v + leak_out (the leak to tank is made up through the
        metering land); otherwise the tank land meters and the supply gives its leak only:
        max(A v + C_l p, C_l (Ps - p)).  ``width`` smooths the max (``design.smooth``) [m^3/s].
        """
        leak_in, leak_out = self.leakage_flows(supply_pa, cylinder_pa)
        return leak_in + positive_part(flow_to_cylinder_m3_s + leak_out - leak_in, width)

    def flow_gain(self, direction, supply_pa, cylinder_pa, laminar_width=0.0):
        """K_q = dQ/dx_v [m^3/s per unit spool] on one side of centre (eq. 16).

        It is the flow through the metering land at full opening.
        """
        if direction == UP:
            return self.land_flow(1.0, supply_pa - cylinder_pa, laminar_width)
        if direction == DOWN:
            return self.land_flow(1.0, cylinder_pa, laminar_width)
        raise ValueError(f"direction = {direction!r} is not allowed; choose one of: up, down")

    def nominal_flow_gain(self, supply_pa):
        """Flow gain at the balanced bias P = Ps/2, where both sides agree (eqs. 15-17)."""
        return self.flow_gain(UP, supply_pa, supply_pa / 2.0)

    def drop_needed(self, flow_m3_s, opening):
        """Pressure drop [Pa] one land needs to pass ``flow_m3_s`` at ``opening`` (0..1).

        The algebraic inverse of :meth:`land_flow`; the duty constraints use it.
        """
        return orifice_drop_pa(flow_m3_s, opening, self.rated_flow_m3_s, self.rated_drop_pa)


def peak_hydraulic_power_w(flow_m3_s, pressure_pa):
    """Hydraulic power p Q [W] at a valve's peak flow (:func:`design.components.fluid.hydraulic_power_w`)."""
    return hydraulic_power_w(flow_m3_s, pressure_pa)

