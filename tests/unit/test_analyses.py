"""Analyses of docs/model.md#analyses on synthetic data with known answers (the report on
a run: workflow/test_report.py)."""
import json
import math

import numpy as np
import pytest

from intrudem.analysis import (ConeAngle, ConeBins, DragEvents, ForceNetwork,
                               Friction, FrictionResult, MobilityZones, NetworkResult,
                               bed_state, zone_masks)
from intrudem.errors import IntrudemError

from support import contact_table, saw_tooth, wedge


def test_events_of_a_saw_tooth_are_found_with_their_spacing_and_drop():
    h = np.arange(0.0, 0.08, 1.2e-5)  # 1.2 mm/s sampled every 0.01 s
    at = np.arange(0.01, 0.07, 2.5e-3)  # 24 events 2.5 mm apart
    f = saw_tooth(at, h, load=40.0, noise=2.0)
    f[h < 2e-3] += 200.0 * np.exp(-((h[h < 2e-3] - 1e-3) / 3e-4) ** 2)  # initial peak
    res = DragEvents(floor=15.0, min_separation=1e-3).compute(
        h, f, d_mean=3e-3, velocity=1.2e-3, surface=0.08)
    ev, s = res.events, res.summary
    assert s["events"] == len(at)
    # a centred average over 0.2 mm puts the peak half of that before the drop; on the
    # first, slow tooth (40 N/m over 10 mm) the noise moves it a little more
    off = np.abs(ev["height"] - at)
    assert np.median(off) < 0.15e-3 and off.max() < 0.3e-3
    assert math.isclose(s["event_spacing"], 2.5e-3, rel_tol=0.02)
    assert math.isclose(s["event_spacing_d"], 2.5 / 3, rel_tol=0.02)
    assert math.isclose(s["event_frequency"], 1.2e-3 / 2.5e-3, rel_tol=0.02)
    # a drop of 40 N/m, less what the 0.2 mm average takes off the top and the bottom
    assert np.all(np.abs(ev["drop"] - 40.0) < 8.0)
    assert math.isclose(s["initial_peak_height"], 1e-3, abs_tol=1e-4)
    assert s["initial_peak_force"] > 250.0
    # events vanish above 70 mm: the top layer is the last 10 mm below the surface
    assert math.isclose(s["top_layer_depth"], 0.08 - at[-1], abs_tol=2e-4)
    # constant amplitude: the fit of the drops against H has no slope
    fit = s["amplitude_fit"]
    assert abs(fit["slope"]) < 3 * fit["slope_error"] + 50.0


def test_default_floor_scales_with_the_force():
    h = np.arange(0.0, 0.08, 1.2e-5)
    at = np.arange(0.01, 0.07, 2.5e-3)
    for scale in (0.1, 1.0, 10.0):  # the same events in a bed ten times softer or stiffer
        f = scale * saw_tooth(at, h, load=40.0, noise=2.0)
        res = DragEvents().compute(h, f, d_mean=3e-3)
        assert res.summary["events"] == len(at), scale
        # the floor: AUTO_FLOOR = 5 % of the mean |F|
        assert math.isclose(res.summary["floor"], 0.05 * np.mean(f), rel_tol=1e-9)


def test_noise_below_the_floor_makes_no_events():
    h = np.arange(0.0, 0.05, 1.2e-5)
    f = 50.0 + np.random.default_rng(1).normal(0.0, 2.0, h.shape)
    res = DragEvents(floor=15.0).compute(h, f, d_mean=3e-3, velocity=1.2e-3)
    assert res.summary["events"] == 0 and math.isnan(res.summary["event_spacing"])


def test_force_fit_in_the_top_layer():
    h = np.arange(0.0, 0.1, 1e-5)
    surface = 0.1
    f = 300.0 * (surface - h) + 2.0  # linear in depth, no events
    res = DragEvents().compute(h, f, d_mean=3e-3, surface=surface)
    fit = res.summary["top_layer_fit"]
    assert math.isclose(fit["slope"], 300.0, rel_tol=1e-3)
    assert math.isclose(fit["intercept"], 2.0, abs_tol=0.05)


def test_bad_event_parameters_are_refused():
    for bad in (dict(floor=0.0), dict(min_separation=-1.0), dict(smoothing=-1.0)):
        with pytest.raises(IntrudemError):
            DragEvents(**bad)


@pytest.mark.parametrize("beta", [55.0, 70.0, 80.0])
def test_cone_angle_of_a_synthetic_wedge(beta):
    # the v* = 0.25 contour of this wedge lies soft ln 3 = 0.55 mm beyond the tips: the
    # free fit finds beta and that offset; the tips fit (the default) sees sides from
    # the tips only on a wedge whose 0.25 contour starts there (level=0.25)
    v, x, y = wedge(beta)
    res = ConeAngle(threshold=0.25).compute(v, x, y, x_c=0.0, y_top=0.001, length=0.01,
                                            cell=(-0.05, 0.05), surface=0.11)
    assert abs(res.beta_free_deg - beta) < 0.5
    assert abs(res.offset_free - 5e-4 * math.log(3)) < 1e-4
    v, x, y = wedge(beta, level=0.25)
    res = ConeAngle(threshold=0.25).compute(v, x, y, x_c=0.0, y_top=0.001, length=0.01,
                                            cell=(-0.05, 0.05), surface=0.11)
    assert abs(res.beta_deg - beta) < 0.5
    assert res.beta_error_deg < 0.5
    # H_beta = (Lc - L) tan(beta) / 2
    assert math.isclose(res.H_beta, 0.045 * math.tan(math.radians(res.beta_deg)),
                        rel_tol=1e-9)


def test_cone_fit_ignores_nodes_without_beads_and_keeps_closing_cones():
    v, x, y = wedge(70.0, level=0.25)
    X, Y = np.meshgrid(x, y)
    v[(Y > 0.03) & (np.abs(X) > 0.035)] = np.nan  # a hole in the bed beyond the edges
    res = ConeAngle().compute(v, x, y, x_c=0.0, y_top=0.001, length=0.01,
                              cell=(-0.05, 0.05), surface=0.11)
    assert abs(res.beta_deg - 70.0) < 0.5
    # sides closing upwards (beta > 90 deg): kept, with no wall truncation height; from
    # the tips (s = -0.05 y') for the tips fit, from 15 mm beyond them for the free fit
    for start, slope in ((0.0, 0.05), (0.015, 0.1)):
        reach = np.clip(0.005 + start - slope * np.clip(Y - 0.001, 0, None), 0.001, None)
        closing = np.where((np.abs(X) < reach) & (Y > 0.001), 1.0, 0.0)
        res = ConeAngle().compute(closing, x, y, x_c=0.0, y_top=0.001, length=0.01,
                                  cell=(-0.05, 0.05), surface=0.11)
        assert res.beta_free_deg > 90.0
        if start == 0.0:
            assert res.beta_deg > 90.0 and math.isnan(res.H_beta)


def test_cone_angle_without_a_cone_is_nan():
    x, y = np.linspace(-0.05, 0.05, 101), np.linspace(0, 0.1, 101)
    res = ConeAngle().compute(np.zeros((101, 101)), x, y, x_c=0.0, y_top=0.001,
                              length=0.01, cell=(-0.05, 0.05))
    assert math.isnan(res.beta_deg)


def test_zone_areas_of_a_synthetic_field():
    # v* = x / 10 mm on a 1 mm grid over 0-20 mm x 0-5 mm (21 x 6 nodes); above y = 3 mm
    # no bed (solid fraction 0)
    x, y = np.arange(21) * 1e-3, np.arange(6) * 1e-3
    X, Y = np.meshgrid(x, y)
    v = X / 0.01
    phi = np.where(Y <= 3e-3, 0.8, 0.0)
    z = MobilityZones().compute(v, phi, 1e-3)
    cell = 1e-6
    # 4 rows of bed; slow x <= 2 mm (3 columns), fast x >= 8 mm (13), between 5
    assert math.isclose(z.bed_area, 4 * 21 * cell)
    assert math.isclose(z.slow_area, 4 * 3 * cell)
    assert math.isclose(z.intermediate_area, 4 * 5 * cell)
    assert math.isclose(z.fast_area, 4 * 13 * cell)
    assert math.isclose(z.slow_fraction + z.intermediate_fraction + z.fast_fraction, 1)
    m = zone_masks(np.array([np.nan, 0.1, 0.5, 0.9]))
    assert [bool(m[k][0]) for k in m] == [False] * 3  # NaN in no zone


def test_friction_and_network_on_hand_made_contacts():
    walls = ["left", "right", "bottom", "intruder"]
    c = contact_table([
        (0, 1, 1, 0, 2.0, 1.0, 1.0),     # bulk, sliding
        (1, 2, 0, 1, 1.0, 0.2, 0.4),     # bulk
        (2, 3, 0, 1, 3.0, -0.3, -0.2),   # bulk, strong
        (3, 4, 1, 0, 2.0, 0.0, 0.0),     # bulk
        (0, -1, 1, 0, 1.0, 0.5, -1.0),   # left wall, sliding
        (4, -3, 0, 1, 4.0, 0.4, 0.2),    # bottom wall
        (2, -4, 0, 1, 2.0, 0.3, 0.3),    # intruder
        (1, 3, 0, 1, 0.0, 0.0, 0.0),     # not loaded: left out
    ])
    f = Friction(sliding=0.99).compute(c, walls)
    assert f.contacts == 7
    assert math.isclose(f.sliding_fraction, 2 / 7)
    assert math.isclose(f.mean_abs_mu_star_bulk, (1.0 + 0.4 + 0.2 + 0.0) / 4)
    assert math.isclose(f.mean_abs_mu_star_walls, (1.0 + 0.2) / 2)
    assert math.isclose(f.mean_abs_mu_star_intruder, 0.3)
    assert f.contacts_bulk == 4 and f.contacts_walls == 2
    net = ForceNetwork().compute(c, n_particles=5)
    assert math.isclose(net.mean_normal_force, 2.0)       # bulk: 2, 1, 3, 2
    assert math.isclose(net.strong_fraction, 0.25)        # only F_n = 3 > 2
    assert math.isclose(net.strong_force_share, 3 / 8)
    assert math.isclose(net.coordination, (2 * 4 + 3) / 5)
    # fabric of normals (1,0), (0,1), (0,1), (1,0): isotropic
    assert math.isclose(net.fabric_anisotropy, 0.0, abs_tol=1e-12)
    aligned = contact_table([(0, 1, 0, 1, 1.0, 0, 0), (1, 2, 0, 1, 1.0, 0, 0)])
    net = ForceNetwork().compute(aligned, n_particles=3)
    assert math.isclose(net.fabric_anisotropy, 2.0) and math.isclose(net.fabric_angle, 90)


def test_bed_state_of_a_square_packing():
    # disks of 2 mm on a square lattice filling 0-20 mm x 0-10 mm: phi = pi / 4
    d = 2e-3
    xs, ys = np.meshgrid(np.arange(10) * d + d / 2, np.arange(5) * d + d / 2)
    pos = np.column_stack([xs.ravel(), ys.ravel()])
    b = bed_state(pos, np.full(len(pos), d), (0.0, 0.02), d_mean=d)
    assert math.isclose(b["free_surface"], 0.01)
    assert math.isclose(b["solid_fraction"], math.pi / 4)


def test_cone_bins_combine_the_fits_of_several_maps():
    maps = [wedge(b, level=0.25) for b in (66.0, 70.0, 74.0)]
    x, y = maps[0][1], maps[0][2]
    cone = ConeBins(ConeAngle()).compute([m[0] for m in maps], x, y, [0.02, 0.04, 0.06],
                                         [3, 3, 2], y_top=0.001, length=0.01,
                                         cell=(-0.05, 0.05), surfaces=[0.11] * 3)
    assert cone.bins == 3 and np.allclose(cone.bin_beta_deg, [66, 70, 74], atol=0.5)
    # the fits' own errors are tiny: the spread between bins / sqrt(3) is the error
    assert abs(cone.beta_deg - 70.0) < 1.0
    assert math.isclose(cone.beta_error_deg, np.std(cone.bin_beta_deg, ddof=1) / math.sqrt(3),
                        rel_tol=1e-6)
    assert math.isclose(cone.H_beta, 0.045 * math.tan(math.radians(cone.beta_deg)))
    d = cone.to_dict()
    assert set(d) == {"beta_deg", "beta_error_deg", "H_beta", "H_beta_error", "bins"}
    assert set(d) <= set(cone.UNITS)
    json.dumps(d)


def test_results_to_dict_are_json_with_units_and_nan_as_none():
    h = np.arange(0.0, 0.08, 1.2e-5)
    res = DragEvents().compute(h, saw_tooth(np.arange(0.01, 0.07, 2.5e-3), h), d_mean=3e-3,
                               surface=0.08)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["events"] == 24 and len(d["event_heights [m]"]) == 24
    units = res.UNITS
    for key in ("mean_force", "event_spacing", "amplitude_fit.slope_error", "events"):
        assert units[key], key
    empty = NetworkResult.mean([])  # no contact tables: every number missing
    assert json.loads(json.dumps(empty.to_dict()))["coordination"] is None
    assert FrictionResult.mean([]).to_dict()["sliding_fraction"] is None
    walls = ["left", "right", "bottom", "intruder"]
    c1 = contact_table([(0, 1, 1, 0, 2.0, 1.0, 1.0), (1, 2, 0, 1, 1.0, 0.2, 0.4)])
    c2 = contact_table([(0, 1, 1, 0, 2.0, 0.0, 0.0), (0, -1, 1, 0, 1.0, 0.5, -1.0)])
    mean = FrictionResult.mean([Friction().compute(c, walls) for c in (c1, c2)])
    assert math.isclose(mean.sliding_fraction, (1 / 2 + 1 / 2) / 2)
    assert math.isclose(mean.mean_abs_mu_star_bulk, ((1.0 + 0.4) / 2 + 0.0) / 2)
    assert math.isclose(mean.mean_abs_mu_star_walls, 1.0)  # the frame without: left out


def _plots_of_results():
    """A plot() of each result class with a figure, without axes given."""
    h = np.arange(0.0, 0.05, 1.2e-5)
    drag = DragEvents().compute(h, saw_tooth(np.arange(0.01, 0.04, 2.5e-3), h),
                                d_mean=3e-3, surface=0.05)
    c = contact_table([(0, 1, 1, 0, 2.0, 1.0, 1.0), (1, 2, 0, 1, 1.0, 0.2, 0.4),
                       (2, 3, 0, 1, 3.0, -0.3, -0.2)])
    network = ForceNetwork().compute(c, n_particles=4)
    x, y = np.arange(21) * 1e-3, np.arange(6) * 1e-3
    v = np.broadcast_to(np.meshgrid(x, y)[0] / 0.01, (3, 6, 21))
    zones = MobilityZones().compute(v, np.full(v.shape, 0.8), 1e-3)
    v, x, y = wedge(70.0)
    cone = ConeBins().compute([v, v], x, y, [0.02, 0.04], [1, 1], y_top=0.001,
                              length=0.01, cell=(-0.05, 0.05))
    return [drag.plot(), network.plot(), zones.plot(height=np.array([0.01, 0.02, 0.03])),
            cone.plot()]


def test_result_plots_are_figures_outside_pyplot():
    import matplotlib
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    backend = matplotlib.rcParams._get_backend_or_none()
    for ax in _plots_of_results():
        assert isinstance(ax, Axes) and type(ax.figure) is Figure
        assert ax.has_data()
    assert matplotlib.rcParams._get_backend_or_none() == backend  # no backend chosen
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []  # nothing registered with pyplot
    # given axes are drawn into and returned
    fig = Figure()
    ax = fig.add_subplot()
    h = np.arange(0.0, 0.05, 1.2e-5)
    assert DragEvents().compute(h, saw_tooth(np.arange(0.01, 0.04, 2.5e-3), h),
                                d_mean=3e-3).plot(ax) is ax


def test_result_plots_do_not_import_pyplot():
    # a fresh interpreter: the report's analyses and figures leave pyplot (and with it
    # the global backend) alone, so they draw inline in a notebook
    import subprocess
    import sys

    code = ("import sys, test_analyses as t; axes = t._plots_of_results(); "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'; "
            "import intrudem.plots.common as c; "
            "c.save(axes[0].figure, sys.argv[1]); "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported by save'")
    import os
    import tempfile
    from pathlib import Path

    here = Path(__file__).parent
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(here), str(here.parent), str(here.parents[1] / "src"),
         os.environ.get("PYTHONPATH", "")])}
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([sys.executable, "-c", code, str(Path(tmp) / "drag")],
                           capture_output=True, text=True, env=env, cwd=here)
        assert r.returncode == 0, r.stderr
        assert (Path(tmp) / "drag.png").stat().st_size > 1000




def test_binned_mean_of_a_share_of_frames():
    from intrudem.analysis import binned_mean

    h = np.linspace(0.0, 0.09, 10)  # two bins of five frames
    out = binned_mean(h, [1, 1, 0, 1, 1, 0, 0, 1, 0, 0], bins=2)
    assert out["frames"] == [5, 5] and out["value"] == [0.8, 0.2]
    np.testing.assert_allclose(out["H [m]"], [0.0225, 0.0675])
    assert math.isnan(binned_mean([0.0, 0.0, 1.0], [1, 1, 1], bins=3)["value"][1])


def test_figures_are_png_unless_vector_figures_are_asked_for(tmp_path):
    from intrudem.plots.common import figure, save, vector_figures

    fig = figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    assert save(fig, tmp_path / "a") == [tmp_path / "a.png"]
    with vector_figures():
        assert save(fig, tmp_path / "b") == [tmp_path / "b.png", tmp_path / "b.svg"]
    assert (tmp_path / "b.svg").read_text().startswith("<?xml")
    assert save(fig, tmp_path / "c") == [tmp_path / "c.png"]  # the context ended
