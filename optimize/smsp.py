"""The SMSP co-design solve: :func:`optimize` solves ``design.systems.smsp_design.SMSPProblem``
and refines its margin grid; the problem itself (requirements, duty, margins, rows) lives in
design/systems/smsp_design.py and is re-exported here until the SMSP's own road is gone."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from design.control.cartesian import CartesianGains
from design.systems.smsp import SMSPParams
from design.systems.smsp_design import *  # noqa: F401,F403  (the problem's names, re-exported)
from design.systems.smsp_design import GRID_REFINEMENTS, SMSPProblem, design_values, margins_short_off_the_grid, split_values
from optimize.codesign import SolvedRun, run_codesign
from optimize.solve import SolveOutcome, SolverOptions


@dataclass
class CodesignOutcome(SolvedRun):
    """An SMSP co-design solve: the solver's outcome and the optimum split into parameters and gains."""
    problem: SMSPProblem
    solve: SolveOutcome
    params: SMSPParams
    gains: CartesianGains
    outputs: dict = field(default_factory=dict)  # energy_kwh_per_h, pump_power_kw, accumulator_volume_l at the optimum
    attempts: list = field(default_factory=list)  # one line per solver run


def optimize(problem: SMSPProblem, options: SolverOptions = SolverOptions(), initial: dict | None = None,
             fallback_exact: bool = True, grid_refinements: int = GRID_REFINEMENTS) -> CodesignOutcome:
    """Solve the co-design NLP (``optimize.codesign.run_codesign``), refine the margin grid
    where the optimum's margins fall short off it (:data:`GRID_REFINEMENTS`), and split the
    optimum into parameters and gains.  The outcome's problem is the one of its design (a refined
    solve that fails leaves the design before it); iterations and wall time are summed over
    the solves."""
    run = run_codesign(problem, options, initial, fallback_exact, objective_scale=10.0)
    attempts, iterations, wall = list(run.attempts), run.solve.iterations, run.solve.wall_time_s
    p, g = split_values(run.solve.values, problem.params, problem.structure)
    for _ in range(grid_refinements):
        short = margins_short_off_the_grid(problem, p, g) if run.solve.success else []
        if not short:
            break
        refined = problem.margins.margin_grid_refined_at_hz + tuple(short)
        finer = replace(problem, margins=replace(problem.margins, margin_grid_refined_at_hz=refined))
        again = run_codesign(finer, options, design_values(p, g), fallback_exact, objective_scale=10.0)
        attempts += [f"margin grid refined at {', '.join(f'{f:.4g}' for f in short)} Hz"] + list(again.attempts)
        iterations, wall = iterations + again.solve.iterations, wall + again.solve.wall_time_s
        if not again.solve.success:  # keep the solved design: its certification names the short margin
            break
        problem, run = finer, again
        p, g = split_values(run.solve.values, problem.params, problem.structure)
    solve = replace(run.solve, iterations=iterations, wall_time_s=wall)
    return CodesignOutcome(problem, solve, p, g, run.outputs, attempts)
