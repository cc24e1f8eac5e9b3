"""The `intrudem` command: thin commands over the public API.

Exit status: 0 done, 2 bad input or unreadable file (one line on stderr), 1 a run that
became unphysical, 130 interrupted (Ctrl-C or SIGTERM; a checkpoint was written).
"""
from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from .errors import IntrudemError, SimulationError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,  # help texts hold units such as [m/s]
                  help="2D DEM of an intruder pulled through a granular bed.")
config_app = typer.Typer(no_args_is_help=True, help="Presets and configuration files.")
export_app = typer.Typer(no_args_is_help=True, help="Export a run for other tools.")
app.add_typer(config_app, name="config")
app.add_typer(export_app, name="export")

CONFIG_HELP = "a TOML file or a preset name (paper, stiff, fast, quick)"


def _fail(message: str, code: int = 2):
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _guard(fn):
    """Run fn() turning our errors into one line and an exit status."""
    try:
        return fn()
    except IntrudemError as err:
        _fail(str(err))
    except SimulationError as err:
        _fail(f"the simulation became unphysical: {err}", 1)
    except OSError as err:
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        _fail(f"{where}{err.strerror or err}")
    except KeyboardInterrupt:
        _fail("interrupted", 130)


@app.callback()
def _main():
    """2D DEM of an intruder pulled through a granular bed."""
    # SIGTERM (a batch system, a shutdown) stops like Ctrl-C; the pull-off loop replaces
    # both with a handler that checkpoints first
    signal.signal(signal.SIGTERM, signal.default_int_handler)


def _load(config: str):
    from . import config as cfgmod

    return cfgmod.load(config)


# ---------------------------------------------------------------- config
@config_app.command("show")
def config_show(preset: str = typer.Argument(..., help="paper, stiff, fast or quick")):
    """Print a preset as TOML, to start one's own file from."""
    from . import config as cfgmod

    cfg = _guard(lambda: cfgmod.preset(preset))
    typer.echo(f"# {preset}: {restitution_line(cfg.law)}\n" + cfg.to_toml(), nl=False)


def restitution_line(law) -> str:
    """The nominal and the effective normal restitution of a contact law, in words."""
    mode = "exact" if law.exact_restitution else "nominal"
    return (f"normal restitution e = {law.restitution:g} ({mode} damping, zeta = "
            f"{law.zeta:.4f}): a binary impact rebounds with e = "
            f"{law.effective_restitution:.4f}")


@config_app.command("check")
def config_check(config: str = typer.Argument(..., help=CONFIG_HELP)):
    """Validate a configuration: exit 0 when valid, 2 with the error otherwise."""
    cfg = _guard(lambda: _load(config))
    typer.echo(f"{config}: valid ({cfg.particles.count} disks, k_n = {cfg.law.kn:.3g} N/m, "
               f"dt = {cfg.time_step:.3g} s = {cfg.time_step / cfg.dt_critical:.3g} dt_c, "
               f"{cfg.preparation.method} filling)")
    typer.echo(restitution_line(cfg.law))


# ---------------------------------------------------------------- preparation
def _prepare(cfg, out: Path):
    from .io.bed import save_bed
    from .progress import Reporter
    from .scenarios.fill import prepare

    rep = Reporter(f"preparing a bed of {cfg.particles.count} disks "
                   f"({cfg.preparation.method} filling)")
    try:
        sim, report = prepare(cfg, lambda phase, sim, left: rep.update(
            0, None, f"{phase}: t = {sim.time:.3f} s"
            + (f", {left} disks in the hopper" if left >= 0 else "")
            + f"  {sim.thread_note}", step=sim.step))
    except KeyboardInterrupt:
        rep.close()
        _fail("interrupted during the preparation; no bed was written", 130)
    save_bed(out, sim, cfg, report)
    if not report.at_rest:
        rep.console.print(f"warning: the bed did not reach rest within preparation."
                          f"relax_time = {cfg.preparation.relax_time} s (velocities were set "
                          "to zero); consider a longer relax_time", highlight=False)
    rep.close(f"bed written to {out}: {report.clogs} clogs cleared, surface at "
              f"{report.bed_height * 1e3:.1f} mm (top {report.bed_top * 1e3:.1f} mm), "
              f"{report.simulated_time:.2f} s simulated in {report.wall_time:.0f} s")
    return report


@app.command("prepare")
def prepare_cmd(config: str = typer.Argument(..., help=CONFIG_HELP),
                out: Path = typer.Option(..., "--out", help="bed file to write (.h5)")):
    """Prepare a bed (hopper or rain filling) and save it for any number of runs."""
    cfg = _guard(lambda: _load(config))
    if out.is_dir():
        _fail(f"{out} is a folder; give a file name such as {out / 'bed.h5'}")
    if out.exists():
        _fail(f"{out} exists; choose another name (a bed is never overwritten)")
    _guard(lambda: out.parent.mkdir(parents=True, exist_ok=True))
    _guard(lambda: _prepare(cfg, out))


# ---------------------------------------------------------------- pull-off
def _pull(run, run_dir: Path):
    from .plots.drag import plot_drag
    from .progress import Reporter
    from .scenarios.pulloff import expected_records

    cfg = run.cfg
    total = expected_records(run.driver, cfg.pulloff.velocity, run.sim.dt)
    rep = Reporter(f"pull-off in {run_dir}: V = {cfg.pulloff.velocity * 1e3:g} mm/s, "
                   f"{len(run.sim.mass)} disks, dt = {run.sim.dt:.3g} s")

    def show(sim, driver, row):
        rep.update(driver["records"], total,
                   f"t = {sim.time:.3f} s  H = {row.get('intruder_height', 0) * 1e3:.2f} mm"
                   f"  drag = {row.get('drag_force', 0):.3g} N/m  {sim.thread_note}",
                   step=sim.step)

    def stop(signum, frame):
        run.stop_requested = True

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        status = run.run(show)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if status == "interrupted":
        rep.close(f"interrupted at t = {run.sim.time:.4f} s; checkpoint written; continue "
                  f"with: intrudem resume {run_dir}")
        raise typer.Exit(130)
    from .io.runfile import open_run

    r = open_run(run_dir)
    ts = r.timeseries
    png = plot_drag(ts["intruder_height"], ts["drag_force"], run_dir / "drag_force.png",
                    f"{len(r.diameter)} disks, V = {cfg.pulloff.velocity * 1e3:g} mm/s")
    rep.close(f"complete: {len(ts['time'])} samples, {r.n_frames} frames in "
              f"{r.path}; peak drag {ts['drag_force'].max():.4g} N/m; plot {png}")


@app.command("run")
def run_cmd(config: str = typer.Argument(..., help=CONFIG_HELP),
            out: Optional[Path] = typer.Option(
                None, "--out", help="run folder to create; default runs/NAME, or "
                "runs/NAME-2, -3 ... when taken"),
            bed: Optional[Path] = typer.Option(None, help="a prepared bed file; default: "
                                               "prepare one into RUN_DIR/bed.h5")):
    """Prepare a bed (unless --bed is given), then pull the intruder off."""
    from .io.bed import Bed
    from .io.files import RunLock, copy_atomic

    cfg = _guard(lambda: _load(config))
    if out is None:
        out = _free_folder(Path("runs") / Path(config).stem)
        typer.echo(f"run folder: {out}")
    if out.exists() and not out.is_dir():
        _fail(f"{out} exists and is not a folder")
    if (out / "run.h5").exists() or (out / "config.toml").exists():
        _fail(f"{out} already holds a run; continue it with 'intrudem resume {out}' or "
              "choose another --out")
    bed_obj = _guard(lambda: Bed(bed)) if bed is not None else None
    if bed_obj is not None:
        _guard(lambda: bed_obj.check_compatible(cfg))
    _guard(lambda: out.mkdir(parents=True, exist_ok=True))
    with _guard(lambda: RunLock(out)):
        _guard(lambda: (out / "config.toml").write_text(cfg.to_toml()))
        if bed is not None:  # a copy, so that the run folder is self-contained
            _guard(lambda: copy_atomic(bed, out / "bed.h5"))
        _start(cfg, out)


def _free_folder(base: Path) -> Path:
    """base, or base-2, base-3 ...: the first that does not exist."""
    k, path = 1, base
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}-{k}")
    return path


def _start(cfg, run_dir: Path):
    """Prepare RUN_DIR/bed.h5 if it is missing, then start and do the pull-off."""
    from .io.bed import Bed
    from .scenarios.pulloff import PullOff

    if not (run_dir / "bed.h5").exists():
        _guard(lambda: _prepare(cfg, run_dir / "bed.h5"))
    run = _guard(lambda: PullOff.start(cfg, Bed(run_dir / "bed.h5"), run_dir))
    _guard(lambda: _pull(run, run_dir))


@app.command("resume")
def resume_cmd(run_dir: Path = typer.Argument(..., help="the run folder")):
    """Continue a run stopped in any way (Ctrl-C, SIGKILL, a lost machine)."""
    from . import config as cfgmod
    from .io.files import RunLock
    from .scenarios.pulloff import PullOff

    if not run_dir.is_dir():
        _fail(f"{run_dir}: no such run folder")
    if not ((run_dir / "run.h5").exists() or (run_dir / "config.toml").exists()):
        _fail(f"{run_dir}: not a run folder (no run.h5 or config.toml)")
    with _guard(lambda: RunLock(run_dir)):
        if (run_dir / "run.h5").exists():
            run = _guard(lambda: PullOff.resume(run_dir))
            for w in run.warnings:
                typer.echo(f"warning: {w}", err=True)
            _guard(lambda: _pull(run, run_dir))
        else:  # stopped before the pull-off began: redo what is missing
            _start(_guard(lambda: cfgmod.load(run_dir / "config.toml")), run_dir)


# ---------------------------------------------------------------- inspection
def run_summary(path: Path) -> dict:
    """What a run holds, how far it got and its key figures (JSON-able)."""
    import numpy as np

    from .io.runfile import open_run
    from .scenarios.pulloff import expected_records

    r = open_run(path)
    ts, cfg, d = r.timeseries, r.config, r.driver
    n = len(ts["time"])
    dt = r.attrs.get("dt")
    total = expected_records(d, cfg.pulloff.velocity, float(dt)) if d and dt else None
    out = {"path": str(r.path), "status": r.status, "error": r.attrs.get("error"),
           "intrudem_version": r.attrs.get(
        "intrudem_version"), "particles": len(r.diameter), "kn [N/m]": r.attrs.get("kn"),
        "dt [s]": r.attrs.get("dt"), "velocity [m/s]": cfg.pulloff.velocity,
        "restitution [-]": cfg.law.restitution,
        "damping": cfg.material.damping, "zeta [-]": cfg.law.zeta,
        "effective_restitution [-]": cfg.law.effective_restitution,
        "bed_height [m]": r.attrs.get("bed_height"), "bed_clogs": r.attrs.get("bed_clogs"),
        "samples": n, "frames": r.n_frames,
        "wall_time [s]": {k: r.attrs.get(f"wall_time_{k}") for k in
                          ("stepping", "recording", "writing")},
        "progress": None if not total else round(min(n / total, 1.0), 4)}
    if n:
        k = int(np.argmax(ts["drag_force"].values))
        out.update({"time [s]": float(ts["time"][-1]),
                    "intruder_height [m]": float(ts["intruder_height"][-1]),
                    "peak_drag [N/m]": float(ts["drag_force"][k]),
                    "peak_height [m]": float(ts["intruder_height"][k]),
                    "mean_drag [N/m]": float(ts["drag_force"].mean())})
    return out


@app.command("info")
def info_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
             as_json: bool = typer.Option(False, "--json", help="print JSON")):
    """What a run holds, how far it got, and its key figures."""
    summary = _guard(lambda: run_summary(run))
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    for k, v in summary.items():
        typer.echo(f"{k:>22}: {v:.6g}" if isinstance(v, float) else f"{k:>22}: {v}")


@export_app.command("vtk")
def export_vtk_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
                   out: Optional[Path] = typer.Option(None, help="folder for the series; "
                                                      "default RUN_DIR/vtk"),
                   every: int = typer.Option(1, help="export every n-th frame")):
    """Write a ParaView series: disks, contacts as lines (F_n, mu_star), walls, intruder."""
    from .io.runfile import open_run, run_file
    from .io.vtk import export_vtk

    r = _guard(lambda: open_run(run))
    target = out if out is not None else run_file(run).parent / "vtk"
    paths = _guard(lambda: export_vtk(r, target, every=every))
    typer.echo(f"wrote {len(paths)} files to {target} (open the .pvd files in ParaView)")


def _numbers(option: str, text: str | None, count: int | None, what: str, kind=float):
    """'a,b,c' -> a tuple of `count` numbers (any number of them for None); None stays
    None."""
    if text is None:
        return None
    try:
        values = tuple(kind(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or (count is not None and len(values) != count):
        _fail(f"{option} {text!r}: give {count or 'comma-separated'} numbers {what}")
    return values


def _frames(spec: str | None, n: int) -> list[int]:
    """'a:b:c' (a slice) or 'i,j,k' -> frame indices; None -> all."""
    if spec is None:
        return list(range(n))
    try:
        if ":" in spec:
            parts = [int(p) if p else None for p in spec.split(":")]
            return list(range(n))[slice(*parts)]
        picked = [int(p) for p in spec.split(",")]
    except ValueError:
        _fail(f"--frames {spec!r}: give a slice such as 0:10:2 or a list such as 0,5,9")
    bad = [k for k in picked if not -n <= k < n]
    if bad:
        _fail(f"--frames: frame {bad[0]} out of range (the run has {n})")
    return [k % n for k in picked]


@app.command("cg")
def cg_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
           out: Path = typer.Option(..., "--out", help="NetCDF file to write (.nc)"),
           frames: Optional[str] = typer.Option(None, help="frames: 0:10:2 or 0,5,9; "
                                                "default all"),
           w: Optional[float] = typer.Option(None, help="kernel width [m]; default 1.5 d"),
           dx: Optional[float] = typer.Option(None, help="grid spacing [m]; default d/8"),
           frame: str = typer.Option("lab", help="lab or intruder"),
           domain: Optional[str] = typer.Option(
               None, help="x0,x1,y0,y1 [m]; default the cell up to the bed top (lab) or "
               "-Lc/2,Lc/2,-4L,8L about the intruder"),
           average: bool = typer.Option(False, help="one time-averaged field instead"),
           stresses: bool = typer.Option(True, help="compute the stress tensors")):
    """Coarse-grain frames of a run into continuum fields (xarray, NetCDF)."""
    from .cg import CoarseGraining, fields_from_run, write_netcdf
    from .io.runfile import open_run
    from .progress import Reporter

    r = _guard(lambda: open_run(run))
    if out.is_dir():
        _fail(f"{out} is a folder; give a file name such as {out / 'fields.nc'}")
    picked = _frames(frames, r.n_frames)
    cfg = r.config
    if domain is None:
        if frame == "intruder":
            length = cfg.intruder.length
            box = (-cfg.cell.width / 2, cfg.cell.width / 2, -4 * length, 8 * length)
        else:
            box = (0.0, cfg.cell.width, 0.0,
                   float(r.attrs.get("bed_top", cfg.cell.height)) + cfg.particles.d_max)
    else:
        box = _numbers("--domain", domain, 4, "x0,x1,y0,y1 in metres")
    cg = _guard(lambda: CoarseGraining(cfg.particles.d_mean, box, w=w, dx=dx, frame=frame))
    rep = Reporter(f"coarse graining {len(picked)} frames of {r.path} on "
                   f"{len(cg.x)} x {len(cg.y)} nodes (w = {cg.w * 1e3:.2f} mm)")
    ds = _guard(lambda: fields_from_run(
        r, cg, picked, stresses=stresses, average=average,
        progress=lambda done, total: rep.update(done, total, f"frame {done}/{total}")))
    _guard(lambda: out.parent.mkdir(parents=True, exist_ok=True))
    _guard(lambda: write_netcdf(ds, out))
    rep.close(f"wrote {out}: {', '.join(ds.data_vars)[:80]}...")


# ---------------------------------------------------------------- PIV
@app.command("render")
def render_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
               out: Path = typer.Option(..., "--out", help="new folder for the images"),
               frames: Optional[str] = typer.Option(None, help="frames: 0:10:2 or 0,5,9; "
                                                    "default all"),
               px_per_d: float = typer.Option(35.0, help="pixels per mean bead diameter"),
               size: str = typer.Option("1392,1024", help="image width,height [px]"),
               anchor: float = typer.Option(0.25, help="height of the intruder's centre "
                                            "above the image's bottom edge, as a fraction "
                                            "of the image height"),
               noise: float = typer.Option(0.02, help="pixel noise (0-1 brightness)"),
               seed: int = typer.Option(0, help="seed of the highlights and the noise")):
    """Draw a run's frames as the experiment's camera would see them (PNG + camera.json)."""
    from .io.runfile import open_run
    from .piv.camera import render_run
    from .progress import Reporter

    r = _guard(lambda: open_run(run))
    picked = _frames(frames, r.n_frames)
    width, height = _numbers("--size", size, 2, "width,height in pixels", int)
    rep = Reporter(f"rendering {len(picked)} frames of {r.path} at {width} x {height} px")
    meta = _guard(lambda: render_run(
        r, out, frames=picked, px_per_d=px_per_d, size=(width, height), anchor=anchor,
        noise=noise, seed=seed,
        progress=lambda done, total: rep.update(done, total, f"image {done}/{total}")))
    rep.close(f"wrote {len(picked)} images and camera.json to {out} (frame interval "
              f"{meta['dt']:.4g} s, {meta['scale']:.1f} px/m)")


@app.command("piv")
def piv_cmd(images: Path = typer.Argument(..., help="folder of PNG/TIFF/BMP images"),
            out: Path = typer.Option(..., "--out", help="NetCDF file to write (.nc)"),
            dt: Optional[float] = typer.Option(None, help="time between images [s]; "
                                               "default camera.json's or 0.05"),
            scale: Optional[float] = typer.Option(None, help="calibration [px/m]; "
                                                  "required without camera.json"),
            camera_velocity: Optional[str] = typer.Option(
                None, help="vx,vy of the camera [m/s]; default camera.json's or 0,0"),
            roi: Optional[str] = typer.Option(None, help="x0,x1,y0,y1 [px] (columns, rows "
                                              "from the top-left); default camera.json's "
                                              "or the whole image"),
            mask: Optional[str] = typer.Option(None, help="fixed mask: an image (non-zero "
                                               "= masked) or a box x0,x1,y0,y1 [px]"),
            moving_mask: Optional[str] = typer.Option(
                None, help="box x0,x1,y0,y1 [px] in the first image that moves"),
            mask_velocity: str = typer.Option("0,0", help="lab velocity vx,vy of the "
                                              "moving mask [m/s]"),
            windows: str = typer.Option("64,32", help="window size of each pass [px]"),
            refinements: int = typer.Option(0, help="extra passes at the last window size"),
            overlap: float = typer.Option(0.5, help="window overlap (fraction)"),
            high_pass: float = typer.Option(3.0, help="width of the Gaussian background "
                                            "subtracted first [px]; 0: none"),
            t0: Optional[float] = typer.Option(None, help="time of the first image [s]; "
                                               "default camera.json's or 0"),
            origin: Optional[str] = typer.Option(None, help="x,y [px] of the point that "
                                                 "becomes (0, 0) m; default camera.json's "
                                                 "or the bottom-left corner"),
            frame: str = typer.Option("lab", help="lab or camera"),
            intruder_speed: Optional[float] = typer.Option(
                None, help="reference speed of v* [m/s]; default |camera velocity|"),
            s2n: float = typer.Option(1.05, help="signal-to-noise threshold (peak/mean)"),
            median: float = typer.Option(2.0, help="normalised median test threshold"),
            workers: Optional[int] = typer.Option(None, help="processes; default all cores"),
            use_camera_file: bool = typer.Option(True, "--camera-file/--no-camera-file",
                                                 help="take defaults from camera.json")):
    """Velocity fields of an image sequence by PIV (OpenPIV), one per image pair."""
    import numpy as np

    from .cg import write_netcdf
    from .piv.camera import read_camera
    from .piv.process import PIV, box_mask, image_files, image_shape, read_image
    from .progress import Reporter

    files = _guard(lambda: image_files(images))
    meta = _guard(lambda: read_camera(images)) if use_camera_file else None
    if out.is_dir():
        _fail(f"{out} is a folder; give a file name such as {out / 'piv.nc'}")
    shape = _guard(lambda: image_shape(files[0]))  # from the header
    kw = {"dt": 0.05, "camera_velocity": (0.0, 0.0)}
    heights = None
    if meta:
        names = [f["file"] for f in meta["frames"]]
        if [p.name for p in files] != names:
            _fail(f"{images}: the images do not match camera.json's list of "
                  f"{len(names)} frames; use --no-camera-file")
        # the camera's mean velocity over each pair: how far it moved between the images
        corner = np.array([f["corner"] for f in meta["frames"]], dtype=float)
        times = np.array([f["time"] for f in meta["frames"]], dtype=float)
        kw.update(dt=meta["dt"], scale=meta["scale"], origin=tuple(meta["origin"]),
                  camera_velocity=np.diff(corner, axis=0) / np.diff(times)[:, None],
                  intruder_speed=meta.get("intruder_speed"),
                  t0=meta["frames"][0]["time"])
        if meta.get("roi"):
            kw["roi"] = tuple(meta["roi"])
        if meta.get("mask"):
            kw["mask"] = box_mask(shape, [meta["mask"]])
        heights = [f["intruder_height"] for f in meta["frames"]]
    given = {"dt": dt, "scale": scale, "intruder_speed": intruder_speed, "t0": t0,
             "camera_velocity": _numbers("--camera-velocity", camera_velocity, 2,
                                         "vx,vy in m/s"),
             "roi": _numbers("--roi", roi, 4, "x0,x1,y0,y1 in pixels", int),
             "origin": _numbers("--origin", origin, 2, "x,y in pixels")}
    kw.update({k: v for k, v in given.items() if v is not None})
    if mask is not None:
        if "," in mask and not Path(mask).exists():
            box = _numbers("--mask", mask, 4, "x0,x1,y0,y1 in pixels")
            kw["mask"] = box_mask(shape, [box])
        else:
            kw["mask"] = _guard(lambda: read_image(mask)) != 0
    if "scale" not in kw:
        _fail("--scale (pixels per metre) is required when the folder has no camera.json")
    piv = _guard(lambda: PIV(
        windows=_numbers("--windows", windows, None, "in pixels", int),
        refinements=refinements, overlap=overlap, high_pass=high_pass, frame=frame,
        s2n_threshold=s2n,
        median_threshold=median,
        moving_mask=_numbers("--moving-mask", moving_mask, 4, "x0,x1,y0,y1 in pixels"),
        moving_mask_velocity=_numbers("--mask-velocity", mask_velocity, 2, "vx,vy in m/s"),
        **kw))
    _guard(lambda: piv.check_images(files))
    rep = Reporter(f"PIV of {len(files) - 1} image pairs in {images} (windows "
                   f"{'-'.join(map(str, piv.passes))} px, {piv.scale:.1f} px/m, "
                   f"dt = {piv.dt:.4g} s)" + (", settings from camera.json" if meta else ""))
    ds = _guard(lambda: piv.compute(
        files, workers=workers, intruder_height=heights,
        progress=lambda done, total: rep.update(done, total, f"pair {done}/{total}")))
    ds.attrs["source"] = str(images)
    _guard(lambda: out.parent.mkdir(parents=True, exist_ok=True))
    _guard(lambda: write_netcdf(ds, out))
    valid = float((ds.flag == 0).mean())
    rep.close(f"wrote {out}: {ds.sizes['time']} fields of {ds.sizes['x']} x "
              f"{ds.sizes['y']} vectors, {100 * valid:.1f} % valid"
              + ("" if ds.attrs["intruder_speed"] > 0 else "; v_star is NaN: the camera "
                 "does not move, give --intruder-speed"))


@app.command("compare")
def compare_cmd(piv: Path = typer.Argument(..., help="PIV fields (.nc from intrudem piv)"),
                cg: Path = typer.Argument(..., help="coarse-grained fields (.nc from "
                                          "intrudem cg)"),
                out: Path = typer.Option(..., "--out", help="folder for the results"),
                thresholds: str = typer.Option("0.25,0.75", help="v* zone limits"),
                spacing: Optional[float] = typer.Option(
                    None, help="common grid spacing [m]; default the coarser grid's")):
    """Compare PIV with coarse graining: metrics.json, speed maps and their difference."""
    from .cg import read_netcdf, write_netcdf
    from .io.files import replacing
    from .piv.compare import Comparison
    from .plots.piv import plot_comparison

    a, b = _guard(lambda: read_netcdf(piv)), _guard(lambda: read_netcdf(cg))
    cmp = _guard(lambda: Comparison(_numbers("--thresholds", thresholds, 2, "low,high"),
                                    spacing))
    metrics, common = _guard(lambda: cmp.compute(a, b))
    metrics["inputs"] = {"piv": str(piv), "cg": str(cg)}

    def write():
        out.mkdir(parents=True, exist_ok=True)
        with replacing(out / "metrics.json") as tmp:
            tmp.write_text(json.dumps(metrics, indent=2))
        write_netcdf(common, out / "common_grid.nc")
        return plot_comparison(common, metrics, out / "speed_maps")

    figures = _guard(write)
    for label, m in (("all points", metrics), ("time means", metrics["time_mean"])):
        typer.echo(f"{label}: RMS(v*) difference {m['rms_v_star_difference']:.3f}, "
                   f"correlation {m['correlation'] or float('nan'):.3f}, zone IoU "
                   + ", ".join(f"{z} {'-' if v is None else f'{v:.2f}'}"
                               for z, v in m["zone_iou"].items())
                   + f" over {m['points']} points")
    typer.echo(f"wrote {out / 'metrics.json'}, {out / 'common_grid.nc'}, "
               f"{', '.join(str(p) for p in figures)}")


# ---------------------------------------------------------------- report
@app.command("report")
def report_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
               out: Optional[Path] = typer.Option(None, help="folder for the report; "
                                                  "default RUN_DIR/report"),
               prominence: Optional[float] = typer.Option(
                   None, help="least rise and drop of a loading/rupture event [N/m]; "
                   "default 0.15 x the mean drag force"),
               separation: float = typer.Option(1e-3, help="least height between two "
                                                "events [m]"),
               smoothing: float = typer.Option(0.2e-3, help="moving average of the drag "
                                               "force over this much H [m]"),
               fit_range: Optional[str] = typer.Option(
                   None, help="H0,H1 [m] where the event drops are fitted against H; "
                   "default first to last event"),
               sliding: float = typer.Option(0.99, help="|mu*| above which a contact "
                                             "slides"),
               thresholds: str = typer.Option("0.25,0.75", help="v* zone limits"),
               snapshot_height: Optional[float] = typer.Option(
                   None, help="H of the single-frame figures [m]; default mid-depth"),
               animation_frames: int = typer.Option(40, help="frames of the movie; 0: none")):
    """Every analysis of the study on a run: figures, summary.json, report.html."""
    from .analysis import DragEvents, Friction, MobilityZones
    from .io.runfile import open_run, run_file
    from .progress import Reporter
    from .report import Report

    r = _guard(lambda: open_run(run))
    target = out if out is not None else run_file(run).parent / "report"
    rep = _guard(lambda: Report(
        drag=DragEvents(prominence=prominence, min_separation=separation,
                        smoothing=smoothing,
                        fit_range=_numbers("--fit-range", fit_range, 2, "H0,H1 in metres")),
        friction=Friction(sliding),
        zones=MobilityZones(_numbers("--thresholds", thresholds, 2, "low,high")),
        snapshot_height=snapshot_height, animation_frames=animation_frames))
    bar = Reporter(f"report on {r.path}: {r.n_frames} frames, {len(r.diameter)} disks")
    summary = _guard(lambda: rep.make(
        r, target, progress=lambda stage, done, total: bar.update(
            done, total, f"{stage} {done}/{total}")))
    d, c = summary["drag"], summary["cone"]
    bar.close(f"wrote {target}/report.html, summary.json and {len(summary['figures'])} "
              f"figures: {d['events']} events, spacing "
              f"{(d['event_spacing'] or float('nan')) * 1e3:.2f} mm, beta "
              f"{c['beta_deg'] or float('nan'):.1f} deg")


@app.command()
def version():
    """Print the intrudem version."""
    from . import __version__

    typer.echo(__version__)


def main():  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
