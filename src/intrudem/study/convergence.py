"""The stiffness study (docs/validation.md): every number of the report, over beds, at
several contact stiffnesses k_n, against the stiffest level, and the verdicts that the
package ships (data/convergence.json) so that every report and ensemble flags the
numbers whose convergence the study did not show at the run's k_n and dt.

    result = Convergence().compute(["runs/convergence", "runs/ensemble-fast"])
    result.markdown()                    # the table of docs/validation.md
    result.write("docs/convergence")     # ensemble files, figures, convergence.json
    convergence_flags(config)            # one run's k_n and dt: {"numbers": {quantity:
                                         # status}, "level [N/m]", "note", ...}

A level is the members' k_n; members of several folders (sweeps, or folders of run
folders) are pooled when their configurations agree apart from the seed, the threads
and k_n, and a seed that two folders both ran at one level counts once (the runs are
bit-identical).

At each level: the mean over beds and its Student t interval (`confidence`, 95 %; the
bootstrap undercovers on three beds). Against the reference (the stiffest level), the
difference d and its half-width h_d:
- paired, where the level shares at least 2 seeds with the reference: the study stiffens
  one bed per seed to every level, so a seed's numbers at two levels differ by the
  stiffness alone and the bed-to-bed spread cancels. d and h_d come from the additive
  model value = bed + level + noise fitted to all paired levels at once (a randomised
  block design): d is the level's coefficient against the reference's, h_d its Student
  t half-width with the residual degrees of freedom of every level's pairs;
- otherwise unpaired: d = m - m_ref, h_d = sqrt(h^2 + h_ref^2), h the levels' half-widths.
z = d / h_d. Verdict: "converged" when the difference and its interval lie within
`tolerance` (10 %) of the reference, |d| + h_d <= tol |m_ref|; "not converged" when
|z| > 1; "not shown" otherwise (too few beds, or intervals too wide to tell).
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.result import clean
from ..analysis.zones import zone_labels
from ..errors import IntrudemError, is_positive
from ..plots.ensemble import paired_differences
from ..report.verdicts import (CONVERGED, NO_DIFFERENCE, convergence_flags, shipped,
                               status_of, study_system)
from ..io.files import replacing
from ..report.html import UNIT_SHOWN, number
from .ensemble import Ensemble
from .members import pool, signature as flat_signature

KEY = "contact.kn"  # the study's level
# the numbers by what users need them for: the table of docs/validation.md gives the
# cheapest converged level of each group
GROUPS = {
    "drag force": ("mean drag force <F>", "initial peak force"),
    "cone": ("cone opening angle beta", "cone truncated by the walls above H_beta"),
    "zones": tuple(f"{label} zone" for label in zone_labels().values()),
    "friction mobilisation": ("mean |mu*| in the bulk", "mean |mu*| at the walls"),
    "sliding contacts": ("sliding contacts",),
    "events": ("loading/rupture events", "event spacing", "event drop",
               "change of the drop with H", "top layer without events"),
    "contact network": ("coordination number Z", "strong contacts", "percolation height",
                        "frames with a strong chain from the intruder to a wall"),
    # without a threshold: the spectrum, autocorrelation and amplitude of the drag force
    "fluctuations": ("fluctuation wavelength", "fluctuation frequency",
                     "force autocorrelation length", "relative force fluctuation",
                     "change of the fluctuation amplitude with H"),
    "top layer": ("top layer: fluctuations vanish", "top layer without events",
                  "top layer: no strong chain to a wall"),
}
# the numbers users most need (drag force, zones, cone, friction mobilisation): `fast` is
# the cheapest level at which all of them are converged (docs/validation.md). The share
# of sliding contacts is a threshold count (|mu*| = 1 is reached after a tangential
# displacement mu f_n / k_t that shrinks with k_t = k_n / 2), so it is judged, like the
# events, on its own
KEY_NUMBERS = tuple(q for g in ("drag force", "cone", "zones", "friction mobilisation")
                    for q in GROUPS[g])


class Convergence:
    """The study over levels of k_n. confidence: of the intervals; tolerance: the
    relative difference from the reference accepted as converged; drag_bin, height_bin
    [m]: the H bins of the curves (as in `Ensemble`)."""

    def __init__(self, confidence: float = 0.95, tolerance: float = 0.1,
                 drag_bin: float = 1e-3, height_bin: float = 1e-2):
        if not is_positive(tolerance):
            raise IntrudemError(f"tolerance must be > 0, got {tolerance!r}")
        self.tolerance = float(tolerance)
        self.ensemble = Ensemble(confidence=confidence, drag_bin=drag_bin,
                                 height_bin=height_bin, interval="t")

    def compute(self, folders: list[Path]) -> "ConvergenceResult":
        members, waiting, pooled, planned = gather(folders)
        if not members:
            raise IntrudemError(f"{', '.join(map(str, folders))}: no finished member yet "
                                f"({len(waiting)} waiting)")
        ens = self.ensemble.compute_members(members, waiting, [KEY],
                                            ", ".join(map(str, folders)))
        result = ConvergenceResult(ens, self.tolerance, pooled, members[0].config, planned)
        result.flag_levels(members)
        return result


def gather(folders: list[Path]):
    """(members sorted by k_n and seed, with values {KEY: k_n}; names waiting (a member
    unfinished in one folder but finished in another is not); names left out as
    duplicates of a seed already counted at their level; the levels planned, finished or
    not)."""
    members, waiting, pooled, points = pool(
        folders, lambda cfg, values: {KEY: cfg.law.kn}, signature,
        "seed, threads and contact.kn")
    members.sort(key=lambda m: (m.values[KEY], m.seed))
    return members, waiting, pooled, sorted(p[KEY] for p in points)


def _half(level: dict) -> float | None:
    """Half the width of a level's interval (None where it has none)."""
    lo, hi = level["ci_low"], level["ci_high"]
    return None if lo is None or hi is None else 0.5 * (hi - lo)


def signature(cfg) -> dict[str, Any]:
    """The configuration as flat keys, without what the study varies or ignores: seed,
    time.threads, contact.kn; the filling's k_n as the one used (a plain filling at
    3e6 N/m and a soft one at 3e6 N/m are the same bed)."""
    flat = flat_signature(cfg, (KEY,))
    flat["preparation.fill_kn"] = cfg.fill_law.kn
    return flat


@dataclasses.dataclass
class ConvergenceResult:
    """The ensemble over levels (points: k_n ascending, t intervals) and the comparison
    with the stiffest level: diff, z, pairs (seeds paired, 0 unpaired), verdict (point,
    quantity). Until the stiffest
    planned level has a finished bed there is no reference: every verdict is "not
    shown"."""
    ensemble: Any
    tolerance: float
    pooled: list[str]
    config: Any  # the first member's: the study's system and time-step rule
    planned: list[float] = dataclasses.field(default_factory=list)

    def __post_init__(self):
        ds = self.ensemble.dataset
        mean, lo, hi = (ds[s].values for s in ("mean", "ci_low", "ci_high"))
        half = 0.5 * (hi - lo)
        ref = self.reference
        self.diff = mean - mean[ref]
        combined = np.hypot(half, half[ref])
        self.pairs = np.zeros(mean.shape, dtype=int)  # 0: unpaired comparison
        self._pair(ref, combined)
        self.half = combined  # h_d: the half-width of each difference (paired or not)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.z = self.diff / combined
        verdict = np.full(mean.shape, "not shown", dtype=object)
        verdict[np.abs(self.z) > 1] = "not converged"
        verdict[np.abs(self.diff) + combined <= self.tolerance * np.abs(mean[ref])] = \
            "converged"
        verdict[ref] = "reference"
        if not self.has_reference:  # no reference: no difference to show either
            verdict[:] = "not shown"
            self.diff[:] = self.z[:] = np.nan
            self.pairs[:] = 0
        self.verdict = verdict

    def _pair(self, ref: int, combined: np.ndarray) -> None:
        """The levels that share at least 2 seeds with the reference, against it seed by
        seed: per quantity, the two-way additive model value = bed + level + noise (a
        randomised block design, a bed stiffened to every level being a block) fitted by
        least squares to the members of those levels whose seed is at 2 of them or more.
        The level's coefficient is the difference d from the reference; its half-width
        is t(dof) sqrt(s^2 [(X'X)^-1]_pp), s^2 the residual variance on dof = members -
        parameters. Every level's pairs estimate the noise: two reference beds alone
        would leave each level one degree of freedom (t = 12.7). self.diff, `combined`
        (the half-width) and self.pairs (the shared seeds) at [level, quantity] in place;
        a level with fewer than 2 shared finite pairs stays unpaired."""
        from scipy.stats import t

        ds = self.ensemble.dataset
        seed, point, value = ds.seed.values, ds.member_point.values, ds.value.values
        confidence = ds.attrs["confidence"]
        for j in range(value.shape[1]):
            ok = np.isfinite(value[:, j])
            at_ref = set(seed[ok & (point == ref)])
            shared = {p: at_ref & set(seed[ok & (point == p)])
                      for p in range(len(self.levels)) if p != ref}
            fitted = [p for p, s in shared.items() if len(s) >= 2]
            if not fitted:
                continue
            rows = ok & np.isin(point, fitted + [ref])
            blocks = [s for s in np.unique(seed[rows]) if np.sum(rows & (seed == s)) >= 2]
            rows &= np.isin(seed, blocks)
            x = np.column_stack([seed[rows] == s for s in blocks] +
                                [point[rows] == p for p in fitted]).astype(float)
            y = value[rows, j]
            coef, _, rank, _ = np.linalg.lstsq(x, y, rcond=None)
            dof = len(y) - rank
            if dof < 1:
                continue
            noise = float(np.sum((y - x @ coef) ** 2)) / dof  # s^2
            cov = noise * np.linalg.pinv(x.T @ x)
            tq = float(t.ppf(0.5 + confidence / 2, dof))
            for k, p in enumerate(fitted):
                i = len(blocks) + k
                self.diff[p, j] = coef[i]
                combined[p, j] = tq * math.sqrt(max(cov[i, i], 0.0))
                self.pairs[p, j] = len(shared[p])

    def flag_levels(self, members: list) -> None:
        """The study's own ensemble flags each level's numbers with this study's
        verdicts (Ensemble flags them with those shipped, which are the previous
        study's); `members`: the MemberData of the levels."""
        verdicts = self.verdicts()
        self.ensemble.convergence = [
            convergence_flags(next(m.config for m in members if m.values[KEY] == kn),
                              verdicts) for kn in self.levels]

    @property
    def has_reference(self) -> bool:
        """Whether the stiffest planned level has a finished bed."""
        return not self.planned or max(self.levels) >= max(self.planned)

    @property
    def levels(self) -> list[float]:
        return [float(v) for v in self.ensemble.dataset[KEY].values]

    @property
    def reference(self) -> int:
        return int(np.argmax(self.levels))

    def rows(self) -> list[dict]:
        """Per quantity: unit, and per level n, mean, ci_low, ci_high, diff (d, from the
        reference, paired or not), half_d (h_d, its 95 % half-width), z, pairs (the seeds
        the comparison with the reference pairs, 0 unpaired), verdict."""
        ds = self.ensemble.dataset
        out = []
        for j, q in enumerate(ds.quantity.values):
            out.append({"quantity": str(q), "unit": str(ds.unit.values[j]), "levels": [
                {KEY: kn, "n": int(ds["n"].values[p, j]),
                 **{s: clean(ds[s].values[p, j]) for s in ("mean", "ci_low", "ci_high")},
                 "diff": clean(self.diff[p, j]), "half_d": clean(self.half[p, j]),
                 "z": clean(self.z[p, j]),
                 "pairs": int(self.pairs[p, j]),
                 "verdict": str(self.verdict[p, j])}
                for p, kn in enumerate(self.levels)]})
        return out

    def cheapest(self, quantities=KEY_NUMBERS, accept=CONVERGED,
                 stiffer: bool = True) -> float | None:
        """The softest level [N/m] at which every one of `quantities` has a verdict in
        `accept` (and, with `stiffer`, at every stiffer level too), or None; a quantity
        the runs lack (zones of other thresholds) counts as not accepted."""
        have = list(self.ensemble.dataset.quantity.values)
        if any(x not in have for x in quantities) or not self.has_reference:
            return None
        q = [have.index(x) for x in quantities]
        ok = [all(v in accept for v in self.verdict[p, q]) for p in range(len(self.levels))]
        for p in range(len(ok)):
            if all(ok[p:]) if stiffer else ok[p]:
                return self.levels[p]
        return None

    def fast_level(self, quantities=KEY_NUMBERS) -> float | None:
        """The level [N/m] for the `fast` preset: the softest at which every key number
        (`quantities`) is converged, there and at every stiffer level; where none softer
        than the reference is, the softest at which none of them is shown to differ
        from the reference ("not converged"), as the flags of its reports then say."""
        level = self.cheapest(quantities)
        if level is not None and level < self.levels[self.reference]:
            return level
        return self.cheapest(quantities, accept=NO_DIFFERENCE, stiffer=False)

    def cheapest_by_group(self, groups=GROUPS, **kw) -> dict[str, float | None]:
        """{group: the cheapest level [N/m] at which all its numbers are converged}, or
        with `cheapest`'s `accept` and `stiffer` (`kw`) what those ask."""
        return {g: self.cheapest(q, **kw) for g, q in groups.items()}

    def beds(self) -> list[int]:
        """The number of finished beds at each level."""
        ds = self.ensemble.dataset
        return [int(np.sum(ds.member_point.values == p)) for p in range(len(self.levels))]

    def markdown(self) -> str:
        """The table: a row per number, a column per level with mean +- half-width of
        the interval, the difference from the reference d +- h_d (what the verdict
        judges) and the verdict; a level's heading says how many of its beds the
        comparison pairs with the reference's."""
        beds = self.beds()
        head = ["quantity", "unit"] + [
            f"k_n = {kn:.3g} N/m ({b} bed{'s' if b != 1 else ''}"
            f"{f', {self.pairs[p].max()} paired' if self.pairs[p].max() else ''})"
            f"{' reference' if p == self.reference and self.has_reference else ''}"
            for p, (kn, b) in enumerate(zip(self.levels, beds))]
        lines = [] if self.has_reference else [
            f"No reference yet: the stiffest planned level, {max(self.planned):.3g} N/m, "
            "has no finished bed; every verdict is \"not shown\".\n"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in self.rows():
            cells = [r["quantity"].replace("|", "\\|"), UNIT_SHOWN.get(r["unit"], r["unit"])]
            for lv in r["levels"]:
                if lv["mean"] is None:
                    cells.append("")
                    continue
                half = (None if lv["ci_low"] is None else
                        0.5 * (lv["ci_high"] - lv["ci_low"]))
                text = number(lv["mean"]) + ("" if half is None else f" ± {number(half, 2)}")
                if lv["verdict"] != "reference":
                    d = ("" if lv["diff"] is None or lv["half_d"] is None else
                         f"d = {'+' if lv['diff'] >= 0 else ''}{number(lv['diff'], 2)} ± "
                         f"{number(lv['half_d'], 2)}, ")
                    text += f"; {d}{lv['verdict']}"
                cells.append(text)
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def verdicts(self) -> dict:
        """The shipped table (data/convergence.json): the levels, the study's system and
        time-step rule, and per quantity at each level its verdict and the beds' mean,
        the half-width of its interval and the number of beds (the reports show them
        beside a run's own value)."""
        ds = self.ensemble.dataset
        first = ds.member.values[0]
        return {"format": 1, "source": ds.attrs["source"], "key": KEY,
                "levels [N/m]": self.levels, "planned [N/m]": self.planned,
                "reference [N/m]": (self.levels[self.reference] if self.has_reference
                                    else None),
                "beds": self.beds(), "members_waiting": len(self.ensemble.waiting),
                "confidence": ds.attrs["confidence"], "tolerance": self.tolerance,
                "dt_fraction": self.config.time_step / self.config.dt_critical,
                "system": study_system(self.config), "first_member": str(first),
                "numbers": {r["quantity"]: {
                    "unit": r["unit"], "verdicts": [lv["verdict"] for lv in r["levels"]],
                    "mean": [lv["mean"] for lv in r["levels"]],
                    "half": [_half(lv) for lv in r["levels"]],
                    "beds": [lv["n"] for lv in r["levels"]]} for r in self.rows()}}

    def figures(self, out: Path) -> list[Path]:
        """The study's own figure: the paired differences with their half-widths
        (differences.png; F(H) of the reference with each level's paired difference,
        drag_differences.png, is the ensemble's, taken from the reference). Returns the
        PNG paths."""
        ds = self.ensemble.dataset
        if not self.has_reference:
            return []
        return paired_differences(
            out / "differences", self.levels, [str(q) for q in ds.quantity.values],
            [str(u) for u in ds.unit.values], ds["mean"].values[self.reference],
            self.diff, self.half, self.verdict, self.tolerance)[:1]

    def to_dict(self) -> dict:
        return {**self.verdicts(), "rows": self.rows(), "pooled": self.pooled,
                "waiting": self.ensemble.waiting}

    def write(self, out: Path) -> list[Path]:
        """OUT/: the ensemble's files and figures (ensemble.nc, .json, .html, PNG) and
        convergence.json (the table and the verdicts) and convergence.md (the table)."""
        out = Path(out)
        paths = self.ensemble.write(out, self.reference if self.has_reference else None)
        paths += self.figures(out)
        with replacing(out / "convergence.json") as tmp:
            tmp.write_text(json.dumps(self.to_dict(), indent=1))
        with replacing(out / "convergence.md") as tmp:
            tmp.write_text(self.markdown())
        return paths + [out / "convergence.json", out / "convergence.md"]


__all__ = ["GROUPS", "KEY_NUMBERS", "Convergence", "ConvergenceResult", "convergence_flags",
           "gather", "shipped", "signature", "status_of"]
