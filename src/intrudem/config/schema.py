"""Typed, validated run configuration: TOML in and out, built-in presets (docs/model.md,
#the-experiment to #recording).

Every parameter of the model has a key; `load(path_or_preset)` validates a file (unknown
keys, wrong types, non-positive sizes, inconsistent geometry, unstable dt) and raises
IntrudemError with one line that names the problem. See docs/configuration.md.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal, Optional

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import IntrudemError
from ..engine.state import ContactLaw
from ..engine.team import usable_threads
from . import physics
from .checks import check
from ..engine import bodies

# dt / dt_c of the `stiff` preset: the largest fraction whose pull-off statistics stayed
# within the replicas' scatter of dt = 1e-7 s (benchmarks/timestep.py, docs/validation.md)
STIFF_DT_FRACTION = 0.1
# the largest bed and cell, far beyond any study: more disks, or a cell wider than this
# many disks (a lattice row of the filling holds that many sites), exhaust memory
MAX_PARTICLES = 10_000_000
# what a prepared bed depends on (Config.bed_sections): these sections, less these keys
BED_SECTIONS = ("seed", "cell", "particles", "material", "contact", "time", "preparation",
                "intruder", "bodies")
NOT_BED = ("time.threads",  # results do not depend on it
           "time.max_overlap")  # a pull-off setting
BODY_MOTION = ("motion", "omega", "velocity")  # of a [[bodies]] table: not the bed's


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, validate_assignment=True,
                              allow_inf_nan=False)


class Cell(_Section):
    """Glass cell: inner length along x and height [m]."""
    width: float = Field(0.100, gt=0, description="Lc, inner length along x [m]")
    height: float = Field(0.500, gt=0, description="Hc, height of the cell [m]")


class ParticlesConfig(_Section):
    count: int = Field(1600, gt=0, le=MAX_PARTICLES, description="number of disks")
    d_min: float = Field(0.002, gt=0, description="smallest diameter [m]")
    d_max: float = Field(0.004, gt=0, description="largest diameter [m]")
    density: float = Field(2500.0, gt=0, description="rho [kg/m^3], m = rho pi d^2/4 per m")
    distribution: Literal["uniform_diameter", "uniform_area"] = Field(
        "uniform_diameter", description="sizes uniform in diameter or in area")

    @model_validator(mode="after")
    def _sizes(self):
        if self.d_min > self.d_max:
            raise ValueError(f"d_min = {self.d_min} m is larger than d_max = {self.d_max} m")
        return self

    @property
    def d_mean(self) -> float:
        """Mean diameter [m] of the size distribution."""
        if self.distribution == "uniform_diameter":
            return 0.5 * (self.d_min + self.d_max)
        # uniform in area: E[sqrt(a)] over a uniform in [d_min^2, d_max^2]
        a0, a1 = self.d_min ** 2, self.d_max ** 2
        return (2.0 / 3.0) * (a1 ** 1.5 - a0 ** 1.5) / (a1 - a0) if a1 > a0 else self.d_min


class Material(_Section):
    young: float = Field(64e9, gt=0, description="E [Pa]; k_n = E d_mean unless contact.kn")
    restitution: float = Field(0.9, gt=0, le=1, description="normal restitution e [-]")
    damping: Literal["nominal", "exact"] = Field(
        "nominal", description="zeta from e by the paper's formula ('nominal': the clamped "
        "dashpot then rebounds slightly above e) or solved to rebound with exactly e")
    mu: float = Field(0.5, ge=0, description="Coulomb friction, all contacts [-]")


class Contact(_Section):
    kn: Optional[float] = Field(None, gt=0, description="k_n [N/m]; default E d_mean")
    kt_ratio: float = Field(0.5, ge=0, description="k_t / k_n [-]")
    rolling: bool = Field(True, description="rolling resistance on")
    kr_factor: float = Field(1e-4, ge=0, description="k_r = kr_factor d_mean^2 k_n")
    mu_roll_factor: float = Field(1e-2, ge=0, description="mu_r = mu_roll_factor mu d_mean")


class Time(_Section):
    dt: Optional[float] = Field(None, gt=0, description="time step [s]; default 1e-7")
    dt_fraction: Optional[float] = Field(None, gt=0, description="dt / dt_c")
    force_dt: bool = Field(False, description="accept dt > 0.2 dt_c")
    max_overlap: float = Field(0.05, gt=0, description="stop above this overlap / d [-]")
    threads: int = Field(1, ge=1, description="numba threads (results are identical)")

    @model_validator(mode="after")
    def _one(self):
        if self.dt is not None and self.dt_fraction is not None:
            raise ValueError("give only one of dt [s] and dt_fraction")
        return self


class Preparation(_Section):
    method: Literal["hopper", "rain"] = Field("hopper", description="filling procedure")
    outlet: float = Field(0.011, gt=0, description="Dp, hopper outlet aperture [m]")
    outlet_height: float = Field(0.447, gt=0, description="Hh, outlet above the bottom [m]")
    angle: float = Field(50.0, gt=0, lt=90, description="hopper walls from horizontal [deg]")
    top: float = Field(0.8, gt=0, description="top of the side walls above the hopper [m]")
    lattice_gap: float = Field(0.02, ge=0, description="extra lattice spacing / d_max [-]")
    rest_energy: float = Field(1e-7, gt=0, description="rest: KE per disk / (m g d) [-]")
    settle_time: float = Field(2.0, gt=0, description="longest settling in the hopper [s]")
    clog_time: float = Field(0.1, gt=0, description="no discharge this long = clog [s]")
    kick_speed: float = Field(0.2, gt=0, description="first kick of the arch disks [m/s]")
    kick_radius: float = Field(1.5, gt=0, description="arch region radius / Dp [-]")
    max_clogs: int = Field(500, ge=0, description="give up after this many clogs")
    max_time: float = Field(120.0, gt=0, description="longest discharge [s]")
    relax_time: float = Field(5.0, gt=0, description="longest final relaxation [s]")
    max_overlap: float = Field(0.3, gt=0, description="overlap limit while filling / d [-]")
    fill_kn: Optional[float] = Field(
        None, gt=0, description="fill with this k_n [N/m] (dt = dt_c/10 of it), then "
        "stiffen to contact.kn by factors of 2; default (or equal to contact.kn): fill at "
        "contact.kn")


class Shape(_Section):
    """A rigid body of sphero-lines (intrudem.bodies, docs/bodies.md)."""
    shape: Literal["plate", "disk", "polygon", "tee", "cross", "segments"] = Field(
        "plate", description="a rigid body of sphero-lines (intrudem.bodies, "
        "docs/bodies.md)")
    length: float = Field(0.010, gt=0, description="L, caps included [m] (plate, cross; "
                          "a tee's bar; a disk's diameter)")
    thickness: float = Field(0.002, gt=0, description="D [m], the sphero-lines' diameter")
    height: Optional[float] = Field(None, gt=0, description="tee: the stem's height, "
                                    "rounded end included [m]; default L")
    angle: float = Field(0.0, description="the body's angle at the start, counter-clockwise "
                         "[deg] (a plate's inclination)")
    vertices: Optional[list[list[float]]] = Field(
        None, description="polygon: `[[x, y], ...]` [m]; segments: "
        "`[[x1, y1, x2, y2], ...]` [m], in the body frame (its origin the reference point)")

    def body(self, name: str):
        """The bodies.Body of these keys, named `name`, its reference point at the body
        frame's origin."""
        if self.shape == "plate":
            return bodies.plate(self.length, self.thickness, self.angle, name)
        if self.shape == "disk":
            return bodies.disk(self.length, name)
        if self.shape in ("polygon", "segments"):
            v = self.vertices
            if not v:
                raise IntrudemError(f"{name}.shape = '{self.shape}' needs {name}.vertices")
            size = 2 if self.shape == "polygon" else 4
            if any(len(p) != size for p in v):
                raise IntrudemError(f"{name}.vertices: each entry is "
                                    + ("[x, y]" if size == 2 else "[x1, y1, x2, y2]")
                                    + " [m]")
            if self.shape == "polygon":
                body = bodies.polygon(v, 0.5 * self.thickness, name)
            else:
                body = bodies.Body([((a, b), (c, d)) for a, b, c, d in v],
                                   0.5 * self.thickness, name)
        elif self.shape == "tee":
            body = bodies.tee(self.length, self.height or self.length, self.thickness, name)
        else:
            body = bodies.cross(self.length, self.thickness, name)
        return body.turned(math.radians(self.angle)) if self.angle else body


class Intruder(Shape):
    @property
    def papers_plate(self) -> bool:
        """The paper's horizontal plate: built, placed and driven exactly as before
        shapes existed, so that its runs are the same bit for bit."""
        return self.shape == "plate" and self.angle == 0.0

    x: Optional[float] = Field(None, description="reference point x [m] (the paper's "
                               "plate: its centre); default Lc/2")
    start_height: Optional[float] = Field(None, gt=0, description="H0 [m]; default: the "
                                          "body's lowest point 0.5 mm above the floor")


class BodySpec(Shape):
    """A further body in the cell ([[bodies]]): in place during the filling, then still,
    turning in place or moving at constant velocity from the pull-off's start."""
    name: str = Field(..., pattern=r"^[A-Za-z][A-Za-z0-9_-]*$",
                      description="its name (letters, digits, _ and -): its lines are NAME or "
                      "NAME:0, NAME:1, ...; its records /bodies/NAME in the run file")
    x: float = Field(..., description="reference point x [m]")
    y: float = Field(..., description="reference point y [m]")
    motion: Literal["fixed", "rotate", "constant"] = Field(
        "fixed", description="from the pull-off's start: still, turning at omega in "
        "place, or moving at velocity (turning at omega too)")
    omega: float = Field(0.0, description="[rad/s], counter-clockwise")
    velocity: list[float] = Field([0.0, 0.0], min_length=2, max_length=2,
                                  description="(v_x, v_y) [m/s] for motion = 'constant'")


class PullOff(_Section):
    motion: Literal["constant", "cyclic", "rotate"] = Field(
        "constant", description="constant velocity, a vertical oscillation, or turning in "
        "place at `omega` (a blade)")
    omega: float = Field(0.0, description="angular velocity about the reference point "
                         "[rad/s], counter-clockwise, added to the motion")
    angle_program: Optional[list[list[float]]] = Field(
        None, description="or: the turn as [[time [s] from the start, angle [deg]], ...], "
        "linear between the points, held after the last (instead of omega)")
    drive: Literal["prescribed", "spring"] = Field(
        "prescribed", description="the motion imposed, or the intruder pulled through a "
        "spring whose far end moves at `velocity` (docs/bodies.md)")
    spring_stiffness: Optional[float] = Field(
        None, gt=0, description="spring: K [N/m per m of depth, N/m^2]")
    spring_damping: float = Field(0.0, ge=0, description="spring: dashpot [N s/m^2]")
    @property
    def turns(self) -> bool:
        """Does the intruder turn (omega or an angle program)?"""
        return self.omega != 0.0 or self.angle_program is not None

    intruder_mass: Optional[float] = Field(
        None, gt=0, description="spring: the intruder's mass [kg/m]; default its area "
        "times particles.density")
    velocity: float = Field(1.2e-3, description="V [m/s]; > 0 pull-off, < 0 penetration")
    amplitude: float = Field(0.005, gt=0, description="cyclic: amplitude [m]")
    period: float = Field(2.0, gt=0, description="cyclic: period [s]")
    stop_height: Optional[float] = Field(
        None, description="stop at this H [m]; default: intruder above the bed surface")
    duration: Optional[float] = Field(None, gt=0, description="stop after this time [s]")


class Recording(_Section):
    interval: float = Field(0.01, gt=0, description="time-series interval [s]")
    frame_every: Literal["height", "time"] = Field(
        "height", description="frame interval in intruder travel or in time")
    frame_interval: float = Field(1e-3, gt=0, description="[m] of H, or [s]")
    contacts: bool = Field(True, description="store the contact table with each frame")
    burst_every: Optional[float] = Field(
        None, gt=0, description="bursts of frames every this much intruder travel [m] "
        "from the start (none: no bursts)")
    burst_heights: Optional[list[float]] = Field(
        None, description="or: bursts starting at these intruder heights H [m]")
    burst_duration: float = Field(2.5, gt=0, description="length of a burst [s]")
    burst_interval: float = Field(0.05, gt=0, description="time between the frames of a "
                                  "burst [s] (the experiment's camera: 20 images/s)")


class Capillary(_Section):
    """Liquid bridges between the grains (docs/model.md#capillary-bridges,
    docs/cohesion.md): give the Bond number, or the liquid's surface tension (with the
    contact angle and the bridge volume). No key: a dry bed."""
    law: Literal["willett"] = Field("willett", description="the bridge's force against "
                                    "the gap: Willett et al. (2000), closed form")
    bond_number: Optional[float] = Field(
        None, ge=0, description="Bo: the bridge's pull at contact between two mean grains "
        "/ a mean grain's weight [-] (of the 2D model; x 1.5 for 3D beads); 0: dry")
    surface_tension: Optional[float] = Field(
        None, gt=0, description="gamma [N/m] (instead of bond_number; water: 0.072)")
    contact_angle: float = Field(0.0, ge=0, lt=90, description="theta [deg]")
    volume: Optional[float] = Field(
        None, gt=0, description="liquid of one bridge [m^3]; default 1e-3 of the mean "
        "bead's volume")
    wetting: Literal["settled", "filling"] = Field(
        "settled", description="settled: the dry bed wetted as it lies (bridges at every "
        "contact and gap below rupture), the same bed for every Bo; filling: bridges "
        "form from the first contact of the filling on")

    @model_validator(mode="after")
    def _one(self):
        if self.bond_number is not None and self.surface_tension is not None:
            raise ValueError("give bond_number or surface_tension, not both")
        # set away from their defaults, on a bed that stays dry: a forgotten Bo, surely
        unused = [k for k in ("contact_angle", "volume", "wetting")
                  if getattr(self, k) != type(self).model_fields[k].default]
        if self.bond_number is None and self.surface_tension is None and unused:
            raise ValueError(f"{', '.join(unused)} given for a dry bed: give bond_number "
                             "or surface_tension too (or leave them out)")
        return self


class Checkpoint(_Section):
    interval: float = Field(120.0, gt=0, description="wall-clock seconds between checkpoints")


class Config(_Section):
    """The whole study: one TOML file, one section per table below."""
    seed: int = Field(0, ge=0, description="random seed of the sizes and of the kicks")
    cell: Cell = Cell()
    particles: ParticlesConfig = ParticlesConfig()
    material: Material = Material()
    contact: Contact = Contact()
    time: Time = Time()
    preparation: Preparation = Preparation()
    intruder: Intruder = Intruder()
    bodies: list[BodySpec] = Field([], description="further bodies in the cell "
                                   "([[bodies]] tables, docs/bodies.md)")
    pulloff: PullOff = PullOff()
    recording: Recording = Recording()
    capillary: Capillary = Capillary()
    checkpoint: Checkpoint = Checkpoint()

    @model_validator(mode="after")
    def _consistent(self):
        # pydantic adds the source to a ValueError; our helpers raise IntrudemError, which
        # is not one, so it is handed over as one
        try:
            check(self)
        except IntrudemError as err:
            raise ValueError(str(err)) from None
        return self

    def stop_height(self, bed_top: float | None) -> float | None:
        """Where a constant-velocity run stops [m]: pulloff.stop_height, or by default a
        pull-off ends with the intruder's bottom d_max above `bed_top` (it has left the
        bed) and a penetration at H = D/2 + d_min (its lowest point d_min above the floor,
        for any shape). None for cyclic motion (or a pull-off when bed_top is not known
        yet)."""
        p = self.pulloff
        if p.motion != "constant":
            return None
        if p.stop_height is not None:
            return p.stop_height
        if p.velocity < 0:
            return self.intruder_below + self.particles.d_min
        if bed_top is None:
            return None
        return bed_top + self.particles.d_max + self.intruder_below

    @property
    def intruder_below(self) -> float:
        """[m] how far the intruder reaches below its reference point (D/2 for the
        paper's plate)."""
        i = self.intruder
        if i.papers_plate:
            return 0.5 * i.thickness
        return -self.intruder_body().extent()[2]

    # ------------------------------------------------------------ derived values
    @property
    def threads(self) -> int:
        """time.threads, at most the threads numba can use on this machine (results do
        not depend on it)."""
        return usable_threads(self.time.threads)

    @property
    def intruder_x(self) -> float:
        """Intruder centre x [m]."""
        return self.cell.width / 2 if self.intruder.x is None else self.intruder.x

    def intruder_body(self):
        """The intruder as a rigid body (bodies.Body named 'intruder'), its reference
        point at the body frame's origin."""
        return self.intruder.body("intruder")

    @property
    def intruder_start_height(self) -> float:
        """H0 [m]: the height of the intruder's axis (its reference point) where it rests
        before the filling; default: its lowest point 0.5 mm above the floor."""
        i = self.intruder
        if i.start_height is not None:
            return i.start_height
        if i.papers_plate:
            return i.thickness / 2 + 0.5e-3
        return 0.5e-3 - self.intruder_body().extent()[2]

    @property
    def law(self) -> ContactLaw:
        """The contact law (physics.contact_law)."""
        return physics.contact_law(self)

    @property
    def soft_filling(self) -> bool:
        """Whether the bed is filled softer and then stiffened (physics.soft_filling)."""
        return physics.soft_filling(self)

    @property
    def fill_law(self) -> ContactLaw:
        """The contact law of the filling (physics.fill_law)."""
        return physics.fill_law(self)

    @property
    def fill_time_step(self) -> float:
        """dt [s] of the filling (physics.fill_time_step)."""
        return physics.fill_time_step(self)

    @property
    def bridge_law(self):
        """The liquid bridges (engine.BridgeLaw), None for a dry bed
        (physics.bridge_law)."""
        return physics.bridge_law(self)

    @property
    def bond_number(self) -> float:
        """Bo [-] of the model: a bridge's pull at contact between two mean grains over
        a mean grain's weight (0: dry; physics.bond_number)."""
        return physics.bond_number(self)

    @property
    def dt_critical(self) -> float:
        """dt_c [s] (physics.dt_critical)."""
        return physics.dt_critical(self)

    @property
    def time_step(self) -> float:
        """dt [s] (physics.time_step)."""
        return physics.time_step(self)

    def bed_sections(self) -> dict[str, Any]:
        """The sections a prepared bed depends on: a run may reuse a bed only when these
        agree (the pull-off, recording and checkpoint sections may differ)."""
        d = _drop_none(self.model_dump(mode="json"))
        for key in NOT_BED:
            section, name = key.split(".")
            d[section].pop(name)
        for body in d["bodies"]:  # a body's motion begins with the pull-off
            for name in BODY_MOTION:
                body.pop(name, None)
        wet = self.capillary.wetting == "filling" and self.bridge_law is not None
        return {k: d[k] for k in BED_SECTIONS + (("capillary",) if wet else ())}

    def is_bed_key(self, key: str) -> bool:
        """Whether the dotted key (e.g. 'contact.kn') is one a prepared bed depends on
        (the bridges' keys only when the bed is filled wet)."""
        if key.split(".")[0] == "capillary":
            return key == "capillary.wetting" or self.capillary.wetting == "filling"
        return key not in NOT_BED and key.split(".")[0] in BED_SECTIONS

    def to_toml(self) -> str:
        """The full configuration as TOML (None values are left out: defaults apply)."""
        return tomli_w.dumps(_drop_none(self.model_dump(mode="json")))

    def replace(self, changes: dict[str, Any], source: str = "configuration") -> "Config":
        """A new, validated Config with the dotted keys of `changes` set, e.g.
        {"particles.count": 200, "pulloff.stop_height": 0.03}; IntrudemError naming an
        unknown key or a value out of range."""
        data = self.model_dump(mode="json")
        fields = flatten(data)
        for key, value in changes.items():
            if key not in fields:
                raise IntrudemError(f"{source}: unknown key '{key}' (give dotted keys of "
                                    "the configuration, e.g. \"pulloff.velocity\")")
            _set_dotted(data, key, value)
        return from_dict(data, source)

    def flat(self) -> dict[str, Any]:
        """The full configuration as {'section.key': value} (None values left out)."""
        return flatten(_drop_none(self.model_dump(mode="json")))

    def value(self, key: str) -> Any:
        """The value of a dotted key ('contact.kn') as a sweep would set it; a key left
        unset reads as the number it stands for (k_n: the law's, E d_mean; the Bond
        number: the bed's own, 0 when dry)."""
        flat = self.flat()
        if key in flat:
            return flat[key]
        if key in DERIVED:
            return DERIVED[key](self)
        raise IntrudemError(f"the configuration has no key {key!r}")


# the keys whose unset value stands for a number the model derives (Config.value)
DERIVED = {"contact.kn": lambda cfg: cfg.law.kn,
           "capillary.bond_number": lambda cfg: cfg.bond_number}


def flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """{'a': {'b': 1}} -> {'a.b': 1}; IntrudemError for a key given twice ('a.b' and
    [a] b), which would otherwise drop one of its values."""
    out = {}
    for k, v in table.items():
        inner = flatten(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v}
        for key in inner.keys() & out.keys():
            raise IntrudemError(f"'{key}' is given twice (as a dotted key and in its "
                                "section): keep one")
        out.update(inner)
    return out


def _set_dotted(table: dict, key: str, value) -> None:
    """table['a']['b'] = value for key 'a.b' (the sections must exist)."""
    *parents, last = key.split(".")
    for p in parents:
        table = table[p]
    table[last] = value


def reference_markdown() -> str:
    """Every key of the configuration as Markdown tables (docs/configuration.md)."""
    out = []
    top = [(n, f) for n, f in Config.model_fields.items()
           if not isinstance(f.default, (BaseModel, list))]
    sections = [(n, f) for n, f in Config.model_fields.items()
                if isinstance(f.default, BaseModel)]
    for title, fields in [("top level", top)] + [
            (f"[{n}]", list(type(f.default).model_fields.items())) for n, f in sections]:
        out += [f"### {title}", ""] + _key_table(fields)
    out += ["### [[bodies]]", "", "Further bodies, one table each; the shape keys as in "
            "[intruder].", ""] + _key_table(BodySpec.model_fields.items())
    return "\n".join(out)


def _key_table(fields) -> list[str]:
    """The Markdown rows of (name, pydantic field) pairs: key, default, meaning."""
    out = ["| key | default | meaning |", "|---|---|---|"]
    for name, f in fields:
        default = ("required" if f.is_required() else "none" if f.default is None
                   else repr(f.default))
        out.append(f"| `{name}` | {default} | {f.description or ''} |")
    return out + [""]


def _drop_none(d):
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    if isinstance(d, list):  # the tables of [[bodies]]
        return [_drop_none(v) for v in d]
    return d


# ---------------------------------------------------------------- presets
# the presets' bursts: 2.5 s of frames at the camera's 20 images/s every 10 mm of travel
# (about two loading/rupture cycles each; 15 bursts, 750 frames in a 0.15 m pull-off)
BURST_EVERY = 0.01  # [m]
# the soft filling of `fast`, `stiff` and the stiffness study [N/m]: the hydrostatic
# overlap at the bottom of a 0.15 m bed near 1e-3 d at dt = dt_c/10
# (docs/model.md#soft-filling-then-stiffening)
SOFT_FILL_KN = 3e6
FAST_KN = 1.2e7  # [N/m] `fast`'s pull-off, from the study (ConvergenceResult.fast_level)
PRESETS: dict[str, dict[str, Any]] = {
    # docs/model.md exactly: k_n = E d_mean = 1.92e8 N/m, dt = 1e-7 s, hopper filling
    "paper": {"time": {"dt": 1e-7}, "recording": {"burst_every": BURST_EVERY}},
    # same physics, softer contacts: k_n = 1.2e7 N/m, the softest level of the stiffness
    # study at which none of the drag force, the cone, the zones and the friction
    # mobilisation differs from the paper's k_n (docs/validation.md); the bed filled at
    # 3e6 N/m and stiffened, as the study's (and `stiff`'s); dt = dt_c/10
    "fast": {"contact": {"kn": FAST_KN}, "time": {"dt_fraction": 0.1, "threads": 2},
             "preparation": {"fill_kn": SOFT_FILL_KN},
             "recording": {"burst_every": BURST_EVERY}},
    # the paper's physics (k_n = E d_mean = 1.92e8 N/m, every other value of `paper`) at
    # the largest time step found faithful (docs/validation.md), the bed filled softly
    # and stiffened (docs/configuration.md)
    "stiff": {"time": {"dt_fraction": STIFF_DT_FRACTION, "threads": 2},
              "preparation": {"fill_kn": SOFT_FILL_KN},
              "recording": {"burst_every": BURST_EVERY}},
    # a blade (the paper's plate) turning about its centre at 1 rad/s, 40 mm deep in a
    # bed of 1000 disks, four turns: its torque against angle (docs/bodies.md); k_n =
    # 3e6 N/m (the soft filling's): at 1e6 N/m a disk jammed against the blade
    # overlapped it by 5 %
    "blade": {"particles": {"count": 1000}, "contact": {"kn": 3e6},
              "time": {"dt_fraction": 0.1, "threads": 1},
              "preparation": {"method": "rain", "relax_time": 2.0},
              "intruder": {"start_height": 0.04},
              "pulloff": {"motion": "rotate", "omega": 1.0, "duration": 8 * math.pi},
              "recording": {"interval": 0.01, "frame_every": "time",
                            "frame_interval": 0.25}},
    # the paper's plate pulled at the paper's speed through a spring of K = 2000 N/m^2
    # from the bottom of a bed of 1000 disks: stick-slip (docs/bodies.md); k_n = 3e6 N/m
    # (as the blade's) keeps the overlaps small under the breakout's load, about 90 N/m
    "stick-slip": {"particles": {"count": 1000}, "contact": {"kn": 3e6},
                   "time": {"dt_fraction": 0.1, "threads": 1},
                   "preparation": {"method": "rain", "relax_time": 2.0},
                   "pulloff": {"drive": "spring", "spring_stiffness": 2000.0},
                   "recording": {"interval": 0.01, "frame_every": "time",
                                 "frame_interval": 0.5}},
    # `fast`'s bed wetted as it lies, Bo = 1: each bridge can carry the weight of a
    # grain, the pendular state of a moist powder that still flows under its own
    # weight but holds a steeper slope (docs/cohesion.md)
    "cohesive": {"contact": {"kn": FAST_KN}, "time": {"dt_fraction": 0.1, "threads": 2},
                 "preparation": {"fill_kn": SOFT_FILL_KN},
                 "recording": {"burst_every": BURST_EVERY},
                 "capillary": {"bond_number": 1.0}},
    # demonstration: 400 disks rained around the intruder, pulled through a ~4 cm bed
    "quick": {"particles": {"count": 400}, "contact": {"kn": 1e6},
              "time": {"dt_fraction": 0.1},
              "preparation": {"method": "rain", "relax_time": 2.0},
              # samples every 0.025 s: the camera's 0.05 s is two of them
              "recording": {"interval": 0.025, "frame_interval": 2e-3,
                            "burst_every": BURST_EVERY}},
}


def preset(name: str) -> Config:
    """A built-in configuration by name: 'paper', 'stiff', 'fast', 'cohesive', 'quick',
    'blade' or 'stick-slip'."""
    if name not in PRESETS:
        raise IntrudemError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    return from_dict(PRESETS[name], source=f"preset {name}")


def from_dict(data: dict[str, Any], source: str = "configuration") -> Config:
    """Validate a nested dict (as read from TOML)."""
    try:
        return Config.model_validate(data)
    except ValidationError as err:
        raise IntrudemError(f"{source}: {first_error(err)}") from None


def first_error(err: ValidationError) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        return f"unknown key '{loc}'"
    if loc:
        got = e.get("input")
        shown = "" if isinstance(got, dict) or e["type"] == "missing" else f" (got {got!r})"
        return f"{loc}: {msg}{shown}"
    return msg


def load(source: str | Path) -> Config:
    """A preset name or a TOML file path -> validated Config."""
    text = str(source)
    if text in PRESETS:
        return preset(text)
    path = Path(source)
    if not path.is_file():
        raise IntrudemError(f"{source}: no such configuration file and not a preset "
                            f"({', '.join(sorted(PRESETS))})")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise IntrudemError(f"{path}: not valid TOML: {err}") from None
    return from_dict(data, source=str(path))


def from_toml(text: str, source: str = "configuration") -> Config:
    """Validate TOML text (e.g. the copy stored in a run file)."""
    try:
        return from_dict(tomllib.loads(text), source)
    except tomllib.TOMLDecodeError as err:
        raise IntrudemError(f"{source}: not valid TOML: {err}") from None
