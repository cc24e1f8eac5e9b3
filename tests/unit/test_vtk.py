"""ParaView export (intrudem.io.vtk) of a small hand-made run file."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from intrudem import Particles, Simulation
from intrudem.config.schema import preset
from intrudem.errors import IntrudemError
from intrudem.io.runfile import CONTACT_FIELDS, RunWriter, open_run
from intrudem.io.vtk import export_vtk
from intrudem.config.geometry import walls_for

TIMES = [0.0, 0.002, 0.004]
HEIGHTS = [0.020, 0.021, 0.023]


def _contacts(rows):
    """Contact table from (i, j, point, normal_force, tangential_force, mu_star) rows."""
    c = {name: [] for name in CONTACT_FIELDS}
    for i, j, point, fn, ft, mu in rows:
        for name, v in zip(("i", "j", "point", "normal", "overlap", "normal_force",
                            "tangential_force", "rolling_moment", "mu_star"),
                           (i, j, point, (0.0, 1.0), -1e-6, fn, ft, 0.0, mu)):
            c[name].append(v)
    shape = {name: (len(rows), 2) if cols else (len(rows),)
             for name, (_, cols, _) in CONTACT_FIELDS.items()}
    return {name: np.array(v, dtype=CONTACT_FIELDS[name][2]).reshape(shape[name])
            for name, v in c.items()}


def _state():
    """An engine state for the checkpoint a run file must hold (its content is not read)."""
    return Simulation(Particles([[0.01, 0.01]], [0.002]), [], preset("quick").law,
                      dt_fraction=0.1).state


@pytest.fixture()
def setup(tmp_path):
    cfg = preset("quick")
    walls = walls_for(cfg)
    names = [w.name for w in walls] + ["gate"]
    rows = np.array([w.row() for w in walls])
    # the opened hopper gate, parked far to the left: must not be drawn
    gate = np.array([-10.0 * cfg.cell.width, 0.05, 1.0, 0.0, 0.005, 0.0, 0.0, 0.0])
    rows = np.vstack([rows, gate])
    bottom, intr = names.index("bottom"), names.index("intruder")
    d = np.array([0.002, 0.003, 0.004])
    path = tmp_path / "run.h5"
    writer = RunWriter(path, cfg, d, names, rows, header={"kind": "test"})
    pos0 = np.array([[0.040, 0.030], [0.0425, 0.030], [0.060, 0.002]])
    contacts = [
        _contacts([(0, 1, (0.041, 0.030), 3.5, -0.25, -0.1),
                   (2, -1 - bottom, (0.060, 0.0), 7.25, 0.5, 0.2)]),
        {},  # a frame without contacts
        _contacts([(1, -1 - intr, (0.050, 0.024), 1.5, 0.0, 0.0)]),
    ]
    for k, t in enumerate(TIMES):
        pos = pos0 + k * np.array([0.0, 0.001])
        frame_rows = rows.copy()  # the lines where they are at the frame
        frame_rows[intr, 1] = HEIGHTS[k]
        writer.add("frames", {"time": t, "step": 10 * k, "intruder_height": HEIGHTS[k],
                          "position": pos, "velocity": np.full((3, 2), 0.1 * k),
                          "spin": np.array([1.0, -2.0, 3.0]) * k, "walls": frame_rows,
                          "contacts": contacts[k]})
    writer.flush(checkpoint=_state(), driver={}, status="complete")
    return open_run(path), tmp_path / "vtk", pos0, names


def _pvd(path):
    sets = ET.parse(path).getroot().find("Collection").findall("DataSet")
    return [(float(s.get("timestep")), s.get("file")) for s in sets]


def test_series_files_and_collections(setup):
    run, out, _, _ = setup
    (out).mkdir()
    (out / "notes.txt").write_text("mine")
    paths = export_vtk(run, out)
    assert len(paths) == 3 * 3 + 3 + 1
    assert all(p.is_file() for p in paths)
    for series in ("disks", "contacts", "walls"):
        assert _pvd(out / f"{series}.pvd") == [
            (t, f"{series}_{k:05d}.vtu") for k, t in enumerate(TIMES)]
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [p.name for p in paths] + ["notes.txt"])  # no temporary files left
    readme = (out / "README.txt").read_text()
    assert "normal_force" in readme and "[N/m]" in readme and "gate" in readme


def test_disks(setup):
    run, out, pos0, _ = setup
    export_vtk(run, out)
    m = meshio.read(out / "disks_00002.vtu")
    assert m.points.shape == (3, 3)
    np.testing.assert_allclose(m.points[:, :2], pos0 + [0.0, 0.002])
    assert np.all(m.points[:, 2] == 0)
    assert m.cells[0].type == "vertex" and len(m.cells[0].data) == 3
    np.testing.assert_allclose(m.point_data["diameter"], [0.002, 0.003, 0.004])
    np.testing.assert_allclose(m.point_data["radius"], [0.001, 0.0015, 0.002])
    np.testing.assert_allclose(m.point_data["velocity"], [[0.2, 0.2, 0.0]] * 3)
    np.testing.assert_allclose(m.point_data["speed"], [0.2 * np.sqrt(2)] * 3)
    np.testing.assert_allclose(m.point_data["spin"], [2.0, -4.0, 6.0])


def test_contacts(setup):
    run, out, pos0, _ = setup
    export_vtk(run, out)
    m = meshio.read(out / "contacts_00000.vtu")
    assert len(m.cells) == 1 and m.cells[0].type == "line"
    lines = m.cells[0].data
    assert lines.shape == (2, 2)
    ends = m.points[lines][:, :, :2]
    np.testing.assert_allclose(ends[0], pos0[[0, 1]])          # disk 0 to disk 1
    np.testing.assert_allclose(ends[1], [pos0[2], [0.060, 0.0]])  # disk 2 to the point
    np.testing.assert_allclose(m.cell_data["normal_force"][0], [3.5, 7.25])
    np.testing.assert_allclose(m.cell_data["tangential_force"][0], [-0.25, 0.5])
    np.testing.assert_allclose(m.cell_data["mu_star"][0], [-0.1, 0.2])
    assert list(m.cell_data["wall_contact"][0]) == [0, 1]

    # no contacts: still a well-formed VTU with zero cells
    piece = ET.parse(out / "contacts_00001.vtu").getroot().find("UnstructuredGrid/Piece")
    assert piece.get("NumberOfCells") == "0" and piece.get("NumberOfPoints") == "0"

    m = meshio.read(out / "contacts_00002.vtu")
    np.testing.assert_allclose(m.points[m.cells[0].data][0, :, :2],
                               [pos0[1] + [0.0, 0.002], [0.050, 0.024]])
    assert list(m.cell_data["wall_contact"][0]) == [1]


def test_walls(setup):
    run, out, _, names = setup
    export_vtk(run, out)
    intr = names.index("intruder")
    for k in range(3):
        m = meshio.read(out / f"walls_{k:05d}.vtu")
        ids = list(m.cell_data["wall_id"][0])
        assert ids == [w for w, n in enumerate(names) if n != "gate"]
        ends = m.points[m.cells[0].data]
        r = ids.index(intr)
        np.testing.assert_allclose(ends[r, :, 1], [HEIGHTS[k]] * 2)
        row = run.walls[intr]
        np.testing.assert_allclose(ends[r, :, 0], [row[0] - row[4], row[0] + row[4]])
        np.testing.assert_allclose(m.cell_data["thickness"][0][r], 2 * row[5])
        assert row[5] > 0
    left = ids.index(names.index("left"))
    np.testing.assert_allclose(ends[left, :, :2], [[0.0, 0.0], [0.0, run.walls[0, 4] * 2]])


def test_every_skips_frames(setup):
    run, out, _, _ = setup
    paths = export_vtk(run, out, every=2)
    assert sorted(p.name for p in paths if p.name.startswith("disks_")) == [
        "disks_00000.vtu", "disks_00002.vtu"]
    assert _pvd(out / "walls.pvd") == [(TIMES[0], "walls_00000.vtu"),
                                       (TIMES[2], "walls_00002.vtu")]
    assert not (out / "disks_00001.vtu").exists()


def test_bad_input(setup, tmp_path):
    run, out, _, _ = setup
    for every in (0, -1, 1.5):
        with pytest.raises(IntrudemError, match="every"):
            export_vtk(run, out, every=every)
    blocker = tmp_path / "afile"
    blocker.write_text("keep")
    with pytest.raises(IntrudemError, match="not a folder"):
        export_vtk(run, blocker)
    assert blocker.read_text() == "keep"

    empty = tmp_path / "empty.h5"
    RunWriter(empty, preset("quick"), np.array([0.002]), ["left"],
              np.array([[0.0, 0.1, 0.0, 1.0, 0.1, 0.0, 0.0, 0.0]]),
              header={}).flush(checkpoint=_state(), driver={}, status="complete")
    with pytest.raises(IntrudemError, match="no recorded frames"):
        export_vtk(open_run(empty), tmp_path / "vtk_empty")
