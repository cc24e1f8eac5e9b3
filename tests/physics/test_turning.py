"""Sphero-lines that turn about a pivot (docs/bodies.md): the kinematics of the turn, a
turning plate striking a free disk (the contact meets v + omega x r), and the engine's
determinism with a turning line in a bed."""
import math

import numpy as np
import pytest

from intrudem import (ConstantVelocity, ContactLaw, Particles, Simulation, cell_walls,
                      intruder)
from intrudem.scenarios.deposit import triangular_lattice
from intrudem.engine.state import EngineState
from intrudem.kernels.layout import C_REBUILDS


def turning_bed(threads, omega=20.0, n=300):
    """300 disks on the intruder, which rises at 5 cm/s and turns at `omega` [rad/s]
    about its centre."""
    rng = np.random.default_rng(42)
    pos = triangular_lattice(n, 0.0, 0.04, 0.006, 4.1e-3)
    d = rng.uniform(2e-3, 4e-3, n)
    law = ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.5)
    walls = cell_walls(0.04, 0.3) + [intruder(0.02, 0.002)]
    sim = Simulation(Particles(pos, d), walls, law, dt_fraction=0.1, threads=threads,
                     motions={"intruder": ConstantVelocity((0.02, 0.002), (0.0, 0.05))})
    sim.turn("intruder", omega)
    return sim


def lone_line(omega, pivot, velocity=(0.0, 0.0)):
    """A 20 mm plate at (0.05, 0.05) and one disk far away, no gravity."""
    law = ContactLaw(kn=1e5, kt=5e4, restitution=0.5, mu=0.0, kr=0.0, mu_roll=0.0)
    plate = intruder(0.05, 0.05, length=0.020, thickness=0.002, name="plate")
    sim = Simulation(Particles([[0.01, 0.01]], [2e-3]), [plate], law, dt_fraction=0.05,
                     gravity=(0.0, 0.0))
    sim.turn("plate", omega, pivot)
    sim.drive("plate", ConstantVelocity(pivot, velocity))  # the pivot's path
    return sim


def test_a_line_turns_about_its_pivot_as_the_pivot_moves():
    """omega = 3 rad/s about a pivot 4 mm left of the centre, the pivot moving at
    (0, 1 mm/s): after n steps the axis has turned by n omega dt and the centre lies on
    the circle of radius 4 mm about the moved pivot."""
    sim = lone_line(3.0, (0.046, 0.05), velocity=(0.0, 1e-3))
    n = 20000
    sim.run(n)
    theta = 3.0 * n * sim.dt
    assert sim.wall_axis("plate") == pytest.approx((math.cos(theta), math.sin(theta)),
                                                   abs=1e-12)
    pivot = np.array([0.046, 0.05 + 1e-3 * n * sim.dt])
    centre = sim.wall_position("plate")
    assert centre - pivot == pytest.approx((4e-3 * math.cos(theta),
                                            4e-3 * math.sin(theta)), abs=1e-13)


def test_a_turning_plate_strikes_a_disk_with_its_material_velocity():
    """A plate turning at omega about its centre meets a free disk (no friction, no
    gravity) 6 mm out on its arm: the disk leaves along the plate's normal at (1 + e)
    omega r, e the exact restitution, and the plate receives the opposite impulse."""
    e, omega, r, d = 0.5, 2.0, 6e-3, 2e-3
    law = ContactLaw(kn=1e5, kt=5e4, restitution=e, mu=0.0, kr=0.0, mu_roll=0.0,
                     exact_restitution=True)
    plate = intruder(0.05, 0.05, length=0.020, thickness=0.002, name="plate")
    gap = 2e-5
    disk = Particles([[0.05 + r, 0.05 + 1e-3 + 0.5 * d + gap]], [d])
    sim = Simulation(disk, [plate], law, dt_fraction=0.02, gravity=(0.0, 0.0))
    sim.turn("plate", omega)
    mass = float(sim.mass[0])
    t_contact = math.pi * math.sqrt(mass / law.kn)
    n = int(3 * t_contact / sim.dt) + int(gap / (omega * r) / sim.dt)
    sim.run(n)
    assert sim.contacts().i.size == 0  # the disk has left the plate
    v = sim.velocity[0]
    theta = float(np.arctan2(*sim.wall_axis("plate")[::-1]))
    # the contact lasted ~1e-3 s: the plate turned by ~2e-3 rad meanwhile (the 1 %)
    assert np.hypot(*v) == pytest.approx((1 + e) * omega * r, rel=0.01)
    normal_angle = math.degrees(math.atan2(v[1], v[0]))
    assert normal_angle == pytest.approx(90.0 + math.degrees(theta), abs=0.5)
    # Newton's third law: the plate's impulse (its mean load x the duration) is -m dv
    impulse = sim.mean_wall_force("plate")[:2] * n * sim.dt
    assert impulse == pytest.approx(-mass * v, rel=1e-6, abs=1e-12)


def test_turning_lines_are_bit_identical_across_threads_splits_and_states(tmp_path):
    from intrudem.io.files import read_state, write_state

    import h5py

    a, b, c = (turning_bed(t) for t in (1, 2, 1))
    a.run(3000)
    b.run(3000)
    for n in (1, 1499, 1500):
        c.run(n)
    assert a.state.counters[C_REBUILDS] > 5  # rebuilds happened, some for the turn
    for x, y, z in zip(state(a), state(b), state(c)):
        assert np.array_equal(x, y) and np.array_equal(x, z)
    with h5py.File(tmp_path / "s.h5", "w") as f:
        write_state(f.create_group("state"), a.state)
    with h5py.File(tmp_path / "s.h5", "r") as f:
        resumed = Simulation.from_state(read_state(f["state"]), motions=a.motions)
    for sim in (a, resumed):
        sim.run(1200)
    for x, y in zip(state(a), state(resumed)):
        assert np.array_equal(x, y)


def test_a_state_from_before_turning_reads_as_still_lines():
    """Format 2 (intrudem 0.2) has no wall_spin / wall_swept: read as zeros, it goes on
    exactly as the state it was."""
    sim = turning_bed(1, omega=0.0)
    sim.run(500)
    arrays = sim.state.to_arrays()
    for k in ("wall_spin", "wall_swept"):
        del arrays[k]
    arrays["format_version"] = np.array(2)
    old = EngineState.from_arrays(arrays)
    assert not old.wall_spin.any() and old.wall_swept.shape == (len(old.wall_names),)
    resumed = Simulation.from_state(old, motions=sim.motions)
    for s in (sim, resumed):
        s.run(700)
    for x, y in zip(state(sim), state(resumed)):
        assert np.array_equal(x, y)


def state(sim):
    return (sim.position.copy(), sim.velocity.copy(), sim.spin.copy(),
            sim.wall_load("intruder"), sim.wall_axis("intruder"),
            sim.wall_position("intruder"))


def test_a_disk_turning_with_a_turning_line_winds_no_rolling_moment():
    """The rolling spring against a sphero-line resists the disk's spin relative to the
    line's: a disk resting on a plate that turns at omega, spinning at omega itself
    (carried round, not rolling), keeps M_r = 0 (to rounding); a disk that does not spin
    rolls at -omega relative to the plate and winds M_r = k_r omega dt per step (no
    friction, so the rolling moment is the disk's only torque; limit out of reach)."""
    omega, d, kr = 2.0, 2e-3, 1e-3
    law = ContactLaw(kn=1e5, kt=5e4, restitution=0.5, mu=0.0, kr=kr, mu_roll=1.0)
    moments = {}
    for spin in (omega, 0.0):
        plate = intruder(0.05, 0.05, length=0.020, thickness=0.002, name="plate")
        # on the plate's top face above its pivot (its centre), overlapping by 1 um
        disk = Particles([[0.05, 0.05 + 1e-3 + 0.5 * d - 1e-6]], [d], spin=[spin])
        sim = Simulation(disk, [plate], law, dt_fraction=0.05, gravity=(0.0, 0.0))
        sim.turn("plate", omega)
        n = 10  # a few steps of a contact that lasts about 30
        sim.run(n)
        c = sim.contacts()
        assert c.i.size == 1 and c.j[0] == -1  # still on the plate
        moments[spin] = (float(c.rolling_moment[0]), n * sim.dt)
    mr, t = moments[0.0]
    # relative spin 0: rounding of the increments alone (the still-line rule gave k_r omega t)
    assert abs(moments[omega][0]) < 1e-9 * kr * omega * t
    # one increment a step; the moment spins the disk up a little meanwhile (0.1 %)
    assert mr == pytest.approx(kr * omega * t, rel=2e-3)
