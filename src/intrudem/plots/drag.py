"""Drag force against intruder height."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..units import MM


def plot_drag(height, drag_force, path: str | Path, title: str = "") -> Path:
    """Save F_drag [N/m] against H [mm] as a PNG; returns the path."""
    from .common import figure

    fig = figure(figsize=(6, 4))
    ax = fig.add_subplot()
    ax.plot(np.asarray(height) * MM, np.asarray(drag_force), lw=1.2)
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("drag force F [N/m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path
