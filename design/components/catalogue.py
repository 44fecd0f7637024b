"""Catalogue parts: snap a continuous SMSP hardware design onto parts one can buy.

Data (``design/components/data``, each file's header gives source, readings and units):

* ``iso3320_cylinders.csv`` - ISO 3320 cylinder bores and piston-rod diameters [mm].
* ``bladder_accumulators.csv`` - HYDAC SB330 bladder accumulators [L, bar]; a bank is
  n = 1..6 identical units in parallel.
* ``parker_pv_pumps.csv`` and ``parker_pv_power_compensators.csv`` - Parker PV axial piston
  pumps and their power-compensator ratings, from the appendix of
  ``seeds/003_151758862a67d8c1.txt`` (catalogue HY30-3243/UK, "Code Displacement" list and
  the page-7 table "Power compensator"; the readings of the garbled text are in the headers).

Everything returned is SI: m, m^3, m^3/rev, Pa, W, m^3/s.

Readings and choices
--------------------
* The SMSP's ``pump_power_w`` is compared with the compensator's nominal (drive) power at
  1500 min^-1 as it stands; the pump efficiency (about 0.9) is not taken off.
* ``max_flow_m3_s`` is geometric, displacement x 1500 min^-1 (the catalogue's reference
  speed); the seed's selection-table flows were lost in the text extraction.
* For a compensator rating, the pump is the smallest displacement offered with that rating
  whose geometric flow times the supply pressure reaches the rating, i.e. the pump can
  really deliver its rated power at the supply pressure.
* Banks with the same total volume are listed once, with the fewest units.
"""
from __future__ import annotations

import csv
import functools
import itertools
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

_DATA_PACKAGE = "design.components"
BAR_PA = 1e5
LITRE_M3 = 1e-3
MM_M = 1e-3
CM3_M3 = 1e-6
PUMP_SPEED_RPM = 1500.0
"""Reference speed of the PV catalogue ("Output flow at 1500 min-1", seeds/003 appendix)."""
MAX_UNITS_PER_BANK = 6
_SNAP_RTOL = 1e-9


@dataclass(frozen=True)
class AccumulatorBank:
    """``n_units`` identical bladder accumulators in parallel."""

    n_units: int
    unit_volume_m3: float
    total_volume_m3: float
    max_pressure_pa: float
    series: str

    @property
    def label(self) -> str:
        """E.g. ``"2 x 13 L SB330"``."""
        return f"{self.n_units} x {self.unit_volume_m3 / LITRE_M3:g} L {self.series}"


@dataclass(frozen=True)
class PumpOption:
    """One Parker PV size with one power-compensator rating."""

    displacement_m3_rev: float
    compensator_power_w: float
    max_pressure_pa: float
    max_flow_m3_s: float
    """Geometric flow at ``PUMP_SPEED_RPM`` [m^3/s]."""
    model: str
    compensator_code: str

    @property
    def label(self) -> str:
        """E.g. ``"PV063 with 30 kW compensator"``."""
        return f"{self.model} with {self.compensator_power_w / 1e3:g} kW compensator"


# --- data files ------------------------------------------------------------------------------
@functools.cache
def _rows(filename: str) -> tuple[dict, ...]:
    """Rows of ``data/<filename>`` as dicts of strings; ``#`` lines are comments."""
    with resources.files(_DATA_PACKAGE).joinpath("data", filename).open("r", encoding="utf-8") as handle:
        lines = [line for line in handle if line.strip() and not line.lstrip().startswith("#")]
    return tuple(csv.DictReader(lines))


def _frozen(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def _iso3320_m(kind: str) -> np.ndarray:
    return _frozen(sorted(float(r["diameter_mm"]) / 1e3 for r in _rows("iso3320_cylinders.csv") if r["kind"] == kind))


@functools.cache
def bore_series_m() -> np.ndarray:
    """ISO 3320 cylinder bores, ascending [m] (read-only array)."""
    return _iso3320_m("bore")


@functools.cache
def rod_series_m() -> np.ndarray:
    """ISO 3320 piston-rod diameters, ascending [m] (read-only array)."""
    return _iso3320_m("rod")


@functools.cache
def accumulator_options(max_units: int = MAX_UNITS_PER_BANK) -> tuple[AccumulatorBank, ...]:
    """Banks of 1..``max_units`` identical SB330 units, ascending in total volume.

    A total that several banks reach (1 x 10 L = 2 x 5 L) is listed once, with the fewest
    units.
    """
    if isinstance(max_units, bool) or not isinstance(max_units, int) or max_units < 1:
        raise ValueError(f"max_units = {max_units!r} must be an integer >= 1")
    banks: dict[float, AccumulatorBank] = {}
    for n in range(1, max_units + 1):
        for row in _rows("bladder_accumulators.csv"):
            unit_l = float(row["nominal_volume_l"])
            key = round(n * unit_l, 6)
            if key not in banks:
                banks[key] = AccumulatorBank(n, unit_l * LITRE_M3, key * LITRE_M3,
                                             float(row["max_pressure_bar"]) * BAR_PA, row["series"])
    return tuple(banks[key] for key in sorted(banks))


@functools.cache
def pump_options() -> tuple[PumpOption, ...]:
    """Every (PV size, power compensator) pair the catalogue offers, by power then size."""
    options = []
    for comp in _rows("parker_pv_power_compensators.csv"):
        frames = set(comp["frames"].split())
        for pump in _rows("parker_pv_pumps.csv"):
            if pump["frame"] in frames:
                displacement = float(pump["displacement_cm3_rev"]) * CM3_M3
                options.append(PumpOption(
                    displacement_m3_rev=displacement,
                    compensator_power_w=float(comp["nominal_power_kw"]) * 1e3,
                    max_pressure_pa=float(pump["max_pressure_bar"]) * BAR_PA,
                    max_flow_m3_s=displacement * PUMP_SPEED_RPM / 60.0,
                    model=pump["model"],
                    compensator_code=comp["code"]))
    return tuple(sorted(options, key=lambda o: (o.compensator_power_w, o.displacement_m3_rev)))


@functools.cache
def displacement_series_m3_rev() -> np.ndarray:
    """Parker PV displacements, ascending [m^3/rev]."""
    return _frozen(sorted(float(r["displacement_cm3_rev"]) * CM3_M3 for r in _rows("parker_pv_pumps.csv")))


@functools.cache
def compensator_power_series_w() -> np.ndarray:
    """Parker PV power-compensator nominal ratings, ascending [W]."""
    return _frozen(sorted(float(r["nominal_power_kw"]) * 1e3 for r in _rows("parker_pv_power_compensators.csv")))


@functools.cache
def accumulator_volume_series_m3() -> np.ndarray:
    """Total volumes of ``accumulator_options()``, ascending [m^3]."""
    return _frozen([bank.total_volume_m3 for bank in accumulator_options()])


# --- lookups ---------------------------------------------------------------------------------
def _checked(value, series, name: str, unit: str = "") -> tuple[float, np.ndarray]:
    """``value`` as a float, snapped onto a series entry it equals to 1e-9; range-checked."""
    values = np.asarray(series, dtype=float)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"{name}: the catalogue series must be a non-empty 1-D sequence")
    values = np.sort(values)
    low, high = float(values[0]), float(values[-1])
    span = f"the catalogue range is {low:g} .. {high:g}" + (f" {unit}" if unit else "")
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r} is not a number; {span}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number; {span}") from None
    if not math.isfinite(number) or number < 0.0:
        raise ValueError(f"{name} = {value!r} must be a finite number >= 0; {span}")
    close = np.isclose(values, number, rtol=_SNAP_RTOL, atol=0.0)
    if close.any():
        number = float(values[np.argmax(close)])
    if number > high:
        raise ValueError(f"{name} = {value!r} is above the whole catalogue; {span}")
    return number, values


def neighbours(value, series, n: int = 1, *, name: str = "value") -> np.ndarray:
    """The ``n`` catalogue values at or just below ``value`` and the ``n`` at or just above.

    An exact catalogue value is its own neighbour on both sides, so with ``n = 1`` it comes
    back alone.  Clipped at the ends (a value below the smallest entry gives the smallest
    ``n``).  Raises ``ValueError`` for NaN, infinity, a negative value or one above the
    largest entry.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n = {n!r} must be an integer >= 1")
    number, values = _checked(value, series, name)
    below = values[values <= number][-n:]
    above = values[values >= number][:n]
    return _frozen(np.union1d(below, above))


def smallest_at_least(value, series, *, name: str = "value") -> float:
    """The smallest catalogue value >= ``value``; ``ValueError`` as in ``neighbours``."""
    number, values = _checked(value, series, name)
    return float(values[values >= number][0])


# --- SMSP design -----------------------------------------------------------------------------
SNAPPED_KEYS = ("bore_m", "accumulator_volume_m3", "pump_power_w", "supply_pressure_pa")


def _power_ratings_w(pump_power_w) -> list[float]:
    """The smallest compensator rating >= the power and the rating below it (if any)."""
    series = compensator_power_series_w()
    at_least = smallest_at_least(pump_power_w, series, name="pump_power_w")
    lower = series[series < at_least]
    return ([float(lower[-1])] if lower.size else []) + [at_least]


def _pump_for(power_w: float, supply_pa: float) -> PumpOption | None:
    """Smallest PV size with this rating that delivers the rating at ``supply_pa``."""
    for option in pump_options():  # sorted by power, then displacement
        if (option.compensator_power_w == power_w and option.max_pressure_pa >= supply_pa
                and option.max_flow_m3_s * supply_pa >= power_w):
            return option
    return None


def _supply_pressure_pa(value) -> float:
    """Supply pressure, at most what both a pump and an accumulator of the catalogue hold."""
    ceiling = min(max(o.max_pressure_pa for o in pump_options()),
                  max(b.max_pressure_pa for b in accumulator_options()))
    number, _ = _checked(value, [0.0, ceiling], "supply_pressure_pa", "Pa")
    if number <= 0.0:
        raise ValueError(f"supply_pressure_pa = {value!r} must be > 0; the catalogue range is 0 .. {ceiling:g} Pa")
    return number


def _positive(value, series, name: str, unit: str) -> float:
    number, values = _checked(value, series, name, unit)
    if number <= 0.0:
        raise ValueError(f"{name} = {value!r} must be > 0; the catalogue range is "
                         f"{values[0]:g} .. {values[-1]:g} {unit}")
    return number


def catalogue_neighbours(continuous: dict) -> list[dict]:
    """Catalogue combinations around a continuous SMSP hardware design.

    ``continuous`` holds at least ``bore_m``, ``accumulator_volume_m3``, ``pump_power_w`` and
    ``supply_pressure_pa`` (SI); other keys are passed through unchanged, as is the supply
    pressure.  Candidates: the ISO 3320 bore below and above (an exact ISO bore alone), the
    accumulator bank volume below and above (likewise), and the smallest compensator
    rating >= ``pump_power_w`` together with the rating below it.  Each rating gets the
    smallest PV size that delivers it at the supply pressure; a rating no PV size can deliver
    there (pressure above the pump's or the accumulator's maximum, or too little flow) is
    dropped.  Each candidate carries a ``catalogue_parts`` string, e.g.
    ``"bore 63 mm (ISO 3320), 2 x 13 L SB330, PV063 with 30 kW compensator"``.

    Raises ``KeyError`` for a missing key, ``ValueError`` for a negative, zero, NaN or too
    large value (naming the field, the value and the catalogue range) and when no candidate
    is left.
    """
    missing = [key for key in SNAPPED_KEYS if key not in continuous]
    if missing:
        raise KeyError(f"continuous design lacks {', '.join(missing)}; needs {', '.join(SNAPPED_KEYS)}")
    bore = _positive(continuous["bore_m"], bore_series_m(), "bore_m", "m")
    volume = _positive(continuous["accumulator_volume_m3"], accumulator_volume_series_m3(),
                       "accumulator_volume_m3", "m^3")
    power = _positive(continuous["pump_power_w"], compensator_power_series_w(), "pump_power_w", "W")
    supply = _supply_pressure_pa(continuous["supply_pressure_pa"])

    bores = neighbours(bore, bore_series_m(), name="bore_m")
    volumes = neighbours(volume, accumulator_volume_series_m3(), name="accumulator_volume_m3")
    banks = [b for b in accumulator_options() if b.total_volume_m3 in volumes and b.max_pressure_pa >= supply]
    if not banks:
        raise ValueError(f"no accumulator bank near accumulator_volume_m3 = {volume:g} holds "
                         f"supply_pressure_pa = {supply:g} Pa")
    ratings = _power_ratings_w(power)
    pumps = [p for p in (_pump_for(rating, supply) for rating in ratings) if p is not None]
    if not pumps:
        largest = max(o.max_flow_m3_s for o in pump_options())
        raise ValueError(f"no Parker PV size delivers pump_power_w = {power:g} W (ratings {ratings}) at "
                         f"supply_pressure_pa = {supply:g} Pa: that needs {max(ratings) / supply:g} m^3/s, "
                         f"the largest PV gives {largest:g} m^3/s at 1500 min-1")

    candidates = []
    for bore_m, bank, pump in itertools.product(bores, banks, pumps):
        candidate = dict(continuous)
        candidate.update(bore_m=float(bore_m), accumulator_volume_m3=bank.total_volume_m3,
                         pump_power_w=pump.compensator_power_w, supply_pressure_pa=continuous["supply_pressure_pa"])
        candidate["catalogue_parts"] = f"bore {bore_m / MM_M:g} mm (ISO 3320), {bank.label}, {pump.label}"
        candidates.append(candidate)
    return candidates
