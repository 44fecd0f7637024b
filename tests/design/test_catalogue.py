"""Checks of the catalogue parts (design/components/catalogue.py and its data files).

Numbers from documents, with their source:
* PV displacements 16-270 cm3/rev, nominal pressure 350 bar, power-compensator ratings
  3-132 kW: seeds/003_151758862a67d8c1.txt, Appendix C (Parker catalogue HY30-3243/UK),
  "Characteristics" page (line ~877, "from 16 to [2]70"; "pN 350"), ordering code
  "Code Displacement" list (line ~917) and page-7 table "Power compensator" (line ~1001).
* ISO 3320 bores and rods, HYDAC SB330 volumes and 330 bar: the issue "Catalogue parts"
  (ISO 3320; HYDAC brochure E 3.201), not in the seeds.
"""
import math
import re

import numpy as np
import pytest

from design.components import catalogue as cat

SMSP = {"bore_m": 0.083, "accumulator_volume_m3": 0.114, "pump_power_w": 90e3,
        "supply_pressure_pa": 13.8e6, "rod_to_bore": 5.1 / 8.3, "stroke_m": 3.36}
"""The paper's design (seeds/000, sec. 2.2 and 2.4) plus two pass-through keys."""


# --- data ------------------------------------------------------------------------------------
@pytest.mark.parametrize("series", [cat.bore_series_m, cat.rod_series_m, cat.displacement_series_m3_rev,
                                    cat.compensator_power_series_w, cat.accumulator_volume_series_m3])
def test_series_are_sorted_unique_positive_and_read_only(series):
    values = series()
    assert values.size > 0
    assert np.all(np.diff(values) > 0)
    assert values[0] > 0
    with pytest.raises(ValueError):
        values[0] = 1.0


def test_iso3320_in_metres():
    bores, rods = cat.bore_series_m(), cat.rod_series_m()
    assert 0.063 in bores  # 63 mm bore
    assert (bores.size, bores[0], bores[-1]) == (23, 0.008, 0.4)
    assert (rods.size, rods[0], rods[-1]) == (35, 0.004, 0.36)
    assert 0.083 not in bores  # the paper's 8.3 cm bore is not an ISO size


def test_pv_range_per_seed_appendix():
    # seeds/003 Appendix C: "Displacement [cm3/rev] from 16 to [2]70", "pN 350" bar.
    displacements_cm3 = cat.displacement_series_m3_rev() / 1e-6
    assert displacements_cm3[0] == pytest.approx(16) and displacements_cm3[-1] == pytest.approx(270)
    # every code of the seed's "Code Displacement" list (line ~917) is in the data
    for code in (16, 20, 23, 63, 80, 92, 140, 180, 270):
        assert np.any(np.isclose(displacements_cm3, code))
    assert {o.max_pressure_pa for o in cat.pump_options()} == {350e5}
    # seeds/003 page-7 table "Power compensator": 16 ratings, B = 3 kW ... code 3 = 132 kW
    ratings_kw = cat.compensator_power_series_w() / 1e3
    assert ratings_kw.size == 16
    assert (ratings_kw[0], ratings_kw[-1]) == (3.0, 132.0)
    assert 22.0 in ratings_kw and 110.0 in ratings_kw  # the two rows whose "2"s were lost


def test_compensator_torque_matches_power_at_1500_rpm():
    """The restored torques (seeds/003 page-7 table) are power / speed plus 1-3 %."""
    rows = cat._rows("parker_pv_power_compensators.csv")
    omega = 2 * math.pi * cat.PUMP_SPEED_RPM / 60.0
    for row in rows:
        ratio = float(row["nominal_torque_nm"]) * omega / (float(row["nominal_power_kw"]) * 1e3)
        assert 1.0 < ratio < 1.03, row


def test_pump_options_flow_and_offer():
    options = cat.pump_options()
    pv270 = [o for o in options if o.model == "PV270"]
    assert pv270 and all(o.max_flow_m3_s == pytest.approx(270e-6 * 25.0) for o in pv270)  # 405 L/min
    assert {o.compensator_power_w for o in pv270} == {37e3, 45e3, 55e3, 75e3, 90e3, 110e3, 132e3}
    # the smallest ratings only on frame 1, the largest only on the PV270
    assert {o.model for o in options if o.compensator_power_w == 3e3} == {"PV016", "PV020", "PV023"}
    assert {o.model for o in options if o.compensator_power_w == 132e3} == {"PV270"}


def test_compensator_frames_follow_the_seed_x_counts():
    """seeds/003 page-7 "Power compensator" table: x marks per row B-E 1, G-H 2, K-S 3,
    T-W 4, Y-Z 3, 110 kW 2, 132 kW 1; read as contiguous frame runs moving up with power."""
    rows = cat._rows("parker_pv_power_compensators.csv")
    counts = {row["code"]: len(row["frames"].split()) for row in rows}
    assert counts == {"B": 1, "C": 1, "D": 1, "E": 1, "G": 2, "H": 2, "K": 3, "M": 3, "S": 3,
                      "T": 4, "U": 4, "W": 4, "Y": 3, "Z": 3, "2": 2, "3": 1}
    runs = [[int(f) for f in row["frames"].split()] for row in rows]
    for run in runs:
        assert run == list(range(run[0], run[-1] + 1))
    assert [r[0] for r in runs] == sorted(r[0] for r in runs)
    assert [r[-1] for r in runs] == sorted(r[-1] for r in runs)


def test_accumulator_banks():
    banks = cat.accumulator_options()
    totals = [b.total_volume_m3 for b in banks]
    assert totals == sorted(totals) and len(set(totals)) == len(totals)
    for b in banks:
        assert 1 <= b.n_units <= 6
        assert b.total_volume_m3 == pytest.approx(b.n_units * b.unit_volume_m3)
        assert b.max_pressure_pa == 330e5
    assert totals[0] == pytest.approx(0.5e-3) and totals[-1] == pytest.approx(6 * 50e-3)
    ten = [b for b in banks if b.total_volume_m3 == pytest.approx(10e-3)]
    assert len(ten) == 1 and ten[0].n_units == 1  # 1 x 10 L, not 2 x 5 L
    assert ten[0].label == "1 x 10 L SB330"
    with pytest.raises(ValueError, match="max_units"):
        cat.accumulator_options(0)


# --- lookups ---------------------------------------------------------------------------------
SERIES = [1.0, 2.0, 5.0, 10.0]


@pytest.mark.parametrize("value, series", [(1.2, SERIES), (2.0001, SERIES), (4.99, SERIES), (9.5, SERIES),
                                           (0.063 * 1.3, cat.bore_series_m()),
                                           (0.114, cat.accumulator_volume_series_m3())])
def test_neighbours_bracket(value, series):
    low, high = cat.neighbours(value, series)
    assert low < value < high
    assert not any(low < s < high for s in series)


def test_neighbours_exact_and_ends():
    assert list(cat.neighbours(5.0, SERIES)) == [5.0]
    assert list(cat.neighbours(5.0 * (1 + 1e-12), SERIES)) == [5.0]
    assert list(cat.neighbours(5.0, SERIES, n=2)) == [2.0, 5.0, 10.0]
    assert list(cat.neighbours(3.0, SERIES, n=2)) == [1.0, 2.0, 5.0, 10.0]
    assert list(cat.neighbours(0.5, SERIES, n=2)) == [1.0, 2.0]  # clipped below
    assert list(cat.neighbours(10.0, SERIES, n=3)) == [2.0, 5.0, 10.0]
    assert list(cat.neighbours(0.063, cat.bore_series_m())) == [0.063]
    assert list(cat.neighbours(0.083, cat.bore_series_m())) == [0.08, 0.1]


def test_smallest_at_least():
    assert cat.smallest_at_least(2.0, SERIES) == 2.0
    assert cat.smallest_at_least(2.1, SERIES) == 5.0
    assert cat.smallest_at_least(0.0, SERIES) == 1.0
    assert cat.smallest_at_least(29e3, cat.compensator_power_series_w()) == 30e3


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), 10.5, "abc", None, True])
def test_lookups_reject_bad_values(bad):
    for lookup in (cat.neighbours, cat.smallest_at_least):
        with pytest.raises(ValueError, match=r"width = .* 1 \.\. 10"):
            lookup(bad, SERIES, name="width")


def test_neighbours_rejects_bad_n():
    with pytest.raises(ValueError, match="n = 0"):
        cat.neighbours(2.0, SERIES, n=0)


# --- SMSP candidates -------------------------------------------------------------------------
_PARTS = re.compile(r"bore (?P<bore>[\d.]+) mm \(ISO 3320\), (?P<n>\d) x (?P<unit>[\d.]+) L SB330, "
                    r"(?P<model>PV\d{3}) with (?P<kw>[\d.]+) kW compensator")


def _assert_in_catalogue(candidate, supply_pa):
    parts = _PARTS.fullmatch(candidate["catalogue_parts"])
    assert parts, candidate["catalogue_parts"]
    assert candidate["bore_m"] in cat.bore_series_m()
    assert candidate["bore_m"] == pytest.approx(float(parts["bore"]) * 1e-3)
    bank = [b for b in cat.accumulator_options() if b.total_volume_m3 == candidate["accumulator_volume_m3"]]
    assert len(bank) == 1
    assert (bank[0].n_units, bank[0].unit_volume_m3) == (int(parts["n"]), pytest.approx(float(parts["unit"]) * 1e-3))
    pump = [o for o in cat.pump_options()
            if o.model == parts["model"] and o.compensator_power_w == candidate["pump_power_w"]]
    assert len(pump) == 1  # that PV size is offered with that compensator
    assert candidate["pump_power_w"] == pytest.approx(float(parts["kw"]) * 1e3)
    assert pump[0].max_flow_m3_s * supply_pa >= candidate["pump_power_w"]  # it delivers at Ps


def test_smsp_design_candidates():
    candidates = cat.catalogue_neighbours(SMSP)
    assert len(candidates) == 2 * 2 * 2
    for c in candidates:
        _assert_in_catalogue(c, SMSP["supply_pressure_pa"])
        assert c["supply_pressure_pa"] == SMSP["supply_pressure_pa"]
        assert (c["rod_to_bore"], c["stroke_m"]) == (SMSP["rod_to_bore"], SMSP["stroke_m"])
    assert {c["bore_m"] for c in candidates} == {0.08, 0.1}
    assert sorted({c["accumulator_volume_m3"] for c in candidates}) == pytest.approx([0.1, 0.12])  # 2 x 50, 5 x 24 L
    assert {c["pump_power_w"] for c in candidates} == {75e3, 90e3}
    # 90 kW at 13.8 MPa is 391 L/min: only the PV270 (405 L/min at 1500 min-1) delivers it
    assert all("PV270" in c["catalogue_parts"] for c in candidates)
    assert SMSP["bore_m"] == 0.083  # the input is not modified


def test_exact_catalogue_design_and_example_string():
    design = {"bore_m": 0.063, "accumulator_volume_m3": 0.026, "pump_power_w": 30e3, "supply_pressure_pa": 21e6}
    candidates = cat.catalogue_neighbours(design)
    assert len(candidates) == 1 * 1 * 2  # exact bore and bank; 30 kW and the 22 kW below
    assert candidates[-1]["catalogue_parts"] == "bore 63 mm (ISO 3320), 2 x 13 L SB330, PV063 with 30 kW compensator"
    # 22 kW at 21 MPa needs 1.05e-3 m^3/s: PV023 (0.58e-3) and PV032 (0.8e-3) are too small
    assert candidates[0]["catalogue_parts"].endswith("PV046 with 22 kW compensator")
    for c in candidates:
        _assert_in_catalogue(c, design["supply_pressure_pa"])


def test_bottom_of_the_range_is_clipped():
    design = {"bore_m": 0.005, "accumulator_volume_m3": 0.2e-3, "pump_power_w": 1e3, "supply_pressure_pa": 10e6}
    (only,) = cat.catalogue_neighbours(design)
    assert only["catalogue_parts"] == "bore 8 mm (ISO 3320), 1 x 0.5 L SB330, PV016 with 3 kW compensator"


def test_undeliverable_pump_ratings_are_dropped():
    # 132 kW only on the PV270 (6.75e-3 m^3/s): it delivers 132 kW above 19.6 MPa only,
    # while the 110 kW rating below is delivered above 16.3 MPa.
    design = dict(SMSP, pump_power_w=120e3, supply_pressure_pa=18e6)
    candidates = cat.catalogue_neighbours(design)
    assert {c["pump_power_w"] for c in candidates} == {110e3}
    assert len(candidates) == 2 * 2 * 1
    with pytest.raises(ValueError, match=r"pump_power_w = 120000 W .* supply_pressure_pa = 1e\+07 Pa"):
        cat.catalogue_neighbours(dict(SMSP, pump_power_w=120e3, supply_pressure_pa=10e6))


@pytest.mark.parametrize("field, value, allowed", [
    ("bore_m", -0.05, r"0\.008 \.\. 0\.4"),
    ("bore_m", float("nan"), r"0\.008 \.\. 0\.4"),
    ("bore_m", 0.45, r"0\.008 \.\. 0\.4"),
    ("bore_m", 0.0, r"0\.008 \.\. 0\.4"),
    ("accumulator_volume_m3", 0.35, r"0\.0005 \.\. 0\.3"),
    ("accumulator_volume_m3", -1.0, r"0\.0005 \.\. 0\.3"),
    ("pump_power_w", 140e3, r"3000 \.\. 132000"),
    ("pump_power_w", float("inf"), r"3000 \.\. 132000"),
    ("supply_pressure_pa", 34e6, r"0 \.\. 3\.3e\+07"),  # above the SB330's 330 bar
    ("supply_pressure_pa", 0.0, r"0 \.\. 3\.3e\+07"),
])
def test_candidates_reject_bad_input(field, value, allowed):
    with pytest.raises(ValueError, match=rf"{field} = {re.escape(repr(value))}.*{allowed}"):
        cat.catalogue_neighbours(dict(SMSP, **{field: value}))


def test_candidates_need_every_snapped_key():
    design = dict(SMSP)
    del design["pump_power_w"]
    with pytest.raises(KeyError, match="pump_power_w"):
        cat.catalogue_neighbours(design)
