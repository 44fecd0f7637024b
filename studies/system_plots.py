"""The figures of any contract system: a record's closed loop, and a study's front."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from design.contract.system import Trace  # noqa: E402
from studies.axes import engineering_axis  # noqa: E402
from studies.reporting import save_figure_atomic  # noqa: E402


def record_figure(trace: Trace, stem: Path, title: str) -> Path:
    """One axis per panel of ``trace``, limits dashed red; writes stem.png and stem.svg."""
    fig, axes = plt.subplots(len(trace.panels), 1, figsize=(10, 2.4 * len(trace.panels)), sharex=True, squeeze=False)
    for ax, (label, lines, limits) in zip(axes[:, 0], trace.panels):
        for name, samples in lines:
            ax.plot(trace.t, samples, lw=0.9, label=name)
        for name, value in limits:
            ax.axhline(value, color="r", ls="--", lw=0.8, label=name)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=8)
        engineering_axis(ax, "y", label=label)
    engineering_axis(axes[-1, 0], "x", label="time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    save_figure_atomic(fig, stem)
    plt.close(fig)
    return Path(stem).with_suffix(".png")


def front_figure(rows: list[dict], x: str, x_label: str, y: str, y_label: str, stem: Path, title: str) -> Path:
    """The objective against the swept requirement: certified points filled, the others hollow."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    xs = np.array([r[x] for r in rows], dtype=float)
    ys = np.array([np.nan if r.get(y) is None else r[y] for r in rows], dtype=float)
    ok = np.array([bool(r.get("certified")) for r in rows])
    ax.plot(xs[ok], ys[ok], "o-", color="C0", label="certified")
    if (~ok).any():
        ax.plot(xs[~ok], ys[~ok], "o", mfc="none", color="C3", label="not certified")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    engineering_axis(ax, "x", label=x_label)
    engineering_axis(ax, "y", label=y_label, values=ys[np.isfinite(ys)])
    ax.set_title(title)
    fig.tight_layout()
    save_figure_atomic(fig, stem)
    plt.close(fig)
    return Path(stem).with_suffix(".png")
