"""Where a front point starts (studies/smsp_pareto.warm_start): a chain goes on from its last
solved design, not from the design of a point Ipopt gave up on."""
from studies.smsp_pareto import warm_start

SOLVED = {"solved": True, "x.bore_m": 0.058, "x.pump_power_w": 30.8e3}
ANCHOR = {"bore_m": 0.06, "pump_power_w": 31e3}


def test_cold_and_anchor_starts():
    assert warm_start("cold", SOLVED) is None
    assert warm_start("anchor", {**SOLVED, "_anchor": ANCHOR}) == ANCHOR


def test_after_a_solved_point_the_chain_starts_from_it():
    assert warm_start("previous", SOLVED) == {"bore_m": 0.058, "pump_power_w": 30.8e3}


def test_after_an_unsolved_point_the_chain_starts_from_the_last_solved_design():
    failed = {"solved": False, "x.bore_m": 0.09, "x.pump_power_w": 90e3, "_last_solved": ANCHOR}
    assert warm_start("previous", failed) == ANCHOR


def test_with_nothing_solved_yet_the_failed_design_is_still_a_start():
    failed = {"solved": False, "x.bore_m": 0.09, "x.pump_power_w": 90e3, "_last_solved": None}
    assert warm_start("previous", failed) == {"bore_m": 0.09, "pump_power_w": 90e3}
    assert warm_start("previous", None) is None
