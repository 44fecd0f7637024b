"""The circuit-alternatives study (studies/smsp_circuits.py): its files, and its table with the
real co-design solve (one to two minutes on one core, 140 s with the machine shared; the only slow test here).

Paper figures: seeds/000_9d5aa348e19f5b2c.txt, abstract (line 5: 1.22 MW for Stewart designs,
"less than 100 kW" for the SMSP) and sec. 2.4 (line 73: 174 kW peak, 90 kW installed).
"""
import numpy as np
import pandas as pd
import pytest

from optimize.solve import SUCCESS_STATUSES
from studies.smsp_circuits import main, run

EXPECTED_COLUMNS = [
    "architecture", "key", "method", "n_actuators", "installed_power_kw", "lower_bound_kw", "installed_over_lower_bound",
    "rated_power_kw", "supply_pressure_mpa", "peak_flow_l_min", "mean_power_kw", "energy_per_hour_mj",
    "actuator_area_cm2", "bore_mm", "rod_mm", "valve_rated_flow_l_min", "accumulator_volume_l", "leakage_l_min",
    "time_scale", "notes",
]
QUICK_KEYS = ["stewart_rated", "stewart", "four_way_masts", "three_way_paper", "three_way_masts", "three_way_accumulator"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick")
    return out, run(out, quick=True)


def test_quick_study_writes_the_three_files_with_the_expected_columns(quick_run):
    out, code = quick_run
    assert code == 0
    for name in ("circuits.csv", "circuits.png", "circuits.svg", "summary.md"):
        assert (out / name).stat().st_size > 1000, name
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no temp file left behind
    df = pd.read_csv(out / "circuits.csv")
    assert list(df.columns) == EXPECTED_COLUMNS
    assert list(df["key"]) == QUICK_KEYS
    assert (df["time_scale"] == 0.5).all()
    np.testing.assert_allclose(df["energy_per_hour_mj"], df["mean_power_kw"] * 3.6, rtol=1e-12)  # kW x 3600 s, in MJ
    np.testing.assert_allclose(df["installed_over_lower_bound"], df["installed_power_kw"] / df["lower_bound_kw"],
                               rtol=1e-12)
    svg = (out / "circuits.svg").read_text()
    assert "installed hydraulic pump power [kW]" in svg and "lower bound" in svg


def test_summary_has_the_table_the_assumptions_and_the_gap(quick_run):
    out, _ = quick_run
    text = (out / "summary.md").read_text()
    df = pd.read_csv(out / "circuits.csv")
    for heading in ("## From 1.22 MW to under 100 kW", "## The paper's 174 kW", "## Assumptions"):
        assert heading in text
    assert text.count("\n| ") == len(df) + 1  # header + one line per architecture
    for name in df["architecture"]:
        assert f"| {name} |" in text
    assert f"{df.set_index('key').loc['stewart_rated', 'installed_power_kw']:,.0f} kW" in text


def test_main_takes_the_time_scale_and_quick_options(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--time-scale", "1", "--quick"]) == 0
    df = pd.read_csv(tmp_path / "circuits.csv")
    assert (df["time_scale"] == 1.0).all()
    printed = capsys.readouterr().out
    assert "time scale 1" in printed and "wrote" in printed


def test_a_time_scale_outside_the_profiles_range_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"time_scale = 5\.0 must be between 0\.1 and 2\.0"):
        main(["--out", str(tmp_path), "--time-scale", "5", "--quick"])


@pytest.mark.slow  # one full co-design solve
def test_full_study_with_the_co_designed_optimum(tmp_path, capsys):
    """One real co-design solve (optimize.smsp, one to two minutes).  The table's chain of the paper
    (abstract, sec. 2.2-2.4) holds with the optimum as the last step, the optimum is under the
    paper's "less than 100 kW" and above the physical lower bound, and the quasi-static bound
    agrees with it within 25 % (measured 2 % on the design record; it is not the optimum, see
    design.systems.circuits.three_way_accumulator_bound)."""
    assert run(tmp_path) == 0
    df = pd.read_csv(tmp_path / "circuits.csv").set_index("key")
    kw = df["installed_power_kw"]
    assert kw["stewart"] > kw["four_way_masts"] > kw["three_way_masts"] > kw["three_way_accumulator_codesign"]
    assert df["lower_bound_kw"].iloc[0] < kw["three_way_accumulator_codesign"] < 100.0
    assert kw["three_way_accumulator"] == pytest.approx(kw["three_way_accumulator_codesign"], rel=0.25)
    assert df.loc["three_way_accumulator_codesign", "accumulator_volume_l"] <= 114.0 + 1e-3
    assert df.loc["three_way_accumulator_codesign", "notes"].split(" (")[0] in SUCCESS_STATUSES
    assert "[6] three-way + accumulator: co-designing" in capsys.readouterr().out
