"""Prescribed motions of a kinematically driven sphero-line (the intruder).

A trajectory maps time t [s] to the position (x, y) [m] of the line's centre. The engine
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
