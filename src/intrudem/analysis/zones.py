"""Mobility zones of v* maps (per frame: MobilityZones; per loading/rupture phase against
H: ZonesByPhase), and the bed's free surface and solid fraction (docs/model.md#analyses;
the mobilised cone is in cone.py)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError
from ..fields.surface import column_tops, free_surface
from .bins import PHASES, check_bins, check_phase_labels, groups, height_bins
from .result import Result, clean, nan_mean
from ..plots.phases import zone_phase_axes
from ..plots.report import series_axes

ZONES = ("slow", "intermediate", "fast")  # v* below, between and above the thresholds
THRESHOLDS = (0.25, 0.75)  # the v* zone limits of docs/model.md#analyses (low, high)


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


def zone_labels(thresholds=THRESHOLDS) -> dict[str, str]:
    """Each zone's name with its v* range: {"slow": "slow (v* < 0.25)", ...}."""
    low, high = thresholds
    return {"slow": f"slow (v* < {low:g})", "intermediate": f"intermediate ({low:g}-"
            f"{high:g})", "fast": f"fast (v* > {high:g})"}


def zone_masks(v_star: np.ndarray, thresholds=THRESHOLDS) -> dict[str, np.ndarray]:
    """Boolean maps of v* < low, low <= v* <= high and v* > high (NaN in none)."""
    low, high = zone_thresholds(thresholds)
    return {"slow": v_star < low, "intermediate": (v_star >= low) & (v_star <= high),
            "fast": v_star > high}


@dataclasses.dataclass
class ZoneResult(Result):
    """Per zone its area [m^2] and share of the bed's area, and the bed's area [m^2]:
    arrays over the maps' leading dims (one value per frame in the report)."""

    slow_area: np.ndarray
    slow_fraction: np.ndarray
    intermediate_area: np.ndarray
    intermediate_fraction: np.ndarray
    fast_area: np.ndarray
    fast_fraction: np.ndarray
    bed_area: np.ndarray
    thresholds: tuple[float, float] = THRESHOLDS

    UNITS = {**{f"{z}_{q}": u for z in ZONES for q, u in (("fraction", "1"),
                                                           ("area", "m^2"))},
             "bed_area": "m^2"}
    HIDDEN = ("thresholds",)

    def to_dict(self) -> dict:
        """Means over the frames, NaN-free ones (summary.json's zones group)."""
        return {name: nan_mean(getattr(self, name)) for name in self.UNITS}

    @classmethod
    def concatenate(cls, parts: list["ZoneResult"]) -> "ZoneResult":
        """One result over the frames of several (batches of frames)."""
        names = [f.name for f in dataclasses.fields(cls) if f.name != "thresholds"]
        return cls(**{n: np.concatenate([np.atleast_1d(getattr(p, n)) for p in parts])
                      for n in names}, thresholds=parts[0].thresholds)

    def labels(self) -> dict[str, str]:
        """Each zone's name with its v* range, for legends."""
        return zone_labels(self.thresholds)

    def plot(self, ax=None, height=None, area: str = "the bed's area"):
        """The zones' shares of `area` (what the maps cover: the bed's, or the area PIV
        measures) against H [mm] (height (n,) [m]; the frame index without it); returns
        the axes (a new Figure's when ax is None)."""
        x = np.arange(len(np.atleast_1d(self.bed_area))) if height is None else height
        return series_axes(ax, x, [(label, getattr(self, f"{z}_fraction")) for z, label
                                   in self.labels().items()],
                           f"share of {area}", height=height is not None)


class MobilityZones:
    """Areas of the three v* zones inside the bed.

    thresholds (low, high): the zone limits (default 0.25 and 0.75); phi_min: a node
    belongs to the bed when the coarse-grained solid fraction there is above it (this
    leaves out the air above the free surface and the cavity under the intruder)."""

    def __init__(self, thresholds=THRESHOLDS, phi_min: float = 0.3):
        self.thresholds, self.phi_min = zone_thresholds(thresholds), float(phi_min)

    def compute(self, v_star: np.ndarray, solid_fraction: np.ndarray,
                dx: float) -> ZoneResult:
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
        return ZoneResult(**out, thresholds=self.thresholds)


@dataclasses.dataclass
class ZonePhaseResult(Result):
    """The zones per phase (PHASES) against the intruder's height H: values[name] (P, B)
    and overall[name] (P,) the `statistic` (mean or median over the frames of the phase
    in the bin, or in the whole pull-off) of each ZoneResult quantity (name in
    ZoneResult.UNITS: {zone}_area [m^2], {zone}_fraction [1], bed_area [m^2]); frames
    (P, B) and frames_phase (P,): the frames counted; bin_edges (B+1,), bin_heights
    (B,) [m]."""

    values: dict
    overall: dict
    frames: np.ndarray
    frames_phase: np.ndarray
    bin_edges: np.ndarray
    bin_heights: np.ndarray
    statistic: str = "mean"
    thresholds: tuple[float, float] = THRESHOLDS
    phases: tuple = PHASES

    UNITS = {**{f"{p}.{k}": u for p in PHASES for k, u in ZoneResult.UNITS.items()},
             **{f"{p}.bin_{k}": u for p in PHASES for k, u in ZoneResult.UNITS.items()},
             **{f"{p}.{k}": "count" for p in PHASES for k in ("frames", "bin_frames")},
             "bin_edges": "m", "bin_heights": "m"}

    def to_dict(self) -> dict:
        """{phase: {name: overall, bin_name: [...], frames, bin_frames}, bin_edges,
        bin_heights, statistic}."""
        out = {}
        for p, phase in enumerate(self.phases):
            out[phase] = {**{k: v[p] for k, v in self.overall.items()},
                          **{f"bin_{k}": v[p] for k, v in self.values.items()},
                          "frames": self.frames_phase[p], "bin_frames": self.frames[p]}
        return clean({**out, "bin_edges": self.bin_edges, "bin_heights": self.bin_heights,
                      "statistic": self.statistic})

    def plot(self, ax=None):
        """The zones' shares of the bed's area against H [mm]: one colour per zone, one
        line style per phase; returns the axes (a new Figure's when ax is None)."""
        return zone_phase_axes(ax, self)


class ZonesByPhase:
    """MobilityZones' per-frame areas grouped by phase and binned against H.

    bins: the number of equal bins of H over the frames' heights, or their edges [m];
    statistic: "mean" (default: the three zones' fractions then still sum to one) or
    "median" over the frames."""

    STATISTICS = {"mean": np.nanmean, "median": np.nanmedian}

    def __init__(self, bins=5, statistic: str = "mean"):
        self.bins = check_bins(bins, "zones by phase")
        if statistic not in self.STATISTICS:
            raise IntrudemError(f"zones by phase: statistic must be mean or median, got "
                                f"{statistic!r}")
        self.statistic = statistic

    def compute(self, zones: ZoneResult, heights, phase_labels) -> ZonePhaseResult:
        """zones: MobilityZones' result over F frames (arrays (F,)); heights (F,) [m]:
        the intruder's height at each; phase_labels (F,): each frame's phase (PHASES).
        NaN frames (no bed) are left out of the statistic; NaN where no frame is left."""
        edges, index = height_bins(heights, self.bins, "zones by phase")
        labels = check_phase_labels(phase_labels, len(index), "zones by phase")
        series = {k: np.atleast_1d(np.asarray(getattr(zones, k), dtype=float))
                  for k in ZoneResult.UNITS}
        if any(v.shape != index.shape for v in series.values()):
            raise IntrudemError(f"zones by phase: zones must hold one value per frame "
                                f"({len(index)}) in each quantity")
        nb = len(edges) - 1
        values = {k: np.full((len(PHASES), nb), np.nan) for k in series}
        overall = {k: np.full(len(PHASES), np.nan) for k in series}
        frames, frames_phase = np.zeros((len(PHASES), nb), int), np.zeros(len(PHASES), int)
        stat = self.STATISTICS[self.statistic]
        for p, b, sel in groups(labels, index, nb):
            for k, v in series.items():
                x = v[sel]
                s = float(stat(x)) if np.isfinite(x).any() else math.nan
                if b is None:
                    overall[k][p] = s
                else:
                    values[k][p, b] = s
            if b is None:
                frames_phase[p] = int(sel.sum())
            else:
                frames[p, b] = int(sel.sum())
        return ZonePhaseResult(values, overall, frames, frames_phase, edges,
                               0.5 * (edges[:-1] + edges[1:]), self.statistic,
                               zones.thresholds)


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


@dataclasses.dataclass
class BedResult(Result):
    """The bed over the pull-off: free surface at the start [m], solid fraction at the
    start and the end, dilatancy phi_start / phi_end - 1 and its largest value."""

    free_surface: float
    solid_fraction: float
    solid_fraction_end: float
    dilatancy: float
    max_dilatancy: float

    UNITS = {"free_surface": "m", "solid_fraction": "1", "solid_fraction_end": "1",
             "dilatancy": "1", "max_dilatancy": "1"}

    @classmethod
    def from_frames(cls, free_surface: np.ndarray, solid_fraction: np.ndarray) -> "BedResult":
        """free_surface, solid_fraction (n,): bed_state of each frame, in order."""
        phi = np.asarray(solid_fraction, dtype=float)
        return cls(float(free_surface[0]), float(phi[0]), float(phi[-1]),
                   float(phi[0] / phi[-1] - 1), float(np.nanmax(phi[0] / phi - 1)))
