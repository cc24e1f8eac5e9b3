"""Percolation of the strong force network and the regional fabric (analysis/network.py)
on hand-built contact tables with known answers."""
import json
import math

import numpy as np
import pytest

from intrudem.analysis import (FabricResult, Percolation, PercolationResult, RegionalFabric,
                               fabric, intruder_regions, plot_fabric, plot_percolation)
from intrudem.errors import IntrudemError
from intrudem.engine.state import Contacts

WALLS = ["left", "right", "bottom", "intruder"]  # j = -1, -2, -3, -4
LEFT, RIGHT, BOTTOM, INTRUDER = -1, -2, -3, -4
POSITION = np.array([[0.040, 0.020], [0.030, 0.022], [0.060, 0.020], [0.070, 0.018],
                     [0.080, 0.020], [0.050, 0.030], [0.050, 0.040]])


def table(rows, position=POSITION, names=WALLS):
    """rows: (i, j, F_n[, point]); a disk-disk contact's point is the midpoint of the
    centres and its normal the unit vector from j to i; a wall contact's normal points
    from the point to i."""
    i = np.array([r[0] for r in rows], dtype=int)
    j = np.array([r[1] for r in rows], dtype=int)
    point = np.array([0.5 * (position[r[0]] + position[r[1]]) if r[1] >= 0 else r[3]
                      for r in rows], dtype=float)
    other = np.where((j >= 0)[:, None], position[np.maximum(j, 0)], point)
    normal = position[i] - other
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    zero = np.zeros(len(rows))
    return Contacts(i=i, j=j, point=point, normal=normal, overlap=zero,
                    normal_force=np.array([r[2] for r in rows], dtype=float),
                    tangential_force=zero, rolling_moment=zero, mu_star=zero,
                    wall_names=list(names))


def network(b=6.0, f=1.0):
    """A strong chain intruder -> 0 -> 1 -> left wall (3 contacts, F_n = 6 with link B =
    `b`), a chain intruder -> 2 -> 3 -> 4 -> right wall with link F = `f`, a bypass
    3 -> bottom -> 4 (strong, but walls are no links), weak contacts above."""
    return table([
        (0, INTRUDER, 6.0, (0.0435, 0.020)),  # A
        (1, 0, b),                             # B
        (1, LEFT, 6.0, (0.0, 0.022)),          # C
        (2, INTRUDER, 6.0, (0.0565, 0.020)),   # D
        (3, 2, 6.0),                           # E
        (4, 3, f),                             # F
        (4, RIGHT, 6.0, (0.1, 0.020)),         # G
        (3, BOTTOM, 6.0, (0.070, 0.0)),        # J
        (4, BOTTOM, 6.0, (0.080, 0.0)),        # K
        (6, 5, 1.0),                           # H
        (5, INTRUDER, 1.0, (0.050, 0.021)),    # I
        (0, 2, 0.0),                           # not loaded
    ])


LEFT_LENGTH = 0.0035 + math.hypot(0.010, 0.002) + 0.030
RIGHT_LENGTH = 0.0035 + 2 * math.hypot(0.010, 0.002) + 0.020


def test_a_strong_chain_to_the_left_wall_percolates():
    r = Percolation().compute(network(), POSITION)
    # disk-disk F_n: 6, 6, 1, 1 -> <F_n> = 3.5
    assert math.isclose(r.strong_threshold, 3.5)
    assert r.percolates and r.percolates_left and not r.percolates_right
    assert r.chain_contacts == 3 and r.chain_contacts_left == 3
    assert math.isclose(r.chain_length, LEFT_LENGTH, rel_tol=1e-14)
    assert math.isclose(r.chain_length_left, LEFT_LENGTH, rel_tol=1e-14)
    # the right chain is broken at F (F_n = 1) and the bottom does not bridge it
    assert r.chain_contacts_right == -1 and math.isnan(r.chain_length_right)
    assert r.strong_contacts == 8  # A B C D E G J K
    assert r.intruder_cluster == 4  # disks 0, 1, 2, 3


def test_one_weak_link_stops_the_percolation():
    r = Percolation().compute(network(b=1.0), POSITION)
    assert math.isclose(r.strong_threshold, (1 + 6 + 1 + 1) / 4)
    assert not (r.percolates or r.percolates_left or r.percolates_right)
    assert r.chain_contacts == -1 and math.isnan(r.chain_length)
    assert r.intruder_cluster == 3  # 0, 2, 3


def test_a_chain_to_the_right_wall_only():
    r = Percolation().compute(network(b=1.0, f=6.0), POSITION)
    assert r.percolates and r.percolates_right and not r.percolates_left
    assert r.chain_contacts == r.chain_contacts_right == 4
    assert math.isclose(r.chain_length, RIGHT_LENGTH, rel_tol=1e-14)
    assert r.chain_contacts_left == -1


def test_strong_zero_takes_every_loaded_contact():
    strong = Percolation(strong=1.0).compute(network(), POSITION)
    every = Percolation(strong=0).compute(network(), POSITION)
    assert every.strong_threshold == 0.0 and every.strong_contacts == 11
    assert every.percolates_left and every.percolates_right  # F_n = 1 links count now
    assert every.chain_contacts_right == 4
    assert math.isclose(every.chain_length_right, RIGHT_LENGTH, rel_tol=1e-14)
    assert every.chain_contacts == 3  # the left chain is shorter
    assert every.intruder_cluster == 7 and strong.intruder_cluster == 4
    # a higher threshold (2 <F_n> = 7 > 6) leaves no strong contact at all
    none = Percolation(strong=2.0).compute(network(), POSITION)
    assert none.strong_contacts == 0 and not none.percolates and none.intruder_cluster == 0


def test_the_chain_of_fewest_contacts_then_least_length():
    # disks 0 and 1 touch both the intruder and the left wall (2 contacts each, 1 the
    # shorter); 2 -> 3 is a 3-contact chain geometrically shorter than either
    pos = np.array([[0.02, 0.02], [0.02, 0.03], [0.004, 0.02], [0.002, 0.02]])
    c = table([(0, INTRUDER, 5.0, (0.045, 0.02)), (0, LEFT, 5.0, (0.0, 0.02)),
               (1, INTRUDER, 5.0, (0.045, 0.021)), (1, LEFT, 5.0, (0.0, 0.029)),
               (2, INTRUDER, 5.0, (0.0045, 0.02)), (3, 2, 5.0), (3, LEFT, 5.0, (0.0, 0.02))],
              position=pos)
    r = Percolation(strong=0).compute(c, pos)  # all F_n equal: none above <F_n>
    assert r.chain_contacts == 2
    lengths = [0.025 + 0.02, math.hypot(0.025, 0.009) + math.hypot(0.02, 0.001)]
    assert math.isclose(r.chain_length, min(lengths), rel_tol=1e-14)


def test_the_mean_over_frames_is_the_fraction_that_percolates():
    frames = [network(), network(b=1.0), network(b=1.0, f=6.0)]
    results = [Percolation().compute(c, POSITION) for c in frames]
    mean = PercolationResult.mean(results)
    assert math.isclose(mean.percolates, 2 / 3) and math.isclose(mean.percolates_left, 1 / 3)
    assert math.isclose(PercolationResult.fraction(results), 2 / 3)
    assert math.isclose(mean.chain_contacts, 3.5)  # frames without a chain left out
    assert math.isclose(mean.chain_length, (LEFT_LENGTH + RIGHT_LENGTH) / 2)
    assert math.isclose(mean.chain_contacts_left, 3.0)
    d = json.loads(json.dumps(results[1].to_dict()))
    assert d["chain_length"] is None and d["percolates"] is False
    assert set(d) == set(PercolationResult.UNITS)
    assert math.isnan(PercolationResult.fraction([]))


def test_bad_percolation_parameters_are_refused_in_one_line():
    for kw in ({"strong": -1}, {"strong": math.nan}, {"strong": "1"}, {"strong": True},
               {"walls": ("left",)}, {"walls": ("left", "left")}, {"walls": "left"},
               {"intruder": "left"}, {"intruder": ""}):
        with pytest.raises(IntrudemError) as err:
            Percolation(**kw)
        assert "\n" not in str(err.value)
    with pytest.raises(IntrudemError, match="no sphero-line called 'intruder'"):
        Percolation().compute(table([(0, LEFT, 1.0, (0.0, 0.02))], names=["left", "right"]),
                              POSITION)
    with pytest.raises(IntrudemError, match="position must be"):
        Percolation().compute(network(), POSITION[:, 0])
    with pytest.raises(IntrudemError, match="beyond the 3 positions"):
        Percolation().compute(network(), POSITION[:3])


def test_fabric_of_known_anisotropy():
    a, angle = fabric(np.array([[0.0, 1.0], [0.0, -1.0], [0.0, 1.0]]))
    assert math.isclose(a, 2.0) and math.isclose(angle, 90.0)
    a, angle = fabric(np.array([[1.0, 1.0], [-1.0, -1.0]]) / math.sqrt(2))
    assert math.isclose(a, 2.0) and math.isclose(angle, 45.0)
    assert math.isclose(fabric(np.array([[1.0, -1.0]]) / math.sqrt(2))[1], 135.0)
    star = np.radians(np.arange(6) * 30.0)  # normals every 30 deg: isotropic
    assert fabric(np.column_stack([np.cos(star), np.sin(star)]))[0] < 1e-12
    assert 0.0 <= fabric(np.array([[1.0, -1e-18]]))[1] < 180.0
    assert all(math.isnan(v) for v in fabric(np.zeros((0, 2))))
    assert all(math.isnan(v) for v in fabric(np.array([[1.0, 0.0]]), np.zeros(1)))


def test_force_weighting_changes_the_fabric():
    n = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    # sum n n / C = diag(3/4, 1/4): a = 1 along x
    a, angle = fabric(n)
    assert math.isclose(a, 1.0) and math.isclose(angle, 0.0, abs_tol=1e-9)
    # F_n = 1, 1, 1, 3: diag(3/6, 3/6), isotropic
    assert math.isclose(fabric(n, np.array([1.0, 1, 1, 3]))[0], 0.0, abs_tol=1e-12)
    # F_n = 1, 1, 1, 9: diag(1/4, 3/4): a = 1 along y
    a, angle = fabric(n, np.array([1.0, 1, 1, 9]))
    assert math.isclose(a, 1.0) and math.isclose(angle, 90.0)


def _fabric_table():
    pos = np.array([[0.050, 0.030], [0.050, 0.033], [0.050, 0.036],   # above: vertical
                    [0.020, 0.020], [0.023, 0.020], [0.026, 0.020],   # left: horizontal
                    [0.070, 0.020], [0.073, 0.020],                   # right: horizontal
                    [0.034, 0.030]])
    c = table([(1, 0, 2.0), (2, 1, 1.0), (4, 3, 3.0), (5, 4, 1.0), (7, 6, 2.0),
               (3, LEFT, 5.0, (0.021, 0.020)),   # a wall contact inside 'left': not counted
               (8, 0, 4.0),                      # point (0.042, 0.03): in 'top', centre 8 not
               (0, 6, 0.0)],                     # not loaded
              position=pos)
    return c, pos


def test_regions_select_their_contacts():
    c, pos = _fabric_table()
    regions = intruder_regions(0.05, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003)
    r = RegionalFabric().compute(c, pos, regions)
    assert isinstance(r, FabricResult) and list(r.regions) == ["top", "left", "right"]
    assert r["top"].contacts == 3 and r["left"].contacts == 2 and r["right"].contacts == 1
    assert math.isclose(r["left"].anisotropy, 2.0) and math.isclose(r["left"].angle, 0.0,
                                                                     abs_tol=1e-9)
    assert math.isclose(r["right"].force_anisotropy, 2.0)
    # top: (0, 1) twice and one horizontal (8 -> 0) carrying F_n = 4 against 2 + 1:
    # normals diag(1/3, 2/3) (a = 2/3 at 90 deg), forces diag(4/7, 3/7) (a = 2/7 at 0)
    assert math.isclose(r["top"].anisotropy, 2 / 3) and math.isclose(r["top"].angle, 90.0)
    assert math.isclose(r["top"].force_anisotropy, 2 / 7)
    assert math.isclose(r["top"].force_angle, 0.0, abs_tol=1e-9)
    # by both centres: contact 8 -> 0 has a centre outside 'top'
    r = RegionalFabric(by="centres").compute(c, pos, regions)
    assert r["top"].contacts == 2 and math.isclose(r["top"].force_anisotropy, 2.0)
    assert math.isclose(r["top"].force_angle, 90.0)
    # a region with no contacts, or fewer than min_contacts
    r = RegionalFabric(min_contacts=2).compute(c, pos, {"none": (0.0, 0.01, 0.0, 0.01),
                                                        **regions})
    assert r["none"].contacts == 0 and math.isnan(r["none"].anisotropy)
    assert r["right"].contacts == 1 and math.isnan(r["right"].angle)
    assert json.loads(json.dumps(r.to_dict()))["none"]["anisotropy"] is None
    assert set(r.to_dict()["top"]) == set(FabricResult.UNITS)


def test_intruder_regions():
    r = intruder_regions(0.05, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003)
    assert np.allclose(r["top"], (0.035, 0.065, 0.021, 0.08))
    assert np.allclose(r["left"], (0.0, 0.045, 0.013, 0.027))
    assert np.allclose(r["right"], (0.055, 0.1, 0.013, 0.027))
    near = intruder_regions(0.01, 0.079, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003, widen=2.0,
                            band=0.0)
    assert np.allclose(near["top"], (0.0, 0.035, 0.08, 0.08))  # clipped; empty: at surface
    assert np.allclose(near["left"], (0.0, 0.005, 0.078, 0.08))
    for args, kw in (((0.003, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003), {}),
                     ((0.05, 0.02, 0.0, 0.002, (0.0, 0.1), 0.08, 0.003), {}),
                     ((0.05, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003), {"band": -1}),
                     ((0.05, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.0), {})):
        with pytest.raises(IntrudemError) as err:
            intruder_regions(*args, **kw)
        assert "\n" not in str(err.value)


def test_bad_fabric_parameters_are_refused():
    c, pos = _fabric_table()
    for kw in ({"by": "centre"}, {"min_contacts": 0}, {"min_contacts": 1.5}):
        with pytest.raises(IntrudemError):
            RegionalFabric(**kw)
    for regions in ({}, {"a": (0, 1, 0)}, {"a": (1, 0, 0, 1)}, {"a": (0, 1, 0, math.inf)},
                    [(0, 1, 0, 1)]):
        with pytest.raises(IntrudemError) as err:
            RegionalFabric().compute(c, pos, regions)
        assert "\n" not in str(err.value)


def test_fabric_means_over_frames_average_axes():
    _, pos = _fabric_table()
    regions = {"all": (0.0, 0.1, 0.0, 0.1)}
    rot = np.array([[math.cos(0.2), -math.sin(0.2)], [math.sin(0.2), math.cos(0.2)]])
    one = table([(4, 3, 1.0)], position=pos)  # along x
    frames = []
    for sign in (1, -1):  # axes at +-11.5 deg, i.e. 11.5 and 168.5: the mean axis is 0
        t = table([(4, 3, 1.0)], position=pos)
        t.normal = one.normal @ (rot if sign > 0 else rot.T).T
        frames.append(RegionalFabric().compute(t, pos, regions))
    assert math.isclose(frames[0]["all"].angle, math.degrees(0.2))
    assert math.isclose(frames[1]["all"].angle, 180 - math.degrees(0.2))
    mean = FabricResult.mean(frames)
    assert math.isclose(mean["all"].angle, 0.0, abs_tol=1e-9) or math.isclose(
        mean["all"].angle, 180.0)
    assert math.isclose(mean["all"].anisotropy, 2.0) and mean["all"].contacts == 1
    assert FabricResult.mean([]).regions == {}


def test_series_plots_are_figures_outside_pyplot():
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    results = [Percolation().compute(c, POSITION)
               for c in (network(), network(b=1.0), network(b=1.0, f=6.0))]
    ax = plot_percolation([0.01, 0.02, 0.03], results)
    assert isinstance(ax, Axes) and type(ax.figure) is Figure and ax.has_data()
    assert "0.67" in ax.get_title()
    c, pos = _fabric_table()
    regions = intruder_regions(0.05, 0.02, 0.01, 0.002, (0.0, 0.1), 0.08, 0.003)
    fabrics = [RegionalFabric().compute(c, pos, regions)] * 2
    fig = Figure()
    given = fig.add_subplot()
    assert plot_fabric([0.01, 0.02], fabrics, ax=given, force=True) is given
    assert len(given.lines) == 3
