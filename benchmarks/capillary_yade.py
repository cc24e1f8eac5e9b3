"""The capillary bridge law of kernels/capillary.py against YADE's (`ViscElCapMat` with
`CapillarType="Willett_analytic"`) on pairs of spheres of different radii, volumes and
contact angles pulled apart until their bridge breaks.

    python benchmarks/capillary_yade.py [--out docs/benchmarks/capillary_yade.json]

Needs YADE (Debian: `apt-get install yade`, command `yade`); the suite never does. For each
pair YADE places the spheres at 0.99999 of contact (the bridge forms), moves one away at
1 mm/s (faster for bigger spheres, in proportion) with dt = 1e-7 s and records the pair's normal force and the surface gap every 20
steps until the interaction is erased; the same gaps go through `bridge_force`, and the
last gap YADE had a force at is compared with `rupture_gap`. Prints and writes the largest
relative force difference per pair and the rupture gaps [m].
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from intrudem.kernels.capillary import bridge_force, rupture_gap

# (R1 [m], R2 [m], gamma [N/m], theta [deg], V [m^3])
PAIRS = [(19.0e-6, 35.0e-6, 27.0e-3, 10.0, 2.0e-19),
         (19.0e-6, 32.5e-6, 24.0e-3, 10.0, 12.0e-19),
         (1.5e-3, 1.5e-3, 72.0e-3, 0.0, 1.0e-11),
         (1.0e-3, 2.0e-3, 72.0e-3, 30.0, 5.0e-11)]

YADE_SCRIPT = r"""
import json, sys
from yade import O
pairs = json.loads(sys.argv[1])
out = []
for r1, r2, gamma, theta, vb in pairs:
    O.reset()
    O.dt = 1e-7
    mat = O.materials.append(ViscElCapMat(frictionAngle=0.5, density=2500, Vb=vb,
                                          gamma=gamma, theta=theta, Capillar=True,
                                          CapillarType="Willett_analytic", tc=1e-4,
                                          en=0.7, et=0.7))
    a = O.bodies.append(sphere(center=[0, 0, 0], radius=r1, material=mat, fixed=True))
    b = O.bodies.append(sphere(center=[0, 0, (r1 + r2) * 0.99999], radius=r2,
                               material=mat, fixed=True))
    O.engines = [ForceResetter(),
                 InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=(r1 + r2) * 5.0),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                                 [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                                 [Law2_ScGeom_ViscElCapPhys_Basic()]),
                 NewtonIntegrator(damping=0, gravity=[0, 0, 0])]
    # 1 mm/s for spheres of 25 um, faster for bigger ones: some 500-2000 samples a bridge
    O.bodies[b].state.vel = [0, 0, 1e-3 * (r1 + r2) / 5e-5]
    gaps, forces = [], []
    for _ in range(200000):
        O.run(20, True)
        i = O.interactions[a, b] if O.interactions.has(a, b) else None
        if i is None or not i.isReal:
            break
        gap = -i.geom.penetrationDepth
        if gap > 0:
            gaps.append(gap)
            forces.append(abs(O.forces.f(b)[2]))
    out.append({"gaps": gaps, "forces": forces})
print("RESULT " + json.dumps(out))
"""


def run_yade() -> list[dict]:
    yade = shutil.which("yade") or shutil.which("yade-batch")
    if yade is None:
        sys.exit("error: YADE not found (Debian: apt-get install yade)")
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "pairs.py"
        script.write_text(YADE_SCRIPT)
        r = subprocess.run([yade, "-n", "-x", str(script), json.dumps(PAIRS)],
                           capture_output=True, text=True, timeout=3600)
    line = next((s for s in r.stdout.splitlines() if s.startswith("RESULT ")), None)
    if line is None:
        sys.exit(f"error: YADE failed: {(r.stderr or r.stdout).strip()[-2000:]}")
    return json.loads(line[len("RESULT "):])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="JSON file of the comparison")
    args = ap.parse_args()
    rows = []
    for (r1, r2, gamma, theta, vb), got in zip(PAIRS, run_yade()):
        r_star = 2 * r1 * r2 / (r1 + r2)
        gaps, forces = np.array(got["gaps"]), np.array(got["forces"])
        ours = np.array([bridge_force(s, r_star, vb, gamma * math.cos(math.radians(theta)))
                         for s in gaps])
        rel = np.abs(ours - forces) / forces
        row = {"R1 [m]": r1, "R2 [m]": r2, "gamma [N/m]": gamma, "theta [deg]": theta,
               "V [m^3]": vb, "samples": int(len(gaps)),
               "max relative force difference": float(rel.max()) if len(rel) else None,
               "last gap with a bridge, YADE [m]": float(gaps[-1]) if len(gaps) else None,
               "rupture gap, intrudem [m]": rupture_gap(r_star, vb, math.radians(theta))}
        rows.append(row)
        print(json.dumps(row))
    if args.out:
        args.out.write_text(json.dumps({"pairs": rows}, indent=1))


if __name__ == "__main__":
    main()
