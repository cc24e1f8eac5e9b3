"""Progress of long commands, one protocol for all of them: a `Bar` is told
update(done, total, info), warn(message) and close(message); a `Progress` opens a bar
from a title. `Reporter` is a live rich bar in a terminal, a plain line every few
seconds elsewhere (CI logs, pipes, nohup); `Silent` shows nothing."""
from __future__ import annotations

import os
import time
import warnings
from typing import Callable, Protocol

from rich.console import Console
from rich.progress import BarColumn, TaskProgressColumn, TextColumn, TimeRemainingColumn
from rich.progress import Progress as RichProgress

from .errors import IntrudemError


class Bar(Protocol):
    """What a long computation reports to while it works."""

    def update(self, done: float, total: float | None, info: str,
               step: int | None = None) -> None: ...

    def warn(self, message: str) -> None: ...

    def close(self, message: str = "") -> None: ...


Progress = Callable[[str], Bar]  # opens a bar with a title


class Silent:
    """The bar of a caller that gave none: warnings only, as Python warnings."""

    def __init__(self, title: str = ""):
        pass

    def update(self, done, total, info, step=None):
        pass

    def warn(self, message: str):
        warnings.warn(message, RuntimeWarning, stacklevel=3)

    def close(self, message: str = ""):
        pass


def stage_updates(bar: Bar | None) -> Callable[[str, int, int], None]:
    """say(stage, done, total) of a computation in stages, shown on `bar` as
    "stage done/total" (nothing without a bar)."""
    if bar is None:
        return lambda stage, done, total: None
    return lambda stage, done, total: bar.update(done, total, f"{stage} {done}/{total}")


def _clock(seconds: float) -> str:
    seconds = int(max(seconds, 0))
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def _seconds(text: str | None, default: float) -> float:
    """INTRUDEM_PROGRESS_EVERY [s] as a number, or `default` when it is not set."""
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise IntrudemError(f"INTRUDEM_PROGRESS_EVERY = {text!r}: give a number of "
                            "seconds") from None


class Reporter:
    """update(done, total, info): `done` of `total` units of work (total None: unknown);
    info is the text shown (simulated time, H, drag force ...). Steps per second and the
    ETA are added from the calls' timing. Plain lines come every `every` seconds
    (INTRUDEM_PROGRESS_EVERY overrides). The title appears with the first report, so
    that a command refused before its work prints its error line alone."""

    def __init__(self, title: str, every: float = 10.0):
        self.console = Console(stderr=True)
        self.live = self.console.is_terminal
        self.every = _seconds(os.environ.get("INTRUDEM_PROGRESS_EVERY"), every)
        self.t_start = time.monotonic()
        self.t_last = -1e30
        self.step0 = None
        self.done0 = None
        self.title = title
        self.started = False

    def _start(self):
        if self.started:
            return
        self.started = True
        if self.live:
            self.bar = RichProgress(TextColumn("[bold]{task.description}"), BarColumn(),
                                TaskProgressColumn(), TextColumn("{task.fields[info]}"),
                                TimeRemainingColumn(), console=self.console)
            self.task = self.bar.add_task(self.title, total=None, info="")
            self.bar.start()
        else:
            self.console.print(self.title, highlight=False, soft_wrap=True)

    def update(self, done: float, total: float | None, info: str, step: int | None = None):
        self._start()
        now = time.monotonic()
        if step is not None:
            if self.step0 is None:
                self.step0, self.t_step0 = step, now
            elapsed = now - self.t_step0
            if elapsed > 0 and step > self.step0:
                info += f"  {(step - self.step0) / elapsed:,.0f} steps/s"
        if self.live:
            self.bar.update(self.task, completed=done, total=total, info=info)
            return
        if now - self.t_last < self.every:
            return
        self.t_last = now
        line = f"[{_clock(now - self.t_start)}] {info}"
        if self.done0 is None:  # a resumed run starts part way: rate from here on
            self.done0, self.t_done0 = done, now
        if total:
            line += f"  {100 * min(done / total, 1.0):5.1f} %"
            if done > self.done0:
                rate = (done - self.done0) / (now - self.t_done0)
                line += f"  ETA {_clock((total - done) / rate)}"
        self.console.print(line, highlight=False, soft_wrap=True)

    def warn(self, message: str):
        """A line 'warning: message' (above the live bar in a terminal)."""
        self._start()
        self.console.print(f"warning: {message}", highlight=False, soft_wrap=True)

    def close(self, message: str = ""):
        if message:
            self._start()
        if self.live and self.started:
            self.bar.stop()
        if message:
            self.console.print(message, highlight=False)


class SweepDisplay:
    """The members of a sweep, one line each (status, progress, the run's own line with
    H and drag force, ETA) and the Dask dashboard's address: a live table in a terminal,
    plain lines every `every` seconds elsewhere (INTRUDEM_PROGRESS_EVERY overrides)."""

    def __init__(self, title: str, every: float = 30.0):
        self.console = Console(stderr=True)
        self.title = title
        self.every = _seconds(os.environ.get("INTRUDEM_PROGRESS_EVERY"), every)
        self.t_start = time.monotonic()
        self.t_last = -1e30
        self.link = None
        self.live = None
        self.seen: dict[str, str] = {}
        if self.console.is_terminal:
            from rich.live import Live

            self.live = Live(console=self.console, refresh_per_second=1)
            self.live.start()
        self.console.print(title, highlight=False)

    @staticmethod
    def _cells(s) -> tuple[str, str, str, str]:
        share = f"{100 * min(s.done / s.total, 1):.1f} %" if s.total else ""
        eta = s.eta()
        return (s.status, share, s.error or s.info, "" if eta is None else _clock(eta))

    def __call__(self, states: dict, link: str):
        if link and link != self.link:
            self.link = link
            self.console.print(f"Dask dashboard: {link}", highlight=False)
        done = sum(s.status == "done" for s in states.values())
        head = (f"[{_clock(time.monotonic() - self.t_start)}] {done} of {len(states)} "
                "members done")
        if self.live is not None:
            from rich.table import Table

            table = Table(title=head, title_justify="left")
            for column in ("member", "status", "progress", "now", "ETA"):
                table.add_column(column)
            for name, s in states.items():
                table.add_row(name, *self._cells(s))
            self.live.update(table)
            return
        now = time.monotonic()
        finished = all(s.status in ("done", "failed") for s in states.values())
        if now - self.t_last < self.every and not finished:
            return
        self.t_last = now
        lines = []
        for name, s in states.items():
            status, share, text, eta = self._cells(s)
            line = f"  {name}: {status} {share} {text}" + (f"  ETA {eta}" if eta else "")
            if s.status in ("waiting", "done", "failed") and self.seen.get(name) == line:
                continue  # said already
            self.seen[name] = line
            lines.append(line)
        self.console.print("\n".join([head, *lines]), highlight=False, soft_wrap=True)

    def close(self, message: str = ""):
        if self.live is not None:
            self.live.stop()
        if message:
            self.console.print(message, highlight=False, soft_wrap=True)
