"""The shared integrator (design.integrate): CasADi's "rk" plugin is the classical RK4 the systems
used to write by hand, with the input held over the step and the monitored signals sampled at the
step's start; and its linear matrices are those of the same RK4, for numbers and symbols alike."""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from design.integrate import held_input_step, linear_step_matrices, step_samples_interpolant

# a lightly damped oscillator driven by a held force: x' = A x + B u, known solution by expm
A = np.array([[0.0, 1.0], [-40.0, -0.8]])
B = np.array([[0.0], [2.0]])
X0 = np.array([1.0, -0.5])
U = 0.7


def _linear_step(dt_s, substeps=1):
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 0)
    return held_input_step("osc", x, u, p, ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(B), u), x, dt_s=dt_s,
                           substeps=substeps)


def _exact(t):
    """x(t) for the held U: x = e^{At} x0 + A^-1 (e^{At} - I) B U."""
    e = expm(A * t)
    return e @ X0 + np.linalg.solve(A, (e - np.eye(2)) @ B[:, 0] * U)


def _run(dt_s, t_end_s, substeps=1):
    n = round(t_end_s / dt_s)
    xs, _ = _linear_step(dt_s, substeps).mapaccum("run", n)(X0, np.full((1, n), U), ca.DM(0, 1))
    return np.array(xs)[:, -1]


def test_linear_ode_matches_the_known_solution_and_solve_ivp():
    """1 s at 1 ms: within 1e-9 of expm and of solve_ivp (DOP853 at rtol 1e-13), relative to the
    state's scale (RK4's global error, about t |lambda|^5 h^4 / 120 |x| = 3e-10 at |lambda| = 6.3 rad/s)."""
    t_end = 1.0
    mine, exact = _run(1e-3, t_end), _exact(t_end)
    ref = solve_ivp(lambda t, x: A @ x + B[:, 0] * U, (0.0, t_end), X0, method="DOP853", rtol=1e-13,
                    atol=1e-15).y[:, -1]
    scale = np.max(np.abs(X0))
    assert np.max(np.abs(ref - exact)) < 1e-11 * scale
    assert np.max(np.abs(mine - exact)) < 1e-9 * scale
    assert np.max(np.abs(mine - ref)) < 1e-9 * scale


def test_fourth_order_convergence_when_halving_the_step():
    """The global error falls 16-fold per halving of the step (order 4), measured at 20, 10, 5 ms."""
    errors = [np.max(np.abs(_run(dt, 1.0) - _exact(1.0))) for dt in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([4.0, 4.0], abs=0.1)


def test_substeps_are_steps_of_the_smaller_size():
    """substeps = 4 over 4 ms is four 1 ms steps (to round-off)."""
    assert _run(4e-3, 0.2, substeps=4) == pytest.approx(_run(1e-3, 0.2), rel=1e-13, abs=1e-15)


def test_the_step_is_classical_rk4():
    """One step on a nonlinear ODE against the RK4 formula written out here, the test's oracle: the
    same numbers to round-off (the systems' results did not move when they switched)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)

    def f(z, uu, pp):
        return ca.vertcat(z[1], -pp * ca.sin(z[0]) - 0.3 * z[1] * ca.fabs(z[1]) + uu)

    h = 0.05
    step = held_input_step("pendulum", x, u, p, f(x, u, p), dt_s=h)
    z, uu, pp = ca.DM([0.4, -1.1]), 0.25, 9.81
    k1 = f(z, uu, pp)
    k2 = f(z + h / 2 * k1, uu, pp)
    k3 = f(z + h / 2 * k2, uu, pp)
    k4 = f(z + h * k3, uu, pp)
    oracle = np.array(z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)).ravel()
    assert np.array(step(z, uu, pp)[0]).ravel() == pytest.approx(oracle, rel=1e-14)


def test_input_is_held_over_each_step():
    """x' = -x + u with u piecewise constant: each step is (nearly) the exact response to the held
    value, e^-h x + (1 - e^-h) u, whatever the next sample; RK4's local error is h^5 / 120."""
    x, u, p = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("p", 0)
    h, n = 0.01, 50
    run = held_input_step("lag", x, u, p, u - x, dt_s=h).mapaccum("lag_run", n)
    us = np.where(np.arange(n) % 7 < 3, 1.0, -2.0)
    xs = np.array(run(0.0, us.reshape(1, -1), ca.DM(0, 1))[0]).ravel()
    before = np.concatenate([[0.0], xs[:-1]])
    exact = np.exp(-h) * before + (1.0 - np.exp(-h)) * us
    assert np.max(np.abs(xs - exact)) < h ** 5 / 120 * 3.0 * 1.01


def test_monitored_signals_are_sampled_at_the_step_start():
    """monitored[:, k] is evaluated at the state before step k (the first stage's), not after it."""
    run = _linear_step(1e-3).mapaccum("run", 5)
    xs, mon = run(X0, np.full((1, 5), U), ca.DM(0, 1))
    xs, mon = np.array(xs), np.array(mon)
    assert mon[:, 0] == pytest.approx(X0, rel=0, abs=0)
    assert mon[:, 1:] == pytest.approx(xs[:, :-1], rel=0, abs=0)


def test_time_varying_input_through_its_step_samples():
    """A signal given by its samples at the step's start, middle and end reaches the stages exactly:
    x' = g(t) is then Simpson's rule on g, exact for g = t^3 over one step; x' = -x + cos(3 t) is the
    RK4 of the time-varying ODE written out here (to round-off) and fourth order against solve_ivp."""
    x, w, p, t = ca.SX.sym("x", 1), ca.SX.sym("samples", 3), ca.SX.sym("p", 0), ca.SX.sym("t")

    def forced(dt, rhs):
        g = step_samples_interpolant(w[0], w[1], w[2], t, dt)
        return g, held_input_step("forced", x, w, p, rhs(g), dt_s=dt, t=t)

    h = 0.1
    g, simpson = forced(h, lambda g: g)
    at = ca.Function("g", [w, t], [g])
    samples = [0.3, -1.7, 2.9]
    assert [float(at(samples, tk)) for tk in (0.0, h / 2, h)] == samples
    assert float(simpson(0.0, [0.0, (h / 2) ** 3, h ** 3], ca.DM(0, 1))[0]) == pytest.approx(h ** 4 / 4, rel=1e-14)

    def f(s, z):
        return np.cos(3.0 * s) - z

    t0, z = 0.3, 0.8
    k1 = f(t0, z)
    k2 = f(t0 + h / 2, z + h / 2 * k1)
    k3 = f(t0 + h / 2, z + h / 2 * k2)
    k4 = f(t0 + h, z + h * k3)
    _, step = forced(h, lambda g: g - x)
    drive = np.cos(3.0 * np.array([t0, t0 + h / 2, t0 + h]))
    assert float(step(z, drive, ca.DM(0, 1))[0]) == pytest.approx(z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), rel=1e-15)

    def error(dt):
        _, step = forced(dt, lambda g: g - x)
        n = round(1.0 / dt)
        tk = np.arange(n) * dt
        drive = np.cos(3.0 * np.stack([tk, tk + dt / 2, tk + dt]))
        xs = np.array(step.mapaccum("forced_run", n)(1.0, drive, ca.DM(0, 1))[0]).ravel()
        ref = solve_ivp(f, (0.0, 1.0), [1.0], rtol=1e-13, atol=1e-15, method="DOP853").y[0, -1]
        return abs(xs[-1] - ref)

    assert np.log2(error(0.02) / error(0.01)) == pytest.approx(4.0, abs=0.15)


def test_linear_step_matrices_are_rk4s_truncated_exponential():
    """For x' = a x + b u one RK4 step is x + h (I + hA/2 + (hA)^2/6 + (hA)^3/24)(A x + B u): the
    stability polynomial, the test's oracle; ``substeps`` k gives its k-th power."""
    h = 0.01
    ha = h * A
    m1 = np.eye(2) + ha + ha @ ha / 2 + ha @ ha @ ha / 6 + ha @ ha @ ha @ ha / 24
    n1 = h * (np.eye(2) + ha / 2 + ha @ ha / 6 + ha @ ha @ ha / 24) @ B
    m, n = linear_step_matrices(A, B, h)
    assert np.array(m) == pytest.approx(m1, rel=1e-14, abs=1e-16)
    assert np.array(n) == pytest.approx(n1, rel=1e-14, abs=1e-18)
    m3, n3 = linear_step_matrices(A, B, 3 * h, substeps=3)
    assert np.array(m3) == pytest.approx(m1 @ m1 @ m1, rel=1e-13, abs=1e-16)
    assert np.array(n3) == pytest.approx(m1 @ m1 @ n1 + m1 @ n1 + n1, rel=1e-13, abs=1e-18)
    assert np.array(m3) == pytest.approx(expm(A * 3 * h), abs=1e-6)  # RK4 against the exponential: 1.4e-7 here
    with pytest.raises(ValueError, match="substeps"):
        linear_step_matrices(A, B, h, substeps=0)


def test_linear_step_matrices_of_symbols_and_sparse_matrices():
    """Symbolic a and b (MX, as inside the NLP, or SX) give a Function of them with the numeric
    result, and sparse numeric matrices the same numbers as dense ones."""
    m, n = linear_step_matrices(A, B, 0.01, 4)
    for sym in (ca.MX, ca.SX):
        a, b = sym.sym("a", 2, 2), sym.sym("b", 2, 1)
        fn = ca.Function("disc", [a, b], list(linear_step_matrices(a, b, 0.01, 4)))
        ms, ns = fn(A, B)
        assert np.array(ms) == pytest.approx(np.array(m), rel=1e-14)
        assert np.array(ns) == pytest.approx(np.array(n), rel=1e-14)
    sparse_b = ca.DM(ca.Sparsity.triplet(2, 1, [1], [0]), [2.0])
    _, n_sparse = linear_step_matrices(ca.sparsify(ca.DM(A)), sparse_b, 0.01, 4)
    assert np.array(n_sparse) == pytest.approx(np.array(n), rel=1e-14)
