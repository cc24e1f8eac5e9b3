"""The camera, PIV and comparison commands end to end: render a run, PIV its images,
coarse-grain it, compare the two; and their one-line errors."""
import json
import math

import numpy as np
import pytest
import xarray as xr

from intrudem.io.netcdf import read_netcdf, write_netcdf

from support import FILMED, intrudem, run_folder


# ------------------------------------------------------------------ command line
@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    return run_folder(tmp_path_factory.mktemp("pivrun"), FILMED)


def test_render_piv_compare_chain(small_run):
    root = small_run
    img, piv, cg, out = root / "img", root / "piv.nc", root / "cg.nc", root / "cmp"
    r = intrudem("render", str(root / "run"), "--out", str(img), "--size", "448,448")
    assert r.returncode == 0, r.stderr
    meta = json.loads((img / "camera.json").read_text())
    n = len(meta["frames"])
    assert n >= 5 and math.isclose(meta["dt"], 0.01, rel_tol=1e-2)
    assert len(list(img.glob("frame_*.png"))) == n
    r = intrudem("render", str(root / "run"), "--out", str(img))
    assert r.returncode == 2 and "not empty" in r.stderr  # nothing overwritten
    r = intrudem("piv", str(img), "--out", str(piv))
    assert r.returncode == 0, r.stderr
    ds = read_netcdf(piv)
    assert ds.sizes["time"] == n - 1
    for name in ("velocity_x", "velocity_y", "speed", "v_star"):
        assert ds[name].dims == ("time", "y", "x") and ds[name].attrs["units"]
    assert ds.x.attrs["units"] == "m" and ds.attrs["frame"] == "lab"
    assert np.allclose(ds.camera_velocity_y, 0.02, rtol=1e-6)
    # the run and frames the images show, for compare's own coarse graining
    assert ds.attrs["source_run"].endswith("run.h5") and list(ds.source_frames) == [
        f["frame"] for f in meta["frames"]]
    r = intrudem("cg", str(root / "run"), "--frame", "intruder", "--no-stresses",
                 "--out", str(cg))
    assert r.returncode == 0, r.stderr
    fields = read_netcdf(cg)
    assert np.allclose(fields.intruder_velocity_y, 0.02) and fields.attrs["frame"] == "intruder"
    r = intrudem("compare", str(piv), str(cg), "--out", str(out))
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    for key in ("rms_v_star_difference", "correlation", "zone_iou", "grid", "points"):
        assert key in m
    assert 0 <= m["rms_v_star_difference"] < 1.0 and m["points"] > 100
    # PNG alone unless --svg
    assert (out / "speed_maps.png").stat().st_size > 10_000
    assert not (out / "speed_maps.svg").exists()
    # instantaneous velocities against PIV's pair displacements: compare says so
    assert m["cg_velocity"].startswith("instant") and "like for like" in r.stdout
    # the pairs' displacements at the pairs' middle times: like for like
    pairs = root / "cg_pairs.nc"
    w = 32 / float(ds.attrs["scale"])  # the final PIV window [m]: compare's kernel width
    r = intrudem("cg", str(root / "run"), "--frame", "intruder", "--velocity", "pair",
                 "--w", repr(w), "--out", str(pairs))
    assert r.returncode == 0, r.stderr
    assert np.allclose(read_netcdf(pairs).time, ds.time)  # the PIV pairs' times
    # compare without CG coarse-grains the images' run itself, like for like by default,
    # and labels the phases from that run's drag force
    r = intrudem("compare", str(piv), "--out", str(root / "cmp_pairs"))
    assert r.returncode == 0, r.stderr
    like = json.loads((root / "cmp_pairs" / "metrics.json").read_text())
    assert like["cg_velocity"].startswith("pair") and "(like for like)" in r.stdout
    assert f"w = {w:.4g} m" in like["inputs"]["cg"]  # the kernel as wide as PIV's window
    assert like["points"] == m["points"]
    # each pair against PIV's limits: the beads' rearrangement between the images, more
    # in the ruptures than where the bed is quiet (deterministic run: 0.64 px against
    # 0.38 px median)
    quality = like["pair_quality"]
    assert len(quality["per_pair"]["rearrangement [px]"]) == ds.sizes["time"]
    assert (quality["by_phase"]["rupture"]["median rearrangement [px]"]
            > quality["by_phase"]["quiet"]["median rearrangement [px]"])
    assert "rearrangement" in r.stdout
    r = intrudem("compare", str(piv), str(pairs), "--out", str(root / "cmp_file"))
    assert r.returncode == 0, r.stderr
    same = json.loads((root / "cmp_file" / "metrics.json").read_text())
    assert same["rms_v_star_difference"] == like["rms_v_star_difference"]
    # per phase of the run's drag force: every pair in exactly one phase
    by = like["by_phase"]
    assert sum(by[p]["pairs"] for p in ("loading", "rupture", "quiet")) == ds.sizes["time"]
    assert "loading:" in r.stdout
    r = intrudem("compare", str(piv), "--velocity", "instant", "--out", str(root / "cmp_i"))
    assert r.returncode == 0, r.stderr
    instant = json.loads((root / "cmp_i" / "metrics.json").read_text())
    assert instant["cg_velocity"].startswith("instant") and "like for like" in r.stdout
    # on this run (deterministic) the pairs agree better with PIV than the instantaneous
    # velocities do, over all pairs (RMS(v*) 0.197 against 0.257) and in the ruptures'
    # pairs (8 pairs: 0.233 against 0.284), where the beads accelerate and stop within
    # the pair's interval
    assert like["rms_v_star_difference"] < instant["rms_v_star_difference"]
    assert by["rupture"]["pairs"] >= 3
    assert (by["rupture"]["rms_v_star_difference"]
            < instant["by_phase"]["rupture"]["rms_v_star_difference"])


def test_report_on_a_run_without_contact_tables(small_run, tmp_path):
    r = intrudem("report", small_run / "run", "--out", tmp_path / "rep",
                 "--animation-frames", "0")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert summary["network"]["coordination"] is None
    assert summary["friction"]["sliding_fraction"] is None
    assert "no contact tables" in summary["notes"]["contacts"]
    assert (tmp_path / "rep" / "zones.png").exists()
    assert not (tmp_path / "rep" / "force_network.png").exists()


def test_piv_command_errors(tmp_path):
    good = np.zeros((200, 240), dtype=np.uint8)
    import imageio.v3 as iio

    def folder(name, *images):
        f = tmp_path / name
        f.mkdir()
        for k, im in enumerate(images):
            if isinstance(im, bytes):
                (f / f"im_{k}.png").write_bytes(im)
            else:
                iio.imwrite(f / f"im_{k}.png", im)
        return f

    cases = [
        (folder("one", good), ["--scale", "1"], "at least two images"),
        (folder("bad", good, b"not an image"), ["--scale", "1"], "cannot read"),
        (folder("sizes", good, np.zeros((100, 240), np.uint8)), ["--scale", "1"],
         "first image"),
        (folder("roi", good, good), ["--scale", "1", "--roi", "0,500,0,100"],
         "region of interest"),
        (tmp_path / "roi", [], "--scale"),
        (tmp_path / "roi", ["--scale", "1", "--roi", "0,1"], "--roi"),
        (tmp_path / "roi", ["--scale", "1", "--overlap", "0.99"], "overlap"),
        (tmp_path / "missing", ["--scale", "1"], "no such folder"),
    ]
    for path, extra, message in cases:
        r = intrudem("piv", str(path), "--out", str(tmp_path / "x.nc"), *extra)
        assert r.returncode == 2, (message, r.stderr)
        assert message in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "x.nc").exists()


def test_compare_and_render_command_errors(tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_text("not NetCDF")
    bare = tmp_path / "bare.nc"  # PIV fields that do not say which run they show
    zero = (("time", "y", "x"), np.zeros((2, 3, 3)))
    write_netcdf(xr.Dataset({"velocity_x": zero, "velocity_y": zero},
                            coords={"time": [0.0, 1.0], "y": [0, 1, 2], "x": [0, 1, 2]},
                            attrs={"windows_px": [32]}), bare)
    for args, message in ((["compare", junk, junk], "not a NetCDF field file"),
                          (["compare", tmp_path / "none.nc", junk], "no such file"),
                          (["compare", bare], "do not name the run frames"),
                          (["compare", bare, bare, "--velocity", "pair"],
                           "--velocity and --w apply"),
                          (["render", tmp_path / "none", "--out", tmp_path / "img"],
                           "none")):
        r = intrudem(*args, "--out", tmp_path / "cmp") if args[0] == "compare" \
            else intrudem(*args)
        assert r.returncode == 2 and message in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "cmp").exists() and not (tmp_path / "img").exists()
