"""The study's numbers that are not single analysis results but read from the report's
groups: the force-depth slope of the top layer, the zone areas by phase, the friction
with the intruder deeper and shallower than H_beta, the percolation height
(docs/validation.md).

`derived_rows(groups, thresholds)` takes summary.json's groups (drag, zones_phase,
friction_height, percolation) and gives headline rows (quantity, value, error, unit,
note), lengths in mm; the report appends them to its headline, and
`study_numbers(summary)` adds them to the headline of a summary.json written before
they were there, so that the ensemble and the stiffness study read every run alike (a
group the older summary lacks gives no row).
"""
from __future__ import annotations

import math

import numpy as np

from ..analysis.bins import PHASES
from ..analysis.zones import THRESHOLDS, zone_labels
from ..units import MM


def derived_rows(groups: dict, thresholds=THRESHOLDS) -> list[tuple]:
    """Rows of the numbers read from `groups` (summary.json's dict or the report's own
    groups); a group that is missing (no contacts, no frames) gives no rows, a phase
    without frames NaN. thresholds: the zones' v* limits, for their labels."""
    rows = []
    fit = (groups.get("drag") or {}).get("top_layer_fit") or {}
    if fit:
        rows.append(("force-depth slope of the top layer", _get(fit, "slope") / MM,
                     _get(fit, "slope_error") / MM, "N/m per mm",
                     "F against depth below the surface above the last event; error: fit"))
    zp = groups.get("zones_phase") or {}
    for phase in PHASES:
        for zone, label in zone_labels(thresholds).items():
            if phase in zp:
                rows.append((f"{label} zone area, {phase} frames",
                             _get(zp[phase], f"{zone}_area") * 1e4, None, "cm^2",
                             f"mean over the {zp[phase].get('frames', 0)} {phase} frames"))
    fh = groups.get("friction_height") or {}
    if fh:
        # H_beta is a depth: the cone reaches the walls while the intruder lies deeper
        # than H_beta below the surface, i.e. below H = cone_surface_height
        split = _get(fh, "cone_surface_height")
        for where, label in (("bulk", "in the bulk"), ("walls", "at the walls")):
            for side, deeper in (("deeper", True), ("shallower", False)):
                rows.append((f"mean |mu*| {label}, intruder {side} than H_beta",
                             _split_mean(fh, f"mean_abs_mu_star_{where}", split, deeper),
                             None, "1",
                             f"height bins {'below' if deeper else 'above'} H = "
                             f"{_mm(split)} mm (H_beta = {_mm(_get(fh, 'H_beta'))} mm "
                             "below the surface), weighted by frames"))
    by = (groups.get("percolation") or {}).get("by_height")
    if by:
        rows.append(("percolation height", percolation_height(by) * MM, None, "mm",
                     "H where the share of frames with a strong chain to a wall falls "
                     "through 1/2 (linear between height bins)"))
    return rows


def study_numbers(summary: dict) -> list[dict]:
    """The headline rows of a summary.json (dicts: quantity, value, error, unit, note),
    with the derived rows that an older summary lacks."""
    rows = list(summary.get("headline", []))
    have = {r["quantity"] for r in rows}
    thresholds = ((summary.get("parameters") or {}).get("zones") or {}).get(
        "thresholds [v*]", THRESHOLDS)
    rows += [dict(zip(("quantity", "value", "error", "unit", "note"), r))
             for r in derived_rows(summary, thresholds) if r[0] not in have]
    return rows


def percolation_height(by_height: dict) -> float:
    """[m]: the highest H at which the share of frames that percolate falls through 1/2,
    linear between the bins' centres; NaN where it never does (always above or always
    below 1/2: the pull-off does not show where the network stops reaching the walls)."""
    h = np.asarray(by_height["H [m]"], dtype=float)
    p = np.asarray([math.nan if v is None else v for v in by_height["value"]], dtype=float)
    ok = np.isfinite(h) & np.isfinite(p)
    h, p = h[ok], p[ok]
    cross = np.flatnonzero((p[:-1] >= 0.5) & (p[1:] < 0.5))
    if not len(cross):
        return math.nan
    k = cross[-1]
    return float(h[k] + (p[k] - 0.5) / (p[k] - p[k + 1]) * (h[k + 1] - h[k]))


def _split_mean(fh: dict, key: str, split: float, below: bool) -> float:
    """Frame-weighted mean of the height bins of `key` whose centre lies below (or at
    and above) H = split [m]; NaN where none does."""
    h = np.asarray(fh["bin_heights"], dtype=float)
    v = np.asarray([math.nan if x is None else x for x in fh[key]], dtype=float)
    w = np.asarray(fh["frames"], dtype=float)
    sel = ((h < split) if below else (h >= split)) & np.isfinite(v) & (w > 0)
    return float(np.sum(v[sel] * w[sel]) / np.sum(w[sel])) if sel.any() else math.nan


def _get(d: dict, key: str) -> float:
    v = d.get(key)
    return math.nan if v is None else float(v)


def _mm(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x * MM:.3g}"


__all__ = ["derived_rows", "percolation_height", "study_numbers"]
