"""PIV against coarse graining: both fields on one grid, and how well they agree.

    cmp = Comparison(thresholds=(0.25, 0.75))
    metrics, common = cmp.compute(piv_ds, cg_ds)

Both datasets are taken to lab-frame velocities on their own coordinates: a PIV dataset
in the camera frame gets its camera velocity added back, a coarse-grained dataset in the
intruder frame its intruder velocity. Their coordinates must then mean the same thing:
for a camera that follows the intruder, PIV coordinates from the intruder's centre (the
synthetic camera's origin) and coarse graining in the intruder frame (checked: the
camera's velocity must be the intruder's); for a fixed camera, coarse graining in the lab
frame, with the PIV origin at the lab origin (refused the other way round). v* = |V| /
V_intruder on both, with the coarse-grained dataset's V_intruder.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from ..analysis.bins import PHASES
from ..analysis.drag import DragEvents, label_phases
from ..analysis.zones import THRESHOLDS, ZONES, zone_masks, zone_thresholds
from ..errors import IntrudemError, check_positive, is_positive
from ..fields.cg import CoarseGraining, default_domain, fields_from_run, grid_axes
from ..io.files import replacing
from ..io.netcdf import write_netcdf
from ..plots.piv import plot_comparison


def phases_of_run(run, drag=None):
    """A phase_of for Comparison.compute: the loading / rupture / quiet phase of any
    time [s] of `run` (an open run file), from its drag force's events (analysis
    DragEvents, default parameters unless `drag` is given; label_phases)."""
    ts = run.timeseries
    result = (drag or DragEvents()).compute(
        np.asarray(ts["intruder_height"]), np.asarray(ts["drag_force"]),
        d_mean=run.config.particles.d_mean, velocity=abs(run.config.pulloff.velocity))
    axis = np.asarray(ts.time.values, dtype=float)  # read now: the file may close
    return lambda times: label_phases(times, result, axis=axis).labels


# the largest non-affine motion of the beads between two images (RMS per component) at
# which PIV still recovers the displacement to 0.1 px (benchmarks/piv_limits.py)
REARRANGEMENT_LIMIT = 0.2  # [px]

_NO_SOURCE = ("compare: the PIV fields do not name the run frames their images show "
              "(images not from intrudem render, or older PIV fields); give the "
              "coarse-grained fields (intrudem cg)")


def source_frames(piv, whole):
    """The view of the open run `whole` with the frames a PIV dataset's images show (its
    `source_frames`), checked against the PIV pairs' times; IntrudemError otherwise."""
    frames = np.atleast_1d(piv.attrs.get("source_frames", [])).astype(np.int64)
    if len(frames) < 2:
        raise IntrudemError(_NO_SOURCE)
    if frames.max() >= whole.n_frames:
        raise IntrudemError(f"{whole.path}: has {whole.n_frames} frames, the PIV images "
                            f"show frames up to {frames.max()}: not this run")
    t = whole.frame_time[frames]
    dt = float(piv.attrs.get("dt", np.mean(np.diff(t))))
    if len(piv.time) != len(t) - 1 or np.max(np.abs(
            0.5 * (t[1:] + t[:-1]) - piv.time.values)) > 0.01 * dt:
        raise IntrudemError(f"{whole.path}: its frames {frames[0]} to {frames[-1]} are not "
                            "at the times of the PIV pairs: not the run the images were "
                            "rendered from")
    return whole.frames(frames)  # a view: its pairs are the images' pairs


def source_run(piv) -> str:
    """The run file a PIV dataset's images were rendered from (its `source_run`)."""
    if not piv.attrs.get("source_run"):
        raise IntrudemError(_NO_SOURCE)
    return str(piv.attrs["source_run"])


def piv_kernel_width(piv) -> float:
    """The coarse-graining kernel width w [m] (the Gaussian's s.d.) that sees the flow
    as a PIV dataset does: its final window's side, windows_px[-1] / scale (2.7 mm with
    the defaults at 35 px per 3 mm bead). Wider kernels mix the upward flow above the
    intruder with the downward flow beside it; narrower ones grain the field at the
    bead scale (docs/piv.md, "Many windows on many beds")."""
    if "windows_px" not in piv.attrs or "scale" not in piv.attrs:
        raise IntrudemError("compare: the PIV fields do not give their windows and scale "
                            "(windows_px, scale); give the kernel width (--w)")
    return float(np.atleast_1d(piv.attrs["windows_px"])[-1]) / float(piv.attrs["scale"])


FIELD_MARKS = {"piv": ("windows_px", "PIV fields (made by intrudem piv)"),
               "cg": ("kernel", "coarse-grained fields (made by intrudem cg)")}


def check_fields(ds, path, kind: str) -> None:
    """IntrudemError unless the Dataset read from `path` holds fields of `kind`, 'piv'
    or 'cg', told by an attribute each writes (the other's file given by mistake, or the
    two swapped, would otherwise be compared)."""
    mark, what = FIELD_MARKS[kind]
    if mark not in ds.attrs:
        raise IntrudemError(f"{path}: not {what}")


def fields_for_piv(piv, whole, velocity: str = "pair", *, w=None, dx=None,
                   progress=None):
    """The coarse graining that compares like for like with a PIV dataset of images
    `intrudem render` drew from the open run `whole` (`source_run`, `source_frames`,
    checked by `source_frames`). The same frames, in the intruder frame for
    a camera that follows the intruder (else the lab frame), on the default domain,
    spacing dx [m] and kernel width w [m], by default `piv_kernel_width`. velocity
    'pair' coarse-grains each image pair's displacements over its interval, at its
    middle time (what PIV measures); 'instant' the velocities at the frames. No
    stresses."""
    if velocity not in ("pair", "instant"):
        raise IntrudemError(f"compare: velocity must be 'pair' or 'instant', got "
                            f"{velocity!r}")
    r = source_frames(piv, whole)
    frame = "intruder" if _moving_camera(piv) else "lab"
    cg = CoarseGraining(r.config.particles.d_mean, default_domain(r, frame),
                        w=piv_kernel_width(piv) if w is None else w, dx=dx, frame=frame)
    picked = range(r.n_frames - 1) if velocity == "pair" else range(r.n_frames)
    return fields_from_run(r, cg, picked, stresses=False, velocity=velocity,
                           progress=progress)


def non_affine(position, displacement, sigma: float, box=None) -> float:
    """The beads' non-affine displacement, RMS per component, over those whose position
    (N, 2) lies in box (x0, x1, y0, y1) (default all); units of displacement (N, 2). A
    bead's is its displacement less the affine fit to its neighbours' (weighted least
    squares, Gaussian weights of s.d. sigma cut at 3 sigma, the bead left out, as in
    Falk and Langer's D2_min), taken at the bead and scaled by the fit's own noise: zero
    for any linear field, j for independent jitters of s.d. j. Beads with under three
    neighbours are left out."""
    from scipy.spatial import cKDTree  # local: scipy.spatial is slow to import

    tree = cKDTree(position)
    near = tree.sparse_distance_matrix(tree, 3 * sigma, output_type="coo_matrix")
    other = near.row != near.col  # the bead itself comes with distance 0: left out
    i, j = near.row[other], near.col[other]
    w = np.exp(-0.5 * (near.data[other] / sigma) ** 2)
    n = len(position)
    # the weighted normal equations of u_j = a + B (x_j - x_i) about each bead i
    # (pairs, 3), offsets in units of sigma: a well-scaled system
    basis = np.column_stack([np.ones(len(i)), (position[j] - position[i]) / sigma])
    outer = basis[:, :, None] * basis[:, None, :]
    gram, spread = np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    moment = np.zeros((n, 3, 2))
    np.add.at(gram, i, w[:, None, None] * outer)
    np.add.at(spread, i, (w * w)[:, None, None] * outer)
    np.add.at(moment, i, w[:, None, None] * basis[:, :, None] * displacement[j][:, None, :])
    count = np.bincount(i, minlength=n)
    ok = count >= 3
    ok[ok] = np.abs(np.linalg.det(gram[ok])) > 1e-9 * np.einsum("kii->k", gram[ok]) ** 3
    if box is not None:
        x, y = position.T
        ok &= (x >= box[0]) & (x <= box[1]) & (y >= box[2]) & (y <= box[3])
    if not ok.any():
        return float("nan")
    inverse = np.linalg.inv(gram[ok])
    fit = (inverse @ moment[ok])[:, 0, :]  # a: the fit at the bead
    # the fit's own noise: for independent jitters the residual's variance is j^2 (1 +
    # h), h = (G^-1 S G^-1)_00 of the weighted least squares; divided out, so that
    # jitters of s.d. j read j
    h = (inverse @ spread[ok] @ inverse)[:, 0, 0]
    rest2 = (displacement[ok] - fit) ** 2 / (1.0 + h)[:, None]
    return float(np.sqrt(np.mean(rest2)))


def rearrangement(piv, whole) -> np.ndarray:
    """(T,) [px]: for each PIV pair, the beads' non-affine motion between its two images,
    which PIV cannot follow: `non_affine` of their displacements [px] with sigma half the
    final PIV window, over the beads in the PIV field's region. PIV recovers the
    displacement to 0.1 px up to REARRANGEMENT_LIMIT. whole: the open run, as for
    fields_for_piv."""
    scale = float(piv.attrs["scale"])  # [px/m]
    sigma = 0.5 * piv_kernel_width(piv)  # [m]
    box = [float(piv.x.min()), float(piv.x.max()), float(piv.y.min()), float(piv.y.max())]
    moving = _moving_camera(piv)  # PIV coordinates from the intruder's centre
    r = source_frames(piv, whole)
    out = []
    for k in range(r.n_frames - 1):
        f = r.pair(k)
        u = f.velocity * (r.frame_time[k + 1] - r.frame_time[k]) * scale  # [px]
        pos = f.position - (np.array(r.intruder_motion(f)[:2]) if moving else 0.0)
        out.append(non_affine(pos, u, sigma, box))
    return np.array(out)


def _median(values) -> float | None:
    """The median of the finite `values`; None when there are none (JSON has no NaN)."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(np.median(finite)) if len(finite) else None


def pair_quality(piv, whole, phase_of=None) -> dict:
    """Each PIV pair against PIV's measured limits, JSON-able: the beads' rearrangement
    between its images [px] (`rearrangement` in the open run `whole`), and from the PIV
    dataset its valid fraction and largest displacement [px]; with phase_of (as for
    Comparison.compute) the median of each per phase and the share of pairs beyond the
    rearrangement limit."""
    per_pair = {"rearrangement [px]": rearrangement(piv, whole)}
    for name, key in (("valid_fraction", "valid_fraction [1]"),
                      ("max_displacement", "max_displacement [px]")):
        if name in piv:  # PIV fields older than these records have none
            per_pair[key] = np.asarray(piv[name].values, dtype=float)
    beyond = per_pair["rearrangement [px]"] > REARRANGEMENT_LIMIT
    out = {"median rearrangement [px]": _median(per_pair["rearrangement [px]"]),
           "rearrangement_limit [px]": REARRANGEMENT_LIMIT,
           "pairs_beyond_rearrangement_limit": int(beyond.sum()),
           "per_pair": {k: [None if not np.isfinite(x) else float(x) for x in v]
                        for k, v in per_pair.items()}}
    if phase_of is not None:
        labels = np.asarray(phase_of(piv.time.values))
        out["by_phase"] = {}
        for phase in PHASES:
            pick = labels == phase
            some = bool(pick.any())
            out["by_phase"][phase] = {
                "pairs": int(pick.sum()),
                **{f"median {k}": _median(v[pick]) for k, v in per_pair.items()},
                "share_beyond_rearrangement_limit": float(beyond[pick].mean()) if some
                else None}
    return out


def lab_velocity(ds, kind: str):
    """(vx, vy) DataArrays [m/s] of a PIV ('piv') or coarse-grained ('cg') dataset in
    the lab frame."""
    frame = ds.attrs.get("frame")
    vx, vy = ds["velocity_x"], ds["velocity_y"]
    if frame == "lab":
        return vx, vy
    moving = {"piv": ("camera", "camera_velocity"), "cg": ("intruder", "intruder_velocity")}
    expected, prefix = moving[kind]
    if frame != expected or f"{prefix}_x" not in ds.coords:
        raise IntrudemError(f"{kind.upper()} dataset: frame {frame!r} without the "
                            f"{prefix}_x/_y coordinates needed to go back to the lab frame")
    return vx + ds[f"{prefix}_x"], vy + ds[f"{prefix}_y"]


def _moving_camera(piv) -> bool:
    if "camera_velocity_x" not in piv.coords:
        return False
    return bool(np.any(np.hypot(piv.camera_velocity_x, piv.camera_velocity_y) > 0))


class Comparison:
    """Resamples a PIV and a coarse-grained dataset onto a common grid over their common
    region and measures their agreement in v*.

    thresholds (low, high): the v* zones < low, low-high and > high (docs/analysis.md,
    "Mobility zones");
    spacing [m]: of the common grid (default the coarser of the two grids)."""

    def __init__(self, thresholds: tuple[float, float] = THRESHOLDS,
                 spacing: float | None = None):
        low, high = zone_thresholds(thresholds, "compare")
        if spacing is not None:
            check_positive("compare: spacing", spacing, "m")
        self.thresholds = (low, high)
        self.spacing = spacing

    def zones(self, v_star: np.ndarray) -> dict[str, np.ndarray]:
        """Boolean maps of the three zones (NaN belongs to none; analysis.zone_masks)."""
        return zone_masks(v_star, self.thresholds)

    def compute(self, piv, cg, phase_of=None):
        """(metrics, common): metrics a JSON-able dict: `agreement` over every (time, y,
        x) point, the same for the time-mean maps under time_mean, the RMS per time, the
        grid and times used; with phase_of (times (T,) [s] -> labels (T,), e.g.
        `phases_of_run`), the same per phase under by_phase, with each time's phase;
        common an xarray.Dataset on the common grid with speed_piv, speed_cg [m/s],
        v_star_piv, v_star_cg [1] and difference = v_star_piv - v_star_cg, dims (time,
        y, x)."""
        _check_datasets(piv, cg)
        ref = _reference_speed(piv, cg)
        # velocities, not speeds, are interpolated and averaged: a PIV vector is a mean
        # displacement over its pair, and |mean v| is not the mean of |v|
        vel = {"piv": _lab_fields(piv, "piv"), "cg": _lab_fields(cg, "cg")}
        if cg.attrs.get("frame") == "intruder":
            self._check_camera_follows(piv, cg, ref)
        vel, times = self._align_times(vel["piv"], vel["cg"])
        gx, gy, h = self._common_grid(piv, cg)
        grid = {k: _resample(v, {"x": gx, "y": gy}, h) for k, v in vel.items()}
        speed = {k: np.hypot(v.vx.values, v.vy.values) for k, v in grid.items()}
        v_star = {k: s / ref for k, s in speed.items()}
        if not (np.isfinite(v_star["piv"]) & np.isfinite(v_star["cg"])).any():
            raise IntrudemError("compare: no grid point where both fields are defined")
        metrics = {**self._agreements(v_star, grid, times, ref, phase_of),
                   **self._record(piv, cg, times, ref, (gx, gy, h))}
        return metrics, _common_dataset(speed, v_star, times, gx, gy, ref, self.thresholds)

    def _common_grid(self, piv, cg):
        """(gx (nx,), gy (ny,), h) [m]: the common grid over the region both datasets
        cover, of spacing h (`spacing`, default the coarsest of the two grids' spacings);
        IntrudemError where they do not overlap."""
        x0 = max(float(piv.x.min()), float(cg.x.min()))
        x1 = min(float(piv.x.max()), float(cg.x.max()))
        y0 = max(float(piv.y.min()), float(cg.y.min()))
        y1 = min(float(piv.y.max()), float(cg.y.max()))
        if not (x1 > x0 and y1 > y0):
            raise IntrudemError(f"the PIV field (x {float(piv.x.min()):.4g} to "
                                f"{float(piv.x.max()):.4g} m) and the coarse-grained one (x "
                                f"{float(cg.x.min()):.4g} to {float(cg.x.max()):.4g} m) do "
                                "not overlap; check the PIV origin and the CG frame")
        h = self.spacing or max(_spacing(piv.x), _spacing(piv.y), _spacing(cg.x),
                                _spacing(cg.y))
        gx, gy = grid_axes("the comparison grid", (x0, x1, y0, y1), h, "a larger --spacing")
        # clipped: a node a rounding error beyond the common region would read NaN
        return np.minimum(gx, x1), np.minimum(gy, y1), h

    def _agreements(self, v_star, grid, times, ref: float, phase_of) -> dict:
        """The metrics of agreement: over every point, of the time-mean maps (time_mean),
        per phase (with phase_of, as for `compute`) and the RMS difference per time.
        v_star {"piv", "cg"}: (T, ny, nx) [1]; grid: their velocities vx, vy [m/s] on
        the common grid; times (T,) [s]; ref: the intruder speed [m/s]."""
        both = np.isfinite(v_star["piv"]) & np.isfinite(v_star["cg"])
        per_time = [self.agreement(v_star["piv"][k], v_star["cg"][k])["rms_v_star_difference"]
                    if both[k].any() else None for k in range(len(times))]
        mean = _mean_v_star(grid, ref)
        return {
            **self.agreement(v_star["piv"], v_star["cg"]),
            "time_mean": self.agreement(mean["piv"], mean["cg"]),
            **(self._by_phase(phase_of(np.asarray(times)), v_star, grid, ref)
               if phase_of is not None else {}),
            "rms_v_star_difference_per_time": per_time}

    def _record(self, piv, cg, times, ref: float, grid) -> dict:
        """The metrics' record of what was compared: the thresholds, the intruder speed
        ref [m/s], the times [s], the common grid (gx (nx,), gy (ny,), h) [m] and the
        datasets' frames."""
        gx, gy, h = grid
        return {
            "thresholds": list(self.thresholds), "intruder_speed [m/s]": ref,
            "times [s]": [float(t) for t in times],
            "grid": {"x0 [m]": float(gx[0]), "x1 [m]": float(gx[-1]),
                     "y0 [m]": float(gy[0]), "y1 [m]": float(gy[-1]), "spacing [m]": h,
                     "nx": len(gx), "ny": len(gy)},
            "frames": {"piv": piv.attrs.get("frame"), "cg": cg.attrs.get("frame"),
                       "velocities_compared_in": "lab"},
        }

    def agreement(self, a: np.ndarray, b: np.ndarray) -> dict:
        """Agreement of two v* arrays of one shape over the points where both are
        finite: RMS and mean of a - b, Pearson correlation, and per zone the
        intersection over union of the two zone maps and the area fraction of each."""
        both = np.isfinite(a) & np.isfinite(b)
        x, y = a[both], b[both]
        diff = x - y
        za, zb = self.zones(a), self.zones(b)
        iou = {}
        for z in ZONES:
            union = int(np.sum((za[z] | zb[z]) & both))
            iou[z] = int(np.sum(za[z] & zb[z] & both)) / union if union else None
        return {
            "rms_v_star_difference": float(np.sqrt(np.mean(diff ** 2))),
            "mean_v_star_difference": float(diff.mean()),
            "correlation": float(np.corrcoef(x, y)[0, 1]) if x.std() > 0 and y.std() > 0
            else None,
            "zone_iou": iou,
            "zone_fraction_piv": {z: float(np.mean(za[z][both])) for z in ZONES},
            "zone_fraction_cg": {z: float(np.mean(zb[z][both])) for z in ZONES},
            "mean_v_star_piv": float(x.mean()), "mean_v_star_cg": float(y.mean()),
            "points": int(both.sum())}

    @staticmethod
    def _check_camera_follows(piv, cg, ref):
        """Intruder-frame coordinates suit PIV only from a camera that moves with the
        intruder: at each PIV time its velocity must match the intruder's (interpolated
        between the coarse-grained times) to 5 % of V."""
        if "camera_velocity_x" not in piv.coords or "intruder_velocity_x" not in cg.coords:
            raise IntrudemError("compare: the coarse-grained fields are in the intruder's "
                                "frame, but the datasets do not say how the camera and the "
                                "intruder moved (camera_velocity_x/_y, "
                                "intruder_velocity_x/_y)")
        t_cg = np.atleast_1d(np.asarray(cg.time, dtype=float))
        t_piv = np.atleast_1d(np.asarray(piv.time, dtype=float))
        off = 0.0
        for axis in ("x", "y"):
            intr = np.atleast_1d(np.asarray(cg[f"intruder_velocity_{axis}"], dtype=float))
            cam = np.atleast_1d(np.asarray(piv[f"camera_velocity_{axis}"], dtype=float))
            off = np.hypot(off, cam - np.interp(t_piv, t_cg, intr))
        if np.max(off) > 0.05 * ref:
            raise IntrudemError(f"compare: the PIV camera does not move with the intruder "
                                f"(velocities differ by up to {np.max(off):.3g} m/s), so its "
                                "positions are not the intruder-frame coordinates of the "
                                "coarse graining; coarse-grain in the lab frame for a fixed "
                                "camera")

    def _by_phase(self, labels, v_star, grid, ref) -> dict:
        """The agreement of each phase's times, over their points and on their own
        time-mean maps, with the number of pairs of each."""
        labels = np.asarray(labels).astype(str)
        out = {}
        for phase in PHASES:
            pick = labels == phase
            if not pick.any():
                out[phase] = {"pairs": 0}
                continue
            mean = _mean_v_star(grid, ref, pick)
            out[phase] = {"pairs": int(pick.sum()),
                          **self.agreement(v_star["piv"][pick], v_star["cg"][pick]),
                          "time_mean": self.agreement(mean["piv"], mean["cg"])}
        return {"by_phase": out, "phase [per time]": list(labels)}

    @staticmethod
    def _align_times(piv, cg):
        """Both velocity fields at common times: the coarse-grained one interpolated in
        time to the PIV times inside its span (pair middles fall between frames); time
        means of both when either has a single time."""
        if len(piv.time) == 1 or len(cg.time) == 1:
            t = float(piv.time.mean())
            return {"piv": piv.mean("time").expand_dims(time=[t]),
                    "cg": cg.mean("time").expand_dims(time=[t])}, [t]
        t0, t1 = float(cg.time.min()), float(cg.time.max())
        keep = (piv.time >= t0 - 1e-9) & (piv.time <= t1 + 1e-9)
        if not bool(keep.any()):
            raise IntrudemError(f"compare: the PIV times ({float(piv.time.min()):.4g} to "
                                f"{float(piv.time.max()):.4g} s) fall outside the "
                                f"coarse-grained ones ({t0:.4g} to {t1:.4g} s)")
        piv = piv.sel(time=keep)
        cg = cg.interp(time=piv.time.values)
        return {"piv": piv, "cg": cg}, [float(t) for t in piv.time.values]


def _check_datasets(piv, cg) -> None:
    """Both datasets have velocity_x, velocity_y on (y, x), and a moving camera's PIV
    is not compared with lab-frame coarse graining; IntrudemError otherwise."""
    for name, ds in (("PIV", piv), ("CG", cg)):
        missing = [v for v in ("velocity_x", "velocity_y") if v not in ds]
        if missing or "x" not in ds.dims or "y" not in ds.dims:
            raise IntrudemError(f"{name} dataset: needs velocity_x, velocity_y on (y, x)")
    if cg.attrs.get("frame") == "lab" and _moving_camera(piv):
        raise IntrudemError("the PIV camera moves but the coarse-grained fields are in "
                            "the lab frame; coarse-grain in the intruder frame "
                            "(intrudem cg RUN --frame intruder)")


def _reference_speed(piv, cg) -> float:
    """V [m/s] of v*: the coarse-grained dataset's intruder_speed, else the PIV one's;
    IntrudemError when neither gives a positive one."""
    ref = cg.attrs.get("intruder_speed")
    if not is_positive(ref):
        ref = piv.attrs.get("intruder_speed")
    if not is_positive(ref):
        raise IntrudemError("compare: neither dataset gives the intruder speed for v*")
    return float(ref)


def _lab_fields(ds, kind: str):
    """An xarray.Dataset of vx, vy [m/s] in the lab frame (`lab_velocity`) with dims
    (time, y, x); a dataset without times gets one, time 0."""
    import xarray as xr  # local: xarray (with pandas) is slow to import

    vx, vy = lab_velocity(ds, kind)
    v = xr.Dataset({"vx": vx, "vy": vy})
    v = v.transpose(*[d for d in ("time", "y", "x") if d in ds.dims])
    return v if "time" in ds.dims else v.expand_dims(time=[0.0])


def _mean_v_star(grid, ref: float, pick=slice(None)) -> dict:
    """{"piv", "cg"}: v* (ny, nx) [1] of the time-mean velocity, |mean V| / ref (ref
    [m/s]), over the times `pick` (default all) of grid's vx, vy (T, ny, nx) [m/s]."""
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns stay NaN
        return {k: np.hypot(np.nanmean(v.vx.values[pick], axis=0),
                            np.nanmean(v.vy.values[pick], axis=0)) / ref
                for k, v in grid.items()}


def _common_dataset(speed, v_star, times, gx, gy, ref: float, thresholds):
    """The common grid's xarray.Dataset (time, y, x): speed_piv, speed_cg [m/s] and
    v_star_piv, v_star_cg [1] (from speed, v_star {"piv", "cg"}: (T, ny, nx)) and their
    difference, at times (T,) [s] on gx (nx,), gy (ny,) [m]; ref [m/s]."""
    import xarray as xr  # local: xarray (with pandas) is slow to import

    dims = ("time", "y", "x")
    return xr.Dataset(
        {"speed_piv": (dims, speed["piv"], {"units": "m/s"}),
         "speed_cg": (dims, speed["cg"], {"units": "m/s"}),
         "v_star_piv": (dims, v_star["piv"], {"units": "1"}),
         "v_star_cg": (dims, v_star["cg"], {"units": "1"}),
         "difference": (dims, v_star["piv"] - v_star["cg"],
                        {"units": "1", "long_name": "v*_PIV - v*_CG"})},
        coords={"time": ("time", np.asarray(times), {"units": "s"}),
                "y": ("y", gy, {"units": "m"}), "x": ("x", gx, {"units": "m"})},
        attrs={"intruder_speed": ref, "thresholds": np.array(thresholds),
               "velocity_frame": "lab", "lengths_units": "m"})


def _resample(v, nodes: dict, h: float):

    """v on the common grid's nodes {dim: (n,) [m]}: along a dimension whose nodes are
    its own (to 1e-6 of the spacing h) its values as they are, along any other linear
    interpolation. Interpolating at a node that rounding puts a hair off would spread a
    masked (NaN) neighbour onto it."""
    for dim, g in nodes.items():
        try:
            v = v.sel({dim: g}, method="nearest", tolerance=1e-6 * h).assign_coords(
                {dim: g})
        except KeyError:  # not its nodes
            v = v.interp({dim: g})
    return v


def _spacing(coord) -> float:
    v = np.asarray(coord, dtype=float)
    return float(np.median(np.diff(v))) if len(v) > 1 else 0.0


def write_comparison(out, metrics: dict, common) -> list:
    """Write a Comparison's results to the folder `out` (created): metrics.json (atomic),
    common_grid.nc and the speed maps; returns the figure paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with replacing(out / "metrics.json") as tmp:
        tmp.write_text(json.dumps(metrics, indent=2))
    write_netcdf(common, out / "common_grid.nc")
    return plot_comparison(common, metrics, out / "speed_maps")

