"""A new EngineState: disks, sphero-lines and a contact law laid out for the kernels
(kernels/layout.py), its time step checked by the one rule, state.check_time_step."""
from __future__ import annotations

import numpy as np

from ..errors import IntrudemError, check_positive
from ..kernels import neighbours
from ..kernels.layout import (C_REBUILD, N_BODY, N_COUNTERS, N_PARAMS, N_WALL, P_GX, P_GY,
                              P_MAX_OVERLAP, P_SKIN)
from .state import (ContactLaw, EngineState, Particles, SpheroLine, check_time_step,
                    critical_time_step)


def checked_time_step(min_mass: float, law: ContactLaw, dt: float | None,
                      dt_fraction: float | None, force_dt: bool) -> float:
    """The time step [s] given as dt [s] or as a fraction of dt_c = sqrt(m_min/k_n)
    (min_mass [kg/m]), refused above state.MAX_DT_FRACTION dt_c unless forced."""
    if (dt is None) == (dt_fraction is None):
        raise IntrudemError("give exactly one of dt [s] and dt_fraction (of dt_c)")
    dt_c = critical_time_step(min_mass, law.kn)
    value = float(dt) if dt is not None else float(dt_fraction) * dt_c
    check_time_step(value, dt_c, force_dt)
    return value


def initial_state(particles: Particles, walls: list[SpheroLine], law: ContactLaw, *,
                  dt: float | None, dt_fraction: float | None, force_dt: bool,
                  gravity: tuple[float, float], skin: float | None, max_overlap: float,
                  motion_chunk: int) -> EngineState:
    """The state before the first step: no lists yet (the rebuild flag set), no forces,
    no motion; gravity [m/s^2], skin [m] (None: 0.1 mean diameter). The kernel
    parameters of the law are set by Workspace.set_law."""
    wall_names = [w.name for w in walls]
    if len(set(wall_names)) != len(wall_names):
        raise IntrudemError(f"sphero-line names must be unique, got {wall_names}")
    n = len(particles)
    dt = checked_time_step(float(particles.mass.min()), law, dt, dt_fraction, force_dt)
    if motion_chunk < 1:
        raise IntrudemError("motion_chunk must be >= 1")
    skin = (0.1 * float(particles.diameter.mean()) if skin is None
            else check_positive("skin", skin, "m"))
    rows = np.array([w.row() for w in walls]) if walls else np.zeros((0, N_WALL))
    nw = rows.shape[0]
    params = np.zeros(N_PARAMS)
    params[P_GX], params[P_GY] = gravity
    params[P_SKIN] = skin
    params[P_MAX_OVERLAP] = max_overlap
    pair_cap, wall_cap = neighbours.initial_capacity(n)
    counters = np.zeros(N_COUNTERS, np.int64)
    counters[C_REBUILD] = 1  # lists must be built before the first step
    return EngineState(
        position=particles.position.copy(), velocity=particles.velocity.copy(),
        spin=particles.spin.copy(), force=np.zeros((n, 2)), torque=np.zeros(n),
        diameter=particles.diameter.copy(), walls=rows, wall_force=np.zeros((nw, 3)),
        wall_force_sum=np.zeros((nw, 3)), params=params, pos_build=np.zeros((n, 2)),
        pair_i=np.zeros(pair_cap, np.int64), pair_j=np.zeros(pair_cap, np.int64),
        pair_cn=np.zeros(pair_cap), istart=np.zeros(n + 1, np.int64),
        jstart=np.zeros(n + 1, np.int64), jpairs=np.zeros(pair_cap, np.int64),
        pair_ft=np.zeros(pair_cap), pair_mr=np.zeros(pair_cap),
        pair_fn=np.zeros(pair_cap), wall_build=np.zeros((nw, 2)),
        wc_p=np.zeros(wall_cap, np.int64), wc_w=np.zeros(wall_cap, np.int64),
        wstart=np.zeros(n + 1, np.int64), wall_ft=np.zeros((n, nw)),
        wall_mr=np.zeros((n, nw)), wall_fn=np.zeros((n, nw)), counters=counters,
        wall_spin=np.zeros((nw, 3)), wall_swept=np.zeros(nw),
        body=np.zeros((0, N_BODY)), wall_body=np.zeros(nw, np.int64),
        pair_wet=np.zeros(pair_cap, np.uint8), wall_wet=np.zeros((n, nw), np.uint8),
        law=law, wall_names=wall_names, dt=dt, skin=skin,
        motion_chunk=int(motion_chunk), density=float(particles.density))
