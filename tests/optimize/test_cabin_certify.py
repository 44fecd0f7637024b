"""The cabin certified on unseen records (issue 14, item 5): each record is the thesis's four roll
tests (seeds/003 sec. 4.2: 6 / 4 / 2 / 2 deg at 0.5 / 1 / 1.5 / 2 Hz) with the command delay drawn
from the spread (sec. 3.2.3: 80 +- 10 ms) and each amplitude within +-20 %."""
from __future__ import annotations

import math

import pytest

from optimize.cabin import CabinRequirements, thesis_design
from optimize.cabin_verify import AMPLITUDE_SPREAD, UNSEEN_SEED, certify_design, record_checks, unseen_record


def test_unseen_records_draw_whole_milliseconds_of_the_spread_and_amplitudes_within_20_percent():
    req = CabinRequirements(delay_spread_s=0.010)
    draws = [unseen_record(req, seed) for seed in range(UNSEEN_SEED, UNSEEN_SEED + 200)]
    assert draws[0] == unseen_record(req, UNSEEN_SEED)  # seeded: the same record on any machine
    delays_ms = [1e3 * d for d, _ in draws]
    assert all(abs(d - round(d)) < 1e-9 and 70 <= round(d) <= 90 for d in delays_ms)
    assert {70, 90} <= {round(d) for d in delays_ms}  # both ends of the spread are drawn
    for _, amplitudes in draws:
        for a, (_, nominal, _) in zip(amplitudes, req.test_points()):
            assert abs(a / nominal - 1.0) <= AMPLITUDE_SPREAD
    assert {round(1e3 * unseen_record(CabinRequirements(delay_spread_s=0.0), s)[0]) for s in range(10)} == {80}


def test_record_checks_are_named_alike_on_every_record():
    """optimize.certify counts a requirement over records by its name: no delay or amplitude in it."""
    design, req = thesis_design(), CabinRequirements(delay_spread_s=0.010)
    a, b = record_checks(design, req, UNSEEN_SEED), record_checks(design, req, UNSEEN_SEED + 1)
    assert [c.requirement for c in a] == [c.requirement for c in b]
    assert len(a) == 2 + 4 * 6  # stability and |S| at the record's delay; six checks per roll test
    delay, amplitudes = unseen_record(req, UNSEEN_SEED)
    assert all(f"delay {1e3 * delay:.0f} ms" in c.where for c in a)
    assert any(f"{amplitudes[0]:.2f} deg" in c.where for c in a)


def test_the_thesis_design_is_not_certified_and_the_certificate_names_the_1_hz_damping():
    """The thesis's controller at 80 +- 10 ms: hyde's simulation gives 42.5 % at 1 Hz (the thesis
    measured 48 %, sec. 5), below the 55 % target, so no record passes every requirement and the
    certification stops at the first."""
    cert = certify_design(thesis_design(), CabinRequirements(delay_spread_s=0.010), 5, target=0.5)
    assert not cert.passed and cert.stopped_early and cert.every.passed == 0
    failed = {t.requirement for t in cert.tallies if t.passed < t.records}
    assert "roll damping at 1 Hz (target 55 %) (unseen record)" in failed
    one_hz = next(t for t in cert.tallies if t.requirement.startswith("roll damping at 1 Hz"))
    assert one_hz.worst_value < 55.0 and math.isfinite(one_hz.worst_value)
    assert cert.as_dict()["records"] == 1


def test_too_few_records_for_the_target_is_refused_with_the_count_needed():
    with pytest.raises(ValueError, match="records = 4 cannot certify .* at least 29 records"):
        certify_design(thesis_design(), CabinRequirements(), 4)
