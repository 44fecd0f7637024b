"""Benchmark: hyde's verification integrator against scipy.integrate.solve_ivp on the same RHS.

The closed loop of the SMSP (paper hardware, textbook feedforward, 22 kN payload) over the
time-scaled sea-state-5 verification record.  Baselines: solve_ivp with Radau and LSODA, given
the same CasADi right-hand side and its exact Jacobian.  Accuracy: the state at the end of
the record against a tight CVODES reference (rtol 1e-10).

    python benchmarks/verification_simulation.py [--duration 60]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import GRAVITY_M_S2, SMSPParams, paper_style_gains, static_state, with_unit_feedforward
from optimize.simulate import closed_loop, simulate
from optimize.smsp import SMSPDuty

SCALE = np.array([1, 1, 1, 1, 1e7, 1e7, 1, 1, 1e-2, 1, 1])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration", type=float, default=60.0, help="record length [s]")
    args = parser.parse_args()
    p = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(p), p)
    profile = replace(SMSPDuty().profile("verify"), duration_s=args.duration)
    payload = 22.0e3 / GRAVITY_M_S2

    t, x, rhs, _ = closed_loop(p, gains, WITH_FEEDFORWARD, profile, payload)
    xs = ca.SX.sym("xs", x.numel())
    f_scaled = ca.substitute(rhs, x, xs * ca.DM(SCALE)) / ca.DM(SCALE)
    f = ca.Function("f", [t, xs], [f_scaled])
    jac = ca.Function("j", [t, xs], [ca.jacobian(f_scaled, xs)])
    x0 = np.concatenate([np.asarray(static_state(p, payload, p.mid_position_m)).ravel(), [0.0, 0.0]]) / SCALE

    def run_hyde(rtol, atol):
        start = time.perf_counter()
        tr = simulate(p, gains, WITH_FEEDFORWARD, profile, payload, rtol=rtol, atol=atol, max_wall_time_s=1e4)
        return time.perf_counter() - start, np.array([tr.heave_m[-1], tr.pitch_rad[-1], tr.supply_pressure_pa[-1] / 1e7])

    _, reference = run_hyde(1e-10, 1e-12)
    rows = []
    wall, state = run_hyde(1e-6, 1e-8)
    rows.append(("hyde (CasADi CVODES, BDF)", wall, state))
    wall, state = run_hyde(1e-8, 1e-10)
    rows.append(("hyde, rtol 1e-8 / atol 1e-10", wall, state))
    for method in ("Radau", "LSODA"):
        start = time.perf_counter()
        sol = solve_ivp(lambda tt, y: np.asarray(f(tt, y)).ravel(), (0.0, args.duration), x0, method=method,
                        rtol=1e-6, atol=1e-8, jac=lambda tt, y: np.asarray(jac(tt, y)))
        wall = time.perf_counter() - start
        y = sol.y[:, -1] * SCALE
        mid = p.mid_position_m
        state = np.array([(y[0] + y[1]) / 2 - mid, (y[0] - y[1]) / p.mast_spacing_m,
                          p.accumulator().pressure_pa(y[8]) / 1e7])
        rows.append((f"scipy solve_ivp {method}", wall, state))
    base = rows[0][1]
    print(f"closed-loop SMSP, {args.duration:g} s record, rtol 1e-6 / atol 1e-8 (scaled states)")
    print(f"{'integrator':32s} {'wall [s]':>9s} {'ratio to hyde':>14s} {'end-state error':>16s}")
    for name, wall, state in rows:
        err = float(np.max(np.abs(state - reference) / np.maximum(np.abs(reference), 1e-3)))
        print(f"{name:32s} {wall:9.3f} {wall / base:14.1f} {err:16.2e}")


if __name__ == "__main__":
    main()
