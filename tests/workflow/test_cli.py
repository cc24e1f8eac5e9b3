"""The command line: config show/check, bad input, info on a finished run."""

import pytest

from support import intrudem, intrudem_process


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
    """In a process of its own, as a user runs it: one line, exit 2, no traceback."""
    assert "unknown preset" in one_line_error(intrudem_process("config", "show", "slow"))
    assert "no such configuration file" in one_line_error(
        intrudem_process("config", "check", str(tmp_path / "none.toml")))
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    assert "not a readable HDF5 run file" in one_line_error(intrudem_process("info", str(junk)))
    assert junk.read_bytes() == b"not hdf5 at all"
    assert "no such run folder" in one_line_error(intrudem_process("resume", str(tmp_path / "x")))
    assert "not a run folder" in one_line_error(intrudem_process("resume", str(tmp_path)))
    assert "no such bed file" in one_line_error(
        intrudem_process("run", "quick", "--out", str(tmp_path / "r"), "--bed", str(junk) + "x"))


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


# ---------------------------------------------------------------- one error handler
def _handler_app():
    """A Typer app with a command per error the CLI's handler maps."""
    import typer

    from intrudem.cli import _command
    from intrudem.errors import Interrupted, IntrudemError, SimulationError

    app = typer.Typer()
    errors = {"bad": IntrudemError("cell.width: too wide"),
              "unphysical": SimulationError("disk 3 has a non-finite position"),
              "os": PermissionError(13, "Permission denied", "/x/y.nc"),
              "ctrl-c": KeyboardInterrupt(),
              "lost": Interrupted("interrupted during the preparation; no bed was written"),
              "ok": None}

    def raising(err):
        def body():
            if err is not None:
                raise err
        return body

    for name, err in errors.items():
        _command(app, name)(raising(err))
    return app


@pytest.mark.parametrize("name, code, message", [
    ("bad", 2, "error: cell.width: too wide"),
    ("unphysical", 1, "error: the simulation became unphysical: disk 3 has a non-finite"),
    ("os", 2, "error: /x/y.nc: Permission denied"),
    ("ctrl-c", 130, "error: interrupted"),
    ("lost", 130, "error: interrupted during the preparation; no bed was written"),
    ("ok", 0, ""),
])
def test_one_handler_maps_each_error_to_one_line_and_an_exit_status(name, code, message):
    from typer.testing import CliRunner

    r = CliRunner().invoke(_handler_app(), [name])
    assert r.exit_code == code, (r.stdout, r.stderr, r.exception)
    assert r.stderr.startswith(message) and r.stderr.count("\n") == (1 if message else 0)
    assert r.exception is None or isinstance(r.exception, SystemExit)  # nothing escaped


def test_the_app_reports_through_the_handler_in_process():
    """`app` (the console script, CliRunner) reports as `python -m intrudem.cli` does."""
    from typer.testing import CliRunner

    from intrudem.cli import app

    r = CliRunner().invoke(app, ["config", "show", "slow"])
    assert r.exit_code == 2 and r.stderr.startswith("error: unknown preset 'slow'")
    r = CliRunner().invoke(app, ["info", "/no/such/run"])
    assert r.exit_code == 2 and "no such run file" in r.stderr


def test_intrudem_error_is_not_a_value_error():
    """A reader's `except ValueError` must not swallow our own messages."""
    from intrudem.errors import Interrupted, IntrudemError

    assert not issubclass(IntrudemError, ValueError)
    assert issubclass(Interrupted, KeyboardInterrupt)


# ---------------------------------------------------------------- --out checked first
@pytest.mark.parametrize("args", [
    ["cg", "{missing}", "--out", "{blocked}/fields.nc"],
    ["piv", "{missing}", "--out", "{blocked}/piv.nc"],
    ["compare", "{missing}", "{missing}", "--out", "{blocked}/cmp"],
    ["render", "{missing}", "--out", "{blocked}/img"],
    ["report", "{missing}", "--out", "{blocked}/rep"],
    ["export", "vtk", "{missing}", "--out", "{blocked}/vtk"],
    ["prepare", "quick", "--out", "{blocked}/bed.h5"],
])
def test_an_unwritable_out_fails_before_any_input_is_read(tmp_path, args):
    """--out below a file: refused with one line and exit 2 before the inputs are even
    opened (the inputs here do not exist, and their error is not the one reported)."""
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    args = [a.format(missing=tmp_path / "none", blocked=blocked) for a in args]
    err = one_line_error(intrudem(*args))
    assert f"{blocked}/" in err and "cannot write there" in err and "not a folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # nothing created


@pytest.mark.skipif(__import__("os").geteuid() == 0, reason="root may write anywhere")
def test_a_read_only_folder_is_refused_before_the_computation(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        err = one_line_error(intrudem("cg", tmp_path / "none", "--out", ro / "f.nc"))
    finally:
        ro.chmod(0o755)
    assert "cannot write there (Permission denied)" in err


def test_check_writable_creates_nothing(tmp_path):
    from intrudem.errors import IntrudemError
    from intrudem.io.files import check_writable

    assert check_writable(tmp_path / "new" / "deeper" / "f.nc") == \
        tmp_path / "new" / "deeper" / "f.nc"
    check_writable(tmp_path / "new-folder", folder=True)
    assert list(tmp_path.iterdir()) == []  # the probe file is gone, no folder made
    (tmp_path / "f").write_text("")
    with pytest.raises(IntrudemError, match="exists and is not a folder"):
        check_writable(tmp_path / "f", folder=True)
