"""Certification of an SMSP design: its verification on ``records`` unseen sea-state records."""
from __future__ import annotations

from functools import partial

from design.systems.smsp import SMSPParams
from optimize.certify import DEFAULT_CONFIDENCE, Certification, certify
from design.systems.smsp_checks import record_checks, static_checks


def _checks_of_record(p: SMSPParams, gains, structure: str, req, duty, seed: int):
    checks, _ = record_checks(p, gains, structure, req, duty.profile("verify", seed))
    return checks


def certify_design(p: SMSPParams, gains, structure: str, req, duty, records: int | None = None, *,
                   target: float | None = None, confidence: float = DEFAULT_CONFIDENCE, workers: int = 1,
                   scheduler: str | None = None, progress=None, stop_early: bool = True) -> Certification:
    """Static checks once, then every unseen record (``duty.verify_seeds(records)``, by default
    ``duty.verify_records`` of them) in the nonlinear closed loop at the lightest and heaviest
    payload; the worst record is simulated once more for its traces (``Certification.traces``,
    for the figure)."""
    seeds = duty.verify_seeds(duty.verify_records if records is None else records)
    cert = certify(static_checks(p, gains, structure, req), partial(_checks_of_record, p, gains, structure, req, duty),
                   seeds, target=target, confidence=confidence, workers=workers, scheduler=scheduler,
                   progress=progress, stop_early=stop_early)
    if cert.worst_seed is not None:
        cert.worst_checks, cert.traces = record_checks(p, gains, structure, req, duty.profile("verify", cert.worst_seed))
    return cert
