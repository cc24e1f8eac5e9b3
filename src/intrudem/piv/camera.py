"""A synthetic camera: grayscale images of a simulation's beads as the experiment's camera
sees them through the front wall (docs/piv.md, "The synthetic camera"), so that the PIV
chain can be run on a flow whose true velocities are known.

    cam = Camera(scale=35 / 3e-3)                 # 35 px per 3 mm bead
    img = cam.image(position, diameter, corner=(0.0, 0.02), index=0)

Pixel coordinates are an image viewer's: x = column from the left edge, y = row from the
top edge [px], pixel (row i, column j) covering [j, j + 1] x [i, i + 1]. The image's
bottom-left corner sits at the lab point `corner` [m]; lab y points up.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import IntrudemError, check_grid, check_positive, check_range
from ..io.files import replacing
from ..kernels.render import draw_beads
from .process import box_mask, image_shape

CAMERA_FILE = "camera.json"  # the geometry and timing of a rendered sequence
IMAGE_SIZE = (1392, 1024)    # the paper's camera, (width, height) [px]
PX_PER_D = 35.0              # pixels per mean bead diameter (docs/model.md#piv)


class Camera:
    """Renders disks as glass beads: dark gaps, sphere-like shading, a bright specular
    highlight at a random spot of each bead (fixed to the bead, so it moves with it) and
    Gaussian noise, quantised to 8 bits.

    scale [px/m]; size (width, height) [px]; noise: standard deviation of the pixel
    noise, on a 0-1 brightness scale; seed: fixes the highlights (per bead) and the
    noise (per image index); opaque boxes (the intruder) are drawn in `box_level`."""

    def __init__(self, scale: float, size: tuple[int, int] = IMAGE_SIZE, *,
                 noise: float = 0.02, seed: int = 0, background: float = 0.12,
                 body: float = 0.32, shading: float = 0.1, spot: float = 0.6,
                 spot_width: float = 0.04,
                 edge: float = 1.0, box_level: float = 0.3):
        check_positive("camera: scale", scale, "px/m")
        width, height = (int(v) for v in size)
        if width < 16 or height < 16:
            raise IntrudemError(f"camera: image size {width} x {height} px is too small")
        check_grid(f"camera: an image of {width} x {height} px", float(width) * height,
                   "a smaller --size")
        if not (0 <= noise < 1):
            raise IntrudemError(f"camera: noise must be in [0, 1), got {noise}")
        self.scale, self.width, self.height = float(scale), width, height
        self.noise, self.seed = float(noise), int(seed)
        self.background, self.body, self.spot = background, body, spot
        self.shading, self.edge = shading, float(edge)
        self.spot_width, self.box_level = spot_width, box_level  # spot sigma / diameter
        self._spots = np.zeros((0, 2))

    def pixels(self, xy: np.ndarray, corner) -> tuple[np.ndarray, np.ndarray]:
        """Lab points (N, 2) [m] -> (column, row) [px] in an image whose bottom-left
        corner is at `corner` [m]."""
        xy = np.asarray(xy, dtype=float)
        col = (xy[..., 0] - corner[0]) * self.scale
        row = self.height - (xy[..., 1] - corner[1]) * self.scale
        return col, row

    def spot_offsets(self, n: int) -> np.ndarray:
        """(n, 2) offsets of the highlights from the bead centres, in units of the radius
        (random within half the radius, the same for bead k in every image)."""
        if len(self._spots) < n:
            rng = np.random.default_rng([self.seed, 1])
            r = 0.5 * np.sqrt(rng.random(n))
            a = 2 * np.pi * rng.random(n)
            self._spots = np.column_stack([r * np.cos(a), r * np.sin(a)])
        return self._spots[:n]

    def image(self, position: np.ndarray, diameter: np.ndarray, corner, *, index: int = 0,
              boxes=()) -> np.ndarray:
        """A (height, width) uint8 image of disks at `position` (N, 2) [m] with
        `diameter` (N,) [m]; boxes: rectangles (x0, x1, y0, y1) [m] drawn opaque over the
        beads; index: selects the noise of this image."""
        col, row = self.pixels(position, corner)
        radius = 0.5 * np.asarray(diameter, dtype=float) * self.scale
        off = self.spot_offsets(len(radius)) * radius[:, None]
        img = np.full((self.height, self.width), self.background)
        draw_beads(col, row, radius, col + off[:, 0], row - off[:, 1],
                   self.spot_width * 2 * float(np.mean(radius)) if len(radius) else 1.0,
                   self.body, self.shading, self.spot, self.edge, img)
        for x0, x1, y0, y1 in boxes:
            (c0, c1), (r1, r0) = self.pixels(np.array([[x0, y0], [x1, y1]]), corner)
            cover = np.outer(_coverage(r0, r1, self.height), _coverage(c0, c1, self.width))
            img = img * (1 - cover) + self.box_level * cover
        if self.noise:
            img = img + np.random.default_rng([self.seed, 2, index]).normal(
                0.0, self.noise, img.shape)
        return np.round(np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)


def random_packing(width: float, height: float, *, d_min: float = 2e-3,
                   d_max: float = 4e-3, seed: int = 0, tries: int = 60):
    """A test pattern with a bed's texture and no voids: disks with diameters uniform in
    [d_min, d_max] placed at random without overlap (random sequential addition, largest
    first, `tries` attempts each) over [0, width] x [0, height] [m] and a margin of d_max.
    Returns position (N, 2) [m] and diameter (N,) [m]; covers about 70 % of the area."""
    rng = np.random.default_rng(seed)
    area = (width + 2 * d_max) * (height + 2 * d_max)
    count = int(1.5 * area / (0.25 * np.pi * (0.5 * (d_min + d_max)) ** 2))
    d = np.sort(rng.uniform(d_min, d_max, count))[::-1]
    pos, diam = np.empty((len(d), 2)), np.empty(len(d))
    n = 0
    for di in d:
        for p in rng.uniform([-d_max, -d_max], [width + d_max, height + d_max], (tries, 2)):
            if np.all(np.hypot(*(pos[:n] - p).T) >= 0.5 * (diam[:n] + di)):
                pos[n], diam[n] = p, di
                n += 1
                break
    return pos[:n], diam[:n]


def _coverage(a: float, b: float, n: int) -> np.ndarray:
    """Fraction of each of n unit pixels [k, k + 1] inside the interval [a, b]."""
    k = np.arange(n)
    return np.clip(np.minimum(k + 1, b) - np.maximum(k, a), 0.0, 1.0)


def render_run(run, out_dir: Path, *, frames=None, px_per_d: float = PX_PER_D,
               size: tuple[int, int] = IMAGE_SIZE, anchor: float = 0.25,
               noise: float = 0.02, seed: int = 0, progress=None) -> dict:
    """Render frames of a run (all by default) as PNG images with a camera that follows
    the intruder: the intruder's centre stays at the image's horizontal middle and at
    `anchor` of the height above the bottom edge. Writes frame_NNNNN.png and camera.json
    (scale, frame interval, camera velocity, the intruder's pixel box as a mask, a region
    of interest inside the walls and below the free surface) to out_dir, which must not
    hold images yet. Returns the camera.json content."""
    import imageio.v3 as iio  # local: imageio is slow to import, and only images need it

    cfg = run.config
    frames = list(range(run.n_frames) if frames is None else frames)
    if len(frames) < 2:
        raise IntrudemError(f"{run.path}: render needs at least two frames, got {len(frames)}")
    if not 0 < anchor < 1:
        raise IntrudemError(f"render: anchor must be in (0, 1), got {anchor}")
    times = np.array([run.frame_time[k] for k in frames])
    steps = np.diff(times)
    dt = float(np.mean(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-2 * dt:  # frames fall on time steps
        raise IntrudemError(f"{run.path}: the chosen frames are not evenly spaced in time "
                            f"(intervals {steps.min():.4g} to {steps.max():.4g} s); record "
                            "frames by time (recording.frame_every = 'time'), pick evenly "
                            "spaced ones with --frames"
                            + (", or one burst with --burst K" if np.any(run.frame_burst >= 0)
                               else ""))
    # a bead narrower than two pixels is no bead for PIV (and none to draw)
    check_range("render: pixels per bead diameter", px_per_d, 2.0, unit="px")
    d_mean = cfg.particles.d_mean
    cam = Camera(px_per_d / d_mean, size, noise=noise, seed=seed)
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()):
        raise IntrudemError(f"{out_dir} is not empty; render into a new folder")
    out_dir.mkdir(parents=True, exist_ok=True)

    half_l, half_t = cfg.intruder.length / 2, cfg.intruder.thickness / 2
    origin = (cam.width / 2, cam.height * (1 - anchor))  # intruder centre [px]
    meta_frames = []
    for n, k in enumerate(frames):
        f = run.frame(k)
        x, y, vx, vy = run.intruder_motion(f)
        corner = (x - origin[0] / cam.scale, y - anchor * cam.height / cam.scale)
        img = cam.image(f.position, run.diameter, corner, index=k,
                        boxes=[(x - half_l, x + half_l, y - half_t, y + half_t)])
        name = f"frame_{n:05d}.png"
        iio.imwrite(out_dir / name, img)
        meta_frames.append({"file": name, "frame": int(k), "time": float(f.time),
                            "intruder_height": float(y), "camera_velocity": [vx, vy],
                            "corner": [float(corner[0]), float(corner[1])]})
        if progress:
            progress.update(n + 1, len(frames), f"image {n + 1}/{len(frames)}")

    # the region of interest: inside the side walls and below the free surface by one
    # mean diameter, over the whole sequence (the surface sinks in the rising camera)
    x_cell = meta_frames[0]["corner"][0]
    col0 = max(0, math.ceil((0.0 + d_mean - x_cell) * cam.scale))
    col1 = min(cam.width, math.floor((cfg.cell.width - d_mean - x_cell) * cam.scale))
    top = float(run.attrs.get("bed_top", cfg.cell.height)) - d_mean
    highest = max(m["corner"][1] for m in meta_frames)
    lowest = min(m["corner"][1] for m in meta_frames)
    row0 = max(0, math.ceil(cam.height - (top - highest) * cam.scale))
    row1 = min(cam.height, math.floor(cam.height - (0.0 - lowest) * cam.scale))
    mask = [origin[0] - half_l * cam.scale, origin[0] + half_l * cam.scale,
            origin[1] - half_t * cam.scale, origin[1] + half_t * cam.scale]
    units = {"scale": "px/m", "dt": "s", "time": "s", "camera_velocity": "m/s",
             "corner": "m", "origin": "px", "roi": "px", "mask": "px"}
    meta = {"source": str(Path(run.path).resolve()), "units": units,
            "pixel_coordinates": "x = column from the left edge, y = row from the top edge",
            "scale": cam.scale, "dt": dt, "image_size": [cam.width, cam.height],
            "d_mean": d_mean, "px_per_d": px_per_d, "noise": noise, "seed": seed,
            "origin": list(origin), "origin_is": "intruder centre",
            "intruder_speed": abs(cfg.pulloff.velocity),
            "roi": [col0, col1, row0, row1] if col1 > col0 and row1 > row0 else None,
            "mask": mask, "frames": meta_frames}
    with replacing(out_dir / CAMERA_FILE) as tmp:
        tmp.write_text(json.dumps(meta, indent=1))
    return meta


def read_camera(folder) -> dict | None:
    """The camera.json of a rendered sequence in `folder`, or None if there is none."""
    path = Path(folder) / CAMERA_FILE
    if not path.is_file():
        return None
    try:
        meta = json.loads(path.read_text())
        for key in ("scale", "dt", "origin", "frames"):  # the keys PIV relies on
            meta[key]
        for f in meta["frames"]:
            f["file"], f["time"], f["corner"], f["intruder_height"]
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise IntrudemError(f"{path}: not a camera file written by intrudem render "
                            f"({err})") from None
    return meta


def piv_settings_from_camera(meta: dict, files, shape: tuple[int, int]) -> dict:
    """PIV keyword arguments from a camera.json (`read_camera`) for the images `files`
    of `shape` (rows, columns) [px]: dt [s], scale [px/m], origin [px], t0 [s],
    intruder_speed [m/s], the camera's mean velocity over each pair [m/s] and, when the
    file gives them, roi and mask [px]. IntrudemError when the images are not its
    frames."""
    names = [f["file"] for f in meta["frames"]]
    if [Path(p).name for p in files] != names:
        folder = Path(files[0]).parent if len(files) else Path(".")
        raise IntrudemError(f"{folder}: the images do not match camera.json's list of "
                            f"{len(names)} frames; use --no-camera-file")
    try:
        # the camera's mean velocity over each pair: how far it moved between the images
        corner = np.array([f["corner"] for f in meta["frames"]], dtype=float)
        times = np.array([f["time"] for f in meta["frames"]], dtype=float)
        kw = {"dt": float(meta["dt"]), "scale": float(meta["scale"]),
              "origin": tuple(float(v) for v in meta["origin"]),
              "camera_velocity": np.diff(corner, axis=0) / np.diff(times)[:, None],
              "intruder_speed": meta.get("intruder_speed"), "t0": float(times[0])}
        if meta.get("roi"):
            kw["roi"] = tuple(int(v) for v in meta["roi"])
        if meta.get("mask"):
            kw["mask"] = box_mask(shape, [meta["mask"]])
    except (TypeError, ValueError, IndexError) as err:
        raise IntrudemError(f"{CAMERA_FILE}: not a camera file written by intrudem render "
                            f"({err})") from None
    return kw


def piv_defaults(files, meta: dict | None) -> tuple[dict, tuple[int, int]]:
    """(kw, shape): the PIV keyword arguments for the images `files` before any given
    on the command line, dt 0.05 s and a still camera overridden by camera.json's (meta,
    from `read_camera`; None: none; `piv_settings_from_camera`), and the images'
    (rows, columns) [px], read from the first file's header."""
    shape = image_shape(files[0])
    kw = {"dt": 0.05, "camera_velocity": (0.0, 0.0)}
    if meta:
        kw.update(piv_settings_from_camera(meta, files, shape))
    return kw, shape


def piv_of_folder(piv, files, folder, meta: dict | None = None, *,
                  workers: int | None = None, progress=None):
    """`PIV.compute` of the images `files` of `folder` (workers and progress as there),
    with the attribute source = folder and, given camera.json's meta (`read_camera`),
    the intruder's heights [m] and the run and frames the images show
    (`camera_source`)."""
    ds = piv.compute(files, workers=workers, progress=progress,
                     intruder_height=intruder_heights(meta) if meta else None)
    ds.attrs["source"] = str(folder)
    if meta:  # the run and frames the images show: compare coarse-grains the same pairs
        ds.attrs.update(camera_source(meta))
    return ds


def camera_source(meta: dict) -> dict:
    """Where a camera.json's images come from, as attributes of the PIV dataset: the run
    file (`source_run`) and its frames (`source_frames`), so that `intrudem compare` can
    coarse-grain the same pairs; empty for a camera.json without them."""
    try:
        frames = np.array([int(f["frame"]) for f in meta["frames"]], dtype=np.int64)
    except (KeyError, TypeError, ValueError):
        return {}
    return {"source_run": str(meta["source"]), "source_frames": frames} if meta.get(
        "source") else {}


def intruder_heights(meta: dict) -> list[float]:
    """H [m] of the intruder at each image of a camera.json."""
    return [float(f["intruder_height"]) for f in meta["frames"]]
