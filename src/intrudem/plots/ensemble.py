"""The ensemble's figures: curves against H with their bands over beds, the headline
numbers member by member and against each swept parameter with their intervals."""
from __future__ import annotations

import math
import textwrap
import warnings
from pathlib import Path

import numpy as np

from .common import figure, panel_grid, save
from ..units import MM

CM2 = 1e4  # m^2 -> cm^2
# fewer beds than this: no interval band (a t interval on 2 or 3 beds spans several
# standard deviations, often through a physical bound); their own curves instead
MIN_BAND = 4
BETA_BOUNDS = (0.0, 90.0)  # [deg]: the band of the cone angle drawn within these


def headline_bounds(quantity: str, unit: str) -> tuple[float, float]:
    """The physical bounds of a headline number (in its unit) that its drawn interval is
    clipped to: slopes (a unit "... per ..."), the dilatancy and the depth where the
    fluctuations' line reaches zero (above the surface: negative) have none; angles lie
    in BETA_BOUNDS, shares and mobilisations (unit 1, the coordination number aside) in
    [0, 1], every other number (forces, counts, lengths, areas, frequencies) is >= 0."""
    if " per " in unit or unit == "%" or quantity == "top layer: fluctuations vanish":
        return (-math.inf, math.inf)
    if unit == "deg":
        return BETA_BOUNDS
    if unit == "1" and not quantity.startswith("coordination number"):
        return (0.0, 1.0)
    return (0.0, math.inf)


def _clipped_error(m, lo, hi, bounds):
    """Error bar lengths (2, ...) of mean m with interval [lo, hi] drawn within bounds."""
    lo, hi = np.clip(lo, *bounds), np.clip(hi, *bounds)
    return np.vstack([np.atleast_1d(m - lo), np.atleast_1d(hi - m)])
COLOURS = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"]


def _label(result, p: int) -> str:
    values = result.point_values(p)
    return ", ".join(f"{k.split('.')[-1]} = {v:g}" if isinstance(v, float) else
                     f"{k.split('.')[-1]} = {v}" for k, v in values.items()) or "all beds"


def _band(ax, result, name: str, x, scale: float, members: bool,
          bounds: tuple[float, float] = (-math.inf, math.inf)):
    """Mean of `name` per point with its band or beds (point_band)."""
    for p in range(len(result.dataset.point)):
        point_band(ax, result.dataset, name, p, x, scale, members, bounds,
                   COLOURS[p % len(COLOURS)], _label(result, p))


def point_band(ax, ds, name: str, p: int, x, scale: float, members: bool,
               bounds: tuple[float, float], colour, label: str) -> int:
    """Point p's mean of `name` over beds (ds: an ensemble.nc dataset) against x; its
    interval as a band where it rests on MIN_BAND beds or more, clipped to the
    quantity's physical `bounds` (in the plotted unit); the beds thin (always with fewer
    beds: the beds themselves are then the spread shown). Returns the number of beds."""
    n = int(np.nanmax(ds[f"{name}_n"].values[p])) if ds[f"{name}_n"].size else 0
    if members or n < MIN_BAND:
        for m in np.flatnonzero(ds.member_point.values == p):
            ax.plot(x, ds[name].values[m] * scale, color=colour, lw=0.5, alpha=0.55)
    ax.plot(x, ds[f"{name}_mean"].values[p] * scale, color=colour, lw=1.6,
            label=f"{label} (mean of {n} bed{'s' if n != 1 else ''})")
    if n >= MIN_BAND:
        lo = np.clip(ds[f"{name}_ci_low"].values[p] * scale, *bounds)
        hi = np.clip(ds[f"{name}_ci_high"].values[p] * scale, *bounds)
        ax.fill_between(x, lo, hi, color=colour, alpha=0.25, lw=0)
    return n


def _band_note(ds) -> str:
    return (f"band: {100 * ds.attrs['confidence']:g} % interval over {MIN_BAND} or more "
            f"beds, within the physical bounds; thin: each bed")


def drag_force(result, path) -> list[Path]:
    ds = result.dataset
    fig = figure(figsize=(8, 4.5))
    ax = fig.add_subplot()
    _band(ax, result, "drag_force", ds.H.values * MM, 1.0, members=True,
          bounds=(0.0, math.inf))
    ax.set(xlabel="intruder height H [mm]", ylabel="drag force F [N/m]")
    ax.set_title("F(H): mean per 1 mm of H over beds; " + _band_note(ds), fontsize=9)
    ax.legend(fontsize=8)
    return save(fig, path)


def height_curves(result, path) -> list[Path]:
    """beta (loading frames) and the three zone areas against H."""
    ds = result.dataset
    fig = figure(figsize=(10, 7))
    axs = fig.subplots(2, 2, sharex=True).ravel()
    x = ds.H_bin.values * MM
    area = (0.0, math.inf)
    panels = [("beta", 1.0, "cone angle beta [deg] (loading frames, median per bin)",
               BETA_BOUNDS),
              ("slow_area", CM2, "slow zone area [cm$^2$]", area),
              ("intermediate_area", CM2, "intermediate zone area [cm$^2$]", area),
              ("fast_area", CM2, "fast zone area [cm$^2$]", area)]
    for ax, (name, scale, ylabel, bounds) in zip(axs, panels):
        _band(ax, result, name, x, scale, members=True, bounds=bounds)
        ax.set(ylabel=ylabel)
    for ax in axs[2:]:
        ax.set_xlabel("intruder height H [mm]")
    axs[0].legend(fontsize=7)
    fig.suptitle(f"against H, {(ds.H_bin.values[1] - ds.H_bin.values[0]) * MM:.3g} mm "
                 "bins: mean over beds; " + _band_note(ds), fontsize=9)
    return save(fig, path)


def _grid(n: int, title_room: float = 0.5):
    cols = min(5, n)
    rows = math.ceil(n / cols)
    fig, axs = panel_grid(rows, cols, 2.6, 2.1, title_room)
    for ax in axs[n:]:
        ax.set_visible(False)
    return fig, axs


def _title(ax, ds, j: int) -> None:
    """The quantity and its unit over panel `ax`, wrapped: the longest names (a zone's
    area by phase) would run into the neighbouring panels' titles."""
    ax.set_title(textwrap.fill(f"{ds.quantity.values[j]} [{ds.unit.values[j]}]", 34),
                 fontsize=7)


def members(result, path) -> list[Path]:
    """Each headline number: the members' values (dots) and the mean with its interval
    (bar), per point."""
    ds = result.dataset
    q = ds.quantity.values
    fig, axs = _grid(len(q))
    for j, ax in enumerate(axs[:len(q)]):
        bounds = headline_bounds(str(q[j]), str(ds.unit.values[j]))
        for p in range(len(ds.point)):
            colour = COLOURS[p % len(COLOURS)]
            v = ds.value.values[ds.member_point.values == p, j]
            ax.plot(np.full(len(v), p) + np.linspace(-0.15, 0.15, len(v)), v, ".",
                    color=colour, ms=4)
            m, lo, hi = (ds[s].values[p, j] for s in ("mean", "ci_low", "ci_high"))
            if np.isfinite(m):
                err = (_clipped_error(m, lo, hi, bounds)
                       if np.isfinite(lo) and len(v) >= MIN_BAND else None)
                ax.errorbar([p + 0.3], [m], yerr=err, fmt="s", color="k", ms=3,
                            capsize=2)
        _title(ax, ds, j)
        ax.set_xticks(range(len(ds.point)))
        ax.set_xticklabels([_label(result, p) for p in range(len(ds.point))], fontsize=5,
                           rotation=30, ha="right")  # side by side they overlap
        ax.tick_params(labelsize=6)
    fig.suptitle(f"headline numbers per bed (dots) and their mean (black), with its "
                 f"{100 * ds.attrs['confidence']:g} % interval where {MIN_BAND} or more beds "
                 "give it, within the number's physical bounds")
    return save(fig, path)


def against(result, key: str, path) -> list[Path]:
    """Each headline number against the swept `key`, with the interval over beds."""
    ds = result.dataset
    q = ds.quantity.values
    x = np.asarray(ds[key].values)
    numeric = np.issubdtype(x.dtype, np.number)
    # a parameter over decades (a stiffness) reads on a log axis
    log = numeric and np.all(x > 0) and x.max() > 10 * x.min()
    fig, axs = _grid(len(q))
    others = [k for k in result.keys if k != key]
    groups = {}
    for p in range(len(ds.point)):
        groups.setdefault(tuple(ds[k].values[p].item() for k in others), []).append(p)
    for j, ax in enumerate(axs[:len(q)]):
        for g, (rest, ps) in enumerate(groups.items()):
            ps = sorted(ps, key=lambda p: x[p] if numeric else str(x[p]))
            xs = x[ps] if numeric else np.arange(len(ps))
            m, lo, hi = (ds[s].values[ps, j] for s in ("mean", "ci_low", "ci_high"))
            n = np.array([np.sum(ds.member_point.values == p) for p in ps])
            err = _clipped_error(m, lo, hi, headline_bounds(str(q[j]), str(ds.unit.values[j])))
            err = np.where(np.isfinite(err) & (n >= MIN_BAND), err, 0.0)
            for xp, p in zip(xs, ps):  # the beds themselves
                v = ds.value.values[ds.member_point.values == p, j]
                ax.plot(np.full(len(v), xp), v, ".", ms=2.5, alpha=0.6,
                        color=COLOURS[g % len(COLOURS)])
            label = ", ".join(f"{k.split('.')[-1]} = {v}" for k, v in zip(others, rest))
            ax.errorbar(xs, m, yerr=err, fmt="o-", ms=3, capsize=2, lw=0.8,
                        color=COLOURS[g % len(COLOURS)], label=label or None)
            if not numeric:
                ax.set_xticks(xs)
                ax.set_xticklabels([str(x[p]) for p in ps], fontsize=6)
        _title(ax, ds, j)
        ax.tick_params(labelsize=6)
        if log:
            ax.set_xscale("log")
    fig.supxlabel(key, fontsize=8)  # every panel shares it
    if others:
        axs[0].legend(fontsize=5)
    fig.suptitle(f"headline numbers against {key}: each bed (dots), the mean over beds "
                 f"and its {100 * ds.attrs['confidence']:g} % interval where {MIN_BAND} or "
                 "more beds give it, within the number's physical bounds")
    return save(fig, path)


def draw(result, out: Path, paired=None) -> list[Path]:
    """Every figure into OUT (PNG and SVG); returns the PNG paths. paired: the
    arguments of drag_differences after `path` and `result` (None: no such figure)."""
    out = Path(out)
    paths = drag_force(result, out / "drag_force")[:1]
    if paired is not None:
        paths += drag_differences(out / "drag_differences", result, *paired)[:1]
    paths += height_curves(result, out / "height_curves")[:1]
    paths += members(result, out / "members")[:1]
    for key in result.keys:  # a key at one value (an ensemble of one point): no axis
        if len(set(result.dataset[key].values.tolist())) > 1:
            paths += against(result, key, out / f"against_{key.replace('.', '_')}")[:1]
    return paths


def paired_differences(path, levels, quantities, units, reference, diff, half, verdict,
                       tolerance: float) -> list[Path]:
    """The stiffness study's comparisons as its verdicts make them: per quantity, the
    difference of each level from the reference d (levels (P,) [N/m]; diff, half
    (P, Q), in the quantity's unit) and its half-width h_d, both as a share of the
    reference's |mean| (reference (Q,)), with the tolerance (+-tolerance) shaded and
    each level's verdict (P, Q) as its marker. Returns the PNG and SVG paths."""
    levels = np.asarray(levels, dtype=float)
    fig, axs = _grid(len(quantities), title_room=0.7)  # a title of two lines
    marker = {"converged": ("o", "#2e7d32"), "not converged": ("X", "#c62828"),
              "not shown": ("s", "0.55"), "reference": ("*", "k")}
    for j, ax in enumerate(axs[:len(quantities)]):
        scale = 100.0 / abs(reference[j]) if reference[j] else math.nan
        ax.axhspan(-100 * tolerance, 100 * tolerance, color="#c8e6c9", alpha=0.6, lw=0)
        ax.axhline(0.0, color="0.4", lw=0.6)
        for p, kn in enumerate(levels):
            sym, colour = marker.get(str(verdict[p, j]), ("o", "0.3"))
            d, h = diff[p, j] * scale, half[p, j] * scale
            if str(verdict[p, j]) == "reference":
                ax.plot([kn], [0.0], sym, color=colour, ms=6)
                continue
            if np.isfinite(d):
                ax.errorbar([kn], [d], yerr=[[h if np.isfinite(h) else 0.0]] * 2,
                            fmt=sym, color=colour, ms=4, capsize=2, lw=0.8)
        ax.set_xscale("log")
        ax.set_title(textwrap.fill(f"{quantities[j]} [{units[j]}]", 34), fontsize=7)
        ax.tick_params(labelsize=6)
    fig.supxlabel("contact stiffness k_n [N/m]", fontsize=8)
    # no supylabel: beside the first column's tick labels it would overlap them
    fig.suptitle("paired differences d from the reference and their 95 % half-widths h_d, "
                 "as the verdicts use them, in % of the reference's |mean| (the unit in a "
                 f"panel's title is the number's own)\nshaded: +-{100 * tolerance:g} %; "
                 "circle converged, cross not converged, square not shown", fontsize=8)
    return save(fig, path)


def _nanmean(a, axis=None):
    """np.nanmean where an H bin beyond every bed's travel stays NaN without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


def drag_differences(path, result, ref: int, centres, differences,
                     bin: float) -> list[Path]:
    """F(H) of the ensemble's point `ref`: above, its beds (thin) and their mean; below,
    each other point's paired difference from it, bed by bed (thin: the same seed at
    both points) and their mean. centres (B,) [m] and differences {point: (pairs, B)
    [N/m]}: `study.ensemble.paired_drag_differences`, in bins of `bin` [m] of H.
    Returns the PNG and SVG paths."""
    ds = result.dataset
    fig = figure(figsize=(8, 6.5))
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(1.2, 1))
    h, drag = np.asarray(ds.H.values, dtype=float), ds.drag_force.values
    reference_members = np.flatnonzero(ds.member_point.values == ref)
    for m in reference_members:
        top.plot(h * MM, drag[m], color="k", lw=0.5, alpha=0.5)
    top.plot(h * MM, _nanmean(drag[reference_members], axis=0), color="k", lw=1.6,
             label=f"{_label(result, ref)}: mean of {len(reference_members)} beds "
                   "(thin: each bed)")
    top.set(ylabel="drag force F [N/m]")
    top.set_ylim(bottom=0.0)
    top.legend(fontsize=8)
    x = np.asarray(centres, dtype=float) * MM
    for p, diffs in differences.items():
        colour = COLOURS[p % len(COLOURS)]
        for d in diffs:
            bottom.plot(x, d, color=colour, lw=0.5, alpha=0.5)
        bottom.plot(x, _nanmean(diffs, axis=0), color=colour, lw=1.6,
                    label=f"{_label(result, p)}: mean of {len(diffs)} paired beds")
    bottom.axhline(0.0, color="0.4", lw=0.6)
    bottom.set(xlabel="intruder height H [mm]",
               ylabel=f"F - F(reference) [N/m]\n(same bed, {bin * MM:g} mm bins)")
    bottom.legend(fontsize=7)
    return save(fig, path)
