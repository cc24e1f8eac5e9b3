"""The mobilised cone above the intruder (MODEL.md 9): its opening angle beta on one v*
map (ConeAngle), and over several height bins of a pull-off (ConeBins).

    fit = ConeAngle(threshold=0.25).compute(v_star, x, y, x_c=0.0, y_top=1e-3,
                                            length=0.01, cell=(-0.05, 0.05))
    cone = ConeBins(ConeAngle()).compute(maps, x, y, heights, frames, y_top=1e-3,
                                         length=0.01, cell=(-0.05, 0.05))
    cone.beta_deg, cone.beta_error_deg, cone.plot()
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError
from .drag import linear_fit
from .result import Result


@dataclasses.dataclass
class ConeFit(Result):
    """The cone of one v* map: beta [deg] from the horizontal (above 90 when the sides
    close upwards) and its error, H_beta [m] above which the walls truncate it and its
    error (NaN for beta >= 90), the offset s0 [m] of the fit s = y' / tan(beta) + s0,
    the number of edge points, and the edges (y' [m], s [m], side -1/+1) fitted."""

    beta_deg: float
    beta_error_deg: float
    H_beta: float
    H_beta_error: float
    offset: float
    points: int
    edges: tuple = dataclasses.field(default=(), repr=False)

    UNITS = {"beta_deg": "deg", "beta_error_deg": "deg", "H_beta": "m",
             "H_beta_error": "m", "offset": "m", "points": "count"}
    HIDDEN = ("edges",)

    @property
    def ok(self) -> bool:
        """A usable fit: finite beta with a positive error."""
        return bool(np.isfinite(self.beta_deg) and self.beta_error_deg > 0)


class ConeAngle:
    """The opening angle beta of the mobilised cone above the intruder.

    In each grid row between `start` [m] above the intruder's top face and `height` [m]
    above it (default (Lc - L) / 2 tan 60deg, stopping 2 `margin` below the free
    surface), the region v* > threshold that contains the centre line is found and its
    two edges located by linear interpolation. An edge is kept if it lies more than
    `margin` [m] from a side wall. The edges' horizontal distance beyond the intruder's
    tips, s = abs(x - x_c) - L/2, is fitted as s = (y - y_top) / tan(beta) + s0 (least
    squares, both sides together): beta is the angle of the cone's sides from the
    horizontal (above 90 deg when they close upwards), its error from the slope's
    standard error, and the walls truncate the cone above H_beta = (Lc - L) tan(beta) / 2
    (MODEL.md 9; undefined for beta >= 90 deg)."""

    def __init__(self, threshold: float = 0.25, start: float = 3e-3,
                 height: float | None = None, margin: float = 3e-3):
        self.threshold, self.start = float(threshold), float(start)
        self.height, self.margin = height, float(margin)

    def edges(self, v_star: np.ndarray, x: np.ndarray, y: np.ndarray, x_c: float,
              y_top: float, length: float, cell: tuple[float, float],
              surface: float | None = None):
        """(y', s, side): per kept edge its height above the top face [m], its distance
        beyond the intruder's tip [m] and its side (-1 left, +1 right)."""
        x0, x1 = cell
        height = self.height if self.height is not None else \
            0.5 * (x1 - x0 - length) * math.tan(math.radians(60.0))
        top = y_top + height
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
        """v_star (ny, nx) on coordinates x (nx,), y (ny,) [m] (lab frame); x_c [m]: the
        intruder's axis; y_top [m]: its top face; length [m]: L; cell (x0, x1) [m]: the
        side walls; surface [m]: the free surface. Returns beta_deg, beta_error_deg,
        H_beta [m], H_beta_error [m], offset s0 [m], the number of edge points (NaN
        when fewer than 4 edges were found) and the edges themselves, as a ConeFit."""
        edges = self.edges(np.asarray(v_star), np.asarray(x), np.asarray(y), x_c,
                           y_top, length, cell, surface)
        ys, ss, _ = edges
        fit = linear_fit(ys, ss)
        if fit is None or len(ys) < 4:
            return ConeFit(math.nan, math.nan, math.nan, math.nan, math.nan, int(len(ys)),
                           edges)
        m, dm = fit["slope"], fit["slope_error"]  # m = 1 / tan(beta)
        # beta >= 90 deg (m <= 0: sides vertical or closing upwards) is kept, so that a
        # near-vertical cone is not biased low by dropping its noisy side; the walls then
        # never truncate it and H_beta is undefined
        beta = math.atan2(1.0, m)
        d_beta = dm / (1.0 + m * m)
        half = 0.5 * (cell[1] - cell[0] - length)
        h_beta, h_err = (half / m, half * dm / (m * m)) if m > 0 else (math.nan, math.nan)
        return ConeFit(math.degrees(beta), math.degrees(d_beta), h_beta, h_err,
                       fit["intercept"], int(len(ys)), edges)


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
        from ..plots.report import cone_angle_axes

        return cone_angle_axes(ax, self)


class ConeBins:
    """The cone of a pull-off from v* maps averaged over bins of intruder height (single
    frames are too noisy: the mobilised region flickers with each event). angle: the
    ConeAngle that fits each bin's map (default ConeAngle())."""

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
        surfaces = [None] * len(v_star) if surfaces is None else surfaces
        fits = [self.angle.compute(v, x, y, x_c=0.0, y_top=y_top, length=length, cell=cell,
                                   surface=s) for v, s in zip(v_star, surfaces)]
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
        half = 0.5 * gap
        return beta, err, half * t, half * math.radians(err) * (1 + t * t), len(ok)
