"""Experiments end to end: a synthetic experiment made from a small run, checked,
reported on like a run, and the one-line errors of the experiment commands."""
import json

import numpy as np
import pytest

from intrudem import open_experiment, open_run
from intrudem.analysis import DragEvents
from intrudem.experiment.synthetic import Imperfections, make_synthetic

from support import FILMED, intrudem, run_folder

@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    return run_folder(tmp_path_factory.mktemp("exprun"), FILMED)


def test_perfect_synthetic_experiment_recovers_the_runs_drag(small_run, tmp_path):
    """Without noise, drift or quantisation (the tare load kept), the experiment's drag
    series, sampled at 1 kHz and averaged over 2 ms blocks (the run's recording
    interval), gives the run's mean drag force over the same H range to 1 %: force /
    depth, the tare and H from the velocity are right. The difference left is the
    sampling of the run's interval means by the log."""
    imp = Imperfections(noise=0.0, drift=0.0, resolution=0.0, image_noise=0.0, blur=0.0,
                        gradient=0.0, reflections=0.0, dropped=0)
    with open_run(small_run / "run") as run:
        out = make_synthetic(run, tmp_path / "exp", imp, burst=None, size=(160, 160),
                             px_per_d=8)
        ts = run.timeseries
        h_run, f_run = ts.intruder_height.values, ts.drag_force.values
    exp = open_experiment(out)
    h, f = exp.drag_series(0.002)
    inside = (h_run >= h[0]) & (h_run <= h[-1])
    assert np.mean(exp.tare) == pytest.approx(imp.offset, abs=1e-9)
    assert f.mean() == pytest.approx(f_run[inside].mean(), rel=0.01)
    assert h[0] == pytest.approx(exp.config.intruder.start_height, abs=0.02 * 1e-3)
    d = DragEvents().compute(h, f, d_mean=3e-3, velocity=0.02)
    assert d.summary["mean_force"] == pytest.approx(f.mean(), rel=1e-12)


def test_synthesize_check_and_report(small_run, tmp_path):
    exp = tmp_path / "exp"
    r = intrudem("experiment", "synthesize", small_run / "run", exp, "--burst", "-1",
                 "--width", "448", "--height", "448")
    assert r.returncode == 0, r.stderr
    text = (exp / "experiment.toml").read_text()
    assert "dropped = [" in text and (exp / "force.csv").read_text().startswith(
        "time [s],force [N],position [m]")
    cfg = open_experiment(exp).config
    with open_run(small_run / "run") as run:
        frames = run.n_frames
    assert len(list((exp / "images").iterdir())) == frames - len(cfg.camera.dropped)
    r = intrudem("experiment", "check", exp)
    assert r.returncode == 0 and "valid" in r.stdout, r.stderr
    r = intrudem("report", exp, "--windows", "32,16")
    assert r.returncode == 0, r.stderr
    summary = json.loads((exp / "report" / "summary.json").read_text())
    assert summary["units"]["drag.mean_force"] == "N/m"
    assert summary["drag"]["mean_force"] > 0 and "mu*" in " ".join(
        summary["not_measured"])
    assert {"drag_force.png", "zones.png", "zone_areas.png"} <= set(summary["figures"])
    html = (exp / "report" / "report.html").read_text()
    assert "Not measured" in html and "mean drag force" in html
    r = intrudem("experiment", "synthesize", small_run / "run", exp)
    assert r.returncode == 2 and "exists" in r.stderr
    # beside the run it was made from: the same numbers by the same code, the run's maps
    # matched by H; the mean drag agrees to 5 % (the sensor's noise and drift left)
    r = intrudem("compare-experiment", exp, small_run / "run", "--windows", "32,16")
    assert r.returncode == 0, r.stderr
    vs = json.loads((exp / "versus" / "versus.json").read_text())
    rows = {row["quantity"]: row for row in vs["numbers"]}
    mean = rows["mean drag force <F>"]
    assert mean["experiment"] == pytest.approx(mean["reference"], rel=0.05)
    assert len(vs["maps"]) >= 1 and vs["maps"][0]["points"] > 0
    assert {"drag_force.png", "v_star_maps.png", "height_curves.png"} <= set(vs["figures"])
    # the zones' shares per 10 mm of H: the PIV of the run's own images against the
    # coarse graining of the same pairs, within 0.1 of the area (docs/experiments.md)
    for zone in ("slow", "intermediate", "fast"):
        c = vs["curves"][f"{zone}_fraction"]
        e, ref = np.array(c["experiment"], float), np.array(c["reference"], float)
        both = np.isfinite(e) & np.isfinite(ref)
        assert both.any() and np.max(np.abs(e[both] - ref[both])) < 0.1, (zone, e, ref)


def test_new_writes_a_template_once(tmp_path):
    r = intrudem("experiment", "new", tmp_path / "e")
    assert r.returncode == 0 and (tmp_path / "e" / "experiment.toml").is_file()
    r = intrudem("experiment", "new", tmp_path / "e")
    assert r.returncode == 2 and "exists; nothing written" in r.stderr


def test_bad_experiment_is_one_line_and_leaves_no_report(tmp_path):
    """A force log with a non-numeric cell: `check` and `report` exit 2 with one line
    naming the file and the line, and no report folder is made."""
    intrudem("experiment", "new", tmp_path)
    (tmp_path / "force.csv").write_text("time [s],force [N]\n0,1\n0.001,x\n")
    for args in (("experiment", "check", tmp_path), ("report", tmp_path)):
        r = intrudem(*args)
        assert r.returncode == 2
        assert r.stderr.strip().count("\n") == 0
        assert f"{tmp_path / 'force.csv'}: line 3: force 'x'" in r.stderr
    assert not (tmp_path / "report").exists()
