"""`intrudem sweep` when things go wrong mid-run: a worker SIGKILLed in the middle of a
pull-off, the client killed then resumed, an existing Dask cluster; each member is still
bit-identical to the same member run on its own with `intrudem run`. (In a module of its
own: its fixture is independent of test_sweep.py's, and the two run side by side.)"""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from intrudem.io.runfile import open_run

from support import SMALL, SWEEP, assert_identical, intrudem, write_sweep

SLOW = SWEEP.replace("[0.02, 0.03]", "[0.01]")  # half the speed: caught mid-run
SLOW_MEMBERS = ["pulloff.velocity=0.01_seed-3", "pulloff.velocity=0.01_seed-4"]


@pytest.fixture(scope="module")
def slow_serial(tmp_path_factory):
    """The slow members run on their own with `intrudem run`."""
    root = tmp_path_factory.mktemp("slow")
    write_sweep(root, SLOW, base=SMALL)
    from intrudem.sweep import load_sweep

    for m in load_sweep(root / "sweep.toml").members:
        # checkpointed at the end alone: the same numbers, a third of the time
        cfg = m.config.replace({"checkpoint.interval": 600.0})
        (root / f"{m.name}.toml").write_text(cfg.to_toml())
        r = intrudem("run", root / f"{m.name}.toml", "--out", root / "serial" / m.name)
        assert r.returncode == 0, r.stderr
    return root / "serial"


def start_and_catch(path: Path, out: Path):
    """Start `intrudem sweep` on 2 workers; return (its Popen, the process that holds the
    first member's run lock once its pull-off is under way)."""
    import psutil

    env = dict(os.environ, INTRUDEM_PROGRESS_EVERY="0.5")
    sweep = subprocess.Popen([sys.executable, "-m", "intrudem.cli", "sweep", str(path),
                              "--out", str(out), "--workers", "2", "--no-report"],
                             stderr=subprocess.PIPE, text=True, env=env)
    target = out / SLOW_MEMBERS[0]
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and sweep.poll() is None:
        time.sleep(0.05)
        if not (target / "run.h5").exists():
            continue
        for child in psutil.Process(sweep.pid).children(recursive=True):
            try:
                if any(f.path == str(target / ".lock") for f in child.open_files()):
                    time.sleep(0.5)  # well into the pull-off
                    return sweep, child
            except psutil.Error:
                continue
    sweep.kill()
    raise AssertionError("the pull-off was not seen running")


def test_killed_worker_resumes_its_member(slow_serial, tmp_path):
    """SIGKILL of the worker process in the middle of a pull-off: Dask starts a new
    worker and reruns the task, which resumes the member from its checkpoint; both
    members end bit-identical to serial runs."""
    path = write_sweep(tmp_path, SLOW, base=SMALL)
    sweep, worker = start_and_catch(path, tmp_path / "out")
    worker.kill()
    _, err = sweep.communicate(timeout=300)
    assert sweep.returncode == 0, err
    assert f"{SLOW_MEMBERS[0]}: done 100.0 % resumed from sample" in err
    for name in SLOW_MEMBERS:
        assert_identical(open_run(tmp_path / "out" / name), open_run(slow_serial / name))


def test_killed_client_then_resume(slow_serial, tmp_path):
    """SIGKILL of `intrudem sweep` itself: its local workers go with it; --resume
    continues the members from their checkpoints."""
    import psutil

    path = write_sweep(tmp_path, SLOW, base=SMALL)
    out = tmp_path / "out"
    sweep, worker = start_and_catch(path, out)
    sweep.kill()
    sweep.communicate(timeout=60)
    psutil.wait_procs([worker], timeout=30)  # the orphaned worker stops too
    assert not worker.is_running()
    r = intrudem("sweep", "--resume", out, "--workers", "2", "--no-report")
    assert r.returncode == 0, r.stderr
    assert f"{SLOW_MEMBERS[0]}: done 100.0 % resumed from sample" in r.stderr
    for name in SLOW_MEMBERS:
        assert_identical(open_run(out / name), open_run(slow_serial / name))


def test_an_existing_dask_cluster(slow_serial, tmp_path):
    """--scheduler: the members run on a cluster started elsewhere (here a LocalCluster
    of this test), and its workers are probed for the folder first."""
    from distributed import LocalCluster

    path = write_sweep(tmp_path, SLOW.replace("seeds = 2", "seeds = 1"), base=SMALL)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        r = intrudem("sweep", path, "--out", tmp_path / "out", "--no-report",
                     "--scheduler", cluster.scheduler_address)
    assert r.returncode == 0, r.stderr
    assert_identical(open_run(tmp_path / "out" / SLOW_MEMBERS[0]),
                     open_run(slow_serial / SLOW_MEMBERS[0]))
