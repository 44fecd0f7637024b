"""The main job behind `make demo` runs and asserts its own result (README's first command)."""
import json

import pytest

from studies.demo import main

pytestmark = pytest.mark.slow  # make demo itself: a full solve and three certifications


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """make demo's main job, run once: (exit code, printed text, output directory)."""
    import contextlib
    import io

    out_dir, text = tmp_path_factory.mktemp("demo"), io.StringIO()
    with contextlib.redirect_stdout(text):
        code = main(out_dir)
    return code, text.getvalue(), out_dir


def test_demo_writes_its_outputs_and_verifies_the_optimum(demo):
    code, out, tmp_path = demo
    summary = json.loads((tmp_path / "summary.json").read_text())
    by_name = {d["design"]: d for d in summary["designs"]}
    assert code == 0, out
    assert (tmp_path / "tracking.png").stat().st_size > 10_000
    # the paper's eq. 11 feedback cannot meet 6.4 mm on the time-scaled records: the first record
    # decides it (README's transcript: 0/1), whatever the workers
    paper = by_name["paper design, eq. 11 feedback"]
    assert not paper["certified"] and paper["records_passed"] == 0 and paper["records"] == 1
    # the optimum is certified on every one of the 50 records (no early stop), and its verdict is printed
    optimum = by_name["co-designed optimum"]
    assert optimum["records"] == 50 and optimum["pump_power_kw"] < 60.0
    assert optimum["records_passed"] > paper["records_passed"]
    verdict = "certified" if optimum["certified"] else "NOT certified"
    assert f"co-designed optimum: {verdict} ({optimum['records_passed']}/50 records" in out
    stored = json.loads((tmp_path / "co-designed_optimum_feedforward.json").read_text())
    assert stored["certification"]["passed"] == optimum["certified"] and len(stored["certification"]["seeds"]) == 50


def test_the_demos_optimum_is_certified_on_all_50_records(demo):
    """Issue 12's goal: every one of 50 unseen records passes, so the exact one-sided 95 %
    Clopper-Pearson bound is 0.05 ** (1 / 50) = 0.942."""
    _, out, out_dir = demo
    optimum = {d["design"]: d for d in json.loads((out_dir / "summary.json").read_text())["designs"]}["co-designed optimum"]
    assert optimum["certified"] and optimum["records_passed"] == 50, out
    assert "co-designed optimum: certified (50/50 records, P(pass) >= 0.942" in out


def test_the_demos_stored_designs_pass_hyde_check(demo):
    """The project's regression test of the demo optimum and of the paper's 90 kW design on the API
    a user's baseline test uses (optimize.baseline.check, hyde check): the optimum's result file,
    checked as a baseline, still holds on its 50 records and the case solved again lands on it;
    the paper's design (given, not solved) still fails on the record that decided it."""
    from optimize.baseline import check

    _, _, out_dir = demo
    result = check(out_dir / "co-designed_optimum_feedforward.json", workers=2)
    assert result.ok, result.report
    paper = check(out_dir / "paper_design_feedback.json", workers=2)
    assert paper.ok, paper.report
    assert {d.name: d.new for d in paper.drifts}["verdict"] == "not certified"
