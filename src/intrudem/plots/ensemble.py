"""The ensemble's figures: curves against H with their bands over beds, the headline
numbers member by member and against each swept parameter with their intervals."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from .common import figure, save
from ..units import MM

CM2 = 1e4  # m^2 -> cm^2
COLOURS = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"]


def _label(result, p: int) -> str:
    values = result.point_values(p)
    return ", ".join(f"{k.split('.')[-1]} = {v:g}" if isinstance(v, float) else
                     f"{k.split('.')[-1]} = {v}" for k, v in values.items()) or "all beds"


def _band(ax, result, name: str, x, scale: float, members: bool):
    """Mean of `name` per point with its interval as a band; members thin."""
    ds = result.dataset
    prefix = f"{name}_"
    for p in range(len(ds.point)):
        colour = COLOURS[p % len(COLOURS)]
        if members:
            for m in np.flatnonzero(ds.member_point.values == p):
                ax.plot(x, ds[name].values[m] * scale, color=colour, lw=0.4, alpha=0.35)
        n = int(np.nanmax(ds[f"{prefix}n"].values[p])) if ds[f"{prefix}n"].size else 0
        ax.plot(x, ds[f"{prefix}mean"].values[p] * scale, color=colour, lw=1.6,
                label=f"{_label(result, p)} (mean of {n} beds)")
        ax.fill_between(x, ds[f"{prefix}ci_low"].values[p] * scale,
                        ds[f"{prefix}ci_high"].values[p] * scale, color=colour, alpha=0.25,
                        lw=0)


def drag_force(result, path) -> list[Path]:
    ds = result.dataset
    fig = figure(figsize=(8, 4.5))
    ax = fig.add_subplot()
    _band(ax, result, "drag_force", ds.H.values * MM, 1.0, members=True)
    ax.set(xlabel="intruder height H [mm]", ylabel="drag force F [N/m]",
           title=f"F(H): mean per 1 mm of H over beds, band: "
                 f"{100 * ds.attrs['confidence']:g} % interval; thin: each bed")
    ax.legend(fontsize=8)
    return save(fig, path)


def height_curves(result, path) -> list[Path]:
    """beta (loading frames) and the three zone areas against H."""
    ds = result.dataset
    fig = figure(figsize=(10, 7))
    axs = fig.subplots(2, 2, sharex=True).ravel()
    x = ds.H_bin.values * MM
    panels = [("beta", 1.0, "cone angle beta [deg] (loading frames, median per bin)"),
              ("slow_area", CM2, "slow zone area [cm$^2$]"),
              ("intermediate_area", CM2, "intermediate zone area [cm$^2$]"),
              ("fast_area", CM2, "fast zone area [cm$^2$]")]
    for ax, (name, scale, ylabel) in zip(axs, panels):
        _band(ax, result, name, x, scale, members=True)
        ax.set(ylabel=ylabel)
    for ax in axs[2:]:
        ax.set_xlabel("intruder height H [mm]")
    axs[0].legend(fontsize=7)
    fig.suptitle(f"against H, {ds.H_bin.values[1] - ds.H_bin.values[0]:.3g} m bins: mean "
                 f"over beds and {100 * ds.attrs['confidence']:g} % interval")
    return save(fig, path)


def _grid(n: int):
    cols = min(5, n)
    rows = math.ceil(n / cols)
    fig = figure(figsize=(2.6 * cols, 2.1 * rows))
    axs = np.atleast_1d(fig.subplots(rows, cols)).ravel()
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
        for p in range(len(ds.point)):
            colour = COLOURS[p % len(COLOURS)]
            v = ds.value.values[ds.member_point.values == p, j]
            ax.plot(np.full(len(v), p) + np.linspace(-0.15, 0.15, len(v)), v, ".",
                    color=colour, ms=4)
            m, lo, hi = (ds[s].values[p, j] for s in ("mean", "ci_low", "ci_high"))
            if np.isfinite(m):
                err = [[m - lo], [hi - m]] if np.isfinite(lo) else None
                ax.errorbar([p + 0.3], [m], yerr=err, fmt="s", color="k", ms=3,
                            capsize=2)
        _title(ax, ds, j)
        ax.set_xticks(range(len(ds.point)))
        ax.set_xticklabels([_label(result, p) for p in range(len(ds.point))], fontsize=5)
        ax.tick_params(labelsize=6)
    fig.suptitle(f"headline numbers per bed (dots) and their mean with its "
                 f"{100 * ds.attrs['confidence']:g} % interval (black)")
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
            err = np.vstack([m - lo, hi - m])
            err = np.where(np.isfinite(err), err, 0.0)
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
    fig.suptitle(f"headline numbers against {key}: mean over beds and "
                 f"{100 * ds.attrs['confidence']:g} % interval")
    return save(fig, path)


def draw(result, out: Path) -> list[Path]:
    """Every figure into OUT (PNG and SVG); returns the PNG paths."""
    out = Path(out)
    paths = drag_force(result, out / "drag_force")[:1]
    paths += height_curves(result, out / "height_curves")[:1]
    paths += members(result, out / "members")[:1]
    for key in result.keys:
        paths += against(result, key, out / f"against_{key.replace('.', '_')}")[:1]
    return paths
