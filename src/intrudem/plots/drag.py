"""Drag force against intruder height."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_drag(height, drag_force, path: str | Path, title: str = "") -> Path:
    """Save F_drag [N/m] against H [mm] as a PNG; returns the path."""
    from .common import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.asarray(height) * 1e3, drag_force, lw=1.2)
    ax.set_xlabel("intruder height H [mm]")
    ax.set_ylabel("drag force F [N/m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
