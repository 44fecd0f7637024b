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

from functools import cache

import casadi as ca

from design.control import cabin_controllers as ctl
from design.linear import cabs2, char_poly_and_adjugate, siso_coefficients, tf_at_jw
from design.systems import cabin
from design.systems import cabin_hydraulics as hyd
from design.systems.cabin import FLOW, FORCE, LINEAR, N_PARAMS, N_STATES, CabinParams

MEAN = "mean"
ROLL_PATTERN = (1.0, 1.0, -1.0, -1.0)


def compensator_size(kind: str, pade_order: int) -> int:
    """Continuous states of a delay compensator: 3 prediction filters (one per lower-frame
    rate) for "feedforward", 4 model flows and 4 x n model-delay Pade states for "smith"."""
    ctl.check_compensator_kind(kind)
    return {ctl.NO_COMPENSATOR: 0, ctl.FEEDFORWARD: 3, ctl.SMITH: 4 + 4 * pade_order}[kind]


def closed_loop_size(pade_order: int, kind: str = ctl.NO_COMPENSATOR) -> int:
    """States of the closed loop: plant, 4 x Pade, 4 integrals, lower-frame pose, compensator."""
    return N_STATES + 4 * pade_order + 4 + 3 + compensator_size(kind, pade_order)


def closed_loop(p: CabinParams, gains: ctl.RSTGains, x, lower_rates, pade_order: int, branch,
                comp: ctl.DelayCompensator = ctl.NONE, disturbance=None):
    """(d/dt x, flow commands) of the closed loop x = [plant, Pade (per cylinder, n each),
    integrals, lower pose, compensator], lower-frame rates (heave, roll, pitch) as input.

    The delay is the Pade approximant; ``disturbance`` (4, optional) is added to the commands
    at the plant's input, after the controller (the loop-breaking point of the sensitivity);
    the returned commands include it.  ``comp`` adds a delay compensator
    (:class:`design.control.cabin_controllers.DelayCompensator`): its states follow the lower
    pose (:func:`compensator_size`).
    """
    n = pade_order
    plant = x[:N_STATES]
    pade = x[N_STATES:N_STATES + 4 * n]
    integral = x[N_STATES + 4 * n:N_STATES + 4 * n + 4]
    lower_pose = x[N_STATES + 4 * n + 4:N_STATES + 4 * n + 7]
    extra = x[N_STATES + 4 * n + 7:]
    a_p, b_p, c_p, d_p = hyd.pade_realization(p.command_delay_s, n)
    d_comp = []
    rates = ca.vertcat(*[lower_rates[k] for k in range(3)])
    if comp.kind == ctl.FEEDFORWARD:
        predicted, d_filter = ctl.predicted_rates(comp, rates, extra[0:3])
        reference = ctl.reference_velocities(p, predicted)
        d_comp.append(d_filter)
    else:
        reference = ctl.reference_velocities(p, rates)
    sensed = cabin.cylinder_velocities(p, plant, ca.vertcat(ca.DM.zeros(4), lower_pose, rates))
    delayed, commands, d_pade, d_integral, d_model, d_model_pade = [], [], [], [], [], []
    if comp.kind == ctl.SMITH:
        a_m, b_m, c_m, d_m = hyd.pade_realization(comp.model_delay_s, n)
    for i in range(4):
        y_i = sensed[i]
        if comp.kind == ctl.SMITH:
            q_model, xm = extra[i], extra[4 + i * n:4 + (i + 1) * n]
            v_model = ctl.smith_model(p, q_model, 0.0, LINEAR.flow_m3_s, branch)[0]
            y_i = ctl.smith_measurement(y_i, v_model, ca.mtimes(c_m, xm) + d_m * v_model)
        u_i, du_i = ctl.velocity_control(gains, reference[i], y_i, integral[i], branch=branch)
        if comp.kind == ctl.SMITH:
            d_model.append(ctl.smith_model(p, q_model, u_i, LINEAR.flow_m3_s, branch)[1])
            d_model_pade.append(ca.mtimes(a_m, xm) + b_m * v_model)
        if disturbance is not None:
            u_i = u_i + disturbance[i]
        xi = pade[i * n:(i + 1) * n]
        d_pade.append(ca.mtimes(a_p, xi) + b_p * u_i)
        delayed.append(ca.mtimes(c_p, xi) + d_p * u_i)
        commands.append(u_i)
        d_integral.append(du_i)
    u = ca.vertcat(*delayed, lower_pose, rates)
    d_plant = cabin.dynamics(cabin.large_signal(p), plant, u, LINEAR, branch)
    rhs = ca.vertcat(d_plant, *d_pade, *d_integral, rates, *d_comp, *d_model, *d_model_pade)
    return rhs, ca.vertcat(*commands)


def closed_loop_rhs(p: CabinParams, gains: ctl.RSTGains, x, lower_rates, pade_order: int, branch,
                    comp: ctl.DelayCompensator = ctl.NONE):
    """d/dt of the closed-loop state (:func:`closed_loop`) for lower-frame rates as input."""
    return closed_loop(p, gains, x, lower_rates, pade_order, branch, comp)[0]


@cache
def closed_loop_linearization_function(pade_order: int = 3) -> ca.Function:
    """(params, gains, branch) -> (A, B): exact Jacobian of the closed loop at rest, B for
    the lower-frame rates (heave, roll, pitch); the thesis's controller (no compensator)."""
    full = loop_linearization_function(pade_order, ctl.NO_COMPENSATOR)
    pv, gv, branch = ca.MX.sym("params", N_PARAMS), ca.MX.sym("gains", ctl.N_GAINS), ca.MX.sym("branch")
    out = full(pv, gv, ca.DM(ctl.NONE.to_list()), branch)
    return ca.Function("cabin_closed_loop_linearization", [pv, gv, branch], [out[0], out[1]],
                       ["params", "gains", "branch"], ["A", "B"])


@cache
def loop_linearization_function(pade_order: int = 3, kind: str = ctl.NO_COMPENSATOR) -> ca.Function:
    """(params, gains, compensator, branch) -> (A, B, B_d, C_u, D_u) of the closed loop at rest.

    B for the lower-frame rates, B_d for a disturbance added to the four commands at the plant
    input, C_u and D_u the commands (after that disturbance) as u = C_u x + D_u w + d.
    """
    size = closed_loop_size(pade_order, kind)
    x, w, dist = ca.SX.sym("x", size), ca.SX.sym("lower_rates", 3), ca.SX.sym("disturbance", 4)
    pv, gv, cv = ca.SX.sym("params", N_PARAMS), ca.SX.sym("gains", ctl.N_GAINS), ca.SX.sym("compensator", ctl.N_COMPENSATOR)
    branch = ca.SX.sym("branch")
    p = CabinParams.from_vector(pv)
    rhs, u = closed_loop(p, ctl.RSTGains.from_vector(gv), x, w, pade_order, branch,
                         ctl.DelayCompensator.from_vector(kind, cv), dist)
    jac = ca.Function("closed_loop_jacobian", [x, w, dist, pv, gv, cv, branch],
                      [ca.jacobian(rhs, x), ca.jacobian(rhs, w), ca.jacobian(rhs, dist), ca.jacobian(u, x),
                       ca.jacobian(u, w)])
    x0 = ca.vertcat(cabin.rest_state(cabin.large_signal(p)), ca.DM.zeros(size - N_STATES))
    out = jac(x0, ca.DM.zeros(3), ca.DM.zeros(4), pv, gv, cv, branch)
    return ca.Function(f"cabin_loop_linearization_{kind}", [pv, gv, cv, branch], list(out),
                       ["params", "gains", "compensator", "branch"], ["A", "B", "B_d", "C_u", "D_u"])


def roll_projection(pade_order: int, kind: str = ctl.NO_COMPENSATOR):
    """(P_left, P_right) with x = P_right x_roll on the roll subspace and P_left P_right = I."""
    n = pade_order
    size = closed_loop_size(n, kind)
    groups = [[1], [4], list(range(FORCE.start, FORCE.stop)), list(range(FLOW.start, FLOW.stop))]
    groups += [[N_STATES + i * n + k for i in range(4)] for k in range(n)]
    groups += [[N_STATES + 4 * n + i for i in range(4)], [N_STATES + 4 * n + 4 + 1]]
    base = N_STATES + 4 * n + 7
    if kind == ctl.FEEDFORWARD:
        groups += [[base + 1]]  # the roll-rate filter
    elif kind == ctl.SMITH:
        groups += [[base + i for i in range(4)]]
        groups += [[base + 4 + i * n + k for i in range(4)] for k in range(n)]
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


def roll_state_scales(pade_order: int, kind: str = ctl.NO_COMPENSATOR):
    """Typical magnitudes of the roll states (rad, rad/s, N, m^3/s, ...), for balancing."""
    extra = {ctl.NO_COMPENSATOR: [], ctl.FEEDFORWARD: [0.3], ctl.SMITH: [1e-3] + [0.1] * pade_order}[kind]
    return [0.1, 0.3, 1e3, 1e-3] + [1e-3] * pade_order + [1e-4, 0.1] + extra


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


@cache
def _roll_damping_function(frequencies_hz: tuple, pade_order: int, branch) -> ca.Function:
    pv, gv = ca.MX.sym("params", N_PARAMS), ca.MX.sym("gains", ctl.N_GAINS)
    p, g = CabinParams.from_vector(pv), ctl.RSTGains.from_vector(gv)
    out = ca.vertcat(*[roll_damping_estimate(p, g, f, pade_order, branch) for f in frequencies_hz])
    return ca.Function("cabin_roll_damping", [pv, gv], [out], ["params", "gains"], ["damping"])


# --- everything an optimiser needs from one linearisation per branch ----------------------------
def _multi_coefficients(a, bs, cs, scale):
    """Denominator and the numerators c (sI - A)^-1 b of each (b, c) pair from one recursion."""
    d = ca.diag(ca.DM(scale))
    d_inv = ca.diag(1.0 / ca.DM(scale))
    a = ca.mtimes([d_inv, a, d])
    den, mats = char_poly_and_adjugate(a)
    nums = []
    for b, c in zip(bs, cs):
        b, c = ca.mtimes(d_inv, b), ca.mtimes(c, d)
        nums.append([ca.mtimes([c, m_k, b]) for m_k in mats])
    return nums, den


def roll_loop_responses(p: CabinParams, gains: ctl.RSTGains, comp: ctl.DelayCompensator, frequencies_hz,
                        sensitivity_hz, pade_order: int, branch):
    """One branch's roll-mode responses [(Re, Im) pairs], from one Jacobian and one recursion.

    ``transmissibility`` H = thetadot_upper / thetadot_lower and ``command`` U / thetadot_lower
    (the flow command of a cylinder per lower roll rate [m^3/s per rad/s]) and ``force`` (the oil
    spring's dynamic force per lower roll rate [N per rad/s]) at ``frequencies_hz``;
    ``sensitivity``, the input sensitivity 1 / (1 + L) of the cylinder loops broken at the
    plant input (roll pattern), at ``sensitivity_hz``.
    """
    kind = comp.kind
    a, b, b_d, c_u, d_u = loop_linearization_function(pade_order, kind)(
        ca.vertcat(*p.to_list()), ca.vertcat(*gains.to_list()), ca.vertcat(*comp.to_list()), branch)
    left, right = roll_projection(pade_order, kind)
    a_r = ca.mtimes([left, a, right])
    b_r = ca.mtimes(left, b[:, 1])
    pattern = ca.DM(ROLL_PATTERN)
    bd_r = ca.mtimes([left, b_d, pattern])
    size = a.shape[0]
    c_rate, c_force = ca.DM.zeros(1, size), ca.DM.zeros(1, size)
    c_rate[0, 4] = 1.0
    c_force[0, FORCE.start] = 1.0  # cylinder 1 carries +1 of the roll pattern
    cu_r = ca.mtimes([c_u[0, :], right])
    du_r = d_u[0, 1]
    cs = [ca.mtimes(c_rate, right), cu_r, ca.mtimes(c_force, right), cu_r]
    nums, den = _multi_coefficients(a_r, [b_r, b_r, b_r, bd_r], cs, roll_state_scales(pade_order, kind))
    out = {"transmissibility": [], "command": [], "force": [], "sensitivity": []}
    for f in frequencies_hz:
        omega = 2.0 * ca.pi * f
        out["transmissibility"].append(tf_at_jw(nums[0], den, omega))
        re, im = tf_at_jw(nums[1], den, omega)
        out["command"].append((re + du_r, im))
        out["force"].append(tf_at_jw(nums[2], den, omega))
    for f in sensitivity_hz:
        re, im = tf_at_jw(nums[3], den, 2.0 * ca.pi * f)
        out["sensitivity"].append((1.0 + re, im))
    return out


def roll_design_function(frequencies_hz, sensitivity_hz, pade_order: int = 3,
                         kind: str = ctl.NO_COMPENSATOR) -> ca.Function:
    """(params, gains, compensator) -> the roll responses an optimiser constrains (MX, exact
    derivatives):

    * ``damping`` at each of ``frequencies_hz``: 1 - |H|, H the mean of the two branches (as
      :func:`roll_damping_estimate`);
    * ``command_extend``, ``command_retract``: |U| per unit lower roll rate [m^3/s per rad/s];
    * ``force_extend``, ``force_retract``: |F| of the oil spring per unit lower roll rate [N s/rad];
    * ``relative``: |H - 1| = |relative roll rate / lower roll rate| [-] (mean branch);
    * ``asymmetry``: |H_extend - H_retract| [-], the difference of the two branches' relative
      roll rates per lower roll rate: what the direction switching rectifies into a drift of
      the cylinders (``design.systems.cabin_design`` bounds the offset it leaves against the integral action);
    * ``sensitivity_extend``, ``sensitivity_retract``: |S|^2 at each of ``sensitivity_hz``.
    """
    ctl.check_compensator_kind(kind)
    return _roll_design_function(tuple(float(f) for f in frequencies_hz), tuple(float(f) for f in sensitivity_hz),
                                 pade_order, kind)


@cache
def _roll_design_function(frequencies_hz: tuple, sensitivity_hz: tuple, pade_order: int, kind: str) -> ca.Function:
    pv, gv, cv = ca.MX.sym("params", N_PARAMS), ca.MX.sym("gains", ctl.N_GAINS), ca.MX.sym("compensator", ctl.N_COMPENSATOR)
    p, g, comp = CabinParams.from_vector(pv), ctl.RSTGains.from_vector(gv), ctl.DelayCompensator.from_vector(kind, cv)
    ext = roll_loop_responses(p, g, comp, frequencies_hz, sensitivity_hz, pade_order, 1.0)
    ret = roll_loop_responses(p, g, comp, frequencies_hz, sensitivity_hz, pade_order, 0.0)
    mean = [(0.5 * (e[0] + r[0]), 0.5 * (e[1] + r[1])) for e, r in zip(ext["transmissibility"], ret["transmissibility"])]
    damping = ca.vertcat(*[1.0 - cabs2(h) ** 0.5 for h in mean])
    relative = ca.vertcat(*[cabs2((h[0] - 1.0, h[1])) ** 0.5 for h in mean])
    asymmetry = ca.vertcat(*[cabs2((e[0] - r[0], e[1] - r[1])) ** 0.5
                             for e, r in zip(ext["transmissibility"], ret["transmissibility"])])

    def mags(pairs):
        return ca.vertcat(*[cabs2(z) ** 0.5 for z in pairs])

    outs = [damping, mags(ext["command"]), mags(ret["command"]), mags(ext["force"]), mags(ret["force"]), relative,
            ca.vertcat(*[cabs2(z) for z in ext["sensitivity"]]), ca.vertcat(*[cabs2(z) for z in ret["sensitivity"]]),
            asymmetry]
    names = ["damping", "command_extend", "command_retract", "force_extend", "force_retract", "relative",
             "sensitivity_extend", "sensitivity_retract", "asymmetry"]
    return ca.Function(f"cabin_roll_design_{kind}", [pv, gv, cv], outs, ["params", "gains", "compensator"], names)


# --- what the linearisation cannot see: the friction reversal -----------------------------------
def roll_oil_column_rad_s(p: CabinParams):
    """Natural frequency of the roll mode on the oil columns at mid-stroke [rad/s]: two
    cylinders fed on the piston side, two on the rod side (the roll pattern), each the spring
    beta A^2 / V of :func:`design.systems.cabin_hydraulics.oil_stiffness_n_m`, lever w/2."""
    k = hyd.oil_stiffness_n_m(p, 0.0, 1.0) + hyd.oil_stiffness_n_m(p, 0.0, 0.0)
    return (2.0 * (p.frame_width_m / 2.0) ** 2 * k / p.mass_matrix()[1]) ** 0.5


def friction_ringing_loss(p: CabinParams, lower_rate_amplitude_rad_s):
    """Damping lost to the seal friction's reversal, an upper-bound estimate [-].

    At each reversal the Stribeck force (eq. 31) of every cylinder jumps by about
    F_c0 + F_s0 of one direction plus the other's, a roll moment step
    dM = 4 (w/2) (sum of the four breakaway forces) / 2 on the upper frame; on the oil-column
    spring it rings with a roll-rate amplitude dM / (J w_n) (undamped, so an upper bound),
    which adds 2 dM / (J w_n) to the peak-to-peak of the upper roll rate against the lower
    one's 2 R.  The linearisation at rest has only the viscous term (the sign has no slope
    there), so this is subtracted from its damping.  Against the simulation (a 50 mm bore,
    w_n = 9 Hz): 7.1 points estimated, 6.1 lost at 0.5 Hz; 1-5 points too many at 1-2 Hz,
    where the reversal falls away from the roll rate's peak.
    """
    breakaway = (p.friction_extend_coulomb_n + p.friction_extend_static_n + p.friction_retract_coulomb_n
                 + p.friction_retract_static_n)
    moment = 4.0 * (p.frame_width_m / 2.0) * breakaway / 2.0
    return moment / (p.mass_matrix()[1] * roll_oil_column_rad_s(p) * lower_rate_amplitude_rad_s)
