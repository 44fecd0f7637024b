"""hyde optimize smsp takes the study point's road (optimize.smsp_point.codesign_point): a design
that fails its certification is re-solved with the reserves the failed checks call for
(optimize.smsp_point.tightened_margins), warm-started from it, at most --margin-retries times, and
the retry is certified on records the first certification did not use; the exit code is the
verdict's and result.json records the seeds of both."""
import json
from types import SimpleNamespace
from unittest import mock

from design.contract.checks import Check
from design.systems.smsp import SMSPParams, paper_style_gains
from optimize import smsp_point
from optimize.smsp import DesignMargins
from studies import cli, smsp_app


def _outcome(problem, pump_w):
    p = SMSPParams(pump_power_w=pump_w)
    solve = SimpleNamespace(status="Solve_Succeeded", success=True, iterations=10, wall_time_s=0.1, objective=pump_w / 1e3,
                            at_bounds=[], constraints=[], diagnosis="", values={"pump_power_w": pump_w},
                            bound_multipliers={}, violated=[])
    return SimpleNamespace(solve=solve, params=p, gains=paper_style_gains(p), attempts=["stub"], problem=problem,
                           outputs={})


def _certification(passed, duty, records):
    short = Check("load pressure below Ps (payload 22 kN), smallest margin", -0.3, 0.0, "MPa", False)
    every = SimpleNamespace(passed=records if passed else 0, lower_bound=0.95 if passed else 0.0)
    return SimpleNamespace(passed=passed, static=[], worst_checks=[] if passed else [short], traces={}, tallies=[],
                           seeds=list(range(duty.verify_seed, duty.verify_seed + records)), every=every,
                           worst_seed=None, lines=lambda: ["stub certification"], summary=lambda: "stub",
                           as_dict=lambda: {"passed": passed})


def _run(tmp_path, verdicts, argv):
    calls, certified_on = [], []

    def fake_optimize(problem, options, initial=None, fallback_exact=True):
        calls.append((problem.margins, initial))
        return _outcome(problem, 20e3 + 1e3 * len(calls))

    def fake_certify(p, gains, structure, req, duty, records, **kw):
        certified_on.append(duty.verify_seed)
        return _certification(next(verdicts), duty, records)

    with mock.patch.object(smsp_point, "optimize", fake_optimize), \
            mock.patch.object(smsp_point, "certify_design", fake_certify), \
            mock.patch.object(smsp_app, "result_dict", lambda outcome, *a, **k: {"pump_w": outcome.params.pump_power_w,
                                                                               "margins": outcome.problem.margins.supply_reserve_pa}):
        code = cli.main(["optimize", "smsp", "--out", str(tmp_path), "--records", "50", "--workers", "1", *argv])
    return code, calls, certified_on


def test_a_failed_certification_is_re_solved_warm_with_a_larger_supply_reserve_on_unseen_records(tmp_path, capsys):
    code, calls, certified_on = _run(tmp_path, iter([False, True]), [])
    out = capsys.readouterr().out
    assert code == 0 and len(calls) == 2
    assert calls[0][1] is None and calls[1][1]["pump_power_w"] == 21e3  # warm start from the failed design
    assert calls[1][0].supply_reserve_pa == DesignMargins().supply_reserve_pa + 0.5e6
    assert "re-solving from this optimum with" in out and "verdict: CERTIFIED (exit 0)" in out
    assert certified_on == [1001, 1051]  # the retry is certified on the 50 records after the first 50
    stored = json.loads((tmp_path / "result.json").read_text())
    assert stored["pump_w"] == 22e3 and stored["margins"] == 2.5e6
    assert stored["verdict"]["shaping_seeds"] == [1] + list(range(1001, 1051))
    assert stored["verdict"]["certification_seeds"] == list(range(1051, 1101))


def test_no_retry_when_asked_for_none(tmp_path, capsys):
    code, calls, certified_on = _run(tmp_path, iter([False]), ["--margin-retries", "0"])
    assert code == 1 and len(calls) == 1 and certified_on == [1001]
    assert "verdict: NOT CERTIFIED (exit 1)" in capsys.readouterr().out
