"""Liquid bridges in the engine (docs/model.md, Capillary bridges) against the bridge
law's closed forms: two disks pulled apart feel F(s) and are let go at the rupture gap,
no force before a first contact, a bridge forms again on a new contact, the kinetic
energy lost in an elastic approach and separation equals the work of F(s), a disk
hangs under another by its bridge above a Bond number of 1 and falls below it, the
intruder lifts a disk bridged to it; results bit-identical across threads and resume."""
import math

import numpy as np
import pytest

from intrudem import ContactLaw, Particles, Simulation, SpheroLine
from intrudem.engine import BridgeLaw
from intrudem.engine.trajectories import ConstantVelocity
from intrudem.kernels.capillary import bridge_work

D = 3e-3  # [m]
R = D / 2
RHO = 2500.0
MASS = RHO * math.pi * D ** 2 / 4  # [kg/m]
G = 9.81
VOLUME = 1e-3 * 4 / 3 * math.pi * R ** 3  # [m^3], a thousandth of a bead's volume


def bridges_of(bond: float) -> BridgeLaw:
    """The bridge law whose attraction at contact between two D beads is `bond` times
    a bead's weight: 2 pi R gamma / depth = Bo m g (depth D, theta = 0)."""
    return BridgeLaw(tension=bond * MASS * G * D / (2 * math.pi * R), contact_angle=0.0,
                     volume=VOLUME, depth=D)


def test_the_law_refuses_what_it_cannot_compute_and_says_its_bound():
    from intrudem.errors import IntrudemError
    assert bridges_of(1.0).contact_angle == 0.0  # a fully wetting liquid is allowed
    with pytest.raises(IntrudemError, match=r"contact_angle must be finite and in \[0, "
                                            r"pi/2\) \[rad\], got 1.57"):
        BridgeLaw(tension=0.07, contact_angle=0.5 * math.pi, volume=VOLUME, depth=D)
    with pytest.raises(IntrudemError, match=r"volume must be finite and > 0 \[m\^3\]"):
        BridgeLaw(tension=0.07, contact_angle=0.0, volume=0.0, depth=D)


def law(restitution=0.9):
    return ContactLaw(kn=1e6, kt=5e5, restitution=restitution, mu=0.5, kr=0.0, mu_roll=0.0)


def pair(gap: float, speed: float, restitution=0.9, bond=1.0, dt_fraction=0.02):
    """Two D disks on the x axis, `gap` [m] apart (< 0: overlapping), each moving away
    from the other at `speed` [m/s] (< 0: towards), no gravity, wet with `bond`."""
    x = R + 0.5 * gap
    sim = Simulation(Particles([[-x, 0.0], [x, 0.0]], [D, D], RHO,
                               velocity=[[-speed, 0.0], [speed, 0.0]]), [],
                     law(restitution), dt_fraction=dt_fraction, gravity=(0.0, 0.0))
    sim.set_bridges(bridges_of(bond))
    return sim


def gap_of(sim) -> float:
    return float(sim.position[1, 0] - sim.position[0, 0] - D)


def test_two_disks_pulled_apart_follow_the_law_and_let_go_at_rupture():
    """Each step's force on the left disk is F(s) at that step's gap (relative 1e-9);
    it vanishes at the first gap >= s_c, and the bridge is gone for good."""
    bl = bridges_of(1.0)
    s_c = bl.rupture_gap(R)
    sim = pair(-1e-6, 0.1)
    seen, last_bridged, first_free = 0, None, None
    for _ in range(4000):
        sim.run(1)
        s, f = gap_of(sim), float(sim.state.force[0, 0])
        if s <= 0.0:
            continue
        if s < s_c:
            assert f == pytest.approx(bl.force(s, R), rel=1e-9)
            assert len(sim.bridges()["i"]) == 1
            seen, last_bridged = seen + 1, s
        else:
            first_free = s if first_free is None else first_free
            assert f == 0.0 and len(sim.bridges()["i"]) == 0
            if s > 2 * s_c:
                break
    assert seen > 100 and last_bridged < s_c <= first_free
    assert first_free - last_bridged < 1e-5  # one step's travel


def test_no_force_before_contact_and_a_new_bridge_on_each_contact():
    """Approaching from within the rupture gap, no force acts until the disks touch;
    after the bridge breaks they approach again free of any force, and the next contact
    forms a bridge anew."""
    bl = bridges_of(1.0)
    s_c = bl.rupture_gap(R)
    sim = pair(0.5 * s_c, -0.05)
    for cycle in range(2):
        while gap_of(sim) > 0.0:  # the approach: no bridge yet
            assert sim.state.force[0, 0] == 0.0 and len(sim.bridges()["i"]) == 0
            sim.run(1)
        stretched = False
        while gap_of(sim) < 1.5 * s_c:
            sim.run(1)
            if 0.0 < gap_of(sim) < s_c:
                stretched = True
                assert sim.state.force[0, 0] == pytest.approx(bl.force(gap_of(sim), R),
                                                              rel=1e-9)
        assert stretched, cycle
        sim.velocity[:, 0] = [0.05, -0.05]  # back towards each other


def test_energy_lost_in_a_cycle_is_the_work_of_the_bridge():
    """An elastic head-on collision (e = 1, no friction at play): the kinetic energy lost
    from before the approach to after the rupture is the integral of F(s) from 0 to s_c
    (relative 1e-3: the attraction starts at the first contact and stops at the
    rupture within a step, an error of the order of F(0) times a step's travel, 4e-4
    of the work at dt = dt_c / 500)."""
    bl = bridges_of(1.0)
    s_c = bl.rupture_gap(R)
    sim = pair(1e-4, -0.1, restitution=1.0, dt_fraction=0.002)
    before = sim.kinetic_energy
    while gap_of(sim) < 1.2 * s_c or sim.state.force[0, 0] != 0.0:
        sim.run(1)
    lost = before - sim.kinetic_energy
    work = bridge_work(0.0, s_c, R, VOLUME, bl.gamma_cos)
    assert lost == pytest.approx(work, rel=1e-3)
    assert work > 0.05 * before  # the bridge takes a real share


# disk A rests on two fixed pegs (sphero-lines of no length, 0.4 mm thick) 2.8 mm
# apart, at a height of sqrt(1.7^2 - 1.4^2) mm above them; B, under A, is 0.77 mm
# from the pegs, beyond a bridge's reach: only the bridge to A can hold it
PEG_X, PEG_R = 1.4e-3, 0.2e-3
A_Y = math.sqrt((R + PEG_R) ** 2 - PEG_X ** 2)


def hanging(bond: float):
    """A on the pegs, B just touching it from below, gravity on, wet with `bond`;
    0.2 s later."""
    pegs = [SpheroLine((x, 0.0), (x, 0.0), 2 * PEG_R, f"peg{k}")
            for k, x in enumerate((-PEG_X, PEG_X))]
    sim = Simulation(Particles([[0.0, A_Y - 1e-8], [0.0, A_Y - D]], [D, D], RHO), pegs,
                     law(0.3), dt_fraction=0.05)
    sim.set_bridges(bridges_of(bond))
    sim.run(int(0.2 / sim.dt))
    return sim


@pytest.mark.parametrize("bond", [1.5, 0.7])
def test_a_disk_hangs_by_its_bridge_above_a_bond_number_of_one(bond):
    """Bo = 1.5: B hangs under A, the gap closed (within 10 um); Bo = 0.7: the bridge
    cannot carry B's weight, B falls (g t^2 / 2 = 0.2 m in 0.2 s) and its bridge is
    gone. A stays on its pegs either way. (Close to Bo = 1 the well that holds B is
    a few micrometres deep, F(s) = m g at s sqrt(R/V) = 0.08 for Bo = 1.1, and the
    settling of A on its pegs shakes B out of it.)"""
    sim = hanging(bond)
    a, b = sim.position
    assert a[1] == pytest.approx(A_Y, abs=1e-5)
    with_a = sim.bridges()["j"] == 1
    if bond > 1:
        assert b[1] == pytest.approx(A_Y - D, abs=1e-5)
        assert (a[1] - b[1]) - D < 1e-6  # A and B in contact, or nearly
        assert with_a.sum() == 1
    else:
        assert b[1] < -0.1
        assert with_a.sum() == 0


def test_the_intruder_lifts_a_disk_bridged_to_it():
    """A disk hangs under a horizontal intruder by their bridge (twice the pair's at
    Bo = 1, so it carries the disk); the intruder rises 3 mm at 1 cm/s and the disk rises
    with it, to 0.05 mm."""
    v = 0.01
    plate = SpheroLine((-0.005, 0.0), (0.005, 0.0), 0.002, "intruder")
    sim = Simulation(Particles([[0.0, -0.001 - R + 1e-7]], [D], RHO), [plate], law(0.3),
                     dt_fraction=0.05,
                     motions={"intruder": ConstantVelocity((0.0, 0.0), (0.0, v))})
    sim.set_bridges(bridges_of(1.0))
    y0 = float(sim.position[0, 1])
    sim.run(int(0.3 / sim.dt))
    assert float(sim.position[0, 1]) - y0 == pytest.approx(0.3 * v, abs=5e-5)
    assert sim.bridges()["j"].tolist() == [-1]


def wet_bed(threads: int) -> Simulation:
    """60 disks of 2-4 mm dropped from a loose lattice into a 30 mm box, wet (Bo = 2)."""
    rng = np.random.default_rng(5)
    d = rng.uniform(2e-3, 4e-3, 60)
    xy = np.array([[3e-3 + 4.5e-3 * (k % 6), 3e-3 + 4.5e-3 * (k // 6)] for k in range(60)])
    box = [SpheroLine((0, 0), (0.03, 0), 0.0, "bottom"), SpheroLine((0, 0), (0, 0.1), 0.0,
                                                                    "left"),
           SpheroLine((0.03, 0), (0.03, 0.1), 0.0, "right")]
    sim = Simulation(Particles(xy, d, RHO, velocity=rng.normal(0, 0.05, (60, 2))), box,
                     law(0.5), dt_fraction=0.1, threads=threads)
    sim.set_bridges(bridges_of(2.0))
    return sim


def test_a_wet_bed_is_bit_identical_across_threads_and_resume():
    """A falling wet bed: 1 and 2 threads, and a run resumed from its state halfway,
    give the same positions, velocities and bridges, bit for bit; bridges did form."""
    one = wet_bed(1).run(3000)
    two = wet_bed(2).run(3000)
    half = wet_bed(1).run(1500)
    resumed = Simulation.from_state(half.snapshot()).run(1500)
    for other in (two, resumed):
        for name in ("position", "velocity", "spin", "pair_wet", "wall_wet", "pair_ft"):
            assert np.array_equal(getattr(one.state, name), getattr(other.state, name)), name
    assert len(one.bridges()["i"]) > 20
