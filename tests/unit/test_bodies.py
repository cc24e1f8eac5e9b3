"""Rigid bodies of sphero-lines: the shapes' segments, their placement in the cell, and
the velocity of a material point of a moving, turning body."""
import math

import numpy as np
import pytest

from intrudem.engine.bodies import Body, cross, disk, plate, point_velocity, polygon, tee
from intrudem.errors import IntrudemError
from intrudem.engine.state import intruder


def test_a_horizontal_plate_is_the_papers_intruder():
    line = plate(0.010, 0.002, name="intruder").place((0.05, 0.0015))[0]
    ref = intruder(0.05, 0.0015, 0.010, 0.002)
    assert (line.p1, line.p2, line.thickness) == (ref.p1, ref.p2, ref.thickness)
    assert line.name == "intruder"  # a body of one line takes its name


def test_placing_turns_about_the_reference_point():
    tilted = plate(0.010, 0.002, angle=30.0)
    # turning the 30 deg plate back by 30 deg gives the horizontal one (to rounding)
    back = tilted.world((0.0, 0.0), math.radians(-30.0))
    assert np.allclose(back, plate(0.010, 0.002).array, atol=1e-16)
    # a quarter turn maps (x, y) to (-y, x), then the reference point moves to (1, 2)
    square = polygon([(0, 0), (1, 0), (1, 1), (0, 1)], 0.1)
    w = square.world((1.0, 2.0), math.pi / 2)
    assert np.allclose(w[1], [[1.0, 3.0], [0.0, 3.0]], atol=1e-15)
    # every end point keeps its distance from the reference point
    d0 = np.linalg.norm(tilted.array, axis=2)
    d1 = np.linalg.norm(tilted.world((0.3, 0.4), 1.234) - (0.3, 0.4), axis=2)
    assert np.allclose(d0, d1, rtol=1e-14)


def test_shapes():
    sq = polygon([(0, 0), (1, 0), (1, 1), (0, 1)], 0.1)
    assert len(sq.segments) == 4 and sq.segments[3] == ((0.0, 1.0), (0.0, 0.0))  # closed
    assert sq.extent() == pytest.approx((-0.1, 1.1, -0.1, 1.1))
    d = disk(0.004)
    assert d.radius == 0.002 and d.segments == (((0.0, 0.0), (0.0, 0.0)),)
    assert cross(0.01, 0.002).extent() == pytest.approx((-0.005, 0.005, -0.005, 0.005))
    t = tee(0.01, 0.006, 0.002)  # bar centred at the reference point, stem below it
    assert t.extent() == pytest.approx((-0.005, 0.005, -0.005, 0.001))
    free = Body([((0, 0), (1e-3, 0)), ((1e-3, 0), (1e-3, 1e-3))], 1e-4, "hook")
    assert [s.name for s in free.place((0, 0))] == ["hook:0", "hook:1"]


@pytest.mark.parametrize("make, message", [
    (lambda: Body([], 0.1), "non-empty"),
    (lambda: Body([((0, 0), (1, math.nan))], 0.1), "finite"),
    (lambda: Body([((0, 0), (1, 0))], -1.0), "radius"),
    (lambda: Body([((0, 0), (0, 0))], 0.0), "zero-length"),
    (lambda: polygon([(0, 0), (1, 0)], 0.1), "3"),
    (lambda: plate(0.001, 0.002), "shorter"),
    (lambda: cross(0.01, 0.0), "thickness"),
])
def test_bad_shapes_are_refused(make, message):
    with pytest.raises(IntrudemError, match=message):
        make()


def test_point_velocity_is_v_plus_omega_cross_r():
    # omega = 2 rad/s about (0.05, 0.04): 1 mm to the right moves up at 2 mm/s
    assert point_velocity((0.051, 0.04), (0.05, 0.04), (0.0, 1e-3), 2.0) == \
        pytest.approx((0.0, 3e-3), abs=1e-16)  # 0.051 - 0.05 rounds
    assert point_velocity((0.05, 0.041), (0.05, 0.04), (0.0, 0.0), 2.0) == \
        pytest.approx((-2e-3, 0.0), abs=1e-16)
    # against the motion of the placed body: central difference of a material point
    body = tee(0.01, 0.006, 0.002)
    v, omega, x0, a0, dt = (3e-3, -1e-3), 1.5, np.array([0.05, 0.04]), 0.3, 1e-6

    def end(t):
        return body.world(x0 + np.multiply(v, t), a0 + omega * t)[1, 1]  # stem's tip

    fd = (end(dt) - end(-dt)) / (2 * dt)
    assert point_velocity(end(0.0), x0, v, omega) == pytest.approx(tuple(fd), rel=1e-8)


def test_motions_of_a_body():
    from intrudem.engine.trajectories import (AngleProgram, ConstantVelocity, Cyclic, Rotating,
                                       Superposed, pose)

    blade = Rotating((0.05, 0.04), omega=2.0, angle0=0.1, t0=1.0)
    assert pose(blade, 0.5) == (0.05, 0.04, 0.1)  # not started
    assert pose(blade, 2.0) == pytest.approx((0.05, 0.04, 2.1))
    prog = AngleProgram((0.0, 0.0), (0.0, 1.0, 3.0), (0.0, 1.0, 0.0))
    assert [pose(prog, t)[2] for t in (-1.0, 0.5, 2.0, 5.0)] == [0.0, 0.5, 0.5, 0.0]
    with pytest.raises(ValueError):
        AngleProgram((0.0, 0.0), (1.0, 1.0), (0.0, 1.0))
    # a translation turns by nothing; a pull-off with an oscillation and a turn on top
    pull = ConstantVelocity((0.05, 0.0015), (0.0, 1.2e-3))
    assert pose(pull, 10.0) == pytest.approx((0.05, 0.0135, 0.0))
    both = Superposed(pull, (Cyclic((0.0, 0.0), 1e-3, 2.0), blade))
    # at 2.5 s: 3 mm pulled, the oscillation at its crest (+1 mm), turned by 2 x 1.5 rad
    assert pose(both, 2.5) == pytest.approx((0.05, 0.0015 + 3e-3 + 1e-3, 3.0))
    assert pose(lambda t: (t, 2 * t), 1.0) == (1.0, 2.0, 0.0)  # a Python function
    with pytest.raises(ValueError):
        pose(lambda t: (t,), 1.0)


def test_the_spring_driven_intruders_default_mass_is_its_area_times_the_density():
    """A 10 mm square rounded by 1 mm: (1e-4 + 4e-2 x 1e-3 + pi 1e-6) m^2; the paper's
    plate: a capsule 8 mm long, 2 mm thick; both times 2500 kg/m^3, to 1e-12."""
    import math

    from intrudem.config.schema import from_dict
    from intrudem.scenarios.pulloff import intruder_mass

    square = [[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [-0.005, 0.005]]
    spring = {"drive": "spring", "spring_stiffness": 100.0}
    cfg = from_dict({"intruder": {"shape": "polygon", "vertices": square,
                                  "start_height": 0.02}, "pulloff": spring})
    assert intruder_mass(cfg) == pytest.approx(
        (1e-4 + 0.04 * 1e-3 + math.pi * 1e-6) * 2500, rel=1e-12)
    plain = from_dict({"pulloff": spring})
    assert intruder_mass(plain) == pytest.approx((2e-3 * 8e-3 + math.pi * 1e-6) * 2500,
                                                 rel=1e-12)
