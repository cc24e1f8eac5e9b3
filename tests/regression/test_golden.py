"""The golden run: a tiny seeded preparation and pull-off whose drag series and final
state are pinned to stored reference values (tests/data/golden_run.npz).

Any change of the physics (contact law, integrator, filling, recording) shows up here as
a failure; when the change is meant, update the reference deliberately and say why in the
commit:

    INTRUDEM_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/regression/test_golden.py

Tolerance: relative 1e-9 on every float (the run is a few thousand steps, so rounding
differences of another CPU stay far below it, while a change of the physics moves the
drag force by percents); integers exactly. Bit identity across threads and resume is
tested in tests/workflow and tests/unit.
"""
import os
from pathlib import Path

import numpy as np
import pytest

from intrudem.config import schema as config
from intrudem import open_run
from intrudem.io.bed import Bed, save_bed
from intrudem.scenarios.fill import prepare
from intrudem.scenarios.pulloff import PullOff

GOLDEN = Path(__file__).parents[1] / "data" / "golden_run.npz"
CONFIG = {
    "seed": 11,
    "cell": {"width": 0.03, "height": 0.08},
    "particles": {"count": 40},
    "contact": {"kn": 1e6},
    "time": {"dt_fraction": 0.1},
    "preparation": {"method": "rain", "relax_time": 0.25, "top": 0.15},
    "pulloff": {"velocity": 0.02, "stop_height": 0.012},
    "recording": {"interval": 0.004, "frame_interval": 0.002},
    "checkpoint": {"interval": 60.0},
}


def golden_run(folder: Path) -> dict[str, np.ndarray]:
    cfg = config.from_dict(CONFIG)
    sim, report = prepare(cfg)
    save_bed(folder / "bed.h5", sim, cfg, report)
    PullOff.start(cfg, Bed(folder / "bed.h5"), folder).run()
    with open_run(folder) as r:
        ts = r.timeseries
        last = r.frame(-1)
        out = {name: ts[name].values for name in ("drag_force", "intruder_height",
                                                   "kinetic_energy", "step")}
        out.update(time=ts.time.values, bed_height=np.array(report.bed_height),
                   position=last.position, velocity=last.velocity, spin=last.spin,
                   contacts=np.array(len(last.contacts)))
    return out


def test_golden_run(tmp_path):
    got = golden_run(tmp_path)
    if os.environ.get("INTRUDEM_UPDATE_GOLDEN"):
        np.savez_compressed(GOLDEN, **got)
        pytest.skip(f"reference written to {GOLDEN}")
    ref = np.load(GOLDEN)
    assert sorted(ref.files) == sorted(got)
    for name, value in got.items():
        assert value.shape == ref[name].shape, name
        if np.issubdtype(value.dtype, np.integer):
            np.testing.assert_array_equal(value, ref[name], err_msg=name)
        else:
            np.testing.assert_allclose(value, ref[name], rtol=1e-9, atol=1e-15,
                                       err_msg=name)
    # the run is a real one: the bed resists the pull, and the series is not trivial
    assert ref["drag_force"][:3].mean() > 0 and len(ref["time"]) > 20
