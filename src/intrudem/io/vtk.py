"""ParaView export of a run file's frames: VTU meshes (via meshio) and PVD collections.

For each exported frame k, three unstructured grids are written in the output folder:
disks_<k>.vtu (one vertex per disk), contacts_<k>.vtu (one line per contact) and
walls_<k>.vtu (one line per sphero-line), plus disks.pvd, contacts.pvd and walls.pvd
that give ParaView the frame times [s], and README.txt with every field and its SI unit.
All lengths are in metres; z = 0 everywhere (the model is 2D).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

from ..errors import IntrudemError
from .files import replacing
from .runfile import Frame, Run

SERIES = ("disks", "contacts", "walls")
# a sphero-line whose centre lies more than this many cell widths beyond a side wall is
# parked out of the way (the hopper gate goes to x = -10 width when the hopper opens)
OFF_CELL_WIDTHS = 1.0

FIELDS = {  # series: [(field, VTK attribute, units, meaning)]
    "disks": [
        ("diameter", "point data", "m", "disk diameter (glyph scale for spheres)"),
        ("radius", "point data", "m", "disk radius"),
        ("velocity", "point data", "m/s", "centre velocity (x, y, 0)"),
        ("speed", "point data", "m/s", "magnitude of velocity"),
        ("spin", "point data", "rad/s", "angular velocity, counter-clockwise positive"),
        ("disk_id", "point data", "1", "disk index (i, j of the contact table)"),
    ],
    "contacts": [
        ("normal_force", "cell data", "N/m", "normal contact force per metre of depth"),
        ("tangential_force", "cell data", "N/m",
         "tangential force on i along the normal (j to i) turned +90 deg"),
        ("mu_star", "cell data", "1",
         "friction mobilisation F_t / (mu F_n), +-1 when sliding"),
        ("wall_contact", "cell data", "1", "0: disk-disk, 1: disk-sphero-line"),
        ("i", "cell data", "1", "disk index"),
        ("j", "cell data", "1", "disk index, or -1-wall_id for a sphero-line"),
    ],
    "walls": [
        ("thickness", "cell data", "m", "sphero-line thickness 2R (0 for a plain wall)"),
        ("wall_id", "cell data", "1", "index in the run file's walls/name"),
    ],
}


def export_vtk(run: Run, out_dir: Path, every: int = 1) -> list[Path]:
    """Write frames 0, every, 2 every, ... of `run` (an open_run result) as VTU files and
    PVD collections (timestep = frame time [s]) in `out_dir`, created if needed.

    Only the files named in the module docstring are written (existing ones of those
    names are replaced); nothing else in `out_dir` is touched. Returns the written paths.
    Raises IntrudemError for every < 1, a run without frames or an unusable out_dir.
    """
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise IntrudemError(f"export every: must be an integer >= 1, got {every!r}")
    if run.n_frames == 0:
        raise IntrudemError(f"{run.path}: the run has no recorded frames to export")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise IntrudemError(f"{out_dir}: exists and is not a folder; choose another "
                            f"output folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise IntrudemError(f"{out_dir}: cannot create the output folder "
                            f"({err.strerror})") from None

    keep = visible_walls(run)
    frames = range(0, run.n_frames, int(every))
    written: list[Path] = []
    entries: dict[str, list[tuple[float, str]]] = {s: [] for s in SERIES}
    for k in frames:
        frame = run.frame(k)
        meshes = {"disks": disk_mesh(run, frame), "contacts": contact_mesh(run, frame),
                  "walls": wall_mesh(run, frame, keep)}
        for series, mesh in meshes.items():
            path = out_dir / f"{series}_{k:05d}.vtu"
            _write_vtu(path, mesh)
            written.append(path)
            entries[series].append((float(run.frame_time[k]), path.name))
    for series in SERIES:
        path = out_dir / f"{series}.pvd"
        _write_atomic(path, lambda tmp, s=series: _pvd_tree(entries[s]).write(
            tmp, encoding="utf-8", xml_declaration=True))
        written.append(path)
    path = out_dir / "README.txt"
    _write_atomic(path, lambda tmp: Path(tmp).write_text(_readme(run, keep, every),
                                                         encoding="utf-8"))
    written.append(path)
    return written


def visible_walls(run: Run) -> np.ndarray:
    """Indices of the sphero-lines to draw: those whose centre x [m] lies within one cell
    width of the cell, -width <= cx <= 2 width (parked lines such as the opened hopper
    gate at x = -10 width are left out)."""
    width = float(run.config.cell.width)
    cx = run.walls[:, 0] if len(run.walls) else np.zeros(0)
    margin = OFF_CELL_WIDTHS * width
    return np.flatnonzero((cx >= -margin) & (cx <= width + margin))


def disk_mesh(run: Run, frame: Frame) -> meshio.Mesh:
    """Disk centres [m] as vertices, with diameter, radius [m], velocity, speed [m/s] and
    spin [rad/s] as point data."""
    n = len(run.diameter)
    points = _xyz(frame.position)
    velocity = _xyz(frame.velocity)
    cells = [("vertex", np.arange(n, dtype=np.int64)[:, None])]
    data = {"diameter": np.asarray(run.diameter, dtype=np.float64),
            "radius": 0.5 * np.asarray(run.diameter, dtype=np.float64),
            "velocity": velocity, "speed": np.hypot(velocity[:, 0], velocity[:, 1]),
            "spin": np.asarray(frame.spin, dtype=np.float64),
            "disk_id": np.arange(n, dtype=np.int32)}
    return meshio.Mesh(points, cells, point_data=data)


def contact_mesh(run: Run, frame: Frame) -> meshio.Mesh:
    """One line per contact: centre of disk i to centre of disk j, or to the contact point
    [m] for a sphero-line (j < 0); forces [N/m], mu_star and wall_contact as cell data."""
    c = frame.contacts
    i = np.asarray(c.i, dtype=np.int64)
    j = np.asarray(c.j, dtype=np.int64)
    n, w = len(run.diameter), len(run.walls)
    if len(i) and (i.min() < 0 or i.max() >= n or j.max() >= n or (-1 - j).max() >= w):
        raise IntrudemError(f"{run.path}: frame at t = {frame.time} s has contact indices "
                            f"outside the {n} disks and {w} sphero-lines")
    wall = j < 0
    start = frame.position[i] if len(i) else np.zeros((0, 2))
    end = np.asarray(c.point, dtype=np.float64).reshape(-1, 2).copy()
    end[~wall] = frame.position[j[~wall]]
    # each line gets its own two points, so the mesh is valid with any contact count
    points = _xyz(np.stack([start, end], axis=1).reshape(-1, 2))
    lines = np.arange(2 * len(i), dtype=np.int64).reshape(-1, 2)
    data = {"normal_force": np.asarray(c.normal_force, dtype=np.float64),
            "tangential_force": np.asarray(c.tangential_force, dtype=np.float64),
            "mu_star": np.asarray(c.mu_star, dtype=np.float64),
            "wall_contact": wall.astype(np.int32),
            "i": i.astype(np.int32), "j": j.astype(np.int32)}
    return meshio.Mesh(points, [("line", lines)],
                       cell_data={k: [v] for k, v in data.items()})


def wall_mesh(run: Run, frame: Frame, keep: np.ndarray) -> meshio.Mesh:
    """Sphero-lines `keep` as lines p1 = c - half u to p2 = c + half u [m] where they are
    at the frame (older files: as at the start, the intruder at the frame's
    intruder_height); thickness [m] and wall_id as cell data."""
    walls = run.walls if frame.walls is None else frame.walls
    rows = np.array(walls[keep], dtype=np.float64).reshape(-1, 8)
    for r, w in enumerate(keep):
        if frame.walls is None and run.wall_names[w] == "intruder":
            rows[r, 1] = frame.intruder_height
    c, u, half = rows[:, 0:2], rows[:, 2:4], rows[:, 4:5]
    points = _xyz(np.stack([c - half * u, c + half * u], axis=1).reshape(-1, 2))
    lines = np.arange(2 * len(rows), dtype=np.int64).reshape(-1, 2)
    data = {"thickness": 2.0 * rows[:, 5], "wall_id": np.asarray(keep, dtype=np.int32)}
    return meshio.Mesh(points, [("line", lines)],
                       cell_data={k: [v] for k, v in data.items()})


def _xyz(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([xy, np.zeros(len(xy))])


def _write_vtu(path: Path, mesh: meshio.Mesh):
    # meshio writes a zero-block compressed array for an empty mesh, which readers may
    # reject; an uncompressed empty array is plainly valid VTK
    empty = len(mesh.points) == 0 or sum(len(b.data) for b in mesh.cells) == 0
    _write_atomic(path, lambda tmp: meshio.write(
        tmp, mesh, file_format="vtu", **({"compression": None} if empty else {})))


def _write_atomic(path: Path, write):
    """Call write(temporary path) and rename the result over `path`, so that a failed
    export never leaves a half-written file and never clobbers any other file."""
    try:
        with replacing(path) as tmp:
            write(str(tmp))
    except OSError as err:
        raise IntrudemError(f"{path}: cannot write ({err.strerror or err})") from None


def _pvd_tree(entries: list[tuple[float, str]]) -> ET.ElementTree:
    root = ET.Element("VTKFile", type="Collection", version="0.1",
                      byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for time, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(time), group="", part="0", file=name)
    ET.indent(root)
    return ET.ElementTree(root)


def _readme(run: Run, keep: np.ndarray, every: int) -> str:
    lines = [f"ParaView export of {run.path} (intrudem), every {every} frame(s).",
             "Open disks.pvd, contacts.pvd and walls.pvd: their timestep is the frame "
             "time [s].",
             "File suffix _NNNNN = frame index in the run file. SI units; lengths in m, "
             "z = 0 (2D); forces per metre of depth.",
             "Disks are vertices: glyph them as spheres scaled by 'diameter' (scale "
             "factor 1).",
             "Contact lines join disk i to disk j, or disk i to the contact point on a "
             "sphero-line.", ""]
    for series in SERIES:
        lines.append(f"{series}_NNNNN.vtu")
        for name, where, units, text in FIELDS[series]:
            lines.append(f"  {name:<17} {where:<11} [{units}]  {text}")
        lines.append("")
    lines.append("wall_id -> name:")
    lines += [f"  {w}: {run.wall_names[w]}" for w in keep]
    shown = set(int(w) for w in keep)
    skipped = [run.wall_names[w] for w in range(len(run.walls)) if w not in shown]
    lines.append(f"Not drawn (centre x more than {OFF_CELL_WIDTHS:g} cell width outside "
                 f"the cell): {', '.join(skipped) if skipped else 'none'}")
    return "\n".join(lines) + "\n"
