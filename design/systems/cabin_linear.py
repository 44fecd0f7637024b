"""Linear, CasADi-friendly estimate of the cabin's roll damping at a frequency (seeds/003).

The closed loop of the thesis (rig, command delay, per-cylinder RST velocity loops fed by the
inverted lower-frame rates, secs. 3.3 and 4.2) is linearised at rest by exact Jacobians of
the one model (:func:`design.systems.cabin.dynamics` and
:func:`design.control.cabin_controllers.velocity_control`), with the delay replaced by a Pade
approximant of a chosen order.  The roll-rate transmissibility

    H(j w) = thetadot_upper / thetadot_lower = 1 - T_track(j w)

(T_track: relative roll rate over the inverted lower roll rate) gives the damping of a sine,
D(w) = 1 - |H(j w)|, the linear counterpart of the thesis's peak-to-peak measure.

Direction.  Valves, chambers, seals and controller gains switch with the sign of the motion
(eqs. 10-13, sec. 3.3); every cylinder spends half of each period in each direction.  The
linearisation takes all of them in one direction (``branch`` 1 extend, 0 retract); the
estimate for a sine (``branch=MEAN``) averages the two complex responses, a first-harmonic
reading of the switching (tests/design/test_cabin.py checks it against the simulation).

Roll block.  With four identical cylinders and the centre of gravity over the frame centre,
the rest linearisation splits exactly into heave, roll, pitch and warp parts (the corner
patterns [1 1 1 1], [1 1 -1 -1], [-1 1 1 -1], [1 -1 1 -1] are orthogonal).  The roll part has
6 + n states (roll angle and rate, roll patterns of oil force, flow, the n Pade states and the
integral, and the lower frame's roll), small enough for the Leverrier coefficients of
design/linear.py and cheap for Ipopt.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from design.control import cabin_controllers as ctl
from design.linear import cabs2, siso_coefficients, tf_at_jw
from design.systems import cabin
from design.systems import cabin_hydraulics as hyd
from design.systems.cabin import FLOW, FORCE, LINEAR, N_PARAMS, N_STATES, CabinParams

MEAN = "mean"
ROLL_PATTERN = (1.0, 1.0, -1.0, -1.0)


def closed_loop_size(pade_order: int) -> int:
    """States of the closed loop: plant, 4 x Pade, 4 integrals, lower-frame pose."""
    return N_STATES + 4 * pade_order + 4 + 3


def closed_loop_rhs(p: CabinParams, gains: ctl.RSTGains, x, lower_rates, pade_order: int, branch):
    """d/dt of the closed-loop state x = [plant, Pade (per cylinder, n each), integrals, lower pose]
    for lower-frame rates (heave, roll, pitch) as input; the delay is the Pade approximant."""
    n = pade_order
    plant = x[:N_STATES]
    pade = x[N_STATES:N_STATES + 4 * n]
    integral = x[N_STATES + 4 * n:N_STATES + 4 * n + 4]
    lower_pose = x[N_STATES + 4 * n + 4:]
    a_p, b_p, c_p, d_p = hyd.pade_realization(p.command_delay_s, n)
    reference = ctl.reference_velocities(p, lower_rates)
    sensed = cabin.cylinder_velocities(p, plant, ca.vertcat(ca.DM.zeros(4), lower_pose, lower_rates))
    delayed, d_pade, d_integral = [], [], []
    for i in range(4):
        u_i, du_i = ctl.velocity_control(gains, reference[i], sensed[i], integral[i], branch=branch)
        xi = pade[i * n:(i + 1) * n]
        d_pade.append(ca.mtimes(a_p, xi) + b_p * u_i)
        delayed.append(ca.mtimes(c_p, xi) + d_p * u_i)
        d_integral.append(du_i)
    u = ca.vertcat(*delayed, lower_pose, lower_rates)
    d_plant = cabin.dynamics(cabin.large_signal(p), plant, u, LINEAR, branch)
    return ca.vertcat(d_plant, *d_pade, *d_integral, lower_rates)


@lru_cache(maxsize=None)
def closed_loop_linearization_function(pade_order: int = 3) -> ca.Function:
    """(params, gains, branch) -> (A, B): exact Jacobian of the closed loop at rest, B for
    the lower-frame rates (heave, roll, pitch)."""
    size = closed_loop_size(pade_order)
    x, w = ca.SX.sym("x", size), ca.SX.sym("lower_rates", 3)
    pv, gv, branch = ca.SX.sym("params", N_PARAMS), ca.SX.sym("gains", ctl.N_GAINS), ca.SX.sym("branch")
    p = CabinParams.from_vector(pv)
    rhs = closed_loop_rhs(p, ctl.RSTGains.from_vector(gv), x, w, pade_order, branch)
    jac = ca.Function("closed_loop_jacobian", [x, w, pv, gv, branch], [ca.jacobian(rhs, x), ca.jacobian(rhs, w)])
    x0 = ca.vertcat(cabin.rest_state(cabin.large_signal(p)), ca.DM.zeros(size - N_STATES))
    a, b = jac(x0, ca.DM.zeros(3), pv, gv, branch)
    return ca.Function("cabin_closed_loop_linearization", [pv, gv, branch], [a, b],
                       ["params", "gains", "branch"], ["A", "B"])


def roll_projection(pade_order: int):
    """(P_left, P_right) with x = P_right x_roll on the roll subspace and P_left P_right = I."""
    n = pade_order
    size = closed_loop_size(n)
    groups = [[1], [4], list(range(FORCE.start, FORCE.stop)), list(range(FLOW.start, FLOW.stop))]
    groups += [[N_STATES + i * n + k for i in range(4)] for k in range(n)]
    groups += [[N_STATES + 4 * n + i for i in range(4)], [N_STATES + 4 * n + 4 + 1]]
    right, left = ca.DM.zeros(size, len(groups)), ca.DM.zeros(len(groups), size)
    for col, idx in enumerate(groups):
        pattern = [1.0] if len(idx) == 1 else ROLL_PATTERN
        for i, s in zip(idx, pattern):
            right[i, col] = s
            left[col, i] = s / len(idx)
    return left, right


def roll_block(a, b, pade_order: int):
    """(A_r, b_r, c_r) of the roll part: input the lower roll rate, output the upper roll rate."""
    left, right = roll_projection(pade_order)
    c = ca.DM.zeros(1, a.shape[0])
    c[0, 4] = 1.0
    return ca.mtimes([left, a, right]), ca.mtimes(left, b[:, 1]), ca.mtimes(c, right)


def roll_state_scales(pade_order: int):
    """Typical magnitudes of the roll states (rad, rad/s, N, m^3/s, ...), for balancing."""
    return [0.1, 0.3, 1e3, 1e-3] + [1e-3] * pade_order + [1e-4, 0.1]


def _branch_response(p, gains, omega, pade_order, branch):
    a, b = closed_loop_linearization_function(pade_order)(ca.vertcat(*p.to_list()), ca.vertcat(*gains.to_list()), branch)
    a_r, b_r, c_r = roll_block(a, b, pade_order)
    num, den = siso_coefficients(a_r, b_r, c_r, scale=roll_state_scales(pade_order))
    return tf_at_jw(num, den, omega)


def roll_transmissibility(p: CabinParams, gains: ctl.RSTGains, frequency_hz, pade_order=3, branch=MEAN):
    """(Re, Im) of H(j w) = thetadot_upper / thetadot_lower at ``frequency_hz`` [Hz].

    Works on numbers and on CasADi symbols (``CabinParams.from_vector(sym)``,
    ``RSTGains.from_vector(sym)``).  ``branch``: 1 extend, 0 retract, or MEAN of the two.
    """
    omega = 2.0 * ca.pi * frequency_hz
    if isinstance(branch, str):
        if branch != MEAN:
            raise ValueError(f"branch must be 0, 1 or {MEAN!r}, got {branch!r}")
        h_e = _branch_response(p, gains, omega, pade_order, 1.0)
        h_r = _branch_response(p, gains, omega, pade_order, 0.0)
        return (0.5 * (h_e[0] + h_r[0]), 0.5 * (h_e[1] + h_r[1]))
    return _branch_response(p, gains, omega, pade_order, branch)


def roll_damping_estimate(p: CabinParams, gains: ctl.RSTGains, frequency_hz, pade_order=3, branch=MEAN):
    """Linear damping of a roll sine, 1 - |1 - T_track(j w)| [-] (float or CasADi expression)."""
    out = 1.0 - cabs2(roll_transmissibility(p, gains, frequency_hz, pade_order, branch)) ** 0.5
    return float(out) if isinstance(out, ca.DM) else out


def roll_damping_function(frequencies_hz, pade_order: int = 3, branch=MEAN) -> ca.Function:
    """(params, gains) -> damping [-] at each of ``frequencies_hz`` [Hz]: for an optimiser's
    constraints (MX, exact derivatives with respect to every parameter and gain)."""
    return _roll_damping_function(tuple(float(f) for f in frequencies_hz), pade_order, branch)


@lru_cache(maxsize=None)
def _roll_damping_function(frequencies_hz: tuple, pade_order: int, branch) -> ca.Function:
    pv, gv = ca.MX.sym("params", N_PARAMS), ca.MX.sym("gains", ctl.N_GAINS)
    p, g = CabinParams.from_vector(pv), ctl.RSTGains.from_vector(gv)
    out = ca.vertcat(*[roll_damping_estimate(p, g, f, pade_order, branch) for f in frequencies_hz])
    return ca.Function("cabin_roll_damping", [pv, gv], [out], ["params", "gains"], ["damping"])
