"""Coarse graining (MODEL.md 8): continuum fields from disk data, as xarray Datasets.

    cg = CoarseGraining(d_mean=3e-3, domain=(0.0, 0.1, 0.0, 0.16))
    ds = cg.compute(position, velocity, diameter, density=2500.0)

Fields on the grid (dims y, x, coordinates in metres): density rho = sum m_i G [kg/m^2]
(m_i = rho_s pi d_i^2 / 4, the mass of a disk of unit depth, MODEL.md 2), solid_fraction
phi [-], momentum p [kg/(m s)], velocity V = p / rho [m/s] (NaN where rho is zero), speed
|V| [m/s] and v_star = |V| / V_intruder. The stresses of MODEL.md 8 are not built yet.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import IntrudemError
from .kernels.cg import gaussian_norm, point_fields

_UNITS = {"density": "kg/m^2", "solid_fraction": "1", "momentum_x": "kg/(m s)",
          "momentum_y": "kg/(m s)", "velocity_x": "m/s", "velocity_y": "m/s",
          "speed": "m/s", "v_star": "1"}


class CoarseGraining:
    """Gaussian coarse graining on a rectilinear grid.

    d_mean [m]: mean diameter, the unit of the defaults; w [m]: kernel width (default
    1.5 d_mean); cutoff [m]: kernel support (default 4 w); dx [m]: grid spacing (default
    d_mean / 8); domain (x0, x1, y0, y1) [m]: the grid covers it node to node;
    frame: 'lab', or 'intruder' (positions relative to the intruder's centre and
    velocities minus its velocity, given to `compute`)."""

    def __init__(self, d_mean: float, domain: tuple[float, float, float, float], *,
                 w: float | None = None, cutoff: float | None = None,
                 dx: float | None = None, frame: str = "lab"):
        if not (math.isfinite(d_mean) and d_mean > 0):
            raise IntrudemError(f"coarse graining: d_mean must be > 0, got {d_mean}")
        self.w = 1.5 * d_mean if w is None else float(w)
        self.cutoff = 4.0 * self.w if cutoff is None else float(cutoff)
        self.dx = d_mean / 8.0 if dx is None else float(dx)
        for name in ("w", "cutoff", "dx"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise IntrudemError(f"coarse graining: {name} must be > 0, got {value}")
        x0, x1, y0, y1 = (float(v) for v in domain)
        if not (x1 > x0 and y1 > y0):
            raise IntrudemError(f"coarse graining: empty domain {domain}")
        if frame not in ("lab", "intruder"):
            raise IntrudemError(f"coarse graining: frame must be 'lab' or 'intruder', "
                                f"got {frame!r}")
        self.frame = frame
        self.domain = (x0, x1, y0, y1)
        self.x = x0 + self.dx * np.arange(int(math.floor((x1 - x0) / self.dx + 1e-9)) + 1)
        self.y = y0 + self.dx * np.arange(int(math.floor((y1 - y0) / self.dx + 1e-9)) + 1)

    @property
    def norm(self) -> float:
        """1 / V_w [1/m^2] of the truncated kernel."""
        return gaussian_norm(self.w, self.cutoff)

    def kernel(self, r: np.ndarray) -> np.ndarray:
        """G(r) [1/m^2]: exp(-r^2 / (2 w^2)) / V_w inside the cut-off, 0 outside."""
        r = np.asarray(r, dtype=float)
        return np.where(r < self.cutoff, self.norm * np.exp(-r ** 2 / (2 * self.w ** 2)), 0.0)

    def compute(self, position: np.ndarray, velocity: np.ndarray, diameter: np.ndarray,
                density: float, *, intruder: tuple[float, float, float, float] | None = None,
                intruder_speed: float | None = None):
        """Fields of one frame as an xarray.Dataset (dims y, x).

        position, velocity: (N, 2) [m], [m/s]; diameter: (N,) [m]; density: of the grains
        [kg/m^3] (disk mass rho pi d^2 / 4 per metre of depth); intruder: (x, y, vx, vy) [m, m/s] of its centre,
        needed for frame='intruder'; intruder_speed [m/s] for v_star (default |v| of the
        intruder, if given)."""
        import xarray as xr

        pos = np.ascontiguousarray(position, dtype=float)
        vel = np.ascontiguousarray(velocity, dtype=float)
        d = np.asarray(diameter, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 2 or vel.shape != pos.shape or d.shape != (len(pos),):
            raise IntrudemError("coarse graining: position and velocity must be (N, 2) and "
                                "diameter (N,)")
        if self.frame == "intruder":
            if intruder is None:
                raise IntrudemError("coarse graining in the intruder frame needs the "
                                    "intruder's (x, y, vx, vy)")
            pos = pos - np.array(intruder[:2])
            vel = vel - np.array(intruder[2:])
        area = 0.25 * math.pi * d ** 2
        mass = density * area
        shape = (len(self.y), len(self.x))
        rho, px, py, phi = (np.zeros(shape) for _ in range(4))
        point_fields(pos, vel, mass, area, self.x[0], self.y[0], self.dx, self.w, self.cutoff,
                     rho, px, py, phi)
        with np.errstate(invalid="ignore", divide="ignore"):
            vx = np.where(rho > 0, px / rho, np.nan)
            vy = np.where(rho > 0, py / rho, np.nan)
        speed = np.hypot(vx, vy)
        ref = intruder_speed
        if ref is None and intruder is not None:
            ref = math.hypot(intruder[2], intruder[3])
        v_star = speed / ref if ref else np.full(shape, np.nan)
        data = {"density": rho, "solid_fraction": phi, "momentum_x": px, "momentum_y": py,
                "velocity_x": vx, "velocity_y": vy, "speed": speed, "v_star": v_star}
        ds = xr.Dataset({k: (("y", "x"), v, {"units": _UNITS[k]}) for k, v in data.items()},
                        coords={"x": ("x", self.x, {"units": "m"}),
                                "y": ("y", self.y, {"units": "m"})})
        ds.attrs.update({"kernel": "gaussian", "w": self.w, "cutoff": self.cutoff,
                         "dx": self.dx, "frame": self.frame, "lengths_units": "m",
                         "density_convention": "mass per metre of depth per m^2"})
        return ds
