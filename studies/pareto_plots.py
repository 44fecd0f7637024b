"""Figures of Pareto fronts that a reviewer can read without the code."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from studies.axes import engineering_axis  # noqa: E402
from studies.reporting import number, save_figure_atomic  # noqa: E402

STYLE = {"on front": dict(marker="o", color="tab:blue", label="verified optimum, on the front"),
         "dominated": dict(marker="s", color="0.6", label="verified, dominated"),
         "failed": dict(marker="x", color="tab:red", label="failed (solver or verification)")}


def front_figure(front, rows: list[dict], stem: Path, reference=None, end: float | None = None):
    """Objective against epsilon; each point's marker says whether it is on the front, dominated
    or failed, failed points annotated with the first reason.  ``reference``: optional
    (x, y, label) drawn as a star (e.g. the paper's design).  ``end``: the least epsilon the solver
    finds a design meeting the requirements with (a local minimum), drawn as a dashed line."""
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    if end is not None and math.isfinite(end):
        ax.axvline(end, ls="--", color="0.4", lw=1.0, label=f"front's end (least found): {end:.3g}")
    good = sorted((number(r["x"]), number(r["y"])) for r in rows if r.get("point") == "on front")
    if good:
        ax.plot(*zip(*good), "-", color="tab:blue", alpha=0.5, lw=1.5)
    for kind, style in STYLE.items():
        pts = [r for r in rows if r.get("point") == kind and math.isfinite(number(r.get("y")))
               and math.isfinite(number(r.get("x")))]
        if pts:
            ax.plot([number(r["x"]) for r in pts], [number(r["y"]) for r in pts], ls="none", ms=7, **style)
    for r in rows:
        xy = (number(r.get("x")), number(r.get("y")))
        if not all(math.isfinite(v) for v in xy):
            continue
        if r.get("point") == "failed":
            ax.annotate(_short(r.get("reason") or ""), xy, fontsize=7, color="tab:red", xytext=(4, 4),
                        textcoords="offset points")
        elif r.get("point") == "on front" and math.isfinite(number(r.get("slope"))) and number(r.get("slope")) != 0.0:
            ax.annotate(f"{number(r['slope']):.2g} {r.get('slope_unit', '')}", xy, fontsize=7, xytext=(4, -10),
                        textcoords="offset points", color="0.3")
    if reference is not None:
        ax.plot(reference[0], reference[1], "*", ms=12, color="tab:orange", label=reference[2])
    engineering_axis(ax, "x", label=front.epsilon_label)
    engineering_axis(ax, "y", label=front.objective_label)  # a flat front is drawn flat, without an offset
    ax.set_title(front.title, fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    save_figure_atomic(fig, stem)
    plt.close(fig)


def _short(text: str, n: int = 40) -> str:
    text = text.split(";")[0].removeprefix("verification: ")
    return text if len(text) <= n else text[: n - 1] + "…"
