"""Analyses of intruders beyond the paper's (docs/bodies.md): a rotating blade's torque
against its angle, and the stick-slip of an intruder pulled through a spring (Albert et
al., PRL 1999, PRE 2001).

    curve = TorqueCurve(period=180.0, bins=36).compute(ts.intruder_angle, ts.torque)
    slips = StickSlip(min_drop=0.05).compute(ts.time, ts.spring_force, stiffness=K)
    slips.events["size"], slips.period, slips.plot()
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import IntrudemError, check_positive
from .result import Result
from ..units import MN_M

# the angle [deg] after which a shape looks the same: its torque curve's period
SYMMETRY = {"plate": 180.0, "cross": 90.0}


@dataclasses.dataclass
class TorqueCurve(Result):
    """The torque [N, N m per m of depth] of the disks on a turning body against its
    angle folded into [0, period): per bin, its centre angle_deg (B,) [deg], the mean
    torque (B,) [N], its standard deviation (B,) [N] and the samples (B,) [count]; the
    mean over whole turns and the number of turns."""

    period: float
    bins: int
    angle_deg: np.ndarray = None
    torque: np.ndarray = None
    torque_std: np.ndarray = None
    samples: np.ndarray = None
    mean_torque: float = math.nan
    turns: float = 0.0

    UNITS = {"period": "deg", "bins": "count", "angle_deg": "deg", "torque": "N",
             "torque_std": "N", "samples": "count", "mean_torque": "N", "turns": "1"}

    def __post_init__(self):
        if check_positive("TorqueCurve: period", self.period, "deg") > 360.0:
            raise IntrudemError(f"TorqueCurve: period must be <= 360 deg, got {self.period}")
        if int(self.bins) < 1:
            raise IntrudemError(f"TorqueCurve: bins must be >= 1, got {self.bins}")

    def compute(self, angle, torque) -> "TorqueCurve":
        """angle (T,) [rad] unwrapped, torque (T,) [N]: the curve. The mean torque is
        over the whole periods only (a part period would weigh its angles twice)."""
        a = np.degrees(np.asarray(angle, dtype=float))
        tq = np.asarray(torque, dtype=float)
        ok = np.isfinite(a) & np.isfinite(tq)
        a, tq = a[ok], tq[ok]
        span = float(np.ptp(a)) if len(a) else 0.0
        if span == 0.0:
            raise IntrudemError("TorqueCurve: the body did not turn (no angle range)")
        index = np.minimum((np.mod(a, self.period) / self.period * self.bins).astype(int),
                           self.bins - 1)
        count = np.bincount(index, minlength=self.bins)
        total = np.bincount(index, tq, minlength=self.bins)
        square = np.bincount(index, tq * tq, minlength=self.bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = total / count
            std = np.sqrt(np.maximum(square / count - mean * mean, 0.0))
        whole = int(span / self.period + 1e-3)  # the last sample may fall just short
        travelled = np.abs(a - a[0])
        inside = travelled <= whole * self.period
        mean_torque = float(tq[inside].mean()) if whole else math.nan
        return dataclasses.replace(
            self, angle_deg=(np.arange(self.bins) + 0.5) * self.period / self.bins,
            torque=mean, torque_std=std, samples=count, mean_torque=mean_torque,
            turns=span / 360.0)

    def plot(self, ax=None):
        """The mean torque [mN m/m] against the angle [deg], with a band of one standard
        deviation; returns the axes."""
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure(figsize=(6, 3.6), layout="constrained").add_subplot()
        x, y, s = self.angle_deg, self.torque * MN_M, self.torque_std * MN_M
        ax.fill_between(x, y - s, y + s, color="#9ecae1", alpha=0.6, lw=0, label="± 1 s.d.")
        ax.plot(x, y, "o-", color="#1f4e79", ms=3, label="mean over the turns")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlabel(f"angle modulo {self.period:g} deg")
        ax.set_ylabel("torque of the disks [mN m/m]")
        ax.set_xlim(0.0, self.period)
        ax.legend(frameon=False, fontsize=8)
        return ax


@dataclasses.dataclass
class StickSlip(Result):
    """Slip events of an intruder pulled through a spring: each a drop of the spring
    force from a local maximum (the end of a stick) to the next local minimum of at
    least `min_drop` times the mean spring force (scipy.signal.find_peaks' prominence).

    events: time [s] and force [N/m] at the start of each slip, its size (the force
    drop) [N/m], its duration [s] and the intruder's slip distance [m] (when heights are
    given); period [s]: the mean time between slip starts (NaN below two); size_mean,
    size_cv [1] (the coefficient of variation: small for periodic stick-slip);
    stick_fraction [1]: the share of samples at which the intruder moves slower than
    `stuck` times the far end's speed V (when its velocity is given); regime:
    'stick-slip' when it is stuck most of the time (stick_fraction > 1/2) and slips at
    least once (a soft spring in a shallow bed may throw it out at its first slip), else
    'steady sliding' (it moves on, the force fluctuating with the bed's own loading and
    ruptures); without velocities, three slips make it stick-slip.
    The spring stiffness K [N/m^2] and the loading rate K V [N/m/s] when given."""

    min_drop: float = 0.05
    stuck: float = 0.1
    events: dict = None
    slips: int = 0
    period: float = math.nan
    size_mean: float = math.nan
    size_cv: float = math.nan
    mean_force: float = math.nan
    stick_fraction: float = math.nan
    regime: str = ""
    stiffness: float = math.nan
    loading_rate: float = math.nan

    UNITS = {"min_drop": "1 (of the mean spring force)", "stuck": "1 (of V)",
             "stick_fraction": "1", "events": "s, N/m, N/m, s, m",
             "slips": "count", "period": "s", "size_mean": "N/m", "size_cv": "1",
             "mean_force": "N/m", "regime": "text", "stiffness": "N/m^2",
             "loading_rate": "N/m/s"}

    def __post_init__(self):
        check_positive("StickSlip: min_drop", self.min_drop, "1")
        check_positive("StickSlip: stuck", self.stuck, "1")

    def compute(self, time, force, height=None, stiffness: float | None = None,
                velocity: float | None = None, intruder_velocity=None) -> "StickSlip":
        """time (T,) [s], spring force (T,) [N/m], the intruder's height (T,) [m]
        optional; stiffness K [N/m^2] and the far end's velocity V [m/s] optional;
        intruder_velocity (T,) [m/s] along the pull, optional (with V: stick_fraction)."""
        from scipy.signal import find_peaks

        t = np.asarray(time, dtype=float)
        f = np.asarray(force, dtype=float)
        ok = np.isfinite(t) & np.isfinite(f)
        if ok.sum() < 3:
            raise IntrudemError("StickSlip: fewer than 3 spring-force samples (is the "
                                "intruder spring-driven?)")
        t, f = t[ok], f[ok]
        h = None if height is None else np.asarray(height, dtype=float)[ok]
        stick = math.nan
        if intruder_velocity is not None and velocity:
            v = np.asarray(intruder_velocity, dtype=float)[ok]
            stick = float(np.mean(np.abs(v) < self.stuck * abs(velocity)))
        mean = float(f.mean())
        drop = self.min_drop * abs(mean)
        peaks, _ = find_peaks(f, prominence=max(drop, 1e-300))
        starts, ends = [], []
        for k, p in enumerate(peaks):  # each slip ends at the lowest point before the next
            stop = peaks[k + 1] if k + 1 < len(peaks) else len(f)
            q = p + int(np.argmin(f[p:stop]))
            if f[p] - f[q] >= drop:
                starts.append(p)
                ends.append(q)
        starts, ends = np.array(starts, int), np.array(ends, int)
        size = f[starts] - f[ends]
        events = {"time": t[starts], "force": f[starts], "size": size,
                  "duration": t[ends] - t[starts],
                  "distance": (h[ends] - h[starts]) if h is not None
                  else np.full(len(starts), math.nan)}
        n = len(starts)
        period = float(np.diff(t[starts]).mean()) if n >= 2 else math.nan
        k = math.nan if stiffness is None else float(check_positive(
            "StickSlip: stiffness", stiffness, "N/m^2"))
        return dataclasses.replace(
            self, events=events, slips=n, period=period,
            size_mean=float(size.mean()) if n else math.nan,
            size_cv=float(size.std() / size.mean()) if n >= 2 else math.nan,
            mean_force=mean, stick_fraction=stick,
            regime=("stick-slip" if (stick > 0.5 and n >= 1) or (math.isnan(stick) and n >= 3)
                    else "steady sliding"),
            stiffness=k, loading_rate=k * velocity if velocity is not None else math.nan)

    def plot(self, time, force, ax=None):
        """The spring force [N/m] against time [s] with the slips marked; returns the
        axes."""
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure(figsize=(7, 3.4), layout="constrained").add_subplot()
        ax.plot(time, force, color="#1f4e79", lw=0.8, label="spring force")
        ev = self.events
        ax.plot(ev["time"], ev["force"], "v", color="#b03a2e", ms=5,
                label=f"{self.slips} slips")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("spring force [N/m]")
        ax.legend(frameon=False, fontsize=8)
        return ax

    def plot_sizes(self, ax=None):
        """The slip sizes' distribution: the fraction of slips larger than each size
        (a complementary cumulative distribution, log axes); returns the axes."""
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure(figsize=(4.5, 3.4), layout="constrained").add_subplot()
        size = np.sort(self.events["size"])[::-1]
        if len(size):
            ax.loglog(size, np.arange(1, len(size) + 1) / len(size), "o", color="#1f4e79",
                      ms=4)
        ax.set_xlabel("slip size: force drop [N/m]")
        ax.set_ylabel("fraction of slips larger")
        return ax
