"""PIV's limits on rendered beds of known motion: the RMS error of the
recovered displacement [px] with the default settings against (a) a rigid shift of the
whole bed of s px, and (b) a rigid shift of 2 px plus an independent random displacement
of each bead of standard deviation j px (a rearrangement, the non-affine motion of a
rupture), measured against the beads' displacements averaged with a Gaussian of 16 px
(half the final window) about each node: what the window holds. Prints a Markdown table and the largest s
and j at which the error stays within 0.1 px; writes the numbers as JSON.

    .venv/bin/python benchmarks/piv_limits.py [--out docs/benchmarks/piv_limits.json]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from intrudem.errors import IntrudemError  # noqa: E402
from intrudem.piv import PIV, Camera  # noqa: E402
from intrudem.piv.camera import random_packing  # noqa: E402

SCALE = 35 / 3e-3  # 35 px per 3 mm bead, as `intrudem render`'s default
W, H = 512, 448
TOL = 0.1  # [px]


def error(shift_px, jitter_px, seed=0) -> float:
    """RMS |measured - affine truth| [px] over the nodes one first-pass window (64 px)
    from the edges, of a bed shifted by shift_px (x) with each bead jittered by
    jitter_px (s.d., each component)."""
    cam = Camera(SCALE, (W, H))
    pos, d = random_packing(W / SCALE, H / SCALE, seed=seed)
    rng = np.random.default_rng(seed + 1)
    u = np.broadcast_to([shift_px / SCALE, 0.0], pos.shape) \
        + rng.normal(0.0, jitter_px / SCALE, pos.shape)
    a = cam.image(pos - u / 2, d, (0.0, 0.0), index=0)
    b = cam.image(pos + u / 2, d, (0.0, 0.0), index=1)
    try:
        ds = PIV(scale=SCALE, dt=1.0).compute([a, b], workers=1)
    except IntrudemError:  # PIV found no valid vectors at all: far beyond its limit
        return float("inf")
    margin = 64 / SCALE
    X, Y = np.meshgrid(ds.x.values, ds.y.values)
    keep = (X > margin) & (X < W / SCALE - margin) & (Y > margin) & (Y < H / SCALE - margin)
    # the truth at a node: the beads' displacement [px] averaged with a Gaussian of
    # 16 px (half the final window) about it: what the window holds
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    r2 = ((nodes[:, None, :] - pos[None, :, :]) ** 2).sum(axis=2) * SCALE ** 2
    weight = np.exp(-r2 / (2 * 16.0 ** 2))
    truth = (weight @ (u * SCALE)) / weight.sum(axis=1)[:, None]
    tx, ty = truth[:, 0].reshape(X.shape), truth[:, 1].reshape(X.shape)
    ex = ds.displacement_x[0].values - tx
    ey = ds.displacement_y[0].values - ty
    e2 = np.where(keep, ex * ex + ey * ey, np.nan)
    return float(np.sqrt(np.nanmean(e2)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs/benchmarks/piv_limits.json")
    args = ap.parse_args(argv)
    shifts = [1, 2, 4, 8, 12, 16, 20, 24, 28, 32, 40, 48]
    jitters = [0.0, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0]
    by_shift = {s: error(s, 0.0) for s in shifts}
    by_jitter = {j: error(2.0, j) for j in jitters}
    ok_s = max([s for s, e in by_shift.items() if e <= TOL], default=None)
    ok_j = max([j for j, e in by_jitter.items() if e <= TOL], default=None)
    print("| rigid shift [px] | " + " | ".join(f"{s:g}" for s in shifts) + " |")
    print("|---|" + "---|" * len(shifts))
    print("| RMS error [px] | " + " | ".join(f"{e:.3f}" for e in by_shift.values()) + " |")
    print()
    print("| bead jitter, s.d. [px] | " + " | ".join(f"{j:g}" for j in jitters) + " |")
    print("|---|" + "---|" * len(jitters))
    print("| RMS error [px] | " + " | ".join(f"{e:.3f}" for e in by_jitter.values()) + " |")
    print(f"\nwithin {TOL} px: rigid shifts up to {ok_s} px, jitter up to {ok_j} px")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "tolerance [px]": TOL, "image [px]": [W, H], "scale [px/m]": SCALE,
        "rms_error_by_shift [px]": {str(k): v for k, v in by_shift.items()},
        "rms_error_by_jitter [px] (2 px shift)": {str(k): v for k, v in by_jitter.items()},
        "largest_shift_within [px]": ok_s, "largest_jitter_within [px]": ok_j}, indent=1))


if __name__ == "__main__":
    main()
