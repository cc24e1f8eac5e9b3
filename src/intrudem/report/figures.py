"""Every figure of a pull-off's report from its results (`Report.compute`), drawn by the
functions of intrudem.plots from arrays."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis import plot_fabric, plot_percolation, segments
from ..config.geometry import lattice_sites, walls_for
from ..plots.report import (MM, animation, cone, force_network, friction, intruder_flow, network_over_speed, saved, series, setup_snapshots, space_time, zone_maps)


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


def draw(results, run, out, animation_frames: int = 40, progress=None,
         bursts=None) -> list[Path]:
    """Every figure of the report from a ReportResults (Report.compute) into the
    folder out; `run` (the open run file it came from, its regular frames) gives the
    frames drawn as disks and contact networks, `bursts` (a view of the bursts' frames,
    or None) the frames of the event figure. Returns the files written.
    progress(stage, done, total)."""

    say = progress or (lambda stage, done, total: None)
    out = Path(out)
    cfg, m, ser = run.config, results.maps, results.series
    walls, names = run.walls, run.wall_names
    length, thick = cfg.intruder.length, cfg.intruder.thickness
    cell = (0.0, cfg.cell.width)
    speed = abs(cfg.pulloff.velocity)
    heights, surface = ser["frame_height"], results.bed.free_surface
    x_i = float(walls[run.wall_index("intruder"), 0])
    f0, fs = run.frame(0), run.frame(m.snapshot)
    at = f"H = {fs.intruder_height * MM:.1f} mm"
    view = m.top + 5e-3
    paths: list[Path] = []

    # setup: the lattice the preparation starts from, the filled bed, the pull-off
    start_walls = walls_for(cfg)
    rows = np.array([w.row() for w in start_walls])
    sites = lattice_sites(cfg)
    lattice_top = float(sites[:, 1].max()) + cfg.particles.d_max
    paths += setup_snapshots(out / "setup", [
        ("preparation: " + cfg.preparation.method + " (start)", sites, run.diameter,
         heights[0], lattice_top, (rows, [w.name for w in start_walls])),
        ("filled bed", f0.position, run.diameter, heights[0], view, None),
        (f"pull-off, {at}", fs.position, run.diameter, fs.intruder_height, view, None)],
        walls, names, cell)
    say("figures", 1, 12)
    paths += saved(out / "drag_force", results.drag.plot())

    if results.contacts:
        segs, fn = segments(fs.contacts, fs.position)
        paths += force_network(out / "force_network", [(at, segs, fn, fs.intruder_height)],
                               cell, walls, names, view)
        paths += saved(out / "fn_distribution", results.network.plot())
    say("figures", 3, 12)

    # a loading/rupture event: before its peak, at it, after the drop; real frames of a
    # burst that covers the whole cycle when the run has one, else the nearest frames
    ev = results.drag.events
    if len(ev["height"]) and results.contacts:
        e, source, picks = _event_frames(ev, heights, bursts)
        source = source or run
        trio = []
        for label, k in zip(("before the peak", "at the peak", "after the drop"), picks):
            f = source.frame(k)
            s, fnk = segments(f.contacts, f.position)
            trio.append((f"{label}: H = {f.intruder_height * MM:.1f} mm", s, fnk,
                         f.intruder_height))
        paths += force_network(out / "event", trio, cell, walls, names,
                               min(view, ev["height"][e] + 0.06))
    say("figures", 4, 12)

    boxes = [(x_i - length / 2, x_i + length / 2, heights[k] - thick / 2,
              heights[k] + thick / 2) for k in m.map_frames]
    paths += zone_maps(out / "zones", [(f"H = {heights[k] * MM:.1f} mm", m.v_star[k])
                                       for k in m.map_frames],
                       m.x, m.y, results.zones.thresholds, boxes, cell)
    paths += space_time(out / "centre_line", heights, m.y, m.centre_line, surface)
    say("figures", 6, 12)
    if m.flow is not None:
        x, y, vx, vy, h = m.flow
        near, xs = np.abs(y) <= 3 * length, np.abs(x) <= 3 * length
        sub = np.ix_(near, xs)
        paths += intruder_flow(out / "intruder_flow", x[xs], y[near], vx[sub], vy[sub],
                               np.hypot(vx[sub], vy[sub]) / speed, length, thick,
                               f"intruder's frame, frames about H = {h * MM:.0f} mm")
    if results.contacts:
        paths += network_over_speed(out / "network_speed", m.x, m.y, m.v_star[m.snapshot],
                                    segs, fn, walls, names, fs.intruder_height, cell, view,
                                    at)
        c = fs.contacts
        on = c.normal_force > 0
        paths += friction(out / "friction", c.point[on], c.mu_star[on], c.normal_force[on],
                          c.tangential_force[on], cfg.material.mu, walls,
                          names, fs.intruder_height, cell, view, at,
                          sliding=results.parameters["friction"]["sliding [|mu*|]"])
        paths += series(out / "mu_star", heights,
                        [("bulk (disk-disk)", ser["mean_abs_mu_star_bulk"]),
                         ("walls", ser["mean_abs_mu_star_walls"]),
                         ("sliding fraction, all", ser["sliding_fraction"])],
                        "mean |mu*|, sliding fraction")
        paths += series(out / "network_stats", heights,
                        [("coordination number Z", ser["coordination"]),
                         ("strong contacts (share)", ser["strong_fraction"]),
                         ("force carried by strong contacts", ser["strong_force_share"]),
                         ("fabric anisotropy a", ser["fabric_anisotropy"])], "")
    say("figures", 9, 12)
    paths += saved(out / "zone_areas", results.zones.plot(height=heights))
    phi = ser["solid_fraction"]
    paths += series(out / "solid_fraction", heights,
                    [("solid fraction of the bed", phi),
                     ("dilatancy phi_0 / phi - 1", phi[0] / phi - 1)], "")
    if len(results.cone.fits):
        paths += saved(out / "cone_angle", results.cone.plot())
        paths += cone(out / "cone", list(zip(m.cone_labels, m.cone_v_star,
                                             results.cone.fits)),
                      m.cone_x, m.cone_y, results.parameters["cone"]["threshold [v*]"],
                      length, thick)
    if results.drag.sensitivity is not None:
        paths += saved(out / "event_sensitivity", results.drag.plot_sensitivity())
    if results.cone_phase is not None:
        paths += saved(out / "cone_phases", results.cone_phase.plot())
    if results.zones_phase is not None:
        paths += saved(out / "zone_phases", results.zones_phase.plot())
    if results.friction_height is not None:
        paths += saved(out / "friction_height", results.friction_height.plot())
    if results.percolation:
        paths += saved(out / "percolation", plot_percolation(heights, results.percolation))
        paths += saved(out / "fabric", plot_fabric(heights, results.fabric))
    if results.vortices is not None and len(results.vortices.time):
        paths += saved(out / "vortices", results.vortices.plot())
    say("figures", 11, 12)
    if animation_frames:
        ks = np.unique(np.linspace(0, len(heights) - 1,
                                   min(animation_frames, len(heights))).astype(int))
        frames = [(f.time, f.intruder_height, f.position, f.velocity)
                  for f in map(run.frame, ks)]
        paths.append(animation(out / "pulloff", frames, run.diameter, walls, names, cell,
                               view, speed))
    say("figures", 12, 12)
    return paths
