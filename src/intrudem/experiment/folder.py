"""A measured pull-off on disk (docs/experiments.md): experiment.toml, the force log and
the image folder, read as arrays and xarray with the same names and units as a run.

    exp = open_experiment("lab/2026-12-01")
    exp.force                   # xarray: drag_force [N/m] over time [s], with H [m]
    h, f = exp.drag_series()    # from the motion's start, 10 ms means: [m], [N/m]
    ds = exp.piv()              # PIV fields of the images, in the lab frame
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import IntrudemError, check_positive
from ..piv.process import IMAGE_SUFFIXES, PIV, box_mask, image_shape
from .forcelog import ForceLog, read_force_log
from .schema import EXPERIMENT_FILE, ExperimentConfig, load_experiment

# the averaging interval of the drag series [s]: the presets' recording interval
RECORD_INTERVAL = 0.01
_NUMBER = re.compile(r"^(.*?)(\d+)$")


def numbered_images(folder, dropped=()) -> tuple[list[Path], np.ndarray]:
    """(paths, index): the images of `folder` in the order of the number ending their
    names (e.g. img_0001.png) and each one's index from the first (0, 1, ...). They must
    share one prefix and suffix, run without a gap but the indices `dropped` (images the
    camera lost) and all have the first image's size; IntrudemError naming the first
    that does not."""
    folder = Path(folder)
    if not folder.is_dir():
        raise IntrudemError(f"{folder}: no such image folder")
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
    if len(files) < 2:
        raise IntrudemError(f"{folder}: fewer than two images "
                            f"({'/'.join(IMAGE_SUFFIXES)})")
    numbered = []
    for p in files:
        m = _NUMBER.match(p.stem)
        if m is None:
            raise IntrudemError(f"{p}: the name does not end in an image number")
        numbered.append((int(m.group(2)), m.group(1), p.suffix.lower(), p))
    numbered.sort()
    stems = {(prefix, suffix) for _, prefix, suffix, _ in numbered}
    if len(stems) > 1:
        raise IntrudemError(f"{folder}: images of {len(stems)} name patterns "
                            f"({', '.join(sorted(a + '*' + b for a, b in stems))}); keep one")
    first = numbered[0][0]
    index = np.array([n - first for n, *_ in numbered])
    beyond = sorted(k for k in dropped if k > index[-1])
    if beyond:
        raise IntrudemError(f"{folder}: camera.dropped lists {beyond}, after the last image "
                            f"(index {int(index[-1])})")
    expected = [k for k in range(int(index[-1]) + 1) if k not in set(dropped)]
    if index.tolist() != expected:
        k = next((n for n, (a, b) in enumerate(zip(index, expected)) if a != b),
                 min(len(index), len(expected)) - 1)
        raise IntrudemError(f"{numbered[k][3]}: a gap in the numbering or an image listed "
                            f"as dropped (camera.dropped = {list(dropped)}); the images must "
                            "be every one the camera took")
    paths = [p for *_, p in numbered]
    shape = image_shape(paths[0])
    for p in paths[1:]:
        other = image_shape(p)
        if other != shape:
            raise IntrudemError(f"{p}: {other[1]} x {other[0]} px, but {paths[0].name} is "
                                f"{shape[1]} x {shape[0]} px")
    return paths, index


class Experiment:
    """A measured pull-off: `config` (ExperimentConfig), the force log (`log`, ForceLog,
    as measured) and, with a [camera] section, its images (`images`, paths in order).
    Opening checks all of it (docs/experiments.md, "Checks")."""

    def __init__(self, path):
        self.path = Path(path)
        self.config: ExperimentConfig = load_experiment(self.path)
        cfg = self.config
        self.log: ForceLog = read_force_log(self.path / cfg.force.file, cfg.force.range)
        self._check_times()
        self.images: list[Path] = []
        self.image_index = np.zeros(0, np.int64)  # from the first image, gaps dropped
        if cfg.camera is not None:
            self.images, self.image_index = numbered_images(
                self.path / cfg.camera.folder, cfg.camera.dropped)
            self._check_camera(image_shape(self.images[0]))

    # ----------------------------------------------------------------- checks
    def _check_times(self) -> None:
        f, t = self.config.force, self.log.time
        name = self.path / EXPERIMENT_FILE
        if not t[0] < f.motion_start < t[-1]:
            raise IntrudemError(f"{name}: force.motion_start = {f.motion_start} s is not "
                                f"inside the log ({t[0]:g} to {t[-1]:g} s)")
        if f.tare in ("before_motion", "before_and_after") and f.motion_start - f.tare_window < t[0]:
            raise IntrudemError(f"{name}: force.tare_window: the log starts "
                                f"{f.motion_start - t[0]:.4g} s before the motion, less "
                                f"than the {f.tare_window} s to average for the tare")
        if f.tare == "before_and_after":
            h = self.height_at(t[-1:] - f.tare_window)[0]
            if h - 0.5 * self.config.intruder.thickness < self.config.cell.fill_height:
                raise IntrudemError(f"{name}: force.tare = 'before_and_after', but the "
                                    f"intruder is still in the bed {f.tare_window} s "
                                    "before the log ends")
        rate = (len(t) - 1) / (t[-1] - t[0])
        if abs(rate - f.sampling_rate) > 0.02 * f.sampling_rate:
            raise IntrudemError(f"{name}: force.sampling_rate = {f.sampling_rate:g} Hz, but "
                                f"{self.log.path.name} has {rate:.4g} samples per second")

    def _check_camera(self, shape: tuple[int, int]) -> None:
        cam, name = self.config.camera, self.path / EXPERIMENT_FILE
        rows, cols = shape
        for key in ("roi", "mask"):
            box = getattr(cam, key)
            if box is not None and not (0 <= box[0] and box[1] <= cols and 0 <= box[2]
                                        and box[3] <= rows):
                raise IntrudemError(f"{name}: camera.{key} {list(box)} is outside the "
                                    f"{cols} x {rows} px images")
        if not (0 <= cam.origin[0] <= cols and 0 <= cam.origin[1] <= rows) and \
                cam.follows_intruder:
            raise IntrudemError(f"{name}: camera.origin {list(cam.origin)} (the intruder's "
                                f"centre) is outside the {cols} x {rows} px images")
        if cam.roi is not None:  # the ROI in metres must lie in the cell at the start
            x0 = self._image_x(cam.roi[0])
            x1 = self._image_x(cam.roi[1])
            if x0 < -0.5 * self.config.beads.diameter or \
                    x1 > self.config.cell.width + 0.5 * self.config.beads.diameter:
                raise IntrudemError(
                    f"{name}: camera.roi columns {cam.roi[0]}-{cam.roi[1]} px are x = "
                    f"{x0 * 1e3:.1f} to {x1 * 1e3:.1f} mm with camera.scale = {cam.scale:g} "
                    f"px/m, outside the {self.config.cell.width * 1e3:g} mm cell")
        first, last = self.image_times[[0, -1]]
        if first < self.log.time[0] or last > self.log.time[-1]:
            raise IntrudemError(f"{name}: the images span {first:g} to {last:g} s of the "
                                f"log's clock, beyond the force log ({self.log.time[0]:g} "
                                f"to {self.log.time[-1]:g} s)")

    def _image_x(self, column: float) -> float:
        """Lab x [m] of an image column."""
        cam = self.config.camera
        x_origin = self.config.intruder_x if cam.follows_intruder else 0.0
        return x_origin + (column - cam.origin[0]) / cam.scale

    # ----------------------------------------------------------------- series
    def height_at(self, t) -> np.ndarray:
        """H [m] of the intruder's centre at log times t [s]: from the position column
        when the log has one (H0 plus the displacement since the motion's start), else
        H0 + V (t - motion_start), H0 before the start."""
        cfg = self.config
        t = np.asarray(t, float)
        t0, h0 = cfg.force.motion_start, cfg.intruder.start_height
        if self.log.position is not None:
            p0 = np.interp(t0, self.log.time, self.log.position)
            return h0 + np.interp(t, self.log.time, self.log.position) - p0
        return h0 + cfg.intruder.velocity * np.clip(t - t0, 0.0, None)

    @property
    def tare(self) -> np.ndarray:
        """(n,) the force subtracted from each sample of the log [N] (docs/experiments.md,
        "Tare")."""
        f, t, force = self.config.force, self.log.time, self.log.force
        if f.tare == "none":
            return np.zeros_like(t)
        if not isinstance(f.tare, str):
            return np.full_like(t, float(f.tare))
        before = (t >= f.motion_start - f.tare_window) & (t < f.motion_start)
        t0, f0 = float(t[before].mean()), float(force[before].mean())
        if f.tare == "before_motion":
            return np.full_like(t, f0)
        after = t > t[-1] - f.tare_window
        t1, f1 = float(t[after].mean()), float(force[after].mean())
        return f0 + (f1 - f0) * (t - t0) / (t1 - t0)

    @property
    def drag_per_depth(self) -> np.ndarray:
        """The whole log as drag force per unit depth [N/m]: sign (force - tare) /
        intruder depth, comparable with a 2D run's drag_force."""
        f = self.config.force
        return f.sign * (self.log.force - self.tare) / self.config.intruder.depth

    @property
    def moving(self) -> np.ndarray:
        """(n,) bool: the samples from the motion's start on, while the intruder's
        bottom is below the free surface."""
        cfg = self.config
        h = self.height_at(self.log.time)
        return (self.log.time >= cfg.force.motion_start) & (
            h - 0.5 * cfg.intruder.thickness < cfg.cell.fill_height)

    def drag_series(self, interval: float = RECORD_INTERVAL) -> tuple[np.ndarray, np.ndarray]:
        """(H [m], drag force [N/m]) of the moving samples (`moving`) averaged over
        blocks of `interval` [s] (`drag_blocks`)."""
        return self.drag_blocks(interval)[1:]

    def drag_blocks(self, interval: float = RECORD_INTERVAL) -> tuple[np.ndarray, ...]:
        """(time [s], H [m], drag force [N/m]) of the moving samples (`moving`) averaged
        over blocks of `interval` [s], as a run records its drag force (the mean over
        each recording interval, docs/model.md#drag-force): the same series for the
        same analyses; a last, partial block is dropped."""
        check_positive("interval", interval, "s")
        t = self.log.time[self.moving]
        n = max(int(round(interval * self.config.force.sampling_rate)), 1)
        blocks = len(t) // n
        if blocks < 2:
            raise IntrudemError(f"{self.log.path}: fewer than two {interval:g} s blocks "
                                "while the intruder moves in the bed")
        def means(a):
            return a[:blocks * n].reshape(blocks, n).mean(axis=1)

        return means(t), means(self.height_at(t)), means(self.drag_per_depth[self.moving])

    @property
    def force(self):
        """The whole log as an xarray.DataArray drag_force [N/m] over time [s] (the
        log's clock), with coordinate H [m] and the tare and depth as attributes."""
        import xarray as xr  # local: xarray is slow to import and only this needs it

        t = self.log.time
        return xr.DataArray(
            self.drag_per_depth, dims="time", name="drag_force",
            coords={"time": ("time", t, {"units": "s"}),
                    "H": ("time", self.height_at(t), {"units": "m"})},
            attrs={"units": "N/m", "tare": self.config.force.tare
                   if isinstance(self.config.force.tare, str)
                   else f"{self.config.force.tare} N",
                   "intruder_depth": self.config.intruder.depth,
                   "intruder_depth_units": "m",
                   "conversion": "(force - tare) / intruder depth"})

    # ----------------------------------------------------------------- images
    @property
    def image_times(self) -> np.ndarray:
        """(n_images,) [s] on the log's clock."""
        cam = self.config.camera
        if cam is None:
            return np.zeros(0)
        return cam.first_image + cam.interval * self.image_index

    def segments(self) -> list[np.ndarray]:
        """Positions in `images` of each run of images without a dropped one between."""
        cut = np.flatnonzero(np.diff(self.image_index) != 1) + 1
        return [k for k in np.split(np.arange(len(self.images)), cut) if len(k) >= 2]

    def piv_settings(self, segment=None, **overrides) -> PIV:
        """The PIV of the images `segment` (positions in `images`, consecutive; default
        all): camera geometry, timing and masks from experiment.toml; overrides: any PIV
        parameter (windows, overlap ...)."""
        cam = self.config.camera
        if cam is None:
            raise IntrudemError(f"{self.path / EXPERIMENT_FILE}: no [camera] section")
        shape = image_shape(self.images[0])
        t = self.image_times[segment if segment is not None else slice(None)]
        # a following camera moves with the intruder (still before the motion's start)
        cam_v = np.zeros((len(t) - 1, 2))
        if cam.follows_intruder:
            cam_v[:, 1] = np.diff(self.height_at(t)) / cam.interval
        # x, y [m] of the fields: from the intruder's centre for a following camera (as
        # for a run's rendered images), from the lab origin for a fixed one
        kw = dict(scale=cam.scale, dt=cam.interval, t0=float(t[0]), origin=cam.origin,
                  camera_velocity=cam_v, intruder_speed=self.config.intruder.velocity,
                  roi=cam.roi, mask=box_mask(shape, [cam.mask]) if cam.mask else None)
        kw.update(overrides)
        return PIV(**kw)

    def piv(self, *, progress=None, workers: int | None = None, **overrides):
        """PIV fields of the image pairs (PIV.compute; no pair spans a dropped image),
        with the intruder's H [m] per pair; time on the log's clock [s]."""
        import xarray as xr  # local: xarray is slow to import and only this needs it

        parts = []
        for seg in self.segments():
            piv = self.piv_settings(seg, **overrides)
            parts.append(piv.compute([str(self.images[k]) for k in seg], progress=progress,
                                     workers=workers,
                                     intruder_height=self.height_at(self.image_times[seg])))
        if not parts:
            raise IntrudemError(f"{self.path}: no two consecutive images to pair")
        ds = xr.concat(parts, dim="time", combine_attrs="override") if len(parts) > 1 \
            else parts[0]
        ds.attrs.update(source=str(self.path), experiment=self.config.name,
                        pairs=ds.sizes["time"], dropped_images=np.array(
                            self.config.camera.dropped, dtype=np.int64))
        return ds


def open_experiment(path) -> Experiment:
    """A checked experiment folder (or its experiment.toml)."""
    path = Path(path)
    if path.name == EXPERIMENT_FILE:
        path = path.parent
    return Experiment(path)
