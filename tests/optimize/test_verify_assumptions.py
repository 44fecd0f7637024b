"""The verification checks what the optimiser assumed, not only what it was asked to meet.

The optimiser keeps the accumulator's pre-charge below the working pressure, the bladder's
pressure ratio within 4 and the pump's mean capacity above the mean demand (optimize.smsp
add_duty_constraints).  A stored design that breaks them must fail ``hyde verify`` by name:
before these checks, a copy of the baseline pre-charged to 20 MPa (above the 18.9 MPa the
21 MPa setting allows) passed, because the simulation extrapolated the gas law past empty and
the accumulator held -2.9 L of oil at a healthy pressure.

``hyde verify`` is run here on one unseen record with one worker (``run_verify_one_record``):
what is tested is which checks the verification makes, not how many records it takes.  Each
run simulates both payloads, a few seconds; the spoiled copies use a 20 s record
(tests/robustness/test_spoiled_designs.py explains why that is not a weaker record).
"""
from __future__ import annotations

import json
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from design.systems.smsp_checks import record_checks, static_checks
from design.systems.smsp_design import design_values
from design.systems.smsp_system import SYSTEM, case_of
from optimize.result_file import write_json_atomic
from optimize.smsp_result import load_result
from optimize.system_run import Design, result_data
from studies import system_app
from studies.cli import main

BASELINE = Path(__file__).parents[1] / "data" / "smsp_ss5_baseline.json"  # the SMSP's own format (b8a73f6)
CONTRACT_RESULT = Path(__file__).parents[1] / "data" / "smsp_demo_optimum.json"  # hyde demo's, on the contract
SHORT_RECORD_S = 20.0
LIGHT, HEAVY = "payload 0 kN", "payload 22 kN"
STATIC_RULES = ("bladder pressure ratio (p_max <= 4 p0)", "pre-charge below the supply setting (p0 <= 0.9 Ps)")


def record_names(label: str) -> set[str]:
    return {f"accumulator never empty ({label})", f"pre-charge below the lowest working pressure ({label})",
            f"pump capacity over the record ({label})"}


def spoiled_copy(tmp_path: Path, **design_values) -> Path:
    """The baseline result file with some design values changed, verified on a 20 s record."""
    data = json.loads(BASELINE.read_text())
    for name, value in design_values.items():
        data["design"][name]["value"] = value
    data["duty"]["verify_duration_s"] = SHORT_RECORD_S
    path = tmp_path / "spoiled.json"
    path.write_text(json.dumps(data))
    return path


def run_verify_one_record(path: Path, capsys) -> tuple[int, str]:
    """``hyde verify`` (the one path's, studies.system_app.run_verify) of the design in ``path``, an
    SMSP result of the format before the contract, on its first unseen record: (exit code,
    standard output)."""
    p, gains, structure, req, duty, _ = load_result(path)
    case = case_of(p, req, duty, structure)
    contract = Path(tempfile.mkdtemp(prefix="hyde-verify-")) / (path.stem + "_contract.json")  # never in tests/data
    write_json_atomic(contract, result_data(SYSTEM, Design(SYSTEM.name, case, design_values(p, gains))))
    args = system_app.build_parser(SYSTEM, "hyde verify").parse_args(["--records", "1", "--target", "0.04",
                                                                      "--workers", "1"])
    code = system_app.run_verify(SYSTEM, contract, args)
    return code, capsys.readouterr().out


def failed_names(out: str) -> set[str]:
    """The requirements the output reports as failed ('FAIL  <requirement>: ...')."""
    return {line.strip()[len("FAIL  "):].split(":")[0] for line in out.splitlines() if line.strip().startswith("FAIL  ")}


def test_the_baseline_still_passes_hyde_verify(capsys):
    """The stored baseline design, unmodified, meets every check, the new ones included (the
    output lists the record checks; of the static ones only those that fail)."""
    code, out = run_verify_one_record(BASELINE, capsys)
    assert code == 0, out
    assert not failed_names(out), out
    for name in (*record_names(LIGHT), *record_names(HEAVY)):
        assert f"PASS  {name}" in out
    p, gains, structure, req, _, _ = load_result(BASELINE)
    rules = {c.requirement: c.passed for c in static_checks(p, gains, structure, req) if c.requirement in STATIC_RULES}
    assert rules == dict.fromkeys(STATIC_RULES, True)


def test_precharge_above_the_working_pressure_fails_hyde_verify(tmp_path, capsys):
    """Pre-charged to 20 MPa, above 0.9 x the 21 MPa setting: the rule that needs no record
    fails, and on the record the accumulator empties (its oil goes below zero, the supply line
    decompresses), so the working pressure falls below the pre-charge for both payloads.  The
    bladder's ratio, 21 / 20, is fine."""
    code, out = run_verify_one_record(spoiled_copy(tmp_path, accumulator_precharge_pa=20e6), capsys)
    assert code == 1, out
    failed = failed_names(out)
    assert "pre-charge below the supply setting (p0 <= 0.9 Ps)" in failed
    for label in (LIGHT, HEAVY):
        assert {f"accumulator never empty ({label})", f"pre-charge below the lowest working pressure ({label})"} <= failed
    assert "bladder pressure ratio (p_max <= 4 p0)" not in failed


def test_an_accumulator_that_empties_fails_hyde_verify(tmp_path, capsys):
    """The smallest accumulator allowed (5 L) pre-charged to 12 MPa: every rule that needs no
    record holds (12 <= 18.9 MPa, ratio 1.75 <= 4), but the 5 L hold only 1.6 L of oil at the
    setting, and the record's demand at the lightest payload (which leaks most) drains them:
    the smallest oil volume is below zero."""
    path = spoiled_copy(tmp_path, accumulator_volume_m3=0.005, accumulator_precharge_pa=12e6)
    code, out = run_verify_one_record(path, capsys)
    assert code == 1, out
    failed = failed_names(out)
    assert not failed & set(STATIC_RULES)
    assert f"accumulator never empty ({LIGHT})" in failed

    p, gains, structure, req, duty, _ = load_result(path)
    checks, traces = record_checks(p, gains, structure, req, duty.profile("verify"), payloads_kg=(min(req.payloads_kg),))
    empty = next(c for c in checks if c.requirement == f"accumulator never empty ({LIGHT})")
    assert not empty.passed and empty.measured <= 0.0 and empty.unit == "L"
    assert empty.measured == pytest.approx(float(np.min(traces[LIGHT].accumulator_oil_m3)) * 1e3, rel=1e-12)


def test_a_result_file_missing_a_requirement_is_refused(tmp_path, capsys):
    """Exit 2 and one line naming the file and the field: the verification does not fall back
    on a default the file never stated."""
    data = json.loads(CONTRACT_RESULT.read_text())
    del data["requirements"]["heave_tolerance_m"]
    path = tmp_path / "incomplete.json"
    path.write_text(json.dumps(data))
    code = main(["verify", str(path)])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert captured.err.strip() == (f"hyde: error: {path}: [requirements] lacks heave_tolerance_m: a result file must "
                                    "state every field it was designed with")


def test_params_and_duty_may_still_take_their_defaults(tmp_path):
    """Only the requirements must be complete: a parameter or a duty field left out takes the
    dataclass's default, as before."""
    data = json.loads(BASELINE.read_text())
    del data["params"]["compensator_band_pa"]
    del data["duty"]["n_components"]
    path = tmp_path / "defaults.json"
    path.write_text(json.dumps(data))
    p, _, _, _, duty, _ = load_result(path)
    assert p.compensator_band_pa == 0.3e6 and duty.n_components == 40


def test_static_rules_measure_the_accumulator_against_the_setting():
    """The bladder ratio is Ps / p0 (limit 4) and the pre-charge rule p0 against 0.9 Ps; a
    pre-charge of a fifth of the setting breaks the first only."""
    p, gains, structure, req, _, _ = load_result(BASELINE)
    low = p.with_values(accumulator_precharge_pa=p.supply_pressure_pa / 5.0)
    rules = {c.requirement: c for c in static_checks(low, gains, structure, req) if c.requirement in STATIC_RULES}
    ratio, precharge = rules[STATIC_RULES[0]], rules[STATIC_RULES[1]]
    assert not ratio.passed and ratio.measured == pytest.approx(5.0) and ratio.limit == 4.0
    assert precharge.passed and precharge.limit == pytest.approx(0.9 * p.supply_pressure_pa / 1e6)


@pytest.mark.parametrize("shortfall_pa, passes", [(10.0, True), (1e3, False)])
def test_a_rule_on_its_bound_holds_to_the_solvers_tolerance(shortfall_pa, passes):
    """The optimiser leaves a rule it is pressed against within its feasibility tolerance, not
    exactly on it: 10 Pa short of 4 p0 >= Ps is the bound, 1 kPa short is a violation."""
    p, gains, structure, req, _, _ = load_result(BASELINE)
    for values in ({"accumulator_precharge_pa": (p.supply_pressure_pa - shortfall_pa) / 4.0},
                   {"accumulator_precharge_pa": 0.9 * p.supply_pressure_pa + shortfall_pa}):
        checks = static_checks(p.with_values(**values), gains, structure, req)
        verdicts = {c.requirement: c.passed for c in checks if c.requirement in STATIC_RULES}
        assert (verdicts[STATIC_RULES[0]] and verdicts[STATIC_RULES[1]]) is passes


def test_trace_records_the_accumulator_and_the_valves_draw():
    """The trace's oil volume is the state the supply pressure comes from, and the valves' draw
    closes the supply balance: d oil / dt = pump - valves.  The record checks' names do not
    depend on the record, so checks of many records can be gathered by name."""
    p, gains, structure, req, duty, _ = load_result(BASELINE)
    short = replace(duty, design_duration_s=10.0, verify_duration_s=10.0)
    light = (min(req.payloads_kg),)
    checks, traces = record_checks(p, gains, structure, req, short.profile("verify"), light)
    trace = traces[LIGHT]
    acc = p.accumulator()
    ps = np.array([float(acc.pressure_pa(v)) for v in trace.accumulator_oil_m3])
    np.testing.assert_allclose(ps, trace.supply_pressure_pa, rtol=1e-12)
    rate = np.gradient(trace.accumulator_oil_m3, trace.t_s)
    balance = trace.pump_flow_m3_s - trace.valve_supply_flow_m3_s
    # central differences of a 10 ms grid against the exact rate: 5 % of the flows' scale
    assert np.median(np.abs(rate - balance)) < 0.05 * np.max(np.abs(trace.valve_supply_flow_m3_s))
    assert np.all(trace.valve_supply_flow_m3_s > 0.0)  # the supply lands leak even when closed
    other, _ = record_checks(p, gains, structure, req, short.profile("design"), light)
    assert [c.requirement for c in checks] == [c.requirement for c in other]
    assert record_names(LIGHT) <= {c.requirement for c in checks}
