"""The members of a study: what the statistics need of each finished run of a sweep, read
from its run folder or from the sweep's archive (study.archive), and the archive's
per-member time series (timeseries.nc)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import xarray as xr

from ..config.schema import load
from ..config.sweep import MANIFEST, from_manifest, matches
from ..errors import IntrudemError
from ..io.files import is_run_folder
from ..io.runfile import open_run

SERIES = "timeseries.nc"
COLUMNS = ("step", "intruder_height", "drag_force")


@dataclasses.dataclass
class MemberData:
    """A finished member: its name, seed, swept values, its report's summary, its drag
    force (intruder height H [m], F [N/m]), its configuration and its time series
    (`member_series`, with the wall times)."""
    name: str
    seed: int
    values: dict[str, Any]
    summary: dict
    height: np.ndarray
    drag_force: np.ndarray
    config: Any = None
    series: Any = None


def read_members(folder: Path) -> tuple[list[MemberData], list[str], list[str]]:
    """(finished members, names of the unfinished ones, swept keys) of a sweep folder
    (its sweep.json), of a sweep's archive (`intrudem archive`), or of any folder of run
    folders (no swept keys)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise IntrudemError(f"{folder}: no such folder")
    if (folder / MANIFEST).exists():
        sweep = from_manifest(folder)
        listed = [(m.name, m.seed, m.values) for m in sweep.members]
        keys = sweep.keys
    else:
        listed, keys = [], []
        for sub in sorted(p for p in folder.iterdir() if is_run_folder(p)):
            listed.append((sub.name, load(sub / "config.toml").seed, {}))
    if not listed:
        raise IntrudemError(f"{folder}: no sweep.json and no run folders in it")
    done, waiting = [], []
    for name, seed, values in listed:
        path = folder / name / "report" / "summary.json"
        try:
            summary = json.loads(path.read_text())
        except (OSError, ValueError):
            waiting.append(name)
            continue
        if summary.get("run", {}).get("status") != "complete":
            waiting.append(name)
            continue
        ts = member_series(folder / name)
        h, f = ts["intruder_height"].values, ts["drag_force"].values
        done.append(MemberData(name, seed, values, summary, h, f,
                               load(folder / name / "config.toml"), ts))
    return done, waiting, keys


def wall_time(ts) -> tuple[float, float]:
    """(pull-off, bed) wall time [s] of a member's series (`member_series`): the run's
    stepping, recording and writing summed over its resumed segments, and the bed's
    filling and stiffening (NaN when unknown)."""
    pulloff = sum(float(v) for k, v in ts.attrs.items() if k.startswith("wall_time_"))
    return pulloff, float(ts.attrs.get("bed_wall_time", float("nan")))


def member_series(run_folder: Path):
    """The time series of a member (xarray Dataset with at least intruder_height [m] and
    drag_force [N/m], attributes wall_time_* [s] and, when known, bed_wall_time [s]):
    from its run file, or from the archive's timeseries.nc when there is no run file."""
    run_folder = Path(run_folder)
    if (run_folder / SERIES).is_file() and not (run_folder / "run.h5").is_file():
        with xr.open_dataset(run_folder / SERIES, engine="h5netcdf") as ds:
            return ds.load()
    with open_run(run_folder) as r:
        ts = r.timeseries[[c for c in COLUMNS if c in r.timeseries]].load()
        ts.attrs = {k: float(v) for k, v in r.attrs.items() if k.startswith("wall_time_")}
    bed = run_folder / "bed.h5"
    if bed.is_file():
        with h5py.File(bed, "r") as f:
            ts.attrs["bed_wall_time"] = float(f.attrs["wall_time"])
    return ts


def signature(cfg, varied=()) -> dict[str, Any]:
    """The configuration as flat keys without what pooled members may differ in: the
    seed, the threads and the `varied` keys (a study's swept keys)."""
    flat = cfg.flat()
    for k in ("seed", "time.threads", *varied):
        flat.pop(k, None)
    return flat


def pool(folders, point, signature_of, varies: str, only: list[str] | None = None):
    """The finished members of several folders (sweeps, archives, folders of run folders)
    as one study. point(config, values) -> {key: value}: the member's point (its values
    in the pooled study); signature_of(config) -> flat keys: what must agree between every
    pair of pooled members (varies: what the signature leaves out, for the error). only:
    shell-style patterns of the names kept (finished, waiting or listed), before any
    check; None: all. A seed already counted at its point counts once (its runs are
    bit-identical); a name already taken gets its folder's name in front. Returns
    (members, with values = point; names waiting, those unfinished everywhere, once each;
    names left out as duplicates; the points, listed by the manifests or finished, in
    order)."""
    def kept(name):
        return not only or matches(name, only)

    members, pooled, seen, listed_points, unfinished = [], [], {}, [], []
    reference, names = None, set()
    for folder in map(Path, folders):
        done, wait, _ = read_members(folder)
        done, wait = [m for m in done if kept(m.name)], [w for w in wait if kept(w)]
        listed = {}
        if (folder / MANIFEST).exists():
            listed = {m.name: (_key(point(m.config, m.values)), m.seed)
                      for m in from_manifest(folder).members if kept(m.name)}
            for p, _ in listed.values():
                if p not in listed_points:
                    listed_points.append(p)
        unfinished += [(f"{folder.name}/{w}", listed.get(w)) for w in wait]
        for m in done:
            sig = signature_of(m.config)
            if reference is None:
                reference = (f"{folder.name}/{m.name}", sig)
            elif sig != reference[1]:
                key = next(k for k in sorted(set(sig) | set(reference[1]))
                           if sig.get(k) != reference[1].get(k))
                raise IntrudemError(
                    f"{folder.name}/{m.name} differs from {reference[0]} in {key} "
                    f"({sig.get(key)!r} against {reference[1].get(key)!r}); members are "
                    f"pooled only where they differ in {varies}")
            values = point(m.config, m.values)
            at = (_key(values), m.seed)
            if at in seen:
                pooled.append(f"{folder.name}/{m.name} (as {seen[at]})")
                continue
            seen[at] = f"{folder.name}/{m.name}"
            if at[0] not in listed_points:
                listed_points.append(at[0])
            name = m.name if m.name not in names else f"{folder.name}/{m.name}"
            names.add(name)
            members.append(dataclasses.replace(m, name=name, values=values))
    waiting, named = [], set()
    for name, at in unfinished:  # once each, however many folders list it
        if at not in seen and (at is None or at not in named):
            waiting.append(name)
            named.add(at)
    return members, waiting, pooled, [dict(p) for p in listed_points]


def _key(values: dict) -> tuple:
    """A point's values as a hashable key (sorted (key, value) pairs)."""
    return tuple(sorted(values.items()))
