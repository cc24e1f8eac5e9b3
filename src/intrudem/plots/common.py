"""Shared by the figure modules: a headless pyplot and saving as PNG and SVG."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path, dpi: int = 150) -> list[Path]:
    """PNG (at dpi) and SVG of a figure beside each other (path without suffix or with
    one); closes the figure and returns both paths."""
    path = Path(path).with_suffix("")
    out = [path.with_suffix(".png"), path.with_suffix(".svg")]
    fig.savefig(out[0], dpi=dpi)
    fig.savefig(out[1])
    pyplot().close(fig)
    return out
