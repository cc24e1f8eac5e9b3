"""Mobility zones of v* maps, the mobilised cone above the intruder, and the bed's free
surface and solid fraction (MODEL.md 9)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import IntrudemError
from ..surface import column_tops, free_surface
from .drag import linear_fit

ZONES = ("slow", "intermediate", "fast")  # v* below, between and above the thresholds
THRESHOLDS = (0.25, 0.75)  # the v* zone limits of MODEL.md 9 (low, high)


def zone_thresholds(thresholds=THRESHOLDS, who: str = "zones") -> tuple[float, float]:
    """(low, high) as floats; raises IntrudemError unless 0 < low < high."""
    try:
        low, high = (float(t) for t in thresholds)
    except (TypeError, ValueError):
        raise IntrudemError(f"{who}: thresholds must be two numbers low, high, got "
                            f"{thresholds}") from None
    if not 0 < low < high:
        raise IntrudemError(f"{who}: thresholds must satisfy 0 < low < high, got "
                            f"{thresholds}")
    return low, high


def zone_masks(v_star: np.ndarray, thresholds=THRESHOLDS) -> dict[str, np.ndarray]:
    """Boolean maps of v* < low, low <= v* <= high and v* > high (NaN in none)."""
    low, high = zone_thresholds(thresholds)
    return {"slow": v_star < low, "intermediate": (v_star >= low) & (v_star <= high),
            "fast": v_star > high}


class MobilityZones:
    """Areas of the three v* zones inside the bed.

    thresholds (low, high): the zone limits (default 0.25 and 0.75); phi_min: a node
    belongs to the bed when the coarse-grained solid fraction there is above it (this
    leaves out the air above the free surface and the cavity under the intruder)."""

    def __init__(self, thresholds=THRESHOLDS, phi_min: float = 0.3):
        self.thresholds, self.phi_min = zone_thresholds(thresholds), float(phi_min)

    def compute(self, v_star: np.ndarray, solid_fraction: np.ndarray, dx: float) -> dict:
        """v_star, solid_fraction: (..., ny, nx) on a grid of spacing dx [m]. Returns
        per zone the area [m^2] and its fraction of the bed's area (arrays over the
        leading dims), and the bed area [m^2]."""
        bed = (np.asarray(solid_fraction) > self.phi_min) & np.isfinite(v_star)
        cell = dx * dx
        bed_area = bed.sum(axis=(-2, -1)) * cell
        out = {"bed_area": bed_area}
        for name, m in zone_masks(np.asarray(v_star), self.thresholds).items():
            area = (m & bed).sum(axis=(-2, -1)) * cell
            out[f"{name}_area"] = area
            out[f"{name}_fraction"] = np.where(bed_area > 0, area / np.maximum(bed_area, cell),
                                               np.nan)
        return out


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
                cell: tuple[float, float], surface: float | None = None) -> dict:
        """v_star (ny, nx) on coordinates x (nx,), y (ny,) [m] (lab frame); x_c [m]: the
        intruder's axis; y_top [m]: its top face; length [m]: L; cell (x0, x1) [m]: the
        side walls; surface [m]: the free surface. Returns beta_deg, beta_error_deg,
        H_beta [m], H_beta_error [m], offset s0 [m] and the number of edge points (NaN
        when fewer than 4 edges were found)."""
        ys, ss, _ = self.edges(np.asarray(v_star), np.asarray(x), np.asarray(y), x_c,
                               y_top, length, cell, surface)
        fit = linear_fit(ys, ss)
        if fit is None or len(ys) < 4:
            return {"beta_deg": math.nan, "beta_error_deg": math.nan, "H_beta": math.nan,
                    "H_beta_error": math.nan, "offset": math.nan, "points": int(len(ys))}
        m, dm = fit["slope"], fit["slope_error"]  # m = 1 / tan(beta)
        # beta >= 90 deg (m <= 0: sides vertical or closing upwards) is kept, so that a
        # near-vertical cone is not biased low by dropping its noisy side; the walls then
        # never truncate it and H_beta is undefined
        beta = math.atan2(1.0, m)
        d_beta = dm / (1.0 + m * m)
        half = 0.5 * (cell[1] - cell[0] - length)
        h_beta, h_err = (half / m, half * dm / (m * m)) if m > 0 else (math.nan, math.nan)
        return {"beta_deg": math.degrees(beta), "beta_error_deg": math.degrees(d_beta),
                "H_beta": h_beta, "H_beta_error": h_err,
                "offset": fit["intercept"], "points": int(len(ys))}


def surface_profile(position: np.ndarray, diameter: np.ndarray, cell: tuple[float, float],
                    width: float) -> tuple[np.ndarray, np.ndarray]:
    """The free surface as the highest disk top in columns of `width` [m] across the
    cell (x0, x1) [m]: column centres (n,) and heights (n,) [m] (NaN in empty columns)."""
    n = max(int((cell[1] - cell[0]) / width), 1)
    return column_tops(position, 0.5 * np.asarray(diameter), cell, n)


def bed_state(position, diameter, cell, d_mean, intruder_area: float = 0.0,
              intruder_y: float | None = None) -> dict:
    """free_surface [m]: mean of the surface profile (columns 2 d wide) more than 2 d
    from the walls; solid_fraction: disk area over the cell's area below that surface
    (less the intruder's when it is below it)."""
    columns = max(int((cell[1] - cell[0]) / (2 * d_mean)), 1)
    surface = free_surface(position, 0.5 * np.asarray(diameter), cell, columns,
                           margin=2 * d_mean)
    area = (cell[1] - cell[0]) * surface
    if intruder_y is not None and intruder_y < surface:
        area -= intruder_area
    return {"free_surface": surface,
            "solid_fraction": float(np.sum(0.25 * np.pi * np.asarray(diameter) ** 2) / area)}
