"""The page of a report, one writer for every kind of run: summary.json and report.html
(templates/report.html.j2) side by side in the report's folder, each replaced whole."""
from __future__ import annotations

import json
from pathlib import Path

from ..io.files import replacing
from .html import UNIT_SHOWN
from .html import number as _g


def key_rows(summary: dict, group: str) -> list[tuple[str, str, str]]:
    """(key, value, unit) of a summary group, nested dicts flattened, long lists left
    out (they are in summary.json)."""
    units, rows = summary["units"], []

    def add(key, value, unit):
        if isinstance(value, list) and len(value) > 8:
            return
        if isinstance(value, list):
            value = ", ".join(_g(v, 4) for v in value)
        rows.append((key, _g(value, 4), UNIT_SHOWN.get(unit, unit)))

    for key, value in summary[group].items():
        if isinstance(value, dict):
            for sub, v in value.items():
                add(f"{key}.{sub}", v, units.get(f"{group}.{key}.{sub}", ""))
        else:
            add(key, value, units.get(f"{group}.{key}", ""))
    return rows


def write_page(out: Path, summary: dict, html: str) -> None:
    """Write summary.json and report.html into out (each replaced atomically: an old
    report stays whole until the new file is complete)."""
    with replacing(Path(out) / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1))
    with replacing(Path(out) / "report.html") as tmp:
        tmp.write_text(html)
