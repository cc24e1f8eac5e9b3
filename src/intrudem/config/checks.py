"""The checks of a configuration across its sections (`Config` runs them after each
section is valid): the intruder and bodies inside the cell, the hopper, the trajectory,
the time step's stability, the recording's intervals. Each raises ValueError (or
IntrudemError) with one line that names the key and says how to fix it."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..engine.state import check_time_step
from ..errors import IntrudemError
from .geometry import lattice_sites

if TYPE_CHECKING:
    from .schema import Config

MAX_ACROSS = 1e6  # cell lengths in disk diameters (d_max)


def check(cfg: "Config") -> None:
    """The checks across sections of a configuration; ValueError (or IntrudemError)
    with one line."""
    cell, intr, prep = cfg.cell, cfg.intruder, cfg.preparation
    if intr.length >= cell.width:
        raise ValueError(f"intruder length {intr.length} m is not smaller than the cell "
                         f"width {cell.width} m")
    if intr.thickness > intr.length:
        raise ValueError(f"intruder thickness {intr.thickness} m exceeds its length "
                         f"{intr.length} m")
    x = cfg.intruder_x
    if not intr.papers_plate:  # any other body must fit too
        x0, x1, y0, _ = cfg.intruder_body().extent()
        if not (0.0 <= x + x0 and x + x1 <= cell.width
                and cfg.intruder_start_height + y0 >= 0.0):
            raise ValueError(f"the intruder ({intr.shape}) at x = {x} m, H0 = "
                             f"{cfg.intruder_start_height} m does not fit inside the "
                             f"cell [0, {cell.width}] m above the floor")
    names = {"left", "right", "bottom", "hopper_left", "hopper_right", "gate",
             "intruder"}
    for spec in cfg.bodies:
        if spec.name in names or ":" in spec.name:
            raise ValueError(f"bodies: the name {spec.name!r} is taken or has a ':'")
        names.add(spec.name)
        x0, x1, y0, y1 = spec.body(spec.name).extent()
        if not (0.0 <= spec.x + x0 and spec.x + x1 <= cell.width and spec.y + y0 >= 0.0):
            raise ValueError(f"body {spec.name!r} at ({spec.x}, {spec.y}) m does not "
                             f"fit inside the cell [0, {cell.width}] m above the floor")
    if not (0.5 * intr.length <= x <= cell.width - 0.5 * intr.length):
        raise ValueError(f"intruder at x = {x} m does not fit inside the cell "
                         f"[0, {cell.width}] m")
    if not 0.5 * intr.thickness <= cfg.intruder_start_height < cell.height:
        raise ValueError(f"intruder start height {cfg.intruder_start_height} m is "
                         f"outside the cell (needs >= D/2 and < {cell.height} m)")
    if cfg.particles.d_max >= cell.width / 2:
        raise ValueError("d_max must be well below the cell width")
    check_extent(cfg)
    if prep.method == "hopper":
        if prep.outlet >= cell.width:
            raise ValueError(f"hopper outlet {prep.outlet} m is not narrower than the "
                             f"cell {cell.width} m")
        if not cfg.intruder_start_height < prep.outlet_height < prep.top:
            raise ValueError("hopper outlet height must lie between the intruder and "
                             "preparation.top")
    if prep.method == "hopper" and prep.outlet <= cfg.particles.d_max:
        raise ValueError(f"hopper outlet {prep.outlet} m is not wider than d_max = "
                         f"{cfg.particles.d_max} m: it would never discharge")
    check_trajectory(cfg)
    if cfg.recording.frame_every == "height" and cfg.pulloff.motion != "constant":
        raise ValueError("frames by height need monotone motion; use frame_every = "
                         f"'time' with {cfg.pulloff.motion} motion")
    lattice_sites(cfg)  # the disks must fit below preparation.top
    if prep.fill_kn is not None and prep.fill_kn > cfg.law.kn:
        raise ValueError(f"preparation.fill_kn = {prep.fill_kn:g} N/m is stiffer than "
                         f"the contact law's k_n = {cfg.law.kn:g} N/m")
    check_time_step(cfg.time_step, cfg.dt_critical, cfg.time.force_dt,
                    "set time.force_dt = true")
    check_recording(cfg)


def check_extent(cfg: "Config") -> None:
    """Lengths of the cell within MAX_ACROSS disk diameters: beyond, a lattice row
    exhausts memory (numpy's 'Maximum allowed size exceeded' for cell.width = 1e300)."""
    d = cfg.particles.d_max
    for key, value in (("cell.width", cfg.cell.width), ("cell.height", cfg.cell.height),
                       ("preparation.top", cfg.preparation.top)):
        if value > MAX_ACROSS * d:
            raise ValueError(f"{key} = {value:g} m spans more than {MAX_ACROSS:g} disks "
                             f"of d_max = {d:g} m; give a length in metres of at most "
                             f"{MAX_ACROSS * d:g} m")


def check_recording(cfg: "Config") -> None:
    """A sample at least one time step long, a frame at least one sample apart: below,
    both would silently become one per step or one per sample."""
    rec, dt = cfg.recording, cfg.time_step
    if rec.interval < dt:
        raise ValueError(f"recording.interval = {rec.interval:g} s is shorter than the "
                         f"time step dt = {dt:.3g} s; use recording.interval >= "
                         f"{dt:.3g} s")
    if rec.frame_every == "height":
        frame_time = rec.frame_interval / abs(cfg.pulloff.velocity)
        what = (f"recording.frame_interval = {rec.frame_interval:g} m of travel at "
                f"{abs(cfg.pulloff.velocity):g} m/s ({frame_time:.3g} s)")
    else:
        frame_time = rec.frame_interval
        what = f"recording.frame_interval = {rec.frame_interval:g} s"
    if frame_time < rec.interval * (1 - 1e-9):
        raise ValueError(f"{what} is shorter than recording.interval = "
                         f"{rec.interval:g} s; frames are taken at samples: lengthen "
                         "recording.frame_interval or shorten recording.interval")
    check_bursts(cfg)


def check_bursts(cfg: "Config") -> None:
    """Bursts follow the intruder's travel, so they need a monotone motion; their
    frames are taken at samples, so they are at least one sample apart."""
    rec = cfg.recording
    if rec.burst_every is None and rec.burst_heights is None:
        return
    if rec.burst_every is not None and rec.burst_heights is not None:
        raise ValueError("give recording.burst_every or recording.burst_heights, "
                         "not both")
    if cfg.pulloff.motion != "constant":
        raise ValueError("bursts follow the intruder's travel and need monotone "
                         "motion; leave recording.burst_every and burst_heights unset "
                         f"with {cfg.pulloff.motion} motion")
    if rec.burst_interval < rec.interval * (1 - 1e-9):
        raise ValueError(f"recording.burst_interval = {rec.burst_interval:g} s is "
                         f"shorter than recording.interval = {rec.interval:g} s; "
                         "burst frames are taken at samples")
    sample_travel = abs(cfg.pulloff.velocity) * rec.interval
    if rec.burst_every is not None and not rec.burst_every >= sample_travel:
        # closer bursts would start at the same sample
        raise ValueError(f"recording.burst_every = {rec.burst_every:g} m is shorter than "
                         f"the travel between two samples, {sample_travel:g} m")
    if rec.burst_heights is not None:
        h0, sign = cfg.intruder_start_height, math.copysign(1.0, cfg.pulloff.velocity)
        behind = [h for h in rec.burst_heights if not (h - h0) * sign >= 0]
        if behind:
            raise ValueError(f"recording.burst_heights {behind} lie behind the intruder's "
                             f"start H = {h0:.4g} m")
    if rec.burst_duration < rec.burst_interval:
        raise ValueError(f"recording.burst_duration = {rec.burst_duration:g} s is "
                         f"shorter than recording.burst_interval = "
                         f"{rec.burst_interval:g} s")


def check_trajectory(cfg: "Config") -> None:
    """The intruder must stay inside the cell: above the floor (H >= its depth below
    its reference point, D/2 for the paper's plate) and below the top of the side
    walls; a turning one's reach, all round, too."""
    p, h0 = cfg.pulloff, cfg.intruder_start_height
    low, high = cfg.intruder_below, max(cfg.preparation.top, cfg.cell.height)
    if p.drive == "spring":
        if p.spring_stiffness is None:
            raise ValueError("pulloff.spring_stiffness is required with drive = "
                             "'spring'")
        if p.motion != "constant" or p.omega != 0.0:
            raise ValueError("a spring-driven intruder needs motion = 'constant' and "
                             "omega = 0 (the spring's far end moves at velocity)")
    program = p.angle_program
    if program is not None:
        if (len(program) < 2 or any(len(q) != 2 for q in program)
                or any(b[0] <= a[0] for a, b in zip(program, program[1:]))
                or program[0][0] != 0.0):
            raise ValueError("pulloff.angle_program: at least two [time, angle] "
                             "points, the first at time 0, times increasing")
        if p.omega != 0.0 or p.drive == "spring":
            raise ValueError("pulloff.angle_program replaces omega (leave it 0) and "
                             "needs a prescribed drive")
    if p.motion == "rotate" and (p.duration is None or not p.turns):
        raise ValueError("motion = 'rotate' needs pulloff.omega != 0 (or an "
                         "angle_program) and pulloff.duration")
    if p.motion == "rotate" or p.turns:
        reach, x = cfg.intruder_body().reach(), cfg.intruder_x
        if h0 - reach < 0.0 or x - reach < 0.0 or x + reach > cfg.cell.width:
            raise ValueError(f"the turning intruder reaches {reach:.4g} m from its "
                             f"reference point at ({x:.4g}, {h0:.4g}) m: it would leave "
                             "the cell; raise intruder.start_height or move intruder.x")
    if p.motion == "rotate":
        return
    if p.motion == "cyclic":
        if p.duration is None:
            raise ValueError("pulloff.duration is required for cyclic motion")
        if h0 - p.amplitude < low or h0 + p.amplitude > high:
            raise ValueError(f"cyclic motion of amplitude {p.amplitude} m about H0 = "
                             f"{h0:.4g} m leaves the cell (H must stay in [{low:.4g}, "
                             f"{high:.4g}] m); lower the amplitude or raise "
                             "intruder.start_height")
        return
    if p.velocity == 0:
        raise ValueError("pulloff.velocity must be non-zero")
    stop = cfg.stop_height(bed_top=None)
    if stop is not None:
        if not low <= stop <= high:
            raise ValueError(f"pulloff.stop_height = {stop} m is outside [{low:.4g}, "
                             f"{high:.4g}] m")
        if (stop - h0) * p.velocity <= 0:
            raise ValueError(f"pulloff.stop_height = {stop:.4g} m lies behind the "
                             f"intruder's start H0 = {h0:.4g} m for velocity "
                             f"{p.velocity} m/s")


def check_new_run(cfg: "Config") -> None:
    """What a run about to start must also satisfy, beyond what every stored
    configuration does (runs and sweeps written before these rules still read and
    resume): burst frames a whole number of samples apart, so that they keep the
    camera's rate (an interval between two numbers of samples was rounded to the
    nearest). IntrudemError naming the keys."""
    rec = cfg.recording
    if rec.burst_every is None and rec.burst_heights is None:
        return
    ratio = rec.burst_interval / rec.interval
    if abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise IntrudemError(f"recording.burst_interval = {rec.burst_interval:g} s is not a "
                            f"multiple of recording.interval = {rec.interval:g} s; burst "
                            "frames are taken at samples")
