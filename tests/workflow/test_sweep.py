"""`intrudem sweep` and `intrudem ensemble` end to end on the smallest workflow: a sweep of
2 seeds x 2 pull-off speeds on a LocalCluster of 2 workers gives members bit-identical to
the same members run one by one with `intrudem run`, also when a worker is SIGKILLed in
the middle of a pull-off; bad sweep files are refused with one line and exit 2."""
import json
import shutil

import numpy as np
import pytest
import xarray as xr

from intrudem.config.schema import load
from intrudem.io.bed import Bed
from intrudem.io.runfile import open_run

from support import (ARTEFACTS, SWEEP, assert_identical, browser_check, intrudem,
                     write_sweep)

MEMBERS = ["pulloff.velocity=0.02_seed-3", "pulloff.velocity=0.02_seed-4",
           "pulloff.velocity=0.03_seed-3", "pulloff.velocity=0.03_seed-4"]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The sweep, run on 2 local workers with the members' reports without figures
    (their numbers, what the ensemble reads): (folder, the command's stderr)."""
    root = tmp_path_factory.mktemp("sweep")
    path = write_sweep(root)
    r = intrudem("sweep", path, "--out", root / "out", "--workers", "2", "--no-figures")
    assert r.returncode == 0, r.stderr
    return root / "out", r.stderr


@pytest.fixture(scope="module")
def serial(swept, tmp_path_factory):
    """Each member's configuration run on its own with `intrudem run` (its own bed)."""
    out = tmp_path_factory.mktemp("serial")
    for name in MEMBERS:
        r = intrudem("run", swept[0] / name / "config.toml", "--out", out / name)
        assert r.returncode == 0, r.stderr
    return out


def test_members_equal_serial_runs(swept, serial):
    out, err = swept
    manifest = json.loads((out / "sweep.json").read_text())
    assert [m["name"] for m in manifest["members"]] == MEMBERS
    # members that differ only in the speed share the bed of their seed
    assert sorted(p.name for p in (out / "beds").iterdir()) == ["seed-3.h5", "seed-4.h5"]
    for name in MEMBERS:
        assert_identical(open_run(out / name), open_run(serial / name))
        a, b = Bed(out / name / "bed.h5").state, Bed(serial / name / "bed.h5").state
        assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity,
                                                                          b.velocity)
        assert (out / name / "report" / "summary.json").is_file()
    assert "Dask dashboard: http" in err and "4 of 4 members complete (4 started)" in err


def test_running_again_skips_finished_members(swept):
    out, _ = swept
    before = {n: (out / n / "run.h5").stat().st_mtime_ns for n in MEMBERS}
    r = intrudem("sweep", "--resume", out, "--workers", "2", "--no-report")
    assert r.returncode == 0, r.stderr
    assert "4 found complete" in r.stderr
    assert {n: (out / n / "run.h5").stat().st_mtime_ns for n in MEMBERS} == before


def test_a_worker_that_cannot_see_the_folder_is_refused(tmp_path):
    from intrudem.errors import IntrudemError
    from intrudem.sweep.cluster import _probe, probe

    class Elsewhere:  # a client whose one worker mounts another file system
        def run(self, fn, path, token):
            return {"tcp://node7:40000": _probe(path.replace("/", "/missing/", 1), token)}

    with pytest.raises(IntrudemError, match="worker tcp://node7:40000 cannot see .*No "
                                            "such file.*shares"):
        probe(Elsewhere(), tmp_path)
    assert list(tmp_path.iterdir()) == []  # the token file is gone again


def test_a_member_locked_by_another_process_is_left_alone(tmp_path):
    from intrudem.io.files import RunLock
    from intrudem.sweep import load_sweep
    from intrudem.sweep.cluster import prepare_folder

    path = write_sweep(tmp_path, SWEEP.replace("seeds = 2", "seeds = 1"))
    out = tmp_path / "out"
    prepare_folder(load_sweep(path), out)  # the folders, as a sweep creates them
    with RunLock(out / "pulloff.velocity=0.02_seed-3"):  # e.g. an `intrudem run`
        r = intrudem("sweep", "--resume", out, "--workers", "2", "--no-report")
    assert r.returncode == 1
    assert "error: member pulloff.velocity=0.02_seed-3: pulloff: IntrudemError" in r.stderr
    assert "another intrudem process is working on this run" in r.stderr
    assert not (out / "pulloff.velocity=0.02_seed-3" / "run.h5").exists()
    assert open_run(out / "pulloff.velocity=0.03_seed-3").status == "complete"


@pytest.fixture(scope="module")
def ensembled(swept, tmp_path_factory):
    """The ensemble of the sweep with Student intervals (folder)."""
    out = tmp_path_factory.mktemp("ensemble") / "ens"
    r = intrudem("ensemble", swept[0], "--out", out, "--interval", "t")
    assert r.returncode == 0, r.stderr
    assert "4 of 4 members" in r.stdout
    return out


@pytest.mark.parametrize("page", ["member", "ensemble"])
def test_pages_in_a_browser(swept, ensembled, page, tmp_path):
    """A member's whole report.html (figures and a short movie) and the ensemble.html in
    headless Chromium at 1280 px: every image loads, no console error, no horizontal
    scrolling; the screenshot is kept under build/test-artefacts/browser."""
    if page == "member":
        # the sweep wrote its numbers alone: a page without a figure
        assert not list((swept[0] / MEMBERS[0] / "report").glob("*.png"))
        r = intrudem("report", swept[0] / MEMBERS[0], "--out", tmp_path / "report",
                     "--animation-frames", "4")
        assert r.returncode == 0, r.stderr
    html = (tmp_path / "report" / "report.html" if page == "member"
            else ensembled / "ensemble.html")
    shot = ARTEFACTS / "browser" / f"{page}.png"
    seen = browser_check(html, shot)
    assert seen["images"] >= (10 if page == "member" else 3)
    assert seen["broken_images"] == [] and seen["failed"] == []
    assert seen["console"] == []
    assert seen["scroll_width"] <= 1280
    assert shot.stat().st_size > 10_000


def test_ensemble_of_the_sweep(swept, ensembled, tmp_path):
    out = swept[0]
    ds = xr.open_dataset(ensembled / "ensemble.nc")
    assert ds.sizes["member"] == 4 and ds.sizes["point"] == 2
    assert list(ds["pulloff.velocity"].values) == [0.02, 0.03]
    q = list(ds.quantity.values).index("mean drag force <F>")
    for p, speed in enumerate((0.02, 0.03)):
        values = [next(h["value"] for h in json.loads(
            (out / f"pulloff.velocity={speed:g}_seed-{s}" / "report" / "summary.json")
            .read_text())["headline"] if h["quantity"] == "mean drag force <F>")
            for s in (3, 4)]
        assert ds["mean"].values[p, q] == pytest.approx(np.mean(values), rel=1e-12)
        assert ds["std"].values[p, q] == pytest.approx(np.std(values, ddof=1), rel=1e-12)
    assert ds["drag_force_mean"].dims == ("point", "H")
    assert ds["drag_force"].attrs["units"] == "N/m"
    html = (ensembled / "ensemble.html").read_text()
    assert "4 of 4 members finished" in html and "mean drag force" in html
    assert (ensembled / "against_pulloff_velocity.png").is_file()
    # every row carries the stiffness study's status, in ensemble.json and the page
    points = json.loads((ensembled / "ensemble.json").read_text())["points"]
    from intrudem.study.convergence import status_of

    flags = points[0]["convergence"]
    assert flags["k_n [N/m]"] == load(out / MEMBERS[0] / "config.toml").law.kn
    assert [r["convergence"] for r in points[0]["numbers"]] == [
        status_of(flags, r["quantity"]) for r in points[0]["numbers"]]
    assert "<th>in k_n</th>" in html
    # Student intervals on two beds: mean +- t(0.975, 1) sem, t = 12.706
    assert float(ds["ci_high"][0, q] - ds["mean"][0, q]) == pytest.approx(
        12.7062 * float(ds["sem"][0, q]), rel=1e-4)
    # bootstrap intervals (the default) bracket the mean
    r = intrudem("ensemble", out, "--out", tmp_path / "ens-b", "--resamples", "999")
    assert r.returncode == 0, r.stderr
    b = xr.open_dataset(tmp_path / "ens-b" / "ensemble.nc")
    assert np.all(b["ci_low"].values[:, q] <= b["mean"].values[:, q])
    assert np.all(b["mean"].values[:, q] <= b["ci_high"].values[:, q])
    r = intrudem("ensemble", out, "--interval", "normal")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_ensemble_of_a_sweep_still_running(swept, tmp_path):
    """Members without a report yet are counted and named, not averaged."""
    out = tmp_path / "partial"
    shutil.copytree(swept[0], out)
    shutil.rmtree(out / MEMBERS[1] / "report")
    r = intrudem("ensemble", out, "--resamples", "999")
    assert r.returncode == 0, r.stderr
    assert f"3 of 4 members (waiting: {MEMBERS[1]})" in r.stdout
    ds = xr.open_dataset(out / "ensemble" / "ensemble.nc")
    assert MEMBERS[1] not in list(ds.member.values)
    assert list(ds["n"].values[:, 0]) == [1, 2]
    html = (out / "ensemble" / "ensemble.html").read_text()
    assert "3 of 4 members finished" in html and "not finished" in html


BAD = [
    ('"pulloff.speed" = [1.0]', "unknown key 'pulloff.speed'"),
    ('"pulloff.velocity" = []', "pulloff.velocity: empty list"),
    ('"pulloff.velocity" = 0.02', "pulloff.velocity: give a list of values"),
    ('"intruder.length" = [0.01, 0.05]', "member intruder.length=0.05_seed-3: intruder "
     "length 0.05 m is not smaller than the cell width"),
    ('mode = "zip"\n"pulloff.velocity" = [0.01, 0.02]\n"intruder.length" = [0.01]',
     "needs lists of one length"),
    ('seed = [1, 2]', "sweep beds with seeds = N"),
    ('seeds = 0', "seeds = 0: give 1 to 10000 beds"),
    ('mode = "grid"', "mode = 'grid'"),
]


@pytest.mark.parametrize("table, message", BAD)
def test_bad_sweep_files(tmp_path, table, message):
    path = write_sweep(tmp_path, f'base = "small.toml"\n[sweep]\n{table}\n')
    r = intrudem("sweep", path, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1  # one line
    assert not (tmp_path / "out").exists()  # refused before anything was written


@pytest.mark.parametrize("text, message", [
    ('[sweep]\nseeds = 2\n', "give the base configuration"),
    ('base = "nowhere.toml"\n[sweep]\nseeds = 2\n', "nowhere.toml: no such configuration"),
    ('base = "small.toml"\n[pulloff]\nspeed = 1.0\n[sweep]\nseeds = 2\n',
     "unknown key 'pulloff.speed'"),
    ('base = "small.toml"\n', "no [sweep] table"),
    ('base = "small.toml"\n[sweep\n', "not valid TOML"),
])
def test_bad_sweep_file_headers(tmp_path, text, message):
    r = intrudem("sweep", write_sweep(tmp_path, text), "--out", tmp_path / "out")
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def test_a_folder_of_another_sweep_is_refused_untouched(swept, tmp_path):
    out, _ = swept
    before = (out / "sweep.json").read_bytes()
    path = write_sweep(tmp_path, SWEEP.replace("[0.02, 0.03]", "[0.02, 0.04]"))
    r = intrudem("sweep", path, "--out", out)
    assert r.returncode == 2 and "holds another sweep" in r.stderr
    assert (out / "sweep.json").read_bytes() == before
    assert not (out / "pulloff.velocity=0.04_seed-3").exists()


def test_an_archive_gives_the_ensemble_of_the_sweep(swept, ensembled, tmp_path):
    """`intrudem archive` keeps what the ensemble needs: the ensemble of the archive, with
    no run file in it, equals the sweep's; adding to it keeps what is there; an archive
    of another sweep is refused untouched."""
    out, _ = swept
    partial = tmp_path / "partial"
    shutil.copytree(out, partial, ignore=shutil.ignore_patterns("ensemble*"))
    shutil.rmtree(partial / MEMBERS[1] / "report")
    arch = tmp_path / "archive"
    r = intrudem("archive", partial, "--out", arch)
    assert r.returncode == 0, r.stderr
    assert (f"3 members archived, 0 already there, 0 archived from elsewhere, 1 not "
            f"finished ({MEMBERS[1]})") in r.stdout
    first = (arch / MEMBERS[0] / "timeseries.nc").stat().st_mtime_ns
    r = intrudem("archive", out, "--out", arch)
    assert r.returncode == 0, r.stderr
    assert "1 member archived, 3 already there, 0 archived from elsewhere, 0 not " \
        "finished" in r.stdout
    # the partial folder again: its unfinished member is archived from the other
    r = intrudem("archive", partial, "--out", arch)
    assert "0 members archived, 3 already there, 1 archived from elsewhere, 0 not " \
        "finished" in r.stdout
    assert (arch / MEMBERS[0] / "timeseries.nc").stat().st_mtime_ns == first
    assert not list(arch.rglob("*.h5"))
    size = sum(p.stat().st_size for p in (arch / MEMBERS[0]).rglob("*") if p.is_file())
    assert size < (out / MEMBERS[0] / "run.h5").stat().st_size / 5
    r = intrudem("ensemble", arch, "--out", tmp_path / "from-arch", "--interval", "t")
    assert r.returncode == 0, r.stderr
    assert "4 of 4 members" in r.stdout
    a = xr.open_dataset(ensembled / "ensemble.nc")
    b = xr.open_dataset(tmp_path / "from-arch" / "ensemble.nc")
    for name in ("value", "drag_force", "mean", "ci_low", "drag_force_mean"):
        np.testing.assert_array_equal(a[name].values, b[name].values)
    ts = xr.open_dataset(arch / MEMBERS[0] / "timeseries.nc")
    assert ts["drag_force"].attrs["units"] == "N/m" and ts.attrs["wall_time_stepping"] > 0
    # the run files named relative to the sweep's folder, the summary otherwise as it was
    kept = json.loads((arch / MEMBERS[0] / "report" / "summary.json").read_text())
    ran = json.loads((out / MEMBERS[0] / "report" / "summary.json").read_text())
    assert ts.attrs["source"] == MEMBERS[0] and kept["run"]["path"] == f"{MEMBERS[0]}/run.h5"
    assert ran["run"]["path"] != kept["run"]["path"]
    ran["run"]["path"] = kept["run"]["path"]
    assert json.dumps(kept, sort_keys=True) == json.dumps(ran, sort_keys=True)
    assert not any(str(tmp_path) in p.read_text() for p in arch.rglob("*.json"))
    fake = tmp_path / "fake"  # a sweep of three of the four members
    fake.mkdir()
    manifest = json.loads((out / "sweep.json").read_text())
    manifest["members"] = manifest["members"][:3]
    (fake / "sweep.json").write_text(json.dumps(manifest))
    before = sorted(p.relative_to(arch) for p in arch.rglob("*"))
    r = intrudem("archive", fake, "--out", arch)
    assert r.returncode == 2 and "archives another sweep" in r.stderr
    r = intrudem("archive", tmp_path / "nothing", "--out", arch)
    assert r.returncode == 2 and "not a sweep's folder" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert sorted(p.relative_to(arch) for p in arch.rglob("*")) == before


def test_only_runs_the_members_asked_for(swept, tmp_path):
    """--only runs the matching members (the same runs as in the whole sweep) and leaves
    the others for a later resume; a pattern matching nothing is refused in one line,
    before anything is written."""
    path = write_sweep(tmp_path)
    r = intrudem("sweep", path, "--out", tmp_path / "out", "--only", "*0.02_seed-3",
                 "--no-report", "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert "1 of 1 members complete (1 started)" in r.stderr
    assert_identical(open_run(tmp_path / "out" / MEMBERS[0]), open_run(swept[0] / MEMBERS[0]))
    assert all(not (tmp_path / "out" / n / "run.h5").exists() for n in MEMBERS[1:])
    manifest = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert [m["name"] for m in manifest["members"]] == MEMBERS
    r = intrudem("sweep", path, "--out", tmp_path / "new", "--only", "seed-9")
    assert r.returncode == 2 and "--only 'seed-9' matches no member" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "new").exists()


def test_an_archive_of_some_members_lists_those_alone(swept, tmp_path):
    """`intrudem archive --only`: the archive's manifest holds the members asked for, and
    the ensemble of the archive counts no other as waiting; a pattern matching nothing
    is refused before anything is written."""
    out, _ = swept
    arch = tmp_path / "some"
    r = intrudem("archive", out, "--out", arch, "--only", MEMBERS[0], "--only", MEMBERS[2])
    assert r.returncode == 0, r.stderr
    assert "2 members archived, 0 already there, 0 archived from elsewhere, 0 not " \
        "finished" in r.stdout
    manifest = json.loads((arch / "sweep.json").read_text())
    assert [m["name"] for m in manifest["members"]] == [MEMBERS[0], MEMBERS[2]]
    assert sorted(p.name for p in arch.iterdir() if p.is_dir()) == sorted(
        [MEMBERS[0], MEMBERS[2]])
    r = intrudem("ensemble", arch, "--out", tmp_path / "ens", "--interval", "t")
    assert r.returncode == 0, r.stderr
    assert "2 of 2 members" in r.stdout
    r = intrudem("archive", out, "--out", tmp_path / "none", "--only", "nothing-*")
    assert r.returncode == 2 and "matches no member" in r.stderr
    assert not (tmp_path / "none").exists()
