"""The report's part for intruders beyond the paper's (docs/bodies.md): a turning
intruder's torque against its angle, a spring-driven one's stick-slip.

`IntruderAnalysis(...).compute(run)` gives the summary groups ("blade", "stick_slip"),
headline rows and series; `figures(result, run, out)` draws them. `intrudem report` adds
them to the pull-off's report, or, for an intruder turning in place (pulloff.motion =
'rotate', whose report has no pull-off analyses), writes them alone (`write_alone`).
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..analysis.intruders import SYMMETRY, StickSlip, TorqueCurve
from ..analysis.result import clean
from ..errors import IntrudemError
from .html import number as _g
from ..plots.common import save
from ..units import MM, MN_M
from ..fields.cg import CoarseGraining, default_domain, fields_from_run
from .html import UNIT_SHOWN, embed, render
from .page import key_rows, write_page
from .verdicts import FLAGGED

# the angle over which each shape repeats itself [deg] (a plate turned by half a turn
# is the same plate)
FIGURES = ("torque_angle.png", "torque_series.png", "body_flow.png", "stick_slip.png",
           "slip_sizes.png", "bodies.png")
CAPTION_TURN = ("A turning intruder: the disks' torque about its reference point against "
                "the angle (mean and one standard deviation over the turns) and against "
                "time, and the flow in its own frame (coarse-grained, mean over the "
                "frames).")
CAPTION = CAPTION_TURN + (" A spring-driven one: the spring force with the slips marked, "
                          "the intruder's and the spring's far end's heights, and the "
                          "distribution of slip sizes. Further bodies: the disks' force "
                          "on each and their torque about its reference point.")


def applies(cfg) -> bool:
    """Does the run have an intruder these analyses are for (turning or sprung)?"""
    p = cfg.pulloff
    return p.motion == "rotate" or p.turns or p.drive == "spring" or bool(cfg.bodies)


@dataclasses.dataclass
class IntruderResult:
    """groups: summary.json's groups {"blade": ..., "stick_slip": ...} (JSON-able);
    units: "group.key" -> unit; rows: headline rows (quantity, value, error, unit,
    note); torque: TorqueCurve or None; slips: StickSlip or None; series: the time
    series used (time [s], angle [rad], torque [N], spring force [N/m], heights [m])."""

    groups: dict
    units: dict
    rows: list
    torque: TorqueCurve | None
    slips: StickSlip | None
    series: dict
    flow: object = None
    body: object = None  # the intruder's Body, drawn in the flow figure
    bodies: dict = dataclasses.field(default_factory=dict)  # name -> {column: (K,)}


class IntruderAnalysis:
    """bins: of the torque curve over the shape's period (SYMMETRY, else 360 deg);
    min_drop: StickSlip's least slip, as a fraction of the mean spring force; dx [m]:
    the grid of the flow in a turning body's frame (default d_mean / 4)."""

    def __init__(self, bins: int = 36, min_drop: float = 0.05, dx: float | None = None):
        self.bins, self.min_drop, self.dx = int(bins), float(min_drop), dx
        StickSlip(min_drop=self.min_drop)  # a one-line error for a bad value now

    def compute(self, run) -> IntruderResult:
        cfg = run.config
        p = cfg.pulloff
        ts = run.timeseries
        if "intruder_angle" not in ts:
            raise IntrudemError(f"{run.path}: the run predates turning and spring-driven "
                                "intruders (no intruder_angle in its time series)")
        series = {k: np.asarray(ts[k].values, dtype=float) for k in (
            "time", "intruder_angle", "intruder_omega", "torque", "spring_force",
            "intruder_height", "intruder_velocity_y", "anchor_height", "drag_force")}
        groups, units, rows = {}, {}, []
        torque = slips = flow = None
        if p.motion == "rotate" or p.turns:
            period = SYMMETRY.get(cfg.intruder.shape, 360.0)
            torque = TorqueCurve(period=period, bins=self.bins).compute(
                series["intruder_angle"], series["torque"])
            # the work done against the disks per unit time, over the samples
            power = -float(np.nanmean(series["torque"] * series["intruder_omega"]))
            groups["blade"] = {**torque.to_dict(), "omega": p.omega, "power": power,
                               "torque_amplitude": float(np.nanmax(torque.torque)
                                                         - np.nanmin(torque.torque))}
            units.update({f"blade.{k}": u for k, u in TorqueCurve.UNITS.items()})
            units.update({"blade.omega": "rad/s", "blade.power": "W/m",
                          "blade.torque_amplitude": "N"})
            rows += [
                ("mean torque on the blade", torque.mean_torque * MN_M, None, "mN m/m",
                 f"over {int(torque.turns * 360 // period)} whole periods of "
                 f"{period:g} deg; negative: resists the turn"),
                ("torque swing over the angle", groups["blade"]["torque_amplitude"] * MN_M,
                 None, "mN m/m", "largest minus smallest bin mean"),
                ("power to turn the blade", power, None, "W/m",
                 "-<torque x omega> over the samples" + (
                     f", omega = {p.omega:g} rad/s" if p.omega else ", the angle program")),
                ("turns", torque.turns, None, "1", "")]
            flow = self._flow(run)
        if p.drive == "spring":
            slips = StickSlip(min_drop=self.min_drop).compute(
                series["time"], series["spring_force"], series["intruder_height"],
                stiffness=p.spring_stiffness, velocity=p.velocity,
                intruder_velocity=series["intruder_velocity_y"])
            groups["stick_slip"] = {k: v for k, v in slips.to_dict().items()
                                    if k != "events"}
            groups["stick_slip"]["events"] = {
                k: clean(v) for k, v in slips.events.items()}
            units.update({f"stick_slip.{k}": u for k, u in StickSlip.UNITS.items()})
            rows += [
                ("slips", slips.slips, None, "count",
                 f"drops of the spring force > {self.min_drop:g} of its mean; "
                 f"{slips.regime}"),
                ("time stuck", slips.stick_fraction, None, "1",
                 f"share of samples with the intruder slower than {slips.stuck:g} V"),
                ("stick-slip period", slips.period, None, "s", "mean time between slips"),
                ("slip size", slips.size_mean, None, "N/m",
                 f"mean force drop; coefficient of variation {_g(slips.size_cv)}"),
                ("mean spring force", slips.mean_force, None, "N/m",
                 f"K = {p.spring_stiffness:g} N/m^2, loading rate K V = "
                 f"{_g(slips.loading_rate)} N/m/s")]
        bodies = {name: {k: np.asarray(ds[k].values)
                         for k in ("time", "force_x", "force_y", "torque", "angle")}
                  for name, ds in run.bodies.items()}
        if bodies:
            groups["bodies"] = {name: {
                "mean_force_x": float(np.mean(b["force_x"])),
                "mean_force_y": float(np.mean(b["force_y"])),
                "mean_torque": float(np.mean(b["torque"])),
                "turns": float(np.ptp(b["angle"]) / (2 * np.pi))} for name, b in bodies.items()}
            for name in bodies:
                units.update({f"bodies.{name}.mean_force_x": "N/m",
                              f"bodies.{name}.mean_force_y": "N/m",
                              f"bodies.{name}.mean_torque": "N", f"bodies.{name}.turns": "1"})
        return IntruderResult(groups, units, rows, torque, slips, series, flow,
                              cfg.intruder_body(), bodies)

    def _flow(self, run):
        """The mean coarse-grained fields over the frames in the turning body's frame."""
        d = run.config.particles.d_mean
        cg = CoarseGraining(d, default_domain(run, "body"), dx=self.dx or d / 4,
                            frame="body")
        return fields_from_run(run, cg, stresses=False, average=True)

    def figures(self, result: IntruderResult, out) -> list[Path]:
        """The figures of FIGURES that apply, into out; their paths."""
        from matplotlib.figure import Figure

        out, paths, s = Path(out), [], result.series
        if result.torque is not None:
            fig = Figure(figsize=(6, 3.6), layout="constrained")
            result.torque.plot(fig.add_subplot())
            paths += save(fig, out / "torque_angle")
            fig = Figure(figsize=(7, 3.4), layout="constrained")
            ax = fig.add_subplot()
            ax.plot(s["time"], s["torque"] * MN_M, color="#1f4e79", lw=0.8)
            ax.set_xlabel("time [s]")
            ax.set_ylabel("torque of the disks [mN m/m]")
            ax.set_title(f"turning at {result.groups['blade']['omega']:g} rad/s",
                         fontsize=9)
            paths += save(fig, out / "torque_series")
            paths += save(_flow_figure(result), out / "body_flow")
        if result.slips is not None:
            fig = Figure(figsize=(7, 5.2), layout="constrained")
            a, b = fig.subplots(2, 1, sharex=True)
            result.slips.plot(s["time"], s["spring_force"], a)
            b.plot(s["time"], s["intruder_height"] * MM, color="#1f4e79", lw=0.9,
                   label="intruder H")
            b.plot(s["time"], s["anchor_height"] * MM, color="0.5", lw=0.8, ls="--",
                   label="spring's far end")
            b.set_xlabel("time [s]")
            b.set_ylabel("height [mm]")
            b.legend(frameon=False, fontsize=8)
            a.set_xlabel("")
            paths += save(fig, out / "stick_slip")
            fig = Figure(figsize=(4.5, 3.4), layout="constrained")
            result.slips.plot_sizes(fig.add_subplot())
            paths += save(fig, out / "slip_sizes")
        if result.bodies:
            fig = Figure(figsize=(7, 5.2), layout="constrained")
            a, b = fig.subplots(2, 1, sharex=True)
            for name, series in result.bodies.items():
                line, = a.plot(series["time"], series["force_y"], lw=0.8, label=name)
                a.plot(series["time"], series["force_x"], lw=0.6, ls="--",
                       color=line.get_color())
                b.plot(series["time"], series["torque"] * MN_M, lw=0.8, label=name)
            a.set_ylabel("force of the disks [N/m]\n(solid: y, dashed: x)")
            b.set_ylabel("torque [mN m/m]")
            b.set_xlabel("time [s]")
            a.legend(frameon=False, fontsize=8)
            paths += save(fig, out / "bodies")
        return paths

    def write_alone(self, run, out_dir) -> dict:
        """The report of an intruder turning in place: these analyses, figures,
        summary.json and report.html (the pull-off's analyses do not apply)."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result = self.compute(run)
        paths = self.figures(result, out)
        cfg = run.config
        summary = clean({
            "run": {"path": str(run.path), "status": run.status,
                    "particles": len(run.diameter), "shape": cfg.intruder.shape},
            "parameters": {"bins": self.bins, "min_drop": self.min_drop},
            "headline": [dict(zip(("quantity", "value", "error", "unit", "note"), r))
                         for r in result.rows],
            **result.groups, "units": result.units,
            "figures": [p.name for p in paths],
            "notes": ["the intruder turns in place: the pull-off's analyses (drag events, "
                      "network, zones, cone) are not made"]})
        tables = [(group, key_rows(summary, group)) for group in result.groups]
        html = render(
            "report.html.j2", path=str(run.path),
            sentences=[f"A {cfg.intruder.shape} turning in place at {cfg.pulloff.omega:g} "
                       f"rad/s for {_g(cfg.pulloff.duration)} s ({_g(result.torque.turns)} "
                       f"turns) in a bed of {len(run.diameter)} disks: the disks' mean "
                       f"torque on it is {_g(result.torque.mean_torque * MN_M)} mN m/m."],
            headline=[(q, _g(v), "", UNIT_SHOWN.get(u, u), note, "")
                      for q, v, _, u, note in result.rows],
            convergence={"note": "No stiffness study covers a turning intruder."}, study=[],
            flagged=FLAGGED,
            sections=[{"title": "Intruder: torque", "caption": CAPTION_TURN,
                       "figures": [e for e in (embed(p) for p in paths
                                               if p.suffix == ".png") if e]}],
            movie=None, tables=tables, parameters=json.dumps(summary["parameters"]))
        write_page(out, summary, html)
        return summary


def _flow_figure(result: IntruderResult):
    """v* (the speed over the body's farthest point's) and the streamlines in the
    turning body's frame, the body drawn at rest in it."""
    from matplotlib.figure import Figure

    ds = result.flow.isel(time=0)
    x, y = ds.x.values * MM, ds.y.values * MM
    fig = Figure(figsize=(5.2, 4.4), layout="constrained")
    ax = fig.add_subplot()
    im = ax.pcolormesh(x, y, ds.v_star.values, cmap="magma", shading="auto")
    fig.colorbar(im, ax=ax, label="v* in the body's frame")
    u, v = ds.velocity_x.values, ds.velocity_y.values
    ax.streamplot(x, y, np.nan_to_num(u), np.nan_to_num(v), color="w", linewidth=0.5,
                  density=1.2, arrowsize=0.6)
    body = result.body
    for (x0, y0), (x1, y1) in body.array * MM:
        ax.plot([x0, x1], [y0, y1], color="#4daf4a", lw=2 * body.radius * MM * 2.8,
                solid_capstyle="round")
    ax.set_aspect("equal")
    ax.set_xlabel("x in the body's frame [mm]")
    ax.set_ylabel("y in the body's frame [mm]")
    return fig
