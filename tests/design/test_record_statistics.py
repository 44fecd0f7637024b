"""Statistics of generated sea-state records (design.profiles.statistics).

The documented figures come from ``design/profiles/seastate.py`` ("Statistics
between records") and ``docs/sea_state_records.md``, measured on SS5 /
destroyer / time scale 0.5 over 200 seeds (150 s and 60 s records).  The
tests here use seeds 1-20 only (runtime), so every band is the documented
value with slack for a 20-seed sample; each band says where its slack comes
from.  Table values are re-typed from seeds/000_9d5aa348e19f5b2c.txt,
Table 1 (500-700 ft row, SS5: heave 3.1 ft, 0.10 g, pitch 2 deg).
"""

import math

import numpy as np
import pandas as pd
import pytest

from design.profiles import statistics as st
from design.profiles.seastate import sea_state_profile

FT = 0.3048
G = 9.80665
K = 0.5  # the project's default time scale
SS5_DESTROYER = dict(heave_m=3.1 * FT, heave_acc_mps2=0.10 * G / K ** 2, pitch_rad=math.radians(2.0))
SEEDS = range(1, 21)
L_M = 2.0  # SMSPParams().mast_spacing_m, asserted below so a change there is noticed

# The generator matches each unfaded peak to 1e-6 and rejects draws whose faded
# peak differs from the unfaded one by more than 1e-6, so the commanded peak is
# within about 2e-6 of the table.
CONTRACT_RTOL = 2e-6

# Documented spreads between seeds (200 seeds, 150 s records): coefficient of variation.
CV_150 = {"heave_peak_velocity_mps": 0.044, "supply_mean_flow_per_area_mps": 0.104,
          "supply_peak_flow_per_area_mps": 0.064}
# A sample CV of n = 20 has a relative standard error of about 1 / sqrt(2 (n - 1))
# = 16 % for normal data, more for the skewed distribution of a peak; ten disjoint
# 20-seed blocks of the 200 gave 0.030-0.067 (heave peak velocity), 0.079-0.124
# (mean flow) and 0.054-0.079 (peak flow).  So the band is the documented value
# times [0.5, 1.6], about three standard errors each way.
CV_BAND = (0.5, 1.6)

# Documented ratio of the seed-mean over 60 s records to that over 150 s records
# (200 seeds): mean supply flow 1.12, peak supply flow 1.00.  Per seed the ratio
# has a standard deviation of 0.14 (mean flow) and 0.08 (peak flow), so the mean of
# 20 seeds has a standard error of 0.031 and 0.017; the bands are about 2.5
# standard errors each way (ten 20-seed blocks gave 1.08-1.16 and 0.98-1.03).
MEAN_FLOW_RATIO_60_150 = (1.04, 1.20)
PEAK_FLOW_RATIO_60_150 = (0.95, 1.05)


@pytest.fixture(scope="module")
def stats_150():
    return st.record_statistics(5, "destroyer", K, SEEDS, 150.0, L_M)


@pytest.fixture(scope="module")
def stats_60():
    return st.record_statistics(5, "destroyer", K, SEEDS, 60.0, L_M)


def test_default_mast_spacing_is_the_smsp_model():
    assert st.default_mast_spacing_m() == L_M


def test_one_row_per_seed_with_si_columns(stats_60):
    assert list(stats_60.index) == list(SEEDS)
    assert stats_60.index.name == "seed"
    assert list(stats_60.columns) == list(st.COLUMNS)
    assert all(c.endswith(("_m", "_mps", "_mps2", "_rad", "_radps", "_radps2")) for c in st.COLUMNS)
    assert np.isfinite(stats_60.to_numpy()).all() and (stats_60.to_numpy() > 0.0).all()


@pytest.mark.parametrize("fixture", ["stats_60", "stats_150"])
def test_matched_peaks_equal_the_table_for_every_seed(fixture, request):
    df = request.getfixturevalue(fixture)
    np.testing.assert_allclose(df["heave_peak_m"], SS5_DESTROYER["heave_m"], rtol=CONTRACT_RTOL)
    np.testing.assert_allclose(df["heave_peak_acceleration_mps2"], SS5_DESTROYER["heave_acc_mps2"], rtol=CONTRACT_RTOL)
    np.testing.assert_allclose(df["pitch_peak_rad"], SS5_DESTROYER["pitch_rad"], rtol=CONTRACT_RTOL)
    summary = st.summarise(df)
    assert (summary.loc["cv", ["heave_peak_m", "heave_peak_acceleration_mps2", "pitch_peak_rad"]] < CONTRACT_RTOL).all()


@pytest.mark.parametrize("seed", [1, 2])
def test_matched_peaks_on_an_independent_grid(seed):
    """Densely sampled exact derivatives never exceed the table and come within 0.1 % of it."""
    profile = sea_state_profile(5, "destroyer", K, seed, 30.0)
    t = np.linspace(0.0, 30.0, 15_001)  # 2 ms: the fastest component has a period above 1.7 s
    x, _, a = profile.derivatives("heave", t)
    pitch = profile.position("pitch", t)
    # the sampled maximum of a sinusoid of period >= 1.7 s on a 2 ms grid is within
    # 1 - cos(pi * 2 ms / 1.7 s) = 7e-6 of the crest; 1e-3 leaves room for the sum
    for sampled, table in ((np.abs(x).max(), SS5_DESTROYER["heave_m"]),
                           (np.abs(a).max(), SS5_DESTROYER["heave_acc_mps2"]),
                           (np.abs(pitch).max(), SS5_DESTROYER["pitch_rad"])):
        assert table * (1.0 - 1e-3) < sampled <= table * (1.0 + CONTRACT_RTOL)


@pytest.mark.parametrize("column", sorted(CV_150))
def test_spread_between_seeds_lies_in_the_documented_band(stats_150, column):
    cv = st.summarise(stats_150).loc["cv", column]
    low, high = (f * CV_150[column] for f in CV_BAND)
    assert low < cv < high, f"{column}: CV {cv:.3f} outside [{low:.3f}, {high:.3f}]"


def test_mean_flow_spreads_more_than_the_peak_flow(stats_150):
    # documented 0.104 against 0.064, a factor 1.6; the ratio of two 20-seed CVs
    # has a relative standard error of about 25 %, so "larger" is over two standard
    # errors away (the ten 20-seed blocks of the 200 gave factors 1.23-2.1)
    cv = st.summarise(stats_150).loc["cv"]
    assert cv["supply_mean_flow_per_area_mps"] > cv["supply_peak_flow_per_area_mps"]


def test_short_records_ask_more_mean_flow(stats_60, stats_150):
    ratio = stats_60.mean() / stats_150.mean()
    low, high = MEAN_FLOW_RATIO_60_150
    assert low < ratio["supply_mean_flow_per_area_mps"] < high
    # the RMS velocity carries the same effect (documented 1.12 as well)
    assert low < ratio["heave_rms_velocity_mps"] < high
    low, high = PEAK_FLOW_RATIO_60_150
    assert low < ratio["supply_peak_flow_per_area_mps"] < high


def test_duration_effect_is_the_mean_of_record_statistics(stats_60):
    effect = st.duration_effect(5, "destroyer", K, [60.0, 20.0], [2, 1], L_M)
    assert list(effect.index) == [60.0, 20.0] and effect.index.name == "duration_s"
    pd.testing.assert_series_equal(effect.loc[60.0], stats_60.loc[[1, 2]].mean(), check_names=False)
    short = st.record_statistics(5, "destroyer", K, [1, 2], 20.0, L_M)
    pd.testing.assert_series_equal(effect.loc[20.0], short.mean(), check_names=False)


def test_statistics_are_reproducible(stats_60):
    again = st.record_statistics(5, "destroyer", K, [7, 3], 60.0, L_M)
    # same seed -> bit-identical numbers, whatever the other seeds in the call
    pd.testing.assert_frame_equal(again.loc[[3, 7]], stats_60.loc[[3, 7]], check_exact=True)


def test_mast_values_match_the_optimiser_duty_samples():
    from design.systems.smsp_design import DutySamples

    profile = sea_state_profile(5, "destroyer", K, 4, 60.0)
    dt = 0.02  # divides 60 s, so both grids hold the same 3001 times
    duty = DutySamples.from_profile(profile, dt, L_M)
    up = np.maximum(np.stack(duty.velocity), 0.0)
    supply = up.sum(axis=0)
    peaks = st.record_peaks(profile, L_M, dt_s=dt)
    assert peaks["supply_mean_flow_per_area_mps"] == pytest.approx(np.trapezoid(supply, duty.t_s) / 60.0, rel=1e-12)
    assert peaks["supply_peak_flow_per_area_mps"] == pytest.approx(supply.max(), rel=1e-12)
    assert peaks["mast1_peak_up_velocity_mps"] == pytest.approx(up[0].max(), rel=1e-12)
    assert peaks["mast2_peak_up_velocity_mps"] == pytest.approx(up[1].max(), rel=1e-12)


def test_default_sampling_is_converged():
    """At the default dt (1/50 of the fastest period) the sampled values are within 0.2 % of a 10x finer grid."""
    profile = sea_state_profile(5, "destroyer", K, 5, 30.0)
    coarse = st.record_peaks(profile, L_M)
    fine = st.record_peaks(profile, L_M, dt_s=st.default_dt_s(profile) / 10.0)
    for column in st.COLUMNS:
        # documented bound 1 - cos(pi / 50) = 0.2 % for a sampled peak; means converge faster
        assert coarse[column] == pytest.approx(fine[column], rel=2e-3), column


def test_summarise_on_known_numbers():
    df = pd.DataFrame({"q_mps": [1.0, 2.0, 3.0]}, index=pd.Index([1, 2, 3], name="seed"))
    s = st.summarise(df)["q_mps"]
    assert list(st.summarise(df).index) == list(st.SUMMARY_ROWS)
    assert (s["mean"], s["std"], s["min"], s["max"]) == (2.0, 1.0, 1.0, 3.0)
    assert s["cv"] == pytest.approx(0.5) and s["max_over_mean"] == pytest.approx(1.5)


@pytest.mark.parametrize("kwargs, message", [
    (dict(seeds=[]), r"seeds = \[\] is empty"),
    (dict(seeds=5), r"seeds = 5 must be a non-empty sequence of non-negative integers"),
    (dict(seeds=[1, -2]), r"seeds\[1\] = -2 must be a non-negative integer"),
    (dict(seeds=[1, 1]), r"seeds = \[1, 1\] repeats a seed"),
    (dict(seeds=[1], duration_s=-60.0), r"duration_s = -60.0 must be in \(0, 7200\] \[s\]"),
    (dict(seeds=[1], duration_s=9000.0), r"duration_s = 9000.0 must be in \(0, 7200\] \[s\]"),
    (dict(seeds=[1], mast_spacing_m=0.0), r"mast_spacing_m = 0.0 must be a positive finite number \[m\]"),
])
def test_bad_input_to_record_statistics(kwargs, message):
    with pytest.raises(ValueError, match=message):
        st.record_statistics(5, "destroyer", K, **kwargs)


@pytest.mark.parametrize("durations, seeds, message", [
    ([], [1], r"durations_s = \[\] is empty"),
    ([60.0, -1.0], [1], r"durations_s\[1\] = -1.0 must be in \(0, 7200\] \[s\]"),
    ([60.0], [], r"seeds = \[\] is empty"),
])
def test_bad_input_to_duration_effect(durations, seeds, message):
    with pytest.raises(ValueError, match=message):
        st.duration_effect(5, "destroyer", K, durations, seeds)


def test_bad_sample_interval():
    profile = sea_state_profile(5, "destroyer", K, 1, 30.0)
    with pytest.raises(ValueError, match=r"dt_s = -0.1 must be in \(0, 30\] \[s\]"):
        st.record_peaks(profile, L_M, dt_s=-0.1)


def test_summarise_rejects_an_empty_frame():
    with pytest.raises(ValueError, match="non-empty"):
        st.summarise(pd.DataFrame())
