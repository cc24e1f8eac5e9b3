"""Vortices (analysis/vortices.py) on analytic velocity fields with known answers: the
Rankine vortex (solid-body core of radius a at rate Omega, irrotational outside: omega_z =
2 Omega inside, 0 outside, circulation 2 Omega pi a^2), uniform flow, simple shear and
pure strain (no vortex)."""
import json
import math

import numpy as np
import pytest
import xarray as xr

from intrudem.analysis import (TIPS, VortexResult, Vortices, q_criterion,
                               swirling_strength, velocity_gradient, vorticity)
from intrudem.errors import IntrudemError

L, D, V = 0.01, 3e-3, 1.2e-3  # intruder length, mean diameter [m], intruder speed [m/s]
A, OMEGA = 2e-3, 1.0  # core radius [m], rotation rate [1/s] (lambda_ci = 12.5 V/d)
CENTRE = (0.5 * L + 0.13e-3, 0.93e-3)  # near the right tip, off the grid's nodes
RIGHT = TIPS.index("right")
LEFT = TIPS.index("left")


def grid(dx=0.25e-3, dy=0.2e-3):
    """Coordinates about the intruder's centre [m], with dx != dy so that a swapped axis
    or spacing shows."""
    x = np.arange(-20e-3, 20e-3 + dx / 2, dx)
    y = np.arange(-15e-3, 15e-3 + dy / 2, dy)
    return x, y


def rankine(x, y, centre=CENTRE, a=A, omega=OMEGA):
    """(u, v, r) of a Rankine vortex: u_theta = omega r inside r < a, omega a^2 / r
    outside (counter-clockwise for omega > 0)."""
    X, Y = np.meshgrid(x, y)
    rx, ry = X - centre[0], Y - centre[1]
    r = np.hypot(rx, ry)
    rate = np.where(r < a, omega, omega * a ** 2 / np.maximum(r, 1e-30) ** 2)
    return -rate * ry, rate * rx, r


def dataset(x, y, u, v, phi=None, **attrs):
    """A coarse-grained Dataset in the intruder's frame, as cg.py makes it."""
    dims = ("y", "x") if u.ndim == 2 else ("time", "y", "x")
    phi = np.full(u.shape, 0.8) if phi is None else phi
    coords = {"x": ("x", x, {"units": "m"}), "y": ("y", y, {"units": "m"})}
    if u.ndim == 3:
        coords["time"] = ("time", np.arange(len(u)) * 0.5, {"units": "s"})
    return xr.Dataset({"velocity_x": (dims, u, {"units": "m/s"}),
                       "velocity_y": (dims, v, {"units": "m/s"}),
                       "solid_fraction": (dims, phi, {"units": "1"})}, coords=coords,
                      attrs={"frame": "intruder", "intruder_speed": V, **attrs})


def test_vorticity_of_a_rankine_vortex():
    x, y = grid()
    dx, dy = x[1] - x[0], y[1] - y[0]
    u, v, r = rankine(x, y)
    omega = vorticity(u, v, dx, dy)
    # the core is linear in x, y: central differences are exact there
    core = r < A - 2 * dx
    assert np.allclose(omega[core], 2 * OMEGA, rtol=0, atol=1e-9)
    # outside, the truncation error of the 1/r field, largest next to the core's edge:
    # below 1 % of 2 Omega more than one spacing beyond it
    assert np.max(np.abs(omega[r > A + dx])) < 0.01 * 2 * OMEGA
    # Stokes: the vorticity over the whole grid is the circulation 2 Omega pi a^2
    # around the core (0.01 %: the field's far edge and the discretisation)
    total = np.sum(omega) * dx * dy
    assert math.isclose(total, 2 * OMEGA * math.pi * A ** 2, rel_tol=1e-4)
    # and the swirling strength: Omega in the core, exactly 0 where the flow is
    # irrotational (a vortex's outside has no rotation of its own)
    lam = swirling_strength(u, v, dx, dy)
    assert np.allclose(lam[core], OMEGA, atol=1e-9)
    assert np.all(lam[r > A + dx] == 0.0)


def test_invariants_of_rotation_shear_and_strain():
    x, y = grid()
    dx, dy = x[1] - x[0], y[1] - y[0]
    X, Y = np.meshgrid(x, y)
    rate = 0.7
    cases = {  # (u, v): (omega, Q, lambda_ci)
        "rotation": ((-rate * Y, rate * X), (2 * rate, rate ** 2, rate)),
        "clockwise": ((rate * Y, -rate * X), (-2 * rate, rate ** 2, rate)),
        "shear": ((rate * Y, 0 * X), (-rate, 0.0, 0.0)),
        "shear_x": ((0 * Y, rate * X), (rate, 0.0, 0.0)),
        "strain": ((rate * X, -rate * Y), (0.0, -rate ** 2, 0.0)),
        # a spiral (rotation with expansion): eigenvalues 0.3 rate +- i rate
        "spiral": ((0.3 * rate * X - rate * Y, rate * X + 0.3 * rate * Y),
                   (2 * rate, (1 - 0.09) * rate ** 2, rate)),
        "uniform": ((np.full(X.shape, 3e-3), np.full(X.shape, -1e-3)), (0.0, 0.0, 0.0)),
    }
    for name, ((u, v), (om, q, lam)) in cases.items():
        assert np.allclose(vorticity(u, v, dx, dy), om, atol=1e-9), name
        assert np.allclose(q_criterion(u, v, dx, dy), q, atol=1e-9), name
        assert np.allclose(swirling_strength(u, v, dx, dy), lam, atol=1e-9), name
    # the three measures come from one gradient tensor, in the order of its fields
    g = velocity_gradient(rate * Y, 2 * rate * X, dx, dy)
    assert np.allclose(g.dudx, 0) and np.allclose(g.dudy, rate)
    assert np.allclose(g.dvdx, 2 * rate) and np.allclose(g.dvdy, 0)


def test_nodes_without_bed_stay_nan():
    x, y = grid()
    dx, dy = x[1] - x[0], y[1] - y[0]
    u, v, _ = rankine(x, y)
    u[40, 50] = np.nan  # a single node without beads
    for f in (vorticity, q_criterion, swirling_strength):
        out = f(u, v, dx, dy)
        assert np.isnan(out[40, 50]), f.__name__
        # its neighbours' central differences reach into it
        assert np.isnan(out[40, 49]) and np.isnan(out[41, 50]), f.__name__
        assert np.isfinite(out[40, 52]) and np.isfinite(out[43, 50]), f.__name__
        assert np.isfinite(out).sum() == out.size - 5, f.__name__


def test_rankine_vortex_at_the_right_tip_is_found():
    x, y = grid()
    dx = x[1] - x[0]
    u, v, _ = rankine(x, y)
    res = Vortices(L, D).compute(dataset(x, y, u, v))
    assert math.isclose(res.threshold, 0.2 * V / D)  # the default: 0.2 V / d_mean
    assert res.present.tolist() == [[False, True]] and res.count.tolist() == [1]
    assert res.fraction.tolist() == [0.0, 1.0]
    assert math.hypot(res.centroid_x[0, RIGHT] - CENTRE[0],
                      res.centroid_y[0, RIGHT] - CENTRE[1]) < dx
    assert res.sense[0, RIGHT] == 1  # counter-clockwise
    gamma = 2 * OMEGA * math.pi * A ** 2
    # the region is the core: lambda_ci is 0 outside it; the nodes on its edge, whose
    # stencils straddle it, swirl less and some fall below the threshold: the area
    # within 2 dx / a, the circulation low by less than dx / a (4.6 % here, halved with
    # each halving of dx, see the next test)
    assert abs(res.area[0, RIGHT] / (math.pi * A ** 2) - 1) < 2 * dx / A
    assert -dx / A < res.circulation[0, RIGHT] / gamma - 1 < 0
    assert np.isnan(res.circulation[0, LEFT]) and res.sense[0, LEFT] == 0
    assert np.isnan(res.centroid_x[0, LEFT]) and np.isnan(res.area[0, LEFT])


def test_circulation_converges_with_the_grid():
    errors = []
    for dx in (0.5e-3, 0.25e-3, 0.125e-3):
        x, y = grid(dx, 0.8 * dx)
        u, v, _ = rankine(x, y)
        res = Vortices(L, D).compute(dataset(x, y, u, v))
        errors.append(abs(res.circulation[0, RIGHT] / (2 * OMEGA * math.pi * A ** 2) - 1))
        assert errors[-1] < dx / A
    assert errors[0] > errors[1] > errors[2]  # first order: the edge ring


def test_the_sense_follows_the_rotation_and_the_left_tip():
    x, y = grid()
    u, v, _ = rankine(x, y, centre=(-0.5 * L - 0.4e-3, -0.7e-3), omega=-OMEGA)
    res = Vortices(L, D).compute(dataset(x, y, u, v))
    assert res.present.tolist() == [[True, False]]
    assert res.sense[0, LEFT] == -1 and res.circulation[0, LEFT] < 0
    assert math.isclose(res.circulation[0, LEFT], -2 * OMEGA * math.pi * A ** 2,
                        rel_tol=0.05)


def test_frames_search_radius_and_velocity_offset():
    x, y = grid()
    right = rankine(x, y)[:2]
    left = rankine(x, y, centre=(-0.5 * L, 0.0), omega=-2 * OMEGA)[:2]
    far = rankine(x, y, centre=(0.0, 10e-3))[:2]  # 10 mm above the centre: no tip's
    u = np.stack([right[0], left[0], far[0]])
    v = np.stack([right[1], left[1], far[1]])
    res = Vortices(L, D).compute(dataset(x, y, u, v))
    assert res.present.tolist() == [[False, True], [True, False], [False, False]]
    assert res.count.tolist() == [1, 1, 1]
    assert res.time.tolist() == [0.0, 0.5, 1.0]
    assert np.allclose(res.fraction, [1 / 3, 1 / 3])
    assert res.sense[:2].tolist() == [[0, 1], [-1, 0]]
    assert res.strongest_frame() == 1  # twice the rate: twice the circulation
    # a search radius that reaches the far vortex: one node of it within 12 mm of a tip
    wide = Vortices(L, D, search_radius=12e-3).compute(dataset(x, y, u, v))
    assert wide.present[2].tolist() == [True, True]
    # lab velocities (fields relative to the intruder plus its velocity): the gradients,
    # hence the vortices, do not change
    lab = Vortices(L, D).compute(dataset(x, y, u, v + V))
    for name in ("present", "centroid_x", "circulation", "area", "sense"):
        assert np.array_equal(getattr(lab, name), getattr(res, name), equal_nan=True), name


def test_no_vortex_in_uniform_flow_shear_or_strain():
    x, y = grid()
    X, Y = np.meshgrid(x, y)
    rate = 10 * V / D  # fifty times the threshold
    for u, v in ((np.full(X.shape, 0.0), np.full(X.shape, -V)), (rate * Y, 0 * X),
                 (rate * X, -rate * Y), (rate * (X + Y), rate * (X - Y))):
        res = Vortices(L, D).compute(dataset(x, y, u, v))
        assert res.count.tolist() == [0] and not res.present.any()
        assert res.fraction.tolist() == [0.0, 0.0]
        assert not res.regions.any()


def test_threshold_and_min_area_decide():
    x, y = grid()
    u, v, _ = rankine(x, y, omega=0.3 * V / D)  # lambda_ci = 0.3 V / d in the core
    ds = dataset(x, y, u, v)
    assert Vortices(L, D, threshold=0.25).compute(ds).present[0, RIGHT]
    assert not Vortices(L, D, threshold=0.35).compute(ds).present[0, RIGHT]
    assert not Vortices(L, D, min_area=1.1 * math.pi * A ** 2).compute(ds).present.any()
    # the speed from the intruder's velocity coordinates when the attribute is missing
    ds2 = ds.assign_coords(intruder_velocity_x=0.0, intruder_velocity_y=V)
    del ds2.attrs["intruder_speed"]
    assert math.isclose(Vortices(L, D).compute(ds2).threshold, 0.2 * V / D)


def test_masking_by_solid_fraction_removes_a_vortex_in_an_empty_region():
    x, y = grid()
    u, v, r = rankine(x, y)
    phi = np.where(r < 2 * A, 0.1, 0.8)  # the vortex sits in the cavity
    res = Vortices(L, D).compute(dataset(x, y, u, v, phi))
    assert not res.present.any() and res.count.tolist() == [0]
    assert np.isnan(res.vorticity[0][r < 2 * A]).all()
    # phi_min = 0.05 takes the region back
    assert Vortices(L, D, phi_min=0.05).compute(dataset(x, y, u, v, phi)).present[0, RIGHT]


def test_bad_parameters_and_data_raise_one_line():
    bad = [dict(length=0.0, d_mean=D), dict(length=L, d_mean=-1.0),
           dict(length=L, d_mean=D, threshold=0.0), dict(length=L, d_mean=D, threshold=math.nan),
           dict(length=L, d_mean=D, min_area=-1e-6), dict(length=L, d_mean=D, search_radius=0),
           dict(length=L, d_mean=D, phi_min=1.0), dict(length=L, d_mean=D, phi_min="0.3"),
           dict(length=L, d_mean=D, speed=-V)]
    for kw in bad:
        with pytest.raises(IntrudemError) as err:
            Vortices(**kw)
        assert "\n" not in str(err.value) and str(err.value).startswith("vortices: "), kw
    x, y = grid()
    u, v, _ = rankine(x, y)
    ds = dataset(x, y, u, v)
    lab = ds.copy()
    lab.attrs["frame"] = "lab"
    no_speed = ds.copy()
    del no_speed.attrs["intruder_speed"]
    uneven = ds.assign_coords(x=np.sort(x + np.random.default_rng(0).uniform(0, 1e-5, x.size)))
    for data in (lab, ds.drop_vars("velocity_y"), no_speed, uneven):
        with pytest.raises(IntrudemError) as err:
            Vortices(L, D).compute(data)
        assert "\n" not in str(err.value)
    with pytest.raises(IntrudemError):
        vorticity(u, v[:, :-1], 1e-3, 1e-3)
    with pytest.raises(IntrudemError):
        vorticity(u, v, 0.0, 1e-3)


def test_result_to_dict_units_and_plot():
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    x, y = grid(0.5e-3, 0.5e-3)
    u, v, _ = rankine(x, y)
    res = Vortices(L, D).compute(dataset(x, y, u, v))
    d = json.loads(json.dumps(res.to_dict()))
    assert set(d) - {"tips"} == set(VortexResult.UNITS)
    assert d["tips"] == list(TIPS) and d["fraction"] == [0.0, 1.0]
    assert d["circulation"][0][LEFT] is None  # NaN as None
    assert VortexResult.UNITS["circulation"] == "m^2/s" and VortexResult.UNITS["area"] == "m^2"
    ax = res.plot()
    assert isinstance(ax, Axes) and type(ax.figure) is Figure and ax.has_data()
    fig = Figure()
    given = fig.add_subplot()
    assert res.plot(given, frame=0) is given
