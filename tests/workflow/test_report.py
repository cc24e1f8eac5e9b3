"""`intrudem report`: the results object rendered through the template (synthetic
results with known numbers), and the whole report of a small run end to end."""
import json
import math

import numpy as np
import tomli_w

from intrudem.analysis import (BedResult, ConeBins, DragEvents, ForceNetwork, Friction,
                               FrictionResult, MobilityZones, NetworkResult)
from intrudem.analysis.result import clean

from support import SMALL, contact_table, intrudem, saw_tooth, wedge


def synthetic_results():
    """A ReportResults from synthetic data (no run): a saw-tooth drag force, hand-made
    contacts, a v* field and a wedge-shaped cone."""
    from intrudem.report.pulloff import ReportMaps, ReportResults

    h = np.arange(0.0, 0.08, 1.2e-5)
    drag = DragEvents().compute(h, saw_tooth(np.arange(0.01, 0.07, 2.5e-3), h),
                                d_mean=3e-3, velocity=1.2e-3, surface=0.08)
    walls = ["left", "right", "bottom", "intruder"]
    c = contact_table([(0, 1, 1, 0, 2.0, 1.0, 1.0), (1, 2, 0, 1, 1.0, 0.2, 0.4),
                       (0, -1, 1, 0, 1.0, 0.5, -1.0)])
    x, y = np.arange(21) * 1e-3, np.arange(6) * 1e-3
    v = np.broadcast_to(np.meshgrid(x, y)[0] / 0.01, (4, 6, 21))
    zones = MobilityZones().compute(v, np.full(v.shape, 0.8), 1e-3)
    vc, xc, yc = wedge(70.0)
    cone = ConeBins().compute([vc, vc], xc, yc, [0.02, 0.04], [2, 2], y_top=0.001,
                              length=0.01, cell=(-0.05, 0.05))
    heights = np.array([0.01, 0.02, 0.03, 0.04])
    phi = np.array([0.82, 0.81, 0.8, 0.79])
    series = {"frame_height": heights, "frame_time": heights / 1.2e-3,
              "free_surface": np.full(4, 0.08), "solid_fraction": phi}
    return ReportResults(
        run={"path": "synthetic", "status": "complete", "particles": 100, "frames": 4,
             "samples": len(h), "d_mean [m]": 3e-3, "velocity [m/s]": 1.2e-3,
             "intrudem_version": "test"},
        parameters={"drag": DragEvents().parameters()}, drag=drag,
        network=NetworkResult.mean([ForceNetwork().compute(c, 3)]),
        friction=FrictionResult.mean([Friction().compute(c, walls)]), zones=zones,
        cone=cone, bed=BedResult.from_frames(series["free_surface"], phi), series=series,
        maps=ReportMaps(x, y, 0.09, {}, [], 1, np.zeros((4, 6)), xc, yc, vc[None], ["b"],
                        None),
        contacts=True)


def test_report_template_renders_the_headline_first(tmp_path):
    from intrudem.report.pulloff import render_html

    results = synthetic_results()
    summary = json.loads(json.dumps(results.to_dict()))
    assert summary["drag"]["events"] == 24 and summary["cone"]["bins"] == 2
    for group in ("drag", "network", "friction", "zones", "cone", "bed"):
        for key in summary[group]:
            if not key.endswith("]") and not isinstance(summary[group][key], dict):
                assert f"{group}.{key}" in summary["units"] or key == "snapshot_height", key
    rows = {r["quantity"]: r for r in summary["headline"]}
    assert rows["loading/rupture events"]["value"] == 24
    assert math.isclose(rows["event spacing"]["value"], 2.5, rel_tol=0.02)  # mm
    assert rows["event spacing"]["unit"] == "mm"
    assert abs(rows["cone opening angle beta"]["value"] - 70.0) < 0.5
    page = render_html(results, tmp_path)  # no figure files: sections without images
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    headline = page.index('<table class="headline">')
    assert page.index("<h1>") < headline < page.index('id="tables"')
    table = page[headline:page.index("</table>", headline)]
    for text in ("mean drag force &lt;F&gt;", "N/m", "event spacing", "<td>mm</td>",
                 "cone opening angle beta", "<td>deg</td>", "&plusmn;"):
        assert text in table, text
    assert "24 loading/rupture events" in page  # the sentences
    assert "amplitude_fit.slope_error" in page[page.index('id="tables"'):]  # keys last
    assert "data:image/png" not in page
    # no stiffness study given: every number "not studied", and flagged
    assert {r["convergence"] for r in summary["headline"]} == {"not studied"}
    assert table.count('class="flagged"') == len(summary["headline"])


def test_report_flags_the_numbers_the_study_did_not_show(tmp_path):
    """With a verdict table: the rows whose convergence was not shown at the run's k_n
    are marked in summary.json and shaded in the page; converged rows are not."""
    from intrudem.config import schema as config
    from intrudem.study.convergence import convergence_flags
    from intrudem.report.pulloff import render_html

    fast = config.preset("fast")
    study = {"source": "test", "levels [N/m]": [3e6, 1.92e8], "dt_fraction": 0.1,
             "system": {}, "members_waiting": 0,
             "numbers": {"mean drag force <F>": {"verdicts": ["converged", "reference"]},
                         "loading/rupture events": {"verdicts": ["not converged",
                                                                 "reference"]}}}
    results = synthetic_results()
    results.convergence = convergence_flags(fast, study)
    summary = json.loads(json.dumps(results.to_dict()))
    rows = {r["quantity"]: r["convergence"] for r in summary["headline"]}
    assert rows["mean drag force <F>"] == "converged"
    assert rows["loading/rupture events"] == "not converged"
    assert rows["event spacing"] == "not studied"
    assert summary["convergence"]["level [N/m]"] == 3e6
    page = render_html(results, tmp_path)
    table = page[page.index('<table class="headline">'):]
    table = table[:table.index("</table>")]
    line = {q: next(t for t in table.split("<tr") if f"<td>{q}</td>" in t)
            for q in ("mean drag force &lt;F&gt;", "loading/rupture events")}
    assert 'class="flagged"' not in line["mean drag force &lt;F&gt;"]
    assert 'class="flagged"' in line["loading/rupture events"]
    assert "the verdicts are the study's at k_n = 3e+06 N/m" in page


# ------------------------------------------------------------------ the report
REPORT_RUN = {**SMALL, "particles": {"count": 150},
              "pulloff": {"velocity": 0.02, "stop_height": 0.02},
              # bursts every 4 mm: 0.01 s of frames every 0.002 s (5 frames each)
              "recording": {"interval": 0.002, "frame_interval": 0.002,
                            "burst_every": 0.004, "burst_duration": 0.01,
                            "burst_interval": 0.002},
              "checkpoint": {"interval": 120.0}}


def test_report_writes_every_file_and_key(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(tomli_w.dumps(REPORT_RUN))
    r = intrudem("run", cfg, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    r = intrudem("--svg", "report", tmp_path / "run", "--animation-frames", "5",
                 "--floor", "2")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run" / "report"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("drag.event_spacing", "drag.top_layer_depth", "drag.initial_peak_force",
                "drag.event_frequency", "cone.beta_deg", "cone.H_beta",
                "friction.sliding_fraction", "friction.mean_abs_mu_star_bulk",
                "friction.mean_abs_mu_star_walls", "network.coordination",
                "network.strong_fraction", "network.fabric_anisotropy",
                "zones.fast_fraction", "bed.solid_fraction", "bed.dilatancy"):
        group, name = key.split(".")
        assert name in summary[group], key
        assert key in summary["units"], key
    assert summary["parameters"]["drag"]["floor [N/m]"] == 2.0
    figures = ("setup", "drag_force", "force_network", "zones", "centre_line",
               "intruder_flow", "network_speed", "friction", "mu_star", "fn_distribution",
               "cone", "zone_areas", "solid_fraction", "network_stats", "percolation",
               "fabric", "vortices")
    # the strong network from the intruder to the walls, the regional fabric, the tip
    # vortices: fractions of frames in [0, 1], per-frame series as long as frames
    perc, vort = summary["percolation"], summary["vortices"]
    assert 0 <= perc["percolates"] <= 1 and summary["units"]["percolation.chain_length"] == "m"
    assert set(summary["fabric"]) == {"top", "left", "right"}
    assert summary["units"]["fabric.top.angle"] == "deg"
    assert vort["tips"] == ["left", "right"] and all(0 <= f <= 1 for f in vort["fraction"])
    assert len(summary["series"]["percolates"]) == summary["run"]["frames"]
    # every regular frame has its phase; the cone by phase also fits the bursts' frames
    assert len(summary["series"]["phase"]) == summary["run"]["frames"]
    assert set(summary["series"]["phase"]) <= {"loading", "rupture", "quiet"}
    cone = summary["cone_phase"]
    fitted = sum(cone[p]["frames"] for p in ("loading", "rupture", "quiet"))
    assert fitted > summary["run"]["frames"]  # 10 regular frames, 5 bursts of 5
    assert summary["units"]["cone_phase.loading.beta_deg"] == "deg"
    # the share of frames with a chain, and with a vortex at each tip, against H
    by_h = perc["by_height"]
    assert len(by_h["H [m]"]) == 5 and sum(by_h["frames"]) == summary["run"]["frames"]
    assert all(v is None or 0 <= v <= 1 for v in by_h["value"])
    assert set(vort["by_height"]) == {"left", "right"}
    for name in figures:
        for suffix in (".png", ".svg"):
            assert (out / f"{name}{suffix}").stat().st_size > 1000, name
    # a burst's frames coarse-grained as pairs (PIV's like for like): consecutive burst
    # frames only, stamped at their middle times
    from intrudem.io.netcdf import read_netcdf
    from intrudem.io.runfile import open_run

    r = intrudem("cg", tmp_path / "run", "--burst", "1", "--velocity", "pair",
                 "--frame", "intruder", "--out", tmp_path / "burst.nc")
    assert r.returncode == 0, r.stderr
    with open_run(tmp_path / "run") as run:
        t = run.frame_time[run.burst_frames(1)]
    np.testing.assert_allclose(read_netcdf(tmp_path / "burst.nc").time, 0.5 * (t[1:] + t[:-1]))
    movie = [p for p in out.iterdir() if p.stem == "pulloff"]
    assert movie and movie[0].suffix in (".gif", ".mp4")
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= len(figures)
    assert "src=\"drag_force.png\"" not in page  # self-contained
    # the headline table, with units, before the first figure; the key tables last
    headline = page.index('<table class="headline">')
    assert headline < page.index("data:image/png") < page.index('id="tables"')
    assert "<td>N/m</td>" in page[headline:page.index("</table>", headline)]
    assert summary["headline"][0]["unit"] == "N/m"
    # every number has the stiffness study's status at this run's k_n and dt
    from intrudem.config.schema import load
    from intrudem.study.convergence import convergence_flags, status_of

    flags = json.loads(json.dumps(clean(convergence_flags(load(cfg)))))
    assert summary["convergence"] == flags
    assert [r["convergence"] for r in summary["headline"]] == [
        status_of(flags, r["quantity"]) for r in summary["headline"]]
    assert any(r["quantity"] == "percolation height" for r in summary["headline"])
    n = summary["run"]["frames"]
    assert len(summary["series"]["coordination"]) == n
    r = intrudem("report", tmp_path / "nothing")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_the_threshold_free_measures_reach_the_summary_and_the_page(tmp_path):
    """A saw-tooth drag force with a tooth every 2.5 mm: the report's fluctuation
    wavelength is the tooth spacing (within 5 %: Welch's resolution with zero padding),
    its frequency V / 2.5 mm, and the rows, groups and units reach summary.json and the
    page; the spectrum's thousands of values stay out of the summary."""
    import dataclasses

    from intrudem.analysis import Fluctuations, TopLayers
    from intrudem.report.pulloff import render_html

    results = synthetic_results()
    h = np.arange(0.0, 0.08, 1.2e-5)
    f = saw_tooth(np.arange(0.01, 0.07, 2.5e-3), h)
    fl = Fluctuations(segment=10e-3, stop=5e-3)
    results = dataclasses.replace(
        results, fluctuations=fl.compute(h, f, surface=0.08, velocity=1.2e-3,
                                         start_height=0.0),
        top_layers=TopLayers(fluctuations=fl).compute(h, f, 0.08, d_mean=3e-3,
                                                      start_height=0.0),
        parameters={**results.parameters, "fluctuations": fl.parameters()})
    summary = json.loads(json.dumps(results.to_dict()))
    rows = {r["quantity"]: r for r in summary["headline"]}
    assert math.isclose(rows["fluctuation wavelength"]["value"], 2.5, rel_tol=0.05)  # mm
    # the method's lengths are the run's, not the defaults (segments of 20 mm)
    assert "Hann segments of 10 mm" in rows["fluctuation wavelength"]["note"]
    assert "windows of 3 mm" in rows["change of the fluctuation amplitude with H"]["note"]
    assert math.isclose(rows["fluctuation frequency"]["value"],
                        1.2e-3 / (rows["fluctuation wavelength"]["value"] * 1e-3),
                        rel_tol=1e-9)
    assert "psd" not in summary["fluctuations"] and "amplitude" in summary["fluctuations"]
    assert summary["units"]["fluctuations.peak_wavelength"] == "m"
    assert summary["units"]["top_layers.chains"] == "m"
    assert math.isnan(results.top_layers.chains)  # no frames' chains given
    page = render_html(results, tmp_path)
    assert "fluctuation wavelength" in page and "top layer: fluctuations vanish" in page


def test_the_study_beside_a_run_has_fast_and_the_papers_beds_at_every_k_n(tmp_path):
    """The table "Beside the study's beds" gives the study's beds at `fast`'s level and
    at the paper's for a run at either, the run's own level's beds where it is a third
    one, and the verdict at `fast`'s level beside a run that is not at it."""
    from intrudem.config import schema as config
    from intrudem.report.pulloff import render_html
    from intrudem.report.verdicts import convergence_flags

    entry = {"verdicts": ["not converged", "converged", "reference"],
             "mean": [60.0, 64.0, 64.8], "half": [0.5, 0.9, 1.4], "beds": [3, 10, 6]}
    study = {"source": "test", "levels [N/m]": [3e6, 1.2e7, 1.92e8], "dt_fraction": 0.1,
             "reference [N/m]": 1.92e8, "system": {}, "members_waiting": 0,
             "numbers": {"mean drag force <F>": entry}}

    def beside(cfg):
        results = synthetic_results()
        results.convergence = convergence_flags(cfg, study)
        page = render_html(results, tmp_path)
        table = page[page.index('<table class="headline study">'):]
        table = table[:table.index("</table>")]
        head = table[:table.index("</tr>")]
        row = next(t for t in table.split("<tr") if "<td>mean drag force &lt;F&gt;" in t)
        return head, row

    head, row = beside(config.preset("stiff"))  # the reference: fast's column and verdict
    assert "study, this k_n" not in head and "at <code>fast</code>" in head
    assert "64 &plusmn; 0.9 (10 beds)" in row and "64.8 &plusmn; 1.4 (6 beds)" in row
    assert row.count('class="flag"') == 2 and ">reference<" in row and ">converged<" in row
    head, row = beside(config.preset("fast"))  # at fast: no column twice
    assert "study, this k_n" not in head and "at <code>fast</code>" not in head
    assert row.count("64 &plusmn; 0.9 (10 beds)") == 1
    soft = config.preset("fast").replace({"contact.kn": 3e6})  # a third level
    head, row = beside(soft)
    assert "study, this k_n" in head and "60 &plusmn; 0.5 (3 beds)" in row
    assert ">not converged<" in row and ">converged<" in row
