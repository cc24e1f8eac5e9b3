"""DragEvents (drops of the recorded force against its local mean) and label_phases,
on synthetic forces with known answers."""
import math

import numpy as np
import pytest

from intrudem.analysis import DragEvents, label_phases
from intrudem.errors import IntrudemError

STEP = 1.2e-5  # [m]: 1.2 mm/s sampled every 0.01 s


def decaying_saw_tooth(noise=0.0, seed=0):
    """Teeth 2.5 mm apart from H = 10 to 67.5 mm on a local mean that decays from 200 to
    20 N/m; each rises by 40 % of it (linearly over the tooth) and drops at once. Returns
    H [m], F [N/m], the event heights [m] and the designed drops [N/m]."""
    h = np.arange(0.0, 0.08, STEP)
    at = np.arange(0.01, 0.0676, 2.5e-3)
    mean = 200.0 * np.exp(-math.log(10.0) * h / 0.08)
    f = mean.copy()
    edges = np.concatenate([[0.0075], at])
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (h >= a) & (h < b)
        f[sel] = mean[sel] * (0.8 + 0.4 * (h[sel] - a) / (b - a))
    f[h < 0.0075] = 0.8 * mean[h < 0.0075]
    f[h >= at[-1]] = mean[h >= at[-1]]
    last = np.searchsorted(h, at) - 1  # the last sample of each tooth
    drops = f[last] - f[last + 1]
    f += np.random.default_rng(seed).normal(0.0, noise, h.shape)
    return h, f, at, drops


def test_every_event_of_a_decaying_saw_tooth_is_found_none_spurious():
    h, f, at, drops = decaying_saw_tooth(noise=0.3)
    res = DragEvents(fraction=0.2, window=2.5e-3).compute(
        h, f, d_mean=3e-3, velocity=1.2e-3, surface=0.08)
    ev, s = res.events, res.summary
    assert s["events"] == len(at)
    # the peak is the last sample of each tooth (the noise on the slow top can put the
    # highest sample a few earlier)
    off = np.abs(ev["height"] - (at - STEP))
    assert np.median(off) <= 1.5 * STEP and off.max() <= 5 * STEP
    assert np.allclose(np.diff(ev["height"]), 2.5e-3, atol=6 * STEP)
    assert math.isclose(s["event_spacing"], 2.5e-3, rel_tol=2e-3)
    assert s["event_spacing_std"] < 3 * STEP
    assert math.isclose(s["event_frequency"], 1.2e-3 / 2.5e-3, rel_tol=1e-3)
    # the drops follow the decaying mean: 40 % of it, from 80 to 12 N/m
    # less the bias of the noise: the highest peak and lowest end of ~17 samples (+-1.8 sigma)
    assert np.allclose(ev["drop"], drops, rtol=0.03, atol=1.5)
    assert drops[0] > 5 * drops[-1]
    assert s["amplitude_fit"]["slope"] < 0
    # each drop ends past the tooth's last sample, within the bound of 2 max_drop_length
    # (the end is the lowest noisy sample of the flat bottom)
    last = np.searchsorted(h, at) - 1
    assert np.all(ev["minimum_index"] > last)
    assert np.all(ev["drop_length"] <= 2 * 0.2e-3 + STEP)
    assert math.isclose(s["last_event_height"], at[-1], abs_tol=6 * STEP)
    assert math.isclose(s["top_layer_depth"], 0.08 - at[-1], abs_tol=6 * STEP)
    # a global threshold of the old kind would miss the small teeth at the top: here
    # the relative drop is the same, about 0.4 of the local mean, all the way up
    assert np.all(np.abs(ev["relative_drop"][:-1] - 0.4) < 0.1)


def test_sharp_dips_of_a_few_samples_are_events():
    # what the 0.2 mm running mean skipped: drops of 50 % lasting 3 samples
    h = np.arange(0.0, 0.05, STEP)
    f = np.full(h.shape, 100.0) + np.random.default_rng(2).normal(0.0, 0.5, h.shape)
    at = [0.01, 0.02, 0.03, 0.04]
    for a in at:
        k = int(np.searchsorted(h, a))
        f[k:k + 3] = 50.0
    res = DragEvents().compute(h, f, d_mean=3e-3)
    assert res.summary["events"] == 4
    # on a flat top the peak is the highest noisy sample up to max_drop_length before
    assert np.all(np.abs(res.events["height"] - (np.array(at) - STEP)) <= 0.2e-3)
    assert np.allclose(res.events["minimum_height"], np.array(at), atol=3 * STEP)
    assert np.all(np.abs(res.events["drop"] - 50.0) < 3.0)


def test_a_slow_decline_is_no_rupture():
    h = np.arange(0.0, 0.05, STEP)
    f = 100.0 - 1500.0 * h  # falls 50 % over 33 mm, 0.3 N/m per max_drop_length
    assert DragEvents().compute(h, f, d_mean=3e-3).summary["events"] == 0


def test_noise_below_the_floor_makes_no_events():
    h = np.arange(0.0, 0.05, STEP)
    rng = np.random.default_rng(1)
    # near the surface: a few N/m of force, noise well below the floor
    f = 4.0 + rng.normal(0.0, 0.3, h.shape)
    res = DragEvents(floor=3.0).compute(h, f, d_mean=3e-3)
    assert res.summary["events"] == 0 and math.isnan(res.summary["event_spacing"])
    # the same noise passes the relative test (a fall of > 20 % of 4 N/m) without it
    assert DragEvents(floor=0.1).compute(h, f, d_mean=3e-3).summary["events"] > 10


def test_the_sensitivity_count_never_rises_with_the_fraction():
    h, f, at, _ = decaying_saw_tooth(noise=3.0, seed=4)
    res = DragEvents(sensitivity=np.linspace(0.02, 0.6, 30)).compute(h, f, d_mean=3e-3)
    sens = res.sensitivity
    assert np.all(np.diff(sens.events) <= 0)
    assert sens.events[0] > len(at)  # noise counted at 2 %
    assert sens.events[-1] < len(at) / 2  # the teeth drop 40 %: at 60 % only noise
    at_02 = sens.events[np.argmin(np.abs(sens.fraction - 0.2))]
    assert at_02 == DragEvents(fraction=float(sens.fraction[np.argmin(np.abs(
        sens.fraction - 0.2))])).compute(h, f, d_mean=3e-3).summary["events"]
    rows = sens.table()
    assert len(rows) == 30 and rows[0]["fraction"] == pytest.approx(0.02)
    from matplotlib.axes import Axes

    assert isinstance(res.plot_sensitivity(), Axes)
    assert res.to_dict()["sensitivity"]["events [count]"] == list(sens.events)


def test_phases_of_a_saw_tooth_are_the_designed_intervals():
    h = np.arange(0.0, 0.04, STEP)
    f = np.full(h.shape, 50.0)
    # teeth: loading from 10 to 12 mm, drop 12 mm to 12.06 mm (5 samples), quiet to 15
    # mm, loading to 17 mm, drop to 17.06 mm, then quiet to the top
    design = [(0.010, 0.012, 0.01206), (0.015, 0.017, 0.01706)]
    for a, b, c in design:
        up = (h >= a) & (h <= b)
        f[up] = 50.0 + 50.0 * (h[up] - a) / (b - a)
        down = (h > b) & (h <= c)
        f[down] = 100.0 - 50.0 * (h[down] - b) / (c - b)
    res = DragEvents(max_drop_length=0.2e-3).compute(h, f, d_mean=3e-3)
    assert res.summary["events"] == 2
    ev = res.events
    assert np.allclose(ev["start_height"], [a for a, _, _ in design], atol=STEP)
    assert np.allclose(ev["height"], [b for _, b, _ in design], atol=STEP)
    assert np.allclose(ev["minimum_height"], [c for _, _, c in design], atol=STEP)
    # instants between samples, on a fine grid of heights
    x = np.linspace(0.0005, 0.0395, 7801)
    ph = label_phases(x, res)
    want = np.full(x.shape, "quiet", dtype=object)
    idx = np.full(x.shape, -1)
    for n, (a, b, c) in enumerate(design):
        lo, hi = (x > a + STEP) & (x < b - STEP), (x > b + STEP) & (x < c - STEP)
        want[lo], want[hi], idx[lo | hi] = "loading", "rupture", n
    sure = np.ones(x.shape, bool)  # leave out one sample around each boundary
    for edge in np.ravel(design):
        sure &= np.abs(x - edge) > STEP
    assert np.array_equal(ph.labels[sure], want[sure].astype(str))
    assert np.array_equal(ph.event[sure], idx[sure])
    assert sum(ph.counts.values()) == len(x)
    assert ph.counts["rupture"] > 0 and ph.counts["loading"] > ph.counts["rupture"]
    assert np.array_equal(ph.mask("quiet"), ph.labels == "quiet")
    # times: the same labels through the series' times (constant velocity)
    t = h / 1.2e-3
    pt = label_phases(x / 1.2e-3, res, axis=t)
    assert np.array_equal(pt.labels, ph.labels) and np.array_equal(pt.event, ph.event)
    # before the series and after it: quiet
    assert list(label_phases([-1.0, 1.0], res).labels) == ["quiet", "quiet"]


@pytest.mark.parametrize("bad", [dict(fraction=0.0), dict(fraction=1.5), dict(window=0.0),
                                 dict(floor=-1.0), dict(max_drop_length=-1e-4),
                                 dict(min_separation=-1.0), dict(smoothing=math.nan),
                                 dict(sensitivity=[0.0, 2.0]),
                                 dict(fit_range=(0.05, 0.01))])
def test_bad_event_parameters_raise_one_line(bad):
    with pytest.raises(IntrudemError) as err:
        DragEvents(**bad)
    assert "\n" not in str(err.value) and "drag events" in str(err.value)


def test_bad_phase_axis_raises_one_line():
    h, f, _, _ = decaying_saw_tooth()
    res = DragEvents().compute(h, f, d_mean=3e-3)
    for axis in (h[:10], h[::-1]):
        with pytest.raises(IntrudemError) as err:
            label_phases([0.02], res, axis=axis)
        assert "\n" not in str(err.value)
    with pytest.raises(IntrudemError):
        label_phases([0.02], res).mask("sliding")
