"""The cell's starting geometry from a configuration: its walls and the lattice the disks
start on. Config validation checks that the disks fit, and the filling places them, with
these same functions; they need only `state`, so that config can import them without
importing the scenarios."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import IntrudemError
from ..engine.state import SpheroLine, intruder

if TYPE_CHECKING:  # config imports this module
    from .schema import Config


def lattice_row(r: int, x0: float, x1: float, y0: float, spacing: float) -> np.ndarray:
    """(k, 2) [m] sites of row r of a triangular lattice between x0 and x1 whose first row
    is at y0 + spacing/2; odd rows are shifted by half a spacing and hold one site less."""
    per_row = int((x1 - x0 - spacing) / spacing) + 1
    if per_row < 2:
        raise IntrudemError(f"lattice: width {x1 - x0} m holds fewer than two disks of "
                            f"{spacing} m")
    count = per_row - (r % 2)
    xs = x0 + 0.5 * spacing + 0.5 * spacing * (r % 2) + spacing * np.arange(count)
    y = y0 + 0.5 * spacing + r * spacing * math.sqrt(3.0) / 2.0
    return np.column_stack([xs, np.full(count, y)])


def walls_for(cfg: Config) -> list[SpheroLine]:
    """Side walls up to preparation.top, bottom, the hopper's two inclined walls and its
    gate (hopper filling only), the intruder and the further bodies ([[bodies]]), in
    this order."""
    c, p = cfg.cell, cfg.preparation
    top = max(p.top, c.height)
    walls = [SpheroLine((0.0, 0.0), (0.0, top), 0.0, "left"),
             SpheroLine((c.width, 0.0), (c.width, top), 0.0, "right"),
             SpheroLine((0.0, 0.0), (c.width, 0.0), 0.0, "bottom")]
    if p.method == "hopper":
        x0, x1 = 0.5 * (c.width - p.outlet), 0.5 * (c.width + p.outlet)
        rise = x0 * math.tan(math.radians(p.angle))
        walls += [SpheroLine((0.0, p.outlet_height + rise), (x0, p.outlet_height), 0.0,
                             "hopper_left"),
                  SpheroLine((x1, p.outlet_height), (c.width, p.outlet_height + rise), 0.0,
                             "hopper_right"),
                  SpheroLine((x0, p.outlet_height), (x1, p.outlet_height), 0.0, "gate")]
    i = cfg.intruder
    if i.papers_plate:  # as it always was built
        walls.append(intruder(cfg.intruder_x, cfg.intruder_start_height, i.length,
                              i.thickness))
    else:
        walls += cfg.intruder_body().place((cfg.intruder_x, cfg.intruder_start_height))
    for spec in cfg.bodies:  # further bodies, after the intruder
        walls += spec.body(spec.name).place((spec.x, spec.y))
    return walls


def lattice_sites(cfg: Config) -> np.ndarray:
    """(count, 2) [m] lattice sites for the disks: in the closed hopper above its inclined
    walls, or above the intruder for the rain. Raises IntrudemError when they do not fit
    below preparation.top."""
    c, p, n = cfg.cell, cfg.preparation, cfg.particles.count
    spacing = cfg.particles.d_max * (1.0 + p.lattice_gap)
    top = max(p.top, c.height)
    if p.method == "hopper":
        y0 = p.outlet_height
    elif cfg.intruder.papers_plate:
        y0 = cfg.intruder_start_height + 0.5 * cfg.intruder.thickness
    else:  # above the body's highest point
        y0 = cfg.intruder_start_height + cfg.intruder_body().extent()[3]
    hopper = walls_for(cfg)[3:5] if p.method == "hopper" else []
    # the further bodies: no site within half a spacing of them
    lines = [line for b in cfg.bodies for line in b.body(b.name).place((b.x, b.y))]
    rows, count, r = [], 0, 0
    while count < n:  # row by row, so that tiny disks cannot exhaust memory
        row = lattice_row(r, 0.0, c.width, y0, spacing)
        if row[0, 1] + 0.5 * spacing >= top:
            break
        keep = np.ones(len(row), bool)
        for wall in hopper:
            keep &= _above(row, wall, 0.5 * spacing)
        for line in lines:
            keep &= _clear_of(row, line, 0.5 * spacing)
        rows.append(row[keep])
        count += int(keep.sum())
        r += 1
    sites = np.concatenate(rows) if rows else np.zeros((0, 2))
    if len(sites) < n:
        raise IntrudemError(f"{n} disks do not fit: the {p.method} lattice below "
                            f"preparation.top = {top} m holds {len(sites)} of d_max = "
                            f"{cfg.particles.d_max} m; raise preparation.top or lower "
                            f"particles.count")
    return sites[:n]


def _clear_of(sites: np.ndarray, line: SpheroLine, clearance: float) -> np.ndarray:
    """Sites at least `clearance` [m] from the sphero-line's surface."""
    p1, p2 = np.asarray(line.p1), np.asarray(line.p2)
    d = p2 - p1
    t = np.clip((sites - p1) @ d / max(d @ d, 1e-300), 0.0, 1.0)
    gap = np.hypot(*(sites - (p1 + t[:, None] * d)).T) - 0.5 * line.thickness
    return gap >= clearance


def _above(sites: np.ndarray, wall: SpheroLine, clearance: float) -> np.ndarray:
    """Sites on the upper side of `wall`, at least `clearance` [m] from it."""
    (x1, y1), (x2, y2) = wall.p1, wall.p2
    ux, uy = x2 - x1, y2 - y1
    length = math.hypot(ux, uy)
    ux, uy = ux / length, uy / length
    rx, ry = sites[:, 0] - x1, sites[:, 1] - y1
    s = np.clip(rx * ux + ry * uy, 0.0, length)
    dist = np.hypot(rx - s * ux, ry - s * uy)
    side = (rx * -uy + ry * ux) * math.copysign(1.0, ux)  # > 0 above a left-to-right line
    return (dist > clearance) & (side > 0)
