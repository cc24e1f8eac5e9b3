"""The next piece of the stiffness study (docs/validation.md): the members of
benchmarks/convergence.toml not yet in the archive, packed onto the cores so that every
one finishes within one working session, and the `intrudem sweep --only` command that
runs them. A member's cost is its disks x steps per metre (`Member.cost`) times the rate
measured on the archived members (pull-off and bed wall time), plus its report.

    .venv/bin/python benchmarks/convergence_plan.py --minutes 165
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.sweep import load_sweep  # noqa: E402

# the rate before anything is archived: 154 min of pull-off and 4 min of bed for the
# 1.92e8 N/m members on 2026-12-15 (docs/performance.md), one thread, the other core busy
FIRST_RATE = (154 + 4) / 60 * 3600  # [s] of a member of cost 1.92e8 N/m's, scaled below
REPORT = 120.0  # [s] a whole pull-off's report, with margin (docs/performance.md)


def member_minutes(members, archive: Path) -> dict[str, float]:
    """Estimated wall minutes of each member, pull-off, bed and report."""
    from intrudem.ensemble import read_members
    from intrudem.sweep.archive import member_series

    cost = {m.name: m.cost for m in members}
    rates = []
    if (archive / "sweep.json").is_file():
        for m in read_members(archive)[0]:
            ts = member_series(archive / m.name)
            wall = sum(v for k, v in ts.attrs.items() if k.startswith("wall_time_"))
            rates.append((wall + ts.attrs.get("bed_wall_time", 0.0)) / cost[m.name])
    stiffest = max(members, key=lambda m: m.cost)
    rate = statistics.median(rates) if rates else FIRST_RATE / stiffest.cost
    return {name: (c * rate + REPORT) / 60 for name, c in cost.items()}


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
                    help="wall minutes each core may run this session")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()

    members = load_sweep(args.sweep).members
    done = {p.parent.parent.name for p in args.archive.glob("*/report/summary.json")}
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
        print(f"later sessions: {', '.join(left)}")
    chosen = [n for names in per_core for n in names]
    if not chosen:
        print(f"no member fits in {args.minutes:g} min")
        return
    only = " ".join(f"--only '{n}'" for n in chosen)
    print(f"\nINTRUDEM_PROGRESS_EVERY=600 nohup .venv/bin/intrudem sweep "
          f"{args.sweep.relative_to(ROOT)} --out {args.out} --workers {args.cores} "
          f"--longest-first {only} > {args.out}.log 2>&1 &\n"
          f"# when they are done:\n.venv/bin/intrudem archive {args.out} --out "
          f"{args.archive.relative_to(ROOT) if args.archive.is_relative_to(ROOT) else args.archive}")


if __name__ == "__main__":
    main()
