"""The stiffness study's table, figures and shipped verdicts (docs/validation.md).

Runs of benchmarks/convergence.toml (and, optionally, other sweeps of the same system at
the study's levels, such as the 10 `fast` beds of benchmarks/ensemble_fast.toml) go in;
out come the ensemble over levels with its figures and convergence.json (--out), the
table between the markers of docs/validation.md (--docs), and the verdicts that flag
unconverged numbers in every report (--ship). A study still running gives provisional
verdicts and says so.

    intrudem sweep benchmarks/convergence.toml --out runs/convergence --longest-first
    .venv/bin/python benchmarks/convergence_table.py runs/convergence runs/ensemble-fast
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import replace_block  # noqa: E402

from intrudem.study.convergence import GROUPS, NO_DIFFERENCE, Convergence  # noqa: E402

BEGIN, END = "<!-- convergence-table -->", "<!-- /convergence-table -->"
FILLING = "<!-- filling-table -->", "<!-- /filling-table -->"
COST = "<!-- convergence-cost -->", "<!-- /convergence-cost -->"


def cost_table(folders: list[Path]) -> str:
    """Wall time per level, from the run files' own records (stepping, recording and
    writing, summed over the run's resumed segments) and the beds' (filling and
    stiffening), over the finished members of `folders` (sweeps or their archives); and
    the whole study's core-hours."""
    from intrudem.study.members import read_members
    from intrudem.study.members import wall_time

    levels: dict[tuple, list] = {}
    for folder in folders:
        done, _, _ = read_members(folder)
        for m in done:
            pull, bed = wall_time(m.series)
            step = m.series["step"].values
            steps = float(step[-1] - step[0])
            key = (m.config.law.kn, m.config.fill_law.kn)
            levels.setdefault(key, []).append((pull, bed, steps))
    lines = ["| k_n [N/m] | filled at [N/m] | runs | pull-off [min] | filling + "
             "stiffening [min] | steps | steps/s |", "|---|---|---|---|---|---|---|"]
    total = 0.0
    for (kn, fill), rows in sorted(levels.items()):
        pull, bed, steps = (sum(r[i] for r in rows) / len(rows) for i in range(3))
        total += sum(r[0] + r[1] for r in rows)
        lines.append(f"| {kn:.3g} | {fill:.3g} | {len(rows)} | {pull / 60:.0f} | "
                     f"{bed / 60:.1f} | {steps:.3g} | {steps / pull:,.0f} |")
    return ("\n".join(lines) + f"\n\nThe finished runs above took **{total / 3600:.1f} "
            "core-hours** in all (one thread each, two runs side by side on the two "
            "cores).\n")


def filling_table(result, folder: Path) -> str:
    """The beds filled directly at their k_n (benchmarks/convergence_direct.toml) against
    the study's bed of the same seed and level, filled softly and stiffened: the beds'
    height, clogs, packing and filling time, then, once both pull-offs are finished,
    each number, the difference and z = difference / (sqrt 2 x the std over the level's
    beds), the difference two beds show by chance being about sqrt 2 std."""
    from intrudem.study.members import read_members
    from intrudem.report.html import UNIT_SHOWN, number
    from intrudem.io.bed import Bed
    from intrudem.report.numbers import study_numbers
    from intrudem.config.sweep import from_manifest

    ds = result.ensemble.dataset
    study = Path(ds.attrs["source"].split(", ")[0])
    done = {m.name: m for m in read_members(folder)[0]}
    out = []
    study_members = from_manifest(study).members  # read once, not per direct member
    for m in from_manifest(folder).members:
        kn = m.config.law.kn
        twin = next((t for t in study_members
                     if t.seed == m.seed and t.config.law.kn == kn), None)
        beds = [folder / m.name / "bed.h5"] + ([study / twin.name / "bed.h5"] if twin else [])
        if twin is None or not all(b.exists() for b in beds):
            out.append(f"_{m.name}: no bed of seed {m.seed} at {kn:.3g} N/m on both sides "
                       "yet._\n")
            continue
        direct, soft = Bed(beds[0]), Bed(beds[1])
        width = m.config.cell.width
        out += [f"Seed {m.seed} at k_n = {kn:.3g} N/m: filled softly and stiffened "
                f"({twin.name}) against filled directly ({m.name}).\n",
                "| bed | height [mm] | clogs cleared | packing (disk area / W h) | "
                "filling [min] |", "|---|---|---|---|---|"]
        for label, bed in (("stiffened", soft), ("direct", direct)):
            area = float(np.sum(np.pi * bed.state.diameter ** 2 / 4))
            out.append(f"| {label} | {bed.bed_height * 1e3:.2f} | {bed.clogs} | "
                       f"{area / (width * bed.bed_height):.4f} | {bed.wall_time / 60:.1f} |")
        out.append("")
        p = result.levels.index(kn) if kn in result.levels else None
        k = [i for i, (s, q) in enumerate(zip(ds.seed.values, ds.member_point.values))
             if s == m.seed and q == p]
        if m.name not in done or not k:
            out.append("_The pull-offs of both beds are not finished yet._\n")
            continue
        numbers = {r["quantity"]: r["value"] for r in study_numbers(done[m.name].summary)}
        out += ["| quantity | unit | stiffened | direct | difference | z |",
                "|---|---|---|---|---|---|"]
        for j, q in enumerate(str(x) for x in ds.quantity.values):
            a, b = ds.value.values[k[0], j], numbers.get(q)
            b = float("nan") if b is None else float(b)
            std = ds["std"].values[p, j]
            z = (b - a) / (2 ** 0.5 * std) if std > 0 else float("nan")
            unit = str(ds.unit.values[j])
            out.append(f"| {q.replace('|', chr(92) + '|')} | {UNIT_SHOWN.get(unit, unit)} | "
                       f"{number(a)} | {number(b)} | {number(b - a, 2)} | "
                       f"{'' if z != z else f'{z:+.1f}'} |")
        out.append("")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="sweep folders of the study")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "_runs" / "convergence",
                    help="every file of the result (ensemble.html and SVG included)")
    ap.add_argument("--figures", type=Path, default=ROOT / "docs" / "convergence",
                    help="the PNG figures and the JSON/NetCDF tables, for the docs")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "validation.md")
    ap.add_argument("--ship", type=Path,
                    default=ROOT / "src" / "intrudem" / "data" / "convergence.json")
    ap.add_argument("--performance", type=Path, default=ROOT / "docs" / "performance.md",
                    help="the file whose cost table is replaced")
    ap.add_argument("--tolerance", type=float, default=0.1)
    ap.add_argument("--direct", type=Path, default=None,
                    help="the sweep of benchmarks/convergence_direct.toml")
    args = ap.parse_args()

    result = Convergence(tolerance=args.tolerance).compute(args.folders)
    paths = result.write(args.out)
    args.figures.mkdir(parents=True, exist_ok=True)
    for p in paths:
        if p.suffix in (".png", ".json", ".nc"):
            shutil.copyfile(p, args.figures / p.name)
    verdicts = result.verdicts()
    verdicts["source"] = "benchmarks/convergence.toml"  # not this machine's run folders
    args.ship.parent.mkdir(parents=True, exist_ok=True)
    args.ship.write_text(json.dumps(verdicts, indent=1) + "\n")

    waiting = result.ensemble.waiting
    state = (f"all {sum(result.beds())} members finished" if not waiting else
             f"**provisional**: {sum(result.beds())} members finished, {len(waiting)} "
             f"still running ({', '.join(waiting)})")
    reference = result.levels[result.reference] if result.has_reference else None

    def softest(level):
        if level is None:
            return "none yet"
        if level == reference:  # the reference agrees with itself: nothing softer does
            return f"none softer than the reference, {reference:.3g} N/m"
        return f"{level:.3g} N/m"

    def alone(level):  # nothing "not converged" at that level (stiffer ones aside)
        return "none" if level is None else f"{level:.3g} N/m"

    converged = result.cheapest_by_group()
    undisputed = result.cheapest_by_group(accept=NO_DIFFERENCE, stiffer=False)
    groups = "\n".join(f"| {g} | {', '.join(q).replace('|', chr(92) + '|')} | "
                       f"{softest(converged[g])} | {alone(undisputed[g])} |"
                       for g, q in GROUPS.items())
    body = (f"_Generated by `benchmarks/convergence_table.py` from "
            f"{', '.join(f.name for f in args.folders)}; {state}; tolerance "
            f"{100 * args.tolerance:g} %; 95 % Student t intervals over beds; differences "
            "paired seed by seed (the additive model bed + level) where a level shares 2 "
            "or more with the reference._\n\n"
            f"{result.markdown()}\n"
            "Per group of numbers: the softest level at which all are converged (at that "
            "level and every stiffer one), and the softest at which none is \"not "
            "converged\" (each converged, or within its interval of the reference):\n\n"
            "| group | numbers | converged from | none not converged at |\n"
            "|---|---|---|---|\n"
            f"{groups}\n\n"
            "The drag force, the cone, the zones and the friction mobilisation "
            "(`convergence.KEY_NUMBERS`) are all converged from "
            f"**{softest(result.cheapest())}**; the level for `fast` "
            "(`ConvergenceResult.fast_level`): "
            f"**{alone(result.fast_level())}**.\n")
    text = replace_block(args.docs.read_text(), BEGIN, END, body)
    if args.direct is not None:
        text = replace_block(text, *FILLING, filling_table(result, args.direct))
    args.docs.write_text(text)
    perf = args.performance
    timed = [f for f in args.folders if (f / "sweep.json").exists()
             and "convergence" in json.loads((f / "sweep.json").read_text())["source"]]
    perf.write_text(replace_block(perf.read_text(), *COST, cost_table(
        timed + ([args.direct] if args.direct else []))))
    print(f"{len(paths)} files in {args.out}, figures in {args.figures}; table in "
          f"{args.docs}; verdicts in "
          f"{args.ship}; {state}")


if __name__ == "__main__":
    main()
