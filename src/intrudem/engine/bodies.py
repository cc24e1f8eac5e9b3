"""Rigid bodies made of sphero-lines (docs/bodies.md): an intruder of any shape as segments in
its own frame, each swept by a disk of its rounding radius (a sphero-polygon).

    blade = plate(0.02, 0.002, angle=30.0, name="blade")        # the paper's plate, tilted
    paddle = polygon([(-5e-3, -1e-3), (5e-3, -1e-3), (5e-3, 1e-3), (-5e-3, 1e-3)], 2e-4)
    lines = blade.place((0.05, 0.04), math.radians(15.0))       # SpheroLines in the cell
    v = point_velocity((0.051, 0.04), (0.05, 0.04), (0.0, 1e-3), 2.0)   # v + omega x r

A body's frame has its origin at the reference point about which its torque is taken and
about which it turns. Shapes: `plate`, `disk`, `polygon`, `tee`, `cross`, and `Body`
itself for a free list of segments. The engine drives a body as one
(`Simulation.drive_body`) or pulls it through a spring (`Simulation.spring_drive`); the
single-segment `plate` at angle 0 is `state.intruder`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import IntrudemError, check_positive
from .state import SpheroLine


@dataclass(frozen=True)
class Body:
    """A rigid body: segments (K, 2, 2) [m] in the body frame (end points), each swept by a
    disk of radius `radius` [m]; `name` names it and its sphero-lines (NAME:0, NAME:1..)."""

    segments: tuple
    radius: float
    name: str = "body"

    def __post_init__(self):
        seg = np.asarray(self.segments, dtype=float)
        if seg.ndim != 3 or seg.shape[1:] != (2, 2) or len(seg) == 0:
            raise IntrudemError(f"body {self.name!r}: segments must be a non-empty list of "
                                "((x1, y1), (x2, y2)) end points [m]")
        if not np.all(np.isfinite(seg)):
            raise IntrudemError(f"body {self.name!r}: end points must be finite")
        if not (math.isfinite(self.radius) and self.radius >= 0.0):
            raise IntrudemError(f"body {self.name!r}: radius must be >= 0, got {self.radius!r}")
        if self.radius == 0.0 and np.any(np.all(seg[:, 0] == seg[:, 1], axis=1)):
            raise IntrudemError(f"body {self.name!r}: a zero-length segment needs a radius "
                                "> 0 (a disk)")
        # frozen and hashable: plain tuples of floats
        object.__setattr__(self, "segments", tuple(
            tuple(tuple(float(x) for x in point) for point in s) for s in seg))

    @property
    def array(self) -> np.ndarray:
        """(K, 2, 2) [m] the segments' end points in the body frame."""
        return np.asarray(self.segments, dtype=float)

    def world(self, position, angle: float) -> np.ndarray:
        """(K, 2, 2) [m] the end points with the body's reference point at `position` [m]
        and the body turned by `angle` [rad] (counter-clockwise) about it."""
        return self.array @ rotation(angle).T + np.asarray(position, dtype=float)

    def rows(self, position, angle: float) -> np.ndarray:
        """(K, 6) the kernel's rows of the lines (centre x, y [m], unit axis x, y, half
        length [m], radius [m]) with the reference point at `position` and the body
        turned by `angle` [rad]; a zero-length line's axis is the body's x axis."""
        seg = self.world(position, angle)
        d = seg[:, 1] - seg[:, 0]
        length = np.hypot(d[:, 0], d[:, 1])
        axis = np.tile([math.cos(angle), math.sin(angle)], (len(seg), 1))
        long = length > 0
        axis[long] = d[long] / length[long, None]
        return np.column_stack([0.5 * (seg[:, 0] + seg[:, 1]), axis, 0.5 * length,
                                np.full(len(seg), self.radius)])

    def place(self, position, angle: float = 0.0) -> list[SpheroLine]:
        """The body's sphero-lines in the cell (see `world`), named NAME:0, NAME:1, ...
        (a body of one line: NAME)."""
        seg = self.world(position, angle)
        names = [self.name] if len(seg) == 1 else [f"{self.name}:{k}" for k in range(len(seg))]
        return [SpheroLine(tuple(p1), tuple(p2), 2.0 * self.radius, name)
                for name, (p1, p2) in zip(names, seg)]

    def turned(self, angle: float) -> "Body":
        """The same body with its segments turned by `angle` [rad] in its own frame."""
        return Body(tuple(map(tuple, self.world((0.0, 0.0), angle))), self.radius, self.name)

    def reach(self) -> float:
        """[m] the farthest any point of the body lies from its reference point (the
        radius of the circle a turn sweeps)."""
        return float(np.hypot(*self.array.reshape(-1, 2).T).max()) + self.radius

    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the body in its frame, rounding included."""
        pts = self.array.reshape(-1, 2)
        r = self.radius
        return (pts[:, 0].min() - r, pts[:, 0].max() + r, pts[:, 1].min() - r,
                pts[:, 1].max() + r)


def rotation(angle: float) -> np.ndarray:
    """(2, 2) the matrix that turns a vector by `angle` [rad], counter-clockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def plate(length: float, thickness: float, angle: float = 0.0,
          name: str = "plate") -> Body:
    """The paper's intruder: a plate of total `length` [m] (rounded caps included) and
    `thickness` [m], centred on the reference point, its axis at `angle` [deg] from the
    horizontal."""
    check_positive(f"{name}: thickness", thickness, "m")
    half = 0.5 * (check_positive(f"{name}: length", length, "m") - thickness)
    if half < 0:
        raise IntrudemError(f"{name}: length {length} m is shorter than its thickness "
                            f"{thickness} m")
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    return Body((((-half * c, -half * s), (half * c, half * s)),), 0.5 * thickness, name)


def disk(diameter: float, name: str = "disk") -> Body:
    """A round body of `diameter` [m]: a zero-length sphero-line."""
    r = 0.5 * check_positive(f"{name}: diameter", diameter, "m")
    return Body((((0.0, 0.0), (0.0, 0.0)),), r, name)


def polygon(vertices, rounding: float, name: str = "polygon") -> Body:
    """A closed polygon (vertices (V, 2) [m] in the body frame, V >= 3), its edges swept
    by `rounding` [m] (> 0: a sphero-polygon with rounded corners)."""
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise IntrudemError(f"{name}: a polygon needs at least 3 (x, y) vertices [m]")
    check_positive(f"{name}: rounding", rounding, "m")
    return Body(tuple(zip(map(tuple, v), map(tuple, np.roll(v, -1, axis=0)))), rounding,
                name)


def tee(width: float, height: float, thickness: float, name: str = "tee") -> Body:
    """A T: a bar of `width` [m] on top of a stem of `height` [m] (both totals, rounded
    ends included), `thickness` [m]; the reference point at the bar's centre."""
    r = 0.5 * check_positive(f"{name}: thickness", thickness, "m")
    half = 0.5 * check_positive(f"{name}: width", width, "m") - r
    stem = check_positive(f"{name}: height", height, "m") - 2 * r
    if half < 0 or stem < 0:
        raise IntrudemError(f"{name}: width and height must exceed the thickness "
                            f"{thickness} m")
    return Body((((-half, 0.0), (half, 0.0)), ((0.0, 0.0), (0.0, -stem))), r, name)


def cross(length: float, thickness: float, name: str = "cross") -> Body:
    """A cross of two bars of total `length` [m] and `thickness` [m] crossing at their
    centres, the reference point."""
    r = 0.5 * check_positive(f"{name}: thickness", thickness, "m")
    half = 0.5 * check_positive(f"{name}: length", length, "m") - r
    if half < 0:
        raise IntrudemError(f"{name}: length {length} m is shorter than its thickness "
                            f"{thickness} m")
    return Body((((-half, 0.0), (half, 0.0)), ((0.0, -half), (0.0, half))), r, name)


def point_velocity(point, reference, velocity, omega: float) -> tuple[float, float]:
    """[m/s] the velocity of the body's material point at `point` [m]: v + omega x r, with
    v [m/s] the reference point's velocity, omega [rad/s] the body's angular velocity
    (counter-clockwise) and r = point - reference."""
    rx, ry = point[0] - reference[0], point[1] - reference[1]
    return (velocity[0] - omega * ry, velocity[1] + omega * rx)


__all__ = ["Body", "cross", "disk", "plate", "point_velocity", "polygon", "rotation",
           "tee"]
