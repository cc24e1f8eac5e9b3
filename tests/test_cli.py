"""The quick-start command end to end, on a tiny bed, and its bad-input handling."""
import subprocess
import sys

import numpy as np


def intrudem(*args):
    return subprocess.run([sys.executable, "-m", "intrudem.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_demo_writes_drag_force_csv_and_plot(tmp_path):
    out = tmp_path / "demo"
    r = intrudem("demo", "--out", str(out), "--particles", "120", "--pull", "0.001")
    assert r.returncode == 0, r.stderr
    data = np.loadtxt(out / "drag_force.csv", delimiter=",")
    assert data.shape == (25, 2)
    # the intruder rose by the pull distance at 1.2 mm/s from H0 = 1.5 mm
    np.testing.assert_allclose(data[-1, 0], 0.0015 + 0.001, rtol=1e-6)
    assert np.all(np.diff(data[:, 0]) > 0)
    # the bed lies on the intruder: it resists the pull
    assert data[:, 1].mean() > 0
    assert (out / "drag_force.png").stat().st_size > 1000
    assert "mean drag" in r.stdout


def test_demo_bad_input_is_one_line_exit_2(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    r = intrudem("demo", "--out", str(blocker))
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "not a folder" in r.stderr
    assert "Traceback" not in r.stderr
    assert blocker.read_text() == "keep me"
    r = intrudem("demo", "--out", str(tmp_path / "x"), "--speed", "-1")
    assert r.returncode == 2 and "must be > 0" in r.stderr
