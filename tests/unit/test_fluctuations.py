"""The threshold-free measures of the drag force's fluctuations against signals whose
answers are known in closed form."""
import math

import numpy as np
import pytest

from intrudem.analysis.fluctuations import (Fluctuations, TopLayers, crossing_height,
                                            falls_through)
from intrudem.errors import IntrudemError

DH = 12e-6  # [m] one sample of 0.01 s at 1.2 mm/s
V = 1.2e-3  # [m/s]


def _sine(wavelength=4e-3, amplitude=0.2, h1=0.15):
    h = np.arange(0.0, h1, DH)
    return h, 60.0 * (1.0 + amplitude * np.sin(2 * np.pi * h / wavelength))


def test_the_spectrum_peaks_at_a_sine_wavelength_and_gives_its_frequency():
    """Sines of 5 and 3.3 mm over a constant mean: the peak of k S(k) within 5 % (the
    segments of 20 mm resolve 1/20 mm^-1, zero padding places the peak between; the
    factor k moves the peak of the Hann window's main lobe, about 4 % at 5 mm), f =
    V / lambda. The running mean over 10 mm spans whole periods of 5 mm: it is the
    constant mean, and r the sine itself."""
    h, f = _sine(3.3e-3)
    assert Fluctuations().compute(h, f, surface=0.15).peak_wavelength == pytest.approx(
        3.3e-3, rel=0.05)
    h, f = _sine(5e-3)
    r = Fluctuations().compute(h, f, surface=0.15, velocity=V)
    assert r.peak_wavelength == pytest.approx(5e-3, rel=0.05)
    assert r.peak_frequency == pytest.approx(V / r.peak_wavelength, rel=1e-12)
    assert not r.at_bound
    # the relative fluctuation of a sine of relative amplitude a: std a / sqrt(2)
    assert r.relative_std == pytest.approx(0.2 / math.sqrt(2), rel=0.02)


def test_correlation_lengths_of_a_sine_are_the_cosine_crossings():
    """The autocorrelation of a sine is cos(2 pi s / lambda): it falls below 1/e at
    s = lambda arccos(1/e) / (2 pi) and below 0 at lambda / 4 (within 2 %: the biased
    estimator's factor 1 - s / range is 1 % at s = 1 mm over 110 mm)."""
    lam = 4e-3
    h, f = _sine(lam)
    r = Fluctuations().compute(h, f, surface=0.15)
    assert r.correlation_length == pytest.approx(lam * math.acos(math.exp(-1)) / (2 * math.pi),
                                                 rel=0.02)
    assert r.zero_crossing_length == pytest.approx(lam / 4, rel=0.02)


def test_white_noise_has_a_correlation_length_below_one_sample_spacing_times_two():
    rng = np.random.default_rng(1)
    h = np.arange(0.0, 0.15, DH)
    f = 60.0 * (1.0 + 0.1 * rng.standard_normal(len(h)))
    r = Fluctuations().compute(h, f, surface=0.15)
    assert r.correlation_length < 2 * DH


def test_the_amplitude_reaches_zero_where_a_linear_envelope_does():
    """Noise whose standard deviation falls linearly to zero at H = 0.14 m, in a bed whose
    surface is at 0.155 m: the fit over the upper range (up to 15 mm below the surface)
    extrapolates to it within 1.5 mm (each window's std scatters by 1/sqrt(250); the
    running mean over 2 mm removes a little of the noise, evenly)."""
    rng = np.random.default_rng(2)
    h = np.arange(0.0, 0.155, DH)
    sigma = np.clip(40.0 * (0.14 - h), 0.0, None)  # [N/m], zero above 0.14 m
    f = 200.0 * (0.155 - h) + 5.0 + sigma * rng.standard_normal(len(h))
    r = Fluctuations(trend=2e-3).compute(h, f, surface=0.155)
    assert r.amplitude_fit["slope"] < 0
    assert r.amplitude_zero_height == pytest.approx(0.14, abs=1.5e-3)
    # each window's std follows the envelope where it is large
    deep = (r.amplitude_height > 0.03) & (r.amplitude_height < 0.1)
    np.testing.assert_allclose(r.amplitude[deep], 40.0 * (0.14 - r.amplitude_height[deep]),
                               rtol=0.15)


def test_crossing_height_of_chains_that_stop_at_a_known_height():
    """Frames percolate below H = 0.1 m and not above: in bins of 5 mm the share falls
    through 1/2 within one bin of it."""
    hf = np.linspace(0.0, 0.15, 301)
    assert crossing_height(hf, hf < 0.1, 5e-3) == pytest.approx(0.1, abs=5e-3)
    assert math.isnan(crossing_height(hf, np.ones_like(hf, bool), 5e-3))
    assert falls_through([0.0, 1.0], [1.0, 0.0], 0.5) == pytest.approx(0.5)


def test_top_layers_three_ways_with_their_sensitivities():
    rng = np.random.default_rng(3)
    h = np.arange(0.0, 0.155, DH)
    sigma = np.clip(40.0 * (0.14 - h), 0.0, None)
    f = 200.0 * (0.155 - h) + 5.0 + sigma * rng.standard_normal(len(h))
    hf = np.linspace(0.0, 0.155, 156)
    r = TopLayers().compute(h, f, 0.155, d_mean=3e-3, frame_height=hf,
                            percolates=hf < 0.11)
    assert r.amplitude == pytest.approx(0.015, abs=2e-3)
    assert r.chains == pytest.approx(0.045, abs=5e-3)
    assert len(r.amplitude_depths) == 3 and len(r.event_depths) == 5
    assert r.spread("chains") <= 0.01
    no_tables = TopLayers().compute(h, f, 0.155, d_mean=3e-3)
    assert math.isnan(no_tables.chains)
    # the study's rows carry each way's sensitivity as a number [mm]
    from intrudem.report.numbers import fluctuation_rows
    rows = {q: v for q, v, *_ in fluctuation_rows({"top_layers": r.to_dict()})}
    for way, name in (("amplitude", "top layer: fluctuations vanish, spread over the window"),
                      ("events", "top layer: last event, spread over the fraction"),
                      ("chains", "top layer: no strong chain to a wall, spread over the share")):
        assert rows[name] == pytest.approx(r.spread(way) * 1e3, rel=1e-12), name


@pytest.mark.parametrize("kw", [{"trend": 0}, {"segment": -1.0}, {"window": float("nan")},
                                {"start": -1e-3}, {"fit_from": 1.5}])
def test_bad_parameters_give_one_line(kw):
    with pytest.raises(IntrudemError, match="fluctuations"):
        Fluctuations(**kw)


def test_a_range_shorter_than_two_segments_is_refused():
    h, f = _sine(h1=0.03)
    with pytest.raises(IntrudemError, match="shorter than two segments"):
        Fluctuations().compute(h, f, surface=0.03)
    with pytest.raises(IntrudemError, match="rise"):
        Fluctuations().compute(h[::-1], f, surface=0.15)
