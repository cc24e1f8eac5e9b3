"""The `intrudem` command: thin commands over the public API."""
from __future__ import annotations

import sys
import time
from pathlib import Path

import typer

from .errors import IntrudemError, SimulationError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="2D DEM of an intruder pulled through a granular bed.")


def _fail(message: str):
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


@app.command()
def demo(out: Path = typer.Option(Path("out/demo"), help="folder for the CSV and the plot"),
         particles: int = typer.Option(400, min=10, help="number of disks"),
         pull: float = typer.Option(5e-3, help="distance to pull the intruder up [m]"),
         speed: float = typer.Option(1.2e-3, help="pull-off speed [m/s]"),
         kn: float = typer.Option(1e6, help="normal stiffness [N/m] (soft, for speed)"),
         seed: int = typer.Option(0, help="random seed of the disk sizes")):
    """Deposit a small bed around the intruder, pull it up, print and plot the drag force."""
    from .plots.drag import plot_drag
    from .scenarios.demo import pull_demo

    if not (pull > 0 and speed > 0 and kn > 0):
        _fail("pull, speed and kn must be > 0")
    if out.exists() and not out.is_dir():
        _fail(f"{out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    typer.echo(f"depositing {particles} disks around the intruder, then pulling it "
               f"{pull * 1e3:g} mm up at {speed * 1e3:g} mm/s (k_n = {kn:g} N/m)")
    typer.echo(f"{'H [mm]':>8} {'drag [N/m]':>11}")
    t0 = time.perf_counter()
    try:
        res = pull_demo(particles, pull=pull, speed=speed, kn=kn, seed=seed,
                        interval=pull / 25,
                        report=lambda h, f: typer.echo(f"{h * 1e3:8.3f} {f:11.4f}"))
    except (IntrudemError, SimulationError) as err:
        _fail(str(err))
    csv = out / "drag_force.csv"
    with open(csv, "w") as fh:
        fh.write("# intruder_height [m], drag_force [N/m] (per metre of depth)\n")
        for h, f in zip(res.height, res.drag_force):
            fh.write(f"{h:.9e},{f:.9e}\n")
    png = plot_drag(res.height, res.drag_force, out / "drag_force.png",
                    f"{res.n_particles} disks, bed {res.bed_height * 1e3:.0f} mm deep")
    typer.echo(f"mean drag {res.drag_force.mean():.4f} N/m, peak {res.drag_force.max():.4f} "
               f"N/m; {time.perf_counter() - t0:.1f} s wall time")
    typer.echo(f"wrote {csv} and {png}")


@app.command()
def version():
    """Print the intrudem version."""
    from . import __version__

    typer.echo(__version__)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
