"""The verdicts of the stiffness study that ship with the package (data/convergence.json,
written by `intrudem.study.convergence`), and what they say of one run: which of its
numbers the study showed converged at its k_n and dt. Reports and ensembles flag the
others; this module only reads."""
from __future__ import annotations

import json
from importlib import resources

FLAGGED = ("not converged", "not shown", "not studied")  # flagged in reports
CONVERGED = ("converged", "reference")
NO_DIFFERENCE = CONVERGED + ("not shown",)  # no difference from the reference shown
SHIPPED = "convergence.json"  # intrudem/data/: the verdicts of the study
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
    numbers = {}
    for q, entry in study["numbers"].items():
        if level is None:
            numbers[q] = "not shown"
        else:
            numbers[q] = entry["verdicts"][levels.index(level)]
    return {**out, "study": study["source"], "level [N/m]": level, "numbers": numbers,
            "note": "; ".join(notes)}


def status_of(flags: dict, quantity: str) -> str:
    """The status of one quantity ("not studied" when the study has no verdict)."""
    if not flags.get("study"):
        return "not studied"
    return flags["numbers"].get(quantity, "not studied")


def study_system(cfg) -> dict:
    """The study's system as flat keys: particles, cell, material, intruder, pull-off."""
    flat = cfg.flat()
    return {k: v for k, v in flat.items() if k.split(".")[0] in SYSTEM}


__all__ = ["CONVERGED", "FLAGGED", "NO_DIFFERENCE", "SHIPPED", "SYSTEM", "convergence_flags",
           "shipped", "status_of", "study_system"]
