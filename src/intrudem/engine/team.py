"""The threads a Simulation runs on: `Team` calls the one-thread loop or the threaded one
(kernels/step.py; the same results bit for bit) and keeps the team's barrier and load
balance across calls; `ThreadChooser` runs on the team or on one thread, whichever is
faster at the time (docs/model.md, Determinism and threads)."""
from __future__ import annotations

import time as _time

import numba
import numpy as np

from ..errors import IntrudemError
from ..kernels import step as kstep
from ..kernels.sync import SYNC_SIZE


def thread_limit() -> int:
    """The threads numba can use on this machine (NUMBA_NUM_THREADS): the one cap."""
    return int(numba.config.NUMBA_NUM_THREADS)


def usable_threads(threads: int) -> int:
    """`threads`, at most `thread_limit()`, at least 1: a configuration's threads on
    this machine (results do not depend on them)."""
    return max(1, min(threads, thread_limit()))


def checked_threads(threads: int) -> int:
    """`threads` as an int, refused below 1 or above `thread_limit()`: threads asked for
    on the command line."""
    if threads < 1:
        raise IntrudemError(f"threads must be >= 1, got {threads}")
    if threads > thread_limit():
        raise IntrudemError(f"threads = {threads} exceeds the {thread_limit()} threads "
                            "numba can use here")
    return int(threads)


class Team:
    """`threads` threads for the kernel calls: 1 for the serial loop, more for the team."""

    def __init__(self, threads: int):
        self.threads = checked_threads(threads)
        self.sync = np.zeros(SYNC_SIZE, np.int64)  # the team's barrier
        self._shares: dict = {}  # the team's load balance, by team size

    def balance(self, team: int) -> tuple[np.ndarray, np.ndarray]:
        """The load-balance state of a team of `team` threads, kept across calls: the
        cumulative shares of the work (2, team+1) and the cycles spent (2, team)."""
        if team not in self._shares:
            share = np.tile(np.linspace(0.0, 1.0, team + 1), (2, 1))
            self._shares[team] = (share, np.zeros((2, team), np.int64))
        return self._shares[team]

    def call(self, n_steps: int, drifted: bool, groups: tuple, cross: np.ndarray):
        """One call of the n-step loop on the kernel groups (Workspace.groups); cross:
        the team's scratch (Workspace.cross). The outcome is in the groups' status."""
        if self.threads > 1:
            numba.set_num_threads(self.threads)
            bounds = np.zeros((4, self.threads + 1), np.int64)  # the team's plan
            share, clock = self.balance(self.threads)
            kstep.run_steps_team(n_steps, drifted, self.threads, self.sync, cross, bounds,
                                 share, clock, *groups)
        else:
            kstep.run_steps(n_steps, drifted, *groups)


class ThreadChooser:
    """Runs a Simulation on `threads` threads or on one, whichever is faster right now.

    Results are bit-identical for any thread count, so the choice costs nothing but time.
    A team of threads only pays when it has the cores to itself: with another job on the
    machine it can be many times slower than one thread (each barrier waits for a
    thread the system has put aside). So every `every` seconds of wall time the first
    steps of a call, `probe` seconds' worth at the current rate, run on the other count,
    and the count with the higher latest rate [steps/s] is kept. The probe is short
    because the other count may be a hundred times slower (then it costs about a second
    a minute). A count's first probe (numba loading its code) is not timed. `note` says
    what runs, for progress lines. `sim` needs `threads` and `_run(n, keep_mean)`."""

    def __init__(self, sim, threads: int, every: float = 60.0, probe: float = 0.005):
        self.sim, self.threads = sim, max(int(threads), 1)
        self.every, self.probe = float(every), float(probe)
        self.rate: dict[int, float] = {}
        self.current = self.threads
        self._seen: set[int] = set()
        self._next_probe = 0.0

    def _timed(self, count: int, n_steps: int, keep_mean: bool):
        self.sim.threads = count
        t0 = _time.perf_counter()
        self.sim._run(n_steps, keep_mean=keep_mean)
        elapsed = _time.perf_counter() - t0
        if count not in self._seen:
            self._seen.add(count)  # loading or compiling: not a rate
        elif elapsed > 0 and n_steps > 0:
            self.rate[count] = n_steps / elapsed

    def run(self, n_steps: int):
        """sim.run(n_steps), the mean wall forces over all of them; returns sim."""
        if self.threads == 1:
            self.sim.threads = 1
            return self.sim._run(n_steps)
        other = 1 if self.current == self.threads else self.threads
        known = self.current in self.rate
        if known and (other not in self.rate or _time.monotonic() >= self._next_probe):
            probe = max(min(int(self.probe * self.rate[self.current]), n_steps), 1)
            self._timed(other, probe, keep_mean=False)
            if other in self.rate:
                self._next_probe = _time.monotonic() + self.every
                self.current = max(self.rate, key=self.rate.get)
            self._timed(self.current, n_steps - probe, keep_mean=True)
        else:
            self._timed(self.current, n_steps, keep_mean=False)
        return self.sim

    @property
    def note(self) -> str:
        if self.threads == 1:
            return "1 thread"
        if self.current == 1 and self.threads in self.rate and 1 in self.rate:
            return (f"1 thread: {self.threads} threads ran at {self.rate[self.threads]:,.0f}"
                    " steps/s, slower (another job on the cores?)")
        return f"{self.current} threads" if self.current > 1 else "1 thread"
