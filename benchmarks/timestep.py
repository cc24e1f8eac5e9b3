"""The largest faithful time step at the paper's stiffness (k_n = 1.92e8 N/m).

One `fast` bed (hopper filling at k_n = 3e6 N/m) is stiffened to the paper's k_n with
dt = 1e-7 s (deposit.stiffen: factors of 2, contact histories kept). From that one state
the intruder is pulled up by `--distance` with dt = 1e-7 s (the paper's, dt_c/64) and with
dt = dt_c/40, dt_c/20 and dt_c/10. DEM is chaotic, so a difference means something only
against the scatter between replicas: at the cheapest dt, `--replicas` more runs start
from the same state with every initial velocity component perturbed by a seeded normal
deviate of `--perturbation` [m/s]. A dt is faithful when each figure differs from the
dt = 1e-7 s value by at most twice the standard deviation of the difference between two
replicas (sqrt(2) times the replicas' standard deviation; see `table`).

Figures of each run (the whole pull): mean drag force, fluctuation amplitude (standard
deviation of F minus its 1 mm running mean), the drag events of analysis.DragEvents with
its defaults (count, mean spacing, mean drop; the initial peak sought within 2 mm of the
start) and the count with a floor of 5 N/m (`floor`), mean
kinetic energy, largest
overlap, and
the energy dissipated, W - dE with W = int F V dt the work of the intruder on the bed and
E = kinetic + gravitational + elastic energy of the disks.

    .venv/bin/python benchmarks/timestep.py                 # ~2 h here on both cores
    .venv/bin/python benchmarks/timestep.py --distance 0.001 --fractions 10 --replicas 1 \\
        --work benchmarks/_runs/timestep_smoke --doc benchmarks/_runs/t.md   # a smoke run

Each run is a resumable run folder under --work: calling the script again resumes
unfinished runs and skips finished ones. Runs go to `--jobs` processes of one thread each.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import fast_bed, replace_block  # noqa: E402

from intrudem.config import schema as config
from intrudem.analysis import DragEvents  # noqa: E402
from intrudem.analysis.drag import smooth  # noqa: E402
from intrudem.engine.simulation import Simulation  # noqa: E402
from intrudem.io.bed import Bed, save_bed  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402
from intrudem.scenarios.deposit import stiffen  # noqa: E402
from intrudem.scenarios.fill import FillReport  # noqa: E402
from intrudem.scenarios.pulloff import PullOff  # noqa: E402

PAPER_KN = 1.92e8
PAPER_DT = 1e-7
INITIAL_WINDOW = 2e-3  # [m] where DragEvents seeks the initial peak
FIGURES = [  # key, label, unit
    ("mean_drag", "mean drag", "N/m"), ("fluctuation", "fluctuation", "N/m"),
    ("events", "events", "1"), ("event_spacing_mm", "spacing", "mm"),
    ("mean_drop", "mean drop", "N/m"), ("events_5", "events > 5 N/m", "1"),
    ("kinetic_energy", "mean KE", "J/m"),
    ("max_overlap", "largest overlap", "d"), ("dissipated", "dissipated", "J/m")]


def variant_config(base: config.Config, fraction: float | None, distance: float
                   ) -> config.Config:
    """`fast` at the paper's k_n with dt = dt_c/fraction (None: the paper's 1e-7 s), one
    thread, a pull of `distance` [m], drag every 10 ms, frames every 1 mm without
    contact tables."""
    d = base.model_dump(mode="json", exclude_none=True)
    d["contact"]["kn"] = PAPER_KN
    d["time"] = ({"dt": PAPER_DT} if fraction is None else {"dt_fraction": 1.0 / fraction}
                 ) | {"threads": 1}
    d["pulloff"]["stop_height"] = base.intruder_start_height + distance
    d["recording"] = {"interval": 0.01, "frame_every": "height", "frame_interval": 1e-3,
                      "contacts": False}
    d["checkpoint"] = {"interval": 300.0}
    return config.from_dict(d, "time-step variant")


def plan_runs(args) -> list[dict]:
    """The runs: the paper's dt, each dt_c/fraction, and the replicas at the cheapest."""
    runs = [{"name": "dt_1e-07", "fraction": None, "replica": 0}]
    runs += [{"name": f"dt_c_{f:g}", "fraction": f, "replica": 0}
             for f in sorted(args.fractions, reverse=True)]
    cheapest = min(args.fractions)
    runs += [{"name": f"dt_c_{cheapest:g}_r{r}", "fraction": cheapest, "replica": r}
             for r in range(1, args.replicas + 1)]
    for r in runs:  # relative cost: steps
        r["cost"] = 64.0 if r["fraction"] is None else float(r["fraction"])
    return runs


def stiff_state(args, base) -> dict:
    """The soft bed stiffened to the paper's k_n at dt = 1e-7 s (made once, kept)."""
    path = args.work / "stiff_bed.h5"
    if not path.exists():
        bed = fast_bed(args.bed, base)
        ref = variant_config(base, None, args.distance)
        sim = Simulation.from_state(bed.state)
        t0 = time.perf_counter()
        stiffen(sim, ref.law, dt=ref.time_step)
        print(f"stiffened to k_n = {PAPER_KN:g} N/m in {time.perf_counter() - t0:.0f} s",
              flush=True)
        sim.velocity[:] = 0.0
        sim.spin[:] = 0.0
        args.work.mkdir(parents=True, exist_ok=True)
        save_bed(path, sim, ref, FillReport(bed.method, bed.clogs, sim.time, 0.0,
                                            bed.bed_height, bed.bed_top))
    return Bed(path)


def run_one(args, base, stiff: Bed, spec: dict):
    """Start or resume one run folder."""
    out = args.work / spec["name"]
    if (out / "run.h5").exists():
        r = open_run(out)
        if r.status == "complete":
            return
        run = PullOff.resume(out)
    else:
        cfg = variant_config(base, spec["fraction"], args.distance)
        sim = Simulation.from_state(stiff.state)
        sim.set_contact_law(cfg.law, dt=cfg.time_step)
        if spec["replica"]:
            rng = np.random.default_rng(spec["replica"])
            sim.velocity += rng.normal(0.0, args.perturbation, sim.velocity.shape)
        out.mkdir(parents=True, exist_ok=True)
        bed_path = save_bed(out / "bed.h5", sim, cfg, FillReport(
            stiff.method, stiff.clogs, sim.time, 0.0, stiff.bed_height, stiff.bed_top))
        run = PullOff.start(cfg, Bed(bed_path), out)
    t0 = time.perf_counter()
    run.run(None)
    print(f"{spec['name']}: done in {time.perf_counter() - t0:.0f} s", flush=True)


def figures(run_dir: Path, velocity: float, d_mean: float) -> dict:
    """The compared figures of one run (see the module docstring)."""
    r = open_run(run_dir)
    ts = r.timeseries
    h, f = ts["intruder_height"], ts["drag_force"]
    # the initial peak lies within 1.5 mm of the start; a 2 mm window keeps a later,
    # higher event from being taken for it in a 10 mm pull
    ev = DragEvents(initial_window=INITIAL_WINDOW).compute(
        h, f, d_mean=d_mean, velocity=velocity).summary
    ev5 = DragEvents(floor=5.0, initial_window=INITIAL_WINDOW).compute(
        h, f, d_mean=d_mean, velocity=velocity).summary
    fluct = f - smooth(h, f, 1e-3)
    t = ts["time"]
    t_start = t[0] - (t[1] - t[0])  # the first row closes the first interval
    work = float(np.sum(f * velocity * np.diff(np.concatenate([[t_start], t]))))
    energy = ts["kinetic_energy"] + ts["potential_energy"] + ts["elastic_energy"]
    e0 = _bed_energy(run_dir)  # the state at t_start is the run's bed
    wall = sum(float(r.attrs.get(f"wall_time_{k}", 0.0))
               for k in ("stepping", "recording", "writing"))
    return {"dt": float(r.attrs["dt"]), "mean_drag": float(f.mean()),
            "fluctuation": float(np.std(fluct)), "events": ev["events"],
            "event_spacing_mm": ev["event_spacing"] * 1e3, "mean_drop": ev["mean_drop"],
            "events_5": ev5["events"],
            "initial_peak": ev["initial_peak_force"],
            "kinetic_energy": float(ts["kinetic_energy"].mean()),
            "max_overlap": float(ts["max_overlap"].max()),
            "dissipated": work - float(energy[-1] - e0), "work": work,
            "travel_mm": float((h[-1] - h[0]) * 1e3), "wall_time_s": wall,
            "steps": int(ts["step"][-1] - ts["step"][0]), "status": r.status}


def _bed_energy(run_dir: Path) -> float:
    """Kinetic + gravitational + elastic energy [J/m] of the run's starting state."""
    sim = Simulation.from_state(Bed(run_dir / "bed.h5").state)
    return sim.kinetic_energy + sim.potential_energy + sim.elastic_energy()


Z_LIMIT = 2.0  # a difference is real beyond 2 standard deviations of a chaotic one


def table(args, runs: list[dict]) -> str:
    """The figures of every finished run, and the verdicts.

    sigma: the sample standard deviation of a figure over the replicas (the runs at the
    cheapest dt, which differ only by the perturbation). Two runs that differ only by
    chaos differ by sqrt(2) sigma on average, so z = (x - x_ref) / (sqrt(2) sigma) is a
    difference in units of the chaotic one; a dt is faithful when every |z| <= Z_LIMIT.
    The replicas themselves get their z against dt = 1e-7 s too: how often chance alone
    crosses the limit."""
    base = config.preset("fast")
    v, d_mean = base.pulloff.velocity, base.particles.d_mean
    dt_c = config.preset("paper").dt_critical  # the runs' k_n
    rows = {}
    for spec in runs:
        out = args.work / spec["name"]
        if (out / "run.h5").exists() and open_run(out).status == "complete":
            rows[spec["name"]] = figures(out, v, d_mean) | spec
    ref = rows.get("dt_1e-07")
    cheapest = min(args.fractions)
    reps = [r for r in rows.values() if r["fraction"] == cheapest]
    scatter = {}
    for k, _, _ in FIGURES:  # sample standard deviation over the replicas that have it
        values = [r[k] for r in reps if not math.isnan(r[k])]
        scatter[k] = float(np.std(values, ddof=1)) if len(values) > 1 else math.nan
    head = " | ".join(f"{lab} [{u}]" for _, lab, u in FIGURES)
    lines = [f"| run | dt [s] | dt_c/dt | {head} | max abs z | wall time [s] | faithful |",
             "|---" * (len(FIGURES) + 6) + "|"]
    verdicts = {}
    for spec in runs:
        r = rows.get(spec["name"])
        if r is None:
            lines.append(f"| {spec['name']} | (pending) |" + " |" * (len(FIGURES) + 4))
            continue
        cells, zs = [], []
        for k, _, _ in FIGURES:
            cells.append("n/a" if math.isnan(r[k]) else f"{r[k]:.4g}")
            comparable = ref is not None and r is not ref and not (
                math.isnan(scatter[k]) or scatter[k] == 0 or math.isnan(r[k])
                or math.isnan(ref[k]))
            if comparable:  # a figure without events (NaN) cannot be compared
                z = (r[k] - ref[k]) / (math.sqrt(2.0) * scatter[k])
                zs.append(abs(z))
                r[f"z_{k}"] = z
                if abs(z) > Z_LIMIT:
                    cells[-1] = f"**{cells[-1]}**"
        known = ref is not None and len(reps) > 2
        verdict = ("reference" if r is ref else
                   ("yes" if max(zs, default=0.0) <= Z_LIMIT else "no") if known else "?")
        if spec["replica"]:
            verdict = f"(replica: {verdict})"
        verdicts[spec["name"]] = verdict
        ratio = dt_c / r["dt"]
        zmax = f"{max(zs):.2f}" if zs else ""
        lines.append(f"| {spec['name']} | {r['dt']:.3g} | {ratio:.1f} | " + " | ".join(cells)
                     + f" | {zmax} | {r['wall_time_s']:.0f} | {verdict} |")
    lines.append("| replicas: sigma | | | " + " | ".join(
        "n/a" if math.isnan(scatter[k]) else f"{scatter[k]:.3g}" for k, _, _ in FIGURES)
        + " | | | |")
    if args.json:
        args.json.write_text(json.dumps({"runs": list(rows.values()), "scatter_sd": scatter,
                                         "z_limit": Z_LIMIT, "verdicts": verdicts},
                                        indent=2, default=str))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--distance", type=float, default=0.007, help="pull distance [m]")
    ap.add_argument("--fractions", type=float, nargs="+", default=[40, 20, 10],
                    help="dt = dt_c / fraction for each")
    ap.add_argument("--replicas", type=int, default=3,
                    help="perturbed replicas at the cheapest dt")
    ap.add_argument("--perturbation", type=float, default=1e-9,
                    help="standard deviation of the velocity perturbation [m/s]")
    ap.add_argument("--bed", type=Path, default=ROOT / "benchmarks/_runs/bed_fast.h5",
                    help="a bed of the fast preset (prepared here when missing)")
    ap.add_argument("--work", type=Path, default=ROOT / "benchmarks/_runs/timestep")
    ap.add_argument("--jobs", type=int, default=2, help="processes of one thread each")
    ap.add_argument("--only", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--doc", type=Path, default=ROOT / "docs/validation.md")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)

    base = config.preset("fast")
    runs = plan_runs(args)
    stiff = stiff_state(args, base)
    if args.only is not None:  # a worker process
        for spec in runs:
            if spec["name"] in args.only.split(","):
                run_one(args, base, stiff, spec)
        return
    # longest first onto the least loaded worker (LPT), one thread each
    loads = [[0.0, []] for _ in range(max(args.jobs, 1))]
    for spec in sorted(runs, key=lambda r: -r["cost"]):
        w = min(loads, key=lambda x: x[0])
        w[0] += spec["cost"]
        w[1].append(spec["name"])
    passed = [a for a in (argv if argv is not None else sys.argv[1:])]
    env = os.environ | {"NUMBA_NUM_THREADS": "1"}
    procs = [subprocess.Popen([sys.executable, __file__, *passed, "--only", ",".join(names)],
                              env=env) for _, names in loads if names]
    codes = [p.wait() for p in procs]
    if any(codes):
        sys.exit(f"a worker failed (exit codes {codes}); run the script again to resume")
    write_doc(args, argv, table(args, runs))


MARK_BEGIN = "<!-- time-step table: benchmarks/timestep.py -->"
MARK_END = "<!-- end of the time-step table -->"


def write_doc(args, argv, text: str):
    """Put the table between the markers of --doc (appended the first time)."""
    cmd = "`benchmarks/timestep.py " + " ".join(argv if argv is not None else sys.argv[1:])
    body = (f"\nGenerated by {cmd.rstrip()}` on {time.strftime('%Y-%m-%d')}."
            f" Bold: |z| > {Z_LIMIT:g}, z = (x - x(1e-7 s)) / (sqrt(2) sigma), sigma the"
            " replicas' standard deviation.\n\n"
            f"{text}\n\n")
    doc = replace_block(args.doc.read_text() if args.doc.exists() else "", MARK_BEGIN,
                        MARK_END, body)
    args.doc.write_text(doc)
    print(text)


if __name__ == "__main__":
    main()
