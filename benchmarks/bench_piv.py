"""Cost of PIV on the paper's camera: one 1392 x 1024 image pair, and a sequence on one
and on all cores.

The images are rendered by the synthetic camera (35 px per 3 mm bead) from a random
packing of 2-4 mm disks moved rigidly by (1.3, -0.6) px between images. The pair is
timed in this process with the default settings (windows 64 then 32 px, 50 % overlap,
Gaussian high-pass of 3 px, validation and replacement), best of --repeat, after a
warm-up pair; then with one refinement pass. The sequence (--images images) goes through
PIV.compute on 1 worker and on all cores; the ratio is the parallel speed-up.

    .venv/bin/python benchmarks/bench_piv.py [--repeat 5] [--images 9]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from _common import best  # noqa: E402

from intrudem.piv import PIV, Camera  # noqa: E402
from intrudem.piv.camera import random_packing  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--images", type=int, default=9)
    args = ap.parse_args(argv)
    scale = 35 / 3e-3
    cam = Camera(scale, (1392, 1024))
    pos, d = random_packing(1392 / scale, 1024 / scale, seed=1)
    step = np.array([1.3, -0.6]) / scale
    images = [cam.image(pos + k * step, d, (0.0, 0.0), index=k) for k in range(args.images)]
    a, b = (im.astype(float) for im in images[:2])
    out = {"image": "1392 x 1024 px", "beads": len(d), "cores": os.cpu_count()}
    for name, piv in (("pair_default [s]", PIV(scale=scale, dt=0.05)),
                      ("pair_refinements_1 [s]", PIV(scale=scale, dt=0.05, refinements=1))):
        col, row, u, v, flag = piv.displacement(a, b)  # warm-up (imports, FFT plans)
        out[name] = round(best(lambda: piv.displacement(a, b), args.repeat), 3)
        inner = (slice(4, -4), slice(4, -4))
        err = np.hypot(u[inner] - 1.3, v[inner] - 0.6)  # v is positive downwards here
        out[name.replace("[s]", "rms_error [px]")] = round(float(np.sqrt(np.mean(err ** 2))), 3)
    piv = PIV(scale=scale, dt=0.05)
    seq = {}
    for workers in (1, os.cpu_count() or 1):
        t0 = time.perf_counter()
        piv.compute(images, workers=workers)
        seq[workers] = time.perf_counter() - t0
    pairs = args.images - 1
    out["sequence_pairs"] = pairs
    out["sequence_1_worker [s/pair]"] = round(seq[1] / pairs, 3)
    out[f"sequence_{os.cpu_count()}_workers [s/pair]"] = round(seq[os.cpu_count() or 1] / pairs, 3)
    out["parallel_speedup"] = round(seq[1] / seq[os.cpu_count() or 1], 2)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
