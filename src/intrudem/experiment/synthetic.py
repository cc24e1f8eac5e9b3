"""A synthetic experiment made from a run (docs/experiments.md, "Synthetic experiments"):
the experiment folder a lab would hand over, with a real one's imperfections, so that the
whole experiment path can be tested against the run's own numbers.

    make_synthetic(open_run("runs/fast"), "lab/synthetic", Imperfections(blur=1.5))

The force log: the run's drag force [N/m] times the intruder's depth, sampled at the
sensor's rate, after a still stretch that holds only the offset (the rod and the
intruder's weight, removed by the tare), with Gaussian noise, a slow linear drift and
quantisation to the sensor's step. The images: the run's frames (a burst, or every frame
when they are evenly spaced in time) rendered by the synthetic camera (piv.camera, with
its sensor noise), then blurred, lit by a linear gradient, brightened near the side walls
(reflections on the glass) and quantised to 8 bits; dropped frames are removed and listed
in experiment.toml as the camera's log would.
"""
from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import tomli_w

from ..errors import IntrudemError
from ..fields.surface import free_surface
from ..piv.camera import IMAGE_SIZE, PX_PER_D, render_run
from .forcelog import write_force_log
from .schema import EXPERIMENT_FILE


@dataclasses.dataclass
class Imperfections:
    """What makes the synthetic experiment a real one's likeness (0 turns each off).

    Force: noise [N] (standard deviation per sample), offset [N] (the still load, tared),
    drift [N/s], resolution [N] (the sensor's step), sampling_rate [Hz], range [N],
    depth [m] (of the intruder across the cell), still [s] of record before the motion.
    Images: noise (sensor, on a 0-1 scale), blur [px] (Gaussian sigma), gradient (the
    brightness falls by this fraction from the left edge to the right), reflections
    (brightness added at the walls, fading over one bead diameter), dropped (how many
    images are lost, chosen at random inside the sequence), seed."""

    noise: float = 0.05
    offset: float = 2.0
    drift: float = 2e-3
    resolution: float = 0.01
    sampling_rate: float = 1000.0
    range: float = 250.0
    depth: float = 0.049
    still: float = 2.0
    image_noise: float = 0.02
    blur: float = 1.0
    gradient: float = 0.3
    reflections: float = 0.3
    dropped: int = 2
    seed: int = 0


def _frames(run, burst: int | None) -> list[int]:
    """The frames to film: burst `burst`, else every frame if evenly spaced in time."""
    if burst is not None:
        return run.burst_frames(burst)
    t = np.asarray(run.frame_time, float)
    steps = np.diff(t)
    if len(t) < 2 or np.max(np.abs(steps - steps.mean())) > 1e-2 * steps.mean():
        raise IntrudemError(f"{run.path}: the frames are not evenly spaced in time; pick "
                            "one burst (--burst K) or record frames by time")
    return list(range(run.n_frames))


def force_log(run, imp: Imperfections) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(time [s], force [N], position [m], motion start [s]) of the sensor's log."""
    d = run.driver
    ts = run.timeseries
    t_run = ts.time.values - d["t0"]  # from the motion's start
    rng = np.random.default_rng([imp.seed, 1])
    # to the last sample or frame, whichever is later (the log must cover the images)
    t_end = max(t_run[-1], float(run.frame_time[-1]) - d["t0"])
    t = np.arange(0.0, imp.still + t_end + 1.5 / imp.sampling_rate, 1.0 / imp.sampling_rate)
    moving = t >= imp.still
    drag = np.where(moving, np.interp(t - imp.still, t_run, ts["drag_force"].values), 0.0)
    force = imp.depth * drag + imp.offset + imp.drift * t + rng.normal(0.0, imp.noise,
                                                                        t.size)
    if imp.resolution:
        force = np.round(force / imp.resolution) * imp.resolution
    h = np.interp(t - imp.still, t_run, ts["intruder_height"].values)
    position = np.where(moving, h - d["start"][1], 0.0)
    return t, np.clip(force, -imp.range, imp.range), position, imp.still


def degrade(img: np.ndarray, imp: Imperfections, wall_columns: tuple[float, float],
            px_per_d: float) -> np.ndarray:
    """An 8-bit image (rows, columns) with blur, gradient and wall reflections."""
    from scipy.ndimage import gaussian_filter  # local: scipy.ndimage is slow to import

    x = img.astype(float) / 255.0
    if imp.blur:
        x = gaussian_filter(x, imp.blur)
    col = np.arange(x.shape[1], dtype=float)
    x = x * (1.0 - imp.gradient * col / max(x.shape[1] - 1, 1))[None, :]
    if imp.reflections:
        near = np.minimum(np.abs(col - wall_columns[0]), np.abs(col - wall_columns[1]))
        x = x + imp.reflections * np.exp(-near / px_per_d)[None, :]
    return np.round(np.clip(x, 0.0, 1.0) * 255).astype(np.uint8)


def make_synthetic(run, out, imp: Imperfections | None = None, *, burst: int | None = 0,
                   size: tuple[int, int] = IMAGE_SIZE, px_per_d: float = PX_PER_D,
                   tare: str = "before_motion", progress=None) -> Path:
    """Write an experiment folder `out` (which must not exist) made from `run`; it is
    built in a temporary folder beside it and renamed when complete, so a failure leaves
    nothing. burst: the burst to film (None: all frames, evenly spaced in time); tare:
    the rule written into experiment.toml. Returns out."""
    import imageio.v3 as iio  # local: imageio is slow to import, and only images need it

    imp = imp or Imperfections()
    if tare not in ("before_motion", "before_and_after"):
        raise IntrudemError(f"tare {tare!r}: give before_motion or before_and_after")
    out = Path(out)
    if out.exists():
        raise IntrudemError(f"{out} exists; make a synthetic experiment in a new folder")
    cfg, d = run.config, run.driver
    if not d or cfg.pulloff.motion != "constant" or cfg.pulloff.velocity <= 0:
        raise IntrudemError(f"{run.path}: not a pull-off at constant upward velocity")
    frames = _frames(run, burst)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        t, force, position, start = force_log(run, imp)
        write_force_log(tmp / "force.csv", t, force, position)
        meta = render_run(run.frames(frames), tmp / "rendered", px_per_d=px_per_d,
                          size=size, noise=imp.image_noise, seed=imp.seed,
                          progress=progress)
        dropped = _drop(len(frames), imp)
        (tmp / "images").mkdir()
        x_cell = meta["frames"][0]["corner"][0]
        walls = ((0.0 - x_cell) * meta["scale"], (cfg.cell.width - x_cell) * meta["scale"])
        for n, f in enumerate(meta["frames"]):
            if n in dropped:
                continue
            img = iio.imread(tmp / "rendered" / f["file"])
            iio.imwrite(tmp / "images" / f"img_{n:04d}.png",
                        degrade(img, imp, walls, px_per_d))
        shutil.rmtree(tmp / "rendered")
        first = run.frame(0)
        surface = free_surface(first.position, 0.5 * run.diameter, (0.0, cfg.cell.width),
                               max(int(cfg.cell.width / (2 * cfg.particles.d_mean)), 1),
                               margin=2 * cfg.particles.d_mean)
        toml = _experiment_toml(run, meta, imp, start, surface, frames, dropped, tare)
        (tmp / EXPERIMENT_FILE).write_text(toml)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _drop(n: int, imp: Imperfections) -> list[int]:
    """Indices of the dropped images: never the first nor the last two, never two in a
    row."""
    if imp.dropped <= 0 or n < 8:
        return []
    rng = np.random.default_rng([imp.seed, 3])
    inner = np.arange(2, n - 2, 2)
    return sorted(int(k) for k in rng.choice(inner, min(imp.dropped, len(inner)),
                                            replace=False))


def _experiment_toml(run, meta: dict, imp: Imperfections, start: float, surface: float,
                     frames, dropped, tare: str) -> str:
    cfg, d = run.config, run.driver
    frame_t = float(run.frame_time[frames[0]]) - d["t0"]
    window = min(1.0, 0.9 * start)
    data = {
        "name": f"synthetic from {Path(run.path).parent.name}",
        "cell": {"width": cfg.cell.width, "depth": 0.050, "fill_height": surface},
        "beads": {"diameter": cfg.particles.d_mean, "density": cfg.particles.density},
        "intruder": {"length": cfg.intruder.length, "depth": imp.depth,
                     "thickness": cfg.intruder.thickness, "x": float(d["start"][0]),
                     "start_height": float(d["start"][1]),
                     "velocity": float(cfg.pulloff.velocity)},
        "force": {"file": "force.csv", "sampling_rate": imp.sampling_rate,
                  "range": imp.range, "resolution": imp.resolution,
                  "motion_start": start,
                  "tare": tare,
                  "tare_window": window},
        "camera": {"folder": "images", "interval": float(meta["dt"]),
                   "first_image": start + frame_t, "scale": float(meta["scale"]),
                   "origin": [float(v) for v in meta["origin"]],
                   "follows_intruder": True, "dropped": list(dropped)},
    }
    if meta.get("roi"):
        data["camera"]["roi"] = [int(v) for v in meta["roi"]]
    if meta.get("mask"):
        m = meta["mask"]
        data["camera"]["mask"] = [math.floor(m[0]), math.ceil(m[1]), math.floor(m[2]),
                                  math.ceil(m[3])]
    head = ("# A synthetic experiment made by intrudem from a run (docs/experiments.md).\n"
            f"# imperfections: {dataclasses.asdict(imp)}\n")
    return head + tomli_w.dumps(data)
