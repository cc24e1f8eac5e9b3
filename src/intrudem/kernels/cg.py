"""Coarse-graining kernel: weighted point sources spread on a rectilinear grid with a
truncated Gaussian (docs/coarse-graining.md). Arrays and scalars only."""
import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def gaussian_norm(w, cutoff):
    """1 / V_w with V_w = 2 pi w^2 (1 - exp(-cutoff^2 / (2 w^2))): the truncated kernel
    integrates to one over the disk of radius cutoff [1/m^2]."""
    return 1.0 / (2.0 * math.pi * w * w * (1.0 - math.exp(-cutoff * cutoff / (2.0 * w * w))))


@njit(cache=True, nogil=True)
def spread(points, weights, x0, y0, dx, w, cutoff, out):
    """out[k, j, i] += sum_p weights[p, k] G(r_ji - points[p]), with node (j, i) at
    (x0 + i dx, y0 + j dx) and G the truncated Gaussian [1/m^2].

    points: (P, 2) [m]; weights: (P, K); out: (K, ny, nx). Particle fields use the disk
    centres as points; the contact stress uses quadrature points along each branch."""
    nk, ny, nx = out.shape
    norm = gaussian_norm(w, cutoff)
    inv2w2 = 1.0 / (2.0 * w * w)
    c2 = cutoff * cutoff
    ex = np.empty(nx)
    for p in range(points.shape[0]):
        x, y = points[p, 0], points[p, 1]
        i0 = max(int(math.ceil((x - cutoff - x0) / dx)), 0)
        i1 = min(int(math.floor((x + cutoff - x0) / dx)), nx - 1)
        j0 = max(int(math.ceil((y - cutoff - y0) / dx)), 0)
        j1 = min(int(math.floor((y + cutoff - y0) / dx)), ny - 1)
        if i1 < i0 or j1 < j0:
            continue
        # the Gaussian is separable: one exp per column and per row, a product per node
        for i in range(i0, i1 + 1):
            rx = x0 + i * dx - x
            ex[i] = math.exp(-rx * rx * inv2w2)
        for j in range(j0, j1 + 1):
            ry = y0 + j * dx - y
            ry2 = ry * ry
            gy = norm * math.exp(-ry2 * inv2w2)
            for i in range(i0, i1 + 1):
                rx = x0 + i * dx - x
                if rx * rx + ry2 < c2:
                    g = gy * ex[i]
                    for k in range(nk):
                        out[k, j, i] += g * weights[p, k]
