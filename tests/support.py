"""Helpers shared by the test modules: the smallest workflow's configuration, the
`intrudem` command in a subprocess, the bit-for-bit comparison of two runs, synthetic
drag forces, cones and contact tables."""
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import tomli_w

from intrudem.io.runfile import CONTACT_FIELDS
from intrudem.engine.state import Contacts

# a bed of 60 disks rained into a 40 mm cell: the smallest complete workflow
SMALL = {
    "seed": 3,
    "cell": {"width": 0.04, "height": 0.1},
    "particles": {"count": 60},
    "contact": {"kn": 1e6},
    "time": {"dt_fraction": 0.1},
    "preparation": {"method": "rain", "relax_time": 0.4, "top": 0.2},
    "pulloff": {"velocity": 0.02, "stop_height": 0.012},
    "recording": {"interval": 0.004, "frame_interval": 0.001},
    "checkpoint": {"interval": 1e-6},  # a checkpoint after every sample
}


# SMALL checkpointed only at its end: each checkpoint rewrites the run file, which
# triples a SMALL run's time; for the tests that kill nothing
SMALL_UNKILLED = {**SMALL, "checkpoint": {"interval": 600.0}}

# the sweep tests' sweep file: 2 seeds x 2 pull-off speeds over the small bed
SWEEP = """base = "small.toml"
[sweep]
seeds = 2
"pulloff.velocity" = [0.02, 0.03]
"""


def write_sweep(folder: Path, text: str = SWEEP, base: dict = SMALL_UNKILLED) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "small.toml").write_text(tomli_w.dumps(base))
    (folder / "sweep.toml").write_text(text)
    return folder / "sweep.toml"


# the small bed, deeper, pulled 8 mm and filmed every 0.01 s: long enough for drag events
# (ruptures) within the filmed pairs (the camera, PIV and experiment tests)
FILMED = {**SMALL, "particles": {"count": 150},
          "pulloff": {"velocity": 0.02, "duration": 0.4},
          "recording": {"interval": 0.002, "frame_every": "time", "frame_interval": 0.01,
                        "contacts": False},
          "checkpoint": {"interval": 120.0}}


def run_folder(root: Path, config: dict) -> Path:
    """`intrudem run` of `config` into root/run (root/small.toml its file); returns root."""
    cfg = root / "small.toml"
    cfg.write_text(tomli_w.dumps(config))
    r = intrudem("run", str(cfg), "--out", str(root / "run"))
    assert r.returncode == 0, r.stderr
    return root


# commands run in a process of their own even without options: a sweep starts a Dask
# cluster of processes and stops them (and may be killed by a test)
OWN_PROCESS = {"sweep"}


def intrudem(*args, **kw):
    """Run the `intrudem` command; returns a CompletedProcess (args, returncode, stdout,
    stderr). In this process through the app's entry point (CliRunner: the same code,
    without the 2-3 s of imports a new interpreter pays), unless options of
    subprocess.run are given (an environment with a fault to inject, ...) or the
    command is in OWN_PROCESS. An exception escaping the app is printed to stderr with
    its traceback, as a process would."""
    if kw or str(args[0]) in OWN_PROCESS:
        return intrudem_process(*args, **kw)
    return intrudem_here(*args)


def intrudem_process(*args, **kw):
    """Run the `intrudem` command in a subprocess (`python -m intrudem.cli`)."""
    return subprocess.run([sys.executable, "-m", "intrudem.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600, **kw)


def intrudem_here(*args):
    """Run the `intrudem` command in this process (the console entry point, `main`, with
    stdout and stderr captured), the signal handlers it sets restored after."""
    import contextlib
    import io
    import signal
    import traceback

    from intrudem.cli import main

    argv = [str(a) for a in args]
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else 1
            except Exception as exc:  # escaped the app: printed as a process would
                code = 1
                print("Traceback (most recent call last):\n"
                      + "".join(traceback.format_exception(exc)), file=sys.stderr)
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
    return subprocess.CompletedProcess(["intrudem", *argv], code, out.getvalue(),
                                       err.getvalue())


def assert_identical(a, b):
    """Two complete runs with equal time series, frames (disks, contacts, walls) and
    final checkpoints, bit for bit (np.array_equal)."""
    assert a.status == b.status == "complete"
    assert a.timeseries.keys() == b.timeseries.keys()
    for k in a.timeseries:
        assert np.array_equal(a.timeseries[k], b.timeseries[k], equal_nan=True), k
    assert a.n_frames == b.n_frames
    for k in range(a.n_frames):
        fa, fb = a.frame(k), b.frame(k)
        for name in ("position", "velocity", "spin"):
            assert np.array_equal(getattr(fa, name), getattr(fb, name)), (k, name)
        for name in CONTACT_FIELDS:
            assert np.array_equal(getattr(fa.contacts, name), getattr(fb.contacts, name)), \
                (k, name)
        assert np.array_equal(fa.walls, fb.walls), k
    ca, cb = a.checkpoint(), b.checkpoint()
    for name in ("position", "velocity", "spin", "pair_ft", "wall_ft"):
        assert np.array_equal(getattr(ca, name), getattr(cb, name)), name


def saw_tooth(events_at, h, *, load=40.0, base=60.0, noise=0.0, seed=0):
    """A force that rises linearly by `load` N/m and drops at once at each height of
    `events_at` [m], plus Gaussian noise [N/m]."""
    f = np.full_like(h, base)
    edges = np.concatenate([[h[0]], events_at])
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (h >= a) & (h < b)
        f[sel] = base + load * (h[sel] - a) / (b - a)
    f[h >= edges[-1]] = base
    return f + np.random.default_rng(seed).normal(0.0, noise, h.shape)


def wedge(beta_deg, length=0.01, y_top=0.001, width=0.1, soft=5e-4, offset=0.0,
          level=None):
    """v* = 1 inside a cone opening at beta from the horizontal from x = +-(L/2 + offset)
    [m] at the top face, 0 outside, with smooth edges (v* = 0.5 on the sides; with
    `level`, v* = level on them instead: a cone fit at that threshold sees sides at
    exactly offset beyond the tips); grid 0.5 mm, intruder centre at x = 0."""
    x = np.arange(-width / 2, width / 2 + 1e-9, 5e-4)
    y = np.arange(-0.02, 0.12, 5e-4)
    X, Y = np.meshgrid(x, y)
    reach = 0.5 * length + offset + np.clip(Y - y_top, 0, None) / math.tan(
        math.radians(beta_deg))
    if level is not None:  # v* = 1 / (1 + exp(u)) = level at u = ln(1 / level - 1)
        reach = reach - soft * math.log(1.0 / level - 1.0)
    v = 1.0 / (1.0 + np.exp((np.abs(X) - reach) / soft))
    v[Y < y_top] = 0.0
    return v, x, y


def contact_table(rows):
    """rows: (i, j, normal_x, normal_y, F_n, F_t, mu_star)."""
    a = np.array(rows, dtype=float)
    zero = np.zeros(len(a))
    return Contacts(i=a[:, 0].astype(int), j=a[:, 1].astype(int), point=np.zeros((len(a), 2)),
                    normal=a[:, 2:4], overlap=zero, normal_force=a[:, 4],
                    tangential_force=a[:, 5], rolling_moment=zero, mu_star=a[:, 6])


# where tests leave what a person may want to look at (screenshots): build/ is ignored by git
ARTEFACTS = Path(__file__).resolve().parents[1] / "build" / "test-artefacts"


def chromium() -> str | None:
    """The Chromium (or Chrome) on this machine, None when there is none."""
    import shutil

    return next(filter(None, map(shutil.which, ("chromium", "chromium-browser",
                                                "google-chrome"))), None)


def browser_check(page: Path, screenshot: Path, width: int = 1280) -> dict:
    """Open the HTML file `page` in headless Chromium (playwright) at `width` px and
    report {'console': [console messages of level error and page errors], 'failed':
    [requests that failed], 'broken_images': [src of images that did not load],
    'scroll_width': the page's width [px], 'images': count}; a full-page screenshot goes
    to `screenshot`. Skips the test, with the reason, when playwright or Chromium is
    missing."""
    import pytest

    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed")
    browser_path = chromium()
    if browser_path is None:
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium)")
    out = {"console": [], "failed": []}
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=browser_path,
                                    args=["--no-sandbox", "--disable-gpu"])
        try:
            view = browser.new_page(viewport={"width": width, "height": 900})
            view.on("console", lambda m: m.type == "error" and out["console"].append(m.text))
            view.on("pageerror", lambda e: out["console"].append(str(e)))
            view.on("requestfailed", lambda r: out["failed"].append(r.url))
            view.goto(Path(page).resolve().as_uri(), wait_until="load")
            out.update(view.evaluate("""() => ({
                scroll_width: document.documentElement.scrollWidth,
                images: document.images.length,
                broken_images: Array.from(document.images)
                    .filter(i => !(i.complete && i.naturalWidth > 0))
                    .map(i => (i.getAttribute('src') || '').slice(0, 60))})"""))
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            view.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return out
