"""The study's numbers that are not single analysis results but read from the report's
groups: the force-depth slope of the top layer, the zone areas by phase, the friction
with the intruder deeper and shallower than H_beta, the threshold-free measures of the
fluctuations and the three top layers, the percolation height (docs/validation.md).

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
from ..analysis.fluctuations import Fluctuations, fluctuations_of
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
                             "below the surface), weighted by frames"
                             if math.isfinite(split) else
                             "not measured: no H_beta (no cone angle)"))
    rows += zone_growth_rows(groups, thresholds)
    rows += fluctuation_rows(groups)
    by = (groups.get("percolation") or {}).get("by_height")
    if by:
        rows.append(("percolation height", percolation_height(by) * MM, None, "mm",
                     "H where the share of frames with a strong chain to a wall falls "
                     "through 1/2 (linear between height bins)"))
    return rows


def zone_growth_rows(groups: dict, thresholds=THRESHOLDS) -> list[tuple]:
    """How each zone's area grows with H: the slope [cm^2 per mm] of a straight line
    through its per-frame area against the frame's H (summary.json's series)."""
    series = groups.get("series") or {}
    h = series.get("frame_height [m]")
    rows = []
    for zone, label in zone_labels(thresholds).items():
        area = series.get(f"zones_{zone}_area")
        if h is None or area is None:
            continue
        x = np.asarray(h, dtype=float)
        y = np.asarray([math.nan if v is None else v for v in area], dtype=float)
        ok = np.isfinite(x) & np.isfinite(y)
        if ok.sum() < 3:
            continue
        slope = float(np.polyfit(x[ok], y[ok], 1)[0])  # [m^2 / m]
        rows.append((f"growth of the {label} zone area with H", slope * 1e4 / MM, None,
                     "cm^2 per mm", "slope of a straight line through the area of each "
                     "frame against H"))
    return rows


def fluctuation_rows(groups: dict) -> list[tuple]:
    """Rows of the threshold-free measures and the three top layers, from the groups
    "fluctuations" and "top_layers" (FluctuationResult and TopLayerResult as dicts)."""
    fl, tl = groups.get("fluctuations") or {}, groups.get("top_layers") or {}
    # a summary written before these analyses had them computed with the defaults
    par = ((groups.get("parameters") or {}).get("fluctuations")
           or Fluctuations().parameters())
    rows = []
    if fl:
        freq = _get(fl, "peak_frequency")
        red = "; at the longest wavelength resolved: no scale of its own" \
            if fl.get("at_bound") else ""
        fit = fl.get("amplitude_fit") or {}
        rows += [
            ("fluctuation wavelength", _get(fl, "peak_wavelength") * MM, None, "mm",
             "peak of k S(k) of F/<F> - 1 against travel (Welch, Hann segments of "
             f"{_mm(_get(par, 'segment [m]'))} mm, 50 % overlap); "
             f"{_num(freq)} Hz at the run's velocity" + red),
            ("fluctuation frequency", freq, None, "Hz", "V / the fluctuation wavelength"),
            ("force autocorrelation length", _get(fl, "correlation_length") * MM, None, "mm",
             "lag where the autocorrelation of F/<F> - 1 falls below 1/e; below 0 at "
             f"{_mm(_get(fl, 'zero_crossing_length'))} mm"),
            ("relative force fluctuation", _get(fl, "relative_std"), None, "1",
             "standard deviation of F/<F> - 1, <F> the running mean"),
            ("change of the fluctuation amplitude with H", _get(fit, "slope") / MM,
             _get(fit, "slope_error") / MM, "N/m per mm",
             f"std of F - <F> in windows of {_mm(_get(par, 'window [m]'))} mm against H, "
             "fitted over the upper bed; error: fit")]
    if tl:
        rows += [
            ("top layer: fluctuations vanish", _get(tl, "amplitude") * MM, None, "mm",
             "depth where the amplitude's fit reaches zero; spread over its windows "
             f"{_mm(_spread(tl, 'amplitude_depths'))} mm"),
            ("top layer: fluctuations vanish, spread over the window",
             _spread(tl, "amplitude_depths") * MM, None, "mm",
             "max - min of the depth where the amplitude's fit reaches zero, windows "
             + ", ".join(f"{x * MM:g}" for x in tl.get("amplitude_windows") or []) + " mm"),
            ("top layer: last event, spread over the fraction",
             _spread(tl, "event_depths") * MM, None, "mm",
             "max - min of the depth above the last event, fractions "
             + ", ".join(f"{x:g}" for x in tl.get("event_fractions") or [])),
            ("top layer: no strong chain to a wall", _get(tl, "chains") * MM, None, "mm",
             "depth above which fewer than half the frames have a strong chain from the "
             f"intruder to a wall; spread over levels 1/4-3/4 "
             f"{_mm(_spread(tl, 'chain_depths'))} mm"),
            ("top layer: no strong chain to a wall, spread over the share",
             _spread(tl, "chain_depths") * MM, None, "mm",
             "max - min of the depth above which fewer than that share of the frames "
             "have a strong chain to a wall, shares "
             + ", ".join(f"{x:g}" for x in tl.get("chain_levels") or []))]
    return rows


def fluctuation_groups(summary: dict, height, force) -> dict:
    """The groups "fluctuations" and "top_layers" of a summary.json that lacks them,
    computed from the member's drag force (height, force (K,) [m], [N/m]) and the
    summary's free surface, initial peak, frames' percolation: the report's own
    definitions (analysis.fluctuations_of), for runs reported before them."""
    d, run = summary.get("drag") or {}, summary.get("run") or {}
    series = summary.get("series") or {}
    if d.get("free_surface_height") is None or run.get("d_mean [m]") is None:
        return {}
    fl, tl, _ = fluctuations_of(
        height, force, surface=d["free_surface_height"], d_mean=run["d_mean [m]"],
        start_height=d.get("initial_peak_height"), velocity=run.get("velocity [m/s]"),
        frame_height=series.get("frame_height [m]"), percolates=series.get("percolates"))
    return {} if fl is None else {"fluctuations": fl.to_dict(), "top_layers": tl.to_dict()}


def with_fluctuation_groups(summary: dict, height=None, force=None) -> dict:
    """`summary`, with the groups "fluctuations" and "top_layers" computed from the
    member's drag force (height, force (K,) [m], [N/m]; `fluctuation_groups`) where it
    lacks them and the force is given."""
    if "fluctuations" in summary or height is None or force is None:
        return summary
    return {**summary, **fluctuation_groups(summary, height, force)}


def study_numbers(summary: dict, height=None, force=None) -> list[dict]:
    """The headline rows of a summary.json (dicts: quantity, value, error, unit, note),
    with the derived rows that an older summary lacks; with the member's drag force
    (height, force), the threshold-free measures too (`fluctuation_groups`)."""
    rows = list(summary.get("headline", []))
    have = {r["quantity"] for r in rows}
    thresholds = ((summary.get("parameters") or {}).get("zones") or {}).get(
        "thresholds [v*]", THRESHOLDS)
    groups = with_fluctuation_groups(summary, height, force)
    rows += [dict(zip(("quantity", "value", "error", "unit", "note"), r))
             for r in derived_rows(groups, thresholds) if r[0] not in have]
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


def _num(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x:.3g}"


def _spread(group: dict, key: str) -> float:
    """max - min of the finite values of a list (NaN below two)."""
    v = np.asarray([math.nan if x is None else x for x in group.get(key) or []], dtype=float)
    v = v[np.isfinite(v)]
    return float(v.max() - v.min()) if len(v) >= 2 else math.nan


__all__ = ["derived_rows", "fluctuation_groups", "fluctuation_rows", "percolation_height",
           "study_numbers", "with_fluctuation_groups"]
