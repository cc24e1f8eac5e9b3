"""Cost of coarse graining one frame of the 1600-disk bed on the default grid.

Times CoarseGraining.compute on a frame of a `fast` run (default: runs/fast, frame 20,
about 2700 contacts), on the cell at dx = d/8 (267 x 421 nodes), w = 1.5 d, one thread:
the particle fields alone (density, solid fraction, momentum, velocity) and with the
stresses; then a run of frames on all cores through fields_from_run. Best of --repeat.

    .venv/bin/python benchmarks/bench_cg.py [--run runs/fast] [--frame 20]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from _common import best  # noqa: E402

from intrudem.fields.cg import CoarseGraining, fields_from_run  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=Path, default=ROOT / "runs/fast")
    ap.add_argument("--frame", type=int, default=20)
    ap.add_argument("--frames", type=int, default=8, help="frames for the parallel run")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    r = open_run(args.run)
    f = r.frame(args.frame)
    cfg = r.config
    cg = CoarseGraining(cfg.particles.d_mean, (0.0, cfg.cell.width, 0.0, 0.1575))
    rho = cfg.particles.density
    cg.compute(f.position, f.velocity, r.diameter, rho, contacts=f.contacts)  # compile
    t_fields = best(lambda: cg.compute(f.position, f.velocity, r.diameter, rho), args.repeat)
    t_all = best(lambda: cg.compute(f.position, f.velocity, r.diameter, rho,
                                    contacts=f.contacts), args.repeat)
    frames = list(range(args.frame, args.frame + args.frames))
    t1 = best(lambda: fields_from_run(r, cg, frames, workers=1), 1)
    tn = best(lambda: fields_from_run(r, cg, frames, workers=os.cpu_count()), 1)
    print(json.dumps({"grid": [len(cg.x), len(cg.y)], "disks": len(r.diameter),
                      "contacts": len(f.contacts), "fields_s": t_fields,
                      "with_stresses_s": t_all, f"{len(frames)}_frames_1_thread_s": t1,
                      f"{len(frames)}_frames_{os.cpu_count()}_threads_s": tn,
                      "parallel_speedup": t1 / tn}, indent=2))


if __name__ == "__main__":
    main()
