"""The SMSP design for one duty, reviewed from every side (default: sea state 5, destroyer, time scale 0.5).

    python -m studies.smsp_design [--out results/smsp-design] [--quick] [--starts N] [--workers N] [--scheduler ADDRESS]
    hyde study smsp-design ...

Stages, each a set of verified co-design solves stored as they finish (resumable):

1. multi-start: the best verified optimum over several starting points, and the spread;
2. catalogue: the best optimum's neighbours in the ISO 3320 bores, SB330 accumulator banks and
   Parker PV pumps, each re-solved with that hardware fixed (gains, pressure, pre-charge and
   valve free) and verified; the cheapest verified one is the catalogue design;
3. robust: the plant family widened to +10 % payload, bulk modulus 500-1000 MPa and friction
   x0.5-x1.5, worst case over all of it constrained;
4. sensitivities of the optimum's pump power to payload, bulk modulus and heave tolerance;
5. the remaining degrees of freedom (roll, surge, sway) sized by their linear models.

Writes ``design.csv``, ``sensitivities.csv``, ``other_dofs.csv``, ``designs.png/.svg``,
``tracking.png``, ``best.json`` and ``catalogue.json`` (``hyde verify`` reads them) and
``summary.md``.
"""
from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

from design.control.cartesian import WITH_FEEDFORWARD
from design.systems.smsp import SMSPParams, paper_style_gains, with_unit_feedforward
from optimize.certify import QUICK_RECORDS
from optimize.smsp_multistart import starting_point, verdict
from design.systems.smsp_system import SYSTEM, case_of
from optimize.result_file import write_json_atomic
from optimize.system_run import Design, result_data
from optimize.smsp_sensitivity import PERTURBATIONS, forward_difference
from design.systems.smsp_design import SMSPProblem, split_values
from studies.smsp_row import MARGIN_RETRIES, QUICK_MARGIN_RETRIES
from studies.smsp_row import MAX_ITERATIONS as SMSP_MAX_ITERATIONS
from studies.smsp_row import (design_from_row, hardware_summary, load_config_dict, parts_of_config, solve_point)
from optimize.solve import SAFETY_WALL_TIME_S, SolverOptions
from design.systems.smsp_checks import verify
from studies.reporting import number, save_figure_atomic, write_text_atomic
from studies.runner import Chain, Point, run_study, write_csv_atomic
from studies.smsp_pareto import add_study_arguments
from studies.console import Parser

NAME = "smsp-design"
QUICK_DUTY = {"verify_records": QUICK_RECORDS}  # records as long as the design's: fewer of them
ROBUST = {"payload_factor": 1.1, "bulk_moduli_pa": [500e6, 1000e6], "friction_factors": [0.5, 1.5]}
QUICK_ROBUST = {"payload_factor": 1.1, "bulk_moduli_pa": [500e6, 1000e6], "friction_factors": [1.0]}
QUICK_CANDIDATES = 2
CATALOGUE_FIXED = ("bore_m", "accumulator_volume_m3", "pump_power_w")


def _problem_data(spec):
    params, req, duty = parts_of_config(spec["config"])
    return params, req, duty


def _retries(spec) -> int:
    """Re-solves with tightened margins a failed point gets (none in a --quick run)."""
    return spec.get("margin_retries", MARGIN_RETRIES)


def _options(spec) -> SolverOptions:
    return SolverOptions(max_wall_time_s=spec["max_time_s"], max_iterations=spec["max_iterations"])


def evaluate(spec: dict, previous: dict | None) -> dict:
    """One stage point (runner task); ``spec['stage']`` says which."""
    params, req, duty = _problem_data(spec)
    stage = spec["stage"]
    head = {"stage": stage, "case": spec["case"]}
    if stage == "start":
        initial = starting_point(SMSPProblem(params, req, duty, spec["structure"]), spec["start"], spec["seed"])
        return {**head, **solve_point(params, req, duty, structure=spec["structure"], initial=initial,
                                         options=_options(spec), margin_retries=_retries(spec))}
    initial = spec["initial"]
    if stage == "catalogue":
        bounds = {k: (spec["fixed"][k], spec["fixed"][k]) for k in CATALOGUE_FIXED}
        row = solve_point(params, req, duty, structure=spec["structure"], bounds=bounds, initial=initial,
                             options=_options(spec), margin_retries=_retries(spec))
        return {**head, "catalogue_parts": spec["parts"], **row}
    if stage == "robust":
        heavy, robust = max(req.payloads_kg), spec["robust"]
        req = replace(req, payloads_kg=tuple(m * robust["payload_factor"] if m == heavy else m for m in req.payloads_kg),
                      bulk_moduli_pa=tuple(robust["bulk_moduli_pa"]), friction_factors=tuple(robust["friction_factors"]))
        row = solve_point(params, req, duty, structure=spec["structure"], initial=initial, options=_options(spec),
                             margin_retries=_retries(spec))
        return {**head, "plants": len(req.plants()), **row}
    if stage == "sensitivity":
        pert = next(p for p in PERTURBATIONS if p.name == spec["case"])
        params2, req2 = pert.apply(params, req)
        row = solve_point(params2, req2, duty, structure=spec["structure"], initial=initial, options=_options(spec),
                             margin_retries=_retries(spec),
                             run_verification=False)
        return {**head, "step": pert.step(params, req), "unit": pert.unit, **row}
    raise ValueError(f"stage = {stage!r} is not known; choose one of: start, catalogue, robust, sensitivity")


def _spec(stage, case, base, **extra):
    return {"stage": stage, "case": case, **base, **extra}


def run(out_dir: Path, *, quick: bool = False, starts: int = 4, seed: int = 0, workers: int = 1,
        scheduler: str | None = None, config: dict | None = None, structure: str = WITH_FEEDFORWARD,
        max_time_s: float = SAFETY_WALL_TIME_S, max_iterations: int = SMSP_MAX_ITERATIONS) -> int:
    """Run the stages into ``out_dir`` (resuming stored points) and write the CSVs, figures, result
    files and summary.md.

    ``quick``: one start, the two catalogue neighbours nearest the optimum, a narrower robust family
    and QUICK_RECORDS unseen records.  With no certified start, the best solved one is reviewed
    (the summary says so).  Returns 0, or 1 when no start gave a certified optimum (the later
    stages are skipped only when no start solved); ValueError for ``starts`` < 1.
    """
    out_dir = Path(out_dir)
    config = dict(config or {})
    if quick:
        config["duty"] = {**QUICK_DUTY, **config.get("duty", {})}
        starts = 1
    if starts < 1:
        raise ValueError(f"starts = {starts} is not allowed; allowed 1 or more")
    base = {"config": config, "structure": structure, "max_time_s": max_time_s, "max_iterations": max_iterations,
            "margin_retries": QUICK_MARGIN_RETRIES if quick else MARGIN_RETRIES}
    params, req, duty = parts_of_config(config)
    run_kw = dict(workers=workers, scheduler=scheduler, label=NAME)

    # 1. multi-start
    start_rows = run_study(out_dir, [Chain((Point(f"start-{k:02d}", _spec("start", f"start {k}", base, start=k, seed=seed)),))
                                     for k in range(starts)], evaluate, **run_kw)
    ms = verdict(start_rows)
    print(f"[{NAME}] {ms.line()}", flush=True)
    rows = list(start_rows)
    best_index = ms.best_index if ms.best_index is not None else _best_solved(start_rows)
    if best_index is None:
        return _finish(out_dir, rows, ms, None, None, [], params, req, duty, structure, quick)
    best = start_rows[best_index]
    best_values = design_from_row(best)

    # 2-4. catalogue neighbours, robust family, sensitivities: all warm-started from the best
    from design.components.catalogue import catalogue_neighbours

    # a pump rating below the continuous optimum cannot be feasible (the optimum is the least
    # pump over every bore and accumulator), so only ratings at or above it are re-solved
    candidates = [c for c in catalogue_neighbours(dict(best_values))
                  if c["pump_power_w"] >= best_values["pump_power_w"] * (1.0 - 1e-6)]
    if quick:  # the two candidates nearest the continuous optimum in pump power and bore
        candidates = sorted(candidates, key=lambda c: (abs(c["pump_power_w"] - best_values["pump_power_w"]),
                                                       abs(c["bore_m"] - best_values["bore_m"])))[:QUICK_CANDIDATES]
    chains = [Chain((Point(f"catalogue-{i:02d}", _spec("catalogue", c["catalogue_parts"], base, initial=best_values,
                                                       fixed={k: c[k] for k in CATALOGUE_FIXED},
                                                       parts=c["catalogue_parts"])),))
              for i, c in enumerate(candidates)]
    chains.append(Chain((Point("robust", _spec("robust", "robust family", base, initial=best_values,
                                                robust=QUICK_ROBUST if quick else ROBUST)),)))
    chains += [Chain((Point(f"sensitivity-{p.name.replace(' ', '_')}", _spec("sensitivity", p.name, base,
                                                                               initial=best_values)),))
               for p in PERTURBATIONS]
    rest = run_study(out_dir, chains, evaluate, **run_kw)
    rows += rest
    catalogue = [r for r in rest if r["stage"] == "catalogue" and r.get("solved") and r.get("verified")]
    best_catalogue = min(catalogue, key=lambda r: (r["pump_power_kw"], r["accumulator_volume_l"])) if catalogue else None
    sens = sensitivity_rows(best, [r for r in rest if r["stage"] == "sensitivity"], params, req)
    return _finish(out_dir, rows, ms, best, best_catalogue, sens, params, req, duty, structure, quick)


def _best_solved(rows: list[dict]) -> int | None:
    """Index of the solved start with the least objective: the design reviewed when no start was
    certified (the review then says so), None when none solved."""
    solved = [(r["objective"], i) for i, r in enumerate(rows) if r.get("solved")]
    return min(solved)[1] if solved else None


def sensitivity_rows(best, rows, params, req) -> list[dict]:
    """One row per perturbation: d objective / d datum [kW per the datum's unit] by forward difference
    of the warm-started re-solve against ``best``, and for the heave tolerance also from the
    tracking constraint's multiplier; NaN where the re-solve failed."""
    out = []
    for r in rows:
        pert = next(p for p in PERTURBATIONS if p.name == r["case"])
        ok = bool(r.get("solved"))
        slope = forward_difference(number(best["objective"]), number(r["objective"]), r["step"]) if ok else math.nan
        row = {"datum": pert.name, "base_value": pert.base_value(params, req), "unit": pert.unit,
               "step": r["step"], "perturbed_objective_kw": number(r.get("objective")),
               "sensitivity_kw_per_unit": slope, "method": "warm-started re-solve, forward difference",
               "multiplier_kw_per_unit": math.nan, "solved": ok}
        if pert.name == "heave tolerance":
            from design.systems.smsp_design import DesignMargins

            per_m = number(best["_multipliers"].get("heave tracking error on the design record"))
            row["multiplier_kw_per_unit"] = per_m * best.get("_tracking_fraction", DesignMargins().tracking_fraction) / 1e3
        out.append(row)
    return out


def _finish(out_dir, rows, ms, best, best_catalogue, sens, params, req, duty, structure, quick) -> int:
    from design.systems.smsp_other_dofs import as_rows, size_other_dofs

    for r in rows:
        r["chosen"] = (r is best and "best continuous") or (r is best_catalogue and "best catalogue") or ""
    design_columns = sorted({k for r in rows for k in r if k.startswith("x.")})
    columns = ["stage", "case", "chosen", "status", "solved", "verified", "objective", "pump_power_kw",
               "accumulator_volume_l", "supply_pressure_mpa", "empty_table_supply_mpa", "bore_mm", "valve_rated_flow_l_min",
               "energy_kwh_per_h", "verified_heave_error_mm", "verified_pitch_error_deg", "catalogue_parts", "plants", "iterations",
               "binding", "failed_checks", "reason"]
    write_csv_atomic(out_dir / "design.csv", rows, columns + design_columns)
    write_csv_atomic(out_dir / "sensitivities.csv", sens)
    dofs = as_rows(size_other_dofs(duty.sea_state, duty.ship, duty.time_scale, params))
    write_csv_atomic(out_dir / "other_dofs.csv", dofs)
    paper = paper_design(params, req, duty)
    saved = {}
    traces = {}
    for label, r in (("best", best), ("catalogue", best_catalogue)):
        if r is None:
            continue
        values = design_from_row(r)
        p, gains = split_values(values, params, structure)
        v = verify(p, gains, structure, req, duty)
        case = case_of(params, req, duty, structure)  # hyde verify certifies it again on the duty's records
        write_json_atomic(out_dir / f"{label}.json", result_data(SYSTEM, Design(SYSTEM.name, case, values),
                                                                 f"{label} design ({r['case']})"))
        saved[label] = out_dir / f"{label}.json"
        if v.traces:
            traces[f"{label}: {hardware_summary(r)}"] = v.traces[max(v.traces)]
    if traces:
        from studies.plots import tracking_figure

        tracking_figure(traces, req.heave_tolerance_m, req.pitch_tolerance_rad, out_dir / "tracking.png",
                        "SMSP: verification record, heaviest payload")
    designs_figure(paper, best, best_catalogue, [r for r in rows if r["stage"] == "robust"], out_dir / "designs")
    write_text_atomic(out_dir / "summary.md", summary(rows, ms, best, best_catalogue, sens, dofs, paper, duty, quick))
    print(f"[{NAME}] wrote design.csv, sensitivities.csv, other_dofs.csv, designs.png, summary.md"
          f"{' and ' + ', '.join(p.name for p in saved.values()) if saved else ''} in {out_dir}", flush=True)
    return 0 if best is not None and best.get("verified") else 1


def paper_design(params: SMSPParams, req, duty) -> dict:
    """The paper's hardware (90 kW, 114 L, 13.8 MPa) with hyde's feedforward controller, verified."""
    paper = SMSPParams()
    gains = with_unit_feedforward(paper_style_gains(paper), paper)
    v = verify(paper, gains, WITH_FEEDFORWARD, req, duty)
    return {"pump_power_kw": paper.pump_power_w / 1e3, "accumulator_volume_l": paper.accumulator_volume_m3 * 1e3,
            "supply_pressure_mpa": paper.supply_pressure_pa / 1e6, "verified": v.passed,
            "failed_checks": "; ".join(c.requirement for c in v.failed)}


def designs_figure(paper, best, catalogue, robust, stem):
    """``stem``.png/.svg: installed pump power [kW] and accumulator volume [L] of the paper's hardware,
    the best continuous and catalogue designs and each solved robust point, coloured by verdict."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from studies.axes import engineering_axis

    entries = [("paper (seeds/000)", paper)]
    entries += [("best continuous", best)] if best else []
    entries += [("best catalogue", catalogue)] if catalogue else []
    entries += [("robust family", r) for r in robust if r.get("solved")]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, label in ((axes[0], "pump_power_kw", "installed pump power [kW]"),
                           (axes[1], "accumulator_volume_l", "accumulator volume [L]")):
        names = [n for n, _ in entries]
        values = [e[key] for _, e in entries]
        colors = ["tab:orange" if "paper" in n else ("tab:blue" if e.get("verified") else "tab:red") for n, e in entries]
        ax.bar(range(len(values)), values, color=colors)
        for i, (val, (_, e)) in enumerate(zip(values, entries)):
            ax.text(i, val, f"{val:.0f}" + ("" if e.get("verified") else "\nnot verified"), ha="center", va="bottom",
                    fontsize=8)
        ax.set_xticks(range(len(values)), names, rotation=20, fontsize=8)
        engineering_axis(ax, "y", label=label)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("SMSP designs: the paper's against hyde's (blue: verified, red: not verified)", fontsize=11)
    save_figure_atomic(fig, stem)
    plt.close(fig)


def summary(rows, ms, best, catalogue, sens, dofs, paper, duty, quick) -> str:
    """summary.md: the multi-start verdict, the paper's hardware against hyde's designs, every solve,
    the sensitivities and the other degrees of freedom."""
    lines = [f"# SMSP design review: sea state {duty.sea_state}, {duty.ship}, time scale {duty.time_scale:g}"
             f"{' (quick run)' if quick else ''}", "", "![designs](designs.png)", "", f"- {ms.line()}",
             f"- paper's hardware with hyde's feedforward: {paper['pump_power_kw']:.0f} kW, "
             f"{paper['accumulator_volume_l']:.0f} L, {'verified' if paper['verified'] else 'fails: ' + paper['failed_checks']}"]
    if best:
        verdict_text = ("certified" if best.get("verified") else
                        f"NOT certified: {best.get('records_passed')}/{best.get('records')} records pass")
        lines.append(f"- best continuous optimum: {hardware_summary(best)}; worst heave error "
                     f"{number(best.get('verified_heave_error_mm')):.2f} mm ({verdict_text}, `best.json`)")
    if catalogue:
        lines.append(f"- best catalogue design: {catalogue['catalogue_parts']}; {hardware_summary(catalogue)} (verified, "
                     "`catalogue.json`)")
    elif best:
        lines.append("- no catalogue neighbour passed verification (see design.csv)")
    lines += ["", "## All solves", "", "| stage | case | verified | design | reason |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['stage']} | {r['case']} | {'yes' if r.get('verified') else 'no'} | {hardware_summary(r)} | "
                     f"{r.get('reason') or ''} |")
    if sens:
        lines += ["", "## Sensitivities of the optimum's pump power", "",
                  "| datum | base | d(pump kW)/d(datum) | from the multiplier |", "|---|---|---|---|"]
        for s in sens:
            lines.append(f"| {s['datum']} | {s['base_value']:.4g} {s['unit']} | {s['sensitivity_kw_per_unit']:.4g} kW per "
                         f"{s['unit']} | {s['multiplier_kw_per_unit']:.4g} |")
    lines += ["", "## All five degrees of freedom", "",
              "Heave and pitch are the co-designed masts above; roll, surge and sway sized by their linear models:", ""]
    if dofs:
        keys = list(dofs[0])
        lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        for d in dofs:
            lines.append("| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in d.values()) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """``hyde study smsp-design``: parse ``argv`` and :func:`run`."""
    parser = Parser(prog="hyde study smsp-design", description=__doc__.split("\n")[0])
    add_study_arguments(parser, f"results/{NAME}")
    parser.add_argument("--starts", type=int, default=4, help="multi-start: number of starting points (default 4)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the multi-start draws")
    args = parser.parse_args(argv)
    return run(Path(args.out), quick=args.quick, starts=args.starts, seed=args.seed, workers=args.workers,
               scheduler=args.scheduler, config=load_config_dict(args.config), max_time_s=args.max_time)


if __name__ == "__main__":
    sys.exit(main())
