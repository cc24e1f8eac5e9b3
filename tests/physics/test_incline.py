"""A disk on an incline: rolling without slip, sliding, and rolling resistance.

The incline is a long horizontal sphero-line with gravity tilted by theta, so that
'down the slope' is +x. Accelerations come from a quadratic fit of x(t).
"""
import math

import numpy as np
import pytest

from intrudem import ContactLaw, Particles, Simulation, SpheroLine

D = 3e-3
R = D / 2
RHO = 2500.0
MASS = RHO * math.pi * D ** 2 / 4
KN = 1e6
G = 9.81


def incline_run(theta_deg, mu, mu_roll=0.0, kr=0.0, duration=0.2, samples=40):
    th = math.radians(theta_deg)
    g = (G * math.sin(th), -G * math.cos(th))
    rest = MASS * G * math.cos(th) / KN  # static overlap: start without a bounce
    law = ContactLaw(kn=KN, kt=KN / 2, restitution=0.5, mu=mu, kr=kr, mu_roll=mu_roll)
    sim = Simulation(Particles([[0.0, R - rest]], [D], RHO),
                     [SpheroLine((-1.0, 0.0), (2.0, 0.0), 0.0, "slope")], law,
                     dt_fraction=0.05, gravity=g)
    n = int(duration / sim.dt / samples)
    t, x = [0.0], [0.0]
    for _ in range(samples):
        sim.run(n)
        t.append(sim.time)
        x.append(sim.position[0, 0])
    accel = 2 * np.polyfit(t, x, 2)[0]
    return sim, accel, th


@pytest.mark.parametrize("theta", [10.0, 20.0, 40.0])
def test_rolls_without_slipping(theta):
    sim, a, th = incline_run(theta, mu=0.5)
    assert math.tan(th) < 3 * 0.5
    assert a == pytest.approx(2 / 3 * G * math.sin(th), rel=0.01)
    # no slip: v = -omega r at the end (tolerance 1 %)
    assert -sim.spin[0] * R == pytest.approx(sim.velocity[0, 0], rel=0.01)


@pytest.mark.parametrize("theta", [60.0, 70.0])
def test_slides_when_tan_exceeds_3mu(theta):
    mu = 0.5
    sim, a, th = incline_run(theta, mu=mu)
    assert math.tan(th) > 3 * mu
    assert a == pytest.approx(G * (math.sin(th) - mu * math.cos(th)), rel=0.01)
    # sliding: the friction torque spins the disk at alpha = 2 mu g cos(theta)/r
    alpha = 2 * mu * G * math.cos(th) / R
    assert -sim.spin[0] == pytest.approx(alpha * sim.time, rel=0.01)


def test_rolling_resistance_holds_below_its_limit():
    """|M_r| <= mu_r F_n holds the disk while tan(theta) < mu_r/r (here mu_r/r = 0.01)."""
    mu_roll = 0.5 * D * 1e-2
    kr = D ** 2 * KN * 1e-4
    crit = math.degrees(math.atan(mu_roll / R))
    sim, a, th = incline_run(0.5 * crit, mu=0.5, mu_roll=mu_roll, kr=kr)
    free = 0.5 * (2 / 3) * G * math.sin(th) * sim.time ** 2  # distance if it rolled
    assert abs(sim.position[0, 0]) < 0.01 * free
    # the rolling spring has no damping: the disk rocks elastically, well below the speed
    # it would have reached rolling freely
    assert abs(sim.velocity[0, 0]) < 0.05 * (2 / 3) * G * math.sin(th) * sim.time


def test_rolling_resistance_slows_rolling_above_its_limit():
    """Above the limit, a = (2/3) g (sin(theta) - (mu_r/r) cos(theta)) (tolerance 2 %)."""
    mu_roll = 0.5 * D * 1e-2
    kr = D ** 2 * KN * 1e-4
    crit = math.degrees(math.atan(mu_roll / R))
    sim, a, th = incline_run(4 * crit, mu=0.5, mu_roll=mu_roll, kr=kr)
    expected = 2 / 3 * G * (math.sin(th) - mu_roll / R * math.cos(th))
    assert a == pytest.approx(expected, rel=0.02)
    assert a < 0.8 * 2 / 3 * G * math.sin(th)  # clearly slower than free rolling
