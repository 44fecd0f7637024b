"""The flexible-joint simulator study: Pareto front, the thesis's Table 5.1 situation, figures.

    python -m studies.flexjoint_study [--out results/flexjoint] [--quick] [--workers N] [--scheduler ADDRESS]
    hyde study flexjoint ...

(a) Pareto front (epsilon-constraint continuation through ``studies.runner``, resumable):
    hydraulic power P_s Q_r against the highest joint natural frequency reproduced within spec
    (the band 5 Hz .. epsilon, joints up to epsilon), each point verified in the nonlinear loop
    with the motor's dead zone on; three fronts: the dead zone tolerated, the dead zone with a
    dead-zone inverse in the compensator (band estimate within +-25 %, verified at both ends), and
    an ideal motor; failed and dominated points are marked, not dropped.
(b) Table 5.1 (seeds/001): MSE of eq. 5.1 over 1.4-2.0 s at 5, 10, 15 Hz, damping 0.1, for the
    thesis's hardware uncompensated and with its (s + 15.71)/(0.8 s), and for hyde's verified
    design, all simulated by hyde (dead zone on and off), beside the rig's numbers.
(c) Figures (PNG + SVG): the front, the Bode plot of the tracking T(jw) with the +-1 dB and
    20 deg bands, time traces of reference and reproduced acceleration.

(d) The rig calibrated to Table 5.1 (``hyde calibrate flexjoint``): ``calibration.csv``, and a
    section of ``summary.md``.

Writes ``pareto.csv``, ``table_5_1.csv``, ``calibration.csv``, ``front_power_vs_frequency``,
``bode``, ``traces`` and ``summary.md`` into ``--out``.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from design.control.flexjoint_controllers import FeedforwardGain, InverseCompensator
from design.systems import flexjoint_tracking
from design.systems.flexjoint import FlexJointParams
from design.systems.flexjoint_checks import simulate
from design.systems.flexjoint_model import THESIS_HARDWARE, hydraulic_power_w
from design.systems.flexjoint_system import SYSTEM, Duty, Requirements, design_parts
from optimize.certify import DEFAULT_RECORDS, QUICK_RECORDS
from optimize.pareto import Front, dominated
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
from optimize.system_run import CERTIFIED, design_and_certify
from studies.reporting import number, write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.console import Parser

NAME = "flexjoint"
BAR, CM3 = 1e5, 1e-6
FRONTS = (
    Front("dead_zone", "Hydraulic power against the highest joint frequency reproduced: motor dead zone +-1.3 bar",
          "max_frequency_hz", "highest joint natural frequency reproduced within spec [Hz]",
          "hydraulic power P_s Q_r [kW]", (6.0, 8.0, 10.0, 12.0, 15.0), "hydraulic_power", "kW per Hz", anchor=10.0,
          y_column="power_kw"),
    Front("dead_zone_inverse", "Hydraulic power against the highest joint frequency reproduced: motor dead zone "
          "+-1.3 bar and a dead-zone inverse in the compensator (its band estimate within +-25 %)",
          "max_frequency_hz", "highest joint natural frequency reproduced within spec [Hz]",
          "hydraulic power P_s Q_r [kW]", (6.0, 8.0, 10.0, 12.0, 15.0), "hydraulic_power", "kW per Hz", anchor=10.0,
          y_column="power_kw"),
    Front("ideal_motor", "Hydraulic power against the highest joint frequency reproduced: ideal motor (no dead zone)",
          "max_frequency_hz", "highest joint natural frequency reproduced within spec [Hz]",
          "hydraulic power P_s Q_r [kW]", (8.0, 10.0, 12.0, 15.0, 18.0), "hydraulic_power", "kW per Hz", anchor=10.0,
          y_column="power_kw"),
)
INVERSE_ERROR = 0.25
"""The dead-zone inverse's estimate of the band is taken to be off by up to 25 %: the 1.3 bar is a
reading of Table 4.2's stall torques, not a measurement of the band itself."""
FRONT_REQUIREMENTS = {"dead_zone": {}, "dead_zone_inverse": {"dead_zone_inverse_error": INVERSE_ERROR},
                      "ideal_motor": {"motor_dead_band_pa": 0.0}}
"""What each front changes in the system's Requirements (design.systems.flexjoint_system): the dead-zone front keeps the default
1.3 bar (the verification simulates it); the inverse front adds a dead-zone inverse to the
compensator (verified at both ends of its estimate); the ideal-motor front shows what the dead
zone costs."""
QUICK_VALUES = {"dead_zone": (10.0,), "dead_zone_inverse": (15.0,), "ideal_motor": (15.0,)}
QUICK_SETTINGS = {"dt_s": 5e-4, "max_record_s": 3.5, "check_band_points": 100}
"""--quick: one point a front, a coarser and shorter verification record (fields of the system's Duty)."""
TABLE_5_1_FREQUENCIES_HZ = (5.0, 10.0, 15.0)
TABLE_5_1_DAMPING = 0.1
TABLE_5_1_RIG = {5.0: {"1": 0.162, "s+15.71": 0.240}, 10.0: {"1": 0.253, "s+15.71": 0.321},
                 15.0: {"1": 0.238, "s+15.71": 0.276}}
"""seeds/001 Table 5.1: the rig's MSE [V^2] over 1.4-2.0 s, zeta 0.1, uncompensated (1) and (s + 15.71)/(0.8 s)."""
THESIS_COMPENSATOR = InverseCompensator.tuned()
"""(s + 15.71)/(0.8 s), sec. 5.4.3-5.4.4: the compensator of Table 5.1's last rows."""


# --- (a) the front ------------------------------------------------------------------------------
def point_requirements(spec: dict) -> Requirements:
    """Requirements of a front point: the band's upper edge ``max_frequency_hz`` = epsilon [Hz],
    plus its front's changes (FRONT_REQUIREMENTS)."""
    return Requirements(max_frequency_hz=spec["epsilon"], **spec.get("requirements", {}))


def point_case(spec: dict):
    """The system's case of a front point: its requirements, and its records simulated as
    ``spec['verification']`` says (QUICK_SETTINGS in a quick run)."""
    return SYSTEM.case(requirements=point_requirements(spec),
                       duty=Duty(verify_records=spec["records"], **spec.get("verification", {})))


def evaluate_calibration(starts: int) -> dict:
    """The rig calibrated to Table 5.1 (``hyde calibrate flexjoint`` on the shipped data,
    optimize/flexjoint_calibration.py) from ``starts`` starts: the fitted values with their 95 %
    half-widths, and per measured case the rig's MSE, the fitted model's and the cross-check
    simulation's [V^2]."""
    from optimize import flexjoint_calibration as model
    from optimize.calibrate import calibrate

    data, result, simulated = calibrate(model, starts=starts)
    cases = [{"frequency_hz": float(f), "compensator_zero_1_s": float(z), "rig_mse_v2": float(m),
              "fitted_mse_v2": float(fitted), "simulated_mse_v2": float(x)}
             for f, z, m, fitted, x in zip(data["frequency"], data["compensator_zero"], result.measured,
                                          result.predicted, simulated)]
    return {"task": "calibration", "estimates": {k: float(v) for k, v in result.estimates.items()},
            "half_widths": {k: float(v) for k, v in result.half_widths.items()}, "cases": cases}


def evaluate_point(spec: dict, previous: dict | None) -> dict:
    """One front point (a runner task): solve cold, from the previous point or from the anchor's
    optimum as ``spec['start']`` says, through the one path (optimize.system_run.design_and_certify:
    the solve, the relaxed problem's "cannot be met", the fallback, the margin retries, the
    certification: the family's corners and ``spec['records']`` unseen joints of the band); or the
    calibration (``spec['task']``)."""
    if spec.get("task") == "calibration":
        return evaluate_calibration(spec["starts"])
    case = point_case(spec)
    anchor = (previous or {}).get("_anchor")
    initial = {"cold": None, "previous": design_from_row(previous), "anchor": anchor}[spec["start"]]
    options = SolverOptions(max_wall_time_s=spec["max_time_s"], max_iterations=spec["max_iterations"])
    design = design_and_certify(SYSTEM, case, options, records=spec["records"], initial=initial)
    s, cert = design.solve, design.certification
    sim, comp = design_parts(case, design.values)
    static = list(cert.static) if cert else []
    row = {"front": spec["front"], "epsilon": spec["epsilon"], "warm_start": initial is not None, "status": s.status,
           "solved": bool(design.solved), "verified": design.verdict == CERTIFIED, "verdict": design.verdict,
           "iterations": s.iterations,
           "power_kw": hydraulic_power_w(sim) / 1e3, **design_columns(sim, comp),
           "binding": "; ".join(c.name for c in s.constraints if c.binding),
           "variables_at_bounds": "; ".join(s.at_bounds),
           "failed_checks": "; ".join([c.requirement for c in static if not c.passed] + ([t.requirement for t in cert.tallies
                                                                               if t.passed < t.records] if cert else [])),
           "records_passed": cert.every.passed if cert else None, "records": cert.every.records if cert else None,
           "p_pass_lower": cert.every.lower_bound if cert else None}
    for c in static:
        row[f"check.{short_check_name(c.requirement)}"] = c.measured
    row["reason"] = "" if row["verified"] else f"{design.verdict}: {design.reason}"
    row.update({f"x.{k}": val for k, val in design.values.items()})
    row["_anchor"] = anchor if spec["start"] != "cold" else dict(design.values)
    return row


def short_check_name(requirement: str) -> str:
    """"amplitude error at the joint resonances, nonlinear loop (...)" -> "amplitude_error_at_the_joint_resonances"."""
    head = requirement.split(",")[0].split("(")[0].strip()
    return head.replace(" / ", "_per_").replace(" ", "_").replace("/", "_")


def design_columns(sim, comp) -> dict:
    """The design's CSV columns in display units (cm^3/s, bar, Hz, cm^3/rad, ms, rad/s)."""
    return {"valve_flow_cm3_s": sim.valve_no_load_flow_m3_s / CM3, "valve_rated_pressure_bar":
            sim.valve_rated_pressure_pa / BAR, "valve_bandwidth_hz": float(sim.valve_natural_frequency_hz),
            "supply_pressure_bar": sim.supply_pressure_pa / BAR,
            "motor_displacement_cm3_rad": sim.motor_displacement_m3_rad / CM3,
            "comp_gain_ms": comp.gain_s * 1e3, "comp_time_constant_ms": comp.time_constant_s * 1e3,
            "comp_pole_rad_s": comp.pole_rad_s, "lead_time_constant_ms": comp.lead_time_constant_s * 1e3,
            "lead_filter_ms": comp.lead_filter_s * 1e3}


def design_from_row(row: dict | None) -> dict | None:
    """The decision values [SI] a stored row carries (its ``x.*`` columns), to warm-start from;
    None when there are none or one is not finite."""
    if not row:
        return None
    values = {k[2:]: number(v) for k, v in row.items() if k.startswith("x.")}
    return values if values and all(math.isfinite(v) for v in values.values()) else None


def chains(quick: bool, max_time_s: float, max_iterations: int) -> list[Chain]:
    """One chain per front, its points in :meth:`optimize.pareto.Front.sequence` order, each
    warm-started as its ``start`` says."""
    settings = QUICK_SETTINGS if quick else {}
    out = []
    for front in FRONTS:
        if quick:
            front = dataclasses.replace(front, values=QUICK_VALUES[front.name], anchor=QUICK_VALUES[front.name][0])
        pts = [Point(front.point_key(i, eps) + ("-quick" if quick else ""),
                     {"front": front.name, "epsilon": eps, "start": start, "max_time_s": max_time_s,
                      "max_iterations": max_iterations, "verification": settings,
                      "records": QUICK_RECORDS if quick else DEFAULT_RECORDS,
                      "requirements": FRONT_REQUIREMENTS[front.name]})
               for i, (eps, start) in enumerate(front.sequence())]
        out.append(Chain(tuple(pts)))
    # --quick fits from the first start only (the priors' means, else the bounds' midpoints): 18 s, the same
    # optimum as the 6 starts' 90 s (2026-12-18)
    return out + [Chain((Point("calibration" + ("-quick" if quick else ""), {"task": "calibration",
                                                                            "starts": 1 if quick else 6}),))]


def mark_fronts(rows: list[dict]) -> list[dict]:
    """Per front: x = epsilon (higher is better, so ranked as -x), y = power; failed points marked."""
    for front in FRONTS:
        fr = [r for r in rows if r["front"] == front.name]
        ok = [bool(r.get("solved")) and bool(r.get("verified")) for r in fr]
        xs = [-number(r["epsilon"]) for r in fr]
        ys = [number(r.get("power_kw")) for r in fr]
        for r, flag, good, y in zip(fr, dominated(xs, ys, ok), ok, ys):
            r["x"], r["y"] = number(r["epsilon"]), y
            r["dominated"] = flag
            r["point"] = "dominated" if flag else ("on front" if good else "failed")
    return rows


COLUMNS = ["front", "epsilon", "x", "y", "point", "status", "solved", "verified", "verdict", "power_kw", "valve_flow_cm3_s",
           "valve_rated_pressure_bar", "valve_bandwidth_hz", "supply_pressure_bar", "motor_displacement_cm3_rad",
           "comp_gain_ms", "comp_time_constant_ms", "comp_pole_rad_s", "lead_time_constant_ms", "lead_filter_ms",
           "iterations", "warm_start", "binding", "variables_at_bounds", "failed_checks", "reason"]


CALIBRATION_COLUMNS = ["frequency_hz", "compensator_zero_1_s", "rig_mse_v2", "fitted_mse_v2", "simulated_mse_v2"]


def calibration_text(calibration: dict) -> str:
    """summary.md's closing section: the fitted values, and the direction of Table 5.1 on the rig and in the model."""
    est, half = calibration["estimates"], calibration["half_widths"]
    lines = ["", "## The rig calibrated to Table 5.1", "",
             "`hyde calibrate flexjoint` (docs/calibration.md), fitted: " + ", ".join(
                 f"{k} = {v:.4g} +- {half[k]:.2g}" for k, v in est.items()) + ". `calibration.csv` has every case.", "",
             "| f [Hz] | compensator zero [1/s] | rig MSE [V^2] | fitted [V^2] | simulated [V^2] |", "|---|---|---|---|---|"]
    for c in calibration["cases"]:
        lines.append(f"| {c['frequency_hz']:g} | {c['compensator_zero_1_s']:g} | {c['rig_mse_v2']:.3f} | "
                     f"{c['fitted_mse_v2']:.3f} | {c['simulated_mse_v2']:.3f} |")
    lines += ["", "On the rig compensation raised the MSE; the calibrated model still lowers it: the model misses "
              "the lag the rig shows (docs/calibration.md names it)."]
    return "\n".join(lines) + "\n"


# --- (b) Table 5.1 ------------------------------------------------------------------------------
def chosen_rows(rows: list[dict]) -> dict[str, dict]:
    """hyde's designs for the comparison, one per front: the verified point covering 15 Hz with
    the least power, else the verified point reaching highest (fronts with none are left out)."""
    out = {}
    for front in FRONTS:
        good = [r for r in rows if r["front"] == front.name and r.get("solved") and r.get("verified")]
        covering = [r for r in good if number(r["epsilon"]) >= 15.0]
        if covering:
            out[front.name] = min(covering, key=lambda r: number(r["power_kw"]))
        elif good:
            out[front.name] = max(good, key=lambda r: number(r["epsilon"]))
    return out


def design_label(front: str, row: dict) -> str:
    """Legend and table name of a chosen design: its front's motor and band, 5 Hz to epsilon."""
    what = {"dead_zone": "dead-zone-tolerant", "dead_zone_inverse": "dead-zone-inverse"}.get(front, "ideal-motor")
    return f"hyde {what} design (5-{number(row['epsilon']):g} Hz)"


def table_5_1(chosen: dict[str, dict], dead_band_pa: float, duty: Duty) -> list[dict]:
    """MSE [V^2] of eq. 5.1 over 1.4-2.0 s at 5, 10, 15 Hz, zeta 0.1, by hyde's simulation, the
    rig's Table 5.1 beside; dead zone at ``dead_band_pa`` and off."""
    window = flexjoint_tracking.TABLE_5_1_WINDOW_S
    req = Requirements(max_frequency_hz=15.0, motor_dead_band_pa=dead_band_pa)
    thesis_design = f"Moog 15-010, 86.25 bar, MPJ-22-1V, {hydraulic_power_w(THESIS_HARDWARE) / 1e3:.3g} kW"
    out = []
    for f in TABLE_5_1_FREQUENCIES_HZ:
        gen = FlexJointParams.from_frequency(f, TABLE_5_1_DAMPING)
        for case, rig_key, ctrl in (("thesis hardware, not compensated (1)", "1", FeedforwardGain()),
                                    ("thesis hardware, (s + 15.71)/(0.8 s)", "s+15.71", THESIS_COMPENSATOR)):
            r = {"frequency_hz": f, "damping": TABLE_5_1_DAMPING, "case": case, "design": thesis_design,
                 "rig_mse_v2": TABLE_5_1_RIG[f][rig_key]}
            for tag, band in (("dead_zone", dead_band_pa), ("no_dead_zone", 0.0)):
                sim = THESIS_HARDWARE.with_values(motor_dead_band_pa=band)
                r[f"hyde_mse_v2_{tag}"] = flexjoint_tracking.tracking_mse(gen, sim, ctrl, window)
            out.append(r)
        for name, row in chosen.items():
            sim_h, comp_h = design_parts(SYSTEM.case(), design_from_row(row))
            r = {"frequency_hz": f, "damping": TABLE_5_1_DAMPING, "case": design_label(name, row),
                 "design": f"{hardware_text(row)}, {number(row['power_kw']):.3g} kW", "rig_mse_v2": None}
            for tag, band in (("dead_zone", dead_band_pa), ("no_dead_zone", 0.0)):
                tr = simulate(gen, sim_h, comp_h, with_inverse(dataclasses.replace(req, motor_dead_band_pa=band), name),
                              window[1], duty.dt_s)
                r[f"hyde_mse_v2_{tag}"] = flexjoint_tracking.mean_squared_error(tr["t"], tr["error_v"], window)
            out.append(r)
    return out


def hardware_text(row: dict) -> str:
    """One-phrase hardware of a stored row: valve flow and rating, supply, motor displacement."""
    return (f"valve {number(row['valve_flow_cm3_s']):.0f} cm^3/s / {number(row['valve_rated_pressure_bar']):.0f} bar, "
            f"{number(row['supply_pressure_bar']):.1f} bar supply, motor {number(row['motor_displacement_cm3_rad']):.1f} "
            f"cm^3/rad")


TABLE_COLUMNS = ["frequency_hz", "damping", "case", "design", "rig_mse_v2", "hyde_mse_v2_dead_zone",
                 "hyde_mse_v2_no_dead_zone"]


def thesis_band_edge_hz(req: Requirements, controller=THESIS_COMPENSATOR) -> float | None:
    """The highest band edge f such that the thesis's design meets the tolerances over
    min_frequency_hz .. f (linearised T, 0.25 Hz steps), or None if it fails at the band's start."""
    edges = np.arange(req.min_frequency_hz, 30.0001, 0.25)
    amp, lag = flexjoint_tracking.tracking_error(
        *flexjoint_tracking.tracking_coefficients(THESIS_HARDWARE, controller, req.tracked_signal), 2 * np.pi * edges)
    ok = (np.abs(amp) <= req.amplitude_tolerance_db) & (np.abs(lag) <= req.phase_tolerance_deg)
    if not ok[0]:
        return None
    bad = np.nonzero(~ok)[0]
    return float(edges[bad[0] - 1]) if bad.size else float(edges[-1])


# --- (c) figures --------------------------------------------------------------------------------
DESIGN_COLORS = {"dead_zone": "tab:blue", "dead_zone_inverse": "tab:green", "ideal_motor": "tab:purple"}


def with_inverse(req: Requirements, front: str) -> Requirements:
    """``req`` with the dead-zone inverse of ``front``'s designs, if they have one (their
    simulations must run the compensator they were designed with)."""
    error = FRONT_REQUIREMENTS[front].get("dead_zone_inverse_error", 1.0)
    return dataclasses.replace(req, dead_zone_inverse_error=error)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def bode_figure(chosen: dict[str, dict], req: Requirements, stem: Path):
    """Bode plot of the linearised tracking T(jw), 1-40 Hz, inside the tolerance bands: the thesis's
    hardware uncompensated and with (s + 15.71)/(0.8 s), and the chosen designs."""
    from studies.axes import engineering_axis
    from studies.reporting import save_figure_atomic

    plt = _pyplot()
    f = np.geomspace(1.0, 40.0, 400)
    w = 2 * np.pi * f
    curves = [("thesis hardware, not compensated", THESIS_HARDWARE, FeedforwardGain(), "0.5", "--"),
              ("thesis hardware, (s + 15.71)/(0.8 s)", THESIS_HARDWARE, THESIS_COMPENSATOR, "tab:orange", "-")]
    for name, row in chosen.items():
        sim_h, comp_h = design_parts(SYSTEM.case(), design_from_row(row))
        curves.append((design_label(name, row), sim_h, comp_h, DESIGN_COLORS[name], "-"))
    fig, (ax_a, ax_p) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    band = (req.min_frequency_hz, req.max_frequency_hz)
    for ax, tol in ((ax_a, req.amplitude_tolerance_db), (ax_p, req.phase_tolerance_deg)):
        ax.fill_between(band, -tol, tol, color="tab:green", alpha=0.15, label=f"spec band {band[0]:g}-{band[1]:g} Hz")
        ax.grid(True, which="both", alpha=0.3)
    for label, sim, ctrl, color, ls in curves:
        amp, lag = flexjoint_tracking.tracking_error(*flexjoint_tracking.tracking_coefficients(sim, ctrl), w)
        ax_a.semilogx(f, amp, ls, color=color, label=label)
        ax_p.semilogx(f, -lag, ls, color=color)
    ax_a.set_ylim(-15, 10)
    ax_p.set_ylim(-120, 90)
    engineering_axis(ax_a, "y", label="amplitude error 20 log|T| [dB]")
    engineering_axis(ax_p, "y", label="phase of T [deg]")
    engineering_axis(ax_p, "x", label="frequency [Hz]")  # log scale: the label only
    ax_a.set_title("Tracking T = compensated accelerometer / K_con alpha_d (linearised), +-1 dB and 20 deg bands",
                   fontsize=9)
    ax_a.legend(fontsize=7, loc="lower left")
    save_figure_atomic(fig, stem)
    plt.close(fig)


def traces_figure(chosen: dict[str, dict], duty: Duty, dead_band_pa: float, stem: Path):
    """Reference and reproduced acceleration [V] in Table 5.1's window at 5, 10 and 15 Hz: the
    nonlinear loop with the dead zone at ``dead_band_pa``, the thesis's rig and the chosen designs."""
    from studies.axes import engineering_axis
    from studies.reporting import save_figure_atomic

    plt = _pyplot()
    window = flexjoint_tracking.TABLE_5_1_WINDOW_S
    req = Requirements(max_frequency_hz=15.0, motor_dead_band_pa=dead_band_pa)
    fig, axes = plt.subplots(len(TABLE_5_1_FREQUENCIES_HZ), 1, figsize=(8.0, 7.5), sharex=True)
    for ax, f in zip(axes, TABLE_5_1_FREQUENCIES_HZ):
        gen = FlexJointParams.from_frequency(f, TABLE_5_1_DAMPING)
        thesis = flexjoint_tracking.simulate_tracking(gen, THESIS_HARDWARE.with_values(motor_dead_band_pa=dead_band_pa),
                                                      THESIS_COMPENSATOR, window[1])
        ax.plot(thesis["t"], thesis["reference_v"], color="k", lw=1.5, label="reference K_con alpha_d")
        ax.plot(thesis["t"], thesis["output_v"], color="tab:orange", lw=1, label="thesis hardware, (s+15.71)/(0.8 s)")
        for name, row in chosen.items():
            sim_h, comp_h = design_parts(SYSTEM.case(), design_from_row(row))
            tr = simulate(gen, sim_h, comp_h, with_inverse(req, name), window[1], duty.dt_s)
            ax.plot(tr["t"], tr["output_v"], color=DESIGN_COLORS[name], lw=1, label=design_label(name, row))
        ax.set_xlim(*window)
        engineering_axis(ax, "y", label=f"{f:g} Hz [V]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"Reference and reproduced acceleration (compensated accelerometer), zeta {TABLE_5_1_DAMPING:g}, "
                      f"Table 5.1 window, dead zone +-{dead_band_pa / BAR:.3g} bar", fontsize=9)
    axes[0].legend(fontsize=7, loc="upper right")
    engineering_axis(axes[-1], "x", label="time [s]")
    save_figure_atomic(fig, stem)
    plt.close(fig)


# --- summary ------------------------------------------------------------------------------------
def _f(v, fmt=".3g"):
    x = number(v)
    return "" if not math.isfinite(x) else format(x, fmt)


def summary(rows, table, chosen, thesis_edge, quick: bool) -> str:
    """summary.md: the fronts' tables, hyde's designs beside the thesis's, Table 5.1, and what differs."""
    thesis_kw = hydraulic_power_w(THESIS_HARDWARE) / 1e3
    edge = ("fails the +-1 dB / 20 deg spec already at 5 Hz" if thesis_edge is None
            else f"meets the spec from 5 Hz up to {thesis_edge:g} Hz (linearised)")
    lines = [f"# Flexible-joint robot simulator{' (quick run: one point a front, short records)' if quick else ''}", "",
             "Co-design of servovalve size (rated flow and pressure; bandwidth by the size rule), supply pressure, "
             "motor displacement and a lead-inverse compensator so that the compensated accelerometer reproduces "
             "the function generator for joints 5 Hz .. epsilon, damping 0.05-0.2: amplitude error within +-1 dB "
             "and phase lag at most 20 deg over the band, peak pressures within the ratings, command and "
             "accelerometer within +-10 V. Objective: hydraulic power P_s Q_r. Every point is verified in the "
             "nonlinear closed loop (dead zone of its requirements on, exact saturations).", "",
             f"The thesis's rig (Moog 15-010, 902 cm^3/s at 86.25 bar: {thesis_kw:.2f} kW) with its "
             f"(s + 15.71)/(0.8 s) {edge}.", ""]
    for front in FRONTS:
        lines += [f"## {front.title}", "", f"![{front.name}](front_{front.name}.png)", "",
                  "| epsilon [Hz] | power [kW] | point | valve [cm^3/s] | P_r [bar] | f_v [Hz] | P_s [bar] | "
                  "D_m [cm^3/rad] | reason |", "|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["front"] == front.name):
            lines.append(f"| {_f(r['epsilon'], 'g')} | {_f(r.get('power_kw'))} | {r['point']} | "
                         f"{_f(r.get('valve_flow_cm3_s'))} | {_f(r.get('valve_rated_pressure_bar'))} | "
                         f"{_f(r.get('valve_bandwidth_hz'))} | {_f(r.get('supply_pressure_bar'))} | "
                         f"{_f(r.get('motor_displacement_cm3_rad'))} | {r.get('reason') or ''} |")
        lines.append("")
    reach = {f.name: max((number(r["epsilon"]) for r in rows if r["front"] == f.name and r["point"] != "failed"),
                         default=None) for f in FRONTS}
    reach_text = "; ".join(f"{name.replace('_', ' ')}: {'none' if v is None else f'{v:g} Hz'}" for name, v in reach.items())
    lines += [(f"Highest band edge verified, {reach_text}. The linear model cannot see the dead zone, so the NLP keeps "
               "the dead band below 4 % of every joint's peak load pressure (and raises the lower amplitude bound by "
               "the loss that leaves) while the largest peak stays below 95 % of the motor's 69 bar (Table 4.2); "
               "the pulse response's peak grows with the joint's natural frequency, so the dead zone narrows the "
               "family of joints a design can serve and costs power. A dead-zone inverse in the compensator or a "
               "motor rated higher would relax it (not modelled)."), "",
              "## hyde's designs against the thesis's", "",
              "| | thesis (Tables 4.1-4.2, sec. 4.2) | " + " | ".join(design_label(n, r) for n, r in chosen.items()) + " |",
              "|---|---|" + "---|" * len(chosen)]
    for label, thesis_value, key in (("valve rated flow [cm^3/s]", "902", "valve_flow_cm3_s"),
                                     ("valve rated pressure [bar]", "207", "valve_rated_pressure_bar"),
                                     ("valve bandwidth [Hz]", "60", "valve_bandwidth_hz"),
                                     ("supply pressure [bar]", "86.25", "supply_pressure_bar"),
                                     ("motor displacement [cm^3/rad]", "13.36", "motor_displacement_cm3_rad"),
                                     ("hydraulic power [kW]", f"{thesis_kw:.3g}", "power_kw")):
        lines.append(f"| {label} | {thesis_value} | " + " | ".join(_f(r[key]) for r in chosen.values()) + " |")
    if not chosen:
        lines.append("No point of either front passed verification; no design to compare.")
    lines += ["", "## Table 5.1: MSE over 1.4-2.0 s, damping 0.1", "",
              "The rig's numbers (seeds/001 Table 5.1) beside hyde's simulation of the same signal (+-3000 N m, "
              "3 ms pulses, MSE of eq. 5.1 on the compensated accelerometer in V^2), with the motor dead zone on "
              "(+-1.3 bar) and off. See table_5_1.csv.", "",
              "| f [Hz] | case | rig MSE [V^2] | hyde, dead zone | hyde, no dead zone |", "|---|---|---|---|---|"]
    for r in table:
        lines.append(f"| {r['frequency_hz']:g} | {r['case']} | {_f(r.get('rig_mse_v2'))} | "
                     f"{_f(r.get('hyde_mse_v2_dead_zone'))} | {_f(r.get('hyde_mse_v2_no_dead_zone'))} |")
    lines += ["", "What differs, honestly: on the rig the compensator *raised* the MSE (0.162 -> 0.240 at 5 Hz); "
              "hyde's model of the thesis's hardware predicts the opposite, a lower MSE with (s + 15.71)/(0.8 s), "
              "with or without a 1.3 bar dead zone. The thesis blames the motor's severe dead zone and the "
              "over-compensation of the mid band; hyde's dead zone (a plausible 1.3 bar read from Table 4.2's stall "
              "torques) does not reproduce that reversal, so the rig had more wrong with it than hyde models "
              "(friction, valve nonlinearity, a larger dead zone). A design's MSE counts a 20 deg phase lag as error "
              "too, so a design inside the spec still has an MSE well above zero. hyde's designs are simulated by "
              "the same model: their MSE is a model prediction, not a measurement.", "",
              "![bode](bode.png)", "", "![traces](traces.png)", ""]
    return "\n".join(lines) + "\n"


# --- entry point --------------------------------------------------------------------------------
def run(out_dir: Path, *, quick: bool = False, workers: int = 1, scheduler: str | None = None,
        max_time_s: float = SAFETY_WALL_TIME_S, max_iterations: int = 400) -> int:
    """Run the study into ``out_dir`` (resuming stored points), write CSVs, figures and summary.md.

    Returns 0: failed points are marked in the outputs, not reported by the exit code.
    """
    from studies.pareto_plots import front_figure

    out_dir = Path(out_dir)
    rows = run_study(out_dir, chains(quick, max_time_s, max_iterations), evaluate_point, workers=workers,
                     scheduler=scheduler, label=NAME)
    calibration = next(r for r in rows if r.get("task") == "calibration")
    rows = mark_fronts([r for r in rows if r.get("task") != "calibration"])
    write_csv_atomic(out_dir / "calibration.csv", calibration["cases"], CALIBRATION_COLUMNS)
    check_columns = sorted({k for r in rows for k in r if k.startswith("check.")})
    x_columns = sorted({k for r in rows for k in r if k.startswith("x.")})
    write_csv_atomic(out_dir / "pareto.csv", rows, COLUMNS + check_columns + x_columns)
    duty = Duty(**(QUICK_SETTINGS if quick else {}))
    req = Requirements()
    chosen = chosen_rows(rows)
    table = table_5_1(chosen, req.motor_dead_band_pa, duty)
    write_csv_atomic(out_dir / "table_5_1.csv", table, TABLE_COLUMNS)
    thesis_edge = thesis_band_edge_hz(req)
    reference = ((thesis_edge, hydraulic_power_w(THESIS_HARDWARE) / 1e3, "thesis rig, (s+15.71)/(0.8 s)")
                 if thesis_edge is not None else None)
    for front in FRONTS:
        front_figure(front, [r for r in rows if r["front"] == front.name], out_dir / f"front_{front.name}", reference)
    bode_figure(chosen, req, out_dir / "bode")
    traces_figure(chosen, duty, req.motor_dead_band_pa, out_dir / "traces")
    write_text_atomic(out_dir / "summary.md", summary(rows, table, chosen, thesis_edge, quick) + calibration_text(calibration))
    bad = [r for r in rows if r["point"] == "failed"]
    print(f"[{NAME}] wrote {out_dir / 'pareto.csv'}, {out_dir / 'table_5_1.csv'}, {len(FRONTS) + 2} figures and "
          f"summary.md; {len(rows) - len(bad)} of {len(rows)} points verified", flush=True)
    return 0


def build_parser(prog="hyde study flexjoint") -> argparse.ArgumentParser:
    """The options of ``hyde study flexjoint``."""
    parser = Parser(prog=prog, description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=f"results/{NAME}", help="output directory (points are stored as they finish)")
    parser.add_argument("--quick", action="store_true", help="a short smoke run: one point a front, short records")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    parser.add_argument("--scheduler", default=None, help="address of an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--max-time", type=float, default=SAFETY_WALL_TIME_S,
                        help="solver wall-time safety limit per point [s]; an overrun is a failure")
    parser.add_argument("--max-iterations", type=int, default=400, help="solver iteration limit per point")
    return parser


def main(argv=None) -> int:
    """``hyde study flexjoint``: parse ``argv`` and :func:`run`."""
    args = build_parser().parse_args(argv)
    return run(Path(args.out), quick=args.quick, workers=args.workers, scheduler=args.scheduler,
               max_time_s=args.max_time, max_iterations=args.max_iterations)


if __name__ == "__main__":
    sys.exit(main())
