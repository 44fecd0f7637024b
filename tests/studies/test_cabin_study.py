"""The cabin study end to end in its quick form: files and columns, the reproduction against the
thesis, the designs verified or marked, resumable to identical CSV, and the notebook executes.

Source of the thesis's numbers: seeds/003_151758862a67d8c1.txt (Uzunoglu, KTH MSc thesis MMK
2016:13), sec. 5.  One quick run is shared by the module (about 2 minutes).
"""
import itertools
import math
from pathlib import Path

import pandas as pd
import pytest

from notebook_runner import execute_notebook, images
from studies import cabin_study, cli

ROOT = Path(__file__).resolve().parents[2]
CSVS = ("reproduction.csv", "designs.csv", "front_flow.csv", "front_delay.csv")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    base = tmp_path_factory.mktemp("cabin-study")
    assert cabin_study.main(["--quick", "--out", str(base / "cabin")]) == 0
    return base


def test_files_and_columns(results):
    out = results / "cabin"
    assert list(pd.read_csv(out / "reproduction.csv").columns) == cabin_study.REPRODUCTION_COLUMNS
    assert list(pd.read_csv(out / "designs.csv").columns) == cabin_study.DESIGN_COLUMNS
    for name in ("front_flow.csv", "front_delay.csv"):
        assert list(pd.read_csv(out / name).columns) == cabin_study.FRONT_COLUMNS
    for stem in ("damping_vs_frequency", "front_flow", "front_delay", "roll_rate_traces"):
        assert (out / f"{stem}.png").stat().st_size > 0 and (out / f"{stem}.svg").stat().st_size > 0
    assert "## (a) Reproduction" in (out / "summary.md").read_text()


def test_reproduction_follows_the_thesis(results):
    """Sec. 5: measured 63 / 48 / 19 / -6 % (80 ms); simulated 70 / 40 / 5 % (80 ms) and
    78 / 56 / 34 / 13 % (40 ms).  hyde's values are a model of a rig whose areas, inertia and
    controller pole the thesis leaves out: the trend is asserted tightly (falls with frequency,
    amplifies at 2 Hz and 80 ms, halving the delay helps at every frequency), the numbers within
    8 points of the thesis's simulation (its own simulation and measurement differ by up to 14
    points, 5 vs 19 % at 1.5 Hz), and every value below the pure-delay cap 1 - sin(w tau)."""
    df = pd.read_csv(results / "cabin" / "reproduction.csv")
    at = {(r.delay_ms, r.frequency_hz): r for r in df.itertuples()}
    for delay in (80, 40):
        sim = [at[delay, f].hyde_simulated for f in cabin_study.FREQUENCIES_HZ]
        assert all(a > b for a, b in itertools.pairwise(sim))
        for f in cabin_study.FREQUENCIES_HZ:
            assert at[delay, f].hyde_simulated < at[delay, f].pure_delay_bound
            if not math.isnan(at[delay, f].thesis_simulated):
                assert at[delay, f].hyde_simulated == pytest.approx(at[delay, f].thesis_simulated, abs=0.08)
    assert at[80, 2.0].hyde_simulated < 0 and at[80, 2.0].thesis_measured == -0.06
    assert all(at[40, f].hyde_simulated > at[80, f].hyde_simulated for f in cabin_study.FREQUENCIES_HZ)


def test_the_calibrated_rig_meets_the_measured_damping_within_5_points(results):
    """Sec. 5: measured 63 / 48 / 19 / -6 % at 80 ms.  The rig calibrated to them (hyde calibrate
    cabin: delay and valve gains, with the thesis's priors) meets every point within 5 points in the
    design model, the issue's tolerance, and so does the nonlinear simulation of the same controller
    on the fitted rig, reported beside it (worst 4.7 points, at 0.5 Hz, docs/calibration.md)."""
    df = pd.read_csv(results / "cabin" / "reproduction.csv")
    nominal = df[df["delay_ms"] == 80]
    assert len(nominal) == 4 and df[df["delay_ms"] == 40]["calibrated_linear"].isna().all()
    for r in nominal.itertuples():
        assert abs(r.calibrated_linear - r.thesis_measured) <= 0.05
        assert abs(r.calibrated_simulated - r.thesis_measured) <= 0.05
    assert "The rig calibrated to its measured damping" in (results / "cabin" / "summary.md").read_text()


def test_designs_without_and_with_compensator(results):
    """Without a compensator the targets are not met (the solver says so, and the best 1 Hz
    damping it can reach keeping every test positive stays below the 55 % target and below the
    pure-delay cap 51.8 %); with the disturbance feedforward every target is met, verified."""
    df = pd.read_csv(results / "cabin" / "designs.csv").set_index("design")
    targets = df.loc["hyde, no compensator (targets)"]
    assert targets["status"] != "Solve_Succeeded" and not targets["verified"]
    best = df.loc["hyde, no compensator (best 1 Hz)"]
    assert best["verified"] and best["damping_1_hz"] < 0.518
    ff = df.loc["hyde, disturbance feedforward"]
    assert ff["solved"] and ff["verified"]
    for f, target in zip(cabin_study.FREQUENCIES_HZ, cabin_study.TARGETS):
        assert ff[f"damping_{f:g}_hz"] >= target
    assert not df.loc["thesis", "verified"]  # 42.5 % at 1 Hz < 55 %


def test_fronts_mark_every_point(results):
    out = results / "cabin"
    for name in ("front_flow.csv", "front_delay.csv"):
        df = pd.read_csv(out / name)
        assert set(df["point"]) <= {"on front", "dominated", "failed"}
        assert (df.loc[df["point"] == "failed", "reason"].fillna("") != "").all()
        assert (df["point"] == "on front").any()
    delay = pd.read_csv(out / "front_delay.csv")
    ok = delay[delay["point"] != "failed"]
    # without prediction, no verified design beats the pure-delay cap at 1 Hz (REFERENCE.md)
    for r in ok[ok["compensator"] == "none"].itertuples():
        assert r.y < 1 - math.sin(2 * math.pi * r.x * 1e-3)


def test_stored_design_verifies_from_the_cli(results, capsys):
    """``hyde verify`` certifies a study design again through the cabin System (5 records and a 0.5
    target here, for time: test_cabin_certify.py tests the certification)."""
    path = results / "cabin" / "designs" / "feedforward-hydraulic-power" / "result.json"
    assert cli.main(["verify", str(path), "--records", "5", "--target", "0.5", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "CERTIFIED: 5/5 unseen records" in out and "disturbance feedforward" in out


def test_resume_gives_identical_csv(results, capsys):
    out = results / "cabin"
    before = {n: (out / n).read_bytes() for n in CSVS}
    assert cabin_study.main(["--quick", "--out", str(out)]) == 0
    assert "0 to compute" in capsys.readouterr().out
    assert {n: (out / n).read_bytes() for n in CSVS} == before


def test_design_review_notebook_executes(results):
    nb = execute_notebook("cabin_design_review.ipynb", results, timeout_s=600)
    assert len(images(nb)) >= 4  # damping vs frequency, traces, two fronts
