"""The cabin certified on unseen records (issue 14, item 5): each record is the thesis's four roll
tests (seeds/003 sec. 4.2: 6 / 4 / 2 / 2 deg at 0.5 / 1 / 1.5 / 2 Hz) with the command delay drawn
from the spread (sec. 3.2.3: 80 +- 10 ms) and each amplitude within +-20 %, the cabin System's
Duty (design/systems/cabin_system.py) certified by the one path (optimize.system_run)."""
from __future__ import annotations

import math

import pytest

from design.systems.cabin_design import ROLL_TESTS, design_values, thesis_design
from design.systems.cabin_system import SYSTEM
from optimize.system_run import certify_design

CASE = SYSTEM.case()  # 80 +- 10 ms, amplitudes +-20 %, first unseen record 3001
THESIS = design_values(thesis_design())
THESIS_CASE = SYSTEM.case(requirements=SYSTEM.Requirements(compensator="none"))


def test_unseen_records_draw_whole_milliseconds_of_the_spread_and_amplitudes_within_20_percent():
    first = CASE.duty.verify_seed
    draws = [SYSTEM.record(CASE, seed) for seed in range(first, first + 200)]
    assert draws[0] == SYSTEM.record(CASE, first)  # seeded: the same record on any machine
    delays_ms = [1e3 * d for d, _ in draws]
    assert all(abs(d - round(d)) < 1e-9 and 70 <= round(d) <= 90 for d in delays_ms)
    assert {70, 90} <= {round(d) for d in delays_ms}  # both ends of the spread are drawn
    for _, amplitudes in draws:
        for a, (_, nominal, _) in zip(amplitudes, ROLL_TESTS):
            assert abs(a / nominal - 1.0) <= CASE.duty.amplitude_spread
    nominal = SYSTEM.case(duty=SYSTEM.Duty(delay_spread_ms=0))
    assert {round(1e3 * SYSTEM.record(nominal, s)[0]) for s in range(10)} == {80}


def test_record_checks_are_named_alike_on_every_record():
    """optimize.certify counts a requirement over records by its name: no delay or amplitude in it."""
    seed = CASE.duty.verify_seed
    a, b = SYSTEM.record_checks(THESIS_CASE, THESIS, seed), SYSTEM.record_checks(THESIS_CASE, THESIS, seed + 1)
    assert [c.requirement for c in a] == [c.requirement for c in b]
    assert len(a) == 2 + 4 * 6  # stability and |S| at the record's delay; six checks per roll test
    delay, amplitudes = SYSTEM.record(THESIS_CASE, seed)
    assert all(f"delay {1e3 * delay:.0f} ms" in c.where for c in a)
    assert any(f"{amplitudes[0]:.2f} deg" in c.where for c in a)


def test_the_thesis_design_is_not_certified_and_the_certificate_names_the_1_hz_damping():
    """The thesis's controller at 80 +- 10 ms: hyde's simulation gives 42.5 % at 1 Hz (the thesis
    measured 48 %, sec. 5), below the 55 % target, so no record passes every requirement and the
    certification stops at the first."""
    cert = certify_design(SYSTEM, THESIS_CASE, THESIS, 5, target=0.5)
    assert not cert.passed and cert.stopped_early and cert.every.passed == 0
    failed = {t.requirement for t in cert.tallies if t.passed < t.records}
    assert "roll damping at 1 Hz (unseen record)" in failed
    one_hz = next(t for t in cert.tallies if t.requirement.startswith("roll damping at 1 Hz"))
    assert one_hz.worst_value < 55.0 and math.isfinite(one_hz.worst_value)
    assert cert.as_dict()["records"] == 1
    trace = cert.traces["worst record"]  # the record's test with the least damping margin, four commands
    damping = [c for c in cert.worst_checks if c.requirement.startswith("roll damping")]
    least = min(damping, key=lambda c: c.measured - c.limit)
    assert least.where.split(",")[0] in trace.panels[0][0] and len(trace.panels[1][1]) == 4


def test_too_few_records_for_the_target_is_refused_with_the_count_needed():
    with pytest.raises(ValueError, match="records = 4 cannot certify .* at least 29 records"):
        certify_design(SYSTEM, THESIS_CASE, THESIS, 4)
