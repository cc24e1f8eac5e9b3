"""Throughput of `intrudem sweep` on a LocalCluster against the same members run one
after another, and the cost of Dask itself, in one invocation.

    .venv/bin/python benchmarks/bench_sweep.py [--members 4] [--workers 2] [--json]

The members are `quick` runs (400 disks rained, k_n = 1e6 N/m, about a minute each),
seeds 1..N, pulled to the surface or up to --stop-height [m]. The
serial reference runs each member with `intrudem run` (bed preparation included, as a
user would); the sweep runs them with `intrudem sweep --workers W --no-report` (bed
preparation included). Both start fresh processes, so numba's loading of its cached
kernels is in both. The ratio serial / sweep is the sweep's speed-up. Then, on a
LocalCluster of W workers: its start-up time, the round trip of one no-op task
(submit -> result, one at a time) and the throughput of many no-op tasks. The members of
both are checked to be bit-identical (drag force series).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.io.runfile import open_run  # noqa: E402
from intrudem.sweep import load_sweep  # noqa: E402

CLI = [sys.executable, "-m", "intrudem.cli"]


def _noop(x):
    return x


def dask_overhead(workers: int, tasks: int = 200, round_trips: int = 50) -> dict:
    from distributed import Client

    from intrudem.sweep.cluster import local_cluster

    t0 = time.perf_counter()
    cluster = local_cluster(workers, 1)
    client = Client(cluster)
    client.wait_for_workers(workers)
    start = time.perf_counter() - t0
    client.submit(_noop, 0, pure=False).result()  # warm
    t0 = time.perf_counter()
    for k in range(round_trips):
        client.submit(_noop, k, pure=False).result()
    trip = (time.perf_counter() - t0) / round_trips
    t0 = time.perf_counter()
    client.gather([client.submit(_noop, k, pure=False) for k in range(tasks)])
    many = (time.perf_counter() - t0) / tasks
    t0 = time.perf_counter()
    client.close()
    cluster.close()
    stop = time.perf_counter() - t0
    return {"cluster_start [s]": start, "cluster_close [s]": stop,
            "task_round_trip [ms]": trip * 1e3, "task_in_bulk [ms]": many * 1e3,
            "tasks": tasks}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--stop-height", type=float, default=None)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        sweep_file = tmp / "sweep.toml"
        stop = ("" if a.stop_height is None else
                f"[pulloff]\nstop_height = {a.stop_height}\n")
        sweep_file.write_text(f'base = "quick"\nseed = 1\n{stop}[sweep]\n'
                              f'seeds = {a.members}\n')
        members = load_sweep(sweep_file).members
        t0 = time.perf_counter()
        for m in members:
            cfg = tmp / f"{m.name}.toml"
            cfg.write_text(m.config.to_toml())
            subprocess.run([*CLI, "run", str(cfg), "--out", str(tmp / "serial" / m.name)],
                           check=True, capture_output=True)
        serial = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run([*CLI, "sweep", str(sweep_file), "--out", str(tmp / "sweep"),
                        "--workers", str(a.workers), "--no-report"], check=True,
                       capture_output=True)
        swept = time.perf_counter() - t0
        identical = all(np.array_equal(
            open_run(tmp / "serial" / m.name).timeseries["drag_force"].values,
            open_run(tmp / "sweep" / m.name).timeseries["drag_force"].values)
            for m in members)
        steps = sum(int(open_run(tmp / "sweep" / m.name).timeseries["step"].values[-1])
                    for m in members)
    out = {"members": a.members, "workers": a.workers, "stop_height [m]": a.stop_height,
           "serial_wall [s]": serial, "sweep_wall [s]": swept,
           "speedup": serial / swept, "identical": identical, "steps": steps,
           **dask_overhead(a.workers)}
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"{a.members} quick-sized members: one after another {serial:.1f} s, sweep "
              f"on {a.workers} workers {swept:.1f} s: {out['speedup']:.2f}x "
              f"(identical: {identical})")
        print(f"Dask: cluster start {out['cluster_start [s]']:.2f} s, one task "
              f"{out['task_round_trip [ms]']:.1f} ms round trip, "
              f"{out['task_in_bulk [ms]']:.2f} ms per task in bulk")
    return 0


if __name__ == "__main__":
    sys.exit(main())
