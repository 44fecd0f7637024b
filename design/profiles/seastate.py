"""Irregular ship motion profiles scaled to Table 1 of the ORNL SMSP paper.

Source: ``seeds/000_9d5aa348e19f5b2c.txt`` (ship motion simulation platform,
SMSP), Table 1 "Ship Response as Function of Sea State" and sec. 2.1.  The
table is stored in ``data/smsp_table1_length.csv`` (pitch and heave against
boat length) and ``data/smsp_table1_beam.csv`` (roll against beam), in the
paper's units (ft, deg, s, g).  Everything this module returns is SI, angles
in rad.

Readings of Table 1
-------------------
* Band edges are inclusive below and exclusive above, with 0 and infinity at
  the ends: a 150 ft boat is in the 150-250 ft band, a 50 ft beam in the
  50-75 ft band.  Lengths and beams are rounded to 1e-9 ft before the lookup
  so that a whole number of feet converted to metres lands in the band it
  names.
* The heave column is read as a SINGLE amplitude (peak, not peak-to-peak), in
  ft.  Reasons: (1) the platform has 3.0 m of heave travel, i.e. +/-1.5 m,
  and is designed "up to Sea State 5" (sec. 2.1); the largest SS5 heave,
  5.2 ft = 1.58 m, then just fills that travel (it slightly exceeds 1.5 m),
  while a peak-to-peak reading would leave half the stroke unused.  (2) The
  implied heave period (below) comes out 5.2 s, 6.1 s and 8.3 s for SS 4, 5
  and 6, the same in every length band of a sea state, i.e. 0.12-0.19 Hz,
  matching "typically under 0.2 Hz" (sec. 2.1); a peak-to-peak reading would
  give 3.7-5.8 s (up to 0.27 Hz).  (3) Consistent with that (though the
  acceleration column does not depend on this reading): sec. 4 quotes a
  maximum vertical acceleration of "about 0.4 g", the destroyer's SS5 0.10 g
  quadrupled by the time scaling of factor 0.5 of sec. 2.1, and that row's
  single amplitude of 3.1 ft = 0.95 m fits the +/-1.5 m travel.
* The table has no heave period.  It is implied by the amplitude ``A`` and
  acceleration ``a`` of a harmonic motion: ``T_heave = 2 pi sqrt(A / a)``.
* Ship presets (``SHIPS``), taken from the named class:
  destroyer = Arleigh Burke class, 154 m (505 ft) long, 20 m (66 ft) beam,
  so the 500-700 ft length band and the 50-75 ft beam band;
  frigate = Oliver Hazard Perry class (long hull), 138 m (453 ft), 13.7 m
  (45 ft), so 350-500 ft and < 50 ft;
  carrier = Nimitz class, 333 m (1092 ft), 41 m (134 ft, waterline), so
  > 700 ft and > 105 ft.

Generated records
-----------------
Each axis is ``w(t) * sum_i a_i cos(omega_i t + phi_i)``: a narrow-band
JONSWAP-shaped spectrum (gamma 3.3) around that axis's peak frequency
``2 pi / T`` (heave: implied period; pitch and roll: table periods), with one
random frequency in each of ``n_components`` equal bins over
[0.6, 2.0] x peak frequency, so that the record does not repeat, and random
phases.  The amplitudes are then scaled so that the unfaded record's
max |x| over [0, duration_s] equals the table amplitude exactly; for heave all
frequencies are also multiplied by one common factor so that max |xddot|
equals the table acceleration exactly.  Because the acceleration peak is
dominated by the upper part of the spectrum, that factor comes out about
0.74-0.85, so the generated heave spectrum peaks at 1.2-1.35 x the implied
period (e.g. 7.3-8.4 s for the SS5 destroyer).  Pitch and roll have no
tabulated acceleration and only match the amplitude.

``w(t)`` is a C2 quintic fade-in from 0 to 1 over ``fade_s`` (one implied
heave period, time-scaled) so that a simulation starting at rest at t = 0 is
consistent: position, velocity and acceleration are all zero there.  The
peaks are matched on the unfaded components; a draw whose matched peaks
(heave: |x| and |xddot|, pitch and roll: |x|) change when the fade is applied,
i.e. fall inside the fade-in, is rejected and the next draw of the same
stream is taken, so the commanded (faded) record also hits the table values
exactly and its displacement never exceeds them (w <= 1).  Records shorter
than four fade-ins skip that rejection (it may be impossible there) and only
the unfaded components are matched.  ``SeaStateProfile.peak`` reports the
actual peaks, faded or not.

Time scaling (sec. 2.1): with ``time_scale`` k every frequency is divided by
k (k = 0.5 doubles the frequencies), amplitudes are unchanged, so
accelerations scale by 1 / k^2 (k = 0.5 quadruples them).  The record is
generated in ship time over ``duration_s / k`` and then compressed, so with
the default duration (300 s x k) a given seed gives the same motion at
every k, only faster.

Statistics between records
--------------------------
Measured with ``design.profiles.statistics`` (``python -m
design.profiles.statistics 200`` reprints the SS5 figures) on the SS5
destroyer at time scale 0.5, masts 2 m apart, commanded (faded) records; the
supply flow per annulus area is max(v1, 0) + max(v2, 0) of the two mast
velocities, heave +/- (L / 2) pitch rate.  User page:
``docs/sea_state_records.md``; tests: ``tests/design/test_record_statistics.py``.

* Matched exactly, every seed and every duration: max |heave| = 0.945 m,
  max |heave acceleration| = 3.92 m/s^2 (0.10 g / k^2), max |pitch| = 2 deg
  (coefficient of variation between seeds below 1e-13).
* Spread between seeds, 150 s records, 200 seeds (CV = std / mean; 95th
  percentile / median):

  ==============================  =======  =====  ========  ================
  quantity                        mean     CV     max/mean  p95 / median
  ==============================  =======  =====  ========  ================
  peak heave velocity [m/s]       1.84     0.044  1.17      1.07
  peak upward mast velocity [m/s] 1.74     0.066  1.17      1.11
  peak supply flow / area [m/s]   3.48     0.064  1.16      1.11
  mean supply flow / area [m/s]   0.475    0.104  1.22      1.17
  ==============================  =======  =====  ========  ================

  60 s records (200 seeds): CV 0.045, 0.075, 0.074 and 0.124 in the same
  order; p95 / median of the mean flow 1.19.  The mean flow, which sizes the
  pump and accumulator, is the least controlled quantity; the heave RMS
  velocity spreads like it (CV 0.094).  Pitch contributes little to the
  masts (peak pitch rate 0.075 rad/s, i.e. 0.075 m/s at L / 2 = 1 m).
* Record length: because each record is stretched to its own peak, the RMS
  and the mean flow fall as the record gets longer while the peaks stay.
  Seed-mean of the mean supply flow relative to 150 s records (seeds 1-40,
  standard error 0.01-0.025): 30 s 1.21, 60 s 1.15, 300 s 0.93, 600 s 0.87
  (about 7 % less per doubling); over 200 seeds 60 s / 150 s = 1.12.  Per
  seed (200 seeds) the 60 s / 150 s ratio ranges 0.84-1.65 (5-95 %:
  0.95-1.40).  The
  peak supply flow and the velocity peaks change by under 2 % (60 s / 150 s
  = 1.00).
* Other sea states (40 seeds, 150 s): CV of the mean flow 0.10 (SS4) and
  0.12 (SS6), of the peak flow 0.066 both, of the peak heave velocity 0.039
  and 0.035; 60 s / 150 s mean-flow ratio 1.15 and 1.11.
* Consequence: a design record is one sample.  Seed 1 at 150 s lies at the
  65th percentile of the mean flow and the 35th of the peak flow of the 200;
  seed 2 at 60 s asks 1.23 x its mean flow: 1.12 from the shorter record
  (the seed-mean ratio) and 1.10 from the two seeds' places in their
  distributions.  Compare records of the same length, and size a one-record
  design with reserve: +17 % mean flow and +11 % peak flow over a median
  150 s record cover 95 % of 150 s records.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np
import pandas as pd
from scipy.optimize import brentq

__all__ = [
    "SEA_STATES",
    "AXES",
    "SHIPS",
    "Ship",
    "ShipResponse",
    "AxisComponents",
    "SeaStateProfile",
    "ship_response",
    "sea_state_profile",
    "implied_period_s",
    "jonswap_shape",
    "fade_window",
]

FT_M = 0.3048
G_MPS2 = 9.80665

SEA_STATES = (4, 5, 6)
AXES = ("heave", "pitch", "roll")
_AXIS_CODE = {"heave": 0, "pitch": 1, "roll": 2}

TIME_SCALE_MIN, TIME_SCALE_MAX = 0.1, 2.0
N_COMPONENTS_MIN, N_COMPONENTS_MAX = 4, 400
DURATION_MAX_S = 7200.0
DEFAULT_SHIP_DURATION_S = 300.0
MAX_SAMPLES = 10_000_000

BAND_LOW, BAND_HIGH = 0.6, 2.0  # component frequencies, in units of the peak frequency
JONSWAP_GAMMA = 3.3
JONSWAP_SIGMA_BELOW, JONSWAP_SIGMA_ABOVE = 0.07, 0.09

_GRID_POINTS_PER_PERIOD = 50  # per period of the fastest component
_NEWTON_STEPS = 8
_CANDIDATE_FRACTION = 0.95  # grid maxima within 5 % of the largest are refined
_MATCH_RTOL = 1e-6
_MAX_DRAWS = 50
_MIN_FADES = 4.0  # records shorter than this many fade-ins skip the fade rejection

_DATA_PACKAGE = "design.profiles"
_LENGTH_CSV = "smsp_table1_length.csv"
_BEAM_CSV = "smsp_table1_beam.csv"


def _fmt(value) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _positive_finite(name: str, value, unit: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} = {_fmt(value)} must be a positive finite number [{unit}]")
    return number


# --------------------------------------------------------------------------- ships


@dataclass(frozen=True)
class Ship:
    """A ship, characterised by the two dimensions Table 1 is banded on.

    Parameters
    ----------
    name : str
        Short name.
    length_m : float
        Length [m].
    beam_m : float
        Beam [m].
    description : str
        Where the dimensions come from.
    """

    name: str
    length_m: float
    beam_m: float
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "length_m", _positive_finite("length_m", self.length_m, "m"))
        object.__setattr__(self, "beam_m", _positive_finite("beam_m", self.beam_m, "m"))


SHIPS: dict[str, Ship] = {
    "carrier": Ship("carrier", 333.0, 41.0,
                    "Nimitz class aircraft carrier: 333 m (1092 ft) long, 41 m (134 ft) waterline beam"),
    "destroyer": Ship("destroyer", 154.0, 20.0,
                      "Arleigh Burke class destroyer: 154 m (505 ft) long, 20 m (66 ft) beam"),
    "frigate": Ship("frigate", 138.0, 13.7,
                    "Oliver Hazard Perry class frigate (long hull): 138 m (453 ft) long, 13.7 m (45 ft) beam"),
}


@dataclass(frozen=True)
class ShipResponse:
    """Table 1 motion of one ship at one sea state, in SI units.

    Attributes
    ----------
    sea_state : int
    ship : Ship
    heave_amplitude_m : float
        Single (peak) heave amplitude [m].
    heave_acceleration_mps2 : float
        Peak heave acceleration [m/s^2].
    heave_period_s : float
        Heave period implied by amplitude and acceleration [s].
    pitch_amplitude_rad : float
        Peak pitch angle [rad].
    pitch_period_s : float
        [s]
    roll_amplitude_rad : float
        Peak roll angle [rad].
    roll_period_s : float
        [s]
    """

    sea_state: int
    ship: Ship
    heave_amplitude_m: float
    heave_acceleration_mps2: float
    heave_period_s: float
    pitch_amplitude_rad: float
    pitch_period_s: float
    roll_amplitude_rad: float
    roll_period_s: float

    def amplitude(self, axis: str) -> float:
        """Table amplitude of ``axis`` [m or rad]."""
        return getattr(self, f"{_check_axis(axis)}_amplitude_{'m' if axis == 'heave' else 'rad'}")

    def period_s(self, axis: str) -> float:
        """Table period of ``axis`` (heave: implied) [s]."""
        return getattr(self, f"{_check_axis(axis)}_period_s")


def implied_period_s(amplitude, acceleration):
    """Period of a harmonic motion with the given peaks, ``2 pi sqrt(A / a)``.

    Parameters
    ----------
    amplitude : float
        Peak displacement [m].
    acceleration : float
        Peak acceleration [m/s^2].

    Returns
    -------
    float
        Period [s].
    """
    return 2.0 * math.pi * math.sqrt(amplitude / acceleration)


@functools.lru_cache(maxsize=None)
def _table(filename: str) -> pd.DataFrame:
    with resources.files(_DATA_PACKAGE).joinpath("data", filename).open("r") as handle:
        return pd.read_csv(handle, comment="#")


def _band_row(table: pd.DataFrame, sea_state: int, prefix: str, value_ft: float) -> pd.Series:
    rows = table[table["sea_state"] == sea_state]
    inside = (rows[f"{prefix}_min_ft"] <= value_ft) & (value_ft < rows[f"{prefix}_max_ft"])
    hits = rows[inside]
    if len(hits) != 1:
        raise RuntimeError(f"Table 1 data: {len(hits)} {prefix} bands contain {value_ft} ft at sea state {sea_state}")
    return hits.iloc[0]


def _check_sea_state(sea_state) -> int:
    allowed = ", ".join(str(s) for s in SEA_STATES)
    if isinstance(sea_state, (bool, np.bool_)) or not isinstance(sea_state, (int, np.integer)) \
            or int(sea_state) not in SEA_STATES:
        raise ValueError(f"sea_state = {_fmt(sea_state)} is not tabulated; allowed: {allowed}")
    return int(sea_state)


def _resolve_ship(ship) -> Ship:
    if isinstance(ship, Ship):
        return ship
    if isinstance(ship, str) and ship.strip().lower() in SHIPS:
        return SHIPS[ship.strip().lower()]
    raise ValueError(f"ship = {_fmt(ship)} is not a known ship; choose one of: {', '.join(sorted(SHIPS))}")


def _check_axis(axis) -> str:
    if axis not in AXES:
        raise ValueError(f"axis = {_fmt(axis)} is not an axis; choose one of: {', '.join(AXES)}")
    return axis


def ship_response(sea_state: int, ship: str | Ship) -> ShipResponse:
    """Look up the Table 1 motion of a ship.

    Parameters
    ----------
    sea_state : int
        4, 5 or 6.
    ship : str or Ship
        A key of ``SHIPS`` or a custom ``Ship``.

    Returns
    -------
    ShipResponse
        Amplitudes [m, rad], acceleration [m/s^2] and periods [s].
    """
    sea_state = _check_sea_state(sea_state)
    ship = _resolve_ship(ship)
    length = _band_row(_table(_LENGTH_CSV), sea_state, "length", round(ship.length_m / FT_M, 9))
    beam = _band_row(_table(_BEAM_CSV), sea_state, "beam", round(ship.beam_m / FT_M, 9))
    heave_m = float(length["heave_ft"]) * FT_M
    heave_acc = float(length["heave_acc_g"]) * G_MPS2
    return ShipResponse(
        sea_state=sea_state,
        ship=ship,
        heave_amplitude_m=heave_m,
        heave_acceleration_mps2=heave_acc,
        heave_period_s=implied_period_s(heave_m, heave_acc),
        pitch_amplitude_rad=math.radians(float(length["pitch_deg"])),
        pitch_period_s=float(length["pitch_period_s"]),
        roll_amplitude_rad=math.radians(float(beam["roll_deg"])),
        roll_period_s=float(beam["roll_period_s"]),
    )


# --------------------------------------------------------------------------- signals


@dataclass(frozen=True, eq=False)
class AxisComponents:
    """Harmonic components of one axis: ``sum_i amplitude_i cos(omega_i t + phase_i)``.

    The arrays are stored as read-only float copies.

    Attributes
    ----------
    omega_rad_s : numpy.ndarray
        Angular frequencies [rad/s].
    amplitude : numpy.ndarray
        Amplitudes [m or rad].
    phase_rad : numpy.ndarray
        Phases [rad].
    """

    omega_rad_s: np.ndarray
    amplitude: np.ndarray
    phase_rad: np.ndarray

    def __post_init__(self):
        arrays = [np.array(getattr(self, f), dtype=float).ravel() for f in ("omega_rad_s", "amplitude", "phase_rad")]
        if len({a.size for a in arrays}) != 1:
            raise ValueError(f"omega_rad_s, amplitude, phase_rad sizes = {[a.size for a in arrays]} must be equal")
        for field, array in zip(("omega_rad_s", "amplitude", "phase_rad"), arrays):
            array.setflags(write=False)
            object.__setattr__(self, field, array)

    def scaled(self, omega_factor: float = 1.0, amplitude_factor: float = 1.0) -> "AxisComponents":
        """Copy with all frequencies and amplitudes multiplied by common factors [-]."""
        return AxisComponents(self.omega_rad_s * omega_factor, self.amplitude * amplitude_factor, self.phase_rad)

    def evaluate(self, t, order: int = 0) -> np.ndarray:
        """``order``-th time derivative of the (unfaded) sum at times ``t`` [s].

        Returns an array shaped like ``t`` [m or rad per s^order].
        """
        t = np.asarray(t, dtype=float)
        flat = t.ravel()
        weight = self.amplitude * self.omega_rad_s ** order
        shift = self.phase_rad + order * (math.pi / 2.0)  # d/dt cos(x) = cos(x + pi/2)
        out = np.empty_like(flat)
        chunk = max(1, 2 ** 20 // max(1, self.omega_rad_s.size))
        for start in range(0, flat.size, chunk):
            part = flat[start:start + chunk]
            out[start:start + chunk] = _weighted_sum(_cos_sin(part, self.omega_rad_s, shift)[0], weight)
        return out.reshape(t.shape)


def _weighted_sum(terms: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``terms @ weight`` summed by numpy itself rather than BLAS, whose threads cost more than
    the sum on these shapes (15,000 x 40: 0.1 ms in one thread, 11 ms with two on a busy
    machine) and split it by the core count, so a record is the same on every machine."""
    return np.einsum("ij,j->i", terms, weight)


def jonswap_shape(omega, omega_peak, gamma: float = JONSWAP_GAMMA):
    """JONSWAP spectral shape, normalised arbitrarily (only its shape is used).

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s].
    omega_peak : float
        Peak angular frequency [rad/s].
    gamma : float
        Peak enhancement factor [-].

    Returns
    -------
    numpy.ndarray
        Spectral density [arbitrary units].
    """
    ratio = np.asarray(omega, dtype=float) / omega_peak
    sigma = np.where(ratio <= 1.0, JONSWAP_SIGMA_BELOW, JONSWAP_SIGMA_ABOVE)
    peak = gamma ** np.exp(-((ratio - 1.0) ** 2) / (2.0 * sigma ** 2))
    return ratio ** -5 * np.exp(-1.25 * ratio ** -4) * peak


# d^k/du^k of the quintic smoothstep 10u^3 - 15u^4 + 6u^5, as polynomial coefficients.
_SMOOTHSTEP = [np.polynomial.Polynomial([0, 0, 0, 10, -15, 6])]
for _ in range(5):
    _SMOOTHSTEP.append(_SMOOTHSTEP[-1].deriv())


def fade_window(t, fade_s: float, order: int = 0) -> np.ndarray:
    """``order``-th derivative of the C2 fade-in window w(t).

    ``w = 10u^3 - 15u^4 + 6u^5`` with ``u = clip(t / fade_s, 0, 1)``; ``fade_s = 0``
    means no fade (w = 1).

    Parameters
    ----------
    t : array_like
        Time [s].
    fade_s : float
        Fade-in duration [s].
    order : int
        Derivative order.

    Returns
    -------
    numpy.ndarray
        d^order w / dt^order [1/s^order].
    """
    t = np.asarray(t, dtype=float)
    if fade_s <= 0.0:
        return np.ones_like(t) if order == 0 else np.zeros_like(t)
    u = t / fade_s
    if order == 0:
        return _SMOOTHSTEP[0](np.clip(u, 0.0, 1.0))
    if order >= len(_SMOOTHSTEP):
        return np.zeros_like(t)
    inside = (u > 0.0) & (u < 1.0)
    return np.where(inside, _SMOOTHSTEP[order](u), 0.0) / fade_s ** order


def _faded(components: AxisComponents, fade_s: float, t, order: int) -> np.ndarray:
    """``order``-th derivative of ``w(t) x(t)`` (:func:`_faded_orders`' last)."""
    return _faded_orders(components, fade_s, t, order)[order]


def _cos_sin(t: np.ndarray, omega: np.ndarray, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of ``outer(t, omega) + phase``.  On an evenly spaced ``t`` (a record's output
    grid) by the angle-addition formulas from blocks of about sqrt(len(t)) samples: two trig
    evaluations per block and per step within a block instead of one per sample (a record of
    15,000 samples: 0.01 s instead of 0.04 s per axis), equal to the direct values to ~1e-14."""
    n = t.size
    block = int(math.ceil(math.sqrt(n)))
    step = (t[-1] - t[0]) / (n - 1) if n > 1 else 0.0
    uniform = n >= 256 and step > 0.0 and np.allclose(t, t[0] + step * np.arange(n), rtol=0.0,
                                                      atol=1e-12 * max(1.0, abs(t[-1])))
    if not uniform:
        theta = np.multiply.outer(t, omega) + phase
        return np.cos(theta), np.sin(theta)
    anchors = np.multiply.outer(t[0] + step * block * np.arange(-(-n // block)), omega) + phase  # (blocks, k)
    within = np.multiply.outer(step * np.arange(block), omega)  # (block, k)
    ca_, sa = np.cos(anchors)[:, None, :], np.sin(anchors)[:, None, :]
    cw, sw = np.cos(within)[None, :, :], np.sin(within)[None, :, :]
    cos = (ca_ * cw - sa * sw).reshape(-1, omega.size)[:n]
    sin = (sa * cw + ca_ * sw).reshape(-1, omega.size)[:n]
    return cos, sin


def _faded_orders(components: AxisComponents, fade_s: float, t, highest: int) -> tuple[np.ndarray, ...]:
    """The 0th to ``highest``-th derivatives of ``w(t) x(t)`` by the Leibniz rule, from one cosine
    and one sine of the components' phases on the whole of ``t``: d^n/dt^n cos(theta) cycles
    through cos, -sin, -cos, sin."""
    t = np.asarray(t, dtype=float)
    flat = t.ravel()
    weights = [components.amplitude * components.omega_rad_s ** n for n in range(highest + 1)]
    raw = [np.empty_like(flat) for _ in weights]
    chunk = max(1, 2 ** 20 // max(1, components.omega_rad_s.size))  # as evaluate: bounded memory
    for start in range(0, flat.size, chunk):
        cos, sin = _cos_sin(flat[start:start + chunk], components.omega_rad_s, components.phase_rad)
        for n, weight in enumerate(weights):
            sign = 1.0 if n % 4 in (0, 3) else -1.0
            raw[n][start:start + chunk] = _weighted_sum((cos, sin)[n % 2], sign * weight)
    windows = [fade_window(flat, fade_s, k) for k in range(highest + 1)]
    out = []
    for order in range(highest + 1):
        total = windows[0] * raw[order]
        for k in range(1, order + 1):
            if np.any(windows[k]):
                total = total + math.comb(order, k) * windows[k] * raw[order - k]
        out.append(total.reshape(t.shape))
    return tuple(out)


def _peak_abs(signal, order: int, duration_s: float, dt_s: float) -> float:
    """max |d^order y / dt^order| over [0, duration_s].

    ``signal(t, m)`` returns the m-th derivative.  A grid maximum is refined by
    Newton steps on the next derivative, so the result is the continuous
    maximum, not a grid artefact; it never exceeds the true maximum because it
    is a value of the signal.
    """
    n = int(math.ceil(duration_s / dt_s)) + 1
    t = np.linspace(0.0, duration_s, max(n, 3))
    y = np.abs(signal(t, order))
    grid_max = float(y.max())
    middle = y[1:-1]
    is_candidate = (middle >= y[:-2]) & (middle >= y[2:]) & (middle >= _CANDIDATE_FRACTION * grid_max)
    index = np.flatnonzero(is_candidate) + 1
    if index.size == 0:
        return grid_max
    low, high, tc = t[index - 1], t[index + 1], t[index]
    for _ in range(_NEWTON_STEPS):
        slope = signal(tc, order + 1)
        curvature = signal(tc, order + 2)
        step = np.divide(-slope, curvature, out=np.zeros_like(slope), where=curvature != 0.0)
        tc = np.clip(tc + step, low, high)
    return max(grid_max, float(np.abs(signal(tc, order)).max()))


def _grid_dt(components: AxisComponents) -> float:
    return 2.0 * math.pi / float(components.omega_rad_s.max()) / _GRID_POINTS_PER_PERIOD


def _unfaded_peak(components: AxisComponents, order: int, duration_s: float) -> float:
    return _peak_abs(components.evaluate, order, duration_s, _grid_dt(components))


def _draw_components(omega_peak: float, n_components: int, rng: np.random.Generator) -> AxisComponents:
    """Random-phase components of a JONSWAP spectrum, one random frequency per bin."""
    edges = np.linspace(BAND_LOW, BAND_HIGH, n_components + 1) * omega_peak
    width = edges[1] - edges[0]
    omega = edges[:-1] + rng.uniform(size=n_components) * width
    phase = rng.uniform(0.0, 2.0 * math.pi, size=n_components)
    amplitude = np.sqrt(2.0 * jonswap_shape(omega, omega_peak) * width)
    return AxisComponents(omega, amplitude, phase)


def _match_amplitude(components: AxisComponents, amplitude: float, duration_s: float) -> AxisComponents:
    return components.scaled(amplitude_factor=amplitude / _unfaded_peak(components, 0, duration_s))


def _match_heave(components: AxisComponents, amplitude: float, acceleration: float,
                 duration_s: float) -> AxisComponents:
    """Scale frequencies (common factor) and amplitudes to hit both heave peaks.

    Peak acceleration / peak displacement grows as factor^2, except that the
    record window [0, duration_s] then covers a different stretch of the
    underlying signal, so the factor is found by a root search, not in closed
    form.
    """
    target = math.log(acceleration / amplitude)

    def mismatch(factor: float) -> float:
        scaled = components.scaled(omega_factor=factor)
        return math.log(_unfaded_peak(scaled, 2, duration_s) / _unfaded_peak(scaled, 0, duration_s)) - target

    guess = math.exp(-0.5 * mismatch(1.0))
    low, high = guess / 1.05, guess * 1.05
    for _ in range(40):
        if mismatch(low) <= 0.0 <= mismatch(high):
            break
        low, high = low / 1.2, high * 1.2
    else:
        raise RuntimeError("heave frequency scaling: no bracket found")
    factor = brentq(mismatch, low, high, xtol=1e-15, rtol=4.0 * np.finfo(float).eps)
    return _match_amplitude(components.scaled(omega_factor=factor), amplitude, duration_s)


def _matched_orders(axis: str) -> tuple[int, ...]:
    return (0, 2) if axis == "heave" else (0,)


def _table_peak(response: ShipResponse, axis: str, order: int) -> float:
    return response.heave_acceleration_mps2 if order == 2 else response.amplitude(axis)


def _match_table(components: AxisComponents, response: ShipResponse, axis: str,
                 duration_s: float) -> AxisComponents:
    amplitude = response.amplitude(axis)
    if axis == "heave":
        return _match_heave(components, amplitude, response.heave_acceleration_mps2, duration_s)
    return _match_amplitude(components, amplitude, duration_s)


def _fade_keeps_peaks(components: AxisComponents, axis: str, fade_s: float, duration_s: float) -> bool:
    """True if the faded record has the same matched peaks as the unfaded one."""
    def faded(t, m):
        return _faded(components, fade_s, t, m)

    dt = _grid_dt(components)
    return all(abs(_peak_abs(faded, order, duration_s, dt) / _unfaded_peak(components, order, duration_s) - 1.0)
               <= _MATCH_RTOL for order in _matched_orders(axis))


def _axis_components(response: ShipResponse, axis: str, seed: int, n_components: int,
                     ship_duration_s: float, ship_fade_s: float) -> AxisComponents:
    """Draw and scale one axis in ship time.

    A draw whose peaks fall inside the fade-in is rejected and the next one is
    taken from the same stream, so that the commanded (faded) record hits the
    table values, unless the record is shorter than ``_MIN_FADES`` fades,
    where that may be impossible and the first draw is kept.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, _AXIS_CODE[axis]]))
    omega_peak = 2.0 * math.pi / response.period_s(axis)
    attempts = _MAX_DRAWS if ship_duration_s >= _MIN_FADES * ship_fade_s else 1
    for _ in range(attempts):
        components = _match_table(_draw_components(omega_peak, n_components, rng), response, axis, ship_duration_s)
        if attempts == 1 or _fade_keeps_peaks(components, axis, ship_fade_s, ship_duration_s):
            break
    else:
        raise RuntimeError(f"{axis}: no draw in {_MAX_DRAWS} keeps its peaks out of the fade-in")
    for order in _matched_orders(axis):
        got = _unfaded_peak(components, order, ship_duration_s)
        expected = _table_peak(response, axis, order)
        if abs(got / expected - 1.0) > _MATCH_RTOL:
            raise RuntimeError(f"{axis} peak of derivative {order} = {got} misses the table value {expected}")
    return components


# --------------------------------------------------------------------------- profile


def _is_casadi(t) -> bool:
    return type(t).__module__.split(".")[0] == "casadi"


def _casadi_position(components: AxisComponents, fade_s: float, t):
    import casadi

    return component_position(casadi.DM(components.omega_rad_s), casadi.DM(components.amplitude),
                              casadi.DM(components.phase_rad), fade_s, t)


def component_position(omega, amplitude, phase, fade_s: float, t):
    """The faded sum of ``amplitude_i cos(omega_i t + phase_i)`` as a CasADi expression of ``t``
    (a scalar, a row or a column), the components given as CasADi columns: numbers, or symbols
    (one closed loop then serves every record of a duty, its components its parameters)."""
    import casadi

    column = t.size2() == 1
    if not (t.is_scalar() or t.is_row() or column):
        raise ValueError(f"t shape = {t.shape} must be a scalar or a vector")
    row = t.T if column and not t.is_scalar() else t
    n = row.size2()
    arguments = casadi.mtimes(omega, row) + casadi.repmat(phase, 1, n)
    x = casadi.mtimes(amplitude.T, casadi.cos(arguments))
    if fade_s > 0.0:
        u = casadi.fmin(casadi.fmax(row / fade_s, 0.0), 1.0)
        x = x * (u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2))
    return x.T if column and not t.is_scalar() else x


@dataclass(frozen=True, eq=False)
class SeaStateProfile:
    """A generated heave/pitch/roll record for one ship and sea state.

    Use ``sea_state_profile`` to build one.  Times are simulation times, i.e.
    already compressed by ``time_scale``.

    Attributes
    ----------
    response : ShipResponse
        Table 1 values the record is scaled to (unscaled periods).
    time_scale : float
        Time scaling factor k [-]; frequencies were divided by k.
    seed : int
        Random seed.
    duration_s : float
        Record length over which the peaks are matched [s].
    fade_s : float
        Fade-in duration [s].
    heave, pitch, roll : AxisComponents
        Components in simulation time [rad/s; m or rad; rad].
    """

    response: ShipResponse
    time_scale: float
    seed: int
    duration_s: float
    fade_s: float
    heave: AxisComponents
    pitch: AxisComponents
    roll: AxisComponents

    def __post_init__(self):
        _positive_finite("duration_s", self.duration_s, "s")
        if not (math.isfinite(self.fade_s) and self.fade_s >= 0.0):
            raise ValueError(f"fade_s = {_fmt(self.fade_s)} must be a non-negative finite number [s]")

    def components(self, axis: str) -> AxisComponents:
        """Components of ``axis`` ('heave', 'pitch' or 'roll')."""
        return getattr(self, _check_axis(axis))

    def position(self, axis: str, t):
        """Commanded displacement of ``axis``, fade-in included.

        Parameters
        ----------
        axis : str
            'heave' [m], 'pitch' [rad] or 'roll' [rad].
        t : float, numpy.ndarray or casadi SX/MX/DM
            Time [s]; casadi input must be a scalar or a vector.

        Returns
        -------
        float, numpy.ndarray or casadi expression
            Same kind (and shape) as ``t``.
        """
        components = self.components(axis)
        if _is_casadi(t):
            return _casadi_position(components, self.fade_s, t)
        x = _faded(components, self.fade_s, t, 0)
        return float(x) if np.ndim(t) == 0 else x

    def derivatives(self, axis: str, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact displacement, velocity and acceleration of ``axis``, fade-in included.

        Parameters
        ----------
        axis : str
            'heave', 'pitch' or 'roll'.
        t : array_like
            Time [s].

        Returns
        -------
        tuple of numpy.ndarray
            (x, xdot, xddot) [m, m/s, m/s^2 or rad, rad/s, rad/s^2].
        """
        return _faded_orders(self.components(axis), self.fade_s, t, 2)

    def sample(self, dt_s: float) -> pd.DataFrame:
        """All axes sampled every ``dt_s`` over [0, duration_s].

        Parameters
        ----------
        dt_s : float
            Sample interval [s].

        Returns
        -------
        pandas.DataFrame
            Columns t_s, heave_m, heave_velocity_mps, heave_acceleration_mps2,
            pitch_rad, pitch_rate_radps, pitch_acceleration_radps2, roll_rad,
            roll_rate_radps, roll_acceleration_radps2.
        """
        try:
            dt = float(dt_s)
        except (TypeError, ValueError):
            dt = math.nan
        if not (dt > 0.0 and dt <= self.duration_s):
            raise ValueError(f"dt_s = {_fmt(dt_s)} must be positive and at most duration_s = {self.duration_s}")
        n = int(math.floor(self.duration_s / dt * (1.0 + 1e-12))) + 1
        if n > MAX_SAMPLES:
            raise ValueError(f"dt_s = {_fmt(dt_s)} gives {n} samples; at most {MAX_SAMPLES} are allowed")
        t = np.arange(n) * dt
        columns = {"t_s": t}
        names = {
            "heave": ("heave_m", "heave_velocity_mps", "heave_acceleration_mps2"),
            "pitch": ("pitch_rad", "pitch_rate_radps", "pitch_acceleration_radps2"),
            "roll": ("roll_rad", "roll_rate_radps", "roll_acceleration_radps2"),
        }
        for axis, labels in names.items():
            columns.update(zip(labels, self.derivatives(axis, t)))
        return pd.DataFrame(columns)

    def amplitude(self, axis: str) -> float:
        """Table amplitude of ``axis``, unchanged by time scaling [m or rad]."""
        return self.response.amplitude(axis)

    def period_s(self, axis: str) -> float:
        """Table period of ``axis`` (heave: implied) after time scaling [s]."""
        return self.response.period_s(axis) * self.time_scale

    @property
    def heave_peak_acceleration_mps2(self) -> float:
        """Table heave acceleration after time scaling, a / k^2 [m/s^2]."""
        return self.response.heave_acceleration_mps2 / self.time_scale ** 2

    def peak(self, axis: str, order: int = 0, faded: bool = True) -> float:
        """max |d^order x / dt^order| of ``axis`` over [0, duration_s].

        Parameters
        ----------
        axis : str
            'heave', 'pitch' or 'roll'.
        order : int
            0 displacement, 1 velocity, 2 acceleration, ...
        faded : bool
            True for the commanded record (fade-in included), False for the
            steady components the table values are matched on.

        Returns
        -------
        float
            Peak [m or rad per s^order].
        """
        components = self.components(axis)
        if faded:
            def signal(t, m):
                return _faded(components, self.fade_s, t, m)
        else:
            signal = components.evaluate
        return _peak_abs(signal, int(order), self.duration_s, _grid_dt(components))


def _check_time_scale(time_scale) -> float:
    try:
        k = float(time_scale)
    except (TypeError, ValueError):
        k = math.nan
    if not (TIME_SCALE_MIN <= k <= TIME_SCALE_MAX):
        raise ValueError(f"time_scale = {_fmt(time_scale)} must be between {TIME_SCALE_MIN} and {TIME_SCALE_MAX}")
    return k


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _check_n_components(n_components) -> int:
    bounds = f"between {N_COMPONENTS_MIN} and {N_COMPONENTS_MAX}"
    if not _is_integer(n_components):
        raise ValueError(f"n_components = {_fmt(n_components)} must be an integer {bounds}")
    if not (N_COMPONENTS_MIN <= n_components <= N_COMPONENTS_MAX):
        raise ValueError(f"n_components = {_fmt(n_components)} must be {bounds}")
    return int(n_components)


def _check_seed(seed) -> int:
    if not _is_integer(seed) or seed < 0:
        raise ValueError(f"seed = {_fmt(seed)} must be a non-negative integer")
    return int(seed)


def _check_duration(duration_s) -> float:
    try:
        d = float(duration_s)
    except (TypeError, ValueError):
        d = math.nan
    if not (0.0 < d <= DURATION_MAX_S):
        raise ValueError(f"duration_s = {_fmt(duration_s)} must be positive and at most {DURATION_MAX_S:g}")
    return d


@functools.lru_cache(maxsize=1024)  # a record is a frozen value; a study certifies every point on the same seeds
def sea_state_profile(sea_state: int = 5, ship: str | Ship = "destroyer", time_scale: float = 1.0,
                      seed: int = 0, duration_s: float | None = None,
                      n_components: int = 40) -> SeaStateProfile:
    """Generate an irregular heave/pitch/roll record scaled to Table 1.

    Parameters
    ----------
    sea_state : int
        4, 5 or 6.
    ship : str or Ship
        A key of ``SHIPS`` or a custom ``Ship``.
    time_scale : float
        Time scaling factor k in [0.1, 2.0] [-]; frequencies are divided by k,
        so accelerations scale by 1 / k^2.
    seed : int
        Non-negative random seed; each axis draws from its own stream
        derived from (seed, axis).
    duration_s : float, optional
        Record length in simulation time, in (0, 7200] [s]; default
        300 s x time_scale.
    n_components : int
        Harmonic components per axis, 4 to 400.

    Returns
    -------
    SeaStateProfile
        Record whose peaks over [0, duration_s] equal the table amplitudes
        (and, for heave, the acceleration / k^2), faded or not (see the
        module docstring for records shorter than four fade-ins).
    """
    response = ship_response(sea_state, ship)
    k = _check_time_scale(time_scale)
    seed = _check_seed(seed)
    n_components = _check_n_components(n_components)
    duration = DEFAULT_SHIP_DURATION_S * k if duration_s is None else _check_duration(duration_s)
    ship_duration = duration / k
    axes = {axis: _axis_components(response, axis, seed, n_components, ship_duration, response.heave_period_s)
            .scaled(omega_factor=1.0 / k) for axis in AXES}
    return SeaStateProfile(response=response, time_scale=k, seed=seed, duration_s=duration,
                           fade_s=response.heave_period_s * k, **axes)
