"""Experiment folders: experiment.toml, the force log and the images read and checked, the
tare and the drag series, and the analyses of a run applied to measured data."""
import functools

import numpy as np
import pytest
import tomli_w

from intrudem.analysis import DragEvents
from intrudem.errors import IntrudemError
from intrudem.experiment import open_experiment, read_force_log, write_force_log
from intrudem.experiment.schema import EXPERIMENT_FILE, ExperimentConfig, template
from intrudem.piv.camera import Camera, random_packing

from support import saw_tooth

V, DEPTH, H0, RATE, START = 1.2e-3, 0.049, 0.01, 200.0, 1.0


def config(**sections):
    data = {"name": "test",
            "cell": {"width": 0.1, "depth": 0.05, "fill_height": 0.06},
            "intruder": {"length": 0.01, "depth": DEPTH, "thickness": 0.002,
                         "start_height": H0, "velocity": V},
            "force": {"file": "force.csv", "sampling_rate": RATE, "range": 250.0,
                      "motion_start": START, "tare": "before_motion", "tare_window": 0.5}}
    for name, values in sections.items():
        if values is None:
            data.pop(name, None)
        else:
            data.setdefault(name, {}).update(values)
    return data


def folder(tmp_path, force, t=None, data=None, csv=None):
    """An experiment folder with the log time t [s], force [N] (or the CSV text)."""
    (tmp_path / EXPERIMENT_FILE).write_text(tomli_w.dumps(data or config()))
    if csv is not None:
        (tmp_path / "force.csv").write_text(csv)
    else:
        write_force_log(tmp_path / "force.csv", t, force)
    return tmp_path


def test_template_is_a_valid_experiment():
    import tomllib

    cfg = ExperimentConfig.model_validate(tomllib.loads(template()))
    assert cfg.intruder.depth == 0.049 and cfg.camera.interval == 0.05


def test_saw_tooth_log_gives_its_events_in_newtons_per_metre(tmp_path):
    """A log built from a known saw-tooth per unit depth (rises of 40 N/m, drops every
    1 mm), times the depth plus a tare load of 3 N, gives back the drops beyond the
    first local-mean window at their heights to within 1.5 blocks of travel (a block: 10 ms = 12 um) and the mean per unit depth
    to 1e-9 relative."""
    t = np.arange(0.0, START + 20.0, 1.0 / RATE)
    h = H0 + V * np.clip(t - START, 0.0, None)
    events = H0 + 1e-3 * np.arange(1, 20) + 0.3e-3
    drag = np.where(t >= START, saw_tooth(events, h), 0.0)
    exp = open_experiment(folder(tmp_path, DEPTH * drag + 3.0, t))
    assert np.allclose(exp.tare, 3.0, rtol=1e-9)
    hh, ff = exp.drag_series(0.01)
    d = DragEvents(fraction=0.2).compute(hh, ff, d_mean=3e-3, velocity=V)
    found = np.asarray(d.events["height"])
    # DragEvents looks for drops from one local-mean window (3 mm) above the start
    inside = events[(events > hh[0] + 3e-3) & (events < hh[-1] - 1e-3)]
    assert len(found) == len(inside)
    # a peak is the block before the drop: its centre lies up to 1.5 blocks below it
    assert np.max(np.abs(found - inside)) <= 1.5 * V * 0.01
    assert d.summary["event_spacing"] == pytest.approx(1e-3, rel=0.02)
    moving = (t >= START) & (h - 0.001 < 0.06)
    n = (moving.sum() // 2) * 2  # whole blocks of 2 samples
    assert ff.mean() == pytest.approx(drag[moving][:n].mean(), rel=1e-9)


def test_linear_drift_is_removed_by_the_tare_before_and_after(tmp_path):
    """A constant 50 N/m under a drift of 0.01 N/s: 'before_motion' leaves the drift
    (its mean error at the middle of the pull: 0.01 N/s x ~20 s / depth), 'before_and_after'
    removes it to 1e-9 N/m."""
    t = np.arange(0.0, START + 50.0, 1.0 / RATE)
    h = H0 + V * np.clip(t - START, 0.0, None)
    inbed = (t >= START) & (h - 0.001 < 0.06)  # the plate's bottom below the surface
    force = DEPTH * np.where(inbed, 50.0, 0.0) + 1.0 + 0.01 * t
    data = config(force={"tare": "before_and_after"})
    after = open_experiment(folder(tmp_path, force, t, data))
    assert np.allclose(after.drag_series()[1], 50.0, atol=1e-9)
    (tmp_path / EXPERIMENT_FILE).write_text(tomli_w.dumps(config()))
    before = open_experiment(tmp_path)
    assert before.drag_series()[1].mean() - 50.0 > 0.1 / DEPTH


def test_position_column_gives_the_height(tmp_path):
    """H = H0 + (position - its value at the motion's start), whatever the velocity."""
    t = np.arange(0.0, 5.0, 1.0 / RATE)
    pos = 0.07 + 2e-3 * np.clip(t - START, 0.0, None) ** 2
    (tmp_path / EXPERIMENT_FILE).write_text(tomli_w.dumps(config()))
    write_force_log(tmp_path / "force.csv", t, np.ones_like(t), pos)
    exp = open_experiment(tmp_path)
    assert exp.height_at(3.0) == pytest.approx(H0 + 2e-3 * 4.0, rel=1e-12)
    assert exp.force.H.attrs["units"] == "m" and exp.force.attrs["units"] == "N/m"


def test_units_in_the_header_are_converted(tmp_path):
    csv = "time [ms],force [daN]\n" + "\n".join(f"{k * 5},{0.1 * k}" for k in range(800))
    (tmp_path / "force.csv").write_text(csv)
    log = read_force_log(tmp_path / "force.csv")
    assert log.time[2] == pytest.approx(0.010) and log.force[3] == pytest.approx(3.0)


GOOD = "time [s],force [N]\n0.0,1.0\n0.005,1.1\n0.010,1.2\n"


@pytest.mark.parametrize("csv, words", [
    ("time [s],load [N]\n0,1\n1,2\n", "line 1: unknown column 'load [N]'"),
    ("time [s]\n0\n1\n", "line 1: no 'force' column"),
    ("time,force [N]\n0,1\n1,2\n", "line 1: column 'time' has no unit"),
    ("time [h],force [N]\n0,1\n1,2\n", "line 1: unit [h] of 'time'"),
    ("time [s],force [N]\n0,1\n0.005,\n0.01,2\n", "line 3: force '' is not a finite"),
    ("time [s],force [N]\n0,1\n0.005,nan\n0.01,2\n", "line 3: force 'nan'"),
    ("time [s],force [N]\n0,1\n0.005,1\n0.005,2\n", "line 4: time 0.005 s does not "
     "increase"),
    ("time [s],force [N]\n0,1\n0.005,300\n", "line 3: force 300 N is beyond the "
     "sensor's range of 250 N"),
    ("time [s],force [N]\n0,1\n0.005\n", "line 3: 1 cells, the header has 2"),
])
def test_bad_force_logs_are_one_line_naming_file_and_line(tmp_path, csv, words):
    (tmp_path / "force.csv").write_text(csv)
    with pytest.raises(IntrudemError) as err:
        read_force_log(tmp_path / "force.csv", 250.0)
    assert str(err.value).startswith(str(tmp_path / "force.csv") + ": ")
    assert words in str(err.value) and "\n" not in str(err.value)


def test_unknown_key_in_experiment_toml(tmp_path):
    data = config(intruder={"speed": 1e-3})
    with pytest.raises(IntrudemError, match=r"experiment.toml: unknown key "
                       r"'intruder.speed'"):
        open_experiment(folder(tmp_path, None, data=data, csv=GOOD))


@pytest.mark.parametrize("change, words", [
    ({"force": {"motion_start": 9.0}}, "force.motion_start = 9.0 s is not inside the log"),
    ({"force": {"sampling_rate": 50.0}}, "force.sampling_rate = 50 Hz"),
    ({"intruder": {"start_height": 0.07}}, "not below the bed's surface"),
])
def test_inconsistent_experiment_is_refused(tmp_path, change, words):
    t = np.arange(0.0, 3.0, 1.0 / RATE)
    with pytest.raises(IntrudemError, match=words):
        open_experiment(folder(tmp_path, np.ones_like(t), t, config(**change)))


# ---------------------------------------------------------------- images
SCALE = 2000.0  # [px/m]: 6 px per 3 mm bead


@functools.lru_cache
def packing(seed):
    return random_packing(0.12, 0.12, d_min=2.5e-3, d_max=3.5e-3, seed=seed, tries=20)


def bead_images(path, shifts, size=(192, 192), seed=1):
    """Images of one random packing shifted up by shifts [px] (one per image)."""
    import imageio.v3 as iio

    pos, d = packing(seed)
    cam = Camera(SCALE, size, noise=0.01, seed=seed)
    path.mkdir()
    for k, s in enumerate(shifts):
        img = cam.image(pos + [0.0, s / SCALE], d, corner=(0.01, 0.01), index=k)
        iio.imwrite(path / f"img_{k:03d}.png", img)
    return path


def camera_folder(tmp_path, shifts, camera, **kw):
    t = np.arange(0.0, 4.0, 1.0 / RATE)
    data = config(camera={"interval": 0.05, "first_image": 1.5, "scale": SCALE,
                          "origin": [96.0, 96.0], "follows_intruder": False, **camera})
    folder(tmp_path, np.ones_like(t), t, data)
    bead_images(tmp_path / "images", shifts, **kw)
    return tmp_path


@pytest.mark.parametrize("dropped, words", [
    ([3, 3], "want distinct indices >= 1"),
    ([0], "want distinct indices >= 1"),
    ([3, 50], r"camera.dropped lists \[50\], after the last image \(index 4\)"),
])
def test_dropped_images_must_be_gaps_of_the_sequence(tmp_path, dropped, words):
    """The images lost are gaps inside the numbering: listed twice, the first image, or
    past the last one, the list is refused (not counted as images lost)."""
    root = camera_folder(tmp_path, [0.0, 1.0, 2.0, 3.0, 4.0], {"dropped": dropped})
    (root / "images" / "img_003.png").unlink()
    with pytest.raises(IntrudemError, match=words):
        open_experiment(root)


def test_rigid_motion_gives_the_known_v_star(tmp_path):
    """Beads moving up rigidly 2 px per image under a fixed camera: v_y = 2 px / (scale x
    0.05 s) = 0.02 m/s, v* = v / V = 16.7 at every valid vector, to 2 %; a dropped image
    (declared) splits the sequence and no pair spans it."""
    shifts = [2.0 * k for k in range(8)]
    root = camera_folder(tmp_path, shifts, {"dropped": [3]})
    (root / "images" / "img_003.png").unlink()
    exp = open_experiment(root)
    assert exp.image_index.tolist() == [0, 1, 2, 4, 5, 6, 7]
    ds = exp.piv(workers=1, windows=(32, 16))
    assert ds.sizes["time"] == 5  # pairs 0-1, 1-2, 4-5, 5-6, 6-7
    valid = ds.flag.values == 0
    vy = ds.velocity_y.values[valid]
    assert np.median(vy) == pytest.approx(2.0 / SCALE / 0.05, rel=0.02)
    assert np.median(ds.v_star.values[valid]) == pytest.approx(0.02 / V, rel=0.02)
    assert np.allclose(ds.time.values, 1.5 + 0.05 * np.array([0.5, 1.5, 4.5, 5.5, 6.5]))


def test_following_camera_adds_its_velocity_back(tmp_path):
    """Beads moving with a camera that follows the intruder look still in the images:
    in the lab they move at V, v* = 1 to 2 %."""
    root = camera_folder(tmp_path, [0.0] * 6, {"follows_intruder": True,
                                                "first_image": 1.2})
    ds = open_experiment(root).piv(workers=1, windows=(32, 16))
    valid = ds.flag.values == 0
    assert np.median(ds.v_star.values[valid]) == pytest.approx(1.0, rel=0.02)


@pytest.mark.parametrize("problem, words", [
    ("gap", "a gap in the numbering"),
    ("size", "100 x 100 px, but img_000.png is 192 x 192 px"),
    ("roi", "camera.roi [0, 400, 0, 100] is outside the 192 x 192 px images"),
    ("calibration", "camera.roi columns 0-190 px are x = "),
])
def test_bad_images_are_one_line(tmp_path, problem, words):
    import imageio.v3 as iio

    camera = {"roi": [0, 400, 0, 100]} if problem == "roi" else {}
    if problem == "calibration":  # 10 px/m: the ROI spans 19 m
        camera = {"roi": [0, 190, 0, 100], "scale": 10.0}
    root = camera_folder(tmp_path, [0.0] * 5, camera)
    if problem == "gap":
        (root / "images" / "img_002.png").unlink()
    if problem == "size":
        iio.imwrite(root / "images" / "img_003.png", np.zeros((100, 100), np.uint8))
    with pytest.raises(IntrudemError) as err:
        open_experiment(root)
    assert words in str(err.value) and "\n" not in str(err.value)


# ---------------------------------------------------------------- beside an ensemble
def test_numbers_beside_an_ensemble_are_inside_or_outside_its_interval(tmp_path):
    """An ensemble.nc (the names intrudem ensemble writes) with intervals around the
    experiment's own values for two quantities, and one that excludes it: each row says
    inside or outside; a quantity the ensemble lacks has no verdict."""
    import xarray as xr

    from intrudem.report.experiment import ExperimentReport, headline
    from intrudem.report.versus import Versus

    t = np.arange(0.0, START + 20.0, 1.0 / RATE)
    h = H0 + V * np.clip(t - START, 0.0, None)
    drag = np.where(t >= START, saw_tooth(H0 + 1e-3 * np.arange(1, 20) + 0.3e-3, h), 0.0)
    exp = open_experiment(folder(tmp_path, DEPTH * drag + 3.0, t))
    rows = {q: v for q, v, *_ in headline(ExperimentReport().compute(exp))}
    mean, events = rows["mean drag force <F>"], rows["loading/rupture events"]
    quantities = ["mean drag force <F>", "loading/rupture events", "initial peak force"]
    lo = np.array([[mean - 1.0, events - 5.0, rows["initial peak force"] + 10.0]])
    hi = np.array([[mean + 1.0, events + 5.0, rows["initial peak force"] + 20.0]])
    H = np.linspace(0.01, 0.03, 21)
    ds = xr.Dataset(
        {"mean": (("point", "quantity"), 0.5 * (lo + hi)),
         "ci_low": (("point", "quantity"), lo), "ci_high": (("point", "quantity"), hi),
         "n": (("point", "quantity"), np.full((1, 3), 6)),
         "drag_force_mean": (("point", "H"), np.full((1, 21), 70.0)),
         "drag_force_ci_low": (("point", "H"), np.full((1, 21), 65.0)),
         "drag_force_ci_high": (("point", "H"), np.full((1, 21), 75.0)),
         "drag_force_n": (("point", "H"), np.full((1, 21), 6)),
         "drag_force": (("member", "H"), np.full((6, 21), 70.0))},
        coords={"quantity": quantities, "unit": ("quantity", ["N/m", "count", "N/m"]),
                "H": H, "point": [0], "member_point": ("member", [0] * 6)},
        attrs={"confidence": 0.95, "interval": "t"})
    ds.to_netcdf(tmp_path / "ensemble.nc")
    result = Versus().compute(exp, tmp_path)
    verdict = {r["quantity"]: r["inside"] for r in result.rows}
    assert verdict["mean drag force <F>"] is True
    assert verdict["loading/rupture events"] is True
    assert verdict["initial peak force"] is False
    assert verdict["event spacing"] is None  # not in this ensemble
    # a sweep's folder, its ensemble where `intrudem ensemble SWEEP` writes it
    (tmp_path / "sweep" / "ensemble").mkdir(parents=True)
    ds.to_netcdf(tmp_path / "sweep" / "ensemble" / "ensemble.nc")
    again = Versus().compute(exp, tmp_path / "sweep")
    assert {r["quantity"]: r["inside"] for r in again.rows} == verdict
    Versus().write(result, tmp_path / "out")
    html = (tmp_path / "out" / "versus.html").read_text()
    assert "outside" in html and "inside" in html


def test_curves_beside_an_ensemble_are_binned_on_its_bins(tmp_path):
    """The experiment's per-pair zone shares and per-frame beta, binned on the ensemble's
    10 mm H bins: each bin's value is the mean (shares) or median (beta) of the pairs in
    it, the ensemble's mean and interval ride along, and a curve the ensemble lacks
    (an older intrudem's) is left out."""
    import xarray as xr

    from intrudem.report.versus import _beside_ensemble, height_series
    from intrudem.analysis.zones import ZoneResult

    heights = np.array([0.012, 0.014, 0.018, 0.022, 0.027])  # [m]: bins 10-20, 20-30 mm
    share = np.array([0.1, 0.2, 0.6, 0.3, 0.5])
    zones = ZoneResult(*[share] * 6, bed_area=np.ones(5))

    class Cone:  # the per-frame part of a ConePhaseResult
        frame_heights = heights
        frame_beta_deg = np.array([20.0, 30.0, 70.0, 40.0, 99.0])
        labels = ["loading", "loading", "loading", "loading", "rupture"]

    c = np.array([0.005, 0.015, 0.025])
    ds = xr.Dataset({f"{name}_{s}": (("point", "H_bin"), np.full((1, 3), v))
                     for name in ("slow_fraction", "beta")
                     for s, v in (("mean", 0.4), ("ci_low", 0.3), ("ci_high", 0.5),
                                  ("n", 6))}, coords={"H_bin": c, "point": [0],
                                                      "member_point": ("member", [0] * 6)})
    for name in ("slow_fraction", "beta"):  # each bed's curve, as intrudem ensemble writes
        ds[name] = (("member", "H_bin"), np.full((6, 3), 0.4))
    curves = _beside_ensemble(height_series(Cone(), zones, heights), ds, 0)
    assert set(curves) == {"slow_fraction", "beta"}
    slow = curves["slow_fraction"]["binned"]
    np.testing.assert_allclose(slow["experiment"], [np.nan, 0.3, 0.4], atol=1e-12)
    np.testing.assert_allclose(slow["low"], 0.3)
    beta = curves["beta"]["binned"]["experiment"]  # the rupture frame is left out
    np.testing.assert_allclose(beta, [np.nan, 30.0, 40.0], atol=1e-12)
    # and drawn over the ensemble's mean (its beds' band from 4 beds on)
    from types import SimpleNamespace

    from intrudem.report.versus import VersusResult, _height_curves

    er = SimpleNamespace(experiment={"name": "e1"})
    result = VersusResult("ensemble", {}, er, [], curves, [], None, (ds, 0))
    paths = _height_curves(result, tmp_path / "height_curves")
    assert paths == [tmp_path / "height_curves.png"]  # PNG alone, outside vector_figures
