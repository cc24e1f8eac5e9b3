"""The run file: one self-describing HDF5 file per run (layout in docs/file-format.md).

Recorded rows are buffered in memory and written by `RunWriter.flush`, which replaces the
file atomically together with the checkpoint of the state they lead up to: the file on
disk is always readable, and its data and its checkpoint always agree, whenever the
process dies.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..version import __version__, git_commit
from ..engine.bodies import rotation
from ..config.schema import Config, from_toml
from ..errors import IntrudemError
from ..engine.state import Contacts, EngineState
from ..kernels.layout import N_WALL, W_VX, W_VY, W_X, W_Y
from .files import atomic_h5, fault_point, open_h5, read_state, write_state

# 2: frames/walls, the intruder's velocity in the time series, the contacts' rolling
# moment (intrudem 0.2); version 1 files are read too
FORMAT_VERSION = 2
TIMESERIES = {  # name: (units, description)
    "time": ("s", "simulated time at the end of the interval"),
    "step": ("1", "time step count at the end of the interval"),
    "intruder_height": ("m", "height H of the intruder's reference point (the paper's "
                        "plate: its axis) above the cell bottom"),
    "intruder_velocity_x": ("m/s", "velocity of the intruder (+x) from the end of the "
                            "interval on"),
    "intruder_velocity_y": ("m/s", "velocity of the intruder (+y, upward) from the end of "
                            "the interval on"),
    "intruder_angle": ("rad", "angle of the intruder at the end of the interval, counter-"
                       "clockwise: a prescribed turn since the start (unwrapped), else "
                       "the axis angle of its first sphero-line"),
    "intruder_omega": ("rad/s", "angular velocity of the intruder from the end of the "
                       "interval on"),
    "spring_force": ("N/m", "spring-driven intruder: vertical force of the spring (and "
                     "dashpot) on it, upward positive, mean over the interval; NaN "
                     "otherwise"),
    "anchor_height": ("m", "spring-driven intruder: height of the spring's far end at the "
                      "end of the interval; NaN otherwise"),
    "drag_force": ("N/m", "vertical force of the disks on the intruder, downward "
                   "positive (resists a pull-off), mean over the interval, per metre of depth"),
    "horizontal_force": ("N/m", "horizontal force of the disks on the intruder (+x), mean "
                         "over the interval"),
    "torque": ("N", "torque of the disks on the intruder about its reference point (the "
               "centre of the paper's plate; counter-"
               "clockwise positive), N m per metre of depth, mean over the interval"),
    "kinetic_energy": ("J/m", "kinetic energy of the disks at the end of the interval"),
    "potential_energy": ("J/m", "gravitational potential energy of the disks, -sum m g.r, "
                         "at the end of the interval"),
    "elastic_energy": ("J/m", "energy in the normal, tangential and rolling springs of "
                       "every contact at the end of the interval"),
    "max_overlap": ("1", "largest overlap over the smaller diameter of its pair, at the "
                    "end of the interval"),
    "intruder_contacts": ("1", "number of disks touching the intruder at the end of the "
                          "interval"),
}
BODY_COLUMNS = {  # /bodies/NAME/...: one row per time-series row (docs/bodies.md)
    "time": ("s", "simulated time at the end of the interval"),
    "x": ("m", "the body's reference point at the end of the interval"),
    "y": ("m", "the body's reference point at the end of the interval"),
    "angle": ("rad", "the body's turn since the start (counter-clockwise)"),
    "force_x": ("N/m", "force of the disks on the body, mean over the interval"),
    "force_y": ("N/m", "force of the disks on the body, mean over the interval"),
    "torque": ("N", "torque of the disks about the body's reference point, mean over "
               "the interval (counter-clockwise positive)"),
}
FRAME_SCALARS = {"time": "s", "step": "1", "intruder_height": "m",
                 "contact_start": "1", "contact_count": "1",
                 "burst": "1 (index of the burst the frame belongs to, -1: a regular frame)"}
FRAME_ARRAYS = {"position": ("m", 2), "velocity": ("m/s", 2), "spin": ("rad/s", 0)}
# the units of the columns W_X ... W_VY of a sphero-line row (kernels/layout.py)
WALL_COLUMNS = "m, m, 1, 1, m, m, m/s, m/s"
WALL_COLUMN_NAMES = ("centre x, centre y, unit axis x, unit axis y, half length, radius "
                     "(half thickness), velocity x, velocity y")
CONTACT_FIELDS = {  # name: (units, columns, dtype)
    "i": ("1 (disk index)", 0, np.int32),
    "j": ("1 (disk index, or -1-w for sphero-line w of /walls)", 0, np.int32),
    "point": ("m", 2, np.float64), "normal": ("1 (unit vector from j to i)", 2, np.float64),
    "overlap": ("m (negative when touching)", 0, np.float64),
    "normal_force": ("N/m", 0, np.float64), "tangential_force": ("N/m", 0, np.float64),
    "rolling_moment": ("N", 0, np.float64), "mu_star": ("1", 0, np.float64),
}
# the liquid bridges of a wet bed at each frame (frames/bridges, with frames/bridge_start
# and bridge_count; only in runs of a wet bed)
BRIDGE_FIELDS = {  # name: (units, dtype)
    "i": ("1 (disk index)", np.int32),
    "j": ("1 (disk index, or -1-w for sphero-line w of /walls)", np.int32),
    "gap": ("m (surface gap; negative when touching)", np.float64),
    "force": ("N/m (the bridge's attraction)", np.float64),
}


# Datasets are chunked and not compressed: deflate (level 4, shuffled) made the frames of
# a `quick` run with bursts only 15 % smaller (21.6 against 25.3 MB: positions and forces
# are dense float64) and its flushes 4.5 times slower (6.2 against 1.4 s of 42 s of
# stepping). docs/file-format.md gives the sizes.
def _resizable(group: h5py.Group, name: str, columns: tuple, dtype, units: str,
               description: str = ""):
    ds = group.create_dataset(name, shape=(0, *columns), maxshape=(None, *columns),
                              dtype=dtype, chunks=True)
    ds.attrs["units"] = units
    if description:
        ds.attrs["description"] = description
    return ds


def _append(ds: h5py.Dataset, rows: np.ndarray):
    if len(rows):
        n = ds.shape[0]
        ds.resize(n + len(rows), axis=0)
        ds[n:] = rows


class RunWriter:
    """Collects time-series rows and frames, and writes them with a checkpoint.

    The file is created by the first flush, so it exists only with a checkpoint in it.
    header: attributes written at creation (besides the configuration and version).
    """

    def __init__(self, path: Path, cfg: Config, diameter: np.ndarray, wall_names: list[str],
                 walls: np.ndarray, header: dict[str, Any]):
        self.path = Path(path)
        self.cfg = cfg
        self._layout = (diameter, wall_names, walls, header)
        self.rows: list[dict[str, float]] = []
        self.frames: list[dict[str, np.ndarray]] = []
        self.body_rows: list[dict[str, dict[str, float]]] = []

    def _create(self, f: h5py.File, diameter, wall_names, walls, header):
        f.attrs["format"] = "intrudem-run"
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["intrudem_version"] = __version__
        f.attrs["git_commit"] = git_commit()
        f.attrs["config"] = self.cfg.to_toml()
        f.attrs["created"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        f.attrs["status"] = "running"
        f.attrs["n_particles"] = len(diameter)
        for k, v in header.items():
            f.attrs[k] = v
        p = f.create_group("particles")
        ds = p.create_dataset("diameter", data=diameter)
        ds.attrs["units"] = "m"
        p.attrs["density"] = self.cfg.particles.density
        p.attrs["density_units"] = "kg/m^3 (mass per metre of depth: rho pi d^2/4)"
        w = f.create_group("walls")
        w.create_dataset("name", data=np.array(wall_names, dtype=h5py.string_dtype())
                         ).attrs["units"] = "text"
        w.attrs["member_id"] = "contact member j = -1 - (index in walls/name)"
        ds = w.create_dataset("geometry", data=walls)
        ds.attrs["units"] = WALL_COLUMNS
        ds.attrs["columns"] = WALL_COLUMN_NAMES + "; at the start"
        ts = f.create_group("timeseries")
        for name, (units, text) in TIMESERIES.items():
            _resizable(ts, name, (), np.int64 if name in ("step", "intruder_contacts")
                       else np.float64, units, text)
        fr = f.create_group("frames")
        n = len(diameter)
        for name, units in FRAME_SCALARS.items():
            _resizable(fr, name, (), np.int64 if units.startswith("1") else np.float64,
                       units)
        for name, (units, cols) in FRAME_ARRAYS.items():
            _resizable(fr, name, (n, cols) if cols else (n,), np.float64, units)
        ds = _resizable(fr, "walls", (len(wall_names), N_WALL), np.float64, WALL_COLUMNS,
                        "every sphero-line's row at the frame (pose and velocity from "
                        "then on), in the order of /walls/name")
        ds.attrs["columns"] = WALL_COLUMN_NAMES
        c = fr.create_group("contacts")
        for name, (units, cols, dtype) in CONTACT_FIELDS.items():
            _resizable(c, name, (cols,) if cols else (), dtype, units)
        if self.cfg.bridge_law is not None:  # a wet bed: its bridges at each frame
            for name in ("bridge_start", "bridge_count"):
                _resizable(fr, name, (), np.int64, "1")
            b = fr.create_group("bridges")
            for name, (units, dtype) in BRIDGE_FIELDS.items():
                _resizable(b, name, (), dtype, units)

    def add(self, group: str, data: dict):
        """Buffer a time-series row (group 'timeseries'), a frame ('frames') or the
        further bodies' rows ('bodies': {name: {column: value}})."""
        {"timeseries": self.rows, "frames": self.frames,
         "bodies": self.body_rows}[group].append(data)

    def flush(self, checkpoint: EngineState, driver: dict[str, Any], status: str,
              timing: dict[str, float] | None = None, error: str | None = None):
        """Append the buffered rows and frames and replace the checkpoint, atomically.
        timing: wall seconds spent so far in stepping, recording and writing, summed over
        the run's resumed segments (attributes wall_time_*; with `updated`, the only part
        of the file that depends on the machine). error: why the run failed (attribute
        `error`)."""
        t_start = time.perf_counter()
        exists = self.path.exists()
        with atomic_h5(self.path, append=exists) as f:
            if not exists:
                self._create(f, *self._layout)
            ts = f["timeseries"]
            for name in TIMESERIES:
                if name in ts:  # a run begun by an older version lacks later columns
                    _append(ts[name], np.array([r[name] for r in self.rows]))
            for name in (self.body_rows[0] if self.body_rows else ()):
                g = f.require_group(f"bodies/{name}")
                for col, (units, text) in BODY_COLUMNS.items():
                    if col not in g:
                        _resizable(g, col, (), np.float64, units, text)
                    _append(g[col], np.array([r[name][col] for r in self.body_rows]))
            fr = f["frames"]
            start = int(fr["contacts/i"].shape[0])
            for k, frame in enumerate(self.frames):
                c = frame["contacts"]
                count = len(c["i"]) if c else 0
                _append(fr["contact_start"], np.array([start]))
                _append(fr["contact_count"], np.array([count]))
                start += count
                for name in ("time", "step", "intruder_height"):
                    _append(fr[name], np.array([frame[name]]))
                if "burst" in fr:  # a run begun by an older version lacks it
                    _append(fr["burst"], np.array([frame.get("burst", -1)]))
                for name in FRAME_ARRAYS:
                    _append(fr[name], frame[name][None])
                if "walls" in fr:  # a run begun by an older version lacks them
                    _append(fr["walls"], frame["walls"][None])
                if k == len(self.frames) // 2:
                    fault_point("frame")
                for name in CONTACT_FIELDS:
                    if c and name in fr["contacts"]:
                        _append(fr["contacts"][name], c[name])
                if "bridges" in fr:
                    b = frame["bridges"]
                    _append(fr["bridge_start"], np.array([fr["bridges/i"].shape[0]]))
                    _append(fr["bridge_count"], np.array([len(b["i"])]))
                    for name in BRIDGE_FIELDS:
                        _append(fr["bridges"][name], b[name])
            if "checkpoint" in f:
                del f["checkpoint"]
            g = f.create_group("checkpoint")
            g.attrs["driver"] = json.dumps(driver)
            write_state(g, checkpoint)
            f.attrs["status"] = status
            if error:
                f.attrs["error"] = error
            for k, v in (timing or {}).items():
                # this flush counts too, up to here (the rename after is a few ms)
                extra = time.perf_counter() - t_start if k == "writing" else 0.0
                f.attrs[f"wall_time_{k}"] = v + extra
            f.attrs["updated"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        self.rows.clear()
        self.frames.clear()
        self.body_rows.clear()


def run_file(path: Path) -> Path:
    """RUN as a run folder or its HDF5 file -> the HDF5 file."""
    path = Path(path)
    return path / "run.h5" if path.is_dir() else path


def pair_motion(a: "Frame", b: "Frame", wall_names) -> "Frame":
    """Run.pair of two frames a, b (b later): middle time and positions, displacement
    over the interval as the velocity, for the disks and the sphero-lines."""
    dt = b.time - a.time
    if not dt > 0:
        raise IntrudemError(f"a frame pair needs time order (t = {a.time:g}, {b.time:g} s)")
    walls = None
    if a.walls is not None and b.walls is not None:
        walls = 0.5 * (a.walls + b.walls)
        xy, v = slice(W_X, W_Y + 1), slice(W_VX, W_VY + 1)
        walls[:, v] = (b.walls[:, xy] - a.walls[:, xy]) / dt
    empty = Contacts(**{name: np.zeros((0, cols) if cols else 0, dtype)
                        for name, (_, cols, dtype) in CONTACT_FIELDS.items()},
                     wall_names=list(wall_names))
    return Frame(0.5 * (a.time + b.time), a.step, 0.5 * (a.intruder_height + b.intruder_height),
                 0.5 * (a.position + b.position), (b.position - a.position) / dt,
                 0.5 * (a.spin + b.spin), empty, walls)


@dataclass
class Frame:
    """One recorded frame: time [s], step, intruder_height [m], position (N, 2) [m],
    velocity (N, 2) [m/s], spin (N,) [rad/s], contacts (a Contacts table, empty when
    contacts were not recorded), walls (W, 8) every sphero-line's row (None in files of
    intrudem before 0.2: see Run.intruder_motion)."""

    time: float
    step: int
    intruder_height: float
    position: np.ndarray
    velocity: np.ndarray
    spin: np.ndarray
    contacts: Contacts
    walls: np.ndarray | None = None

    def to_dataset(self):
        """The frame as an xarray Dataset: dims disk, contact, component (x, y)."""
        import xarray as xr

        c = self.contacts
        disk = lambda v, units: (("disk", "component")[:v.ndim], v, {"units": units})
        cont = lambda v, units: (("contact", "component")[:v.ndim], v, {"units": units})
        return xr.Dataset(
            {"position": disk(self.position, "m"), "velocity": disk(self.velocity, "m/s"),
             "spin": disk(self.spin, "rad/s"),
             **{name: cont(getattr(c, name), CONTACT_FIELDS[name][0])
                for name in CONTACT_FIELDS}},
            coords={"component": ["x", "y"]},
            attrs={"time": self.time, "time_units": "s", "step": self.step,
                   "intruder_height": self.intruder_height, "intruder_height_units": "m"})


class Run:
    """A run file opened for reading (see `open_run`). The file stays open until
    `close()` or the end of a `with` block; frames are read from it on demand."""

    def __init__(self, path: Path):
        self.path = run_file(path)
        self._file = open_h5(self.path, "run")
        f = self._file
        try:
            self.attrs = {k: (v.item() if isinstance(v, np.generic) else v)
                          for k, v in f.attrs.items()}
            version = int(self.attrs.get("format_version", 1))
            if version > FORMAT_VERSION:
                raise IntrudemError(f"{self.path}: run file format {version} is newer than "
                                    f"this intrudem reads ({FORMAT_VERSION}); update intrudem")
            self.config = from_toml(f.attrs["config"], f"{self.path} (configuration)")
            self.diameter = f["particles/diameter"][()]
            self.walls = f["walls/geometry"][()]
            self.wall_names = [s.decode() if isinstance(s, bytes) else str(s)
                               for s in f["walls/name"][()]]
            self.timeseries = self._timeseries(f["timeseries"])
            self.bodies = {name: self._timeseries(g, BODY_COLUMNS) for name, g in
                           (f["bodies"].items() if "bodies" in f else ())}
            fr = f["frames"]
            self.frame_time = fr["time"][()]
            self.frame_height = fr["intruder_height"][()]
            self.frame_burst = (fr["burst"][()] if "burst" in fr  # older files: none
                                else np.full(len(self.frame_time), -1, np.int64))
            self._contact_start = fr["contact_start"][()]
            self._contact_count = fr["contact_count"][()]
            wet = "bridges" in fr
            self._bridge_start = fr["bridge_start"][()] if wet else None
            self._bridge_count = fr["bridge_count"][()] if wet else None
            self._frame_step = fr["step"][()]
            self._index = np.arange(len(self.frame_time))  # file frame of each frame k
            self._owner = True  # closes the file (a `frames` view shares it)
            self.has_checkpoint = "checkpoint" in f
            self.driver = (json.loads(f["checkpoint"].attrs["driver"])
                           if self.has_checkpoint else {})
        except IntrudemError:
            self.close()
            raise
        except (KeyError, OSError, TypeError, json.JSONDecodeError) as err:
            self.close()
            raise IntrudemError(f"{self.path}: incomplete run file ({err})") from None

    def _timeseries(self, group: h5py.Group, documented: dict = TIMESERIES):
        """The time series (or a further body's records, documented=BODY_COLUMNS) as an
        xarray Dataset: dim time, units and descriptions as attributes, the
        configuration (TOML) and versions as the Dataset's."""
        import xarray as xr

        time = group["time"]
        order = list(documented)  # as documented, not HDF5's alphabetical order
        names = sorted((k for k in group if k != "time"),
                       key=lambda k: (order.index(k) if k in order else len(order), k))
        columns = {k: group[k] for k in names}
        var = lambda ds: {"units": ds.attrs.get("units", ""),
                          "description": ds.attrs.get("description", "")}
        attrs = {"source": str(self.path), "config": self.attrs.get("config", ""),
                 "intrudem_version": str(self.attrs.get("intrudem_version", "")),
                 "git_commit": str(self.attrs.get("git_commit", "unknown")),
                 "format_version": int(self.attrs.get("format_version", 1))}
        return xr.Dataset({k: ("time", ds[()], var(ds)) for k, ds in columns.items()},
                          coords={"time": ("time", time[()], var(time))}, attrs=attrs)

    def close(self):
        f = getattr(self, "_file", None)
        if f is not None and getattr(self, "_owner", True) and f.id.valid:
            f.close()

    @property
    def regular_frames(self) -> np.ndarray:
        """(F,) bool: the frames of the regular series (every `frame_every` samples, and
        the last), as opposed to those taken only within a burst."""
        d = self.driver
        if not d or not np.any(self.frame_burst >= 0):
            return np.ones(self.n_frames, bool)
        record = (self._frame_step - d["step0"]) // d["steps_per_record"]
        regular = record % d["frame_every"] == 0
        regular[-1:] = True
        return regular

    def burst_frames(self, burst: int) -> list[int]:
        """The frames of burst `burst` (0, 1, ...), in time order."""
        picked = np.flatnonzero(self.frame_burst == burst)
        if burst < 0 or not len(picked):
            count = int(self.frame_burst.max(initial=-1)) + 1
            raise IntrudemError(f"{self.path}: no burst {burst} (the run has {count} "
                                f"burst{'s' if count != 1 else ''}: 0 to {count - 1})"
                                if count else f"{self.path}: the run has no bursts "
                                "(recording.burst_every)")
        return picked.tolist()

    def frames(self, which) -> "Run":
        """A view of this run with only the frames `which` (indices, or a boolean mask
        over the frames), renumbered 0, 1, ...; it shares the open file (close this
        run, not the view)."""
        import copy

        index = np.arange(self.n_frames)[np.asarray(which)]
        view = copy.copy(self)
        view._owner = False
        view._index = self._index[index]
        for name in ("frame_time", "frame_height", "frame_burst", "_contact_start",
                     "_contact_count", "_frame_step", "_bridge_start", "_bridge_count"):
            if getattr(self, name) is not None:
                setattr(view, name, getattr(self, name)[index])
        return view

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()

    @property
    def units(self) -> dict[str, str]:
        """{'timeseries/NAME': units} (the same as each variable's attrs['units'])."""
        ts = self.timeseries
        return {f"timeseries/{k}": ts[k].attrs["units"] for k in [*ts.coords, *ts.data_vars]}

    @property
    def status(self) -> str:
        """'running' (or stopped without a clean exit), 'interrupted' or 'complete'."""
        return str(self.attrs.get("status", "unknown"))

    @property
    def n_frames(self) -> int:
        return len(self.frame_time)

    def frame(self, k: int) -> Frame:
        """Frame k (negative k counts from the end)."""
        n = self.n_frames
        if not -n <= k < n:
            raise IntrudemError(f"{self.path}: frame {k} out of range (the run has {n})")
        k %= n
        a, b = int(self._contact_start[k]), int(self._contact_start[k] + self._contact_count[k])
        k = int(self._index[k])  # the frame's row in the file
        try:
            fr = self._file["frames"]
            table = fr["contacts"]
            cols = {name: (table[name][a:b] if name in table else  # older files: no M_r
                           np.full(b - a, np.nan)) for name in CONTACT_FIELDS}
            contacts = Contacts(**cols, wall_names=list(self.wall_names))
            walls = fr["walls"][k] if "walls" in fr else None
            position = fr["position"][k]
            n, i, j = len(position), np.asarray(contacts.i), np.asarray(contacts.j)
            # a damaged file's members would index past the disks (j < 0: sphero-line -1 - j)
            if len(i) and (i.min() < 0 or i.max() >= n or j.max() >= n
                           or j.min() < -len(self.wall_names)):
                raise ValueError("contact members out of range")
            return Frame(float(fr["time"][k]), int(fr["step"][k]),
                         float(fr["intruder_height"][k]), position,
                         fr["velocity"][k], fr["spin"][k], contacts, walls)
        except (KeyError, OSError, ValueError, IndexError) as err:
            raise IntrudemError(f"{self.path}: frame {k} is unreadable ({err})") from None

    def bridges(self, k: int) -> dict[str, np.ndarray] | None:
        """The liquid bridges at frame k: i, j (a disk, or -1 - w for sphero-line w),
        gap [m] (negative when touching) and force [N/m] (the attraction), (M,) each;
        None for a dry bed."""
        if self._bridge_start is None:
            return None
        n = self.n_frames
        if not -n <= k < n:
            raise IntrudemError(f"{self.path}: frame {k} out of range (the run has {n})")
        k %= n
        a = int(self._bridge_start[k])
        b = a + int(self._bridge_count[k])
        table = self._file["frames/bridges"]
        return {name: table[name][a:b] for name in BRIDGE_FIELDS}

    def pair(self, k: int) -> Frame:
        """The motion between frames k and k + 1 as a camera pair sees it (to compare with
        PIV like for like, docs/piv.md): a Frame at their middle time whose positions [m]
        are the middles of the disks' and the sphero-lines' and whose velocities [m/s]
        are their displacements over the interval; spin the mean of the two; no contacts
        (stresses are the frames')."""
        n = self.n_frames
        if not 0 <= k < n - 1:
            raise IntrudemError(f"{self.path}: no frame pair ({k}, {k + 1}) (the run has "
                                f"{n} frames)")
        return pair_motion(self.frame(k), self.frame(k + 1), self.wall_names)

    def intruder_motion(self, frame: Frame, name: str = "intruder"
                        ) -> tuple[float, float, float, float]:
        """(x, y, v_x, v_y) [m, m/s] of a driven sphero-line's centre at a frame, and the
        velocity it moves with from then on. Older files without frames/walls: x as at
        the start, y the frame's intruder height, the configured constant velocity, or a
        forward difference of the frame heights for other motions."""
        w = self.wall_index(name)
        if frame.walls is not None:
            row = frame.walls[w]
            return float(row[0]), float(row[1]), float(row[6]), float(row[7])
        x = float(self.walls[w, 0])
        p = self.config.pulloff
        if p.motion == "constant":
            return x, frame.intruder_height, 0.0, float(p.velocity)
        k = int(np.searchsorted(self.frame_time, frame.time))
        k = min(k, self.n_frames - 2)
        vy = float((self.frame_height[k + 1] - self.frame_height[k])
                   / (self.frame_time[k + 1] - self.frame_time[k])) if self.n_frames > 1 else 0.0
        return x, frame.intruder_height, 0.0, vy

    def intruder_pose(self, frame: Frame, name: str = "intruder"
                      ) -> tuple[float, float, float, float, float, float]:
        """(x, y [m], v_x, v_y [m/s], angle [rad], omega [rad/s]) of body `name`'s
        reference point at `frame`: the angle its first line has turned since the
        start (from the frame's and the start's axes), the reference point from that
        line's centre and its place in the body frame (config's intruder body), omega
        from the time series at the frame's time. Needs frames with walls (intrudem >=
        0.2)."""
        if frame.walls is None:
            raise IntrudemError(f"{self.path}: the frames lack the sphero-lines' rows")
        w = self.wall_index(name)
        row, start = frame.walls[w], self.walls[w]
        angle = math.atan2(row[3], row[2]) - math.atan2(start[3], start[2])
        seg = self.config.intruder_body().array[0]
        mid = 0.5 * (seg[0] + seg[1])  # the line's centre in the body frame
        x, y = row[0:2] - rotation(angle) @ mid
        ts = self.timeseries
        omega = (float(np.interp(frame.time, ts["time"].values, ts["intruder_omega"].values))
                 if "intruder_omega" in ts else 0.0)
        # a turning line's row holds its pivot's velocity: the reference point's
        return (float(x), float(y), float(row[6]), float(row[7]), float(angle), omega)

    def wall_index(self, name: str) -> int:
        """Index of sphero-line `name` in /walls (contact member j = -1 - index); for a
        body of several lines (NAME:0, NAME:1, ...), its first."""
        if name not in self.wall_names and f"{name}:0" in self.wall_names:
            name = f"{name}:0"
        if name not in self.wall_names:
            raise IntrudemError(f"{self.path}: no sphero-line called {name!r}; known: "
                                f"{self.wall_names}")
        return self.wall_names.index(name)

    def checkpoint(self) -> EngineState:
        """The engine state saved with the last flush."""
        f = self._file
        if "checkpoint" not in f:
            raise IntrudemError(f"{self.path}: the run file holds no checkpoint")
        return read_state(f["checkpoint"])


def open_run(path: str | Path) -> Run:
    """Open a run folder or run file for reading: `.timeseries` (an xarray Dataset, dim
    time, units in each variable's attrs), `.frame(k)` (read on demand, contacts as a
    `Contacts` table), `.n_frames`, `.frame_time`, `.frame_height`, `.diameter`,
    `.config`, `.attrs`, `.status`, `.walls` ((W, 8) sphero-line rows at the start, names
    in `.wall_names`), `.intruder_motion(frame)`. Use it in a `with` block, or call
    `close()`, to release the file."""
    return Run(Path(path))
