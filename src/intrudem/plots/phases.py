"""The figures of the analyses by loading/rupture phase against H: the cone
(ConePhaseResult), the zones (ZonePhaseResult) and friction mobilisation
(FrictionHeightResult). Lengths in mm; no pyplot."""
from __future__ import annotations

import numpy as np

from .common import axes
from ..units import MM

PHASE_STYLE = {"loading": dict(color="#1f4e79", ls="-", marker="o"),
               "rupture": dict(color="#c0392b", ls="--", marker="s"),
               "quiet": dict(color="0.45", ls=":", marker="^")}


def cone_phase_axes(ax, result):
    """result: a ConePhaseResult. Per phase, each bin's median beta against H with its
    quartiles as error bars (bins without a fit left out), and the loading frames'
    median over the pull-off as a line. Returns the axes."""
    ax = axes(ax, figsize=(7, 4))
    h = result.bin_heights * MM
    shift = 0.08 * (np.ptp(result.bin_edges) * MM / max(len(h), 1))  # phases side by side
    for p, phase in enumerate(result.phases):
        med = result.bin_beta_deg[p]
        ok = np.isfinite(med)
        if not ok.any():
            continue
        style = PHASE_STYLE.get(phase, {})
        err = np.array([med - result.bin_beta_q1_deg[p], result.bin_beta_q3_deg[p] - med])
        ax.errorbar(h[ok] + (p - 1) * shift, med[ok], yerr=err[:, ok], capsize=3, ms=4,
                    lw=0.9, color=style.get("color"), ls=style.get("ls", "-"),
                    marker=style.get("marker", "o"),
                    label=f"{phase} ({int(result.fitted[p])} frames)")
    if "loading" in result.phases:
        p = result.phases.index("loading")
        if np.isfinite(result.beta_deg[p]):
            ax.axhspan(result.beta_q1_deg[p], result.beta_q3_deg[p], color="#f2c14e",
                       alpha=0.25)
            ax.axhline(result.beta_deg[p], color="k", lw=0.8,
                       label=f"loading: beta = {result.beta_deg[p]:.1f} deg (median), "
                             f"IQR {result.beta_iqr_deg[p]:.1f}")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("cone opening angle beta [deg]")
    ax.set_title("per-frame fits, sides from the tips: median and quartiles", fontsize=9)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # a run without fitted frames has none
        ax.legend(fontsize=8)
    return ax


def zone_phase_axes(ax, result):
    """result: a ZonePhaseResult. The zones' shares of the bed's area against H: one
    colour per zone, one line style per phase. Returns the axes."""
    ax = axes(ax, figsize=(7, 4))
    h = result.bin_heights * MM
    low, high = result.thresholds
    zones = {"slow": f"v* < {low:g}", "intermediate": f"{low:g}-{high:g}",
             "fast": f"v* > {high:g}"}
    colours = {"slow": "#1f4e79", "intermediate": "#f2a541", "fast": "#c0392b"}
    for p, phase in enumerate(result.phases):
        for zone, label in zones.items():
            y = result.values[f"{zone}_fraction"][p]
            if np.isfinite(y).any():
                ax.plot(h, y, color=colours[zone], ls=PHASE_STYLE.get(phase, {}).get("ls", "-"),
                        marker=".", ms=4, lw=1.0, label=f"{label}, {phase}")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel(f"share of the bed's area ({result.statistic} over frames)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return ax


def friction_height_axes(ax, result):
    """result: a FrictionHeightResult. Mean |mu*| in the bulk and at the walls and the
    sliding fraction against H, per bin; vertical lines at the H above which the cone
    reaches the free surface before the walls and at the top layer. Returns the axes."""
    ax = axes(ax, figsize=(7, 4))
    h = result.bin_heights * MM
    for key, label, style in (("mean_abs_mu_star_bulk", "mean |mu*|, bulk", "o-"),
                              ("mean_abs_mu_star_walls", "mean |mu*|, walls", "s-"),
                              ("sliding_fraction", "sliding fraction", "^--")):
        ax.plot(h, getattr(result, key), style, ms=4, lw=1.0, label=label)
    if np.isfinite(result.cone_surface_height):
        ax.axvline(result.cone_surface_height * MM, color="#8e44ad", lw=1.2,
                   label=f"above: cone meets the surface before the walls (H$_\\beta$ = "
                         f"{result.H_beta * MM:.0f} mm)")
    if np.isfinite(result.top_layer):
        ax.axvline(result.top_layer * MM, color="k", lw=1.0, ls=":",
                   label="top layer (no events above)")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("|mu*|, sliding fraction")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax
