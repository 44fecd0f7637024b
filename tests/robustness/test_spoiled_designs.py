"""A verified baseline design, and spoiled copies of it that must fail for the right reason.

The baseline, ``tests/data/smsp_ss5_baseline.json``, was produced by

    .venv/bin/hyde optimize smsp --out /tmp/baseline --max-time 300

(all defaults otherwise: sea state 5, destroyer, time scale 0.5, feedforward structure, 400
iterations) on the shared 2-core machine at commit b8a73f6, and copied unchanged: Ipopt status
Solve_Succeeded (L-BFGS first, then the exact-Hessian retry; 566 iterations, 265 s under load)
and the design passes every requirement of the verification, which is what this
file pins: pump 30.8 kW, accumulator 31.9 L pre-charged to 5.25 MPa, supply 21.0 MPa (at its
bound), bore 58.1 mm, valve 418 L/min.

Each spoiled copy changes one thing and is verified on a 20 s record instead of the default
60 s, to keep the folder fast.  That is not a weaker test than it sounds: every record is
scaled so that its peaks over its own duration are the Table 1 peaks (design.profiles.seastate),
so the 20 s record carries the full sea-state-5 heave amplitude and acceleration, about five
heave periods of it, and every failure below shows up within the first 8 s.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from optimize.smsp_result import load_result
from design.systems.smsp_checks import verify

BASELINE = Path(__file__).parents[1] / "data" / "smsp_ss5_baseline.json"
SHORT_RECORD_S = 20.0

LINEAR = ("gain margin, all plants", "phase margin, all plants", "closed loop stable (largest pole real part)",
          "damping with acceleration feedback (eq. 1)")


def linear_names(axis):
    return {f"{axis} {what}" for what in LINEAR}


DESIGN_RULES = {"bladder pressure ratio (p_max <= 4 p0)", "pre-charge below the supply setting (p0 <= 0.9 Ps)"}


def simulation_names(label):
    return {f"heave tracking error ({label})", f"pitch tracking error ({label})",
            f"load pressure above Ps/6 ({label}), smallest margin", f"load pressure below Ps ({label}), smallest margin",
            f"valve within rating, largest spool command ({label})", f"mast within travel ({label})",
            f"accumulator never empty ({label})", f"pre-charge below the lowest working pressure ({label})",
            f"pump capacity over the record ({label})"}


LIGHT, HEAVY = "payload 0 kN", "payload 22 kN"


@pytest.fixture(scope="module")
def baseline():
    p, gains, structure, req, duty, _ = load_result(BASELINE)
    return p, gains, structure, req, duty


@pytest.fixture(scope="module")
def short_duty(baseline):
    return replace(baseline[4], verify_duration_s=SHORT_RECORD_S)


@pytest.fixture(scope="module")
def baseline_short(baseline, short_duty):
    p, gains, structure, req, _ = baseline
    return verify(p, gains, structure, req, short_duty)


def failed(v) -> set[str]:
    return {c.requirement for c in v.failed}


def check(v, name):
    return next(c for c in v.checks if c.requirement == name)


def test_baseline_passes_the_full_verification(baseline):
    """Regression test of the baseline sizing: the stored design, reloaded, passes every check
    on the default 60 s verification record (seed 2, unseen by the optimiser), for both
    payloads, and its hardware is the one the file was written with."""
    p, gains, structure, req, duty = baseline
    assert structure == "feedforward" and duty.sea_state == 5 and duty.ship == "destroyer" and duty.time_scale == 0.5
    assert p.pump_power_w == pytest.approx(30.77e3, rel=1e-3)
    assert p.accumulator_volume_m3 == pytest.approx(31.92e-3, rel=1e-3)
    v = verify(p, gains, structure, req, duty)
    assert v.passed, "\n".join(c.line() for c in v.failed)
    assert {c.requirement for c in v.checks} == linear_names("heave") | linear_names("pitch") | DESIGN_RULES | \
        simulation_names(LIGHT) | simulation_names(HEAVY)


def test_baseline_passes_the_short_record(baseline_short):
    """The short record the spoiled copies use is one the baseline passes: their failures are
    the spoiling's, not the record's."""
    assert baseline_short.passed, "\n".join(c.line() for c in baseline_short.failed)


def test_heave_gain_five_times_destabilises_the_heave_loop(baseline, short_duty):
    """K_v x 5 on heave (7.6 -> 38 1/s): the heave loop loses its margins and has a closed-loop
    pole in the right half plane on the plant family; nothing else in the linear analysis
    changes -- eq. 1's damping does not depend on K_v, and pitch has its own gains.  The
    nonlinear simulation of the heaviest payload then misses the tracking by far.

    Note the baseline's 25 dB heave gain margin does not protect it: that margin is for
    scaling the whole loop G_n (K_v w_p / (s + w_p) + tau_a s^2), and only the K_v part grows
    here.  With G_n ~ 1/s the two parts cancel near w = sqrt(K_v / tau_a), 8.9 rad/s in the
    baseline; raising K_v moves that notch up towards the hydraulic modes (16-40 rad/s over
    the family), where the phase is gone.  K_v x 2 is already unstable (pole at +0.62 1/s),
    while K_v and tau_a x 5 together keep 11 dB.
    """
    p, gains, structure, req, _ = baseline
    spoiled = replace(gains, heave=replace(gains.heave, velocity_gain_1_s=5 * gains.heave.velocity_gain_1_s))
    v = verify(p, spoiled, structure, req, short_duty, payloads_kg=(max(req.payloads_kg),))
    assert failed(v) & (linear_names("heave") | linear_names("pitch")) == {
        "heave gain margin, all plants", "heave phase margin, all plants",
        "heave closed loop stable (largest pole real part)"}
    assert check(v, "heave closed loop stable (largest pole real part)").measured > 0.0
    assert f"heave tracking error ({HEAVY})" in failed(v)
    assert check(v, f"heave tracking error ({HEAVY})").measured > 10 * req.heave_tolerance_m * 1e3


def test_accumulator_ten_times_too_small_runs_out_of_supply_margin(baseline, baseline_short, short_duty):
    """A 3.2 L accumulator instead of 31.9 L: the accumulator is not in the linear plant family
    (it couples only through land leakage at rest), so every linear check still passes; on the
    record the supply pressure sags until it meets the load pressure (supply margin gone),
    the controller opens the valve past its rating to get the flow, and tracking is lost.

    What the verification names: "valve within rating" and the tracking errors, for both
    payloads.  It has no check on the supply margin itself: its "load pressure below Ps"
    check measures Ps - p without the valve drop, and a starved supply land passes no flow, so
    p never overtakes Ps that way and the check passes.  The margin's collapse is asserted
    from the traces instead (Ps - p falls from 2.6 MPa to under 0.3 MPa).
    """
    p, gains, structure, req, _ = baseline
    small = p.with_values(accumulator_volume_m3=p.accumulator_volume_m3 / 10)
    v = verify(small, gains, structure, req, short_duty)
    assert not failed(v) & (linear_names("heave") | linear_names("pitch"))
    for label in (LIGHT, HEAVY):
        assert {f"valve within rating, largest spool command ({label})", f"heave tracking error ({label})"} <= failed(v)
        assert f"load pressure below Ps ({label}), smallest margin" not in failed(v)
    for label, trace in v.traces.items():
        supply_margin = np.min(trace.supply_pressure_pa - np.max(trace.load_pressure_pa, axis=0))
        base = baseline_short.traces[label]
        base_margin = np.min(base.supply_pressure_pa - np.max(base.load_pressure_pa, axis=0))
        assert base_margin > 2.0e6 and supply_margin < 0.3e6, (label, base_margin, supply_margin)
        assert np.min(trace.supply_pressure_pa) < np.min(base.supply_pressure_pa)


def test_no_acceleration_feedback_fails_the_damping(baseline, short_duty):
    """tau_a = 0 on both axes: eq. 1's damping falls to the hydraulic mode's own, about 0.14,
    far below the 0.7 required, on both axes; the measured value is then exactly the open-loop
    damping zeta_h of the worst plant."""
    p, gains, structure, req, _ = baseline
    spoiled = replace(gains, heave=replace(gains.heave, accel_feedback_s=0.0),
                      pitch=replace(gains.pitch, accel_feedback_s=0.0))
    v = verify(p, spoiled, structure, req, short_duty, payloads_kg=(max(req.payloads_kg),))
    for axis in ("heave", "pitch"):
        c = check(v, f"{axis} damping with acceleration feedback (eq. 1)")
        assert not c.passed and c.measured < 0.3 and c.limit == req.damping
    from design.systems.smsp_loops import numeric_coefficients

    zeta = min(numeric_coefficients(p, plant, structure == "feedforward")["heave"][3] for plant in req.plants())
    assert check(v, "heave damping with acceleration feedback (eq. 1)").measured == pytest.approx(zeta, rel=1e-9)


def test_valve_far_too_small_saturates_the_spool(baseline, baseline_short, short_duty):
    """A 42 L/min valve instead of 418 L/min: the feedforward structure inverts the valve's
    flow law, so the linear loops see the same normalised plant and pass; on the record the
    controller asks for ten times the spool stroke there is (spool command > 5 for both
    payloads), the masts cannot follow, and tracking fails.  Unlike the small accumulator the
    supply is not the problem: the small valve draws less, and Ps stays higher than the
    baseline's."""
    p, gains, structure, req, _ = baseline
    small = p.with_values(valve_rated_flow_m3_s=p.valve_rated_flow_m3_s / 10)
    v = verify(small, gains, structure, req, short_duty)
    assert not failed(v) & (linear_names("heave") | linear_names("pitch"))
    for label in (LIGHT, HEAVY):
        spool = check(v, f"valve within rating, largest spool command ({label})")
        assert not spool.passed and spool.measured > 5.0
        assert f"heave tracking error ({label})" in failed(v)
        trace, base = v.traces[label], baseline_short.traces[label]
        assert np.min(trace.supply_pressure_pa) >= np.min(base.supply_pressure_pa)
