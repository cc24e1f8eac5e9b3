"""How closely the experiment path recovers a run's own numbers, and how each imperfection
of a real experiment degrades them (docs/experiments.md, "Recovery").

    python benchmarks/synthetic_experiment.py RUN [RUN ...] --out docs/experiments \
        [--burst 1] [--px-per-d 20] [--size 800,560] [--windows 32,16]

For each run: a synthetic experiment (intrudem.experiment.synthetic) is made with no
imperfection, with each one alone, and with all of them; each goes through the experiment
report's analyses (ExperimentReport.compute). The run's own numbers are computed by the
same classes on the run: the drag events of its recorded drag force over the same range
of H, and the zones and cone of the coarse graining of the filmed frames' displacements
over each image pair, with the PIV's last window as kernel (what PIV measures, as
`intrudem compare` does), their phases from the run's drag force. Writes recovery.json
(every number, with units) and recovery.md (the tables) into --out.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import tempfile
from pathlib import Path

import numpy as np

from intrudem import open_experiment, open_run
from intrudem.analysis import DragEvents, label_phases
from intrudem.experiment.synthetic import Imperfections, make_synthetic
from intrudem.fields.cg import CoarseGraining, default_domain, fields_from_run
from intrudem.piv.compare import lab_velocity
from intrudem.report.experiment import ExperimentReport

NONE = Imperfections(noise=0.0, drift=0.0, resolution=0.0, image_noise=0.0, blur=0.0,
                     gradient=0.0, reflections=0.0, dropped=0)
ALL = Imperfections()
# each imperfection alone, at the default size of Imperfections
VARIANTS = {"none": NONE, **{
    name: dataclasses.replace(NONE, **{k: getattr(ALL, k) for k in keys})
    for name, keys in (("force noise", ("noise",)), ("drift", ("drift",)),
                       ("quantisation", ("resolution",)), ("image noise", ("image_noise",)),
                       ("blur", ("blur",)), ("illumination gradient", ("gradient",)),
                       ("wall reflections", ("reflections",)),
                       ("dropped images", ("dropped",)))},
    "drift, tared before and after": dataclasses.replace(NONE, drift=ALL.drift),
    "all": ALL, "all, smoothed over 0.2 mm": ALL}
# the variants of the force alone: their images are those of "none"
FORCE_ONLY = ("force noise", "drift", "quantisation", "drift, tared before and after")
# the variants analysed otherwise than by default: their tare rule, their events' smoothing
TARE = {"drift, tared before and after": "before_and_after"}
SMOOTHING = {"all, smoothed over 0.2 mm": 0.2e-3}
NUMBERS = {"mean_force": "N/m", "events": "count", "event_spacing": "m", "beta": "deg",
           "slow": "1", "intermediate": "1", "fast": "1"}


def numbers(drag, zones, cone) -> dict:
    z = zones.to_dict()
    return {"mean_force": drag.summary["mean_force"], "events": drag.summary["events"],
            "event_spacing": drag.summary["event_spacing"],
            "beta": cone.to_dict().get("loading", {}).get("beta_deg", math.nan)
            if cone is not None else math.nan,
            **{k: z[f"{k}_fraction"] for k in ("slow", "intermediate", "fast")}}


def run_truth(run, burst: int, h_range, windows, scale: float, report) -> dict:
    """The run's own numbers over the experiment's range of H and filmed frames."""
    cfg = run.config
    ts = run.timeseries
    h, f = ts.intruder_height.values, ts.drag_force.values
    inside = (h >= h_range[0]) & (h <= h_range[1])
    drag = report.drag.compute(h[inside], f[inside], d_mean=cfg.particles.d_mean,
                               velocity=cfg.pulloff.velocity,
                               surface=h_range[2])
    view = run.frames(run.burst_frames(burst))
    cg = CoarseGraining(cfg.particles.d_mean, default_domain(view, "intruder"),
                        w=windows[-1] / scale, frame="intruder")
    ds = fields_from_run(view, cg, range(view.n_frames - 1), stresses=False,
                         velocity="pair")
    vx, vy = lab_velocity(ds, "cg")
    bed = ds.solid_fraction.values > report.zones.phi_min
    v_star = np.where(bed, np.hypot(vx.values, vy.values) / cfg.pulloff.velocity, np.nan)
    zones = report.zones.compute(v_star, np.isfinite(v_star).astype(float),
                                 float(cg.x[1] - cg.x[0]))
    full = DragEvents().compute(h, f, d_mean=cfg.particles.d_mean,
                                velocity=cfg.pulloff.velocity)
    phases = label_phases(ds.time.values, full, axis=ts.time.values).labels
    heights = ds.intruder_height.values
    xi = cfg.cell.width / 2
    cone = report.cone.compute(v_star, cg.x, cg.y, heights, phases,
                               y_top=cfg.intruder.thickness / 2, length=cfg.intruder.length,
                               cell=(-xi, cfg.cell.width - xi),
                               surfaces=[h_range[2] - x for x in heights])
    return numbers(drag, zones, cone)


def one_run(path: Path, args, work: Path) -> dict:
    windows = tuple(int(v) for v in args.windows.split(","))
    size = tuple(int(v) for v in args.size.split(","))
    out = {}
    with open_run(path) as run:
        report = ExperimentReport(average=run.config.recording.interval,
                                  piv={"windows": windows}, workers=1)
        for name, imp in VARIANTS.items():
            if args.variants and name not in args.variants:
                continue
            folder = make_synthetic(run, work / f"{path.name}-{len(out)}", imp,
                                    burst=args.burst, size=size, px_per_d=args.px_per_d,
                                    tare=TARE.get(name, "before_motion"))
            exp = open_experiment(folder)
            report.drag = DragEvents(smoothing=SMOOTHING.get(name, 0.0))
            report.images = name not in FORCE_ONLY
            r = report.compute(exp)
            piv = r.piv if r.piv is not None else out["none"]["piv"]
            out[name] = numbers(r.drag, piv["zones"], piv["cone"])
            out[name]["valid_fraction"] = piv["valid_fraction"]
            out[name]["piv"] = piv
            print(f"{path.name} {name}: " + ", ".join(
                f"{k} {v:.4g}" for k, v in out[name].items() if k != "piv"), flush=True)
        report.drag = DragEvents()
        h, _ = exp.drag_series(run.config.recording.interval)
        scale = exp.config.camera.scale
        out["run"] = run_truth(run, args.burst, (h[0], h[-1], exp.config.cell.fill_height),
                               windows, scale, report)
        print(f"{path.name} run: " + ", ".join(f"{k} {v:.4g}" for k, v in
                                               out["run"].items()), flush=True)
    for nums in out.values():
        nums.pop("piv", None)
    return out


def table(name: str, rows: dict) -> str:
    head = "| variant | " + " | ".join(f"{k} [{u}]" for k, u in NUMBERS.items()) + " |"
    lines = [f"### {name}", "", head, "|" + " --- |" * (len(NUMBERS) + 1)]
    for variant, nums in rows.items():
        cells = []
        for k in NUMBERS:
            v = nums[k] * (1e3 if k == "event_spacing" else 1.0)
            cells.append(f"{v:.3g}" if np.isfinite(v) else "-")
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
    return "\n".join(lines).replace("event_spacing [m]", "event_spacing [mm]") + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--burst", type=int, default=1)
    ap.add_argument("--px-per-d", type=float, default=20.0)
    ap.add_argument("--size", default="800,560")
    ap.add_argument("--windows", default="32,16")
    ap.add_argument("--variants", nargs="*", help="only these (default all)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = {}
    with tempfile.TemporaryDirectory() as work:
        for path in args.runs:
            results[path.name] = one_run(path, args, Path(work))
    meta = {"units": NUMBERS, "burst": args.burst, "px_per_d": args.px_per_d,
            "size_px": args.size, "windows_px": args.windows,
            "imperfections": dataclasses.asdict(ALL)}
    (args.out / "recovery.json").write_text(json.dumps({"settings": meta, "runs": results},
                                                       indent=1))
    (args.out / "recovery.md").write_text("\n".join(table(k, v) for k, v in
                                                    results.items()))


if __name__ == "__main__":
    main()
