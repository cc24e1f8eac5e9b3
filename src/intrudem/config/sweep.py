"""The sweep file and the sweep's manifest: members, their configurations, their beds.

A sweep file names a base configuration, optional overrides and a `[sweep]` table:

    base = "fast"                # a preset, or a configuration file relative to this file
    seed = 1                     # overrides of the base, as in a configuration file
    [sweep]
    seeds = 8                    # beds with seeds seed, seed + 1, ... (or a list)
    "pulloff.velocity" = [6e-4, 1.2e-3]   # dotted keys with lists of values
    mode = "product"             # or "zip": the lists side by side

`load_sweep` validates it and every member's configuration. Members that differ only in
keys that do not touch the bed share it (`Member.bed`).
"""
from __future__ import annotations

import copy
import itertools
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .schema import Config, flatten, from_dict, from_toml, load
from ..errors import IntrudemError
from ..version import __version__, git_commit

MANIFEST = "sweep.json"  # DIR/sweep.json: the sweep's members, written at its start
BEDS = "beds"  # DIR/beds/NAME.h5: the beds shared by members
MAX_SEEDS = 10_000  # beds of one sweep: far beyond what a study runs, short of a typo's 1e12


@dataclass(frozen=True)
class Member:
    """One run of a sweep: its folder name under DIR, its seed, its swept values and its
    full configuration; members with the same `bed` share one prepared bed."""
    name: str
    seed: int
    values: dict[str, Any]
    config: Config
    bed: str

    @property
    def cost(self) -> float:
        """The pull-off's relative cost: disks x time steps per metre of travel
        [1/m]; it orders members longest first (`intrudem sweep --longest-first`)."""
        c = self.config
        return c.particles.count / (c.time_step * abs(c.pulloff.velocity))


@dataclass
class Sweep:
    """A validated sweep: the swept keys (file order), the seeds and the members."""
    source: str
    keys: list[str]
    seeds: list[int]
    mode: str
    members: list[Member]
    base: str = ""

    def beds(self) -> dict[str, Member]:
        """Bed name -> the first member that uses it (its configuration makes the bed)."""
        out: dict[str, Member] = {}
        for m in self.members:
            out.setdefault(m.bed, m)
        return out

    def select(self, patterns: list[str] | None) -> "Sweep":
        """The sweep with only the members whose name matches one of the shell-style
        `patterns` (all members when None); IntrudemError for a pattern that matches
        none, naming the members."""
        if not patterns:
            return self
        names = [m.name for m in self.members]
        keep = matching(names, patterns, f" of {self.source} (members: {', '.join(names)})")
        kept = [m for m, k in zip(self.members, keep) if k]
        return Sweep(self.source, self.keys, self.seeds, self.mode, kept, self.base)

    def manifest(self) -> dict[str, Any]:
        return {"format": 1, "intrudem_version": __version__,
                "git_commit": git_commit(), "source": self.source,
                "base": self.base, "keys": self.keys, "seeds": self.seeds,
                "mode": self.mode,
                "members": [{"name": m.name, "seed": m.seed, "values": m.values,
                             "bed": m.bed, "config": m.config.to_toml()}
                            for m in self.members]}


# ---------------------------------------------------------------- the sweep file
def matches(name: str, patterns: list[str]) -> bool:
    """Whether `name` matches one of the shell-style `patterns` (the `--only` of sweep,
    archive and ensemble)."""
    from fnmatch import fnmatchcase

    return any(fnmatchcase(name, p) for p in patterns)


def matching(names: list[str], patterns: list[str], where: str = "") -> list[bool]:
    """For each of `names`, whether it `matches` one of `patterns`; IntrudemError for a
    pattern that matches none ("--only P matches no member" + where)."""
    for p in patterns:
        if not any(matches(n, [p]) for n in names):
            raise IntrudemError(f"--only {p!r} matches no member{where}")
    return [matches(n, patterns) for n in names]


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every member's configuration is validated too.
    IntrudemError with one line on any problem."""
    path = Path(path)
    if not path.is_file():
        raise IntrudemError(f"{path}: no such sweep file")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise IntrudemError(f"{path}: not valid TOML: {err}") from None
    base = data.pop("base", None)
    if not isinstance(base, str):
        raise IntrudemError(f"{path}: give the base configuration, e.g. base = \"fast\" "
                            "(a preset or a file relative to the sweep file)")
    table = data.pop("sweep", None)
    if not isinstance(table, dict):
        raise IntrudemError(f"{path}: no [sweep] table (swept keys and seeds)")
    relative = path.parent / base
    base_cfg = load(relative if relative.is_file() else base)
    start = _merge(base_cfg.model_dump(mode="json"), data)
    # the overrides alone must make a valid configuration (names the bad key)
    start_cfg = from_dict(start, source=f"{path}")
    return _expand(str(path), base, start_cfg, table)


def _expand(source: str, base: str, start: Config, table: dict[str, Any]) -> Sweep:
    table = dict(table)
    seeds = _seeds(source, table.pop("seeds", 1), start.seed)
    mode = table.pop("mode", "product")
    if mode not in ("product", "zip"):
        raise IntrudemError(f"{source}: [sweep] mode = {mode!r}: give \"product\" or "
                            "\"zip\"")
    try:  # {'pulloff': {'velocity': ..}} and {'pulloff.velocity': ..} alike
        swept = flatten(table)
    except IntrudemError as err:
        raise IntrudemError(f"{source}: [sweep] {err}") from None
    fields = flatten(start.model_dump(mode="json"))
    for key, values in swept.items():
        if key == "seed":
            raise IntrudemError(f"{source}: [sweep] seed: sweep beds with seeds = N (or a "
                                "list of seeds)")
        if key not in fields:
            raise IntrudemError(f"{source}: [sweep] unknown key '{key}' (give dotted keys "
                                "of the configuration, e.g. \"pulloff.velocity\")")
        if not isinstance(values, list):
            raise IntrudemError(f"{source}: [sweep] {key}: give a list of values")
        if not values:
            raise IntrudemError(f"{source}: [sweep] {key}: empty list")
    keys = list(swept)
    if mode == "zip":
        lengths = {len(v) for v in swept.values()}
        if len(lengths) > 1:
            raise IntrudemError(f"{source}: [sweep] mode = \"zip\" needs lists of one "
                                f"length; got {', '.join(f'{k}: {len(v)}' for k, v in swept.items())}")
        points = list(zip(*swept.values()))
    else:
        points = list(itertools.product(*swept.values()))
    bed_keys = [k for k in keys if start.is_bed_key(k)]
    members: list[Member] = []
    for point in points or [()]:
        values = dict(zip(keys, point))
        label = _label(values, keys)
        for seed in seeds:
            name = f"{label}_seed-{seed}" if label else f"seed-{seed}"
            cfg = start.replace({**values, "seed": seed}, source=f"{source}: member {name}")
            # the bed's name: the seed and the swept values that the bed depends on
            bed = "_".join(filter(None, [_label(values, bed_keys), f"seed-{seed}"]))
            members.append(Member(name, seed, values, cfg, bed))
    names = [m.name for m in members]
    if len(set(names)) != len(names):
        raise IntrudemError(f"{source}: two members have the same name (values that print "
                            "alike); give values that differ in 6 significant digits")
    return Sweep(source, keys, seeds, mode, members, base)


def _seeds(source: str, seeds: Any, first: int) -> list[int]:
    if isinstance(seeds, bool) or not isinstance(seeds, (int, list)):
        raise IntrudemError(f"{source}: [sweep] seeds: give a number of beds or a list of "
                            "seeds")
    if isinstance(seeds, int):
        if not 1 <= seeds <= MAX_SEEDS:
            raise IntrudemError(f"{source}: [sweep] seeds = {seeds}: give 1 to "
                                f"{MAX_SEEDS} beds")
        return list(range(first, first + seeds))
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                            for s in seeds):
        raise IntrudemError(f"{source}: [sweep] seeds: give non-negative integers")
    if len(seeds) > MAX_SEEDS:
        raise IntrudemError(f"{source}: [sweep] seeds: at most {MAX_SEEDS} beds, got "
                            f"{len(seeds)}")
    if len(set(seeds)) != len(seeds):
        raise IntrudemError(f"{source}: [sweep] seeds: a seed appears twice")
    return list(seeds)


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) \
            else v
    return out


def _label(values: dict[str, Any], keys: list[str]) -> str:
    """'key=value_key=value' of `keys` (floats with 6 significant digits, no '/'), the
    part of a member's or a bed's folder name that its swept values make."""
    text = [f"{k}={values[k]:g}" if isinstance(values[k], float) else f"{k}={values[k]}"
            for k in keys]
    return "_".join(text).replace("/", "-")


def from_manifest(out: Path) -> Sweep:
    """The sweep recorded in OUT/sweep.json (for `--resume`)."""
    path = Path(out) / MANIFEST
    if not path.is_file():
        raise IntrudemError(f"{out}: not a sweep folder (no {MANIFEST})")
    try:
        m = json.loads(path.read_text())
        members = [Member(e["name"], e["seed"], e["values"],
                          from_toml(e["config"], f"{path}: member {e['name']}"), e["bed"])
                   for e in m["members"]]
        return Sweep(m["source"], m["keys"], m["seeds"], m["mode"], members, m["base"])
    except (ValueError, KeyError, TypeError) as err:
        raise IntrudemError(f"{path}: not a sweep manifest ({err})") from None


def same_members(a: "Sweep", b: "Sweep") -> bool:
    """The same members in the same order, with the same configurations (`same_config`)."""
    return [m.name for m in a.members] == [m.name for m in b.members] and all(
        same_config(x.config, y.config) for x, y in zip(a.members, b.members))


def same_config(a: Config, b: Config) -> bool:
    """Equal apart from the thread count, which does not change the results."""
    da, db = a.model_dump(), b.model_dump()
    da["time"].pop("threads")
    db["time"].pop("threads")
    return da == db


