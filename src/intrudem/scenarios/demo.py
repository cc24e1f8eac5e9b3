"""The quick-start job: deposit a small bed around the intruder, pull it up a few mm."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..state import ContactLaw, intruder
from ..trajectories import ConstantVelocity
from .deposit import deposit


@dataclass
class DemoResult:
    """height (K,) [m] intruder axis height at the end of each interval; drag_force (K,)
    [N/m] vertical force of the disks on the intruder, averaged over the interval (positive
    = downward load that resists the pull); n_particles; bed_height [m]."""

    height: np.ndarray
    drag_force: np.ndarray
    n_particles: int
    bed_height: float


def pull_demo(n_particles: int = 400, width: float = 0.1, pull: float = 0.005,
              speed: float = 1.2e-3, kn: float = 1e6, interval: float = 1e-4, seed: int = 0,
              report: Callable[[float, float], None] | None = None) -> DemoResult:
    """Rain `n_particles` 2-4 mm disks into a `width` [m] cell around an intruder
    (L = 10 mm, D = 2 mm, H0 = 1.5 mm), then pull it up by `pull` [m] at `speed` [m/s]
    with a soft k_n [N/m] and dt = dt_c/10. `interval` [m] of travel per drag sample;
    report(H, F) is called after each."""
    h0 = 0.002 / 2 + 0.0005
    plate = intruder(width / 2, h0)
    law = ContactLaw.from_material(young=kn / 3e-3, restitution=0.9)
    sim = deposit(n_particles, width, law, obstacles=[plate], seed=seed, max_time=2.0)
    bed_height = float(np.max(sim.position[:, 1] + sim.radius))
    sim.drive("intruder", ConstantVelocity((width / 2, h0), (0.0, speed), t0=sim.time))
    steps = max(int(round(interval / speed / sim.dt)), 1)
    heights, drags = [], []
    for _ in range(max(int(math.ceil(pull / interval)), 1)):
        sim.run(steps)
        heights.append(float(sim.wall_position("intruder")[1]))
        drags.append(-float(sim.mean_wall_force("intruder")[1]))
        if report:
            report(heights[-1], drags[-1])
    return DemoResult(np.array(heights), np.array(drags), n_particles, bed_height)
