"""LAMMPS peer benchmark: the same 2D disk bed run by LAMMPS, timed by LAMMPS itself.

What it models: N disks (atom_style sphere, dimension 2) under gravity (9.81 m/s^2, -y)
in a box 0 < x < width, 0 < y < height, with granular walls at x = 0, x = width and
y = 0 (open top), linear spring-dashpot contacts with a tangential history spring and
Coulomb friction (pair gran/hooke/history, fix wall/gran hooke/history), integrated by
fix nve/sphere + fix enforce2d, serial (one rank, OMP_NUM_THREADS=1).

Differences from intrudem, so the figure is a peer, not a replica:
  * no intruder, no rolling resistance; walls are LAMMPS flat planes, not sphero-lines;
  * gamma_t = 0: no tangential dashpot (intrudem has none); LAMMPS's history spring is a
    stored shear displacement rescaled at the Coulomb limit, not an incremental force;
  * LAMMPS does not clamp the normal force at zero (the dashpot may pull at separation);
  * mass: LAMMPS computes m = rho * 4/3 pi r^3 from the data file's density column even
    in 2d, so we write rho_3d = m / (4/3 pi r^3) with m = density * pi r^2 (unit depth);
  * inertia: nve/sphere would use the sphere's 0.4 m r^2; the `disc` keyword makes it
    0.5 m r^2 = m d^2/8, as intrudem.  (compute erotate/sphere would still use 0.4.)
  * the neighbour list (bin, skin 0.1 * mean diameter, checked every step) differs from
    intrudem's; the timing covers LAMMPS's whole loop (pair, neighbour, integration).
"""
import os
import re
import subprocess
from pathlib import Path

import numpy as np

_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def _data_file(path, positions, diameters, density, width, height, zhalf):
    r = 0.5 * diameters
    mass = density * np.pi * r ** 2              # 2D disk of unit depth [kg]
    rho3d = mass / (4.0 / 3.0 * np.pi * r ** 3)  # LAMMPS: mass = rho * 4/3 pi r^3
    lines = ["intrudem LAMMPS peer bed", "", f"{len(r)} atoms", "1 atom types", "",
             f"0.0 {width!r} xlo xhi", f"0.0 {height!r} ylo yhi",
             f"{-zhalf!r} {zhalf!r} zlo zhi", "", "Atoms # sphere", ""]
    for i, ((x, y), d, rho) in enumerate(zip(positions, diameters, rho3d), start=1):
        lines.append(f"{i} 1 {d:.17g} {rho:.17g} {x:.17g} {y:.17g} 0.0")
    Path(path).write_text("\n".join(lines) + "\n")


def _input_script(kn, kt, gamma_n, mu, dt, steps, width, skin):
    gamma_t = 0.0  # no tangential dashpot, as intrudem; dampflag 1 is then moot
    model = f"{kn!r} {kt!r} {gamma_n!r} {gamma_t!r} {mu!r} 1"
    return f"""units si
dimension 2
atom_style sphere
boundary f f p
atom_modify map array
read_data data.bench
pair_style gran/hooke/history {model}
pair_coeff * *
comm_modify vel yes
neighbor {skin!r} bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere disc
fix grav all gravity 9.81 vector 0 -1 0
fix wallx all wall/gran hooke/history {model} xplane 0.0 {width!r}
fix wally all wall/gran hooke/history {model} yplane 0.0 NULL
fix twod all enforce2d
timestep {dt!r}
thermo_modify lost warn
thermo 0
run 0
run {int(steps)}
"""


def run_lammps(positions, diameters, density, width, height, kn, kt, gamma_n, mu, dt,
               steps, workdir, lmp="lmp") -> dict:
    """Run the bed in LAMMPS for `steps` steps of `dt` [s]; return LAMMPS's own timing.

    positions (N,2) [m], diameters (N,) [m], density [kg/m^3] (mass = density pi d^2/4),
    kn, kt [N/m], gamma_n [1/s] (F = m_eff gamma_n v_n), mu [-].  Files go to workdir.
    Returns lammps_seconds, lammps_steps, lammps_particles (atoms left at the end),
    lammps_particle_steps_per_s, lammps_version, lammps_atoms_lost.
    """
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    diameters = np.asarray(diameters, dtype=float).reshape(-1)
    if len(diameters) != len(positions) or len(positions) == 0:
        raise ValueError("positions (N,2) and diameters (N,) must match and be non-empty")
    work = Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    _data_file(work / "data.bench", positions, diameters, float(density), float(width),
               float(height), float(diameters.max()))
    skin = 0.1 * float(diameters.mean())
    (work / "in.bench").write_text(_input_script(float(kn), float(kt), float(gamma_n),
                                                 float(mu), float(dt), steps, float(width), skin))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    log = work / "log.bench"
    log.unlink(missing_ok=True)  # never parse a stale log
    try:
        proc = subprocess.run([lmp, "-in", "in.bench", "-log", "log.bench", "-screen", "none",
                               "-nocite"], cwd=work, env=env, capture_output=True, text=True)
        rc, err = proc.returncode, proc.stderr
    except OSError as exc:
        rc, err = None, str(exc)
    text = log.read_text(errors="replace") if log.exists() else ""
    loops = _LOOP.findall(text)
    if rc != 0 or len(loops) < 2:
        tail = " | ".join((text or err).strip().splitlines()[-6:])
        raise RuntimeError(f"LAMMPS ({lmp}) failed (rc={rc}) in {work}: {tail}")
    seconds, _, nsteps, natoms = loops[-1]  # the second loop: the timed `run steps`
    seconds, nsteps, natoms = float(seconds), int(nsteps), int(natoms)
    first = text.splitlines()[0].strip() if text else ""
    m = re.match(r"LAMMPS \((.*)\)", first)
    return {"lammps_seconds": seconds, "lammps_steps": nsteps, "lammps_particles": natoms,
            "lammps_particle_steps_per_s": natoms * nsteps / seconds if seconds > 0 else float("inf"),
            "lammps_version": m.group(1) if m else first,
            "lammps_atoms_lost": len(positions) - natoms}
