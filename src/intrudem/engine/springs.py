"""Spring-driven rigid bodies (docs/bodies.md): a body of sphero-lines with a mass,
pulled through a linear spring and dashpot whose far end (the anchor) moves at a
prescribed velocity, integrated with the disks by the kernel (kernels/step.py
_spring_bodies). Each is one row of EngineState.body (B, N_BODY), columns
kernels/layout.py B_*; wall_body[w] = b + 1 marks its lines."""
from __future__ import annotations

import math

import numpy as np

from ..errors import IntrudemError, check_positive
from ..kernels.layout import (B_AVX, B_AVY, B_AX, B_AY, B_C, B_FREE_X, B_FREE_Y, B_FX, B_FY,
                              B_K, B_MASS, B_OX, B_OY, B_SUM_X, B_SUM_Y, B_VX, B_VY, B_X, B_Y,
                              C_REBUILD, N_BODY, W_VX, W_VY, W_X, W_Y)
from .motions import Motions
from .names import body_lines
from .state import MAX_DT_FRACTION, EngineState


def _check(state: EngineState, name: str, mass: float, stiffness: float, damping: float):
    """Refuse a body the time step cannot integrate: the periods of its contacts and of
    its spring resolved by the one limit, MAX_DT_FRACTION (state.check_time_step)."""
    check_positive(f"body {name!r}: mass", mass, "kg/m")
    for what, v in (("stiffness", stiffness), ("damping", damping)):
        if not (math.isfinite(v) and v >= 0.0):
            raise IntrudemError(f"body {name!r}: {what} must be >= 0, got {v!r}")
    dt_body = min(math.sqrt(mass / state.law.kn),
                  math.sqrt(mass / stiffness) if stiffness > 0 else math.inf)
    if state.dt > MAX_DT_FRACTION * dt_body:
        raise IntrudemError(f"body {name!r}: dt = {state.dt:.3g} s exceeds "
                            f"{MAX_DT_FRACTION} sqrt(m / k) = {MAX_DT_FRACTION * dt_body:.3g}"
                            f" s for its mass {mass:g} kg/m; give it more mass or a softer "
                            "spring")


def _row(mass: float, stiffness: float, damping: float, va: np.ndarray,
         ref: np.ndarray, f0: np.ndarray, free: tuple[bool, bool]) -> np.ndarray:
    """The body's row (N_BODY,): at rest in its free directions, with the anchor
    (velocity va [m/s]) in the locked ones, the anchor at the reference point ref [m]
    and the spring's force f0 [N/m] there."""
    row = np.zeros(N_BODY)
    row[B_MASS], row[B_K], row[B_C] = mass, stiffness, damping
    row[B_X:B_Y + 1] = ref
    row[B_AX:B_AY + 1] = ref
    row[B_AVX:B_AVY + 1] = va
    if stiffness > 0:  # the anchor's offset at zero force: K (0 - offset) = preload
        row[B_OX:B_OY + 1] = -f0 / stiffness
    row[B_FREE_X], row[B_FREE_Y] = float(free[0]), float(free[1])
    row[B_VX] = 0.0 if free[0] else va[0]
    row[B_VY] = 0.0 if free[1] else va[1]
    return row


def attach(state: EngineState, motions: Motions, name: str, mass: float, stiffness: float,
           anchor_velocity, damping: float, free: tuple[bool, bool], reference, preload):
    """Make body `name` spring-driven, refused when one of its lines is driven (by
    `motions` or a spring) or turning; the arguments as Simulation.spring_drive has
    them."""
    idx = body_lines(state, name)
    motions.refuse_driven(state, idx, name)
    motions.refuse_moving(state, idx, name)
    _check(state, name, mass, stiffness, damping)
    va = np.asarray(anchor_velocity, dtype=float)
    f0 = np.asarray(preload, dtype=float)
    if f0.shape != (2,) or not np.all(np.isfinite(f0)) or (stiffness == 0 and f0.any()):
        raise IntrudemError(f"body {name!r}: preload must be a finite (x, y) pair, "
                            "zero without a spring")
    ref = (state.walls[idx[0], W_X:W_Y + 1] if reference is None
           else np.asarray(reference, dtype=float))
    if va.shape != (2,) or ref.shape != (2,) or not np.all(np.isfinite([*va, *ref])):
        raise IntrudemError(f"body {name!r}: anchor_velocity and reference must be "
                            "finite (x, y) pairs")
    row = _row(mass, stiffness, damping, va, ref, f0, free)
    state.body = np.vstack([state.body, row])
    state.wall_body[idx] = len(state.body)
    state.walls[idx, W_VX:W_VY + 1] = row[B_VX:B_VY + 1]
    state.counters[C_REBUILD] = 1


def spring_index(state: EngineState, name: str) -> int:
    """Row of spring-driven body `name` in state.body."""
    b = int(state.wall_body[body_lines(state, name)[0]])
    if b == 0:
        raise IntrudemError(f"body {name!r} is not spring-driven")
    return b - 1


def is_spring_driven(state: EngineState, name: str) -> bool:
    return bool(state.wall_body[body_lines(state, name)[0]] != 0)


def spring_force(state: EngineState, name: str, mean: bool = True) -> np.ndarray:
    """(F_x, F_y) [N/m] of the spring (and dashpot) on body `name`: the mean over the
    steps of the mean, or at the last step."""
    row = state.body[spring_index(state, name)]
    if mean:
        return row[B_SUM_X:B_SUM_Y + 1] / max(state.steps_in_mean, 1)
    return row[B_FX:B_FY + 1].copy()


def anchor_position(state: EngineState, name: str) -> np.ndarray:
    """(x, y) [m] of the far end of body `name`'s spring."""
    return state.body[spring_index(state, name), B_AX:B_AY + 1].copy()
