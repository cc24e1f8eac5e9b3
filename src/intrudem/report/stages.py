"""The stages of a pull-off's report (`Report.compute`), each a function of the run and of
what earlier stages found, returning a small dataclass: the frames' bed, network and
friction; the drag force and each frame's loading/rupture phase; the lab-frame coarse
graining (zones, centre line, maps); the intruder-frame cone by height bins (with the
tips' vortices); each frame's cone by phase. The analyses are those of docs/model.md
(analyses) with the parameters of the `Report` that calls them.

Coarse graining runs in batches of frames (`batch` frames at a time, `burst_batch` for
the bursts' frames): the fields of one batch are in memory at once; the results do not
depend on the batch size."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..analysis import (ConeBins, ConeByPhase, ConeResult, NetworkResult, PhaseResult,
                        Vortices, ZoneResult, bed_state, fluctuations_of, intruder_regions,
                        label_phases)
from ..errors import IntrudemError
from ..fields.cg import CoarseGraining, fields_from_run
from ..piv.compare import lab_velocity
from ..units import MM

# the per-frame quantities of bed_state, ForceNetwork and Friction kept under "series"
BED_SERIES = ("free_surface", "solid_fraction")
NETWORK_SERIES = ("coordination", "strong_fraction", "strong_force_share",
                  "fabric_anisotropy", "mean_normal_force")
FRICTION_SERIES = ("sliding_fraction", "mean_abs_mu_star_bulk", "mean_abs_mu_star_walls",
                   "mean_abs_mu_star_intruder")


def _silent(stage: str, done: int, total: int) -> None:
    pass


@dataclasses.dataclass
class Setup:
    """What every stage needs of the run: its regular frames (`run`) and its bursts'
    frames (`bursts`), counts, d_mean [m], the intruder's length and thickness [m], the
    cell's x range [m], the pull-off speed |V| [m/s], the intruder's x [m], the frames'
    H (n,) [m] and the coarse-graining grid dx [m]."""
    run: object
    bursts: object
    cfg: object
    n: int
    samples: int
    d: float
    length: float
    thick: float
    cell: tuple[float, float]
    speed: float
    x_i: float
    heights: np.ndarray
    dx: float

    @classmethod
    def of(cls, run, dx: float | None) -> "Setup":
        # the regular frames for every analysis by height (bursts would weigh their
        # heights more); the bursts' frames, resolved in time, join the cone by phase
        bursts = run.frames((run.frame_burst >= 0) & ~run.regular_frames)
        run = run.frames(run.regular_frames)
        cfg = run.config
        n, samples = run.n_frames, len(run.timeseries["time"])
        if n < 2 or samples < 5:
            raise IntrudemError(f"{run.path}: a report needs a run with at least two frames "
                                f"and five samples (it has {n} and {samples})")
        d = cfg.particles.d_mean
        return cls(run, bursts, cfg, n, samples, d, cfg.intruder.length,
                   cfg.intruder.thickness, (0.0, cfg.cell.width), abs(cfg.pulloff.velocity),
                   float(run.walls[run.wall_index("intruder"), 0]),
                   np.asarray(run.frame_height, dtype=float), dx or d / 4)


@dataclasses.dataclass
class FrameStage:
    """Per frame: the series (n,) of the bed, network and friction; the network's mean;
    each frame's FrictionResult, PercolationResult and FabricResult (empty without
    contact tables); the free surface of the first frame [m]."""
    series: dict
    network: NetworkResult
    frictions: list
    chains: list
    fabrics: list
    surface: float
    contacts: bool


def frames_stage(s: Setup, network, friction, percolation, fabric, say=_silent) -> FrameStage:
    """The bed's state, and with contact tables the network, friction, percolation and
    regional fabric, of every frame."""
    run = s.run
    contacts = bool(s.cfg.recording.contacts)  # without tables: no network, no friction
    beds, networks, frictions, chains, fabrics = [], [], [], [], []
    for k in range(s.n):
        f = run.frame(k)
        beds.append(bed_state(f.position, run.diameter, s.cell, s.d, s.length * s.thick,
                              f.intruder_height))
        if contacts:
            c = f.contacts
            networks.append(network.compute(c, len(run.diameter)))
            frictions.append(friction.compute(c, run.wall_names))
            chains.append(percolation.compute(c, f.position))
            regions = intruder_regions(s.x_i, f.intruder_height, s.length, s.thick, s.cell,
                                       beds[-1]["free_surface"], s.d)
            fabrics.append(fabric.compute(c, f.position, regions))
        say("frames", k + 1, s.n)
    n = s.n
    series = {"frame_height": s.heights,
              "frame_time": np.asarray(run.frame_time, dtype=float),
              **{q: np.array([b[q] for b in beds]) for q in BED_SERIES},
              **{q: np.array([getattr(r, q) for r in networks] or np.full(n, np.nan))
                 for q in NETWORK_SERIES},
              **{q: np.array([getattr(r, q) for r in frictions] or np.full(n, np.nan))
                 for q in FRICTION_SERIES}}
    mean = dataclasses.replace(NetworkResult.mean(networks), fn_histogram_bins=network.bins)
    return FrameStage(series, mean, frictions, chains, fabrics,
                      float(series["free_surface"][0]), contacts)


@dataclasses.dataclass
class DragStage:
    """The drag-force analysis (DragResult) and each frame's phase (PhaseResult)."""
    drag: object
    phases: PhaseResult


def drag_stage(s: Setup, drag_events, surface: float) -> DragStage:
    """Events of the recorded drag force, and each frame's phase in its loading/rupture
    cycle from the drag series by time."""
    ts = s.run.timeseries
    drag = drag_events.compute(np.asarray(ts["intruder_height"]),
                               np.asarray(ts["drag_force"]), d_mean=s.d, velocity=s.speed,
                               surface=surface)
    return DragStage(drag, label_phases(s.run.frame_time, drag, axis=ts.time.values))


@dataclasses.dataclass
class LabStage:
    """The lab-frame coarse graining: its grid (`grid`, a CoarseGraining) up to top [m];
    the deepest H of the maps [m]; the frames of the v* maps, the snapshot frame and its
    H [m]; the zones (ZoneResult over all frames); the centre line v_y / V (n, ny); the
    v* maps (frame index -> (ny, nx))."""
    grid: CoarseGraining
    top: float
    deepest: float
    map_frames: list
    snapshot: int
    snapshot_height: float
    zones: ZoneResult
    centre_line: np.ndarray
    maps: dict


def lab_stage(s: Setup, series: dict, surface: float, zones, heights: int,
              snapshot_height: float | None, batch: int, say=_silent) -> LabStage:
    """Coarse-grain every frame in the lab frame, `batch` frames at a time: the mobility
    zones, the vertical velocity on the line through the intruder, and the v* maps at
    `heights` heights and at the snapshot."""
    h = s.heights
    top = float(np.nanmax(series["free_surface"])) + s.cfg.particles.d_max
    lab = CoarseGraining(s.d, (0.0, s.cfg.cell.width, 0.0, top), dx=s.dx)
    deepest = max(min(h[-1], surface - 2 * s.length), h[0])
    map_frames = sorted({int(np.argmin(np.abs(h - x)))
                         for x in np.linspace(h[0], deepest, heights)})
    snap_h = snapshot_height if snapshot_height is not None else 0.5 * (h[0] + deepest)
    snap = int(np.argmin(np.abs(h - snap_h)))
    zone_parts, centre, maps = [], [], {}
    jc = int(np.argmin(np.abs(lab.x - s.x_i)))  # the vertical line through the intruder
    phi_min = zones.phi_min
    for start in range(0, s.n, batch):
        ks = list(range(start, min(start + batch, s.n)))
        ds = fields_from_run(s.run, lab, ks, stresses=False)
        vs, phi = ds.v_star.values, ds.solid_fraction.values
        zone_parts.append(zones.compute(vs, phi, s.dx))
        vy = ds.velocity_y.values[:, :, jc] / s.speed if s.speed else np.full(
            (len(ks), len(lab.y)), np.nan)
        centre += list(np.where(phi[:, :, jc] > phi_min, vy, np.nan))
        for i, k in enumerate(ks):
            if k in map_frames or k == snap:
                maps[k] = np.where(phi[i] > phi_min, vs[i], np.nan)
        say("coarse graining", ks[-1] + 1, s.n)
    return LabStage(lab, top, deepest, map_frames, snap, snap_h,
                    ZoneResult.concatenate(zone_parts), np.array(centre), maps)


@dataclasses.dataclass
class ConeStage:
    """The intruder-frame coarse graining in height bins: its grid (`grid`); per bin its
    mean v* map (B, ny, nx), mean H [m], frame count and label; the flow of the bin that
    holds the snapshot (x, y, v_x, v_y [m/s], H [m]); the cone fitted on the bins'
    maps (ConeResult); the vortices of each bin's frames; each frame's v* map with its
    frame index (the regular frames of the bins)."""
    grid: CoarseGraining
    maps: list
    heights: list
    counts: list
    labels: list
    flow: tuple | None
    cone: ConeResult
    vortex_parts: list
    frame_maps: list
    frame_ks: list


def _v_star(ds, speed: float, phi_min: float):
    """|v| / V in the lab frame of intruder-frame fields, NaN outside the bed."""
    vx, vy = lab_velocity(ds, "cg")
    return (np.hypot(vx, vy) / speed).where(ds.solid_fraction > phi_min)


def cone_stage(s: Setup, lab: LabStage, surface: float, cone_angle, bins: int,
               phi_min: float, vortex_options: dict, say=_silent) -> ConeStage:
    """The frames of each of `bins` height bins coarse-grained in the intruder's frame:
    the bin's mean v* map for the cone, its vortices at the tips, each frame's map."""
    h, length = s.heights, s.length
    rel = CoarseGraining(s.d, (-s.x_i, s.cfg.cell.width - s.x_i, -3 * length,
                               lab.top - h[0]), dx=s.dx, frame="intruder")
    edges = np.linspace(h[0], max(lab.deepest, h[0] + 1e-9), bins + 1)
    maps, cone_h, counts, labels, flow = [], [], [], [], None
    vortex_parts, frame_maps, frame_ks = [], [], []
    vortices = Vortices(length, s.d, **vortex_options)
    for b in range(bins):
        ks = [k for k in range(s.n) if edges[b] <= h[k] <= edges[b + 1]]
        if ks:
            ds = fields_from_run(s.run, rel, ks, stresses=False)
            bed = ds.solid_fraction > phi_min
            v_star = _v_star(ds, s.speed, phi_min)
            maps.append(v_star.mean("time").values)
            vortex_parts.append(vortices.compute(ds))
            frame_maps.append(v_star.values)
            frame_ks += ks
            cone_h.append(float(h[ks].mean()))
            counts.append(len(ks))
            labels.append(f"H = {edges[b] * MM:.0f}-{edges[b + 1] * MM:.0f} mm "
                          f"({len(ks)} frames)")
            if flow is None or edges[b] <= lab.snapshot_height <= edges[b + 1]:
                flow = (rel.x, rel.y, ds.velocity_x.where(bed).mean("time").values,
                        ds.velocity_y.where(bed).mean("time").values, cone_h[-1])
        say("cone", b + 1, bins)
    cone = (ConeBins(cone_angle).compute(
        np.array(maps), rel.x, rel.y, cone_h, counts, y_top=s.thick / 2, length=length,
        cell=(-s.x_i, s.cfg.cell.width - s.x_i), surfaces=[surface - x for x in cone_h])
        if maps else ConeResult(math.nan, math.nan, math.nan, math.nan, 0))
    return ConeStage(rel, maps, cone_h, counts, labels, flow, cone, vortex_parts,
                     frame_maps, frame_ks)


def cone_phase_stage(s: Setup, lab: LabStage, cone: ConeStage, drag: DragStage,
                     surface: float, cone_angle, bins: int, phi_min: float,
                     burst_batch: int, say=_silent):
    """The paper's cone: every frame fitted, by phase (loading frames) and height, the
    regular frames of the bins and the bursts' frames down to the same depth, the
    bursts `burst_batch` frames at a time (a ConePhaseResult, None without frames)."""
    frame_maps = list(cone.frame_maps)
    frame_h = list(s.heights[cone.frame_ks])
    frame_phase = list(drag.phases.labels[cone.frame_ks])
    bursts, times = s.bursts, s.run.timeseries.time.values
    burst_ks = [k for k in range(bursts.n_frames) if bursts.frame_height[k] <= lab.deepest]
    if burst_ks:
        burst_phases = label_phases(bursts.frame_time, drag.drag, axis=times)
        for start in range(0, len(burst_ks), burst_batch):
            ks = burst_ks[start:start + burst_batch]
            ds = fields_from_run(bursts, cone.grid, ks, stresses=False)
            frame_maps.append(_v_star(ds, s.speed, phi_min).values)
            say("cone (bursts)", start + len(ks), len(burst_ks))
        frame_h += list(bursts.frame_height[burst_ks])
        frame_phase += list(burst_phases.labels[burst_ks])
    if not frame_maps:
        return None
    return ConeByPhase(cone_angle, bins=bins).compute(
        np.concatenate(frame_maps), cone.grid.x, cone.grid.y, np.array(frame_h),
        np.array(frame_phase), y_top=s.thick / 2, length=s.length,
        cell=(-s.x_i, s.cfg.cell.width - s.x_i), surfaces=[surface - x for x in frame_h])


@dataclasses.dataclass
class FluctuationStage:
    """The threshold-free measures (FluctuationResult) and the three top layers
    (TopLayerResult), None with the reason in `note` where the pull-off is too short."""
    fluctuations: object
    top_layers: object
    note: str


def fluctuation_stage(s: Setup, fr: FrameStage, dr: DragStage, fluctuations,
                      top_layers) -> FluctuationStage:
    """The spectrum, autocorrelation and amplitude of the drag force, and the top layer
    from the amplitude, the last event and the frames' strong chains."""
    ts = s.run.timeseries
    fl, tl, note = fluctuations_of(
        np.asarray(ts["intruder_height"]), np.asarray(ts["drag_force"]), surface=fr.surface,
        d_mean=s.d, start_height=dr.drag.summary["initial_peak_height"], velocity=s.speed,
        frame_height=s.heights if fr.chains else None,
        percolates=[c.percolates for c in fr.chains] if fr.chains else None,
        fluctuations=fluctuations, top_layers=top_layers)
    return FluctuationStage(fl, tl, note)
