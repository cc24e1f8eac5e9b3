"""Running a sweep on Dask: the graph (bed preparation -> pull-off -> report), the
tasks that run on the workers, a LocalCluster by default or any scheduler, progress
events, and the probe that the workers see the sweep's folder.

Each task is idempotent: it continues what is on disk (a finished member is skipped, a
started one resumes from its checkpoint), so a task that Dask reruns after its worker
died, and a sweep started again after its client died, lose at most one checkpoint
interval of work.
"""
from __future__ import annotations

import json
import os
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..config.schema import from_toml
from ..errors import IntrudemError
from ..config.sweep import BEDS, MANIFEST, Member, Sweep, from_manifest, same_config, same_members
from ..config.schema import load as load_config, usable_threads
from ..errors import check_positive
from ..io.files import copy_atomic, replacing
from ..io.runfile import open_run
from ..report.pulloff import Report
from ..workflow import create_run, is_run_folder, prepare_bed, resume_run, run_summary

TOPIC = "intrudem-sweep"  # the Dask event topic of the members' progress


# ---------------------------------------------------------------- the tasks (on workers)
class _EventBar:
    """A workflow progress bar that sends (member, stage, done, total, info) to the
    client as Dask events, at most every `every` seconds."""

    def __init__(self, member: str, stage: str, every: float = 2.0):
        self.member, self.stage, self.every, self.last = member, stage, every, -1e30
        self.task_stage = stage

    def __call__(self, title: str) -> "_EventBar":
        # a pull-off task that prepares its own bed first says so
        self.stage = "bed" if title.startswith("preparing a bed") else self.task_stage
        self.last = -1e30
        return self

    def _send(self, **msg):
        try:
            from distributed import get_worker

            get_worker().log_event(TOPIC, {"member": self.member, "stage": self.stage,
                                           **msg})
        except ValueError:  # not on a worker (called directly): nobody to tell
            pass

    def update(self, done, total, info, step=None):
        now = time.monotonic()
        if now - self.last >= self.every:
            self.last = now
            self._send(done=done, total=total, info=info)

    def warn(self, message):
        self._send(warning=message)

    def close(self, message=""):
        pass


def prepare_task(config_toml: str, path: str) -> str:
    """Prepare the bed `path` unless it exists; returns its path."""
    bed = Path(path)
    if not bed.exists():
        cfg = from_toml(config_toml, f"bed {bed.name}")
        prepare_bed(cfg, bed, progress=_EventBar(bed.stem, "bed"))
    return path


def pulloff_task(run_dir: str, bed: str | None, report: bool = False,
                 threads: int | None = None, figures: bool = True) -> dict[str, Any]:
    """Drive the member in `run_dir` to its end: start it from a copy of the shared `bed`
    (None: from its own bed, prepared first when missing, as `intrudem run` does), or
    resume it from its checkpoint, or nothing when it is complete; then, with `report`,
    write its report (`report_task`, with its `figures` or without). `threads`: numba
    threads, for a resumed member
    too (default its time.threads). Returns {'status', 'start': 'started', 'resumed'
    or 'found complete', 'resumed_from': the samples on disk before (0 for a fresh
    start)}."""
    folder = Path(run_dir)
    bar = _EventBar(folder.name, "pull-off")
    info = run_summary(folder) if (folder / "run.h5").exists() else None
    if info is not None and info["status"] == "complete":
        outcome = {"status": "complete", "start": "found complete",
                   "resumed_from": info["samples"]}
    else:
        samples = 0 if info is None else info["samples"]
        if info is None and bed is not None and not (folder / "bed.h5").exists():
            copy_atomic(Path(bed), folder / "bed.h5")
        if threads is not None:  # capped as a fresh start is (Config.threads)
            threads = usable_threads(threads)
        status = resume_run(folder, progress=bar, threads=threads)
        if status != "complete":
            raise IntrudemError(f"{folder}: the pull-off was interrupted ({status})")
        outcome = {"status": status, "start": "resumed" if samples else "started",
                   "resumed_from": samples}
    if report:
        report_task(run_dir, figures)
    return outcome


def report_is_current(folder: Path) -> bool:
    """True when FOLDER/report/summary.json is newer than the run file."""
    summary, run = Path(folder) / "report" / "summary.json", Path(folder) / "run.h5"
    return summary.exists() and run.exists() and \
        summary.stat().st_mtime >= run.stat().st_mtime


def run_is_complete(folder: Path) -> bool:
    """True when FOLDER holds a complete pull-off."""
    return (Path(folder) / "run.h5").exists() and \
        run_summary(folder)["status"] == "complete"


def report_task(run_dir: str, figures: bool = True) -> str:
    """Write RUN_DIR/report (the defaults of `intrudem report`, without the movie; without
    any figure unless `figures`) unless a report newer than the run file is there;
    returns the path of its summary.json."""
    folder = Path(run_dir)
    summary = folder / "report" / "summary.json"
    if not report_is_current(folder):
        bar = _EventBar(folder.name, "report")
        with open_run(folder) as r:
            # no movie: 40 % of a report's time, and an ensemble's beds are compared by
            # their numbers and figures (`intrudem report MEMBER` makes one)
            Report(animation_frames=0, figures=figures).make(r, folder / "report",
                                                             progress=bar)
    return str(summary)


def _probe(path: str, token: str) -> str:
    """On a worker: '' when it reads `token` from `path`, else why not."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        return err.strerror or str(err)
    return "" if text == token else "it reads another file there"


# ---------------------------------------------------------------- the client
@dataclass
class MemberState:
    """What the client knows of one member (progress from the workers' events)."""
    name: str
    status: str = "waiting"  # waiting, bed, pull-off, report, done, failed
    done: float = 0.0
    total: float | None = None
    info: str = ""
    error: str = ""
    start: str = ""  # how the pull-off began: started, resumed, found complete
    resumed_from: int | None = None
    warnings: list = field(default_factory=list)  # the run's warnings, once each
    since: tuple | None = None  # (monotonic time, done) at the first event of the stage

    def eta(self) -> float | None:
        """Seconds left of the current stage, from the rate since its first event."""
        if not self.total or self.since is None:
            return None
        t0, d0 = self.since
        dt, dd = time.monotonic() - t0, self.done - d0
        return (self.total - self.done) * dt / dd if dd > 0 and dt > 0 else None


def prepare_folder(sweep: Sweep, out: Path, threads_per_run: int = 1) -> Sweep:
    """Create OUT (the manifest, one run folder per member with its config.toml), or check
    that OUT holds this very sweep. Refuses a folder holding another sweep or runs of
    other configurations, before anything is written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise IntrudemError(f"{out} exists and is not a folder")
    members = [Member(m.name, m.seed, m.values, m.config.model_copy(update={
        "time": m.config.time.model_copy(update={"threads": threads_per_run})}), m.bed)
        for m in sweep.members]
    sweep = Sweep(sweep.source, sweep.keys, sweep.seeds, sweep.mode, members, sweep.base)
    manifest = out / MANIFEST
    if manifest.exists():
        if not same_members(from_manifest(out), sweep):
            raise IntrudemError(f"{out} holds another sweep (its members differ); give "
                                "another --out, or continue it with --resume")
    for m in members:
        folder = out / m.name
        if is_run_folder(folder):
            if not same_config(load_config(folder / "config.toml"), m.config):
                raise IntrudemError(f"{folder} holds a run of another configuration; "
                                    "move it away or give another --out")
    out.mkdir(parents=True, exist_ok=True)
    if not manifest.exists():
        with replacing(manifest) as tmp:
            tmp.write_text(json.dumps(sweep.manifest(), indent=1))
    (out / BEDS).mkdir(exist_ok=True)
    for m in members:
        if not is_run_folder(out / m.name):
            create_run(m.config, out / m.name)
    return sweep


def cores() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def local_cluster(workers: int, threads_per_run: int):
    """One single-threaded worker process per run slot; numba may use `threads_per_run`
    threads in each."""
    import logging

    from distributed import LocalCluster

    env = {"NUMBA_NUM_THREADS": str(max(threads_per_run, 1)), "OMP_NUM_THREADS": "1"}
    with warnings.catch_warnings():  # another sweep holds :8787: the address printed is
        warnings.filterwarnings("ignore", "Port .* is already in use")  # the one in use
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            silence_logs=logging.ERROR, env=env)


def probe(client, out: Path):
    """Refuse when a worker cannot read OUT (run folders must be on a shared file
    system)."""
    token = uuid.uuid4().hex
    path = Path(out) / f".probe-{token}"
    path.write_text(token)
    try:
        answers = client.run(_probe, str(path.resolve()), token)
    finally:
        path.unlink()
    for worker, why in answers.items():
        if why:
            raise IntrudemError(f"worker {worker} cannot see {out} ({why}); the sweep's "
                                "folder must be on a file system that every worker shares "
                                "(docs/ensembles.md)")
    if not answers:
        raise IntrudemError("the Dask cluster has no workers")


# first estimates of the tasks' durations: with them the scheduler sees a worker busy with
# a pull-off as busy, and sends a ready report elsewhere rather than behind it (it keeps
# its own averages once tasks finish)
DURATIONS = {"bed": "4m", "pulloff": "30m", "report": "2m"}


def submit(client, sweep: Sweep, out: Path, report: bool = True,
           longest_first: bool = False, figures: bool = True) -> dict[str, dict]:
    """The sweep's graph: one bed task per shared bed that is still needed, one pull-off
    task per member not yet complete (after its bed), which also writes the member's
    report, and one report task per complete member whose report is missing or older
    than its run. Members go in their
    order (a free worker takes the ready task of the earliest member), so that finished
    members come early and in order; with `longest_first`, in the order of their cost
    (`Member.cost`), which makes the whole sweep shortest when costs differ. Returns
    {member: {'bed', 'pulloff', 'report': future or None}}."""
    out = Path(out).resolve()
    run_id = uuid.uuid4().hex[:6]
    # sorted is stable: members of equal cost keep their order
    order = sorted(sweep.members, key=lambda m: -m.cost) if longest_first else sweep.members
    rank = {m.name: len(order) - k for k, m in enumerate(order)}  # Dask: higher first
    shared = set()
    for name in sweep.beds():
        waiting = [u for u in sweep.members if u.bed == name
                   and not (out / u.name / "bed.h5").exists()
                   and not (out / u.name / "run.h5").exists()]
        # a bed that one member needs is prepared by that member's pull-off task; a task
        # of its own only for a shared one (a task without inputs runs as soon as a
        # worker is free, ahead of ready pull-offs of earlier members)
        if len(waiting) > 1 or (waiting and (out / BEDS / f"{name}.h5").exists()):
            shared.add(name)
    # submitted in priority order: a task that finds a worker idle starts at once, before
    # the scheduler has seen the later, higher-priority ones. Reports rank above every
    # pull-off (short tasks that make a finished member usable), so the reports of
    # members already complete go first. A report after a pull-off is part of the
    # pull-off's task: as a task of its own it waited behind a whole further pull-off,
    # the scheduler handing the freed worker the next queued pull-off first (seen
    # 2026-12-21 with distributed's root-task queuing).
    complete = {m.name: run_is_complete(out / m.name) for m in order}
    futures = {m.name: {"bed": None, "pulloff": None, "report": None} for m in order}

    for m in order:
        if report and complete[m.name] and not report_is_current(out / m.name):
            futures[m.name]["report"] = client.submit(
                report_task, str(out / m.name), figures, pure=False,
                key=("report", m.name, run_id),
                priority=len(order) + rank[m.name])
    beds = {}
    for m in order:
        if complete[m.name]:
            continue
        if m.bed in shared and m.bed not in beds:
            beds[m.bed] = client.submit(prepare_task, m.config.to_toml(),
                                        str(out / BEDS / f"{m.bed}.h5"), pure=False,
                                        key=("bed", m.bed, run_id), priority=rank[m.name])
        pull = client.submit(pulloff_task, str(out / m.name), beds.get(m.bed), report,
                             m.config.time.threads, figures, pure=False,
                             key=("pulloff", m.name, run_id), priority=rank[m.name])
        futures[m.name].update(bed=beds.get(m.bed), pulloff=pull)
    return {m.name: futures[m.name] for m in sweep.members}


def run_sweep(sweep: Sweep, out: Path, *, scheduler: str | None = None,
              workers: int | None = None, threads_per_run: int = 1, report: bool = True,
              show: Callable[[dict[str, MemberState], str], None] | None = None,
              every: float = 1.0, longest_first: bool = False,
              only: list[str] | None = None, figures: bool = True
              ) -> dict[str, MemberState]:
    """Run every member of `sweep` under OUT to its end (and its report); returns the
    members' final states. `scheduler`: the address of a running Dask scheduler; default
    a LocalCluster of `workers` (default cores / threads_per_run) processes. `show` is
    called with the states and the dashboard address every `every` seconds.
    `longest_first`: start the costliest pull-offs first (see `submit`). `only`: run
    just the members matching these shell-style patterns (`Sweep.select`); the folder
    is still made for the whole sweep, so a later run without them does the rest.
    `figures`: False gives each member's report its numbers alone (what `intrudem
    ensemble` reads), a small part of a report's time."""
    from distributed import Client

    check_positive("threads per run", threads_per_run)
    sweep.select(only)  # a pattern matching nothing is refused before anything is written
    n = workers if workers is not None else max(cores() // threads_per_run, 1)
    check_positive("workers", n)
    cluster = client = None
    if scheduler is not None:  # reached before anything is written
        try:
            client = Client(scheduler, timeout=20)
        except (OSError, ValueError) as err:
            raise IntrudemError(f"cannot reach the Dask scheduler at {scheduler}: "
                                f"{err}") from None
    try:
        sweep = prepare_folder(sweep, out, threads_per_run).select(only)
        import dask

        durations = dask.config.get("distributed.scheduler.default-task-durations", {})
        dask.config.set({"distributed.scheduler.default-task-durations":
                         {**DURATIONS, **durations}})
        if client is None:
            cluster = local_cluster(n, threads_per_run)
            client = Client(cluster)
        return _drive(client, sweep, out, report, show, every, longest_first, figures)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _drive(client, sweep: Sweep, out: Path, report: bool, show, every: float,
           longest_first: bool, figures: bool = True):
    """Probe, submit, and follow the members to their end."""
    states = {m.name: MemberState(m.name) for m in sweep.members}
    beds_of = {m.name: m.bed for m in sweep.members}
    probe(client, out)
    client.subscribe_topic(TOPIC, lambda event: _on_event(states, beds_of, event[1]))
    futures = submit(client, sweep, out, report, longest_first, figures)
    link = client.dashboard_link or ""
    while True:
        pending = _collect(states, futures)
        if show:
            show(states, link)
        if not pending:
            return states
        time.sleep(every)


def _on_event(states: dict[str, MemberState], beds_of: dict[str, str], msg: dict):
    names = ([msg["member"]] if msg["member"] in states else
             [n for n, b in beds_of.items() if b == msg["member"]])  # a bed's users
    for name in names:
        s = states[name]
        if "warning" in msg:
            if msg["warning"] not in s.warnings:
                s.warnings.append(msg["warning"])
            continue
        if s.status in ("done", "failed"):
            continue
        if s.status != msg["stage"]:
            s.status, s.since = msg["stage"], None
        s.done, s.total, s.info = msg["done"], msg["total"], msg["info"]
        if s.since is None:
            s.since = (time.monotonic(), s.done)


def _collect(states: dict[str, MemberState], futures: dict[str, dict]) -> int:
    """Update the states from the futures; returns how many members are still open."""
    pending = 0
    for name, f in futures.items():
        s = states[name]
        if s.status in ("done", "failed"):
            continue
        for stage in ("bed", "pulloff", "report"):
            fut = f[stage]
            if fut is not None and fut.status in ("error", "cancelled"):
                if fut.status == "cancelled":  # e.g. the scheduler went away
                    s.status, s.error = "failed", f"{stage}: cancelled by Dask"
                else:
                    err = fut.exception()
                    if stage == "pulloff" and s.status == "report":  # its report failed
                        stage = "report"
                    s.status, s.error = "failed", f"{stage}: {type(err).__name__}: {err}"
                break
        else:
            if s.status == "bed" and f["bed"] is not None and f["bed"].status == "finished":
                s.status, s.info = "waiting", "bed ready"
            pull = f["pulloff"]
            if s.resumed_from is None and (pull is None or pull.status == "finished"):
                outcome = (pull.result() if pull is not None else
                           {"start": "found complete", "resumed_from": 0})
                s.start, s.resumed_from = outcome["start"], outcome["resumed_from"]
                if f["report"] is not None and s.status != "report":
                    s.status, s.since, s.info, s.done, s.total = "report", None, "", 0.0, None
            last = f["report"] or pull
            if last is None or last.status == "finished":
                s.status, s.done, s.total = "done", 1.0, 1.0
                s.info = s.start + (f" from sample {s.resumed_from}"
                                    if s.start == "resumed" else "")
        if s.status not in ("done", "failed"):
            pending += 1
    return pending
