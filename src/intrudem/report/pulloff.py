"""`intrudem report RUN --out DIR`: every analysis of docs/model.md#analyses on a run, its
figures, summary.json and a self-contained report.html (docs/analysis.md).

A pipeline of separate pieces (docs/architecture.md, "The report"):

    stages (report.stages)  ->  ReportResults  ->  figures (report.figures.draw)
                                               ->  headline (report.headline)
                                               ->  summary.json, report.html (report.page)

    run, rep = open_run("runs/quick"), Report(drag=DragEvents(min_separation=2e-3))
    results = rep.compute(run)                       # numbers and maps, no files
    results.drag.plot(); results.cone.beta_deg        # in a notebook
    summary = rep.write(results, run, "runs/quick/report")  # figures, summary.json, HTML
    summary = rep.make(run, "runs/quick/report")      # both
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..analysis import (BedResult, ConeAngle, ConePhaseResult, ConeResult, DragEvents,
                        DragResult, FabricResult, FluctuationResult, Fluctuations,
                        ForceNetwork, Friction, FrictionByHeight,
                        FrictionHeightResult, FrictionResult, MobilityZones, NetworkResult,
                        Percolation, PercolationResult, PhaseResult, RegionalFabric,
                        TopLayerResult, TopLayers, VortexResult, ZonePhaseResult, ZoneResult,
                        ZonesByPhase, binned_mean)
from ..analysis.result import clean
from ..errors import IntrudemError, check_positive
from .html import UNIT_SHOWN, embed, render
from .html import number as _g
from .verdicts import FLAGGED, beside_study, convergence_flags, status_of
from .turning import CAPTION, FIGURES, IntruderAnalysis, IntruderResult, applies
from .headline import headline_rows, headline_sentences
from .page import key_rows, write_page
from ..progress import stage_updates
from . import stages
from .figures import draw

@dataclasses.dataclass
class ReportMaps:
    """The coarse-grained maps the figures need. Lab frame: grid x (nx,), y (ny,) [m]
    up to top [m]; v_star: frame index -> v* map (ny, nx) inside the bed (NaN outside)
    at map_frames and the snapshot frame; centre_line (n, ny): v_y / V on the vertical
    line through the intruder, per frame. Intruder frame: grid cone_x, cone_y [m] from
    its centre; cone_v_star (B, ny, nx) each height bin's mean lab-frame v*, with its
    label; flow: (x, y, v_x, v_y [m/s] relative to the intruder, bin height [m]) of the
    bin holding the snapshot, or None."""

    x: np.ndarray
    y: np.ndarray
    top: float
    v_star: dict
    map_frames: list
    snapshot: int
    centre_line: np.ndarray
    cone_x: np.ndarray
    cone_y: np.ndarray
    cone_v_star: np.ndarray
    cone_labels: list
    flow: tuple | None


@dataclasses.dataclass
class ReportResults:
    """Everything the report computed on a run, before any file is written.

    run: what was analysed (path, status, counts, d_mean [m], velocity [m/s], version);
    parameters: of every analysis; drag: DragResult; network, friction: means over the
    frames (NaN without contact tables); zones: ZoneResult per frame; cone: ConeResult;
    bed: BedResult; series: per-frame arrays (n,) (frame_height [m], frame_time [s],
    the bed, network and friction quantities); maps: ReportMaps; contacts: whether the
    run has contact tables; figures: file names, filled by Report.write; percolation,
    fabric: per frame (the strong network from the intruder to the walls, regional
    fabric); vortices: at the intruder's tips, per frame of the cone's bins."""

    run: dict
    parameters: dict
    drag: DragResult
    network: NetworkResult
    friction: FrictionResult
    zones: ZoneResult
    cone: ConeResult
    bed: BedResult
    series: dict
    maps: ReportMaps
    contacts: bool
    figures: list = dataclasses.field(default_factory=list)
    # per frame, the network's, the vortices' and the by-phase analyses (None: not
    # computed, e.g. no contact tables)
    percolation: list | None = None   # PercolationResult per frame
    fabric: list | None = None        # FabricResult per frame (regions top, left, right)
    vortices: VortexResult | None = None  # over the frames of the cone's height bins
    phases: PhaseResult | None = None     # each frame's loading/rupture/quiet phase
    cone_phase: ConePhaseResult | None = None   # per-frame cone fits by phase and H
    zones_phase: ZonePhaseResult | None = None  # zone fractions by phase and H
    friction_height: FrictionHeightResult | None = None  # mu* and sliding against H
    vortex_heights: np.ndarray | None = None  # (T,) [m] H of the vortices' frames
    # the stiffness study's verdicts at the run's k_n and dt (convergence_flags)
    convergence: dict | None = None
    # a turning or spring-driven intruder's torque and stick-slip (intruder_report)
    intruder: IntruderResult | None = None
    # the threshold-free measures of the drag force and the three top layers (None,
    # with the reason in fluctuation_note, for a pull-off too short for them)
    fluctuations: FluctuationResult | None = None
    top_layers: TopLayerResult | None = None
    fluctuation_note: str = ""

    GROUPS = ("drag", "network", "friction", "zones", "cone", "bed")

    def units(self) -> dict[str, str]:
        """The unit of every number of the summary, by "group.name"."""
        out = {f"{g}.{k}": u for g in self.GROUPS for k, u in
               type(getattr(self, g)).UNITS.items()}
        out["network.snapshot_height"] = "m"
        out.update({f"percolation.{k}": u for k, u in PercolationResult.UNITS.items()})
        for name in ("cone_phase", "zones_phase", "friction_height"):
            result = getattr(self, name)
            if result is not None:
                out.update({f"{name}.{k}": u for k, u in type(result).UNITS.items()})
        for region in (self.fabric[0].regions if self.fabric else ()):
            out.update({f"fabric.{region}.{k}": u for k, u in FabricResult.UNITS.items()})
        out.update({f"vortices.{k}": u for k, u in VortexResult.UNITS.items()})
        for name, result in (("fluctuations", self.fluctuations),
                             ("top_layers", self.top_layers)):
            if result is not None:
                out.update({f"{name}.{k}": u for k, u in type(result).UNITS.items()})
        if self.intruder is not None:
            out.update(self.intruder.units)
        return out

    def extra_series(self) -> dict:
        """Per-frame series of the network's, the vortices' and the by-phase analyses (over
        the regular frames; vortices over the cone bins' frames, with their own
        heights)."""
        out = {}
        if self.phases is not None:
            out["phase"] = list(self.phases.labels)
            out["phase_event"] = self.phases.event
        if self.cone_phase is not None:  # each frame's cone (the ensemble bins it by H)
            out["cone_frame_height [m]"] = self.cone_phase.frame_heights
            out["cone_frame_beta_deg"] = self.cone_phase.frame_beta_deg
            out["cone_frame_phase"] = list(self.cone_phase.labels)
        if self.percolation:
            out["percolates"] = [r.percolates for r in self.percolation]
            out["chain_contacts"] = [r.chain_contacts for r in self.percolation]
        if self.fabric:
            for region in self.fabric[0].regions:
                out[f"fabric_anisotropy_{region}"] = [f[region].anisotropy
                                                      for f in self.fabric]
        if self.vortices is not None:
            v = self.vortices
            out["vortex_time [s]"] = v.time
            for t, tip in enumerate(v.tips):
                out[f"vortex_{tip}_present"] = v.present[:, t]
                out[f"vortex_{tip}_circulation [m^2/s]"] = v.circulation[:, t]
        return out

    def extra_groups(self) -> dict:
        """summary.json's groups of the network's, the vortices' and the by-phase analyses:
        percolation (fractions of frames; chains: means over the frames that have one),
        fabric (per region, means over frames), vortices (per tip)."""
        out = dict(self.intruder.groups) if self.intruder is not None else {}
        if self.fluctuations is not None:
            out["fluctuations"] = self.fluctuations.to_dict()
            out["top_layers"] = self.top_layers.to_dict()
        if self.phases is not None:
            out["phases"] = {"frames": dict(self.phases.counts)}
        for name in ("cone_phase", "zones_phase", "friction_height"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name).to_dict()
        if self.percolation:
            out["percolation"] = PercolationResult.mean(self.percolation).to_dict()
            out["percolation"]["by_height"] = binned_mean(
                self.series["frame_height"], [float(r.percolates) for r in self.percolation])
        if self.fabric:
            out["fabric"] = FabricResult.mean(self.fabric).to_dict()
        if self.vortices is not None:
            out["vortices"] = self.vortices.summary(self.vortex_heights)
        return out

    def to_dict(self) -> dict:
        """summary.json: the numbers by analysis, the per-frame series, units, figures,
        notes (JSON-able; NaN as None)."""
        zones = self.zones
        series = {"frame_height [m]": self.series["frame_height"],
                  "frame_time [s]": self.series["frame_time"],
                  **{k: v for k, v in self.series.items()
                     if k not in ("frame_height", "frame_time")},
                  **{f"zones_{k}": getattr(zones, k) for k in ZoneResult.UNITS},
                  "cone_H [m]": self.cone.heights,
                  "cone_beta_deg": self.cone.bin_beta_deg,
                  "cone_beta_error_deg": self.cone.bin_beta_error_deg,
                  **self.extra_series()}
        snap = self.maps.snapshot
        flags = self.convergence or {}
        return clean({
            "run": self.run, "parameters": self.parameters,
            "headline": [{**dict(zip(("quantity", "value", "error", "unit", "note"), r)),
                          "convergence": status_of(flags, r[0])}
                         for r in headline_rows(self)],
            "convergence": flags,
            "drag": self.drag.to_dict(),
            "network": {"snapshot_height": self.series["frame_height"][snap],
                        **self.network.to_dict()},
            "friction": self.friction.to_dict(), "zones": self.zones.to_dict(),
            "cone": self.cone.to_dict(), "bed": self.bed.to_dict(),
            **self.extra_groups(), "series": series,
            "units": self.units(), "figures": list(self.figures),
            "notes": {"averages": "network, friction and zones: means over all frames; "
                                  "their values per frame are under series",
                      "contacts": "recorded" if self.contacts else
                      "the run has no contact tables (recording.contacts = false): no "
                      "force network and no friction analysis",
                      "dilatancy": "phi_start / phi_end - 1: relative growth of the bed's "
                                   "volume below its free surface",
                      "fluctuations": self.fluctuation_note or "threshold-free measures of "
                                      "the drag force over the pull-off in the bed",
                      "headline": "values in the units shown (lengths in mm); error: the "
                                  "spread or fit error named in note; convergence: the "
                                  "stiffness study's verdict at this run's k_n and dt "
                                  "(docs/validation.md)"}})

    def cone_angle(self) -> tuple[float, float, float, str]:
        """The study's beta [deg], its error [deg], H_beta [m] and how they were
        measured: the medians over the loading frames fitted from the tips
        (docs/model.md#analyses; error: half the interquartile range), else the fit of
        the height bins' mean maps."""
        if self.cone_phase is not None:
            load = self.cone_phase.phase("loading")
            if np.isfinite(load["beta_deg"]):
                return (float(load["beta_deg"]), 0.5 * float(load["beta_iqr_deg"]),
                        float(load["H_beta"]),
                        f"median of {load['fitted']} loading frames, sides from the tips; "
                        "error: half the interquartile range")
        return (self.cone.beta_deg, self.cone.beta_error_deg, self.cone.H_beta,
                f"{self.cone.bins} height bins' mean maps; error: fit or spread")


class Report:
    """Every analysis and figure of a run.

    drag, network, friction, zones, cone: the analysis objects (defaults as in their
    classes); dx [m]: grid of the coarse graining (default d_mean / 4, twice the default
    of `intrudem cg`: maps for figures and zone areas do not need more); snapshot_height
    [m]: the H of the single-frame figures (default the middle of the pull-off's depth);
    heights: the number of v* maps; cone_bins: height bins whose frames are averaged in
    the intruder's frame for the cone; animation_frames: frames of the movie (0: none);
    figures: False writes the numbers alone (summary.json and a page without figures, a
    small part of a report's time: what an ensemble needs);
    percolation, fabric: the strong-network and regional-fabric analyses of each frame;
    vortex_options: keyword arguments of analysis.Vortices (threshold, min_area,
    search_radius, phi_min), applied to the intruder-frame fields of the cone's bins;
    intruder: the torque and stick-slip analyses of a turning or spring-driven
    intruder (report.turning; an intruder turning in place gets only those); batch,
    burst_batch: frames coarse-grained at once (memory, not results)."""

    def __init__(self, *, drag: DragEvents | None = None, network: ForceNetwork | None = None,
                 friction: Friction | None = None, zones: MobilityZones | None = None,
                 cone: ConeAngle | None = None, dx: float | None = None,
                 snapshot_height: float | None = None, heights: int = 5, cone_bins: int = 5,
                 animation_frames: int = 40, percolation: Percolation | None = None,
                 fabric: RegionalFabric | None = None, vortex_options: dict | None = None,
                 intruder: IntruderAnalysis | None = None, batch: int = 16,
                 burst_batch: int = 32, fluctuations: Fluctuations | None = None,
                 top_layers: TopLayers | None = None, figures: bool = True):
        self.drag = drag or DragEvents()
        self.fluctuations = fluctuations or Fluctuations()
        self.top_layers = top_layers or TopLayers(fluctuations=self.fluctuations,
                                                  events=self.drag)
        self.intruder = intruder or IntruderAnalysis()
        self.percolation = percolation or Percolation()
        self.fabric = fabric or RegionalFabric()
        # Vortices needs the intruder's length and d_mean, known only from the run
        self.vortex_options = dict(vortex_options or {})
        self.network = network or ForceNetwork()
        self.friction = friction or Friction()
        self.zones = zones or MobilityZones()
        self.cone = cone or ConeAngle()
        for name, value, least in (("heights", heights, 1), ("cone_bins", cone_bins, 1),
                                   ("animation_frames", animation_frames, 0),
                                   ("batch", batch, 1), ("burst_batch", burst_batch, 1)):
            if int(value) != value or value < least:
                raise IntrudemError(f"report: {name} must be an integer >= {least}, "
                                    f"got {value}")
        if dx is not None:
            check_positive("report: dx", dx, "m")
        self.dx, self.snapshot_height = dx, snapshot_height
        self.heights, self.cone_bins = int(heights), int(cone_bins)
        self.animation_frames = int(animation_frames)
        self.batch, self.burst_batch = int(batch), int(burst_batch)
        self.figures = bool(figures)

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
                "snapshot_height [m]": self.snapshot_height, "heights": self.heights,
                "animation_frames": self.animation_frames,
                "percolation": {"strong [<F_n>]": self.percolation.strong,
                                "walls": list(self.percolation.walls)},
                "fabric": {"by": self.fabric.by, "regions": "top, left, right "
                           "(analysis.intruder_regions)"},
                "vortices": self.vortex_options or "analysis.Vortices defaults",
                "fluctuations": self.fluctuations.parameters(),
                "top_layers": {"windows [m]": list(self.top_layers.windows),
                               "fractions [1]": list(self.top_layers.fractions),
                               "levels [1]": list(self.top_layers.levels),
                               "bin [m]": self.top_layers.bin},
                "intruder": {"bins": self.intruder.bins,
                             "min_drop [<spring force>]": self.intruder.min_drop}}

    def make(self, run, out_dir, progress=None) -> dict:
        """compute, then write: the whole report of `run` into out_dir; the summary. An
        intruder turning in place gets the intruder analyses alone."""
        if run.config.pulloff.motion == "rotate":
            return self.intruder.write_alone(run, out_dir)
        return self.write(self.compute(run, progress), run, out_dir, progress)

    # ----------------------------------------------------------------- analyses
    def compute(self, run, progress=None) -> ReportResults:
        """Every analysis on `run` (an open run file), stage by stage (report.stages);
        writes nothing. progress: a Bar (intrudem.progress), told each stage's frames."""
        say = stage_updates(progress)
        s = stages.Setup.of(run, self.dx)
        fr = stages.frames_stage(s, self.network, self.friction, self.percolation,
                                 self.fabric, say)
        dr = stages.drag_stage(s, self.drag, fr.surface)
        lab = stages.lab_stage(s, fr.series, fr.surface, self.zones, self.heights,
                               self.snapshot_height, self.batch, say)
        phi_min = self.zones.phi_min
        cone = stages.cone_stage(s, lab, fr.surface, self.cone, self.cone_bins, phi_min,
                                 self.vortex_options, say)
        cone_phase = stages.cone_phase_stage(s, lab, cone, dr, fr.surface, self.cone,
                                             self.cone_bins, phi_min, self.burst_batch, say)
        zones_phase = ZonesByPhase(bins=self.cone_bins).compute(lab.zones, s.heights,
                                                                dr.phases.labels)
        # H_beta of the study's cone (the loading frames'), as in the headline
        h_beta = (cone_phase.phase("loading")["H_beta"] if cone_phase is not None
                  and np.isfinite(cone_phase.phase("loading")["H_beta"])
                  else cone.cone.H_beta)
        fl = stages.fluctuation_stage(s, fr, dr, self.fluctuations, self.top_layers)
        friction_height = (FrictionByHeight().compute(
            fr.frictions, s.heights, H_beta=h_beta, surface=fr.surface, y_top=s.thick / 2,
            top_layer=dr.drag.summary.get("last_event_height")) if fr.frictions else None)
        cfg, run = s.cfg, s.run
        return ReportResults(
            run={"path": str(run.path), "status": run.status,
                 "particles": len(run.diameter), "frames": s.n, "samples": s.samples,
                 "d_mean [m]": s.d, "velocity [m/s]": cfg.pulloff.velocity,
                 "intrudem_version": run.attrs.get("intrudem_version"),
                 "git_commit": run.attrs.get("git_commit", "unknown")},
            parameters=self.parameters(s.dx), drag=dr.drag, network=fr.network,
            friction=FrictionResult.mean(fr.frictions), zones=lab.zones, cone=cone.cone,
            bed=BedResult.from_frames(fr.series["free_surface"],
                                      fr.series["solid_fraction"]),
            series=fr.series,
            maps=ReportMaps(lab.grid.x, lab.grid.y, lab.top, lab.maps, lab.map_frames,
                            lab.snapshot, lab.centre_line, cone.grid.x, cone.grid.y,
                            np.array(cone.maps), cone.labels, cone.flow),
            contacts=fr.contacts, percolation=fr.chains or None, fabric=fr.fabrics or None,
            vortices=(VortexResult.concatenate(cone.vortex_parts) if cone.vortex_parts
                      else None),
            phases=dr.phases, cone_phase=cone_phase, zones_phase=zones_phase,
            friction_height=friction_height,
            vortex_heights=s.heights[cone.frame_ks] if cone.vortex_parts else None,
            convergence=convergence_flags(cfg),
            intruder=self.intruder.compute(run) if applies(cfg) else None,
            fluctuations=fl.fluctuations, top_layers=fl.top_layers,
            fluctuation_note=fl.note)

    # ----------------------------------------------------------------- files
    def write(self, results: ReportResults, run, out_dir, progress=None) -> dict:
        """The figures (plots.report.draw; none unless self.figures), summary.json and
        report.html of `results` (from compute on `run`, whose frames the figures draw)
        into out_dir; returns the summary."""
        bursts = run.frames(run.frame_burst >= 0)  # for the event figure
        run = run.frames(run.regular_frames)  # the frames compute used
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        if self.figures:
            paths = draw(results, run, out, animation_frames=self.animation_frames,
                         progress=progress, bursts=bursts)
            if results.intruder is not None:
                paths += self.intruder.figures(results.intruder, out)
        results.figures = [p.name for p in paths]
        summary = results.to_dict()
        write_page(out, summary, render_html(results, out))
        return summary


# --------------------------------------------------------------------- HTML
# (title, figure files, summary group of the section, caption)
SECTIONS = [
    ("Setup", ["setup.png"], "run", "The preparation's starting lattice, the bed at rest, "
     "and the pull-off."),
    ("Drag force", ["drag_force.png", "event_sensitivity.png", "spectrum.png",
                    "amplitude.png"], "drag", "Drag force against H with the "
     "loading/rupture events; inset: their drop against H and its linear fit; the count "
     "and spacing of events against the least relative drop; without a threshold: the "
     "premultiplied spectrum of F/<F> - 1 against travel and the fluctuations' amplitude "
     "against H, with the H where its fit over the upper bed reaches zero."),
    ("Force network", ["force_network.png", "event.png", "network_speed.png",
                       "fn_distribution.png", "network_stats.png"], "network",
     "Contacts as segments (width and colour by F_n); the largest event before its peak, "
     "at it and after the drop (the frames of a burst when one covers it); the network "
     "over the coarse-grained speed."),
    ("Friction mobilisation", ["friction.png", "mu_star.png", "friction_height.png"],
     "friction", "mu* at the contacts and the Coulomb cone; mean |mu*| against H; mean "
     "|mu*| and the sliding fraction in height bins, with H_beta and the top layer."),
    ("Liquid bridges", ["bridges.png"], "bridges", "A wet bed's bridges at the snapshot "
     "height over its force network: between disks centre to centre, coloured by their "
     "attraction, dashed across a gap; dots: disks bridged to a wall or the intruder."),
    ("Mobility zones and cone", ["zones.png", "zone_areas.png", "cone.png",
                                 "cone_angle.png", "centre_line.png", "intruder_flow.png"],
     "zones", "v* zones at several heights, their areas, the cone angle, the centre-line "
     "vertical velocity (against H; against time where H goes back, as in a spring's "
     "slips) and the flow in the intruder's frame."),
    ("Bed", ["solid_fraction.png"], "bed", "Solid fraction and dilatancy."),
    ("By loading/rupture phase", ["cone_phases.png", "zone_phases.png"], "cone_phase",
     "The cone angle fitted on each frame, from the intruder's tips, median and quartiles "
     "per phase against H (the paper measures it in loading frames); the zone fractions "
     "per phase against H."),
    ("Force-network percolation and fabric", ["percolation.png", "fabric.png"],
     "percolation", "Whether the strong network (F_n above its mean) joins the intruder to "
     "a side wall, and the fabric anisotropy above the intruder and beside it, against H."),
    ("Vortices at the intruder's tips", ["vortices.png"], "vortices",
     "Vorticity in the intruder's frame at the frame of the strongest tip vortex, with "
     "the detected vortices (swirling strength above its threshold) and the tips' search "
     "circles."),
    ("Intruder: torque and stick-slip", list(FIGURES), "stick_slip", CAPTION),
]
def render_html(results: ReportResults, out: Path) -> str:
    """report.html from templates/report.html.j2: the headline sentences and table, the
    figures of out (embedded: the page is self-contained), the key tables."""
    summary = results.to_dict()
    text, rows = headline_sentences(results), headline_rows(results)
    flags = results.convergence or {}
    sections = [{"title": title, "caption": caption,
                 "figures": [e for e in (embed(out / n) for n in names) if e]} for title, names, _, caption
                in SECTIONS]
    movie = next((f for f in results.figures if f.startswith("pulloff.")), None)
    groups = [g for g in [g for _, _, g, _ in SECTIONS] + ["cone", "fabric", "phases",
                                                            "zones_phase", "friction_height",
                                                            "fluctuations", "top_layers",
                                                            "blade"]
              if g in summary]  # the network's groups need contact tables
    return render("report.html.j2",
        path=results.run["path"], sentences=text,
        study=beside_study(rows, flags, _g),
        headline=[(q, _g(v), _g(e, 2) if e is not None else "", UNIT_SHOWN.get(u, u), note,
                   status_of(flags, q)) for q, v, e, u, note in rows],
        convergence=flags, flagged=FLAGGED,
        sections=sections, movie=embed(out / movie) if movie else None,
        tables=[(g, key_rows(summary, g)) for g in groups],
        parameters=json.dumps(summary["parameters"], indent=1))


__all__ = ["Report", "ReportResults", "ReportMaps", "render_html"]
