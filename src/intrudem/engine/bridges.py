"""Pendular liquid bridges between the disks and with the sphero-lines (docs/model.md,
Capillary bridges): the law a wet bed follows, set into the kernel parameters, and the
wetting of a bed at rest. A bridge forms when two grains touch, pulls them together in
contact and across the gap, and is erased when the gap reaches its rupture distance."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import IntrudemError
from ..kernels.capillary import bridge_force, rupture_gap
from ..kernels.contact import wall_geometry
from ..kernels.layout import (C_CANDIDATES, C_PAIRS, C_REBUILD, P_BRIDGE_GC,
                              P_BRIDGE_REACH, P_BRIDGE_THETA, P_BRIDGE_VOLUME)
from .state import EngineState


@dataclass(frozen=True)
class BridgeLaw:
    """Willett's bridge between beads, per metre of depth of the 2D model.

    tension [N/m]: surface tension of the liquid; contact_angle [rad] in [0, pi/2);
    volume [m^3]: liquid of one bridge; depth [m]: the depth of bed one disk stands for
    (a 3D bridge force [N] divided by it is the model's force [N/m]; one bead per bead
    diameter of depth: the mean diameter)."""

    tension: float
    contact_angle: float
    volume: float
    depth: float

    def __post_init__(self):
        checks = (("tension", self.tension, self.tension > 0, "> 0", "N/m"),
                  ("contact_angle", self.contact_angle,
                   0.0 <= self.contact_angle < 0.5 * math.pi, "in [0, pi/2)", "rad"),
                  ("volume", self.volume, self.volume > 0, "> 0", "m^3"),
                  ("depth", self.depth, self.depth > 0, "> 0", "m"))
        for name, value, ok, bound, unit in checks:
            if not (math.isfinite(value) and ok):
                raise IntrudemError(f"capillary bridges: {name} must be finite and {bound} "
                                    f"[{unit}], got {value}")

    @property
    def gamma_cos(self) -> float:
        """gamma cos(theta) / depth [N/m^2]: the kernels' parameter."""
        return self.tension * math.cos(self.contact_angle) / self.depth

    def force(self, gap: float, r_star: float) -> float:
        """[N/m] attraction at surface gap `gap` [m] between grains of effective radius
        r_star [m] (2 r1 r2 / (r1 + r2); 2 r against a flat sphero-line)."""
        return float(bridge_force(gap, r_star, self.volume, self.gamma_cos))

    def rupture_gap(self, r_star: float) -> float:
        """[m] the gap at which a bridge between grains of effective radius r_star [m]
        breaks."""
        return float(rupture_gap(r_star, self.volume, self.contact_angle))


def set_bridges(state: EngineState, law: BridgeLaw | None, radius: np.ndarray) -> None:
    """Make the state's bed wet with `law` (None: dry, and every bridge erased): the
    kernel parameters, and the lists' reach, the largest rupture gap of any pair (that
    of the smallest grains: the gap shrinks with r_star), so that a bridge never leaves
    the lists before it ruptures. The lists are rebuilt before the next step."""
    p = state.params
    if law is None:
        p[P_BRIDGE_GC] = p[P_BRIDGE_VOLUME] = p[P_BRIDGE_THETA] = p[P_BRIDGE_REACH] = 0.0
        state.pair_wet[:] = 0
        state.wall_wet[:] = 0
    else:
        p[P_BRIDGE_GC] = law.gamma_cos
        p[P_BRIDGE_VOLUME] = law.volume
        p[P_BRIDGE_THETA] = law.contact_angle
        p[P_BRIDGE_REACH] = law.rupture_gap(float(radius.min()))
    state.counters[C_REBUILD] = 1


def bridge_law(state: EngineState) -> tuple[float, float, float] | None:
    """(gamma cos(theta) per depth [N/m^2], volume [m^3], contact angle [rad]) of a wet
    state; None when it is dry."""
    p = state.params
    if p[P_BRIDGE_GC] <= 0.0:
        return None
    return float(p[P_BRIDGE_GC]), float(p[P_BRIDGE_VOLUME]), float(p[P_BRIDGE_THETA])


def _gaps(state: EngineState, radius: np.ndarray, i, j, wp, ww):
    """Surface gaps [m] (< 0 in contact) and effective radii r* [m] of the disk pairs
    (i, j), then of the disk-sphero-line pairs (wp, ww) (r* = 2 r against a line)."""
    gap = np.hypot(*(state.position[i] - state.position[j]).T) - radius[i] - radius[j]
    r_star = 2.0 * radius[i] * radius[j] / (radius[i] + radius[j])
    overlap, normal = np.zeros(len(wp)), np.zeros((len(wp), 2))
    wall_geometry(state.position, radius, state.walls, wp, ww, overlap, normal)
    return np.concatenate([gap, overlap]), np.concatenate([r_star, 2.0 * radius[wp]])


def wet_bed(state: EngineState, radius: np.ndarray) -> int:
    """Wet a bed as it lies: a bridge at every contact and every gap below its rupture
    distance, in the current lists (built at most skin/2 ago, with the reach of the
    bridges). Returns the number of bridges formed."""
    wet = bridge_law(state)
    if wet is None:
        raise IntrudemError("wetting a dry bed: set a bridge law first")
    _, volume, theta = wet
    if state.counters[C_REBUILD]:
        raise IntrudemError("wetting a bed whose lists are stale: advance 0 steps first")
    k, nwc = int(state.counters[C_PAIRS]), int(state.counters[C_CANDIDATES])
    wp, ww = state.wc_p[:nwc], state.wc_w[:nwc]
    gaps, stars = _gaps(state, radius, state.pair_i[:k], state.pair_j[:k], wp, ww)
    formed = gaps < np.array([rupture_gap(r, volume, theta) for r in stars])
    state.pair_wet[:k] = formed[:k]
    state.wall_wet[wp, ww] = formed[k:]
    return int(np.count_nonzero(formed))


def bridges(state: EngineState, radius: np.ndarray) -> dict[str, np.ndarray]:
    """The bridges of the state: i (M,), j (M,) (a disk, or -1 - w for sphero-line w),
    gap (M,) [m] (<= 0 in contact) and force (M,) [N/m] (the attraction, >= 0)."""
    wet = bridge_law(state)
    k = int(state.counters[C_PAIRS])
    sel = np.nonzero(state.pair_wet[:k])[0]
    i, j = state.pair_i[sel], state.pair_j[sel]
    wp, ww = np.nonzero(state.wall_wet)
    gaps, stars = _gaps(state, radius, i, j, wp, ww)
    force = (np.zeros(len(gaps)) if wet is None else
             np.array([bridge_force(g, r, wet[1], wet[0]) for g, r in zip(gaps, stars)]))
    return {"i": np.concatenate([i, wp]), "j": np.concatenate([j, -1 - ww]), "gap": gaps,
            "force": force}
