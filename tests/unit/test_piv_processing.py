"""PIV (OpenPIV through intrudem.piv), the synthetic camera and the comparison.

Known displacement fields are imposed on synthetic particle images (the camera drawing
small dots, 1 px per metre so that metres are pixels) and on rendered beds of beads; the
recovered displacement must match to 0.1 px RMS away from the edges (one first-pass
window) and from masks, the accuracy usually quoted for window-deformation PIV.
"""
import math

import numpy as np
import pytest
import xarray as xr

from intrudem.errors import IntrudemError
from intrudem.piv import PIV, Camera
from intrudem.piv.camera import random_packing
from intrudem.piv.compare import Comparison, lab_velocity, non_affine
from intrudem.piv.process import MASKED

TOL_PX = 0.1  # RMS displacement error [px]


def dots(width, height, density=0.015, seed=1):
    """Random dot centres [px] covering the image and a margin."""
    rng = np.random.default_rng(seed)
    n = int(density * (width + 40) * (height + 40))
    return rng.uniform(-20, 1, (n, 2)) + rng.uniform(0, 1, (n, 2)) * [width + 20, height + 20]


def pair(points, displacement, diameter, cam, corner=(0.0, 0.0)):
    """Images before and after: each particle moves by displacement(midpoint), split
    half before and half after its midpoint, so the truth at a point is the field there."""
    u = displacement(points)
    d = np.full(len(points), diameter) if np.isscalar(diameter) else diameter
    return (cam.image(points - u / 2, d, corner, index=0),
            cam.image(points + u / 2, d, corner, index=1))


def rms_error(ds, truth, keep):
    """RMS of |measured - true| displacement [px] at the nodes where keep(X, Y)."""
    X, Y = np.meshgrid(ds.x.values, ds.y.values)
    t = truth(np.column_stack([X.ravel(), Y.ravel()])).reshape(*X.shape, 2)
    e2 = (ds.displacement_x[0].values - t[..., 0]) ** 2 \
        + (ds.displacement_y[0].values - t[..., 1]) ** 2
    inside = keep(X, Y)
    assert inside.sum() > 50
    return float(np.sqrt(np.mean(e2[inside])))


W, H = 448, 384
C = np.array([W / 2, H / 2])
FIELDS = {
    "uniform shift": lambda p: np.broadcast_to([2.3, -1.4], p.shape),
    # solid rotation at 0.02 rad per frame, counter-clockwise (y up): u = omega x r
    "solid rotation": lambda p: 0.02 * np.column_stack([-(p[:, 1] - C[1]), p[:, 0] - C[0]]),
    "simple shear": lambda p: np.column_stack([0.02 * (p[:, 1] - C[1]), 0 * p[:, 0]]),
}


@pytest.mark.parametrize("name", FIELDS)
def test_known_displacement_fields_are_recovered(name):
    cam = Camera(1.0, (W, H), noise=0.02)  # 1 px per m: lab coordinates are pixels
    a, b = pair(dots(W, H), FIELDS[name], 4.0, cam)
    ds = PIV(scale=1.0, dt=1.0).compute([a, b], workers=1)
    away = lambda X, Y: (X > 64) & (X < W - 64) & (Y > 64) & (Y < H - 64)  # noqa: E731
    assert rms_error(ds, FIELDS[name], away) < TOL_PX
    assert float((ds.flag == 0).mean()) > 0.95


def test_coordinates_roi_origin_and_y_up():
    """Only the particles above lab y = 150 px move (+2 px in x). With a crop (ROI), an
    origin and an image height that is not a multiple of the grid step (where OpenPIV's
    own y reversal would misplace the rows), the moving band must sit at y > 150 px in
    the output's coordinates."""
    width, height = 400, 330
    cam = Camera(1.0, (width, height), noise=0.01)
    p = dots(width, height)
    step = 150.0
    move = lambda q: np.column_stack([2.0 * (q[:, 1] > step), 0 * q[:, 0]])  # noqa: E731
    a, b = pair(p, move, 4.0, cam)
    scale, origin = 1000.0, (100.0, 300.0)  # 1000 px/m; (0, 0) m at column 100, row 300
    roi = (40, 360, 20, 310)
    ds = PIV(scale=scale, dt=0.5, roi=roi, origin=origin, frame="camera").compute(
        [a, b], workers=1)
    # lab y [px] of a node = image height - its row; row = origin row - y_out * scale
    y_lab = height - (origin[1] - ds.y.values * scale)
    x_col = origin[0] + ds.x.values * scale
    assert ds.y.values[0] < ds.y.values[-1]  # y up
    assert x_col.min() >= roi[0] and x_col.max() <= roi[1]
    assert (height - y_lab).min() >= roi[2] and (height - y_lab).max() <= roi[3]
    u = ds.displacement_x[0].values.mean(axis=1)
    assert np.all(np.abs(u[y_lab > step + 20] - 2.0) < 0.1)
    assert np.all(np.abs(u[y_lab < step - 20]) < 0.1)
    # velocity: 2 px / (1000 px/m * 0.5 s) = 4 mm/s where the band moves
    vx = ds.velocity_x[0].values.mean(axis=1)
    assert np.allclose(vx[y_lab > step + 20], 4e-3, rtol=0.05)


def test_rendered_rigid_translation_of_a_bed():
    scale = 35 / 3e-3  # 35 px per 3 mm bead
    cam = Camera(scale, (512, 448))
    pos, d = random_packing(512 / scale, 448 / scale)
    shift = np.array([1.3, -0.6])  # [px]
    a, b = pair(pos, lambda p: np.broadcast_to(shift / scale, p.shape), d, cam)
    ds = PIV(scale=scale, dt=1.0).compute([a, b], workers=1)
    margin = 64 / scale
    away = lambda X, Y: ((X > margin) & (X < 512 / scale - margin)  # noqa: E731
                         & (Y > margin) & (Y < 448 / scale - margin))
    assert rms_error(ds, lambda p: np.broadcast_to(shift, p.shape), away) < TOL_PX
    # the pair's quality: its largest displacement is the shift's, far within the limit
    # (28 px for 64 px first windows, benchmarks/piv_limits.py), most nodes valid
    assert ds.attrs["displacement_limit_px"] == pytest.approx(28.0)
    assert float(ds.max_displacement[0]) == pytest.approx(np.hypot(*shift), abs=0.3)
    assert not bool(ds.beyond_limit.any()) and float(ds.valid_fraction[0]) > 0.9


def test_the_pair_quality_shows_a_displacement_beyond_the_limit():
    """Dots shifted by 5 and 7.5 px, windows 16 then 8 px (limit 7 px): at 5 px PIV
    measures the shift (median 5 px to 0.1), flags no node and keeps most nodes valid;
    at 7.5 px, beyond the limit, it fails, and the pair's valid fraction says so (below
    one half)."""
    pts = dots(128, 128)
    cam = Camera(1.0, (128, 128))
    quality = {}
    for shift in (5.0, 7.5):
        a = cam.image(pts - [shift / 2, 0.0], np.full(len(pts), 4.0), (0, 0), index=0)
        b = cam.image(pts + [shift / 2, 0.0], np.full(len(pts), 4.0), (0, 0), index=1)
        ds = PIV(scale=1.0, windows=(16, 8), high_pass=0.0).compute([a, b], workers=1)
        assert ds.attrs["displacement_limit_px"] == pytest.approx(7.0)
        quality[shift] = ds
    within = quality[5.0]
    assert float(np.nanmedian(within.displacement_x[0])) == pytest.approx(5.0, abs=0.1)
    assert not bool(within.beyond_limit.any()) and float(within.valid_fraction[0]) > 0.75
    assert float(quality[7.5].valid_fraction[0]) < 0.5


def test_camera_and_lab_frames_and_a_moving_mask():
    """A still bed filmed by a camera rising at 1.2 mm/s: in the camera frame the beads
    go down at 1.2 mm/s, in the lab frame they rest. A box moving with the camera is
    masked (NaN, flag 2) where it is, in both images of each pair."""
    scale, dt, vc = 35 / 3e-3, 0.05, 1.2e-3
    cam = Camera(scale, (448, 448))
    pos, d = random_packing(448 / scale, 600 / scale)
    images = [cam.image(pos, d, (0.0, k * vc * dt), index=k) for k in range(3)]
    box = (180.0, 260.0, 200.0, 240.0)
    common = dict(scale=scale, dt=dt, camera_velocity=(0.0, vc), moving_mask=box,
                  moving_mask_velocity=(0.0, vc))
    lab = PIV(frame="lab", **common).compute(images, workers=2)
    camera = PIV(frame="camera", **common).compute(images, workers=1)
    assert lab.sizes["time"] == 2
    assert np.allclose(lab.time, [0.025, 0.075])
    ok = lab.flag.values == 0
    assert abs(np.median(camera.velocity_y.values[ok]) + vc) < 0.05 * vc
    assert abs(np.median(lab.velocity_y.values[ok])) < 0.05 * vc
    assert np.allclose(lab.velocity_y.values[ok], camera.velocity_y.values[ok] + vc)
    # v* is |v| over the camera's speed; the beads rest, so v* is the noise of PIV:
    # 0.1 px of 0.7 px per frame is 0.15
    assert np.allclose(lab.v_star, lab.speed / vc, equal_nan=True)
    assert float(lab.v_star.median()) < 0.15
    masked = lab.flag.values == MASKED
    assert masked.any() and np.isnan(lab.velocity_x.values[masked]).all()
    # the masked nodes are those whose centre lies in the (fixed, here) box
    col = lab.x.values * scale
    row = 448 - lab.y.values * scale
    inside = np.outer((row > box[2]) & (row < box[3]), (col > box[0]) & (col < box[1]))
    assert np.array_equal(masked[0], inside)
    # and the comparison module takes a camera-frame field back to the lab
    vx, vy = lab_velocity(camera, "piv")
    assert np.allclose(vy.values[ok], lab.velocity_y.values[ok])


def test_invalid_parameters_are_refused():
    for bad in (dict(scale=0.0), dict(scale=1.0, windows=(48, 32)),
                dict(scale=1.0, windows=(32, 64)), dict(scale=1.0, overlap=1.0),
                dict(scale=1.0, frame="moon"), dict(scale=1.0, dt=-1.0)):
        with pytest.raises(IntrudemError):
            PIV(**bad)
    for bad in (dict(thresholds=(0.7, 0.2)), dict(thresholds=(0.0, 0.5)), dict(spacing=-1.0)):
        with pytest.raises(IntrudemError):
            Comparison(**bad)
    img = np.zeros((100, 100))
    with pytest.raises(IntrudemError, match="region of interest"):
        PIV(scale=1.0, roi=(0, 200, 0, 100)).compute([img, img], workers=1)
    with pytest.raises(IntrudemError, match="at least two"):
        PIV(scale=1.0).compute([img], workers=1)


def field(v_star, x, y, frame="lab", speed=1e-3, t=(0.0,)):
    """A dataset like the coarse-graining ones: v* along x, velocity along y."""
    vy = np.broadcast_to(v_star * speed, (len(t), len(y), len(x)))
    dims = ("time", "y", "x")
    ds = xr.Dataset({"velocity_x": (dims, np.zeros_like(vy)), "velocity_y": (dims, vy)},
                    coords={"time": list(t), "y": y, "x": x})
    ds.attrs.update(frame=frame, intruder_speed=speed)
    return ds


def test_comparison_metrics_on_known_fields():
    x1, y1 = np.linspace(0, 0.04, 41), np.linspace(0, 0.03, 31)  # 1 mm
    x2, y2 = np.linspace(-0.01, 0.045, 221), np.linspace(0.005, 0.04, 141)  # 0.25 mm
    ramp = lambda x: np.clip(x / 0.045, 0, 1)  # noqa: E731  v* rising along x
    cmp = Comparison()
    same, common = cmp.compute(field(ramp(x1), x1, y1), field(ramp(x2), x2, y2))
    assert same["rms_v_star_difference"] < 1e-9 and same["correlation"] > 0.999999
    assert all(v == 1.0 for v in same["zone_iou"].values())
    g = same["grid"]  # the common region and the coarser spacing
    assert math.isclose(g["x0 [m]"], 0.0) and math.isclose(g["y0 [m]"], 0.005)
    assert math.isclose(g["x1 [m]"], 0.04) and math.isclose(g["spacing [m]"], 1e-3)
    assert g["nx"] == 41 and g["ny"] == 26
    # a constant offset of 0.1 in v*: RMS 0.1, perfect correlation, zones that move
    off, _ = cmp.compute(field(ramp(x1) + 0.1, x1, y1), field(ramp(x2), x2, y2))
    assert math.isclose(off["rms_v_star_difference"], 0.1, rel_tol=1e-6)
    assert off["correlation"] > 0.999999
    # on the 1 mm grid from x = 0 to 40 mm: v* < 0.25 at x <= 6 mm with the offset
    # (7 nodes) and x <= 11 mm without (12); v* > 0.75 at x >= 30 mm and x >= 34 mm
    assert math.isclose(off["zone_iou"]["slow"], 7 / 12, rel_tol=1e-9)
    assert math.isclose(off["zone_iou"]["fast"], 7 / 11, rel_tol=1e-9)
    # a camera-frame PIV field against an intruder-frame CG field: both back to the lab
    cam = field(ramp(x1) - 1.0, x1, y1, frame="camera")
    cam = cam.assign_coords(camera_velocity_x=("time", [0.0]),
                            camera_velocity_y=("time", [1e-3]))
    cg = field(ramp(x2) - 1.0, x2, y2, frame="intruder")
    cg = cg.assign_coords(intruder_velocity_x=("time", [0.0]),
                          intruder_velocity_y=("time", [1e-3]))
    moved, _ = cmp.compute(cam, cg)
    assert moved["rms_v_star_difference"] < 1e-9
    assert math.isclose(moved["mean_v_star_cg"], same["mean_v_star_cg"])
    with pytest.raises(IntrudemError, match="intruder frame"):
        cmp.compute(cam, field(ramp(x2), x2, y2))
    still = cam.assign_coords(camera_velocity_y=("time", [0.0]))  # a fixed camera
    with pytest.raises(IntrudemError, match="does not move with the intruder"):
        cmp.compute(still, cg)
    # velocities are averaged, not speeds: beads going up then down at 1 mm/s rest on
    # average, as a PIV displacement over both instants says
    rest = field(0 * x1, x1, y1)
    swing = field(np.ones_like(x2), x2, y2, t=(0.0, 1.0))
    swing["velocity_y"] = swing.velocity_y * xr.DataArray([1.0, -1.0], dims="time")
    m, _ = cmp.compute(rest, swing)
    assert m["rms_v_star_difference"] < 1e-12
    with pytest.raises(IntrudemError, match="do not overlap"):
        cmp.compute(field(ramp(x1), x1 + 1.0, y1), field(ramp(x2), x2, y2))


@pytest.mark.parametrize("suffix", [".png", ".tif", ".bmp"])
def test_image_formats_read_alike(tmp_path, suffix):
    import imageio.v3 as iio

    from intrudem.piv import image_files, read_image

    img = Camera(1.0, (96, 64)).image(dots(96, 64), np.full(len(dots(96, 64)), 4.0), (0, 0))
    for k in (10, 2, 1):  # natural order: im_1, im_2, im_10
        iio.imwrite(tmp_path / f"im_{k}{suffix}", img)
    rgb = np.repeat(img[..., None], 3, axis=2)  # a colour image is averaged to gray
    iio.imwrite(tmp_path / f"colour{suffix}", rgb)
    files = image_files(tmp_path)
    assert [p.stem for p in files] == ["colour", "im_1", "im_2", "im_10"]
    for p in files:
        assert np.array_equal(read_image(p), img.astype(float))


def test_moving_mask_follows_its_image_motion_pair_by_pair():
    """A box rising at 10 mm/s seen by a camera that rises at 0, then 5 mm/s: in the
    image it climbs 10 px over pair 0 and 5 px over pair 1 (20 000 px/m, 0.05 s)."""
    piv = PIV(scale=2e4, dt=0.05, camera_velocity=np.array([[0.0, 0.0], [0.0, 5e-3]]),
              moving_mask=(10.0, 20.0, 60.0, 70.0), moving_mask_velocity=(0.0, 1e-2))
    mask = piv.pair_mask((100, 40), 1)  # images 1 and 2: rows 50-60 and 45-55
    rows = np.nonzero(mask.any(axis=1))[0]
    assert rows.min() == 45 and rows.max() == 59
    assert np.array_equal(np.nonzero(mask.any(axis=0))[0], np.arange(10, 20))


def test_comparison_by_phase_on_known_fields():
    """Four pair times, two in loading, one in rupture, one quiet; PIV off by 0.2 in v*
    at the rupture only: the loading and quiet metrics show none of it (RMS 0 to
    1e-9), the rupture's RMS is 0.2, and all the pairs are counted once."""
    x, y = np.linspace(0, 0.04, 41), np.linspace(0, 0.03, 31)
    ramp = np.clip(x / 0.045, 0, 1)
    t = (0.0, 0.05, 0.10, 0.15)
    cg = field(ramp, x, y, t=t)
    piv = field(ramp, x, y, t=t)
    piv["velocity_y"] = piv.velocity_y + xr.DataArray([0.0, 0.0, 0.2e-3, 0.0], dims="time")
    labels = {0.0: "loading", 0.05: "loading", 0.10: "rupture", 0.15: "quiet"}
    m, _ = Comparison().compute(piv, cg, lambda times: [labels[round(s, 2)] for s in times])
    by = m["by_phase"]
    assert [by[p]["pairs"] for p in ("loading", "rupture", "quiet")] == [2, 1, 1]
    assert by["loading"]["rms_v_star_difference"] < 1e-9
    assert by["quiet"]["rms_v_star_difference"] < 1e-9
    assert math.isclose(by["rupture"]["rms_v_star_difference"], 0.2, rel_tol=1e-6)
    assert m["phase [per time]"] == ["loading", "loading", "rupture", "quiet"]


def test_non_affine_motion_of_known_fields():
    """The beads' rearrangement PIV cannot follow (compare.non_affine): zero (to 1e-12 px)
    for a rigid translation and for a uniform shear, an affine motion, and the jitter's
    s.d. j for independent random displacements of about 1000 beads (within 5 %: the
    sampling error of the RMS over 2000 components is about 2 %)."""
    pos, _ = random_packing(0.04, 0.03, seed=3)  # 2-4 mm beads [m]
    sigma = 16 / (35 / 3e-3)  # half a 32 px window at 35 px per 3 mm [m]
    inner = (0.01, 0.03, 0.008, 0.022)
    shift = np.broadcast_to([2.0, -1.0], pos.shape)
    assert non_affine(pos, shift, sigma, inner) < 1e-12
    shear = np.column_stack([5.0 * pos[:, 1] / 0.03, np.zeros(len(pos))])
    assert non_affine(pos, shift + shear, sigma) < 1e-12  # also at the edges
    assert math.isnan(non_affine(pos, shift, sigma, (1.0, 2.0, 1.0, 2.0)))  # no bead in box
    pos, _ = random_packing(0.12, 0.1, seed=3)
    j = 0.3
    for seed in (0, 1):
        jitter = np.random.default_rng(seed).normal(0.0, j, pos.shape)
        assert abs(non_affine(pos, jitter, sigma) - j) < 0.05 * j


def test_a_masked_node_stays_one_node_on_the_common_grid():
    """PIV's grid (16 px at 11667 px/m, from an origin that is no round number) is the
    common grid: a masked block of 3 x 2 nodes drops exactly those 6 points, not a ring
    around them (linear interpolation a rounding error off a node would)."""
    h = 16 / (35 / 3e-3)
    x, y = -0.0456 + h * np.arange(40), -0.0192 + h * np.arange(30)
    piv = field(np.full(len(x), 0.5), x, y)
    vy = piv.velocity_y.values.copy()
    vy[0, 10:12, 20:23] = np.nan
    piv["velocity_y"] = (piv.velocity_y.dims, vy)
    fine_x, fine_y = np.linspace(-0.05, 0.02, 281), np.linspace(-0.025, 0.025, 201)
    m, common = Comparison().compute(piv, field(np.full(len(fine_x), 0.5), fine_x, fine_y))
    assert m["grid"]["nx"] == len(x) and m["grid"]["ny"] == len(y)
    assert m["points"] == len(x) * len(y) - 6
    assert int(np.isnan(common.v_star_piv).sum()) == 6
