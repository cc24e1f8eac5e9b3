"""Progress of long commands: a live rich bar in a terminal, a plain line every few
seconds elsewhere (CI logs, pipes, nohup)."""
from __future__ import annotations

import os
import time

from rich.console import Console
from rich.progress import (BarColumn, Progress, TaskProgressColumn, TextColumn,
                           TimeRemainingColumn)

from .errors import IntrudemError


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
    (INTRUDEM_PROGRESS_EVERY overrides)."""

    def __init__(self, title: str, every: float = 10.0):
        self.console = Console(stderr=True)
        self.live = self.console.is_terminal
        self.every = _seconds(os.environ.get("INTRUDEM_PROGRESS_EVERY"), every)
        self.t_start = time.monotonic()
        self.t_last = -1e30
        self.step0 = None
        self.done0 = None
        self.title = title
        if self.live:
            self.bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                TaskProgressColumn(), TextColumn("{task.fields[info]}"),
                                TimeRemainingColumn(), console=self.console)
            self.task = self.bar.add_task(title, total=None, info="")
            self.bar.start()
        else:
            self.console.print(f"{title}", highlight=False)

    def update(self, done: float, total: float | None, info: str, step: int | None = None):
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
        self.console.print(f"warning: {message}", highlight=False, soft_wrap=True)

    def close(self, message: str = ""):
        if self.live:
            self.bar.stop()
        if message:
            self.console.print(message, highlight=False)
