"""Engine speed on a settled bed with the paper's parameters, and LAMMPS on the same bed.

    python benchmarks/bench_engine.py --steps 20000 --json [--particles N] [--threads 1 2]
    python benchmarks/bench_engine.py --busy --no-lammps   # the other core loaded meanwhile
    python benchmarks/bench_engine.py --wet 1 --no-lammps  # and the same bed wet, Bo = 1

The 1600-disk bed (0.1 m cell, 2-4 mm disks, intruder at rest on the bottom) is deposited
with a soft k_n, stiffened to k_n = 1.92e8 N/m, and cached in benchmarks/_cache/. With
--particles N the cached bed is tiled side by side and upward into a wider, taller cell.
When `lmp` is on PATH (Debian package `lammps`; `apt-get install lammps`), the same bed is
run in LAMMPS in the same invocation and the ratio is reported. Each code runs --repeat
times, alternating (1 thread, 2 threads, LAMMPS, 1 thread, ...), and the medians are
compared, so that a busy moment of this shared machine touches every code alike.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from intrudem import (ContactLaw, Particles, Simulation, SpheroLine, cell_walls,  # noqa: E402
                      intruder)
from intrudem.scenarios.deposit import deposit, stiffen  # noqa: E402

WIDTH = 0.1  # [m]
DT = 1e-7  # [s]
PAPER = ContactLaw.from_material(young=64e9, d_mean=3e-3, restitution=0.9, mu=0.5)


def base_bed(cache: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 2) [m] and diameters (N,) [m] of the settled 1600-disk bed."""
    if cache.exists():
        data = np.load(cache)
        return data["position"], data["diameter"]
    soft = ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.3)
    sim = deposit(1600, WIDTH, soft, obstacles=[intruder(WIDTH / 2, 0.0015)], seed=0,
                  max_time=1.0)
    stiffen(sim, ContactLaw.from_material(restitution=0.3), dt=DT)
    cache.parent.mkdir(exist_ok=True)
    np.savez(cache, position=sim.position, diameter=sim.diameter)
    return sim.position.copy(), sim.diameter.copy()


def tiled(position, diameter, n_target):
    """Tile the bed nx wide and ny high so that about n_target disks result.

    Returns positions, diameters, total width and height, and the sphero-lines that
    keep every tile in its own cell (a side wall at each seam, a floor under each row), so
    that each tile stays the settled bed it was and the contact density does not change."""
    copies = max(1, round(n_target / len(diameter)))
    ny = max(1, int(math.sqrt(copies / 4)))  # beds four times wider than tall
    nx = math.ceil(copies / ny)
    height = position[:, 1].max() + 0.6 * diameter.max()
    pos, d = [], []
    for k in range(copies):
        pos.append(position + [WIDTH * (k % nx), height * (k // nx)])
        d.append(diameter)
    walls = [SpheroLine((WIDTH * k, 0.0), (WIDTH * k, ny * height), 0.0, f"seam{k}")
             for k in range(1, nx)]
    walls += [SpheroLine((0.0, height * r), (nx * WIDTH, height * r), 0.0, f"floor{r}")
              for r in range(1, ny)]
    return np.concatenate(pos), np.concatenate(d), nx * WIDTH, ny * height, walls


def bridge_law(bond: float):
    """The bridges of Bond number `bond` of the configuration's 2-4 mm grains (those of
    this bed; docs/cohesion.md)."""
    from intrudem.config import schema

    return schema.from_dict({"capillary": {"bond_number": bond}}).bridge_law


def busy_core(steps: int) -> subprocess.Popen:
    """Another one-thread simulation of the same bed, in its own process, to load the
    other core while the engine is timed (ends when the caller terminates it)."""
    code = ("import sys; sys.argv = ['bench_engine', '--threads', '1', '--steps', "
            f"'{steps}', '--repeat', '1000000', '--no-lammps', '--quiet']; "
            "import bench_engine; bench_engine.main(sys.argv[1:])")
    env = os.environ | {"NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(HERE)}
    return subprocess.Popen([sys.executable, "-c", code], env=env, cwd=HERE)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps to time")
    ap.add_argument("--particles", type=int, default=1600, help="disks (tiles the bed)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="numba thread counts to time, side by side")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--repeat", type=int, default=5,
                    help="alternating runs of each engine and of LAMMPS; the median is kept")
    ap.add_argument("--no-lammps", action="store_true", help="skip LAMMPS even if present")
    ap.add_argument("--busy", action="store_true",
                    help="load the other core with a one-thread simulation meanwhile")
    ap.add_argument("--chunk", type=int, default=1000,
                    help="steps per engine call (a pull-off calls every 1000 steps)")
    ap.add_argument("--adaptive", action="store_true",
                    help="also time the most threads with adapt_threads (runs do)")
    ap.add_argument("--wet", type=float, default=None, metavar="BO",
                    help="also time the bed wetted as it lies at Bond number BO (liquid "
                         "bridges, docs/cohesion.md), alternating with the dry one")
    ap.add_argument("--quiet", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if min(args.steps, args.particles, *args.threads, args.repeat, args.chunk) < 1:
        ap.error("--steps, --particles, --threads, --repeat and --chunk must be >= 1")

    position, diameter = base_bed(HERE / "_cache" / "bed1600.npz")
    position, diameter, width, height, seams = tiled(position, diameter, args.particles)
    cell_height = 3.0 * height + 0.1
    walls = cell_walls(width, cell_height) + [intruder(WIDTH / 2, 0.0015)] + seams
    sims = {t: Simulation(Particles(position, diameter), walls, PAPER, dt=DT, threads=t)
            for t in args.threads}
    top = max(args.threads)
    if args.adaptive and top > 1:  # the faster of `top` threads and one, as runs do
        sims[f"{top}_adaptive"] = Simulation(Particles(position, diameter), walls, PAPER,
                                             dt=DT, threads=top).adapt_threads(every=5.0)
    if args.wet is not None:
        for t in args.threads:
            sims[f"{t}_wet"] = wet = Simulation(Particles(position, diameter), walls, PAPER,
                                                dt=DT, threads=t)
            wet.set_bridges(bridge_law(args.wet), wet_gaps=True)
    for sim in sims.values():
        sim.run(500)  # compile (cached after the first time)
        for _ in range(20):  # the team's load balance adapts at each call, as in a run
            sim.run(500)
    lmp = None if args.no_lammps else shutil.which("lmp")
    busy = busy_core(args.steps) if args.busy else None
    if busy:
        time.sleep(15.0)  # its start-up and compilation first
    n = len(diameter)
    times = {t: [] for t in sims}
    peers = []
    try:
        for _ in range(args.repeat):  # alternating: each code sees the same machine
            for t, sim in sims.items():
                t0 = time.perf_counter()
                for k in range(0, args.steps, args.chunk):  # calls as a run makes them
                    sim.run(min(args.chunk, args.steps - k))
                times[t].append(time.perf_counter() - t0)
            if lmp:
                from lammps_peer import run_lammps

                sim = next(iter(sims.values()))
                m_eff = 0.5 * float(sim.mass.mean())
                gamma_n = 2.0 * PAPER.zeta * math.sqrt(PAPER.kn / m_eff)  # F = m_eff g v
                with tempfile.TemporaryDirectory() as work:
                    peers.append(run_lammps(position, diameter, 2500.0, width, cell_height,
                                            PAPER.kn, PAPER.kt, gamma_n, PAPER.mu, DT,
                                            args.steps, work, lmp=lmp))
    finally:
        if busy:
            busy.terminate()
            busy.wait()
    if args.quiet:
        return
    sim = next(iter(sims.values()))
    # intrudem 0.1 kept the lists' counters on the Simulation (compare_versions.py runs
    # this script on older trees too)
    counters = sim.counters if callable(sim.state) else sim.state.counters
    out = {"particles": n, "steps": args.steps, "repeat": args.repeat, "busy": args.busy,
           "contacts": len(sim.contacts()), "pairs_in_list": int(counters[0]),
           "k_n": PAPER.kn, "dt": DT}
    rate = {}
    for t in sims:
        median = float(np.median(times[t]))
        rate[t] = n * args.steps / median
        out[f"threads_{t}"] = {"seconds_median": round(median, 4),
                               "seconds": [round(x, 4) for x in times[t]],
                               "particle_steps_per_s": rate[t]}
        if isinstance(t, str):
            out[f"threads_{t}"]["note"] = sims[t].thread_note
    first = args.threads[0]
    for t in list(sims)[1:]:
        if isinstance(t, str) and t.endswith("_wet"):
            dry = int(t.split("_")[0])
            out[f"wet_cost_{dry}_threads"] = rate[dry] / rate[t]  # > 1: wet is slower
            out[f"threads_{t}"]["bridges"] = len(sims[t].bridges()["i"])
        else:
            out[f"speedup_{t}_vs_{first}_threads"] = rate[t] / rate[first]
    if peers:
        median = float(np.median([p["lammps_seconds"] for p in peers]))
        lammps_rate = peers[0]["lammps_particles"] * args.steps / median
        out["lammps"] = {"seconds_median": round(median, 4),
                         "seconds": [round(p["lammps_seconds"], 4) for p in peers],
                         "particle_steps_per_s": lammps_rate,
                         "version": peers[0].get("lammps_version"),
                         "atoms_lost": peers[0].get("lammps_atoms_lost")}
        if 1 in rate:
            out["ratio_1_thread_vs_lammps"] = rate[1] / lammps_rate
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v}")


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    main()
