"""What a system is made of: disks, sphero-lines, the contact law (docs/model.md), and
EngineState, everything a run needs to continue bit for bit."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import IntrudemError, check_positive
from ..kernels.layout import N_BODY, N_PARAMS, N_WALL


MAX_DT_FRACTION = 0.2  # the largest stable dt / dt_c of the velocity Verlet loop here


def critical_time_step(min_mass: float, kn: float) -> float:
    """dt_c = sqrt(m_min / k_n) [s] (m_min [kg/m], k_n [N/m])."""
    return math.sqrt(min_mass / kn)


def check_time_step(dt: float, dt_critical: float, force: bool = False,
                    how_to_force: str = "force it") -> None:
    """Refuse a time step dt [s] that is not > 0 or above MAX_DT_FRACTION dt_c (unless
    `force`): the one stability rule of the engine and of configurations."""
    check_positive("time step", dt, "s")
    limit = MAX_DT_FRACTION * dt_critical
    if dt > limit and not force:
        raise IntrudemError(
            f"unstable time step: dt = {dt:.3g} s is {dt / dt_critical:.3g} dt_c, above the "
            f"stable limit {MAX_DT_FRACTION} dt_c (dt_c = sqrt(m_min/k_n) = "
            f"{dt_critical:.3g} s); use dt <= {limit:.3g} s (a fraction near 0.1) or "
            f"{how_to_force}")


def damping_ratio(restitution: float) -> float:
    """zeta = 1/sqrt(1 + (pi/ln e)^2) [-] for a normal restitution coefficient e in (0, 1]."""
    if not 0.0 < restitution <= 1.0:
        raise IntrudemError(f"restitution coefficient must be in (0, 1], got {restitution}")
    if restitution == 1.0:
        return 0.0
    return 1.0 / math.sqrt(1.0 + (math.pi / math.log(restitution)) ** 2)


def clamped_restitution(zeta: float) -> float:
    """Effective normal restitution [-] of the linear dashpot with damping ratio zeta in
    [0, 1) when the force is clamped at zero (never attractive): the contact ends when the
    total force vanishes, before the overlap does (Schwager & Poeschel, Phys. Rev. E 75,
    051304, 2007)."""
    if zeta == 0.0:
        return 1.0
    s = math.sqrt(1.0 - zeta * zeta)
    phi = math.atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta)
    return math.exp(-zeta * (math.pi - phi) / s) * (math.cos(phi) + zeta / s * math.sin(phi))


# the clamped dashpot's restitution falls from 1 at zeta = 0 to this at zeta -> 1
_ZETA_MAX = 0.999


def exact_damping_ratio(restitution: float) -> float:
    """zeta [-] for which the clamped dashpot rebounds with exactly `restitution`."""
    from scipy.optimize import brentq

    damping_ratio(restitution)  # the same range check
    if restitution == 1.0:
        return 0.0
    lowest = clamped_restitution(_ZETA_MAX)
    if restitution <= lowest:
        raise IntrudemError(f"restitution {restitution} is below {lowest:.3f}, the least a "
                            "clamped linear dashpot gives (zeta < 1)")
    return float(brentq(lambda z: clamped_restitution(z) - restitution, 0.0, _ZETA_MAX,
                        xtol=1e-14))


@dataclass(frozen=True)
class ContactLaw:
    """Linear spring-dashpot with Coulomb friction and rolling resistance (docs/model.md,
    Contact law, Rolling resistance).

    kn [N/m] normal stiffness, kt [N/m] tangential stiffness, restitution [-] (sets the
    damping ratio), mu [-] Coulomb friction, kr [N m/rad] rolling stiffness, mu_roll [m]
    rolling-resistance length (|M_r| <= mu_roll * F_n). Forces are per metre of depth.
    exact_restitution: False takes zeta from e by the paper's formula (the clamp then
    makes the rebound slightly more elastic than e); True solves for the zeta whose
    clamped dashpot rebounds with exactly e.
    """

    kn: float
    kt: float
    restitution: float
    mu: float
    kr: float
    mu_roll: float
    exact_restitution: bool = False

    def __post_init__(self):
        for name in ("kn", "kt", "kr", "mu", "mu_roll"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise IntrudemError(f"contact law: {name} must be finite and >= 0, got {value}")
        check_positive("contact law: kn", self.kn, "N/m")
        self.zeta  # noqa: B018 (range checks of the restitution)

    def with_kn(self, kn: float) -> "ContactLaw":
        """The same law with normal stiffness kn [N/m]; k_t and k_r scale with it."""
        scale = kn / self.kn
        return dataclasses.replace(self, kn=kn, kt=self.kt * scale, kr=self.kr * scale)

    @property
    def zeta(self) -> float:
        """Damping ratio [-]; c_n = 2 zeta sqrt(m_eff k_n)."""
        if self.exact_restitution:
            return exact_damping_ratio(self.restitution)
        return damping_ratio(self.restitution)

    @property
    def effective_restitution(self) -> float:
        """The normal restitution [-] a binary impact actually gives with this law."""
        return clamped_restitution(self.zeta)

    @classmethod
    def from_material(cls, young: float = 64e9, d_mean: float = 3e-3, restitution: float = 0.9,
                      mu: float = 0.5, rolling: bool = True) -> "ContactLaw":
        """docs/model.md's choices: kn = E d, kt = kn/2, kr = d^2 kn 1e-4, mu_roll = mu d
        1e-2."""
        kn = young * d_mean
        return cls(kn=kn, kt=0.5 * kn, restitution=restitution, mu=mu,
                   kr=d_mean ** 2 * kn * 1e-4 if rolling else 0.0,
                   mu_roll=mu * d_mean * 1e-2 if rolling else 0.0)


def disk_mass(diameter: np.ndarray, density: float) -> np.ndarray:
    """Mass [kg/m] of disks of unit depth: rho pi d^2 / 4 (diameter [m], density
    [kg/m^3])."""
    return density * np.pi * diameter ** 2 / 4.0


def disk_inertia(mass: np.ndarray, diameter: np.ndarray) -> np.ndarray:
    """Moment of inertia [kg m] of disks of unit depth: m d^2 / 8."""
    return mass * diameter ** 2 / 8.0


@dataclass
class Particles:
    """Disks as structure-of-arrays. position, velocity (N, 2) [m], [m/s]; spin (N,) [rad/s];
    diameter (N,) [m]; density [kg/m^3] of a disk of unit depth, so mass = rho pi d^2/4 [kg/m]
    and inertia = mass d^2/8 [kg m]."""

    position: np.ndarray
    diameter: np.ndarray
    density: float = 2500.0
    velocity: np.ndarray | None = None
    spin: np.ndarray | None = None

    def __post_init__(self):
        self.position = np.array(self.position, dtype=np.float64, order="C")
        self.diameter = np.array(self.diameter, dtype=np.float64)
        n = self.diameter.shape[0]
        if self.position.shape != (n, 2):
            raise IntrudemError(f"particles: position must have shape ({n}, 2), "
                                f"got {self.position.shape}")
        if n == 0:
            raise IntrudemError("particles: at least one disk is needed")
        if not np.all(np.isfinite(self.position)):
            raise IntrudemError("particles: positions must be finite")
        if not (np.all(np.isfinite(self.diameter)) and np.all(self.diameter > 0)):
            raise IntrudemError("particles: diameters must be finite and > 0")
        check_positive("particles: density", self.density, "kg/m^3")
        self.velocity = (np.zeros((n, 2)) if self.velocity is None
                         else np.array(self.velocity, dtype=np.float64, order="C"))
        self.spin = np.zeros(n) if self.spin is None else np.array(self.spin, dtype=np.float64)
        if self.velocity.shape != (n, 2) or self.spin.shape != (n,):
            raise IntrudemError("particles: velocity must be (N, 2) and spin (N,)")

    def __len__(self) -> int:
        return self.diameter.shape[0]

    @property
    def mass(self) -> np.ndarray:
        """(N,) [kg/m]."""
        return disk_mass(self.diameter, self.density)

    @property
    def inertia(self) -> np.ndarray:
        """(N,) [kg m]: moment of inertia of a disk, m d^2/8."""
        return disk_inertia(self.mass, self.diameter)


def body_of(line: str) -> str:
    """The body a sphero-line belongs to: NAME for the lines NAME:0, NAME:1, ... (as
    bodies.Body.place names them); any other line is a body of its own."""
    head, _, tail = line.rpartition(":")
    return head if head and tail.isdigit() else line


@dataclass
class SpheroLine:
    """A segment p1-p2 [m] swept by a disk of diameter `thickness` [m] (a 2D capsule).

    Walls are fixed; a sphero-line given a trajectory in the Simulation is driven
    kinematically (infinite mass) and the force of the disks on it is recorded.
    """

    p1: tuple[float, float]
    p2: tuple[float, float]
    thickness: float = 0.0
    name: str = ""

    def __post_init__(self):
        self.p1 = (float(self.p1[0]), float(self.p1[1]))
        self.p2 = (float(self.p2[0]), float(self.p2[1]))
        if not all(math.isfinite(v) for v in self.p1 + self.p2):
            raise IntrudemError(f"sphero-line {self.name!r}: end points must be finite")
        if not (math.isfinite(self.thickness) and self.thickness >= 0.0):
            raise IntrudemError(f"sphero-line {self.name!r}: thickness must be >= 0")

    @property
    def centre(self) -> tuple[float, float]:
        return (0.5 * (self.p1[0] + self.p2[0]), 0.5 * (self.p1[1] + self.p2[1]))

    def row(self) -> np.ndarray:
        """Kernel row (N_WALL,): [cx, cy, ux, uy, half_length, R, vx, vy] (kernels/layout.py
        W_*) [m, m, -, -, m, m, m/s, m/s]."""
        dx = self.p2[0] - self.p1[0]
        dy = self.p2[1] - self.p1[1]
        length = math.hypot(dx, dy)
        ux, uy = (dx / length, dy / length) if length > 0 else (1.0, 0.0)
        cx, cy = self.centre
        return np.array([cx, cy, ux, uy, 0.5 * length, 0.5 * self.thickness, 0.0, 0.0])


def intruder(x_centre: float, height: float, length: float = 0.010,
             thickness: float = 0.002, name: str = "intruder") -> SpheroLine:
    """The horizontal intruder of docs/model.md (Intruder): total length `length` [m] caps
    included, axis at `height` [m] above the cell bottom."""
    half = 0.5 * (length - thickness)
    if half < 0:
        raise IntrudemError(f"intruder: length {length} m is shorter than its thickness "
                            f"{thickness} m")
    return SpheroLine((x_centre - half, height), (x_centre + half, height), thickness, name)


def cell_walls(width: float, height: float) -> list[SpheroLine]:
    """Left (x = 0), right (x = width) and bottom (y = 0) inner faces, zero thickness."""
    check_positive("cell: width", width, "m")
    check_positive("cell: height", height, "m")
    return [SpheroLine((0.0, 0.0), (0.0, height), 0.0, "left"),
            SpheroLine((width, 0.0), (width, height), 0.0, "right"),
            SpheroLine((0.0, 0.0), (width, 0.0), 0.0, "bottom")]


@dataclass
class Contacts:
    """Contact table at one instant, one row per touching pair.

    i (M,) disk index; j (M,) partner: disk index >= 0, or -1 - w for sphero-line w;
    point (M, 2) [m] contact point; normal (M, 2) unit normal from j to i; overlap (M,) [m]
    (<= 0); normal_force (M,) [N/m]; tangential_force (M,) [N/m] along t = normal rotated
    +90 deg, acting on i; rolling_moment (M,) [N] on i; mu_star (M,) = F_t/(mu F_n) [-].
    """

    i: np.ndarray
    j: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    overlap: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    rolling_moment: np.ndarray
    mu_star: np.ndarray
    wall_names: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return self.i.shape[0]

    @property
    def force(self) -> np.ndarray:
        """(M, 2) [N/m] contact force on i."""
        t = np.stack([-self.normal[:, 1], self.normal[:, 0]], axis=1)
        return self.normal_force[:, None] * self.normal + self.tangential_force[:, None] * t

    def relative_overlap(self, diameter: np.ndarray) -> np.ndarray:
        """(M,) [-] overlap depth over the smaller diameter of the pair (the disk's own
        against a sphero-line), >= 0; diameter (N,) [m] of the disks."""
        d = diameter[self.i]
        disk = self.j >= 0
        d[disk] = np.minimum(d[disk], diameter[self.j[disk]])
        return -self.overlap / d

    def with_body(self, name: str) -> np.ndarray:
        """Boolean mask of the contacts with body `name`: its line `name`, or its lines
        `name:0`, `name:1`, ..."""
        members = [-1 - k for k, n in enumerate(self.wall_names) if body_of(n) == name]
        if not members:
            raise IntrudemError(f"no body or sphero-line called {name!r}; known: "
                                f"{', '.join(self.wall_names)}")
        return np.isin(self.j, members)

    def with_wall(self, name: str) -> np.ndarray:
        """Boolean mask of the contacts with the sphero-line called `name`."""
        names = list(self.wall_names)
        if name not in names:
            raise IntrudemError(f"no sphero-line called {name!r}; known: "
                                f"{', '.join(names)}")
        return self.j == -1 - names.index(name)


# ------------------------------------------------------------------ the engine's state
STATE_FORMAT = "intrudem-engine-state"
STATE_VERSION = 5  # 1: the attribute dump of earlier versions (read, never written);
# 2: without the sphero-lines' turning (wall_spin, wall_swept: read as zeros); 3: without
# spring-driven bodies (body, wall_body: read as none); 4: without liquid bridges
# (pair_wet, wall_wet: read as none; params: the 11 rows of a dry bed)

# array fields of EngineState: name -> units (those a user may want to read; "1" for the
# lists, whose layout is in kernels/neighbours.py)
STATE_ARRAYS = {
    # disks
    "position": "m", "velocity": "m/s", "spin": "rad/s", "force": "N/m", "torque": "N",
    "diameter": "m",
    # sphero-lines: rows (centre x, centre y, unit axis x, y, half length, radius,
    # velocity x, y), their loads at the last step and summed over the steps of the mean
    "walls": "m, m, 1, 1, m, m, m/s, m/s", "wall_force": "N/m, N/m, N",
    "wall_force_sum": "N/m, N/m, N",
    # kernel parameters (kernels/layout.py P_*): dt, gravity, the law, skin, max overlap,
    # the bridges (gamma cos(theta) per depth, volume, contact angle, the lists' reach)
    "params": "s, m/s^2, m/s^2, N/m, N/m, 1, N m/rad, m, 1, m, 1, N/m^2, m^3, rad, m",
    # the disk pair list, its damping coefficients and contact histories
    "pos_build": "m", "pair_i": "1", "pair_j": "1", "pair_cn": "N s/m^2", "istart": "1",
    "jstart": "1", "jpairs": "1", "pair_ft": "N/m", "pair_mr": "N", "pair_fn": "N/m",
    # the disk-sphero-line list and its histories (N, W)
    "wall_build": "m", "wc_p": "1", "wc_w": "1", "wstart": "1", "wall_ft": "N/m",
    "wall_mr": "N", "wall_fn": "N/m",
    # [pairs, wall candidates, rebuild flag, rebuilds, capacity needed] (layout.C_*)
    "counters": "1",
    # sphero-lines turning about a pivot (omega, pivot x, y) and the angle each has
    # swept since the last build of the lists
    "wall_spin": "rad/s, m, m", "wall_swept": "rad",
    # spring-driven rigid bodies (B, N_BODY), columns in kernels/layout.py (B_*), and
    # the body of each sphero-line (W,): b + 1, 0 for none
    "body": "kg/m, N/m^2, N s/m^2, m, m, m/s, m/s, m, m, m/s, m/s, 1, 1, N/m, N/m, m, m, "
            "N/m, N/m",
    "wall_body": "1",
    # the liquid bridges (1: a bridge) of the disk pairs (pair list) and of the disks
    # with each sphero-line (N, W)
    "pair_wet": "1", "wall_wet": "1",
}
# arrays a state of an earlier format lacks: name -> (format that added it, its value
# there from the arrays it has)
ADDED = {"wall_spin": (3, lambda a: np.zeros((len(a["walls"]), 3))),
         "wall_swept": (3, lambda a: np.zeros(len(a["walls"]))),
         "body": (4, lambda a: np.zeros((0, N_BODY))),
         "wall_body": (4, lambda a: np.zeros(len(a["walls"]), np.int64)),
         "pair_wet": (5, lambda a: np.zeros(len(a["pair_i"]), np.uint8)),
         "wall_wet": (5, lambda a: np.zeros(a["wall_ft"].shape, np.uint8))}
STATE_SCALARS = {"step": "1", "t0": "s", "step0": "1", "dt": "s", "steps_in_mean": "1",
                 "skin": "m", "motion_chunk": "1", "density": "kg/m^3"}


@dataclass
class EngineState:
    """Everything that makes a Simulation continue bit for bit, and nothing else.

    Arrays (STATE_ARRAYS, with units): the disks (N, 2)/(N,), the sphero-line rows
    (W, N_WALL), loads and turning (W, 3) with the angle swept (W,), the spring-driven
    bodies (B, N_BODY) and each line's body (W,), the kernel parameters, both neighbour
    lists with their contact histories, the list counters (layouts: kernels/layout.py).
    Scalars: the step count, the clock (`time` = t0 + (step - step0) dt [s]), the steps
    summed in the mean loads, the skin [m], the motion chunk, the density [kg/m^3]. Plus
    the contact law and the sphero-lines' names.
    Quantities that follow from these (masses, radii, wall damping) and the kernels'
    scratch are not state. Written and read with a format version (`to_arrays`,
    `from_arrays`)."""

    position: np.ndarray
    velocity: np.ndarray
    spin: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    diameter: np.ndarray
    walls: np.ndarray
    wall_force: np.ndarray
    wall_force_sum: np.ndarray
    params: np.ndarray
    pos_build: np.ndarray
    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_cn: np.ndarray
    istart: np.ndarray
    jstart: np.ndarray
    jpairs: np.ndarray
    pair_ft: np.ndarray
    pair_mr: np.ndarray
    pair_fn: np.ndarray
    wall_build: np.ndarray
    wc_p: np.ndarray
    wc_w: np.ndarray
    wstart: np.ndarray
    wall_ft: np.ndarray
    wall_mr: np.ndarray
    wall_fn: np.ndarray
    counters: np.ndarray
    wall_spin: np.ndarray
    wall_swept: np.ndarray
    body: np.ndarray
    wall_body: np.ndarray
    pair_wet: np.ndarray
    wall_wet: np.ndarray
    law: ContactLaw
    wall_names: list[str]
    step: int = 0
    t0: float = 0.0
    step0: int = 0
    dt: float = 0.0
    steps_in_mean: int = 0
    skin: float = 0.0
    motion_chunk: int = 1000
    density: float = 2500.0

    @property
    def time(self) -> float:
        """Simulated time [s]: t0 + (step - step0) dt."""
        return self.t0 + (self.step - self.step0) * self.dt

    def copy(self) -> "EngineState":
        """A deep copy (the arrays copied)."""
        return dataclasses.replace(self, **{k: getattr(self, k).copy() for k in STATE_ARRAYS},
                                   wall_names=list(self.wall_names))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The state as named arrays for a file: STATE_ARRAYS, the scalars as 0-d arrays,
        `law` (kn, kt, e, mu, kr, mu_roll, exact), `wall_names` (bytes), and
        `format_version`."""
        out = {k: getattr(self, k) for k in STATE_ARRAYS}
        out.update({k: np.array(getattr(self, k)) for k in STATE_SCALARS})
        law = self.law
        out["law"] = np.array([law.kn, law.kt, law.restitution, law.mu, law.kr, law.mu_roll,
                               float(law.exact_restitution)])
        out["wall_names"] = np.array(self.wall_names, dtype=np.bytes_)
        out["format_version"] = np.array(STATE_VERSION)
        return out

    @classmethod
    def from_arrays(cls, arrays, where: str = "state") -> "EngineState":
        """Read `to_arrays()` back (any mapping of name -> array, e.g. an HDF5 group's
        contents). Version 1 (the attribute dump of earlier intrudem versions, no
        `format_version`) is read too; any other version, or a missing array, is an
        IntrudemError naming `where`."""
        version = int(arrays["format_version"][()]) if "format_version" in arrays else 1
        if not 1 <= version <= STATE_VERSION:
            raise IntrudemError(f"{where}: engine state format {version} is not one this "
                                f"intrudem reads (1 to {STATE_VERSION}); use the intrudem "
                                "version that wrote it")
        old = {"t0": "_t0", "step0": "_step0", "steps_in_mean": "_steps_in_mean"}
        try:
            values = {k: np.array(arrays[k][()]) for k in STATE_ARRAYS
                      if not (k in ADDED and version < ADDED[k][0])}
            for k, (since, value) in ADDED.items():
                if version < since:  # an older run: nothing turns, no bodies, dry
                    values[k] = value(values)
            if version < 5:  # a dry bed's parameters: no bridges
                values["params"] = np.concatenate(
                    [values["params"], np.zeros(N_PARAMS - len(values["params"]))])
            for k in STATE_SCALARS:
                name = old.get(k, k) if version == 1 else k
                values[k] = arrays[name][()].item()
            law = [float(v) for v in arrays["law"][()]]  # 6 entries before exact e
            values["law"] = ContactLaw(*law[:6], exact_restitution=len(law) > 6 and law[6] > 0)
            values["wall_names"] = [bytes(b).decode() for b in arrays["wall_names"][()]]
        except KeyError as err:
            raise IntrudemError(f"{where}: incomplete engine state ({err.args[0]!r} is "
                                "missing)") from None
        for k in ("step", "step0", "steps_in_mean", "motion_chunk"):
            values[k] = int(values[k])
        for k in ("t0", "dt", "skin", "density"):
            values[k] = float(values[k])
        n = values["diameter"].shape[0]
        if values["position"].shape != (n, 2) or values["walls"].shape[1:] != (N_WALL,):
            raise IntrudemError(f"{where}: engine state arrays of inconsistent shapes")
        return cls(**values)
