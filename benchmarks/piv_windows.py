"""PIV against coarse graining over many windows of one or more runs (issue 17): each
burst of frames (the camera's 20 images/s for 2.5 s, recording.burst_*) is a window,
rendered by the synthetic camera, analysed by PIV with the defaults, and compared with
the coarse graining of the same pairs' displacements (like for like) and, for contrast,
of the frames' instantaneous velocities; every metric also per loading / rupture /
quiet phase of the run's drag force. Writes OUT/windows.json and prints a Markdown table
of the distribution over the windows.

    .venv/bin/python benchmarks/piv_windows.py RUN [RUN ...] [--bursts 0:15:2] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.io.runfile import open_run  # noqa: E402


def intrudem(*args):
    r = subprocess.run([sys.executable, "-m", "intrudem.cli", *map(str, args)],
                       capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"intrudem {' '.join(map(str, args))} failed:\n{r.stderr}")


def window(run: Path, burst: int, out: Path) -> dict:
    """One burst: render, PIV, both coarse grainings, both comparisons."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    intrudem("render", run, "--burst", burst, "--out", out / "images")
    intrudem("piv", out / "images", "--out", out / "piv.nc")
    result = {}
    for kind, extra in (("pair", ["--velocity", "pair"]), ("instant", ["--no-stresses"])):
        intrudem("cg", run, "--burst", burst, "--frame", "intruder", *extra,
                 "--out", out / f"cg_{kind}.nc")
        intrudem("compare", out / "piv.nc", out / f"cg_{kind}.nc", "--run", run,
                 "--out", out / f"compare_{kind}")
        m = json.loads((out / f"compare_{kind}" / "metrics.json").read_text())
        result[kind] = {
            "rms": m["rms_v_star_difference"], "r": m["correlation"],
            "time_mean_r": m["time_mean"]["correlation"],
            "time_mean_rms": m["time_mean"]["rms_v_star_difference"],
            "by_phase": {p: {"pairs": v["pairs"],
                             **({"time_mean_r": v["time_mean"]["correlation"],
                                 "rms": v["rms_v_star_difference"]} if v["pairs"] else {})}
                         for p, v in m["by_phase"].items()}}
    return result


def quartiles(values) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if not len(v):
        return "-"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{med:.2f} ({q1:.2f}-{q3:.2f}, n = {len(v)})"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders with bursts of frames")
    ap.add_argument("--bursts", default=None, help="a:b:c of the bursts (default all)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/_runs/piv_windows")
    args = ap.parse_args(argv)
    report, t0 = {}, time.perf_counter()
    for run in args.runs:
        with open_run(run) as r:
            count = int(r.frame_burst.max(initial=-1)) + 1
        picked = list(range(count))
        if args.bursts:
            picked = picked[slice(*[int(p) if p else None for p in args.bursts.split(":")])]
        report[str(run)] = {b: window(run, b, args.out / run.name / f"burst-{b}")
                            for b in picked}
        print(f"{run}: {len(picked)} windows, {time.perf_counter() - t0:.0f} s",
              file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "windows.json").write_text(json.dumps(report, indent=1))
    rows = [w for windows in report.values() for w in windows.values()]
    print("| coarse graining | time-mean r, all pairs | loading pairs | rupture pairs | "
          "quiet pairs | RMS(v*), all pairs |")
    print("|---|---|---|---|---|---|")
    for kind in ("pair", "instant"):
        phase = {p: quartiles(w[kind]["by_phase"][p].get("time_mean_r") for w in rows)
                 for p in ("loading", "rupture", "quiet")}
        print(f"| {kind} | {quartiles(w[kind]['time_mean_r'] for w in rows)} | "
              f"{phase['loading']} | {phase['rupture']} | {phase['quiet']} | "
              f"{quartiles(w[kind]['rms'] for w in rows)} |")
    print("\nmedian (quartiles, windows) of each window's metric", file=sys.stderr)


if __name__ == "__main__":
    main()
