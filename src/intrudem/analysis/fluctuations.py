"""Measures of the drag force's fluctuations that need no detection threshold
(docs/analysis.md, "Fluctuations without a threshold"), and the top layer measured three
ways.

The force is detrended by a running mean over `trend` of travel: the detrended force
dF = F - <F> [N/m] and the relative fluctuation r = F / <F> - 1 [1], over the part of the
pull-off inside the bed (from `start` above the initial peak to `stop` below the free
surface). Then
- the power spectrum of r against travel (Welch: Hann segments of `segment` metres, half
  overlapping, mean removed), its peak in the premultiplied spectrum k S(k) (the scale
  that carries the most variance per logarithmic band; segments zero-padded eightfold),
  as a wavelength [m] and as a frequency V / wavelength [Hz] at the run's velocity;
- the autocorrelation of r: the lags [m] where it first falls below 1/e and below 0;
- the amplitude against H: the standard deviation of dF in windows of `window` metres,
  and the H where a straight line fitted to it over the upper part of the analysed range
  (from `fit_from` of the way up to its end, `stop` below the surface) reaches zero: a
  top layer without fluctuations, extrapolated from the bed below it.

    fl = Fluctuations().compute(H, F, velocity=1.2e-3, surface=0.15, start_height=0.003)
    fl.peak_wavelength, fl.correlation_length, fl.amplitude_zero_height
    TopLayers().compute(H, F, surface, d_mean=3e-3, frame_height=hf, percolates=p)
"""
from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from ..errors import IntrudemError, check_positive, check_range
from .drag import DragEvents, force_series, linear_fit
from ..plots.drag import amplitude_axes, spectrum_axes
from .result import Result

PAD = 8  # Welch segments zero-padded to this many times their length


@dataclasses.dataclass
class FluctuationResult(Result):
    """wavenumber (M,) [1/m] and psd (M,) [m] of the relative fluctuation; its peak
    wavelength [m] and frequency [Hz] (NaN without velocity); at_bound: the peak lies at
    the longest wavelength resolved (the spectrum is red: no scale of its own); the
    autocorrelation's 1/e and zero-crossing lengths [m]; relative_std [1]; the
    amplitude (B,) [N/m] at amplitude_height (B,) [m], its linear fit over the upper
    bed (slope [N/m per m], intercept [N/m], errors) and the H where it reaches zero
    [m]; the range of H analysed, start_height and stop_height [m]."""

    wavenumber: np.ndarray
    psd: np.ndarray
    peak_wavelength: float
    peak_frequency: float
    at_bound: bool
    correlation_length: float
    zero_crossing_length: float
    relative_std: float
    amplitude_height: np.ndarray
    amplitude: np.ndarray
    amplitude_fit: dict | None
    amplitude_zero_height: float
    start_height: float
    stop_height: float

    HIDDEN = ("wavenumber", "psd")  # thousands of values: in the figure, not summary.json
    UNITS = {"wavenumber": "1/m", "psd": "m", "peak_wavelength": "m",
             "peak_frequency": "Hz", "at_bound": "1", "correlation_length": "m",
             "zero_crossing_length": "m", "relative_std": "1", "amplitude_height": "m",
             "amplitude": "N/m", "amplitude_zero_height": "m", "start_height": "m",
             "stop_height": "m",
             **{f"amplitude_fit.{k}": u for k, u in (
                 ("slope", "N/m per m"), ("intercept", "N/m"), ("slope_error", "N/m per m"),
                 ("intercept_error", "N/m"), ("points", "count"))}}

    def plot(self, ax=None):
        """The premultiplied spectrum k S(k) against the wavelength [mm]; returns the
        axes (a new Figure's when ax is None)."""
        return spectrum_axes(ax, self.wavenumber, self.psd, self.peak_wavelength)

    def plot_amplitude(self, ax=None, surface: float | None = None):
        """The amplitude [N/m] against H [mm] with its fit and zero; returns the axes."""
        return amplitude_axes(ax, self.amplitude_height, self.amplitude, self.amplitude_fit,
                              self.amplitude_zero_height, surface)


class Fluctuations:
    """trend [m]: the running mean's length; segment [m]: Welch's segments; window [m]:
    the amplitude's windows; start [m]: above the initial peak, stop [m]: below the
    surface, where the analysed range begins and ends; fit_from [1]: the amplitude's
    fit over the windows above this fraction of the way from the start to the surface."""

    def __init__(self, trend: float = 10e-3, segment: float = 20e-3, window: float = 3e-3,
                 start: float = 5e-3, stop: float = 15e-3, fit_from: float = 0.5):
        for name, value in (("trend", trend), ("segment", segment), ("window", window)):
            check_positive(f"fluctuations: {name}", value, "m")
        for name, value in (("start", start), ("stop", stop)):
            if not (math.isfinite(value) and value >= 0):
                raise IntrudemError(f"fluctuations: {name} must be >= 0 m, got {value}")
        check_range("fluctuations: fit_from", fit_from, 0.0, 0.95)
        self.trend, self.segment, self.window = float(trend), float(segment), float(window)
        self.start, self.stop, self.fit_from = float(start), float(stop), float(fit_from)

    def parameters(self) -> dict:
        return {"trend [m]": self.trend, "segment [m]": self.segment,
                "window [m]": self.window, "start [m]": self.start, "stop [m]": self.stop,
                "fit_from [1]": self.fit_from,
                "method": "Welch (Hann, 50 % overlap, zero-padded 8x) of F / <F> - 1, <F> "
                          "the running mean over trend; peak of k S(k)"}

    def compute(self, height, force, *, surface: float, velocity: float | None = None,
                start_height: float | None = None) -> FluctuationResult:
        """height (K,) [m] rising, force (K,) [N/m]; surface [m]: the free surface;
        velocity [m/s]: for the frequency; start_height [m]: the initial peak's H (the
        range starts `start` above it; default the first sample)."""
        from scipy.ndimage import uniform_filter1d  # scipy loads in seconds: when used

        h, f = force_series(height, force, "fluctuations", rising=True)
        lo = (h[0] if start_height is None else float(start_height)) + self.start
        hi = float(surface) - self.stop
        dh = float(np.median(np.diff(h)))
        grid, fg = _uniform(h, f, lo, hi, dh)
        if len(grid) * dh < 2 * self.segment:
            raise IntrudemError(f"fluctuations: the range H = {lo:.4g}-{hi:.4g} m is shorter "
                                f"than two segments of {self.segment:g} m")
        width = max(int(round(self.trend / dh)), 1)
        rel = fg / uniform_filter1d(fg, width, mode="nearest") - 1.0
        k, s, peak, at_bound = self._spectrum(rel, dh)
        l_e, l_0 = _correlation_lengths(rel, dh)
        # the amplitude up to the surface: dF needs no division by a vanishing mean
        full, ff = _uniform(h, f, lo, float(surface), dh)
        df = ff - uniform_filter1d(ff, width, mode="nearest")
        ah, amp = _windowed_std(full, df, self.window)
        fit, zero = self._amplitude_fit(ah, amp, lo, hi)
        v = abs(velocity) if velocity else math.nan
        return FluctuationResult(k, s, peak, v / peak if math.isfinite(peak) else math.nan,
                                 at_bound, l_e, l_0, float(np.std(rel)), ah, amp, fit, zero,
                                 float(grid[0]), float(grid[-1]))

    def _spectrum(self, rel, dh):
        """Welch's PSD of rel (wavenumbers in cycles per metre, PSD [m]), the wavelength
        [m] of the peak of k S(k) over every wavenumber but 0, and whether that peak lies
        at or beyond the longest wavelength a segment resolves."""
        from scipy.signal import welch  # scipy.signal loads in seconds: when used

        n = min(int(round(self.segment / dh)), len(rel))
        # zero padding to PAD x the segment: the peak is located between the segment's
        # own wavenumbers (1 / segment apart), not resolved any finer
        k, s = welch(rel, fs=1.0 / dh, window="hann", nperseg=n, noverlap=n // 2,
                     nfft=PAD * n, detrend="constant")
        pre = k * s
        pre[0] = -np.inf  # k = 0: the mean, removed
        j = int(np.argmax(pre))
        return k, s, float(1.0 / k[j]), bool(k[j] <= 1.0 / self.segment)

    def _amplitude_fit(self, ah, amp, lo, hi):
        """The amplitude's straight line over the upper bed, the windows from `fit_from`
        of the way from lo to hi [m] up to hi (`stop` below the surface: the line is
        extrapolated to the top layer, not bent by it), and the H where it is zero (NaN
        unless it falls with H)."""
        h0 = lo + self.fit_from * (hi - lo)
        sel = (ah >= h0) & (ah <= hi) & np.isfinite(amp)
        if sel.sum() < 3:
            return None, math.nan
        fit = linear_fit(ah[sel], amp[sel])
        slope, icpt = fit["slope"], fit["intercept"]
        return fit, (-icpt / slope if slope < 0 else math.nan)


def _uniform(h, f, lo, hi, dh):
    """The samples with lo <= H <= hi, as they are when evenly spaced (a constant
    velocity: interpolating white noise between samples would lower its variance),
    else interpolated onto a grid of dh [m]."""
    sel = (h >= lo) & (h <= hi)
    hs, fs = h[sel], f[sel]
    if len(hs) < 2 or np.ptp(np.diff(hs)) <= 1e-3 * dh:
        return hs, fs
    grid = np.arange(lo, hi, dh)
    return grid, np.interp(grid, h, f)


def _correlation_lengths(rel, dh) -> tuple[float, float]:
    """The lags [m] where the autocorrelation of rel first falls below 1/e and below 0,
    linear between samples (NaN where it never does)."""
    x = rel - rel.mean()
    n = len(x)
    spec = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf = acf / acf[0]
    out = []
    for level in (math.exp(-1.0), 0.0):
        below = np.flatnonzero(acf < level)
        if not len(below):
            out.append(math.nan)
            continue
        j = int(below[0])
        out.append(dh * (j - 1 + (acf[j - 1] - level) / (acf[j - 1] - acf[j])))
    return out[0], out[1]


def _windowed_std(h, df, window) -> tuple[np.ndarray, np.ndarray]:
    """The standard deviation of df in consecutive windows of `window` metres of h:
    (window centres (B,) [m], std (B,))."""
    edges = np.arange(h[0], h[-1] + 0.5 * window, window)
    idx = np.digitize(h, edges) - 1
    centres, amp = [], []
    for b in range(len(edges) - 1):
        sel = idx == b
        if sel.sum() >= 3:
            centres.append(0.5 * (edges[b] + edges[b + 1]))
            amp.append(float(np.std(df[sel])))
    return np.array(centres), np.array(amp)


@dataclasses.dataclass
class TopLayerResult(Result):
    """The top layer without fluctuations, as a depth below the free surface [m], three
    ways: `amplitude` (where the fluctuations' amplitude fitted over the upper bed
    reaches zero), `events` (above the last detected event), `chains` (above the H
    where fewer than half the frames have a strong chain from the intruder to a wall);
    each with its sensitivity to its parameter: amplitude_windows (A,) [m] ->
    amplitude_depths (A,) [m]; event_fractions (E,) [1] -> event_depths (E,) [m];
    chain_levels (C,) [1] -> chain_depths (C,) [m]. surface [m]."""

    surface: float
    amplitude: float
    events: float
    chains: float
    amplitude_windows: np.ndarray
    amplitude_depths: np.ndarray
    event_fractions: np.ndarray
    event_depths: np.ndarray
    chain_levels: np.ndarray
    chain_depths: np.ndarray

    UNITS = {"surface": "m", "amplitude": "m", "events": "m", "chains": "m",
             "amplitude_windows": "m", "amplitude_depths": "m", "event_fractions": "1",
             "event_depths": "m", "chain_levels": "1", "chain_depths": "m"}

    def spread(self, name: str) -> float:
        """max - min [m] of one way's depths ("amplitude", "events" or "chains") over its
        parameter: how much it depends on it (NaN when fewer than two are finite)."""
        key = {"amplitude": "amplitude_depths", "events": "event_depths",
               "chains": "chain_depths"}[name]
        d = np.asarray(getattr(self, key), dtype=float)
        d = d[np.isfinite(d)]
        return float(d.max() - d.min()) if len(d) >= 2 else math.nan


class TopLayers:
    """The three top layers with their sensitivities: the amplitude's window
    (`windows` [m], the default `Fluctuations().window` reported), the events' least
    relative drop (`fractions`, DragEvents' default 0.2 reported), the share of
    percolating frames (`levels`, 1/2 reported) in height bins of `bin` [m]."""

    def __init__(self, windows=(2e-3, 3e-3, 5e-3), fractions=(0.05, 0.1, 0.2, 0.3, 0.5),
                 levels=(0.25, 0.5, 0.75), bin: float = 5e-3,
                 fluctuations: Fluctuations | None = None, events: DragEvents | None = None):
        check_positive("top layers: bin", bin, "m")
        self.windows, self.fractions = tuple(windows), tuple(fractions)
        self.levels, self.bin = tuple(levels), float(bin)
        self.fluctuations = fluctuations or Fluctuations()
        self.events = events or DragEvents()

    def compute(self, height, force, surface: float, *, d_mean: float,
                start_height: float | None = None, frame_height=None,
                percolates=None) -> TopLayerResult:
        """height, force (K,) [m], [N/m]; surface [m]; d_mean [m]; start_height [m]:
        the initial peak's H; frame_height (n,) [m] and percolates (n,) bool: each
        frame's strong chain to a wall (None: no contact tables, chains NaN)."""
        fl = self.fluctuations
        amp = []
        for w in self.windows:
            f = Fluctuations(fl.trend, fl.segment, w, fl.start, fl.stop, fl.fit_from)
            amp.append(surface - f.compute(height, force, surface=surface,
                                           start_height=start_height).amplitude_zero_height)
        ev = []
        for a in self.fractions:
            r = _with_fraction(self.events, a).compute(height, force, d_mean=d_mean,
                                                       surface=surface)
            ev.append(r.summary.get("top_layer_depth", math.nan))
        ch = [math.nan] * len(self.levels)
        if frame_height is not None and percolates is not None and len(frame_height):
            ch = [surface - crossing_height(frame_height, percolates, self.bin, lv)
                  for lv in self.levels]
        amp, ev, ch = (np.array(x, dtype=float) for x in (amp, ev, ch))
        pick = lambda values, keys, key: float(values[list(keys).index(key)]) \
            if key in keys else math.nan  # noqa: E731
        return TopLayerResult(float(surface), pick(amp, self.windows, fl.window),
                              pick(ev, self.fractions, self.events.fraction),
                              pick(ch, self.levels, 0.5), np.array(self.windows), amp,
                              np.array(self.fractions), ev, np.array(self.levels), ch)


def _with_fraction(events: DragEvents, fraction: float) -> DragEvents:
    """A copy of `events` with another least relative drop (and no sensitivity curve of
    its own: only its last event is wanted)."""
    other = copy.copy(events)
    other.fraction, other.sensitivity_fractions = float(fraction), None
    return other


def crossing_height(frame_height, flags, bin: float, level: float = 0.5) -> float:
    """[m]: the highest H at which the share of frames with `flags` true, in height bins
    of `bin` metres, falls through `level`, linear between the bins' centres; NaN where
    it never does."""
    h = np.asarray(frame_height, dtype=float)
    p = np.asarray(flags, dtype=float)
    edges = np.arange(h.min(), h.max() + bin, bin)
    idx = np.clip(np.digitize(h, edges) - 1, 0, len(edges) - 2)
    centres, share = [], []
    for b in range(len(edges) - 1):
        sel = idx == b
        if sel.any():
            centres.append(float(h[sel].mean()))
            share.append(float(p[sel].mean()))
    return falls_through(np.array(centres), np.array(share), level)


def falls_through(h, p, level: float = 0.5) -> float:
    """[m]: the highest h at which p (same shape) falls from >= level to < level, linear
    between the points; NaN where it never does."""
    h, p = np.asarray(h, dtype=float), np.asarray(p, dtype=float)
    ok = np.isfinite(h) & np.isfinite(p)
    h, p = h[ok], p[ok]
    cross = np.flatnonzero((p[:-1] >= level) & (p[1:] < level))
    if not len(cross):
        return math.nan
    k = cross[-1]
    return float(h[k] + (p[k] - level) / (p[k] - p[k + 1]) * (h[k + 1] - h[k]))




def fluctuations_of(height, force, *, surface: float, d_mean: float,
                    start_height: float | None = None, velocity: float | None = None,
                    frame_height=None, percolates=None,
                    fluctuations: Fluctuations | None = None,
                    top_layers: TopLayers | None = None):
    """(FluctuationResult, TopLayerResult, note) of one pull-off's drag force: both None,
    with the reason in note, where its range in the bed is too short for the spectrum
    (a shallow bed, or a run stopped early)."""
    fl = fluctuations or Fluctuations()
    tl = top_layers or TopLayers(fluctuations=fl)
    try:
        result = fl.compute(height, force, surface=surface, velocity=velocity,
                            start_height=start_height)
        layers = tl.compute(height, force, surface, d_mean=d_mean, start_height=start_height,
                            frame_height=frame_height, percolates=percolates)
    except IntrudemError as err:
        return None, None, str(err)
    return result, layers, ""


__all__ = ["Fluctuations", "FluctuationResult", "TopLayers", "TopLayerResult",
           "crossing_height", "falls_through", "fluctuations_of"]
