"""The cone fitted from the intruder's tips and with a free offset, per frame and per
loading/rupture phase against H (ConeByPhase); the zones by phase (ZonesByPhase) and
friction mobilisation against H (FrictionByHeight), on synthetic data with known
answers."""
import json
import math

import numpy as np
import pytest

from intrudem.analysis import (PHASES, ConeAngle, ConeByPhase, FrictionByHeight,
                               FrictionResult, MobilityZones, ZonesByPhase)
from intrudem.errors import IntrudemError

from support import wedge

CELL, LENGTH, Y_TOP = (-0.05, 0.05), 0.01, 0.001
GAP = CELL[1] - CELL[0] - LENGTH  # Lc - L [m]


def fit(v, x, y, surface=0.11, **kw):
    return ConeAngle(**kw).compute(v, x, y, x_c=0.0, y_top=Y_TOP, length=LENGTH,
                                   cell=CELL, surface=surface)


@pytest.mark.parametrize("beta", [55.0, 65.0, 78.0])
def test_tips_fit_recovers_beta_of_a_cone_from_the_tips(beta):
    # the v* = 0.25 contour leaves exactly from the tips (level=0.25)
    res = fit(*wedge(beta, level=0.25))
    assert abs(res.beta_deg - beta) < 0.1  # tolerance: interpolation on a 0.5 mm grid
    assert math.isclose(res.H_beta, 0.5 * GAP * math.tan(math.radians(res.beta_deg)),
                        rel_tol=1e-9)
    assert abs(res.beta_free_deg - beta) < 0.1
    assert abs(res.offset_free) < 5e-5  # s0 = 0 for sides from the tips
    assert res.offset == 0.0  # the sides drawn with beta_deg leave from the tips


def test_free_fit_finds_the_offset_of_a_shifted_cone_and_the_tips_fit_does_not():
    beta, s0 = 60.0, 4e-3  # sides leaving 4 mm beyond the tips
    res = fit(*wedge(beta, offset=s0, level=0.25))
    assert abs(res.offset_free - s0) < 1e-4
    assert abs(res.beta_free_deg - beta) < 0.1
    # forced through the tips, the same edges read as a wider cone
    assert res.beta_deg < beta - 2.0


def test_the_fit_runs_to_the_walls_or_the_surface_whichever_comes_first():
    # beta = 55: the sides reach the walls at y' = (Lc - L) tan(55) / 2 = 64 mm; above,
    # the region spans the cell but for a slow layer 4 mm thick along each wall, whose
    # edges (flat in y') must not be fitted
    beta = 55.0
    v, x, y = wedge(beta, level=0.25)
    X, Y = np.meshgrid(x, y)
    above = Y > Y_TOP + 0.5 * GAP * math.tan(math.radians(beta))
    v[above] = np.where(np.abs(X) < 0.046, 1.0, 0.0)[above]
    res = fit(v, x, y)
    assert abs(res.beta_deg - beta) < 0.1
    # the last edges: where the fitted side is `margin` = 3 mm from the wall
    top = (0.5 * GAP - 3e-3) * math.tan(math.radians(beta))
    assert top - 1e-3 < res.edges[0].max() <= top + 1e-9
    # a free surface below that height ends the fit 2 margin below it instead
    res = fit(v, x, y, surface=0.03)
    assert 0.03 - 6e-3 - Y_TOP - 5e-4 <= res.edges[0].max() <= 0.03 - 6e-3 - Y_TOP
    assert abs(res.beta_deg - beta) < 0.2


def frames_of_phases(rupture_beta=40.0):
    """12 loading frames (beta 62, 64 at H < 25 mm; 66, 68 above), 6 rupture frames
    (rupture_beta, a wider cone), 3 quiet frames without a cone; heights [m]."""
    maps, heights, labels = [], [], []
    for k, (beta, h) in enumerate([(62, 0.005), (64, 0.010), (62, 0.015), (64, 0.020),
                                   (62, 0.012), (64, 0.018), (66, 0.030), (68, 0.035),
                                   (66, 0.040), (68, 0.045), (66, 0.032), (68, 0.048)]):
        maps.append(wedge(beta, level=0.25)[0])
        heights.append(h)
        labels.append("loading")
    for h in (0.008, 0.016, 0.022, 0.028, 0.038, 0.044):
        maps.append(wedge(rupture_beta, level=0.25)[0])
        heights.append(h)
        labels.append("rupture")
    v, x, y = wedge(60.0)
    for h in (0.0, 0.026, 0.05):
        maps.append(np.zeros_like(v))
        heights.append(h)
        labels.append("quiet")
    return np.array(maps), x, y, np.array(heights), labels


def by_phase(maps, x, y, heights, labels, bins=(0.0, 0.025, 0.05)):
    return ConeByPhase(ConeAngle(), bins=bins).compute(
        maps, x, y, heights, labels, y_top=Y_TOP, length=LENGTH, cell=CELL,
        surfaces=np.full(len(maps), 0.11))


def test_cone_by_phase_medians_quartiles_and_counts():
    maps, x, y, heights, labels = frames_of_phases()
    res = by_phase(maps, x, y, heights, labels)
    lo, ru, qu = (PHASES.index(p) for p in ("loading", "rupture", "quiet"))
    assert list(res.frames) == [12, 6, 3] and list(res.fitted) == [12, 6, 0]
    assert res.bin_frames.tolist() == [[6, 6], [3, 3], [1, 2]]
    assert res.bin_fitted.tolist() == [[6, 6], [3, 3], [0, 0]]
    # loading over the pull-off: betas 62, 64, 66, 68 three times each -> median 65,
    # quartiles 63.5 and 66.5 (numpy's linear interpolation)
    assert abs(res.beta_deg[lo] - 65.0) < 0.1
    assert abs(res.beta_q1_deg[lo] - 63.5) < 0.1 and abs(res.beta_q3_deg[lo] - 66.5) < 0.1
    assert abs(res.beta_iqr_deg[lo] - 3.0) < 0.1
    b = res.frame_beta_deg[np.array(labels) == "loading"]
    assert math.isclose(res.beta_deg[lo], np.median(b))
    assert math.isclose(res.H_beta[lo], 0.5 * GAP * math.tan(math.radians(res.beta_deg[lo])))
    assert res.H_beta_q1[lo] < res.H_beta[lo] < res.H_beta_q3[lo]
    # per bin: 62/64 below 25 mm, 66/68 above
    assert np.allclose(res.bin_beta_deg[lo], [63.0, 67.0], atol=0.1)
    assert np.allclose(res.bin_heights, [0.0125, 0.0375])
    assert abs(res.beta_deg[ru] - 40.0) < 0.1
    assert np.isnan(res.beta_deg[qu]) and np.isnan(res.bin_beta_deg[qu]).all()
    d = json.loads(json.dumps(res.to_dict()))
    assert abs(d["loading"]["beta_deg"] - 65.0) < 0.1 and d["quiet"]["beta_deg"] is None
    assert d["loading"]["bin_frames"] == [6, 6]
    for phase in PHASES:
        for key in d[phase]:
            assert f"{phase}.{key}" in res.UNITS, key


def test_rupture_frames_do_not_change_the_loading_cone():
    a = by_phase(*frames_of_phases(rupture_beta=40.0))
    b = by_phase(*frames_of_phases(rupture_beta=30.0))
    lo, ru = PHASES.index("loading"), PHASES.index("rupture")
    for name in ("beta_deg", "beta_q1_deg", "beta_q3_deg", "H_beta", "fitted"):
        assert getattr(a, name)[lo] == getattr(b, name)[lo], name
    assert np.array_equal(a.bin_beta_deg[lo], b.bin_beta_deg[lo])
    assert abs(b.beta_deg[ru] - 30.0) < 0.1  # but the rupture statistics do change


def test_zones_by_phase_of_synthetic_maps():
    # 10 x 10 nodes of 1 mm, all bed; a frame's columns: `slow` at v* 0.1, 3 at 0.5, the
    # rest at 0.9 -> slow fraction slow / 10, intermediate 0.3
    def frame(slow):
        row = np.r_[np.full(slow, 0.1), np.full(3, 0.5), np.full(7 - slow, 0.9)]
        return np.tile(row, (10, 1))

    slows = [5, 6, 6, 2, 1]  # loading x3 in bin 0, rupture x2 in bin 1
    v = np.array([frame(s) for s in slows])
    zones = MobilityZones().compute(v, np.full(v.shape, 0.8), 1e-3)
    heights = [0.001, 0.002, 0.003, 0.007, 0.008]
    labels = ["loading"] * 3 + ["rupture"] * 2
    lo, ru = PHASES.index("loading"), PHASES.index("rupture")
    for statistic, loading_slow in (("mean", 17 / 30), ("median", 0.6)):
        res = ZonesByPhase(bins=[0.0, 0.005, 0.01], statistic=statistic).compute(
            zones, heights, labels)
        assert math.isclose(res.values["slow_fraction"][lo, 0], loading_slow)
        assert math.isnan(res.values["slow_fraction"][lo, 1])  # no loading frame there
        assert math.isclose(res.values["slow_fraction"][ru, 1], 0.15)
        assert math.isclose(res.values["intermediate_area"][lo, 0], 30e-6)
        assert math.isclose(res.overall["slow_fraction"][ru], 0.15)
        assert math.isclose(res.values["bed_area"][lo, 0], 100e-6)
        assert res.frames.tolist() == [[3, 0], [0, 2], [0, 0]]
        assert res.frames_phase.tolist() == [3, 2, 0]
    res = ZonesByPhase(bins=[0.0, 0.005, 0.01]).compute(zones, heights, labels)
    total = sum(res.values[f"{z}_fraction"][lo, 0] for z in ("slow", "intermediate", "fast"))
    assert math.isclose(total, 1.0)  # means of fractions still sum to one
    d = json.loads(json.dumps(res.to_dict()))
    assert math.isclose(d["loading"]["slow_fraction"], 17 / 30)
    assert d["quiet"]["slow_fraction"] is None
    for phase in PHASES:
        for key in d[phase]:
            assert f"{phase}.{key}" in res.UNITS, key


def friction(bulk, walls, sliding):
    return FrictionResult(sliding, 10, bulk, sliding, 8, walls, sliding, 2, math.nan,
                          math.nan, 0)


def test_friction_against_height_gives_the_bin_means():
    frictions = [friction(0.2, 0.3, 0.01), friction(0.4, math.nan, 0.03),  # bin 0
                 friction(0.5, 0.6, 0.05),                                 # bin 1
                 friction(0.9, 0.9, 0.9)]                                  # outside
    heights = [0.01, 0.015, 0.03, 0.07]
    res = FrictionByHeight(bins=[0.0, 0.02, 0.04]).compute(
        frictions, heights, H_beta=0.06, surface=0.1, y_top=0.001, top_layer=0.035)
    assert np.allclose(res.mean_abs_mu_star_bulk, [0.3, 0.5])
    assert np.allclose(res.mean_abs_mu_star_walls, [0.3, 0.6])  # NaN frame left out
    assert np.allclose(res.sliding_fraction, [0.02, 0.05])
    assert res.frames.tolist() == [2, 1]
    assert math.isclose(res.cone_surface_height, 0.1 - 0.001 - 0.06)
    assert res.top_layer == 0.035 and res.H_beta == 0.06
    d = json.loads(json.dumps(res.to_dict()))
    assert set(d) <= set(res.UNITS)
    empty = FrictionByHeight(bins=[0.0, 0.02, 0.04, 0.06]).compute(frictions[:1], [0.01])
    assert np.isnan(empty.mean_abs_mu_star_bulk[1:]).all() and empty.frames.tolist() == [1, 0, 0]
    assert np.isnan(empty.cone_surface_height) and np.isnan(empty.top_layer)


def _raises(call):
    with pytest.raises(IntrudemError) as e:
        call()
    assert "\n" not in str(e.value) and str(e.value)


def test_bad_parameters_are_refused_with_one_line():
    maps, x, y, heights, labels = frames_of_phases()
    kw = dict(y_top=Y_TOP, length=LENGTH, cell=CELL)
    bad_labels = ["loading"] * (len(maps) - 1) + ["load"]
    _raises(lambda: ConeByPhase().compute(maps, x, y, heights, bad_labels, **kw))
    _raises(lambda: ConeByPhase().compute(maps, x, y, heights, labels[:-1], **kw))
    _raises(lambda: ConeByPhase().compute(maps, x, y, heights[:-1], labels, **kw))
    _raises(lambda: ConeByPhase().compute(maps[0], x, y, heights, labels, **kw))
    _raises(lambda: ConeByPhase().compute(maps, x, y, heights, labels, **kw,
                                          surfaces=[0.1, 0.1]))
    for bins in (0, [0.05, 0.01], [0.1], "five", True):
        _raises(lambda: ConeByPhase(bins=bins))
        _raises(lambda: ZonesByPhase(bins=bins))
        _raises(lambda: FrictionByHeight(bins=bins))
    _raises(lambda: ZonesByPhase(statistic="mode"))
    for bad in (dict(threshold=0.0), dict(start=-1e-3), dict(margin=math.nan),
                dict(height=-0.01), dict(start="3 mm")):
        _raises(lambda: ConeAngle(**bad))
    f = [friction(0.2, 0.3, 0.01)]
    _raises(lambda: FrictionByHeight().compute(f, [0.01], H_beta=0.05))
    _raises(lambda: FrictionByHeight().compute(f, [0.01, 0.02]))
    _raises(lambda: FrictionByHeight().compute(f, [math.nan]))


def test_plots_are_figures_outside_pyplot():
    import matplotlib
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    backend = matplotlib.rcParams._get_backend_or_none()
    maps, x, y, heights, labels = frames_of_phases()
    cone = by_phase(maps, x, y, heights, labels)
    v = np.full((3, 4, 4), 0.5)
    zones = ZonesByPhase(bins=2).compute(MobilityZones().compute(v, np.ones(v.shape), 1e-3),
                                         [0.01, 0.02, 0.03], ["loading", "rupture", "loading"])
    fr = FrictionByHeight(bins=2).compute([friction(0.2, 0.3, 0.01)] * 3, [0.01, 0.02, 0.03],
                                          H_beta=0.01, surface=0.04, top_layer=0.025)
    for ax in (cone.plot(), zones.plot(), fr.plot()):
        assert isinstance(ax, Axes) and type(ax.figure) is Figure and ax.has_data()
    assert matplotlib.rcParams._get_backend_or_none() == backend
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []
