"""The packing of a bed filled wet against the same bed filled dry (docs/cohesion.md,
"The choices"): a preset's bed (default `cohesive`: the `fast` bed, hopper filling)
prepared with `capillary.wetting = "filling"` and dry, seed by seed, and each bed's
solid fraction in a band away from the floor and the surface. Writes a JSON (--out)
and prints the table.

    .venv/bin/python benchmarks/wet_packing.py --preset quick --out quick.json  # 15 s
    .venv/bin/python benchmarks/wet_packing.py --seeds 1 2

`quick`'s rained bed takes seconds. `cohesive`'s hopper filling wet costs far more than
dry: on a core shared with two other runs, seed 1's wet filling had not finished after
38 min of CPU time.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.config.schema import preset  # noqa: E402
from intrudem.scenarios.fill import prepare  # noqa: E402

BAND = 8e-3  # [m]: the band starts this far above the floor and ends this far below the surface


def band_solid_fraction(position, radius, width: float, surface: float) -> float:
    """The disks' area [m^2] whose centres lie between BAND above the floor and BAND
    below the free surface, over the cell's width times that band [1]."""
    y = position[:, 1]
    inside = (y > BAND) & (y < surface - BAND)
    return float(np.sum(math.pi * radius[inside] ** 2) / (width * (surface - 2 * BAND)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="cohesive", help="the bed: a preset's")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--bond-number", type=float, default=1.0)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "cohesion" / "wet_packing.json")
    args = ap.parse_args()
    base = preset(args.preset).replace({"capillary.bond_number": args.bond_number})
    rows = []
    for seed in args.seeds:
        row = {"seed": seed}
        for name, cfg in (("dry", base.replace({"seed": seed, "capillary.bond_number": 0.0})),
                          ("filled wet", base.replace({"seed": seed,
                                                       "capillary.wetting": "filling"}))):
            sim, rep = prepare(cfg)
            row[f"{name}: solid fraction [1]"] = band_solid_fraction(
                sim.position, sim.radius, cfg.cell.width, rep.bed_height)
            row[f"{name}: free surface [m]"] = rep.bed_height
            row[f"{name}: wall time [s]"] = rep.wall_time
            print(seed, name, row[f"{name}: solid fraction [1]"], rep.bed_height, flush=True)
        rows.append(row)
    out = {"preset": args.preset, "bond_number [-]": args.bond_number,
           "band [m]": BAND, "beds": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"| seed | dry | filled wet at Bo = {args.bond_number:g} |\n|---|---|---|")
    for r in rows:
        print(f"| {r['seed']} | {r['dry: solid fraction [1]']:.4f} | "
              f"{r['filled wet: solid fraction [1]']:.4f} |")


if __name__ == "__main__":
    main()
