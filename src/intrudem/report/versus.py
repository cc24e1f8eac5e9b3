"""`intrudem compare-experiment EXP REF --out DIR`: an experiment beside a run or an
ensemble of runs, every number by one definition (docs/experiments.md, "Beside a
simulation").

    result = Versus().compute(open_experiment("lab/e1"), "runs/fast")   # or an ensemble
    Versus().write(result, "lab/e1/versus")     # versus.json, versus.html, figures

Beside a run: the run's drag force goes through the experiment's analyses over the same
range of H, and its v* maps are the coarse graining of the displacements of the run's
frame pairs at the experiment's image interval nearest in H to each image pair (the camera
follows the intruder: pairs are matched by H, not by time), with the PIV's last window as
kernel, as `intrudem compare` does for rendered images. Beside an ensemble (a folder with
ensemble.nc from `intrudem ensemble`): each headline number of the experiment against the
ensemble's mean and interval, and whether it lies inside; F(H), the cone angle and the
zone areas against H over the ensemble's curves.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from ..analysis.bins import HEIGHT_BIN, binned
from ..analysis.fluctuations import fluctuations_of
from ..analysis.zones import ZONES
from ..analysis.result import clean
from ..errors import IntrudemError
from ..units import MM
from .experiment import NEEDS_CONTACTS, ExperimentReport, headline
from .headline import drag_rows
from .html import UNIT_SHOWN, embed, render
from .html import number as _g
from .numbers import fluctuation_rows
from ..plots.ensemble import BETA_BOUNDS, point_band

ENSEMBLE_FILE = "ensemble.nc"
MATCH = 0.5e-3  # [m]: the largest H difference of a run's frame pair matched to an image pair


@dataclasses.dataclass
class VersusResult:
    """kind: 'run' or 'ensemble'; reference: its path (and point); experiment: the
    ExperimentResults; rows: per quantity {quantity, unit, experiment, reference,
    low, high, n, inside} (low/high: the ensemble's interval, None beside a run);
    curves: name -> {H [m], experiment, reference_H [m], reference} for F(H) (with
    low, high and n beside an ensemble), and for beta (loading frames) and the zones'
    shares of the area measured, each series also in bins of H (binned: {H [m],
    experiment, reference[, low, high, n]}); ensemble: the ensemble's dataset and
    point (None beside a run); maps: [(H [m], PIV v* map, the run's v* map)] on the PIV's grid
    (x, y [m] from the intruder's centre) with their agreement (Comparison.agreement);
    figures: file names."""

    kind: str
    reference: dict
    experiment: object
    rows: list
    curves: dict
    maps: list
    grid: tuple | None
    ensemble: tuple | None = None
    figures: list = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        return clean({"kind": self.kind, "reference": self.reference,
                      "experiment": self.experiment.experiment, "numbers": self.rows,
                      "maps": [{"height [m]": h, **a} for h, _, _, a in self.maps],
                      "curves": {name: c["binned"] for name, c in self.curves.items()
                                 if "binned" in c},
                      "figures": self.figures})


def _rows_by_name(rows) -> dict:
    return {q: (v, u) for q, v, _, u, _ in rows}


def height_series(cone, zones, heights) -> dict:
    """name -> (H (F,) [m], value (F,), statistic per H bin): beta [deg] of the loading
    frames of a ConePhaseResult (cone; None: none), by its median as an ensemble bins it,
    and each zone's share of the area measured [1] of a ZoneResult over frames at
    heights (F,) [m], by the mean."""
    out = {}
    if cone is not None:
        loading = np.asarray(cone.labels) == "loading"
        out["beta"] = (np.asarray(cone.frame_heights)[loading],
                       np.asarray(cone.frame_beta_deg)[loading], np.median)
    for z in ZONES:
        out[f"{z}_fraction"] = (np.asarray(heights), getattr(zones, f"{z}_fraction"),
                                np.mean)
    return out


def _edges(h_lo: float, h_hi: float) -> np.ndarray:
    """The HEIGHT_BIN edges [m] counted from H = 0 (an ensemble's) over [h_lo, h_hi]."""
    e = np.arange(0.0, h_hi + HEIGHT_BIN, HEIGHT_BIN)
    return e[max(int(np.searchsorted(e, h_lo, side="right")) - 1, 0):]


def _beside_run(mine: dict, theirs: dict) -> dict:
    """The curves of height_series of the experiment (mine) and the run (theirs), each
    also in HEIGHT_BIN bins of H."""
    curves = {}
    for name, (h, v, stat) in mine.items():
        if name not in theirs or not len(h) or not len(theirs[name][0]):
            continue
        hr, vr, _ = theirs[name]
        edges = _edges(min(np.min(h), np.min(hr)), max(np.max(h), np.max(hr)))
        b = binned(h, v, edges, stat)
        curves[name] = {"H": h, "experiment": v, "reference_H": hr, "reference": vr,
                        "binned": {"H [m]": b["H [m]"], "experiment": b["value"],
                                   "reference": binned(hr, vr, edges, stat)["value"]}}
    return curves


def _beside_ensemble(mine: dict, ds, p: int) -> dict:
    """The curves of height_series of the experiment (mine) in the ensemble's H bins,
    beside the ensemble's mean, interval and beds (the curves it has)."""
    if "H_bin" not in ds.coords or ds.sizes["H_bin"] < 2:
        return {}
    c = ds.H_bin.values
    edges = np.append(c - 0.5 * (c[1] - c[0]), c[-1] + 0.5 * (c[1] - c[0]))
    curves = {}
    for name, (h, v, stat) in mine.items():
        if f"{name}_mean" not in ds or not len(h):  # an ensemble of an older intrudem
            continue
        curves[name] = {"H": h, "experiment": v, "reference_H": c,
                        "reference": ds[f"{name}_mean"].values[p], "binned": {
                            "H [m]": c, "experiment": binned(h, v, edges, stat)["value"],
                            **{k: ds[f"{name}_{s}"].values[p] for k, s in (
                                ("reference", "mean"), ("low", "ci_low"),
                                ("high", "ci_high"), ("n", "n"))}}}
    return curves


class Versus:
    """An experiment against a run or an ensemble; report: the ExperimentReport whose
    analyses are applied to both (default its defaults); point: the ensemble's point
    (default: the only one; required when it has several)."""

    def __init__(self, report: ExperimentReport | None = None, point: int | None = None):
        self.report = report or ExperimentReport()
        self.point = point

    def compute(self, exp, reference, progress=None) -> VersusResult:
        """`reference`: a run folder or run file; an ensemble file, or the folder holding
        it (`intrudem ensemble --out`), or a sweep's folder whose ensemble was made in
        its default place (SWEEP/ensemble). Checked before the experiment's analyses."""
        from ..io.runfile import open_run

        path = Path(reference)
        found = [p for p in (path, path / ENSEMBLE_FILE, path / "ensemble" / ENSEMBLE_FILE)
                 if p.suffix == ".nc" and p.is_file()]
        if found:
            results = self.report.compute(exp, progress)
            return self._ensemble(results, found[0])
        if self.point is not None:
            raise IntrudemError(f"{path}: a run has no points; --point chooses one of an "
                                "ensemble's")
        with open_run(path) as run:
            return self._run(exp, self.report.compute(exp, progress), run)

    # ----------------------------------------------------------------- a run
    def _run(self, exp, er, run) -> VersusResult:
        cfg = run.config
        h_e = er.series["height"]
        ts = run.timeseries
        h, f = ts["intruder_height"].values, ts["drag_force"].values
        inside = (h >= h_e[0]) & (h <= h_e[-1])
        if inside.sum() < 10:
            raise IntrudemError(f"{run.path}: the run covers H = {h[0] * MM:.1f} to "
                                f"{h[-1] * MM:.1f} mm, not the experiment's "
                                f"{h_e[0] * MM:.1f} to {h_e[-1] * MM:.1f} mm")
        surface = exp.config.cell.fill_height
        d = cfg.particles.d_mean
        drag = self.report.drag.compute(h[inside], f[inside], d_mean=d,
                                        velocity=cfg.pulloff.velocity, surface=surface)
        fl, tl, _ = fluctuations_of(h[inside], f[inside], surface=surface, d_mean=d,
                                    velocity=cfg.pulloff.velocity,
                                    start_height=drag.summary["initial_peak_height"],
                                    fluctuations=self.report.fluctuations,
                                    top_layers=self.report.top_layers)
        groups = {k: r.to_dict() for k, r in (("fluctuations", fl), ("top_layers", tl)) if r}
        ref = _rows_by_name(drag_rows(drag.summary) + [
            r for r in fluctuation_rows(groups) if r[0] not in NEEDS_CONTACTS])
        maps, curves = [], {"drag_force": {"H": h_e, "experiment": er.series["drag_force"],
                                           "reference_H": h[inside],
                                           "reference": f[inside]}}
        if er.piv is not None:
            maps, zone_rows, zcurve = self._run_maps(exp, er, run, drag,
                                                     ts.time.values[inside])
            ref.update(zone_rows)
            curves.update(zcurve)
        rows = [{"quantity": q, "unit": u, "experiment": v,
                 "reference": ref.get(q, (None,))[0], "low": None, "high": None,
                 "n": 1, "inside": None}
                for q, v, _, u, _ in headline(er)]
        return VersusResult("run", {"path": str(run.path)}, er, rows, curves, maps,
                            (er.piv["x"], er.piv["y"]) if er.piv else None)

    def _run_maps(self, exp, er, run, drag, drag_time):
        """The run's v* maps at the experiment's image pairs (matched by H), their zones
        and cone, and the maps at the report's three heights with their agreement."""
        from scipy.interpolate import RegularGridInterpolator

        from ..analysis import label_phases
        from ..fields.cg import CoarseGraining, default_domain, fields_from_run
        from ..piv.compare import Comparison, lab_velocity

        p, cfg = er.piv, run.config
        interval = exp.config.camera.interval
        t = np.asarray(run.frame_time, float)
        hf = np.asarray(run.frame_height, float)
        pairs = np.flatnonzero(np.abs(np.diff(t) - interval) < 0.01 * interval)
        if not len(pairs):
            raise IntrudemError(f"{run.path}: no two frames {interval:g} s apart (the "
                                "camera's interval); record bursts (recording.burst_every)")
        mid = 0.5 * (hf[pairs] + hf[pairs + 1])
        best = np.abs(mid[None, :] - p["height"][:, None]).argmin(axis=1)
        near = np.abs(mid[best] - p["height"]) <= MATCH
        if not near.any():
            raise IntrudemError(f"{run.path}: no frame pair within {MATCH * MM:g} mm of H "
                                "of the experiment's images")
        ks = pairs[best[near]]
        frames = sorted(set(ks) | set(ks + 1))
        view = run.frames(frames)
        index = {k: i for i, k in enumerate(frames)}
        w = float(np.atleast_1d(self.report.piv_options.get("windows", (64, 32)))[-1]) / \
            exp.config.camera.scale
        cg = CoarseGraining(cfg.particles.d_mean, default_domain(view, "intruder"), w=w,
                            frame="intruder")
        ds = fields_from_run(view, cg, [index[k] for k in ks], stresses=False,
                             velocity="pair")
        vx, vy = lab_velocity(ds, "cg")
        phi = ds.solid_fraction.values
        speed = np.hypot(vx.values, vy.values) / cfg.pulloff.velocity
        cg_v = np.where(phi > self.report.zones.phi_min, speed, np.nan)
        gx, gy = np.meshgrid(p["x"], p["y"])
        onto = np.stack([RegularGridInterpolator((cg.y, cg.x), m, bounds_error=False)(
            (gy, gx)) for m in cg_v])
        onto = np.where(np.isfinite(p["v_star"][near]), onto, np.nan)  # PIV's area only
        zones = self.report.zones.compute(onto, np.isfinite(onto).astype(float),
                                          float(abs(p["x"][1] - p["x"][0])))
        zd = zones.to_dict()
        rows = {f"{label} zone": (zd[f"{z}_fraction"], "1")
                for z, label in zones.labels().items()}
        cone = None
        if exp.config.camera.follows_intruder:
            phases = label_phases(ds.time.values, drag, axis=drag_time).labels
            xi = exp.config.intruder_x
            cone = self.report.cone.compute(
                onto, p["x"], p["y"], ds.intruder_height.values, phases,
                y_top=cfg.intruder.thickness / 2, length=cfg.intruder.length,
                cell=(-xi, exp.config.cell.width - xi),
                surfaces=[exp.config.cell.fill_height - x for x in
                          ds.intruder_height.values])
            rows["cone opening angle beta"] = (cone.to_dict().get("loading", {}).get(
                "beta_deg", math.nan), "deg")
        comparison = Comparison(self.report.zones.thresholds)
        picks = sorted({int(k) for k in np.linspace(0, near.sum() - 1, 3)})
        e_idx = np.flatnonzero(near)
        maps = [(float(p["height"][e_idx[k]]), p["v_star"][e_idx[k]], onto[k],
                 comparison.agreement(p["v_star"][e_idx[k]], onto[k])) for k in picks]
        curve = _beside_run(height_series(p["cone"], p["zones"], p["height"]),
                            height_series(cone, zones, ds.intruder_height.values))
        return maps, rows, curve

    # ----------------------------------------------------------------- an ensemble
    def _ensemble(self, er, path: Path) -> VersusResult:
        import xarray as xr  # local: xarray is slow to import

        with xr.open_dataset(path) as ds:
            ds = ds.load()
        points = ds.sizes.get("point", 0)
        p = self.point if self.point is not None else 0
        if self.point is None and points > 1:
            raise IntrudemError(f"{path}: {points} points of a sweep; choose one with "
                                "--point")
        if not 0 <= p < points:
            raise IntrudemError(f"{path}: no point {p} (0 to {points - 1})")
        names = list(ds.quantity.values)
        n_beds = int(np.sum(ds.member_point.values == p))
        rows = []
        for q, v, _, u, _ in headline(er):
            if q not in names:
                rows.append({"quantity": q, "unit": u, "experiment": v, "reference": None,
                             "low": None, "high": None, "n": 0, "inside": None})
                continue
            j = names.index(q)
            lo, hi = (float(ds[s].values[p, j]) for s in ("ci_low", "ci_high"))
            ok = math.isfinite(lo) and math.isfinite(hi) and v is not None and \
                math.isfinite(v)
            rows.append({"quantity": q, "unit": str(ds.unit.values[j]), "experiment": v,
                         "reference": float(ds["mean"].values[p, j]), "low": lo,
                         "high": hi, "n": int(ds["n"].values[p, j]),
                         "inside": bool(lo <= v <= hi) if ok else None})
        curves = {"drag_force": {
            "H": er.series["height"], "experiment": er.series["drag_force"],
            "reference_H": ds.H.values, "reference": ds["drag_force_mean"].values[p],
            "low": ds["drag_force_ci_low"].values[p],
            "high": ds["drag_force_ci_high"].values[p], "n": n_beds}}
        if er.piv is not None:
            curves.update(_beside_ensemble(
                height_series(er.piv["cone"], er.piv["zones"], er.piv["height"]), ds, p))
        ref = {"path": str(path), "point": p, "beds": n_beds,
               "interval": ds.attrs.get("interval", ""),
               "confidence": float(ds.attrs.get("confidence", math.nan))}
        return VersusResult("ensemble", ref, er, rows, curves, [], None, (ds, p))

    # ----------------------------------------------------------------- files
    def write(self, result: VersusResult, out) -> dict:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        result.figures = [q.name for q in _figures(result, out) if q.suffix == ".png"]
        summary = result.to_dict()
        from ..io.files import replacing

        with replacing(out / "versus.json") as tmp:
            tmp.write_text(json.dumps(summary, indent=1))
        with replacing(out / "versus.html") as tmp:
            tmp.write_text(_html(result, out))
        return summary


def _figures(r: VersusResult, out: Path) -> list[Path]:
    from ..plots.common import figure, save
    from ..plots.report import zone_maps

    paths = []
    c = r.curves["drag_force"]
    ax = figure(figsize=(8, 4.5)).add_subplot()
    if r.ensemble is not None:  # its beds thin, a band from MIN_BAND beds on
        ds, p = r.ensemble
        point_band(ax, ds, "drag_force", p, c["reference_H"] * MM, 1.0, True,
                   (0.0, math.inf), REFERENCE, "ensemble")
    else:
        ax.plot(c["reference_H"] * MM, c["reference"], color="#1f4e79", lw=0.8,
                label="run")
    ax.plot(c["H"] * MM, c["experiment"], color="#c0392b", lw=0.7,
            label="experiment: force / intruder depth")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("drag force F [N/m]")
    ax.set_title(f"{r.experiment.experiment['name']} beside the {r.kind} "
                 f"(experiment: {r.experiment.parameters['average [s]'] * 1e3:g} ms means)",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths += save(ax.figure, out / "drag_force")
    if r.maps:
        x, y = r.grid
        e = r.experiment.experiment
        box = (-e["intruder_length"] / 2, e["intruder_length"] / 2,
               -e["intruder_thickness"] / 2, e["intruder_thickness"] / 2)
        panels = []
        for h, piv, cg, _ in r.maps:
            panels += [(f"PIV, H = {h * MM:.1f} mm", piv), (f"run, H = {h * MM:.1f} mm", cg)]
        paths += zone_maps(out / "v_star_maps", panels, x, y,
                           r.experiment.parameters["zones"]["thresholds"],
                           [box] * len(panels), (x[0], x[-1]))
    if any(k in r.curves for k in HEIGHT_PANELS):
        paths += _height_curves(r, out / "height_curves")
    return paths


REFERENCE, EXPERIMENT = "#1f4e79", "#c0392b"
# the curves against H: name -> (axis label, physical bounds)
HEIGHT_PANELS = {"beta": ("cone angle beta [deg], loading frames", BETA_BOUNDS),
                 **{f"{z}_fraction": (f"{z} zone: share of the area [1]", (0.0, 1.0))
                    for z in ZONES}}


def _height_curves(r: VersusResult, path: Path) -> list[Path]:
    """beta and the zones' shares against H: the experiment's image pairs (dots) and
    their bins (bars), beside the run's frames and bins or the ensemble's
    beds and mean (point_band)."""
    from ..plots.common import panel_grid, save

    fig, axs = panel_grid(2, 2, 4.6, 3.0, title_room=0.7)
    for ax, (name, (label, bounds)) in zip(axs, HEIGHT_PANELS.items()):
        c = r.curves.get(name)
        if c is None:
            ax.set_visible(False)
            continue
        b = c["binned"]
        centre = np.asarray(b["H [m]"], float)
        width = centre[1] - centre[0] if len(centre) > 1 else HEIGHT_BIN
        lo, hi = centre - width / 2, centre + width / 2  # each bin drawn as a bar
        ax.plot(c["H"] * MM, c["experiment"], ".", ms=3, alpha=0.5, color=EXPERIMENT)
        ax.hlines(b["experiment"], lo * MM, hi * MM, color=EXPERIMENT, lw=2,
                  label="experiment, per bin")
        if r.ensemble is not None:
            ds, p = r.ensemble
            point_band(ax, ds, name, p, c["reference_H"] * MM, 1.0, True, bounds,
                       REFERENCE, "ensemble")
        else:
            ax.plot(c["reference_H"] * MM, c["reference"], ".", ms=3, alpha=0.5,
                    color=REFERENCE)
            ax.hlines(b["reference"], lo * MM, hi * MM, color=REFERENCE, lw=2,
                      label="run, per bin")
        ax.set_xlabel("intruder height H [mm]")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{r.experiment.experiment['name']} beside the {r.kind}: dots each image "
                 f"pair or frame, bars their bins of H; zone shares of the area measured",
                 fontsize=9)
    return save(fig, path)


def _html(r: VersusResult, out: Path) -> str:
    rows = []
    for row in r.rows:
        interval = (f"{_g(row['low'])} to {_g(row['high'])}" if row["low"] is not None
                    else "")
        inside = {True: "inside", False: "outside", None: ""}[row["inside"]]
        rows.append((row["quantity"], _g(row["experiment"]), _g(row["reference"]),
                     interval, UNIT_SHOWN.get(row["unit"], row["unit"]), inside))
    figures = [e for e in (embed(out / n) for n in r.figures) if e]
    agreements = [(_g(h * MM), _g(a["rms_v_star_difference"]), _g(a["correlation"]),
                   _g(a["zone_iou"].get("slow")), _g(a["zone_iou"].get("fast")))
                  for h, _, _, a in r.maps]
    return render("versus.html.j2", name=r.experiment.experiment["name"],
                  kind=r.kind, reference=r.reference, rows=rows, figures=figures,
                  agreements=agreements)


__all__ = ["Versus", "VersusResult"]
