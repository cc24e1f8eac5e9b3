"""The workflow end to end on a small bed: preparation, run file, checkpoints, resume.

A run killed with SIGKILL at a kernel call, in the middle of a frame write or of a
checkpoint write, or stopped by Ctrl-C, must resume to results bit-identical to those of
the same run done in one go (np.array_equal, no tolerance), with no sample lost or
duplicated, and its run file must stay readable at every point.
"""
import math
import os
import signal
from pathlib import Path

import numba
import numpy as np
import pytest
import tomli_w
import xarray as xr

from intrudem import Simulation
from intrudem.config import schema as config
from intrudem.io.bed import Bed
from intrudem.io.runfile import open_run
from intrudem.config.geometry import walls_for
from intrudem.scenarios.fill import prepare

from support import SMALL, assert_identical, intrudem


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A config file and a bed prepared from it, shared by the tests of this module."""
    root = tmp_path_factory.mktemp("small")
    path = root / "small.toml"
    path.write_text(tomli_w.dumps(SMALL))
    r = intrudem("prepare", str(path), "--out", str(root / "bed.h5"))
    assert r.returncode == 0, r.stderr
    return path, root / "bed.h5"


@pytest.fixture(scope="module")
def reference(small, tmp_path_factory):
    cfg, bed = small
    out = tmp_path_factory.mktemp("ref") / "run"
    r = intrudem("run", str(cfg), "--out", str(out), "--bed", str(bed))
    assert r.returncode == 0, r.stderr
    return open_run(out)


def test_run_file_is_self_describing(reference, small):
    r = reference
    cfg = config.load(small[0])
    assert r.config == cfg and r.attrs["intrudem_version"]
    ts = r.timeseries
    n = len(ts["time"])
    dt = cfg.time_step
    steps = round(cfg.recording.interval / dt)
    # contiguous samples, one recording interval apart, no gap and no duplicate
    assert np.array_equal(np.diff(ts["step"]), np.full(n - 1, steps))
    np.testing.assert_allclose(np.diff(ts["time"]), steps * dt, rtol=1e-9)
    # the intruder moves at V from its start: H = H0 + V t exactly at the samples
    h0 = cfg.intruder_start_height
    t0 = ts["time"][0] - steps * dt
    np.testing.assert_allclose(ts["intruder_height"], h0 + 0.02 * (ts["time"] - t0),
                               rtol=0, atol=1e-12)
    assert ts["intruder_height"][-1] >= 0.012 > ts["intruder_height"][-2]
    # the bed rests on the intruder at first: it resists the pull
    assert ts["drag_force"][:5].mean() > 0
    assert isinstance(ts, xr.Dataset) and ts["drag_force"].dims == ("time",)
    for name in [*ts.data_vars, *ts.coords]:
        assert ts[name].attrs["units"] == r.units[f"timeseries/{name}"] != ""
    assert ts["drag_force"].attrs["units"] == "N/m" and ts.time.attrs["units"] == "s"
    assert config.from_toml(ts.attrs["config"]) == cfg
    # the intruder's velocity is recorded, in the time series and in each frame's row of
    # the sphero-lines (the motion chunk's velocity: V within rounding)
    np.testing.assert_allclose(ts["intruder_velocity_y"], 0.02, rtol=1e-12)
    assert np.all(ts["intruder_velocity_x"] == 0.0)
    w = r.wall_index("intruder")
    f0 = r.frame(0)
    assert r.intruder_motion(f0) == (f0.walls[w, 0], f0.intruder_height, 0.0,
                                     f0.walls[w, 7])
    ds = f0.to_dataset()  # the frame as xarray, units on every variable
    assert ds.position.dims == ("disk", "component") and ds.position.attrs["units"] == "m"
    assert ds.normal_force.dims == ("contact",) and len(ds.contact) == len(f0.contacts)
    assert np.array_equal(ds.mu_star.values, f0.contacts.mu_star) and ds.attrs["time"] == f0.time
    # frames: the first at the start, then every whole number of samples nearest to 1 mm
    # of travel (12.5 samples -> 13 here), and one at the end
    every = r.driver["frame_every"]
    assert every == 13
    np.testing.assert_allclose(np.diff(r.frame_height[:-1]), every * steps * dt * 0.02,
                               rtol=1e-9)
    assert r.frame_height[-1] == ts["intruder_height"][-1]
    f = r.frame(-1)
    assert f.position.shape == (60, 2) and len(r.diameter) == 60
    c = f.contacts
    assert len(c) > 50
    assert np.all(np.abs(c.mu_star) <= 1 + 1e-9) and np.all(c.normal_force >= 0)
    walls = np.unique(c.j[c.j < 0])
    assert {r.wall_names[-1 - w] for w in walls} <= {"left", "right", "bottom", "intruder"}


@pytest.mark.parametrize("fault", ["step:7", "frame:2", "checkpoint:4", "checkpoint:1"])
def test_sigkill_then_resume_is_bit_identical(small, reference, tmp_path, fault):
    cfg, bed = small
    out = tmp_path / "run"
    env = dict(os.environ, INTRUDEM_FAULT=fault)
    r = intrudem("run", str(cfg), "--out", str(out), "--bed", str(bed), env=env)
    assert r.returncode == -signal.SIGKILL, r.stderr
    if fault == "checkpoint:1":  # killed while creating the run file: there is none yet
        assert not (out / "run.h5").exists()
    else:
        partial = open_run(out)  # readable after the kill
        assert partial.status == "running"
        assert len(partial.timeseries["time"]) < len(reference.timeseries["time"])
    r = intrudem("resume", str(out))
    assert r.returncode == 0, r.stderr
    assert_identical(open_run(out), reference)


def _killed_at_step_7(small, out: Path) -> Path:
    """A run of the small bed killed with SIGKILL at its 7th kernel call, in OUT."""
    cfg, bed = small
    env = dict(os.environ, INTRUDEM_FAULT="step:7")
    assert intrudem("run", str(cfg), "--out", str(out), "--bed", str(bed),
                    env=env).returncode == -signal.SIGKILL
    return out


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_resume_on_more_threads_is_bit_identical(small, reference, tmp_path):
    """`resume --threads 2` continues a one-thread run on two threads (a core has become
    free): same results to the bit. A thread count numba cannot give is refused in one
    line and leaves the run file as it was."""
    out = _killed_at_step_7(small, tmp_path / "run")
    before = (out / "run.h5").read_bytes()
    r = intrudem("resume", str(out), "--threads", str(numba.config.NUMBA_NUM_THREADS + 1))
    assert r.returncode != 0 and "exceeds" in r.stderr and "Traceback" not in r.stderr
    assert (out / "run.h5").read_bytes() == before
    r = intrudem("resume", str(out), "--threads", "2")
    assert r.returncode == 0, r.stderr
    assert_identical(open_run(out), reference)


def test_a_sweep_task_resumes_on_the_threads_it_has(small, reference, tmp_path):
    """A sweep's `--threads-per-run` reaches a member continued from its checkpoint,
    capped, as a fresh start is, at the threads numba has on the worker."""
    from intrudem.sweep.cluster import pulloff_task

    out = _killed_at_step_7(small, tmp_path / "run")
    outcome = pulloff_task(str(out), None, threads=numba.config.NUMBA_NUM_THREADS + 1)
    assert outcome["start"] == "resumed" and outcome["status"] == "complete"
    assert_identical(open_run(out), reference)


def test_ctrl_c_writes_a_checkpoint_and_resumes_exactly(small, reference, tmp_path):
    cfg, bed = small
    out = tmp_path / "run"
    slow = dict(SMALL, checkpoint={"interval": 3600.0})
    path = tmp_path / "slow.toml"
    path.write_text(tomli_w.dumps(slow))
    env = dict(os.environ, INTRUDEM_FAULT="step:20:INT")  # Ctrl-C at the 20th sample
    r = intrudem("run", str(path), "--out", str(out), "--bed", str(bed), env=env)
    err = r.stderr
    p = r
    assert p.returncode == 130, err
    assert "intrudem resume" in err and "Traceback" not in err
    assert open_run(out).status == "interrupted"
    r = intrudem("resume", str(out))
    assert r.returncode == 0, r.stderr
    b = open_run(out)
    for k in reference.timeseries:
        assert np.array_equal(b.timeseries[k], reference.timeseries[k], equal_nan=True)
    assert b.n_frames == reference.n_frames


def test_info_and_refusals(small, reference, tmp_path):
    cfg, bed = small
    r = intrudem("info", str(reference.path.parent), "--json")
    assert r.returncode == 0, r.stderr
    import json
    info = json.loads(r.stdout)
    assert info["status"] == "complete" and info["progress"] == 1
    assert info["samples"] == len(reference.timeseries["time"])
    assert info["peak_drag [N/m]"] == reference.timeseries["drag_force"].max()
    # a finished run is not resumed, an existing run is not overwritten
    before = reference.path.read_bytes()
    r = intrudem("resume", str(reference.path.parent))
    assert r.returncode == 2 and "already complete" in r.stderr
    r = intrudem("run", str(cfg), "--out", str(reference.path.parent), "--bed", str(bed))
    assert r.returncode == 2 and "already holds a run" in r.stderr
    assert reference.path.read_bytes() == before
    bed_bytes = bed.read_bytes()
    r = intrudem("prepare", str(cfg), "--out", str(bed))
    assert r.returncode == 2 and "never overwritten" in r.stderr
    assert bed.read_bytes() == bed_bytes
    # a bed prepared with other particles is refused
    other = tmp_path / "other.toml"
    other.write_text(tomli_w.dumps(dict(SMALL, seed=4)))
    r = intrudem("run", str(other), "--out", str(tmp_path / "o"), "--bed", str(bed))
    assert r.returncode == 2 and "bed was prepared with another [seed]" in r.stderr
    # an incomplete (truncated) run file
    cut = tmp_path / "cut.h5"
    cut.write_bytes(before[: len(before) // 2])
    r = intrudem("info", str(cut))
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_export_vtk_of_a_run(reference, tmp_path):
    r = intrudem("export", "vtk", str(reference.path), "--out", str(tmp_path / "vtk"),
                 "--every", "3")
    assert r.returncode == 0, r.stderr
    n = len(range(0, reference.n_frames, 3))
    assert len(list((tmp_path / "vtk").glob("disks_*.vtu"))) == n
    assert (tmp_path / "vtk" / "contacts.pvd").is_file()


def test_one_bed_many_runs(small, reference, tmp_path):
    """A second speed from the same bed starts from the same state."""
    cfg, bed = small
    faster = dict(SMALL, pulloff={"velocity": 0.04, "stop_height": 0.004})
    path = tmp_path / "faster.toml"
    path.write_text(tomli_w.dumps(faster))
    r = intrudem("run", str(path), "--out", str(tmp_path / "f"), "--bed", str(bed))
    assert r.returncode == 0, r.stderr
    a, b = open_run(tmp_path / "f"), reference
    assert np.array_equal(a.frame(0).position, b.frame(0).position)
    assert a.timeseries["intruder_height"][-1] >= 0.004


def test_hopper_filling_discharges_into_the_cell_and_comes_to_rest():
    """Small hopper: every disk ends below the outlet; at rest the walls and the intruder
    carry the weight of the bed (sum of their vertical loads = M g within 1 %)."""
    cfg = config.from_dict({
        "seed": 1, "cell": {"width": 0.04, "height": 0.1}, "particles": {"count": 120},
        "contact": {"kn": 1e6}, "time": {"dt_fraction": 0.1},
        "preparation": {"outlet_height": 0.08, "top": 0.2, "settle_time": 0.5,
                        "relax_time": 1.0}})
    sim, report = prepare(cfg)
    assert report.method == "hopper" and report.clogs >= 0
    assert np.all(sim.position[:, 1] < cfg.preparation.outlet_height)
    load = sum(sim.wall_load(w.name)[1] for w in walls_for(cfg))
    weight = sim.mass.sum() * 9.81
    assert abs(-load - weight) < 0.01 * weight
    assert report.bed_top < cfg.preparation.outlet_height
    assert 0 < report.bed_height <= report.bed_top


def test_soft_filling_then_stiffening_reaches_the_stiff_bed_at_rest():
    """preparation.fill_kn: the hopper fills at k_n = 1e6 N/m, then the bed is stiffened
    to contact.kn = 1.6e7 N/m. It ends with the stiff law and the run's dt, at rest,
    carrying its weight (within 1 %), its contacts elastic at the stiff k_n (sum of
    k_n |overlap| = sum of F_n within 1 %: at rest the dashpot carries nothing), and with
    overlaps about 16 times smaller than the soft bed's (in 2D the overlap under the same
    load goes as 1/k_n; the network rearranges a little, so within 50 %)."""
    base = {"seed": 1, "cell": {"width": 0.04, "height": 0.1}, "particles": {"count": 120},
            "time": {"dt_fraction": 0.1},
            "preparation": {"outlet_height": 0.08, "top": 0.2, "settle_time": 0.5,
                            "relax_time": 1.0}}
    soft_cfg = config.from_dict(base | {"contact": {"kn": 1e6}})
    stiff_cfg = config.from_dict(base | {"contact": {"kn": 1.6e7}, "preparation": dict(
        base["preparation"], fill_kn=1e6)})
    soft, _ = prepare(soft_cfg)
    stiff, report = prepare(stiff_cfg)
    assert stiff.law == stiff_cfg.law and stiff.dt == pytest.approx(stiff_cfg.time_step)
    assert report.at_rest
    load = sum(stiff.wall_load(w.name)[1] for w in walls_for(stiff_cfg))
    weight = stiff.mass.sum() * 9.81
    assert abs(-load - weight) < 0.01 * weight
    c = stiff.contacts()
    assert np.sum(1.6e7 * -c.overlap) == pytest.approx(np.sum(c.normal_force), rel=0.01)
    ratio = np.mean(-c.overlap) / np.mean(-soft.contacts().overlap)
    assert ratio == pytest.approx(1 / 16, rel=0.5)


def test_a_fill_kn_equal_to_kn_is_a_plain_filling():
    """preparation.fill_kn = contact.kn: no stiffening stage; the bed is the plain
    filling's bit for bit (the softest level of a stiffness study is then `fast`)."""
    plain = config.from_dict(SMALL)
    same = config.from_dict(dict(SMALL, preparation=dict(
        SMALL["preparation"], fill_kn=SMALL["contact"]["kn"])))
    assert not same.soft_filling and same.fill_time_step == plain.time_step
    a, _ = prepare(plain)
    b, _ = prepare(same)
    assert a.time == b.time
    assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)


def _pull(bed_path, run_dir, **pulloff):
    from intrudem.scenarios.pulloff import PullOff

    d = dict(SMALL, pulloff=pulloff,
             recording={"interval": 0.002, "frame_every": "time", "frame_interval": 0.01})
    cfg = config.from_dict(d)
    status = PullOff.start(cfg, Bed(bed_path), run_dir).run()
    assert status == "complete"
    return cfg, open_run(run_dir)


def test_penetration_downward_stops_at_its_height(small, tmp_path):
    cfg, r = _pull(small[1], tmp_path / "down", velocity=-0.01, stop_height=0.0012)
    h = r.timeseries["intruder_height"]
    assert np.all(np.diff(h) < 0) and h[-1] <= 0.0012 < h[-2]
    np.testing.assert_allclose(np.diff(h), -0.01 * np.diff(r.timeseries["time"]), atol=1e-12)


def test_cyclic_motion_follows_the_sine_for_its_duration(small, tmp_path):
    amplitude, period = 4e-4, 0.1
    cfg, r = _pull(small[1], tmp_path / "cyc", motion="cyclic", amplitude=amplitude,
                   period=period, duration=0.1)
    ts = r.timeseries
    t0 = r.driver["t0"]
    h0 = cfg.intruder_start_height
    expected = h0 + amplitude * np.sin(2 * math.pi * (ts["time"] - t0) / period)
    # the engine moves the line along chords between samples of the trajectory taken every
    # 1000 steps (8.9 ms): chord error <= A (omega dt_chunk)^2 / 8 = 1.6e-5 m
    np.testing.assert_allclose(ts["intruder_height"], expected, rtol=0, atol=2e-5)
    assert ts["time"][-1] - t0 == pytest.approx(0.1, abs=cfg.recording.interval)


def test_truncated_or_foreign_bed_files_are_refused(small, tmp_path):
    data = small[1].read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: len(data) // 3])
    r = intrudem("run", str(small[0]), "--out", str(tmp_path / "r"), "--bed", str(cut))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "r").exists()
    r = intrudem("run", str(small[0]), "--out", str(tmp_path / "r2"), "--bed",
                 str(tmp_path / "x.h5"))
    assert r.returncode == 2 and "no such bed file" in r.stderr


def test_cg_command_writes_netcdf_with_units(reference, tmp_path):
    import xarray as xr

    out = tmp_path / "fields.nc"
    # a domain one cut-off (18 mm) beyond the walls and the bed holds all the mass
    r = intrudem("cg", str(reference.path.parent), "--out", str(out), "--frames", "0:3",
                 "--domain=-0.02,0.06,-0.02,0.04")
    assert r.returncode == 0, r.stderr
    ds = xr.open_dataset(out)
    assert dict(ds.sizes)["time"] == 3
    assert ds.density.attrs["units"] == "kg/m^2" and ds.stress_yy.attrs["units"] == "N/m"
    assert ds.x.attrs["units"] == "m" and ds.time.attrs["units"] == "s"
    np.testing.assert_allclose(ds.time.values, reference.frame_time[:3])
    mass = float(ds.density.isel(time=0).sum()) * float(ds.attrs["dx"]) ** 2
    d = reference.diameter
    assert mass == pytest.approx((2500 * np.pi * d ** 2 / 4).sum(), rel=1e-3)
    r = intrudem("cg", str(reference.path.parent), "--out", str(out), "--frames", "a:b")
    assert r.returncode == 2 and "--frames" in r.stderr
    # the pairs' displacements (PIV's like for like): stamped at the pairs' middle times,
    # no stresses
    pairs = tmp_path / "pairs.nc"
    r = intrudem("cg", str(reference.path.parent), "--out", str(pairs), "--frames", "0:3",
                 "--velocity", "pair")
    assert r.returncode == 0, r.stderr
    ds = xr.open_dataset(pairs)
    t = reference.frame_time
    np.testing.assert_allclose(ds.time.values, 0.5 * (t[:3] + t[1:4]))
    assert ds.attrs["velocity"].startswith("pair") and "stress_yy" not in ds
    r = intrudem("cg", str(reference.path.parent), "--out", str(pairs), "--velocity", "x")
    assert r.returncode == 2 and "velocity must be" in r.stderr


# ---------------------------------------------------------------- the workflow API
class _Bars:
    """A `progress` for the workflow that records what it is told."""

    def __init__(self):
        self.titles, self.closed, self.warnings, self.updates = [], [], [], 0

    def __call__(self, title):
        self.titles.append(title)
        return self

    def update(self, done, total, info, step=None):
        self.updates += 1

    def warn(self, message):
        self.warnings.append(message)

    def close(self, message=""):
        self.closed.append(message)


def _same_run(a, b):
    for k in b.timeseries:
        assert np.array_equal(a.timeseries[k], b.timeseries[k], equal_nan=True), k
    assert a.n_frames == b.n_frames
    assert np.array_equal(a.frame(-1).position, b.frame(-1).position)


def test_workflow_create_start_summary_is_the_commands_run(small, reference, tmp_path):
    """create_run + start_run (what `intrudem run --bed` calls) give the CLI's run bit for
    bit; run_summary says so; a created or finished run is not started twice."""
    import json

    from intrudem.errors import IntrudemError
    from intrudem.workflow import (create_run, free_folder, resume_run, run_summary,
                                   start_run)

    cfg = config.load(small[0])
    out = create_run(cfg, tmp_path / "api", bed=small[1])
    assert config.load(out / "config.toml") == cfg
    assert (out / "bed.h5").read_bytes() == small[1].read_bytes()
    assert not (out / "run.h5").exists()
    bars = _Bars()
    assert start_run(out, progress=bars) == "complete"
    r = open_run(out)
    _same_run(r, reference)
    assert bars.titles == [f"pull-off in {out}: V = 20 mm/s, 60 disks, "
                           f"dt = {cfg.time_step:.3g} s"]
    assert bars.updates == len(r.timeseries["time"])  # one per sample
    assert bars.closed[-1].startswith("complete: ") and (out / "drag_force.png").is_file()
    s, ref = run_summary(out), run_summary(reference.path)
    json.dumps(s)
    for key in ("status", "samples", "frames", "particles", "progress", "peak_drag [N/m]",
                "peak_height [m]", "mean_drag [N/m]", "time [s]"):
        assert s[key] == ref[key], key
    assert s["status"] == "complete" and s["progress"] == 1
    assert s["peak_drag [N/m]"] == float(np.max(reference.timeseries["drag_force"]))
    with pytest.raises(IntrudemError, match="already holds a run"):
        create_run(cfg, out)
    with pytest.raises(IntrudemError, match="started already"):
        start_run(out)
    with pytest.raises(IntrudemError, match="already complete"):
        resume_run(out)
    assert free_folder(out) == tmp_path / "api-2" and free_folder(tmp_path / "x") == \
        tmp_path / "x"


def test_workflow_resume_of_a_folder_without_bed_prepares_it(small, reference, tmp_path):
    """A run folder stopped before its pull-off (config.toml only) is done by resume_run:
    the bed prepared there is the shared bed (the filling is deterministic), the run the
    reference run."""
    from intrudem.workflow import create_run, resume_run

    out = create_run(config.load(small[0]), tmp_path / "nobed")
    assert sorted(p.name for p in out.iterdir()) == [".lock", "config.toml"]
    bars = _Bars()
    assert resume_run(out, progress=bars) == "complete"
    assert bars.titles[0] == "preparing a bed of 60 disks (rain filling)"
    assert bars.closed[0].startswith(f"bed written to {out / 'bed.h5'}")
    assert np.array_equal(Bed(out / "bed.h5").state.position, Bed(small[1]).state.position)
    _same_run(open_run(out), reference)


def _edit_stored_config(source, target, old, new):
    import shutil

    import h5py

    shutil.copyfile(source, target)
    with h5py.File(target, "a") as f:
        text = f.attrs["config"]
        assert old in text
        f.attrs["config"] = text.replace(old, new, 1)
    return target


def test_a_bad_stored_configuration_is_reported_as_itself(small, reference, tmp_path):
    """Not as 'incomplete bed/run file': the configuration's own one-line message."""
    from intrudem.errors import IntrudemError

    bed = _edit_stored_config(small[1], tmp_path / "bed.h5", "count = 60", "count = -60")
    with pytest.raises(IntrudemError) as err:
        Bed(bed)
    assert "(stored configuration): particles.count: Input should be greater than 0" in \
        str(err.value) and "incomplete" not in str(err.value)
    run = _edit_stored_config(reference.path, tmp_path / "run.h5", "count = 60",
                              "count = -60")
    r = intrudem("info", run)
    assert r.returncode == 2 and r.stderr.startswith("error: "), r.stderr
    assert "(configuration): particles.count: Input should be greater than 0" in r.stderr
    assert "incomplete" not in r.stderr


def test_ctrl_c_during_the_preparation_writes_no_bed(tmp_path, monkeypatch):
    """prepare_bed turns Ctrl-C into errors.Interrupted (a KeyboardInterrupt that says
    what was lost), which the CLI reports with exit 130; no bed file is left."""
    import intrudem.workflow as workflow
    from intrudem.errors import Interrupted
    from intrudem.workflow import prepare_bed

    def ctrl_c(cfg, progress=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(workflow, "prepare", ctrl_c)  # the filling, as the workflow calls it
    bars = _Bars()
    with pytest.raises(Interrupted, match="no bed was written"):
        prepare_bed(config.from_dict(SMALL), tmp_path / "beds" / "bed.h5", progress=bars)
    assert bars.titles == ["preparing a bed of 60 disks (rain filling)"]
    assert bars.closed == [""] and not (tmp_path / "beds" / "bed.h5").exists()


def test_run_file_of_intrudem_0_1_is_read(tmp_path):
    """tests/data/run_v1.h5 (format 1: no frames/walls, no intruder velocity, no rolling
    moments, engine state format 1) opens with the same API: the missing pieces are
    filled from the configuration or marked as missing (NaN), never invented."""
    from intrudem.fields.cg import CoarseGraining, fields_from_run
    from intrudem.io.netcdf import read_netcdf, write_netcdf

    data = Path(__file__).parents[1] / "data" / "run_v1.h5"
    with open_run(data) as r:
        assert r.attrs["format_version"] == 1 and r.status == "complete"
        ts = r.timeseries
        assert "intruder_velocity_y" not in ts and ts["drag_force"].attrs["units"] == "N/m"
        f = r.frame(-1)
        assert f.walls is None and len(f.contacts) > 0
        assert np.all(np.isnan(f.contacts.rolling_moment))
        x, y, vx, vy = r.intruder_motion(f)
        assert (y, vx, vy) == (f.intruder_height, 0.0, r.config.pulloff.velocity)
        sim = Simulation.from_state(r.checkpoint())  # engine state format 1
        assert np.array_equal(sim.position, f.position)
        cg = CoarseGraining(r.config.particles.d_mean, (-0.015, 0.015, -0.01, 0.02),
                            frame="intruder")
        ds = fields_from_run(r, cg, [0, r.n_frames - 1], workers=1)
    assert np.allclose(ds.intruder_velocity_y, r.config.pulloff.velocity)
    # fields: NetCDF4 now, and the NetCDF3 files of intrudem 0.1 still read
    write_netcdf(ds, tmp_path / "new.nc")
    ds.to_netcdf(tmp_path / "old.nc", engine="scipy", format="NETCDF3_64BIT")
    assert (tmp_path / "new.nc").read_bytes()[:4] == b"\x89HDF"
    for name in ("new.nc", "old.nc"):
        back = read_netcdf(tmp_path / name)
        np.testing.assert_array_equal(back.solid_fraction.values, ds.solid_fraction.values)
        assert back.solid_fraction.attrs["units"] == "1"


BURSTS = {"burst_every": 0.004, "burst_duration": 0.02, "burst_interval": 0.008}


def test_bursts_add_frames_at_the_camera_rate_and_change_nothing_else(small, reference,
                                                                       tmp_path):
    """Bursts every 4 mm of travel, 0.02 s long, a frame every 0.008 s (2 samples): the
    time series and the regular frames are the run without bursts, bit for bit; each
    burst starts at the first sample at or past its travel; a run killed within a burst
    resumes to the same file; `render --burst K` films one burst at its rate."""
    import json

    _, bed = small
    data = {**SMALL, "recording": {**SMALL["recording"], **BURSTS}}
    cfg_file = tmp_path / "bursts.toml"
    cfg_file.write_text(tomli_w.dumps(data))
    cfg = config.load(cfg_file)
    runs = {}
    for name, env in (("whole", None), ("killed", dict(os.environ, INTRUDEM_FAULT="step:33"))):
        out = tmp_path / name
        r = intrudem("run", str(cfg_file), "--out", str(out), "--bed", str(bed), env=env)
        if env:
            assert r.returncode == -signal.SIGKILL, r.stderr
            r = intrudem("resume", str(out))
        assert r.returncode == 0, r.stderr
        runs[name] = open_run(out)
    r = runs["whole"]
    assert_identical(runs["killed"], r)
    for k in reference.timeseries:
        assert np.array_equal(r.timeseries[k], reference.timeseries[k], equal_nan=True), k
    regular = r.frames(r.regular_frames)
    assert regular.n_frames == reference.n_frames
    for k in range(reference.n_frames):
        assert np.array_equal(regular.frame(k).position, reference.frame(k).position), k
    sample, v = r.driver["steps_per_record"] * cfg.time_step, cfg.pulloff.velocity
    h0 = r.driver["start"][1]
    ids = sorted(set(r.frame_burst[r.frame_burst >= 0]))
    travel = (r.timeseries["intruder_height"].values[-1] - h0)
    assert ids == list(range(int(travel // 0.004) + 1)) and len(ids) >= 2
    for b in ids:
        times = r.frame_time[r.frame_burst == b]
        heights = r.frame_height[r.frame_burst == b]
        assert len(times) == 3  # offsets 0, 2 and 4 samples of a 5-sample burst
        np.testing.assert_allclose(np.diff(times), 2 * sample, rtol=1e-9)
        assert h0 + b * 0.004 - 1e-12 <= heights[0] < h0 + b * 0.004 + v * sample
    assert r.n_frames > reference.n_frames
    # the camera films a burst at its rate; all the frames are not evenly spaced
    img = tmp_path / "img"
    out = intrudem("render", str(r.path), "--out", str(img), "--burst", "1", "--size",
                   "160,160")
    assert out.returncode == 0, out.stderr
    assert len(list(img.glob("frame_*.png"))) == 3
    assert abs(json.loads((img / "camera.json").read_text())["dt"] - 2 * sample) < 1e-12
    for args, message in ((["--out", str(tmp_path / "all")], "--burst K"),
                          (["--out", str(tmp_path / "b9"), "--burst", "9"], "no burst 9")):
        out = intrudem("render", str(r.path), *args)
        assert out.returncode == 2 and message in out.stderr, out.stderr


@pytest.mark.parametrize("edit, message", [
    ({"burst_every": 0.004, "burst_interval": 0.001}, "shorter than recording.interval"),
    ({"burst_every": 0.004, "burst_duration": 0.001, "burst_interval": 0.004},
     "burst_duration"),
    ({"burst_every": 0.004, "burst_heights": [0.01]}, "not both"),
])
def test_bad_bursts_are_refused_naming_the_key(edit, message):
    from intrudem.errors import IntrudemError

    with pytest.raises(IntrudemError, match=message):
        config.from_dict({**SMALL, "recording": {**SMALL["recording"], **edit}})
    with pytest.raises(IntrudemError, match="monotone"):
        config.from_dict({**SMALL, "recording": {**SMALL["recording"], "burst_every": 0.01,
                                                 "frame_every": "time",
                                                 "frame_interval": 0.02},
                          "pulloff": {"motion": "cyclic", "amplitude": 0.0004,
                                      "period": 0.2, "duration": 0.4}})


def test_bursts_off_the_sampling_are_refused_for_a_new_run_alone(tmp_path):
    """Burst frames a whole number of samples apart, or a new run is refused with the
    keys named (the configuration of an older run that had them still reads)."""
    from intrudem.config.checks import check_new_run
    from intrudem.errors import IntrudemError
    from intrudem.workflow import create_run

    cfg = config.from_dict({**SMALL, "recording": {**SMALL["recording"],
                                                   "burst_every": 0.004,
                                                   "burst_interval": 0.006}})
    with pytest.raises(IntrudemError, match="not a multiple of recording.interval"):
        create_run(cfg, tmp_path / "run")
    assert not (tmp_path / "run" / "config.toml").exists()
    (tmp_path / "odd.toml").write_text(cfg.to_toml())
    r = intrudem("config", "check", tmp_path / "odd.toml")
    assert r.returncode == 2 and "recording.burst_interval = 0.006 s" in r.stderr
    check_new_run(config.from_dict({**SMALL, "recording": {
        **SMALL["recording"], "burst_every": 0.004, "burst_interval": 0.008}}))
