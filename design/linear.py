"""Linear-systems arithmetic that works on floats, numpy arrays and CasADi symbols alike.

Frequency responses are evaluated from transfer-function coefficients, obtained once per
plant with the Faddeev-LeVerrier recursion; evaluating a polynomial at j*omega is then a
handful of operations, which keeps margin and tracking constraints cheap for Ipopt.
Complex numbers are carried as (real, imaginary) pairs so that every step stays a plain
CasADi expression with exact derivatives.
"""
from __future__ import annotations

import casadi as ca


def rest_linearization(name: str, params_class, n_states: int, model) -> ca.Function:
    """params -> (A, B, C, D): exact Jacobians of a one-input model at rest (z = 0, u = 0).

    ``model(p, z, u)`` returns (dz/dt, y) for ``p = params_class.from_vector(params)`` (a
    :class:`design.vector_form.VectorForm`); the Functions are named ``<name>_jacobian`` and
    ``<name>_linearization``.
    """
    n_params = len(params_class.names())
    z, u, pv = ca.SX.sym("z", n_states), ca.SX.sym("u", 1), ca.SX.sym("params", n_params)
    f, y = model(params_class.from_vector(pv), z, u)
    jac = ca.Function(f"{name}_jacobian", [z, u, pv],
                      [ca.jacobian(f, z), ca.jacobian(f, u), ca.jacobian(y, z), ca.jacobian(y, u)])
    a, b, c, d = jac(ca.DM.zeros(n_states), ca.DM.zeros(1), pv)
    return ca.Function(f"{name}_linearization", [pv], [a, b, c, d], ["params"], ["A", "B", "C", "D"])


def char_poly_and_adjugate(a):
    """Coefficients of det(sI - A) and of adj(sI - A) (Faddeev-LeVerrier).

    Returns ``(c, m)`` with ``det(sI - A) = sum_k c[k] s^(n-k)`` (c[0] = 1) and
    ``adj(sI - A) = sum_{k=1..n} m[k-1] s^(n-k)``.
    """
    n = a.shape[0]
    eye = ca.DM.eye(n)
    c = [1.0]
    m_prev = ca.DM.zeros(n, n)
    mats = []
    for k in range(1, n + 1):
        m_k = ca.mtimes(a, m_prev) + c[-1] * eye
        mats.append(m_k)
        c.append(-ca.trace(ca.mtimes(a, m_k)) / k)
        m_prev = m_k
    return c, mats


def siso_coefficients(a, b, c_out, scale=None):
    """Numerator and denominator coefficients (highest power first) of c (sI - A)^-1 b.

    ``scale`` is an optional list of state scales; the realisation is balanced by it
    first (A -> D^-1 A D), which leaves the transfer function unchanged but keeps the
    recursion's intermediate numbers near one.
    """
    if scale is not None:
        d = ca.diag(ca.DM(scale))
        d_inv = ca.diag(1.0 / ca.DM(scale))
        a = ca.mtimes([d_inv, a, d])
        b = ca.mtimes(d_inv, b)
        c_out = ca.mtimes(c_out, d)
    den, mats = char_poly_and_adjugate(a)
    num = [ca.mtimes([c_out, m_k, b]) for m_k in mats]
    return num, den  # num has n coefficients (degree n-1), den has n+1


def polyval_jw(coeffs, omega):
    """(Re, Im) of sum_k coeffs[k] (j omega)^(n-1-k), coefficients highest power first."""
    re, im = 0.0, 0.0
    for coeff in coeffs:
        # (re + j im) * (j omega) + coeff
        re, im = -im * omega + coeff, re * omega
    return re, im


def cmul(x, y):
    """x y of two (Re, Im) pairs."""
    return (x[0] * y[0] - x[1] * y[1], x[0] * y[1] + x[1] * y[0])


def cdiv(x, y):
    """x / y of two (Re, Im) pairs (no guard: y = 0 divides by zero)."""
    den = y[0] * y[0] + y[1] * y[1]
    return ((x[0] * y[0] + x[1] * y[1]) / den, (x[1] * y[0] - x[0] * y[1]) / den)


def cadd(x, y):
    """x + y of two (Re, Im) pairs."""
    return (x[0] + y[0], x[1] + y[1])


def cabs2(x):
    """|x|^2 of a (Re, Im) pair: squared, so smooth for the optimiser at x = 0."""
    return x[0] * x[0] + x[1] * x[1]


def tf_at_jw(num, den, omega):
    """(Re, Im) of num(j omega) / den(j omega)."""
    return cdiv(polyval_jw(num, omega), polyval_jw(den, omega))


def hurwitz_minors(coeffs):
    """Leading principal minors Delta_1 .. Delta_(n-1) of the Hurwitz matrix of the polynomial
    ``coeffs`` (highest power first, degree n); floats or CasADi symbols.  With c[0] > 0, every
    coefficient and every minor positive is the Routh-Hurwitz condition for all roots in the
    left half-plane, which a grid of frequency-response rows alone cannot show."""
    n = len(coeffs) - 1
    rows = [[coeffs[2 * (j + 1) - (i + 1)] if 0 <= 2 * (j + 1) - (i + 1) <= n else 0.0 for j in range(n)]
            for i in range(n)]
    matrix = ca.vertcat(*[ca.horzcat(*row) for row in rows])
    return [ca.det(matrix[:m, :m]) for m in range(1, n)]
