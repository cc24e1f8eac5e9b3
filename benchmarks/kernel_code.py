"""The machine code of the step kernels of two source trees, compared instruction for
instruction (a change meant to leave the engine's arithmetic and speed alone should leave
its kernels' code alone too; where it does, no timing on a noisy machine is needed).

    python benchmarks/kernel_code.py --before ../old/src --after src

Each tree runs, in a subprocess with PYTHONPATH set to it and a numba cache of its own, a
tiny rained bed on one and on two threads (so the serial and the team's kernels are
compiled for the engine's real argument types), then prints the assembly of every
compiled function of kernels/step.py. Symbol names, labels, comments and addresses are
set aside (they carry numba's unique ids); the instructions are compared in order.
"""
from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

DUMP = r"""
import json
from intrudem.config import schema
from intrudem.scenarios.fill import prepare
from intrudem.kernels import step

for threads in (1, 2):
    cfg = schema.from_dict({"seed": 3, "cell": {"width": 0.03, "height": 0.08},
                            "particles": {"count": 40}, "contact": {"kn": 1e6},
                            "time": {"threads": threads},
                            "preparation": {"method": "rain", "relax_time": 0.05,
                                            "top": 0.15}})
    prepare(cfg)
out = {}
for name in dir(step):
    f = getattr(step, name)
    if hasattr(f, "inspect_asm") and f.signatures:
        out[name] = [f.inspect_asm(s) for s in f.signatures]
print(json.dumps(out))
"""

# what differs between two compilations of the same code: symbols, labels, comments,
# directives and constants' addresses
_NOISE = [re.compile(p) for p in (r"#.*$", r"_ZN\S+", r"\.L\w+", r"\$\S+")]


def instructions(asm: str) -> list[str]:
    """The instruction lines of one function's assembly, names and labels blanked."""
    out = []
    for line in asm.splitlines():
        s = line.strip()
        if not s or s.startswith(".") or s.endswith(":"):
            continue
        for pattern in _NOISE:
            s = pattern.sub("_", s)
        out.append(" ".join(s.split()))
    return out


def _changed(a: list[str], b: list[str]) -> int:
    """Instructions of b not matched, in order, by a's (difflib)."""
    m = difflib.SequenceMatcher(None, a, b, autojunk=False)
    return len(b) - sum(block.size for block in m.get_matching_blocks())


def _multiset_change(a: list[list[str]], b: list[list[str]]) -> int:
    """Instructions of b beyond a's, counted as multisets (order and registers aside)."""
    strip = lambda asm: Counter(re.sub(r"%\w+", "r", i) for f in asm for i in f)  # noqa
    return sum((strip(b) - strip(a)).values())


def dump(src: Path) -> dict[str, list[list[str]]]:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(src.resolve()), "NUMBA_CACHE_DIR": cache}
        r = subprocess.run([sys.executable, "-c", DUMP], env=env, capture_output=True,
                           text=True)
    if r.returncode:
        sys.exit(f"error: {src}: {r.stderr.strip().splitlines()[-1]}")
    raw = json.loads(r.stdout.strip().splitlines()[-1])
    return {name: [instructions(a) for a in asms] for name, asms in raw.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="src folder of the old code")
    ap.add_argument("--after", type=Path, required=True, help="src folder of the new code")
    args = ap.parse_args()
    before, after = dump(args.before), dump(args.after)
    same = True
    for name in sorted(set(before) | set(after)):
        a, b = before.get(name), after.get(name)
        if a is None or b is None:
            print(f"{name}: only {'after' if a is None else 'before'}")  # see its callers
            continue
        equal = a == b
        same = same and equal
        changed = sum(_changed(x, y) for x, y in zip(a, b))
        print(f"{name}: {sum(map(len, a))} -> {sum(map(len, b))} instructions, "
              + ("identical" if equal else f"DIFFERENT ({changed} not matched in order; "
                 f"as multisets: {_multiset_change(a, b)})"))
    print("all kernels identical" if same else "kernels differ")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
