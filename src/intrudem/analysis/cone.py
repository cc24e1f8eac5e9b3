"""The mobilised cone above the intruder (docs/model.md#analyses): its opening angle
beta on one v* map (ConeAngle), over height bins of a pull-off (ConeBins), and frame by
frame with statistics per loading/rupture phase against H (ConeByPhase).

    fit = ConeAngle(threshold=0.25).compute(v_star, x, y, x_c=0.0, y_top=1e-3,
                                            length=0.01, cell=(-0.05, 0.05), surface=0.1)
    fit.beta_deg (sides from the tips), fit.beta_free_deg, fit.offset_free (free s0)
    cone = ConeBins(ConeAngle()).compute(maps, x, y, heights, frames, y_top=1e-3,
                                         length=0.01, cell=(-0.05, 0.05))
    phases = ConeByPhase(ConeAngle(), bins=5).compute(frame_maps, x, y, frame_heights,
                                                      labels, y_top=1e-3, length=0.01,
                                                      cell=(-0.05, 0.05))
    phases.beta_deg[PHASES.index("loading")], phases.plot()
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError, check_positive, check_range
from .bins import (PHASES, check_bins, check_phase_labels, groups, height_bins,
                   quartiles)
from .drag import linear_fit
from .result import Result, clean
from ..plots.phases import cone_phase_axes
from ..plots.report import cone_angle_axes


@dataclasses.dataclass
class ConeFit(Result):
    """The cone of one v* map, fitted two ways on the same edges (y' [m] above the top
    face, s [m] beyond the intruder's tip):

    - tips (the default, what H_beta assumes): s = y' / tan(beta), the sides leaving
      from the intruder's tips (x = +-L/2 at its top face): beta_deg [deg] from the
      horizontal (above 90 when the sides close upwards) and its error [deg], H_beta
      [m] = (Lc - L) tan(beta) / 2 above which the walls truncate the cone and its
      error [m] (NaN for beta >= 90);
    - free: s = y' / tan(beta) + s0 with a free offset: beta_free_deg and its error
      [deg], the offset s0 offset_free and its error [m] (s0 > 0: the sides start
      beyond the tips).

    points: the edges fitted (both fits; NaN results with fewer than 4); edges: (y', s,
    side -1/+1) of those edges."""

    beta_deg: float
    beta_error_deg: float
    H_beta: float
    H_beta_error: float
    beta_free_deg: float
    beta_free_error_deg: float
    offset_free: float
    offset_free_error: float
    points: int
    edges: tuple = dataclasses.field(default=(), repr=False)

    UNITS = {"beta_deg": "deg", "beta_error_deg": "deg", "H_beta": "m",
             "H_beta_error": "m", "beta_free_deg": "deg", "beta_free_error_deg": "deg",
             "offset_free": "m", "offset_free_error": "m", "points": "count"}
    HIDDEN = ("edges",)

    @property
    def offset(self) -> float:
        """s0 [m] of the sides drawn with beta_deg: 0, they leave from the tips
        (s = offset + y' / tan(beta_deg) draws the fitted sides)."""
        return 0.0

    @property
    def ok(self) -> bool:
        """A usable fit: finite beta with a positive error."""
        return bool(np.isfinite(self.beta_deg) and self.beta_error_deg > 0)


def tips_fit(y: np.ndarray, s: np.ndarray) -> tuple[float, float] | None:
    """Least squares s = m y through the origin: (m, its standard error); None with
    fewer than two points or all y = 0."""
    y, s = np.asarray(y, dtype=float), np.asarray(s, dtype=float)
    yy = float(np.sum(y * y))
    if len(y) < 2 or yy == 0:
        return None
    m = float(np.sum(y * s)) / yy
    return m, math.sqrt(float(np.sum((s - m * y) ** 2)) / (len(y) - 1) / yy)


def angle_deg(m: float, dm: float) -> tuple[float, float]:
    """beta [deg] from the slope m = 1 / tan(beta) of s against y', and its error [deg]
    from dm. m <= 0 (sides vertical or closing upwards) gives beta >= 90 deg."""
    return math.degrees(math.atan2(1.0, m)), math.degrees(dm / (1.0 + m * m))


def wall_height(beta_deg, gap: float):
    """H_beta [m] = gap tan(beta) / 2, gap = Lc - L [m]: the height above the top face
    where sides leaving from the tips at beta reach the walls; NaN for beta >= 90 deg
    (or NaN). Works on arrays."""
    b = np.asarray(beta_deg, dtype=float)
    with np.errstate(invalid="ignore"):
        out = np.where(b < 90.0, 0.5 * gap * np.tan(np.radians(np.where(b < 90, b, 0))),
                       np.nan)
    return float(out) if out.ndim == 0 else out


class ConeAngle:
    """The opening angle beta of the mobilised cone above the intruder.

    In each grid row from `start` [m] above the intruder's top face up to the free
    surface (2 `margin` below it; `height` [m] above the top face caps it further when
    given), the region v* > threshold that contains the centre line is found and its two
    edges located by linear interpolation. An edge is kept if it lies more than `margin`
    [m] from a side wall. The edges' distance beyond the intruder's tips,
    s = abs(x - x_c) - L/2, is fitted as s = y' / tan(beta) with y' = y - y_top (sides
    from the tips, as H_beta = (Lc - L) tan(beta) / 2 assumes; docs/model.md#analyses)
    and, on the same edges, as s = y' / tan(beta) + s0 (free offset). The fit stops where the
    fitted sides come within `margin` of the walls (repeated until no edge is dropped):
    it runs up to the free surface or the walls, whichever comes first, with no angle
    assumed. Errors from the slope's standard error."""

    def __init__(self, threshold: float = 0.25, start: float = 3e-3,
                 height: float | None = None, margin: float = 3e-3):
        self.threshold = check_positive("cone: threshold", threshold, "(v*)")
        self.start = check_range("cone: start", start, unit="m")
        self.margin = check_range("cone: margin", margin, unit="m")
        self.height = None if height is None else check_positive("cone: height", height,
                                                                  "m")

    def edges(self, v_star: np.ndarray, x: np.ndarray, y: np.ndarray, x_c: float,
              y_top: float, length: float, cell: tuple[float, float],
              surface: float | None = None):
        """(y', s, side): per kept edge its height above the top face [m], its distance
        beyond the intruder's tip [m] and its side (-1 left, +1 right), in rows up to
        the surface (and `height`), before the cut where the fitted sides reach the
        walls."""
        x0, x1 = cell
        top = y_top + self.height if self.height is not None else math.inf
        if surface is not None:
            top = min(top, surface - 2 * self.margin)
        jc = int(np.argmin(np.abs(x - x_c)))
        ys, ss, sides = [], [], []
        for r in np.nonzero((y >= y_top + self.start) & (y <= top))[0]:
            row = v_star[r]
            if not row[jc] > self.threshold:
                continue
            above = row > self.threshold
            for step in (-1, 1):
                k = jc
                while 0 <= k + step < len(x) and above[k + step]:
                    k += step
                if not 0 <= k + step < len(x) or not np.isfinite(row[k + step]):
                    continue  # the region reaches the grid's edge or a node without beads
                a, b = row[k], row[k + step]  # a above threshold, b below
                xe = x[k] + (x[k + step] - x[k]) * (a - self.threshold) / (a - b)
                if xe - x0 < self.margin or x1 - xe < self.margin:
                    continue
                ys.append(y[r] - y_top)
                ss.append(abs(xe - x_c) - 0.5 * length)
                sides.append(step)
        return np.array(ys), np.array(ss), np.array(sides)

    def compute(self, v_star, x, y, *, x_c: float, y_top: float, length: float,
                cell: tuple[float, float], surface: float | None = None) -> "ConeFit":
        """v_star (ny, nx) on coordinates x (nx,), y (ny,) [m]; x_c [m]: the intruder's
        axis; y_top [m]: its top face; length [m]: L; cell (x0, x1) [m]: the side walls;
        surface [m]: the free surface (None: up to the grid's top). Returns the tips fit
        (beta_deg, beta_error_deg, H_beta [m], H_beta_error [m]), the free fit
        (beta_free_deg, beta_free_error_deg, offset_free s0 [m] and its error), the
        number of edge points and the edges, as a ConeFit (NaN with fewer than 4
        edges)."""
        ys, ss, sides = self.edges(np.asarray(v_star), np.asarray(x), np.asarray(y), x_c,
                                   y_top, length, cell, surface)
        # room between each side's tip and its wall [m]: the fit stops where the fitted
        # side comes within `margin` of it (above, the region is bounded by the walls,
        # not by the cone); dropping edges only, so this ends
        room = np.where(sides < 0, x_c - 0.5 * length - cell[0],
                        cell[1] - x_c - 0.5 * length) - self.margin
        keep = np.ones(len(ys), bool)
        while keep.sum() >= 4:
            m = tips_fit(ys[keep], ss[keep])
            if m is None or m[0] <= 0:
                break
            cut = keep & (ys * m[0] <= room)
            if cut.sum() == keep.sum():
                break
            keep = cut
        ys, ss, sides = ys[keep], ss[keep], sides[keep]
        edges = (ys, ss, sides)
        tips, free = tips_fit(ys, ss), linear_fit(ys, ss)
        if tips is None or free is None or len(ys) < 4:
            return ConeFit(*[math.nan] * 8, int(len(ys)), edges)
        # beta >= 90 deg (m <= 0: sides vertical or closing upwards) is kept, so that a
        # near-vertical cone is not biased low by dropping its noisy side; the walls then
        # never truncate it and H_beta is undefined
        m, dm = tips
        beta, d_beta = angle_deg(m, dm)
        half = 0.5 * (cell[1] - cell[0] - length)
        h_beta, h_err = (half / m, half * dm / (m * m)) if m > 0 else (math.nan, math.nan)
        beta_free, d_free = angle_deg(free["slope"], free["slope_error"])
        return ConeFit(beta, d_beta, h_beta, h_err, beta_free, d_free, free["intercept"],
                       free["intercept_error"], int(len(ys)), edges)

    def compute_maps(self, v_star, x, y, *, y_top: float, length: float,
                     cell: tuple[float, float], surfaces=None) -> list[ConeFit]:
        """The fit of each map of v_star (N, ny, nx) in the intruder's frame (x (nx,),
        y (ny,) [m] from its centre, x_c = 0); surfaces (N,) [m] in those coordinates
        (None: no limit)."""
        surfaces = [None] * len(v_star) if surfaces is None else list(surfaces)
        if len(surfaces) != len(v_star):
            raise IntrudemError(f"cone: surfaces must be one per map ({len(v_star)}), got "
                                f"{len(surfaces)}")
        return [self.compute(v, x, y, x_c=0.0, y_top=y_top, length=length, cell=cell,
                             surface=s) for v, s in zip(v_star, surfaces)]


@dataclasses.dataclass
class ConeResult(Result):
    """The cone over a pull-off: beta [deg] (mean of the bins' fits weighted by
    1 / error^2) and its error (the larger of the weighted error and the spread between
    bins / sqrt(bins)), H_beta [m] = (Lc - L) tan(beta) / 2 and its error (NaN for beta
    >= 90 deg), the number of bins with a usable fit, and per bin (B,) its mean
    intruder height [m], its frame count and its fit."""

    beta_deg: float
    beta_error_deg: float
    H_beta: float
    H_beta_error: float
    bins: int
    heights: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    frames: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, int))
    fits: list = dataclasses.field(default_factory=list, repr=False)

    UNITS = {"beta_deg": "deg", "beta_error_deg": "deg", "H_beta": "m",
             "H_beta_error": "m", "bins": "count"}
    HIDDEN = ("heights", "frames", "fits")

    @property
    def bin_beta_deg(self) -> np.ndarray:
        """(B,) [deg] each bin's beta."""
        return np.array([f.beta_deg for f in self.fits], dtype=float)

    @property
    def bin_beta_error_deg(self) -> np.ndarray:
        """(B,) [deg] each bin's error of beta."""
        return np.array([f.beta_error_deg for f in self.fits], dtype=float)

    def plot(self, ax=None):
        """beta of each bin against H [mm] with its error, and the run's beta as a band;
        returns the axes (a new Figure's when ax is None)."""
        return cone_angle_axes(ax, self)


class ConeBins:
    """The cone of a pull-off from v* maps averaged over bins of intruder height, which
    mixes loading and rupture frames and smears the edge (ConeByPhase fits each frame
    and separates the phases). angle: the ConeAngle that fits each bin's map (default
    ConeAngle())."""

    def __init__(self, angle: ConeAngle | None = None):
        self.angle = angle or ConeAngle()

    def compute(self, v_star, x, y, heights, frames, *, y_top: float, length: float,
                cell: tuple[float, float], surfaces=None) -> ConeResult:
        """v_star (B, ny, nx): each bin's mean map in the intruder's frame, on x (nx,),
        y (ny,) [m] from the intruder's centre; heights (B,) [m]: the bins' mean
        intruder heights; frames (B,): frames averaged in each; y_top [m]: the top face
        above the centre; length [m]: L; cell (x0, x1) [m]: the side walls in these
        coordinates; surfaces (B,) [m]: the free surface in them (None: no limit)."""
        v_star = np.asarray(v_star, dtype=float)
        if v_star.ndim != 3 or len(v_star) != len(heights) or len(heights) != len(frames):
            raise IntrudemError("cone: v_star must be (B, ny, nx) with B heights and frames")
        fits = self.angle.compute_maps(v_star, x, y, y_top=y_top, length=length,
                                       cell=cell, surfaces=surfaces)
        beta, err, h_beta, h_err, used = self.combine(fits, cell[1] - cell[0] - length)
        return ConeResult(beta, err, h_beta, h_err, used, np.asarray(heights, dtype=float),
                          np.asarray(frames, dtype=int), fits)

    @staticmethod
    def combine(fits: list[ConeFit], gap: float) -> tuple[float, float, float, float, int]:
        """(beta [deg], its error, H_beta [m], its error, bins used) from the bins' fits;
        gap [m]: Lc - L, the width the cone can open over before it meets the walls."""
        ok = [f for f in fits if f.ok]
        if not ok:
            return math.nan, math.nan, math.nan, math.nan, 0
        w = np.array([1 / f.beta_error_deg ** 2 for f in ok])
        b = np.array([f.beta_deg for f in ok])
        beta = float(np.sum(w * b) / np.sum(w))
        # the error: the spread between bins when it exceeds the fits' own errors
        err = float(max(math.sqrt(1 / np.sum(w)), b.std(ddof=1) / math.sqrt(len(b))
                        if len(b) > 1 else 0.0))
        if beta >= 90.0:  # sides vertical or closing: the walls never truncate the cone
            return beta, err, math.nan, math.nan, len(ok)
        t = math.tan(math.radians(beta))
        return (beta, err, wall_height(beta, gap), 0.5 * gap * math.radians(err) * (1 + t * t),
                len(ok))


# the statistics of ConePhaseResult, each (P,) per phase and (P, B) per phase and bin
CONE_STATS = {"beta_deg": "deg", "beta_q1_deg": "deg", "beta_q3_deg": "deg",
              "beta_iqr_deg": "deg", "H_beta": "m", "H_beta_q1": "m", "H_beta_q3": "m",
              "frames": "count", "fitted": "count"}


@dataclasses.dataclass
class ConePhaseResult(Result):
    """The cone frame by frame, per phase (PHASES: loading, rupture, quiet) over the
    whole pull-off, (P,), and per phase and height bin, (P, B) with the prefix bin_:
    beta_deg [deg] the median of the frames' tips-fit beta, beta_q1_deg and beta_q3_deg
    its quartiles [deg] (beta_iqr_deg = q3 - q1, the spread); H_beta, H_beta_q1,
    H_beta_q3 [m]: (Lc - L) tan(beta) / 2 of those (the per-frame H_beta is monotone in
    beta, so these are its quantiles; NaN where beta >= 90 deg: no wall truncation);
    frames: frames labelled with the phase; fitted: those with a fit (finite beta; the
    statistics' count). bin_edges (B+1,), bin_heights (B,) [m]: the bins of intruder
    height H and their centres. Per frame (F,): frame_heights [m], labels, fits
    (ConeFit)."""

    beta_deg: np.ndarray
    beta_q1_deg: np.ndarray
    beta_q3_deg: np.ndarray
    H_beta: np.ndarray
    H_beta_q1: np.ndarray
    H_beta_q3: np.ndarray
    frames: np.ndarray
    fitted: np.ndarray
    bin_beta_deg: np.ndarray
    bin_beta_q1_deg: np.ndarray
    bin_beta_q3_deg: np.ndarray
    bin_H_beta: np.ndarray
    bin_H_beta_q1: np.ndarray
    bin_H_beta_q3: np.ndarray
    bin_frames: np.ndarray
    bin_fitted: np.ndarray
    bin_edges: np.ndarray
    bin_heights: np.ndarray
    frame_heights: np.ndarray
    labels: np.ndarray
    fits: list = dataclasses.field(default_factory=list, repr=False)
    phases: tuple = PHASES

    UNITS = {**{f"{p}.{k}": u for p in PHASES for k, u in CONE_STATS.items()},
             **{f"{p}.bin_{k}": u for p in PHASES for k, u in CONE_STATS.items()},
             "bin_edges": "m", "bin_heights": "m"}

    @property
    def beta_iqr_deg(self) -> np.ndarray:
        """(P,) [deg] interquartile range of beta over each phase's frames."""
        return self.beta_q3_deg - self.beta_q1_deg

    @property
    def bin_beta_iqr_deg(self) -> np.ndarray:
        """(P, B) [deg] interquartile range of beta per phase and bin."""
        return self.bin_beta_q3_deg - self.bin_beta_q1_deg

    @property
    def frame_beta_deg(self) -> np.ndarray:
        """(F,) [deg] each frame's tips-fit beta."""
        return np.array([f.beta_deg for f in self.fits], dtype=float)

    def phase(self, name: str) -> dict:
        """The statistics of one phase: {stat: value, bin_stat: (B,) array}."""
        p = self.phases.index(name)
        return {**{k: getattr(self, k)[p] for k in CONE_STATS},
                **{f"bin_{k}": getattr(self, f"bin_{k}")[p] for k in CONE_STATS}}

    def to_dict(self) -> dict:
        """{phase: {beta_deg, ..., bin_beta_deg: [...], ...}, bin_edges, bin_heights}:
        the paper's beta is loading.beta_deg."""
        return clean({**{p: self.phase(p) for p in self.phases},
                      "bin_edges": self.bin_edges, "bin_heights": self.bin_heights})

    def plot(self, ax=None):
        """beta against H [mm] per phase: the median of each bin with its quartiles, and
        the loading frames' median over the pull-off; returns the axes (a new Figure's
        when ax is None)."""
        return cone_phase_axes(ax, self)


class ConeByPhase:
    """The cone fitted on every frame's v* map (ConeAngle, tips fit), with the median
    and quartiles of beta and H_beta per phase and per bin of intruder height H.

    Per-frame fits, not the fit of a mean map: the v* = threshold contour of a map
    averaged over frames is not the mean of the frames' contours (a node mobilised in
    a third of the frames has a mean v* above 0.25 and sits inside the mean map's cone),
    and a mean over a height bin mixes loading frames, whose cone is the paper's, with
    rupture frames, whose mobilised region is not a cone. The median and interquartile
    range are robust to the frames where the fit fails on a flickering edge.

    angle: the ConeAngle of each frame (default ConeAngle()); bins: the number of equal
    bins of H over the frames' heights, or their edges [m] (increasing)."""

    def __init__(self, angle: ConeAngle | None = None, bins=5):
        self.angle = angle or ConeAngle()
        self.bins = check_bins(bins, "cone by phase")

    def compute(self, v_star, x, y, heights, phase_labels, *, y_top: float,
                length: float, cell: tuple[float, float], surfaces=None) -> ConePhaseResult:
        """v_star (F, ny, nx): each frame's v* map in the intruder's frame, on x (nx,),
        y (ny,) [m] from its centre; heights (F,) [m]: the intruder's height H at each
        frame; phase_labels (F,): each frame's phase, one of PHASES; y_top [m]: the top
        face above the centre; length [m]: L; cell (x0, x1) [m]: the side walls in these
        coordinates; surfaces (F,) [m]: the free surface in them (None: no limit)."""
        v_star = np.asarray(v_star, dtype=float)
        if v_star.ndim != 3:
            raise IntrudemError(f"cone by phase: v_star must be (F, ny, nx), got shape "
                                f"{v_star.shape}")
        labels = check_phase_labels(phase_labels, len(v_star), "cone by phase")
        edges, index = height_bins(heights, self.bins, "cone by phase")
        if len(index) != len(v_star):
            raise IntrudemError(f"cone by phase: heights must be one per frame "
                                f"({len(v_star)}), got {len(index)}")
        fits = self.angle.compute_maps(v_star, x, y, y_top=y_top, length=length,
                                       cell=cell, surfaces=surfaces)
        beta = np.array([f.beta_deg for f in fits])  # NaN where the fit failed
        gap = cell[1] - cell[0] - length
        nb = len(edges) - 1
        out = {k: np.full((len(PHASES),), math.nan) for k in CONE_STATS}
        out.update({f"bin_{k}": np.full((len(PHASES), nb), math.nan) for k in CONE_STATS})
        for p, b, sel in groups(labels, index, nb):
            q1, q2, q3, n = quartiles(beta[sel])
            stats = {"beta_deg": q2, "beta_q1_deg": q1, "beta_q3_deg": q3,
                     "H_beta": wall_height(q2, gap), "H_beta_q1": wall_height(q1, gap),
                     "H_beta_q3": wall_height(q3, gap), "frames": int(sel.sum()),
                     "fitted": n}
            for k, v in stats.items():
                if b is None:
                    out[k][p] = v
                else:
                    out[f"bin_{k}"][p, b] = v
        out = {k: v for k, v in out.items() if not k.endswith("iqr_deg")}
        for k in ("frames", "fitted", "bin_frames", "bin_fitted"):
            out[k] = out[k].astype(int)
        return ConePhaseResult(**out, bin_edges=edges,
                               bin_heights=0.5 * (edges[:-1] + edges[1:]),
                               frame_heights=np.asarray(heights, dtype=float),
                               labels=labels, fits=fits)
