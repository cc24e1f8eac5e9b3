"""Coarse graining against analytic results (docs/coarse-graining.md)."""
import math

import numpy as np
import pytest
from scipy import integrate

from intrudem.fields.cg import CoarseGraining
from intrudem.engine.state import Contacts
from intrudem.errors import IntrudemError

D = 3e-3


def test_truncated_kernel_integrates_to_one():
    cg = CoarseGraining(D, (0, 0.1, 0, 0.1))
    value, err = integrate.quad(lambda r: 2 * math.pi * r * cg.kernel(r), 0, cg.cutoff)
    assert value == pytest.approx(1.0, abs=1e-10)
    assert cg.kernel(cg.cutoff * 1.0001) == 0.0
    # the normalisation of docs/coarse-graining.md for the default cut-off 4 w
    assert cg.norm == pytest.approx(1 / (2 * math.pi * cg.w ** 2 * (1 - math.exp(-8))))


def test_density_integrates_to_the_mass_away_from_the_edges():
    rng = np.random.default_rng(1)
    n = 60
    pos = rng.uniform(0.035, 0.065, (n, 2))
    d = rng.uniform(2e-3, 4e-3, n)
    cg = CoarseGraining(D, (0, 0.1, 0, 0.1))
    ds = cg.compute(pos, np.zeros((n, 2)), d, density=2500.0)
    mass = (2500.0 * math.pi * d ** 2 / 4).sum()
    total = float(ds.density.sum()) * cg.dx ** 2
    assert total == pytest.approx(mass, rel=1e-3)
    area = float(ds.solid_fraction.sum()) * cg.dx ** 2
    assert area == pytest.approx((math.pi * d ** 2 / 4).sum(), rel=1e-3)
    assert ds.density.attrs["units"] == "kg/m^2" and ds.x.attrs["units"] == "m"


def test_rigid_translation_gives_its_velocity_wherever_there_is_matter():
    rng = np.random.default_rng(2)
    n = 40
    pos = rng.uniform(0.01, 0.09, (n, 2))
    v = np.tile([0.3, -0.1], (n, 1))
    ds = CoarseGraining(D, (0, 0.1, 0, 0.1)).compute(pos, v, np.full(n, D), 2500.0)
    matter = ds.density.values > 0
    assert matter.sum() > 1000
    np.testing.assert_allclose(ds.velocity_x.values[matter], 0.3, rtol=1e-12)
    np.testing.assert_allclose(ds.velocity_y.values[matter], -0.1, rtol=1e-12)
    assert np.all(np.isnan(ds.velocity_x.values[~matter]))
    np.testing.assert_allclose(ds.speed.values[matter], math.hypot(0.3, 0.1), rtol=1e-12)


def test_single_disk_gives_the_analytic_gaussian():
    cg = CoarseGraining(D, (0, 0.05, 0, 0.04), w=2e-3, dx=5e-4)
    r0 = np.array([[0.0213, 0.0171]])
    ds = cg.compute(r0, np.array([[0.0, 0.002]]), np.array([D]), 2500.0)
    m = 2500.0 * math.pi * D ** 2 / 4
    xx, yy = np.meshgrid(cg.x, cg.y)
    expected = m * cg.kernel(np.hypot(xx - r0[0, 0], yy - r0[0, 1]))
    np.testing.assert_allclose(ds.density.values, expected, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ds.momentum_y.values, 0.002 * expected, rtol=1e-12, atol=0)


def test_intruder_frame_and_v_star():
    pos = np.array([[0.05, 0.03]])
    vel = np.array([[0.0, 2.4e-3]])
    cg = CoarseGraining(D, (-0.02, 0.02, -0.02, 0.02), frame="intruder")
    ds = cg.compute(pos, vel, np.array([D]), 2500.0, intruder=(0.05, 0.02, 0.0, 1.2e-3))
    j, i = np.unravel_index(np.argmax(ds.density.values), ds.density.shape)
    assert cg.x[i] == pytest.approx(0.0, abs=cg.dx) and cg.y[j] == pytest.approx(0.01, abs=cg.dx)
    np.testing.assert_allclose(ds.velocity_y.values[j, i], 1.2e-3, rtol=1e-12)
    assert float(ds.v_star.values[j, i]) == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(IntrudemError, match="needs the intruder"):
        cg.compute(pos, vel, np.array([D]), 2500.0)


def test_bad_parameters_are_refused():
    with pytest.raises(IntrudemError, match="w must be finite and > 0"):
        CoarseGraining(D, (0, 1, 0, 1), w=-1.0)
    with pytest.raises(IntrudemError, match="empty domain"):
        CoarseGraining(D, (0, 0, 0, 1))


def _pair():
    """Two touching disks and a contact force on disk 0 (from disk 1)."""
    pos = np.array([[0.0500, 0.0400], [0.0525, 0.0420]])
    d = np.array([0.0032, 0.0032])
    b = pos[0] - pos[1]
    n = b / np.linalg.norm(b)
    one = np.zeros(1)
    contacts = Contacts(i=np.array([0]), j=np.array([1]), point=(pos[:1] + pos[1:]) / 2,
                        normal=n[None], overlap=one, normal_force=np.array([7.0]),
                        tangential_force=np.array([-1.5]), rolling_moment=one, mu_star=one)
    f = 7.0 * n + (-1.5) * np.array([-n[1], n[0]])
    return pos, d, contacts, f, b


def test_contact_stress_of_one_contact_is_f_outer_b_spread_along_the_branch():
    pos, d, contacts, f, b = _pair()
    cg = CoarseGraining(D, (0, 0.1, 0, 0.08))
    ds = cg.compute(pos, np.zeros((2, 2)), d, 2500.0, contacts=contacts)
    # integrated over the plane: f (x) b (the kernel integrates to one; 1e-5 is the grid
    # sum of the truncated Gaussian)
    for c, (a, bb) in zip(("xx", "xy", "yx", "yy"), ((0, 0), (0, 1), (1, 0), (1, 1))):
        total = float(ds[f"stress_contact_{c}"].sum()) * cg.dx ** 2
        assert total == pytest.approx(f[a] * b[bb], rel=1e-5)
        # at rest the kinetic part vanishes and the total is the contact part
        np.testing.assert_array_equal(ds[f"stress_{c}"].values, ds[f"stress_contact_{c}"].values)
    # node values against adaptive quadrature of the line integral of G
    peak = abs(f[1] * b[1]) * cg.norm
    for x, y in [(0.051, 0.041), (0.055, 0.045), (0.06, 0.036), (0.045, 0.05)]:
        i, j = np.argmin(abs(cg.x - x)), np.argmin(abs(cg.y - y))
        r = np.array([cg.x[i], cg.y[j]])
        line, _ = integrate.quad(lambda s: float(cg.kernel(np.linalg.norm(r - pos[0] + s * b))),
                                 0, 1, epsabs=1e-12)
        assert ds.stress_contact_yy.values[j, i] == pytest.approx(f[1] * b[1] * line,
                                                                  abs=1e-4 * peak)


def test_static_bed_stress_divergence_balances_the_weight():
    """A bed at rest under gravity: div(sigma) = rho g away from the walls and the surface
    (one cut-off away); tolerance 1 % of rho g on the mean, 1 % rms."""
    from intrudem import ContactLaw
    from intrudem.scenarios.deposit import deposit

    law = ContactLaw.from_material(young=4e6 / 3e-3)
    sim = deposit(600, 0.1, law, seed=2, max_time=3.0, rest_energy=1e-9)
    table = sim.contacts()
    top = float((sim.position[:, 1] + sim.radius).max())
    cg = CoarseGraining(D, (0, 0.1, 0, top))
    ds = cg.compute(sim.position, sim.velocity, sim.diameter, 2500.0, contacts=table)
    div_y = (np.gradient(ds.stress_yx.values, cg.dx, axis=1)
             + np.gradient(ds.stress_yy.values, cg.dx, axis=0))
    div_x = (np.gradient(ds.stress_xx.values, cg.dx, axis=1)
             + np.gradient(ds.stress_xy.values, cg.dx, axis=0))
    xx, yy = np.meshgrid(cg.x, cg.y)
    m = cg.cutoff
    inner = (xx > m) & (xx < 0.1 - m) & (yy > m) & (yy < top - m - D)
    assert inner.sum() > 1000
    weight = 9.81 * ds.density.values[inner]
    assert (-div_y[inner]).mean() == pytest.approx(weight.mean(), rel=0.01)
    assert np.sqrt(np.mean((div_y[inner] + weight) ** 2)) < 0.01 * weight.mean()
    assert np.sqrt(np.mean(div_x[inner] ** 2)) < 0.01 * weight.mean()
    # compression positive: the vertical stress grows with depth
    assert np.all(ds.stress_yy.values[inner] > 0)


def test_the_body_frame_turns_a_rigidly_rotating_bed_back_to_rest():
    """Disks turning rigidly with a body (v = v_ref + omega x r) at angle 0.7 rad: in
    the body's frame their velocity field vanishes (to 1e-12 m/s) and their density is
    the one of the unturned disks in a frame centred on the reference point (to 1e-9
    relative)."""
    from intrudem.fields.cg import CoarseGraining

    rng = np.random.default_rng(5)
    base = rng.uniform(-0.01, 0.01, (60, 2))
    d = rng.uniform(2e-3, 3e-3, 60)
    angle, omega, ref, v_ref = 0.7, 3.0, np.array([0.05, 0.04]), np.array([1e-3, 2e-3])
    c, s = np.cos(angle), np.sin(angle)
    turned = base @ np.array([[c, -s], [s, c]]).T
    pos = ref + turned
    vel = v_ref + omega * np.column_stack([-turned[:, 1], turned[:, 0]])
    body = CoarseGraining(2.5e-3, (-0.01, 0.01, -0.01, 0.01), dx=1e-3, frame="body")
    lab = CoarseGraining(2.5e-3, (-0.01, 0.01, -0.01, 0.01), dx=1e-3)
    a = body.compute(pos, vel, d, 2500.0, intruder=(*ref, *v_ref, angle, omega),
                     intruder_speed=1.0)
    b = lab.compute(base, np.zeros_like(base), d, 2500.0)
    assert np.nanmax(np.abs(a.velocity_x.values)) < 1e-12
    assert np.nanmax(np.abs(a.velocity_y.values)) < 1e-12
    assert np.allclose(a.density.values, b.density.values, rtol=1e-9, atol=1e-9)


def test_pair_displacement_of_a_rigid_translation_is_that_translation():
    """Disks moved rigidly by v dt between two frames (their recorded instantaneous
    velocities anything): the pair's coarse-grained velocity is v wherever there is
    matter, to 1e-12 m/s, at the middle positions and time (what PIV of the pair
    measures)."""
    from intrudem.fields.cg import CoarseGraining
    from intrudem.io.runfile import Frame, pair_motion

    rng = np.random.default_rng(2)
    p0 = rng.uniform(0.0, 0.02, (80, 2))
    v, dt = np.array([3e-3, -1e-3]), 0.05
    noise = rng.normal(0.0, 0.1, (80, 2))  # instantaneous velocities: not the pair's
    a = Frame(1.0, 0, 0.01, p0, noise, np.zeros(80), None)  # no contacts needed
    b = Frame(1.0 + dt, 10, 0.01, p0 + v * dt, -noise, np.zeros(80), None)
    pair = pair_motion(a, b, ["intruder"])
    assert pair.time == pytest.approx(1.0 + dt / 2)
    assert np.allclose(pair.position, p0 + 0.5 * v * dt, atol=1e-15)
    cg = CoarseGraining(2.5e-3, (0.0, 0.02, 0.0, 0.02), dx=1e-3)
    ds = cg.compute(pair.position, pair.velocity, np.full(80, 2.5e-3), 2500.0)
    inside = ds.density.values > 1e-3 * ds.density.values.max()
    assert np.abs(ds.velocity_x.values[inside] - v[0]).max() < 1e-12
    assert np.abs(ds.velocity_y.values[inside] - v[1]).max() < 1e-12
