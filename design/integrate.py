"""The one fixed-step integrator every system uses: CasADi's own classical Runge-Kutta.

Every time-domain model in hyde is sampled: a controller, a buffer or a test signal changes
between steps, and the plant's ODE is integrated over each step with those inputs held.  That
step is :func:`held_input_step`, CasADi's ``"rk"`` integrator plugin (classical RK4, fixed
step, the input held over the interval) as a plain Function (``simplify``), so that it can be
``mapaccum``-ed over a record or embedded in an NLP like any expression.  The discrete matrices
of a linear ODE come from the same step (:func:`linear_step_matrices`).

Why fixed-step: the models carry sampled controllers and exact command delays, which a
variable-step integrator cannot hold without interpolation, and a fixed step is a plain
expression graph that ``mapaccum`` and an NLP's exact derivatives go through.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca


def held_input_step(name: str, x, u, p, xdot, monitored=None, *, dt_s: float, substeps: int = 1,
                    t=None) -> ca.Function:
    """One step of dx/dt = xdot(x, u, p) over ``dt_s`` by classical RK4, the input ``u`` held.

    Parameters
    ----------
    name : the Function's name
    x, u, p : column symbols: state, input held over the step, parameters (``u`` or ``p`` may
        be empty, ``ca.SX.sym("u", 0)``).  SX inlines the RK4 stages into one SX Function (as
        fast as a hand-written step); MX keeps the ODE's matrix operations as they are
    xdot : expression of x, u, p (and ``t``)
    monitored : optional expression of x, u, p: signals sampled at the step's start (the
        state before the step), as the first RK4 stage sees them
    dt_s : the step [s]
    substeps : RK4 steps within ``dt_s`` (CasADi's ``number_of_finite_elements``)
    t : optional scalar symbol, the time since the step's start, if ``xdot`` depends on it (see
        :func:`step_samples_interpolant`)

    Returns the Function (x, u, p) -> (x_next, monitored); monitored is empty without
    ``monitored``.
    """
    dae = {"x": x, "u": u, "p": p, "ode": xdot}
    if t is not None:
        dae["t"] = t
    rk = ca.integrator(f"{name}_rk", "rk", dae, 0.0, float(dt_s),
                       {"number_of_finite_elements": int(substeps), "simplify": True})
    x_next = rk(x0=x, u=u, p=p)["xf"]  # with SX arguments the MX integrator is inlined (expanded)
    mon = type(x)(0, 1) if monitored is None else monitored
    return ca.Function(name, [x, u, p], [x_next, mon], ["x", "u", "p"], ["x_next", "monitored"])


def step_samples_interpolant(start, middle, end, t, dt_s: float):
    """The quadratic in ``t`` (time since the step's start) through samples of a signal at the
    step's start, middle and end.

    RK4 evaluates its ODE at exactly these three times (0, dt/2, dt/2, dt), where the Lagrange
    weights are exactly 1 and 0: with one sub-step the integrator sees the samples themselves,
    i.e. the classical RK4 of a time-varying input known at those instants.
    """
    s = t / dt_s
    return (2.0 * s - 1.0) * (s - 1.0) * start + 4.0 * s * (1.0 - s) * middle + s * (2.0 * s - 1.0) * end


def linear_step_matrices(a, b, dt_s: float, substeps: int = 1):
    """(A_d, B_d) of x_{k+1} = A_d x_k + B_d u_k: RK4 of dx/dt = a x + b u over ``dt_s`` with
    ``substeps`` steps, u held (the samples of a fixed-step RK4 at dt_s / substeps).

    The same integrator (:func:`held_input_step`) carries the identity and the unit inputs,
    [Phi, Gamma]' = a [Phi, Gamma] + [0, b] from [I, 0]: RK4 is linear in the state, so these are
    its matrices to round-off.  ``a`` and ``b`` may be numbers (DM, numpy) or CasADi symbols (MX,
    SX) and keep their structural zeros; the products stay matrix products (MX), whose
    derivatives inside an NLP cost a few adjoint sweeps.
    """
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    a, b = _casadi(a), _casadi(b)
    fn = _linear_step_function(a.sparsity().serialize(), b.sparsity().serialize(), float(dt_s), int(substeps))
    return fn(a, b)


def _casadi(m):
    return m if isinstance(m, (ca.MX, ca.SX, ca.DM)) else ca.DM(m)


@lru_cache(maxsize=None)
def _linear_step_function(a_sparsity: str, b_sparsity: str, dt_s: float, substeps: int) -> ca.Function:
    sa, sb = ca.Sparsity.deserialize(a_sparsity), ca.Sparsity.deserialize(b_sparsity)
    n, m = sa.size1(), sb.size2()
    p = ca.MX.sym("ab", sa.nnz() + sb.nnz())  # the integrator's parameters: the nonzeros of a, b
    a, b = ca.MX(sa, p[:sa.nnz()]), ca.MX(sb, p[sa.nnz():])
    phi = ca.MX.sym("phi_gamma", n * (n + m))
    ode = ca.vec(ca.mtimes(a, ca.reshape(phi, n, n + m)) + ca.horzcat(ca.MX(n, n), b))
    step = held_input_step("linear_step", phi, ca.MX.sym("u", 0), p, ode, dt_s=dt_s, substeps=substeps)
    a_in, b_in = ca.MX.sym("a", sa), ca.MX.sym("b", sb)
    start = ca.vec(ca.horzcat(ca.DM.eye(n), ca.DM(n, m)))
    phi_d = ca.reshape(step(start, ca.MX(0, 1), ca.vertcat(a_in.nz[:], b_in.nz[:]))[0], n, n + m)
    return ca.Function("linear_step_matrices", [a_in, b_in], [phi_d[:, :n], phi_d[:, n:]], ["a", "b"], ["A_d", "B_d"])
