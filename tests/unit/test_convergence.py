"""The stiffness study: Student t intervals, verdicts against the stiffest level, the
flags a run gets from a verdict table, and the numbers read from the report's groups."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from intrudem.config import schema as config
from intrudem.study.convergence import (NO_DIFFERENCE, ConvergenceResult, convergence_flags,
                                  signature, status_of)
from intrudem.study.ensemble import Ensemble, bed_statistics
from intrudem.study.members import MemberData
from intrudem.report.numbers import derived_rows, percolation_height, study_numbers


def test_t_interval_is_students():
    x = np.array([3.0, 5.0, 4.0])
    s = bed_statistics(x, interval="t")
    lo, hi = stats.t.interval(0.95, 2, loc=4.0, scale=1.0 / math.sqrt(3))  # std = 1
    assert s["ci_low"] == pytest.approx(lo, rel=1e-12)
    assert s["ci_high"] == pytest.approx(hi, rel=1e-12)
    # on 3 beds the t interval is wider than 1.96 sem by t(0.975, 2) / 1.96 = 2.19
    assert (s["ci_high"] - s["ci_low"]) / (2 * 1.96 * s["sem"]) == pytest.approx(
        4.3027 / 1.96, rel=1e-4)


def member(seed, kn, values):
    """A member at stiffness kn [N/m] with the headline numbers `values`."""
    h = np.linspace(0.0, 0.03, 31)
    summary = {"headline": [{"quantity": q, "value": v, "unit": "1"}
                            for q, v in values.items()], "series": {}}
    return MemberData(f"kn{kn:g}_{seed}", seed, {"contact.kn": kn}, summary, h,
                      np.full_like(h, values["a"]), config.preset("fast"))


def study(tolerance=0.1, planned=None):
    """Three levels of three beds, other seeds at each level (the unpaired comparison):
    a agrees everywhere within 1 %; b is 50 % off at the softest level; c spreads by
    100 % between beds."""
    rng = np.random.default_rng(3)
    members = []
    for level, (kn, b) in enumerate([(3e6, 15.0), (1.2e7, 10.2), (1.92e8, 10.0)]):
        for seed, eps in enumerate([-0.01, 0.0, 0.01]):
            members.append(member(10 * level + seed, kn, {"a": 10.0 * (1 + eps),
                                                          "b": b * (1 + eps),
                                             "c": 10.0 * rng.uniform(0.2, 1.8)}))
    ens = Ensemble(interval="t").compute_members(members, [], ["contact.kn"], "test")
    return ConvergenceResult(ens, tolerance, [], members[0].config, planned or [])


def verdict(result, quantity, level):
    q = list(result.ensemble.dataset.quantity.values).index(quantity)
    return result.verdict[level, q]


def test_verdicts_against_the_stiffest_level():
    r = study()
    assert r.levels == [3e6, 1.2e7, 1.92e8] and r.reference == 2
    # a: means equal, half-widths 4.3 x 0.1 / sqrt(3) = 0.25 each: |0| + 0.35 <= 1
    assert verdict(r, "a", 0) == verdict(r, "a", 1) == "converged"
    # b: 15 against 10, z = 5 / (0.37 x sqrt 2) >> 1
    assert verdict(r, "b", 0) == "not converged"
    q = list(r.ensemble.dataset.quantity.values).index("b")
    assert r.z[0, q] > 1
    # b at 1.2e7: 2 % off, within the 10 % tolerance with its interval
    assert verdict(r, "b", 1) == "converged"
    # c: intervals wider than the tolerance and no significant difference
    assert verdict(r, "c", 0) == "not shown"
    assert verdict(r, "a", 2) == "reference"
    # a tighter tolerance turns "converged" into "not shown", never into "not converged"
    tight = study(tolerance=0.01)
    assert verdict(tight, "a", 0) == "not shown"
    # without the stiffest planned level there is no reference: nothing is shown
    early = study(planned=[3e6, 1.2e7, 1.92e8, 7.68e8])
    assert set(early.verdict.ravel()) == {"not shown"}
    assert "No reference yet" in early.markdown()
    table = r.markdown()
    assert "| b | - |" in table and "not converged" in table
    # the table shows the difference the verdict judges, d +- h_d, from rows()
    row = next(x for x in r.rows() if x["quantity"] == "b")["levels"][0]
    assert row["half_d"] == pytest.approx(row["diff"] / row["z"], rel=1e-12)
    assert f"d = {row['diff']:+.2g} ± {row['half_d']:.2g}, not converged" in table
    # the cheapest level at which all of some numbers are converged
    assert r.cheapest(["a"]) == 3e6 and r.cheapest(["a", "b"]) == 1.2e7
    assert r.cheapest(["c"]) == 1.92e8 and early.cheapest(["a"]) is None
    assert r.cheapest_by_group({"x": ("a",), "y": ("a", "b")}) == {"x": 3e6, "y": 1.2e7}
    # no difference shown at a level alone: c (not shown) passes at 3e6, b does not
    assert r.cheapest(["c"], accept=NO_DIFFERENCE, stiffer=False) == 3e6
    assert r.cheapest(["b", "c"], accept=NO_DIFFERENCE, stiffer=False) == 1.2e7
    assert r.cheapest_by_group({"y": ("b", "c")}, accept=NO_DIFFERENCE,
                               stiffer=False) == {"y": 1.2e7}
    # `fast`: the converged level where one softer than the reference exists, else the
    # softest without a difference shown (c is converged only at the reference)
    assert r.fast_level(["a", "b"]) == 1.2e7
    assert r.fast_level(["b", "c"]) == 1.2e7
    assert r.fast_level(["a", "c"]) == 3e6


def test_shared_seeds_pair_the_comparison():
    """Beds that spread by +-30 % but whose numbers move with the stiffness by the same
    amount on every bed: paired seed by seed the difference is exact (half-width 0 on
    three pairs), where the unpaired comparison could not tell; a level without two
    shared seeds falls back to the unpaired one. 1.2e7 lacks seed 2 and its b is
    missing on seed 3: pairs are matched by seed, not by position, and a number keeps
    its own count of pairs."""
    spread = {1: 0.7, 2: 1.0, 3: 1.3}
    members = [member(s, kn, {"a": 10.0 * f, "b": math.nan if (kn, s) == (1.2e7, 3)
                              else 10.0 * f + shift})
               for kn, shift in [(3e6, 0.5), (1.2e7, 0.1), (1.92e8, 0.0)]
               for s, f in spread.items() if (kn, s) != (1.2e7, 2)]
    members.append(member(4, 1.2e7, {"a": 16.0, "b": 16.0}))  # no partner
    # a fourth level whose beds are other seeds: nothing to pair
    members += [member(s, 4.8e7, {"a": 10.0 * f, "b": 10.0 * f})
                for s, f in [(7, 0.7), (8, 1.3)]]
    members.sort(key=lambda m: (m.values["contact.kn"], m.seed))
    ens = Ensemble(interval="t").compute_members(members, [], ["contact.kn"], "test")
    r = ConvergenceResult(ens, 0.1, [], members[0].config, [])
    assert r.levels == [3e6, 1.2e7, 4.8e7, 1.92e8]
    q = list(ens.dataset.quantity.values).index("b")
    # seeds 1 and 3 at 1.2e7 pair with the reference's; seed 4 has no partner; b has
    # only seed 1's pair there, too few: unpaired
    assert list(r.pairs[:, 0]) == [3, 2, 0, 0] and list(r.pairs[:, q]) == [3, 0, 0, 0]
    # a: equal seed by seed, though each level's interval is +-7.5 (4.3 x 3 / sqrt 3)
    # (matched by position, 1.2e7's seed 3 would meet the reference's seed 2: 13 - 10)
    assert verdict(r, "a", 0) == verdict(r, "a", 1) == "converged"
    assert r.diff[1, 0] == pytest.approx(0.0, abs=1e-12)
    # b: 0.5 higher on every bed at 3e6 -- 5 % of 10, half-width 0 -> converged; and
    # significant: z infinite
    assert r.diff[0, q] == pytest.approx(0.5, rel=1e-12) and r.z[0, q] > 1e6
    assert verdict(r, "b", 0) == "converged"
    # the unpaired level (2 beds, 12.7 x 4.2 / sqrt 2) cannot tell
    assert verdict(r, "a", 2) == "not shown"
    half = 0.5 * (ens.dataset.ci_high.values - ens.dataset.ci_low.values)
    assert r.z[2, 0] == pytest.approx(r.diff[2, 0] / math.hypot(half[2, 0], half[3, 0]))
    assert "(3 beds, 3 paired)" in r.markdown() and "(2 beds)" in r.markdown()
    assert r.rows()[0]["levels"][0]["pairs"] == 3
    assert r.rows()[q]["levels"][0]["diff"] == pytest.approx(0.5)


def test_paired_levels_share_the_noise_of_a_block_design():
    """Seeds 1-3 stiffened to three levels (the reference has 2 of them, as the study's
    1.92e8 N/m): the additive model's difference and half-width against the two-way
    model's normal equations solved by hand, and, for one level alone with the
    reference, the paired Student t of the seed-by-seed differences."""
    rng = np.random.default_rng(5)
    bed = {1: 9.0, 2: 10.0, 3: 11.5}  # the beds' spread
    shift = {3e6: 0.8, 1.2e7: 0.3, 1.92e8: 0.0}  # the stiffness's effect
    y = {(kn, s): bed[s] + shift[kn] + rng.normal(0.0, 0.2)
         for kn in shift for s in bed if (kn, s) != (1.92e8, 3)}

    def result(levels):
        members = [member(s, kn, {"a": v}) for (kn, s), v in y.items() if kn in levels]
        members.sort(key=lambda m: (m.values["contact.kn"], m.seed))
        ens = Ensemble(interval="t").compute_members(members, [], ["contact.kn"], "t")
        return ConvergenceResult(ens, 0.1, [], members[0].config, [])

    r = result(shift)
    # by hand: the normal equations of value = bed (3) + level (3e6, 1.2e7) on the 8
    # members; seed 3, at 3e6 and 1.2e7 only, adds its bed and one residual degree of
    # freedom (its own difference between the two)
    rows = [(kn, s) for (kn, s) in y]
    x = np.array([[s == b for b in bed] + [kn == 3e6, kn == 1.2e7] for kn, s in rows],
                 dtype=float)
    v = np.array([y[k] for k in rows])
    coef = np.linalg.solve(x.T @ x, x.T @ v)
    dof = len(v) - x.shape[1]
    s2 = np.sum((v - x @ coef) ** 2) / dof
    half = stats.t.ppf(0.975, dof) * np.sqrt(s2 * np.linalg.inv(x.T @ x).diagonal())
    assert dof == 3 and r.pairs[:2, 0].tolist() == [2, 2]
    assert r.diff[0, 0] == pytest.approx(coef[3], rel=1e-10)
    assert r.diff[1, 0] == pytest.approx(coef[4], rel=1e-10)
    assert r.z[0, 0] == pytest.approx(coef[3] / half[3], rel=1e-10)
    # the effect of 0.8 is found within its interval
    assert abs(r.diff[0, 0] - 0.8) < r.diff[0, 0] / r.z[0, 0]
    # one level against the reference: exactly the paired t on the 2 differences
    one = result({3e6, 1.92e8})
    d = np.array([y[3e6, s] - y[1.92e8, s] for s in (1, 2)])
    t_half = stats.t.ppf(0.975, 1) * d.std(ddof=1) / math.sqrt(2)
    assert one.diff[0, 0] == pytest.approx(d.mean(), rel=1e-10)
    assert one.diff[0, 0] / one.z[0, 0] == pytest.approx(t_half, rel=1e-10)



def test_the_studys_own_ensemble_carries_its_own_verdicts():
    """The ensemble of the study is flagged with the verdicts just computed, not with the
    table shipped before: b is "not converged" at 3e6 N/m and converged at 1.2e7."""
    d = _dict(config.preset("fast"))
    members = [dataclasses.replace(
        member(s, kn, {"a": 10.0 + 0.01 * s, "b": b + 0.01 * s}),
        config=config.from_dict({**d, "contact": {**d["contact"], "kn": kn}}))
        for kn, b in [(3e6, 15.0), (1.2e7, 10.2), (1.92e8, 10.0)] for s in (1, 2, 3)]
    ens = Ensemble(interval="t").compute_members(members, [], ["contact.kn"], "t")
    r = ConvergenceResult(ens, 0.1, [], members[0].config, [])
    r.flag_levels(members)
    assert [ens.flags(p)["numbers"]["b"] for p in range(3)] == \
        ["not converged", "converged", "reference"]
    assert ens.flags(0)["level [N/m]"] == 3e6

def test_flags_follow_the_level_below_the_runs_stiffness():
    v = study().verdicts()
    assert v["numbers"]["b"]["verdicts"] == ["not converged", "converged", "reference"]
    d = _dict(config.preset("fast"))
    fast = config.from_dict({**d, "contact": {"kn": 3e6},  # a plain filling
                             "preparation": {**d["preparation"], "fill_kn": None}})
    f = convergence_flags(fast, v)  # k_n = 3e6, dt = dt_c / 10
    assert f["level [N/m]"] == 3e6 and f["numbers"]["b"] == "not converged"
    assert status_of(f, "a") == "converged" and status_of(f, "z") == "not studied"
    # between levels: the softer level's verdict
    mid = config.from_dict({**_dict(fast), "contact": {"kn": 2e7}})
    assert convergence_flags(mid, v)["level [N/m]"] == 1.2e7
    stiff = config.preset("stiff")
    assert set(convergence_flags(stiff, v)["numbers"].values()) == {"reference"}
    # softer than the study, or a coarser time step: nothing shown
    soft = config.from_dict({**_dict(fast), "contact": {"kn": 1e6}})
    assert set(convergence_flags(soft, v)["numbers"].values()) == {"not shown"}
    coarse = config.from_dict({**_dict(fast), "time": {"dt_fraction": 0.2}})
    f = convergence_flags(coarse, v)
    assert set(f["numbers"].values()) == {"not shown"} and "coarser" in f["note"]
    # another system keeps the verdicts, with a note
    quick = config.from_dict({**_dict(fast), "particles": {"count": 400}})
    f = convergence_flags(quick, v)
    assert f["numbers"]["b"] == "not converged" and "particles.count" in f["note"]
    # no study shipped: every number "not studied"
    assert status_of(convergence_flags(fast, {}), "a") == "not studied"


def _dict(cfg):
    return cfg.model_dump(mode="json")


def test_fast_is_a_level_of_the_study():
    """`fast` is the study's member at FAST_KN (ConvergenceResult.fast_level): the same
    system, bed preparation and time-step rule (only seed, threads and the way k_n is
    given differ), so its reports get that level's verdicts."""
    fast = config.preset("fast")
    stiff = _dict(config.preset("stiff"))
    study_member = config.from_dict({**stiff, "contact": {**stiff["contact"],
                                                          "kn": config.FAST_KN}})
    assert signature(fast) == signature(study_member)
    assert fast.preparation.fill_kn == study_member.preparation.fill_kn
    slower = config.from_dict({**_dict(fast), "pulloff": {"velocity": 6e-4}})
    assert signature(slower) != signature(fast)


def test_percolation_height_interpolates_the_half_crossing():
    by = {"H [m]": [0.01, 0.03, 0.05, 0.07], "value": [1.0, 0.9, 0.3, 0.0]}
    # falls through 1/2 between 0.03 (0.9) and 0.05 (0.3): 0.03 + 0.4 / 0.6 x 0.02
    assert percolation_height(by) == pytest.approx(0.03 + 0.02 * 0.4 / 0.6, rel=1e-12)
    assert math.isnan(percolation_height({"H [m]": [0.01, 0.02], "value": [1.0, 0.8]}))
    # the last crossing counts
    by = {"H [m]": [0.01, 0.02, 0.03, 0.04], "value": [0.4, 1.0, 0.0, 0.0]}
    assert percolation_height(by) == pytest.approx(0.025)


def test_derived_rows_from_the_groups():
    groups = {
        "drag": {"top_layer_fit": {"slope": 2000.0, "slope_error": 100.0}},
        # H_beta = 0.1 m below a surface at 0.145 m, top face 0.005 m above H: the cone
        # reaches the walls while H < 0.04 m
        "friction_height": {"bin_heights": [0.01, 0.03, 0.05], "H_beta": 0.1,
                            "cone_surface_height": 0.04, "frames": [1, 3, 2],
                            "mean_abs_mu_star_bulk": [0.5, 0.3, 0.1],
                            "mean_abs_mu_star_walls": [0.2, 0.2, None]},
        "zones_phase": {"loading": {"slow_area": 2e-3, "intermediate_area": 1e-3,
                                    "fast_area": 5e-4, "frames": 4},
                        "rupture": {"slow_area": None, "intermediate_area": None,
                                    "fast_area": None, "frames": 0}}}
    rows = {r[0]: r for r in derived_rows(groups)}
    assert rows["force-depth slope of the top layer"][1:4] == (2.0, 0.1, "N/m per mm")
    # deeper than H_beta: bins 0.01 and 0.03 weighted 1 : 3
    assert rows["mean |mu*| in the bulk, intruder deeper than H_beta"][1] == \
        pytest.approx(0.35)
    assert rows["mean |mu*| in the bulk, intruder shallower than H_beta"][1] == \
        pytest.approx(0.1)
    assert math.isnan(rows["mean |mu*| at the walls, intruder shallower than H_beta"][1])
    assert rows["slow (v* < 0.25) zone area, loading frames"][1] == pytest.approx(20.0)
    # a phase without frames gives NaN, a phase missing from the group no row
    assert math.isnan(rows["fast (v* > 0.75) zone area, rupture frames"][1])
    assert not any("quiet" in q for q in rows)
    # other zone thresholds, other labels
    assert "slow (v* < 0.3) zone area, loading frames" in {
        r[0] for r in derived_rows(groups, (0.3, 0.7))}
    # an older summary gets them added once, after its own headline
    summary = {"headline": [{"quantity": "force-depth slope of the top layer",
                             "value": 9.0}], **groups}
    numbers = study_numbers(summary)
    assert [r["value"] for r in numbers if r["quantity"].startswith("force-depth")] == [9.0]
    assert len(numbers) == len(rows)


def test_a_member_waiting_in_one_folder_but_finished_in_another_is_not_waiting(tmp_path):
    """Two archives of the study, each listing two beds and holding one: pooled, both
    beds are finished and none waits; alone, the first waits for the other's bed."""
    import json
    import shutil
    from pathlib import Path

    from intrudem.study.convergence import gather

    src = Path(__file__).parents[2] / "docs" / "convergence" / "archive" / "convergence"
    manifest = json.loads((src / "sweep.json").read_text())
    names = ["contact.kn=3e+06_seed-1", "contact.kn=3e+06_seed-2"]
    for folder, have in (("a", names[:1]), ("b", names[1:])):
        d = tmp_path / folder
        d.mkdir()
        listed = [e for e in manifest["members"] if e["name"] in names]
        (d / "sweep.json").write_text(json.dumps({**manifest, "members": listed}))
        for n in have:
            shutil.copytree(src / n, d / n)
    members, waiting, pooled, planned = gather([tmp_path / "a", tmp_path / "b"])
    assert sorted(m.name for m in members) == names and waiting == [] and pooled == []
    assert planned == [3e6]
    _, waiting, _, _ = gather([tmp_path / "a"])
    assert waiting == ["a/contact.kn=3e+06_seed-2"]
