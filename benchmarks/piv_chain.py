"""The whole PIV chain against coarse graining, over many windows of one or more runs
(docs/piv.md). Each burst of frames (the camera's 20 images/s for 2.5 s,
recording.burst_*) is a window: rendered by the synthetic camera, analysed by PIV with
the defaults, and compared (`intrudem compare PIV`) with the coarse graining of the same
pairs' displacements (like for like, compare's default) and, for contrast, of the frames'
instantaneous velocities; every metric also per loading / rupture / quiet phase of the
run's drag force, with each pair's quality against PIV's measured limits (the beads'
rearrangement between the images). Writes OUT/windows.json and prints Markdown tables of
the distribution over the windows, pooled and per run.

    .venv/bin/python benchmarks/piv_chain.py RUN [RUN ...] [--bursts 0:15:2] [--w W]
        [--out DIR] [--figure docs/figures/piv_vs_cg_pair.png] [--reuse]

RUN: run folders with bursts of frames, e.g. the beds of benchmarks/ensemble_fast.toml.
--figure copies the like-for-like speed maps of the first run's middle window.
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

from intrudem.analysis.bins import PHASES  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402

KINDS = ("pair", "instant")


def intrudem(*args):
    r = subprocess.run([sys.executable, "-m", "intrudem.cli", *map(str, args)],
                       capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"intrudem {' '.join(map(str, args))} failed:\n{r.stderr}")


def window(run: Path, burst: int, out: Path, w: float | None, reuse: bool) -> dict:
    """One burst: render, PIV, and compare with both coarse grainings (with reuse, the
    PIV field and the comparisons already in `out` are kept)."""
    if not (reuse and (out / "piv.nc").exists()):
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        intrudem("render", run, "--burst", burst, "--out", out / "images")
        intrudem("piv", out / "images", "--out", out / "piv.nc")
    for kind in KINDS:
        if not (reuse and (out / f"compare_{kind}" / "metrics.json").exists()):
            intrudem("compare", out / "piv.nc", "--velocity", kind,
                     *(["--w", w] if w else []), "--out", out / f"compare_{kind}")
    result, metrics = {}, {}
    for kind in KINDS:
        m = json.loads((out / f"compare_{kind}" / "metrics.json").read_text())
        metrics[kind] = m
        result[kind] = {
            "cg_velocity": m["cg_velocity"], "rms": m["rms_v_star_difference"],
            "r": m["correlation"], "time_mean_r": m["time_mean"]["correlation"],
            "time_mean_rms": m["time_mean"]["rms_v_star_difference"],
            "zone_iou": m["time_mean"]["zone_iou"],
            "by_phase": {p: {"pairs": v["pairs"],
                             **({"time_mean_r": v["time_mean"]["correlation"],
                                 "rms": v["rms_v_star_difference"]} if v["pairs"] else {})}
                         for p, v in m["by_phase"].items()}}
    m = metrics["pair"]
    quality = m["pair_quality"]  # the same pairs for both
    result["rearrangement [px]"] = {p: v["median rearrangement [px]"]
                                    for p, v in quality["by_phase"].items()}
    result["valid_fraction"] = {p: v.get("median valid_fraction [1]")
                                for p, v in quality["by_phase"].items()}
    result["time [s]"] = float(np.mean(m["times [s]"]))
    result["per_pair"] = {"rearrangement [px]": quality["per_pair"]["rearrangement [px]"],
                          "rms": m["rms_v_star_difference_per_time"],
                          "phase": m["phase [per time]"]}
    return result


def by_rearrangement(rows: list[dict]) -> list[str]:
    """Markdown: each pair's like-for-like RMS(v*) difference against the beads'
    rearrangement between its images, over all the windows' pairs."""
    from scipy.stats import spearmanr

    moved, rms, phase = (np.concatenate([np.array(w["per_pair"][k], dtype=float if k !=
                                                  "phase" else str) for w in rows])
                         for k in ("rearrangement [px]", "rms", "phase"))
    ok = np.isfinite(moved) & np.isfinite(rms)
    lines = [f"Over {ok.sum()} pairs: Spearman rank correlation of RMS(v*) with the "
             f"rearrangement {spearmanr(moved[ok], rms[ok])[0]:.2f}\n",
             "| rearrangement [px] | pairs | loading / rupture / quiet | median RMS(v*) |",
             "|---|---|---|---|"]
    for lo, hi in ((0, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, np.inf)):
        k = ok & (moved >= lo) & (moved < hi)
        lines.append(f"| {lo:g}-{hi:g} | {k.sum()} | "
                     + " / ".join(str(int((phase[k] == p).sum())) for p in PHASES)
                     + f" | {np.median(rms[k]) if k.any() else float('nan'):.3f} |")
    lines.append("\nShare of pairs beyond 0.2 px: " + ", ".join(
        f"{p} {(moved[ok & (phase == p)] > 0.2).mean():.2f}" for p in PHASES))
    return lines


def quartiles(values) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if not len(v):
        return "-"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{med:.2f} ({q1:.2f}-{q3:.2f}, n = {len(v)})"


def table(rows: list[dict]) -> list[str]:
    """Markdown rows, one per coarse graining: median (quartiles, windows)."""
    lines = ["| coarse graining | time-mean r, all pairs | loading pairs | rupture pairs | "
             "quiet pairs | RMS(v*), all pairs |", "|---|---|---|---|---|---|"]
    for kind in KINDS:
        phase = [quartiles(w[kind]["by_phase"][p].get("time_mean_r") for w in rows)
                 for p in PHASES]
        lines.append(f"| {kind} | {quartiles(w[kind]['time_mean_r'] for w in rows)} | "
                     + " | ".join(phase)
                     + f" | {quartiles(w[kind]['rms'] for w in rows)} |")
    lines.append("| beads' rearrangement [px] | | "
                 + " | ".join(quartiles(w["rearrangement [px]"][p] for w in rows)
                              for p in PHASES) + " | |")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders with bursts of frames")
    ap.add_argument("--bursts", default=None, help="a:b:c of the bursts (default all)")
    ap.add_argument("--w", type=float, default=None, help="kernel width [m] (default 1.5 d)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/_runs/piv_chain")
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument("--reuse", action="store_true", help="keep the PIV fields and "
                    "comparisons already in OUT (an interrupted run; delete the "
                    "compare_* folders to compare again)")
    args = ap.parse_args(argv)
    report, t0 = {}, time.perf_counter()
    for run in args.runs:
        with open_run(run) as r:
            count = int(r.frame_burst.max(initial=-1)) + 1
        if not count:
            sys.exit(f"{run}: no bursts of frames (recording.burst_*)")
        picked = list(range(count))
        if args.bursts:
            picked = picked[slice(*[int(p) if p else None for p in args.bursts.split(":")])]
        report[str(run)] = {b: window(run, b, args.out / run.name / f"burst-{b}", args.w,
                                      args.reuse) for b in picked}
        print(f"{run}: {len(picked)} windows, {time.perf_counter() - t0:.0f} s",
              file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "windows.json").write_text(json.dumps(
        {"w [m]": args.w, "seconds": round(time.perf_counter() - t0),
         "reused": args.reuse, "runs": report},
        indent=1))
    if args.figure:
        first = args.runs[0]
        bursts = list(report[str(first)])
        middle = bursts[len(bursts) // 2]
        shutil.copy(args.out / first.name / f"burst-{middle}" / "compare_pair" /
                    "speed_maps.png", args.figure)
    rows = [w for windows in report.values() for w in windows.values()]
    print("All windows: median (quartiles, windows) of each window's metric\n")
    print("\n".join(table(rows)))
    print("\nEach pair, like for like, against the beads' rearrangement\n")
    print("\n".join(by_rearrangement(rows)))
    if len(report) > 1:
        print("\n" + "\n".join(per_run(report)))


def per_run(report: dict) -> list[str]:
    """Markdown: per run, the medians over its windows."""
    def median(windows, get, digits=2):
        v = [x for x in (get(w) for w in windows) if x is not None]
        return f"{np.median(v):.{digits}f}" if v else "-"

    lines = ["| run | loading r, like for like (quartiles, windows) | rupture r, pair / "
             "instant | time-mean RMS(v*), pair / instant | RMS(v*) all pairs, pair / "
             "instant | rearrangement, loading / rupture [px] |", "|---|---|---|---|---|---|"]
    for run, windows in report.items():
        ws = list(windows.values())
        both = [" / ".join(median(ws, lambda w, k=k: get(w[k])) for k in KINDS)
                for get in (lambda m: m["by_phase"]["rupture"].get("time_mean_r"),
                            lambda m: m["time_mean_rms"], lambda m: m["rms"])]
        lines.append(f"| {Path(run).name} | "
                     + quartiles(w["pair"]["by_phase"]["loading"].get("time_mean_r")
                                 for w in ws) + " | " + " | ".join(both) + " | "
                     + " / ".join(median(ws, lambda w, p=p: w["rearrangement [px]"][p])
                                  for p in ("loading", "rupture")) + " |")
    return lines


if __name__ == "__main__":
    main()
