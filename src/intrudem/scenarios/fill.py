"""Bed preparation (docs/model.md#filling): hopper filling with clog clearing, or a
quicker rain.

Hopper: disks on a triangular lattice in the hopper, outlet closed by a gate; settle; take
the gate away; discharge into the cell around the intruder; when the number of disks in
the hopper has not fallen for `clog_time`, the outlet is clogged by an arch: the disks
within `kick_radius` Dp of the outlet centre get a velocity of `kick_speed` in a random
direction (like a tap on the hopper), 1.5 times stronger at each kick that fails, up to 8
times; a series of kicks is one clog; relax to rest. Rain: the same lattice over the whole cell width above the
intruder, released at once. Both return the Simulation at rest and a FillReport.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..config.schema import Config
from ..engine.simulation import Simulation
from ..errors import IntrudemError
from ..config.geometry import lattice_sites, walls_for
from ..engine.state import Particles
from ..fields.surface import free_surface
from .deposit import diameters, settle, stiffen

# progress callback: (phase, the Simulation, disks left in the hopper or -1)
Progress = Callable[[str, Simulation, int], None]


@dataclass
class FillReport:
    """What a preparation did: method, clogs cleared, simulated time [s], wall time [s],
    bed surface height (mean of the column tops) and bed top (highest disk top) [m], and
    whether the bed reached rest (kinetic energy per disk below rest_energy m g d) before
    relax_time ran out."""

    method: str
    clogs: int
    simulated_time: float
    wall_time: float
    bed_height: float
    bed_top: float
    at_rest: bool = True


def surface(sim: Simulation, width: float, columns: int = 10) -> tuple[float, float]:
    """(free surface over `columns` columns across the cell (intrudem.surface), highest
    disk top) [m]."""
    height = free_surface(sim.position, sim.radius, (0.0, width), columns)
    return height, float((sim.position[:, 1] + sim.radius).max())


def prepare(cfg: Config, progress: Progress | None = None) -> tuple[Simulation, FillReport]:
    """Prepare the bed of `cfg` (hopper or rain) and return it at rest."""
    t_wall = time.perf_counter()
    p = cfg.preparation
    rng = np.random.default_rng(cfg.seed)
    pc = cfg.particles
    d = diameters(pc.count, pc.d_min, pc.d_max, rng, pc.distribution)
    sites = lattice_sites(cfg)
    soft = cfg.soft_filling
    sim = Simulation(Particles(sites, d, pc.density), walls_for(cfg), cfg.fill_law,
                     dt=cfg.fill_time_step, force_dt=cfg.time.force_dt and not soft,
                     threads=cfg.threads, max_overlap=p.max_overlap)
    if cfg.capillary.wetting == "filling" and cfg.bridge_law is not None:
        sim.set_bridges(cfg.bridge_law)  # wet from the first contact on
    sim.adapt_threads()  # the faster of cfg.threads and one: results do not change
    report = progress or (lambda phase, sim, left: None)
    clogs = 0
    if p.method == "hopper":
        _settle_reporting(sim, p.rest_energy, p.settle_time, "settling in the hopper", report)
        clogs = _discharge(sim, cfg, rng, report)
    at_rest = _settle_reporting(sim, p.rest_energy, p.relax_time, "relaxing in the cell",
                                report)
    sim.velocity[:] = 0.0
    sim.spin[:] = 0.0
    if soft:  # contact histories kept; see deposit.stiffen
        report("stiffening", sim, -1)
        stiffen(sim, cfg.law, dt=cfg.time_step, rest_energy=p.rest_energy)
        at_rest = _settle_reporting(sim, p.rest_energy, p.relax_time,
                                    "relaxing the stiffened bed", report)
        sim.velocity[:] = 0.0
        sim.spin[:] = 0.0
    # neighbours at close indices: the pair lists walk memory in order and a thread
    # team's index ranges become horizontal bands (Simulation.sort_spatially)
    sim.sort_spatially()
    height, top = surface(sim, cfg.cell.width)
    return sim, FillReport(p.method, clogs, sim.time, time.perf_counter() - t_wall, height,
                           top, at_rest)


def _settle_reporting(sim, rest_energy, max_time, phase, report, chunk_time=0.05) -> bool:
    """settle() in slices of chunk_time [s], reporting after each; True when at rest."""
    t_end = sim.time + max_time
    while sim.time < t_end - 1e-12:
        if settle(sim, rest_energy, max_time=min(chunk_time, t_end - sim.time),
                  chunk_time=chunk_time / 10):
            return True
        report(phase, sim, -1)
    return False


def _discharge(sim: Simulation, cfg: Config, rng: np.random.Generator, report) -> int:
    """Open the outlet and run until no disk is left above it; returns the clog count."""
    p = cfg.preparation
    sim.place("gate", (-10.0 * cfg.cell.width, p.outlet_height))
    centre = np.array([0.5 * cfg.cell.width, p.outlet_height])
    check = max(int(round(0.02 / sim.dt)), 1)
    t_open = sim.time
    left = int(np.count_nonzero(sim.position[:, 1] > p.outlet_height))
    fewest, t_fewest, clogs, kicks_in_row = left, sim.time, 0, 0
    while left > 0:
        sim.run(check)
        left = int(np.count_nonzero(sim.position[:, 1] > p.outlet_height))
        report("discharging", sim, left)
        if left < fewest:
            fewest, t_fewest, kicks_in_row = left, sim.time, 0
        elif sim.time - t_fewest > p.clog_time:
            clogs += kicks_in_row == 0
            if clogs > p.max_clogs:
                raise IntrudemError(f"hopper clogged more than preparation.max_clogs = "
                                    f"{p.max_clogs} times; raise kick_speed or the outlet")
            # kicks that fail in a row grow stronger, up to 8 kick_speed
            speed = p.kick_speed * min(1.5 ** (kicks_in_row), 8.0)
            arch = np.hypot(*(sim.position - centre).T) < p.kick_radius * p.outlet
            arch &= sim.position[:, 1] > p.outlet_height - cfg.particles.d_max
            k = int(np.count_nonzero(arch))
            angle = rng.uniform(0.0, 2.0 * math.pi, k)
            sim.velocity[arch, 0] = speed * np.cos(angle)
            sim.velocity[arch, 1] = speed * np.sin(angle)
            t_fewest = sim.time
            kicks_in_row += 1
        if sim.time - t_open > p.max_time:
            raise IntrudemError(f"{left} disks still in the hopper after preparation."
                                f"max_time = {p.max_time} s of discharge")
    return clogs
