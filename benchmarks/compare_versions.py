"""Engine speed of two source trees of intrudem in one invocation (before/after a change).

    python benchmarks/compare_versions.py --before ../old/src --after src --rounds 3 \
        -- --steps 20000 --no-lammps --threads 1 2

Runs benchmarks/bench_engine.py (of this tree: the same bed and the same timing) as a
subprocess with PYTHONPATH set to each source tree in turn, alternating before, after,
before, ... for --rounds rounds, and reports the median particle-steps/s of each thread
count and the ratio after/before (above 1: the change is faster). Each code's numba
cache is its own (it lives beside its sources), so the first round also compiles; its
timings are kept, since bench_engine times only after a warm-up call.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def one(src: Path, bench_args: list[str]) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src.resolve())}
    out = subprocess.run([sys.executable, str(HERE / "bench_engine.py"), "--json",
                          *bench_args], env=env, capture_output=True, text=True)
    if out.returncode:
        sys.exit(f"error: bench_engine.py failed on {src}:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="src folder of the old code")
    ap.add_argument("--after", type=Path, required=True, help="src folder of the new code")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("bench", nargs=argparse.REMAINDER, help="-- then bench_engine.py options")
    args = ap.parse_args()
    bench = [a for a in args.bench if a != "--"]
    for src in (args.before, args.after):
        if not (src / "intrudem" / "__init__.py").is_file():
            sys.exit(f"error: {src} holds no intrudem package")
    rates: dict[str, dict[str, list[float]]] = {"before": {}, "after": {}}
    for _ in range(args.rounds):
        for label, src in (("before", args.before), ("after", args.after)):
            res = one(src, bench)
            for key, value in res.items():
                if key.startswith("threads_"):
                    rates[label].setdefault(key, []).append(value["particle_steps_per_s"])
    out = {"rounds": args.rounds, "bench_args": bench}
    for key in rates["before"]:
        b, a = (float(np.median(rates[x][key])) for x in ("before", "after"))
        out[key] = {"before_particle_steps_per_s": b, "after_particle_steps_per_s": a,
                    "after_over_before": a / b, "before_all": rates["before"][key],
                    "after_all": rates["after"][key]}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
