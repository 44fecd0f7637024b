"""Tests of design.profiles.seastate against Table 1 of the ORNL SMSP paper.

Paper numbers are re-typed here from seeds/000_9d5aa348e19f5b2c.txt, Table 1,
independently of the CSV files the module reads, so a transcription slip in
either place shows up as a failure.
"""

import math

import casadi
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from design.profiles import seastate as ss

FT = 0.3048
G = 9.80665

# seeds/000_9d5aa348e19f5b2c.txt, Table 1: per sea state, per length band
# (<150, 150-250, 250-350, 350-500, 500-700, >700 ft):
# pitch [deg], pitch period [s], heave [ft], heave acceleration [g];
# per beam band (<50, 50-75, 75-105, >105 ft): roll [deg], roll period [s].
PITCH_PERIOD_S = (3.5, 4, 5, 6, 7, 8)
ROLL_PERIOD_S = (7.1, 11.5, 13.7, 14.8)
PAPER = {
    4: dict(pitch=(2, 2, 1, 1, 1, 1), heave=(2.2, 2.2, 2.2, 1.7, 1.3, 0.9),
            acc=(0.10, 0.10, 0.10, 0.08, 0.06, 0.04), roll=(7, 6, 6, 5)),
    5: dict(pitch=(3, 3, 2, 2, 2, 1), heave=(5.2, 5.2, 5.2, 4.3, 3.1, 2.1),
            acc=(0.17, 0.17, 0.17, 0.14, 0.10, 0.07), roll=(12, 10, 10, 9)),
    6: dict(pitch=(5, 4, 4, 3, 3, 2), heave=(15.0, 15.0, 15.0, 11.7, 8.9, 6.1),
            acc=(0.27, 0.27, 0.27, 0.21, 0.16, 0.11), roll=(19, 16, 15, 13)),
}
LENGTH_MID_FT = (100, 200, 300, 425, 600, 1000)
BEAM_MID_FT = (40, 60, 90, 150)
# Band index of each preset: destroyer 505 ft / 66 ft, frigate 453 ft / 45 ft,
# carrier 1092 ft / 134 ft (classes documented in the module).
PRESET_BANDS = {"destroyer": (4, 1), "frigate": (3, 0), "carrier": (5, 3)}

# Unit conversions only, so agreement is to rounding.
CONVERSION_RTOL = 1e-12
# Independent peak search below is converged to ~1e-10 relative; the module
# promises 1e-6.
PEAK_RTOL = 1e-6


def custom_ship(length_ft, beam_ft):
    return ss.Ship("custom", length_ft * FT, beam_ft * FT)


def expected_row(sea_state, length_band, beam_band):
    paper = PAPER[sea_state]
    return dict(
        heave_amplitude_m=paper["heave"][length_band] * FT,
        heave_acceleration_mps2=paper["acc"][length_band] * G,
        pitch_amplitude_rad=math.radians(paper["pitch"][length_band]),
        pitch_period_s=PITCH_PERIOD_S[length_band],
        roll_amplitude_rad=math.radians(paper["roll"][beam_band]),
        roll_period_s=ROLL_PERIOD_S[beam_band],
    )


def independent_peak(f, duration_s, omega_max):
    """max |f| on [0, duration_s]: dense grid, then bounded Brent around the best grid maxima."""
    # 100 points per fastest period put the grid maximum within 5e-4 of the
    # true one, so the 1 % candidate band cannot miss it.
    dt = 2.0 * math.pi / omega_max / 100.0
    t = np.linspace(0.0, duration_s, int(duration_s / dt) + 2)
    y = np.abs(f(t))
    best = y.max()
    for i in np.flatnonzero(y >= 0.99 * best):
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
        res = minimize_scalar(lambda s: -abs(float(f(np.array([s]))[0])), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-10})
        best = max(best, -res.fun)
    return best


def unfaded(components, order):
    return lambda t: components.evaluate(t, order)


@pytest.fixture(scope="module")
def destroyer5():
    return ss.sea_state_profile(5, "destroyer", seed=0)


@pytest.fixture(scope="module")
def destroyer5_half():
    return ss.sea_state_profile(5, "destroyer", time_scale=0.5, seed=0)


# ----------------------------------------------------------------- Table 1 lookup


@pytest.mark.parametrize("sea_state", ss.SEA_STATES)
@pytest.mark.parametrize("ship", sorted(PRESET_BANDS))
def test_preset_rows_match_table1(sea_state, ship):
    # seeds/000_9d5aa348e19f5b2c.txt, Table 1; SI conversion of the paper's
    # ft/deg/g, heave read as single amplitude.
    response = ss.ship_response(sea_state, ship)
    for field, value in expected_row(sea_state, *PRESET_BANDS[ship]).items():
        assert getattr(response, field) == pytest.approx(value, rel=CONVERSION_RTOL), field


def test_spot_values_in_si():
    # seeds/000_9d5aa348e19f5b2c.txt, Table 1: destroyer (500-700 ft, 50-75 ft
    # beam) at SS5 heaves 3.1 ft at 0.10 g, pitches 2 deg / 7 s, rolls 10 deg / 11.5 s.
    r = ss.ship_response(5, "destroyer")
    assert r.heave_amplitude_m == pytest.approx(0.94488, rel=CONVERSION_RTOL)
    assert r.heave_acceleration_mps2 == pytest.approx(0.980665, rel=CONVERSION_RTOL)
    assert r.pitch_amplitude_rad == pytest.approx(math.radians(2), rel=CONVERSION_RTOL)
    assert (r.pitch_period_s, r.roll_period_s) == (7.0, 11.5)
    assert r.roll_amplitude_rad == pytest.approx(math.radians(10), rel=CONVERSION_RTOL)
    # Table 1: carrier (>700 ft) at SS6 heaves 6.1 ft = 1.859 m; frigate (<50 ft beam) SS4 rolls 7 deg at 7.1 s.
    assert ss.ship_response(6, "carrier").heave_amplitude_m == pytest.approx(1.85928, rel=CONVERSION_RTOL)
    frigate = ss.ship_response(4, "frigate")
    assert (frigate.roll_amplitude_rad, frigate.roll_period_s) == (pytest.approx(math.radians(7)), 7.1)


@pytest.mark.parametrize("sea_state", ss.SEA_STATES)
def test_every_table1_cell(sea_state):
    # seeds/000_9d5aa348e19f5b2c.txt, Table 1, all cells, reached through ships
    # placed in the middle of each band.
    for i, length_ft in enumerate(LENGTH_MID_FT):
        for j, beam_ft in enumerate(BEAM_MID_FT):
            response = ss.ship_response(sea_state, custom_ship(length_ft, beam_ft))
            for field, value in expected_row(sea_state, i, j).items():
                assert getattr(response, field) == pytest.approx(value, rel=CONVERSION_RTOL)


@pytest.mark.parametrize("length_ft, band", [
    (1e-3, 0), (149.999, 0), (150, 1), (249.999, 1), (250, 2), (350, 3),
    (499.999, 3), (500, 4), (699.999, 4), (700, 5), (1e5, 5),
])
def test_length_band_edges(length_ft, band):
    # Table 1 length bands; lower edge inclusive, upper exclusive (module convention).
    response = ss.ship_response(4, custom_ship(length_ft, 60))
    assert response.pitch_period_s == PITCH_PERIOD_S[band]


@pytest.mark.parametrize("beam_ft, band", [
    (1e-3, 0), (49.999, 0), (50, 1), (74.999, 1), (75, 2), (104.999, 2), (105, 3), (1e4, 3),
])
def test_beam_band_edges(beam_ft, band):
    # Table 1 beam bands; lower edge inclusive, upper exclusive.
    assert ss.ship_response(4, custom_ship(600, beam_ft)).roll_period_s == ROLL_PERIOD_S[band]


def test_presets():
    destroyer = ss.SHIPS["destroyer"]
    assert (destroyer.length_m, destroyer.beam_m) == (154.0, 20.0)
    assert "Arleigh Burke" in destroyer.description
    assert "Perry" in ss.SHIPS["frigate"].description
    assert "Nimitz" in ss.SHIPS["carrier"].description
    assert ss.ship_response(5, ss.SHIPS["destroyer"]) == ss.ship_response(5, "destroyer")


def test_implied_heave_period():
    # Table 1, SS5 destroyer: 2 pi sqrt(0.94488 m / 0.980665 m/s^2) = 6.167 s
    # (two decimals are plenty to catch a peak-to-peak reading, which gives 4.36 s).
    assert ss.ship_response(5, "destroyer").heave_period_s == pytest.approx(6.17, abs=0.005)
    # Table 1: the implied period is the same in every length band of a sea
    # state (5.2 / 6.1 / 8.3 s), the heave and acceleration columns being
    # rounded to 2 significant figures (hence the 0.15 s band).
    for sea_state, period in ((4, 5.2), (5, 6.12), (6, 8.26)):
        for length_ft in LENGTH_MID_FT:
            got = ss.ship_response(sea_state, custom_ship(length_ft, 60)).heave_period_s
            assert got == pytest.approx(period, abs=0.15)


# ----------------------------------------------------------------- generated records


@pytest.mark.parametrize("sea_state, ship, seed", [(5, "destroyer", 0), (4, "frigate", 1), (6, "carrier", 22)])
def test_generated_peaks_equal_table(sea_state, ship, seed, destroyer5, monkeypatch):
    # seeds/000_9d5aa348e19f5b2c.txt, Table 1 values must be the record's
    # peaks over [0, duration_s], both for the components and for the
    # commanded (faded) record.  The frigate and carrier cases each have one
    # axis whose first draw peaked inside the fade-in and was redrawn.
    if seed == 0:
        profile = destroyer5
    else:
        draws = []
        draw = ss._draw_components
        monkeypatch.setattr(ss, "_draw_components", lambda *a: draws.append(1) or draw(*a))
        profile = ss.sea_state_profile(sea_state, ship, seed=seed)
        assert len(draws) == 4  # 3 axes + 1 rejected draw
    r = profile.response
    d = profile.duration_s
    h = profile.heave
    w_max = h.omega_rad_s.max()
    assert independent_peak(unfaded(h, 0), d, w_max) == pytest.approx(r.heave_amplitude_m, rel=PEAK_RTOL)
    assert independent_peak(unfaded(h, 2), d, w_max) == pytest.approx(r.heave_acceleration_mps2, rel=PEAK_RTOL)
    assert independent_peak(lambda t: profile.derivatives("heave", t)[2], d, w_max) == \
        pytest.approx(r.heave_acceleration_mps2, rel=PEAK_RTOL)
    for axis in ss.AXES:
        c = profile.components(axis)
        got = independent_peak(lambda t: profile.position(axis, t), d, c.omega_rad_s.max())
        assert got == pytest.approx(r.amplitude(axis), rel=PEAK_RTOL), axis
        assert profile.peak(axis, 0) == pytest.approx(r.amplitude(axis), rel=PEAK_RTOL)


def test_spectrum_shape(destroyer5):
    # Pitch and roll components span [0.6, 2.0] x their table peak frequency, one per equal bin.
    for axis in ("pitch", "roll"):
        omega_p = 2 * math.pi / destroyer5.response.period_s(axis)
        omega = destroyer5.components(axis).omega_rad_s
        edges = np.linspace(0.6, 2.0, omega.size + 1) * omega_p
        assert omega.size == 40
        assert np.all((omega >= edges[:-1]) & (omega < edges[1:]))
    # Heave frequencies share one scaling factor, so their ratios still fit equal bins.
    heave = destroyer5.heave.omega_rad_s
    assert heave.max() / heave.min() < 2.0 / 0.6


def test_time_scale_half(destroyer5, destroyer5_half):
    # sec. 2.1: a time scaling by 0.5 doubles the frequency spectrum and
    # quadruples the accelerations; sec. 4: the maximum vertical acceleration
    # is then about 0.4 g (0.10 g destroyer heave at SS5, Table 1).
    one, half = destroyer5, destroyer5_half
    for axis in ss.AXES:
        np.testing.assert_allclose(half.components(axis).omega_rad_s, 2 * one.components(axis).omega_rad_s,
                                   rtol=1e-12)
        np.testing.assert_allclose(half.components(axis).amplitude, one.components(axis).amplitude, rtol=1e-12)
        assert half.period_s(axis) == pytest.approx(0.5 * one.period_s(axis))
    assert half.duration_s == 150.0 and half.fade_s == pytest.approx(0.5 * one.fade_s)
    assert half.response == one.response  # table periods stay the ship's
    assert half.heave_peak_acceleration_mps2 == pytest.approx(4 * one.heave_peak_acceleration_mps2)
    acc = independent_peak(lambda t: half.derivatives("heave", t)[2], half.duration_s, half.heave.omega_rad_s.max())
    assert acc / G == pytest.approx(0.4, rel=PEAK_RTOL)
    t = np.linspace(0, 150, 301)
    np.testing.assert_allclose(half.position("heave", t), one.position("heave", 2 * t), rtol=1e-9, atol=1e-12)


def test_same_seed_same_record(destroyer5):
    again = ss.sea_state_profile(5, "destroyer", seed=0)
    other = ss.sea_state_profile(5, "destroyer", seed=1)
    for axis in ss.AXES:
        for field in ("omega_rad_s", "amplitude", "phase_rad"):
            assert np.array_equal(getattr(again.components(axis), field), getattr(destroyer5.components(axis), field))
            assert not np.array_equal(getattr(other.components(axis), field),
                                      getattr(destroyer5.components(axis), field))
    assert destroyer5.sample(0.5).equals(again.sample(0.5))


def test_axes_use_different_streams(destroyer5):
    assert not np.allclose(destroyer5.pitch.phase_rad, destroyer5.roll.phase_rad)


def test_derivatives_match_finite_differences(destroyer5):
    # Central differences with h = 1e-3 s: truncation ~ h^2 omega^4 A / 12 with
    # omega < 2 rad/s, i.e. ~1e-6 of the amplitude; 1e-5 relative to the
    # derivative's scale leaves a margin and is far below any formula error.
    p = destroyer5
    h = 1e-3
    # Start after t = 0, where the record joins the zero it is continued by for
    # t < 0 and a difference across that kink is only first-order accurate.
    t = np.concatenate([np.linspace(2 * h, 2 * p.fade_s, 200), np.linspace(10, 300, 200)])
    for axis in ss.AXES:
        x, v, a = p.derivatives(axis, t)
        plus, mid, minus = (p.position(axis, t + s) for s in (h, 0.0, -h))
        np.testing.assert_array_equal(x, mid)
        np.testing.assert_allclose(v, (plus - minus) / (2 * h), rtol=0, atol=1e-5 * np.abs(v).max())
        np.testing.assert_allclose(a, (plus - 2 * mid + minus) / h ** 2, rtol=0, atol=1e-5 * np.abs(a).max())


def test_casadi_matches_numpy(destroyer5):
    p = destroyer5
    t_num = np.linspace(0.0, 300.0, 61)
    t = casadi.SX.sym("t")
    for axis in ss.AXES:
        f = casadi.Function("f", [t], [p.position(axis, t)])
        got = np.array([float(f(ti)) for ti in t_num])
        # Same formula evaluated in two libraries: rounding-level agreement.
        np.testing.assert_allclose(got, p.position(axis, t_num), rtol=1e-10, atol=1e-12 * p.amplitude(axis))
    row = casadi.MX.sym("t", 1, 5)
    g = casadi.Function("g", [row], [p.position("roll", row)])
    np.testing.assert_allclose(np.asarray(g(t_num[:5])).ravel(), p.position("roll", t_num[:5]), rtol=1e-10,
                               atol=1e-14)
    column = p.position("heave", casadi.DM(t_num[:3]))
    assert column.shape == (3, 1)
    assert isinstance(p.position("heave", 12.5), float)
    assert isinstance(p.position("heave", t_num), np.ndarray)


def test_fade_in_starts_at_rest(destroyer5):
    p = destroyer5
    for axis in ss.AXES:
        x, v, a = p.derivatives(axis, np.array([0.0]))
        assert (x[0], v[0], a[0]) == (0.0, 0.0, 0.0)
        # After the fade-in the record is the plain component sum.
        t = np.linspace(p.fade_s, p.duration_s, 50)
        np.testing.assert_array_equal(p.position(axis, t), p.components(axis).evaluate(t))
    assert p.fade_s == pytest.approx(p.response.heave_period_s)
    u = np.linspace(-0.5, 1.5, 41)
    w = ss.fade_window(u, 1.0)
    assert w.min() == 0.0 and w.max() == 1.0 and np.all(np.diff(w) >= 0)


def test_sample_columns(destroyer5):
    df = destroyer5.sample(0.1)
    assert list(df.columns) == [
        "t_s", "heave_m", "heave_velocity_mps", "heave_acceleration_mps2",
        "pitch_rad", "pitch_rate_radps", "pitch_acceleration_radps2",
        "roll_rad", "roll_rate_radps", "roll_acceleration_radps2",
    ]
    assert len(df) == 3001
    assert df["t_s"].iloc[0] == 0.0 and df["t_s"].iloc[-1] == pytest.approx(300.0)
    x, v, a = destroyer5.derivatives("pitch", df["t_s"].to_numpy())
    np.testing.assert_array_equal(df["pitch_rate_radps"].to_numpy(), v)


def test_short_record_still_matches_components():
    # Shorter than four fade-ins: only the components are matched (documented).
    p = ss.sea_state_profile(5, "destroyer", duration_s=10.0, n_components=8)
    assert p.peak("heave", 0, faded=False) == pytest.approx(p.amplitude("heave"), rel=PEAK_RTOL)
    assert p.peak("heave", 2, faded=False) == pytest.approx(p.response.heave_acceleration_mps2, rel=PEAK_RTOL)


# ----------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, message", [
    (dict(ship="cruiser"), r"^ship = 'cruiser' is not a known ship; choose one of: carrier, destroyer, frigate$"),
    (dict(ship=3), r"^ship = 3 is not a known ship"),
    (dict(sea_state=9), r"^sea_state = 9 is not tabulated; allowed: 4, 5, 6$"),
    (dict(sea_state=5.0), r"^sea_state = 5.0 is not tabulated"),
    (dict(time_scale=0), r"^time_scale = 0 must be between 0.1 and 2.0$"),
    (dict(time_scale=2.5), r"^time_scale = 2.5 must be between 0.1 and 2.0$"),
    (dict(time_scale="fast"), r"^time_scale = 'fast' must be between"),
    (dict(n_components=1), r"^n_components = 1 must be between 4 and 400$"),
    (dict(n_components=401), r"^n_components = 401 must be between 4 and 400$"),
    (dict(n_components=10.5), r"^n_components = 10.5 must be an integer between 4 and 400$"),
    (dict(duration_s=0), r"^duration_s = 0 must be positive and at most 7200$"),
    (dict(duration_s=7201), r"^duration_s = 7201 must be positive and at most 7200$"),
    (dict(seed=-1), r"^seed = -1 must be a non-negative integer$"),
    (dict(seed=1.5), r"^seed = 1.5 must be a non-negative integer$"),
])
def test_bad_profile_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ss.sea_state_profile(**kwargs)


def test_bad_lookup_and_method_input(destroyer5):
    with pytest.raises(ValueError, match=r"^sea_state = 3 is not tabulated; allowed: 4, 5, 6$"):
        ss.ship_response(3, "destroyer")
    with pytest.raises(ValueError, match=r"^ship = 'cruiser' is not a known ship"):
        ss.ship_response(5, "cruiser")
    with pytest.raises(ValueError, match=r"^length_m = -1 must be a positive finite number \[m\]$"):
        ss.Ship("bad", -1, 10)
    with pytest.raises(ValueError, match=r"^beam_m = nan must be a positive finite number \[m\]$"):
        ss.Ship("bad", 10, float("nan"))
    with pytest.raises(ValueError, match=r"^axis = 'yaw' is not an axis; choose one of: heave, pitch, roll$"):
        destroyer5.position("yaw", 0.0)
    with pytest.raises(ValueError, match=r"^axis = 'surge' is not an axis"):
        destroyer5.derivatives("surge", np.zeros(2))
    with pytest.raises(ValueError, match=r"^dt_s = 0 must be positive and at most duration_s = 300.0$"):
        destroyer5.sample(0)
    with pytest.raises(ValueError, match=r"^dt_s = 1e-06 gives 300000001 samples; at most 10000000 are allowed$"):
        destroyer5.sample(1e-6)
    with pytest.raises(ValueError, match=r"^t shape = \(2, 2\) must be a scalar or a vector$"):
        destroyer5.position("heave", casadi.SX.sym("t", 2, 2))
