"""Self-contained HTML pages from the package's jinja2 templates (templates/*.html.j2,
all extending page.html.j2): the run report and the ensemble page."""
from __future__ import annotations

import base64
import math
from pathlib import Path

import numpy as np

from ..version import __version__, git_commit

UNIT_SHOWN = {"1": "-"}  # how a unit reads in a page: a ratio has none
MIME = {".png": "image/png", ".gif": "image/gif", ".mp4": "video/mp4"}


def render(template: str, **values) -> str:
    """The template filled with `values` (a missing value is an error, not a blank);
    every page ends with the version and commit of the intrudem that wrote it."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("intrudem", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters["number"] = number
    return env.get_template(template).render(
        written_by=f"intrudem {__version__}, commit {git_commit()}", **values)


def embed(path: Path) -> dict | None:
    """A figure file as {'name', 'mime', 'data' (base64)} for an <img>, None when the
    file is missing (the page stays self-contained)."""
    path = Path(path)
    if not path.exists():
        return None
    return {"name": path.name, "mime": MIME[path.suffix],
            "data": base64.b64encode(path.read_bytes()).decode()}


def number(v, digits: int = 3) -> str:
    """A number for text: `digits` significant digits, '-' when missing or NaN."""
    if v is None or (isinstance(v, (float, np.floating)) and not math.isfinite(v)):
        return "-"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{v:.{digits}g}"
    return str(v)
