"""A wet bed end to end: one key makes the small bed wet; its run records the bridges of
every frame (each contact of the first frame bridged, the forces those of the law), it
reuses the dry bed (wetted as it lies), a bed filled wet is its own, and a run killed
and resumed is bit-identical."""
import os
import signal

import numpy as np
import pytest
import tomli_w

from intrudem.config.schema import load
from intrudem.io.runfile import open_run

from support import SMALL, SMALL_UNKILLED, assert_identical, intrudem

WET = {"capillary": {"bond_number": 2.0}}


@pytest.fixture(scope="module")
def wet(tmp_path_factory):
    """(folder, config file) of the small bed's run at Bo = 2, checkpointed at its end."""
    root = tmp_path_factory.mktemp("wet")
    cfg = root / "wet.toml"
    cfg.write_text(tomli_w.dumps({**SMALL_UNKILLED, **WET}))
    r = intrudem("run", cfg, "--out", root / "run")
    assert r.returncode == 0, r.stderr
    return root, cfg


def test_a_wet_run_records_its_bridges(wet):
    """Frame 0 (the bed just wetted): every contact has its bridge, and every bridge
    across a gap is within its rupture gap; at every frame each bridge's force is
    the law's at its gap (1e-12). `info` gives the Bond number."""
    root, cfg = wet
    law = load(str(cfg)).bridge_law
    with open_run(root / "run") as r:
        assert r.status == "complete" and r.config.bond_number == pytest.approx(2.0)
        radius = 0.5 * r.diameter
        first = r.frame(0).contacts
        b = r.bridges(0)
        bridged = set(zip(b["i"].tolist(), b["j"].tolist()))
        assert len(first) > 50 and set(zip(first.i.tolist(), first.j.tolist())) <= bridged
        stretched = 0
        for k in range(r.n_frames):
            b = r.bridges(k)
            ri, rj = radius[b["i"]], radius[np.maximum(b["j"], 0)]
            r_star = np.where(b["j"] >= 0, 2 * ri * rj / (ri + rj), 2 * ri)  # 2 r: a wall
            apart = b["gap"] > 0
            limit = np.array([law.rupture_gap(x) for x in r_star])
            assert np.all(b["gap"][apart] < limit[apart])
            expected = [law.force(g, x) for g, x in zip(b["gap"], r_star)]
            np.testing.assert_allclose(b["force"], expected, rtol=1e-12)
            stretched += int(apart.sum())
        assert stretched > 0  # bridges across gaps were recorded
    info = intrudem("info", root / "run")
    assert info.returncode == 0 and "bond_number [-]: 2" in info.stdout


def test_a_bed_wetted_as_it_lies_is_the_dry_bed(wet, tmp_path):
    """The wet run's bed serves a dry run of the same configuration (its bed does not
    depend on the bridges), which records no bridges."""
    root, _ = wet
    dry = tmp_path / "dry.toml"
    dry.write_text(tomli_w.dumps({**SMALL_UNKILLED, "pulloff": {"velocity": 0.02,
                                                               "stop_height": 0.006}}))
    r = intrudem("run", dry, "--out", tmp_path / "run", "--bed", root / "run" / "bed.h5")
    assert r.returncode == 0, r.stderr
    with open_run(tmp_path / "run") as run:
        assert run.bridges(0) is None and run.config.bond_number == 0.0


def test_a_wet_run_killed_and_resumed_is_bit_identical(wet, tmp_path):
    """SIGKILLed at its 20th kernel call, resumed: the same series, frames and final
    state as the run made at once, bridges included."""
    root, _ = wet
    cfg = tmp_path / "wet.toml"
    cfg.write_text(tomli_w.dumps({**SMALL, **WET}))  # a checkpoint after every sample
    out = tmp_path / "run"
    r = intrudem("run", cfg, "--out", out, "--bed", root / "run" / "bed.h5",
                 env=dict(os.environ, INTRUDEM_FAULT="step:20"))
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert intrudem("resume", out).returncode == 0
    with open_run(out) as a, open_run(root / "run") as b:
        assert_identical(a, b)
        for k in range(a.n_frames):
            for name, values in a.bridges(k).items():
                assert np.array_equal(values, b.bridges(k)[name]), (k, name)
        ca, cb = a.checkpoint(), b.checkpoint()
        assert np.array_equal(ca.pair_wet, cb.pair_wet)
        assert np.array_equal(ca.wall_wet, cb.wall_wet)


def test_the_dry_study_s_verdicts_say_a_wet_bed_is_another_system():
    """The stiffness study's beds are dry: a wet bed's report says its system differs
    in the Bond number; the same bed dry does not."""
    from intrudem.config.schema import preset
    from intrudem.report.verdicts import convergence_flags

    assert "capillary.bond_number" in convergence_flags(preset("cohesive"))["note"]
    assert "capillary" not in (convergence_flags(preset("fast"))["note"] or "")


def test_the_report_of_a_wet_run_draws_its_bridges(wet, tmp_path):
    """`intrudem report` on the wet run: bridges.png beside the dry report's figures, and
    on the page."""
    root, _ = wet
    r = intrudem("report", root / "run", "--out", tmp_path / "rep", "--animation-frames", 0)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "rep" / "bridges.png").stat().st_size > 10_000
    assert (tmp_path / "rep" / "force_network.png").exists()
    assert "Liquid bridges" in (tmp_path / "rep" / "report.html").read_text()


def test_a_bed_filled_wet_is_its_own_bed(wet, tmp_path):
    """`capillary.wetting = "filling"`: the bridges act from the first contact of the
    filling, so the bed is not the dry one (other positions), it starts the pull-off
    with every contact bridged, and a dry run refuses it as its bed."""
    root, _ = wet
    cfg = tmp_path / "filled.toml"
    cfg.write_text(tomli_w.dumps({**SMALL_UNKILLED, "capillary": {
        "bond_number": 2.0, "wetting": "filling"}}))
    r = intrudem("run", cfg, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    with open_run(tmp_path / "run") as filled, open_run(root / "run") as settled:
        a, b = filled.frame(0), settled.frame(0)
        assert not np.allclose(a.position, b.position, rtol=0, atol=1e-6)  # other packings
        first = a.contacts
        bridged = set(zip(filled.bridges(0)["i"].tolist(), filled.bridges(0)["j"].tolist()))
        assert len(first) > 50 and set(zip(first.i.tolist(), first.j.tolist())) <= bridged
    dry = tmp_path / "dry.toml"
    dry.write_text(tomli_w.dumps(SMALL_UNKILLED))
    r = intrudem("run", dry, "--out", tmp_path / "dry", "--bed", tmp_path / "run" / "bed.h5")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "[capillary]" in r.stderr
    # nor does a bed filled dry serve a run that fills wet
    r = intrudem("run", cfg, "--out", tmp_path / "again", "--bed", root / "run" / "bed.h5")
    assert r.returncode == 2 and "[capillary]" in r.stderr, r.stderr
