"""Statistics of generated sea-state records, between seeds and against record length.

``design.profiles.seastate`` scales every record so that ITS OWN peaks over
[0, duration] hit Table 1 exactly (heave: max |x| and max |xddot|; pitch and
roll: max |x|).  Those peaks therefore do not spread between seeds, but
everything else does: velocity peaks, RMS values and the mast supply flow
that sizes the pump and the valves of the SMSP.  And since a short record is
stretched up to the same peak as a long one, a short record is on average
MORE intense.  This module measures that, one record (``record_peaks``), a
set of seeds (``record_statistics``, ``summarise``) or a set of record lengths
(``duration_effect``).  The measured figures are quoted in the module
docstring of ``design.profiles.seastate`` ("Statistics between records") and
in ``docs/sea_state_records.md``; ``python -m design.profiles.statistics``
prints the 40-seed part of them again, and ``python -m
design.profiles.statistics 200`` the 200-seed percentiles as well (a few
minutes).

The two masts stand ``mast_spacing_m`` = L apart (default
``design.systems.smsp.SMSPParams().mast_spacing_m``).  Mast i moves
``heave +/- (L / 2) pitch`` (as ``optimize.smsp.DutySamples.from_profile``),
so its velocity is ``v_i = heave_velocity +/- (L / 2) pitch_rate``.  The
three-way circuit draws supply oil only for a mast moving UP, so the supply
flow per unit annulus area is ``max(v_1, 0) + max(v_2, 0)`` [m/s]; its mean
over the record sizes the pump, its peak the valve spool.

Column names (SI units in the suffix):

==================================  ===========================================
heave_peak_m                        max |heave| [m]
heave_peak_velocity_mps             max |heave velocity| [m/s]
heave_peak_acceleration_mps2        max |heave acceleration| [m/s^2]
heave_rms_velocity_mps              RMS heave velocity [m/s]
pitch_peak_rad                      max |pitch| [rad]
pitch_peak_rate_radps               max |pitch rate| [rad/s]
pitch_peak_acceleration_radps2      max |pitch acceleration| [rad/s^2]
pitch_rms_rate_radps                RMS pitch rate [rad/s]
mast1_peak_up_velocity_mps          max v_1 (upward) [m/s]
mast2_peak_up_velocity_mps          max v_2 (upward) [m/s]
supply_mean_flow_per_area_mps       mean of max(v_1, 0) + max(v_2, 0) [m/s]
supply_peak_flow_per_area_mps       max of max(v_1, 0) + max(v_2, 0) [m/s]
==================================  ===========================================

All values are of the commanded record, i.e. with the fade-in.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pandas as pd

from design.profiles.seastate import DURATION_MAX_S, SeaStateProfile, Ship, sea_state_profile

__all__ = [
    "AXIS_COLUMNS",
    "MAST_COLUMNS",
    "COLUMNS",
    "SUMMARY_ROWS",
    "SAMPLES_PER_PERIOD",
    "default_mast_spacing_m",
    "default_dt_s",
    "record_peaks",
    "record_statistics",
    "summarise",
    "duration_effect",
]

SAMPLES_PER_PERIOD = 50
"""Default samples per period of the fastest heave or pitch component."""

AXIS_COLUMNS = {
    "heave": ("heave_peak_m", "heave_peak_velocity_mps", "heave_peak_acceleration_mps2", "heave_rms_velocity_mps"),
    "pitch": ("pitch_peak_rad", "pitch_peak_rate_radps", "pitch_peak_acceleration_radps2", "pitch_rms_rate_radps"),
}
MAST_COLUMNS = ("mast1_peak_up_velocity_mps", "mast2_peak_up_velocity_mps",
                "supply_mean_flow_per_area_mps", "supply_peak_flow_per_area_mps")
COLUMNS = AXIS_COLUMNS["heave"] + AXIS_COLUMNS["pitch"] + MAST_COLUMNS
SUMMARY_ROWS = ("mean", "std", "cv", "min", "max", "max_over_mean")

_MAX_SAMPLES = 10_000_000


# --------------------------------------------------------------------------- input checks


def _fmt(value) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _positive(name: str, value, unit: str, upper: float = math.inf) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (0.0 < number <= upper) or not math.isfinite(number):
        allowed = "a positive finite number" if upper == math.inf else f"in (0, {upper:g}]"
        raise ValueError(f"{name} = {_fmt(value)} must be {allowed} [{unit}]")
    return number


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _non_empty_list(name: str, values, what: str) -> list:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise ValueError(f"{name} = {_fmt(values)} must be a non-empty sequence of {what}")
    items = list(values)
    if not items:
        raise ValueError(f"{name} = {items} is empty; it must hold at least one of {what}")
    return items


def _check_seeds(seeds) -> list[int]:
    items = _non_empty_list("seeds", seeds, "non-negative integers")
    for i, seed in enumerate(items):
        if not _is_integer(seed) or seed < 0:
            raise ValueError(f"seeds[{i}] = {_fmt(seed)} must be a non-negative integer")
    if len(set(items)) != len(items):
        raise ValueError(f"seeds = {items} repeats a seed; each seed must appear once")
    return [int(s) for s in items]


def _check_durations(durations_s) -> list[float]:
    items = _non_empty_list("durations_s", durations_s, f"record lengths in (0, {DURATION_MAX_S:g}] s")
    return [_positive(f"durations_s[{i}]", d, "s", DURATION_MAX_S) for i, d in enumerate(items)]


def default_mast_spacing_m() -> float:
    """Mast spacing L of the SMSP model, ``SMSPParams().mast_spacing_m`` [m].

    Imported on call so that ``design.profiles`` does not load the plant
    model (and casadi) unless the default is needed.
    """
    from design.systems.smsp import SMSPParams

    return float(SMSPParams().mast_spacing_m)


def _mast_spacing(mast_spacing_m) -> float:
    return default_mast_spacing_m() if mast_spacing_m is None else _positive("mast_spacing_m", mast_spacing_m, "m")


# --------------------------------------------------------------------------- one record


def default_dt_s(profile: SeaStateProfile) -> float:
    """Default sample interval of ``record_peaks``: 1/50 of the shortest heave or pitch
    component period of ``profile`` [s]."""
    omega_max = max(float(profile.heave.omega_rad_s.max()), float(profile.pitch.omega_rad_s.max()))
    return 2.0 * math.pi / omega_max / SAMPLES_PER_PERIOD


def _sample_times(duration_s: float, dt_s: float) -> np.ndarray:
    """Uniform grid over [0, duration_s] with spacing at most ``dt_s`` [s]."""
    n = int(math.ceil(duration_s / dt_s * (1.0 - 1e-12))) + 1
    if n > _MAX_SAMPLES:
        raise ValueError(f"dt_s = {dt_s:g} gives {n} samples; at most {_MAX_SAMPLES} are allowed")
    return np.linspace(0.0, duration_s, max(n, 2))


def _time_mean(y: np.ndarray) -> float:
    """(1 / T) * integral of y over a uniform grid, trapezoidal rule."""
    return float((y[1:] + y[:-1]).sum() / (2.0 * (y.size - 1)))


def _axis_values(profile: SeaStateProfile, axis: str, velocity: np.ndarray) -> dict[str, float]:
    peak_x, peak_v, peak_a, rms_v = AXIS_COLUMNS[axis]
    return {
        peak_x: profile.peak(axis, 0),
        peak_v: profile.peak(axis, 1),
        peak_a: profile.peak(axis, 2),
        rms_v: math.sqrt(_time_mean(velocity ** 2)),
    }


def _mast_values(heave_velocity: np.ndarray, pitch_rate: np.ndarray, mast_spacing_m: float) -> dict[str, float]:
    arm = 0.5 * mast_spacing_m
    up = np.maximum(np.stack([heave_velocity + arm * pitch_rate, heave_velocity - arm * pitch_rate]), 0.0)
    supply = up.sum(axis=0)
    peak_1, peak_2, mean_supply, peak_supply = MAST_COLUMNS
    return {
        peak_1: float(up[0].max()),
        peak_2: float(up[1].max()),
        mean_supply: _time_mean(supply),
        peak_supply: float(supply.max()),
    }


def record_peaks(profile: SeaStateProfile, mast_spacing_m: float | None = None,
                 dt_s: float | None = None) -> dict[str, float]:
    """Peaks, RMS values and mast supply flow of one record.

    Parameters
    ----------
    profile : SeaStateProfile
        The record (simulation time, fade-in included).
    mast_spacing_m : float, optional
        Mast spacing L [m]; default ``SMSPParams().mast_spacing_m``.
    dt_s : float, optional
        Sample interval for the RMS, mast and supply values [s]; default 1/50
        of the shortest heave or pitch component period (0.035 s for the SS5
        destroyer at time scale 0.5).

    Returns
    -------
    dict
        ``COLUMNS`` -> value, in the units of the column suffix.

    Notes
    -----
    The heave and pitch peaks (|x|, |v|, |a|) are continuous maxima from
    ``SeaStateProfile.peak`` (grid maxima refined by Newton steps on the exact
    derivatives), so they do not depend on ``dt_s`` and the matched peaks
    equal the table to the generator's 1e-6.  The RMS values, mast peaks and
    supply flow are computed from the exact derivatives
    (``SeaStateProfile.derivatives``) sampled every ``dt_s``: the mean uses
    the trapezoidal rule, and a sampled peak is at most 1 - cos(pi / 50) =
    0.2 % below the continuous one at the default ``dt_s`` (a component at
    the highest frequency, sampled symmetrically about its crest).
    """
    spacing = _mast_spacing(mast_spacing_m)
    dt = default_dt_s(profile) if dt_s is None else _positive("dt_s", dt_s, "s", profile.duration_s)
    t = _sample_times(profile.duration_s, dt)
    _, heave_velocity, _ = profile.derivatives("heave", t)
    _, pitch_rate, _ = profile.derivatives("pitch", t)
    values = {**_axis_values(profile, "heave", heave_velocity), **_axis_values(profile, "pitch", pitch_rate),
              **_mast_values(heave_velocity, pitch_rate, spacing)}
    return {column: values[column] for column in COLUMNS}


# --------------------------------------------------------------------------- many records


def record_statistics(sea_state: int, ship: str | Ship, time_scale: float, seeds,
                      duration_s: float | None = None, mast_spacing_m: float | None = None,
                      n_components: int = 40) -> pd.DataFrame:
    """``record_peaks`` of one record per seed.

    Parameters
    ----------
    sea_state : int
        4, 5 or 6.
    ship : str or Ship
        A key of ``seastate.SHIPS`` or a custom ``Ship``.
    time_scale : float
        Time scaling factor k [-] (see ``sea_state_profile``).
    seeds : iterable of int
        Distinct non-negative seeds, at least one.
    duration_s : float, optional
        Record length in simulation time, in (0, 7200] [s]; default that of
        ``sea_state_profile`` (300 s x time_scale).
    mast_spacing_m : float, optional
        Mast spacing L [m]; default ``SMSPParams().mast_spacing_m``.
    n_components : int
        Harmonic components per axis.

    Returns
    -------
    pandas.DataFrame
        Index ``seed``, columns ``COLUMNS`` [units in the names].
    """
    seeds = _check_seeds(seeds)
    if duration_s is not None:
        duration_s = _positive("duration_s", duration_s, "s", DURATION_MAX_S)
    spacing = _mast_spacing(mast_spacing_m)
    rows = [record_peaks(sea_state_profile(sea_state, ship, time_scale, seed, duration_s, n_components), spacing)
            for seed in seeds]
    return pd.DataFrame(rows, index=pd.Index(seeds, name="seed"), columns=list(COLUMNS))


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    """Spread of each column between records.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per record, e.g. from ``record_statistics``.

    Returns
    -------
    pandas.DataFrame
        Rows ``SUMMARY_ROWS``: mean, std (sample, ddof = 1; 0 for one row),
        cv = std / mean [-], min, max, max_over_mean = max / mean [-]; one
        column per column of ``df`` (same units except cv and max_over_mean).
    """
    if not isinstance(df, pd.DataFrame) or df.empty:
        raise ValueError("df must be a non-empty pandas.DataFrame with one row per record")
    data = df.select_dtypes("number")
    mean = data.mean()
    std = data.std(ddof=1).fillna(0.0)
    return pd.DataFrame({"mean": mean, "std": std, "cv": std / mean, "min": data.min(), "max": data.max(),
                         "max_over_mean": data.max() / mean}).T.loc[list(SUMMARY_ROWS)]


def duration_effect(sea_state: int, ship: str | Ship, time_scale: float, durations_s, seeds,
                    mast_spacing_m: float | None = None, n_components: int = 40) -> pd.DataFrame:
    """Mean over seeds of each column, per record length.

    Parameters
    ----------
    sea_state, ship, time_scale, seeds, mast_spacing_m, n_components
        As ``record_statistics``.
    durations_s : iterable of float
        Record lengths in simulation time, each in (0, 7200] [s].

    Returns
    -------
    pandas.DataFrame
        Index ``duration_s`` [s], columns ``COLUMNS`` (the mean over the
        seeds of each) [units in the names].
    """
    durations = _check_durations(durations_s)
    seeds = _check_seeds(seeds)
    spacing = _mast_spacing(mast_spacing_m)
    means = [record_statistics(sea_state, ship, time_scale, seeds, d, spacing, n_components).mean()
             for d in durations]
    return pd.DataFrame(means, index=pd.Index(durations, name="duration_s"), columns=list(COLUMNS))


# --------------------------------------------------------------------------- report


def _report(sea_state: int = 5, ship: str = "destroyer", time_scale: float = 0.5,
            percentile_seeds: int = 0) -> None:  # pragma: no cover
    """Print the figures quoted in the seastate docstring (40 seeds; percentiles optional)."""
    pd.set_option("display.width", 200)
    pd.set_option("display.max_columns", 20)
    seeds = range(1, 41)
    for duration in (60.0, 150.0):
        print(f"SS{sea_state} {ship} k={time_scale} {duration:g} s, seeds 1-40")
        print(summarise(record_statistics(sea_state, ship, time_scale, seeds, duration)).T.round(4))
    effect = duration_effect(sea_state, ship, time_scale, (30.0, 60.0, 150.0, 300.0, 600.0), seeds)
    print("mean over seeds 1-40, relative to 150 s")
    print((effect / effect.loc[150.0]).T.round(3))
    if percentile_seeds:
        df = record_statistics(sea_state, ship, time_scale, range(1, percentile_seeds + 1), 150.0)
        quantiles = df.quantile([0.05, 0.5, 0.9, 0.95, 0.99])
        print(f"150 s, seeds 1-{percentile_seeds}: percentiles / median")
        print((quantiles / quantiles.loc[0.5]).T.round(3))


if __name__ == "__main__":  # pragma: no cover
    import sys

    _report(percentile_seeds=int(sys.argv[1]) if len(sys.argv) > 1 else 0)
