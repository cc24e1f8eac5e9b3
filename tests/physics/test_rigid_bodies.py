"""Rigid bodies of several sphero-lines and spring-driven bodies in the engine
(docs/bodies.md): analytic cases (a disk at rest on an inclined plate body, torque
balance, a free spring-mass oscillator), Newton's third law between the disks and every
body, and determinism (threads, split runs, state files) with turning and spring-driven
bodies."""
import math

import numpy as np
import pytest

from intrudem import ConstantVelocity, ContactLaw, Particles, Simulation, cell_walls
from intrudem.engine.bodies import cross, disk, plate, tee
from intrudem.scenarios.deposit import triangular_lattice
from intrudem.engine.trajectories import Rotating, Superposed
from intrudem.kernels.layout import B_SUM_X, B_VY, B_Y, W_R, W_VY, W_X, W_Y


def law(mu=0.5, e=0.5):
    return ContactLaw(kn=1e5, kt=5e4, restitution=e, mu=mu, kr=0.0, mu_roll=0.0)


def far_disk():
    """One disk far from everything (the engine needs at least one)."""
    return Particles([[0.5, 0.5]], [2e-3])


def incline(angle):
    """A 3 mm disk just touching a 40 mm plate inclined at `angle` [deg] (mu = 0.5),
    its rolling locked by a stiff, strong rolling resistance, so that it sticks or
    slides like a block; and the unit vectors along the slope and normal to it."""
    body = plate(0.04, 0.002, angle=angle, name="ramp")
    d, a = 3e-3, math.radians(angle)
    along, normal = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    centre = np.array([0.05, 0.05]) + (0.5 * d + 1e-3) * normal
    lw = ContactLaw(kn=1e5, kt=5e4, restitution=0.3, mu=0.5, kr=1.0, mu_roll=1.0)
    sim = Simulation(Particles([centre], [d]), body.place((0.05, 0.05)), lw,
                     dt_fraction=0.05)
    return sim, centre, along, normal


def test_a_disk_sticks_on_an_inclined_plate_below_the_friction_angle():
    """At 15 deg (tan 15 = 0.27 < mu): the disk stays put (it moves less than 1e-5 m
    along the slope in 2 s) and the plate body carries its weight: the mean load over
    1 s is (0, -m g) to 1e-4 m g, and the disk sits R + plate radius - m g cos/k_n from
    the plate's axis to 1e-4 relative."""
    sim, start, along, normal = incline(15.0)
    sim.run(50_000)
    sim.run(50_000)
    m = float(sim.mass[0])
    fx, fy, _ = sim.body_load("ramp")
    assert fy == pytest.approx(-m * 9.81, rel=1e-4)
    assert abs(fx) < 1e-4 * m * 9.81
    shift = sim.position[0] - start
    assert abs(shift @ along) < 1e-5
    assert (sim.position[0] - [0.05, 0.05]) @ normal == pytest.approx(
        1.5e-3 + 1e-3 - m * 9.81 * math.cos(math.radians(15.0)) / sim.law.kn, rel=1e-4)


def test_a_disk_slides_down_an_inclined_plate_above_the_friction_angle():
    """At 40 deg the disk slides down the plate body at g (sin 40 - mu cos 40): its
    travel after 0.1 s is half that times t^2, to 1 % (the start's normal bounce)."""
    sim, start, along, _ = incline(40.0)
    n = int(round(0.1 / sim.dt))
    sim.run(n)
    a = 9.81 * (math.sin(math.radians(40.0)) - 0.5 * math.cos(math.radians(40.0)))
    travel = -(sim.position[0] - start) @ along
    assert travel == pytest.approx(0.5 * a * sim.time ** 2, rel=0.01)


def test_torque_balance_of_a_body_at_rest():
    """Two disks resting on the arms of a fixed cross, at 6 mm left and 4 mm right of
    its centre: the body's torque about its reference point is m g (x_left m_l - ...),
    the weights' moment, to 1e-6 relative, and its force their total weight."""
    body = cross(0.02, 0.002, name="cross")
    lw = ContactLaw(kn=1e5, kt=5e4, restitution=0.3, mu=0.5, kr=1e-3, mu_roll=0.3)
    d = np.array([3e-3, 2e-3])
    pos = [[0.05 - 6e-3, 0.05 + 1e-3 + 0.5 * d[0]], [0.05 + 6e-3, 0.05 + 1e-3 + 0.5 * d[1]]]
    sim = Simulation(Particles(pos, d), body.place((0.05, 0.05)), lw, dt_fraction=0.05)
    sim.run(300_000)
    m = sim.mass
    fx, fy, torque = sim.body_load("cross", mean=False)
    x = sim.position[:, 0] - 0.05
    assert fy == pytest.approx(-9.81 * m.sum(), rel=1e-6)
    assert torque == pytest.approx(-9.81 * (m * x).sum(), rel=1e-5)
    assert sim.body_pose("cross")[:2] == pytest.approx([0.05, 0.05], abs=1e-15)


@pytest.mark.parametrize("damping", [0.0, 0.02])
def test_a_free_spring_mass_body_oscillates_at_sqrt_k_over_m(damping):
    """A disk body of mass m on a spring K, no gravity, no contacts, let go 1 mm from
    its anchor: y(t) = A e^(-c t / 2m) cos(w_d t) with w_d = sqrt(K/m - (c/2m)^2), to
    1e-4 of A (the leapfrog's phase error is (w dt)^2/24)."""
    body = disk(0.01, name="bob")
    m, k = 0.2, 50.0
    sim = Simulation(far_disk(), body.place((0.1, 0.1)), law(), dt_fraction=0.1,
                     gravity=(0.0, 0.0))
    sim.spring_drive("bob", mass=m, stiffness=k, damping=damping,
                     anchor_velocity=(0.0, 0.0), reference=(0.1, 0.1))
    st = sim.state
    st.body[0, B_Y] += 1e-3  # the reference point 1 mm above the anchor
    st.walls[0, W_Y] += 1e-3
    wd = math.sqrt(k / m - (damping / (2 * m)) ** 2)
    gamma, h = damping / (2 * m), 0.5 * sim.dt
    # leapfrog: the stored velocity is that of the next half step; start it there
    st.body[0, B_VY] = st.walls[0, W_VY] = 1e-3 * math.exp(-gamma * h) * (
        -wd * math.sin(wd * h) - gamma * math.cos(wd * h))
    period = 2 * math.pi / wd
    steps = int(round(0.6 * period / sim.dt / 100)) * 100
    ys = []
    for _ in range(100):
        sim.run(steps // 100)
        ys.append((sim.time, sim.body_pose("bob")[1] - 0.1))
    t, y = np.array(ys).T
    exact = 1e-3 * np.exp(-damping / (2 * m) * t) * np.cos(wd * t)
    assert np.abs(y - exact).max() < 1e-4 * 1e-3
    # the spring's force is -K y at the last step (no dashpot) and the line moved along
    if damping == 0.0:
        assert sim.spring_force("bob", mean=False)[1] == pytest.approx(-k * y[-1], rel=1e-9)
    assert sim.wall_position("bob")[1] - 0.1 == pytest.approx(y[-1], abs=1e-15)


def spring_bed(threads, n=240):
    """240 disks falling on a plate pulled up through a spring (K = 200 N/m^2, the
    anchor at 5 cm/s), a tee turning beside it and translating."""
    rng = np.random.default_rng(7)
    pos = triangular_lattice(n, 0.0, 0.06, 0.03, 4.1e-3)
    d = rng.uniform(2e-3, 4e-3, n)
    lw = ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.5)
    blade = plate(0.012, 0.002, name="blade")
    paddle = tee(0.012, 0.008, 0.002, name="paddle")
    walls = (cell_walls(0.06, 0.3) + blade.place((0.012, 0.02))
             + paddle.place((0.038, 0.012)))
    sim = Simulation(Particles(pos, d), walls, lw, dt_fraction=0.1, threads=threads)
    sim.spring_drive("blade", mass=0.05, stiffness=200.0, damping=0.01,
                     anchor_velocity=(0.0, 0.05))
    sim.drive_body(paddle, Superposed(Rotating((0.038, 0.012), 8.0),
                                      (ConstantVelocity((0.0, 0.0), (0.0, 0.02)),)))
    return sim, {"paddle": (paddle, sim.body_motions["paddle"][1])}


def test_newtons_third_law_between_the_disks_and_every_body():
    """Every step, the disks' total force (pairs, lines, gravity) is their weight minus
    the loads on all the lines: the sum of the forces on the bodies and the disks is
    m_total g, to 1e-9 of the largest load."""
    sim, _ = spring_bed(1)
    weight = sim.mass.sum() * np.array(sim.gravity)
    for _ in range(6):
        sim.run(3000)
        total = sim.force.sum(axis=0) + sim.state.wall_force[:, :2].sum(axis=0)
        scale = max(np.abs(sim.state.wall_force[:, :2]).max(), abs(weight[1]))
        assert total == pytest.approx(weight, abs=1e-12 * scale)
    # the disks had reached both bodies
    assert np.abs(sim.body_load("paddle", mean=False)).max() > 0.0
    assert np.abs(sim.body_load("blade", mean=False)).max() > 0.0


def test_beds_with_turning_and_spring_bodies_are_deterministic(tmp_path):
    """The same bed, with a spring-driven plate and a turning translating tee, on one
    thread in one go, on two threads in pieces, and through a state file: the same
    positions, body poses and spring forces, bit for bit."""
    import h5py

    from intrudem.io.files import read_state, write_state

    one, _ = spring_bed(1)
    one.run(14000)
    two, bodies = spring_bed(2)
    two.run(3500)
    two.run(8500)
    with h5py.File(tmp_path / "s.h5", "w") as f:
        write_state(f.create_group("state"), two.state)
    with h5py.File(tmp_path / "s.h5", "r") as f:
        back = Simulation.from_state(read_state(f["state"]), threads=2, bodies=bodies)
    back.run(2000)
    assert np.abs(one.body_load("paddle", mean=False)).max() > 0.0  # disks on it
    assert one.step == back.step
    assert np.array_equal(one.position, back.position)
    assert np.array_equal(one.state.walls, back.state.walls)
    # all but the spring forces' sums, which are over different calls
    assert np.array_equal(one.state.body[:, :B_SUM_X], back.state.body[:, :B_SUM_X])
    # the plate was pulled up by the spring, the tee turned
    assert one.spring_force("blade", mean=False)[1] > 0.0
    assert one.body_pose("paddle")[2] == pytest.approx(8.0 * one.time, rel=1e-12)


def test_a_driven_body_is_where_its_pose_motion_puts_it():
    """A tee turning at 5 rad/s about its bar's centre while it rises at 1 cm/s: at a
    motion-chunk boundary its lines are exactly the body's placed at the pose, and in
    between within 1e-12 m of it."""
    body = tee(0.012, 0.008, 0.002, name="tee")
    motion = Superposed(Rotating((0.1, 0.1), 5.0), (ConstantVelocity((0, 0), (0, 0.01)),))
    sim = Simulation(far_disk(), body.place((0.1, 0.1)), law(), dt_fraction=0.1,
                     gravity=(0.0, 0.0), motion_chunk=1000)
    sim.drive_body(body, motion)
    for n in (1000, 700):
        sim.run(n)
        x, y, a = motion(sim.time)
        expect = body.rows((x, y), a)
        assert np.abs(sim.state.walls[:, W_X:W_R + 1] - expect).max() < 1e-12
    with pytest.raises(Exception, match="belongs to a driven body"):
        sim.spring_drive("tee", mass=1.0, stiffness=1.0, anchor_velocity=(0, 0))


def test_a_spring_body_too_light_or_badly_given_is_refused():
    """One line each: a negative stiffness, a body so light its contacts are not
    resolved by dt, a preload without a spring."""
    body = disk(0.01, name="bob")
    sim = Simulation(far_disk(), body.place((0.1, 0.1)), law(), dt_fraction=0.1)
    from intrudem.errors import IntrudemError
    with pytest.raises(IntrudemError, match="stiffness must be >= 0"):
        sim.spring_drive("bob", mass=0.1, stiffness=-1.0, anchor_velocity=(0, 0))
    with pytest.raises(IntrudemError, match="give it more mass"):
        sim.spring_drive("bob", mass=1e-6, stiffness=1.0, anchor_velocity=(0, 0))
    with pytest.raises(IntrudemError, match="zero without a spring"):
        sim.spring_drive("bob", mass=0.1, stiffness=0.0, anchor_velocity=(0, 0),
                         preload=(0.0, 1.0))
