"""`intrudem report RUN --out DIR`: every analysis of MODEL.md 9 on a run, its figures,
summary.json and a self-contained report.html (docs/analysis.md).

    summary = Report().compute(open_run("runs/quick"), "runs/quick/report")
"""
from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np

from .analysis import (ConeAngle, DragEvents, ForceNetwork, Friction, MobilityZones,
                       bed_state, segments)
from .errors import IntrudemError

# units of the summary's numbers, by "group.name" (dimensionless ones: "1")
UNITS = {
    "drag.initial_peak_force": "N/m", "drag.initial_peak_height": "m", "drag.events": "1",
    "drag.event_spacing": "m", "drag.event_spacing_std": "m", "drag.event_spacing_d": "1",
    "drag.event_frequency": "Hz", "drag.mean_drop": "N/m", "drag.max_drop": "N/m",
    "drag.mean_force": "N/m", "drag.prominence": "N/m", "drag.free_surface_height": "m",
    "drag.last_event_height": "m", "drag.top_layer_depth": "m",
    "drag.amplitude_fit.slope": "N/m per m", "drag.amplitude_fit.intercept": "N/m",
    "drag.top_layer_fit.slope": "N/m per m of depth", "drag.top_layer_fit.intercept": "N/m",
    "network.coordination": "1", "network.strong_fraction": "1",
    "network.strong_force_share": "1", "network.fabric_anisotropy": "1",
    "network.fabric_angle": "deg", "network.mean_normal_force": "N/m",
    "friction.sliding_fraction": "1", "friction.mean_abs_mu_star_bulk": "1",
    "friction.mean_abs_mu_star_walls": "1", "friction.mean_abs_mu_star_intruder": "1",
    "friction.sliding_fraction_bulk": "1", "friction.sliding_fraction_walls": "1",
    "zones.slow_fraction": "1", "zones.intermediate_fraction": "1",
    "zones.fast_fraction": "1", "zones.slow_area": "m^2", "zones.intermediate_area": "m^2",
    "zones.fast_area": "m^2", "zones.bed_area": "m^2",
    "cone.beta_deg": "deg", "cone.beta_error_deg": "deg", "cone.H_beta": "m",
    "cone.H_beta_error": "m", "cone.bins": "1",
    "bed.free_surface": "m", "bed.solid_fraction": "1", "bed.solid_fraction_end": "1",
    "bed.dilatancy": "1", "bed.max_dilatancy": "1",
}


def _clean(value):
    """JSON-able: NaN and inf become None, arrays lists, NumPy scalars Python ones."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_clean(v) for v in np.asarray(value).tolist()] if isinstance(
            value, np.ndarray) else [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


class Report:
    """Every analysis and figure of a run.

    drag, network, friction, zones, cone: the analysis objects (defaults as in their
    classes); dx [m]: grid of the coarse graining (default d_mean / 4, twice the default
    of `intrudem cg`: maps for figures and zone areas do not need more); snapshot_height
    [m]: the H of the single-frame figures (default the middle of the pull-off's depth);
    heights: the number of v* maps; cone_bins: height bins whose frames are averaged in
    the intruder's frame for the cone; animation_frames: frames of the movie (0: none)."""

    def __init__(self, *, drag: DragEvents | None = None, network: ForceNetwork | None = None,
                 friction: Friction | None = None, zones: MobilityZones | None = None,
                 cone: ConeAngle | None = None, dx: float | None = None,
                 snapshot_height: float | None = None, heights: int = 5, cone_bins: int = 5,
                 animation_frames: int = 40):
        self.drag = drag or DragEvents()
        self.network = network or ForceNetwork()
        self.friction = friction or Friction()
        self.zones = zones or MobilityZones()
        self.cone = cone or ConeAngle()
        for name, value, least in (("heights", heights, 1), ("cone_bins", cone_bins, 1),
                                   ("animation_frames", animation_frames, 0)):
            if int(value) != value or value < least:
                raise IntrudemError(f"report: {name} must be an integer >= {least}, "
                                    f"got {value}")
        if dx is not None and not (math.isfinite(dx) and dx > 0):
            raise IntrudemError(f"report: dx must be > 0 m, got {dx}")
        self.dx, self.snapshot_height = dx, snapshot_height
        self.heights, self.cone_bins = int(heights), int(cone_bins)
        self.animation_frames = int(animation_frames)

    def parameters(self, dx: float | None = None) -> dict:
        """The parameters of every analysis; dx [m]: the grid used (default self.dx)."""
        return {"drag": self.drag.parameters(),
                "network": {"strong [<F_n>]": self.network.strong},
                "friction": {"sliding [|mu*|]": self.friction.sliding},
                "zones": {"thresholds [v*]": list(self.zones.thresholds),
                          "phi_min": self.zones.phi_min},
                "cone": {"threshold [v*]": self.cone.threshold, "start [m]": self.cone.start,
                         "height [m]": self.cone.height, "margin [m]": self.cone.margin,
                         "bins": self.cone_bins},
                "coarse_graining": {"dx [m]": dx or self.dx, "w": "1.5 d_mean"},
                "snapshot_height [m]": self.snapshot_height, "heights": self.heights}

    # ----------------------------------------------------------------- the pipeline
    def compute(self, run, out_dir, progress=None) -> dict:
        """Run everything on `run` (an open run file), write figures, summary.json and
        report.html into out_dir; returns the summary. progress(stage, done, total)."""
        from .cg import CoarseGraining, fields_from_run
        from .piv.compare import lab_velocity

        say = progress or (lambda stage, done, total: None)
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        cfg = run.config
        n = run.n_frames
        if n < 2 or len(run.timeseries["time"]) < 5:
            raise IntrudemError(f"{run.path}: a report needs a run with at least two frames "
                                f"and five samples (it has {n} and "
                                f"{len(run.timeseries['time'])})")
        d = cfg.particles.d_mean
        length, thick = cfg.intruder.length, cfg.intruder.thickness
        cell = (0.0, cfg.cell.width)
        speed = abs(cfg.pulloff.velocity)
        mu = cfg.material.mu
        x_i = float(run.walls[run.wall_names.index("intruder"), 0])
        heights = np.asarray(run.frame_height, dtype=float)
        times = np.asarray(run.frame_time, dtype=float)
        dx = self.dx or d / 4

        # -- per frame: bed, network, friction
        per = {k: [] for k in ("free_surface", "solid_fraction", "coordination",
                               "strong_fraction", "strong_force_share", "fabric_anisotropy",
                               "mean_normal_force", "sliding_fraction",
                               "mean_abs_mu_star_bulk", "mean_abs_mu_star_walls",
                               "mean_abs_mu_star_intruder")}
        histograms = []
        contacts = bool(cfg.recording.contacts)  # without tables: no network, no friction
        for k in range(n):
            f = run.frame(k)
            b = bed_state(f.position, run.diameter, cell, d, length * thick, f.intruder_height)
            values = dict(b)
            if contacts:
                net = self.network.compute(f.contacts, len(run.diameter))
                values.update(net, **self.friction.compute(f.contacts, run.wall_names))
                histograms.append(net["histogram"])
            for key in per:
                per[key].append(values.get(key, math.nan))
            say("frames", k + 1, n)
        per = {k: np.array(v, dtype=float) for k, v in per.items()}
        surface = float(per["free_surface"][0])

        # -- drag
        ts = run.timeseries
        dres = self.drag.compute(ts["intruder_height"], ts["drag_force"], d_mean=d,
                                 velocity=speed, surface=surface)

        # -- coarse graining in the lab frame, in batches: zones, centre line, maps
        top = float(np.nanmax(per["free_surface"])) + cfg.particles.d_max
        lab = CoarseGraining(d, (0.0, cfg.cell.width, 0.0, top), dx=dx)
        deepest = min(heights[-1], surface - 2 * length)
        map_heights = np.linspace(heights[0], max(deepest, heights[0]), self.heights)
        map_frames = sorted({int(np.argmin(np.abs(heights - h))) for h in map_heights})
        snap_h = self.snapshot_height if self.snapshot_height is not None else \
            0.5 * (heights[0] + max(deepest, heights[0]))
        snap = int(np.argmin(np.abs(heights - snap_h)))
        zone_rows, centre, maps = [], [], {}
        jc = int(np.argmin(np.abs(lab.x - x_i)))  # the vertical line through the intruder
        for start in range(0, n, 16):
            batch = list(range(start, min(start + 16, n)))
            ds = fields_from_run(run, lab, batch, stresses=False)
            vs = ds.v_star.values
            z = self.zones.compute(vs, ds.solid_fraction.values, dx)
            zone_rows += [{k: float(v[i]) for k, v in z.items()} for i in range(len(batch))]
            vy = ds.velocity_y.values[:, :, jc] / speed if speed else np.full(
                (len(batch), len(lab.y)), np.nan)
            centre += list(np.where(ds.solid_fraction.values[:, :, jc] > self.zones.phi_min,
                                    vy, np.nan))
            for i, k in enumerate(batch):
                if k in map_frames or k == snap:
                    maps[k] = np.where(ds.solid_fraction.values[i] > self.zones.phi_min,
                                       vs[i], np.nan)
            say("coarse graining", batch[-1] + 1, n)
        zone_series = {k: np.array([r[k] for r in zone_rows]) for k in zone_rows[0]}

        # -- the cone: frames averaged in height bins, in the intruder's frame
        rel = CoarseGraining(d, (-x_i, cfg.cell.width - x_i, -3 * length,
                                 top - heights[0]), dx=dx, frame="intruder")
        edges = np.linspace(heights[0], max(deepest, heights[0] + 1e-9), self.cone_bins + 1)
        cone_rows, cone_maps, flow = [], [], None
        for b in range(self.cone_bins):
            ks = [k for k in range(n) if edges[b] <= heights[k] <= edges[b + 1]]
            if not ks:
                continue
            ds = fields_from_run(run, rel, ks, stresses=False)
            vx, vy = lab_velocity(ds, "cg")
            bed = ds.solid_fraction > self.zones.phi_min
            v_lab = (np.hypot(vx, vy) / speed).where(bed).mean("time").values
            h_mean = float(heights[ks].mean())
            args = dict(x_c=0.0, y_top=thick / 2, length=length,
                        cell=(-x_i, cfg.cell.width - x_i), surface=surface - h_mean)
            res = self.cone.compute(v_lab, rel.x, rel.y, **args)
            cone_rows.append({"H": h_mean, "frames": len(ks), **res})
            cone_maps.append((f"H = {edges[b] * 1e3:.0f}-{edges[b + 1] * 1e3:.0f} mm "
                              f"({len(ks)} frames)", v_lab,
                              self.cone.edges(v_lab, rel.x, rel.y, **args), res))
            if flow is None or edges[b] <= snap_h <= edges[b + 1]:
                flow = (rel.x, rel.y, ds.velocity_x.where(bed).mean("time").values,
                        ds.velocity_y.where(bed).mean("time").values, h_mean)
            say("cone", b + 1, self.cone_bins)
        cone = self._cone_summary(cone_rows, length, cfg.cell.width)

        # -- figures
        figures = self._figures(run, out, cfg, per, dres, surface, heights, lab, maps,
                                map_frames, snap, centre, flow, cone_rows, zone_series,
                                speed, mu, cell, top, say)
        fn_pdf = np.nanmean(np.array(histograms), axis=0) if histograms else None
        if fn_pdf is not None:
            from .plots.report import force_distribution

            figures += force_distribution(out / "fn_distribution", self.network.bins, fn_pdf)
        if cone_maps:
            from .plots.report import cone as cone_figure

            figures += cone_figure(out / "cone", cone_maps, rel.x, rel.y,
                                   self.cone.threshold, length, thick)

        frame_snap = run.frame(snap)
        summary = {
            "run": {"path": str(run.path), "status": run.status, "particles":
                    len(run.diameter), "frames": n, "samples": len(ts["time"]),
                    "d_mean [m]": d, "velocity [m/s]": cfg.pulloff.velocity,
                    "intrudem_version": run.attrs.get("intrudem_version")},
            "parameters": self.parameters(dx),
            "drag": {**{k: v for k, v in dres.summary.items()},
                     "event_heights [m]": dres.events["height"],
                     "event_peak_forces [N/m]": dres.events["peak_force"],
                     "event_drops [N/m]": dres.events["drop"]},
            "network": {"snapshot_height [m]": float(frame_snap.intruder_height),
                        **{k: _mean(per[k]) for k in
                           ("coordination", "strong_fraction", "strong_force_share",
                            "fabric_anisotropy", "mean_normal_force")},
                        "fn_histogram_bins [F_n/<F_n>]": self.network.bins,
                        "fn_histogram [pdf]": fn_pdf},
            "friction": {k: _mean(per[k]) for k in
                         ("sliding_fraction", "mean_abs_mu_star_bulk",
                          "mean_abs_mu_star_walls", "mean_abs_mu_star_intruder")},
            "zones": {k: float(np.nanmean(v)) for k, v in zone_series.items()},
            "cone": cone,
            "bed": {"free_surface": surface, "solid_fraction": float(per["solid_fraction"][0]),
                    "solid_fraction_end": float(per["solid_fraction"][-1]),
                    "dilatancy": float(per["solid_fraction"][0] / per["solid_fraction"][-1] - 1),
                    "max_dilatancy": float(np.nanmax(per["solid_fraction"][0]
                                                     / per["solid_fraction"] - 1))},
            "series": {"frame_height [m]": heights, "frame_time [s]": times,
                       **{f"{k}": v for k, v in per.items()},
                       **{f"zones_{k}": v for k, v in zone_series.items()},
                       "cone_H [m]": [r["H"] for r in cone_rows],
                       "cone_beta_deg": [r["beta_deg"] for r in cone_rows],
                       "cone_beta_error_deg": [r["beta_error_deg"] for r in cone_rows]},
            "units": UNITS,
            "figures": [p.name for p in figures],
            "notes": {"averages": "network, friction and zones: means over all frames; "
                                  "their values per frame are under series",
                      "contacts": "recorded" if contacts else
                      "the run has no contact tables (recording.contacts = false): no "
                      "force network and no friction analysis",
                      "dilatancy": "phi_start / phi_end - 1: relative growth of the bed's "
                                   "volume below its free surface"},
        }
        summary = _clean(summary)
        from .io.files import replacing

        with replacing(out / "summary.json") as tmp:
            tmp.write_text(json.dumps(summary, indent=1))
        with replacing(out / "report.html") as tmp:
            tmp.write_text(self.html(summary, out))
        return summary

    @staticmethod
    def _cone_summary(rows, length, width) -> dict:
        ok = [r for r in rows if r["beta_deg"] is not None and np.isfinite(r["beta_deg"])
              and r["beta_error_deg"] > 0]
        if not ok:
            return {"beta_deg": math.nan, "beta_error_deg": math.nan, "H_beta": math.nan,
                    "H_beta_error": math.nan, "bins": 0}
        w = np.array([1 / r["beta_error_deg"] ** 2 for r in ok])
        b = np.array([r["beta_deg"] for r in ok])
        beta = float(np.sum(w * b) / np.sum(w))
        # the error: the spread between bins when it exceeds the fits' own errors
        err = float(max(math.sqrt(1 / np.sum(w)), b.std(ddof=1) / math.sqrt(len(b))
                        if len(b) > 1 else 0.0))
        t = math.tan(math.radians(beta))
        half = 0.5 * (width - length)
        if beta >= 90.0:  # sides vertical or closing: the walls never truncate the cone
            return {"beta_deg": beta, "beta_error_deg": err, "H_beta": math.nan,
                    "H_beta_error": math.nan, "bins": len(ok)}
        return {"beta_deg": beta, "beta_error_deg": err, "H_beta": half * t,
                "H_beta_error": half * math.radians(err) * (1 + t * t), "bins": len(ok)}

    # ----------------------------------------------------------------- figures
    def _figures(self, run, out, cfg, per, dres, surface, heights, lab, maps,
                 map_frames, snap, centre, flow, cone_rows, zone_series, speed, mu, cell,
                 top, say):
        from .plots import report as fig
        from .scenarios.fill import lattice_sites, walls_for

        paths: list[Path] = []
        walls, names = run.walls, run.wall_names
        length, thick = cfg.intruder.length, cfg.intruder.thickness
        x_i = float(walls[names.index("intruder"), 0])
        f0, fs = run.frame(0), run.frame(snap)
        view = top + 5e-3

        # setup: the lattice the preparation starts from, the filled bed, the pull-off
        start_walls = walls_for(cfg)
        rows = np.array([w.row() for w in start_walls])
        sites = lattice_sites(cfg)
        lattice_top = float(sites[:, 1].max()) + cfg.particles.d_max
        snapshots = [("preparation: " + cfg.preparation.method + " (start)",
                      sites, run.diameter, heights[0], lattice_top,
                      (rows, [w.name for w in start_walls])),
                     ("filled bed", f0.position, run.diameter, heights[0], view, None),
                     (f"pull-off, H = {fs.intruder_height * 1e3:.1f} mm", fs.position,
                      run.diameter, fs.intruder_height, view, None)]
        paths += fig.setup_snapshots(out / "setup", snapshots, walls, names, cell)
        say("figures", 1, 12)

        ts = run.timeseries
        paths += fig.drag_force(out / "drag_force", ts["intruder_height"], ts["drag_force"],
                                dres.smoothed, dres.events, dres.summary["amplitude_fit"],
                                surface, dres.summary.get("last_event_height"))
        contacts = bool(cfg.recording.contacts)
        segs, fn = segments(fs.contacts, fs.position)
        if contacts:
            paths += fig.force_network(out / "force_network",
                                       [(f"H = {fs.intruder_height * 1e3:.1f} mm", segs,
                                         fn, fs.intruder_height)], cell, walls, names, view)
        say("figures", 3, 12)

        # a loading/rupture event: before its peak, at it, after the drop
        ev = dres.events
        if len(ev["height"]) and contacts:
            e = int(np.argmax(ev["drop"]))
            k2 = int(np.argmin(np.abs(heights - ev["height"][e])))
            k1 = max(k2 - 1, 0)
            k3 = max(int(np.searchsorted(heights, ev["minimum_height"][e])), k2 + 1)
            k3 = min(k3, len(heights) - 1)
            trio = []
            for label, k in (("before the peak", k1), ("at the peak", k2),
                             ("after the drop", k3)):
                f = run.frame(k)
                s, fnk = segments(f.contacts, f.position)
                trio.append((f"{label}: H = {f.intruder_height * 1e3:.1f} mm", s, fnk,
                             f.intruder_height))
            zoom = min(view, ev["height"][e] + 0.06)
            paths += fig.force_network(out / "event", trio, cell, walls, names, zoom)
        say("figures", 4, 12)

        boxes = [(x_i - length / 2, x_i + length / 2, heights[k] - thick / 2,
                  heights[k] + thick / 2) for k in map_frames]
        paths += fig.zone_maps(out / "zones", [(f"H = {heights[k] * 1e3:.1f} mm", maps[k])
                                               for k in map_frames],
                               lab.x, lab.y, self.zones.thresholds, boxes, cell)
        paths += fig.space_time(out / "centre_line", heights, lab.y, np.array(centre),
                                surface)
        say("figures", 6, 12)
        if flow is not None:
            x, y, vx, vy, h = flow
            near = (np.abs(y) <= 3 * length)
            xs = np.abs(x) <= 3 * length
            sub = np.ix_(near, xs)
            paths += fig.intruder_flow(out / "intruder_flow", x[xs], y[near], vx[sub], vy[sub],
                                       np.hypot(vx[sub], vy[sub]) / speed, length, thick,
                                       f"intruder's frame, frames about H = {h * 1e3:.0f} mm")
        if contacts:
            paths += fig.network_over_speed(
                out / "network_speed", lab.x, lab.y, maps[snap], segs, fn, walls, names,
                fs.intruder_height, cell, view, f"H = {fs.intruder_height * 1e3:.1f} mm")
            c = fs.contacts
            loaded = c["normal_force"] > 0
            paths += fig.friction(out / "friction", c["point"][loaded], c["mu_star"][loaded],
                                  c["normal_force"][loaded], c["tangential_force"][loaded],
                                  mu, walls, names, fs.intruder_height, cell, view,
                                  f"H = {fs.intruder_height * 1e3:.1f} mm",
                                  sliding=self.friction.sliding)
            paths += fig.series(out / "mu_star", heights,
                                [("bulk (disk-disk)", per["mean_abs_mu_star_bulk"]),
                                 ("walls", per["mean_abs_mu_star_walls"]),
                                 ("sliding fraction, all", per["sliding_fraction"])],
                                "mean |mu*|, sliding fraction")
            paths += fig.series(out / "network_stats", heights,
                                [("coordination number Z", per["coordination"]),
                                 ("strong contacts (share)", per["strong_fraction"]),
                                 ("force carried by strong contacts",
                                  per["strong_force_share"]),
                                 ("fabric anisotropy a", per["fabric_anisotropy"])], "")
        say("figures", 9, 12)
        paths += fig.series(out / "zone_areas", heights,
                            [(f"{z} ({lim})", zone_series[f"{z}_fraction"]) for z, lim in
                             zip(("slow", "intermediate", "fast"),
                                 (f"v* < {self.zones.thresholds[0]:g}",
                                  f"{self.zones.thresholds[0]:g}-{self.zones.thresholds[1]:g}",
                                  f"v* > {self.zones.thresholds[1]:g}"))],
                            "share of the bed's area")
        phi = per["solid_fraction"]
        paths += fig.series(out / "solid_fraction", heights,
                            [("solid fraction of the bed", phi),
                             ("dilatancy phi_0 / phi - 1", phi[0] / phi - 1)], "")
        if cone_rows:
            paths += fig.series(out / "cone_angle", np.array([r["H"] for r in cone_rows]),
                                [("beta", [r["beta_deg"] for r in cone_rows])],
                                "cone opening angle beta [deg]")
        say("figures", 11, 12)
        if self.animation_frames:
            ks = np.unique(np.linspace(0, len(heights) - 1,
                                       min(self.animation_frames, len(heights))).astype(int))
            frames = []
            for k in ks:
                f = run.frame(k)
                frames.append((f.time, f.intruder_height, f.position, f.velocity))
            paths.append(fig.animation(out / "pulloff", frames, run.diameter, walls, names,
                                       cell, view, speed))
        say("figures", 12, 12)
        return paths

    # ----------------------------------------------------------------- HTML
    @staticmethod
    def html(summary: dict, out: Path) -> str:
        """A self-contained page: the figures embedded as PNG (the movie as GIF or MP4)
        and every number of the summary with its unit."""
        units = summary["units"]

        def table(group):
            rows = []
            for key, value in summary[group].items():
                if isinstance(value, list) and len(value) > 8:
                    continue
                if isinstance(value, dict):
                    for sub, v in value.items():
                        rows.append((f"{key}.{sub}", v, units.get(f"{group}.{key}.{sub}", "")))
                else:
                    rows.append((key, value, units.get(f"{group}.{key}", "")))
            cells = "".join(f"<tr><td>{html.escape(k)}</td><td>{_fmt(v)}</td>"
                            f"<td>{html.escape(u)}</td></tr>" for k, v, u in rows)
            return f"<table><tr><th>{group}</th><th>value</th><th>unit</th></tr>{cells}</table>"

        def image(name, caption):
            path = out / name
            if not path.exists():
                return ""
            kind = {"png": "image/png", "gif": "image/gif", "mp4": "video/mp4"}[
                path.suffix[1:]]
            data = base64.b64encode(path.read_bytes()).decode()
            if kind == "video/mp4":
                tag = f'<video controls src="data:{kind};base64,{data}"></video>'
            else:
                tag = f'<img src="data:{kind};base64,{data}" alt="{html.escape(caption)}">'
            return f"<figure>{tag}<figcaption>{html.escape(caption)}</figcaption></figure>"

        figs = summary["figures"]
        movie = next((f for f in figs if f.startswith("pulloff.")), None)
        sections = [
            ("Setup", ["setup.png"], "run", "The preparation's starting lattice, the bed "
             "at rest, and the pull-off."),
            ("Drag force", ["drag_force.png"], "drag", "Drag force against H with the "
             "loading/rupture events; inset: their drop against H and its linear fit."),
            ("Force network", ["force_network.png", "event.png", "network_speed.png",
                               "fn_distribution.png", "network_stats.png"], "network",
             "Contacts as segments (width and colour by F_n); the largest event before its "
             "peak, at it and after the drop; the network over the coarse-grained speed."),
            ("Friction mobilisation", ["friction.png", "mu_star.png"], "friction",
             "mu* at the contacts and the Coulomb cone; mean |mu*| against H."),
            ("Mobility zones and cone", ["zones.png", "zone_areas.png", "cone.png",
                                         "cone_angle.png",
                                         "centre_line.png", "intruder_flow.png"],
             "zones", "v* zones at several heights, their areas, the cone angle, the "
             "centre-line vertical velocity and the flow in the intruder's frame."),
            ("Bed", ["solid_fraction.png"], "bed", "Solid fraction and dilatancy."),
        ]
        body = [f"<h1>intrudem report: {html.escape(summary['run']['path'])}</h1>",
                "<p>Every number with its unit is in summary.json; parameters below.</p>"]
        for title, images, group, caption in sections:
            body.append(f"<h2>{title}</h2><p>{html.escape(caption)}</p>")
            body += [image(name, name) for name in images]
            body.append(table(group))
            if group == "zones":
                body.append(table("cone"))
        if movie:
            body.append("<h2>Animation</h2>" + image(movie, "the pull-off"))
        body.append("<h2>Parameters</h2><pre>" + html.escape(json.dumps(
            summary["parameters"], indent=1)) + "</pre>")
        style = ("body{font-family:sans-serif;max-width:1100px;margin:auto}img,video"
                 "{max-width:100%}table{border-collapse:collapse;margin:1em 0}td,th{border:"
                 "1px solid #ccc;padding:2px 8px;font-size:90%}figure{margin:1em 0}")
        return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>intrudem report"
                f"</title><style>{style}</style></head><body>{''.join(body)}</body></html>")


def _mean(values) -> float:
    """Mean over the finite values (NaN when there are none, without a warning)."""
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    return float(values[ok].mean()) if ok.any() else math.nan


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(_fmt(x) for x in v)
    return html.escape(str(v))
