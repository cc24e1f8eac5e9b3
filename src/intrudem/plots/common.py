"""Shared by the figure modules: figures without pyplot and saving as PNG (and SVG
within `vector_figures`).

Figures are `matplotlib.figure.Figure` objects made directly, never through pyplot: no
backend is chosen and no global state touched, so the same code draws headless (the
report) and in a notebook (`result.plot()` inline, on the notebook's backend)."""
from __future__ import annotations

from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

# whether `save` writes an SVG beside each PNG: off by default, as drawing a figure a second
# time as SVG costs a quarter of a report's time and the pages embed the PNG
VECTOR = ContextVar("intrudem_vector_figures", default=False)


@contextmanager
def vector_figures(on: bool = True):
    """Within it, `save` also writes each figure as SVG (for print), e.g.
    `with vector_figures(): Report().make(run, "out")`."""
    token = VECTOR.set(on)
    try:
        yield
    finally:
        VECTOR.reset(token)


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


def panel_grid(rows: int, cols: int, width: float, height: float, title_room: float = 0.5):
    """(Figure, axes (rows * cols,)) of equal panels `width` x `height` [in] on a fixed
    grid, with room for a title of `title_room` [in] at the top. No layout engine: a
    constrained layout of dozens of panels costs most of the figure's drawing time and
    gains nothing on equal panels (`save` then keeps the page as laid out)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * cols, height * rows + title_room))
    top = 1.0 - title_room / (height * rows + title_room)
    axs = fig.subplots(rows, cols, squeeze=False, gridspec_kw=dict(
        left=0.45 / (width * cols), right=1.0 - 0.1 / (width * cols), top=top - 0.25 / (
            height * rows), bottom=0.7 / (height * rows), hspace=0.75, wspace=0.45))
    return fig, axs.ravel()


def save(fig, path, dpi: int = 150) -> list[Path]:
    """The figure as PNG (at dpi), and as SVG beside it within `vector_figures` (path
    without suffix or with one); returns the paths written. The figure is not registered
    with pyplot: it is freed with its last reference."""
    path = Path(path).with_suffix("")
    out = [path.with_suffix(".png"), path.with_suffix(".svg")]
    if not VECTOR.get():
        out.pop()
    if fig.get_layout_engine() is None:  # a fixed grid (panel_grid): kept as laid out
        for p in out:
            fig.savefig(p, dpi=dpi)
        return out
    # "tight": equal-aspect maps leave no empty band around them. The layout and the
    # tight box are found once, for the PNG; the SVG reuses both (laying out again
    # would give the same page and costs as much as drawing it)
    fig.savefig(out[0], dpi=dpi, bbox_inches="tight", pad_inches=0.04)
    if len(out) > 1:
        box = fig.get_tightbbox().padded(0.04)
        fig.set_layout_engine("none")
        fig.savefig(out[1], bbox_inches=box)
    return out
