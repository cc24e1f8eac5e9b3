"""Verlet lists built from cell lists, with contact history carried across rebuilds.

Disk pairs are stored as a half list sorted by (i, j), j > i, with CSR offsets `istart`
(pairs of i are `istart[i]:istart[i+1]`) and the transposed index `jpairs`/`jstart`
(pair indices whose second member is j, increasing). Disk-sphero-line candidates are a
list sorted by particle with offsets `wstart`. Cost is O(N) per rebuild.
"""
import math

from numba import njit

from .contact import spheroline_contact
from .layout import (C_CANDIDATES, C_NEEDED, C_PAIRS, C_REBUILD, C_REBUILDS, W_HALF, W_R,
                     W_UX, W_UY, W_X, W_Y)

OK = 0
PAIR_OVERFLOW = 1
WALL_OVERFLOW = 2


@njit(cache=True)
def _cell_grid(pos, cell_size, max_cells):
    """Bounding box and cell counts; widens cells so that at most max_cells are used."""
    xmin = pos[0, 0]
    xmax = xmin
    ymin = pos[0, 1]
    ymax = ymin
    for p in range(1, pos.shape[0]):
        x = pos[p, 0]
        y = pos[p, 1]
        if x < xmin:
            xmin = x
        elif x > xmax:
            xmax = x
        if y < ymin:
            ymin = y
        elif y > ymax:
            ymax = y
    ncx = int((xmax - xmin) / cell_size) + 1
    ncy = int((ymax - ymin) / cell_size) + 1
    while ncx * ncy > max_cells:  # sparse gas far apart: coarser cells keep memory O(N)
        cell_size *= 1.5
        ncx = int((xmax - xmin) / cell_size) + 1
        ncy = int((ymax - ymin) / cell_size) + 1
    return xmin, ymin, cell_size, ncx, ncy


@njit(cache=True)
def build_pairs(pos, radius, skin, pair_i, pair_j, istart, cell_head, cell_next):
    """Fill the half pair list (i < j, within r_i + r_j + skin), sorted by (i, j).

    Returns the number of pairs, or minus the number needed when the capacity is too small
    (the arrays are then partly overwritten).
    """
    n = pos.shape[0]
    cap = pair_i.shape[0]
    rmax = 0.0
    for p in range(n):
        if radius[p] > rmax:
            rmax = radius[p]
    xmin, ymin, cs, ncx, ncy = _cell_grid(pos, 2.0 * rmax + skin, cell_head.shape[0])
    for c in range(ncx * ncy):
        cell_head[c] = -1
    # insert in reverse so that each cell's chain runs in increasing particle index
    for p in range(n - 1, -1, -1):
        c = int((pos[p, 0] - xmin) / cs) + ncx * int((pos[p, 1] - ymin) / cs)
        cell_next[p] = cell_head[c]
        cell_head[c] = p
    count = 0
    for i in range(n):
        istart[i] = count
        xi = pos[i, 0]
        yi = pos[i, 1]
        ri = radius[i] + skin
        cx = int((xi - xmin) / cs)
        cy = int((yi - ymin) / cs)
        first = count
        for gy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for gx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                j = cell_head[gx + ncx * gy]
                while j >= 0:
                    if j > i:
                        dx = xi - pos[j, 0]
                        dy = yi - pos[j, 1]
                        cut = ri + radius[j]
                        if dx * dx + dy * dy < cut * cut:
                            if count < cap:
                                pair_j[count] = j
                            count += 1
                    j = cell_next[j]
        if count <= cap:
            for a in range(first, count):  # insertion sort of i's partners: fixed order
                v = pair_j[a]
                b = a - 1
                while b >= first and pair_j[b] > v:
                    pair_j[b + 1] = pair_j[b]
                    b -= 1
                pair_j[b + 1] = v
            for a in range(first, count):
                pair_i[a] = i
    istart[n] = count
    if count > cap:
        return -count
    return count


@njit(cache=True)
def transpose_pairs(n, npairs, pair_j, jstart, jpairs):
    """For each particle j, the increasing list of pair indices whose second member is j."""
    for p in range(n + 1):
        jstart[p] = 0
    for k in range(npairs):
        jstart[pair_j[k] + 1] += 1
    for p in range(n):
        jstart[p + 1] += jstart[p]
    fill = jstart[:n].copy()
    for k in range(npairs):
        j = pair_j[k]
        jpairs[fill[j]] = k
        fill[j] += 1


@njit(cache=True)
def build_wall_candidates(pos, radius, walls, skin, wc_p, wc_w, wstart):
    """Disk-sphero-line pairs closer than r + R + skin, sorted by particle then wall.

    walls: (W, N_WALL) sphero-line rows (layout.W_*). Returns the count, or minus the
    count needed on overflow.
    """
    n = pos.shape[0]
    cap = wc_p.shape[0]
    count = 0
    for p in range(n):
        wstart[p] = count
        for w in range(walls.shape[0]):
            dist, nx, ny = spheroline_contact(pos[p, 0], pos[p, 1], walls[w, W_X],
                                              walls[w, W_Y], walls[w, W_UX], walls[w, W_UY],
                                              walls[w, W_HALF])
            if dist < radius[p] + walls[w, W_R] + skin:
                if count < cap:
                    wc_p[count] = p
                    wc_w[count] = w
                count += 1
    wstart[n] = count
    if count > cap:
        return -count
    return count


@njit(cache=True)
def rebuild(pos, radius, mass, walls, skin, reach, zeta, kn,
            pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, istart, jstart,
            jpairs, old_j, old_ft, old_mr, old_fn, old_wet, old_istart, cell_head,
            cell_next, wc_p, wc_w, wstart, pos_build, wall_build, counters):
    """Rebuild both lists at the current positions, carrying pair histories (and
    bridges) over. The lists hold the pairs within skin + reach [m] of touching: reach
    is the largest gap a liquid bridge spans (0 for a dry bed).

    counters: (N_COUNTERS,) slots layout.C_*. Returns OK, PAIR_OVERFLOW or WALL_OVERFLOW
    (counters[C_NEEDED] then holds the size needed; on PAIR_OVERFLOW the previous lists
    are left intact).
    """
    n = pos.shape[0]
    npairs_old = counters[C_PAIRS]
    for k in range(npairs_old):
        old_j[k] = pair_j[k]
        old_ft[k] = pair_ft[k]
        old_mr[k] = pair_mr[k]
        old_fn[k] = pair_fn[k]
        old_wet[k] = pair_wet[k]
    for p in range(n + 1):
        old_istart[p] = istart[p]
    npairs = build_pairs(pos, radius, skin + reach, pair_i, pair_j, istart, cell_head, cell_next)
    if npairs < 0:  # restore the old list so that the state stays consistent
        for p in range(n + 1):
            istart[p] = old_istart[p]
        for p in range(n):
            for k in range(istart[p], istart[p + 1]):
                pair_i[k] = p
                pair_j[k] = old_j[k]
        counters[C_NEEDED] = -npairs
        return PAIR_OVERFLOW
    nwc = build_wall_candidates(pos, radius, walls, skin + reach, wc_p, wc_w, wstart)
    if nwc < 0:
        counters[C_NEEDED] = -nwc
        # the pair list is already new: keep it consistent with its histories
        nwc = 0
        status = WALL_OVERFLOW
    else:
        status = OK
    # history transfer: both lists are sorted by (i, j), so a short scan per pair suffices
    for i in range(n):
        a0 = old_istart[i]
        a1 = old_istart[i + 1]
        a = a0
        for k in range(istart[i], istart[i + 1]):
            j = pair_j[k]
            while a < a1 and old_j[a] < j:
                a += 1
            if a < a1 and old_j[a] == j:
                pair_ft[k] = old_ft[a]
                pair_mr[k] = old_mr[a]
                pair_fn[k] = old_fn[a]
                pair_wet[k] = old_wet[a]
            else:
                pair_ft[k] = 0.0
                pair_mr[k] = 0.0
                pair_fn[k] = 0.0
                pair_wet[k] = 0
            mi = mass[i]
            mj = mass[j]
            pair_cn[k] = 2.0 * zeta * math.sqrt(kn * mi * mj / (mi + mj))
    transpose_pairs(n, npairs, pair_j, jstart, jpairs)
    for p in range(n):
        pos_build[p, 0] = pos[p, 0]
        pos_build[p, 1] = pos[p, 1]
    for w in range(walls.shape[0]):
        wall_build[w, 0] = walls[w, W_X]
        wall_build[w, 1] = walls[w, W_Y]
    counters[C_PAIRS] = npairs
    counters[C_CANDIDATES] = nwc
    counters[C_REBUILDS] += 1
    if status == OK:
        counters[C_REBUILD] = 0
    return status


def initial_capacity(n_particles):
    """First guess of the list capacities for n disks: (pairs, wall candidates)."""
    return 4 * n_particles + 64, n_particles // 4 + 256
