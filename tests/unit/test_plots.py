"""Figures that take arrays: what they draw against what (intrudem.plots)."""
import warnings

import matplotlib.image
import numpy as np
import pytest

from intrudem.plots.report import space_time


def _slipping():
    """H of a spring-driven intruder over 40 frames: it rises, goes back 0.2 mm in a slip,
    rises again [m]; frame times [s]; a centre-line map (40, 30) of v_y / V."""
    t = np.linspace(0.0, 4.0, 40)
    h = 5e-3 + 1.2e-3 * t - 2e-4 * (t > 2.0)
    y = np.linspace(0.0, 0.03, 30)
    return h, t, y, np.sin(np.add.outer(t, y * 100))


def test_space_time_of_a_slipping_intruder_is_drawn_against_time(tmp_path):
    """With the frames' times the map's axis only grows: no warning from pcolormesh (the
    same H as axis gives the non-monotonic warning, so the test can fail), and a PNG."""
    h, t, y, v = _slipping()
    assert np.any(np.diff(h) < 0)
    with pytest.warns(UserWarning, match="monoton"):
        space_time(tmp_path / "by_height", h, y, v, 0.03)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = space_time(tmp_path / "by_time", h, y, v, 0.03, times=t)
    assert [p.name for p in paths] == ["by_time.png"]
    assert matplotlib.image.imread(paths[0]).shape[2] in (3, 4)


def test_headline_intervals_are_drawn_within_physical_bounds():
    from intrudem.plots.ensemble import _clipped_error, headline_bounds
    inf = float("inf")
    assert headline_bounds("fast (v* > 0.75) zone area, quiet frames", "cm^2") == (0.0, inf)
    assert headline_bounds("slow (v* < 0.25) zone", "1") == (0.0, 1.0)
    assert headline_bounds("coordination number Z", "1") == (0.0, inf)
    assert headline_bounds("cone opening angle beta", "deg") == (0.0, 90.0)
    for signed in (("growth of the slow (v* < 0.25) zone area with H", "cm^2 per mm"),
                   ("dilatancy phi_start / phi_end - 1", "%"),
                   ("top layer: fluctuations vanish", "mm")):
        assert headline_bounds(*signed) == (-inf, inf)
    # an area of 5.0 with a t interval of +-6.8: the bar stops at zero area, not at -1.8
    err = _clipped_error(5.0, -1.8, 11.8, (0.0, inf))
    np.testing.assert_allclose(err, [[5.0], [6.8]], rtol=1e-12)
    # a share of 0.9 +- 0.2 stops at 1
    np.testing.assert_allclose(_clipped_error(0.9, 0.7, 1.1, (0.0, 1.0)), [[0.2], [0.1]],
                               rtol=1e-12)
