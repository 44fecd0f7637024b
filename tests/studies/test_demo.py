"""The main job behind `make demo` runs and asserts its own result (README's first command)."""
import json

from studies.demo import main


def test_demo_writes_its_outputs_and_verifies_the_optimum(tmp_path, capsys):
    code = main(tmp_path, max_time_s=200.0)
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "summary.json").read_text())
    by_name = {d["design"]: d for d in summary["designs"]}
    assert code == 0, out
    assert (tmp_path / "tracking.png").stat().st_size > 10_000
    # the paper's eq. 11 feedback cannot meet 6.4 mm on the time-scaled record; the optimum does
    assert not by_name["paper design, eq. 11 feedback"]["verified"]
    assert by_name["co-designed optimum"]["verified"]
    assert by_name["co-designed optimum"]["pump_power_kw"] < 60.0
    assert "co-designed optimum: verified" in out
