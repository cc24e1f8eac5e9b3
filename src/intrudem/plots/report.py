"""The figures of the report (intrudem report, docs/analysis.md), from arrays: each
function draws one figure and saves it as PNG and SVG, or (`*_axes`) draws into given
axes for a result's `plot(ax=None)`; `intrudem.report.figures.draw` calls them. Lengths
are shown in mm. No pyplot: figures are matplotlib.figure.Figure objects."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..engine.state import body_of
from .common import axes, figure, save
from ..units import MM

ZONE_COLOURS = ("#2c3e73", "#3aa0a0", "#f2c14e")  # slow, intermediate, fast


def draw_disks(ax, position, diameter, colour=None, *, cmap="viridis", vmin=None,
               vmax=None, alpha=1.0, face="0.75"):
    """Disks as circles of their true size; colour: (N,) values or None (grey)."""
    from matplotlib.collections import EllipseCollection

    d = np.asarray(diameter) * MM
    coll = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=position * MM,
                             offset_transform=ax.transData, alpha=alpha,
                             edgecolors="0.35", linewidths=0.2, rasterized=True)
    if colour is None:
        coll.set_facecolor(face)
    else:
        coll.set_array(np.asarray(colour))
        coll.set_cmap(cmap)
        coll.set_clim(vmin, vmax)
    ax.add_collection(coll)
    return coll


def draw_walls(ax, walls, names, intruder_y=None):
    """Walls as lines, the intruder as its rectangle (a sphero-line: its axis plus the
    radius all round), at height intruder_y [m] when given. walls: (W, 8) rows of centre
    x, y, axis x, y, half length, radius (run file). Returns the artists."""
    from matplotlib.patches import Rectangle

    from matplotlib.patches import Polygon

    out = []
    rows = np.asarray(walls)
    mine = [k for k, name in enumerate(names) if body_of(name) == "intruder"]
    # another shape moves as a whole: by its first line's shift to intruder_y
    dy = 0.0 if intruder_y is None or not mine else intruder_y - rows[mine[0], 1]
    for row, name in zip(rows, names):
        cx, cy, ax_x, ax_y, half, radius = row[:6]
        if name == "intruder" and ax_y == 0.0:  # the paper's plate
            cy = cy if intruder_y is None else intruder_y
            out.append(ax.add_patch(Rectangle(((cx - half - radius) * MM, (cy - radius) * MM),
                                              2 * (half + radius) * MM, 2 * radius * MM,
                                              color="#b03a2e", zorder=3)))
            continue
        if body_of(name) == "intruder":  # a capsule of any angle
            a = math.atan2(ax_y, ax_x)
            t = np.linspace(a - math.pi / 2, a + math.pi / 2, 10)
            ends = [(cx + s * half * ax_x, cy + dy + s * half * ax_y) for s in (1, -1)]
            xy = np.concatenate([np.column_stack([x + radius * np.cos(t + k * math.pi),
                                                  y + radius * np.sin(t + k * math.pi)])
                                 for k, (x, y) in enumerate(ends)]) * MM
            out.append(ax.add_patch(Polygon(xy, color="#b03a2e", zorder=3)))
            continue
        if abs(cx) > 10 or abs(cy) > 10:  # parked out of the way (the opened gate)
            continue
        xs = np.array([cx - half * ax_x, cx + half * ax_x]) * MM
        ys = np.array([cy - half * ax_y, cy + half * ax_y]) * MM
        out += ax.plot(xs, ys, color="0.2", lw=1.5)
    return out


def _frame_axes(ax, cell, top, title):
    ax.set_xlim(-2, cell[1] * MM + 2)
    ax.set_ylim(-2, top * MM)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title)


def _panel_height(width: float, x_span: float, y_span: float) -> float:
    """Figure height [in] that fits equal-aspect maps of x_span by y_span [m] into
    panels `width` [in] wide, with room for titles and labels: no empty bands."""
    return float(np.clip(width * y_span / max(x_span, 1e-12) + 1.2, 2.5, 10.0))


def setup_snapshots(path, snapshots, walls, names, cell) -> list[Path]:
    """snapshots: list of (title, position, diameter, intruder_y, top [m], walls or None)."""
    fig = figure(figsize=(4.2 * len(snapshots), 6.5))
    axes = fig.subplots(1, len(snapshots))
    for ax, (title, pos, d, iy, top, own_walls) in zip(np.atleast_1d(axes), snapshots):
        draw_disks(ax, pos, d)
        w, n = own_walls if own_walls is not None else (walls, names)
        draw_walls(ax, w, n, iy)
        _frame_axes(ax, cell, top, title)
    return save(fig, path)


def _network(ax, segs, fn, cmap="inferno_r", vmax=None):
    from matplotlib.collections import LineCollection

    mean = float(fn.mean()) if len(fn) else 1.0
    vmax = vmax or float(np.percentile(fn, 99)) if len(fn) else 1.0
    lc = LineCollection(segs * MM, linewidths=0.3 + 2.2 * np.clip(fn / (3 * mean), 0, 1),
                        cmap=cmap, array=fn, capstyle="round", rasterized=True)
    lc.set_clim(0, vmax)
    ax.add_collection(lc)
    return lc


def force_network(path, frames, cell, walls, names, top) -> list[Path]:
    """frames: list of (title, segments (C, 2, 2) [m], F_n (C,) [N/m], intruder_y)."""
    fig = figure(figsize=(4.2 * len(frames) + 0.8,
                          _panel_height(4.2, cell[1] - cell[0] + 4e-3, top + 2e-3)),
                 compressed=True)
    axes = fig.subplots(1, len(frames))
    vmax = max([float(np.percentile(f[2], 99)) for f in frames if len(f[2])] or [1.0])
    for ax, (title, segs, fn, iy) in zip(np.atleast_1d(axes), frames):
        lc = _network(ax, segs, fn, vmax=vmax)
        draw_walls(ax, walls, names, iy)
        _frame_axes(ax, cell, top, title)
    fig.colorbar(lc, ax=axes, pad=0.01,
                 label="normal force F$_n$ [N/m] (width: F$_n$ / 3<F$_n$>)",
                 shrink=0.7)
    return save(fig, path)


def zone_maps(path, maps, x, y, thresholds, intruder_boxes, cell) -> list[Path]:
    """maps: list of (title, v* (ny, nx)); three discrete zones."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Rectangle

    cmap = ListedColormap(ZONE_COLOURS).with_extremes(over=ZONE_COLOURS[-1])
    top = 2 * thresholds[1]  # the colour bar's fast band; larger v* take its colour
    norm = BoundaryNorm([0, thresholds[0], thresholds[1], top], 3)
    fig = figure(figsize=(3.2 * len(maps) + 1,
                          _panel_height(3.2, cell[1] - cell[0], np.ptp(y))), compressed=True)
    axes = fig.subplots(1, len(maps), sharey=True)
    for ax, (title, vs), box in zip(np.atleast_1d(axes), maps, intruder_boxes):
        im = ax.pcolormesh(x * MM, y * MM, np.ma.masked_invalid(vs), cmap=cmap, norm=norm,
                           shading="nearest", rasterized=True)
        x0, x1, y0, y1 = (v * MM for v in box)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="#b03a2e"))
        ax.set_aspect("equal")
        ax.set_xlim(cell[0] * MM, cell[1] * MM)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x [mm]")
    np.atleast_1d(axes)[0].set_ylabel("y [mm]")
    cb = fig.colorbar(im, ax=axes, shrink=0.7, pad=0.01, ticks=[thresholds[0] / 2,
                                                        sum(thresholds) / 2,
                                                        0.5 * (thresholds[1] + top)])
    cb.ax.set_yticklabels([f"v* < {thresholds[0]:g}",
                           f"{thresholds[0]:g}-{thresholds[1]:g}", f"v* > {thresholds[1]:g}"])
    return save(fig, path)


def space_time(path, heights, y, vy_star, surface, times=None) -> list[Path]:
    """Vertical velocity on the centre line, v_y / V, against H (x axis) and y; against
    the frames' `times` [s] instead where given (a spring-driven intruder's H goes back
    during a slip, and a map needs an axis that only grows)."""
    fig = figure(figsize=(8, 4.5))
    ax = fig.subplots()
    x = heights * MM if times is None else np.asarray(times)
    # +-1.5 V: beads moving with the intruder (v_y = V) stand out; the fast fall of beads
    # into the cavity during a rupture saturates the colour rather than hiding the rest
    im = ax.pcolormesh(x, y * MM, vy_star.T, cmap="RdBu_r", vmin=-1.5, vmax=1.5,
                       shading="nearest", rasterized=True)
    ax.plot(x, heights * MM, color="k", lw=0.8, label="intruder (y = H)")
    ax.axhline(surface * MM, color="0.3", ls="--", lw=0.8, label="free surface at the start")
    ax.set_xlabel("intruder height H [mm]" if times is None else "time t [s]")
    ax.set_ylabel("y on the centre line [mm]")
    ax.legend(loc="lower right", fontsize=8)
    fig.colorbar(im, ax=ax, label="v$_y$ / V", extend="both")
    return save(fig, path)


def intruder_flow(path, x, y, vx, vy, speed_star, length, thickness, title) -> list[Path]:
    """Velocity relative to the intruder near it: speed (colour) and streamlines."""
    from matplotlib.patches import Rectangle

    rows = np.isfinite(speed_star).any(axis=1)  # crop to where there are beads
    cols = np.isfinite(speed_star).any(axis=0)
    x, y = x[cols], y[rows]
    vx, vy, speed_star = (a[np.ix_(rows, cols)] for a in (vx, vy, speed_star))
    fig = figure(figsize=(7, 5.5))
    ax = fig.subplots()
    im = ax.pcolormesh(x * MM, y * MM, speed_star, cmap="magma", shading="nearest",
                       vmin=0, vmax=float(np.nanpercentile(speed_star, 99)))
    ax.streamplot(x * MM, y * MM, np.nan_to_num(vx), np.nan_to_num(vy), color="w",
                  linewidth=0.6, density=1.4, arrowsize=0.7)
    ax.add_patch(Rectangle((-length / 2 * MM, -thickness / 2 * MM), length * MM,
                           thickness * MM, color="#b03a2e"))
    ax.set_aspect("equal")
    ax.set_xlabel("x - x$_{intruder}$ [mm]")
    ax.set_ylabel("y - H [mm]")
    ax.set_title(title)
    fig.colorbar(im, ax=ax, label="|v - V$_{intruder}$| / V")
    return save(fig, path)


def network_over_speed(path, x, y, speed_star, segs, fn, walls, names, iy, cell, top,
                       title) -> list[Path]:
    """The force network over the coarse-grained speed, log colour scale."""
    from matplotlib.colors import LogNorm

    fig = figure(figsize=(6, 7))
    ax = fig.subplots()
    moving = np.where(speed_star > 0, speed_star, np.nan)
    # a frame at rest has no positive v*: the scale then spans its floor only
    top = float(np.nanmax(moving)) if np.isfinite(moving).any() else 0.0
    im = ax.pcolormesh(x * MM, y * MM, np.ma.masked_invalid(moving), cmap="Greys",
                       shading="nearest", norm=LogNorm(vmin=1e-3, vmax=max(top, 2e-3)))
    lc = _network(ax, segs, fn, cmap="autumn_r")
    draw_walls(ax, walls, names, iy)
    _frame_axes(ax, cell, top, title)
    fig.colorbar(im, ax=ax, label="coarse-grained v* (log)", shrink=0.6)
    fig.colorbar(lc, ax=ax, label="F$_n$ [N/m]", shrink=0.6)
    return save(fig, path)


def bridge_network(path, segs, fn, bridge_segs, stretched, force, at_walls, walls, names,
                   iy, cell, top, title) -> list[Path]:
    """The liquid bridges of a wet bed over its force network (grey): bridges between
    disks as segments centre to centre (bridge_segs (B, 2, 2) [m]), coloured by their
    attraction `force` (B,) [N/m], dashed where the two no longer touch (`stretched`
    (B,) bool); disks bridged to a sphero-line as dots (at_walls (K, 2) [m])."""
    from matplotlib.collections import LineCollection

    fig = figure(figsize=(6, 7))
    ax = fig.subplots()
    _network(ax, segs, fn, cmap="Greys")
    vmax = float(force.max()) if len(force) else 1.0
    for sel, style in ((~stretched, "solid"), (stretched, (0, (2, 1)))):
        lc = LineCollection(bridge_segs[sel] * MM, linewidths=1.2, linestyles=style,
                            cmap="Blues", array=force[sel], rasterized=True)
        lc.set_clim(0, vmax)
        ax.add_collection(lc)
    ax.scatter(at_walls[:, 0] * MM, at_walls[:, 1] * MM, s=6, c="tab:blue",
               label="bridged to a wall or the intruder")
    draw_walls(ax, walls, names, iy)
    _frame_axes(ax, cell, top, title)
    fig.colorbar(lc, ax=ax, label="bridge force [N/m] (dashed: across a gap)", shrink=0.6)
    return save(fig, path)


def friction(path, points, mu_star, fn, ft, mu, walls, names, iy, cell, top,
             title, sliding: float = 0.99) -> list[Path]:
    """Left: mu* at each contact point; right: the Coulomb cone, F_t against F_n, the
    contacts with |mu*| >= sliding in red."""
    fig = figure(figsize=(11, 6))
    a, b = fig.subplots(1, 2)
    sc = a.scatter(points[:, 0] * MM, points[:, 1] * MM, c=mu_star, s=3, cmap="coolwarm",
                   vmin=-1, vmax=1, rasterized=True)
    draw_walls(a, walls, names, iy)
    _frame_axes(a, cell, top, title)
    fig.colorbar(sc, ax=a, label="mobilised friction $\\mu^*$ = F$_t$ / ($\\mu$ F$_n$)",
                 shrink=0.7)
    slides = np.abs(mu_star) >= sliding
    b.plot(fn[~slides], ft[~slides], ".", ms=2, color="#1f4e79", label="sticking")
    b.plot(fn[slides], ft[slides], ".", ms=2, color="#c0392b",
           label=f"sliding (|mu*| >= {sliding:g})")
    f = np.array([0, fn.max() if len(fn) else 1.0])
    b.plot(f, mu * f, "k-", lw=0.8, label=f"Coulomb cone |F$_t$| = {mu:g} F$_n$")
    b.plot(f, -mu * f, "k-", lw=0.8)
    b.set_xlabel("F$_n$ [N/m]")
    b.set_ylabel("F$_t$ [N/m]")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    return save(fig, path)


def cone(path, panels, x, y, threshold, length, thickness) -> list[Path]:
    """panels: list of (title, v* map (ny, nx) in the intruder's frame, its ConeFit): the
    map, its v* = threshold contour, the edges found and the fitted sides
    s = y' / tan(beta) + s0."""
    from matplotlib.patches import Rectangle

    fig = figure(figsize=(3.3 * len(panels) + 1, _panel_height(3.3, np.ptp(x), np.ptp(y))),
                 compressed=True)
    axs = fig.subplots(1, len(panels), sharey=True)
    for ax, (title, vs, fit) in zip(np.atleast_1d(axs), panels):
        ys, ss, side = fit.edges
        im = ax.pcolormesh(x * MM, y * MM, vs, cmap="viridis", vmin=0, vmax=1.2,
                           shading="nearest", rasterized=True)
        ax.contour(x * MM, y * MM, vs, [threshold], colors="w", linewidths=0.8)
        top = thickness / 2
        ax.plot(side * (0.5 * length + ss) * MM, (top + ys) * MM, ".", color="#c0392b",
                ms=1.5)
        if np.isfinite(fit.beta_deg):
            yy = np.array([0.0, ys.max() if len(ys) else 0.0])
            s = fit.offset + yy / np.tan(np.radians(fit.beta_deg))
            for sign in (-1, 1):
                ax.plot(sign * (0.5 * length + s) * MM, (top + yy) * MM, "k-", lw=1.2)
            title += f"\nbeta = {fit.beta_deg:.1f} +- {fit.beta_error_deg:.1f} deg"
        ax.add_patch(Rectangle((-length / 2 * MM, -thickness / 2 * MM), length * MM,
                               thickness * MM, color="#b03a2e"))
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x - x$_{intruder}$ [mm]")
    np.atleast_1d(axs)[0].set_ylabel("y - H [mm]")
    fig.colorbar(im, ax=axs, pad=0.01,
                 label="v* (lab-frame speed / V), mean over the frames",
                 shrink=0.7)
    return save(fig, path)


def cone_angle_axes(ax, cone):
    """cone: a ConeResult. Each bin's beta against H with its error bar; the run's beta
    and its error as a band. Returns the axes."""
    ax = axes(ax, figsize=(7, 4))
    ax.errorbar(cone.heights * MM, cone.bin_beta_deg, yerr=cone.bin_beta_error_deg,
                fmt="o", ms=4, capsize=3, color="#1f4e79", label="height bins")
    if np.isfinite(cone.beta_deg):
        ax.axhspan(cone.beta_deg - cone.beta_error_deg, cone.beta_deg + cone.beta_error_deg,
                   color="#f2c14e", alpha=0.3)
        ax.axhline(cone.beta_deg, color="k", lw=0.8,
                   label=f"beta = {cone.beta_deg:.1f} +- {cone.beta_error_deg:.1f} deg")
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("cone opening angle beta [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def force_distribution_axes(ax, bins, pdf):
    """The pdf of F_n / <F_n> (bins: edges (B+1,), pdf (B,)), log scale, with the
    exponential exp(-f) for reference. Returns the axes."""
    ax = axes(ax, figsize=(5.5, 4))
    bins, pdf = np.asarray(bins, dtype=float), np.asarray(pdf, dtype=float)
    centres = 0.5 * (bins[:-1] + bins[1:])
    ax.semilogy(centres, np.where(pdf > 0, pdf, np.nan), "o-", ms=3, lw=0.8,
                label="contacts")
    ax.semilogy(centres, np.exp(-centres), "k--", lw=0.8, label="exp(-F$_n$/<F$_n$>)")
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("F$_n$ / <F$_n$>")
    ax.set_ylabel("probability density")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return ax


def series_axes(ax, x, curves, ylabel, title="", height=True):
    """Quantities against H [m] (height=True, shown in mm) or another x: curves is a
    list of (label, values). Returns the axes."""
    ax = axes(ax, figsize=(7, 4))
    x = np.asarray(x, dtype=float) * (MM if height else 1.0)
    for label, values in curves:
        ax.plot(x, values, lw=1.0, marker=".", ms=3, label=label)
    ax.set_xlabel("intruder height H [mm]" if height else "frame")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if len(curves) > 1:
        ax.legend(fontsize=8)
    return ax


def series(path, height, curves, ylabel, title="") -> list[Path]:
    """Quantities against H [m], saved: curves is a list of (label, values)."""
    return save(series_axes(None, height, curves, ylabel, title).figure, path)


def saved(path, ax) -> list[Path]:
    """Save the figure of an axes drawn by a result's plot() (PNG and SVG)."""
    return save(ax.figure, path)


def animation(path, frames, diameter, walls, names, cell, top, velocity) -> Path:
    """The pull-off as MP4 when ffmpeg is available, otherwise GIF: disks coloured by
    speed / V. frames: list of (time, H, position, velocity)."""
    from matplotlib import animation as anim

    fig = figure(figsize=(4, 6))
    ax = fig.subplots()
    t, h, pos, vel = frames[0]
    coll = draw_disks(ax, pos, diameter, np.hypot(*vel.T) / velocity, cmap="viridis",
                      vmin=0, vmax=1.2)
    fig.colorbar(coll, ax=ax, label="|v| / V", shrink=0.6)
    walls_artists = []

    def show(k):
        t, h, pos, vel = frames[k]
        coll.set_offsets(pos * MM)
        coll.set_array(np.hypot(*vel.T) / velocity)
        for art in walls_artists:
            art.remove()
        walls_artists[:] = draw_walls(ax, walls, names, h)
        _frame_axes(ax, cell, top, f"t = {t:.1f} s, H = {h * MM:.1f} mm")
        return [coll]

    show(0)
    movie = anim.FuncAnimation(fig, show, frames=len(frames), interval=150, blit=False)
    path = Path(path).with_suffix("")
    if anim.writers.is_available("ffmpeg"):
        out = path.with_suffix(".mp4")
        movie.save(out, writer=anim.FFMpegWriter(fps=8))
    else:
        out = path.with_suffix(".gif")
        movie.save(out, writer=anim.PillowWriter(fps=8), dpi=70)
    return out
