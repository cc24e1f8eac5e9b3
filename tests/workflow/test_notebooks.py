"""The example notebooks (examples/*.ipynb) run from top to bottom on the smallest
settings that still show their result: a notebook that no longer runs fails here.

Each notebook's cell tagged "parameters" holds its laptop-sized settings; the test adds
a cell after it with the small ones below (what papermill calls injected parameters)
and executes the notebook with nbclient in a temporary folder that they share."""
import ast
import time
from pathlib import Path

import pytest

from support import SMALL_UNKILLED

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# SMALL_UNKILLED as dotted keys over the `quick` preset: 60 disks in a 40 mm cell
SMALL_CHANGES = {f"{section}.{key}": value for section, table in SMALL_UNKILLED.items()
                 if isinstance(table, dict) for key, value in table.items()}
SMALL_CHANGES["seed"] = SMALL_UNKILLED["seed"]
SMALL_CHANGES["recording.burst_every"] = None  # quick's bursts need its sampling interval

# the small bed with 150 disks (deep enough for a camera's region of interest), pulled 5 mm
# at 20 mm/s, with one burst of 10 frames 0.01 s apart from its start: the camera, PIV
# and experiment notebooks
FILMED_CHANGES = {**SMALL_CHANGES, "particles.count": 150, "pulloff.stop_height": None,
                  "pulloff.duration": 0.25, "recording.interval": 0.002,
                  "recording.frame_interval": 0.002, "recording.contacts": False,
                  "recording.burst_every": 0.01, "recording.burst_interval": 0.01,
                  "recording.burst_duration": 0.1}

# the small bed with 150 disks over the `blade` preset, the plate 15 mm up turning at
# 8 rad/s (0.6 turns: more than the half turn over which a plate's torque is averaged)
BLADE_CHANGES = {**{k: v for k, v in SMALL_CHANGES.items() if not k.startswith("pulloff.")},
                 "particles.count": 150, "intruder.start_height": 0.015,
                 "pulloff.omega": 8.0, "recording.interval": 0.004,
                 "recording.frame_interval": 0.05}

# the small bed without bursts, a frame every 2 mm: the fewer frames, the shorter each
# member's report numbers
SWEPT_CHANGES = {**SMALL_CHANGES, "recording.frame_interval": 0.002}

PARAMETERS = {
    "01_first_pulloff": {"CHANGES": SMALL_CHANGES, "OUT": "runs/first"},
    "02_coarse_graining": {"CHANGES": SMALL_CHANGES, "OUT": "runs/first", "WINDOW": 0.003},
    "03_piv": {"CHANGES": FILMED_CHANGES, "OUT": "runs/filmed", "BURST": 0,
               "IMAGE_SIZE": (384, 384), "WORKERS": 1},
    # one worker: on two busy cores two worker processes start and run slower than one
    "04_sweep_ensemble": {"CHANGES": SWEPT_CHANGES, "SEEDS": 2, "SWEPT": {}, "WORKERS": 1,
                          "OUT": "runs/sweep"},
    "05_turning_blade": {"CHANGES": BLADE_CHANGES, "TURNS": 0.6, "OUT": "runs/blade"},
    "06_synthetic_experiment": {"CHANGES": FILMED_CHANGES, "OUT": "runs/filmed", "BURST": 0,
                                "IMAGE_SIZE": (384, 384), "WORKERS": 1,
                                "EXPERIMENT": "runs/experiment"},
}


def notebooks():
    return sorted(p.stem for p in EXAMPLES.glob("*.ipynb"))


def test_every_notebook_has_small_parameters():
    assert notebooks(), "no notebook under examples/"
    assert set(notebooks()) == set(PARAMETERS)


def inject(nb, values: dict):
    """Insert a cell setting `values` after the cell tagged 'parameters'."""
    tagged = [i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, "a notebook needs exactly one cell tagged 'parameters'"
    names = {t.id for node in ast.parse(nb.cells[tagged[0]].source).body
             if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}
    assert set(values) <= names, f"not in the parameters cell: {sorted(set(values) - names)}"
    source = "\n".join(f"{k} = {v!r}" for k, v in values.items())
    cell = nbformat.v4.new_code_cell(source, metadata={"tags": ["injected-parameters"]})
    cell["id"] = "injected-parameters"
    nb.cells.insert(tagged[0] + 1, cell)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """One folder for all the notebooks, as on a user's laptop: a notebook that names
    the run an earlier one made (02 after 01, 06 after 03) reads it instead of running
    it again; run alone, each makes its own."""
    return tmp_path_factory.mktemp("notebooks")


@pytest.mark.parametrize("name", notebooks())
def test_notebook_runs(name, workdir):
    nb = nbformat.read(EXAMPLES / f"{name}.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{name}: outputs are stripped in git"
    inject(nb, PARAMETERS[name])
    start = time.perf_counter()
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(workdir)}}).execute()
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if "image/png" in o.get("data", {})]
    assert images, f"{name}: no figure shown"
    print(f"{name}: {time.perf_counter() - start:.1f} s")
