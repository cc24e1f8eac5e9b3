"""Configuration: presets, TOML round trip, derived values, and the reference in docs."""
from pathlib import Path

import math

import pytest

from intrudem.config import schema as config
from intrudem.errors import IntrudemError


def test_paper_preset_is_model_md():
    cfg = config.preset("paper")
    assert cfg.law.kn == pytest.approx(1.92e8) and cfg.time_step == 1e-7
    assert cfg.particles.count == 1600 and cfg.pulloff.velocity == 1.2e-3
    assert cfg.preparation.method == "hopper"
    # docs/model.md#particles: dt_c = sqrt(m_min/k_n) = 6.4e-6 s, so dt = dt_c/64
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
    assert stiff.fill_law == fast.fill_law and stiff.fill_time_step == fast.fill_time_step
    a, b = stiff.model_dump(), paper.model_dump()
    for d in (a, b):
        d.pop("time")
        d["preparation"].pop("fill_kn")
    assert a == b


def test_fast_preset_overlap_estimate_and_time_step():
    """The soft filling keeps the hydrostatic overlap at the bottom of the bed near
    1e-3 d (docs/model.md#soft-filling-then-stiffening); `fast` pulls off at the study's
    level (4 times stiffer)."""
    cfg = config.preset("fast")
    sigma = 2500 * 0.82 * 9.81 * 0.15  # hydrostatic stress at the bottom of the bed
    assert sigma / cfg.fill_law.kn == pytest.approx(1e-3, rel=0.05)
    assert cfg.law.kn == config.FAST_KN == 4 * cfg.fill_law.kn
    assert cfg.time_step == pytest.approx(0.1 * cfg.dt_critical)
    assert cfg.fill_time_step == pytest.approx(2 * cfg.time_step)  # dt_c ~ k_n^-1/2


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


@pytest.mark.parametrize("data, message", [
    ({"pulloff": {"drive": "spring"}}, "spring_stiffness is required"),
    ({"pulloff": {"drive": "spring", "spring_stiffness": 100.0, "omega": 1.0}},
     "needs motion = 'constant' and omega = 0"),
    ({"pulloff": {"motion": "rotate", "omega": 1.0}, "recording": {"frame_every": "time"}},
     r"needs pulloff.omega != 0 \(or an angle_program\) and pulloff.duration"),
    ({"pulloff": {"motion": "rotate", "omega": 1.0, "duration": 2.0},
      "intruder": {"start_height": 0.03}}, "frames by height need monotone motion"),
    ({"intruder": {"shape": "polygon"}}, "needs intruder.vertices"),
    ({"intruder": {"shape": "segments", "vertices": [[0.0, 0.0, 0.01]]}},
     r"each entry is \[x1, y1, x2, y2\]"),
    ({"intruder": {"shape": "polygon", "vertices": [[0.0, 0.0], [0.01, 0.0], [0.0]]}},
     r"each entry is \[x, y\]"),
    ({"pulloff": {"motion": "rotate", "omega": 1.0, "duration": 1.0},
      "recording": {"frame_every": "time"}}, "the turning intruder reaches"),
    ({"bodies": [{"name": "a/b", "x": 0.05, "y": 0.05}]}, "bodies.0.name"),
    ({"pulloff": {"motion": "rotate", "angle_program": [[0.5, 0.0], [1.0, 90.0]],
                  "duration": 1.0}, "intruder": {"start_height": 0.03},
      "recording": {"frame_every": "time"}}, "the first at time 0"),
    ({"pulloff": {"motion": "rotate", "angle_program": [[0.0, 0.0], [1.0, 90.0]],
                  "omega": 1.0, "duration": 1.0}, "intruder": {"start_height": 0.03},
      "recording": {"frame_every": "time"}}, "replaces omega"),
    ({"intruder": {"shape": "cross", "length": 0.02, "x": 0.005}}, "does not fit inside"),
    ({"intruder": {"shape": "hexagon"}}, "intruder.shape"),
])
def test_bad_intruders_and_drives_are_refused_in_one_line(data, message):
    with pytest.raises(IntrudemError, match=message) as err:
        config.from_dict(data)
    assert "\n" not in str(err.value)


def test_a_bodys_motion_is_not_part_of_its_bed():
    """A further body's motion begins with the pull-off: beds with bodies that turn
    differently are the same bed; a body moved elsewhere is another."""
    body = {"name": "paddle", "shape": "cross", "x": 0.05, "y": 0.05}
    a = config.from_dict({"bodies": [dict(body, motion="rotate", omega=2.0)]})
    b = config.from_dict({"bodies": [body]})
    c = config.from_dict({"bodies": [dict(body, x=0.04)]})
    assert a.bed_sections() == b.bed_sections() != c.bed_sections()


def test_every_shape_builds_its_body():
    """Each shape's body from TOML keys: its segment count and rounding radius (D/2; a
    disk's L/2), its default H0 putting its lowest point 0.5 mm above the floor."""
    shapes = {"plate": (1, 0.001), "disk": (1, 0.005), "tee": (2, 0.001),
              "cross": (2, 0.001)}
    for shape, (k, radius) in shapes.items():
        cfg = config.from_dict({"intruder": {"shape": shape}})
        body = cfg.intruder_body()
        assert len(body.segments) == k and body.radius == radius
        assert cfg.intruder_start_height + body.extent()[2] == pytest.approx(5e-4)
    square = [[-0.003, -0.003], [0.003, -0.003], [0.003, 0.003], [-0.003, 0.003]]
    body = config.from_dict({"intruder": {"shape": "polygon", "vertices": square,
                                          "angle": 45.0}}).intruder_body()
    assert len(body.segments) == 4
    # turned by 45 deg: the first corner now lies on the -y axis
    assert body.segments[0][0] == pytest.approx((0.0, -0.003 * 2 ** 0.5), abs=1e-15)


def test_every_key_is_in_the_reference():
    text = config.reference_markdown()
    assert "### [[bodies]]" in text
    for key in config.preset("fast").flat().keys() - {"bodies"}:  # [[bodies]]: a list
        section, _, name = key.rpartition(".")
        assert f"| `{name}` |" in text.split(f"### [{section}]" if section else
                                             "### top level")[1], key
    # the documentation site fills the marker of docs/configuration.md with it
    page = (Path(__file__).parents[2] / "docs" / "configuration.md").read_text()
    assert "<!-- every key: generated from intrudem.config.reference_markdown() -->" in page


@pytest.mark.parametrize("data, message", [
    # below dt it would silently become one sample per step
    ({"recording": {"interval": 1e-12}},
     "recording.interval = 1e-12 s is shorter than the time step dt = 1e-07 s"),
    ({"recording": {"frame_every": "time", "frame_interval": 1e-3}},
     "recording.frame_interval = 0.001 s is shorter than recording.interval = 0.01 s"),
    ({"recording": {"frame_interval": 1e-6}},  # 1 um of travel at 1.2 mm/s: 0.8 ms
     "recording.frame_interval = 1e-06 m of travel"),
    # not numpy's "Maximum allowed size exceeded" from a lattice row of 2.5e302 sites
    ({"cell": {"width": 1e300}}, "cell.width = 1e+300 m spans more than 1e+06 disks"),
    ({"cell": {"height": 1e300}}, "cell.height = 1e+300 m spans more than 1e+06 disks"),
    ({"particles": {"count": 10 ** 9}}, "particles.count: Input should be less than"),
])
def test_absurd_recording_and_sizes_are_refused_naming_the_key(data, message):
    with pytest.raises(IntrudemError, match="^configuration: ") as err:
        config.from_dict(data)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_recording_interval_of_one_step_is_accepted():
    cfg = config.from_dict({"recording": {"interval": 1e-7, "frame_every": "time",
                                          "frame_interval": 1e-7}})
    assert cfg.recording.interval == cfg.time_step


def test_errors_of_the_contact_law_keep_the_source():
    """An IntrudemError raised inside validation (here by the contact law) still comes
    out as one line naming the file, as pydantic's own errors do."""
    with pytest.raises(IntrudemError, match="^my.toml: restitution 0.05 is below"):
        config.from_dict({"material": {"damping": "exact", "restitution": 0.05}}, "my.toml")


def test_config_does_not_import_the_scenarios():
    """Imports point one way: scenarios build on config, never the reverse."""
    import subprocess
    import sys

    code = ("import sys, intrudem.config; "
            "print(sorted(m for m in sys.modules if m.startswith('intrudem.scenarios')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stderr


@pytest.mark.parametrize("value, ok", [(1.5, True), (3, True), (0.0, False), (-1, False),
                                       (math.nan, False), (math.inf, False), (None, False),
                                       (True, False), ("1", False)])
def test_check_positive(value, ok):
    from intrudem.errors import check_positive, is_positive

    assert is_positive(value) is ok
    if ok:
        assert check_positive("cg: w", value, "m") == float(value)
    else:
        with pytest.raises(IntrudemError, match=r"^cg: w must be finite and > 0 m, got"):
            check_positive("cg: w", value, "m")


def test_contacts_with_an_unknown_wall_names_the_known_ones():
    import numpy as np

    from intrudem.engine.state import Contacts

    two = np.zeros((2, 2))
    c = Contacts(np.array([0, 1]), np.array([-1, -2]), two, two, *(np.zeros(2),) * 5,
                 wall_names=["left", "intruder"])
    assert c.with_wall("intruder").tolist() == [False, True]
    with pytest.raises(IntrudemError, match="no sphero-line called 'gate'; known: left, "
                                            "intruder"):
        c.with_wall("gate")


@pytest.mark.parametrize("capillary, key", [
    ({"surface_tension": -0.07}, "capillary.surface_tension"),
    ({"surface_tension": float("inf")}, "capillary.surface_tension"),
    ({"surface_tension": float("nan")}, "capillary.surface_tension"),
    ({"surface_tension": 0.07, "contact_angle": 90.0}, "capillary.contact_angle"),
    ({"surface_tension": 0.07, "contact_angle": -5.0}, "capillary.contact_angle"),
    ({"bond_number": 1.0, "volume": 0.0}, "capillary.volume"),
    ({"bond_number": 1.0, "volume": -1e-12}, "capillary.volume"),
    ({"bond_number": 1.0, "surface_tension": 0.07}, "bond_number or surface_tension"),
    ({"bond_number": -1.0}, "capillary.bond_number"),
    ({"law": "rabinovich", "bond_number": 1.0}, "capillary.law"),
])
def test_bad_capillary_keys_are_one_line_naming_the_key(capillary, key):
    with pytest.raises(IntrudemError) as err:
        config.from_dict({"capillary": capillary})
    message = str(err.value)
    assert key in message and "\n" not in message


def test_the_bond_number_sets_the_bridge_and_the_surface_tension_gives_it():
    """Bo = 1: two mean grains in contact attract with one mean grain's weight (1e-12);
    water on 3 mm glass beads (0.072 N/m, 20 deg) is Bo = 2 pi R gamma cos(theta) / d
    / (rho pi R^2 g) = gamma cos(theta) / (rho R^2 g) in the model (1e-12); no key and
    Bo = 0 are dry."""
    cfg = config.from_dict({"capillary": {"bond_number": 1.0}})
    r = cfg.particles.d_mean / 2
    weight = cfg.particles.density * math.pi * r ** 2 * 9.81
    assert cfg.bridge_law.force(0.0, r) == pytest.approx(weight, rel=1e-12)
    water = config.from_dict({"capillary": {"surface_tension": 0.072, "contact_angle": 20.0}})
    expected = 0.072 * math.cos(math.radians(20)) / (cfg.particles.density * r ** 2 * 9.81)
    assert water.bond_number == pytest.approx(expected, rel=1e-12)
    assert config.preset("fast").bridge_law is None
    assert config.from_dict({"capillary": {"bond_number": 0.0}}).bridge_law is None
    # a bed wetted as it lies is the dry bed: the bridges are no key of the bed
    assert config.preset("cohesive").bed_sections() == config.preset("fast").bed_sections()
    filled = config.from_dict({"capillary": {"bond_number": 1.0, "wetting": "filling"}})
    assert "capillary" in filled.bed_sections()
    assert filled.is_bed_key("capillary.bond_number")
    assert not cfg.is_bed_key("capillary.bond_number")


def test_a_key_left_unset_reads_as_the_number_it_stands_for():
    """Config.value: a key as set, or the number the model derives for it (k_n = E
    d_mean for `paper`; a dry bed's Bond number 0, as the Bond-number sweep sets it)."""
    paper, fast = config.preset("paper"), config.preset("fast")
    assert "contact.kn" not in paper.flat()
    assert paper.value("contact.kn") == paper.material.young * paper.particles.d_mean
    assert fast.value("contact.kn") == config.FAST_KN
    assert "capillary.bond_number" not in fast.flat()
    assert fast.value("capillary.bond_number") == 0.0
    assert config.preset("cohesive").value("capillary.bond_number") == 1.0
    with pytest.raises(IntrudemError, match="no key 'contact.knn'"):
        fast.value("contact.knn")
