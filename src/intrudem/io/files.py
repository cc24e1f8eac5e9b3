"""Atomic HDF5 writes and the simulation-state group shared by bed files and checkpoints.

A file is never modified in place: `atomic_h5` writes a sibling temporary file (a copy of
the old one when appending), flushes it to disk and renames it over the target, so a
reader, or a process killed at any instant, sees either the old file or the new one.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import tempfile
from pathlib import Path

import h5py

from ..errors import IntrudemError
from ..engine.state import STATE_ARRAYS, STATE_FORMAT, STATE_SCALARS, STATE_VERSION, EngineState

_FAULT = os.environ.get("INTRUDEM_FAULT", "")


def fault_point(name: str):
    """Test hook: INTRUDEM_FAULT='name:k' SIGKILLs this process the k-th time it passes the
    point `name` ('name:k:INT' sends SIGINT, as Ctrl-C does), to test that a run stopped
    there resumes exactly."""
    if not _FAULT:
        return
    point, count, sig = (_FAULT.split(":") + ["", ""])[:3]
    if point != name:
        return
    fault_point.seen[name] = fault_point.seen.get(name, 0) + 1
    if fault_point.seen[name] == int(count or 1):
        os.kill(os.getpid(), signal.SIGINT if sig == "INT" else signal.SIGKILL)


fault_point.seen = {}


@contextlib.contextmanager
def replacing(path: Path):
    """Yield a temporary path beside `path`; when the block ends without error the file
    written there is flushed to disk and renamed over `path` (atomic on POSIX), otherwise
    it is removed. Readers and killed processes see the old file or the new one."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    finally:
        if tmp.exists():
            tmp.unlink()


@contextlib.contextmanager
def atomic_h5(path: Path, append: bool = False):
    """Yield an h5py.File that replaces `path` atomically when the block ends without error
    (append: start from a copy of the existing file)."""
    with replacing(path) as tmp:
        if append:
            shutil.copyfile(path, tmp)
        with h5py.File(tmp, "a" if append else "w") as f:
            yield f


def copy_atomic(source: Path, target: Path):
    """Copy a file so that `target` is either absent or complete."""
    with replacing(target) as tmp:
        shutil.copyfile(source, tmp)


def is_run_folder(path: Path) -> bool:
    """True when `path` holds a run (its run.h5 or at least its config.toml)."""
    path = Path(path)
    return (path / "run.h5").exists() or (path / "config.toml").exists()


class RunLock:
    """An exclusive lock on RUN_DIR/.lock, taken at construction (IntrudemError when
    another process holds it) and released at the end of a `with` block or when the
    process dies, SIGKILL included: two processes must never write one run."""

    def __init__(self, run_dir: Path):
        self._fh = open(Path(run_dir) / ".lock", "a")
        try:
            fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._fh.close()
            raise IntrudemError(f"{run_dir}: another intrudem process is working on this "
                                "run") from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()


def check_writable(path: Path, folder: bool = False) -> Path:
    """Make sure that the file `path` (folder: the folder `path`) can be written, before
    a long computation rather than after it: a temporary file is written and removed in
    its nearest existing folder. Creates nothing. IntrudemError naming the path
    otherwise."""
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise IntrudemError(f"{path} exists and is not a folder")
    where = path if folder else path.parent
    while not where.exists() and where != where.parent:
        where = where.parent
    if not where.is_dir():
        raise IntrudemError(f"{path}: cannot write there ({where} is not a folder)")
    try:
        with tempfile.TemporaryFile(dir=where, prefix=".intrudem-probe-"):
            pass
    except OSError as err:
        raise IntrudemError(f"{path}: cannot write there ({err.strerror or err})") from None
    return path


def write_state(group: h5py.Group, state: EngineState):
    """Store an engine state, one dataset per array with its units, and the format
    (attributes state_format, state_version)."""
    group.attrs["state_format"] = STATE_FORMAT
    group.attrs["state_version"] = STATE_VERSION
    arrays = state.to_arrays()
    for k, (name, value) in enumerate(sorted(arrays.items())):
        ds = group.create_dataset(name, data=value)
        ds.attrs["units"] = STATE_ARRAYS.get(name) or STATE_SCALARS.get(name) or "1"
        if k == len(arrays) // 2:
            fault_point("checkpoint")


def read_state(group: h5py.Group) -> EngineState:
    """The engine state of a group written by `write_state` (or by an earlier intrudem);
    IntrudemError for a foreign group or an unknown format version."""
    where = f"{group.file.filename}:{group.name}"
    fmt = group.attrs.get("state_format", STATE_FORMAT)  # absent before version 2
    if fmt != STATE_FORMAT:
        raise IntrudemError(f"{where}: not an intrudem engine state ({fmt!r})")
    return EngineState.from_arrays({name: group[name][()] for name in group}, where)


def open_h5(path: Path, kind: str) -> h5py.File:
    """Open an intrudem HDF5 file for reading, with a one-line error when it is not one."""
    path = Path(path)
    if not path.is_file():
        raise IntrudemError(f"{path}: no such {kind} file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise IntrudemError(f"{path}: not a readable HDF5 {kind} file") from None
    if f.attrs.get("format") != f"intrudem-{kind}":
        f.close()
        raise IntrudemError(f"{path}: not an intrudem {kind} file")
    return f
