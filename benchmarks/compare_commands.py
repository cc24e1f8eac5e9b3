"""Wall time of one `intrudem` command under two source trees, in one invocation.

    python benchmarks/compare_commands.py --before ../old/src --after src --rounds 3 \
        -- ensemble docs/convergence/archive/convergence --interval t --out {out}

Runs `python -m intrudem.cli ARGS` as a subprocess with PYTHONPATH set to each tree in
turn, alternating before, after, before, ... for --rounds rounds ({out} in ARGS becomes
a fresh temporary folder each time), and prints the median wall time of each and the
ratio after / before (below 1: the change is faster). Each tree's numba cache is its own;
run one round first (--warm) when a command compiles.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def one(src: Path, args: list[str]) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [a.replace("{out}", str(Path(tmp) / "out")) for a in args]
        env = {**os.environ, "PYTHONPATH": str(src.resolve())}
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "intrudem.cli", *cmd], env=env,
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if r.returncode:
        sys.exit(f"error: {src}: intrudem {' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    return wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True)
    ap.add_argument("--after", type=Path, required=True)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--warm", action="store_true", help="one untimed round first")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="after --: the command")
    a = ap.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    if a.warm:
        one(a.before, args), one(a.after, args)
    times = {"before": [], "after": []}
    for _ in range(a.rounds):
        for name in ("before", "after"):
            times[name].append(one(getattr(a, name), args))
    med = {k: float(np.median(v)) for k, v in times.items()}
    for k, v in times.items():
        print(f"{k}: median {med[k]:.1f} s ({', '.join(f'{x:.1f}' for x in v)})")
    print(f"after / before: {med['after'] / med['before']:.3f}")


if __name__ == "__main__":
    main()
