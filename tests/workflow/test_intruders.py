"""Intruders beyond the paper's from TOML, end to end (docs/bodies.md): a blade turning in a
small bed and a plate pulled through a spring, each run, killed and resumed, and
reported with its torque curve or its slips."""
import json
import math
import os

import numpy as np
import pytest
import tomli_w

from intrudem.io.runfile import open_run

from support import SMALL, intrudem


def small(**changes):
    cfg = json.loads(json.dumps(SMALL))
    cfg["particles"]["count"] = 150
    cfg["recording"] = {"interval": 0.004, "frame_every": "time", "frame_interval": 0.05}
    for section, values in changes.items():
        cfg.setdefault(section, {}).update(values)
    return cfg


BLADE = small(intruder={"shape": "cross", "length": 0.012, "start_height": 0.012},
              pulloff={"motion": "rotate", "omega": 8.0, "duration": 0.5,
                       "velocity": 0.02, "stop_height": None})
SPRING = small(pulloff={"drive": "spring", "spring_stiffness": 3000.0, "velocity": 0.02,
                        "stop_height": 0.012})
# the paper's plate pulled up past a tee turning beside it and a fixed disk
BODIES = small()
BODIES["bodies"] = [
    {"name": "paddle", "shape": "tee", "length": 0.008, "height": 0.006, "x": 0.03,
     "y": 0.008, "motion": "rotate", "omega": 6.0},
    {"name": "post", "shape": "disk", "length": 0.004, "x": 0.008, "y": 0.006}]
# a tee pulled up: a body of two lines through the pull-off's whole report
TEE = small(intruder={"shape": "tee", "length": 0.01, "height": 0.006})
for cfg in (BLADE, SPRING, BODIES, TEE):
    cfg["pulloff"] = {k: v for k, v in cfg["pulloff"].items() if v is not None}


@pytest.mark.parametrize("name, cfg", [("blade", BLADE), ("spring", SPRING),
                                       ("bodies", BODIES), ("tee", TEE)])
def test_a_turning_or_sprung_intruder_runs_resumes_and_reports(tmp_path, name, cfg):
    path = tmp_path / f"{name}.toml"
    path.write_text(tomli_w.dumps(cfg))
    # the whole run checkpointed only at its end (a checkpoint after every sample, which
    # the cut run needs, triples a small run's time and changes none of its numbers)
    unkilled = tmp_path / f"{name}-unkilled.toml"
    unkilled.write_text(tomli_w.dumps({**cfg, "checkpoint": {"interval": 600.0}}))
    whole = intrudem("run", unkilled, "--out", tmp_path / "whole")
    assert whole.returncode == 0, whole.stderr
    # killed at the 20th sample's checkpoint, then resumed: the same series bit for bit
    cut = intrudem("run", path, "--out", tmp_path / "cut", "--bed",
                   tmp_path / "whole" / "bed.h5", env=dict(os.environ, INTRUDEM_FAULT="step:20"))
    assert cut.returncode != 0
    again = intrudem("resume", tmp_path / "cut")
    assert again.returncode == 0, again.stderr
    with open_run(tmp_path / "whole") as a, open_run(tmp_path / "cut") as b:
        for key in ("intruder_height", "intruder_angle", "torque", "drag_force",
                    "spring_force"):
            assert np.array_equal(a.timeseries[key].values, b.timeseries[key].values,
                                  equal_nan=True), key
        ts = a.timeseries
        bodies = {k: v.copy() for k, v in a.bodies.items()}
        for k in bodies:
            for col in bodies[k]:
                assert np.array_equal(bodies[k][col].values, b.bodies[k][col].values), col
    rep = intrudem("report", tmp_path / "whole", "--animation-frames", "0")
    assert rep.returncode == 0, rep.stderr
    out = tmp_path / "whole" / "report"
    summary = json.loads((out / "summary.json").read_text())
    page = (out / "report.html").read_text()
    if name == "blade":
        # the cross turned 8 rad/s x 0.5 s = 4 rad, and its angle is recorded as such
        assert ts.intruder_angle.values[-1] == pytest.approx(8.0 * 0.5, rel=0.02)
        assert summary["blade"]["turns"] == pytest.approx(4.0 / (2 * np.pi), rel=0.02)
        assert summary["blade"]["period"] == 90.0  # a cross repeats every quarter turn
        assert summary["blade"]["mean_torque"] < 0  # the disks resist the turn
        assert (out / "torque_angle.png").stat().st_size > 1000
        assert (out / "body_flow.png").stat().st_size > 1000  # cg in its own frame
        assert "mean torque on the blade" in page
    elif name == "tee":
        assert "drag" in summary and (out / "force_network.png").stat().st_size > 1000
        # the tee's contacts count as the intruder's, both lines
        assert ts.intruder_contacts.values.max() > 0
    elif name == "bodies":
        paddle, post = bodies["paddle"], bodies["post"]
        assert len(paddle.time) == len(ts.time) and paddle.torque.attrs["units"] == "N"
        # the tee turned in place at 6 rad/s from the pull-off's start; the post stayed
        assert paddle.angle.values[-1] == pytest.approx(6.0 * (ts.time.values[-1]
                                                               - ts.time.values[0] + 0.004),
                                                        rel=0.02)
        assert np.allclose(paddle.x.values, 0.03) and np.allclose(post.y.values, 0.006)
        assert np.abs(paddle.torque.values).max() > 0  # the disks pushed on it
        assert np.all(post.angle.values == 0.0)
        # the report: each body's force and torque
        assert summary["bodies"]["paddle"]["mean_torque"] == pytest.approx(
            float(paddle.torque.mean()))
        assert summary["units"]["bodies.paddle.mean_torque"] == "N"
        assert (out / "bodies.png").stat().st_size > 1000
    else:
        assert np.all(np.isfinite(ts.spring_force.values))
        group = summary["stick_slip"]
        assert group["stiffness"] == 3000.0 and group["regime"] in ("stick-slip",
                                                                    "steady sliding")
        assert 0.0 <= group["stick_fraction"] <= 1.0
        assert (out / "stick_slip.png").stat().st_size > 1000
        assert "slips" in page and "drag" in summary  # the pull-off's analyses too


def test_an_angle_program_turns_the_blade_through_its_points(tmp_path):
    """A plate turned by 90 deg in 0.2 s, then held: the plate's axis in every frame
    (the engine's line, not the program read back) has turned as the program says, to
    1e-9 rad away from the kink and 0.02 rad in the motion chunk (9 ms) across it, where
    the line turns at the chunk's mean rate; omega is 90 deg / 0.2 s before it."""
    cfg = json.loads(json.dumps(BLADE))
    cfg["intruder"] = {"start_height": 0.012}
    cfg["pulloff"] = {"motion": "rotate", "angle_program": [[0.0, 0.0], [0.2, 90.0]],
                      "duration": 0.3}
    path = tmp_path / "program.toml"
    path.write_text(tomli_w.dumps(cfg))
    run = intrudem("run", path, "--out", tmp_path / "run")
    assert run.returncode == 0, run.stderr
    with open_run(tmp_path / "run") as r:
        t0 = r.driver["t0"]
        t = r.frame_time - t0
        turned = np.array([r.intruder_pose(r.frame(k))[4] for k in range(r.n_frames)])
        expect = np.radians(np.interp(t, [0.0, 0.2], [0.0, 90.0]))
        far = np.abs(t - 0.2) > 0.01
        assert np.abs(turned - expect)[far].max() < 1e-9
        assert np.abs(turned - expect).max() < 0.02
        assert turned[-1] == pytest.approx(math.pi / 2, abs=1e-9)
        ts = r.timeseries
        early = ts.time.values - t0 < 0.19
        assert ts.intruder_omega.values[early] == pytest.approx(math.pi / 2 / 0.2)
    rep = intrudem("report", tmp_path / "run", "--animation-frames", "0")
    assert rep.returncode == 0, rep.stderr
