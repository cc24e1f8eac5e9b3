"""PIV against coarse graining: the two speed maps side by side and their difference."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..units import MM
from .common import figure, save


def plot_comparison(common, metrics: dict, path: str | Path) -> list[Path]:
    """Time-mean speed of PIV and of coarse graining [mm/s] on the common grid, with the
    v* zone boundaries, and v*_PIV - v*_CG; saved as PNG and SVG beside each other
    (path without suffix or with .png). Returns the paths."""
    mean = common.mean("time")
    x, y = common.x.values * MM, common.y.values * MM
    speeds = [mean.speed_piv.values * MM, mean.speed_cg.values * MM]
    top = np.nanpercentile(np.concatenate([s.ravel() for s in speeds]), 99) or 1.0
    ref = float(common.attrs["intruder_speed"])
    levels = [t * ref * MM for t in common.attrs["thresholds"]]
    diff = mean.difference.values
    span = float(np.nanpercentile(np.abs(diff), 99)) or 1.0

    aspect = (y[-1] - y[0]) / max(x[-1] - x[0], 1e-12)
    fig = figure(figsize=(13, 1.2 + 3.6 * min(max(aspect, 0.4), 2.0)))
    axes = fig.subplots(1, 3, sharey=True)
    for ax, s, title in zip(axes[:2], speeds, ("PIV", "coarse graining")):
        im = ax.pcolormesh(x, y, s, cmap="viridis", vmin=0, vmax=top, shading="nearest")
        ax.contour(x, y, s, levels=levels, colors="white", linewidths=0.8,
                   linestyles=["--", "-"])
        ax.set_title(f"{title}: speed |v|, mean of {common.sizes['time']}")
    fig.colorbar(im, ax=axes[:2], label="speed [mm/s]  (contours: v* = "
                 + ", ".join(f"{t:g}" for t in common.attrs["thresholds"]) + ")",
                 shrink=0.9)
    im = axes[2].pcolormesh(x, y, diff, cmap="RdBu_r", vmin=-span, vmax=span,
                            shading="nearest")
    fig.colorbar(im, ax=axes[2], label="v*$_{PIV}$ - v*$_{CG}$ (zones slow / "
                 "intermediate / fast)", shrink=0.9)
    m = metrics["time_mean"]  # the maps are time means: so are these numbers
    iou = m["zone_iou"]
    axes[2].set_title(f"difference: RMS {m['rms_v_star_difference']:.3f}, "
                      f"r = {m['correlation'] or float('nan'):.2f}\nIoU "
                      + " / ".join("-" if iou[z] is None else f"{iou[z]:.2f}"
                                   for z in ("slow", "intermediate", "fast")))
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_facecolor("0.85")  # masked or empty cells
    axes[0].set_ylabel("y [mm]")
    return save(fig, path)
