"""The headline of a pull-off's report: the study's numbers as one table (quantity,
value, error, unit, note) and a few sentences, written from the results
(`ReportResults`), which hold numbers only."""
from __future__ import annotations

import math

from .html import number as _g
from .numbers import derived_rows
from ..units import MM


def cone_rows(r) -> list[tuple]:
    """The cone's rows of the headline table."""
    beta, err, h_beta, how = r.cone_angle()
    if not math.isfinite(beta):
        how = f"not measured: no cone could be fitted ({how})"
    return [("cone opening angle beta", beta, err, "deg", how),
            ("cone truncated by the walls above H_beta", h_beta * MM, None, "mm",
             "(Lc - L) tan(beta) / 2 above the top face" if math.isfinite(h_beta)
             else "not measured: no cone angle"),
            ("beta of the height bins' mean maps", r.cone.beta_deg,
             r.cone.beta_error_deg, "deg",
             f"{r.cone.bins} bins; averaging widens the mobilised region")]


def drag_rows(d: dict) -> list[tuple]:
    """The drag force's rows of the headline table, from a DragResult's summary `d`: a
    run's and an experiment's alike."""
    mm = MM
    fit = d.get("amplitude_fit") or {}
    top, top_note = top_layer(d)
    spacing_note = (f"{_g(d['event_spacing_d'])} d, {_g(d['event_frequency'])} Hz; error: "
                    "standard deviation" if d["events"] >= 2 else
                    f"not measured: {d['events']} event(s), a spacing needs two")
    return [
        ("mean drag force <F>", d["mean_force"], d.get("force_std"), "N/m",
         "error: standard deviation of F over the pull-off"),
        ("initial peak force", d["initial_peak_force"], None, "N/m",
         f"at H = {_g(d['initial_peak_height'] * mm)} mm"),
        ("loading/rupture events", d["events"], None, "count",
         f"drops > {_g(d['fraction'])} of the local mean and > {_g(d['floor'])} N/m"),
        ("event spacing", d["event_spacing"] * mm, d["event_spacing_std"] * mm, "mm",
         spacing_note),
        ("event drop", d["mean_drop"], d.get("drop_std"), "N/m",
         f"largest {_g(d['max_drop'])} N/m; error: standard deviation"),
        ("change of the drop with H", fit.get("slope", math.nan) / mm,
         fit.get("slope_error", math.nan) / mm, "N/m per mm", "error: fit"),
        ("top layer without events", top * mm, None, "mm", top_note)]


def top_layer(d: dict) -> tuple[float, str]:
    """The depth [m] of the top layer without events and its note: NaN, with the reason,
    where it has no meaning (no event, or the last one above the free surface)."""
    depth = d.get("top_layer_depth", math.nan)
    if depth is None or not math.isfinite(depth):
        return math.nan, "not measured: no event below the free surface"
    if depth < 0:
        return math.nan, (f"not measured: the last event lies {_g(-depth * MM)} mm above "
                          "the free surface")
    return depth, "depth below the free surface"


def headline_rows(r) -> list[tuple]:
    """The study's table of a ReportResults `r`: rows of (quantity, value, error, unit,
    note), lengths in mm; NaN where the run does not give the number (a turning or
    spring-driven intruder's rows at the end)."""
    d, f, n, z, b = (r.drag.summary, r.friction, r.network,
                     r.zones.to_dict(), r.bed)
    rows = [
        *drag_rows(d),
        *cone_rows(r),
        ("sliding contacts", f.sliding_fraction, None, "1",
         "|mu*| >= sliding, mean over frames"),
        ("mean |mu*| in the bulk", f.mean_abs_mu_star_bulk, None, "1",
         "disk-disk contacts"),
        ("mean |mu*| at the walls", f.mean_abs_mu_star_walls, None, "1",
         "side walls and bottom"),
        ("coordination number Z", n.coordination, None, "1", "mean over frames"),
        ("strong contacts", n.strong_fraction, None, "1",
         f"carrying {_g(n.strong_force_share)} of sum F_n"),
        *[(label + " zone", z[f"{zone}_fraction"], None, "1",
           "share of the bed's area, mean over frames")
          for zone, label in r.zones.labels().items()],
        ("solid fraction at the start", b.solid_fraction, None, "1",
         f"{_g(b.solid_fraction_end)} at the end"),
        ("dilatancy phi_start / phi_end - 1", b.dilatancy * 100, None, "%",
         f"largest {_g(b.max_dilatancy * 100)} %"),
    ]
    extra = r.extra_groups()
    if "percolation" in extra:
        p = extra["percolation"]
        rows.append(("frames with a strong chain from the intruder to a wall",
                     p["percolates"], None, "1",
                     f"shortest chain {_g(p['chain_contacts'])} contacts on average"))
    if "vortices" in extra:
        v = extra["vortices"]
        rows.append(("frames with a vortex at the left / right tip",
                     v["fraction"][0], None, "1",
                     f"right: {_g(v['fraction'][1])}; of {v['frames']} frames"))
    # the per-frame zone areas, as summary.json's series holds them
    series = {"frame_height [m]": r.series["frame_height"],
              **{f"zones_{k}": getattr(r.zones, k) for k in type(r.zones).UNITS}}
    rows += derived_rows({"drag": d, **extra, "series": series, "parameters": r.parameters},
                         r.zones.thresholds)
    if r.intruder is not None:
        rows += r.intruder.rows
    return rows


def headline_sentences(r) -> list[str]:
    """The study in a few sentences, from a ReportResults `r`."""
    d, f, z, b = r.drag.summary, r.friction, r.zones.to_dict(), r.bed
    run, mm = r.run, MM
    h = r.series["frame_height"]
    beta, beta_err, _, beta_how = r.cone_angle()
    text = [
        f"The intruder was pulled up from H = {_g(h[0] * mm)} to {_g(h[-1] * mm)} mm at "
        f"{_g(abs(run['velocity [m/s]']) * mm)} mm/s through {run['particles']} disks "
        f"(d = {_g(run['d_mean [m]'] * mm)} mm) whose free surface lay at "
        f"{_g(b.free_surface * mm)} mm.",
        f"The mean drag force is {_g(d['mean_force'])} N/m, after an initial peak of "
        f"{_g(d['initial_peak_force'])} N/m at H = {_g(d['initial_peak_height'] * mm)} "
        "mm.",
        events_sentence(d),
        (f"The mobilised cone opens at beta = {_g(beta)} +- {_g(beta_err)} deg from the "
         f"horizontal ({beta_how})." if math.isfinite(beta) else
         f"The mobilised cone could not be measured ({beta_how})."),
        (f"{_g(f.sliding_fraction * 100)} % of the contacts slide; the mean |mu*| is "
         f"{_g(f.mean_abs_mu_star_bulk)} in the bulk and {_g(f.mean_abs_mu_star_walls)} "
         "at the walls." if r.contacts else
         "The run has no contact tables: no force network and no friction analysis."),
        f"Of the bed's area, {_g(z['slow_fraction'])} is slow, "
        f"{_g(z['intermediate_fraction'])} intermediate and {_g(z['fast_fraction'])} "
        f"fast; the bed dilates by {_g(b.dilatancy * 100)} % (solid fraction "
        f"{_g(b.solid_fraction)} to {_g(b.solid_fraction_end)}).",
    ]
    return text


def events_sentence(d: dict) -> str:
    """The loading/rupture events in one sentence, saying what could not be measured."""
    mm, n = MM, d["events"]
    if n == 0:
        return "It shows no loading/rupture event."
    top, _ = top_layer(d)
    tail = (f"none in the top {_g(top * mm)} mm" if math.isfinite(top) else
            "no top layer without events could be measured")
    spacing = (f"{_g(d['event_spacing'] * mm)} +- {_g(d['event_spacing_std'] * mm)} mm "
               f"apart ({_g(d['event_spacing_d'])} d), " if n >= 2 else "")
    return (f"It shows {n} loading/rupture event{'s' if n > 1 else ''}, {spacing}"
            f"each dropping the force by {_g(d['mean_drop'])} N/m on average; {tail}.")
