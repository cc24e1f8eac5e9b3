"""Statistics over the members of a sweep (docs/ensembles.md): every headline number of
the report, and the curves F(H), beta(H) and the zone areas against H, as mean, standard
deviation, standard error and a bootstrap confidence interval of the mean over beds, for
each combination of swept values (a `point`).

    result = Ensemble().compute("runs/my-sweep")    # the finished members
    result.write("runs/my-sweep/ensemble")          # ensemble.nc, ensemble.json, figures,
                                                    # ensemble.html

A member counts when its run is complete and its report/summary.json is there (written by
`intrudem sweep`, or `intrudem report`); the others are listed as unfinished, so that a
sweep still running can be summarised.
"""
from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.result import clean
from ..errors import IntrudemError, as_number, check_grid, check_positive, is_positive
from ..config.sweep import MANIFEST, from_manifest, matching
from .members import MemberData, pool, read_members, signature
from ..analysis import binned
from ..analysis.bins import HEIGHT_BIN
from ..analysis.zones import ZONES
from ..io.files import replacing
from ..io.netcdf import write_netcdf
from ..plots.ensemble import draw
from ..report.html import UNIT_SHOWN, embed, number, render
from ..report.numbers import study_numbers
from ..report.verdicts import FLAGGED, convergence_flags, status_of

# the curves against H: name -> (summary series of the value, of its heights, unit,
# statistic per height bin and member, (series of the frames' phases, the phase taken))
CURVES = {
    "beta": ("cone_frame_beta_deg", "cone_frame_height [m]", "deg", np.median,
             ("cone_frame_phase", "loading")),
    "slow_area": ("zones_slow_area", "frame_height [m]", "m^2", np.mean, None),
    "intermediate_area": ("zones_intermediate_area", "frame_height [m]", "m^2", np.mean,
                          None),
    "fast_area": ("zones_fast_area", "frame_height [m]", "m^2", np.mean, None),
    # the shares of the bed's area: what an experiment's PIV field is compared by
    **{f"{z}_fraction": (f"zones_{z}_fraction", "frame_height [m]", "1", np.mean, None)
       for z in ZONES},
}
STATS = ("mean", "std", "sem", "ci_low", "ci_high", "n")


INTERVALS = {"bootstrap": "bootstrap (BCa; percentile where BCa is undefined) of the mean "
                          "over beds",
             "t": "Student t interval of the mean over beds, mean +- t(n - 1) sem"}


PAIR_BIN = 5e-3  # [m] of H: the bins of the paired drag differences


def paired_drag_differences(height, drag, member_point, seeds, ref: int,
                            bin: float = PAIR_BIN) -> tuple[np.ndarray, dict]:
    """Each point's drag force minus the reference point's on the same seed, bed by bed,
    as means over bins of `bin` [m] of H: (bin centres (B,) [m], {point: (pairs, B)
    [N/m]}), points sharing no seed with `ref` left out. height (H,) [m]; drag
    (members, H) [N/m]; member_point, seeds (members,). The beds' own spread cancels in
    each difference: three beds a point show a change that bands over them would hide."""
    h = np.asarray(height, dtype=float)
    edges = np.arange(h.min() - 0.5 * (h[1] - h[0]), h.max() + bin, bin)
    point, seed = np.asarray(member_point), np.asarray(seeds)
    ref_of = {int(seed[m]): m for m in np.flatnonzero(point == ref)}
    out = {}
    for p in sorted(set(point.tolist()) - {ref}):
        pairs = [(m, ref_of[int(seed[m])]) for m in np.flatnonzero(point == p)
                 if int(seed[m]) in ref_of]
        if pairs:
            out[p] = np.array([binned(h, drag[m] - drag[r], edges)["value"]
                               for m, r in pairs])
    return 0.5 * (edges[1:] + edges[:-1]), out


def bed_statistics(x, confidence: float = 0.95, resamples: int = 9999,
                   seed: int = 0, interval: str = "bootstrap") -> dict[str, float]:
    """Over the finite values x (one per bed): mean, std (n - 1), sem = std / sqrt(n),
    the `confidence` interval of the mean, n. interval: "bootstrap" (BCa; the percentile
    interval where BCa is undefined) or "t" (Student: the one that keeps its coverage on
    two to five beds, where a bootstrap has too few distinct resamples). NaN where n is
    too small (1 value: no spread)."""
    from scipy.stats import bootstrap, t

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    out = dict.fromkeys(STATS, math.nan)
    out["n"] = n
    if n == 0:
        return out
    out["mean"] = float(x.mean())
    if n < 2:
        return out
    out["std"] = float(x.std(ddof=1))
    out["sem"] = out["std"] / math.sqrt(n)
    if interval == "t":
        half = float(t.ppf(0.5 + confidence / 2, n - 1)) * out["sem"]
        out["ci_low"], out["ci_high"] = out["mean"] - half, out["mean"] + half
        return out
    if np.ptp(x) == 0:  # all beds agree: no interval to resample
        out["ci_low"] = out["ci_high"] = out["mean"]
        return out
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # BCa on two or three beds: degenerate
            ci = bootstrap((x,), np.mean, confidence_level=confidence,
                           n_resamples=resamples, method=method,
                           random_state=np.random.default_rng(seed)).confidence_interval
        if np.isfinite(ci.low) and np.isfinite(ci.high):
            break
    out["ci_low"], out["ci_high"] = float(ci.low), float(ci.high)
    return out


class Ensemble:
    """Statistics over beds. confidence: of the interval; resamples: the bootstrap's
    samples (seeded: the same numbers every time); drag_bin [m]: the H bins of
    the mean drag force curve; height_bin [m]: those of beta and the zone areas;
    interval: "bootstrap" or "t" (see `bed_statistics`)."""

    def __init__(self, confidence: float = 0.95, resamples: int = 9999, seed: int = 0,
                 drag_bin: float = 1e-3, height_bin: float = HEIGHT_BIN,
                 interval: str = "bootstrap"):
        if not (is_positive(confidence) and confidence < 1):
            raise IntrudemError(f"confidence must lie strictly between 0 and 1, got "
                                f"{confidence!r}")
        self.confidence = float(confidence)
        self.resamples = int(check_positive("resamples", resamples))
        self.seed = seed
        self.drag_bin = check_positive("drag_bin", drag_bin, "m")
        self.height_bin = check_positive("height_bin", height_bin, "m")
        if interval not in INTERVALS:
            raise IntrudemError(f"interval must be one of {sorted(INTERVALS)}, got "
                                f"{interval!r}")
        self.interval = interval

    def compute(self, folder: Path | list[Path], only: list[str] | None = None
                ) -> "EnsembleResult":
        """The ensemble of a sweep's folder, an archive or a folder of run folders; of
        several (a list), pooled (`pooled_members`). only: shell-style patterns of the
        members' names it keeps (finished or waiting); None: all."""
        folders = [folder] if isinstance(folder, (str, Path)) else list(folder)
        if len(folders) == 1:
            members, waiting, keys = read_members(folders[0])
        else:
            members, waiting, keys = pooled_members(folders, only)
        if only:  # refuses a pattern that matches no member
            members, waiting = _select(members, waiting, only)
        if not members:
            raise IntrudemError(f"{', '.join(map(str, folders))}: no finished member yet "
                                f"({len(waiting)} waiting; a member counts once its "
                                "report is written)")
        return self.compute_members(members, waiting, keys, ", ".join(map(str, folders)))

    def compute_members(self, members: list[MemberData], waiting: list[str],
                        keys: list[str], source: str = "") -> "EnsembleResult":
        import xarray as xr

        points = list(dict.fromkeys(tuple(m.values.get(k) for k in keys) for m in members))
        point_of = np.array([points.index(tuple(m.values.get(k) for k in keys))
                             for m in members])
        heads = [{r["quantity"]: r for r in study_numbers(m.summary, m.height, m.drag_force)}
                 for m in members]
        quantities = list(dict.fromkeys(q for h in heads for q in h))
        unit = [next(h[q]["unit"] for h in heads if q in h) for q in quantities]
        value = np.array([[as_number(h.get(q, {}).get("value")) for q in quantities]
                          for h in heads])
        top = max(float(np.max(m.height)) for m in members)
        for name, width in (("--drag-bin", self.drag_bin), ("--height-bin", self.height_bin)):
            check_grid(f"the ensemble's bins of H ({name})", top / width, f"a larger {name}")
        drag_edges = np.arange(0.0, top + self.drag_bin, self.drag_bin)
        drag = np.array([binned(m.height, m.drag_force, drag_edges)["value"]
                         for m in members])
        height_edges = np.arange(0.0, top + self.height_bin, self.height_bin)
        curves = {name: np.array([self._curve(m.summary, spec, height_edges)
                                  for m in members]) for name, spec in CURVES.items()}
        centre = lambda e: 0.5 * (e[1:] + e[:-1])  # noqa: E731
        ds = xr.Dataset(
            {"value": (("member", "quantity"), value,
                       {"long_name": "each member's headline number",
                        "units": "see the unit coordinate"}),
             "drag_force": (("member", "H"), drag,
                            {"units": "N/m", "long_name": "drag force, mean per H bin"}),
             **{name: (("member", "H_bin"), c,
                       {"units": CURVES[name][2],
                        "long_name": f"{name} per H bin ({CURVES[name][3].__name__} of "
                                     f"the {(CURVES[name][4] or ('', 'all'))[1]} "
                                     "frames)"})
                for name, c in curves.items()}},
            coords={"member": [m.name for m in members],
                    "seed": ("member", [m.seed for m in members]),
                    "member_point": ("member", point_of),
                    "quantity": quantities, "unit": ("quantity", unit),
                    "point": np.arange(len(points)),
                    **{k: ("point", [p[i] for p in points]) for i, k in enumerate(keys)},
                    "H": ("H", centre(drag_edges), {"units": "m",
                                                    "long_name": "intruder height"}),
                    "H_bin": ("H_bin", centre(height_edges),
                              {"units": "m", "long_name": "intruder height, bin centre"})},
            attrs={"source": source, "members_finished": len(members),
                   "members_waiting": len(waiting), "waiting": ", ".join(waiting),
                   "swept_keys": ", ".join(keys), "confidence": self.confidence,
                   "resamples": self.resamples,
                   "interval": INTERVALS[self.interval],
                   "std": "sample standard deviation over beds (n - 1)",
                   "sem": "std / sqrt(n)"})
        for name, units in [("value", None), ("drag_force", "N/m"),
                            *[(n, c[2]) for n, c in CURVES.items()]]:
            stats = self._over_beds(ds[name].values, point_of, len(points))
            dims = ("point",) + ds[name].dims[1:]
            prefix = "" if name == "value" else f"{name}_"
            for s, a in stats.items():
                ds[f"{prefix}{s}"] = (dims, a, {
                    "units": "count" if s == "n" else (units or "see the unit coordinate"),
                    "long_name": f"{s} over beds" + ("" if name == "value" else
                                                      f" of {name}")})
        flags = [convergence_flags(next(m.config for m, q in zip(members, point_of)
                                        if q == p))
                 if members[0].config is not None else {} for p in range(len(points))]
        return EnsembleResult(ds, [m.name for m in members], waiting, keys, flags)

    def _curve(self, summary: dict, spec, edges) -> list[float]:
        """One member's curve on the common H bins (NaN where it has no frames)."""
        value_key, height_key, _, statistic, phase = spec
        series = summary.get("series", {})
        needed = [value_key, height_key] + ([phase[0]] if phase else [])
        if any(k not in series for k in needed):  # a report of an older intrudem
            return [math.nan] * (len(edges) - 1)
        v = np.array([as_number(x) for x in series[value_key]])
        h = np.array([as_number(x) for x in series[height_key]])
        if phase is not None:
            v = np.where(np.asarray(series[phase[0]]) == phase[1], v, math.nan)
        ok = np.isfinite(h)
        return binned(h[ok], v[ok], edges, statistic)["value"]

    def _over_beds(self, values: np.ndarray, point_of: np.ndarray, points: int):
        """STATS over the members of each point: arrays (points, *values.shape[1:])."""
        rest = values.shape[1:]
        out = {s: np.full((points, *rest), math.nan) for s in STATS}
        for p in range(points):
            block = values[point_of == p].reshape(np.sum(point_of == p), -1)
            for j in range(block.shape[1]):
                st = bed_statistics(block[:, j], self.confidence, self.resamples,
                                    self.seed, self.interval)
                for s in STATS:
                    out[s][p].reshape(-1)[j] = st[s]
        out["n"] = out["n"].astype(int)
        return out


def _select(members, waiting, patterns):
    """The members and waiting names whose name (without a folder in front) matches one
    of `patterns` (`matching`, which refuses a pattern that matches none)."""
    names = [m.name for m in members] + list(waiting)
    keep = matching([n.rsplit("/", 1)[-1] for n in names], patterns)
    return ([m for m, k in zip(members, keep) if k],
            [w for w, k in zip(waiting, keep[len(members):]) if k])


def pooled_members(folders: list[Path], only: list[str] | None = None
                   ) -> tuple[list[MemberData], list[str], list[str]]:
    """(finished members, names waiting, swept keys) of several folders as one ensemble
    (`pool`): sweeps or archives of the same keys run in pieces, or on other machines,
    with other seeds; or runs of the same configuration from another study, such as the
    dry beds of a stiffness study beside a sweep over the Bond number. The first folder's
    swept keys are the ensemble's; a member of a folder that does not sweep them stands
    at the values its configuration gives (`Config.value`). Configurations must agree
    apart from the seed, the threads and those keys (only: the names kept before that
    check); a seed that two folders both ran at one point counts once. Members are
    ordered by point (as first listed), then seed."""
    first = Path(folders[0])
    keys = from_manifest(first).keys if (first / MANIFEST).exists() else []
    members, waiting, _, points = pool(
        folders, lambda cfg, values: {k: values[k] if k in values else cfg.value(k)
                                      for k in keys},
        lambda cfg: signature(cfg, keys), ", ".join(["seed", "threads", *keys]), only)
    order = [tuple(p.get(k) for k in keys) for p in points]
    members.sort(key=lambda m: (order.index(tuple(m.values.get(k) for k in keys)), m.seed))
    return members, waiting, keys


@dataclasses.dataclass
class EnsembleResult:
    """The ensemble as an xarray Dataset (see `Ensemble.compute_members`), the finished
    and waiting members, the swept keys and, per point, the stiffness study's verdicts
    at its k_n and dt (`convergence_flags`)."""
    dataset: Any
    finished: list[str]
    waiting: list[str]
    keys: list[str]
    convergence: list[dict] = dataclasses.field(default_factory=list)

    def flags(self, point: int) -> dict:
        return self.convergence[point] if self.convergence else {}

    def paired(self, ref: int | None = None):
        """The arguments of plots.ensemble.drag_differences after its path and result:
        (ref, bin centres [m], {point: paired differences (pairs, B) [N/m]}, bin [m]),
        each point's F(H) paired bed by bed with point `ref` (default: for one swept
        numeric key, its smallest value: the dry bed of a Bond-number sweep, the
        slowest pull-off); None where there is no such point or no point shares a seed
        with it."""
        ds = self.dataset
        if ref is None:
            if len(self.keys) != 1 or ds.sizes["point"] < 2:
                return None
            values = ds[self.keys[0]].values
            if not np.issubdtype(values.dtype, np.number):
                return None
            ref = int(np.argmin(values))
        centres, diffs = paired_drag_differences(ds.H.values, ds.drag_force.values,
                                                 ds.member_point.values, ds.seed.values, ref)
        return (ref, centres, diffs, PAIR_BIN) if diffs else None

    def table(self, point: int = 0) -> list[dict[str, Any]]:
        """The headline numbers of one point: quantity, unit, the STATS and the stiffness
        study's verdict."""
        ds = self.dataset.isel(point=point)
        return [{"quantity": str(q), "unit": str(ds.unit.values[i]),
                 **{s: (int(ds[s].values[i]) if s == "n" else clean(ds[s].values[i]))
                    for s in STATS},
                 "convergence": status_of(self.flags(point), str(q))}
                for i, q in enumerate(ds.quantity.values)]

    def point_values(self, point: int) -> dict[str, Any]:
        return {k: self.dataset[k].values[point].item() for k in self.keys}

    def to_dict(self) -> dict:
        """ensemble.json: the members, the statistics per point, each member's numbers."""
        ds = self.dataset
        return {"source": ds.attrs["source"], "finished": self.finished,
                "waiting": self.waiting, "swept_keys": self.keys,
                "confidence": ds.attrs["confidence"], "interval": ds.attrs["interval"],
                "points": [{"values": self.point_values(p), "numbers": self.table(p),
                            "convergence": self.flags(p),
                            "members": [str(m) for m in ds.member.values[
                                ds.member_point.values == p]]}
                           for p in range(len(ds.point))],
                "members": {str(m): {"seed": int(ds.seed.values[i]),
                                     "values": {str(q): clean(ds.value.values[i, j])
                                                for j, q in enumerate(ds.quantity.values)}}
                            for i, m in enumerate(ds.member.values)}}

    def write(self, out: Path, reference: int | None = None) -> list[Path]:
        """OUT/ensemble.nc, ensemble.json, the figures and ensemble.html; returns the
        paths. reference: the point the paired drag differences are taken from
        (`paired`'s default where None)."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_netcdf(self.dataset, out / "ensemble.nc")
        with replacing(out / "ensemble.json") as tmp:
            tmp.write_text(json.dumps(self.to_dict(), indent=1))
        figures = draw(self, out, self.paired(reference))
        page = render("ensemble.html.j2", **self.page(out, figures))
        with replacing(out / "ensemble.html") as tmp:
            tmp.write_text(page)
        return [out / "ensemble.nc", out / "ensemble.json", *figures,
                out / "ensemble.html"]

    def page(self, out: Path, figures: list[Path]) -> dict:
        ds = self.dataset
        conf = f"{100 * ds.attrs['confidence']:g} %"
        points = []
        for p in range(len(ds.point)):
            label = ", ".join(f"{k} = {number(v, 4)}" for k, v in
                              self.point_values(p).items()) or "all members"
            rows = [(r["quantity"], number(r["mean"]),
                     f"{number(r['ci_low'])} to {number(r['ci_high'])}",
                     number(r["std"], 2), number(r["sem"], 2), r["n"],
                     UNIT_SHOWN.get(r["unit"], r["unit"]), r["convergence"])
                    for r in self.table(p)]
            points.append({"label": label, "rows": rows, "convergence": self.flags(p)})
        return {"source": ds.attrs["source"], "finished": len(self.finished),
                "total": len(self.finished) + len(self.waiting),
                "waiting": self.waiting, "confidence": conf, "points": points,
                "interval": ds.attrs["interval"], "flagged": FLAGGED,
                "figures": [e for e in map(embed, figures) if e]}


__all__ = ["Ensemble", "EnsembleResult", "MemberData", "bed_statistics", "read_members"]
