"""Coarse-graining kernels: particle quantities spread on a rectilinear grid with a
truncated Gaussian (MODEL.md 8). Arrays and scalars only."""
import math

import numpy as np
from numba import njit


@njit(cache=True)
def gaussian_norm(w, cutoff):
    """1 / V_w with V_w = 2 pi w^2 (1 - exp(-cutoff^2 / (2 w^2))): the truncated kernel
    integrates to one over the disk of radius cutoff [1/m^2]."""
    return 1.0 / (2.0 * math.pi * w * w * (1.0 - math.exp(-cutoff * cutoff / (2.0 * w * w))))


@njit(cache=True)
def point_fields(pos, vel, mass, area, x0, y0, dx, w, cutoff, rho, px, py, phi):
    """Add each disk's G(r - r_i) m_i, m_i v_i and (pi d_i^2 / 4) to the (ny, nx) grids
    rho [kg/m^2], px, py [kg/(m s)] and phi [-]; node (j, i) sits at (x0 + i dx, y0 + j dx).

    pos, vel: (N, 2) [m], [m/s]; mass: (N,) [kg/m]; area: (N,) [m^2]."""
    ny, nx = rho.shape
    norm = gaussian_norm(w, cutoff)
    inv2w2 = 1.0 / (2.0 * w * w)
    c2 = cutoff * cutoff
    # the Gaussian is separable: one exp per row and per column, a product per node
    ex = np.empty(nx)
    for p in range(pos.shape[0]):
        x, y = pos[p, 0], pos[p, 1]
        i0 = max(int(math.ceil((x - cutoff - x0) / dx)), 0)
        i1 = min(int(math.floor((x + cutoff - x0) / dx)), nx - 1)
        j0 = max(int(math.ceil((y - cutoff - y0) / dx)), 0)
        j1 = min(int(math.floor((y + cutoff - y0) / dx)), ny - 1)
        if i1 < i0 or j1 < j0:
            continue
        m, a = mass[p], area[p]
        mvx, mvy = m * vel[p, 0], m * vel[p, 1]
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
                    rho[j, i] += g * m
                    px[j, i] += g * mvx
                    py[j, i] += g * mvy
                    phi[j, i] += g * a
