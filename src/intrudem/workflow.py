"""The run-folder life cycle: prepare a bed, create a run folder, start, stop and resume
its pull-off, and say what a run holds. The `intrudem` commands, the benchmarks and the
tests all go through these functions.

A run folder holds config.toml (the full configuration), bed.h5 (prepared there or copied
in, so that the folder is self-contained), run.h5 (time series, frames, checkpoint) and
.lock (held by the one process working on the run).

    out = create_run(config.load("quick"), Path("runs/quick"))
    status = start_run(out)            # 'complete', or 'interrupted' (Ctrl-C, SIGTERM)
    if status == "interrupted":
        resume_run(out)
    run_summary(out)["peak_drag [N/m]"]

Progress: each function takes `progress`, a callable that opens a `progress.Bar` from a
title (`progress.Reporter` is one); without it nothing is shown and warnings go to
`warnings.warn`.
"""
from __future__ import annotations

import contextlib
import math
import signal
import threading
from pathlib import Path
from typing import Any

from .analysis.intruders import SYMMETRY, StickSlip, TorqueCurve
from .config.checks import check_new_run
from .config.schema import Config, load
from .errors import IntrudemError, Interrupted
from .io.files import is_run_folder
from .plots.drag import drag_force_axes
from .progress import Bar, Progress, Silent
from .units import MM, MN_M
from .engine.simulation import Simulation
from .io.bed import Bed, save_bed
from .io.files import RunLock, check_writable, copy_atomic
from .io.runfile import open_run
from .scenarios.fill import prepare
from .scenarios.pulloff import PullOff, expected_records


def _open(progress: Progress | None, title: str) -> Bar:
    return (progress or Silent)(title)


# ---------------------------------------------------------------- run folders
def free_folder(base: Path) -> Path:
    """base, or base-2, base-3 ...: the first that does not exist."""
    base = Path(base)
    k, path = 1, base
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}-{k}")
    return path


def prepare_bed(cfg: Config, out: Path, progress: Progress | None = None):
    """Prepare the bed of `cfg` (hopper or rain filling) into the new bed file `out`
    (.h5; never overwritten); returns the FillReport. Ctrl-C: Interrupted, no file."""
    out = Path(out)
    if out.is_dir():
        raise IntrudemError(f"{out} is a folder; give a file name such as {out / 'bed.h5'}")
    if out.exists():
        raise IntrudemError(f"{out} exists; choose another name (a bed is never "
                            "overwritten)")
    check_writable(out)  # before minutes of filling
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = _open(progress, f"preparing a bed of {cfg.particles.count} disks "
                          f"({cfg.preparation.method} filling)")
    try:
        sim, report = prepare(cfg, lambda phase, sim, left: bar.update(
            0, None, f"{phase}: t = {sim.time:.3f} s"
            + (f", {left} disks in the hopper" if left >= 0 else "")
            + f"  {sim.thread_note}", step=sim.step))
    except KeyboardInterrupt:
        bar.close()
        raise Interrupted("interrupted during the preparation; no bed was written") from None
    save_bed(out, sim, cfg, report)
    if not report.at_rest:
        bar.warn(f"the bed did not reach rest within preparation.relax_time = "
                 f"{cfg.preparation.relax_time} s (velocities were set to zero); consider "
                 "a longer relax_time")
    bar.close(f"bed written to {out}: {report.clogs} clogs cleared, surface at "
              f"{report.bed_height * MM:.1f} mm (top {report.bed_top * MM:.1f} mm), "
              f"{report.simulated_time:.2f} s simulated in {report.wall_time:.0f} s")
    return report


def create_run(cfg: Config, out: Path, bed: Path | None = None) -> Path:
    """Create the run folder `out` with config.toml and, when `bed` is given, a copy of
    that bed (refused unless it was prepared with this configuration's bed sections).
    Refuses a folder that already holds a run. Returns `out`."""
    out = Path(out)
    _check_new(cfg, out, bed)
    with RunLock(out):
        _fill_folder(cfg, out, bed)
    return out


def start_run(run_dir: Path, progress: Progress | None = None) -> str:
    """Prepare RUN_DIR/bed.h5 when it is missing, start the pull-off from it and drive it
    to its end; returns 'complete', or 'interrupted' when Ctrl-C or SIGTERM stopped it
    (a checkpoint was written: continue with `resume_run`)."""
    run_dir = Path(run_dir)
    if (run_dir / "run.h5").exists():
        raise IntrudemError(f"{run_dir}: the pull-off has started already; continue it "
                            f"with 'intrudem resume {run_dir}'")
    if not (run_dir / "config.toml").is_file():
        raise IntrudemError(f"{run_dir}: not a run folder (no config.toml); create it "
                            "with create_run")
    with RunLock(run_dir):
        return _start(load(run_dir / "config.toml"), run_dir, progress)


def new_run(cfg: Config, out: Path, bed: Path | None = None,
            progress: Progress | None = None) -> str:
    """`create_run` then `start_run` under one lock (no other process can step in
    between); returns the status of `start_run`."""
    out = Path(out)
    _check_new(cfg, out, bed)
    with RunLock(out):
        _fill_folder(cfg, out, bed)
        return _start(cfg, out, progress)


def resume_run(run_dir: Path, progress: Progress | None = None,
               threads: int | None = None) -> str:
    """Continue a run stopped in any way (Ctrl-C, SIGKILL, a lost machine): from its
    checkpoint, or, stopped before the pull-off began, by doing what is missing. Returns
    the status as `start_run` does. `threads`: numba threads from here on (default the
    run's time.threads), e.g. two once a core has become free; results do not depend
    on it."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise IntrudemError(f"{run_dir}: no such run folder")
    if not is_run_folder(run_dir):
        raise IntrudemError(f"{run_dir}: not a run folder (no run.h5 or config.toml)")
    if threads is not None:  # refused before anything runs, whatever the folder holds
        threads = Simulation.checked_threads(threads)
    with RunLock(run_dir):
        if not (run_dir / "run.h5").exists():
            cfg = load(run_dir / "config.toml")
            if threads is not None:
                cfg = cfg.model_copy(update={"time": cfg.time.model_copy(
                    update={"threads": threads})})
            return _start(cfg, run_dir, progress)
        run = PullOff.resume(run_dir, threads)
        return _drive(run, run_dir, progress, run.warnings)


def _check_new(cfg: Config, out: Path, bed: Path | None):
    """Refuse `out` when it is a file or holds a run, a bed (given, or already in `out`)
    that is unreadable or was prepared otherwise, a given bed beside another in `out`,
    and what a new run may not have (config.checks.check_new_run); then create the
    folder."""
    check_new_run(cfg)
    if out.exists() and not out.is_dir():
        raise IntrudemError(f"{out} exists and is not a folder")
    if is_run_folder(out):
        raise IntrudemError(f"{out} already holds a run; continue it with 'intrudem resume "
                            f"{out}' or choose another --out")
    # checked before anything is written: a refused run leaves the folder as it was
    there = out / "bed.h5"  # a bed already in the folder is the one the run starts from
    if bed is not None:
        Bed(bed).check_compatible(cfg)
        if there.exists() and not there.samefile(bed):
            raise IntrudemError(f"{there} exists: give no --bed to start from it, or "
                                f"choose another --out")
    elif there.exists():
        Bed(there).check_compatible(cfg)
    out.mkdir(parents=True, exist_ok=True)


def _fill_folder(cfg: Config, out: Path, bed: Path | None):
    (out / "config.toml").write_text(cfg.to_toml())
    if bed is not None and not (out / "bed.h5").exists():  # self-contained: a copy
        copy_atomic(bed, out / "bed.h5")


def _start(cfg: Config, run_dir: Path, progress: Progress | None) -> str:
    """Prepare RUN_DIR/bed.h5 if it is missing, then start the pull-off (lock held)."""
    if not (run_dir / "bed.h5").exists():
        prepare_bed(cfg, run_dir / "bed.h5", progress)
    return _drive(PullOff.start(cfg, Bed(run_dir / "bed.h5"), run_dir), run_dir, progress)


@contextlib.contextmanager
def _checkpoint_on_signals(run):
    """Ctrl-C and SIGTERM ask `run` to stop at the end of its interval, checkpoint
    included, instead of raising wherever the process happens to be. Python installs
    handlers only in the main thread; elsewhere the signals keep their meaning."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        run.stop_requested = True

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def _drive(run, run_dir: Path, progress: Progress | None, notes=()) -> str:
    """Run a started or resumed PullOff to its end or to a signal; a complete run ends
    with the figure of its motion in RUN_DIR (`closing_figure`)."""
    cfg = run.cfg
    total = expected_records(run.driver, cfg.pulloff.velocity, run.sim.dt)
    bar = _open(progress, f"pull-off in {run_dir}: {_motion_title(cfg)}, "
                          f"{len(run.sim.mass)} disks, dt = {run.sim.dt:.3g} s")
    for note in notes:
        bar.warn(note)

    def show(sim, driver, row):
        bar.update(driver["records"], total,
                   f"t = {sim.time:.3f} s  {_progress_numbers(cfg, row)}  {sim.thread_note}",
                   step=sim.step)

    with _checkpoint_on_signals(run):
        status = run.run(show)
    if status == "interrupted":
        bar.close(f"interrupted at t = {run.sim.time:.4f} s; checkpoint written; continue "
                  f"with: intrudem resume {run_dir}")
        return status
    with open_run(run_dir) as r:
        png, key = closing_figure(r, run_dir)
        bar.close(f"complete: {len(r.timeseries['time'])} samples, {r.n_frames} frames in "
                  f"{r.path}; {key}; plot {png}")
    return status


def closing_figure(r, run_dir: Path) -> tuple[Path, str]:
    """The figure and key figure a finished run ends with, as fit its motion: a turning
    intruder's torque against its angle and its mean torque (torque_angle.png), a
    spring-driven one's spring force with its slips (spring_force.png), a pulled one's
    F(H) and peak drag (drag_force.png). r: the open run file."""
    ts, cfg = r.timeseries, r.config
    p = cfg.pulloff
    title = f"{len(r.diameter)} disks, " + _motion_title(cfg)
    if (p.motion == "rotate" or p.turns) and "intruder_angle" in ts:
        curve = TorqueCurve(period=SYMMETRY.get(cfg.intruder.shape, 360.0), bins=36).compute(
            ts["intruder_angle"].values, ts["torque"].values)
        ax, png = curve.plot(), run_dir / "torque_angle.png"
        key = (f"mean torque {curve.mean_torque * MN_M:.4g} mN m/m over "
               f"{curve.turns:.2f} turns")
    elif p.drive == "spring" and "spring_force" in ts:
        time, force = ts["time"].values, ts["spring_force"].values
        slips = StickSlip().compute(time, force, ts["intruder_height"].values,
                                    stiffness=p.spring_stiffness, velocity=p.velocity,
                                    intruder_velocity=ts["intruder_velocity_y"].values)
        ax, png = slips.plot(time, force), run_dir / "spring_force.png"
        key = f"{slips.slips} slips, mean spring force {slips.mean_force:.4g} N/m"
    else:
        ax = drag_force_axes(None, ts["intruder_height"].values, ts["drag_force"].values)
        png = run_dir / "drag_force.png"
        key = f"peak drag {float(ts['drag_force'].max()):.4g} N/m"
    ax.set_title(title)
    ax.figure.savefig(png, dpi=120)
    return png, key


def _progress_numbers(cfg, row: dict) -> str:
    """The numbers of a progress line that fit the motion: a turning intruder's angle
    and torque, a spring-driven one's height and spring force, a pulled one's height
    and drag force. row: the time series' last sample."""
    p = cfg.pulloff
    if p.motion == "rotate" or p.turns:
        return (f"angle = {math.degrees(row.get('intruder_angle', 0.0)):.1f} deg  "
                f"torque = {row.get('torque', 0.0) * MN_M:.3g} mN m/m")
    height = f"H = {row.get('intruder_height', 0.0) * MM:.2f} mm"
    if p.drive == "spring":
        return f"{height}  spring force = {row.get('spring_force', 0.0):.3g} N/m"
    return f"{height}  drag = {row.get('drag_force', 0.0):.3g} N/m"


def _motion_title(cfg) -> str:
    """The motion in a few words: "V = 1.2 mm/s", "omega = 1 rad/s", "spring K = ..."."""
    p = cfg.pulloff
    if p.motion == "rotate":
        return (f"omega = {p.omega:g} rad/s" if p.omega else "an angle program")
    if p.drive == "spring":
        return (f"pulled through a spring K = {p.spring_stiffness:g} N/m^2 at "
                f"{p.velocity * MM:g} mm/s")
    return f"V = {p.velocity * MM:g} mm/s"


# ---------------------------------------------------------------- inspection
def run_summary(path: Path) -> dict[str, Any]:
    """What a run holds, how far it got and its key figures (JSON-able; units in the
    keys). `path`: a run folder or its run.h5."""
    with open_run(path) as r:
        return _summary(r)


def _summary(r) -> dict[str, Any]:
    ts, cfg, d = r.timeseries, r.config, r.driver
    n = len(ts["time"])
    dt = r.attrs.get("dt")
    total = expected_records(d, cfg.pulloff.velocity, float(dt)) if d and dt else None
    out = {"path": str(r.path), "status": r.status, "error": r.attrs.get("error"),
           "intrudem_version": r.attrs.get("intrudem_version"),
           "particles": len(r.diameter), "kn [N/m]": r.attrs.get("kn"),
           "dt [s]": r.attrs.get("dt"), "velocity [m/s]": cfg.pulloff.velocity,
           "restitution [-]": cfg.law.restitution,
           "damping": cfg.material.damping, "zeta [-]": cfg.law.zeta,
           "effective_restitution [-]": cfg.law.effective_restitution,
           "bond_number [-]": cfg.bond_number,
           "bed_height [m]": r.attrs.get("bed_height"), "bed_clogs": r.attrs.get("bed_clogs"),
           "samples": n, "frames": r.n_frames,
           "wall_time [s]": {k: r.attrs.get(f"wall_time_{k}") for k in
                             ("stepping", "recording", "writing")},
           "progress": None if not total else round(min(n / total, 1.0), 4)}
    if n:
        time, height, drag = (ts[k].values for k in ("time", "intruder_height", "drag_force"))
        k = int(drag.argmax())
        out.update({"time [s]": float(time[-1]), "intruder_height [m]": float(height[-1]),
                    "peak_drag [N/m]": float(drag[k]), "peak_height [m]": float(height[k]),
                    "mean_drag [N/m]": float(drag.mean())})
    return out
