"""The sweep file: members of a product or a zip, seeds, which members share a bed, the
members' full configurations."""
import pytest
import tomli_w

from intrudem.config import schema as config
from intrudem.errors import IntrudemError
from intrudem.sweep import load_sweep
from intrudem.config.sweep import same_config

from support import SMALL


def sweep_file(tmp_path, text):
    (tmp_path / "small.toml").write_text(tomli_w.dumps(SMALL))
    path = tmp_path / "sweep.toml"
    path.write_text('base = "small.toml"\n' + text)
    return path


def test_product_of_two_keys_and_seeds(tmp_path):
    s = load_sweep(sweep_file(tmp_path, '[sweep]\nseeds = 2\n"pulloff.velocity" = [0.01, '
                                        '0.02]\n"particles.count" = [50, 60]\n'))
    assert s.keys == ["pulloff.velocity", "particles.count"] and s.seeds == [3, 4]
    assert len(s.members) == 8
    m = s.members[0]
    assert m.name == "pulloff.velocity=0.01_particles.count=50_seed-3"
    assert m.config.pulloff.velocity == 0.01 and m.config.particles.count == 50
    assert m.config.seed == 3 and m.config.cell.width == SMALL["cell"]["width"]
    # the speed does not touch the bed, the particle count does: 2 counts x 2 seeds
    assert sorted(s.beds()) == ["particles.count=50_seed-3", "particles.count=50_seed-4",
                                "particles.count=60_seed-3", "particles.count=60_seed-4"]
    same = [u for u in s.members if u.bed == m.bed]
    assert [u.config.pulloff.velocity for u in same] == [0.01, 0.02]
    assert all(u.config.bed_sections() == m.config.bed_sections() for u in same)


def test_zip_nested_keys_overrides_and_a_list_of_seeds(tmp_path):
    s = load_sweep(sweep_file(tmp_path, '[pulloff]\nstop_height = 0.02\n[sweep]\n'
                                        'seeds = [7, 9]\nmode = "zip"\n'
                                        '[sweep.pulloff]\nvelocity = [0.01, 0.02]\n'
                                        '[sweep.material]\nmu = [0.3, 0.4]\n'))
    assert s.seeds == [7, 9] and len(s.members) == 4
    assert [(m.config.pulloff.velocity, m.config.material.mu) for m in s.members] == [
        (0.01, 0.3), (0.01, 0.3), (0.02, 0.4), (0.02, 0.4)]
    assert all(m.config.pulloff.stop_height == 0.02 for m in s.members)
    # friction enters the filling: each value has its own beds
    assert len(s.beds()) == 4


def test_seeds_alone_and_a_preset_base(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('base = "quick"\nseed = 1\n[sweep]\nseeds = 3\n')
    s = load_sweep(path)
    assert [m.name for m in s.members] == ["seed-1", "seed-2", "seed-3"]
    expected = config.load("quick").model_dump()
    expected["seed"] = 2
    assert s.members[1].config == config.from_dict(expected)


def test_thread_count_does_not_make_another_configuration():
    a = config.load("quick")
    b = a.model_copy(update={"time": a.time.model_copy(update={"threads": 2})})
    c = a.model_copy(update={"seed": 5})
    assert same_config(a, b) and not same_config(a, c)


def test_values_that_print_alike_are_refused(tmp_path):
    with pytest.raises(IntrudemError, match="same name"):
        load_sweep(sweep_file(tmp_path, '[sweep]\n"pulloff.velocity" = [0.0100000001, '
                                        '0.0100000002]\n'))


def test_a_key_whose_base_value_is_a_default_still_makes_its_own_beds(tmp_path):
    """contact.kn is None in `stiff` (k_n = E d_mean by default): still a bed key."""
    path = tmp_path / "s.toml"
    path.write_text('base = "stiff"\n[sweep]\n"contact.kn" = [3e6, 1.2e7]\n'
                    '"pulloff.velocity" = [1e-3, 2e-3]\n')
    s = load_sweep(path)
    assert sorted(s.beds()) == ["contact.kn=1.2e+07_seed-0", "contact.kn=3e+06_seed-0"]
    base = config.Config()
    assert base.is_bed_key("contact.kn") and base.is_bed_key("seed")
    assert not base.is_bed_key("time.threads")
    assert not base.is_bed_key("pulloff.velocity")



@pytest.mark.parametrize("wetting, beds", [
    ("settled", ["seed-1", "seed-2"]),
    ("filling", [f"capillary.bond_number={b}_seed-{s}" for b in (0.5, 2) for s in (1, 2)]),
])
def test_a_bond_number_sweep_shares_the_dry_beds_unless_filled_wet(tmp_path, wetting,
                                                                   beds):
    """Wetted as it lies, every Bond number starts from its seed's dry bed; filled wet,
    each Bond number needs a bed of its own."""
    path = tmp_path / "s.toml"
    path.write_text(f'base = "cohesive"\nseed = 1\n[capillary]\nwetting = "{wetting}"\n'
                    '[sweep]\nseeds = 2\n"capillary.bond_number" = [0.5, 2.0]\n')
    assert sorted(load_sweep(path).beds()) == sorted(beds)

class RecordingClient:
    """Stands in for a Dask client: records each submitted task's key and priority."""

    def __init__(self):
        self.calls = []

    def submit(self, fn, *args, pure, key, priority):
        self.calls.append((key[0], key[1], priority))
        return key


def test_longest_first_orders_members_by_their_cost(tmp_path):
    """A member's cost is disks x steps per metre: at 16 times the stiffness the time
    step is 4 times shorter. --longest-first submits the stiff members first, at the
    top priorities; a member not yet complete has no report task (its pull-off's task
    writes the report)."""
    from intrudem.sweep.cluster import submit

    s = load_sweep(sweep_file(tmp_path, '[sweep]\nseeds = 2\n"contact.kn" = [1e6, 1.6e7]\n'))
    soft, stiff = s.members[0], s.members[2]
    assert stiff.config.contact.kn == 1.6e7
    assert stiff.cost / soft.cost == pytest.approx(4.0, rel=1e-12)
    for longest_first, first in ((False, soft), (True, stiff)):
        client = RecordingClient()
        submit(client, s, tmp_path / "out", longest_first=longest_first)
        pulls = [(name, p) for stage, name, p in client.calls if stage == "pulloff"]
        assert pulls[0][0] == first.name
        assert [p for _, p in pulls] == sorted((p for _, p in pulls), reverse=True)
        assert not [c for c in client.calls if c[0] == "report"]
    # in cost order, members of equal cost keep theirs (the seeds)
    assert [n for n, _ in pulls] == [m.name for m in (s.members[2], s.members[3],
                                                       s.members[0], s.members[1])]


def test_finished_members_reports_and_shared_beds_come_first(tmp_path, monkeypatch):
    """A member already complete but without its report: its report is the first task,
    above every pull-off. A bed two members share: one task, submitted just before the
    first pull-off that needs it, at that member's priority."""
    from intrudem.sweep import cluster

    s = load_sweep(sweep_file(tmp_path, '[sweep]\nseeds = 2\n"pulloff.velocity" = [0.01, '
                                        '0.02]\n'))
    done = s.members[3]
    monkeypatch.setattr(cluster, "run_is_complete", lambda f: f.name == done.name)
    monkeypatch.setattr(cluster, "report_is_current", lambda f: False)
    client = RecordingClient()
    futures = cluster.submit(client, s, tmp_path / "out")
    assert client.calls[0][:2] == ("report", done.name)
    assert futures[done.name]["pulloff"] is None
    assert [stage for stage, _, _ in client.calls].count("report") == 1
    stages = [(stage, name) for stage, name, _ in client.calls]
    beds = [name for stage, name in stages if stage == "bed"]
    assert len(beds) == len(set(beds)) == 2  # one bed per seed, shared by two speeds
    for bed in beds:
        first = next(k for k, m in enumerate(s.members) if m.bed == bed)
        k = stages.index(("bed", bed))
        assert stages[k + 1] == ("pulloff", s.members[first].name)
        assert client.calls[k][2] == client.calls[k + 1][2]
    pulls = [p for stage, _, p in client.calls if stage == "pulloff"]
    assert client.calls[0][2] > max(pulls)
