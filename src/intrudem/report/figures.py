"""Every figure of a pull-off's report from its results (`Report.compute`), drawn by the
functions of intrudem.plots from arrays."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..analysis import plot_fabric, plot_percolation, segments
from ..config.geometry import lattice_sites, walls_for
from ..progress import stage_updates
from ..plots.report import (MM, animation, bridge_network, cone, force_network, friction,
                            intruder_flow, network_over_speed, saved, series,
                            setup_snapshots, space_time, zone_maps)


def _event_frames(ev: dict, heights: np.ndarray, bursts=None):
    """(event, run, (before, at, after) frame indices) for the event figure: the largest
    drop whose rise and drop a burst covers, with that burst's frames nearest the middle
    of the rise, the peak and the end of the drop; without such a burst, the largest
    drop and the regular frames nearest (None for run: the caller's)."""
    order = np.argsort(ev["drop"])[::-1]
    if bursts is not None and bursts.n_frames:
        hb, ids = bursts.frame_height, bursts.frame_burst
        for e in order:
            hs, hp, hm = ev["start_height"][e], ev["height"][e], ev["minimum_height"][e]
            for b in np.unique(ids):
                ks = np.flatnonzero(ids == b)
                if hb[ks].min() <= hs and hb[ks].max() >= hm:
                    near = lambda h: int(ks[np.argmin(np.abs(hb[ks] - h))])
                    return int(e), bursts, (near(0.5 * (hs + hp)), near(hp), near(hm))
    e = int(order[0])
    k2 = int(np.argmin(np.abs(heights - ev["height"][e])))
    k3 = min(max(int(np.searchsorted(heights, ev["minimum_height"][e])), k2 + 1),
             len(heights) - 1)
    return e, None, (max(k2 - 1, 0), k2, k3)


@dataclasses.dataclass
class Scene:
    """What the figures share: the results, the run (its regular frames), the output
    folder, the intruder's size [m], the cell's x range [m], |V| [m/s], the frames' H
    [m], the first and the snapshot frame, its label and the top of the view [m]; with
    contact tables, the snapshot's contact segments and normal forces."""
    results: object
    run: object
    out: Path
    length: float
    thick: float
    cell: tuple
    speed: float
    heights: np.ndarray
    x_i: float
    first: object
    snap: object
    at: str
    view: float
    segs: np.ndarray | None = None
    fn: np.ndarray | None = None

    @classmethod
    def of(cls, results, run, out) -> "Scene":
        cfg, m = run.config, results.maps
        fs = run.frame(m.snapshot)
        sc = cls(results, run, Path(out), cfg.intruder.length, cfg.intruder.thickness,
                 (0.0, cfg.cell.width), abs(cfg.pulloff.velocity),
                 results.series["frame_height"],
                 float(run.walls[run.wall_index("intruder"), 0]), run.frame(0), fs,
                 f"H = {fs.intruder_height * MM:.1f} mm", m.top + 5e-3)
        if results.contacts:
            sc.segs, sc.fn = segments(fs.contacts, fs.position)
        return sc

    @property
    def walls(self):
        return self.run.walls, self.run.wall_names


def draw(results, run, out, animation_frames: int = 40, progress=None,
         bursts=None) -> list[Path]:
    """Every figure of the report from a ReportResults (Report.compute) into the
    folder out; `run` (the open run file it came from, its regular frames) gives the
    frames drawn as disks and contact networks, `bursts` (a view of the bursts' frames,
    or None) the frames of the event figure. Returns the files written.
    progress: a Bar (intrudem.progress)."""
    say = stage_updates(progress)
    sc = Scene.of(results, run, out)
    paths = setup_figure(sc)
    say("figures", 1, 12)
    paths += saved(sc.out / "drag_force", results.drag.plot())
    paths += network_figures(sc)
    say("figures", 3, 12)
    paths += event_figure(sc, bursts)
    say("figures", 4, 12)
    paths += zone_figures(sc)
    say("figures", 6, 12)
    paths += contact_figures(sc)
    paths += bridge_figures(sc)
    say("figures", 9, 12)
    paths += result_figures(sc)
    say("figures", 11, 12)
    if animation_frames:
        paths.append(animation_figure(sc, animation_frames))
    say("figures", 12, 12)
    return paths


def setup_figure(sc: Scene) -> list[Path]:
    """The lattice the preparation starts from, the filled bed, the pull-off."""
    cfg, run = sc.run.config, sc.run
    start_walls = walls_for(cfg)
    rows = np.array([w.row() for w in start_walls])
    sites = lattice_sites(cfg)
    lattice_top = float(sites[:, 1].max()) + cfg.particles.d_max
    h0 = sc.heights[0]
    return setup_snapshots(sc.out / "setup", [
        ("preparation: " + cfg.preparation.method + " (start)", sites, run.diameter,
         h0, lattice_top, (rows, [w.name for w in start_walls])),
        ("filled bed", sc.first.position, run.diameter, h0, sc.view, None),
        (f"pull-off, {sc.at}", sc.snap.position, run.diameter, sc.snap.intruder_height,
         sc.view, None)], *sc.walls, sc.cell)


def network_figures(sc: Scene) -> list[Path]:
    """The snapshot's force network and the distribution of F_n (with contact tables)."""
    if not sc.results.contacts:
        return []
    return (force_network(sc.out / "force_network",
                          [(sc.at, sc.segs, sc.fn, sc.snap.intruder_height)], sc.cell,
                          *sc.walls, sc.view)
            + saved(sc.out / "fn_distribution", sc.results.network.plot()))


def event_figure(sc: Scene, bursts) -> list[Path]:
    """A loading/rupture event: before its peak, at it, after the drop; real frames of a
    burst that covers the whole cycle when the run has one, else the nearest frames."""
    ev = sc.results.drag.events
    if not (len(ev["height"]) and sc.results.contacts):
        return []
    e, source, picks = _event_frames(ev, sc.heights, bursts)
    source = source or sc.run
    trio = []
    for label, k in zip(("before the peak", "at the peak", "after the drop"), picks):
        f = source.frame(k)
        s, fnk = segments(f.contacts, f.position)
        trio.append((f"{label}: H = {f.intruder_height * MM:.1f} mm", s, fnk,
                     f.intruder_height))
    return force_network(sc.out / "event", trio, sc.cell, *sc.walls,
                         min(sc.view, ev["height"][e] + 0.06))


def zone_figures(sc: Scene) -> list[Path]:
    """v* zones at several heights, the centre line against H, the flow in the
    intruder's frame."""
    m, h, length, thick = sc.results.maps, sc.heights, sc.length, sc.thick
    boxes = [(sc.x_i - length / 2, sc.x_i + length / 2, h[k] - thick / 2, h[k] + thick / 2)
             for k in m.map_frames]
    paths = zone_maps(sc.out / "zones", [(f"H = {h[k] * MM:.1f} mm", m.v_star[k])
                                         for k in m.map_frames],
                      m.x, m.y, sc.results.zones.thresholds, boxes, sc.cell)
    rising = bool(np.all(np.diff(h) > 0))  # else against time: H went back in a slip
    paths += space_time(sc.out / "centre_line", h, m.y, m.centre_line,
                        sc.results.bed.free_surface,
                        None if rising else sc.results.series["frame_time"])
    if m.flow is not None:
        x, y, vx, vy, hb = m.flow
        near, xs = np.abs(y) <= 3 * length, np.abs(x) <= 3 * length
        sub = np.ix_(near, xs)
        paths += intruder_flow(sc.out / "intruder_flow", x[xs], y[near], vx[sub], vy[sub],
                               np.hypot(vx[sub], vy[sub]) / sc.speed, length, thick,
                               f"intruder's frame, frames about H = {hb * MM:.0f} mm")
    return paths


def bridge_figures(sc: Scene) -> list[Path]:
    """A wet bed's bridges at the snapshot over its force network (with contact
    tables)."""
    bridges = sc.run.bridges(sc.results.maps.snapshot)
    if bridges is None or not sc.results.contacts:
        return []
    pos, j = sc.snap.position, bridges["j"]
    disks = j >= 0
    segs = np.stack([pos[bridges["i"][disks]], pos[j[disks]]], axis=1)
    return bridge_network(sc.out / "bridges", sc.segs, sc.fn, segs,
                          bridges["gap"][disks] > 0, bridges["force"][disks],
                          pos[bridges["i"][~disks]], *sc.walls, sc.snap.intruder_height,
                          sc.cell, sc.view, sc.at)


def contact_figures(sc: Scene) -> list[Path]:
    """The network over the speed, mu* at the contacts, and the network's and friction's
    series against H (with contact tables)."""
    if not sc.results.contacts:
        return []
    m, ser, h, out = sc.results.maps, sc.results.series, sc.heights, sc.out
    paths = network_over_speed(out / "network_speed", m.x, m.y, m.v_star[m.snapshot],
                               sc.segs, sc.fn, *sc.walls, sc.snap.intruder_height, sc.cell,
                               sc.view, sc.at)
    c = sc.snap.contacts
    on = c.normal_force > 0
    paths += friction(out / "friction", c.point[on], c.mu_star[on], c.normal_force[on],
                      c.tangential_force[on], sc.run.config.material.mu, *sc.walls,
                      sc.snap.intruder_height, sc.cell, sc.view, sc.at,
                      sliding=sc.results.parameters["friction"]["sliding [|mu*|]"])
    paths += series(out / "mu_star", h,
                    [("bulk (disk-disk)", ser["mean_abs_mu_star_bulk"]),
                     ("walls", ser["mean_abs_mu_star_walls"]),
                     ("sliding fraction, all", ser["sliding_fraction"])],
                    "mean |mu*|, sliding fraction")
    paths += series(out / "network_stats", h,
                    [("coordination number Z", ser["coordination"]),
                     ("strong contacts (share)", ser["strong_fraction"]),
                     ("force carried by strong contacts", ser["strong_force_share"]),
                     ("fabric anisotropy a", ser["fabric_anisotropy"])], "")
    return paths


def fluctuation_axes(fluctuations, parameters: dict, surface: float | None):
    """(spectrum axes, amplitude axes) of a FluctuationResult, each titled with the
    lengths of its method (parameters: `Fluctuations.parameters()`, [m]); surface [m]."""
    spectrum = fluctuations.plot()
    spectrum.set_title(f"Welch: Hann segments of {parameters['segment [m]'] * MM:g} mm of "
                       f"travel, 50 % overlap; <F> over {parameters['trend [m]'] * MM:g} mm",
                       fontsize=8)
    amplitude = fluctuations.plot_amplitude(surface=surface)
    amplitude.set_title(f"std of F - <F> in windows of {parameters['window [m]'] * MM:g} mm "
                        "of H", fontsize=8)
    return spectrum, amplitude


def result_figures(sc: Scene) -> list[Path]:
    """The figures the results draw themselves (`plot()`): zone areas, the bed's
    solid fraction, the cone, the events' sensitivity, the phases, percolation and
    fabric, the vortices."""
    r, h, out, m = sc.results, sc.heights, sc.out, sc.results.maps
    paths = saved(out / "zone_areas", r.zones.plot(height=h))
    phi = r.series["solid_fraction"]
    paths += series(out / "solid_fraction", h,
                    [("solid fraction of the bed", phi),
                     ("dilatancy phi_0 / phi - 1", phi[0] / phi - 1)], "")
    if len(r.cone.fits):
        if np.isfinite(r.cone.bin_beta_deg).any():  # else empty axes: the headline says why
            paths += saved(out / "cone_angle", r.cone.plot())
        paths += cone(out / "cone", list(zip(m.cone_labels, m.cone_v_star, r.cone.fits)),
                      m.cone_x, m.cone_y, r.parameters["cone"]["threshold [v*]"],
                      sc.length, sc.thick)
    if r.drag.sensitivity is not None:
        paths += saved(out / "event_sensitivity", r.drag.plot_sensitivity())
    if r.fluctuations is not None:
        spectrum, amplitude = fluctuation_axes(r.fluctuations, r.parameters["fluctuations"],
                                               r.bed.free_surface)
        paths += saved(out / "spectrum", spectrum) + saved(out / "amplitude", amplitude)
    for name, result in (("cone_phases", r.cone_phase), ("zone_phases", r.zones_phase),
                         ("friction_height", r.friction_height)):
        if result is not None:
            paths += saved(out / name, result.plot())
    if r.percolation:
        paths += saved(out / "percolation", plot_percolation(h, r.percolation))
        paths += saved(out / "fabric", plot_fabric(h, r.fabric))
    if r.vortices is not None and len(r.vortices.time):
        paths += saved(out / "vortices", r.vortices.plot())
    return paths


def animation_figure(sc: Scene, count: int) -> Path:
    """A movie of `count` frames of the pull-off."""
    h, run = sc.heights, sc.run
    ks = np.unique(np.linspace(0, len(h) - 1, min(count, len(h))).astype(int))
    frames = [(f.time, f.intruder_height, f.position, f.velocity) for f in map(run.frame, ks)]
    return animation(sc.out / "pulloff", frames, run.diameter, *sc.walls, sc.cell, sc.view,
                     sc.speed)
