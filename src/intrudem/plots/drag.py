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


def spectrum_axes(ax, wavenumber, psd, peak_wavelength=None):
    """The premultiplied spectrum k S(k) [1] of the relative force fluctuation against the
    wavelength 1/k [mm] (log axis), the peak marked. wavenumber (M,) [1/m], psd (M,) [m].
    Returns the axes."""
    ax = axes(ax, figsize=(6, 3.8))
    k, s = np.asarray(wavenumber, dtype=float), np.asarray(psd, dtype=float)
    on = k > 0
    ax.semilogx(MM / k[on], k[on] * s[on], color="#1f4e79", lw=1.0)
    if peak_wavelength is not None and np.isfinite(peak_wavelength):
        ax.axvline(peak_wavelength * MM, color="#c0392b", ls="--", lw=0.8,
                   label=f"peak: {peak_wavelength * MM:.3g} mm")
        ax.legend(fontsize=8, frameon=False)
    ax.set_xlabel("wavelength of travel [mm]")
    ax.set_ylabel("k S(k) of F / <F> - 1")
    ax.grid(alpha=0.3)
    return ax


def amplitude_axes(ax, height, amplitude, fit=None, zero_height=None, surface=None):
    """The fluctuations' amplitude [N/m] against H [mm]: height, amplitude (B,) [m],
    [N/m]; fit {"slope" [N/m per m], "intercept" [N/m]} drawn up to zero_height [m];
    surface [m] marked. Returns the axes."""
    ax = axes(ax, figsize=(6, 3.8))
    h = np.asarray(height, dtype=float)
    ax.plot(h * MM, amplitude, "o", ms=3, color="#1f4e79", label="std of F - <F>")
    if fit:
        end = zero_height if zero_height is not None and np.isfinite(zero_height) else h[-1]
        hh = np.array([h[-1] - (h[-1] - h[0]) / 2, end])
        ax.plot(hh * MM, fit["slope"] * hh + fit["intercept"], color="k", lw=0.9,
                label="fit over the upper bed")
    if zero_height is not None and np.isfinite(zero_height):
        ax.axvline(zero_height * MM, color="#c0392b", ls="--", lw=0.8,
                   label=f"zero at H = {zero_height * MM:.3g} mm")
    if surface is not None:
        ax.axvline(surface * MM, color="0.3", ls=":", lw=0.8, label="free surface")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("amplitude of the fluctuations [N/m]")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    return ax
