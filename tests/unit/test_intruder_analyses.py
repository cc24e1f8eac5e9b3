"""The rotating blade's torque curve and the stick-slip events (analysis.intruders) on
series whose answers are known."""
import math

import numpy as np
import pytest

from intrudem.analysis.intruders import StickSlip, TorqueCurve
from intrudem.errors import IntrudemError


def test_the_torque_curve_recovers_a_known_angular_dependence():
    """torque = -1 - 0.5 cos(2 angle) over 3.5 turns of a plate (period 180 deg): each
    bin's mean is the cosine's mean over the bin, to 1e-3 N, and the mean over whole
    periods is -1 N to 1e-3."""
    angle = np.linspace(0.0, 3.5 * 2 * math.pi, 20001)
    torque = -1.0 - 0.5 * np.cos(2 * angle)
    c = TorqueCurve(period=180.0, bins=36).compute(angle, torque)
    centre = np.radians(c.angle_deg)
    half = math.radians(2.5)  # half a bin; the bin mean of cos(2a)
    expect = -1.0 - 0.5 * np.cos(2 * centre) * math.sin(2 * half) / (2 * half)
    assert c.torque == pytest.approx(expect, abs=1e-3)
    assert c.mean_torque == pytest.approx(-1.0, abs=1e-3)
    assert c.turns == pytest.approx(3.5)
    assert c.samples.sum() == len(angle)


def test_the_torque_curve_refuses_a_body_that_does_not_turn():
    with pytest.raises(IntrudemError, match="did not turn"):
        TorqueCurve(period=360.0, bins=12).compute(np.zeros(10), np.ones(10))


def sawtooth(period=2.0, rise=1.5, size=1.0, t_end=20.005, noise=0.0, seed=0):
    """A stick-slip spring force: a linear rise of `size` over `rise` s, then a linear
    drop back over period - rise s, from a base of 2 N/m."""
    t = np.arange(0.0, t_end, 0.01)
    phase = np.mod(t, period)
    f = np.where(phase < rise, phase / rise, (period - phase) / (period - rise)) * size
    rng = np.random.default_rng(seed)
    return t, 2.0 + f + noise * rng.standard_normal(len(t))


def test_stick_slip_events_of_a_sawtooth():
    """A sawtooth of period 2 s and drop 1 N/m over 20 s: 10 slips (the last ends at
    20 s), the period 2 s to one sample, sizes 1 N/m to 1 %, each lasting 0.5 s."""
    t, f = sawtooth()
    r = StickSlip(min_drop=0.05).compute(t, f, stiffness=300.0, velocity=1.2e-3)
    assert r.slips == 10
    assert r.period == pytest.approx(2.0, abs=0.01)
    assert r.events["size"] == pytest.approx(np.ones(10), rel=0.01)
    assert r.events["duration"] == pytest.approx(np.full(10, 0.5), abs=0.011)
    assert r.regime == "stick-slip"
    assert r.loading_rate == pytest.approx(0.36)
    assert r.size_cv < 0.01


def test_steady_sliding_has_no_slips_above_the_noise():
    """A constant 3 N/m with noise of s.d. 0.5 % of it: over 2000 samples the noise
    stays within about 4 s.d., a drop of at most 4 % of the mean: no slip at 5 %."""
    t = np.arange(0.0, 20.0, 0.01)
    f = 3.0 + 0.015 * np.random.default_rng(3).standard_normal(len(t))
    r = StickSlip(min_drop=0.05).compute(t, f)
    assert r.slips == 0 and r.regime == "steady sliding"
    assert math.isnan(r.period)


def test_stick_slip_needs_a_spring_force():
    with pytest.raises(IntrudemError, match="spring-driven"):
        StickSlip().compute(np.arange(5.0), np.full(5, np.nan))


def test_stuck_most_of_the_time_is_stick_slip_moving_on_is_steady_sliding():
    """The same sawtooth force: an intruder at rest but for the drops (stuck 75 % of
    the time) is stick-slip; one moving at 0.8 V throughout is steady sliding, however
    its force drops (the bed's own ruptures)."""
    t, f = sawtooth()
    v_stuck = np.where(np.mod(t, 2.0) < 1.5, 0.0, 4.8e-3)
    stuck = StickSlip().compute(t, f, velocity=1.2e-3, intruder_velocity=v_stuck)
    assert stuck.stick_fraction == pytest.approx(0.75, abs=0.01)
    assert stuck.regime == "stick-slip"
    moving = StickSlip().compute(t, f, velocity=1.2e-3,
                                 intruder_velocity=np.full(len(t), 0.96e-3))
    assert moving.stick_fraction == 0.0 and moving.regime == "steady sliding"
    assert moving.slips == stuck.slips == 10


def test_one_slip_of_an_intruder_stuck_all_along_is_stick_slip():
    """A soft spring loads for 18 s and throws the intruder out of a shallow bed at its
    only slip: stuck 90 % of the time, one slip, stick-slip all the same."""
    t = np.arange(0.0, 20.0, 0.01)
    f = np.where(t < 18.0, 20.0 + 3.0 * t, 2.0)
    v = np.where(t < 18.0, 0.0, 5e-2)
    r = StickSlip().compute(t, f, velocity=1.2e-3, intruder_velocity=v)
    assert r.slips == 1 and r.stick_fraction == pytest.approx(0.9, abs=0.01)
    assert r.regime == "stick-slip"
