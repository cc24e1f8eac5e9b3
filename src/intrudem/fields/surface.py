"""The free surface of a bed of disks: the one definition used by the filling
(scenarios/fill.py) and the analyses (analysis/zones.py). Pure NumPy, imports nothing of
intrudem, so that every layer can use it."""
from __future__ import annotations

import numpy as np


def column_tops(position: np.ndarray, radius: np.ndarray, cell: tuple[float, float],
                columns: int) -> tuple[np.ndarray, np.ndarray]:
    """The highest disk top y + r in `columns` columns of equal width across the cell
    (x0, x1) [m]; disks outside it count in the nearest column. position (N, 2) [m],
    radius (N,) [m]. Returns column centres (columns,) and heights (columns,) [m], NaN in
    empty columns."""
    x0, x1 = (float(v) for v in cell)
    n = max(int(columns), 1)
    position = np.asarray(position, dtype=float)
    col = np.clip(((position[:, 0] - x0) / (x1 - x0) * n).astype(int), 0, n - 1)
    top = position[:, 1] + np.asarray(radius, dtype=float)
    height = np.full(n, -np.inf)
    np.maximum.at(height, col, top)
    height[np.isinf(height)] = np.nan
    edges = np.linspace(x0, x1, n + 1)
    return 0.5 * (edges[:-1] + edges[1:]), height


def free_surface(position: np.ndarray, radius: np.ndarray, cell: tuple[float, float],
                 columns: int, margin: float = 0.0) -> float:
    """The free surface height [m]: the mean of the column tops (column_tops) over the
    non-empty columns whose centre lies more than `margin` [m] from both walls (all
    non-empty columns when none does)."""
    xc, h = column_tops(position, radius, cell, columns)
    inner = (xc > cell[0] + margin) & (xc < cell[1] - margin) & np.isfinite(h)
    # the mean over the kept columns in their order: the filling's bed height to the bit
    kept = h[inner] if inner.any() else h[np.isfinite(h)]
    return float(kept.mean()) if len(kept) else float("nan")
