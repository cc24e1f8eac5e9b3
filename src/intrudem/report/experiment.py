"""`intrudem report EXPERIMENT_DIR`: the study's analyses of a measured pull-off, by the
classes a run's report uses (docs/experiments.md, "The report").

    exp = open_experiment("lab/2026-12-01")
    results = ExperimentReport().compute(exp)        # numbers and maps, no files
    summary = ExperimentReport().make(exp, "lab/2026-12-01/report")

From the force log (the drag force per unit depth, averaged over blocks as a run records
it): the events and their sensitivity, the spectrum, the autocorrelation, the amplitude
against H and the top layers. From the PIV fields (a camera following the intruder): the
v* maps, the mobility zones against H, the cone angle from the tips per loading/rupture
phase (the phases labelled from the measured force). What a camera and a force sensor
cannot give (contacts, mu*, percolation, fabric, solid fraction) is listed as such.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from ..analysis import (ConeByPhase, DragEvents, Fluctuations, MobilityZones, TopLayers,
                        Vortices, label_phases)
from ..analysis.fluctuations import fluctuations_of
from ..analysis.result import clean
from ..experiment.folder import RECORD_INTERVAL
from ..progress import stage_updates
from ..units import MM
from .figures import fluctuation_axes
from .headline import drag_rows
from .html import UNIT_SHOWN, embed, render
from .html import number as _g
from .numbers import fluctuation_rows
from .page import key_rows, write_page

# what an experiment cannot measure, and why (the report's "not measured" list)
NOT_MEASURED = {
    "contacts and the force network": "no contact forces are measured",
    "friction mobilisation mu*": "needs the contact forces",
    "force-network percolation and fabric": "needs the contacts",
    "solid fraction and dilatancy": "the camera sees only the beads at the front wall",
}


# rows of a run's headline that need the contacts
NEEDS_CONTACTS = ("top layer: no strong chain to a wall",)


@dataclasses.dataclass
class ExperimentResults:
    """What the report computed on an experiment: `experiment` (path, name, counts,
    d [m], V [m/s], depth [m], tare); parameters of every analysis; drag: DragResult;
    fluctuations, top_layers (None with the reason in `note` when the pull is too
    short); series: block time [s], H [m], F [N/m]; piv: None without images, else a
    dict of pair times [s] and H [m] (P,), phases (P,), the v* maps (P, ny, nx) on x,
    y [m] from the intruder's centre, zones (ZoneResult per pair) and cone
    (ConePhaseResult, None for a fixed camera); figures: file names."""

    experiment: dict
    parameters: dict
    drag: object
    fluctuations: object
    top_layers: object
    note: str
    series: dict
    piv: dict | None
    figures: list = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        """summary.json: the groups of a run's summary that an experiment has, each
        value's unit in `units`, and the list of what is not measured."""
        d = self.drag
        groups = {"experiment": self.experiment, "drag": d.to_dict()}
        units = {f"drag.{k}": u for k, u in d.UNITS.items()}
        units.update({"experiment.d_mean": "m", "experiment.velocity": "m/s",
                      "experiment.intruder_depth": "m", "experiment.tare": "N",
                      "experiment.intruder_length": "m",
                      "experiment.intruder_thickness": "m"})
        for name, r in (("fluctuations", self.fluctuations),
                        ("top_layers", self.top_layers)):
            if r is not None:
                groups[name] = r.to_dict()
                units.update({f"{name}.{k}": u for k, u in r.UNITS.items()})
        if self.piv is not None:
            z = self.piv["zones"]
            groups["zones"] = z.to_dict()
            units.update({f"zones.{k}": u for k, u in z.UNITS.items()})
            if self.piv["cone"] is not None:
                groups["cone_phase"] = self.piv["cone"].to_dict()
            if self.piv["vortices"] is not None:
                groups["vortices"] = self.piv["vortices"].summary(self.piv["height"])
                units.update({"vortices.fraction": "1", "vortices.threshold": "1/s",
                              "vortices.mean_abs_circulation": "m^2/s",
                              "vortices.frames": "count"})
        return clean({**groups, "not_measured": NOT_MEASURED, "note": self.note,
                      "parameters": self.parameters, "units": units,
                      "figures": self.figures})


class ExperimentReport:
    """The analyses of an experiment, with the run report's defaults: drag (DragEvents),
    fluctuations (Fluctuations), top_layers (TopLayers), zones (MobilityZones),
    cone_angle (ConeByPhase); average [s]: the block of the drag series; piv: options
    of the PIV (windows, overlap ...); workers: its processes; images: analyse the
    images (False: the force alone)."""

    def __init__(self, drag: DragEvents | None = None,
                 fluctuations: Fluctuations | None = None,
                 top_layers: TopLayers | None = None, zones: MobilityZones | None = None,
                 cone: ConeByPhase | None = None, average: float = RECORD_INTERVAL,
                 piv: dict | None = None, workers: int | None = None,
                 images: bool = True):
        self.drag = drag or DragEvents()
        self.fluctuations = fluctuations or Fluctuations()
        self.top_layers = top_layers or TopLayers(fluctuations=self.fluctuations)
        self.zones = zones or MobilityZones()
        self.cone = cone or ConeByPhase()
        self.average, self.piv_options, self.workers = average, dict(piv or {}), workers
        self.images = images

    def compute(self, exp, progress=None) -> ExperimentResults:
        say = stage_updates(progress)
        cfg = exp.config
        t, h, f = exp.drag_blocks(self.average)
        d, v, surface = cfg.beads.diameter, cfg.intruder.velocity, cfg.cell.fill_height
        drag = self.drag.compute(h, f, d_mean=d, velocity=v, surface=surface)
        say("drag force", 1, 2)
        fl, tl, note = fluctuations_of(
            h, f, surface=surface, d_mean=d, velocity=v,
            start_height=drag.summary["initial_peak_height"],
            fluctuations=self.fluctuations, top_layers=self.top_layers)
        say("drag force", 2, 2)
        piv = self._piv(exp, drag, t, progress) if exp.images and self.images else None
        info = {"path": str(exp.path), "name": cfg.name, "samples": len(exp.log.time),
                "blocks": len(t), "images": len(exp.images), "d_mean": d, "velocity": v,
                "intruder_depth": cfg.intruder.depth, "intruder_length":
                cfg.intruder.length, "intruder_thickness": cfg.intruder.thickness,
                "tare": float(np.mean(exp.tare)), "tare_rule": str(cfg.force.tare),
                "conversion": "drag force per unit depth = sign (force - tare) / "
                              "intruder depth [N/m]"}
        params = {"drag": self.drag.parameters(), "fluctuations":
                  self.fluctuations.parameters(), "average [s]": self.average,
                  "zones": {"thresholds": list(self.zones.thresholds)},
                  "piv": {k: list(v) if isinstance(v, tuple) else v
                          for k, v in self.piv_options.items()}}
        return ExperimentResults(info, params, drag, fl, tl, note,
                                 {"time": t, "height": h, "drag_force": f}, piv)

    def _piv(self, exp, drag, t, progress) -> dict:
        """The PIV fields' v* maps, zones and cone (see ExperimentResults.piv)."""
        cfg = exp.config
        ds = exp.piv(progress=progress, workers=self.workers, **self.piv_options)
        v_star = ds.v_star.values
        x, y = ds.x.values, ds.y.values
        heights = ds.intruder_height.values
        phases = label_phases(ds.time.values, drag, axis=t).labels
        dx = float(abs(x[1] - x[0])) if len(x) > 1 else 1.0
        zones = self.zones.compute(v_star, np.isfinite(v_star).astype(float), dx)
        cone = None
        if cfg.camera.follows_intruder:  # the fields are in the intruder's frame
            xi = cfg.intruder_x
            cone = self.cone.compute(
                v_star, x, y, heights, phases, y_top=0.5 * cfg.intruder.thickness,
                length=cfg.intruder.length, cell=(-xi, cfg.cell.width - xi),
                surfaces=[cfg.cell.fill_height - hh for hh in heights])
        vortices = None
        if cfg.camera.follows_intruder:  # grad v does not see the camera's velocity
            fields = ds[["velocity_x", "velocity_y"]].assign_attrs(
                frame="intruder", intruder_speed=cfg.intruder.velocity)
            vortices = Vortices(cfg.intruder.length, cfg.beads.diameter).compute(fields)
        return {"time": ds.time.values, "height": heights, "phases": phases,
                "v_star": v_star, "x": x, "y": y, "zones": zones, "cone": cone,
                "vortices": vortices,
                "valid_fraction": float(np.nanmean(ds.valid_fraction.values))}

    def write(self, results: ExperimentResults, out) -> dict:
        """The figures, summary.json and report.html of `results` into out."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        results.figures = [p.name for p in _figures(results, out) if p.suffix == ".png"]
        summary = results.to_dict()
        write_page(out, summary, _html(results, summary, out))
        return summary

    def make(self, exp, out, progress=None) -> dict:
        return self.write(self.compute(exp, progress), out)


def _figures(r: ExperimentResults, out: Path) -> list[Path]:
    from ..plots.common import save
    from ..plots.report import zone_maps

    depth = r.experiment["intruder_depth"]
    paths = []
    ax = r.drag.plot()
    ax.set_title(f"{r.experiment['name']}: measured force / intruder depth "
                 f"({depth * MM:g} mm), {r.parameters['average [s]'] * 1e3:g} ms means",
                 fontsize=9)
    paths += save(ax.figure, out / "drag_force")
    if r.drag.sensitivity is not None:
        paths += save(r.drag.plot_sensitivity().figure, out / "event_sensitivity")
    if r.fluctuations is not None:
        spectrum, amplitude = fluctuation_axes(r.fluctuations, r.parameters["fluctuations"],
                                               r.drag.summary.get("free_surface_height"))
        paths += save(spectrum.figure, out / "spectrum") + save(amplitude.figure,
                                                                out / "amplitude")
    if r.piv is not None:
        p = r.piv
        paths += save(p["zones"].plot(height=p["height"], area="the area PIV measures").figure, out / "zone_areas")
        picks = sorted({int(k) for k in np.linspace(0, len(p["time"]) - 1, 3)})
        maps = [(f"H = {p['height'][k] * MM:.1f} mm", p["v_star"][k]) for k in picks]
        x, y = p["x"], p["y"]
        L, T = r.experiment["intruder_length"], 0.5 * r.experiment["intruder_thickness"]
        paths += zone_maps(out / "zones", maps, x, y, r.parameters["zones"]["thresholds"],
                           [(-L / 2, L / 2, -T, T)] * len(maps), (x[0], x[-1]))
        if p["cone"] is not None:
            paths += save(p["cone"].plot().figure, out / "cone_phases")
        if p["vortices"] is not None and len(p["vortices"].time):
            paths += save(p["vortices"].plot().figure, out / "vortices")
    return paths


SECTIONS = [
    ("Drag force", ["drag_force.png", "event_sensitivity.png", "spectrum.png",
                    "amplitude.png"],
     "The measured force per unit depth against H with the loading/rupture events; the "
     "count and spacing of events against the least relative drop; the premultiplied "
     "spectrum of F/<F> - 1 against travel; the fluctuations' amplitude against H."),
    ("Mobility zones and cone (PIV)", ["zones.png", "zone_areas.png", "cone_phases.png"],
     "v* zones of the PIV fields at three heights, their shares of the measured area "
     "against H, and the cone angle fitted from the tips per phase against H."),
    ("Vortices at the intruder's tips (PIV)", ["vortices.png"],
     "Vorticity of the PIV fields at the pair of the strongest tip vortex, with the "
     "detected vortices (swirling strength above its threshold) and the tips' search "
     "circles."),
]


def headline(r: ExperimentResults) -> list[tuple]:
    """(quantity, value, error, unit, note) of the study's numbers that an experiment
    gives, named and written as in a run's headline (report.headline, report.numbers)."""
    rows = drag_rows(r.drag.summary)
    groups = {name: res.to_dict() for name, res in (("fluctuations", r.fluctuations),
                                                     ("top_layers", r.top_layers)) if res}
    groups["parameters"] = r.parameters  # the lengths of the method, in the rows' notes
    rows += [row for row in fluctuation_rows(groups) if row[0] not in NEEDS_CONTACTS]
    if r.piv is not None:
        z = r.piv["zones"]
        zd = z.to_dict()
        rows += [(f"{label} zone", zd[f"{zone}_fraction"], None, "1",
                  "share of the area PIV measures, mean over the image pairs")
                 for zone, label in z.labels().items()]
        if r.piv["cone"] is not None:
            c = r.piv["cone"].to_dict().get("loading", {})
            rows.append(("cone opening angle beta", c.get("beta_deg", math.nan), None,
                         "deg", "median over the loading pairs, fitted from the tips"))
        if r.piv["vortices"] is not None:
            f = r.piv["vortices"].fraction
            rows.append(("frames with a vortex at the left / right tip", f[0], None, "1",
                         f"right: {_g(f[1])}; of {len(r.piv['vortices'].time)} image "
                         "pairs"))
    return rows


def _html(r: ExperimentResults, summary: dict, out: Path) -> str:
    sections = [{"title": t, "caption": c,
                 "figures": [e for e in (embed(out / n) for n in names) if e]}
                for t, names, c in SECTIONS]
    groups = [g for g in ("experiment", "drag", "fluctuations", "top_layers", "zones",
                          "vortices") if g in summary]
    return render("experiment.html.j2", path=r.experiment["path"],
                  name=r.experiment["name"], note=r.note,
                  headline=[(q, _g(v), _g(e, 2) if e is not None else "",
                             UNIT_SHOWN.get(u, u), n) for q, v, e, u, n in headline(r)],
                  not_measured=list(NOT_MEASURED.items()), sections=sections,
                  tables=[(g, key_rows(summary, g)) for g in groups],
                  parameters=json.dumps(summary["parameters"], indent=1))


__all__ = ["ExperimentReport", "ExperimentResults", "NOT_MEASURED", "headline"]
