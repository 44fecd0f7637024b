"""The SMSP studies end to end, in their quick form (short records, few points): every file
written, every point verified or marked, resumable, deterministic, and the notebook executes."""
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from notebook_runner import execute_notebook, images
from studies import smsp_batch, smsp_design, smsp_pareto

pytestmark = pytest.mark.slow  # the quick Pareto, design and batch studies: about 40 minutes

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    base = tmp_path_factory.mktemp("smsp-studies")
    assert smsp_pareto.run(base / "smsp-pareto", quick=True) == 0
    # 0 only when the best start is certified (issue 12: not yet), 1 otherwise; every stage still runs
    assert smsp_design.run(base / "smsp-design", quick=True) in (0, 1)
    return base


def test_pareto_front_points_are_solved_verified_and_sloped(results):
    df = pd.read_csv(results / "smsp-pareto" / "pareto.csv")
    assert set(df["front"]) == {f.name for f in smsp_pareto.FRONTS}
    assert len(df) == smsp_pareto.QUICK_POINTS * len(smsp_pareto.FRONTS)
    assert set(df["point"]) <= {"on front", "dominated", "failed"}
    # every point carries a verdict and a reason when it failed
    assert df["verified"].notna().all()
    assert (df.loc[df["point"] == "failed", "reason"].fillna("") != "").all()
    # the second point of each chain is warm-started from the first
    assert list(df.groupby("front")["warm_start"].apply(list).map(lambda v: v[1])) == [True] * 3
    for name in ("pump_vs_accumulator", "pump_vs_tolerance", "energy_vs_pressure"):
        assert (results / "smsp-pareto" / f"front_{name}.png").stat().st_size > 10_000
        assert (results / "smsp-pareto" / f"front_{name}.svg").exists()
    text = (results / "smsp-pareto" / "summary.md").read_text()
    assert "Installed pump power against accumulator volume" in text


def test_pareto_tightening_the_tolerance_costs_pump_power(results):
    """Front (b): 12.8 mm then 9.6 mm; a tighter tolerance cannot make the optimum cheaper, and the
    multiplier slope (kW per mm) at a binding tolerance is <= 0."""
    df = pd.read_csv(results / "smsp-pareto" / "pareto.csv")
    b = df[df["front"] == "pump_vs_tolerance"].sort_values("epsilon")
    if b["solved"].all():
        assert b["objective"].iloc[0] >= b["objective"].iloc[1] - 1e-3 * b["objective"].iloc[1]
        assert (b["slope"] <= 1e-6).all()


def test_study_resumes_without_recomputing(results, capsys):
    before = (results / "smsp-pareto" / "pareto.csv").read_bytes()
    assert smsp_pareto.run(results / "smsp-pareto", quick=True) == 0
    out = capsys.readouterr().out
    assert (results / "smsp-pareto" / "pareto.csv").read_bytes() == before
    assert "6/6" in out or "6 of 6" in out or "stored" in out


def test_design_study_files_and_catalogue(results):
    d = results / "smsp-design"
    df = pd.read_csv(d / "design.csv")
    assert set(df["stage"]) >= {"start", "catalogue", "robust", "sensitivity"}
    assert (df["chosen"] == "best continuous").sum() == 1
    best = df[df["chosen"] == "best continuous"].iloc[0]
    assert best["solved"]
    cat = df[df["stage"] == "catalogue"]
    assert cat["catalogue_parts"].str.contains("ISO 3320").all()
    robust = df[df["stage"] == "robust"].iloc[0]
    assert robust["plants"] == 24  # quick: payload +10 % x bulk modulus 500 / 1000 MPa
    sens = pd.read_csv(d / "sensitivities.csv")
    assert list(sens["datum"]) == ["payload", "bulk modulus", "heave tolerance"]
    dofs = pd.read_csv(d / "other_dofs.csv")
    assert len(dofs) == 3
    for name in ("designs.png", "designs.svg", "summary.md", "best.json"):
        assert (d / name).exists(), name


def test_best_design_is_certified(results):
    df = pd.read_csv(results / "smsp-design" / "design.csv")
    assert df[df["chosen"] == "best continuous"].iloc[0]["verified"]


def test_best_design_result_file_verifies_from_the_cli(results):
    proc = subprocess.run([sys.executable, "-m", "studies.cli", "verify", str(results / "smsp-design" / "best.json")],
                          capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # the stored duty says how many records (the quick run's QUICK_RECORDS), and they all pass
    assert "CERTIFIED: 29/29 unseen records pass every requirement" in proc.stdout


def test_batch_reports_cases_it_cannot_meet(tmp_path):
    """Quick batch: sea state 5 destroyer at time scale 0.5 and sea state 6 carrier at time scale 1;
    a case whose heave exceeds the stroke is a row with the reason, not a crash, and no case ends
    "failed" (issue 12: every case a verdict)."""
    assert smsp_batch.run(tmp_path, quick=True) == 0
    df = pd.read_csv(tmp_path / "batch.csv").set_index("ship")
    assert len(df) == len(smsp_batch.QUICK_CASES)
    assert df.loc["destroyer", "outcome"] == "verified"
    assert df.loc["carrier", "outcome"] == "cannot be met"
    assert df.loc["carrier", "reason"].startswith("heave travel: the profile moves a mast")
    assert (tmp_path / "batch.png").exists() and (tmp_path / "summary.md").exists()


def test_design_review_notebook_executes(results):
    nb = execute_notebook("smsp_design_review.ipynb", results)
    assert len(images(nb)) >= 6  # three fronts, designs, traces, Bode/Nyquist x 2
