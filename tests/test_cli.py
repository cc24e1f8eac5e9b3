"""The command line: config show/check, bad input, info on a finished run."""

import pytest

from conftest import intrudem


def one_line_error(r, code=2):
    assert r.returncode == code, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith("error: ") and r.stderr.strip().count("\n") == 0, r.stderr
    return r.stderr


@pytest.mark.parametrize("name", ["paper", "stiff", "fast", "quick"])
def test_config_show_round_trips_through_check(tmp_path, name):
    r = intrudem("config", "show", name)
    assert r.returncode == 0, r.stderr
    path = tmp_path / f"{name}.toml"
    path.write_text(r.stdout)
    r = intrudem("config", "check", str(path))
    assert r.returncode == 0 and "valid" in r.stdout, r.stderr


@pytest.mark.parametrize("edit, message", [
    ("[cell]\nwidht = 0.1\n", "unknown key 'cell.widht'"),
    ("[cell]\nwidth = 'wide'\n", "cell.width: Input should be a valid number"),
    ("[cell]\nwidth = -0.1\n", "cell.width: Input should be greater than 0"),
    ("[particles]\nd_min = 0.005\n", "d_min = 0.005 m is larger than d_max"),
    ("[intruder]\nlength = 0.2\n", "intruder length 0.2 m is not smaller than the cell"),
    ("[intruder]\nx = 0.098\n", "does not fit inside the cell"),
    ("[particles]\ncount = 100000\n", "100000 disks do not fit"),
    ("[time]\ndt = 1e-5\n", "unstable time step"),
    ("[cell\n", "not valid TOML"),
    ("[cell]\nwidth = inf\n", "cell.width: Input should be a finite number"),
    ("[pulloff]\nvelocity = nan\n", "pulloff.velocity: Input should be a finite number"),
    ("[pulloff]\nmotion = 'cyclic'\nduration = 1.0\n[recording]\nframe_every = 'time'\n",
     "leaves the cell"),
    ("[pulloff]\nvelocity = -0.001\n", "lies behind the intruder's start"),
    ("[pulloff]\nstop_height = 2.0\n", "pulloff.stop_height = 2.0 m is outside"),
    ("[material]\ndamping = 'exact'\nrestitution = 0.05\n", "least a clamped linear"),
    ("[preparation]\nfill_kn = 1e12\n", "stiffer than the contact law"),
    ("[preparation]\noutlet = 0.003\n", "not wider than d_max"),
    # micrometre disks: checked row by row (no memory blow-up), then refused for their dt
    ("[particles]\nd_max = 4e-6\nd_min = 2e-6\n", "unstable time step"),
])
def test_config_check_names_the_problem(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(edit)
    assert message in one_line_error(intrudem("config", "check", str(path)))


def test_unknown_preset_and_missing_files(tmp_path):
    assert "unknown preset" in one_line_error(intrudem("config", "show", "slow"))
    assert "no such configuration file" in one_line_error(
        intrudem("config", "check", str(tmp_path / "none.toml")))
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    assert "not a readable HDF5 run file" in one_line_error(intrudem("info", str(junk)))
    assert junk.read_bytes() == b"not hdf5 at all"
    assert "no such run folder" in one_line_error(intrudem("resume", str(tmp_path / "x")))
    assert "not a run folder" in one_line_error(intrudem("resume", str(tmp_path)))
    assert "no such bed file" in one_line_error(
        intrudem("run", "quick", "--out", str(tmp_path / "r"), "--bed", str(junk) + "x"))


def test_a_run_folder_in_use_is_refused(tmp_path):
    from intrudem.io.files import RunLock

    (tmp_path / "config.toml").write_text("")
    with RunLock(tmp_path):
        err = one_line_error(intrudem("resume", str(tmp_path)))
    assert "another intrudem process is working on this run" in err


def test_help_shows_units():
    # rich markup would swallow [m] and [px/m] as style tags
    assert "kernel width [m]" in intrudem("cg", "--help").stdout
    text = " ".join(intrudem("piv", "--help").stdout.split())
    assert "calibration [px/m]" in text and "vx,vy of the camera [m/s]" in text


def test_config_show_and_check_print_the_effective_restitution(tmp_path):
    """Nominal damping: e = 0.9 rebounds at 0.902 (docs/model.md); exact: at 0.9."""
    r = intrudem("config", "show", "paper")
    assert r.stdout.splitlines()[0].endswith("rebounds with e = 0.9020"), r.stdout
    path = tmp_path / "exact.toml"
    assert 'damping = "nominal"' in r.stdout
    path.write_text(r.stdout.replace('damping = "nominal"', 'damping = "exact"'))
    r = intrudem("config", "check", str(path))
    assert r.returncode == 0, r.stderr
    assert "exact damping" in r.stdout and "rebounds with e = 0.9000" in r.stdout
