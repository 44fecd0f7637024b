"""The |S| and |T| bounds hold only on MARGIN_GRID_RAD_S, and a narrow peak can fall between its
points.  A design whose verified gain or phase margin falls short is re-solved with the grid
refined where the verification measured it (design/systems/smsp_reserves.tightened_margins,
DesignMargins.margin_grid_rad_s).

The fixture ``tests/data/smsp_narrow_peak_design.json`` is the design that motivated this: front
(b)'s 2.4 mm point of the full Pareto study, whose three attempts all verified at 9.7-9.8 dB
because the heave |S| peak of the 22 kN / high plant, 1.54 at 1.61 Hz, lies between the grid's
1.571 and 1.655 Hz."""
from __future__ import annotations

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from design.control.cartesian import AXIS_GAIN_FIELDS
from design.systems.smsp import SMSPParams
from design.contract.checks import Check
from design.systems.smsp_design import (MARGIN_GRID_RAD_S, MARGIN_REFINEMENT, DesignMargins, SMSPDuty, SMSPRequirements,
                                         loop_function, split_values)
from design.systems.smsp_reserves import describe_margins, tightened_margins
from design.systems.smsp_checks import linear_checks

FIXTURE = Path(__file__).parents[1] / "data" / "smsp_narrow_peak_design.json"


def gain_margin_short(frequency_hz, measured=9.74):
    return Check("heave gain margin, all plants", measured, 10.0, "dB", False, "payload 22 kN, high", frequency_hz)


def test_the_default_grid_is_the_fixed_grid_so_default_optima_do_not_change():
    assert DesignMargins().margin_grid_rad_s() is MARGIN_GRID_RAD_S


def test_a_refined_grid_has_half_percent_steps_four_percent_either_side_of_each_frequency():
    grid_hz = DesignMargins(margin_grid_refined_at_hz=(1.62,)).margin_grid_rad_s() / (2 * np.pi)
    near = grid_hz[(grid_hz >= 1.62 / 1.04) & (grid_hz <= 1.62 * 1.04)]
    assert np.max(near[1:] / near[:-1]) <= 1.005 + 1e-9
    assert np.isclose(grid_hz, 1.62 / 1.005 ** 8).any() and np.isclose(grid_hz, 1.62 * 1.005 ** 8).any()
    assert set(np.round(MARGIN_GRID_RAD_S, 9)) <= set(np.round(grid_hz * 2 * np.pi, 9))
    assert len(MARGIN_REFINEMENT) == 17


@pytest.mark.parametrize("bad", [(0.0,), (-1.0,), (math.nan,), (math.inf,)])
def test_a_refinement_frequency_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError, match="margin_grid_refined_at_hz"):
        DesignMargins(margin_grid_refined_at_hz=bad).margin_grid_rad_s()


def test_a_gain_margin_short_at_a_new_frequency_refines_the_grid_and_keeps_the_reserve():
    m = tightened_margins(DesignMargins(), [gain_margin_short(1.6213)])
    assert m.margin_grid_refined_at_hz == (1.6213,)
    assert m.gain_margin_reserve_db == DesignMargins().gain_margin_reserve_db
    assert "margin grid refined at 1.621 Hz" in describe_margins(m)


def test_a_gain_margin_short_where_the_grid_is_refined_already_raises_the_reserve():
    m = tightened_margins(DesignMargins(margin_grid_refined_at_hz=(1.62,)), [gain_margin_short(1.63)])
    assert m.margin_grid_refined_at_hz == (1.62,)
    assert m.gain_margin_reserve_db == pytest.approx(DesignMargins().gain_margin_reserve_db + 1.0)


def test_a_phase_margin_short_refines_at_its_crossover_and_otherwise_has_no_remedy():
    pm = Check("heave phase margin, all plants", 59.95, 60.0, "deg", False, "payload 22 kN, high", 0.9)
    assert tightened_margins(DesignMargins(), [pm]).margin_grid_refined_at_hz == (0.9,)
    assert tightened_margins(DesignMargins(margin_grid_refined_at_hz=(0.9,)), [pm]) is None
    without_frequency = Check("heave phase margin, all plants", 59.95, 60.0, "deg", False)
    assert tightened_margins(DesignMargins(), [without_frequency]) is None


@pytest.fixture(scope="module")
def narrow_peak_design():
    data = json.loads(FIXTURE.read_text())
    return split_values(data["design"], SMSPParams(), data["structure"])


def test_verification_names_the_frequency_of_the_short_gain_margin(narrow_peak_design):
    p, gains = narrow_peak_design
    gm = next(c for c in linear_checks(p, gains, "feedforward", SMSPRequirements()) if c.requirement.startswith("heave gain"))
    assert not gm.passed and "22 kN" in gm.where and "high" in gm.where
    assert gm.frequency_hz == pytest.approx(1.62, abs=0.02)  # the peak the study's diagnosis found, 1.61 Hz
    assert gm.line().endswith("(1.62 Hz)")


def heave_sensitivity_rows(p, gains, grid, plant_name):
    """The |S| rows (>= 0 is met) of one plant on a grid, with the default reserves."""
    req = SMSPRequirements()
    plant = next(pl for pl in req.plants() if pl.name == plant_name)
    design_req = SMSPRequirements(gain_margin_db=req.gain_margin_db + DesignMargins().gain_margin_reserve_db)
    fn = loop_function(design_req, SMSPDuty().profile("design"), True, grid)
    vec = lambda g: ca.DM([getattr(g, f) for f in AXIS_GAIN_FIELDS])  # noqa: E731
    out = fn(ca.DM(plant.plant_params(p).to_list()), plant.payload_kg, plant.heave_offset_m, plant.branch,
             vec(gains.heave), vec(gains.pitch))
    return np.asarray(out[0]).ravel()


def test_the_refined_grid_sees_the_peak_the_fixed_grid_misses(narrow_peak_design):
    p, gains = narrow_peak_design
    gm = next(c for c in linear_checks(p, gains, "feedforward", SMSPRequirements()) if c.requirement.startswith("heave gain"))
    plant = gm.where
    on_fixed = heave_sensitivity_rows(p, gains, MARGIN_GRID_RAD_S, plant)
    refined = tightened_margins(DesignMargins(), [gm])
    on_refined = heave_sensitivity_rows(p, gains, refined.margin_grid_rad_s(), plant)
    assert on_fixed.min() > 0.0  # the optimiser saw this design as meeting 10.5 dB
    assert on_refined.min() < 0.0  # and now it does not


def test_a_check_with_or_without_a_frequency_survives_the_stored_json_round_trip():
    """Studies store rows as strict JSON and rebuild checks with Check(**c) (studies/cabin_study.py)."""
    from design.contract.checks import Verification
    v = Verification([gain_margin_short(1.62), Check("heave damping", 0.69, 0.7, "-", False, "payload 0 kN")])
    back = [Check(**c) for c in json.loads(json.dumps(v.as_dict(), allow_nan=False))["checks"]]
    assert back == v.checks
    assert back[1].line() == "FAIL  heave damping: 0.69 - (limit 0.7 -)  at payload 0 kN"


def test_a_supply_that_ran_short_of_the_load_raises_the_supply_reserve_and_only_it():
    short = Check("load pressure below Ps (payload 22 kN), smallest margin", -1.0, 0.0, "MPa", False)
    m = tightened_margins(DesignMargins(), [short])
    assert m.supply_reserve_pa == pytest.approx(DesignMargins().supply_reserve_pa + 1.2e6)
    assert m.pressure_reserve_pa == DesignMargins().pressure_reserve_pa
    guard = Check("load pressure above Ps/6 (payload 0 kN), smallest margin", -0.1, 0.0, "MPa", False)
    m = tightened_margins(DesignMargins(), [guard])
    assert m.pressure_reserve_pa == pytest.approx(DesignMargins().pressure_reserve_pa + 0.5e6)
    assert m.supply_reserve_pa == DesignMargins().supply_reserve_pa
    assert "supply reserve 3.2 MPa" in describe_margins(tightened_margins(DesignMargins(), [short]))


def test_a_precharge_above_the_lowest_working_pressure_raises_the_precharge_reserve():
    high = Check("pre-charge below the lowest working pressure (payload 0 kN)", -0.4, 0.0, "MPa", False)
    m = tightened_margins(DesignMargins(), [high])
    assert m.precharge_reserve_pa == pytest.approx(DesignMargins().precharge_reserve_pa + 0.6e6)
    assert m.supply_reserve_pa == DesignMargins().supply_reserve_pa
