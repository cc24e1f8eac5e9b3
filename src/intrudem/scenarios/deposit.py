"""A bed of disks deposited under gravity in the cell: lattice, fall, settle (a quick
'rain' filling; the hopper filling of docs/model.md#filling builds on the same pieces).
"""
from __future__ import annotations

import math

import numpy as np

from ..engine.simulation import Simulation
from ..errors import IntrudemError
from ..config.geometry import lattice_row
from ..engine.state import ContactLaw, Particles, SpheroLine, cell_walls


def diameters(n: int, d_min: float, d_max: float, rng: np.random.Generator,
              distribution: str = "uniform_diameter") -> np.ndarray:
    """(n,) [m] diameters in [d_min, d_max]: uniform in diameter (default) or in area."""
    if not 0 < d_min <= d_max:
        raise IntrudemError(f"need 0 < d_min <= d_max, got d_min={d_min}, d_max={d_max}")
    u = rng.random(n)
    if distribution == "uniform_diameter":
        return d_min + (d_max - d_min) * u
    if distribution == "uniform_area":
        return np.sqrt(d_min ** 2 + (d_max ** 2 - d_min ** 2) * u)
    raise IntrudemError(f"unknown size distribution {distribution!r}; "
                        "use 'uniform_diameter' or 'uniform_area'")


def triangular_lattice(n: int, x0: float, x1: float, y0: float, spacing: float) -> np.ndarray:
    """(n, 2) [m] sites of a triangular lattice between x0 and x1, rows upward from y0.

    Sites are `spacing` apart, so disks of diameter < spacing do not overlap."""
    sites, count, r = [], 0, 0
    while count < n:
        sites.append(lattice_row(r, x0, x1, y0, spacing))
        count += len(sites[-1])
        r += 1
    return np.concatenate(sites)[:n]


def settle(sim: Simulation, rest_energy: float = 1e-7, max_time: float = 2.0,
           chunk_time: float = 5e-3) -> bool:
    """Run until the kinetic energy per disk, in units of m_mean g d_mean, is below
    `rest_energy`; False when `max_time` [s] elapses first."""
    g = max(math.hypot(*sim.gravity), 1e-30)
    scale = len(sim.mass) * float(sim.mass.mean()) * g * float(sim.diameter.mean())
    chunk = max(int(chunk_time / sim.dt), 1)
    t_end = sim.time + max_time
    while sim.time < t_end:
        sim.run(chunk)
        if sim.kinetic_energy / scale < rest_energy:
            return True
    return False


def deposit(n: int, width: float, law: ContactLaw, *, d_min: float = 2e-3,
            d_max: float = 4e-3, density: float = 2500.0, seed: int = 0,
            obstacles: list[SpheroLine] | None = None, y0: float | None = None,
            distribution: str = "uniform_diameter", dt_fraction: float = 0.1,
            cell_height: float | None = None, rest_energy: float = 1e-7,
            max_time: float = 2.0, threads: int = 1) -> Simulation:
    """Rain n disks from a lattice above `y0` [m] into a cell of `width` [m] and settle.

    obstacles: extra fixed sphero-lines (e.g. the intruder); by default the lattice starts
    above the highest of them. Returns the settled Simulation (walls: left, right, bottom,
    then the obstacles)."""
    rng = np.random.default_rng(seed)
    d = diameters(n, d_min, d_max, rng, distribution)
    obstacles = list(obstacles or [])
    if y0 is None:
        y0 = max([max(o.p1[1], o.p2[1]) + 0.5 * o.thickness for o in obstacles], default=0.0)
    pos = triangular_lattice(n, 0.0, width, y0, 1.02 * d_max)
    rng.shuffle(d)
    height = cell_height if cell_height is not None else 2.0 * float(pos[:, 1].max()) + 0.1
    walls = cell_walls(width, height) + obstacles
    sim = Simulation(Particles(pos, d, density), walls, law, dt_fraction=dt_fraction,
                     threads=threads)
    settle(sim, rest_energy=rest_energy, max_time=max_time)
    sim.velocity[:] = 0.0
    sim.spin[:] = 0.0
    return sim


def stiffen(sim: Simulation, law: ContactLaw, *, dt: float | None = None,
            dt_fraction: float | None = None, factor: float = 2.0,
            stage_contact_times: float = 100.0, rest_energy: float = 1e-7) -> Simulation:
    """Raise k_n step by step (x factor per stage) from the current law to `law`, keeping the
    contact histories, so that a bed deposited with a soft k_n reaches a stiff one without
    an elastic explosion. Each stage settles for at most `stage_contact_times` normal
    contact durations pi sqrt(m_mean/k_n); intermediate stages use dt = 0.1 dt_c, the last
    one the dt given."""
    m = float(sim.mass.mean())
    kn = sim.law.kn
    stages = []
    while kn * factor < law.kn:
        kn *= factor
        stages.append((law.with_kn(kn), None, 0.1))
    stages.append((law, dt, dt_fraction))
    for stage, stage_dt, stage_fraction in stages:
        sim.set_contact_law(stage, dt=stage_dt, dt_fraction=stage_fraction)
        t_stage = stage_contact_times * math.pi * math.sqrt(m / stage.kn)
        settle(sim, rest_energy=rest_energy, max_time=t_stage, chunk_time=t_stage / 10)
    return sim
