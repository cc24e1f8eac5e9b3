"""The stick-slip numbers against the spring's stiffness, from the members of a sweep
over pulloff.spring_stiffness (benchmarks/stick_slip_stiffness.toml) once their reports
are written: docs/bodies/stick_slip_against_k.png and a Markdown table on stdout.

    .venv/bin/python benchmarks/stick_slip_figure.py runs/stick-slip-k
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.plots.common import figure, save  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="the sweep's folder")
    ap.add_argument("--out", type=Path, default=ROOT / "docs/bodies/stick_slip_against_k")
    args = ap.parse_args()
    rows = []
    for summary in sorted(args.folder.glob("*/report/summary.json")):
        g = json.loads(summary.read_text()).get("stick_slip")
        if g:
            rows.append(g)
    if not rows:
        sys.exit(f"{args.folder}: no member with a stick-slip report")
    rows.sort(key=lambda g: g["stiffness"])
    k = [g["stiffness"] for g in rows]
    panels = (("slips", "slips", "count"), ("stick_fraction", "time stuck", "1"),
              ("period", "period", "s"), ("size_mean", "mean slip size", "N/m"))
    fig = figure(figsize=(9, 2.6))
    for ax, (key, title, unit) in zip(fig.subplots(1, 4), panels):
        ax.semilogx(k, [g[key] if g[key] is not None else float("nan") for g in rows],
                    "o-", color="#1f4e79")
        ax.set_xlim(min(k) / 1.5, max(k) * 1.5)  # the same axis in every panel
        ax.set_title(f"{title} [{unit}]", fontsize=9)
        ax.set_xlabel("K [N/m^2]")
    save(fig, args.out)
    print("| K [N/m^2] | slips | time stuck | period [s] | mean slip [N/m] | largest [N/m] "
          "| mean spring force [N/m] | regime |")
    print("|---|---|---|---|---|---|---|---|")
    for g in rows:
        period = "-" if g["period"] is None else f"{g['period']:.2f}"
        print(f"| {g['stiffness']:g} | {g['slips']} | {g['stick_fraction']:.2f} | {period} "
              f"| {g['size_mean']:.1f} | {max(g['events']['size']):.1f} "
              f"| {g['mean_force']:.1f} | {g['regime']} |")


if __name__ == "__main__":
    main()
