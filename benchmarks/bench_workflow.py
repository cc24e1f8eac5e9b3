"""Wall time of the workflow: preparation, pull-off, and the cost of recording.

Runs PRESET (quick by default) in a fresh folder with `workflow.new_run`, or reads
finished run folders given with --run, and reports from the bed and run files: preparation wall time,
pull-off wall time split into stepping, recording (time series, frames with contact
tables) and writing (atomic flushes with checkpoints), the recording overhead
(recording + writing) / stepping, and the projected wall time of the `paper` preset
(same bed size and stepping rate, 1e-7 s steps instead of this run's dt).

    .venv/bin/python benchmarks/bench_workflow.py                 # runs quick (~3 min)
    .venv/bin/python benchmarks/bench_workflow.py --config fast --bed runs/fast/bed.h5 \
        --stop-height 0.02       # the first 2 cm of a fast pull-off, default recording
    .venv/bin/python benchmarks/bench_workflow.py --run runs/fast # figures of a fast run
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.config import schema as config
from intrudem.io.bed import Bed  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402
from intrudem.progress import Reporter  # noqa: E402
from intrudem.workflow import new_run, run_summary  # noqa: E402


def figures(run_dir: Path, total_wall: float | None = None) -> dict:
    s = run_summary(run_dir)
    r = open_run(run_dir)
    bed = Bed(Path(run_dir) / "bed.h5")
    ts = r.timeseries
    wall = {k: float("nan") if v is None else float(v)
            for k, v in s["wall_time [s]"].items()}
    steps = int(ts["step"][-1] - ts["step"][0]) + int(r.driver["steps_per_record"])
    n, dt = s["particles"], float(s["dt [s]"])
    paper_dt = config.preset("paper").time_step
    out = {
        "run": str(run_dir), "particles": n, "dt [s]": dt,
        "preparation_wall [s]": bed.wall_time, "preparation_simulated [s]": bed.simulated_time,
        "clogs": bed.clogs,
        "pulloff_simulated [s]": float(s["time [s]"] - r.driver["t0"]),
        "pulloff_steps": steps, **{f"{k}_wall [s]": v for k, v in wall.items()},
        "samples": s["samples"], "frames": s["frames"],
        "file_size [MB]": r.path.stat().st_size / 1e6,
        "recording_overhead": (wall["recording"] + wall["writing"]) / wall["stepping"],
        "particle_steps_per_s": steps * n / wall["stepping"],
        "paper_projected_pulloff [h]": wall["stepping"] * dt / paper_dt / 3600,
        "paper_projected_preparation [h]": bed.wall_time * dt / paper_dt / 3600,
    }
    if total_wall is not None:
        out["total_wall [s]"] = total_wall
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="quick", help="preset name or TOML file")
    ap.add_argument("--bed", type=Path, default=None, help="start from this bed")
    ap.add_argument("--stop-height", type=float, default=None,
                    help="end the pull-off at this intruder height [m]")
    ap.add_argument("--run", type=Path, nargs="*", default=None,
                    help="finished run folders to report instead of running")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    results = []
    if args.run:
        results = [figures(p) for p in args.run]
    else:
        with tempfile.TemporaryDirectory() as tmp:
            cfg = config.load(args.config)
            if args.stop_height is not None:
                cfg.pulloff.stop_height = args.stop_height
            out = Path(tmp) / "run"
            t0 = time.perf_counter()
            if new_run(cfg, out, args.bed, progress=Reporter) != "complete":
                sys.exit("the run was interrupted")
            results = [figures(out, time.perf_counter() - t0)]
    for r in results:
        print(json.dumps(r, indent=2))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
