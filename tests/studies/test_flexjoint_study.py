"""The flexible-joint study end to end, in its quick form (one point a front, short records):
every file written, every point verified or marked, Table 5.1's numbers beside hyde's, resumable
to identical bytes, and the design-review notebook executes on the same results.

Source of the rig's numbers: seeds/001_7f3e0f2b8837aec4.txt, Table 5.1.
"""
from pathlib import Path

import pandas as pd
import pytest

from notebook_runner import execute_notebook, images
from studies import cli, flexjoint_study

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """One quick study shared by the module: HYDE_RESULTS-style base folder holding flexjoint/."""
    base = tmp_path_factory.mktemp("flexjoint-study")
    assert flexjoint_study.main(["--quick", "--out", str(base / "flexjoint")]) == 0
    return base


def test_quick_study_writes_every_file(results):
    out = results / "flexjoint"
    for name in ("pareto.csv", "table_5_1.csv", "summary.md"):
        assert (out / name).is_file(), name
    for stem in [f"front_{f.name}" for f in flexjoint_study.FRONTS] + ["bode", "traces"]:
        assert (out / f"{stem}.png").stat().st_size > 0 and (out / f"{stem}.svg").stat().st_size > 0, stem
    summary = (out / "summary.md").read_text()
    assert "Table 5.1" in summary and "What differs, honestly" in summary


def test_pareto_csv_columns_and_points(results):
    df = pd.read_csv(results / "flexjoint" / "pareto.csv")
    assert list(df.columns[:len(flexjoint_study.COLUMNS)]) == flexjoint_study.COLUMNS
    assert any(c.startswith("check.amplitude_error_at_the_joint_resonances") for c in df.columns)
    assert any(c.startswith("x.valve_no_load_flow_m3_s") for c in df.columns)
    assert sorted(df["front"]) == sorted(f.name for f in flexjoint_study.FRONTS)
    assert set(df["point"]) <= {"on front", "dominated", "failed"}
    # a point is on the front only if it solved and verified; any other has a reason
    on = df["point"] != "failed"
    assert (df.loc[on, "solved"] & df.loc[on, "verified"]).all()
    assert (df.loc[~on, "reason"].fillna("") != "").all()
    # the quick points (10 Hz with the dead zone, 15 Hz for the ideal motor) are expected to verify:
    # both pass in hyde's full-length verification, so a failure here is a regression
    assert on.all(), df[["front", "epsilon", "reason"]]
    # the objective column is the hydraulic power the design's own numbers give: P_s Q_r
    assert (df["power_kw"] - df["supply_pressure_bar"] * 1e5 * df["valve_flow_cm3_s"] * 1e-6 / 1e3).abs().max() < 1e-9


def test_table_5_1_comparison(results):
    df = pd.read_csv(results / "flexjoint" / "table_5_1.csv")
    assert list(df.columns) == flexjoint_study.TABLE_COLUMNS
    assert set(df["frequency_hz"]) == {5.0, 10.0, 15.0}
    rig = df.dropna(subset=["rig_mse_v2"]).set_index(["frequency_hz", "case"])["rig_mse_v2"]
    # seeds/001 Table 5.1, MSE [V^2] over 1.4-2.0 s: compensator 1 and (s + 15.71)/(0.8 s), exact copies
    assert rig[(5.0, "thesis hardware, not compensated (1)")] == 0.162
    assert rig[(10.0, "thesis hardware, (s + 15.71)/(0.8 s)")] == 0.321
    assert rig[(15.0, "thesis hardware, not compensated (1)")] == 0.238
    hyde = df[df["case"].str.startswith("hyde")]
    assert len(hyde) == 3 * len(flexjoint_study.FRONTS)
    assert (hyde[["hyde_mse_v2_dead_zone", "hyde_mse_v2_no_dead_zone"]] > 0).all().all()
    # hyde's designs reproduce the signal better than the thesis's compensated rig (same model, same signal)
    thesis = df[df["case"] == "thesis hardware, (s + 15.71)/(0.8 s)"].set_index("frequency_hz")["hyde_mse_v2_dead_zone"]
    ideal = df[df["case"].str.startswith("hyde ideal-motor")].set_index("frequency_hz")["hyde_mse_v2_dead_zone"]
    assert (ideal < thesis).all()


def test_a_dead_zone_inverse_reaches_15_hz_with_the_dead_zone(results):
    """Issue "Calibrate models ...", item 3: the top of the thesis's 5-15 Hz range (sec. 1) with
    the motor's 1.3 bar dead zone on, which the compensator without an inverse does not reach
    (the peak-pressure rows at 15 Hz, zeta 0.05 and the dead band at 5 Hz, zeta 0.2 conflict):
    with a dead-zone inverse whose band estimate is off by up to 25 %, verified at both ends of
    that estimate in the nonlinear loop."""
    df = pd.read_csv(results / "flexjoint" / "pareto.csv")
    point = df[(df["front"] == "dead_zone_inverse") & (df["epsilon"] == 15.0)].iloc[0]
    assert point["solved"] and point["verified"], point.get("reason")
    assert point["power_kw"] < 7.78  # the thesis's hardware, Tables 4.1-4.2 at 86.25 bar


def test_the_study_shows_the_rig_calibrated_to_table_5_1(results):
    """seeds/001 Table 5.1: on the rig (s + 15.71)/(0.8 s) raised the MSE at 5 / 10 / 15 Hz (0.162 ->
    0.240, 0.253 -> 0.321, 0.238 -> 0.276 V^2).  The study's calibration.csv holds the 12 cases with
    the fitted model beside them, and the fitted model (with the motor's stiction) is flat at 5 Hz
    (within the data's assumed sigma, 0.015 V^2) and still lowers the MSE with compensation at 10 and
    15 Hz: the direction the calibration cannot give (docs/calibration.md says why)."""
    df = pd.read_csv(results / "flexjoint" / "calibration.csv")
    assert list(df.columns) == flexjoint_study.CALIBRATION_COLUMNS and len(df) == 12
    for f in (5.0, 10.0, 15.0):
        at = df[df["frequency_hz"] == f].set_index("compensator_zero_1_s")
        assert at.loc[15.71, "rig_mse_v2"] > at.loc[0.0, "rig_mse_v2"]
        rise = at.loc[15.71, "fitted_mse_v2"] - at.loc[0.0, "fitted_mse_v2"]
        assert abs(rise) < 0.015 if f == 5.0 else rise < 0.0
    assert (df["fitted_mse_v2"] > 0).all() and (df["simulated_mse_v2"] > 0).all()
    assert "## The rig calibrated to Table 5.1" in (results / "flexjoint" / "summary.md").read_text()


def test_resume_gives_identical_csv(results, capsys):
    out = results / "flexjoint"
    before = {n: (out / n).read_bytes() for n in ("pareto.csv", "table_5_1.csv", "calibration.csv", "summary.md")}
    capsys.readouterr()
    assert cli.main(["study", "flexjoint", "--quick", "--out", str(out)]) == 0
    assert f"{len(flexjoint_study.FRONTS) + 1} already stored" in capsys.readouterr().out  # and the calibration
    for name, data in before.items():
        assert (out / name).read_bytes() == data, name


def test_design_review_notebook_executes(results):
    nb = execute_notebook("flexjoint_design_review.ipynb", results, timeout_s=600)
    assert len(images(nb)) >= 6  # two fronts, Bode, two designs' traces, Table 5.1 traces
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "PASS  amplitude error at the joint resonances" in text
