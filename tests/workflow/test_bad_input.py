"""Bad input at the command line: one line and status 2, nothing on disk changed, and
no number option, grid or file that yields a traceback or a silently wrong result."""
import hashlib
import shutil

import h5py
import numpy as np
import pytest
import tomli_w

from intrudem.errors import GRID_POINTS, IntrudemError, check_grid

from support import SMALL_UNKILLED, intrudem, run_folder


def one_line_error(r, *words, code=2):
    assert r.returncode == code, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith("error: ") and r.stderr.strip().count("\n") == 0, r.stderr
    for w in words:
        assert w in r.stderr, r.stderr
    return r.stderr


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A finished 60-disk run: root/run (root/small.toml its configuration)."""
    return run_folder(tmp_path_factory.mktemp("bad-input"), SMALL_UNKILLED)


# ------------------------------------------------------------------ the parser's errors
@pytest.mark.parametrize("args, words", [
    (["resume", "nowhere", "--threads", "0"], ["'--threads'", "'intrudem resume --help'"]),
    (["no-such-command"], ["No such command", "'intrudem --help'"]),
    (["cg"], ["Missing argument", "'intrudem cg --help'"]),
    (["config", "show", "fast", "--bogus"], ["No such option: --bogus"]),
    (["sweep", "x.toml", "--workers", "0"], ["'--workers'"]),
])
def test_usage_errors_are_one_line(args, words):
    one_line_error(intrudem(*args), *words)


# ------------------------------------------------------------------ nothing damaged
def test_a_field_file_replaces_only_a_field_file(small, tmp_path):
    """cg and piv write NetCDF: an --out that is a run file or a configuration is refused
    before anything is read, and stays as it was; an earlier field file is replaced."""
    run = tmp_path / "run"
    shutil.copytree(small / "run", run)
    before = digest(run / "run.h5")
    one_line_error(intrudem("cg", run, "--out", run / "run.h5", "--frames", "0"),
                   "is not a NetCDF file: not replaced")
    assert digest(run / "run.h5") == before
    toml = tmp_path / "precious.toml"
    toml.write_text("seed = 1\n")
    one_line_error(intrudem("piv", tmp_path / "no-images", "--out", toml),
                   "is not a NetCDF file")
    assert toml.read_text() == "seed = 1\n"
    fields = tmp_path / "fields.nc"
    for _ in range(2):  # the second replaces the first
        r = intrudem("cg", run, "--out", fields, "--frames", "0", "--no-stresses")
        assert r.returncode == 0, r.stderr
    assert fields.is_file()


def test_a_refused_run_leaves_its_folder_as_it_was(small, tmp_path):
    """A bed left in the folder that does not fit the configuration is refused before
    config.toml is written (the folder can be used again); a --bed beside another bed
    in the folder is refused too, neither replaced."""
    out = tmp_path / "out"
    out.mkdir()
    shutil.copy(small / "run" / "bed.h5", out / "bed.h5")
    other = tmp_path / "other.toml"
    other.write_text(tomli_w.dumps({**SMALL_UNKILLED, "seed": 7}))
    one_line_error(intrudem("run", other, "--out", out), "prepared with another")
    assert sorted(p.name for p in out.iterdir()) == ["bed.h5"]
    before = digest(out / "bed.h5")
    one_line_error(intrudem("run", small / "small.toml", "--out", out, "--bed",
                            small / "run" / "bed.h5"), "bed.h5 exists")
    assert digest(out / "bed.h5") == before
    assert sorted(p.name for p in out.iterdir()) == ["bed.h5"]


# ------------------------------------------------------------------ numbers
@pytest.mark.parametrize("args, words", [
    (["report", "{run}", "--out", "{tmp}/rep", "--smoothing", "nan"],
     ["--smoothing must be a finite number"]),
    (["cg", "{run}", "--out", "{tmp}/f.nc", "--domain", "0,inf,0,0.05"],
     ["--domain '0,inf,0,0.05'", "finite"]),
    (["cg", "{run}", "--out", "{tmp}/f.nc", "--domain", "0,1e300,0,0.05"], ["would hold"]),
    (["cg", "{run}", "--out", "{tmp}/f.nc", "--dx", "1e-9"], ["would hold", "larger dx"]),
    (["cg", "{run}", "--out", "{tmp}/f.nc", "--w", "1e300"], ["larger than the domain"]),
    (["render", "{run}", "--out", "{tmp}/img", "--frames", "0,1", "--size", "200000,200000"],
     ["would hold", "--size"]),
    (["render", "{run}", "--out", "{tmp}/img", "--frames", "0,1", "--px-per-d", "1e-300"],
     ["pixels per bead diameter"]),
    (["report", "{run}", "--out", "{tmp}/rep", "--window", "1e300"],
     ["window must be < 1 m"]),
])
def test_number_options_out_of_reason_are_refused(small, tmp_path, args, words):
    args = [a.format(run=small / "run", tmp=tmp_path) for a in args]
    one_line_error(intrudem(*args), *words)
    assert list(tmp_path.iterdir()) == []  # no folder or file left behind


def test_check_grid_bounds_the_points():
    check_grid("g", float(GRID_POINTS), "")
    for points in (GRID_POINTS * 1.01, np.inf, np.nan):
        with pytest.raises(IntrudemError, match="g would hold"):
            check_grid("g", points, "a hint")


# ------------------------------------------------------------------ files
def test_a_damaged_contact_table_is_one_line(small, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(small / "run", run)
    with h5py.File(run / "run.h5", "r+") as f:
        i = f["frames/contacts/i"]
        assert len(i), "the run has contacts"
        i[0] = 10**9  # a member past the 60 disks
    one_line_error(intrudem("cg", run, "--out", tmp_path / "f.nc"), "is unreadable",
                   "contact members out of range")


def test_fields_of_the_wrong_kind_are_not_compared(small, tmp_path):
    """compare takes PIV fields first: coarse-grained ones there (the arguments swapped)
    are refused instead of compared."""
    cg = tmp_path / "cg.nc"
    assert intrudem("cg", small / "run", "--out", cg, "--frames", "0:2",
                    "--no-stresses").returncode == 0
    one_line_error(intrudem("compare", cg, cg, "--out", tmp_path / "cmp"),
                   "not PIV fields")


# ------------------------------------------------------------------ configurations
@pytest.mark.parametrize("recording, words", [
    ({"burst_every": 1e-300}, "shorter than the travel between two samples"),
    ({"burst_heights": [-1.0, 0.02]}, "lie behind the intruder's start"),
])
def test_config_check_refuses_bursts_that_cannot_be(tmp_path, recording, words):
    path = tmp_path / "c.toml"
    path.write_text(tomli_w.dumps({**SMALL_UNKILLED, "recording": recording}))
    one_line_error(intrudem("config", "check", path), words)


def test_config_check_refuses_liquid_on_a_dry_bed(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(tomli_w.dumps({**SMALL_UNKILLED, "capillary": {"volume": 1e-12}}))
    one_line_error(intrudem("config", "check", path), "volume given for a dry bed")


@pytest.mark.parametrize("sweep, words", [
    ("[sweep]\nseeds = 1000000000000\n", ["seeds = 1000000000000", "give 1 to"]),
    ('[sweep]\n"pulloff.velocity" = [0.02]\n[sweep.pulloff]\nvelocity = [0.03]\n',
     ["'pulloff.velocity' is given twice"]),
])
def test_sweep_files_that_would_mislead_are_refused(tmp_path, sweep, words):
    (tmp_path / "small.toml").write_text(tomli_w.dumps(SMALL_UNKILLED))
    path = tmp_path / "sweep.toml"
    path.write_text('base = "small.toml"\n' + sweep)
    one_line_error(intrudem("sweep", path, "--check"), *words)


def test_piv_thresholds_are_checked():
    from intrudem.piv import PIV

    with pytest.raises(IntrudemError, match="s2n_threshold must be finite and >= 0"):
        PIV(scale=1000.0, dt=0.05, s2n_threshold=-1.0)
    with pytest.raises(IntrudemError, match="median_threshold must be finite and > 0"):
        PIV(scale=1000.0, dt=0.05, median_threshold=float("nan"))


def test_a_point_beside_a_run_is_refused(small):
    from intrudem.report.versus import Versus

    with pytest.raises(IntrudemError, match="a run has no points"):
        Versus(point=3).compute(None, small / "run")
