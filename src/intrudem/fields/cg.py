"""Coarse graining (docs/coarse-graining.md; docs/model.md#coarse-graining): continuum
fields from disk data, as xarray Datasets.

    cg = CoarseGraining(d_mean=3e-3, domain=(0.0, 0.1, 0.0, 0.16))
    ds = cg.compute(position, velocity, diameter, density=2500.0)

Fields on the grid (dims y, x, coordinates in metres): density rho = sum m_i G [kg/m^2]
(m_i = rho_s pi d_i^2 / 4, the mass of a disk of unit depth, docs/model.md#particles),
solid_fraction phi [-], momentum p [kg/(m s)], velocity V = p / rho [m/s] (NaN where rho
is zero), speed |V| [m/s], v_star = |V| / V_intruder, and with a contact table the
kinetic, contact and total stress tensors [N/m] (compression positive; Weinhart et al.
2016).
"""
from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..engine.bodies import rotation
from ..errors import IntrudemError, check_grid, check_positive
from ..kernels.cg import gaussian_norm, spread
from ..engine.state import Contacts

_UNITS = {"density": "kg/m^2", "solid_fraction": "1", "momentum_x": "kg/(m s)",
          "momentum_y": "kg/(m s)", "velocity_x": "m/s", "velocity_y": "m/s",
          "speed": "m/s", "v_star": "1"}
COMPONENTS = ("xx", "xy", "yx", "yy")
_UNITS.update({f"{part}_{c}": "N/m" for part in ("stress_kinetic", "stress_contact", "stress")
               for c in COMPONENTS})

# Gauss-Legendre points and weights on [0, 1] for the line integral of G along a branch
# vector: branches (< 2 d_max) are shorter than the kernel width, and 3 points reproduce
# the integral to better than 1e-4 of the peak (tested against adaptive quadrature)
GL_S = np.array([0.5 - 0.5 * math.sqrt(0.6), 0.5, 0.5 + 0.5 * math.sqrt(0.6)])
GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


def grid_axes(name: str, domain, spacing: float, hint: str) -> tuple[np.ndarray, np.ndarray]:
    """The nodes x, y [m] of a regular grid of `spacing` [m] from the corner (x0, y0) of
    `domain` = (x0, x1, y0, y1) [m] up to its far edges, checked for size first
    (errors.check_grid, with `name` and `hint` in its message)."""
    x0, x1, y0, y1 = domain
    check_grid(name, ((x1 - x0) / spacing + 1) * ((y1 - y0) / spacing + 1), hint)
    # 1e-9: an edge that is a whole number of steps away stays a node despite rounding
    return tuple(a0 + spacing * np.arange(int(math.floor((a1 - a0) / spacing + 1e-9)) + 1)
                 for a0, a1 in ((x0, x1), (y0, y1)))


class CoarseGraining:
    """Gaussian coarse graining on a rectilinear grid.

    d_mean [m]: mean diameter, the unit of the defaults; w [m]: kernel width (default
    1.5 d_mean); cutoff [m]: kernel support (default 4 w); dx [m]: grid spacing (default
    d_mean / 8); domain (x0, x1, y0, y1) [m]: the grid covers it node to node;
    frame: 'lab', 'intruder' (positions relative to the intruder's centre and
    velocities minus its velocity, given to `compute`), or 'body' (a turning intruder's
    frame: positions about its reference point and velocities relative to its rigid
    motion, v - v_ref - omega x r, both turned by -angle so that the body stands
    still; stresses turned with them)."""

    def __init__(self, d_mean: float, domain: tuple[float, float, float, float], *,
                 w: float | None = None, cutoff: float | None = None,
                 dx: float | None = None, frame: str = "lab"):
        check_positive("coarse graining: d_mean", d_mean, "m")
        self.w = 1.5 * d_mean if w is None else float(w)
        self.cutoff = 4.0 * self.w if cutoff is None else float(cutoff)
        self.dx = d_mean / 8.0 if dx is None else float(dx)
        for name in ("w", "cutoff", "dx"):
            check_positive(f"coarse graining: {name}", getattr(self, name), "m")
        x0, x1, y0, y1 = (float(v) for v in domain)
        if not (x1 > x0 and y1 > y0):
            raise IntrudemError(f"coarse graining: empty domain {domain}")
        if frame not in ("lab", "intruder", "body"):
            raise IntrudemError(f"coarse graining: frame must be 'lab', 'intruder' or "
                                f"'body', got {frame!r}")
        x, y = grid_axes("coarse graining: the grid", (x0, x1, y0, y1), self.dx,
                         "a larger dx or a smaller domain")
        if self.w > max(x1 - x0, y1 - y0):  # the kernel would spread every grain thinly
            raise IntrudemError(f"coarse graining: the kernel width w = {self.w:g} m is "
                                f"larger than the domain ({x1 - x0:g} x {y1 - y0:g} m)")
        self.frame = frame
        self.domain = (x0, x1, y0, y1)
        self.x, self.y = x, y

    @property
    def norm(self) -> float:
        """1 / V_w [1/m^2] of the truncated kernel."""
        return gaussian_norm(self.w, self.cutoff)

    def kernel(self, r: np.ndarray) -> np.ndarray:
        """G(r) [1/m^2]: exp(-r^2 / (2 w^2)) / V_w inside the cut-off, 0 outside."""
        r = np.asarray(r, dtype=float)
        return np.where(r < self.cutoff, self.norm * np.exp(-r ** 2 / (2 * self.w ** 2)), 0.0)

    def compute(self, position: np.ndarray, velocity: np.ndarray, diameter: np.ndarray,
                density: float, *, contacts: Contacts | None = None,
                intruder: tuple[float, float, float, float] | None = None,
                intruder_speed: float | None = None):
        """Fields of one frame as an xarray.Dataset (dims y, x).

        position, velocity: (N, 2) [m], [m/s]; diameter: (N,) [m]; density: of the grains
        [kg/m^3] (disk mass rho pi d^2 / 4 per metre of depth); contacts: the contact
        table (a `Contacts`, as Simulation.contacts() or a run's frame gives) for the
        stresses, which are left out without it; intruder: (x, y, vx, vy) [m, m/s] of its
        centre, needed for frame='intruder'; for frame='body' (x, y, vx, vy, angle,
        omega) [m, m/s, rad, rad/s] of its reference point; intruder_speed [m/s] for
        v_star (default |v| of the intruder, if given)."""
        pos, vel, d = _checked_disks(position, velocity, diameter)
        pos, vel, contacts, shift, intruder = self._to_frame(pos, vel, contacts, intruder)
        out = self._spread_disks(pos, vel, d, density, second=contacts is not None)
        ref = intruder_speed
        if ref is None and intruder is not None:
            ref = math.hypot(intruder[2], intruder[3])
        data = _flow_fields(out, ref)
        if contacts is not None:
            data.update(self._stresses(out, data, pos, contacts, shift))
        return self._dataset(data, ref)

    def _to_frame(self, pos, vel, contacts, intruder):
        """(pos, vel, contacts, shift, intruder) in the frame of `frame`: positions (N,
        2) [m] and velocities (N, 2) [m/s] relative to the intruder (shift (2,) [m], its
        centre, is subtracted from the contact points too) or, for 'body', turned with
        the body (contacts turned alike, intruder None: v_star relative to
        intruder_speed only)."""
        shift = np.zeros(2)
        if self.frame == "intruder":
            if intruder is None:
                raise IntrudemError("coarse graining in the intruder frame needs the "
                                    "intruder's (x, y, vx, vy)")
            shift = np.array(intruder[:2], dtype=float)
            pos = pos - shift
            vel = vel - np.array(intruder[2:4])
        elif self.frame == "body":
            if intruder is None or len(intruder) != 6:
                raise IntrudemError("coarse graining in the body frame needs the body's "
                                    "(x, y, vx, vy, angle, omega)")
            x0, y0, vx0, vy0, angle, omega = (float(v) for v in intruder)
            r = pos - (x0, y0)
            rel = vel - (vx0, vy0) - omega * np.column_stack([-r[:, 1], r[:, 0]])
            turn = rotation(-angle)
            pos, vel = r @ turn.T, rel @ turn.T
            if contacts is not None:  # the same turn for the branch vectors and forces
                contacts = _TurnedContacts(contacts, (x0, y0), turn)
            intruder = None  # v_star is relative to intruder_speed only
        return pos, vel, contacts, shift, intruder

    def _spread_disks(self, pos, vel, d, density: float, *, second: bool) -> np.ndarray:
        """(4, ny, nx), or (7, ny, nx) with the second moments: the sums over the disks
        (positions pos (N, 2) [m], velocities vel (N, 2) [m/s], diameters d (N,) [m],
        grains of `density` [kg/m^3]) of m G [kg/m^2], m vx G, m vy G [kg/(m s)], area G
        [1] and, if second, m vx vx G, m vx vy G, m vy vy G [N/m]."""
        area = 0.25 * math.pi * d ** 2
        m = density * area
        vx, vy = vel[:, 0], vel[:, 1]
        columns = [m, m * vx, m * vy, area]
        if second:  # the second moments, for the kinetic stress
            columns += [m * vx * vx, m * vx * vy, m * vy * vy]
        weights = np.column_stack(columns)
        out = np.zeros((len(columns), len(self.y), len(self.x)))
        spread(pos, weights, self.x[0], self.y[0], self.dx, self.w, self.cutoff, out)
        return out

    def _stresses(self, out, data, pos, contacts, shift) -> dict[str, np.ndarray]:
        """The kinetic, contact and total stress tensors (ny, nx) [N/m], by component:
        the kinetic one from the moments `out` (`_spread_disks` with second moments) and
        the velocity of `data`, sum m v'v' G = sum m v v G - p p / rho (v' = v - V(r)),
        the contact one from `_contact_stress`."""
        px, py = out[1], out[2]
        matter = out[0] > 0
        ux, uy = data["velocity_x"], data["velocity_y"]
        mvxx, mvxy, mvyy = out[4:]
        kin = {"xx": mvxx - np.where(matter, px * ux, 0.0),
               "xy": mvxy - np.where(matter, px * uy, 0.0),
               "yy": mvyy - np.where(matter, py * uy, 0.0)}
        kin["yx"] = kin["xy"].copy()  # symmetric, but its own array
        con = self._contact_stress(pos, contacts, shift, out.shape[1:])
        fields = {}
        for c in COMPONENTS:
            fields[f"stress_kinetic_{c}"] = kin[c]
            fields[f"stress_contact_{c}"] = con[c]
            fields[f"stress_{c}"] = kin[c] + con[c]
        return fields

    def _dataset(self, data: dict, ref):
        """The fields `data` (ny, nx) as an xarray.Dataset on the grid x, y [m], with
        the kernel, the reference speed ref [m/s] (None or 0: NaN) and the conventions
        as attributes."""
        import xarray as xr  # local: xarray (with pandas) is slow to import

        ds = xr.Dataset({k: (("y", "x"), v, {"units": _UNITS[k]}) for k, v in data.items()},
                        coords={"x": ("x", self.x, {"units": "m"}),
                                "y": ("y", self.y, {"units": "m"})})
        ds.attrs.update({"kernel": "gaussian", "w": self.w, "cutoff": self.cutoff,
                         "intruder_speed": float(ref) if ref else math.nan,
                         "dx": self.dx, "lengths_units": "m", "frame": self.frame,
                         "stress_sign": "compression positive",
                         "density_convention": "masses of disks of unit depth per m^2"})
        return ds

    def _contact_stress(self, pos, contacts, shift, shape) -> dict[str, np.ndarray]:
        """sum over contacts of f (x) b times the line integral of G along b [N/m]: f the
        force on disk i, b = r_i - r_j, or r_i - contact point for a sphero-line."""
        i = np.asarray(contacts.i, dtype=np.int64)
        j = np.asarray(contacts.j, dtype=np.int64)
        f = contacts.force.reshape(-1, 2)
        start = pos[i]
        partner = np.asarray(contacts.point, dtype=float).reshape(-1, 2) - shift
        disk = j >= 0
        partner[disk] = pos[j[disk]]
        b = start - partner
        # quadrature points r_i - s b along the branch, weights gl_w f_a b_b
        points = (start[:, None, :] - GL_S[None, :, None] * b[:, None, :]).reshape(-1, 2)
        fb = np.column_stack([f[:, 0] * b[:, 0], f[:, 0] * b[:, 1], f[:, 1] * b[:, 0],
                              f[:, 1] * b[:, 1]])
        weights = (GL_W[None, :, None] * fb[:, None, :]).reshape(-1, 4)
        out = np.zeros((4, *shape))
        spread(np.ascontiguousarray(points), np.ascontiguousarray(weights), self.x[0],
               self.y[0], self.dx, self.w, self.cutoff, out)
        return dict(zip(COMPONENTS, out))


def _checked_disks(position, velocity, diameter):
    """position, velocity (N, 2) [m], [m/s] as contiguous float arrays and diameter
    (N,) [m] as floats; IntrudemError for other shapes."""
    pos = np.ascontiguousarray(position, dtype=float)
    vel = np.ascontiguousarray(velocity, dtype=float)
    d = np.asarray(diameter, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 2 or vel.shape != pos.shape or d.shape != (len(pos),):
        raise IntrudemError("coarse graining: position and velocity must be (N, 2) and "
                            "diameter (N,)")
    return pos, vel, d


def _flow_fields(out, ref) -> dict[str, np.ndarray]:
    """density [kg/m^2], solid_fraction [1], momentum [kg/(m s)], velocity [m/s] (NaN
    where there is no matter), speed [m/s] and v_star [1] = speed / ref (ref [m/s]; NaN
    without one), each (ny, nx), from the first four moments of `out`
    (`CoarseGraining._spread_disks`)."""
    rho, px, py, phi = out[:4]
    matter = rho > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(matter, px / rho, np.nan)
        uy = np.where(matter, py / rho, np.nan)
    speed = np.hypot(ux, uy)
    v_star = speed / ref if ref else np.full(rho.shape, np.nan)
    return {"density": rho, "solid_fraction": phi, "momentum_x": px, "momentum_y": py,
            "velocity_x": ux, "velocity_y": uy, "speed": speed, "v_star": v_star}


class _TurnedContacts:
    """What _contact_stress reads of a contact table, in a turned frame: contact points
    about `origin` [m] and forces turned by the matrix `turn`."""

    def __init__(self, contacts, origin, turn):
        self.i, self.j = contacts.i, contacts.j
        point = np.asarray(contacts.point, dtype=float).reshape(-1, 2) - origin
        self.point = point @ turn.T
        self.force = np.asarray(contacts.force, dtype=float).reshape(-1, 2) @ turn.T


def default_domain(run, frame: str = "lab") -> tuple[float, float, float, float]:
    """The default domain (x0, x1, y0, y1) [m] of a run's fields: the cell up to the bed
    top and one d_max (frame 'lab'), or -Lc/2, Lc/2, -4L, 8L about the intruder (frame
    'intruder'; Lc the cell width, L the intruder length)."""
    cfg = run.config
    if frame == "intruder":
        length = cfg.intruder.length
        return (-cfg.cell.width / 2, cfg.cell.width / 2, -4 * length, 8 * length)
    if frame == "body":  # a square of three body sizes about the reference point
        x0, x1, y0, y1 = cfg.intruder_body().extent()
        reach = 1.5 * max(abs(x0), abs(x1), abs(y0), abs(y1)) + 2 * cfg.particles.d_max
        return (-reach, reach, -reach, reach)
    return (0.0, cfg.cell.width, 0.0,
            float(run.attrs.get("bed_top", cfg.cell.height)) + cfg.particles.d_max)


def fields_from_run(run, cg: CoarseGraining, frames=None, *, stresses: bool = True,
                    average: bool = False, progress=None, workers: int | None = None,
                    velocity: str = "instant"):
    """Coarse-grain frames of a run (all by default) into one Dataset with dims
    (time, y, x); average: the mean over the frames instead (one time, the mean time).
    velocity: 'instant', the disks' velocities at each frame, or 'pair', their
    displacements from frame k to k + 1 over the interval, at the middle positions and
    time (what PIV of that pair measures; `Run.pair`; no stresses, frames are the pairs'
    first). Frames are done in parallel on `workers` threads (default: all cores; the
    kernel releases the GIL). progress: a Bar (intrudem.progress), told after each frame."""
    import xarray as xr  # local: xarray (with pandas) is slow to import

    if velocity not in ("instant", "pair"):
        raise IntrudemError(f"coarse graining: velocity must be 'instant' or 'pair', got "
                            f"{velocity!r}")
    pairs = velocity == "pair"
    last = run.n_frames - 1 if pairs else run.n_frames
    frames = list(range(last) if frames is None else frames)
    if not frames:
        raise IntrudemError(f"{run.path}: no frames selected")
    read = run.pair if pairs else run.frame
    stresses = stresses and not pairs
    density = run.config.particles.density
    p = run.config.pulloff
    speed = abs(p.velocity) if p.motion == "constant" else None
    if cg.frame == "body":  # v_star relative to the body's farthest point's top speed
        omega = np.abs(run.timeseries["intruder_omega"].values)
        speed = float(np.nanmax(omega)) * run.config.intruder_body().reach() or speed

    def one(k):
        f = read(k)
        # the intruder's motion, so that fields in its frame can be taken back to the lab
        # (a turning body's pose: its reference point, velocity, angle and omega)
        if cg.frame == "body":
            intruder = run.intruder_pose(f)
            coords = {"intruder_angle": ("time", [intruder[4]], {"units": "rad"})}
            height = intruder[1]
        else:
            intruder, coords, height = run.intruder_motion(f), {}, f.intruder_height
        ds = cg.compute(f.position, f.velocity, run.diameter, density,
                        contacts=f.contacts if stresses else None,
                        intruder=intruder, intruder_speed=speed)
        return ds.expand_dims(time=[f.time]).assign_coords(
            **coords, intruder_height=("time", [height], {"units": "m"}),
            intruder_velocity_x=("time", [intruder[2]], {"units": "m/s"}),
            intruder_velocity_y=("time", [intruder[3]], {"units": "m/s"}))

    with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        out = []
        for n, ds in enumerate(pool.map(one, frames)):  # in order
            out.append(ds)
            if progress:
                progress.update(n + 1, len(frames), f"frame {n + 1}/{len(frames)}")
    ds = xr.concat(out, dim="time")
    ds.time.attrs["units"] = "s"
    if average:
        ds = _frame_mean(ds, len(frames))
    ds.attrs["source"] = str(run.path)
    ds.attrs["frames"] = np.asarray(frames, dtype=np.int64)
    ds.attrs["velocity"] = ("pair: displacement from frame k to k + 1 over the interval, "
                            "at the middle time" if pairs else "instant: at each frame")
    return ds


def _frame_mean(ds, n: int):
    """The mean of fields ds (time, y, x) over their n frames, as one time, the mean time
    [s], with the intruder's coordinates (height [m], velocity [m/s], angle [rad])
    averaged too."""
    means = {name: ("time", [float(ds[name].mean())], ds[name].attrs)
             for name in ("intruder_height", "intruder_velocity_x", "intruder_velocity_y",
                          "intruder_angle") if name in ds.coords}
    mean_time = float(ds.time.mean())
    ds = ds.mean("time", keep_attrs=True).expand_dims(time=[mean_time])
    ds = ds.assign_coords(means)
    ds.time.attrs["units"] = "s"
    ds.attrs["averaged_frames"] = n
    return ds
