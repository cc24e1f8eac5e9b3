"""The `intrudem` command: thin commands over the public API.

Each command parses its arguments, calls one function of the API (most of them in
`intrudem.workflow`) and prints. Errors are turned into one line and an exit status in
one place (`_one_line_errors`; the parser's own usage errors in `main`): 0 done, 2 bad input or unreadable file (one line on
stderr), 1 a run that became unphysical, 130 interrupted (Ctrl-C or SIGTERM; a checkpoint
was written).
"""
from __future__ import annotations

import contextlib
import functools
import json
import math
import signal
import sys
from pathlib import Path
from typing import Callable, Literal, Optional

import typer

from .analysis.zones import THRESHOLDS
from .config.schema import PRESETS
from .errors import IntrudemError, SimulationError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,  # help texts hold units such as [m/s]
                  help="2D DEM of an intruder pulled through a granular bed.")
config_app = typer.Typer(no_args_is_help=True, help="Presets and configuration files.")
export_app = typer.Typer(no_args_is_help=True, help="Export a run for other tools.")
app.add_typer(config_app, name="config")
app.add_typer(export_app, name="export")
experiment_app = typer.Typer(no_args_is_help=True,
                             help="Measured pull-offs: experiment folders.")
app.add_typer(experiment_app, name="experiment")

CONFIG_HELP = f"a TOML file or a preset name ({', '.join(PRESETS)})"
# the zone limits of docs/model.md#analyses (analysis/zones.py)
ZONE_LIMITS = ",".join(f"{t:g}" for t in THRESHOLDS)


def _fail(message: str, code: int = 2):
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


@contextlib.contextmanager
def _one_line_errors():
    """Our errors as one line on stderr and an exit status (the module docstring)."""
    try:
        yield
    except IntrudemError as err:
        _fail(str(err))
    except SimulationError as err:
        _fail(f"the simulation became unphysical: {err}", 1)
    except OSError as err:
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        _fail(f"{where}{err.strerror or err}")
    except KeyboardInterrupt as err:  # errors.Interrupted says what was lost
        _fail(str(err) or "interrupted", 130)
    except MemoryError:  # numpy's request for one array larger than the machine's memory
        _fail("not enough memory for the arrays these options ask for (a finer grid, a "
              "larger domain or image than the machine holds)")


def _finite_options(kwargs: dict):
    """Every number option is a length, a time, a speed or a count of the study: nan and
    inf, which the parser takes as floats, are refused naming the option."""
    for name, value in kwargs.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise IntrudemError(f"--{name.replace('_', '-')} must be a finite number, got "
                                f"{value}")


def _command(group: typer.Typer, name: str | None = None, *,
             out: Literal["netcdf", "folder"] | None = None) -> Callable:
    """Register a command of `group` whose errors `_one_line_errors` reports. out: the
    command writes its `out` argument, a NetCDF file or a folder, which is checked to be
    writable before any computation (and, a file, to be NetCDF if it exists)."""
    def register(fn):
        @functools.wraps(fn)  # typer reads the options from fn's signature
        def command(*args, **kwargs):
            with _one_line_errors():
                _finite_options(kwargs)
                if out is not None and kwargs.get("out") is not None:
                    from .io.files import check_writable

                    check_writable(kwargs["out"], folder=out == "folder")
                    if out == "netcdf":
                        from .io.netcdf import check_replaceable

                        check_replaceable(kwargs["out"])
                return fn(*args, **kwargs)
        return group.command(name)(command)
    return register


@app.callback()
def _main(svg: bool = typer.Option(False, "--svg", help="also write every figure as SVG "
                                   "beside its PNG (for print)")):
    """2D DEM of an intruder pulled through a granular bed."""
    from .plots.common import VECTOR

    VECTOR.set(svg)  # for this command (each call sets it: tests call the app in process)
    # SIGTERM (a batch system, a shutdown) stops like Ctrl-C; the pull-off loop
    # (workflow) replaces both with a handler that checkpoints first
    signal.signal(signal.SIGTERM, signal.default_int_handler)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _load(config: str):
    from .config import schema as cfgmod

    return cfgmod.load(config)


def _reporter(title: str):
    """The progress bar the workflow reports to (a live bar, or plain lines)."""
    from .progress import Reporter

    return Reporter(title)


def _numbers(option: str, text: str | None, count: int | None, what: str, kind=float):
    """'a,b,c' -> a tuple of `count` numbers (any number of them for None); None stays
    None."""
    if text is None:
        return None
    try:
        values = tuple(kind(v) for v in text.split(","))
    except ValueError:
        values = ()
    if (not values or (count is not None and len(values) != count)
            or not all(math.isfinite(v) for v in values)):
        raise IntrudemError(f"{option} {text!r}: give {count or 'comma-separated'} finite "
                            f"numbers {what}")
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
    except (ValueError, TypeError):  # TypeError: more than three parts of a slice
        raise IntrudemError(f"--frames {spec!r}: give a slice such as 0:10:2 or a list "
                            "such as 0,5,9") from None
    bad = [k for k in picked if not -n <= k < n]
    if bad:
        raise IntrudemError(f"--frames: frame {bad[0]} out of range (the run has {n})")
    return [k % n for k in picked]


def _not_a_folder(out: Path, example: str):
    if out.is_dir():
        raise IntrudemError(f"{out} is a folder; give a file name such as {out / example}")


# ---------------------------------------------------------------- config
@_command(config_app, "show")
def config_show(preset: str = typer.Argument(..., help="a preset: paper, stiff, fast, "
                                              "cohesive, quick, blade or stick-slip")):
    """Print a preset as TOML, to start one's own file from."""
    from .config import schema as cfgmod

    cfg = cfgmod.preset(preset)
    typer.echo(f"# {preset}: {restitution_line(cfg.law)}\n# {bond_line(cfg)}\n"
               + cfg.to_toml(), nl=False)


@_command(config_app, "keys")
def config_keys():
    """Print every configuration key with its default and meaning (Markdown tables, made
    from the schema; the documentation site shows the same)."""
    from .config import reference_markdown

    typer.echo(reference_markdown())


def bond_line(cfg) -> str:
    """The bed's Bond number and its bridges, in words (or that it is dry)."""
    law = cfg.bridge_law
    if law is None:
        return "a dry bed (Bond number 0)"
    return (f"a wet bed: Bond number {cfg.bond_number:.3g} of the model ({1.5 * cfg.bond_number:.3g} "
            f"for the 3D beads), gamma = {law.tension:.3g} N/m, theta = "
            f"{cfg.capillary.contact_angle:g} deg, {law.volume:.3g} m^3 per bridge, wetted "
            f"{'as it lies' if cfg.capillary.wetting == 'settled' else 'while filling'}")


def restitution_line(law) -> str:
    """The nominal and the effective normal restitution of a contact law, in words."""
    mode = "exact" if law.exact_restitution else "nominal"
    return (f"normal restitution e = {law.restitution:g} ({mode} damping, zeta = "
            f"{law.zeta:.4f}): a binary impact rebounds with e = "
            f"{law.effective_restitution:.4f}")


@_command(config_app, "check")
def config_check(config: str = typer.Argument(..., help=CONFIG_HELP)):
    """Validate a configuration: exit 0 when valid, 2 with the error otherwise."""
    from .config.checks import check_new_run

    cfg = _load(config)
    check_new_run(cfg)  # `config check` answers for a run about to start
    typer.echo(f"{config}: valid ({cfg.particles.count} disks, k_n = {cfg.law.kn:.3g} N/m, "
               f"dt = {cfg.time_step:.3g} s = {cfg.time_step / cfg.dt_critical:.3g} dt_c, "
               f"{cfg.preparation.method} filling)")
    typer.echo(restitution_line(cfg.law))
    typer.echo(bond_line(cfg))


# ---------------------------------------------------------------- preparation, pull-off
@_command(app, "prepare")
def prepare_cmd(config: str = typer.Argument(..., help=CONFIG_HELP),
                out: Path = typer.Option(..., "--out", help="bed file to write (.h5)")):
    """Prepare a bed (hopper or rain filling) and save it for any number of runs."""
    from .workflow import prepare_bed

    prepare_bed(_load(config), out, progress=_reporter)


@_command(app, "run")
def run_cmd(config: str = typer.Argument(..., help=CONFIG_HELP),
            out: Optional[Path] = typer.Option(
                None, "--out", help="run folder to create; default runs/NAME, or "
                "runs/NAME-2, -3 ... when taken"),
            bed: Optional[Path] = typer.Option(None, help="a prepared bed file; default: "
                                               "prepare one into RUN_DIR/bed.h5")):
    """Prepare a bed (unless --bed is given), then pull the intruder off."""
    from .workflow import free_folder, new_run

    cfg = _load(config)
    if out is None:
        out = free_folder(Path("runs") / Path(config).stem)
        typer.echo(f"run folder: {out}")
    if new_run(cfg, out, bed, progress=_reporter) == "interrupted":
        raise typer.Exit(130)


@_command(app, "resume")
def resume_cmd(run_dir: Path = typer.Argument(..., help="the run folder"),
               threads: Optional[int] = typer.Option(
                   None, min=1, help="numba threads from here on; default the run's "
                   "time.threads (results do not depend on it)")):
    """Continue a run stopped in any way (Ctrl-C, SIGKILL, a lost machine)."""
    from .workflow import resume_run

    if resume_run(run_dir, progress=_reporter, threads=threads) == "interrupted":
        raise typer.Exit(130)


# ---------------------------------------------------------------- inspection
@_command(app, "info")
def info_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
             as_json: bool = typer.Option(False, "--json", help="print JSON")):
    """What a run holds, how far it got, and its key figures."""
    from .workflow import run_summary

    summary = run_summary(run)
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    for k, v in summary.items():
        typer.echo(f"{k:>22}: {v:.6g}" if isinstance(v, float) else f"{k:>22}: {v}")


@_command(export_app, "vtk", out="folder")
def export_vtk_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
                   out: Optional[Path] = typer.Option(None, help="folder for the series; "
                                                      "default RUN_DIR/vtk"),
                   every: int = typer.Option(1, help="export every n-th frame")):
    """Write a ParaView series: disks, contacts as lines (F_n, mu_star), walls, intruder."""
    from .io.runfile import open_run, run_file
    from .io.vtk import export_vtk

    r = open_run(run)
    target = out if out is not None else run_file(run).parent / "vtk"
    paths = export_vtk(r, target, every=every)
    typer.echo(f"wrote {len(paths)} files to {target} (open the .pvd files in ParaView)")


@_command(app, "cg", out="netcdf")
def cg_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
           out: Path = typer.Option(..., "--out", help="NetCDF file to write (.nc)"),
           frames: Optional[str] = typer.Option(None, help="frames: 0:10:2 or 0,5,9; "
                                                "default all"),
           burst: Optional[int] = typer.Option(None, help="the frames of burst K instead "
                                               "of --frames (with --velocity pair: the "
                                               "pairs of consecutive burst frames, as "
                                               "intrudem render --burst K then piv)"),
           w: Optional[float] = typer.Option(None, help="kernel width [m]; default 1.5 d"),
           dx: Optional[float] = typer.Option(None, help="grid spacing [m]; default d/8"),
           frame: str = typer.Option("lab", help="lab or intruder"),
           domain: Optional[str] = typer.Option(
               None, help="x0,x1,y0,y1 [m]; default the cell up to the bed top (lab) or "
               "-Lc/2,Lc/2,-4L,8L about the intruder"),
           average: bool = typer.Option(False, help="one time-averaged field instead"),
           stresses: bool = typer.Option(True, help="compute the stress tensors"),
           velocity: str = typer.Option("instant", help="instant (at each frame) or pair "
                                        "(the displacement from each frame to the next "
                                        "over the interval, as PIV sees it; no stresses)")):
    """Coarse-grain frames of a run into continuum fields (xarray, NetCDF)."""
    from .fields.cg import CoarseGraining, default_domain, fields_from_run
    from .io.netcdf import write_netcdf
    from .io.runfile import open_run

    r = open_run(run)
    _not_a_folder(out, "fields.nc")
    if burst is not None and frames is not None:
        _fail("give --frames or --burst, not both")
    whole = r  # the view below shares its open file: keep it
    if burst is not None:  # a view of the burst's frames: its pairs are consecutive
        r = whole.frames(whole.burst_frames(burst))
    picked = _frames(frames, r.n_frames)
    box = (default_domain(r, frame) if domain is None
           else _numbers("--domain", domain, 4, "x0,x1,y0,y1 in metres"))
    cg = CoarseGraining(r.config.particles.d_mean, box, w=w, dx=dx, frame=frame)
    rep = _reporter(f"coarse graining {len(picked)} frames of {r.path} on "
                    f"{len(cg.x)} x {len(cg.y)} nodes (w = {cg.w * 1e3:.2f} mm)")
    if velocity == "pair":  # a pair's first frame: the last frame has no next
        picked = [k % r.n_frames for k in picked if k % r.n_frames < r.n_frames - 1]
    ds = fields_from_run(r, cg, picked, stresses=stresses, average=average,
                         velocity=velocity,
                         progress=rep)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_netcdf(ds, out)
    rep.close(f"wrote {out}: {', '.join(ds.data_vars)[:80]}...")


# ---------------------------------------------------------------- PIV
@_command(app, "render", out="folder")
def render_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5"),
               out: Path = typer.Option(..., "--out", help="new folder for the images"),
               frames: Optional[str] = typer.Option(None, help="frames: 0:10:2 or 0,5,9; "
                                                    "default all"),
               burst: Optional[int] = typer.Option(None, help="the frames of burst K "
                                                   "(recording.burst_*: the camera's "
                                                   "rate) instead of --frames"),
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

    r = open_run(run)
    if burst is not None and frames is not None:
        _fail("give --frames or --burst, not both")
    picked = _frames(frames, r.n_frames) if burst is None else r.burst_frames(burst)
    width, height = _numbers("--size", size, 2, "width,height in pixels", int)
    rep = _reporter(f"rendering {len(picked)} frames of {r.path} at {width} x {height} px")
    meta = render_run(r, out, frames=picked, px_per_d=px_per_d, size=(width, height),
                      anchor=anchor, noise=noise, seed=seed,
                      progress=rep)
    rep.close(f"wrote {len(picked)} images and camera.json to {out} (frame interval "
              f"{meta['dt']:.4g} s, {meta['scale']:.1f} px/m)")


@_command(app, "piv", out="netcdf")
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
            workers: Optional[int] = typer.Option(None, min=1,
                                                  help="processes; default all cores"),
            use_camera_file: bool = typer.Option(True, "--camera-file/--no-camera-file",
                                                 help="take defaults from camera.json")):
    """Velocity fields of an image sequence by PIV (OpenPIV), one per image pair."""
    # local, as in every command: the CLI loads a command's modules only when it runs
    from .io.netcdf import write_netcdf
    from .piv.camera import piv_defaults, piv_of_folder, read_camera
    from .piv.process import PIV, fixed_mask, image_files, summary

    files = image_files(images)
    meta = read_camera(images) if use_camera_file else None
    _not_a_folder(out, "piv.nc")
    kw, shape = piv_defaults(files, meta)  # shape (rows, columns) from the first header
    given = {"dt": dt, "scale": scale, "intruder_speed": intruder_speed, "t0": t0,
             "camera_velocity": _numbers("--camera-velocity", camera_velocity, 2,
                                         "vx,vy in m/s"),
             "roi": _numbers("--roi", roi, 4, "x0,x1,y0,y1 in pixels", int),
             "origin": _numbers("--origin", origin, 2, "x,y in pixels")}
    kw.update({k: v for k, v in given.items() if v is not None})
    if mask is not None:  # a box x0,x1,y0,y1 [px], or an image file
        box = "," in mask and not Path(mask).exists()
        kw["mask"] = fixed_mask(shape, _numbers("--mask", mask, 4, "x0,x1,y0,y1 in pixels")
                                if box else mask)
    if "scale" not in kw:
        raise IntrudemError("--scale (pixels per metre) is required when the folder has no "
                            "camera.json")
    piv = PIV(windows=_numbers("--windows", windows, None, "in pixels", int),
              refinements=refinements, overlap=overlap, high_pass=high_pass, frame=frame,
              s2n_threshold=s2n, median_threshold=median,
              moving_mask=_numbers("--moving-mask", moving_mask, 4, "x0,x1,y0,y1 in pixels"),
              moving_mask_velocity=_numbers("--mask-velocity", mask_velocity, 2,
                                            "vx,vy in m/s"),
              **kw)
    piv.check_images(files)
    rep = _reporter(f"PIV of {len(files) - 1} image pairs in {images} ({piv.describe()})"
                    + (", settings from camera.json" if meta else ""))
    ds = piv_of_folder(piv, files, images, meta, workers=workers,
                       progress=rep)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_netcdf(ds, out)
    # the fields, and the pairs PIV should not be trusted on (docs/piv.md)
    rep.close(f"wrote {out}: {summary(ds)}"
              + ("" if ds.attrs["intruder_speed"] > 0 else "; v_star is NaN: the camera "
                 "does not move, give --intruder-speed"))


@_command(app, "compare", out="folder")
def compare_cmd(piv: Path = typer.Argument(..., help="PIV fields (.nc from intrudem piv)"),
                cg: Optional[Path] = typer.Argument(
                    None, help="coarse-grained fields (.nc from intrudem cg); default: "
                    "compare coarse-grains the images' run itself, at the same pairs"),
                out: Path = typer.Option(..., "--out", help="folder for the results"),
                thresholds: str = typer.Option(ZONE_LIMITS, help="v* zone limits"),
                spacing: Optional[float] = typer.Option(
                    None, help="common grid spacing [m]; default the coarser grid's"),
                run: Optional[Path] = typer.Option(
                    None, "--run", help="the run both fields come from (default the one "
                    "the PIV images were rendered from): metrics also per loading / "
                    "rupture / quiet phase of its drag force"),
                velocity: Optional[str] = typer.Option(
                    None, help="without CG: pair (default: each image pair's displacements "
                    "over its interval, what PIV measures) or instant (the frames' "
                    "velocities)"),
                w: Optional[float] = typer.Option(
                    None, help="without CG: kernel width [m]; default the PIV's final "
                    "window (2.7 mm with the defaults)")):
    """Compare PIV with coarse graining: metrics.json, speed maps and their difference."""
    from .io.netcdf import read_netcdf
    from .io.runfile import open_run
    from .piv.compare import (Comparison, check_fields, fields_for_piv, pair_quality,
                              phases_of_run, source_run, write_comparison)

    a = read_netcdf(piv)
    check_fields(a, piv, "piv")
    cmp = Comparison(_numbers("--thresholds", thresholds, 2, "low,high"), spacing)
    if cg is not None and (velocity is not None or w is not None):
        _fail("--velocity and --w apply when compare coarse-grains the run itself: give "
              "no coarse-grained fields, or choose them at intrudem cg")
    if cg is None:  # like for like unless told otherwise: the images' own run
        run = run or source_run(a)
    else:
        source = a.attrs.get("source_run")  # for the phases, when it is still there
        run = run or (source if source and Path(source).exists() else None)
    quality = None
    with open_run(run) if run is not None else contextlib.nullcontext() as whole:
        b = fields_for_piv(a, whole, velocity or "pair", w=w) if cg is None \
            else read_netcdf(cg)
        if cg is not None:
            check_fields(b, cg, "cg")
        phase_of = phases_of_run(whole) if whole is not None else None
        metrics, common = cmp.compute(a, b, phase_of)
        if whole is not None and "source_frames" in a.attrs:  # against PIV's limits
            metrics["pair_quality"] = quality = pair_quality(a, whole, phase_of)
    metrics["inputs"] = {"piv": str(piv), "cg": str(cg) if cg else
                         f"{run} (coarse-grained by compare, w = {b.attrs['w']:.4g} m)",
                         "run": None if run is None else str(run)}
    # PIV measures each pair's displacement: like for like is the pairs' coarse graining
    # (the default without CG, intrudem cg --velocity pair); older fields are instantaneous
    used = str(b.attrs.get("velocity", "instant: at each frame"))
    metrics["cg_velocity"] = used
    typer.echo("coarse graining: " + (used + " (like for like)" if used.startswith("pair")
               else used + " (PIV measures each pair's displacement; compare without CG, "
               "or intrudem cg --velocity pair, compares like for like)"))
    if quality is not None:
        moved = quality["per_pair"]["rearrangement [px]"]
        px = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731 (None: no finite pair)
        typer.echo(f"beads' rearrangement between images: median "
                   f"{px(quality['median rearrangement [px]'])} px"
                   + "".join(f", {p} {px(m['median rearrangement [px]'])}"
                             for p, m in quality.get("by_phase", {}).items() if m["pairs"])
                   + f"; {quality['pairs_beyond_rearrangement_limit']} of {len(moved)} "
                   f"pairs beyond the {quality['rearrangement_limit [px]']:g} px within "
                   "which PIV is good to 0.1 px")
    figures = write_comparison(out, metrics, common)
    for phase, m in metrics.get("by_phase", {}).items():
        typer.echo(f"{phase}: {m['pairs']} pairs" + (
            f", RMS(v*) difference {m['rms_v_star_difference']:.3f}, time-mean "
            f"correlation {m['time_mean']['correlation'] or float('nan'):.3f}"
            if m["pairs"] else ""))
    for label, m in (("all points", metrics), ("time means", metrics["time_mean"])):
        typer.echo(f"{label}: RMS(v*) difference {m['rms_v_star_difference']:.3f}, "
                   f"correlation {m['correlation'] or float('nan'):.3f}, zone IoU "
                   + ", ".join(f"{z} {'-' if v is None else f'{v:.2f}'}"
                               for z, v in m["zone_iou"].items())
                   + f" over {m['points']} points")
    typer.echo(f"wrote {out / 'metrics.json'}, {out / 'common_grid.nc'}, "
               f"{', '.join(str(p) for p in figures)}")


# ---------------------------------------------------------------- sweeps, ensembles
@_command(app, "sweep")
def sweep_cmd(sweep_file: Optional[Path] = typer.Argument(
                  None, help="the sweep file (TOML: base, overrides, [sweep])"),
              out: Optional[Path] = typer.Option(None, "--out", help="the sweep's folder: "
                                                 "one run folder per member"),
              resume: Optional[Path] = typer.Option(None, "--resume", help="continue the "
                                                    "sweep in this folder"),
              scheduler: Optional[str] = typer.Option(
                  None, help="address of a running Dask scheduler (tcp://host:8786); "
                  "default a local cluster"),
              workers: Optional[int] = typer.Option(None, min=1, help="local worker "
                                                    "processes; default cores / "
                                                    "threads-per-run"),
              threads_per_run: int = typer.Option(1, min=1,
                                                  help="numba threads of each run"),
              report: bool = typer.Option(True, "--report/--no-report",
                                          help="write each member's report (needed by "
                                          "intrudem ensemble)"),
              figures: bool = typer.Option(True, "--figures/--no-figures",
                                           help="draw each member's figures; "
                                           "--no-figures: its report's numbers alone, "
                                           "what intrudem ensemble needs, much faster"),
              longest_first: bool = typer.Option(
                  False, "--longest-first", help="start the costliest pull-offs first "
                  "(disks x steps per metre): the shortest whole sweep when members' "
                  "costs differ; default member order"),
              only: Optional[list[str]] = typer.Option(
                  None, "--only", help="run only the members whose name matches this "
                  "shell-style pattern (repeatable), e.g. 'contact.kn=1.92e+08_*'; the "
                  "rest stay for a later --resume"),
              check: bool = typer.Option(False, "--check", help="validate and list the "
                                         "members; run nothing")):
    """Run every member of a sweep (beds, pull-offs, reports) on Dask."""
    from . import sweep as sw
    from .progress import SweepDisplay

    if resume is not None:
        if sweep_file is not None or out is not None:
            raise IntrudemError("give either SWEEP_FILE --out DIR or --resume DIR")
        plan, out = sw.from_manifest(resume), resume
    elif sweep_file is None or (out is None and not check):
        raise IntrudemError("give a sweep file and --out DIR (or --resume DIR)")
    else:
        plan = sw.load_sweep(sweep_file)
    plan_all, plan = plan, plan.select(only)
    if check:
        beds = plan.beds()
        typer.echo(f"{plan.source}: {_count(len(plan.members), 'member')} on "
                   f"{_count(len(beds), 'bed')}")
        for m in plan.members:
            typer.echo(f"  {m.name}  (bed {m.bed})")
        return
    display = SweepDisplay(f"sweep {plan.source}: {_count(len(plan.members), 'member')} in "
                           f"{out}")
    try:
        states = sw.run_sweep(plan_all, out, scheduler=scheduler, workers=workers,
                              threads_per_run=threads_per_run, report=report, show=display,
                              longest_first=longest_first, only=only, figures=figures)
    except KeyboardInterrupt:
        display.close()
        _fail(f"interrupted; the members resume from their checkpoints with: intrudem "
              f"sweep --resume {out}", 130)
    failed = [s for s in states.values() if s.status == "failed"]
    starts = [s.start for s in states.values() if s.status == "done"]
    how = ", ".join(f"{starts.count(k)} {k}" for k in ("started", "resumed",
                                                       "found complete") if k in starts)
    display.close(f"sweep in {out}: {len(states) - len(failed)} of {len(states)} members "
                  f"complete ({how}); summarise with: intrudem ensemble {out}")
    for s in states.values():
        for w in s.warnings:
            typer.echo(f"warning: member {s.name}: {w}", err=True)
    if failed:
        for s in failed:
            typer.echo(f"error: member {s.name}: {s.error}", err=True)
        raise typer.Exit(1)


@_command(app, "archive", out="folder")
def archive_cmd(folder: Path = typer.Argument(..., help="a sweep's folder"),
                out: Path = typer.Option(..., help="the archive's folder (new, or an "
                                         "archive of the same sweep to add to)"),
                only: Optional[list[str]] = typer.Option(
                    None, "--only", help="keep only the members whose name matches this "
                    "shell-style "
                    "pattern (repeatable): the archive's sweep has these alone")):
    """Keep what `intrudem ensemble` needs of each finished member (its configuration,
    summary.json and drag-force series; no run files), to carry a sweep across
    machines."""
    from .study.archive import archive

    new, kept, elsewhere, left = archive(folder, out, only)
    typer.echo(f"{out}: {_count(len(new), 'member')} archived, {len(kept)} already there, "
               f"{len(elsewhere)} archived from elsewhere, {len(left)} not finished"
               + (f" ({', '.join(left)})" if left else ""))


@_command(app, "ensemble", out="folder")
def ensemble_cmd(folders: list[Path] = typer.Argument(
                     ..., help="a sweep's folder, an archive or any folder of run folders "
                     "with reports; several are pooled (the first one's swept keys; the same "
                     "configurations apart from the seed and those keys)"),
                 out: Optional[Path] = typer.Option(None, help="folder to write; default "
                                                    "FOLDER/ensemble (of one folder)"),
                 confidence: float = typer.Option(0.95, help="of the interval"),
                 resamples: int = typer.Option(9999, help="bootstrap samples"),
                 interval: str = typer.Option("bootstrap", help="bootstrap (BCa) or t "
                                              "(Student: for two to five beds a point)"),
                 drag_bin: float = typer.Option(1e-3, help="H bins of the F(H) curve [m]"),
                 height_bin: float = typer.Option(1e-2, help="H bins of beta and the zone "
                                                  "areas [m]"),
                 only: Optional[list[str]] = typer.Option(
                     None, "--only", help="only the members whose name matches this "
                     "shell-style pattern (repeatable), e.g. 'contact.kn=1.2e+07_*'")):
    """Statistics over beds of every member's report: mean, std, sem, interval."""
    from .study.ensemble import Ensemble

    if out is None and len(folders) > 1:
        raise IntrudemError("several folders are pooled into one ensemble: give --out")
    result = Ensemble(confidence, resamples, drag_bin=drag_bin, height_bin=height_bin,
                      interval=interval).compute(folders, only)
    target = out if out is not None else folders[0] / "ensemble"
    result.write(target)
    done, total = len(result.finished), len(result.finished) + len(result.waiting)
    typer.echo(f"wrote {target}/ensemble.html, ensemble.nc and ensemble.json: {done} of "
               f"{total} members" + (f" (waiting: {', '.join(result.waiting)})"
                                     if result.waiting else ""))


# ---------------------------------------------------------------- report
@_command(app, "report", out="folder")
def report_cmd(run: Path = typer.Argument(..., help="a run folder or its run.h5, or an "
                                          "experiment folder"),
               out: Optional[Path] = typer.Option(None, help="folder for the report; "
                                                  "default RUN_DIR/report"),
               fraction: float = typer.Option(0.2, help="least drop of a rupture, as a "
                                              "fraction of the local mean force"),
               window: float = typer.Option(3e-3, help="H window of the local mean [m]"),
               floor: Optional[float] = typer.Option(
                   None, help="least drop of a rupture [N/m]; default 0.05 x the mean drag "
                   "force"),
               max_drop_length: float = typer.Option(0.2e-3, help="most travel of a drop "
                                                     "[m]"),
               separation: float = typer.Option(0.0, help="least height between two "
                                                "events [m]"),
               smoothing: float = typer.Option(0.0, help="moving average of the drag "
                                               "force over this much H before detection "
                                               "[m]; 0: the recorded series"),
               fit_range: Optional[str] = typer.Option(
                   None, help="H0,H1 [m] where the event drops are fitted against H; "
                   "default first to last event"),
               sliding: float = typer.Option(0.99, help="|mu*| above which a contact "
                                             "slides"),
               thresholds: str = typer.Option(ZONE_LIMITS, help="v* zone limits"),
               snapshot_height: Optional[float] = typer.Option(
                   None, help="H of the single-frame figures [m]; default mid-depth"),
               animation_frames: int = typer.Option(40, help="frames of the movie; 0: none"),
               figures: bool = typer.Option(True, "--figures/--no-figures",
                                            help="draw the figures; --no-figures: the "
                                            "numbers alone (summary.json, the page)"),
               windows: Optional[str] = typer.Option(
                   None, help="an experiment's PIV windows [px], coarse to fine, e.g. "
                   "64,32 (the default)")):
    """Every analysis of the study on a run or an experiment: figures, summary.json,
    report.html."""
    from .analysis import DragEvents, Friction, MobilityZones
    from .experiment.schema import EXPERIMENT_FILE
    from .io.runfile import open_run, run_file
    from .progress import Reporter
    from .report.pulloff import Report

    drag = DragEvents(fraction=fraction, window=window, floor=floor,
                      max_drop_length=max_drop_length, min_separation=separation,
                      smoothing=smoothing,
                      fit_range=_numbers("--fit-range", fit_range, 2, "H0,H1 in metres"))
    zones = MobilityZones(_numbers("--thresholds", thresholds, 2, "low,high"))
    if (run / EXPERIMENT_FILE).is_file():
        piv = {"windows": _numbers("--windows", windows, None, "in px", int)} if windows \
            else {}
        return _experiment_report(run, out, drag, zones, piv)
    r = open_run(run)
    target = out if out is not None else run_file(run).parent / "report"
    rep = Report(
        drag=drag, friction=Friction(sliding), zones=zones,
        snapshot_height=snapshot_height, animation_frames=animation_frames,
        figures=figures)
    bar = Reporter(f"report on {r.path}: {r.n_frames} frames, {len(r.diameter)} disks")
    summary = rep.make(r, target, progress=bar)
    if "drag" not in summary:  # an intruder turning in place: the torque alone
        t = summary["blade"]
        bar.close(f"wrote {target}/report.html, summary.json and "
                  f"{len(summary['figures'])} figures: mean torque "
                  f"{(t['mean_torque'] or float('nan')) * 1e3:.3g} mN m/m over "
                  f"{t['turns']:.2f} turns")
        return
    d = summary["drag"]
    beta = next(r["value"] for r in summary["headline"]
                if r["quantity"] == "cone opening angle beta")
    bar.close(f"wrote {target}/report.html, summary.json and {len(summary['figures'])} "
              f"figures: {d['events']} events, spacing "
              f"{(d['event_spacing'] or float('nan')) * 1e3:.2f} mm, beta "
              f"{beta or float('nan'):.1f} deg")


# ---------------------------------------------------------------- experiments
@_command(experiment_app, "new")
def experiment_new(folder: Path = typer.Argument(..., help="the experiment folder")):
    """Write a commented experiment.toml into a folder, to fill in."""
    from .experiment.schema import EXPERIMENT_FILE, template
    from .io.files import replacing

    target = folder / EXPERIMENT_FILE
    if target.exists():
        raise IntrudemError(f"{target} exists; nothing written")
    folder.mkdir(parents=True, exist_ok=True)
    with replacing(target) as tmp:
        tmp.write_text(template())
    typer.echo(f"wrote {target}: fill it in, add the force log and the images, then run "
               f"intrudem experiment check {folder}")


@_command(experiment_app, "check")
def experiment_check(folder: Path = typer.Argument(..., help="the experiment folder")):
    """Check an experiment folder: experiment.toml, the force log and the images."""
    from .experiment.folder import open_experiment

    e = open_experiment(folder)
    cfg, log = e.config, e.log
    h = e.height_at(e.image_times[[0, -1]]) if cfg.camera else None
    images = (f"{_count(len(e.images), 'image')} every {cfg.camera.interval:g} s, "
              f"{len(cfg.camera.dropped)} dropped, H = {h[0] * 1e3:.1f} to "
              f"{h[1] * 1e3:.1f} mm" if cfg.camera else "no images")
    typer.echo(f"{folder}: valid ({len(log.time)} force samples over "
               f"{log.time[-1] - log.time[0]:.1f} s, tare {cfg.force.tare}; {images})")


@_command(experiment_app, "synthesize", out="folder")
def experiment_synthesize(
        run: Path = typer.Argument(..., help="a run folder or its run.h5"),
        out: Path = typer.Argument(..., help="the experiment folder to create"),
        burst: int = typer.Option(0, help="the burst of frames to film; -1: every frame "
                                  "(evenly spaced in time)"),
        width: int = typer.Option(1392, help="image width [px]"),
        height: int = typer.Option(1024, help="image height [px]"),
        px_per_d: float = typer.Option(35.0, help="pixels per mean bead diameter"),
        seed: int = typer.Option(0, help="of the noise, the highlights and the dropped "
                                 "images"),
        tare: str = typer.Option("before_motion", help="the tare rule written into "
                                 "experiment.toml: before_motion or before_and_after")):
    """Make an experiment folder from a run, with a real experiment's imperfections."""
    from .experiment.synthetic import Imperfections, make_synthetic
    from .io.runfile import open_run

    with open_run(run) as r:
        bar = _reporter(f"synthetic experiment from {r.path}")
        make_synthetic(r, out, Imperfections(seed=seed), burst=None if burst < 0 else burst,
                       size=(width, height), px_per_d=px_per_d, tare=tare, progress=bar)
    bar.close(f"wrote {out}: experiment.toml, force.csv and images/")


def _experiment_report(folder: Path, out: Path | None, drag, zones, piv: dict):
    """`intrudem report` on an experiment folder (report.experiment)."""
    from .experiment.folder import open_experiment
    from .report.experiment import ExperimentReport

    exp = open_experiment(folder)
    target = out if out is not None else folder / "report"
    bar = _reporter(f"report on the experiment {folder}: {len(exp.log.time)} force samples, "
                    f"{_count(len(exp.images), 'image')}")
    summary = ExperimentReport(drag=drag, zones=zones, piv=piv).make(exp, target,
                                                                    progress=bar)
    d = summary["drag"]
    bar.close(f"wrote {target}/report.html, summary.json and {len(summary['figures'])} "
              f"figures: {d['events']} events, spacing "
              f"{(d['event_spacing'] or float('nan')) * 1e3:.2f} mm, mean drag "
              f"{d['mean_force']:.4g} N/m")


@_command(app, "compare-experiment", out="folder")
def compare_experiment_cmd(
        experiment: Path = typer.Argument(..., help="an experiment folder"),
        reference: Path = typer.Argument(..., help="a run folder, or an ensemble's folder "
                                         "(ensemble.nc from intrudem ensemble)"),
        out: Optional[Path] = typer.Option(None, help="folder of the page; default "
                                           "EXPERIMENT/versus"),
        point: Optional[int] = typer.Option(None, help="the ensemble's point, when it has "
                                            "several"),
        windows: Optional[str] = typer.Option(None, help="PIV windows [px], coarse to "
                                              "fine, e.g. 64,32 (the default)")):
    """An experiment beside a run or an ensemble: F(H), every headline number, v* maps
    at matched H, zones and cone against H."""
    from .experiment.folder import open_experiment
    from .report.experiment import ExperimentReport
    from .report.versus import Versus

    exp = open_experiment(experiment)
    piv = {"windows": _numbers("--windows", windows, None, "in px", int)} if windows else {}
    target = out if out is not None else experiment / "versus"
    bar = _reporter(f"{experiment} beside {reference}")
    vs = Versus(ExperimentReport(piv=piv), point=point)
    result = vs.compute(exp, reference, progress=bar)
    vs.write(result, target)
    inside = [r for r in result.rows if r["inside"] is not None]
    tail = (f"; {sum(r['inside'] for r in inside)} of {len(inside)} numbers inside the "
            "ensemble's interval" if result.kind == "ensemble" else "")
    bar.close(f"wrote {target}/versus.html, versus.json and {len(result.figures)} "
              f"figures{tail}")


@_command(app)
def version():
    """Print the intrudem version."""
    from .version import __version__

    typer.echo(__version__)


def main(argv: list[str] | None = None) -> int:
    """The console command: `app`, with the parser's usage errors (unknown command or
    option, missing argument, invalid value) as one line too, status 2."""
    try:
        status = app(args=argv, prog_name="intrudem", standalone_mode=False)
    except typer.Abort:  # Ctrl-C while the arguments are parsed
        typer.echo("error: interrupted", err=True)
        return 130
    except Exception as err:
        # click's UsageError and its kin: typer releases vendor click under their own
        # module, so the kind is told by what the error carries, not by its class
        if not (hasattr(err, "ctx") and hasattr(err, "format_message")
                and isinstance(getattr(err, "exit_code", None), int)):
            raise
        if type(err).__name__ == "NoArgsIsHelpError":  # a bare group: its help
            typer.echo(err.format_message(), err=True)
        else:
            hint = f" (see '{err.ctx.command_path} --help')" if err.ctx is not None else ""
            typer.echo(f"error: {err.format_message()}{hint}", err=True)
        return err.exit_code
    return status if isinstance(status, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
