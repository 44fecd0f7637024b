"""Circuit alternatives, side by side: the SMSP paper's energy argument as a study table.

seeds/000_9d5aa348e19f5b2c.txt, abstract (line 5): Stewart-platform designs surveyed for the
job "required hydraulic power supplies approaching 1.22 MW"; the built SMSP needs "less than
100 kW" (sec. 2.2-2.4, lines 57-73: masts in tension, gravity-assisted three-way valves,
an accumulator; 90 kW, 13.8 MPa, 114 L against a 174 kW peak).

Every architecture is sized for the same sea-state record (``design.systems.smsp_design.SMSPDuty``: sea
state 5, destroyer, time scale 0.5 by default) by ``design.systems.circuits``, except the
co-designed optimum, which is one solve on the one path (under a minute; ``--quick``
replaces it by the quasi-static accumulator bound, which is always reported too).

Run:  python -m studies.smsp_circuits [--out results/smsp-circuits] [--time-scale 0.5] [--quick]
Writes circuits.csv, circuits.png, circuits.svg and summary.md into the output directory.
"""
from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from design.systems.circuits import (  # noqa: E402
    CircuitSizing, Motion, SizingRules, StewartGeometry, ThreeWayDuty, four_way_masts, lower_bound_w, size_four_way,
    stewart_leg_area, stewart_legs, stewart_platform, stewart_survey_rating, three_way_accumulator_bound,
    three_way_accumulator_hardware, three_way_masts, three_way_paper_hardware,
)
from design.systems.smsp import LPM, SMSPParams  # noqa: E402
from studies.reporting import save_figure_atomic, write_text_atomic  # noqa: E402
from optimize.result_file import write_bytes_atomic  # noqa: E402
from design.systems.smsp_design import SMSPDuty, SMSPRequirements, accumulator_trajectory  # noqa: E402
from design.systems.smsp_system import SYSTEM, case_of, design_parts  # noqa: E402
from optimize.system_run import CANNOT_BE_MET, FAILED, solve_to_verdict  # noqa: E402
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions  # noqa: E402
from studies.console import Parser

DEFAULT_OUT = Path("results/smsp-circuits")

# the paper's own figures, for the chart and the summary (seeds/000)
PAPER_STEWART_W = 1.22e6  # abstract, line 5
PAPER_PEAK_W = 174e3  # sec. 2.4, line 73: 757 L/min at 13.8 MPa
PAPER_PUMP_W = 90e3  # sec. 2.4, line 73: the built supply
PAPER_MAST_FLOW_M3_S = 379.0 * LPM  # sec. 2.4, per mast
PAPER_FIGURES_W = {"stewart_rated": (PAPER_STEWART_W, "abstract"), "three_way_paper": (PAPER_PEAK_W, "sec. 2.4"),
                   "three_way_accumulator_codesign": (PAPER_PUMP_W, "sec. 2.4, as built"),
                   "three_way_accumulator": (PAPER_PUMP_W, "sec. 2.4, as built")}

COLUMNS = [
    "architecture", "key", "method", "n_actuators", "installed_power_kw", "lower_bound_kw", "installed_over_lower_bound",
    "rated_power_kw", "supply_pressure_mpa", "peak_flow_l_min", "mean_power_kw", "energy_per_hour_mj",
    "actuator_area_cm2", "bore_mm", "rod_mm", "valve_rated_flow_l_min", "accumulator_volume_l", "leakage_l_min",
    "time_scale", "notes",
]


def say(msg: str = ""):
    """Print a line at once (progress must show while the co-design solve runs)."""
    print(msg, flush=True)


# --- the rows ---------------------------------------------------------------------------------
# the studies' limit per solve: the default problem took 94 s in a fresh-clone demo (2026-12-17),
# and the 120 s default was overrun (and the run killed) with the machine shared three ways
CODESIGN_WALL_TIME_S = SAFETY_WALL_TIME_S


def codesign_row(params: SMSPParams, req: SMSPRequirements, duty: SMSPDuty, rules: SizingRules,
                 motion: Motion) -> tuple[CircuitSizing, bool]:
    """(4) The co-designed optimum (the one path's solve, optimize.system_run.solve_to_verdict) as a table row.

    The mean power drawn is the pump's delivered power p_s(t) Q_pump(p_s(t)) averaged over the
    record, with p_s(t) from the optimiser's own supply balance (``accumulator_trajectory``,
    unsmoothed) for the lightest payload at its own setting, as in the constraints."""
    case = case_of(params, req, duty)
    design = solve_to_verdict(SYSTEM, case, SolverOptions(max_wall_time_s=CODESIGN_WALL_TIME_S))
    (p, _), s = design_parts(case, design.values), design.solve
    three_way = ThreeWayDuty.of(p, rules, motion)
    loads = three_way.force_light_n / p.area_m2
    run = p.at_payload(min(req.payloads_kg))
    ps = np.asarray(accumulator_trajectory(run, three_way.velocity_m_s, loads, motion.dt_s, 0.0)).ravel()
    q_pump = np.asarray(run.pump().flow_m3_s(ps, 0.0), dtype=float).ravel()
    notes = (f"{s.status} ({s.iterations} iterations, {s.wall_time_s:.0f} s); pre-charge "
             f"{p.accumulator_precharge_pa / 1e6:.1f} MPa; supply {ps.min() / 1e6:.1f}-{ps.max() / 1e6:.1f} MPa "
             "on the record")
    row = three_way_accumulator_hardware(p, rules, motion, float(np.mean(ps * q_pump)), "three_way_accumulator_codesign",
                                         "two masts, three-way + accumulator (co-designed)", "co-design (the one path)", notes)
    return row, bool(design.solved) and design.verdict not in (FAILED, CANNOT_BE_MET)


def circuit_table(rows: list[CircuitSizing], lower_bound: float, time_scale: float) -> pd.DataFrame:
    """One row per architecture, units in the column names."""
    records = []
    for r in rows:
        records.append({
            "architecture": r.name, "key": r.key, "method": r.method, "n_actuators": r.n_actuators,
            "installed_power_kw": r.installed_power_w / 1e3, "lower_bound_kw": lower_bound / 1e3,
            "installed_over_lower_bound": r.installed_power_w / lower_bound, "rated_power_kw": r.rated_power_w / 1e3,
            "supply_pressure_mpa": r.supply_pressure_pa / 1e6, "peak_flow_l_min": r.peak_flow_m3_s / LPM,
            "mean_power_kw": r.mean_power_w / 1e3, "energy_per_hour_mj": r.energy_per_hour_j / 1e6,
            "actuator_area_cm2": r.actuator_area_m2 * 1e4, "bore_mm": r.bore_m * 1e3, "rod_mm": r.rod_m * 1e3,
            "valve_rated_flow_l_min": r.valve_rated_flow_m3_s / LPM, "accumulator_volume_l": r.accumulator_volume_m3 * 1e3,
            "leakage_l_min": r.leakage_m3_s / LPM,
            "time_scale": time_scale, "notes": r.notes,
        })
    return pd.DataFrame.from_records(records, columns=COLUMNS)


# --- the chart --------------------------------------------------------------------------------
def bar_chart(df: pd.DataFrame, title: str):
    """Horizontal bars of installed power (log scale), values annotated, the lower bound as a
    vertical line and the paper's own figures as markers."""
    from studies.axes import engineering_axis

    fig, ax = plt.subplots(figsize=(11, 0.75 * len(df) + 2.2))
    y = np.arange(len(df))[::-1]
    colours = ["#b2182b" if k.startswith("stewart") else "#2166ac" if "accumulator" in k else "#4d4d4d"
               for k in df["key"]]
    ax.barh(y, df["installed_power_kw"], color=colours, alpha=0.85, height=0.6)
    for yi, kw in zip(y, df["installed_power_kw"]):
        ax.text(kw / 1.05, yi, f"{kw:,.0f} kW" if kw >= 10 else f"{kw:.1f} kW", va="center", ha="right", fontsize=9,
                color="white", fontweight="bold")
    bound = float(df["lower_bound_kw"].iloc[0])
    ax.axvline(bound, color="#1b7837", ls="--", lw=1.5)
    ax.text(bound * 1.04, y[-1] - 0.75, f"lower bound {bound:.1f} kW (mean positive mechanical power)",
            color="#1b7837", fontsize=8, va="center")
    shown = False
    for yi, key in zip(y, df["key"]):
        if key in PAPER_FIGURES_W:
            w, where = PAPER_FIGURES_W[key]
            ax.plot(w / 1e3, yi - 0.45, marker="D", color="black", ms=6, ls="none",
                    label=None if shown else "the paper's figure (seeds/000)")
            ax.text(w / 1e3 * 1.08, yi - 0.45, f"paper: {w / 1e3:,.0f} kW ({where})", fontsize=7, va="center")
            shown = True
    ax.set_ylim(y[-1] - 1.0, y[0] + 0.6)
    ax.set_yticks(y)
    ax.set_yticklabels([f"{a}\n[{m}]" for a, m in zip(df["architecture"], df["method"])], fontsize=8)
    ax.set_xscale("log")
    ax.set_xlim(bound / 2.0, max(df["installed_power_kw"].max(), PAPER_STEWART_W / 1e3) * 3.0)
    engineering_axis(ax, "x", label="installed hydraulic pump power [kW] (log scale)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="x", which="both", lw=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


# --- the summary ------------------------------------------------------------------------------
SUMMARY_COLUMNS = [("architecture", "architecture", "{}"), ("method", "method", "{}"),
                   ("installed_power_kw", "installed [kW]", "{:,.1f}"), ("installed_over_lower_bound", "/ bound", "{:.1f}"),
                   ("rated_power_kw", "Ps x sum of peaks [kW]", "{:,.1f}"), ("supply_pressure_mpa", "Ps [MPa]", "{:.1f}"),
                   ("peak_flow_l_min", "peak flow [L/min]", "{:,.0f}"), ("mean_power_kw", "mean [kW]", "{:.1f}"),
                   ("energy_per_hour_mj", "per hour [MJ]", "{:.0f}"), ("actuator_area_cm2", "area [cm^2]", "{:.1f}"),
                   ("accumulator_volume_l", "accum. [L]", "{:.0f}")]


def markdown_table(df: pd.DataFrame) -> str:
    """The summary's table: the :data:`SUMMARY_COLUMNS` of each architecture, formatted, NaN as "-"."""
    head = "| " + " | ".join(h for _, h, _ in SUMMARY_COLUMNS) + " |"
    rule = "|" + "|".join("---" if i < 2 else "---:" for i in range(len(SUMMARY_COLUMNS))) + "|"
    lines = [head, rule]
    for _, row in df.iterrows():
        cells = ["-" if isinstance(row[c], float) and np.isnan(row[c]) else f.format(row[c]) for c, _, f in SUMMARY_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_markdown(df: pd.DataFrame, context: dict) -> str:
    """summary.md: the table, the paper's steps from 1.22 MW to under 100 kW and its 174 kW with this
    run's numbers, and the assumptions.

    ``df`` must hold every architecture :func:`run` sizes (looked up by ``key``); ``context`` is
    the duty, geometry and run figures :func:`run` collects.
    """
    by = df.set_index("key")
    kw = by["installed_power_kw"]
    acc_key = "three_way_accumulator_codesign" if "three_way_accumulator_codesign" in by.index else "three_way_accumulator"
    bound = float(df["lower_bound_kw"].iloc[0])
    c = context
    lines = [
        f"# SMSP circuit alternatives, side by side (time scale {c['time_scale']:g})",
        "",
        f"Duty: sea state {c['sea_state']}, {c['ship']}, time scale {c['time_scale']:g}, design record of "
        f"{c['duration_s']:.0f} s (seed {c['seed']}), sampled every {c['dt_s']:.2f} s; payload {c['payload_kg']:.0f} kg "
        f"on a {c['table_kg']:.0f} kg table.  Peak heave {c['heave_peak_m']:.2f} m, {c['heave_speed_m_s']:.2f} m/s, "
        f"{c['heave_accel_g']:.2f} g.  Source of every paper figure: seeds/000_9d5aa348e19f5b2c.txt.",
        "",
        markdown_table(df),
        "",
        f"Lower bound: the time average of the positive mechanical power the heave and pitch motion demands, "
        f"{bound:.1f} kW (roll adds {c['roll_share_w']:.1f} W).  Installed power: Ps x the peak flow the pump "
        "delivers at once (no accumulator) or the pump the mean demand needs (accumulator).  "
        "'Ps x sum of peaks' adds every actuator's own peak flow, the way the paper counts its 174 kW "
        "(2 x 379 L/min at 13.8 MPa, sec. 2.4).",
        "",
        "## From 1.22 MW to under 100 kW",
        "",
        f"1. **Rating habit on buckling-sized legs.**  The six-leg Stewart platform rated the traditional way "
        f"(abstract: \"pumps are selected based upon required peak power demands, valves ... for their rated flow\"): "
        f"the supply at the standard {c['max_ps_mpa']:.0f} MPa and every leg's valve at its rated flow at once "
        f"gives {kw['stewart_rated']:,.0f} kW, the order of the paper's 1.22 MW for the surveyed Stewart designs "
        f"(abstract).  The legs are {c['leg_min_m']:.1f}-{c['leg_max_m']:.1f} m long over the workspace and in "
        f"compression, so (sec. 2.2) they are sized for buckling: a {c['leg_rod_mm']:.0f} mm rod and, with the usual "
        f"rod-to-bore ratio, {c['leg_area_cm2']:.0f} cm^2 of piston per leg where the force alone would need "
        f"{c['leg_force_area_cm2']:.1f} cm^2 at {c['max_ps_mpa']:.0f} MPa.  At a fixed standard supply pressure that "
        f"area is flow, and flow at {c['max_ps_mpa']:.0f} MPa is power.",
        f"2. **Sizing the same Stewart for the duty** (supply lowered to the "
        f"{by.loc['stewart', 'supply_pressure_mpa']:.1f} MPa the big legs need, valves large enough to take a third of it, pump for the legs' simultaneous peak) "
        f"gives {kw['stewart']:,.0f} kW, {kw['stewart_rated'] / kw['stewart']:.1f} x less.  Legs sized for force "
        f"alone, if buckling allowed them, would need {c['stewart_force_only_kw']:,.0f} kW at "
        f"{c['max_ps_mpa']:.0f} MPa: once the supply follows the actuator and the valve takes a fixed share of it, "
        "the area drops out and the power is the peak force times the legs' velocities.  So the survey figure "
        "is mostly the habit of a standard supply pressure and added-up valve ratings on actuators that "
        "buckling made large, not a property of the motion.",
        f"3. **Two masts in tension instead of six legs** (sec. 2.2), still four-way: {kw['four_way_masts']:,.0f} kW "
        f"({kw['stewart'] / kw['four_way_masts']:.2f} x less): six legs that all move at about the heave speed "
        "and also carry roll, against two masts that carry heave and pitch only (roll has its own small "
        "actuators on the SMSP).",
        f"4. **Gravity lowers the table** (three-way valves, sec. 2.3): {kw['three_way_masts']:,.0f} kW installed "
        f"({kw['four_way_masts'] / kw['three_way_masts']:.2f} x less), but the mean power drawn falls from "
        f"{by.loc['four_way_masts', 'mean_power_kw']:.1f} to {by.loc['three_way_masts', 'mean_power_kw']:.1f} kW "
        f"({by.loc['three_way_masts', 'mean_power_kw'] / by.loc['four_way_masts', 'mean_power_kw']:.2f} x): the peak "
        "up-stroke flow is still needed, the down strokes no longer draw any; the paper's \"cutting the "
        "overall power requirements ... in about half\" is this energy saving.",
        f"5. **The accumulator** (sec. 2.4) lets the pump follow the mean demand instead of the peak: "
        f"{kw[acc_key]:,.1f} kW ({kw['three_way_masts'] / kw[acc_key]:.1f} x less than without it); the paper's "
        "built supply is 90 kW (sec. 2.4), with its 13.8 MPa and 8.3 cm masts chosen before any co-design.",
        "",
        f"Overall: {kw['stewart_rated'] / kw[acc_key]:.0f} x from the rated Stewart to the accumulator design, "
        f"which still installs {kw[acc_key] / bound:.1f} x the lower bound: the pump works at the supply pressure "
        "while the load pressure swings with the motion (the difference is throttled in the valves), the "
        "down strokes' energy is throttled to tank rather than recovered, and the valves leak.",
        "",
        "## The paper's 174 kW",
        "",
        f"On the paper's hardware (8.3 cm bore, 13.8 MPa, sec. 2.2-2.4) the record's masts peak at "
        f"{c['mast_peak_l_min'][0]:.0f} and {c['mast_peak_l_min'][1]:.0f} L/min (either stroke; paper: 379 L/min each, "
        f"sec. 2.4).  Added up and times 13.8 MPa, as the paper counts, that is "
        f"{by.loc['three_way_paper', 'rated_power_kw']:.0f} kW (paper: approximately 174 kW).  The pump would see less "
        f"at once, {by.loc['three_way_paper', 'peak_flow_l_min']:.0f} L/min or {kw['three_way_paper']:.0f} kW, because "
        "the up strokes peak lower than the down strokes and pitch keeps the masts' peaks apart.  The paper's "
        f"379 L/min per mast is {PAPER_MAST_FLOW_M3_S / SMSPParams().area_m2:.2f} m/s of mast speed: the peak of the "
        f"time-scaled (0.5) record; in real time (time scale 1) the record's peak is half that.",
        "",
        "## Assumptions",
        "",
        "- Quasi-static sizing on one record: loads from the rigid table (gravity, inertia, seal friction "
        "2 kN s/m per actuator) through `smsp.load_pressures` for the masts and the Jacobian transpose for the "
        "legs; flows A v; no compressibility, no controller.",
        f"- The supply is sized for the heaviest payload ({c['payload_kg']:.0f} kg); the three-way down stroke is "
        "checked at the lightest (table only): gravity must push the oil through the tank land, and the load "
        "pressure stays above Ps/6 (sec. 4) with each payload run at its own supply setting (sec. 4: \"the "
        "supply pressure was reduced or increased accordingly\").  The co-design is stricter: one setting for both.",
        f"- Valves: the SMSP valve law, each sized for its actuator's peak flow at {c['headroom']:.0%} spool with "
        "3.5 MPa per metering land, or a third of the supply if that is less (REFERENCE.md habit); four-way "
        "valves meter through two lands.  Supply at most "
        f"{c['max_ps_mpa']:.0f} MPa (the co-design's bound).",
        "- Optimum sizing: the actuator area that minimises the installed power (smallest area at the highest "
        "allowed supply, unless buckling or the down stroke sets it).",
        f"- Stewart: 6-6 semi-regular hexagon, base radius {c['stewart'].base_radius_m:g} m, platform radius "
        f"{c['stewart'].platform_radius_m:g} m, +-{c['stewart'].base_half_angle_deg:g} deg joint pairs, neutral height "
        f"{c['stewart'].neutral_height_m:g} m (shortest leg holds a cylinder of the 3.0 m heave + 10 deg roll + 2 deg "
        f"pitch stroke plus {c['stewart'].dead_length_m:g} m); symmetric double-rod cylinders on four-way valves; "
        f"Euler buckling pinned-pinned at the longest leg, rod only, safety factor "
        f"{c['stewart'].buckling_safety_factor:g}; rod = {c['rod_to_bore']:.2f} x bore; centre of mass at the joint plane, "
        "isotropic inertia with the SMSP's radius of gyration; same payload and table as `SMSPParams`.",
        "- Three-way + accumulator, quasi-static bound: pump of constant flow at the top of a pressure band "
        "(mean demand incl. land leakage, or more if the 114 L would not hold the record's largest deficit), "
        "masts sized for the band's floor, pre-charge 0.9 x floor, polytropic index 1.4.  It is neither the optimum "
        "nor a strict bound: it ignores the controller and the optimiser's reserves (optimistic), and holds every up "
        "stroke to the band's floor with a constant-flow pump where the real one gives more flow at lower pressure "
        "(conservative).",
        "- Energy per hour of sea state: mean hydraulic power drawn from the pump over the record x 3600 s.",
        "",
        f"Run time: {c['wall_s']:.0f} s "
        f"({'quick: no co-design solve' if c['quick'] else 'including one co-design solve'}).",
        "",
    ]
    return "\n".join(lines)


# --- the job ----------------------------------------------------------------------------------
def run(out_dir: Path, time_scale: float = 0.5, quick: bool = False) -> int:
    """Size every architecture for the duty and write circuits.csv/.png/.svg and summary.md.

    Returns 0, or 1 if the co-design solve did not succeed (its row is still written, flagged
    in its notes)."""
    started = time.perf_counter()
    out = Path(out_dir)
    params, req = SMSPParams(), SMSPRequirements()
    duty = SMSPDuty(time_scale=time_scale)
    rules = SizingRules.from_requirements(req)
    geometry = StewartGeometry()
    say(f"SMSP circuit alternatives: sea state {duty.sea_state}, {duty.ship}, time scale {time_scale:g} (seeds/000)")
    profile = duty.profile("design")
    motion = Motion.from_profile(profile, duty.duty_dt_s)
    bound = lower_bound_w(params, motion, rules.payload_kg)
    say(f"  lower bound (mean positive mechanical power, heave + pitch): {bound / 1e3:.1f} kW")
    builders = [("Stewart platform, rated as surveyed", lambda: stewart_survey_rating(params, rules, motion, geometry)),
                ("Stewart platform, sized for the duty", lambda: stewart_platform(params, rules, motion, geometry)),
                ("two masts, four-way", lambda: four_way_masts(params, rules, motion)),
                ("two masts, three-way, paper hardware", lambda: three_way_paper_hardware(params, rules, motion)),
                ("two masts, three-way, optimum", lambda: three_way_masts(params, rules, motion))]
    rows = []
    for k, (label, build) in enumerate(builders, 1):
        rows.append(build())
        say(f"  [{k}] {label}: {rows[-1].installed_power_w / 1e3:,.1f} kW")
    ok = True
    if not quick:
        say("  [6] three-way + accumulator: co-designing (under a minute) ...")
        row, ok = codesign_row(params, req, duty, rules, motion)
        rows.append(row)
        say(f"      {row.installed_power_w / 1e3:.1f} kW, {row.accumulator_volume_m3 * 1e3:.0f} L, "
            f"{row.supply_pressure_pa / 1e6:.1f} MPa ({row.notes.split(';')[0]})")
    rows.append(three_way_accumulator_bound(params, rules, motion))
    say(f"  [{len(rows)}] three-way + accumulator, quasi-static bound: {rows[-1].installed_power_w / 1e3:.1f} kW, "
        f"{rows[-1].accumulator_volume_m3 * 1e3:.0f} L")
    df = circuit_table(rows, bound, time_scale)

    legs = stewart_legs(params, geometry, motion, rules.payload_kg)
    force_only = size_four_way("stewart_force", "", legs.force_n, legs.velocity_m_s, rules, params)
    area, _, rod = stewart_leg_area(params, geometry, legs)
    three_way = ThreeWayDuty.of(params, rules, motion)
    lo, hi = geometry.workspace_lengths_m()
    context = {
        "time_scale": time_scale, "sea_state": duty.sea_state, "ship": duty.ship, "duration_s": profile.duration_s,
        "seed": duty.design_seed, "dt_s": duty.duty_dt_s, "payload_kg": rules.payload_kg,
        "table_kg": params.table_mass_kg, "heave_peak_m": float(np.max(np.abs(motion.heave[0]))),
        "heave_speed_m_s": float(np.max(np.abs(motion.heave[1]))),
        "heave_accel_g": float(np.max(np.abs(motion.heave[2]))) / 9.80665,
        "roll_share_w": lower_bound_w(params, motion, rules.payload_kg, include_roll=True) - bound,
        "max_ps_mpa": rules.max_supply_pressure_pa / 1e6, "headroom": rules.spool_headroom,
        "leg_min_m": lo, "leg_max_m": hi, "leg_rod_mm": rod * 1e3, "leg_area_cm2": area * 1e4,
        "leg_force_area_cm2": force_only.actuator_area_m2 * 1e4,
        "stewart_force_only_kw": force_only.installed_power_w / 1e3,
        "mast_peak_l_min": params.area_m2 * np.max(np.abs(three_way.velocity_m_s), axis=1) / LPM,
        "stewart": geometry, "rod_to_bore": params.rod_to_bore, "quick": quick,
    }
    title = (f"SMSP circuit alternatives: installed pump power for sea state {duty.sea_state}, {duty.ship}, "
             f"time scale {time_scale:g}\n(quasi-static sizing on one {profile.duration_s:.0f} s record; seeds/000)")
    write_bytes_atomic(out / "circuits.csv", df.to_csv(index=False).encode("utf-8"))
    fig = bar_chart(df, title)
    save_figure_atomic(fig, out / "circuits")
    plt.close(fig)
    context["wall_s"] = time.perf_counter() - started
    write_text_atomic(out / "summary.md", summary_markdown(df, context))
    say(f"wrote {out / 'circuits.csv'}, circuits.png, circuits.svg and summary.md in {context['wall_s']:.0f} s")
    if not ok:
        say("the co-design solve did not succeed: its row is the solver's last iterate (see notes)")
    return 0 if ok else 1


def main(argv=None) -> int:
    """``hyde study smsp-circuits``: parse ``argv`` and :func:`run`; the exit code is run's."""
    parser = Parser(prog="hyde study smsp-circuits", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument("--time-scale", type=float, default=0.5,
                        help="time scaling of the sea-state record, 0.1-2 (default 0.5, the paper's 0.4 g case; "
                             "1 is real time)")
    parser.add_argument("--quick", action="store_true",
                        help="skip the co-design solve; the accumulator row is the quasi-static bound only")
    args = parser.parse_args(argv)
    return run(args.out, args.time_scale, args.quick)


if __name__ == "__main__":
    raise SystemExit(main())
