"""Drag force against intruder height: the initial peak, loading/rupture events, the top
layer where they vanish, and the phase (loading, rupture, quiet) of any instant
(docs/model.md#analyses).

    res = DragEvents(fraction=0.2, window=3e-3).compute(H, F, d_mean=3e-3, surface=0.143)
    res.events["height"], res.summary["event_spacing"], res.sensitivity.plot()
    phases = label_phases(run.frame_time, res, axis=ts.time.values)
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError, check_positive, check_range
from .bins import PHASES
from .result import Result, clean
from ..plots.drag import drag_force_axes
from ..units import MM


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
class Sensitivity(Result):
    """The events against the detection's `fraction`: fraction (M,) [1], events (M,)
    [count], event_spacing (M,) [m] (mean, NaN below two events), mean_drop (M,) [N/m].
    The count never rises with the fraction (DragEvents: the candidates are fixed)."""

    fraction: np.ndarray
    events: np.ndarray
    event_spacing: np.ndarray
    mean_drop: np.ndarray

    UNITS = {"fraction": "1", "events": "count", "event_spacing": "m", "mean_drop": "N/m"}

    def table(self) -> list[dict]:
        """One row per fraction: fraction [1], events, spacing [mm], mean drop [N/m]."""
        return [{"fraction": float(a), "events": int(n), "spacing [mm]": float(s) * MM,
                 "mean drop [N/m]": float(d)} for a, n, s, d in
                zip(self.fraction, self.events, self.event_spacing, self.mean_drop)]

    def plot(self, ax=None):
        """Events and mean spacing [mm] (right axis) against the fraction; returns the
        axes (a new Figure's when ax is None)."""
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure(layout="constrained").add_subplot()
        ax.plot(self.fraction, self.events, "o-", color="#1f4e79", label="events")
        ax.set_xlabel("fraction of the local mean force")
        ax.set_ylabel("events", color="#1f4e79")
        right = ax.twinx()
        right.plot(self.fraction, self.event_spacing * MM, "s--", color="#b03a2e")
        right.set_ylabel("mean spacing [mm]", color="#b03a2e")
        return ax


@dataclasses.dataclass
class DragResult(Result):
    """events: arrays per event (index: the peak's sample, height [m], peak_force [N/m],
    drop [N/m], rise [N/m], minimum_height [m] (the end of the drop), start_index and
    start_height [m] (the minimum where its loading began), minimum_index, local_mean
    [N/m], relative_drop [1] (drop / local mean), drop_length [m] (peak to minimum));
    smoothed: the force the events were found on (K,) [N/m] (the recorded force unless
    DragEvents.smoothing > 0); summary: the numbers, their units in DragResult.UNITS
    (docs/analysis.md); height (K,) [m] and force (K,) [N/m]: the signal analysed;
    local_mean (K,) [N/m]: the running mean the drops are compared with; sensitivity:
    the events against the fraction (Sensitivity)."""

    events: dict
    smoothed: np.ndarray
    summary: dict
    height: np.ndarray | None = None
    force: np.ndarray | None = None
    local_mean: np.ndarray | None = None
    sensitivity: Sensitivity | None = None

    UNITS = {
        "initial_peak_force": "N/m", "initial_peak_height": "m", "events": "count",
        "event_spacing": "m", "event_spacing_std": "m", "event_spacing_d": "1",
        "event_frequency": "Hz", "mean_drop": "N/m", "drop_std": "N/m", "max_drop": "N/m",
        "mean_relative_drop": "1", "mean_drop_length": "m", "mean_rise": "N/m",
        "mean_force": "N/m", "force_std": "N/m", "floor": "N/m",
        "fraction": "1", "window": "m", "max_drop_length": "m",
        "free_surface_height": "m", "last_event_height": "m", "top_layer_depth": "m",
        **{f"amplitude_fit.{k}": u for k, u in (
            ("slope", "N/m per m"), ("slope_error", "N/m per m"), ("intercept", "N/m"),
            ("intercept_error", "N/m"), ("points", "count"))},
        **{f"top_layer_fit.{k}": u for k, u in (
            ("slope", "N/m per m of depth"), ("slope_error", "N/m per m of depth"),
            ("intercept", "N/m"), ("intercept_error", "N/m"), ("points", "count"))}}

    def to_dict(self) -> dict:
        """summary.json's drag group: the summary, the heights, peak forces, drops and
        spacings of the events, and the fraction sensitivity."""
        out = {**self.summary, "event_heights [m]": self.events["height"],
               "event_peak_forces [N/m]": self.events["peak_force"],
               "event_drops [N/m]": self.events["drop"],
               "event_spacings [m]": np.diff(self.events["height"])}
        if self.sensitivity is not None:
            s = self.sensitivity
            out["sensitivity"] = {"fraction [1]": s.fraction, "events [count]": s.events,
                                  "event_spacing [m]": s.event_spacing,
                                  "mean_drop [N/m]": s.mean_drop}
        return clean(out)

    @property
    def spacings(self) -> np.ndarray:
        """Differences of successive event heights (E-1,) [m]."""
        return np.diff(self.events["height"])

    def plot(self, ax=None):
        """F against H [mm]: recorded, smoothed, the events, the top layer and the free
        surface; inset: the event drops against H and their linear fit. Returns the axes
        (a new Figure's when ax is None)."""
        summary = self.summary
        return drag_force_axes(ax, self.height, self.force, smoothed=self.smoothed,
                               events=self.events,
                               last_event=summary.get("last_event_height"),
                               surface=summary.get("free_surface_height"),
                               fit=summary.get("amplitude_fit"))

    def plot_sensitivity(self, ax=None):
        """Events and mean spacing against the fraction (Sensitivity.plot)."""
        if self.sensitivity is None:
            raise IntrudemError("drag events: no sensitivity computed (sensitivity=None)")
        return self.sensitivity.plot(ax)


AUTO_FLOOR = 0.05  # default floor of a drop, as a fraction of the mean |drag force|
SENSITIVITY_FRACTIONS = tuple(np.round(np.arange(0.05, 0.501, 0.05), 2))


def force_series(height, force, who: str, rising: bool = False):
    """height, force as float arrays (K,) [m], [N/m], checked: the same shape, K >= 5,
    finite, and with `rising` H increasing from sample to sample; IntrudemError
    naming `who` otherwise."""
    h = np.asarray(height, dtype=float)
    f = np.asarray(force, dtype=float)
    if h.shape != f.shape or h.ndim != 1 or len(h) < 5:
        raise IntrudemError(f"{who}: height and force must be (K,) with K >= 5")
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(f))):
        raise IntrudemError(f"{who}: height and force must be finite")
    if rising and np.any(np.diff(h) <= 0):
        raise IntrudemError(f"{who}: height must rise from sample to sample")
    return h, f


class DragEvents:
    """Loading/rupture events of the drag force F(H) and the figures of the signal
    (the one definition of an event: the report, benchmarks and tests call it).

    A rupture is a fast fall of the recorded force: it falls within `max_drop_length`
    [m] of travel by more than `fraction` [1] of its local mean (a running mean over
    `window` [m] of H, since F falls tenfold from the bottom to the top) and by more
    than `floor` [N/m] (default AUTO_FLOOR x the mean |F|: 3.2 N/m on `fast`, about the
    force itself near the surface, so that the top layer's wiggles are no events).
    Of the samples where such a fall starts, the one that falls most within
    max_drop_length on either side starts a rupture (so two never share a drop); its
    peak is the highest force up to max_drop_length before that start (noise on a slow
    rise), its end (the minimum) the lowest force from the peak to max_drop_length
    after the start: a drop lasts at most 2 max_drop_length, a slow decline is none.
    Of peaks closer than `min_separation` [m] (default 0: none merged) the one with the
    larger fall is kept. These candidates do not depend on the fraction, so the events
    at a larger fraction are a subset of those at a smaller (the sensitivity's count
    never rises). The loading is the rise before a peak: from the lowest force since
    the previous event's end (for the first, since the initial peak) to the peak.
    The initial peak, the bed's initial resistance, is the largest force within
    `initial_window` [m] of the start and no event; events are sought after it.
    smoothing [m]: moving average applied before detection (default 0: the recorded
    series, whose drops last 4-17 samples of 12 um on `fast` and `stiff`); fit_range
    (H0, H1) [m]: where the drops are fitted against H (default: first to last event);
    sensitivity: the fractions [1] of the Sensitivity result (None: none)."""

    def __init__(self, fraction: float = 0.2, window: float = 3e-3,
                 floor: float | None = None, max_drop_length: float = 0.2e-3,
                 min_separation: float = 0.0, smoothing: float = 0.0,
                 initial_window: float = 5e-3,
                 fit_range: tuple[float, float] | None = None,
                 sensitivity=SENSITIVITY_FRACTIONS):
        check_positive("drag events: fraction", fraction, "1 (of the local mean force)")
        if not fraction < 1:
            raise IntrudemError(f"drag events: fraction must be < 1 (a drop of a share "
                                f"of the local mean force), got {fraction}")
        # lengths along H, in a cell of decimetres: 1 m or more is a mistyped option
        for name, value in (("window", window), ("max_drop_length", max_drop_length),
                            ("initial_window", initial_window)):
            if check_positive(f"drag events: {name}", value, "m") >= 1.0:
                raise IntrudemError(f"drag events: {name} must be < 1 m (a length along "
                                    f"H), got {value}")
        if floor is not None:
            check_positive("drag events: floor", floor, "N/m")
        for name, value in (("smoothing", smoothing), ("min_separation", min_separation)):
            check_range(f"drag events: {name}", value, high=1.0, unit="m")
        if fit_range is not None and (len(fit_range) != 2 or not fit_range[0] < fit_range[1]):
            raise IntrudemError(f"drag events: fit_range must be (H0, H1) [m] with H0 < H1, "
                                f"got {fit_range}")
        fr = None if sensitivity is None else np.asarray(sensitivity, dtype=float)
        if fr is not None and (fr.ndim != 1 or not len(fr) or not np.all((fr > 0) & (fr < 1))):
            raise IntrudemError("drag events: sensitivity must be fractions in (0, 1), "
                                f"got {sensitivity}")
        self.fraction, self.window = float(fraction), float(window)
        self.floor = None if floor is None else float(floor)
        self.max_drop_length, self.min_separation = float(max_drop_length), float(min_separation)
        self.smoothing, self.initial_window = float(smoothing), float(initial_window)
        self.fit_range = fit_range
        self.sensitivity_fractions = None if fr is None else np.sort(fr)

    def parameters(self) -> dict:
        floor = self.floor if self.floor is not None else f"{AUTO_FLOOR} x mean |force|"
        return {"fraction [1]": self.fraction, "window [m]": self.window,
                "floor [N/m]": floor,
                "max_drop_length [m]": self.max_drop_length,
                "min_separation [m]": self.min_separation, "smoothing [m]": self.smoothing,
                "initial_window [m]": self.initial_window,
                "fit_range [m]": list(self.fit_range) if self.fit_range else None}

    def _candidates(self, h, fs):
        """Fraction-free: the peaks (samples, after the initial one), their ends, the
        drops [N/m], the local mean (K,) [N/m], the floor [N/m] and the initial peak."""
        from scipy.ndimage import maximum_filter1d, minimum_filter1d, uniform_filter1d

        K = len(fs)
        step = float(np.median(np.abs(np.diff(h))))
        if not step > 0:
            raise IntrudemError("drag events: the height does not advance")
        n_drop = max(int(round(self.max_drop_length / step)), 1)
        n_sep = int(round(self.min_separation / step))
        local = uniform_filter1d(fs, max(int(round(self.window / step)), 1), mode="nearest")
        floor = self.floor if self.floor is not None else \
            AUTO_FLOOR * max(float(np.mean(np.abs(fs))), 1e-12)
        # the lowest force within n_drop samples after each one
        ahead = minimum_filter1d(np.concatenate([fs[1:], np.full(n_drop, fs[-1])]), n_drop,
                                 origin=-(n_drop // 2), mode="nearest")[:K]
        fall = fs - ahead
        # where the fastest falls start: the largest fall within n_drop on either side
        is_fall = (fall == maximum_filter1d(fall, 2 * n_drop + 1, mode="nearest")) & \
            (fall > floor)
        near = h <= h[0] + self.initial_window
        k0 = int(np.argmax(np.where(near, fs, -np.inf)))
        peaks, starts = [], []
        for c in np.flatnonzero(is_fall):  # a plateau of equal falls: its first sample
            if starts and c - starts[-1] <= n_drop:
                continue
            # the peak: the highest force up to n_drop before the fall starts (noise on a
            # slow rise can put it a little earlier)
            a = max(c - n_drop, 0)
            k = a + int(np.argmax(fs[a:c + 1]))
            if k > k0 and (not peaks or k != peaks[-1]):
                peaks.append(k)
                starts.append(int(c))
        peaks, starts = np.array(peaks, dtype=int), np.array(starts, dtype=int)
        if n_sep > n_drop and len(peaks) > 1:
            # min_separation, as scipy's `distance`: the larger falls first, and none
            # closer than n_sep samples to a kept one; fraction-free, so the count at a
            # larger fraction still never exceeds that at a smaller
            keep = []
            for k in peaks[np.argsort(-fall[starts], kind="stable")]:
                if all(abs(k - j) >= n_sep for j in keep):
                    keep.append(k)
            starts = starts[np.isin(peaks, keep)]
            peaks = peaks[np.isin(peaks, keep)]
        # a drop ends before the next candidate's peak
        stops = np.minimum(starts + n_drop + 1, np.append(peaks[1:], K))
        ends = np.array([k + int(np.argmin(fs[k:b])) for k, b in zip(peaks, stops)],
                        dtype=int)
        drops = fs[peaks] - fs[ends] if len(peaks) else np.zeros(0)
        return peaks, ends, drops, local, floor, k0

    @staticmethod
    def _select(peaks, ends, drops, local, fraction):
        keep = drops > fraction * local[peaks]
        return peaks[keep], ends[keep], drops[keep]

    def compute(self, height, force, *, d_mean: float, velocity: float | None = None,
                surface: float | None = None) -> DragResult:
        """height (K,) [m] rising, force (K,) [N/m]; d_mean [m] for spacings in
        diameters; velocity [m/s] of the intruder, for the event frequency (NaN without
        it); surface [m]: the bed's free surface, for the top layer."""
        h, f = force_series(height, force, "drag events")
        fs = smooth(h, f, self.smoothing)
        cand = self._candidates(h, fs)
        c_peaks, c_ends, c_drops, local, floor, k0 = cand
        peaks, ends, drops = self._select(c_peaks, c_ends, c_drops, local, self.fraction)
        starts, rises = [], []
        for n, k in enumerate(peaks):
            a = ends[n - 1] if n else k0
            s = k - int(np.argmin(fs[a:k + 1][::-1]))  # the last lowest: a flat bottom is quiet
            starts.append(s)
            rises.append(fs[k] - fs[s])
        starts = np.array(starts, dtype=int)
        events = {"index": peaks, "height": h[peaks], "peak_force": fs[peaks],
                  "drop": drops, "rise": np.array(rises, dtype=float),
                  "minimum_height": h[ends], "minimum_index": ends,
                  "start_index": starts, "start_height": h[starts],
                  "local_mean": local[peaks], "relative_drop": drops / local[peaks],
                  "drop_length": h[ends] - h[peaks]}

        spacing = np.diff(h[peaks])
        mean_spacing = float(spacing.mean()) if len(spacing) else math.nan
        amp_fit = None
        if len(peaks) >= 3:
            lo_h, hi_h = self.fit_range or (h[peaks[0]], h[peaks[-1]])
            sel = (h[peaks] >= lo_h) & (h[peaks] <= hi_h)
            amp_fit = linear_fit(h[peaks][sel], drops[sel])
        some = len(peaks) > 0
        summary = {
            "initial_peak_force": float(fs[k0]), "initial_peak_height": float(h[k0]),
            "events": int(len(peaks)),
            "event_spacing": mean_spacing,
            "event_spacing_std": float(spacing.std()) if len(spacing) else math.nan,
            "event_spacing_d": mean_spacing / d_mean,
            "event_frequency": (abs(velocity) / mean_spacing
                                if velocity and len(spacing) else math.nan),
            "mean_drop": float(np.mean(drops)) if some else math.nan,
            "drop_std": float(np.std(drops)) if some else math.nan,
            "max_drop": float(np.max(drops)) if some else math.nan,
            "mean_relative_drop": float(np.mean(events["relative_drop"])) if some else math.nan,
            "mean_drop_length": float(np.mean(events["drop_length"])) if some else math.nan,
            "mean_rise": float(np.mean(rises)) if some else math.nan,
            "amplitude_fit": amp_fit,
            "mean_force": float(f.mean()),
            "force_std": float(f.std()),
            "fraction": self.fraction, "window": self.window,
            "max_drop_length": self.max_drop_length,
            "floor": floor,
        }
        if surface is not None:
            summary.update(self._top_layer(h, fs, peaks, float(surface)))
        sens = None
        if self.sensitivity_fractions is not None:
            rows = [self._select(c_peaks, c_ends, c_drops, local, a)
                    for a in self.sensitivity_fractions]
            sens = Sensitivity(
                self.sensitivity_fractions.copy(), np.array([len(p) for p, _, _ in rows]),
                np.array([np.diff(h[p]).mean() if len(p) > 1 else math.nan
                          for p, _, _ in rows]),
                np.array([d.mean() if len(d) else math.nan for _, _, d in rows]))
        return DragResult(events, fs, summary, h, f, local, sens)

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




@dataclasses.dataclass
class PhaseResult(Result):
    """The phase of each instant: labels (F,) str ('loading', 'rupture' or 'quiet'),
    event (F,) int (the index into DragResult.events of the event the instant belongs
    to; -1 for quiet), counts: instants per phase."""

    labels: np.ndarray
    event: np.ndarray
    counts: dict

    UNITS = {"labels": "1", "event": "count", "counts": "count"}

    def mask(self, phase: str) -> np.ndarray:
        """(F,) bool: the instants in `phase`."""
        if phase not in PHASES:
            raise IntrudemError(f"phases: unknown phase {phase!r}; one of {', '.join(PHASES)}")
        return self.labels == phase


def label_phases(at, drag: DragResult, *, axis=None) -> PhaseResult:
    """The phase of each instant `at` (F,): loading (from the minimum where an event's
    rise began to its peak), rupture (from the peak to the end of its drop) or quiet
    (before the first event, after the last, and any gap between). `at` are heights [m]
    when axis is None (the drag series' heights), else values of `axis` (K,): the drag
    series' times [s] for the frames' times. Instants between two samples are placed by
    linear interpolation of the sample index along axis; an interval is closed at its
    start and open at its end (the peak belongs to the rupture)."""
    x = np.asarray(drag.height if axis is None else axis, dtype=float)
    at = np.atleast_1d(np.asarray(at, dtype=float))
    if x.ndim != 1 or len(x) != len(drag.smoothed):
        raise IntrudemError(f"phases: axis must be (K,) like the drag series "
                            f"({len(drag.smoothed)} samples), got {x.shape}")
    if not np.all(np.diff(x) > 0):
        raise IntrudemError("phases: the axis (heights or times of the drag series) must "
                            "increase strictly; give axis=the series' times")
    pos = np.interp(at, x, np.arange(len(x), dtype=float), left=-np.inf, right=np.inf)
    labels = np.full(at.shape, "quiet", dtype=object)
    event = np.full(at.shape, -1, dtype=int)
    ev = drag.events
    for n, (s, p, e) in enumerate(zip(ev["start_index"], ev["index"], ev["minimum_index"])):
        load = (pos >= s) & (pos < p)
        rup = (pos >= p) & (pos < e)
        labels[load], labels[rup] = "loading", "rupture"
        event[load | rup] = n
    labels = labels.astype(str)
    return PhaseResult(labels, event, {k: int(np.sum(labels == k)) for k in PHASES})
