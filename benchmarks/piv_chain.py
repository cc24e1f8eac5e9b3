"""The whole PIV chain on a simulation whose velocities are known: a `fast` pull-off
recorded at the camera's rate, rendered by the synthetic camera, analysed by PIV, and
compared with its own coarse-grained fields (docs/piv.md shows the result).

1. unless --run is given: a pull-off on the `fast` bed (runs/fast/bed.h5, or prepared)
   for 20 s with a frame every 0.05 s, no contact tables (benchmarks/_runs/piv_fast);
2. intrudem render of frames 360-399 (18-20 s after the start, H about 23-25 mm);
3. intrudem piv with the defaults and camera.json; intrudem cg of the same frames in
   the intruder frame, with the default kernel (w = 1.5 d) and with w = 0.5 d (about a
   32 px PIV window); intrudem compare for each; the figures go to
   docs/figures/piv_vs_cg_w15d.png and piv_vs_cg_w05d.png.

    .venv/bin/python benchmarks/piv_chain.py [--run RUN_DIR] [--frames 360:400]
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem import config  # noqa: E402


def intrudem(*args):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "intrudem.cli", *map(str, args)],
                       capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"intrudem {' '.join(map(str, args))} failed:\n{r.stderr}")
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=Path, help="an existing run with frames 0.05 s apart")
    ap.add_argument("--frames", default="360:400")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/_runs/piv_chain")
    args = ap.parse_args(argv)
    timing = {}
    run = args.run
    if run is None:
        run = ROOT / "benchmarks/_runs/piv_fast"
        cfg = config.preset("fast").model_dump(mode="json", exclude_none=True)
        cfg["recording"].update(frame_every="time", frame_interval=0.05, contacts=False)
        cfg["pulloff"]["duration"] = 20.0
        toml = ROOT / "benchmarks/_runs/piv_fast.toml"
        toml.parent.mkdir(parents=True, exist_ok=True)
        toml.write_text(tomli_w.dumps(cfg))
        bed = ROOT / "runs/fast/bed.h5"
        if not bed.exists():
            bed = ROOT / "benchmarks/_runs/bed_fast.h5"
            if not bed.exists():
                timing["prepare [s]"] = intrudem("prepare", toml, "--out", bed)
        if run.exists():
            shutil.rmtree(run)
        timing["run [s]"] = intrudem("run", toml, "--bed", bed, "--out", run)
    out = args.out
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    images = out / "images"
    timing["render [s]"] = intrudem("render", run, "--out", images, "--frames", args.frames)
    timing["piv [s]"] = intrudem("piv", images, "--out", out / "piv.nc")
    keep = ("rms_v_star_difference", "mean_v_star_difference", "correlation", "zone_iou",
            "zone_fraction_piv", "zone_fraction_cg", "mean_v_star_piv", "mean_v_star_cg",
            "points", "time_mean", "grid")
    report = {"timing": timing}
    # the default kernel (w = 1.5 d) and one as wide as a 32 px PIV window (w = 0.5 d)
    for name, w in (("w=1.5d", None), ("w=0.5d", 1.5e-3)):
        tag = name.replace("=", "").replace(".", "")
        extra = [] if w is None else ["--w", w]
        timing[f"cg {name} [s]"] = intrudem(
            "cg", run, "--frames", args.frames, "--frame", "intruder", "--no-stresses",
            *extra, "--out", out / f"cg_{tag}.nc")
        timing[f"compare {name} [s]"] = intrudem(
            "compare", out / "piv.nc", out / f"cg_{tag}.nc", "--out", out / f"compare_{tag}")
        metrics = json.loads((out / f"compare_{tag}/metrics.json").read_text())
        figure = ROOT / f"docs/figures/piv_vs_cg_{tag}.png"
        shutil.copy(out / f"compare_{tag}/speed_maps.png", figure)
        report[name] = {**{k: metrics[k] for k in keep}, "figure": str(figure)}
    report["timing"] = {k: round(v, 1) for k, v in timing.items()}
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
