"""Per-frame values of a pull-off grouped by phase and binned against the intruder's
height H: what the cone, zone and friction statistics by phase share (cone.ConeByPhase,
zones.ZonesByPhase, contacts.FrictionByHeight).

Phase labels come from the loading/rupture labelling of the drag force (an input here):
one of PHASES per frame."""
from __future__ import annotations

import math

import numpy as np

from ..errors import IntrudemError

PHASES = ("loading", "rupture", "quiet")  # force builds, force drops, no events (top layer)

# [m]: the H bins of the curves against H (beta, the zones) of ensembles and of an
# experiment beside a run: a few bins over a pull-off, each with enough frames for a median
HEIGHT_BIN = 1e-2


def check_phase_labels(labels, frames: int, who: str) -> np.ndarray:
    """labels (F,) as an array of str; IntrudemError unless there are `frames` of them,
    each one of PHASES."""
    labels = np.asarray(labels, dtype=object)
    if labels.ndim != 1 or len(labels) != frames:
        raise IntrudemError(f"{who}: phase_labels must be one label per frame ({frames}), "
                            f"got shape {labels.shape}")
    bad = sorted({str(v) for v in labels if v not in PHASES})
    if bad:
        raise IntrudemError(f"{who}: phase labels must be one of {', '.join(PHASES)}, got "
                            f"{', '.join(bad)}")
    return labels.astype(str)


def check_bins(bins, who: str):
    """bins as given to the constructors: an integer >= 1 (equal bins over the frames'
    heights) or increasing edges [m] (at least two); IntrudemError otherwise."""
    if isinstance(bins, (int, np.integer)) and not isinstance(bins, bool):
        if bins < 1:
            raise IntrudemError(f"{who}: bins must be >= 1, got {bins}")
        return int(bins)
    try:
        edges = np.asarray(bins, dtype=float)
    except (TypeError, ValueError):
        edges = np.zeros(0)
    if edges.ndim != 1 or len(edges) < 2 or not np.all(np.isfinite(edges)) \
            or not np.all(np.diff(edges) > 0):
        raise IntrudemError(f"{who}: bins must be an integer >= 1 or increasing height "
                            f"edges [m], got {bins!r}")
    return edges


def height_bins(heights, bins, who: str) -> tuple[np.ndarray, np.ndarray]:
    """(edges (B+1,) [m], bin of each frame (F,), -1 outside): bins (from check_bins) of
    the heights (F,) [m]; bin b holds edges[b] <= H < edges[b+1], the last one its
    upper edge too."""
    h = np.asarray(heights, dtype=float)
    if h.ndim != 1 or not len(h) or not np.all(np.isfinite(h)):
        raise IntrudemError(f"{who}: heights must be finite, one per frame, got shape "
                            f"{h.shape}")
    if isinstance(bins, int):
        lo, hi = float(h.min()), float(h.max())
        edges = np.linspace(lo, hi if hi > lo else lo + 1e-9, bins + 1)
    else:
        edges = np.asarray(bins, dtype=float)
    index = np.searchsorted(edges, h, side="right") - 1
    index[h == edges[-1]] = len(edges) - 2
    index[(h < edges[0]) | (h > edges[-1])] = -1
    return edges, index


def binned_mean(heights, values, bins: int = 5) -> dict:
    """The mean of per-frame values (a share of frames for 0/1 values) in `bins` equal
    height bins: {"H [m]": bin centres (B,), "value": means (NaN for an empty bin),
    "frames": counts}."""
    return binned(heights, values, bins)


def binned(heights, values, bins, statistic=np.mean) -> dict:
    """`statistic` of the finite values (F,) in each height bin (an integer: equal bins
    over the heights [m]; or edges [m]): {"H [m]": bin centres (B,), "value" (B,) (NaN
    for a bin without values), "frames": the values counted per bin}."""
    bins = check_bins(bins, "binned values")
    edges, index = height_bins(heights, bins, "binned values")
    values = np.asarray(values, dtype=float)
    index = np.where(np.isfinite(values), index, -1)
    count = np.bincount(index[index >= 0], minlength=len(edges) - 1)
    return {"H [m]": 0.5 * (edges[1:] + edges[:-1]),
            "value": [float(statistic(values[index == b])) if c else math.nan
                      for b, c in enumerate(count)], "frames": [int(c) for c in count]}


def quartiles(values) -> tuple[float, float, float, int]:
    """(first quartile, median, third quartile, count) of the finite values; NaN and 0
    without any."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return math.nan, math.nan, math.nan, 0
    q1, q2, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return float(q1), float(q2), float(q3), int(len(v))


def groups(labels: np.ndarray, index: np.ndarray, bins: int):
    """(phase p, bin b or None for all bins, mask (F,)) for every phase and bin."""
    for p, phase in enumerate(PHASES):
        in_phase = labels == phase
        yield p, None, in_phase & (index >= 0)
        for b in range(bins):
            yield p, b, in_phase & (index == b)
