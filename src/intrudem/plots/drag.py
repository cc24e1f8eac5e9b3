"""The drag force against the intruder's height, F(H): one figure for the run's closing
plot (`intrudem run`) and the report's (DragResult.plot), from arrays."""
from __future__ import annotations

import numpy as np

from ..units import MM
from .common import axes


def drag_force_axes(ax, height, force, *, smoothed=None, events=None, last_event=None,
                    surface=None, fit=None, title: str = ""):
    """F [N/m] against H [mm]. height, force (n,) [m], [N/m]; smoothed (n,) [N/m] drawn
    over the recorded force when given and different; events: {"height", "peak_force",
    "drop"} (E,) arrays [m], [N/m] marked, with their drop against H in an inset and
    its linear fit {"slope" [N/m per m], "intercept" [N/m]}; last_event, surface [m]:
    the top layer without events and the free surface. Returns the axes (a new
    Figure's when ax is None)."""
    ax = axes(ax, figsize=(8, 4.5))
    h = np.asarray(height) * MM
    if smoothed is None or np.array_equal(smoothed, force):
        ax.plot(h, force, color="#1f4e79", lw=0.6 if events is not None else 1.2,
                label="recorded")
    else:
        ax.plot(h, force, color="0.7", lw=0.6, label="recorded")
        ax.plot(h, smoothed, color="#1f4e79", lw=1.0, label="smoothed")
    if events is not None:
        ax.plot(events["height"] * MM, events["peak_force"], "v", color="#c0392b", ms=4,
                label=f"{len(events['height'])} loading/rupture events")
    if last_event is not None and surface is not None:
        ax.axvspan(last_event * MM, surface * MM, color="#f2c14e", alpha=0.25,
                   label="top layer: no events")
    if surface is not None:
        ax.axvline(surface * MM, color="0.3", ls="--", lw=0.8, label="free surface")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("drag force F [N/m]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    if events is not None and len(events["height"]) >= 2:
        _drop_inset(ax, events, fit)
    return ax


def _drop_inset(ax, events, fit):
    """The events' drop [N/m] against H [mm] and its linear fit, inside ax."""
    inset = ax.inset_axes([0.42, 0.52, 0.28, 0.4])
    inset.plot(events["height"] * MM, events["drop"], "o", ms=2.5, color="#c0392b")
    if fit:
        hh = np.array([events["height"].min(), events["height"].max()])
        inset.plot(hh * MM, fit["slope"] * hh + fit["intercept"], color="k", lw=0.8)
    inset.set_xlabel("H [mm]", fontsize=7)
    inset.set_ylabel("drop [N/m]", fontsize=7)
    inset.tick_params(labelsize=6)
