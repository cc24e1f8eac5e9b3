"""Bed files: a prepared bed at rest, reusable by any number of pull-off runs.

Layout: attrs format = 'intrudem-bed', intrudem_version, config (TOML of the preparation
sections), method, clogs, simulated_time [s], wall_time [s], bed_height [m], bed_top [m];
group state/ = the Simulation's EngineState (positions, velocities, spins, contact
histories, lists; io/files.write_state).
"""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import tomli_w

from ..version import __version__, git_commit
from ..config.schema import Config, from_toml
from ..engine.simulation import Simulation
from ..errors import IntrudemError
from .files import atomic_h5, open_h5, read_state, write_state

_UNITS = {"simulated_time": "s", "wall_time": "s", "bed_height": "m", "bed_top": "m"}


def save_bed(path: Path, sim: Simulation, cfg: Config, report) -> Path:
    """Write the prepared bed atomically (an existing file is replaced only when the new
    one is complete)."""
    path = Path(path)
    with atomic_h5(path) as f:
        f.attrs["format"] = "intrudem-bed"
        f.attrs["intrudem_version"] = __version__
        f.attrs["git_commit"] = git_commit()
        f.attrs["config"] = tomli_w.dumps(cfg.bed_sections())
        for k, v in asdict(report).items():
            f.attrs[k] = v
            if k in _UNITS:
                f.attrs[f"{k}_units"] = _UNITS[k]
        write_state(f.create_group("state"), sim.state)
    return path


class Bed:
    """A bed file read back: `state` (an EngineState), `config` (the preparation sections
    as a Config), and the preparation report fields as attributes."""

    def __init__(self, path: Path):
        self.path = Path(path)
        with open_h5(self.path, "bed") as f:
            try:
                self.state = read_state(f["state"])
                self.config = from_toml(f.attrs["config"], f"{path} (stored configuration)")
                self.method = str(f.attrs["method"])
                self.clogs = int(f.attrs["clogs"])
                self.bed_height = float(f.attrs["bed_height"])
                self.bed_top = float(f.attrs["bed_top"])
                self.simulated_time = float(f.attrs["simulated_time"])
                self.wall_time = float(f.attrs["wall_time"])
                self.at_rest = bool(f.attrs.get("at_rest", True))
            except (KeyError, OSError, ValueError) as err:
                raise IntrudemError(f"{path}: incomplete bed file ({err})") from None

    def check_compatible(self, cfg: Config):
        """Refuse a bed prepared with other particles, geometry, contact law or dt."""
        mine, theirs = self.config.bed_sections(), cfg.bed_sections()
        # a bed filled wet has a [capillary] section that a dry or settled-wet one lacks
        for section in dict.fromkeys([*mine, *theirs]):
            if mine.get(section) != theirs.get(section):
                raise IntrudemError(f"{self.path}: the bed was prepared with another "
                                    f"[{section}] section than this configuration; prepare "
                                    "a bed with this configuration")
