"""Engine speed on a settled bed with the paper's parameters, and LAMMPS on the same bed.

    python benchmarks/bench_engine.py --steps 20000 --json [--particles N] [--threads T]

The 1600-disk bed (0.1 m cell, 2-4 mm disks, intruder at rest on the bottom) is deposited
with a soft k_n, stiffened to k_n = 1.92e8 N/m, and cached in benchmarks/_cache/. With
--particles N the cached bed is tiled side by side and upward into a wider, taller cell.
When `lmp` is on PATH (Debian package `lammps`; `apt-get install lammps`), the same bed is
run in LAMMPS in the same invocation and the ratio is reported.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps to time")
    ap.add_argument("--particles", type=int, default=1600, help="disks (tiles the bed)")
    ap.add_argument("--threads", type=int, default=1, help="numba threads")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--repeat", type=int, default=3,
                    help="time each engine this many times and keep the fastest")
    ap.add_argument("--no-lammps", action="store_true", help="skip LAMMPS even if present")
    args = ap.parse_args(argv)
    if min(args.steps, args.particles, args.threads, args.repeat) < 1:
        ap.error("--steps, --particles, --threads and --repeat must be >= 1")

    position, diameter = base_bed(HERE / "_cache" / "bed1600.npz")
    position, diameter, width, height, seams = tiled(position, diameter, args.particles)
    cell_height = 3.0 * height + 0.1
    walls = cell_walls(width, cell_height) + [intruder(WIDTH / 2, 0.0015)] + seams
    sim = Simulation(Particles(position, diameter), walls, PAPER, dt=DT, threads=args.threads)
    sim.run(500)  # compile (cached after the first time)
    seconds = math.inf
    for _ in range(args.repeat):  # the fastest of several: this machine is shared and noisy
        t0 = time.perf_counter()
        sim.run(args.steps)
        seconds = min(seconds, time.perf_counter() - t0)
    n = len(diameter)
    out = {"particles": n, "steps": args.steps, "seconds": round(seconds, 4),
           "particle_steps_per_s": n * args.steps / seconds, "threads": args.threads,
           "repeat": args.repeat,
           "contacts": len(sim.contacts()), "pairs_in_list": int(sim.counters[0]),
           "rebuilds": int(sim.counters[3]), "k_n": PAPER.kn, "dt": DT}

    lmp = shutil.which("lmp")
    if lmp and not args.no_lammps:
        from lammps_peer import run_lammps

        m_eff = 0.5 * float(sim.mass.mean())
        gamma_n = 2.0 * PAPER.zeta * math.sqrt(PAPER.kn / m_eff)  # LAMMPS: F = m_eff g_n v_n
        peer = None
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory() as work:
                run = run_lammps(position, diameter, 2500.0, width, cell_height, PAPER.kn,
                                 PAPER.kt, gamma_n, PAPER.mu, DT, args.steps, work, lmp=lmp)
            if peer is None or run["lammps_seconds"] < peer["lammps_seconds"]:
                peer = run
        out.update(peer)
        out["ratio_vs_lammps"] = out["particle_steps_per_s"] / peer["lammps_particle_steps_per_s"]
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v}")


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    main()
