"""Binary impacts against closed-form results of the linear spring-dashpot model.

References: the clamped (never attractive) linear dashpot ends the contact when the total
force vanishes (Schwager & Poeschel, Phys. Rev. E 75, 051304, 2007); oblique impacts in
the gross-sliding and the no-slip regimes follow Chung & Ooi, Granular Matter 13, 643 (2011),
tests 3-4, written for linear springs and a disk (I = m r^2/2).
"""
import math

import numpy as np
import pytest

from intrudem import ContactLaw, Particles, Simulation, SpheroLine, damping_ratio

D = 3e-3  # [m]
R = D / 2
RHO = 2500.0
MASS = RHO * math.pi * D ** 2 / 4
KN = 1e7  # [N/m]
TOL = 0.01  # relative tolerance asked of every result below


def clamped_dashpot(restitution: float, m_eff: float, kn: float):
    """(contact duration [s], effective restitution [-]) of the clamped linear dashpot."""
    z = damping_ratio(restitution)
    w0 = math.sqrt(kn / m_eff)
    w = w0 * math.sqrt(1 - z * z)
    phi = math.atan2(2 * z * math.sqrt(1 - z * z), 1 - 2 * z * z)
    tc = (math.pi - phi) / w
    e_eff = math.exp(-z * w0 * tc) * (math.cos(phi) + z / math.sqrt(1 - z * z) * math.sin(phi))
    return tc, e_eff


def floor():
    return [SpheroLine((-1.0, 0.0), (1.0, 0.0), 0.0, "floor")]


def law(restitution=0.9, mu=0.5, kn=KN):
    return ContactLaw(kn=kn, kt=kn / 2, restitution=restitution, mu=mu, kr=0.0, mu_roll=0.0)


def track_contact(sim, load, max_steps=20000):
    """Step until a contact has begun and ended; returns its duration [s] (steps with a
    non-zero force, times dt)."""
    touching = 0
    for _ in range(max_steps):
        sim.run(1)
        if load(sim) != 0.0:
            touching += 1
        elif touching:
            return touching * sim.dt
    raise AssertionError("contact did not end")


@pytest.mark.parametrize("e", [0.5, 0.9, 1.0])
def test_normal_impact_on_wall(e):
    v0 = 0.2
    sim = Simulation(Particles([[0.0, R + 1e-6]], [D], RHO, velocity=[[0.0, -v0]]), floor(),
                     law(e), dt_fraction=0.002, gravity=(0, 0))
    tc = track_contact(sim, lambda s: s.wall_load("floor")[1])
    tc_ref, e_ref = clamped_dashpot(e, MASS, KN)
    assert tc == pytest.approx(tc_ref, rel=TOL)
    assert sim.velocity[0, 1] / v0 == pytest.approx(e_ref, rel=TOL)
    assert abs(sim.velocity[0, 0]) < 1e-15 and abs(sim.spin[0]) < 1e-12


@pytest.mark.parametrize("e", [0.5, 0.9, 1.0])
def test_normal_impact_disk_disk(e):
    v0 = 0.2
    pos = [[0.0, 0.0], [D + 2e-6, 0.0]]
    sim = Simulation(Particles(pos, [D, D], RHO, velocity=[[v0 / 2, 0], [-v0 / 2, 0]]), [],
                     law(e), dt_fraction=0.002, gravity=(0, 0))
    tc = track_contact(sim, lambda s: s.force[0, 0])
    tc_ref, e_ref = clamped_dashpot(e, MASS / 2, KN)
    assert tc == pytest.approx(tc_ref, rel=TOL)
    relative = sim.velocity[1, 0] - sim.velocity[0, 0]
    assert relative / v0 == pytest.approx(e_ref, rel=TOL)
    # equal and opposite: the centre of mass does not move
    assert abs(sim.velocity[0, 0] + sim.velocity[1, 0]) < 1e-15


def test_clamp_raises_restitution_slightly_above_nominal():
    """The engine's rebound for the paper's e = 0.9 lies just above 0.9 (documented)."""
    v0 = 0.2
    sim = Simulation(Particles([[0.0, R + 1e-6]], [D], RHO, velocity=[[0.0, -v0]]), floor(),
                     law(0.9), dt_fraction=0.002, gravity=(0, 0))
    track_contact(sim, lambda s: s.wall_load("floor")[1])
    assert 0.9 < sim.velocity[0, 1] / v0 < 0.91


@pytest.mark.parametrize("e", [0.3, 0.5, 0.9])
def test_exact_damping_rebounds_with_the_requested_restitution(e):
    """material.damping = 'exact': the clamped dashpot's zeta is solved so that a binary
    impact, wall or disk-disk, rebounds with e itself (tolerance 0.2 %, the time
    integration's error at dt = 0.002 dt_c)."""
    exact = ContactLaw(kn=KN, kt=KN / 2, restitution=e, mu=0.5, kr=0.0, mu_roll=0.0,
                       exact_restitution=True)
    assert exact.effective_restitution == pytest.approx(e, abs=1e-12)
    assert exact.zeta > damping_ratio(e)  # more damping than the nominal formula's
    v0 = 0.2
    sim = Simulation(Particles([[0.0, R + 1e-6]], [D], RHO, velocity=[[0.0, -v0]]), floor(),
                     exact, dt_fraction=0.002, gravity=(0, 0))
    track_contact(sim, lambda s: s.wall_load("floor")[1])
    assert sim.velocity[0, 1] / v0 == pytest.approx(e, rel=2e-3)
    pos = [[0.0, 0.0], [D + 2e-6, 0.0]]
    sim = Simulation(Particles(pos, [D, D], RHO, velocity=[[v0 / 2, 0], [-v0 / 2, 0]]), [],
                     exact, dt_fraction=0.002, gravity=(0, 0))
    track_contact(sim, lambda s: s.force[0, 0])
    assert (sim.velocity[1, 0] - sim.velocity[0, 0]) / v0 == pytest.approx(e, rel=2e-3)


def test_nominal_damping_effective_restitution_matches_the_closed_form():
    """ContactLaw.effective_restitution (printed by `config show` and `info`) is the
    rebound of the nominal law, as measured above against the closed form."""
    for e in (0.5, 0.9):
        _, e_ref = clamped_dashpot(e, MASS, KN)
        assert law(e).effective_restitution == pytest.approx(e_ref, rel=1e-12)
    assert law(0.9).effective_restitution == pytest.approx(0.902, abs=5e-4)


def test_exact_damping_below_the_clamped_minimum_is_refused():
    from intrudem.errors import IntrudemError

    with pytest.raises(IntrudemError, match="least a clamped linear dashpot"):
        ContactLaw(kn=KN, kt=KN / 2, restitution=0.05, mu=0.5, kr=0.0, mu_roll=0.0,
                   exact_restitution=True)


def oblique(vx, vn, mu, e):
    sim = Simulation(Particles([[0.0, R + 1e-6]], [D], RHO, velocity=[[vx, -vn]]), floor(),
                     law(e, mu), dt_fraction=0.002, gravity=(0, 0))
    track_contact(sim, lambda s: s.wall_load("floor")[1])
    return sim


@pytest.mark.parametrize("vx", [0.3, 0.5, 1.0])
def test_oblique_impact_gross_sliding(vx):
    """Sliding throughout (tan(incidence) > 2 mu from the start, and the slip velocity
    3 mu (1 + e) v_n lost over the impact stays below vx): tangential impulse = mu J_n."""
    vn, mu, e = 0.1, 0.3, 0.9
    assert vx / vn > 2 * mu and vx > 3 * mu * (1 + e) * vn
    sim = oblique(vx, vn, mu, e)
    _, e_eff = clamped_dashpot(e, MASS, KN)
    jn = (1 + e_eff) * vn  # normal impulse per unit mass
    assert sim.velocity[0, 1] == pytest.approx(e_eff * vn, rel=TOL)
    assert sim.velocity[0, 0] == pytest.approx(vx - mu * jn, rel=TOL)
    assert sim.spin[0] == pytest.approx(-2 * mu * jn / R, rel=TOL)


@pytest.mark.parametrize("vx", [0.02, 0.05, 0.1])
def test_oblique_impact_no_slip(vx):
    """Coulomb limit never reached: the contact point's slip velocity u obeys
    u'' = -(3 k_t/m) u over the contact duration pi sqrt(m/k_n) (e = 1)."""
    vn, e = 0.1, 1.0
    sim = oblique(vx, vn, 1e6, e)
    tc = math.pi * math.sqrt(MASS / KN)
    wt = math.sqrt(3 * (KN / 2) / MASS)
    u0 = vx  # slip velocity of the contact point along +x (disk not spinning at first)
    u1 = u0 * math.cos(wt * tc)
    jx = MASS * (u1 - u0) / 3  # tangential impulse along x
    assert sim.velocity[0, 1] == pytest.approx(vn, rel=TOL)
    assert sim.velocity[0, 0] == pytest.approx(vx + jx / MASS, rel=TOL)
    assert sim.spin[0] == pytest.approx(jx * R / (MASS * R * R / 2), rel=TOL)
    # the rebound spin and slip differ in sign from the sliding case: a real stick test
    assert u1 < 0


def test_oblique_disk_disk_sliding_spins_both_disks_the_same_way():
    """Two equal disks meet along x while sliding past each other along y (gross sliding):
    J_t = mu J_n, J_n = m_eff (1 + e_eff) v_n, and each disk spins by -mu J_n r / I.

    The branch vector turns as the disks slide past each other, which shortens the contact
    by about (v_t t_c)^2 / D relative to the overlap; a stiff k_n keeps that below 0.5 %."""
    vn, vt, mu, e, kn = 0.1, 0.3, 0.3, 0.9, 1e9
    assert vt / (2 * vn) > mu  # sliding from the first step
    pos = [[0.0, 0.0], [D + 2e-7, 0.0]]
    vel = [[vn / 2, vt / 2], [-vn / 2, -vt / 2]]
    sim = Simulation(Particles(pos, [D, D], RHO, velocity=vel), [], law(e, mu, kn),
                     dt_fraction=0.002, gravity=(0, 0))
    track_contact(sim, lambda s: s.force[0, 0])
    _, e_eff = clamped_dashpot(e, MASS / 2, kn)
    jn = MASS / 2 * (1 + e_eff) * vn
    assert vt > 6 * mu * jn / MASS  # and still sliding at the end
    inertia = MASS * R * R / 2
    np.testing.assert_allclose(sim.spin, [-mu * jn * R / inertia] * 2, rtol=TOL)
    np.testing.assert_allclose(sim.velocity[:, 1], [vt / 2 - mu * jn / MASS,
                                                    -vt / 2 + mu * jn / MASS], rtol=TOL)
