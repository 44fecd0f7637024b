"""The fourth system, Merritt's position servo (design/systems/merritt_servo.py), end to end.

Its physics is checked against what the textbook derives by hand (H. E. Merritt, Hydraulic
Control Systems, 1967: the oil-column natural frequency, the small-signal linearisation, the
single-rod pressures of a moving piston), its duty against the bounds the generator keeps, and its
co-design against a certification on unseen records.
"""
import dataclasses
import math

import numpy as np
import pytest

from design.components.cylinder import annulus_area_m2, moving_chamber_pressures, oil_stiffness_n_m, piston_area_m2
from design.components.cylinder import chamber_volume_m3
from design.profiles.moves import PEAK_ACCELERATION, PEAK_VELOCITY
from design.systems import merritt_servo as servo
from design.linear import hurwitz_minors
from design.control.loop_shaping import characteristic
from optimize.system_run import certify_design, design_and_certify, load_design, result_data

SYSTEM = servo.SYSTEM
CASE = SYSTEM.case()
DESIGN = {"bore_m": 0.05, "valve_rated_flow_m3_s": 1.5e-3, "supply_pressure_pa": 14e6, "pump_flow_m3_s": 1.5e-4,
          "accumulator_volume_m3": 0.02, "position_gain_1_m": 20.0, "force_feedback": 0.3}


def test_the_open_loop_resonance_is_the_oil_column_stiffness_over_the_mass():
    """Without friction and leakage, the linearised plant's resonance is sqrt(k_h / M) with
    k_h = beta (A1^2 / V1 + A2^2 / V2), the two oil columns in parallel (Merritt sec. 6.4)."""
    p = dataclasses.replace(CASE.parameters, friction_n_s_m=0.0, valve_leakage_m3_s_pa=0.0)
    case = dataclasses.replace(CASE, parameters=p)
    design = {**DESIGN, "position_gain_1_m": 0.0, "force_feedback": 0.0}
    a1, a2 = piston_area_m2(0.05), annulus_area_m2(0.05, p.rod_to_bore * 0.05)
    for position in (-0.05, 0.0, 0.05):
        closed, _, _, _ = servo.linear_loops(case, design, position)
        w = np.abs(np.linalg.eigvals(np.array(closed)).imag).max()
        k = (oil_stiffness_n_m(p.bulk_modulus_pa, a1, chamber_volume_m3(p.dead_volume_m3, a1, 0.15 + position))
             + oil_stiffness_n_m(p.bulk_modulus_pa, a2, chamber_volume_m3(p.dead_volume_m3, a2, 0.15 - position)))
        assert w == pytest.approx(math.sqrt(k / p.mass_kg), rel=1e-9)


def test_the_linear_loop_predicts_a_small_step_of_the_nonlinear_loop():
    """One model: the Jacobians the optimiser uses describe the simulated loop for small signals."""
    from scipy.signal import StateSpace, lsim

    closed, _, _, _ = servo.linear_loops(CASE, DESIGN, 0.0)
    closed = np.array(closed)
    kp = DESIGN["position_gain_1_m"]
    b = np.zeros(5)
    b[4] = kp / CASE.parameters.valve_time_constant_s  # the reference enters through the spool command
    t = np.arange(4000) * 5e-4
    step = 1e-4 * (t >= 0.1)
    _, linear, _ = lsim(StateSpace(closed, b[:, None], np.eye(5)[:1], 0.0), step, t)
    start = servo.rest_state(CASE, DESIGN)
    x = servo.simulate(CASE, DESIGN, step, np.zeros_like(t), start)[0]
    moved = x - x[int(0.1 / 5e-4) - 1]
    assert np.max(np.abs(moved - linear)) < 0.05 * 1e-4


def test_a_moving_piston_settles_at_the_single_rod_pressures():
    """At steady speed under a steady load the chambers sit at design/components/cylinder.py's
    moving_chamber_pressures (orifice law on both lands, force balance), extending and retracting."""
    t = np.arange(16000) * 5e-4
    for direction, force in ((1, 2000.0), (1, -3000.0), (-1, 2000.0), (-1, -3000.0)):
        ramp = direction * 0.1 * np.clip(t - 0.5, 0.0, None)  # 0.1 m/s
        out = servo.simulate(CASE, DESIGN, ramp, np.full_like(t, force), servo.rest_state(CASE, DESIGN))
        late = slice(int(1.4 / 5e-4), int(1.5 / 5e-4))
        supply = out[5][late].mean()
        a1, a2 = piston_area_m2(0.05), annulus_area_m2(0.05, 0.025)
        expected = moving_chamber_pressures(supply, a1, a2, force + CASE.parameters.friction_n_s_m * 0.1 * direction)
        p1, p2 = expected[:2] if direction > 0 else expected[2:]
        assert out[1][late].mean() == pytest.approx(p1, rel=0.02)
        assert out[2][late].mean() == pytest.approx(p2, rel=0.02)


def test_every_record_keeps_the_duty_bounds_the_model_designs_for():
    v_max, a_max, load = servo.duty_peaks(CASE.duty)
    assert v_max == pytest.approx(PEAK_VELOCITY * 0.2 / 0.8) and a_max == pytest.approx(PEAK_ACCELERATION * 0.2 / 0.64)
    for seed in range(1001, 1031):
        t, ref, vel, force = servo.record(CASE.duty, seed)
        assert np.abs(ref).max() <= CASE.duty.move_m and np.abs(force).max() <= load
        assert np.abs(vel).max() <= v_max * (1 + 1e-9)
        assert np.abs(np.diff(vel) / CASE.duty.dt_s).max() <= a_max * (1 + 1e-3)
        assert np.allclose(np.gradient(ref, t), vel, atol=2e-3)


def test_the_loop_coefficients_are_the_closed_loop_matrix_and_hurwitz_agrees_with_it():
    rng = np.random.default_rng(3)
    agree = []
    for _ in range(60):
        design = {**DESIGN, "position_gain_1_m": float(rng.uniform(1, 400)), "force_feedback": float(rng.uniform(0, 2)),
                  "bore_m": float(rng.uniform(0.03, 0.1))}
        closed, _, num, den = servo.linear_loops(CASE, design, 0.0)
        poly = characteristic([float(c) for c in num], [float(c) for c in den])
        hurwitz = all(c > 0 for c in poly[1:]) and all(float(m) > 0 for m in hurwitz_minors(poly))
        agree.append(hurwitz == (np.linalg.eigvals(np.array(closed)).real.max() < 0))
        assert np.allclose(np.sort_complex(np.roots(poly)), np.sort_complex(np.linalg.eigvals(np.array(closed))),
                           rtol=1e-4)  # the loop's coefficients are the closed-loop matrix's, to the leakage-
        # scale terms the position-free loop leaves out (the rest point is not quite a spool-centre equilibrium)
    assert all(agree)


@pytest.fixture(scope="module")
def optimum():
    return design_and_certify(SYSTEM, CASE, records=50)


def test_the_default_co_design_is_certified_on_fifty_unseen_records(optimum):
    """Regression baseline (measured 2026-12-18, BENCHMARKS.md "A fourth system"): 1.456 kW; the
    0.5 % tolerance is Ipopt's 1e-6 tolerance on a degenerate optimum (the gains and the
    accumulator move along flat directions) with room for the BLAS of another machine."""
    assert optimum.passed, optimum.certification.summary()
    assert optimum.certification.every.passed == 50 and optimum.certification.every.lower_bound > 0.94
    assert optimum.outputs["pump_power_w"] == pytest.approx(1456.0, rel=5e-3)
    assert {c.requirement for c in optimum.certification.static} == {
        "closed loop stable", "bandwidth", "sensitivity peak", "static stiffness"}


def test_verify_fails_a_design_whose_accumulator_empties(optimum):
    data = result_data(SYSTEM, optimum)
    small = {**optimum.values, "accumulator_volume_m3": 1e-4, "pump_flow_m3_s": 0.5 * optimum.values["pump_flow_m3_s"]}
    cert = certify_design(SYSTEM, optimum.case, small, 29)
    assert not cert.passed
    failed = {t.requirement for t in cert.tallies if t.passed < t.records}
    assert "accumulator oil" in failed and "supply pressure" in failed
    assert load_design(SYSTEM, data, "result.json").values == optimum.values


def test_study_and_notebook_run_on_the_quick_sweep(tmp_path):
    from studies import system_study
    from tests.studies.notebook_runner import execute_notebook, images

    assert system_study.main(SYSTEM, ["--quick", "--out", str(tmp_path / "servo-study")]) == 0
    nb = execute_notebook("servo_design_review.ipynb", tmp_path, timeout_s=300)
    assert len(images(nb)) >= 3  # the front, the worst record, the linear loops


def test_hyde_verify_fails_a_servo_with_a_tenth_of_its_pump_naming_the_pump(tmp_path, capsys):
    """Issue 23: an 8 s record cannot show a short pump through the accumulator's oil, but the
    pump rule restated on each record (its mean draw) does: the stored optimum
    (tests/data/servo_baseline.json) with a tenth of its pump flow fails hyde verify on the pump."""
    import json
    from pathlib import Path

    from studies import cli

    data = json.loads((Path(__file__).resolve().parents[1] / "data" / "servo_baseline.json").read_text())
    data["design"]["pump_flow_m3_s"]["value"] /= 10
    (tmp_path / "tenth.json").write_text(json.dumps(data))
    assert cli.main(["verify", str(tmp_path / "tenth.json"), "--records", "29", "--workers", "1"]) == 1
    fails = [line for line in capsys.readouterr().out.splitlines() if line.strip().startswith("FAIL")]
    assert [line.split(":")[0].split("FAIL")[1].strip() for line in fails] == ["pump covers the record's mean draw"]
