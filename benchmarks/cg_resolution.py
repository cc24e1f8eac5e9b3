"""Figure for docs/coarse-graining.md: how the kernel width w trades smoothness for
resolution. Solid fraction and v* around the intruder in one frame of a `fast` run, for
w = 0.5, 1.5 and 3 d_mean, with the time each field took.

    .venv/bin/python benchmarks/cg_resolution.py [--run runs/fast] [--frame 20]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from intrudem.fields.cg import CoarseGraining, intruder_state  # noqa: E402
from intrudem.io.runfile import open_run  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=Path, default=ROOT / "runs/fast")
    ap.add_argument("--frame", type=int, default=20)
    ap.add_argument("--out", type=Path, default=ROOT / "docs/figures/cg_width.png")
    args = ap.parse_args(argv)
    r = open_run(args.run)
    f = r.frame(args.frame)
    d = r.config.particles.d_mean
    state = intruder_state(r, f)
    fig, axes = plt.subplots(2, 3, figsize=(10, 7), sharex=True, sharey=True)
    for col, factor in enumerate((0.5, 1.5, 3.0)):
        cg = CoarseGraining(d, (-0.05, 0.05, -0.03, 0.06), w=factor * d, frame="intruder")
        cg.compute(f.position, f.velocity, r.diameter, 2500.0, intruder=state)
        t0 = time.perf_counter()
        ds = cg.compute(f.position, f.velocity, r.diameter, 2500.0, intruder=state,
                        intruder_speed=abs(r.config.pulloff.velocity))
        cost = time.perf_counter() - t0
        ext = (cg.x[0] * 1e3, cg.x[-1] * 1e3, cg.y[0] * 1e3, cg.y[-1] * 1e3)
        a = axes[0, col].imshow(ds.solid_fraction, origin="lower", extent=ext, vmin=0,
                                vmax=0.9, cmap="viridis")
        axes[0, col].set_title(f"phi, w = {factor:g} d ({cost * 1e3:.0f} ms)")
        b = axes[1, col].imshow(ds.v_star, origin="lower", extent=ext, vmin=0, vmax=1.2,
                                cmap="magma")
        axes[1, col].set_title(f"v* (intruder frame), w = {factor:g} d")
        axes[1, col].set_xlabel("x - x_intruder [mm]")
    for ax in axes[:, 0]:
        ax.set_ylabel("y - H [mm]")
    fig.colorbar(a, ax=axes[0].tolist(), shrink=0.8)
    fig.colorbar(b, ax=axes[1].tolist(), shrink=0.8)
    fig.suptitle(f"{r.path.parent.name}, frame {args.frame}, H = {f.intruder_height * 1e3:.1f} mm")
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
