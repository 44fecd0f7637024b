"""Certification of a design over unseen records: a Monte-Carlo verification with an exact bound.

A design verified on one random record says little about the next record of the same duty.
Certification runs the verification on ``records`` records that the optimiser never saw and,
for every requirement, counts the records that passed, keeps the worst record and its value,
and gives the exact (Clopper-Pearson) one-sided lower confidence bound on the probability that
a record of the duty passes.  The design is *certified* when the bound for "every requirement
on the same record" clears ``target``; the bound of each requirement alone is reported beside it
so a failure names what to change.

The verdict depends only on the records and the tolerances, never on the clock or on how many
workers ran: records are evaluated in seed order, and an early stop (the target can no longer be
reached) is cut back to the first record at which that became certain.

Shared by every system: a system supplies the checks that need no record (margins, poles,
design rules) and a picklable function ``record_checks(seed) -> list[Check]``.
"""
from __future__ import annotations

from contextlib import contextmanager

import math
from dataclasses import asdict, dataclass, field
from typing import Callable, Sequence

from design.contract.checks import Check, relative_shortfall, shortfall  # noqa: F401  (re-exported)

DEFAULT_RECORDS = 50
QUICK_RECORDS = 29  # the fewest that can show 0.9 at 95 % (records_needed(0.9)): the studies' --quick runs
DEFAULT_TARGET = 0.94  # 50 of 50 records give 0.942: every record of the default count must pass
QUICK_TARGET = 0.90  # the default where the records cannot show DEFAULT_TARGET (fewer than 49: a --quick run)
DEFAULT_CONFIDENCE = 0.95
EVERY_REQUIREMENT = "every requirement on the same record"


def clopper_pearson_lower(passed: int, records: int, confidence: float = DEFAULT_CONFIDENCE) -> float:
    """Exact one-sided lower bound on a pass probability from ``passed`` of ``records`` trials.

    The largest p with P(X >= passed | p) <= 1 - confidence, i.e. the (1 - confidence)
    quantile of Beta(passed, records - passed + 1); 0 when nothing passed.  With all of n passed
    it is (1 - confidence)^(1/n): 50 of 50 gives 0.942 at 95 %.
    """
    if not (isinstance(records, int) and records >= 1):
        raise ValueError(f"records = {records!r} must be a positive integer")
    if not (isinstance(passed, int) and 0 <= passed <= records):
        raise ValueError(f"passed = {passed!r} must be an integer from 0 to records = {records}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence = {confidence!r} must lie strictly between 0 and 1")
    if passed == 0:
        return 0.0
    from scipy.stats import beta  # imported here: the command line's --help needs only the defaults

    return float(beta.ppf(1.0 - confidence, passed, records - passed + 1))


def records_needed(target: float, confidence: float = DEFAULT_CONFIDENCE) -> int:
    """Fewest records that can certify ``target`` (all of them passing)."""
    check_target(target, confidence)
    return max(1, math.ceil(math.log(1.0 - confidence) / math.log(target)))


def passes_needed(records: int, target: float, confidence: float = DEFAULT_CONFIDENCE) -> int:
    """Fewest passed records out of ``records`` whose lower bound clears ``target``.

    Raises ValueError naming the record count when even all of them passing cannot clear it.
    """
    check_target(target, confidence)
    if clopper_pearson_lower(records, records, confidence) < target:
        raise ValueError(f"records = {records} cannot certify a pass probability of {target:g} at {confidence:.0%} "
                         f"confidence even if all pass; allowed: at least {records_needed(target, confidence)} records")
    lo, hi = 1, records  # lower bound is increasing in passed: bisect for the least that clears
    while lo < hi:
        mid = (lo + hi) // 2
        if clopper_pearson_lower(mid, records, confidence) >= target:
            hi = mid
        else:
            lo = mid + 1
    return lo


def default_target(records: int, confidence: float = DEFAULT_CONFIDENCE) -> float:
    """The target a certification on ``records`` records is judged against when none is named:
    :data:`DEFAULT_TARGET` where the records can show it (49 or more at 95 %, all passing),
    :data:`QUICK_TARGET` where they cannot (a study's --quick run of :data:`QUICK_RECORDS`)."""
    return DEFAULT_TARGET if records >= records_needed(DEFAULT_TARGET, confidence) else QUICK_TARGET


def check_target(target: float, confidence: float) -> None:
    """Refuse a target or confidence outside (0, 1), naming the field."""
    if not (isinstance(target, (int, float)) and 0.0 < target < 1.0):
        raise ValueError(f"target = {target!r} must lie strictly between 0 and 1 (a pass probability)")
    if not (isinstance(confidence, (int, float)) and 0.0 < confidence < 1.0):
        raise ValueError(f"confidence = {confidence!r} must lie strictly between 0 and 1")


@dataclass
class RequirementTally:
    """One requirement over the records: how many passed, the worst record, the bound."""

    requirement: str
    unit: str
    limit: float
    records: int
    passed: int
    worst_seed: int | None
    worst_value: float
    worst_where: str
    lower_bound: float

    def line(self) -> str:
        """One line: PASS/FAIL, records passed, the bound and the worst record."""
        worst = f"worst {self.worst_value:.4g} {self.unit} (limit {self.limit:.4g}) on record {self.worst_seed}"
        if self.worst_where:
            worst += f" at {self.worst_where}"
        return (f"{'PASS' if self.passed == self.records else 'FAIL'}  {self.requirement}: {self.passed}/{self.records} "
                f"records, P(pass) >= {self.lower_bound:.3f}; {worst}")


@dataclass
class Certification:
    """The verdict over unseen records, and everything behind it."""

    target: float
    confidence: float
    records_asked: int
    seeds: list[int]
    static: list[Check]
    tallies: list[RequirementTally]
    every: RequirementTally
    stopped_early: bool = False
    worst_checks: list = field(default_factory=list)  # the worst record's checks, set by the system
    traces: dict = field(default_factory=dict)  # the worst record's traces, label -> system Trace

    @property
    def passed(self) -> bool:
        """True when every static check passes and the joint bound clears the target."""
        return all(c.passed for c in self.static) and self.every.lower_bound >= self.target

    @property
    def worst_seed(self) -> int | None:
        """Seed of the record whose worst check is furthest beyond its limit (None: no record)."""
        return self.every.worst_seed

    @property
    def failed(self) -> list:
        """Failed static checks and the tallies of requirements some record failed."""
        return [c for c in self.static if not c.passed] + [t for t in self.tallies if t.passed < t.records]

    def summary(self) -> str:
        """The verdict in one line: records passed, the bound, the target."""
        verdict = "CERTIFIED" if self.passed else "NOT CERTIFIED"
        early = f" (stopped after {len(self.seeds)} of {self.records_asked}: the target can no longer be met)" \
            if self.stopped_early else ""
        return (f"{verdict}: {self.every.passed}/{self.every.records} unseen records pass every requirement{early}; "
                f"P(pass) >= {self.every.lower_bound:.3f} at {self.confidence:.0%} confidence (target "
                f"{self.target:g})")

    def lines(self) -> list[str]:
        """The summary, the failed static checks and one line per requirement."""
        out = [self.summary()]
        out += [c.line() for c in self.static if not c.passed]
        out += [t.line() for t in self.tallies]
        return out

    def as_dict(self) -> dict:
        """Numbers only, for result.json: the verdict, the seeds, every tally and static check."""
        return {"passed": self.passed, "target": self.target, "confidence": self.confidence,
                "records_asked": self.records_asked, "records": len(self.seeds), "seeds": list(self.seeds),
                "stopped_early": self.stopped_early, "every_requirement": asdict(self.every),
                "static_checks": [asdict(c) for c in self.static], "requirements": [asdict(t) for t in self.tallies]}


def _tally(name: str, per_record: list[tuple[int, Check | None]], confidence: float) -> RequirementTally:
    """``per_record``: (seed, the record's worst check of this requirement, or None if absent)."""
    n = len(per_record)
    present = [(s, c) for s, c in per_record if c is not None]
    passed = sum(1 for _, c in present if c.passed)
    seed, worst = min(present, key=lambda sc: shortfall(sc[1]))
    return RequirementTally(name, worst.unit, worst.limit, n, passed, seed, worst.measured, worst.where,
                            clopper_pearson_lower(passed, n, confidence))


def tally(static: list[Check], results: Sequence[tuple[int, list[Check]]], target: float, confidence: float,
          records_asked: int) -> Certification:
    """The certification of records already checked, in the order given.

    A requirement that a record does not report (the simulation stopped before it could be
    measured) counts as failed on that record.
    """
    names = list(dict.fromkeys(c.requirement for _, checks in results for c in checks))
    missing = lambda name: Check(name, math.nan, math.nan, "", False, "not reached on this record")  # noqa: E731
    tallies = []
    for name in names:
        rows = []
        for seed, checks in results:
            mine = [c for c in checks if c.requirement == name] or [missing(name)]
            rows.append((seed, min(mine, key=shortfall)))
        tallies.append(_tally(name, rows, confidence))
    every_rows = []
    for seed, checks in results:
        complete = {c.requirement for c in checks} >= set(names)
        worst = min(checks, key=relative_shortfall) if checks else missing(EVERY_REQUIREMENT)
        every_rows.append((seed, Check(EVERY_REQUIREMENT, relative_shortfall(worst), 0.0, "of its limit",
                                       complete and all(c.passed for c in checks), worst.requirement)))
    if every_rows:
        every = _tally(EVERY_REQUIREMENT, every_rows, confidence)
    else:
        every = RequirementTally(EVERY_REQUIREMENT, "", math.nan, 0, 0, None, math.nan, "", 0.0)
    return Certification(target, confidence, records_asked, [s for s, _ in results], list(static), tallies, every)


def decided_failure(results: Sequence[tuple[int, list[Check]]], records: int, needed: int) -> int | None:
    """Index (1-based count) of the first record after which the joint target is out of reach."""
    failures = 0
    for i, (_, checks) in enumerate(results, start=1):
        if not checks or not all(c.passed for c in checks):
            failures += 1
            if records - failures < needed:
                return i
    return None


def certify(static: list[Check], record_checks: Callable[[int], list[Check]], seeds: Sequence[int], *,
            target: float | None = None, confidence: float = DEFAULT_CONFIDENCE, workers: int = 1,
            scheduler: str | None = None, progress: Callable[[str], None] | None = None,
            stop_early: bool = True) -> Certification:
    """Run ``record_checks`` on every seed (in order, on ``workers`` local Dask workers or the
    cluster at ``scheduler``) and tally them against ``target`` (default:
    :func:`default_target` of the record count).  With ``stop_early``, records stop being started
    once the target can no longer be met, and the tally is cut back to the record that decided
    it, so the answer is the same for any number of workers."""
    seeds = list(seeds)
    if len(set(seeds)) != len(seeds):
        raise ValueError("seeds must be distinct: a record counted twice is not independent evidence")
    target = default_target(len(seeds), confidence) if target is None else target
    needed = passes_needed(len(seeds), target, confidence)
    results: list[tuple[int, list[Check]]] = []
    cut, reported, every = None, 0, max(1, len(seeds) // 10)
    for batch in _evaluate_in_order(record_checks, seeds, workers, scheduler):
        results.extend(batch)
        cut = decided_failure(results, len(seeds), needed) if stop_early else None
        done = min(len(results), cut or len(results))
        if progress is not None and (done - reported >= every or cut is not None or done == len(seeds)):
            failed = sum(1 for _, checks in results[:done] if not (checks and all(c.passed for c in checks)))
            progress(f"{done}/{len(seeds)} records, {failed} failed")
            reported = done
        if cut is not None:
            break
    results = results[:cut] if cut is not None else results
    out = tally(static, results, target, confidence, len(seeds))
    out.stopped_early = cut is not None and cut < len(seeds)
    return out


def _evaluate_in_order(record_checks, seeds, workers: int, scheduler: str | None):
    """Yield lists of (seed, checks) in seed order, a batch of about ``workers`` at a time."""
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers = {workers!r} must be a positive integer")
    if workers == 1 and scheduler is None:
        for s in seeds:
            yield [(s, record_checks(s))]
        return
    if scheduler is None and _can_fork():
        yield from _forked_in_order(record_checks, seeds, workers)
        return
    client, owned = _client(workers, scheduler)
    futures = []
    try:
        futures = client.map(record_checks, seeds, pure=False)
        step = max(1, 2 * workers)
        for start in range(0, len(futures), step):
            chunk = futures[start:start + step]
            yield list(zip(seeds[start:start + step], client.gather(chunk)))
    finally:
        client.cancel(futures)
        if owned:
            cluster = client.cluster
            client.close()
            cluster.close()


def _can_fork() -> bool:
    """Whether local workers can be forked from this process: a platform with fork, and not a
    daemonic process (a Dask worker's), which may not have children."""
    import multiprocessing

    return "fork" in multiprocessing.get_all_start_methods() and not multiprocessing.current_process().daemon


def _fork_pool(workers: int):
    """A process pool of ``workers`` forked from this process (see :func:`_can_fork`)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))


def _forked_in_order(record_checks, seeds, workers: int):
    """:func:`_evaluate_in_order` on ``workers`` processes forked from this one.

    The first record runs here: it builds what the system caches for the design (the SMSP's
    closed loop), which the forked workers then inherit, with every module already imported,
    instead of each importing and building it again (a local Dask cluster takes seconds to
    start).  Results come back in seed order; leaving early cancels the records not started."""
    yield [(seeds[0], record_checks(seeds[0]))]
    rest = list(seeds[1:])
    if not rest:
        return
    pool = _fork_pool(min(workers, len(rest)))
    try:
        futures = [pool.submit(record_checks, s) for s in rest]
        step = max(1, 2 * workers)
        for start in range(0, len(futures), step):
            yield [(s, f.result()) for s, f in zip(rest[start:start + step], futures[start:start + step])]
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def scheduler_map(scheduler: str | None, workers: int = 1):
    """A ``map(function, *iterables)`` that runs on the cluster at ``scheduler``, else on
    ``workers`` processes forked from this one (the builtin ``map`` for one), and returns the
    results in order."""
    if scheduler is None:
        if workers == 1 or not _can_fork():
            return map

        def forked(function, *iterables):
            with _fork_pool(workers) as pool:
                return list(pool.map(function, *iterables))
        return forked

    def on_cluster(function, *iterables):
        client, _ = _client(1, scheduler)
        try:
            return client.gather(client.map(function, *iterables, pure=False))
        finally:
            client.close()
    return on_cluster


@contextmanager
def shared_workers(workers: int, scheduler: str | None = None):
    """The scheduler address to pass to several certifications in a row, so that they share one
    local cluster of ``workers`` processes instead of starting one each (its start and the
    workers' imports take seconds): yields ``scheduler`` when one is given; None for one worker
    (the certifications then run in this process) and wherever local workers can be forked
    (each certification forks its own, which costs milliseconds)."""
    if scheduler is not None or workers == 1 or _can_fork():  # forked workers need no cluster
        yield scheduler
        return
    client, _ = _client(workers, None)
    try:
        yield client.scheduler.address
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


def _client(workers: int, scheduler: str | None):
    """(client, owned): a client of the given scheduler, or of a new local cluster we own."""
    import distributed

    if scheduler is not None:
        try:
            return distributed.Client(scheduler, set_as_default=False), False
        except (OSError, TimeoutError) as exc:
            raise ConnectionError(f"cannot reach the Dask scheduler at scheduler = {scheduler!r}: {exc}") from exc
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=40)  # a free port: no clash
    return distributed.Client(cluster, set_as_default=False), True
