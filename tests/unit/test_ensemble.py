"""Statistics over beds: known answers for the mean, spread, standard error and the
bootstrap interval; members grouped by their swept values; curves on common H bins."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from intrudem.errors import IntrudemError
from intrudem.study.ensemble import Ensemble, bed_statistics
from intrudem.study.members import MemberData
from support import intrudem


def test_statistics_of_known_values():
    x = np.arange(1.0, 9.0)  # 1 ... 8
    s = bed_statistics(x, resamples=4999)
    assert s["n"] == 8 and s["mean"] == 4.5
    assert s["std"] == pytest.approx(math.sqrt(6.0), rel=1e-14)  # sum (x - 4.5)^2 / 7 = 6
    assert s["sem"] == pytest.approx(math.sqrt(6.0 / 8.0), rel=1e-14)
    # the 95 % interval of the mean holds it and is near mean +- 1.96 sem (the bootstrap
    # uses the n-divided spread: 2 x 1.96 x 0.866 x sqrt(7/8) = 3.18)
    assert s["ci_low"] < 4.5 < s["ci_high"]
    assert 2.6 < s["ci_high"] - s["ci_low"] < 3.6
    # seeded: the same interval every time
    assert bed_statistics(x, resamples=4999) == s


def test_statistics_of_few_or_equal_values():
    one = bed_statistics([3.0, math.nan])
    assert one["n"] == 1 and one["mean"] == 3.0 and math.isnan(one["std"])
    assert math.isnan(one["ci_low"])
    same = bed_statistics([2.0, 2.0, 2.0])
    assert same["std"] == 0 and same["ci_low"] == same["ci_high"] == 2.0
    assert bed_statistics([])["n"] == 0


def member(name, seed, speed, drag, beta_loading, beta_rupture=80.0):
    """A member with a constant drag force, a headline mean drag and frames whose cone
    angle is beta_loading in loading frames and beta_rupture in rupture frames."""
    h = np.linspace(0.0, 0.03, 301)
    frames = np.linspace(0.0, 0.03, 31)
    phase = ["loading" if k % 2 else "rupture" for k in range(len(frames))]
    beta = [beta_loading if p == "loading" else beta_rupture for p in phase]
    summary = {"headline": [{"quantity": "mean drag force <F>", "value": drag,
                             "unit": "N/m"},
                            {"quantity": "cone opening angle beta", "value": None,
                             "unit": "deg"}],
               "series": {"frame_height [m]": list(frames), "phase": phase,
                          "cone_frame_height [m]": list(frames),
                          "cone_frame_beta_deg": beta, "cone_frame_phase": phase,
                          "zones_slow_area": [1e-3] * len(frames)}}
    return MemberData(name, seed, {"pulloff.velocity": speed}, summary, h,
                      np.full_like(h, drag))


def test_members_grouped_by_their_values():
    members = [member("a", 1, 0.01, 10.0, 60.0), member("b", 2, 0.01, 14.0, 62.0),
               member("c", 1, 0.02, 30.0, 70.0), member("d", 2, 0.02, 30.0, 72.0),
               member("e", 3, 0.02, 36.0, 74.0)]
    r = Ensemble(resamples=999, height_bin=0.01).compute_members(
        members, ["f"], ["pulloff.velocity"], "test")
    ds = r.dataset
    assert list(ds["pulloff.velocity"].values) == [0.01, 0.02]
    assert list(ds.member_point.values) == [0, 0, 1, 1, 1]
    q = list(ds.quantity.values).index("mean drag force <F>")
    assert ds["mean"].values[:, q].tolist() == [12.0, 32.0]
    assert ds["n"].values[:, q].tolist() == [2, 3]
    assert ds["std"].values[1, q] == pytest.approx(np.std([30, 30, 36], ddof=1))
    # a number no member has stays NaN, with n = 0
    b = list(ds.quantity.values).index("cone opening angle beta")
    assert ds["n"].values[0, b] == 0 and math.isnan(ds["mean"].values[0, b])
    # F(H): each member's constant on every 1 mm bin, averaged over its point's beds
    assert np.allclose(ds["drag_force_mean"].values[0], 12.0)
    assert np.allclose(ds["drag_force_mean"].values[1], 32.0)
    # beta(H) takes the loading frames only (rupture frames hold 80 deg)
    assert np.allclose(ds["beta"].values[:, 0], [60, 62, 70, 72, 74])
    assert np.allclose(ds["beta_mean"].values[1], 72.0)
    assert np.allclose(ds["slow_area_mean"].values, 1e-3)
    # the summary lists the members, the waiting ones and each point's numbers
    d = r.to_dict()
    assert d["waiting"] == ["f"] and d["points"][1]["members"] == ["c", "d", "e"]
    assert d["points"][0]["numbers"][q]["mean"] == 12.0
    # members without a configuration: no stiffness verdict for them
    assert d["points"][0]["numbers"][q]["convergence"] == "not studied"


def test_writes_netcdf_json_figures_and_html(tmp_path):
    import xarray as xr

    members = [member("a", 1, 0.01, 10.0, 60.0), member("b", 2, 0.01, 14.0, 62.0),
               member("c", 1, 0.02, 30.0, 70.0), member("d", 2, 0.02, 30.0, 72.0)]
    result = Ensemble(resamples=999).compute_members(members, [], ["pulloff.velocity"])
    paths = result.write(tmp_path)
    assert all(p.is_file() for p in paths)
    # F(H) paired bed by bed with the slowest pull-off: seed 1 30 - 10, seed 2 30 - 14
    ref, centres, diffs, _ = result.paired()
    assert ref == 0 and set(diffs) == {1}
    np.testing.assert_allclose(np.nanmean(diffs[1], axis=1), [20.0, 16.0], rtol=1e-12)
    assert tmp_path / "drag_differences.png" in paths
    ds = xr.open_dataset(tmp_path / "ensemble.nc")
    assert ds["drag_force_mean"].attrs["units"] == "N/m" and ds.H.attrs["units"] == "m"
    html = (tmp_path / "ensemble.html").read_text()
    assert "4 of 4 members finished" in html and "mean drag force" in html


@pytest.mark.parametrize("kw", [{"confidence": 1.0}, {"confidence": 0}, {"resamples": 0},
                                {"drag_bin": -1e-3}])
def test_bad_parameters(kw):
    from intrudem.errors import IntrudemError

    with pytest.raises(IntrudemError):
        Ensemble(**kw)


ARCHIVE = Path(__file__).parents[2] / "docs" / "convergence" / "archive" / "convergence"
SOFT = [f"contact.kn=3e+06_seed-{s}" for s in (1, 2, 3)]


def _archive(root: Path, listed: list[str], have: list[str]) -> Path:
    """An archive listing `listed` members of the stiffness study's and holding `have`."""
    manifest = json.loads((ARCHIVE / "sweep.json").read_text())
    root.mkdir()
    (root / "sweep.json").write_text(json.dumps(
        {**manifest, "members": [e for e in manifest["members"] if e["name"] in listed]}))
    for name in have:
        shutil.copytree(ARCHIVE / name, root / name)
    return root


def test_folders_pooled_give_the_ensemble_of_one(tmp_path):
    """A study kept in two archives (seeds 1-2 and 2-3 of one level: seed 2 in both) gives
    the ensemble of one archive holding seeds 1-3: the same numbers, each seed once, none
    waiting; a folder of other swept keys or a member of another configuration is refused
    in one line naming the difference; several folders need --out."""
    a = _archive(tmp_path / "a", SOFT[:2], SOFT[:2])
    b = _archive(tmp_path / "b", SOFT[1:], SOFT[1:])
    whole = _archive(tmp_path / "whole", SOFT, SOFT)
    ens = Ensemble(interval="t")
    pooled, one = ens.compute([a, b]), ens.compute(whole)
    assert pooled.finished == one.finished == SOFT and pooled.waiting == []
    for name in ("value", "mean", "ci_low", "ci_high", "drag_force_mean"):
        np.testing.assert_array_equal(pooled.dataset[name].values, one.dataset[name].values)
    assert pooled.dataset["n"].sel(quantity="mean drag force <F>").values.tolist() == [3]
    # b without its seed 3: it waits, named with its folder
    shutil.rmtree(b / SOFT[2])
    assert ens.compute([a, b]).waiting == [f"b/{SOFT[2]}"]
    plain = tmp_path / "plain"  # a folder of run folders, no swept keys: seed 3 by its kn
    shutil.copytree(ARCHIVE / SOFT[2], plain / SOFT[2])
    np.testing.assert_array_equal(ens.compute([a, plain]).dataset["value"].values,
                                  one.dataset["value"].values)
    other = _archive(tmp_path / "other", SOFT[2:], SOFT[2:])
    cfg = other / SOFT[2] / "config.toml"
    cfg.write_text(cfg.read_text().replace("velocity = 0.0012", "velocity = 0.0024"))
    with pytest.raises(IntrudemError, match=r"differs from a/.* in pulloff.velocity \(0.0024"):
        ens.compute([a, other])
    r = intrudem("ensemble", a, b)
    assert r.returncode == 2 and "give --out" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (a / "ensemble").exists()
    # --only: the members asked for, of every folder
    r = intrudem("ensemble", a, b, "--out", tmp_path / "ens", "--only", "*_seed-1",
                 "--interval", "t")
    assert r.returncode == 0, r.stderr
    assert "1 of 1 members" in r.stdout  # b's seed 3 waits, but is not asked for
    # one value of the swept key: no figure against it
    assert (tmp_path / "ens" / "drag_force.png").is_file()
    assert not list((tmp_path / "ens").glob("against_*.png"))
    r = intrudem("ensemble", a, "--out", tmp_path / "none", "--only", "*_seed-9")
    assert r.returncode == 2 and "--only '*_seed-9' matches no member" in r.stderr
    assert not (tmp_path / "none").exists()


def test_runs_of_another_study_join_at_the_values_their_configuration_gives(tmp_path):
    """A sweep over the Bond number pooled with the dry beds of the stiffness study
    (another swept key, contact.kn): those join at Bo = 0, the Bond number their
    configuration gives, when --only keeps the level whose configuration is the sweep's
    apart from Bo; without it, the other levels are refused in one line naming contact.kn.
    The wet members here are copies of the dry ones, so every difference is zero."""
    manifest = json.loads((ARCHIVE / "sweep.json").read_text())
    wet = tmp_path / "wet"
    entries = []
    for e in manifest["members"]:
        if e["name"] not in SOFT:
            continue
        name = f"capillary.bond_number=1_seed-{e['seed']}"
        config = e["config"] + "\n[capillary]\nbond_number = 1.0\n"
        entries.append({**e, "name": name, "values": {"capillary.bond_number": 1.0},
                        "config": config})
        shutil.copytree(ARCHIVE / e["name"], wet / name)
        (wet / name / "config.toml").write_text(config)
    (wet / "sweep.json").write_text(json.dumps(
        {**manifest, "keys": ["capillary.bond_number"], "members": entries}))
    ens = Ensemble(interval="t")
    with pytest.raises(IntrudemError, match=r"differs from wet/.* in contact.kn"):
        ens.compute([wet, ARCHIVE])
    r = ens.compute([wet, ARCHIVE], only=["capillary.*", "contact.kn=3e+06_*"])
    assert r.keys == ["capillary.bond_number"] and r.waiting == []
    assert r.dataset["capillary.bond_number"].values.tolist() == [1.0, 0.0]
    assert r.finished == [e["name"] for e in entries] + SOFT
    drag = r.dataset["mean"].sel(quantity="mean drag force <F>").values
    assert drag[0] == drag[1] and np.isfinite(drag[0])
    assert r.dataset["n"].sel(quantity="mean drag force <F>").values.tolist() == [3, 3]
    ref, _, diffs, _ = r.paired()  # against the smallest Bond number, the dry beds
    assert ref == 1 and set(diffs) == {0} and diffs[0].shape[0] == 3
    np.testing.assert_array_equal(diffs[0][np.isfinite(diffs[0])], 0.0)


def test_paired_drag_differences_are_bed_by_bed_against_the_reference():
    """Point 1 is point 0 plus 1, 2 and 3 N/m on seeds 1, 2 and 3: its paired
    differences are exactly those in every bin, whatever each bed's own F(H); seed 4,
    at point 1 alone, pairs with nothing; point 2 shares no seed and is left out."""
    from intrudem.study.ensemble import paired_drag_differences

    h = np.arange(0.0, 0.02, 1e-3) + 5e-4
    rng = np.random.default_rng(0)
    beds = {s: 50.0 + 10.0 * rng.standard_normal(len(h)) for s in (1, 2, 3, 4, 9)}
    members = ([(0, s, beds[s]) for s in (1, 2, 3)] + [(1, s, beds[s] + s) for s in (1, 2, 3)]
               + [(1, 4, beds[4]), (2, 9, beds[9])])
    point = np.array([m[0] for m in members])
    seeds = np.array([m[1] for m in members])
    drag = np.array([m[2] for m in members])
    centres, diffs = paired_drag_differences(h, drag, point, seeds, ref=0, bin=5e-3)
    assert set(diffs) == {1} and diffs[1].shape == (3, len(centres))
    np.testing.assert_allclose(diffs[1], np.repeat([[1.0], [2.0], [3.0]], len(centres), 1),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.diff(centres), 5e-3, rtol=1e-12)
