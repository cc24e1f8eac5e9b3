"""Write tests/data/run_v1.h5: a tiny run file of intrudem 0.1 (run file format 1, engine
state format 1), to test that the readers keep reading old files. Run with PYTHONPATH of
intrudem 0.1: python make_run_v1.py OUT_FOLDER. The file in tests/data is OUT/run.h5
copied dataset by dataset into contiguous storage (the same data and attributes, a
sixth of the size of the chunked, resizable original)."""
import sys
from pathlib import Path

from intrudem.config import schema as config
from intrudem.io.bed import Bed, save_bed
from intrudem.scenarios.fill import prepare
from intrudem.scenarios.pulloff import PullOff

CONFIG = {"seed": 4, "cell": {"width": 0.03, "height": 0.08}, "particles": {"count": 30},
          "contact": {"kn": 1e6}, "time": {"dt_fraction": 0.1},
          "preparation": {"method": "rain", "relax_time": 0.2, "top": 0.15},
          "pulloff": {"velocity": 0.02, "stop_height": 0.009},
          "recording": {"interval": 0.004, "frame_interval": 0.002},
          "checkpoint": {"interval": 60.0}}

if __name__ == "__main__":
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    cfg = config.from_dict(CONFIG)
    sim, report = prepare(cfg)
    save_bed(out / "bed.h5", sim, cfg, report)
    PullOff.start(cfg, Bed(out / "bed.h5"), out).run()
