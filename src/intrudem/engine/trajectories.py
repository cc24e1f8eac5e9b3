"""Prescribed motions of a kinematically driven sphero-line (the intruder).

A trajectory maps time t [s] to the position (x, y) [m] of the line's centre; a pose
motion (Rotating, AngleProgram, Superposed; docs/bodies.md) to the position and the angle
(x, y, angle [rad]) of a rigid body's reference point (bodies.py), for the engine to
drive once it turns bodies. The engine
moves the line at constant velocity between positions sampled at fixed step multiples, so
the motion is exact at those instants and independent of how a run is split.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Fixed:
    """Stays at `position` [m]."""

    position: tuple[float, float]

    def __call__(self, t: float) -> tuple[float, float]:
        return self.position


@dataclass(frozen=True)
class ConstantVelocity:
    """Starts at `start` [m] and moves at `velocity` [m/s] from time `t0` [s] on
    (a pull-off: velocity = (0, V); a penetration: (0, -V))."""

    start: tuple[float, float]
    velocity: tuple[float, float]
    t0: float = 0.0

    def __call__(self, t: float) -> tuple[float, float]:
        tau = max(t - self.t0, 0.0)
        return (self.start[0] + self.velocity[0] * tau, self.start[1] + self.velocity[1] * tau)


@dataclass(frozen=True)
class Cyclic:
    """Vertical sinusoidal push/pull about `centre` [m]: amplitude [m], period [s]."""

    centre: tuple[float, float]
    amplitude: float
    period: float

    def __call__(self, t: float) -> tuple[float, float]:
        return (self.centre[0],
                self.centre[1] + self.amplitude * math.sin(2.0 * math.pi * t / self.period))


# ---- poses: position and angle of a rigid body's reference point (bodies.py, docs/bodies.md)

def pose(motion, t: float) -> tuple[float, float, float]:
    """(x [m], y [m], angle [rad]) of `motion` at t [s]: a pose motion returns all three;
    a translation (a trajectory above, or any function of t giving (x, y)) turns by 0."""
    p = tuple(motion(t))
    if len(p) == 2:
        return (float(p[0]), float(p[1]), 0.0)
    if len(p) == 3:
        return (float(p[0]), float(p[1]), float(p[2]))
    raise ValueError(f"a motion gives (x, y) or (x, y, angle), got {len(p)} values")


@dataclass(frozen=True)
class Rotating:
    """Turns about `pivot` [m] (the body's reference point, which stays there) at `omega`
    [rad/s] counter-clockwise from `angle0` [rad], from time `t0` [s] on: a blade."""

    pivot: tuple[float, float]
    omega: float
    angle0: float = 0.0
    t0: float = 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        return (self.pivot[0], self.pivot[1], self.angle0 + self.omega * max(t - self.t0, 0.0))


@dataclass(frozen=True)
class AngleProgram:
    """At `pivot` [m], the angle [rad] through the points (times [s], angles [rad]),
    linear between them and constant before the first and after the last."""

    pivot: tuple[float, float]
    times: tuple
    angles: tuple

    def __post_init__(self):
        if len(self.times) != len(self.angles) or not self.times:
            raise ValueError("an angle program needs as many angles as times, at least one")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("an angle program's times must increase")

    def __call__(self, t: float) -> tuple[float, float, float]:
        import numpy as np

        return (self.pivot[0], self.pivot[1],
                float(np.interp(t, self.times, self.angles)))


@dataclass(frozen=True)
class Superposed:
    """`base` plus the displacement of each of `others` since t = 0: a pull-off with an
    oscillation on top, a translation of a turning blade. Poses add component-wise
    (x, y and angle)."""

    base: object
    others: tuple = ()

    def __call__(self, t: float) -> tuple[float, float, float]:
        x, y, a = pose(self.base, t)
        for m in self.others:
            (x1, y1, a1), (x0, y0, a0) = pose(m, t), pose(m, 0.0)
            x, y, a = x + x1 - x0, y + y1 - y0, a + a1 - a0
        return (x, y, a)
