"""The pull-off test (docs/model.md#pull-off): drive the intruder along a trajectory from
a prepared bed, record a time series and frames into the run file, checkpoint, resume.

The loop advances the Simulation one recording interval at a time (one `run` call, many
jitted steps), hands the interval to the recorders, and every `checkpoint.interval`
seconds of wall time flushes the buffered records together with the exact state into the
run file. Nothing here depends on when the flushes happen, so a resumed run is bit for bit
the run that was never stopped.
"""
from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np

from ..version import __version__
from ..config.schema import Config
from ..engine.simulation import Simulation, Trajectory
from ..errors import IntrudemError, SimulationError
from ..io.bed import Bed
from ..io.files import fault_point
from ..io.runfile import CONTACT_FIELDS, RunWriter, open_run, run_file
from ..engine.trajectories import AngleProgram, ConstantVelocity, Cyclic, Rotating, Superposed

INTRUDER = "intruder"


def trajectory(cfg: Config, start: tuple[float, float], t0: float) -> Trajectory:
    """The intruder's motion from `start` [m] at time t0 [s]: constant velocity (0, V) or a
    vertical oscillation of the configured amplitude and period about `start`."""
    p = cfg.pulloff
    if p.motion == "constant":
        return ConstantVelocity(tuple(start), (0.0, p.velocity), t0=t0)
    return _Shifted(Cyclic(tuple(start), p.amplitude, p.period), t0)


def drives(cfg: Config, driver: dict[str, Any]) -> tuple[dict, dict]:
    """(motions, bodies) for Simulation.from_state: the intruder's prescribed motion
    from the driver's start, as a line trajectory (the paper's plate, not turning) or
    as a body's pose motion (any other shape, or turning at pulloff.omega about its
    reference point from t0 on), and each further body's ([[bodies]]: still, turning
    in place or moving from t0 on). A spring-driven intruder has no motion: its spring
    is part of the engine state."""
    p, start, t0 = cfg.pulloff, tuple(driver["start"]), driver["t0"]
    others = {b.name: (b.body(b.name), Superposed(
        ConstantVelocity((b.x, b.y), tuple(b.velocity) if b.motion == "constant"
                         else (0.0, 0.0), t0=t0),
        (Rotating((0.0, 0.0), 0.0 if b.motion == "fixed" else b.omega, t0=t0),)))
        for b in cfg.bodies}  # a fixed one too: its pose is then its reference point
    if p.drive == "spring":
        return {}, others
    turn = Rotating((0.0, 0.0), p.omega, t0=t0)
    if p.angle_program is not None:  # its times from the pull-off's start
        turn = AngleProgram((0.0, 0.0), tuple(t0 + q[0] for q in p.angle_program),
                            tuple(math.radians(q[1]) for q in p.angle_program))
    if p.motion == "rotate":
        motion = Superposed(Rotating(start, 0.0), (turn,))
    else:
        motion = trajectory(cfg, start, t0)
        if cfg.intruder.papers_plate and not p.turns:
            return {INTRUDER: motion}, others
        if p.turns:
            motion = Superposed(motion, (turn,))
    return {}, {INTRUDER: (cfg.intruder_body(), motion), **others}


def intruder_mass(cfg: Config) -> float:
    """The spring-driven intruder's mass [kg/m]: pulloff.intruder_mass, or its area
    times particles.density: a polygon's solid area grown by the rounding, A + P r +
    pi r^2; any other body's capsules (2 r l + pi r^2 each; where two cross, counted
    twice)."""
    if cfg.pulloff.intruder_mass is not None:
        return cfg.pulloff.intruder_mass
    body = cfg.intruder_body()
    seg, r = body.array, body.radius
    lengths = np.hypot(*(seg[:, 1] - seg[:, 0]).T)
    if cfg.intruder.shape == "polygon":
        x, y = seg[:, 0, 0], seg[:, 0, 1]
        inside = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        area = inside + float(lengths.sum()) * r + math.pi * r * r
    else:
        area = float(np.sum(2 * r * lengths)) + len(seg) * math.pi * r * r
    return area * cfg.particles.density


@dataclass(frozen=True)
class _Shifted:
    """A trajectory that starts at time t0 instead of 0."""

    inner: Any
    t0: float

    def __call__(self, t: float) -> tuple[float, float]:
        return self.inner(t - self.t0)


class Recorder(Protocol):
    """An observer: at the end of recording interval `index` (0: the start, before any
    interval; final: the last one) it says whether it records, and returns a row of
    its group of the run file."""

    group: str

    def wants(self, index: int, final: bool) -> bool: ...

    def record(self, sim: Simulation) -> dict: ...


class TimeSeriesRecorder:
    """One row per interval: the intruder load averaged over it, H and the intruder's
    velocity, the energies, the largest overlap, the intruder's contacts."""

    group = "timeseries"

    def wants(self, index: int, final: bool) -> bool:
        return index > 0

    def record(self, sim: Simulation) -> dict:
        fx, fy, torque = sim.body_load(INTRUDER)
        c = sim.contacts()
        vx, vy, omega = sim.body_velocity(INTRUDER)
        x, y, angle = sim.body_pose(INTRUDER)
        spring = (float(sim.spring_force(INTRUDER)[1]), float(sim.anchor_position(INTRUDER)[1])
                  ) if sim.is_spring_driven(INTRUDER) else (math.nan, math.nan)
        return {"time": sim.time, "step": sim.step,
                "intruder_height": float(y), "intruder_angle": float(angle),
                "intruder_velocity_x": float(vx), "intruder_velocity_y": float(vy),
                "intruder_omega": float(omega),
                "spring_force": spring[0], "anchor_height": spring[1],
                "drag_force": -float(fy),
                "horizontal_force": float(fx), "torque": float(torque),
                "kinetic_energy": sim.kinetic_energy,
                "potential_energy": sim.potential_energy,
                "elastic_energy": sim.elastic_energy(c),
                "max_overlap": float(c.relative_overlap(sim.diameter).max(initial=0.0)),
                "intruder_contacts": int(np.count_nonzero(
                    c.with_body(INTRUDER) & (c.normal_force > 0.0)))}


class BodyRecorder:
    """One row per interval for each further body ([[bodies]]): its pose, and the
    disks' force and torque about its reference point averaged over the interval."""

    group = "bodies"

    def __init__(self, names: list[str]):
        self.names = list(names)

    def wants(self, index: int, final: bool) -> bool:
        return index > 0 and bool(self.names)

    def record(self, sim: Simulation) -> dict:
        out = {}
        for name in self.names:
            x, y, angle = sim.body_pose(name)
            fx, fy, torque = sim.body_load(name)
            out[name] = {"time": sim.time, "x": float(x), "y": float(y),
                         "angle": float(angle), "force_x": float(fx),
                         "force_y": float(fy), "torque": float(torque)}
        return out


class FrameRecorder:
    """Every `every`-th interval, and within bursts: the disks, the sphero-lines' rows
    (pose and velocity) and, optionally, the contact table.

    A burst k starts at interval bursts[k] and takes every `burst_step`-th interval for
    `burst_length` intervals (frames at the camera's rate, to resolve loading and
    rupture in time); each frame records the burst it belongs to (-1: none)."""

    group = "frames"

    def __init__(self, every: int, contacts: bool = True, bursts: list[int] = (),
                 burst_step: int = 1, burst_length: int = 0):
        self.every = every
        self.contacts = contacts
        self.bursts = sorted(bursts)
        self.burst_step, self.burst_length = max(int(burst_step), 1), int(burst_length)
        self._burst = -1  # of the interval `wants` was last asked about

    def burst_of(self, index: int) -> int:
        """The burst whose frames include interval `index`, or -1."""
        k = bisect.bisect_right(self.bursts, index) - 1
        if k >= 0:
            offset = index - self.bursts[k]
            if offset < self.burst_length and offset % self.burst_step == 0:
                return k
        return -1

    def wants(self, index: int, final: bool) -> bool:
        self._burst = self.burst_of(index)
        return index % self.every == 0 or final or self._burst >= 0

    def record(self, sim: Simulation) -> dict:
        table = {}
        if self.contacts:
            c = sim.contacts()
            table = {name: getattr(c, name) for name in CONTACT_FIELDS}
        return {"time": sim.time, "step": sim.step,
                "intruder_height": float(sim.body_pose(INTRUDER)[1]),
                "position": sim.position.copy(), "velocity": sim.velocity.copy(),
                "spin": sim.spin.copy(), "walls": sim.walls, "burst": self._burst,
                "contacts": table, "bridges": sim.bridges()}


def plan(cfg: Config, sim: Simulation, bed_top: float) -> dict[str, Any]:
    """The driver's fixed numbers for a run starting now from `sim` (JSON-able)."""
    dt = sim.dt
    rec = cfg.recording
    n_ts = max(int(round(rec.interval / dt)), 1)
    if rec.frame_every == "height":
        frame_time = rec.frame_interval / abs(cfg.pulloff.velocity)
    else:
        frame_time = rec.frame_interval
    every = max(int(round(frame_time / (n_ts * dt))), 1)
    if cfg.intruder.papers_plate:  # where its line is
        start = [float(v) for v in sim.wall_position(INTRUDER)]
    else:  # any other body: its reference point, where the filling held it
        start = [cfg.intruder_x, cfg.intruder_start_height]
    p = cfg.pulloff
    stop = cfg.stop_height(bed_top)
    if stop is not None and (stop - start[1]) * p.velocity <= 0:
        raise IntrudemError(f"pulloff.stop_height = {stop} m lies behind the intruder's "
                            f"start H = {start[1]:.4g} m for velocity {p.velocity} m/s")
    end = None if p.duration is None else sim.time + p.duration
    driver = {"start": start, "t0": sim.time, "step0": sim.step, "steps_per_record": n_ts,
              "frame_every": every, "stop_height": stop, "end_time": end, "records": 0,
              "done": False}
    driver.update(_burst_plan(cfg, driver, dt))
    return driver


def _burst_plan(cfg: Config, driver: dict[str, Any], dt: float) -> dict[str, Any]:
    """The intervals at which bursts start (the first sample at or past each burst's
    travel from the start), the intervals between their frames and their length in
    intervals; fixed at the start, so that a resumed run takes the same frames."""
    rec, v = cfg.recording, cfg.pulloff.velocity
    record_time = driver["steps_per_record"] * dt
    step = max(int(round(rec.burst_interval / record_time)), 1)
    length = int(round(rec.burst_duration / record_time))
    total = expected_records(driver, v, dt)
    h0 = driver["start"][1]
    if rec.burst_every is not None and total:
        travel = abs(v) * total * record_time
        distances = np.arange(0.0, travel, rec.burst_every)
    elif rec.burst_heights is not None:
        distances = (np.asarray(rec.burst_heights, dtype=float) - h0) * np.sign(v)
        if np.any(distances < 0):
            raise IntrudemError(f"recording.burst_heights {rec.burst_heights} include "
                                f"heights behind the intruder's start H = {h0:.4g} m")
    else:
        distances = np.zeros(0)
    starts = sorted({int(math.ceil(d / (abs(v) * record_time) - 1e-9)) for d in distances})
    return {"bursts": [k for k in starts if total is None or k < total],
            "burst_step": step, "burst_length": length}


def expected_records(driver: dict[str, Any], velocity: float, dt: float) -> int | None:
    """Total number of intervals the run will take, for progress and ETA."""
    n_ts = driver["steps_per_record"]
    times = []
    if driver["end_time"] is not None:
        times.append(driver["end_time"] - driver["t0"])
    if driver["stop_height"] is not None and velocity:
        times.append((driver["stop_height"] - driver["start"][1]) / velocity)
    return int(math.ceil(min(times) / (n_ts * dt))) if times else None


Progress = Callable[[Simulation, dict, dict], None]  # (sim, driver, last row)


class PullOff:
    """Runs (or resumes) a pull-off into RUN_DIR/run.h5.

    Use `start(...)` for a new run from a bed, `resume(run_dir)` to continue one."""

    def __init__(self, cfg: Config, sim: Simulation, writer: RunWriter,
                 driver: dict[str, Any]):
        self.cfg, self.sim, self.writer, self.driver = cfg, sim, writer, driver
        self.recorders: list[Recorder] = [
            TimeSeriesRecorder(),
            FrameRecorder(driver["frame_every"], cfg.recording.contacts,
                          driver.get("bursts", []), driver.get("burst_step", 1),
                          driver.get("burst_length", 0)),  # runs begun before bursts
            BodyRecorder([b.name for b in cfg.bodies])]
        sim.adapt_threads()  # the faster of cfg.threads and one: results do not change
        self.stop_requested = False
        self.last_row: dict = {}
        self.warnings: list[str] = []
        # wall time [s] of this process in the kernels, the recorders and the flushes
        self.timing = {"stepping": 0.0, "recording": 0.0, "writing": 0.0}

    @classmethod
    def start(cls, cfg: Config, bed: Bed, run_dir: Path) -> "PullOff":
        bed.check_compatible(cfg)
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        sim = Simulation.from_state(bed.state, threads=cfg.threads)
        sim.max_overlap = cfg.time.max_overlap
        if cfg.capillary.wetting == "settled" and cfg.bridge_law is not None:
            # the dry bed wetted as it lies; no settling after: the bridges press the
            # contacts by F(0) / k_n, 1e-5 of a diameter at Bo = 1 and k_n = 1.2e7 N/m
            sim.set_bridges(cfg.bridge_law, wet_gaps=True)
        driver = plan(cfg, sim, bed.bed_top)
        motions, bodies = drives(cfg, driver)
        for name, motion in motions.items():
            sim.drive(name, motion)
        for body, motion in bodies.values():
            sim.drive_body(body, motion)
        p = cfg.pulloff
        if p.drive == "spring":
            # the spring takes over from the holder of the filling: it starts with the
            # force that held the intruder still, its weight and the bed's load on it,
            # so that nothing moves until its far end does (the floor does not touch it)
            mass = intruder_mass(cfg)
            load = sim.body_load(INTRUDER, mean=False)
            sim.spring_drive(INTRUDER, mass, p.spring_stiffness, (0.0, p.velocity),
                             p.spring_damping, reference=driver["start"],
                             preload=(-mass * sim.gravity[0] - load[0],
                                      -mass * sim.gravity[1] - load[1]))
        header = {"bed_file": str(bed.path), "bed_method": bed.method, "bed_clogs": bed.clogs,
                  "bed_height": bed.bed_height, "bed_top": bed.bed_top,
                  "bed_height_units": "m", "bed_top_units": "m", "dt": sim.dt,
                  "dt_units": "s",
                  "kn": sim.law.kn, "kn_units": "N/m"}
        writer = RunWriter(run_file(run_dir), cfg, sim.diameter, sim.wall_names, sim.walls,
                           header)
        run = cls(cfg, sim, writer, driver)
        run._record()  # index 0: the frame of the initial state
        writer.flush(sim.state, driver, "running", run.timing)
        return run

    @classmethod
    def resume(cls, run_dir: Path, threads: int | None = None) -> "PullOff":
        """The run in `run_dir` from its checkpoint, on `threads` numba threads (default
        the run's time.threads; results do not depend on it)."""
        with open_run(run_dir) as r:
            state = r.checkpoint() if r.has_checkpoint else None
            attrs, status, path, cfg, driver = (dict(r.attrs), r.status, r.path, r.config,
                                                dict(r.driver))
        if state is None:
            raise IntrudemError(f"{path}: no checkpoint to resume from")
        if status == "complete":
            raise IntrudemError(f"{path}: the run is already complete")
        if status == "failed":
            raise IntrudemError(f"{path}: the run failed and cannot be resumed: "
                                f"{attrs.get('error', 'unknown error')}")
        motions, bodies = drives(cfg, driver)
        sim = Simulation.from_state(state, motions=motions, bodies=bodies,
                                    threads=cfg.threads if threads is None else threads)
        writer = RunWriter(path, cfg, sim.diameter, sim.wall_names, sim.walls, {})
        run = cls(cfg, sim, writer, driver)
        for k in run.timing:  # the time spent before the stop counts too
            run.timing[k] = float(attrs.get(f"wall_time_{k}", 0.0))
        if attrs.get("intrudem_version") != __version__:
            run.warnings.append(f"the run was started with intrudem "
                                f"{attrs.get('intrudem_version')}, this is {__version__}:"
                                " the resumed part may differ in the last bits")
        return run

    def _record(self, final: bool = False):
        """Hand the interval just ended (driver['records']) to the recorders."""
        index = self.driver["records"]
        for rec in self.recorders:
            if rec.wants(index, final):
                data = rec.record(self.sim)
                self.writer.add(rec.group, data)
                if rec.group == "timeseries":
                    self.last_row = data

    def finished(self) -> bool:
        d, sim = self.driver, self.sim
        if d["end_time"] is not None and sim.time >= d["end_time"] - 0.5 * sim.dt:
            return True
        h = float(sim.body_pose(INTRUDER)[1])
        stop = d["stop_height"]
        if stop is None:
            return False
        return h >= stop if self.cfg.pulloff.velocity > 0 else h <= stop

    def run(self, progress: Progress | None = None) -> str:
        """Advance to the end; returns 'complete', or 'interrupted' when `stop_requested`
        was set (by a signal handler) — the state is then checkpointed."""
        d, sim = self.driver, self.sim
        interval = self.cfg.checkpoint.interval
        last_flush = time.monotonic()
        clock = self.timing
        while not d["done"]:
            t0 = time.perf_counter()
            try:
                sim.run(d["steps_per_record"])
            except SimulationError as err:  # keep what was recorded; resume will refuse
                self.writer.flush(sim.state, d, "failed", clock, error=str(err))
                raise
            t1 = time.perf_counter()
            fault_point("step")
            d["records"] += 1
            d["done"] = self.finished()
            self._record(final=d["done"])
            t2 = time.perf_counter()
            clock["stepping"] += t1 - t0
            clock["recording"] += t2 - t1
            if progress:
                progress(sim, d, self.last_row)
            if d["done"] or self.stop_requested or time.monotonic() - last_flush >= interval:
                status = ("complete" if d["done"] else
                          "interrupted" if self.stop_requested else "running")
                self.writer.flush(sim.state, d, status, clock)
                clock["writing"] += time.perf_counter() - t2
                last_flush = time.monotonic()
                if self.stop_requested and not d["done"]:
                    return "interrupted"
        return "complete"
