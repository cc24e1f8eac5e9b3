"""Configuration: presets, TOML round trip, derived values, and the reference in docs."""
from pathlib import Path

import math

import pytest

from intrudem import config
from intrudem.errors import IntrudemError


def test_paper_preset_is_model_md():
    cfg = config.preset("paper")
    assert cfg.law.kn == pytest.approx(1.92e8) and cfg.time_step == 1e-7
    assert cfg.particles.count == 1600 and cfg.pulloff.velocity == 1.2e-3
    assert cfg.preparation.method == "hopper"
    # MODEL.md 2: dt_c = sqrt(m_min/k_n) = 6.4e-6 s, so dt = dt_c/64
    assert cfg.dt_critical == pytest.approx(6.4e-6, rel=0.01)
    assert cfg.dt_critical / cfg.time_step == pytest.approx(64, rel=0.01)
    assert cfg.law.zeta == pytest.approx(0.0335, abs=1e-4)
    assert cfg.law.kr == pytest.approx(3e-3 ** 2 * 1.92e8 * 1e-4)
    assert cfg.law.mu_roll == pytest.approx(0.5 * 3e-3 * 1e-2)


def test_stiff_preset_is_paper_but_dt_and_soft_filling():
    """`stiff`: every value of `paper` but the time step (the faithful fraction of dt_c)
    and the soft filling that is stiffened to the paper's k_n."""
    stiff, paper = config.preset("stiff"), config.preset("paper")
    assert stiff.law == paper.law
    assert stiff.time_step == pytest.approx(config.STIFF_DT_FRACTION * paper.dt_critical)
    assert stiff.preparation.fill_kn == 3e6 and paper.preparation.fill_kn is None
    # its filling is the `fast` preset's, bit for bit: the same law and time step
    fast = config.preset("fast")
    assert stiff.fill_law == fast.law and stiff.fill_time_step == fast.time_step
    a, b = stiff.model_dump(), paper.model_dump()
    for d in (a, b):
        d.pop("time")
        d["preparation"].pop("fill_kn")
    assert a == b


def test_fast_preset_overlap_estimate_and_time_step():
    cfg = config.preset("fast")
    sigma = 2500 * 0.82 * 9.81 * 0.15  # hydrostatic stress at the bottom of the bed
    assert sigma / cfg.law.kn == pytest.approx(1e-3, rel=0.05)
    assert cfg.time_step == pytest.approx(0.1 * cfg.dt_critical)


@pytest.mark.parametrize("name", sorted(config.PRESETS))
def test_toml_round_trip(name):
    cfg = config.preset(name)
    assert config.from_toml(cfg.to_toml()) == cfg


def test_uniform_area_mean_diameter():
    p = config.ParticlesConfig(distribution="uniform_area")
    a0, a1 = 0.002 ** 2, 0.004 ** 2
    # E[sqrt(a)] for a uniform in [a0, a1], by the midpoint rule
    n = 100000
    mean = sum(math.sqrt(a0 + (a1 - a0) * (k + 0.5) / n) for k in range(n)) / n
    assert p.d_mean == pytest.approx(mean, rel=1e-8)


def test_strict_types_and_assignment():
    with pytest.raises(IntrudemError, match="valid boolean"):
        config.from_dict({"contact": {"rolling": "yes"}})
    with pytest.raises(IntrudemError, match="give only one of dt"):
        config.from_dict({"time": {"dt": 1e-7, "dt_fraction": 0.1}})
    with pytest.raises(IntrudemError, match="duration is required"):
        config.from_dict({"pulloff": {"motion": "cyclic"}, "recording": {"frame_every": "time"}})


def test_docs_list_every_key():
    text = (Path(__file__).parents[1] / "docs" / "configuration.md").read_text()
    assert config.reference_markdown() in text
