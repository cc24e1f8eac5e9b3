"""The ensemble table of docs/ensembles.md from `intrudem ensemble`'s ensemble.json, with
single runs beside it (another stiffness, another code version) placed in the beds'
spread.

    .venv/bin/python benchmarks/ensemble_docs.py runs/ensemble-fast/ensemble/ensemble.json \
        --compare stiff=docs/stiff_2026-12-15_summary.json
    .venv/bin/python benchmarks/ensemble_docs.py cohesion/ensemble/ensemble.json --across

For each headline number: the mean over beds with its confidence interval, the standard
deviation over beds, their count; and for each --compare NAME=summary.json, that run's
value and z = (value - mean) / (std sqrt(1 + 1/n)): how far a single bed drawn from the
ensemble would typically lie (|z| > 2: outside the beds' 95 % spread, a real difference).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.report.html import number as _g  # noqa: E402


def table(ensemble: dict, compare: dict[str, dict], point: int = 0) -> str:
    numbers = ensemble["points"][point]["numbers"]
    heads = {name: {r["quantity"]: r["value"] for r in s["headline"]}
             for name, s in compare.items()}
    conf = f"{100 * ensemble['confidence']:g} %"
    cols = ["quantity", "unit", "mean", f"{conf} interval", "std over beds", "beds"]
    for name in compare:
        cols += [name, f"z ({name})"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in numbers:
        row = [r["quantity"], r["unit"], _g(r["mean"]),
               f"{_g(r['ci_low'])} to {_g(r['ci_high'])}", _g(r["std"], 2), str(r["n"])]
        for name in compare:
            v = heads[name].get(r["quantity"])
            z = None
            if v is not None and r["std"] and r["n"] > 1:
                z = (v - r["mean"]) / (r["std"] * math.sqrt(1 + 1 / r["n"]))
            row += [_g(v), ("**" + _g(z, 2) + "**") if z is not None and abs(z) > 2
                    else _g(z, 2)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def across_points(ensemble: dict, quantities: list[str] | None = None) -> str:
    """One row per headline number, one column per point of the sweep (its swept
    values): the mean over beds and, below it, the confidence interval."""
    points = ensemble["points"]
    conf = f"{100 * ensemble['confidence']:g} %"
    heads = [", ".join(f"{k.split('.')[-1]} = {v:g}" for k, v in p["values"].items())
             for p in points]
    lines = [f"| quantity | unit | {' | '.join(heads)} |",
             "|" + "---|" * (len(points) + 2)]
    rows = {r["quantity"]: r["unit"] for r in points[0]["numbers"]}
    for q in quantities or list(rows):
        cells = []
        for p in points:
            r = next((r for r in p["numbers"] if r["quantity"] == q), None)
            cells.append("-" if r is None or r["n"] == 0 else
                         f"{_g(r['mean'])} ({_g(r['ci_low'])} to {_g(r['ci_high'])}; "
                         f"{r['n']})")
        lines.append(f"| {q} | {rows.get(q, '')} | {' | '.join(cells)} |")
    return (f"Each cell: the mean over beds ({conf} interval; beds).\n\n"
            + "\n".join(lines))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ensemble", type=Path)
    ap.add_argument("--compare", action="append", default=[],
                    help="NAME=summary.json of a single run")
    ap.add_argument("--point", type=int, default=0)
    ap.add_argument("--across", action="store_true",
                    help="one column per point of the sweep instead")
    ap.add_argument("--quantity", action="append", default=None,
                    help="with --across: the rows (default all)")
    a = ap.parse_args(argv)
    ensemble = json.loads(a.ensemble.read_text())
    if a.across:
        print(across_points(ensemble, a.quantity))
        return 0
    compare = {}
    for item in a.compare:
        name, _, path = item.partition("=")
        compare[name] = json.loads(Path(path).read_text())
    print(table(ensemble, compare, a.point))
    return 0


if __name__ == "__main__":
    sys.exit(main())
