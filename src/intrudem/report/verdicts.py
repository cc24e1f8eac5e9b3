"""The verdicts of the stiffness study that ship with the package (data/convergence.json,
written by `intrudem.study.convergence`), and what they say of one run: which of its
numbers the study showed converged at its k_n and dt. Reports and ensembles flag the
others; this module only reads."""
from __future__ import annotations

import json
from importlib import resources

from ..analysis.zones import zone_labels
from ..config import FAST_KN

FLAGGED = ("not converged", "not shown", "not studied")  # flagged in reports
CONVERGED = ("converged", "reference")
NO_DIFFERENCE = CONVERGED + ("not shown",)  # no difference from the reference shown
SHIPPED = "convergence.json"  # intrudem/data/: the verdicts of the study
_ZONES = tuple(zone_labels().values())
# the study's findings in the paper's order: the headline table of the study
# (docs/validation.md) and of every report, beside the study's beds
FINDINGS = (
    "solid fraction at the start", "initial peak force", "mean drag force <F>",
    "fluctuation wavelength", "fluctuation frequency", "relative force fluctuation",
    "change of the fluctuation amplitude with H", "top layer: fluctuations vanish",
    "top layer without events", "top layer: no strong chain to a wall",
    "cone opening angle beta", "cone truncated by the walls above H_beta",
    *(f"{z} zone" for z in _ZONES),
    *(f"growth of the {z} zone area with H" for z in _ZONES),
    "sliding contacts", "mean |mu*| in the bulk", "mean |mu*| at the walls",
    *(f"mean |mu*| {where}, intruder {side} than H_beta"
      for where in ("in the bulk", "at the walls") for side in ("deeper", "shallower")),
    "percolation height")
# the parts of a configuration that make the study's system (a run of another system
# gets the verdicts with a note)
SYSTEM = ("particles", "cell", "material", "intruder", "bodies", "pulloff")


def shipped() -> dict | None:
    """The verdicts shipped with the package (None before the study has any)."""
    path = resources.files("intrudem") / "data" / SHIPPED
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def convergence_flags(cfg, verdicts: dict | None = None) -> dict:
    """For a run of configuration `cfg`: {"study", "k_n [N/m]", "dt / dt_c", "level
    [N/m]", "note", "numbers": {quantity: status}} with status "converged", "reference"
    (at or above the study's stiffest level), "not converged", "not shown" (the study
    has no verdict at a level at or below this k_n with this dt) or "not studied".
    verdicts: the study's table (default the shipped one)."""
    study = verdicts if verdicts is not None else shipped()
    kn, dt_frac = cfg.law.kn, cfg.time_step / cfg.dt_critical
    out = {"k_n [N/m]": kn, "dt / dt_c": dt_frac}
    if not study:
        return {**out, "study": None, "level [N/m]": None, "numbers": {},
                "note": "no stiffness study shipped with this intrudem"}
    levels = study["levels [N/m]"]
    notes = []
    if dt_frac > study["dt_fraction"] * (1 + 1e-9):
        level, notes = None, [f"dt = {dt_frac:.3g} dt_c is coarser than the study's "
                              f"{study['dt_fraction']:g} dt_c"]
    elif kn < levels[0] * (1 - 1e-9):
        level, notes = None, [f"k_n = {kn:.3g} N/m is softer than the study's softest "
                              f"level, {levels[0]:.3g} N/m"]
    else:
        level = max(k for k in levels if k <= kn * (1 + 1e-9))
    differs = [k for k, v in study_system(cfg).items() if study["system"].get(k) != v]
    if differs:
        notes.append(f"the study's system differs in {', '.join(differs[:3])}"
                     + (" and more" if len(differs) > 3 else "")
                     + ": its verdicts are those of the paper's bed")
    if study.get("members_waiting"):
        n = study["members_waiting"]
        notes.append(f"the study is incomplete ({n} member{'s' if n != 1 else ''} "
                     "waiting): provisional verdicts")
    numbers, values = {}, {}
    ref = study.get("reference [N/m]")
    for q, entry in study["numbers"].items():
        if level is None:
            numbers[q] = "not shown"
        else:
            numbers[q] = entry["verdicts"][levels.index(level)]
        values[q] = {"level": _stats(entry, levels, level),
                     "fast": _stats(entry, levels, FAST_KN),
                     "reference": _stats(entry, levels, ref),
                     "fast verdict": (entry["verdicts"][levels.index(FAST_KN)]
                                      if FAST_KN in levels else None)}
    return {**out, "study": study["source"], "level [N/m]": level, "numbers": numbers,
            "reference [N/m]": ref, "confidence": study.get("confidence", 0.95),
            "fast [N/m]": FAST_KN if FAST_KN in levels else None,
            "values": values, "note": "; ".join(notes)}


def _stats(entry: dict, levels: list, level) -> dict | None:
    """The study's mean, interval half-width and beds of one quantity at `level` (None
    where the level is not the study's or the shipped table has no values)."""
    if level is None or level not in levels or "mean" not in entry:
        return None
    k = levels.index(level)
    return {"mean": entry["mean"][k], "half": entry["half"][k], "beds": entry["beds"][k]}


def status_of(flags: dict, quantity: str) -> str:
    """The status of one quantity ("not studied" when the study has no verdict)."""
    if not flags.get("study"):
        return "not studied"
    return flags["numbers"].get(quantity, "not studied")


def study_system(cfg) -> dict:
    """The study's system as flat keys: particles, cell, material, intruder, pull-off,
    and for a wet bed its Bond number (the study's beds are dry)."""
    flat = cfg.flat()
    out = {k: v for k, v in flat.items() if k.split(".")[0] in SYSTEM}
    if cfg.bridge_law is not None:
        out["capillary.bond_number"] = cfg.bond_number
    return out


def beside_study(rows: list[tuple], flags: dict, fmt) -> list[tuple]:
    """The study's findings among a run's headline rows (quantity, value, error, unit,
    note), each beside the study's beds: (quantity, the run's value, the study's mean
    +- half-width (beds) at the run's level (None where that is `fast`'s or the
    reference, which have columns of their own), at `fast`'s level and at the
    reference, unit, the verdict at the run's level, the verdict at `fast`'s). fmt: a
    number formatter. Empty without shipped values."""
    values = flags.get("values") or {}
    if not values:
        return []
    by_name = {r[0]: r for r in rows}

    def shown(stats):
        if not stats or stats["mean"] is None:
            return "-"
        half = "" if stats["half"] is None else f" &plusmn; {fmt(stats['half'], 2)}"
        return f"{fmt(stats['mean'])}{half} ({stats['beds']} beds)"

    own = flags.get("level [N/m]") not in (flags.get("fast [N/m]"),
                                           flags.get("reference [N/m]"))
    out = []
    for q in FINDINGS:
        if q in by_name and q in values:
            r, v = by_name[q], values[q]
            out.append((q, fmt(r[1]), shown(v["level"]) if own else None,
                        shown(v.get("fast")), shown(v["reference"]), r[3],
                        status_of(flags, q), v.get("fast verdict") or "-"))
    return out


__all__ = ["CONVERGED", "FINDINGS", "FLAGGED", "beside_study", "NO_DIFFERENCE", "SHIPPED", "SYSTEM", "convergence_flags",
           "shipped", "status_of", "study_system"]
