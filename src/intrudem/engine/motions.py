"""Prescribed motions of the sphero-lines: lines along trajectories, rigid bodies along
poses (docs/bodies.md), lines turning about a pivot, lines placed at once.

The velocities are set per motion chunk: EngineState.motion_chunk steps, at fixed
multiples of the steps since step0, each driven line moving at the mean velocity of its
path over the chunk and sitting exactly on it at the boundaries. A run split into
calls is so bit-identical to one call. The kernels read the result from the state
(walls' velocity columns, wall_spin).
"""
from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

from ..errors import IntrudemError
from ..kernels.layout import (C_REBUILD, SPIN_OMEGA, SPIN_PX, SPIN_PY, W_R, W_VX, W_VY, W_X,
                              W_Y)
from .names import body_lines, wall_index
from .state import EngineState
from .trajectories import pose

Trajectory = Callable[[float], tuple[float, float]]
VELOCITY = slice(W_VX, W_VY + 1)  # the (vx, vy) columns of a sphero-line row
CENTRE = slice(W_X, W_Y + 1)
GEOMETRY = slice(W_X, W_R + 1)  # centre, axis, half length, radius: what Body.rows gives
PIVOT = slice(SPIN_PX, SPIN_PY + 1)  # of wall_spin


def restart_chunks(state: EngineState):
    """The motion chunks counted from the current step on (time keeps its value)."""
    state.t0, state.step0 = state.time, state.step


class Motions:
    """The driven lines, `lines` {name: trajectory(t) -> centre (x, y) [m]}, and bodies,
    `bodies` {name: (Body, pose motion, (K,) line rows)}, of one state; `bodies` given
    as {name: (Body, pose motion)}."""

    def __init__(self, state: EngineState, lines: Mapping[str, Trajectory] | None = None,
                 bodies: Mapping | None = None):
        self.lines = dict(lines or {})
        for name in self.lines:
            wall_index(state, name)  # a one-line error for an unknown name
        self.bodies: dict = {}
        for name, (body, motion) in dict(bodies or {}).items():
            idx = body_lines(state, body.name, body)
            self.refuse_driven(state, idx, body.name)
            self.bodies[name] = (body, motion, idx)

    def refuse_driven(self, state: EngineState, idx, name: str):
        """A one-line error when a line of `idx` is already driven some other way."""
        for w in idx:
            if state.wall_body[w] != 0:
                raise IntrudemError(f"{name!r}: sphero-line {state.wall_names[w]!r} is "
                                    "driven by a spring")
            if any(w in lines for _, _, lines in self.bodies.values()):
                raise IntrudemError(f"{name!r}: sphero-line {state.wall_names[w]!r} belongs "
                                    "to a driven body")

    def refuse_moving(self, state: EngineState, idx, name: str):
        """A one-line error when a line of body `name` is driven or turning."""
        if any(state.wall_names[w] in self.lines or state.wall_spin[w, SPIN_OMEGA] != 0.0
               for w in idx):
            raise IntrudemError(f"body {name!r} is driven or turning; a spring-driven body "
                                "must be neither")

    def steps_in_chunk(self, state: EngineState, n_steps: int) -> int:
        """How many of n_steps to run in one call: up to the next chunk boundary when
        something is driven (its velocity changes there)."""
        if not (self.lines or self.bodies):
            return n_steps
        c = state.motion_chunk
        return min(n_steps, c - (state.step - state.step0) % c)

    def set_velocities(self, state: EngineState):
        """Velocity of each driven line over the current motion chunk [m/s], and each
        driven body's velocity and angular velocity [rad/s]: on a chunk boundary its
        lines are put exactly where its pose motion has them."""
        c = state.motion_chunk
        k0 = state.step0 + ((state.step - state.step0) // c) * c
        t0 = state.t0 + (k0 - state.step0) * state.dt
        t1 = state.t0 + (k0 + c - state.step0) * state.dt
        walls, spin = state.walls, state.wall_spin
        for name, trajectory in self.lines.items():
            w = wall_index(state, name)
            a = trajectory(t0)
            b = trajectory(t1)
            if state.step == k0:  # on a chunk boundary the line sits exactly on the path
                if spin[w, SPIN_OMEGA] != 0.0:  # a turning line: the path is its pivot's
                    walls[w, CENTRE] += np.asarray(a) - spin[w, PIVOT]
                    spin[w, PIVOT] = a
                else:
                    walls[w, W_X], walls[w, W_Y] = a
            walls[w, W_VX] = (b[0] - a[0]) / (t1 - t0)
            walls[w, W_VY] = (b[1] - a[1]) / (t1 - t0)
        for name, (body, motion, idx) in self.bodies.items():
            a, b = pose(motion, t0), pose(motion, t1)
            if state.step == k0:
                walls[idx, GEOMETRY] = body.rows(a[:2], a[2])
                spin[idx, SPIN_PX] = a[0]
                spin[idx, SPIN_PY] = a[1]
            spin[idx, SPIN_OMEGA] = (b[2] - a[2]) / (t1 - t0)
            walls[idx, W_VX] = (b[0] - a[0]) / (t1 - t0)
            walls[idx, W_VY] = (b[1] - a[1]) / (t1 - t0)

    def drive(self, state: EngineState, name: str, trajectory: Trajectory | None):
        """Sphero-line `name` along trajectory(t) -> centre (x, y) [m] from now on (None:
        held still); the motion chunks restart at the current step."""
        w = wall_index(state, name)
        self.refuse_driven(state, [w], name)
        restart_chunks(state)
        if trajectory is None:
            self.lines.pop(name, None)
            state.walls[w, VELOCITY] = 0.0
        else:
            self.lines[name] = trajectory
        self.set_velocities(state)
        state.counters[C_REBUILD] = 1

    def drive_body(self, state: EngineState, body, motion):
        """Rigid body `body` (bodies.Body) along motion(t) -> (x, y[, angle]) [m, rad],
        the pose of its reference point (trajectories.pose), from now on (None: held
        still where it is). On each motion chunk its lines translate and turn about the
        reference point at the chunk's mean rates, so the pose is exact at the chunk
        boundaries; the disks meet the material velocity v + omega x r."""
        idx = body_lines(state, body.name, body)
        previous = self.bodies.pop(body.name, None)
        try:
            self.refuse_driven(state, idx, body.name)
            if motion is not None:
                pose(motion, state.time)
        except (TypeError, ValueError, IntrudemError) as err:
            if previous is not None:
                self.bodies[body.name] = previous
            raise IntrudemError(f"body {body.name!r}: {err}") from None
        for w in idx:
            self.lines.pop(state.wall_names[w], None)
        if motion is None:
            state.walls[idx, VELOCITY] = 0.0
            state.wall_spin[idx, SPIN_OMEGA] = 0.0
        else:
            self.bodies[body.name] = (body, motion, idx)
        restart_chunks(state)
        self.set_velocities(state)
        state.counters[C_REBUILD] = 1

    def place(self, state: EngineState, name: str, centre: tuple[float, float]):
        """A fixed sphero-line's centre moved to `centre` [m] at once."""
        w = wall_index(state, name)
        if name in self.lines:
            raise IntrudemError(f"sphero-line {name!r} is driven; use drive() instead")
        self.refuse_driven(state, [w], name)
        state.walls[w, CENTRE] = centre
        state.walls[w, VELOCITY] = 0.0
        state.counters[C_REBUILD] = 1

    def turn(self, state: EngineState, name: str, omega: float,
             pivot: tuple[float, float] | None = None):
        """Sphero-line `name` turning at `omega` [rad/s] (counter-clockwise) about
        `pivot` [m] (default its centre) from now on; 0 stops it. The pivot moves with the
        line's velocity: the trajectory of a driven line that turns is its pivot's path
        (drive it after turn(), with a path that starts at the pivot). A disk touching the
        line meets its material velocity v + omega x r."""
        w = wall_index(state, name)
        self.refuse_driven(state, [w], name)
        if not math.isfinite(omega):
            raise IntrudemError(f"sphero-line {name!r}: omega must be finite, got {omega!r}")
        p = state.walls[w, CENTRE] if pivot is None else np.asarray(pivot, dtype=float)
        if not np.all(np.isfinite(p)):
            raise IntrudemError(f"sphero-line {name!r}: the pivot must be finite")
        state.wall_spin[w] = (float(omega), float(p[0]), float(p[1]))
        state.counters[C_REBUILD] = 1
