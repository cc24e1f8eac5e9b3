"""The report of the `fast` and `quick` runs for docs/analysis.md: times `intrudem report`
on each, copies the `fast` figures (PNG, at most 1400 px wide) to docs/figures/analysis/
and prints the numbers the page quotes.

    .venv/bin/python benchmarks/report_docs.py [--fast runs/fast] [--quick runs/quick]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def report(run: Path, out: Path) -> float:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "intrudem.cli", "report", str(run), "--out",
                        str(out)], capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"intrudem report {run} failed:\n{r.stderr}")
    return time.perf_counter() - t0


def main(argv=None):
    from PIL import Image

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fast", type=Path, default=ROOT / "runs/fast")
    ap.add_argument("--quick", type=Path, default=ROOT / "runs/quick")
    args = ap.parse_args(argv)
    out = {}
    for name, run in (("quick", args.quick), ("fast", args.fast)):
        if not (run / "run.h5").exists():
            print(f"skipping {name}: no run at {run} (intrudem run {name})", file=sys.stderr)
            continue
        target = ROOT / "benchmarks/_runs" / f"report_{name}"
        out[f"{name} report [s]"] = round(report(run, target), 1)
        summary = json.loads((target / "summary.json").read_text())
        out[name] = {g: {k: v for k, v in summary[g].items() if not isinstance(v, list)}
                     for g in ("drag", "network", "friction", "zones", "cone", "bed")}
        if name == "fast":
            docs = ROOT / "docs/figures/analysis"
            docs.mkdir(parents=True, exist_ok=True)
            for png in sorted(target.glob("*.png")):
                img = Image.open(png)
                if img.width > 1400:
                    img = img.resize((1400, round(img.height * 1400 / img.width)),
                                     Image.LANCZOS)
                img.save(docs / png.name, optimize=True)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
