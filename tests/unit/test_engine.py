"""Sphero-line geometry, determinism, list rebuilds, time-step and blow-up checks, the
engine state as data."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from intrudem import (ConstantVelocity, ContactLaw, EngineState, IntrudemError, Particles,
                      Simulation, SimulationError, SpheroLine, cell_walls, intruder)
from intrudem.engine.state import STATE_ARRAYS
from intrudem.kernels.layout import C_PAIRS, C_REBUILD, C_REBUILDS
from intrudem.kernels.contact import spheroline_contact
from intrudem.scenarios.deposit import triangular_lattice


# ------------------------------------------------------------------ sphero-lines
def reference_distance(p, c1, c2):
    """Brute force: the nearest of 200001 points along the segment."""
    s = np.linspace(0.0, 1.0, 200001)[:, None]
    pts = np.asarray(c1) + s * (np.asarray(c2) - np.asarray(c1))
    return np.min(np.hypot(*(pts - np.asarray(p)).T))


def as_kernel(c1, c2):
    w = SpheroLine(c1, c2, 0.002).row()
    return w[0], w[1], w[2], w[3], w[4]


@pytest.mark.parametrize("p, case", [((-0.3, 0.2), "cap C1"), ((1.4, -0.5), "cap C2"),
                                     ((0.4, 0.3), "flat +v"), ((0.7, -0.2), "flat -v")])
def test_spheroline_cases(p, case):
    c1, c2 = (0.0, 0.0), (1.0, 0.0)
    dist, nx, ny = spheroline_contact(*p, *as_kernel(c1, c2))
    assert dist == pytest.approx(reference_distance(p, c1, c2), abs=1e-5)
    expected = {"cap C1": np.subtract(p, c1), "cap C2": np.subtract(p, c2),
                "flat +v": (0.0, 1.0), "flat -v": (0.0, -1.0)}[case]
    expected = np.asarray(expected) / np.hypot(*expected)
    np.testing.assert_allclose((nx, ny), expected, atol=1e-12)


def test_spheroline_oblique_random_points():
    rng = np.random.default_rng(0)
    c1, c2 = (0.1, -0.2), (0.6, 0.5)
    for p in rng.uniform(-1, 1, (20, 2)):
        dist, nx, ny = spheroline_contact(*p, *as_kernel(c1, c2))
        assert dist == pytest.approx(reference_distance(p, c1, c2), abs=1e-5)
        assert math.hypot(nx, ny) == pytest.approx(1.0, abs=1e-12)
        # the normal points from the nearest point of the segment to p
        foot = np.asarray(p) - dist * np.array([nx, ny])
        assert reference_distance(foot, c1, c2) < 1e-5


def test_spheroline_of_zero_length_is_a_disk():
    dist, nx, ny = spheroline_contact(0.3, 0.4, *as_kernel((0.0, 0.0), (0.0, 0.0)))
    assert dist == pytest.approx(0.5) and (nx, ny) == pytest.approx((0.6, 0.8))


def test_disk_on_intruder_cap_and_side_are_capsule_contacts():
    """The overlap with the intruder is |CO| - (d + D)/2 at the caps and side alike."""
    law = ContactLaw(kn=1e6, kt=5e5, restitution=0.9, mu=0.5, kr=0.0, mu_roll=0.0)
    plate = intruder(0.05, 0.01, length=0.010, thickness=0.002)
    # disk of radius 1.5 mm beyond the right cap (cap centre x = 0.054), 10 um overlap
    x = 0.054 + 0.001 + 0.0015 - 1e-5
    sim = Simulation(Particles([[x, 0.01]], [3e-3]), [plate], law, dt_fraction=0.05,
                     gravity=(0, 0))
    c = sim.contacts()
    assert len(c) == 1 and c.overlap[0] == pytest.approx(-1e-5, rel=1e-6)
    np.testing.assert_allclose(c.normal[0], (1.0, 0.0), atol=1e-12)
    assert c.normal_force[0] == pytest.approx(1e6 * 1e-5, rel=1e-6)


# ------------------------------------------------------------------ determinism
def bed(threads, skin=None, n=300):
    rng = np.random.default_rng(42)
    pos = triangular_lattice(n, 0.0, 0.04, 0.006, 4.1e-3)
    d = rng.uniform(2e-3, 4e-3, n)
    law = ContactLaw.from_material(young=1e6 / 3e-3, restitution=0.5)
    walls = cell_walls(0.04, 0.3) + [intruder(0.02, 0.002)]
    return Simulation(Particles(pos, d), walls, law, dt_fraction=0.1, threads=threads,
                      skin=skin, motions={"intruder": ConstantVelocity((0.02, 0.002),
                                                                       (0.0, 0.05))})


def state(sim, mean=True):
    """What must agree bit for bit: the disks, and the intruder's load at the last step
    and (mean) averaged over the last call (the drag force of a time series)."""
    out = (sim.position.copy(), sim.velocity.copy(), sim.spin.copy(),
           sim.wall_load("intruder"))
    return out + (sim.mean_wall_force("intruder"),) if mean else out


def test_bit_identical_for_one_and_two_threads():
    a, b = bed(1), bed(2)
    for sim in (a, b):
        sim.run(3000)
    assert a.state.counters[C_REBUILDS] > 5  # several rebuilds happened
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


def test_bit_identical_when_split_into_several_runs():
    a, b = bed(1), bed(1)
    a.run(2500)
    for n in (1, 499, 1000, 1000):  # splits off the motion-chunk boundaries
        b.run(n)
    for x, y in zip(state(a, mean=False), state(b, mean=False)):
        assert np.array_equal(x, y)


def test_state_round_trip_keeps_exact_damping():
    """A checkpoint of a law with exact restitution resumes with the same zeta (a lost
    flag would silently fall back to the nominal damping)."""
    law = ContactLaw(kn=1e6, kt=5e5, restitution=0.5, mu=0.5, kr=0.0, mu_roll=0.0,
                     exact_restitution=True)
    a = Simulation(Particles([[0.01, 0.01]], [3e-3]), cell_walls(0.04, 0.1), law,
                   dt_fraction=0.1)
    b = Simulation.from_state(a.snapshot())
    assert b.law == a.law and b.law.exact_restitution
    assert np.array_equal(a.work["cn_wall"], b.work["cn_wall"])


def test_histories_survive_rebuilds():
    """A tiny skin (a rebuild almost every step) and a wide one give the same trajectory bit
    for bit: histories are carried over and no contact is missed."""
    a, b = bed(1, skin=1e-6), bed(1, skin=1e-3)
    a.run(2000)
    b.run(2000)
    assert a.state.counters[C_REBUILDS] > 20 * b.state.counters[C_REBUILDS]
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("threads", [1, 2])
def test_list_overflow_mid_run_changes_nothing(threads):
    """Lists too small for the next rebuild: the kernel returns mid-step (the next drift
    already done), the engine regrows them and goes on; the trajectory is that of a run
    with room enough, bit for bit."""
    a, b = bed(1), bed(threads)
    a.run(1)
    b.run(1)
    npairs = int(b.state.counters[C_PAIRS])
    b.work.grow_pairs(b.state, npairs, keep=npairs)  # full: the next rebuild overflows
    b.state.counters[C_REBUILD] = 1  # rebuilt at once (it fits), as after any regrowth
    for sim in (a, b):
        sim.run(3000)
    assert b.state.pair_i.shape[0] > npairs  # it grew, at a rebuild after the first step
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


def test_memory_grows_linearly():
    def nbytes(n):  # the state, the derived arrays and the scratch
        sim = bed(1, n=n)
        arrays = [*vars(sim.state).values(), *sim.work.arrays.values(), sim.work.cross]
        return sum(v.nbytes for v in arrays if isinstance(v, np.ndarray))
    small, large = nbytes(200), nbytes(1600)
    assert large / small < 8 * 1.1


# ------------------------------------------------------------------ checks
def single(dt=None, dt_fraction=None, **kw):
    law = ContactLaw(kn=1e6, kt=5e5, restitution=0.9, mu=0.5, kr=0.0, mu_roll=0.0)
    return Simulation(Particles([[0.01, 0.01]], [3e-3]), cell_walls(0.02, 0.02), law,
                      dt=dt, dt_fraction=dt_fraction, **kw)


def test_time_step_above_limit_is_refused():
    dt_c = math.sqrt(2500 * math.pi * 9e-6 / 4 / 1e6)
    assert single(dt_fraction=0.1).dt == pytest.approx(0.1 * dt_c)
    assert single(dt=0.2 * dt_c).dt == pytest.approx(0.2 * dt_c)
    with pytest.raises(IntrudemError, match="dt_c") as err:
        single(dt=0.25 * dt_c)
    assert "\n" not in str(err.value)
    assert single(dt=0.25 * dt_c, force_dt=True).dt == pytest.approx(0.25 * dt_c)
    with pytest.raises(IntrudemError):
        single()  # neither dt nor dt_fraction


def test_excessive_overlap_stops_with_step_and_particle():
    law = ContactLaw(kn=1e3, kt=5e2, restitution=0.9, mu=0.5, kr=0.0, mu_roll=0.0)
    pos = [[0.01, 0.01], [0.0135, 0.01]]
    sim = Simulation(Particles(pos, [3e-3, 3e-3], velocity=[[1.0, 0], [-1.0, 0]]), [], law,
                     dt_fraction=0.05, gravity=(0, 0))
    with pytest.raises(SimulationError, match=r"step \d+ .*disks 0 and 1 overlap.*reduce dt"):
        sim.run(10000)


def test_non_finite_state_stops_naming_the_disk():
    sim = single(dt_fraction=0.1)
    sim.velocity[0, 1] = np.nan
    with pytest.raises(SimulationError, match="step 1 .*disk 0 has a non-finite"):
        sim.run(10)


@pytest.mark.parametrize("bad", [
    dict(position=[[0, 0]], diameter=[-1e-3]),
    dict(position=[[np.nan, 0]], diameter=[1e-3]),
    dict(position=[[0, 0, 0]], diameter=[1e-3]),
])
def test_bad_particles_are_refused(bad):
    with pytest.raises(IntrudemError):
        Particles(**bad)


def test_bad_contact_law_is_refused():
    with pytest.raises(IntrudemError, match="restitution"):
        ContactLaw(kn=1.0, kt=0.5, restitution=0.0, mu=0.5, kr=0, mu_roll=0)
    with pytest.raises(IntrudemError, match="kn"):
        ContactLaw(kn=-1.0, kt=0.5, restitution=0.5, mu=0.5, kr=0, mu_roll=0)


# ------------------------------------------------------------------ thread choice
class _TimedSim:
    """A stand-in for Simulation whose speed depends on the thread count."""

    def __init__(self, seconds_per_step):
        self.seconds_per_step, self.threads, self.calls = seconds_per_step, 0, []

    def _run(self, n, keep_mean=False):
        import time
        self.calls.append((self.threads, n))
        time.sleep(n * self.seconds_per_step[self.threads])
        return self


@pytest.mark.parametrize("two_faster", [True, False])
def test_thread_chooser_keeps_the_faster_count(two_faster):
    """With the other core busy a team of two can be slower than one thread: the chooser
    measures both (after an untimed first call each) and runs on the faster."""
    from intrudem.engine.simulation import ThreadChooser

    # ten times apart, and probes of 10 ms or more, so that a late wake-up on a busy
    # machine (a few ms) cannot turn the order
    speed = {1: 1e-2, 2: 1e-3} if two_faster else {1: 1e-3, 2: 1e-2}
    sim = _TimedSim(speed)
    chooser = ThreadChooser(sim, 2, every=3600.0, probe=0.1)
    for _ in range(8):
        chooser.run(100)
    expected = 2 if two_faster else 1
    assert chooser.current == expected
    assert [t for t, n in sim.calls[-3:]] == [expected] * 3
    assert {t for t, n in sim.calls} == {1, 2}  # both were tried
    # a probe is a few steps of a call, not a whole one: the rest runs on the current
    assert min(n for t, n in sim.calls) < 100 and sum(n for t, n in sim.calls) == 8 * 100
    assert ("slower" in chooser.note) == (not two_faster)


def test_thread_chooser_run_is_a_plain_run():
    """Probes split a call in two; the state and the mean forces over the call are those
    of one sim.run, bit for bit."""
    a, b = bed(1), bed(2)
    b.adapt_threads(every=0.0, probe=1e-3)  # a probe in every call
    chooser = b._chooser
    for _ in range(6):
        a.run(400)
        b.run(400)
        assert np.array_equal(a.mean_wall_force("intruder"), b.mean_wall_force("intruder"))
    assert 1 in chooser._seen and 2 in chooser._seen
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


def test_bit_identical_for_three_and_four_threads():
    """Middle domains both receive and send pairs across their bounds: with 3 and 4
    threads (more than the cores here, so in a subprocess with NUMBA_NUM_THREADS=4) the
    trajectory is still the one-thread one, bit for bit."""
    import os
    import subprocess
    import sys

    code = (
        "import sys, numpy as np; sys.path.insert(0, %r)\n"
        "from test_engine import bed, state\n"
        "ref = None\n"
        "for t in (1, 3, 4):\n"
        "    sim = bed(t); sim.run(1500)\n"
        "    s = state(sim)\n"
        "    if ref is None: ref = s\n"
        "    assert all(np.array_equal(x, y) for x, y in zip(ref, s)), t\n"
        "print('ok')\n" % os.path.dirname(__file__))
    env = os.environ | {"NUMBA_NUM_THREADS": "4"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]


def test_sort_spatially_keeps_every_contact_and_history():
    """Renumbering the disks by height moves each disk's data with it: the same contacts
    with the same forces and histories (F_t kept, M_r turned for swapped pairs), and the
    next steps follow the same physics (positions within 1e-9 of a diameter after 200
    steps: only the order of the sums changed)."""
    a, b = bed(1), bed(1)
    a.run(2500)
    b.run(2500)
    ca = a.contacts()
    order = b.sort_spatially()
    assert np.all(np.diff(b.position[:, 1]) >= 0)
    assert np.array_equal(b.position, a.position[order])
    cb = b.contacts()
    assert len(ca) == len(cb)
    for name in ("normal_force", "tangential_force", "overlap"):
        assert np.array_equal(np.sort(getattr(ca, name)), np.sort(getattr(cb, name))), name
    assert np.array_equal(np.sort(np.abs(ca.rolling_moment)),
                          np.sort(np.abs(cb.rolling_moment)))
    a.run(200)
    b.run(200)
    assert np.max(np.abs(b.position - a.position[order])) < 1e-9 * 3e-3


def test_team_after_a_state_with_grown_lists():
    """A state whose lists had grown beyond the first capacity (here: set by hand) runs
    on a team as on one thread: the team's scratch is sized to the state's lists."""
    a = bed(1)
    a.run(100)
    n = int(a.state.counters[C_PAIRS])
    a.work.grow_pairs(a.state, 3 * a.state.pair_i.shape[0], keep=n)
    a.state.counters[C_REBUILD] = 1
    st = a.snapshot()
    b, c = Simulation.from_state(st, threads=1), Simulation.from_state(st, threads=2)
    assert c.work.cross.shape[0] >= 2 * c.state.pair_i.shape[0] > 2 * 3 * n
    for sim in (b, c):
        sim.run(500)
    assert c.work.cross.shape[0] >= 2 * c.state.pair_i.shape[0]
    for x, y in zip(state(b), state(c)):
        assert np.array_equal(x, y)


# ---------------------------------------------------------------- the state as data
DATA = Path(__file__).parents[1] / "data"


def _legacy_system():
    """The system of tests/data/make_state_v1.py (run there with intrudem 0.1)."""
    spec = importlib.util.spec_from_file_location("make_state_v1", DATA / "make_state_v1.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.system()


def test_state_holds_no_scratch_and_round_trips_through_a_file(tmp_path):
    """The checkpoint is exactly the EngineState: its arrays, scalars, law and names
    (no scratch buffer), with a format version; read back it continues bit for bit."""
    import h5py

    from intrudem.io.files import read_state, write_state
    from intrudem.engine.state import STATE_ARRAYS, STATE_SCALARS, STATE_VERSION

    a = bed(1)
    a.run(700)
    with h5py.File(tmp_path / "s.h5", "w") as f:
        write_state(f.create_group("state"), a.state)
    with h5py.File(tmp_path / "s.h5", "r") as f:
        assert set(f["state"]) == {*STATE_ARRAYS, *STATE_SCALARS, "law", "wall_names",
                                   "format_version"}
        assert f["state"].attrs["state_version"] == STATE_VERSION
        assert f["state/position"].attrs["units"] == "m"
        st = read_state(f["state"])
    b = Simulation.from_state(st, motions=a.motions)
    for sim in (a, b):
        sim.run(900)
    for x, y in zip(state(a), state(b)):
        assert np.array_equal(x, y)


def test_unknown_or_foreign_state_is_a_one_line_error(tmp_path):
    import h5py

    from intrudem.io.files import read_state, write_state

    with h5py.File(tmp_path / "s.h5", "w") as f:
        g = f.create_group("state")
        write_state(g, bed(1).state)
        del g["format_version"]
        g["format_version"] = 99
        f.create_group("other").attrs["state_format"] = "something-else"
    with h5py.File(tmp_path / "s.h5", "r") as f:
        with pytest.raises(IntrudemError, match="engine state format 99"):
            read_state(f["state"])
        with pytest.raises(IntrudemError, match="not an intrudem engine state"):
            read_state(f["other"])
    arrays = bed(1).state.to_arrays()
    del arrays["pair_ft"]
    with pytest.raises(IntrudemError, match="'pair_ft' is missing"):
        EngineState.from_arrays(arrays)


def test_state_of_intrudem_0_1_continues_bit_for_bit():
    """tests/data/state_v1.npz: the attribute dump (format 1) that intrudem 0.1 wrote
    after 400 steps of a fixed system. Read as an EngineState it equals the state this
    engine reaches in the same 400 steps, and goes on identically."""
    legacy = EngineState.from_arrays(np.load(DATA / "state_v1.npz"))
    sim = _legacy_system()
    sim.run(400)
    for name in STATE_ARRAYS:
        assert np.array_equal(getattr(legacy, name), getattr(sim.state, name)), name
    assert (legacy.step, legacy.law, legacy.wall_names) == (sim.step, sim.law, sim.wall_names)
    old = Simulation.from_state(legacy, motions=sim.motions)
    for s in (sim, old):
        s.run(600)
    assert np.array_equal(old.position, sim.position)
    assert np.array_equal(old.mean_wall_force("intruder"), sim.mean_wall_force("intruder"))


def test_a_state_of_format_4_reads_as_a_dry_bed_and_continues_bit_for_bit():
    """A state written before the liquid bridges (format 4: no pair_wet, wall_wet, the
    11 parameter rows of a dry bed) is read with no bridges and goes on exactly as the
    state it came from."""
    from intrudem.kernels.layout import N_PARAMS, N_PARAMS_DRY

    sim = bed(1)
    sim.run(100)
    arrays = sim.state.to_arrays()
    assert not np.any(arrays["params"][N_PARAMS_DRY:])  # a dry bed's bridge rows are 0
    for name in ("pair_wet", "wall_wet"):
        del arrays[name]
    arrays["params"] = arrays["params"][:N_PARAMS_DRY]
    arrays["format_version"] = np.array(4)
    old = EngineState.from_arrays(arrays)
    assert old.params.shape == (N_PARAMS,) and not old.pair_wet.any()
    assert old.wall_wet.shape == sim.state.wall_ft.shape
    again = Simulation.from_state(old, motions=sim.motions)
    for s in (sim, again):
        s.run(300)
    assert np.array_equal(again.position, sim.position)
    assert np.array_equal(again.state.pair_ft, sim.state.pair_ft)


def test_the_state_units_name_every_column_of_the_kernel_layout():
    """kernels/layout.py names the columns the state's units list (one unit a column)."""
    from intrudem.kernels import layout

    for name, width in (("walls", layout.N_WALL), ("params", layout.N_PARAMS),
                        ("body", layout.N_BODY), ("wall_spin", 3)):
        assert len(STATE_ARRAYS[name].split(",")) == width, name
    sim = bed(1)
    assert sim.state.walls.shape[1] == layout.N_WALL
    assert sim.state.counters.shape == (layout.N_COUNTERS,)
    assert sim.work.status.shape == (layout.N_STATUS,)
    assert sim.wall_velocity("intruder") == pytest.approx((0.0, 0.05), abs=1e-12)


def test_particles_follow_the_state():
    a = bed(1)
    a.run(50)
    p = a.particles
    assert np.array_equal(p.position, a.position) and np.array_equal(p.velocity, a.velocity)
    a.velocity = 0.0  # a setter writes into the state's own array
    assert not np.any(a.state.velocity)


def test_a_deep_overlap_with_a_sphero_line_names_that_line():
    """A disk 40 % of its diameter into the fourth line of the cell: the error names
    that line (the kernel once overwrote the partner's index with its drift flag)."""
    from intrudem import ContactLaw, Particles, Simulation, SpheroLine, cell_walls
    from intrudem.errors import SimulationError

    shelf = SpheroLine((0.01, 0.02), (0.03, 0.02), 0.002, "shelf")
    law = ContactLaw(kn=1e5, kt=5e4, restitution=0.5, mu=0.5, kr=0.0, mu_roll=0.0)
    disk = Particles([[0.02, 0.02 + 0.001 + 0.001 - 0.0008]], [2e-3])
    with pytest.raises(SimulationError, match="sphero-line 'shelf'"):
        Simulation(disk, cell_walls(0.04, 0.1) + [shelf], law, dt_fraction=0.1)
