"""Analyses of MODEL.md 9 on synthetic data with known answers, and the report on a run."""
import json
import math

import numpy as np
import pytest
import tomli_w

from intrudem.analysis import (ConeAngle, DragEvents, ForceNetwork, Friction,
                               MobilityZones, bed_state, zone_masks)
from intrudem.errors import IntrudemError

from conftest import SMALL, intrudem


def saw_tooth(events_at, h, *, load=40.0, base=60.0, noise=0.0, seed=0):
    """A force that rises linearly by `load` N/m and drops at once at each height of
    `events_at` [m], plus Gaussian noise [N/m]."""
    f = np.full_like(h, base)
    edges = np.concatenate([[h[0]], events_at])
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (h >= a) & (h < b)
        f[sel] = base + load * (h[sel] - a) / (b - a)
    f[h >= edges[-1]] = base
    return f + np.random.default_rng(seed).normal(0.0, noise, h.shape)


def test_events_of_a_saw_tooth_are_found_with_their_spacing_and_drop():
    h = np.arange(0.0, 0.08, 1.2e-5)  # 1.2 mm/s sampled every 0.01 s
    at = np.arange(0.01, 0.07, 2.5e-3)  # 24 events 2.5 mm apart
    f = saw_tooth(at, h, load=40.0, noise=2.0)
    f[h < 2e-3] += 200.0 * np.exp(-((h[h < 2e-3] - 1e-3) / 3e-4) ** 2)  # initial peak
    res = DragEvents(prominence=15.0, min_separation=1e-3).compute(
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


def test_default_prominence_scales_with_the_force():
    h = np.arange(0.0, 0.08, 1.2e-5)
    at = np.arange(0.01, 0.07, 2.5e-3)
    for scale in (0.1, 1.0, 10.0):  # the same events in a bed ten times softer or stiffer
        f = scale * saw_tooth(at, h, load=40.0, noise=2.0)
        res = DragEvents().compute(h, f, d_mean=3e-3)
        assert res.summary["events"] == len(at), scale
        assert math.isclose(res.summary["prominence"], 0.15 * np.mean(f), rel_tol=1e-9)


def test_noise_below_the_prominence_makes_no_events():
    h = np.arange(0.0, 0.05, 1.2e-5)
    f = 50.0 + np.random.default_rng(1).normal(0.0, 2.0, h.shape)
    res = DragEvents(prominence=15.0).compute(h, f, d_mean=3e-3, velocity=1.2e-3)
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
    for bad in (dict(prominence=0.0), dict(min_separation=-1.0), dict(smoothing=-1.0)):
        with pytest.raises(IntrudemError):
            DragEvents(**bad)


def wedge(beta_deg, length=0.01, y_top=0.001, width=0.1, soft=5e-4):
    """v* = 1 inside a cone opening from the intruder's tips at beta from the horizontal,
    0 outside, with smooth edges; grid 0.5 mm, intruder centre at x = 0."""
    x = np.arange(-width / 2, width / 2 + 1e-9, 5e-4)
    y = np.arange(-0.02, 0.12, 5e-4)
    X, Y = np.meshgrid(x, y)
    reach = 0.5 * length + np.clip(Y - y_top, 0, None) / math.tan(math.radians(beta_deg))
    v = 1.0 / (1.0 + np.exp((np.abs(X) - reach) / soft))
    v[Y < y_top] = 0.0
    return v, x, y


@pytest.mark.parametrize("beta", [55.0, 70.0, 80.0])
def test_cone_angle_of_a_synthetic_wedge(beta):
    v, x, y = wedge(beta)
    res = ConeAngle(threshold=0.25).compute(v, x, y, x_c=0.0, y_top=0.001, length=0.01,
                                            cell=(-0.05, 0.05), surface=0.11)
    assert abs(res["beta_deg"] - beta) < 0.5
    assert res["beta_error_deg"] < 0.5
    # H_beta = (Lc - L) tan(beta) / 2
    assert math.isclose(res["H_beta"], 0.045 * math.tan(math.radians(res["beta_deg"])),
                        rel_tol=1e-9)


def test_cone_fit_ignores_nodes_without_beads_and_keeps_closing_cones():
    v, x, y = wedge(70.0)
    X, Y = np.meshgrid(x, y)
    v[(Y > 0.03) & (np.abs(X) > 0.035)] = np.nan  # a hole in the bed beyond the edges
    res = ConeAngle().compute(v, x, y, x_c=0.0, y_top=0.001, length=0.01,
                              cell=(-0.05, 0.05), surface=0.11)
    assert abs(res["beta_deg"] - 70.0) < 0.5
    # sides closing upwards (beta > 90 deg): kept, with no wall truncation height
    reach = np.clip(0.02 - 0.1 * np.clip(Y - 0.001, 0, None), 0.006, None)
    closing = np.where((np.abs(X) < reach) & (Y > 0.001), 1.0, 0.0)
    res = ConeAngle().compute(closing, x, y, x_c=0.0, y_top=0.001, length=0.01,
                              cell=(-0.05, 0.05), surface=0.11)
    assert res["beta_deg"] > 90.0 and math.isnan(res["H_beta"])


def test_cone_angle_without_a_cone_is_nan():
    x, y = np.linspace(-0.05, 0.05, 101), np.linspace(0, 0.1, 101)
    res = ConeAngle().compute(np.zeros((101, 101)), x, y, x_c=0.0, y_top=0.001,
                              length=0.01, cell=(-0.05, 0.05))
    assert math.isnan(res["beta_deg"])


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
    assert math.isclose(z["bed_area"], 4 * 21 * cell)
    assert math.isclose(z["slow_area"], 4 * 3 * cell)
    assert math.isclose(z["intermediate_area"], 4 * 5 * cell)
    assert math.isclose(z["fast_area"], 4 * 13 * cell)
    assert math.isclose(z["slow_fraction"] + z["intermediate_fraction"] + z["fast_fraction"], 1)
    m = zone_masks(np.array([np.nan, 0.1, 0.5, 0.9]))
    assert [bool(m[k][0]) for k in m] == [False] * 3  # NaN in no zone


def contact_table(rows):
    """rows: (i, j, normal_x, normal_y, F_n, F_t, mu_star)."""
    a = np.array(rows, dtype=float)
    return {"i": a[:, 0].astype(int), "j": a[:, 1].astype(int), "point": np.zeros((len(a), 2)),
            "normal": a[:, 2:4], "normal_force": a[:, 4], "tangential_force": a[:, 5],
            "mu_star": a[:, 6]}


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
    assert f["contacts"] == 7
    assert math.isclose(f["sliding_fraction"], 2 / 7)
    assert math.isclose(f["mean_abs_mu_star_bulk"], (1.0 + 0.4 + 0.2 + 0.0) / 4)
    assert math.isclose(f["mean_abs_mu_star_walls"], (1.0 + 0.2) / 2)
    assert math.isclose(f["mean_abs_mu_star_intruder"], 0.3)
    assert f["contacts_bulk"] == 4 and f["contacts_walls"] == 2
    net = ForceNetwork().compute(c, n_particles=5)
    assert math.isclose(net["mean_normal_force"], 2.0)       # bulk: 2, 1, 3, 2
    assert math.isclose(net["strong_fraction"], 0.25)        # only F_n = 3 > 2
    assert math.isclose(net["strong_force_share"], 3 / 8)
    assert math.isclose(net["coordination"], (2 * 4 + 3) / 5)
    # fabric of normals (1,0), (0,1), (0,1), (1,0): isotropic
    assert math.isclose(net["fabric_anisotropy"], 0.0, abs_tol=1e-12)
    aligned = contact_table([(0, 1, 0, 1, 1.0, 0, 0), (1, 2, 0, 1, 1.0, 0, 0)])
    net = ForceNetwork().compute(aligned, n_particles=3)
    assert math.isclose(net["fabric_anisotropy"], 2.0) and math.isclose(net["fabric_angle"], 90)


def test_bed_state_of_a_square_packing():
    # disks of 2 mm on a square lattice filling 0-20 mm x 0-10 mm: phi = pi / 4
    d = 2e-3
    xs, ys = np.meshgrid(np.arange(10) * d + d / 2, np.arange(5) * d + d / 2)
    pos = np.column_stack([xs.ravel(), ys.ravel()])
    b = bed_state(pos, np.full(len(pos), d), (0.0, 0.02), d_mean=d)
    assert math.isclose(b["free_surface"], 0.01)
    assert math.isclose(b["solid_fraction"], math.pi / 4)


# ------------------------------------------------------------------ the report
REPORT_RUN = {**SMALL, "particles": {"count": 150},
              "pulloff": {"velocity": 0.02, "stop_height": 0.02},
              "recording": {"interval": 0.002, "frame_interval": 0.002},
              "checkpoint": {"interval": 120.0}}


def test_report_writes_every_file_and_key(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(tomli_w.dumps(REPORT_RUN))
    r = intrudem("run", cfg, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    r = intrudem("report", tmp_path / "run", "--animation-frames", "5",
                 "--prominence", "2")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run" / "report"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("drag.event_spacing", "drag.top_layer_depth", "drag.initial_peak_force",
                "drag.event_frequency", "cone.beta_deg", "cone.H_beta",
                "friction.sliding_fraction", "friction.mean_abs_mu_star_bulk",
                "friction.mean_abs_mu_star_walls", "network.coordination",
                "network.strong_fraction", "network.fabric_anisotropy",
                "zones.fast_fraction", "bed.solid_fraction", "bed.dilatancy"):
        group, name = key.split(".")
        assert name in summary[group], key
        assert key in summary["units"], key
    assert summary["parameters"]["drag"]["prominence [N/m]"] == 2.0
    figures = ("setup", "drag_force", "force_network", "zones", "centre_line",
               "intruder_flow", "network_speed", "friction", "mu_star", "fn_distribution",
               "cone", "zone_areas", "solid_fraction", "network_stats")
    for name in figures:
        for suffix in (".png", ".svg"):
            assert (out / f"{name}{suffix}").stat().st_size > 1000, name
    movie = [p for p in out.iterdir() if p.stem == "pulloff"]
    assert movie and movie[0].suffix in (".gif", ".mp4")
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= len(figures)
    assert "src=\"drag_force.png\"" not in page  # self-contained
    n = summary["run"]["frames"]
    assert len(summary["series"]["coordination"]) == n
    r = intrudem("report", tmp_path / "nothing")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
