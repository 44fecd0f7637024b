"""hyde optimize smsp re-solves a design that fails its certification with the reserves the
failed checks call for (optimize.smsp_point.tightened_margins), warm-started from it, at most
--margin-retries times; result.json records the reserves of the design it keeps."""
import json
from types import SimpleNamespace
from unittest import mock

from design.systems.smsp import SMSPParams, paper_style_gains
from design.contract.checks import Check
from optimize.smsp import DesignMargins
from studies import cli, console, smsp_app


def _outcome(problem, pump_w):
    p = SMSPParams(pump_power_w=pump_w)
    solve = SimpleNamespace(status="Solve_Succeeded", success=True, iterations=10, wall_time_s=0.1, objective=pump_w / 1e3,
                            at_bounds=[], constraints=[], diagnosis="", values={})
    return SimpleNamespace(solve=solve, params=p, gains=paper_style_gains(p), attempts=["stub"], problem=problem)


def _certification(passed):
    short = Check("load pressure below Ps (payload 22 kN), smallest margin", -0.3, 0.0, "MPa", False)
    return SimpleNamespace(passed=passed, static=[], worst_checks=[] if passed else [short], traces={}, seeds=[1001],
                           worst_seed=None, lines=lambda: [], as_dict=lambda: {"passed": passed})


def test_a_failed_certification_is_re_solved_warm_with_a_larger_supply_reserve(tmp_path, capsys):
    calls = []

    def fake_optimize(problem, options, initial=None):
        calls.append((problem.margins, initial))
        return _outcome(problem, 20e3 + 1e3 * len(calls))

    verdicts = iter([False, True])
    with mock.patch.object(smsp_app, "optimize", fake_optimize), \
            mock.patch.object(smsp_app, "certify_design", lambda *a, **k: _certification(next(verdicts))), \
            mock.patch.object(console, "print_certification", lambda *a, **k: None), \
            mock.patch.object(smsp_app, "result_dict", lambda outcome, *a, **k: {"pump_w": outcome.params.pump_power_w,
                                                                               "margins": outcome.problem.margins.supply_reserve_pa}):
        code = cli.main(["optimize", "smsp", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0 and len(calls) == 2
    assert calls[0][1] is None and calls[1][1]["pump_power_w"] == 21e3  # warm start from the failed design
    assert calls[1][0].supply_reserve_pa == DesignMargins().supply_reserve_pa + 0.5e6
    assert "re-solving from this optimum with" in out
    assert json.loads((tmp_path / "result.json").read_text()) == {"pump_w": 22e3, "margins": 2.5e6}


def test_no_retry_when_asked_for_none(tmp_path, capsys):
    calls = []

    def fake_optimize(problem, options, initial=None):
        calls.append(initial)
        return _outcome(problem, 20e3)

    with mock.patch.object(smsp_app, "optimize", fake_optimize), \
            mock.patch.object(smsp_app, "certify_design", lambda *a, **k: _certification(False)), \
            mock.patch.object(console, "print_certification", lambda *a, **k: None), \
            mock.patch.object(smsp_app, "result_dict", lambda outcome, *a, **k: {}):
        code = cli.main(["optimize", "smsp", "--out", str(tmp_path), "--margin-retries", "0"])
    assert code == 1 and len(calls) == 1
