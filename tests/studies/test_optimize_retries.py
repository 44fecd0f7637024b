"""hyde optimize smsp takes the one path (optimize.system_run.design_and_certify): a design that
fails its certification is re-solved with the reserves the failed checks call for
(SMSPSystem.reserved_case, design.systems.smsp_reserves.tightened_margins), warm-started from it,
at most --margin-retries times, and the retry is certified on records the first certification did
not use; the exit code is the verdict's and result.json records the seeds of both.  The solve and
the certification are stubbed: what is tested is the SMSP's hook on the path."""
import json
from types import SimpleNamespace
from unittest import mock

from design.contract.checks import Check
from design.contract.constraints import ConstraintSet
from design.systems.smsp_design import DesignMargins
from design.systems.smsp_system import SYSTEM, SMSPSystem
from optimize import system_run
from optimize.solve import SolveOutcome
from studies import cli


def _design(system, case, pump_w):
    values = {**SYSTEM.initial_guess(SYSTEM.case()), "pump_power_w": pump_w}
    solve = SolveOutcome(status="Solve_Succeeded", success=True, iterations=10, wall_time_s=0.1, values=values,
                         objective=pump_w / 1e4)
    return system_run.Design(system.name, case, values, solve, ["stub"])


def _certification(passed, seeds):
    short = Check("load pressure below Ps (payload 22 kN), smallest margin", -0.3, 0.0, "MPa", False)
    every = SimpleNamespace(passed=len(seeds) if passed else 0, lower_bound=0.95 if passed else 0.0)
    return SimpleNamespace(passed=passed, static=[], worst_checks=[] if passed else [short], traces={}, tallies=[],
                           seeds=list(seeds), every=every, worst_seed=None, lines=lambda: ["stub certification"],
                           summary=lambda: "stub", as_dict=lambda: {"passed": passed})


def _run(tmp_path, verdicts, argv):
    calls, certified_on = [], []

    def fake_codesign(system, case, options=None, initial=None, fallback=True):
        calls.append((case.requirements, initial))
        return _design(system, case, 20e3 + 1e3 * len(calls))

    def fake_certify(system, case, values, records=None, *, seeds, **kw):
        certified_on.append(seeds[0])
        return _certification(next(verdicts), seeds)

    with mock.patch.object(system_run, "codesign", fake_codesign), \
            mock.patch.object(system_run, "certify_design", fake_certify), \
            mock.patch.object(system_run, "check_contract", lambda system, case: ConstraintSet()), \
            mock.patch.object(SMSPSystem, "refined_case", lambda self, case, design: None):
        code = cli.main(["optimize", "smsp", "--out", str(tmp_path), "--records", "50", "--workers", "1", *argv])
    return code, calls, certified_on


def test_a_failed_certification_is_re_solved_warm_with_a_larger_supply_reserve_on_unseen_records(tmp_path, capsys):
    code, calls, certified_on = _run(tmp_path, iter([False, True]), [])
    out = capsys.readouterr().out
    assert code == 0 and len(calls) == 2
    assert calls[0][1] is None and calls[1][1]["pump_power_w"] == 21e3  # warm start from the failed design
    # the load sat 0.3 MPa above the supply: the supply reserve grows by that and 0.2 MPa more
    assert calls[1][0].supply_reserve_pa == DesignMargins().supply_reserve_pa + 0.5e6
    assert "not certified: solving again with reserves supply_reserve_pa 2.5e+06;" in out
    assert "verdict: CERTIFIED (exit 0)" in out
    assert certified_on == [1001, 1051]  # the retry is certified on the 50 records after the first 50
    stored = json.loads((tmp_path / "result.json").read_text())
    assert stored["design"]["pump_power_w"]["value"] == 22e3 and stored["requirements"]["supply_reserve_pa"] == 2e6
    assert stored["design_reserves"] == {"supply_reserve_pa": 0.5e6}
    assert stored["verdict"]["shaping_seeds"] == [1] + list(range(1001, 1051))
    assert stored["verdict"]["certification_seeds"] == list(range(1051, 1101))


def test_no_retry_when_asked_for_none(tmp_path, capsys):
    code, calls, certified_on = _run(tmp_path, iter([False]), ["--margin-retries", "0"])
    assert code == 1 and len(calls) == 1 and certified_on == [1001]
    assert "verdict: NOT CERTIFIED (exit 1)" in capsys.readouterr().out
