"""Writing study outputs so that a reader never sees half a file."""
from __future__ import annotations

from pathlib import Path

from optimize.result_file import write_bytes_atomic


def write_text_atomic(path: Path, text: str):
    """Write ``text`` as UTF-8 to ``path`` atomically (:func:`optimize.result_file.write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def save_figure_atomic(fig, stem: Path, formats=("png", "svg"), dpi=130):
    """Save ``fig`` as stem.png and stem.svg, each atomically; SVG without a timestamp so that
    identical inputs give identical files."""
    import io

    import matplotlib

    matplotlib.rcParams["svg.hashsalt"] = "hyde"  # fixed SVG element ids
    stem = Path(stem)
    for fmt in formats:
        buf = io.BytesIO()
        metadata = {"Date": None} if fmt == "svg" else {"Software": None}
        fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight", metadata=metadata)
        write_bytes_atomic(stem.with_suffix(f".{fmt}"), buf.getvalue())


def number(value) -> float:
    """A stored row's value as a float: the runner stores NaN as None and infinities as strings."""
    if value is None:
        return float("nan")
    if isinstance(value, str):
        return float(value) if value in ("inf", "-inf") else float("nan")
    return float(value)
