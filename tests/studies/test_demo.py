"""The main job behind `make demo` runs and asserts its own result (README's first command)."""
import json

import pytest

from studies.demo import main


@pytest.mark.slow  # make demo itself: a full solve and three certifications
def test_demo_writes_its_outputs_and_verifies_the_optimum(tmp_path, capsys):
    code = main(tmp_path)
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "summary.json").read_text())
    by_name = {d["design"]: d for d in summary["designs"]}
    assert code == 0, out
    assert (tmp_path / "tracking.png").stat().st_size > 10_000
    # the paper's eq. 11 feedback cannot meet 6.4 mm on the time-scaled records; the optimum holds on
    # every one of 50 unseen records: P(pass) >= 0.05 ** (1 / 50) = 0.942 at 95 % confidence
    assert not by_name["paper design, eq. 11 feedback"]["certified"]
    optimum = by_name["co-designed optimum"]
    assert optimum["certified"] and optimum["records_passed"] == optimum["records"] == 50
    assert optimum["pass_probability_lower_bound"] > 0.94
    assert optimum["pump_power_kw"] < 60.0
    assert "co-designed optimum: certified (50/50 records, P(pass) >= 0.942)" in out
    stored = json.loads((tmp_path / "co-designed_optimum_feedforward.json").read_text())
    assert stored["certification"]["passed"] and len(stored["certification"]["seeds"]) == 50
