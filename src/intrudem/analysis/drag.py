"""Drag force against intruder height: the initial peak, loading/rupture events, the top
layer where they vanish (MODEL.md 9).

    res = DragEvents(prominence=10.0, min_separation=1e-3).compute(H, F, d_mean=3e-3,
                                                                   surface=0.143)
    res.events["height"], res.summary["event_spacing"]
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError, check_positive
from .result import Result, clean


def smooth(height: np.ndarray, force: np.ndarray, width: float) -> np.ndarray:
    """Moving average of force over a window `width` [m] of height (samples evenly spaced
    in H, as at constant velocity); width 0 returns a copy."""
    if width <= 0 or len(height) < 3:
        return np.array(force, dtype=float)
    step = float(np.median(np.abs(np.diff(height)))) or width
    n = max(int(round(width / step)), 1)
    if n < 2:
        return np.array(force, dtype=float)
    kernel = np.ones(n) / n
    padded = np.pad(np.asarray(force, dtype=float), (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def linear_fit(x: np.ndarray, y: np.ndarray) -> dict | None:
    """Least-squares y = slope x + intercept with the standard errors; None with fewer
    than three points."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 3 or np.ptp(x) == 0:
        return None
    (slope, intercept), cov = np.polyfit(x, y, 1, cov=True)
    return {"slope": float(slope), "intercept": float(intercept),
            "slope_error": float(math.sqrt(max(cov[0, 0], 0.0))),
            "intercept_error": float(math.sqrt(max(cov[1, 1], 0.0))), "points": len(x)}


@dataclasses.dataclass
class DragResult(Result):
    """events: arrays per event (index, height [m], peak_force [N/m], drop [N/m],
    rise [N/m], minimum_height [m]); smoothed: the smoothed force (K,) [N/m]; summary:
    the numbers, their units in DragResult.UNITS (docs/analysis.md); height (K,) [m] and
    force (K,) [N/m]: the signal analysed."""

    events: dict
    smoothed: np.ndarray
    summary: dict
    height: np.ndarray | None = None
    force: np.ndarray | None = None

    UNITS = {
        "initial_peak_force": "N/m", "initial_peak_height": "m", "events": "count",
        "event_spacing": "m", "event_spacing_std": "m", "event_spacing_d": "1",
        "event_frequency": "Hz", "mean_drop": "N/m", "drop_std": "N/m", "max_drop": "N/m",
        "mean_force": "N/m", "force_std": "N/m", "prominence": "N/m",
        "free_surface_height": "m", "last_event_height": "m", "top_layer_depth": "m",
        **{f"amplitude_fit.{k}": u for k, u in (
            ("slope", "N/m per m"), ("slope_error", "N/m per m"), ("intercept", "N/m"),
            ("intercept_error", "N/m"), ("points", "count"))},
        **{f"top_layer_fit.{k}": u for k, u in (
            ("slope", "N/m per m of depth"), ("slope_error", "N/m per m of depth"),
            ("intercept", "N/m"), ("intercept_error", "N/m"), ("points", "count"))}}

    def to_dict(self) -> dict:
        """summary.json's drag group: the summary and the heights, peak forces and drops
        of the events."""
        return clean({**self.summary, "event_heights [m]": self.events["height"],
                      "event_peak_forces [N/m]": self.events["peak_force"],
                      "event_drops [N/m]": self.events["drop"]})

    def plot(self, ax=None):
        """F against H [mm]: recorded, smoothed, the events, the top layer and the free
        surface; inset: the event drops against H and their linear fit. Returns the axes
        (a new Figure's when ax is None)."""
        from ..plots.report import drag_force_axes

        return drag_force_axes(ax, self)


AUTO_PROMINENCE = 0.15  # default prominence, as a fraction of the mean drag force


class DragEvents:
    """Loading/rupture events of the drag force F(H) and the figures of the signal.

    An event is a peak of the smoothed force whose prominence (scipy.signal.find_peaks:
    the drop to the higher of the two minima around it) is at least `prominence` [N/m]
    (default: AUTO_PROMINENCE times the mean force, so that beds of other stiffness or
    size need no tuning; 0.15 x 61 N/m = 9 N/m on the `fast` run),
    at least `min_separation` [m] of height from the next; its drop is the peak minus
    the lowest force before the next event (for the last one, within the median event
    spacing), its rise the peak minus the lowest force since the previous one. smoothing [m]: moving-average width in H; initial_window [m]:
    how far above the start the initial peak is sought; fit_range (H0, H1) [m]: where
    the event amplitude is fitted against H (default: from the first to the last event
    after the initial peak)."""

    def __init__(self, prominence: float | None = None, min_separation: float = 1e-3,
                 smoothing: float = 0.2e-3, initial_window: float = 5e-3,
                 fit_range: tuple[float, float] | None = None):
        checks = [("min_separation", min_separation), ("initial_window", initial_window)]
        if prominence is not None:
            checks.append(("prominence", prominence))
        for name, value in checks:
            check_positive(f"drag events: {name}", value, "N/m" if name == "prominence" else "m")
        if not (math.isfinite(smoothing) and smoothing >= 0):
            raise IntrudemError(f"drag events: smoothing must be >= 0, got {smoothing}")
        self.prominence = None if prominence is None else float(prominence)
        self.min_separation = float(min_separation)
        self.smoothing, self.initial_window = float(smoothing), float(initial_window)
        self.fit_range = fit_range

    def parameters(self) -> dict:
        return {"prominence [N/m]": (self.prominence if self.prominence is not None else
                                     f"{AUTO_PROMINENCE} x mean force"),
                "min_separation [m]": self.min_separation, "smoothing [m]": self.smoothing,
                "initial_window [m]": self.initial_window,
                "fit_range [m]": list(self.fit_range) if self.fit_range else None}

    def compute(self, height, force, *, d_mean: float, velocity: float | None = None,
                surface: float | None = None) -> DragResult:
        """height (K,) [m] rising, force (K,) [N/m]; d_mean [m] for spacings in
        diameters; velocity [m/s] of the intruder, for the event frequency (NaN without
        it); surface [m]: the bed's free surface, for the top layer."""
        from scipy.signal import find_peaks

        h = np.asarray(height, dtype=float)
        f = np.asarray(force, dtype=float)
        if h.shape != f.shape or h.ndim != 1 or len(h) < 5:
            raise IntrudemError("drag events: height and force must be (K,) with K >= 5")
        fs = smooth(h, f, self.smoothing)
        prominence = self.prominence if self.prominence is not None else \
            AUTO_PROMINENCE * max(float(np.mean(np.abs(f))), 1e-12)
        step = float(np.median(np.abs(np.diff(h)))) or self.min_separation
        distance = max(int(round(self.min_separation / step)), 1)
        peaks, _ = find_peaks(fs, prominence=prominence, distance=distance)

        # the initial peak: the largest force close to the start, not an event
        near = h <= h[0] + self.initial_window
        k0 = int(np.argmax(np.where(near, fs, -np.inf)))
        peaks = peaks[peaks > k0]
        drops, rises, minima = [], [], []
        # the last event's drop is sought over one typical spacing, not down to the end,
        # where the force fades to zero near the surface
        gaps = np.diff(peaks)
        reach = int(np.median(gaps)) if len(gaps) else 3 * distance
        for n, k in enumerate(peaks):
            stop = peaks[n + 1] if n + 1 < len(peaks) else min(k + reach + 1, len(fs))
            lo = k + int(np.argmin(fs[k:stop]))
            start = peaks[n - 1] if n else k0
            drops.append(fs[k] - fs[lo])
            rises.append(fs[k] - float(np.min(fs[start:k + 1])))
            minima.append(h[lo])
        events = {"index": peaks, "height": h[peaks], "peak_force": fs[peaks],
                  "drop": np.array(drops), "rise": np.array(rises),
                  "minimum_height": np.array(minima)}

        spacing = np.diff(h[peaks])
        mean_spacing = float(spacing.mean()) if len(spacing) else math.nan
        amp_fit = None
        if len(peaks) >= 3:
            lo_h, hi_h = self.fit_range or (h[peaks[0]], h[peaks[-1]])
            sel = (h[peaks] >= lo_h) & (h[peaks] <= hi_h)
            amp_fit = linear_fit(h[peaks][sel], np.array(drops)[sel])
        summary = {
            "initial_peak_force": float(fs[k0]), "initial_peak_height": float(h[k0]),
            "events": int(len(peaks)),
            "event_spacing": mean_spacing,
            "event_spacing_std": float(spacing.std()) if len(spacing) else math.nan,
            "event_spacing_d": mean_spacing / d_mean,
            "event_frequency": (abs(velocity) / mean_spacing
                                if velocity and len(spacing) else math.nan),
            "mean_drop": float(np.mean(drops)) if drops else math.nan,
            "drop_std": float(np.std(drops)) if drops else math.nan,
            "max_drop": float(np.max(drops)) if drops else math.nan,
            "amplitude_fit": amp_fit,
            "mean_force": float(f.mean()),
            "force_std": float(f.std()),
            "prominence": prominence,
        }
        if surface is not None:
            summary.update(self._top_layer(h, fs, peaks, float(surface)))
        return DragResult(events, fs, summary, h, f)

    @staticmethod
    def _top_layer(h, fs, peaks, surface) -> dict:
        """Above the last event the force relaxes without events: its depth below the
        surface, and F against depth there (F = slope * depth + intercept)."""
        last = h[peaks[-1]] if len(peaks) else h[0]
        sel = (h > last) & (h <= surface)
        fit = linear_fit(surface - h[sel], fs[sel])
        return {"free_surface_height": surface,
                "last_event_height": float(last),
                "top_layer_depth": float(surface - last),
                "top_layer_fit": fit}
