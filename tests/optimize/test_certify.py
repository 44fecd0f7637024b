"""Certification over records: the exact bound, the tally, the early stop, and order independence."""
from __future__ import annotations

import math

import pytest
from scipy.stats import binomtest

from optimize.certify import (
    DEFAULT_TARGET, EVERY_REQUIREMENT, QUICK_RECORDS, QUICK_TARGET, certify, clopper_pearson_lower, default_target,
    passes_needed, records_needed, shared_workers, shortfall, tally,
)
from design.contract.checks import Check


def test_all_passed_bound_is_the_closed_form():
    # with n of n passed the exact lower bound solves p^n = 1 - confidence
    for n in (1, 10, 50, 200):
        assert clopper_pearson_lower(n, n) == pytest.approx(0.05 ** (1.0 / n), rel=1e-12)
    assert clopper_pearson_lower(50, 50) == pytest.approx(0.9418, abs=1e-4)  # the "50 of 50: >= 94 %"


@pytest.mark.parametrize("passed, n", [(1, 10), (45, 50), (49, 50), (180, 200), (7, 7)])
def test_bound_matches_scipy_exact_interval(passed, n):
    # a two-sided 90 % Clopper-Pearson interval has the one-sided 95 % bound as its lower end
    low = binomtest(passed, n).proportion_ci(confidence_level=0.90, method="exact").low
    assert clopper_pearson_lower(passed, n) == pytest.approx(low, rel=1e-9, abs=1e-12)


def test_nothing_passed_has_bound_zero_and_bad_counts_are_refused():
    assert clopper_pearson_lower(0, 20) == 0.0
    with pytest.raises(ValueError, match="passed = 21"):
        clopper_pearson_lower(21, 20)
    with pytest.raises(ValueError, match="records = 0"):
        clopper_pearson_lower(0, 0)
    with pytest.raises(ValueError, match="confidence = 1"):
        clopper_pearson_lower(3, 5, confidence=1.0)


def test_passes_needed_is_the_least_that_clears_the_target():
    k = passes_needed(50, 0.90)
    assert clopper_pearson_lower(k, 50) >= 0.90 > clopper_pearson_lower(k - 1, 50)
    assert k == 49  # 49 of 50 gives 0.909, 48 of 50 gives 0.880


def test_too_few_records_is_a_clear_error():
    assert records_needed(0.90) == 29  # ceil(log 0.05 / log 0.9)
    with pytest.raises(ValueError, match=r"records = 20 cannot certify .* at least 29 records"):
        passes_needed(20, 0.90)
    with pytest.raises(ValueError, match="target = 1.5"):
        passes_needed(50, 1.5)


def test_the_default_target_asks_every_one_of_fifty_records_and_a_quick_run_what_it_can_show():
    """Issue 12's "passes all of at least 50 unseen records (95 % lower bound of at least 94 %)":
    by default 50 records must all pass; a --quick run's 29 are judged against 0.9, all they
    can show."""
    assert default_target(50) == DEFAULT_TARGET == 0.94 and passes_needed(50, default_target(50)) == 50
    assert records_needed(DEFAULT_TARGET) == 49  # 49 of 49 give 0.9407
    assert default_target(49) == DEFAULT_TARGET and default_target(48) == QUICK_TARGET
    assert default_target(QUICK_RECORDS) == QUICK_TARGET and passes_needed(QUICK_RECORDS, QUICK_TARGET) == QUICK_RECORDS
    one_failure = certify([], lambda seed: [Check("error", 9.0 if seed == 7 else 1.0, 5.0, "mm", seed != 7)],
                          list(range(1, 51)))
    assert one_failure.target == DEFAULT_TARGET and not one_failure.passed and one_failure.stopped_early


def test_shortfall_reads_the_sense_of_a_check():
    assert shortfall(Check("error", 3.0, 5.0, "mm", True)) == 2.0  # an upper limit, met
    assert shortfall(Check("error", 6.0, 5.0, "mm", False)) == -1.0  # an upper limit, missed
    assert shortfall(Check("margin", 12.0, 10.0, "dB", True)) == 2.0  # a lower limit, met
    assert shortfall(Check("margin", 9.0, 10.0, "dB", False)) == -1.0  # a lower limit, missed


def _record(seed: int, error_mm: float, margin_mpa: float, skip_margin: bool = False):
    checks = [Check("tracking error", error_mm, 5.0, "mm", error_mm <= 5.0)]
    if not skip_margin:
        checks.append(Check("pressure margin", margin_mpa, 0.0, "MPa", margin_mpa >= 0.0))
    return seed, checks


def test_tally_counts_each_requirement_and_names_the_worst_record():
    results = [_record(1, 3.0, 0.5), _record(2, 5.5, 0.2), _record(3, 4.0, -0.1), _record(4, 4.5, 0.1, skip_margin=True)]
    cert = tally([], results, target=0.5, confidence=0.95, records_asked=4)
    by_name = {t.requirement: t for t in cert.tallies}
    err = by_name["tracking error"]
    assert (err.passed, err.records, err.worst_seed, err.worst_value) == (3, 4, 2, 5.5)
    margin = by_name["pressure margin"]
    # record 4 never measured the margin (its simulation stopped): it counts as failed
    assert (margin.passed, margin.records) == (2, 4)
    assert cert.every.requirement == EVERY_REQUIREMENT and cert.every.passed == 1
    assert cert.every.lower_bound == pytest.approx(clopper_pearson_lower(1, 4))
    assert not cert.passed


def test_a_failed_static_check_fails_the_certification_whatever_the_records():
    results = [_record(s, 1.0, 1.0) for s in range(60)]
    ok = tally([Check("gain margin", 12.0, 10.0, "dB", True)], results, 0.9, 0.95, 60)
    bad = tally([Check("gain margin", 9.0, 10.0, "dB", False)], results, 0.9, 0.95, 60)
    assert ok.passed and not bad.passed
    assert ok.every.lower_bound == pytest.approx(0.05 ** (1 / 60))


def _checks_of_seed(seed: int) -> list[Check]:
    """A design that fails on every fifth record (a module-level function: Dask pickles it)."""
    error = 6.0 if seed % 5 == 0 else 2.0 + 0.01 * seed
    return [Check("tracking error", error, 5.0, "mm", error <= 5.0)]


def test_early_stop_is_cut_back_to_the_deciding_record():
    seeds = list(range(1, 51))  # 49 of 50 needed: the second failure (seed 10) decides
    cert = certify([], _checks_of_seed, seeds, target=0.90)
    assert cert.stopped_early and cert.seeds == list(range(1, 11))
    assert cert.every.passed == 8 and not cert.passed
    full = certify([], _checks_of_seed, seeds, target=0.90, stop_early=False)
    assert full.seeds == seeds and full.every.passed == 40 and not full.stopped_early


def test_duplicate_seeds_are_refused():
    with pytest.raises(ValueError, match="distinct"):
        certify([], _checks_of_seed, [1, 2, 2] + list(range(3, 40)))


def test_the_answer_does_not_depend_on_the_number_of_workers():
    seeds = list(range(1, 51))
    serial = certify([], _checks_of_seed, seeds, target=0.90)
    parallel = certify([], _checks_of_seed, seeds, target=0.90, workers=2)
    assert parallel.as_dict() == serial.as_dict()
    assert math.isfinite(parallel.every.lower_bound)


def test_local_workers_are_forked_without_a_cluster():
    """Local workers are forked from this process (they inherit its imports and the design's
    cached models), so several certifications in a row need no shared cluster."""
    seeds = list(range(1, 31))
    serial = certify([], _checks_of_seed, seeds, target=0.90, stop_early=False)
    with shared_workers(2) as address:
        assert address is None
        forked = certify([], _checks_of_seed, seeds, target=0.90, workers=2, scheduler=address, stop_early=False)
    assert forked.as_dict() == serial.as_dict()


def test_certifications_can_share_one_local_cluster(monkeypatch):
    """Where workers cannot be forked (no fork, or inside a Dask worker), studies.demo certifies
    three designs on one local Dask cluster (shared_workers) instead of three."""
    import optimize.certify as certify_module

    monkeypatch.setattr(certify_module, "_can_fork", lambda: False)
    seeds = list(range(1, 31))
    serial = certify([], _checks_of_seed, seeds, target=0.90, stop_early=False)
    with shared_workers(1) as none:
        assert none is None
    with shared_workers(2) as address:
        assert isinstance(address, str) and address.startswith("tcp://")
        first = certify([], _checks_of_seed, seeds, target=0.90, workers=2, scheduler=address, stop_early=False)
        second = certify([], _checks_of_seed, seeds, target=0.90, workers=2, scheduler=address, stop_early=False)
    assert first.as_dict() == second.as_dict() == serial.as_dict()
