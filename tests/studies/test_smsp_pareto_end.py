"""Where a front ends (optimize.pareto.beyond_end, studies/smsp_pareto): the front's own
extreme is solved last in its chain, and grid values below it are reported as beyond the end,
not as failed points.  Rows here are built by hand: the solves are the full study's job."""
import math

from optimize.pareto import beyond_end
from design.systems.smsp_design import OBJECTIVES
from studies.smsp_pareto import BEYOND_END, ENERGY_FRONT_MARGINS, FRONTS, chains, mark_fronts, point_problem


def test_only_unacceptable_points_below_the_end_are_beyond_it():
    assert beyond_end([24.0, 12.0, 8.0, 13.0], [True, False, False, False], 12.9) == [False, True, True, False]
    assert beyond_end([12.0], [True], 12.9) == [False]  # a verified design is never "beyond"
    assert beyond_end([12.0, 8.0], [False, False], None) == [False, False]  # no end solved: failures stay failures


def test_the_end_point_comes_last_in_its_chain_and_only_in_the_full_study():
    full = {c.points[0].spec["front"]: c for c in chains({}, "feedforward", False, 300.0, 600)}
    for front in FRONTS:
        last = full[front.name].points[-1]
        if front.end_objective:
            assert last.key == front.end_key() and last.spec["epsilon"] is None
            assert last.spec["objective"] == front.end_objective in OBJECTIVES
        else:
            assert last.spec["epsilon"] is not None
    quick = chains({}, "feedforward", True, 300.0, 600)
    assert all(p.spec["epsilon"] is not None for c in quick for p in c.points)


def test_the_end_point_holds_no_bound():
    spec = {"config": {}, "epsilon": None, "front": "energy_vs_pressure", "objective": "supply_pressure"}
    params, req, duty, objective, bounds, margins = point_problem(spec)
    assert bounds == {} and margins == ENERGY_FRONT_MARGINS and objective == "supply_pressure"
    held = point_problem({**spec, "epsilon": 15.0, "objective": "pump_power"})
    assert held[4]["supply_pressure_pa"] == (15e6, 15e6)


def _row(eps, volume, kw, solved=True, verified=True, reason=""):
    return {"front": "pump_vs_accumulator", "epsilon": eps, "accumulator_volume_l": volume, "pump_power_kw": kw,
            "solved": solved, "verified": verified, "reason": reason}


def test_points_below_the_end_are_marked_and_say_where_the_end_is():
    rows = [_row(114.0, 13.8, 30.1), _row(12.0, 12.0, 36.9, verified=False, reason="solver: Infeasible_Problem_Detected"),
            _row(16.0, 14.9, 30.2, verified=False, reason="verification: heave tracking"),
            _row(None, 12.9, 31.0)]
    marked = {r["epsilon"]: r for r in mark_fronts(rows)}
    assert marked[12.0]["point"] == BEYOND_END
    assert "is 12.9 L" in marked[12.0]["reason"] and math.isnan(marked[12.0]["y"])
    assert "Infeasible_Problem_Detected" in marked[12.0]["reason"]
    assert marked[16.0]["point"] == "failed"  # above the end: a real failure
    assert marked[None]["point"] == "on front" and marked[None]["x"] == 12.9
    assert marked[114.0]["point"] == "on front" and math.isclose(marked[114.0]["y"], 30.1)


def test_the_summary_names_each_points_certification():
    from studies.smsp_pareto import certified_note

    assert certified_note({"records": 50, "records_passed": 50, "pass_probability_lower_bound": 0.94184}) == "50/50 (0.942)"
    assert certified_note({"records": 50.0, "records_passed": 21.0, "pass_probability_lower_bound": 0.3011}) == "21/50 (0.301)"
    assert certified_note({"records": float("nan")}) == "-" and certified_note({}) == "-"  # a csv row never certified
