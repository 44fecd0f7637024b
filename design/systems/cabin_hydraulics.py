"""Valve, oil column and seal friction of one cabin cylinder (seeds/003, secs. 3.2-4.1).

The rig's Sauer-Danfoss valves take a flow command on a CAN bus and compensate the pressure
themselves (sec. 3.2.1), so the thesis models each as a flow source identified per direction
(eqs. 9-13): delivered flow = k / (tau s + 1) x command, after a command delay of 80 +- 10 ms
(sec. 3.2.3), and piston velocity = flow / A(sign Q) (eq. 8).  hyde adds what the thesis
measured but did not put in its model, each as a parameter of ``CabinParams``:

* the 90 L/min spool rating as a command limit (sec. 4.1.2; fig. 15 block 4 "actuator limit");
* the poor accuracy below about 2.5 L/min (sec. 4.1.2, fig. 20) as a dead band followed by a
  gain ramp that reaches the identified gain at the threshold (:func:`low_flow_map`);
* the leakage that lifts each closed cylinder by about 15 mm in 55 s (sec. 5);
* the oil column: the fed chamber's compressibility (eqs. 1-2 with constant bulk modulus) and
  the meter-out orifice linearised as a damper, so the piston follows the flow-source velocity
  through a stiff, damped spring instead of exactly (eq. 8 is its rigid limit);
* seal friction by the Stribeck curve of eq. 31, per direction.

Every function takes the parameter object ``p`` (a :class:`design.systems.cabin.CabinParams`)
and works on floats and CasADi symbols alike; ``extend`` is the extend-direction weight (1
extend, 0 retract, or a smooth step in between).
"""
from __future__ import annotations

import math

import casadi as ca

from design.components import cylinder
from design.smooth import _exact, dead_zone, saturation, step


def directional(extend, extend_value, retract_value):
    """The extend-direction value when ``extend`` is 1, the retract one when it is 0."""
    return extend * extend_value + (1.0 - extend) * retract_value


# --- valve ---------------------------------------------------------------------------------
def saturate_command(p, command_m3_s, width_m3_s=0.0):
    """Flow command limited to +-rated flow (90 L/min, sec. 4.1.2) [m^3/s]."""
    return saturation(command_m3_s, p.valve_rated_flow_m3_s, width_m3_s)


def low_flow_map(p, command_m3_s, width_m3_s=0.0):
    """Flow the valve acts on for a command [m^3/s]: the low-flow inaccuracy of sec. 4.1.2.

    Nothing below the dead band q_d, then a ramp of slope G = q_t / (q_t - q_d) that meets the
    identity at the threshold q_t (2.5 L/min in the thesis), the identity above it:
    g(q) = G dz(q; q_d) - (G - 1) dz(q; q_t), continuous and odd.  With q_d = 0 it is exactly q.
    """
    q_d, q_t = p.low_flow_deadband_m3_s, p.low_flow_threshold_m3_s
    gain = q_t / (q_t - q_d)
    return gain * dead_zone(command_m3_s, q_d, width_m3_s) - (gain - 1.0) * dead_zone(command_m3_s, q_t, width_m3_s)


def valve_flow_rate(p, flow_m3_s, command_m3_s, extend):
    """d/dt of the delivered flow: the first-order lag k / (tau s + 1) of eqs. 10-11 [m^3/s^2].

    ``command_m3_s`` is the delayed, limited, low-flow-mapped command; ``extend`` picks the
    direction's gain and time constant (the command's sign, as the valve's spool moves).
    """
    gain = directional(extend, p.valve_extend_gain, p.valve_retract_gain)
    tau = directional(extend, p.valve_extend_time_constant_s, p.valve_retract_time_constant_s)
    return (gain * command_m3_s - flow_m3_s) / tau


def pade_realization(delay_s, order):
    """(A, B, C, D) of the [order/order] Pade approximant of exp(-s delay) (CasADi matrices).

    Written in the normalised variable s * delay (controllable canonical form of
    sum_k (-1)^k c_k x^k / sum_k c_k x^k, c_k = (2n - k)! n! / ((2n)! k! (n - k)!)) and then
    scaled by 1/delay, so that every entry is of order 1/delay whatever the order; works with
    a symbolic delay.  ``order`` must be an integer >= 1.
    """
    if not isinstance(order, int) or order < 1:
        raise ValueError(f"pade order must be an integer >= 1, got {order!r}")
    n = order
    c = [math.factorial(2 * n - k) * math.factorial(n) / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
         for k in range(n + 1)]
    alpha = [c[k] / c[n] for k in range(n)]
    sign_n = (-1.0) ** n
    a0 = ca.DM.zeros(n, n)
    for k in range(n - 1):
        a0[k, k + 1] = 1.0
    for k in range(n):
        a0[n - 1, k] = -alpha[k]
    b0 = ca.DM.zeros(n, 1)
    b0[n - 1] = 1.0
    c0 = ca.DM([[((-1.0) ** k - sign_n) * alpha[k] for k in range(n)]])
    return a0 / delay_s, b0 / delay_s, c0, ca.DM(sign_n)


# --- cylinder: eq. 8 with the oil column ---------------------------------------------------
def piston_area_m2(p):
    """Piston-side area A_a [m^2]."""
    return cylinder.piston_area_m2(p.bore_m)


def annulus_area_m2(p):
    """Rod-side area A_b [m^2]."""
    return cylinder.annulus_area_m2(p.bore_m, p.rod_m)


def fed_area_m2(p, extend):
    """A(sign Q) of eq. 8: A_a when the flow enters the piston side (extend), A_b otherwise."""
    return directional(extend, piston_area_m2(p), annulus_area_m2(p))


def source_velocity(p, flow_m3_s, extend):
    """Piston velocity the delivered flow asks for, eq. 8, plus the leakage drift [m/s]."""
    return flow_m3_s / fed_area_m2(p, extend) + p.leakage_drift_m_s


def oil_stiffness_n_m(p, position_m, extend):
    """beta A^2 / V of the fed chamber at a cylinder position from mid-stroke [N/m].

    V = line volume + A x (stroke/2 + z) on the piston side, A_b x (stroke/2 - z) on the rod
    side: eqs. 1-2 with a constant bulk modulus, the drained chamber at tank pressure.
    """
    half, beta, line = p.stroke_m / 2.0, p.bulk_modulus_pa, p.line_volume_m3
    # Each area is built where it is used: one shared node would sum its two derivative paths in
    # another order, and that round-off moves the cabin co-design's optimum (by 1 % in Ps).
    k_a = cylinder.oil_stiffness_n_m(beta, piston_area_m2(p),
                                     cylinder.chamber_volume_m3(line, piston_area_m2(p), half + position_m))
    k_b = cylinder.oil_stiffness_n_m(beta, annulus_area_m2(p),
                                     cylinder.chamber_volume_m3(line, annulus_area_m2(p), half - position_m))
    return directional(extend, k_a, k_b)


def meter_out_damping_ns_m(p, extend):
    """A_out^2 / K_out: the drained chamber's meter-out orifice seen at the piston [N s/m].

    With the drained chamber quasi-static, its pressure rises by (A_out v - Q_out) / K_out when
    the piston runs ahead of the flow it is given, a force A_out^2 / K_out (v - v_source)
    against it: a damper in parallel with the oil spring.
    """
    a_out = directional(extend, annulus_area_m2(p), piston_area_m2(p))
    return a_out**2 / p.meter_out_conductance_m3_s_pa


def smooth_sign(x, width=0.0):
    """sign(x) (0 at 0), smoothed over ``width`` (tanh) or exact for width 0."""
    if _exact(width):
        return ca.sign(x)
    return 2.0 * step(x, width) - 1.0


def stribeck_friction_n(p, velocity_m_s, width_m_s=0.0, extend=None):
    """Seal friction of eq. 31: sigma v + sign(v) (F_c0 + F_s0 exp(-|v| / c_s)) [N].

    Reading of the garbled eq. 31: the exponent is -|v| / c_s (not squared).  The four
    parameters differ per direction (sec. 4.1.3: "the friction forces differ in each
    direction", F_s0 extend about twice F_s0 retract); ``extend`` overrides the direction
    (the velocity's sign otherwise).  ``width_m_s`` smooths sign and |v|; 0 is exact.
    """
    if extend is None:
        extend = step(velocity_m_s, width_m_s)
    sgn = smooth_sign(velocity_m_s, width_m_s)
    speed = velocity_m_s * sgn
    sigma = directional(extend, p.friction_extend_viscous_ns_m, p.friction_retract_viscous_ns_m)
    f_c = directional(extend, p.friction_extend_coulomb_n, p.friction_retract_coulomb_n)
    f_s = directional(extend, p.friction_extend_static_n, p.friction_retract_static_n)
    c_s = directional(extend, p.friction_extend_stribeck_m_s, p.friction_retract_stribeck_m_s)
    return sigma * velocity_m_s + sgn * (f_c + f_s * ca.exp(-speed / c_s))
