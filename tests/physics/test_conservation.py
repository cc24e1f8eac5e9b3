"""Conservation laws: momentum in a free gas, energy drift O(dt^2), Newton's third law
between disks and a driven intruder, and the weight of a bed at rest."""
import numpy as np

from intrudem import ConstantVelocity, ContactLaw, Particles, Simulation, cell_walls, intruder
from intrudem.scenarios.deposit import deposit, triangular_lattice


def gas(n=150, seed=1, spacing=3.3e-3, speed=0.5):
    rng = np.random.default_rng(seed)
    pos = triangular_lattice(n, 0.0, 0.05, 0.0, spacing)
    d = rng.uniform(2e-3, 3e-3, n)
    vel = rng.normal(0.0, speed, (n, 2))
    spin = rng.normal(0.0, 50.0, n)
    return pos, d, vel, spin


def test_momentum_is_conserved_in_a_free_gas():
    """No walls, no gravity, friction and rolling resistance on: total momentum changes by
    rounding only (relative to sum m|v|: below 1e-13) over many collisions."""
    pos, d, vel, spin = gas(speed=0.2)
    sim = Simulation(Particles(pos, d, velocity=vel, spin=spin), [],
                     ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.7),
                     dt_fraction=0.05, gravity=(0.0, 0.0))
    p0 = (sim.mass[:, None] * sim.velocity).sum(axis=0)
    scale = np.sum(sim.mass * np.hypot(*sim.velocity.T))
    collisions = 0
    for _ in range(400):
        sim.run(25)
        collisions += len(sim.contacts())
    assert collisions > 100  # a test of collisions, not of free flight
    p1 = (sim.mass[:, None] * sim.velocity).sum(axis=0)
    assert np.all(np.abs(p1 - p0) < 1e-13 * scale)


def energy_error(dt_fraction, duration=0.05):
    """Largest relative error of kinetic + elastic energy for five disks of unequal sizes
    bouncing along a line between two walls (non-chaotic, so runs with different dt stay
    comparable), checked after every step."""
    d = np.array([2e-3, 3e-3, 2.5e-3, 4e-3, 2.2e-3])
    pos = np.column_stack([0.006 + 0.008 * np.arange(5), np.full(5, 0.01)])
    vel = np.column_stack([[0.3, -0.2, 0.5, -0.1, -0.4], np.zeros(5)])
    law = ContactLaw(kn=1e6, kt=5e5, restitution=1.0, mu=0.0, kr=0.0, mu_roll=0.0)
    sim = Simulation(Particles(pos, d, velocity=vel), cell_walls(0.045, 0.02), law,
                     dt_fraction=dt_fraction, gravity=(0.0, 0.0))
    e0 = sim.kinetic_energy + sim.elastic_energy()
    worst = 0.0
    for _ in range(int(round(duration / sim.dt))):
        sim.run(1)
        worst = max(worst, abs(sim.kinetic_energy + sim.elastic_energy() - e0))
    return worst / e0


def test_energy_error_is_second_order_in_dt():
    """e = 1, mu = 0, elastic walls: the largest energy error over the run is C (dt/dt_c)^2
    with C within [0.05, 0.5] while dt varies eightfold (an O(dt) error would make C grow
    eightfold and leave the band; measured C: 0.11 to 0.27)."""
    for fraction in (0.16, 0.08, 0.04, 0.02):
        c = energy_error(fraction) / fraction ** 2
        assert 0.05 < c < 0.5, (fraction, c)


def test_newton_third_law_between_intruder_and_disks():
    """A driven intruder ploughs a gravity-free gas: the momentum the disks gain equals the
    impulse the intruder loses (trapezoidal sum of its per-step loads), to 1e-12."""
    pos, d, vel, spin = gas(n=120, speed=0.05)
    plough = intruder(0.025, -0.004, length=0.02, thickness=0.003)
    sim = Simulation(Particles(pos, d, velocity=vel), [plough],
                     ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.8),
                     dt_fraction=0.05, gravity=(0.0, 0.0),
                     motions={"intruder": ConstantVelocity((0.025, -0.004), (0.0, 0.5))})
    impulse = np.zeros(2)
    p_start = (sim.mass[:, None] * sim.velocity).sum(axis=0)
    touched = 0
    for _ in range(3000):
        before = sim.wall_load("intruder")[:2]
        sim.run(1)
        impulse += 0.5 * sim.dt * (before + sim.wall_load("intruder")[:2])
        touched += np.any(sim.contacts().with_wall("intruder"))
    p_end = (sim.mass[:, None] * sim.velocity).sum(axis=0)
    assert touched > 100 and np.abs(impulse).max() > 0
    np.testing.assert_allclose(p_end - p_start, -impulse, rtol=1e-12,
                               atol=1e-12 * np.abs(impulse).max())
    # and, contact by contact, the table's forces on the disks sum to minus the load
    c = sim.contacts()
    on_disks = c.force[c.with_wall("intruder")].sum(axis=0)
    np.testing.assert_allclose(on_disks, -sim.wall_load("intruder")[:2], rtol=1e-12)


def test_bed_at_rest_weight_is_carried_by_walls_and_intruder():
    """Walls + intruder carry the bed's weight to 1e-3 once it is at rest."""
    law = ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.3)
    sim = deposit(250, 0.04, law, obstacles=[intruder(0.02, 0.0015)], rest_energy=1e-9,
                  max_time=3.0, seed=3)
    sim.run(2000)
    carried = sum(sim.mean_wall_force(name)[1] for name in sim.wall_names)
    weight = sim.mass.sum() * 9.81
    assert abs(-carried - weight) / weight < 1e-3
    assert sim.mean_wall_force("intruder")[1] < 0  # it holds part of the bed
