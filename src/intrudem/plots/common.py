"""Shared by the figure modules: figures without pyplot and saving as PNG and SVG.

Figures are `matplotlib.figure.Figure` objects made directly, never through pyplot: no
backend is chosen and no global state touched, so the same code draws headless (the
report) and in a notebook (`result.plot()` inline, on the notebook's backend)."""
from __future__ import annotations

from pathlib import Path


def figure(compressed: bool = False, **kw):
    """A new Figure with constrained layout (tight, no empty margins); compressed: the
    constrained layout that also closes the gaps between equal-aspect maps and their
    shared colour bar; kw: figsize..."""
    from matplotlib.figure import Figure

    return Figure(layout="compressed" if compressed else "constrained", **kw)


def axes(ax=None, **kw):
    """`ax`, or the axes of a new figure(**kw) when it is None (plot(ax=None) of the
    result classes)."""
    return ax if ax is not None else figure(**kw).add_subplot()


def save(fig, path, dpi: int = 150) -> list[Path]:
    """PNG (at dpi) and SVG of a figure beside each other (path without suffix or with
    one); returns both paths. The figure is not registered with pyplot: it is freed with
    its last reference."""
    path = Path(path).with_suffix("")
    out = [path.with_suffix(".png"), path.with_suffix(".svg")]
    # "tight": equal-aspect maps leave no empty band around them
    for p, kw in ((out[0], {"dpi": dpi}), (out[1], {})):
        fig.savefig(p, bbox_inches="tight", pad_inches=0.04, **kw)
    return out
