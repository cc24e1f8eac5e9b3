"""The figure of a VortexResult (analysis/vortices.py): a vorticity map of one frame with
the detected vortices outlined. Lengths in mm; no pyplot."""
from __future__ import annotations

import numpy as np

from .common import axes
from ..units import MM



def vortex_map_axes(ax, result, frame: int):
    """result: a VortexResult; frame: the index of the frame drawn. omega_z [1/s]
    (red counter-clockwise, blue clockwise, white where there is no bed), the regions
    where lambda_ci exceeds the threshold outlined in black, the tips (x) with their
    search circles, and per tip its vortex's centroid and circulation, cropped to the
    nodes with bed. Returns the axes."""
    from matplotlib.patches import Circle

    ax = axes(ax, figsize=(7, 5))
    omega, regions = result.vorticity[frame], result.regions[frame]
    rows, cols = np.isfinite(omega).any(axis=1), np.isfinite(omega).any(axis=0)
    if rows.any():  # crop to where there is bed
        omega, regions = (a[np.ix_(rows, cols)] for a in (omega, regions))
    else:
        rows, cols = slice(None), slice(None)
    x, y = result.x[cols] * MM, result.y[rows] * MM
    finite = omega[np.isfinite(omega)]
    vmax = float(np.max(np.abs(finite))) if finite.size else 1.0
    im = ax.pcolormesh(x, y, np.ma.masked_invalid(omega), cmap="RdBu_r", shading="nearest",
                       vmin=-vmax, vmax=vmax or 1.0, rasterized=True)
    if regions.any():
        ax.contour(x, y, (regions > 0).astype(float), [0.5], colors="k", linewidths=0.9)
    ax.plot(result.tip_x * MM, result.tip_y * MM, "-", color="0.2", lw=2)  # the intruder
    for t, name in enumerate(result.tips):
        tx, ty = result.tip_x[t] * MM, result.tip_y[t] * MM
        ax.plot(tx, ty, "kx", ms=6)
        ax.add_patch(Circle((tx, ty), result.search_radius * MM, fill=False, ls="--",
                            lw=0.8, color="0.3"))
        if result.present[frame, t]:
            ax.plot(result.centroid_x[frame, t] * MM, result.centroid_y[frame, t] * MM,
                    "o", ms=4, color="#f2c14e", mec="k",
                    label=f"{name}: $\\Gamma$ = {result.circulation[frame, t]:.3g} m$^2$/s")
    ax.set_aspect("equal")
    ax.set_xlabel("x - x$_{intruder}$ [mm]")
    ax.set_ylabel("y - y$_{intruder}$ [mm]")
    time = result.time[frame]
    ax.set_title(f"vorticity, frame {frame}" + (f" (t = {time:.3g} s)"
                                                 if np.isfinite(time) else ""))
    if result.present[frame].any():
        ax.legend(fontsize=8, loc="upper right")
    ax.figure.colorbar(im, ax=ax, label="$\\omega_z$ [1/s]")
    return ax
