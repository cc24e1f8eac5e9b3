"""Does the `fast` preset reproduce the `paper` physics? A convergence study in k_n.

One bed (the `fast` preparation) is stiffened to each k_n in turn, keeping its contact
histories (factor 2 per stage, each stage relaxed), and the intruder is pulled up by
`--distance` at V = 1.2 mm/s. k_n = 1.92e8 N/m runs with the paper's dt = 1e-7 s, the
others with dt = dt_c/10. For each run: mean drag force, fluctuation amplitude (standard
deviation of F - its 1 mm running mean), number of loading/rupture events
(`intrudem.analysis.DragEvents` with its defaults: the definition of `intrudem report`),
the initial peak, and the wall time; differences are
relative to the paper's k_n. Results go to docs/validation.md (and --json).

    .venv/bin/python benchmarks/convergence.py --distance 0.005   # 45 min here (paper: 38)
    .venv/bin/python benchmarks/convergence.py --distance 0.002 --kn 3e6 1.2e7  # a smoke run
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import fast_bed  # noqa: E402

from intrudem import config  # noqa: E402
from intrudem.analysis.drag import DragEvents  # noqa: E402
from intrudem.engine import Simulation  # noqa: E402
from intrudem.io.bed import Bed, save_bed  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402
from intrudem.scenarios.deposit import stiffen  # noqa: E402
from intrudem.scenarios.fill import FillReport  # noqa: E402
from intrudem.scenarios.pulloff import PullOff  # noqa: E402

PAPER_KN = 1.92e8


def variant(base: config.Config, kn: float, distance: float) -> config.Config:
    """The fast preset with another k_n (paper dt at the paper's k_n), a pull of
    `distance` [m], drag sampled every 10 ms, frames only at the ends."""
    d = base.model_dump(mode="json", exclude_none=True)
    d["contact"]["kn"] = kn
    d["time"] = ({"dt": 1e-7} if kn == PAPER_KN else {"dt_fraction": 0.1}) | {
        "threads": base.time.threads}
    d["pulloff"]["stop_height"] = base.intruder_start_height + distance
    d["recording"] = {"interval": 0.01, "frame_every": "height", "frame_interval": 1.0,
                      "contacts": False}
    d["checkpoint"] = {"interval": 600.0}
    return config.from_dict(d, "convergence variant")


def figures(run_dir: Path, smoothing: float = 1e-3) -> dict:
    run = open_run(run_dir)
    ts = run.timeseries
    h, f = np.asarray(ts["intruder_height"]), np.asarray(ts["drag_force"])
    dh = float(np.median(np.diff(h)))
    w = min(max(int(round(smoothing / dh)), 1), len(f))
    trend = np.convolve(f, np.ones(w) / w, mode="same")
    inner = slice(w // 2, len(f) - w // 2) if len(f) > w else slice(None)
    mean = float(f.mean())
    # the events as the report counts them: one definition (analysis/drag.py)
    events = DragEvents().compute(h, f, d_mean=run.config.particles.d_mean).summary["events"]
    k = int(np.argmax(f))
    return {"mean_drag": mean, "fluctuation": float(np.std((f - trend)[inner])),
            "events": int(events), "peak_drag": float(f[k]),
            "peak_height_mm": float(h[k] * 1e3), "samples": int(len(f)),
            "_curve": (h[inner], trend[inner])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--distance", type=float, default=0.01, help="pull distance [m]")
    ap.add_argument("--kn", type=float, nargs="+", default=[3e6, 1.2e7, 4.8e7, PAPER_KN])
    ap.add_argument("--bed", type=Path, default=ROOT / "benchmarks/_runs/bed_fast.h5",
                    help="a bed of the fast preset (prepared here when missing)")
    ap.add_argument("--work", type=Path, default=ROOT / "benchmarks/_runs/convergence")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--doc", type=Path, default=ROOT / "docs/validation.md")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)

    base = config.preset("fast")
    base.time.threads = args.threads
    bed = fast_bed(args.bed, base)
    results = []
    for kn in sorted(args.kn):
        cfg = variant(base, kn, args.distance)
        out = args.work / f"kn_{kn:.3g}"
        t0 = time.perf_counter()
        if not (out / "run.h5").exists() or open_run(out).status != "complete":
            sim = Simulation.from_state(bed.state, threads=args.threads)
            if kn != base.law.kn:
                stiffen(sim, cfg.law, dt=cfg.time_step)
            out.mkdir(parents=True, exist_ok=True)
            stiff_bed = out / "bed.h5"
            save_bed(stiff_bed, sim, cfg, FillReport(bed.method, bed.clogs, sim.time, 0.0,
                                                     bed.bed_height, bed.bed_top))
            if (out / "run.h5").exists():
                (out / "run.h5").unlink()
            run = PullOff.start(cfg, Bed(stiff_bed), out)
            run.run(lambda s, d, row: None)
        wall = time.perf_counter() - t0
        if wall < 1.0:  # an earlier, complete run: its own record of the time it took
            a = open_run(out).attrs
            wall = sum(float(a.get(f"wall_time_{k}", 0.0))
                       for k in ("stepping", "recording", "writing"))
        row = {"kn": kn, "dt": cfg.time_step, "wall_time_s": wall, **figures(out)}
        results.append(row)
        print(json.dumps({k: v for k, v in row.items() if k != "_curve"}), flush=True)
        write_doc(args, argv, bed, results, sorted(args.kn))
    print(f"wrote {args.doc}")


def write_doc(args, argv, bed, results, planned):
    """The table so far (rows still to come are listed as pending)."""
    ref = results[-1]
    ev = DragEvents()
    lines = [
        "# Validation: the `fast` preset against the paper's contact stiffness",
        "",
        "Generated by `benchmarks/convergence.py "
        + " ".join(argv if argv is not None else sys.argv[1:]) + "` on "
        + time.strftime("%Y-%m-%d") + ".",
        "",
        f"One `fast` bed (1600 disks, hopper filling, {bed.clogs} clogs cleared, surface at "
        f"{bed.bed_height * 1e3:.1f} mm) is stiffened to each k_n (factor 2 per stage, contact "
        "histories kept), then the intruder is pulled up by "
        f"{args.distance * 1e3:g} mm at 1.2 mm/s. The drag force is sampled every 10 ms "
        "(12 um of travel). Fluctuation = standard deviation of F minus its 1 mm running "
        "mean; events = loading/rupture events as `intrudem report` counts them "
        f"(DragEvents: falls of the recorded force by more than {ev.fraction:.0%} of its "
        f"{ev.window * 1e3:g} mm running mean and the floor within "
        f"{ev.max_drop_length * 1e3:g} mm of travel, after the initial peak). "
        f"Differences are relative to k_n = {ref['kn']:.3g} N/m (the stiffest so far); "
        "rms d F(H) is the rms distance between the 1 mm running means of F(H), over the "
        "mean drag.",
        "",
        "| k_n [N/m] | dt [s] | mean drag [N/m] | fluctuation [N/m] | events | initial peak "
        "[N/m] at H [mm] | wall time [s] | d mean | d fluct. | rms d F(H) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    h_ref, f_ref = ref["_curve"]
    for r in results:
        # rms distance of the 1 mm running means, on the reference's heights
        r["curve_rms"] = float(np.sqrt(np.mean(
            (np.interp(h_ref, *r["_curve"]) - f_ref) ** 2)) / ref["mean_drag"])
    for r in results:
        lines.append(
            f"| {r['kn']:.3g} | {r['dt']:.3g} | {r['mean_drag']:.3g} | {r['fluctuation']:.3g} "
            f"| {r['events']} | {r['peak_drag']:.3g} at {r['peak_height_mm']:.2f} | "
            f"{r['wall_time_s']:.0f} | {r['mean_drag'] / ref['mean_drag'] - 1:+.1%} | "
            f"{r['fluctuation'] / ref['fluctuation'] - 1:+.1%} | {r['curve_rms']:.1%} |")
    for kn in planned[len(results):]:
        lines.append(f"| {kn:.3g} | (pending) | | | | | | | | |")
    kept = ""
    if args.doc.exists() and CONCLUSION_MARK in args.doc.read_text():
        kept = args.doc.read_text().split(CONCLUSION_MARK, 1)[1]
    args.doc.write_text("\n".join(lines) + "\n\n" + CONCLUSION_MARK + kept.rstrip() + "\n")
    if args.json:
        args.json.write_text(json.dumps(
            [{k: v for k, v in r.items() if k != "_curve"} for r in results], indent=2))


CONCLUSION_MARK = "<!-- conclusions are written by hand below this line -->"

if __name__ == "__main__":
    main()
