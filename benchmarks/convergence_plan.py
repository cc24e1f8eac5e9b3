"""The next piece of the stiffness study (docs/validation.md): the members of
benchmarks/convergence.toml not yet in the archive, packed onto the cores so that every
one finishes within the wall minutes a core may run (`--minutes`), and the `intrudem
sweep --only` command that runs them. A member's wall time is a + b x its cost (disks x
steps per metre, `Member.cost`), fitted to the archived members' pull-off and bed times,
plus its report.

    .venv/bin/python benchmarks/convergence_plan.py --minutes 165
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.sweep import load_sweep  # noqa: E402
from intrudem.study.archive import archived  # noqa: E402

# before two levels are archived: the wall minutes of pull-off and bed on 2026-12-15
# (docs/performance.md; one thread, the other core busy) were a + b x steps, 29.7 min at
# 3e6 N/m (2.42e7 steps) and 158.2 min at 1.92e8 N/m (1.94e8 steps): a constant per
# member (the bed, and the neighbour-list rebuilds, which go with the travel) and a cost
# per step. As fractions of the stiffest member's: a = 11.4 min, b = 146.8 min
FIRST = (11.4, 146.8)  # [min], [min per the stiffest member's cost]
REPORT = 2.0  # [min] a whole pull-off's report, with margin (docs/performance.md)
# a two-thread run alone against a one-thread run beside another: 1.44-1.55 times a lone
# one-thread run (bench_engine.py), which runs 2 / 1.75 times one beside another: 1.65 to
# 1.77; 1.6 with margin. For a member that fits no core's minutes on one thread
TWO_THREADS = 1.6


def member_minutes(members, archive: Path) -> dict[str, float]:
    """Estimated wall minutes of each member, pull-off, bed and report: a + b x cost,
    fitted to the archived members once they span two levels."""
    import numpy as np

    from intrudem.study.members import read_members
    from intrudem.study.members import wall_time

    stiffest = max(m.cost for m in members)
    x = {m.name: m.cost / stiffest for m in members}
    seen = []
    if (archive / "sweep.json").is_file():
        for m in read_members(archive)[0]:
            pull, bed = wall_time(m.series)
            seen.append((x[m.name], (pull + np.nan_to_num(bed)) / 60))
    if len({round(c, 9) for c, _ in seen}) >= 2:
        b, a = np.polyfit(*zip(*seen), 1)
    else:
        a, b = FIRST
    return {name: a + b * c + REPORT for name, c in x.items()}


def pack(minutes: dict[str, float], cores: int, budget: float):
    """First fit, costliest first: [[member, ...] per core], members left over."""
    cores_ = [[] for _ in range(cores)]
    load = [0.0] * cores
    left = []
    for name in sorted(minutes, key=lambda n: -minutes[n]):
        k = next((i for i in range(cores) if load[i] + minutes[name] <= budget), None)
        if k is None:
            left.append(name)
        else:
            cores_[k].append(name)
            load[k] += minutes[name]
    return cores_, load, left


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", type=Path, default=ROOT / "benchmarks" / "convergence.toml")
    ap.add_argument("--archive", type=Path,
                    default=ROOT / "docs" / "convergence" / "archive" / "convergence")
    ap.add_argument("--out", default="runs/convergence", help="the sweep's folder")
    ap.add_argument("--minutes", type=float, default=165.0,
                    help="wall minutes each core may run now")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()

    members = load_sweep(args.sweep).members
    done = archived(args.archive)
    todo = [m for m in members if m.name not in done]
    if not todo:
        print(f"every member of {args.sweep.name} is archived in {args.archive}")
        return
    minutes = member_minutes(members, args.archive)
    per_core, load, left = pack({m.name: minutes[m.name] for m in todo}, args.cores,
                                args.minutes)
    for k, (names, total) in enumerate(zip(per_core, load)):
        print(f"core {k + 1}: {', '.join(f'{n} ({minutes[n]:.0f} min)' for n in names)}"
              f" -- {total:.0f} min")
    if left:
        print(f"later: {', '.join(left)}")
    sweep = args.sweep.relative_to(ROOT)
    archive = (args.archive.relative_to(ROOT) if args.archive.is_relative_to(ROOT)
               else args.archive)
    chosen = [n for names in per_core for n in names]
    if chosen:
        only = " ".join(f"--only '{n}'" for n in chosen)
        print(f"\nINTRUDEM_PROGRESS_EVERY=600 nohup .venv/bin/intrudem sweep {sweep} --out "
              f"{args.out} --workers {args.cores} --longest-first {only} > {args.out}.log "
              "2>&1 &")
    else:
        print(f"no member fits in {args.minutes:g} min on one thread")
    # a member too long for one core: alone on two threads, one per piece
    alone = [n for n in left if minutes[n] / TWO_THREADS <= args.minutes]
    if alone and args.cores == 2:
        n = alone[0]
        print(f"\n{'or' if chosen else 'instead'}, {n} alone with 2 threads, about "
              f"{minutes[n] / TWO_THREADS:.0f} min (then the rest):\n"
              f"INTRUDEM_PROGRESS_EVERY=600 nohup .venv/bin/intrudem sweep {sweep} --out "
              f"{args.out} --workers 1 --threads-per-run 2 --only '{n}' > {args.out}.log "
              "2>&1 &")
    print(f"# when they are done:\n.venv/bin/intrudem archive {args.out} --out {archive}")


if __name__ == "__main__":
    main()
