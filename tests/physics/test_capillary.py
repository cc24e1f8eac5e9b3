"""The capillary bridge law (kernels/capillary.py, docs/model.md "Capillary bridges")
against its closed forms, its scaling, its integral and YADE's own check value."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from intrudem.kernels.capillary import (bridge_force, bridge_work, contact_bridge_force,
                                        rupture_gap)

R1, R2 = 19.0e-6, 32.5e-6  # [m]
R_STAR = 2 * R1 * R2 / (R1 + R2)
GAMMA, THETA, VOLUME = 24.0e-3, math.radians(10.0), 12.0e-19  # [N/m], [rad], [m^3]


def test_force_at_contact_is_two_pi_r_gamma_cos_theta():
    """At zero gap (and in contact) the closed form gives the classic small-bridge limit
    2 pi R* gamma cos(theta), to 1e-12."""
    f0 = 2 * math.pi * R_STAR * GAMMA * math.cos(THETA)
    for gap in (0.0, -1e-9):
        assert bridge_force(gap, R_STAR, VOLUME, GAMMA * math.cos(THETA)) == \
            pytest.approx(f0, rel=1e-12)


def test_the_contact_force_without_the_gap_is_the_same_number():
    """The kernels' shortcut for a bridge in contact gives bridge_force at gap 0 (and
    below) bit for bit, over radii of six decades, volumes of twelve and tensions."""
    rng = np.random.default_rng(7)
    for _ in range(500):
        r, v, g = 10.0 ** rng.uniform(-6, 0), 10.0 ** rng.uniform(-20, -8), rng.uniform(0, 1)
        assert contact_bridge_force(r, g) == bridge_force(0.0, r, v, g)
        assert contact_bridge_force(r, g) == bridge_force(-1e-6 * r, r, v, g)


def test_gap_enters_only_through_s_sqrt_r_over_v():
    """F / F(0) is a function of s sqrt(R*/V) alone: doubling the gap and quadrupling
    the volume leaves it unchanged (1e-12), and doubling the gap alone does not."""
    gc = GAMMA * math.cos(THETA)
    f0 = bridge_force(0.0, R_STAR, VOLUME, gc)
    for gap in (1e-8, 1e-7, 5e-7):
        a = bridge_force(gap, R_STAR, VOLUME, gc) / f0
        assert bridge_force(2 * gap, R_STAR, 4 * VOLUME, gc) / f0 == pytest.approx(a, rel=1e-12)
        assert bridge_force(2 * gap, R_STAR, VOLUME, gc) / f0 < a


def test_matches_the_half_gap_form_of_willett():
    """Willett et al.'s eq. 12 written in the half gap, cos(theta) / (1 + 2.1 h + 10 h^2)
    with h = (s / 2) sqrt(R*/V), gives the same force to 1e-12 over the bridge's range."""
    gc = GAMMA * math.cos(THETA)
    for gap in np.linspace(0.0, rupture_gap(R_STAR, VOLUME, THETA), 9):
        h = gap / 2 * math.sqrt(R_STAR / VOLUME)
        expected = 2 * math.pi * R_STAR * gc / (1 + 2.1 * h + 10 * h * h)
        assert bridge_force(gap, R_STAR, VOLUME, gc) == pytest.approx(expected, rel=1e-12)


def test_yade_check_value():
    """YADE's own check of its Willett_analytic law (scripts/checks-and-tests,
    checkCapillaryModels.py): spheres of 19 and 32.5 um, gamma 24 mN/m, theta 10 deg,
    V = 1.2e-18 m^3, placed at 0.99999 of contact and moved apart at 1 mm/s with
    dt = 1e-6 s; after 250 steps the force, computed on the positions of 249 moves, is
    6.78192074e-7 N, which YADE checks to 1e-4. The same gap here gives it to 1e-6."""
    gap = 249 * 1e-6 * 1e-3 - 1e-5 * (R1 + R2)
    f = bridge_force(gap, R_STAR, VOLUME, GAMMA * math.cos(THETA))
    assert f == pytest.approx(6.78192074e-07, rel=1e-6)


def test_rupture_gap():
    """(1 + theta/2)(V*^(1/3) + V*^(2/3)/10) R*: for V = R*^3 and theta = 0, 1.1 R*; for
    small bridges it tends to Lian et al.'s (1 + theta/2) V^(1/3) (ratio within
    V*^(1/3)/10 of 1); it grows with the contact angle."""
    assert rupture_gap(R_STAR, R_STAR ** 3, 0.0) == pytest.approx(1.1 * R_STAR, rel=1e-12)
    for v_star in (1e-6, 1e-4, 1e-2):
        lian = (1 + THETA / 2) * (v_star * R_STAR ** 3) ** (1 / 3)
        ratio = rupture_gap(R_STAR, v_star * R_STAR ** 3, THETA) / lian
        assert 1.0 < ratio <= 1.0 + 0.1 * v_star ** (1 / 3) + 1e-12
    assert rupture_gap(R_STAR, VOLUME, 0.5) > rupture_gap(R_STAR, VOLUME, 0.1)


def test_work_is_the_integral_of_the_force():
    """The closed-form work from contact to rupture equals the numerical integral of the
    force (scipy quad, 1e-10 relative), and is additive over a split of the range."""
    gc = GAMMA * math.cos(THETA)
    sc = rupture_gap(R_STAR, VOLUME, THETA)
    numeric, _ = quad(lambda s: bridge_force(s, R_STAR, VOLUME, gc), 0.0, sc,
                      epsabs=0.0, epsrel=1e-12)
    assert bridge_work(0.0, sc, R_STAR, VOLUME, gc) == pytest.approx(numeric, rel=1e-10)
    half = 0.4 * sc
    assert bridge_work(0.0, half, R_STAR, VOLUME, gc) + bridge_work(
        half, sc, R_STAR, VOLUME, gc) == pytest.approx(numeric, rel=1e-10)
