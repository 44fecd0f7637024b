"""A design that fails verification is re-solved with the reserves its failed checks call for
(design/systems/smsp_reserves.tightened_margins, the SMSP's reserved_case).  The rules are checked on the failures the full SMSP
studies produced (destroyer SS5 at time scale 1: 9.73 mm heave and a spool at 1.065 of its
rating; the 24 L front point: 8.03 mm)."""
from __future__ import annotations

import pytest

from design.contract.checks import Check
from design.systems.smsp_design import DesignMargins
from design.systems.smsp_reserves import tightened_margins


def failed(requirement, measured, limit, unit="-"):
    return Check(requirement, measured, limit, unit, False)


def test_a_tracking_failure_scales_the_tracking_fraction_by_limit_over_measured():
    m = tightened_margins(DesignMargins(), [failed("heave tracking error (payload 22 kN)", 8.031, 6.4, "mm")])
    assert m.tracking_fraction == pytest.approx(0.8 * 6.4 / 8.031 * 0.9)
    assert m.spool_reserve == 0.0 and m.pressure_reserve_pa == DesignMargins().pressure_reserve_pa


def test_the_worst_tracking_failure_sets_the_fraction_and_a_spool_overrun_adds_twice_its_excess():
    m = tightened_margins(DesignMargins(), [failed("heave tracking error (payload 22 kN)", 9.73, 6.4, "mm"),
                                            failed("pitch tracking error (payload 0 kN)", 0.11, 0.1, "deg"),
                                            failed("valve within rating, largest spool command (payload 22 kN)", 1.065, 1.0)])
    assert m.tracking_fraction == pytest.approx(0.8 * 6.4 / 9.73 * 0.9)
    # SPOOL_RESERVE_PER_EXCESS: the worst record's excess falls by about half the reserve added
    assert m.spool_reserve == pytest.approx(2.0 * 0.065 + 0.02)


def test_a_small_spool_overrun_still_adds_five_percent_to_the_existing_reserve():
    m = tightened_margins(DesignMargins(spool_reserve=0.05),
                          [failed("valve within rating, largest spool command (payload 0 kN)", 1.005, 1.0)])
    assert m.spool_reserve == pytest.approx(0.10)


def test_a_pressure_shortfall_adds_to_the_pressure_reserve():
    m = tightened_margins(DesignMargins(), [failed("load pressure above Ps/6 (payload 0 kN), smallest margin", -0.65, 0.0, "MPa")])
    assert m.pressure_reserve_pa == pytest.approx(0.5e6 + 0.65e6 + 0.2e6)


def test_a_failure_no_reserve_can_help_stops_the_retries():
    assert tightened_margins(DesignMargins(), [failed("mast within travel (payload 0 kN)", 1.6, 1.5, "m")]) is None


def test_a_pump_short_over_the_record_adds_one_and_a_half_times_its_shortfall_to_the_demand():
    """The batch's SS4 / time-scale-1 cases: the simulated valves drew 0.63 L/min more over the
    record than the pump could give; a retry asks the pump rows for 1.5 x that (at least 0.5 L/min)."""
    lpm = 1e-3 / 60.0
    m = tightened_margins(DesignMargins(), [failed("pump capacity over the record (payload 22 kN)", -0.6312, 0.0, "L/min")])
    assert m.pump_reserve_m3_s == pytest.approx(1.5 * 0.6312 * lpm)
    small = tightened_margins(m, [failed("pump capacity over the record (payload 0 kN)", -0.1, 0.0, "L/min")])
    assert small.pump_reserve_m3_s == pytest.approx(m.pump_reserve_m3_s + 0.5 * lpm)
