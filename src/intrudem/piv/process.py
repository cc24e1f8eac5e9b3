"""PIV of image sequences with OpenPIV (docs/piv.md; docs/model.md#piv), to xarray
Datasets named like the coarse-graining ones.

    piv = PIV(scale=11667.0, dt=0.05, camera_velocity=(0.0, 1.2e-3))
    ds = piv.compute(images)            # images: a list of paths or of 2D arrays

Each image pair goes through OpenPIV's window-deformation pipeline (openpiv.windef):
FFT cross-correlation, passes of shrinking windows (default 64 then 32 px, 50 %
overlap), Gaussian sub-pixel peak fit, validation by displacement range, global
standard deviation, local median and signal-to-noise ratio, and replacement of the
rejected vectors by a local mean. intrudem handles the geometry itself, because
OpenPIV's own conversion reverses the rows' y values, which is right only for a grid
symmetric in the image: pixel coordinates are an image viewer's (x = column from the
left edge, y = row from the top edge, [px]) and the fields have y pointing up, in metres
from `origin`.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import multiprocessing
import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ..errors import IntrudemError, check_positive, check_range, first_line

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")
# flag values of the `flag` variable (CF flag_values / flag_meanings)
VALID, REPLACED, MASKED = 0, 1, 2
# the largest displacement a pair may have, as a fraction of the first pass's window:
# rendered beds shifted rigidly are recovered to 0.1 px up to 28 px with 64 px first
# windows, and not at all from 32 px on (benchmarks/piv_limits.py, docs/piv.md)
DISPLACEMENT_LIMIT = 28 / 64

_UNITS = {"velocity_x": "m/s", "velocity_y": "m/s", "speed": "m/s", "v_star": "1",
          "displacement_x": "px", "displacement_y": "px"}


# ----------------------------------------------------------------- images and masks
@contextlib.contextmanager
def _quiet_probing():
    """imageio tries its plugins in turn on a file none can read, and a legacy one
    warns of its own deprecation on the way: nothing a user of ours can act on (the
    error that follows says what is wrong with the file)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        yield


def read_image(path) -> np.ndarray:
    """A grayscale image as a float array (rows, columns); colour images are averaged
    over their colour channels (an alpha channel is dropped)."""
    import imageio.v3 as iio  # local: imageio is slow to import, and only images need it

    try:
        with _quiet_probing():
            img = np.asarray(iio.imread(path))
    except Exception as err:  # imageio raises many kinds for a bad file
        raise IntrudemError(f"{path}: cannot read the image ({first_line(err)})") from None
    if img.ndim == 3 and img.shape[-1] in (3, 4):
        img = img[..., :3].mean(axis=-1)
    if img.ndim != 2:
        raise IntrudemError(f"{path}: not a 2D grayscale or colour image (shape {img.shape})")
    return img.astype(float)


def image_files(folder) -> list[Path]:
    """The PNG/TIFF/BMP files of a folder in natural order (frame_2 before frame_10)."""
    from natsort import natsorted  # local: only a folder of images needs it

    folder = Path(folder)
    if not folder.is_dir():
        raise IntrudemError(f"{folder}: no such folder of images")
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
    files = natsorted(files, key=lambda p: p.name)
    if len(files) < 2:
        raise IntrudemError(f"{folder}: PIV needs at least two images (PNG, TIFF or BMP), "
                            f"found {len(files)}")
    return files


def image_shape(item) -> tuple[int, int]:
    """(rows, columns) of an image array or file (from the file's header)."""
    if not isinstance(item, (str, Path)):
        return np.shape(item)[:2]
    import imageio.v3 as iio  # local: imageio is slow to import, and only files need it

    try:
        with _quiet_probing():
            return tuple(iio.improps(item).shape[:2])
    except Exception as err:  # imageio raises many kinds for a bad file
        raise IntrudemError(f"{item}: cannot read the image ({first_line(err)})") from None


def box_mask(shape, boxes) -> np.ndarray:
    """Boolean (rows, columns) mask, True inside any box (x0, x1, y0, y1) [px] (a pixel
    is inside when its centre is)."""
    rows, cols = np.arange(shape[0]) + 0.5, np.arange(shape[1]) + 0.5
    mask = np.zeros(shape, dtype=bool)
    for x0, x1, y0, y1 in boxes:
        mask |= np.outer((rows > y0) & (rows < y1), (cols > x0) & (cols < x1))
    return mask


def fixed_mask(shape, mask) -> np.ndarray:
    """The fixed mask (rows, columns) of images of `shape` (rows, columns) [px]: `mask`
    is a box (x0, x1, y0, y1) [px], or the path of an image whose non-zero pixels are
    masked."""
    if isinstance(mask, (str, Path)):
        return read_image(mask) != 0
    return box_mask(shape, [mask])


# ----------------------------------------------------------------- the settings
def _check_windows(windows) -> tuple[int, ...]:
    """The window sizes [px] as integers: powers of two of at least 8 px, not growing
    from pass to pass; IntrudemError otherwise."""
    windows = tuple(int(w) for w in windows)
    if not windows or any(w < 8 or w & (w - 1) for w in windows):
        raise IntrudemError(f"PIV: windows must be powers of two of at least 8 px, "
                            f"got {windows}")
    if list(windows) != sorted(windows, reverse=True):
        raise IntrudemError(f"PIV: windows must not grow from pass to pass, got "
                            f"{windows}")
    return windows


def _check_options(piv: "PIV") -> None:
    """Refinements, high-pass width [px], overlap, frame and intruder speed [m/s] of
    `piv` (its windows already checked); IntrudemError for the first one out of range."""
    if not (isinstance(piv.refinements, int) and 0 <= piv.refinements <= 8):
        raise IntrudemError(f"PIV: refinements must be an integer in 0-8, "
                            f"got {piv.refinements}")
    if not (math.isfinite(piv.high_pass) and piv.high_pass >= 0):
        raise IntrudemError(f"PIV: high_pass must be >= 0 px, got {piv.high_pass}")
    if not 0 <= piv.overlap < 1 or any(int(round(w * piv.overlap)) >= w
                                       for w in piv.windows):
        raise IntrudemError(f"PIV: overlap must be in [0, 1) and leave a step of at "
                            f"least 1 px between windows, got {piv.overlap}")
    check_range("PIV: s2n_threshold", piv.s2n_threshold, unit="(0: no test)")
    check_positive("PIV: median_threshold", piv.median_threshold)
    if piv.frame not in ("lab", "camera"):
        raise IntrudemError(f"PIV: frame must be 'lab' or 'camera', got {piv.frame!r}")
    if piv.intruder_speed is not None:
        check_positive("PIV: intruder_speed", piv.intruder_speed, "m/s")


@dataclasses.dataclass
class PIV:
    """PIV parameters; `compute` runs them on an image sequence.

    - scale [px/m]: the calibration; dt [s]: the time between images; t0 [s]: the time of
      the first image.
    - windows [px]: the window size of each pass, powers of two, coarse to fine;
      refinements: further passes at the last size, each correcting the residual left by
      the one before (iterative window deformation, Scarano 2002); overlap: the fraction
      of a window shared with its neighbour.
    - high_pass [px]: the width of the Gaussian background subtracted from each image
      first (0: none). It keeps the beads' rims and highlights and removes their broad
      bodies, whose wide correlation peaks bias the displacements of 35 px beads towards
      zero (docs/piv.md).
    - roi (x0, x1, y0, y1) [px]: the region analysed (default the whole image).
    - mask: boolean (rows, columns) array fixed in the camera's frame, True where there
      is no flow to measure (the intruder, for a camera that moves with it);
      moving_mask (x0, x1, y0, y1) [px]: a box in the first image that moves with lab
      velocity moving_mask_velocity [m/s].
    - camera_velocity [m/s]: (vx, vy), or one row per image pair, added back for
      frame='lab' ('camera' keeps the measured velocities).
    - origin (x, y) [px]: the point that becomes (0, 0) m (default the bottom-left
      corner); intruder_speed [m/s]: the reference of v_star (default |camera velocity|,
      else |moving_mask_velocity|; v_star is NaN when all are zero).
    - s2n_threshold: vectors whose correlation peak is less than this many times the
      correlation's mean are rejected; median_threshold: of the normalised median test
      (Westerweel & Scarano 2005, epsilon 0.2 px): a vector further from the median of its
      8 neighbours than this many times their median deviation is rejected.

    Pixel coordinates are an image viewer's: x = column from the left edge, y = row from
    the top edge."""

    scale: float
    dt: float = 0.05
    windows: tuple[int, ...] = (64, 32)
    refinements: int = 0
    overlap: float = 0.5
    high_pass: float = 3.0
    roi: tuple[int, int, int, int] | None = None
    mask: np.ndarray | None = None
    moving_mask: tuple[float, float, float, float] | None = None
    moving_mask_velocity: tuple[float, float] = (0.0, 0.0)
    camera_velocity: tuple[float, float] | np.ndarray = (0.0, 0.0)
    frame: str = "lab"
    origin: tuple[float, float] | None = None
    intruder_speed: float | None = None
    s2n_threshold: float = 1.05
    median_threshold: float = 2.0
    t0: float = 0.0

    def __post_init__(self):
        check_positive("PIV: scale", self.scale, "px/m")
        check_positive("PIV: dt", self.dt, "s")
        self.windows = _check_windows(self.windows)
        _check_options(self)

    # ------------------------------------------------------------- one pair
    @property
    def passes(self) -> tuple[int, ...]:
        """The window size of every pass [px]."""
        return self.windows + self.windows[-1:] * self.refinements

    @property
    def overlaps(self) -> tuple[int, ...]:
        """The overlap of every pass's windows [px]."""
        return tuple(int(round(w * self.overlap)) for w in self.passes)

    def describe(self) -> str:
        """The settings in a few words: the windows [px], scale [px/m] and dt [s]."""
        return (f"windows {'-'.join(map(str, self.passes))} px, {self.scale:.1f} px/m, "
                f"dt = {self.dt:.4g} s")

    def settings(self, mask: np.ndarray | None):
        """OpenPIV settings for one pair (mask: already cropped to the ROI)."""
        from openpiv.settings import PIVSettings  # local: openpiv is slow to import

        limit = self.windows[0] // 2  # a displacement beyond half a window is no peak
        return PIVSettings(
            windowsizes=self.passes, overlap=self.overlaps, num_iterations=len(self.passes),
            correlation_method="circular", subpixel_method="gaussian",
            deformation_method="symmetric", sig2noise_method="peak2mean",
            sig2noise_validate=True, sig2noise_threshold=self.s2n_threshold,
            validation_first_pass=True, min_max_u_disp=(-limit, limit),
            min_max_v_disp=(-limit, limit), median_threshold=self.median_threshold,
            median_normalized=True, median_size=1, replace_vectors=True, filter_method="localmean",
            max_filter_iteration=4, filter_kernel_size=2, static_mask=mask, backend="auto")

    def pair_mask(self, shape, k: int) -> np.ndarray | None:
        """The full-image mask of pair k (k, k + 1): the fixed mask and the moving box at
        both instants."""
        masks = []
        if self.mask is not None:
            if self.mask.shape != tuple(shape):
                raise IntrudemError(f"PIV: the mask is {self.mask.shape[1]} x "
                                    f"{self.mask.shape[0]} px, the images "
                                    f"{shape[1]} x {shape[0]} px")
            masks.append(np.asarray(self.mask, dtype=bool))
        if self.moving_mask is not None:
            cam = np.asarray(self.camera_velocity, dtype=float).reshape(-1, 2)
            cam = np.broadcast_to(cam, (max(k + 1, len(cam)), 2))
            # image motion over each pair [px]: the box's lab velocity minus the camera's,
            # rows downwards; summed over the pairs before image k and k + 1
            step = (np.asarray(self.moving_mask_velocity, dtype=float) - cam[:k + 1]) \
                * self.scale * self.dt * np.array([1.0, -1.0])
            shift = np.vstack([np.zeros(2), np.cumsum(step, axis=0)])[k:k + 2]
            x0, x1, y0, y1 = self.moving_mask
            boxes = [(x0 + du, x1 + du, y0 + dv, y1 + dv) for du, dv in shift]
            masks.append(box_mask(shape, boxes))
        if not masks:
            return None
        return np.logical_or.reduce(masks)

    def check_roi(self, shape) -> tuple[int, int, int, int]:
        """The ROI as (x0, x1, y0, y1) [px] inside an image of `shape` (rows, columns)."""
        rows, cols = shape
        if self.roi is None:
            x0, x1, y0, y1 = 0, cols, 0, rows
        else:
            x0, x1, y0, y1 = (int(v) for v in self.roi)
            if not (0 <= x0 < x1 <= cols and 0 <= y0 < y1 <= rows):
                raise IntrudemError(f"PIV: the region of interest x {x0}-{x1}, y {y0}-{y1} "
                                    f"px is not inside the {cols} x {rows} px image")
        # the passes after the first interpolate it with cubic splines: 4 x 4 windows
        w = self.windows[0]
        least = w + 3 * (w - int(round(w * self.overlap))) if len(self.passes) > 1 else w
        if min(x1 - x0, y1 - y0) < least:
            raise IntrudemError(f"PIV: the region of interest ({x1 - x0} x {y1 - y0} px) "
                                f"must be at least {least} px across (4 x 4 first-pass "
                                f"windows of {w} px)")
        return x0, x1, y0, y1

    def displacement(self, frame_a: np.ndarray, frame_b: np.ndarray, k: int = 0):
        """Displacements of pair k (k, k + 1) in pixels, on the final grid.

        Returns col, row (n,) and (m,) [px, image coordinates of the window centres],
        u, v (m, n) [px, v positive downwards] and flag (m, n) (VALID, REPLACED, MASKED)."""
        if frame_a.shape != frame_b.shape:
            raise IntrudemError(f"PIV: the images of pair {k} differ in size")
        x0, x1, y0, y1 = self.check_roi(frame_a.shape)
        full = self.pair_mask(frame_a.shape, k)
        mask = None if full is None else full[y0:y1, x0:x1]
        a, b = _prepared(frame_a[y0:y1, x0:x1], frame_b[y0:y1, x0:x1], mask, self.high_pass)
        s = self.settings(mask)
        try:
            x, y, u, v, flags, grid = _window_deformation(a, b, mask, s, len(self.passes))
        except ValueError as err:
            raise IntrudemError(f"PIV failed on pair {k}: {err} (do the images have "
                                "texture inside the region of interest?)") from None
        flag = np.where(np.asarray(flags, dtype=bool), REPLACED, VALID)
        flag[grid] = MASKED
        col = x[0, :] + x0   # window centres, from the cropped frame to the full image
        row = y[:, 0] + y0
        return col, row, np.ma.filled(u, np.nan), np.ma.filled(v, np.nan), flag

    # ------------------------------------------------------------- a sequence
    def check_images(self, images) -> tuple[int, int]:
        """The (rows, columns) shared by all images (paths or arrays), which must be at
        least two, readable, of one size, and fit the ROI and the mask."""
        if len(images) < 2:
            raise IntrudemError(f"PIV needs at least two images, got {len(images)}")
        shape = image_shape(images[0])
        for item in images[1:]:
            other = image_shape(item)
            if other != shape:
                name = item if isinstance(item, (str, Path)) else "an image"
                raise IntrudemError(f"{name}: {other[1]} x {other[0]} px, but the first "
                                    f"image is {shape[1]} x {shape[0]} px")
        self.check_roi(shape)
        self.pair_mask(shape, 0)  # a mask of the wrong size fails here, not in a worker
        return shape

    def camera_velocities(self, n: int) -> np.ndarray:
        """(n, 2) [m/s]: the camera's velocity over each of n pairs (one row for all, or
        one per pair); IntrudemError for any other number of rows."""
        cam = np.asarray(self.camera_velocity, dtype=float).reshape(-1, 2)
        if len(cam) not in (1, n):
            raise IntrudemError(f"PIV: camera_velocity has {len(cam)} rows for {n} pairs")
        return np.broadcast_to(cam, (n, 2))

    def reference_speed(self, cam: np.ndarray) -> float:
        """V [m/s], the reference of v*: given (intruder_speed), or the camera's mean
        speed over the pairs cam (n, 2) [m/s] (a camera following the intruder), or that
        of the moving mask (the intruder seen by a fixed camera); 0 when all are zero."""
        return self.intruder_speed or float(np.hypot(*cam.mean(axis=0))) or (
            float(np.hypot(*self.moving_mask_velocity)) if self.moving_mask else 0.0)

    def compute(self, images, *, progress=None, workers: int | None = None,
                intruder_height=None):
        """Velocity fields of an image sequence as an xarray.Dataset with dims
        (time, y, x): one time per pair (k, k + 1), at the pair's middle
        t0 + (k + 1/2) dt [s]; x, y [m] from `origin`, y up. Variables: velocity_x,
        velocity_y [m/s] (in `frame`), speed [m/s], v_star [1], displacement_x,
        displacement_y [px, camera frame, y up] and flag (0 valid, 1 replaced by
        interpolation, 2 masked; velocities are NaN where masked); the quality:
        beyond_limit (time, y, x), a displacement beyond DISPLACEMENT_LIMIT of the first
        window, where PIV is not to be trusted, and per pair max_displacement [px] and
        valid_fraction (of the nodes not masked, those not replaced).

        images: paths or 2D arrays (at least two); pairs run in `workers` processes
        (default all cores); progress: a Bar (intrudem.progress), told after each pair; intruder_height:
        (n_images,) [m], stored per pair if given."""
        images = list(images)
        shape = self.check_images(images)
        n = len(images) - 1
        cam = self.camera_velocities(n)
        jobs = [(self, images[k], images[k + 1], k) for k in range(n)]
        col, row, u_px, v_px, flag = _stacked(_map(_pair_job, jobs, workers, progress))
        ref = self.reference_speed(cam)
        ds = _velocity_fields(self, u_px, v_px, flag, cam, ref)
        _add_quality(ds, u_px, v_px, flag, self.passes[0])
        origin = self.origin if self.origin is not None else (0.0, float(shape[0]))
        ds = _with_coordinates(ds, self, col, row, origin, cam, intruder_height)
        ds.attrs.update(_attributes(self, shape, origin, ref, n))
        return ds


# ----------------------------------------------------------------- one pair's steps
def _prepared(frame_a, frame_b, mask, width: float):
    """Float copies of two cropped images (rows, columns), each less its Gaussian
    background of `width` [px] (0: none), black where `mask` (rows, columns) is True."""
    a = np.array(frame_a, dtype=float)
    b = np.array(frame_b, dtype=float)
    if width:
        from openpiv.preprocess import high_pass  # local: openpiv is slow to import

        a, b = high_pass(a, width), high_pass(b, width)
    if mask is not None:  # as OpenPIV's own batch driver does: masked pixels go black
        a[mask] = 0.0
        b[mask] = 0.0
    return a, b


def _window_deformation(a, b, mask, s, passes: int):
    """OpenPIV's passes over the images a, b (rows, columns) with settings s: x, y
    (m, n) [px, window centres in the cropped image], u, v (m, n) masked arrays [px, v
    downwards], flags (m, n), True where the last pass's validation replaced the
    vector, and grid (m, n), True at the masked nodes. OpenPIV's ValueError (an image
    without texture) passes through."""
    # local: openpiv is slow to import
    from openpiv import windef
    from openpiv.filters import replace_outliers
    from openpiv.validation import typical_validation

    # OpenPIV prints progress lines and array shapes; keep the user's terminal clean
    with contextlib.redirect_stdout(io.StringIO()):
        x, y, u, v, s2n = windef.first_pass(a, b, s)
        grid = _grid_mask(mask, x, y)
        u = np.ma.masked_array(u, mask=grid)
        v = np.ma.masked_array(v, mask=grid)
        flags = typical_validation(u, v, s2n, s)
        u, v = replace_outliers(u, v, flags, method=s.filter_method,
                                max_iter=s.max_filter_iteration,
                                kernel_size=s.filter_kernel_size)
        for i in range(1, passes):
            x, y, u, v, _, flags = windef.multipass_img_deform(a, b, i, x, y, u, v, s)
            grid = _grid_mask(mask, x, y)
            u = np.ma.masked_array(np.ma.filled(u, 0.0), mask=grid)
            v = np.ma.masked_array(np.ma.filled(v, 0.0), mask=grid)
    return x, y, u, v, flags, grid


def _grid_mask(mask, x, y) -> np.ndarray:
    """True at the grid nodes (x, y (m, n) [px]) whose window centre lies in a masked
    pixel of mask (rows, columns)."""
    if mask is None:
        return np.zeros(x.shape, dtype=bool)
    rows = np.clip(np.floor(y).astype(int), 0, mask.shape[0] - 1)
    cols = np.clip(np.floor(x).astype(int), 0, mask.shape[1] - 1)
    return mask[rows, cols]


# ----------------------------------------------------------------- the Dataset
_UP = slice(None, None, -1)  # rows run downwards; the Dataset's y runs upwards


def _stacked(results):
    """The pairs' displacements (`PIV.displacement` each) stacked: col (nx,) and row
    (ny,) [px] of the window centres, u_px, v_px (T, ny, nx) [px, y up] and flag (T, ny,
    nx), their rows from the bottom up."""
    col, row = results[0][0], results[0][1]
    u_px = np.stack([r[2] for r in results])[:, _UP]
    v_px = -np.stack([r[3] for r in results])[:, _UP]  # y up
    flag = np.stack([r[4] for r in results])[:, _UP]
    return col, row, u_px, v_px, flag


def _velocity_fields(piv: PIV, u_px, v_px, flag, cam, ref: float):
    """The Dataset's variables (time, y, x): velocity_x, velocity_y [m/s] (in piv's
    frame: the camera's velocity cam (T, 2) [m/s] added back for 'lab'), speed [m/s],
    v_star [1] = speed / ref (ref [m/s]; NaN for ref 0), the displacements u_px, v_px
    [px] and the flags."""
    import xarray as xr  # local: xarray (with pandas) is slow to import

    vx = u_px / (piv.scale * piv.dt)
    vy = v_px / (piv.scale * piv.dt)
    if piv.frame == "lab":
        vx = vx + cam[:, 0, None, None]
        vy = vy + cam[:, 1, None, None]
    speed = np.hypot(vx, vy)
    v_star = speed / ref if ref > 0 else np.full_like(speed, np.nan)
    dims = ("time", "y", "x")
    data = {"velocity_x": vx, "velocity_y": vy, "speed": speed, "v_star": v_star,
            "displacement_x": u_px, "displacement_y": v_px}
    ds = xr.Dataset({k: (dims, v, {"units": _UNITS[k]}) for k, v in data.items()})
    ds["flag"] = (dims, flag.astype(np.int8),
                  {"flag_values": np.array([VALID, REPLACED, MASKED], dtype=np.int8),
                   "flag_meanings": "valid replaced_by_interpolation masked"})
    return ds


def _add_quality(ds, u_px, v_px, flag, first: int) -> None:
    """The quality of each pair against PIV's measured limits (docs/piv.md), added to
    ds: beyond_limit (time, y, x), a displacement (u_px, v_px (T, ny, nx) [px]) beyond
    DISPLACEMENT_LIMIT of the first window of `first` [px]; per pair max_displacement
    [px] and valid_fraction [1], over the nodes not masked."""
    limit = DISPLACEMENT_LIMIT * first
    size = np.hypot(u_px, v_px)
    shown = flag != MASKED
    ds["beyond_limit"] = (("time", "y", "x"), shown & (size > limit), {
        "units": "1", "long_name": f"displacement beyond {limit:.3g} px "
        f"({DISPLACEMENT_LIMIT:.3g} of the first {first} px window)"})
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a pair masked whole: NaN
        ds["max_displacement"] = ("time", np.nanmax(np.where(shown, size, np.nan),
                                                     axis=(1, 2)), {"units": "px"})
        ds["valid_fraction"] = ("time", (flag == VALID).sum(axis=(1, 2))
                                / np.maximum(shown.sum(axis=(1, 2)), 1), {"units": "1"})
    ds.attrs["displacement_limit_px"] = limit


def _with_coordinates(ds, piv: PIV, col, row, origin, cam, intruder_height):
    """ds with its coordinates: time [s] (the pairs' middles), y, x [m] from origin (x,
    y) [px] (window centres col (nx,), row (ny,) [px]), the camera's velocity cam (T, 2)
    [m/s] and, if given, the intruder's height [m] (n_images,), averaged over each pair."""
    ox, oy = origin
    x = (col - ox) / piv.scale
    y = (oy - row) / piv.scale
    time = piv.t0 + (np.arange(len(cam)) + 0.5) * piv.dt
    ds = ds.assign_coords(
        time=("time", time, {"units": "s", "long_name": "middle of the image pair"}),
        y=("y", y[_UP], {"units": "m"}), x=("x", x, {"units": "m"}),
        camera_velocity_x=("time", cam[:, 0].copy(), {"units": "m/s"}),
        camera_velocity_y=("time", cam[:, 1].copy(), {"units": "m/s"}))
    if intruder_height is not None:
        h = np.asarray(intruder_height, dtype=float)
        ds = ds.assign_coords(intruder_height=(
            "time", 0.5 * (h[:-1] + h[1:]), {"units": "m"}))
    return ds


def _attributes(piv: PIV, shape, origin, ref: float, n: int) -> dict:
    """The Dataset's attributes: the method and every setting (lengths [m], scale
    [px/m], dt [s], windows, overlaps, ROI and origin [px], ref [m/s]), n pairs."""
    from openpiv import __version__ as openpiv_version  # local: openpiv is slow to import

    return {
        "method": f"OpenPIV {openpiv_version} window deformation (symmetric), FFT "
                  "circular correlation, Gaussian sub-pixel fit",
        "frame": piv.frame, "lengths_units": "m", "scale": piv.scale,
        "scale_units": "px/m", "dt": piv.dt, "dt_units": "s",
        "windows_px": np.array(piv.passes), "overlap_px": np.array(list(piv.overlaps)),
        "roi_px": np.array(piv.check_roi(shape)), "origin_px": np.array(list(origin)),
        "pixel_coordinates": "x = column from the left edge, y = row from the top edge",
        "intruder_speed": ref, "intruder_speed_units": "m/s",
        "high_pass_px": piv.high_pass, "s2n_threshold": piv.s2n_threshold,
        "s2n_method": "peak2mean", "median_threshold": piv.median_threshold, "pairs": n}


def summary(ds) -> str:
    """One line on a PIV Dataset (`PIV.compute`): its fields and vectors, the share of
    valid vectors and the pairs beyond PIV's measured limits (docs/piv.md): a
    displacement beyond the limit, or under half the vectors valid."""
    valid = float((ds.flag == 0).mean())
    doubtful = int((ds.beyond_limit.any(("y", "x")) | (ds.valid_fraction < 0.5)).sum())
    text = (f"{ds.sizes['time']} fields of {ds.sizes['x']} x {ds.sizes['y']} vectors, "
            f"{100 * valid:.1f} % valid")
    if doubtful:
        text += (f"; {doubtful} pair{'s' if doubtful != 1 else ''} beyond PIV's limits "
                 f"(displacement > {ds.attrs['displacement_limit_px']:.3g} px, or under "
                 "half the vectors valid: beyond_limit, valid_fraction)")
    return text


# ----------------------------------------------------------------- workers
def _pair_job(job):
    piv, a, b, k = job
    if isinstance(a, (str, Path)):
        a, b = read_image(a), read_image(b)
    return piv.displacement(np.asarray(a, dtype=float), np.asarray(b, dtype=float), k)


def _map(fn, jobs, workers, progress):
    """fn over jobs in order, in worker processes when there is more than one job and
    more than one worker (correlations and image interpolation hold the GIL)."""
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers <= 1:
        out = []
        for n, job in enumerate(jobs):
            out.append(fn(job))
            if progress:
                progress.update(n + 1, len(jobs), f"pair {n + 1}/{len(jobs)}")
        return out
    # spawn: a forked copy of a process that runs numba's thread pool can deadlock
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        out = []
        for n, res in enumerate(pool.map(fn, jobs)):
            out.append(res)
            if progress:
                progress.update(n + 1, len(jobs), f"pair {n + 1}/{len(jobs)}")
        return out
