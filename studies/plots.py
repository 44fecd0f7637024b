"""Figures a reviewer reads without the code."""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from optimize.result_file import write_bytes_atomic  # noqa: E402
from design.systems.smsp_simulate import Trace  # noqa: E402
from studies.axes import engineering_axis  # noqa: E402


def tracking_figure(designs: dict[str, Trace], heave_tol_m: float, pitch_tol_rad: float, path: Path, title: str = ""):
    """Heave error, pitch error and supply pressure of one or more verified designs."""
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    first = next(iter(designs.values()))
    axes[0].plot(first.t_s, first.heave_ref_m, color="0.3", lw=1.0, label="heave reference")
    for name, tr in list(designs.items())[1:]:  # designs shown on different records: each reference
        if tr.t_s.shape != first.t_s.shape or not np.allclose(tr.heave_ref_m, first.heave_ref_m):
            axes[0].plot(tr.t_s, tr.heave_ref_m, lw=0.8, label=f"reference of {name}")
    axes[0].legend(loc="upper right", fontsize=8)
    for name, tr in designs.items():
        axes[1].plot(tr.t_s, tr.heave_error_m * 1e3, lw=0.8, label=name)
        axes[2].plot(tr.t_s, np.degrees(tr.pitch_error_rad), lw=0.8, label=name)
        axes[3].plot(tr.t_s, tr.supply_pressure_pa / 1e6, lw=0.8, label=name)
    for ax, tol in ((axes[1], heave_tol_m * 1e3), (axes[2], np.degrees(pitch_tol_rad))):
        ax.axhline(tol, color="r", ls="--", lw=0.8)
        ax.axhline(-tol, color="r", ls="--", lw=0.8, label="tolerance")
    for ax in axes[1:]:
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=8)
    # keep the error axes readable when a failing design is far off scale
    axes[1].set_ylim(-4 * heave_tol_m * 1e3, 4 * heave_tol_m * 1e3)
    axes[2].set_ylim(-4 * np.degrees(pitch_tol_rad), 4 * np.degrees(pitch_tol_rad))
    for ax, label in zip(axes, ("heave [m]", "heave error [mm]", "pitch error [deg]", "supply pressure [MPa]")):
        engineering_axis(ax, "y", label=label)  # plain numbers; an accumulator-held pressure is drawn flat
    engineering_axis(axes[3], "x", label="time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", dpi=110)
    plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())
    return path
