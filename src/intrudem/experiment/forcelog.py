"""The force sensor's log: a CSV whose header names each column with its unit, e.g.

    time [s],force [N],position [m]
    0.000,1.532,0.0
    0.001,1.529,0.0

`time` and `force` are required, `position` (the rod's displacement, upward) optional.
Units are converted to SI on reading (docs/experiments.md, "The force log"). A missing or
unknown column, a column without its unit, an empty or non-numeric cell, a time that
does not increase and a force beyond the sensor's range are each one IntrudemError naming
the file and the line.
"""
from __future__ import annotations

import csv
import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from ..errors import IntrudemError

# quantity -> {unit: factor to SI}
UNITS = {"time": {"s": 1.0, "ms": 1e-3},
         "force": {"N": 1.0, "mN": 1e-3, "daN": 10.0, "kN": 1e3},
         "position": {"m": 1.0, "mm": 1e-3}}
REQUIRED = ("time", "force")
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z_ ]*?)\s*\[\s*([^\]]+?)\s*\]\s*$")


@dataclasses.dataclass
class ForceLog:
    """A force log in SI: time (n,) [s], force (n,) [N] as measured (no tare),
    position (n,) [m] or None; path: the file."""
    path: Path
    time: np.ndarray
    force: np.ndarray
    position: np.ndarray | None


def _columns(path: Path, header: list[str]) -> dict[str, tuple[int, float]]:
    """quantity -> (column index, factor to SI) from the header row."""
    found = {}
    for k, name in enumerate(header):
        m = _HEADER.match(name)
        if m is None:
            bare = name.strip()
            if bare.lower() in UNITS:
                raise IntrudemError(f"{path}: line 1: column '{bare}' has no unit; write it "
                                    f"as '{bare} [{next(iter(UNITS[bare.lower()]))}]'")
            raise IntrudemError(f"{path}: line 1: column {name!r} is not 'name [unit]'; "
                                f"known names: {', '.join(UNITS)}")
        quantity, unit = m.group(1).strip().lower(), m.group(2)
        if quantity not in UNITS:
            raise IntrudemError(f"{path}: line 1: unknown column {name.strip()!r}; known "
                                f"names: {', '.join(UNITS)}")
        if unit not in UNITS[quantity]:
            raise IntrudemError(f"{path}: line 1: unit [{unit}] of '{quantity}' is not one "
                                f"of {', '.join(UNITS[quantity])}")
        if quantity in found:
            raise IntrudemError(f"{path}: line 1: column '{quantity}' appears twice")
        found[quantity] = (k, UNITS[quantity][unit])
    for quantity in REQUIRED:
        if quantity not in found:
            raise IntrudemError(f"{path}: line 1: no '{quantity}' column (want "
                                f"'{quantity} [{next(iter(UNITS[quantity]))}]')")
    return found


def read_force_log(path, force_range: float | None = None) -> ForceLog:
    """Read and check a force log; `force_range` [N]: the sensor's range, a larger
    |force| is an error (a saturated or mis-scaled sensor)."""
    path = Path(path)
    if not path.is_file():
        raise IntrudemError(f"{path}: no such force log")
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise IntrudemError(f"{path}: cannot read the CSV ({err})") from None
    if not rows:
        raise IntrudemError(f"{path}: empty file")
    columns = _columns(path, rows[0])
    data = rows[1:]
    if len(data) < 2:
        raise IntrudemError(f"{path}: fewer than two samples")
    values = {q: np.empty(len(data)) for q in columns}
    for n, row in enumerate(data):
        line = n + 2
        if len(row) != len(rows[0]):
            raise IntrudemError(f"{path}: line {line}: {len(row)} cells, the header has "
                                f"{len(rows[0])}")
        for q, (k, factor) in columns.items():
            try:
                v = float(row[k])
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise IntrudemError(f"{path}: line {line}: {q} {row[k].strip()!r} is not a "
                                    "finite number")
            values[q][n] = v * factor
    t = values["time"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        n = int(bad[0]) + 1
        raise IntrudemError(f"{path}: line {n + 2}: time {t[n]:.6g} s does not increase "
                            f"(the line before has {t[n - 1]:.6g} s)")
    if force_range is not None:
        over = np.flatnonzero(np.abs(values["force"]) > force_range)
        if over.size:
            n = int(over[0])
            raise IntrudemError(f"{path}: line {n + 2}: force {values['force'][n]:.6g} N is "
                                f"beyond the sensor's range of {force_range:g} N")
    return ForceLog(path, t, values["force"], values.get("position"))


def write_force_log(path, time, force, position=None) -> None:
    """A force log in SI with the header `time [s],force [N][,position [m]]`."""
    cols = [np.asarray(time, float), np.asarray(force, float)]
    header = ["time [s]", "force [N]"]
    if position is not None:
        cols.append(np.asarray(position, float))
        header.append("position [m]")
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(zip(*(("%.9g" % v for v in c) for c in cols)))
