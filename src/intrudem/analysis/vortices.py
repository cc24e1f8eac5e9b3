"""Vortices near the intruder's tips (docs/model.md#analyses: "velocity fields relative
to the intruder, the vortices near its tips"; docs/analysis.md), from coarse-grained
velocity fields.

    res = Vortices(length=0.01, d_mean=3e-3).compute(ds)   # ds: cg Dataset, frame 'intruder'
    res.present[:, TIPS.index("right")], res.fraction, res.plot()

Measures of the velocity-gradient tensor A = grad V (A_ij = d u_i / d x_j, one function,
`velocity_gradient`): the vorticity omega_z = dv/dx - du/dy [1/s], the Q criterion
Q = (|Omega|^2 - |S|^2) / 2 [1/s^2] (S, Omega the symmetric and antisymmetric parts of A)
and the swirling strength lambda_ci [1/s], the imaginary part of A's complex eigenvalues
(0 where they are real). A vortex is a connected region (4-connected nodes,
scipy.ndimage.label) where lambda_ci exceeds a threshold, a multiple of V / d_mean.
"""
from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from ..errors import IntrudemError, check_positive, check_range
from ..plots.vortices import vortex_map_axes
from .bins import binned_mean
from .result import Result

TIPS = ("left", "right")  # the intruder's tips, at x = -L/2 and +L/2, y = 0 (its frame)


class Gradient(NamedTuple):
    """The velocity-gradient tensor of a 2D field, each (..., ny, nx) [1/s]."""

    dudx: np.ndarray
    dudy: np.ndarray
    dvdx: np.ndarray
    dvdy: np.ndarray


def velocity_gradient(u, v, dx: float, dy: float) -> Gradient:
    """du/dx, du/dy, dv/dx, dv/dy [1/s] of u, v (..., ny, nx) [m/s] on a grid of spacing
    dx, dy [m] (x along the last axis, y along the one before): central differences
    inside, one-sided ones on the grid's edge. A node where u or v is NaN (no bed) gets
    NaN in every component, and so does each of its four neighbours (their differences
    reach into it)."""
    dx = check_positive("velocity gradient: dx", dx, "m")
    dy = check_positive("velocity gradient: dy", dy, "m")
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    if u.shape != v.shape or u.ndim < 2 or min(u.shape[-2:]) < 3:
        raise IntrudemError(f"velocity gradient: u and v must have the same shape "
                            f"(..., ny, nx) with ny, nx >= 3, got {u.shape} and {v.shape}")
    dudy, dudx = np.gradient(u, dy, dx, axis=(-2, -1))
    dvdy, dvdx = np.gradient(v, dy, dx, axis=(-2, -1))
    # the node and its four neighbours: a central difference does not use its own node
    # (NaN there would not propagate), and each component uses two of the neighbours,
    # so that without this the measures would not share their nodes
    absent = ~(np.isfinite(u) & np.isfinite(v))
    reach = absent.copy()
    reach[..., 1:, :] |= absent[..., :-1, :]
    reach[..., :-1, :] |= absent[..., 1:, :]
    reach[..., :, 1:] |= absent[..., :, :-1]
    reach[..., :, :-1] |= absent[..., :, 1:]
    out = [np.where(reach, np.nan, g) for g in (dudx, dudy, dvdx, dvdy)]
    return Gradient(*out)


def _gradient(u, v, dx, dy, gradient: Gradient | None) -> Gradient:
    return velocity_gradient(u, v, dx, dy) if gradient is None else gradient


def vorticity(u, v, dx: float, dy: float, *, gradient: Gradient | None = None) -> np.ndarray:
    """omega_z = dv/dx - du/dy [1/s] (positive counter-clockwise) of u, v (..., ny, nx)
    [m/s] on spacings dx, dy [m]; NaN where the field is absent (velocity_gradient).
    gradient: one already computed, to reuse."""
    g = _gradient(u, v, dx, dy, gradient)
    return g.dvdx - g.dudy


def q_criterion(u, v, dx: float, dy: float, *, gradient: Gradient | None = None) -> np.ndarray:
    """Q = (|Omega|^2 - |S|^2) / 2 [1/s^2], S and Omega the symmetric and antisymmetric
    parts of grad V (Frobenius norms): positive where rotation beats strain (Q = Omega^2
    in solid-body rotation at rate Omega, -eps^2 in pure strain at rate eps, 0 in simple
    shear)."""
    g = _gradient(u, v, dx, dy, gradient)
    off = 0.5 * (g.dudy + g.dvdx)  # S_xy
    rot = 0.5 * (g.dudy - g.dvdx)  # Omega_xy
    rotation = 2 * rot ** 2
    strain = g.dudx ** 2 + g.dvdy ** 2 + 2 * off ** 2
    return 0.5 * (rotation - strain)


def swirling_strength(u, v, dx: float, dy: float, *,
                      gradient: Gradient | None = None) -> np.ndarray:
    """lambda_ci [1/s]: the imaginary part of the eigenvalues of grad V, 2 x 2
    (lambda = tr/2 +- sqrt(tr^2/4 - det)), sqrt(det - tr^2/4) where that is positive and
    0 where they are real (Zhou et al., J. Fluid Mech. 387, 1999). Omega in solid-body
    rotation at rate Omega; 0 in simple shear, pure strain and an irrotational vortex."""
    g = _gradient(u, v, dx, dy, gradient)
    half_trace = 0.5 * (g.dudx + g.dvdy)
    det = g.dudx * g.dvdy - g.dudy * g.dvdx
    disc = det - half_trace ** 2
    with np.errstate(invalid="ignore"):
        return np.where(disc > 0, np.sqrt(np.where(disc > 0, disc, 0.0)),
                        np.where(np.isnan(disc), np.nan, 0.0))


def grid_spacing(coord, name: str) -> float:
    """The spacing [m] of a uniform coordinate (n >= 3); IntrudemError otherwise."""
    c = np.asarray(coord, dtype=float)
    if c.ndim != 1 or len(c) < 3:
        raise IntrudemError(f"vortices: coordinate {name} needs at least 3 nodes")
    steps = np.diff(c)
    h = float(steps.mean())
    if not h > 0 or np.max(np.abs(steps - h)) > 1e-6 * h:
        raise IntrudemError(f"vortices: coordinate {name} must be uniform and increasing")
    return h


@dataclasses.dataclass
class VortexResult(Result):
    """The vortex at each tip (TIPS: left at x = -L/2, right at +L/2, y = 0), per frame:
    arrays (T, 2), column 0 the left tip and 1 the right. present: a vortex comes within
    search_radius of the tip; centroid_x, centroid_y [m]: its |omega|-weighted centroid
    in the intruder's frame; circulation [m^2/s]: Gamma = sum of omega dA over its region;
    sense: +1 counter-clockwise, -1 clockwise (the sign of Gamma), 0 none; area [m^2]
    (NaN and 0 without a vortex). fraction (2,): the share of frames with a vortex at each
    tip; count (T,): vortices anywhere in the frame; time (T,) [s]; tip_x, tip_y (2,) [m];
    threshold [1/s]: the lambda_ci threshold used. Hidden (not in to_dict): x (nx,),
    y (ny,) [m], vorticity (T, ny, nx) [1/s] and the detected regions (T, ny, nx) (0
    outside, k inside the k-th vortex of its frame), search_radius [m]."""

    time: np.ndarray
    present: np.ndarray
    centroid_x: np.ndarray
    centroid_y: np.ndarray
    circulation: np.ndarray
    sense: np.ndarray
    area: np.ndarray
    fraction: np.ndarray
    count: np.ndarray
    tip_x: np.ndarray
    tip_y: np.ndarray
    threshold: float
    tips: tuple = TIPS
    x: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0), repr=False)
    y: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0), repr=False)
    vorticity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0, 0)),
                                              repr=False)
    regions: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0, 0), int),
                                            repr=False)
    search_radius: float = math.nan

    UNITS = {"time": "s", "present": "1", "centroid_x": "m", "centroid_y": "m",
             "circulation": "m^2/s", "sense": "1", "area": "m^2", "fraction": "1",
             "count": "count", "tip_x": "m", "tip_y": "m", "threshold": "1/s"}
    HIDDEN = ("x", "y", "vorticity", "regions", "search_radius")

    @classmethod
    def concatenate(cls, parts: list["VortexResult"]) -> "VortexResult":
        """One result over the frames of several (batches of frames on the same grid):
        per-frame arrays joined, the fraction of frames with a vortex taken anew."""
        if not parts:
            raise IntrudemError("vortices: nothing to concatenate")
        per_frame = ("time", "present", "centroid_x", "centroid_y", "circulation", "sense",
                     "area", "count", "vorticity", "regions")
        joined = {n: np.concatenate([getattr(p, n) for p in parts]) for n in per_frame}
        present = joined["present"]
        fraction = present.mean(axis=0) if len(present) else np.full(len(TIPS), np.nan)
        return dataclasses.replace(parts[0], **joined, fraction=fraction)

    def summary(self, heights=None) -> dict:
        """summary.json's vortices group: per tip the share of frames with a vortex and
        the mean |circulation| [m^2/s] of those that have one, the threshold [1/s], the
        frame count and, given each frame's H (heights (T,) [m]), the share per height
        bin (bins.binned_mean)."""
        out = {"tips": list(self.tips), "fraction": self.fraction,
               "threshold": self.threshold, "frames": len(self.time),
               "mean_abs_circulation": [
                   float(np.nanmean(np.abs(self.circulation[:, t])))
                   if np.any(self.present[:, t]) else math.nan
                   for t in range(len(self.tips))]}
        if heights is not None and len(heights):
            out["by_height"] = {tip: binned_mean(heights, self.present[:, t].astype(float))
                                for t, tip in enumerate(self.tips)}
        return out

    def strongest_frame(self) -> int:
        """The frame with the largest |circulation| at a tip (0 when there is none)."""
        g = np.nan_to_num(np.abs(self.circulation))
        return int(np.unravel_index(np.argmax(g), g.shape)[0]) if g.size else 0

    def plot(self, ax=None, frame: int | None = None):
        """The vorticity map [1/s] of one frame (default: strongest_frame) with the
        detected vortices outlined, the tips and their search circles; returns the axes
        (a new Figure's when ax is None)."""
        return vortex_map_axes(ax, self, self.strongest_frame() if frame is None else frame)


class Vortices:
    """Vortices at the intruder's tips, on coarse-grained fields in its frame.

    length [m]: the intruder's length L (tips at x = -L/2, +L/2, y = 0); d_mean [m]: the
    mean diameter, the unit of the defaults; threshold: lambda_ci must exceed
    threshold x V / d_mean (default 0.2; V the intruder's speed: 0.08 1/s for 1.2 mm/s
    and 3 mm), so that the detector needs no tuning across pulling speeds and grain
    sizes; min_area [m^2]: regions smaller are dropped (default pi d_mean^2 / 4, one
    grain); search_radius [m]: a vortex belongs to a tip when one of its nodes lies
    within it (default 2 d_mean; when several do, the one with the largest
    |circulation|; one vortex may belong to both tips when it spans the intruder);
    phi_min: nodes where the coarse-grained solid fraction is below it are no bed
    (default 0.3, as MobilityZones: the air above the surface and the cavity under the
    intruder); speed [m/s]: V (default: the Dataset's attribute intruder_speed, else the
    mean |intruder velocity| of its coordinates)."""

    def __init__(self, length: float, d_mean: float, *, threshold: float = 0.2,
                 min_area: float | None = None, search_radius: float | None = None,
                 phi_min: float = 0.3, speed: float | None = None):
        self.length = check_positive("vortices: length", length, "m")
        self.d_mean = check_positive("vortices: d_mean", d_mean, "m")
        self.threshold = check_positive("vortices: threshold (in units of V / d_mean)",
                                        threshold)
        self.min_area = (0.25 * math.pi * self.d_mean ** 2 if min_area is None else
                         check_range("vortices: min_area", min_area, unit="m^2"))
        self.search_radius = (2.0 * self.d_mean if search_radius is None else
                              check_positive("vortices: search_radius", search_radius, "m"))
        self.phi_min = check_range("vortices: phi_min", phi_min, 0.0, 1.0)
        self.speed = None if speed is None else check_positive("vortices: speed", speed,
                                                               "m/s")

    @property
    def tips(self) -> np.ndarray:
        """(2, 2) [m]: (x, y) of the left and the right tip in the intruder's frame."""
        return np.array([[-0.5 * self.length, 0.0], [0.5 * self.length, 0.0]])

    def reference_speed(self, ds) -> float:
        """V [m/s]: `speed`, else ds.attrs['intruder_speed'], else the mean |intruder
        velocity| of the coordinates intruder_velocity_x/_y."""
        if self.speed is not None:
            return self.speed
        v = ds.attrs.get("intruder_speed")
        if v is not None and np.isfinite(v) and v > 0:
            return float(v)
        if "intruder_velocity_x" in ds.coords and "intruder_velocity_y" in ds.coords:
            v = float(np.nanmean(np.hypot(ds["intruder_velocity_x"].values,
                                          ds["intruder_velocity_y"].values)))
            if np.isfinite(v) and v > 0:
                return v
        raise IntrudemError("vortices: the intruder's speed is unknown (no intruder_speed "
                            "attribute nor intruder_velocity_x/_y): pass speed=V [m/s]")

    def _bed_velocity(self, ds):
        """(u, v, time, x, y) of a Dataset as `compute` takes it: u, v (T, ny, nx) [m/s],
        NaN where solid_fraction < phi_min (no bed), a single field given one time;
        time (T,) [s] (NaN when the Dataset has none); x (nx,), y (ny,) [m]."""
        frame = ds.attrs.get("frame")
        if frame != "intruder":
            raise IntrudemError(f"vortices: the fields must be in the intruder's frame "
                                f"(coarse-grain with frame='intruder'), got frame {frame!r}")
        missing = [k for k in ("velocity_x", "velocity_y") if k not in ds]
        if missing:
            raise IntrudemError(f"vortices: the Dataset has no {', '.join(missing)}")
        dims = ("time", "y", "x") if "time" in ds["velocity_x"].dims else ("y", "x")
        u = ds["velocity_x"].transpose(*dims).values.astype(float)
        v = ds["velocity_y"].transpose(*dims).values.astype(float)
        if "solid_fraction" in ds:
            empty = ~(ds["solid_fraction"].transpose(*dims).values >= self.phi_min)
            u, v = np.where(empty, np.nan, u), np.where(empty, np.nan, v)
        if len(dims) == 2:
            u, v = u[None], v[None]
        time = (ds["time"].values.astype(float) if "time" in ds.dims
                else np.array([float(ds["time"]) if "time" in ds.coords else math.nan]))
        return u, v, time, ds["x"].values.astype(float), ds["y"].values.astype(float)

    def compute(self, ds) -> VortexResult:
        """ds: an xarray.Dataset of coarse-grained fields in the intruder's frame
        (attrs['frame'] == 'intruder', as CoarseGraining(frame='intruder') and
        fields_from_run make it), dims (time, y, x) or (y, x), uniform coordinates x, y
        [m] from the intruder's centre, velocity_x, velocity_y [m/s] and (optional)
        solid_fraction. cg.py stores the velocities there already relative to the
        intruder (v_i minus its velocity); none of the measures depends on it anyway, as
        subtracting a uniform velocity leaves grad V unchanged. Nodes with solid_fraction
        < phi_min, or a NaN velocity, are no bed. Returns a VortexResult."""
        u, v, time, x, y = self._bed_velocity(ds)
        dx, dy = grid_spacing(x, "x"), grid_spacing(y, "y")
        g = velocity_gradient(u, v, dx, dy)
        omega = vorticity(u, v, dx, dy, gradient=g)
        lam = swirling_strength(u, v, dx, dy, gradient=g)
        threshold = self.threshold * self.reference_speed(ds) / self.d_mean
        X, Y = np.meshgrid(x, y)
        tips = self.tips
        near = [np.hypot(X - tx, Y - ty) <= self.search_radius for tx, ty in tips]
        n = len(time)
        out = _no_vortices(n)
        count = np.zeros(n, np.int64)
        regions = np.zeros(omega.shape, np.int32)
        for k in range(n):
            regions[k], count[k] = _vortex_regions(lam[k], threshold, self.min_area, dx * dy)
            if count[k]:
                _at_tips(out, k, regions[k], count[k], omega[k], (X, Y), near, dx * dy)
        return VortexResult(time=time, **out, fraction=out["present"].mean(axis=0),
                            count=count, tip_x=tips[:, 0].copy(), tip_y=tips[:, 1].copy(),
                            threshold=float(threshold), x=x, y=y, vorticity=omega,
                            regions=regions, search_radius=self.search_radius)


def _no_vortices(n: int) -> dict[str, np.ndarray]:
    """The per-tip arrays of VortexResult for n frames, (n, 2) each, with no vortex
    anywhere: present False, sense 0, centroids [m], circulation [m^2/s] and area [m^2]
    NaN."""
    shape = (n, len(TIPS))
    return {"present": np.zeros(shape, bool), "centroid_x": np.full(shape, np.nan),
            "centroid_y": np.full(shape, np.nan), "circulation": np.full(shape, np.nan),
            "sense": np.zeros(shape, np.int8), "area": np.full(shape, np.nan)}


def _vortex_regions(lam, threshold: float, min_area: float, cell: float):
    """(labels, m) of one frame: the connected regions (4-connected nodes) where
    lambda_ci, lam (ny, nx) [1/s], exceeds threshold [1/s], those of at least min_area
    [m^2] (cell: one node's area [m^2]) kept and numbered 1..m in labels (ny, nx) (0
    outside)."""
    from scipy import ndimage  # local: scipy.ndimage is slow to import

    labels, found = ndimage.label(np.nan_to_num(lam) > threshold)
    if not found:
        return labels, 0
    index = np.arange(1, found + 1)
    area = ndimage.sum_labels(np.ones_like(lam), labels, index) * cell
    keep = index[area >= min_area]
    # the kept regions renumbered 1..m in the frame
    lookup = np.zeros(found + 1, np.int32)
    lookup[keep] = np.arange(1, len(keep) + 1)
    return lookup[labels], len(keep)


def _at_tips(out, k: int, labels, m: int, omega, grid, near, cell: float) -> None:
    """Row k of out (`_no_vortices`): at each tip, of the m regions of labels (ny, nx)
    with a node in its search circle (near: a (ny, nx) mask per tip), the one of largest
    |circulation|: its |omega|-weighted centroid [m] (grid: X, Y (ny, nx) [m]),
    circulation [m^2/s] (omega (ny, nx) [1/s] times the cell area [m^2]), sense and
    area [m^2]."""
    from scipy import ndimage  # local: scipy.ndimage is slow to import

    X, Y = grid
    index = np.arange(1, m + 1)
    w = np.abs(omega)
    gamma = ndimage.sum_labels(omega, labels, index) * cell
    size = ndimage.sum_labels(np.ones_like(w), labels, index) * cell
    weight = ndimage.sum_labels(w, labels, index)
    cx = ndimage.sum_labels(w * X, labels, index) / weight
    cy = ndimage.sum_labels(w * Y, labels, index) / weight
    for t, mask in enumerate(near):
        hits = np.unique(labels[mask & (labels > 0)])
        if not len(hits):
            continue
        best = hits[np.argmax(np.abs(gamma[hits - 1]))] - 1
        out["present"][k, t] = True
        out["centroid_x"][k, t], out["centroid_y"][k, t] = cx[best], cy[best]
        out["circulation"][k, t] = gamma[best]
        out["sense"][k, t] = np.sign(gamma[best])
        out["area"][k, t] = size[best]
