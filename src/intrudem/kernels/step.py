"""The n-step velocity-Verlet loop (docs/model.md, Integration), one jitted call between
records.

Order inside a step: half kick and drift of the disks, drift of the sphero-lines, disk-disk
forces, disk-sphero-line forces with gravity and the second half kick, reactions on the
sphero-lines, error checks, and a rebuild of the lists when the positions of the *next*
force evaluation would be more than skin/2 from those of the last build (the prediction
uses the exact arithmetic of the next drift, so the criterion is never late). Within a
call, the next step's half kick and drift are done by the per-disk phase of the step
before (one pass over the disks less); a call ends with a whole step.

`run_steps` is the one-thread loop: pair forces are accumulated in increasing pair
order. `run_steps_team` is the threaded one: one parallel region for all n steps, one
`prange` iteration per thread, the phases of a step separated by a spin-then-yield barrier
(kernels/sync.py). Each thread owns a range of disk indices and computes the pairs whose
second member it owns, summing every disk's forces in the serial order (`_pairs_domain`),
so results are bit-identical for any thread count. Both loops are made of the same phase
functions. The rows and columns of the arrays are named in kernels/layout.py.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from .capillary import bridge_force, contact_bridge_force, rupture_gap_cbrt
from .contact import FMA, contact_law, spheroline_contact
from .layout import (B_AVX, B_AVY, B_AX, B_AY, B_C, B_FREE_X, B_FREE_Y, B_FX, B_FY, B_K,
                     B_MASS, B_OX, B_OY, B_SUM_X, B_SUM_Y, B_VX, B_VY, B_X, B_Y,
                     C_CANDIDATES, C_PAIRS, C_REBUILD, F_NOT_FINITE, F_PAIR_OVERLAP,
                     F_REBUILD, F_WALL_OVERLAP, N_FLAGS, P_BRIDGE_GC, P_BRIDGE_REACH,
                     P_BRIDGE_THETA, P_BRIDGE_VOLUME, P_DT, P_GX, P_GY, P_KN, P_KR,
                     P_KT, P_MAX_OVERLAP, P_MU, P_MU_ROLL, P_SKIN, P_ZETA, SPIN_OMEGA,
                     SPIN_PX, SPIN_PY, ST_CODE, ST_DISK, ST_DONE, ST_DRIFTED, ST_PARTNER,
                     W_HALF, W_R, W_UX, W_UY, W_VX, W_VY, W_X, W_Y)
from .neighbours import OK, rebuild
from .sync import SYNC_SIZE, TIMED_OUT, barrier, cycles

# status codes beyond those of neighbours.rebuild
NOT_FINITE = 3
PAIR_OVERLAP = 4
WALL_OVERLAP = 5
TEAM_FAILED = 6  # a thread of the team never reached a barrier
STOP = 48  # row of the sync array: the team leaves the loop
# the arrays of the loop, in four groups (numba takes named tuples): the disks, the disk
# pair list with its histories and rebuild scratch, the disk-sphero-line list with the
# lines and their loads, and the control arrays. A new array is named once here; the
# engine fills each group by these names (engine/workspace.py).
Disks = namedtuple("Disks", ("position", "velocity", "spin", "force", "torque", "radius",
                             "mass", "inv_mass", "inv_inertia", "cn_wall"))
PairList = namedtuple("PairList", (
    "pos_build", "pair_i", "pair_j", "pair_cn", "pair_ft", "pair_mr", "pair_fn", "pair_buf",
    "istart", "jstart", "jpairs", "old_j", "old_ft", "old_mr", "old_fn", "old_istart",
    "cell_head", "cell_next", "pair_wet", "old_wet"))
WallList = namedtuple("WallList", (
    "walls", "wall_build", "wc_p", "wc_w", "wstart", "wc_buf", "wall_ft", "wall_mr",
    "wall_fn", "wall_force", "wall_force_sum", "wall_spin", "wall_swept", "body",
    "wall_body", "wall_wet"))
Control = namedtuple("Control", ("params", "counters", "flags", "status"))
# indices in the hot loops are made unsigned: numba then skips the wraparound of negative
# indices that it adds to every signed access (mixing kinds promotes to float: use ONE)
U = np.uint64
ONE = np.uint64(1)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _pair_force(k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr,
                pair_fn, kn, kt, mu, kr, mu_roll, dt, max_overlap):
    """Force on i from j for pair k, its history (F_t, M_r, F_n) stored: (active, fx, fy,
    torque_i, torque_j, excessive), excessive when the overlap exceeds max_overlap times
    the smaller diameter; zeros for an open pair."""
    i = U(pair_i[k])  # unsigned: no negative-index wraparound on each access (11 %)
    j = U(pair_j[k])
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    ri = radius[i]
    rj = radius[j]
    rsum = ri + rj
    r2 = dx * dx + dy * dy
    if r2 >= rsum * rsum:
        pair_ft[k] = 0.0
        pair_mr[k] = 0.0
        pair_fn[k] = 0.0
        return False, 0.0, 0.0, 0.0, 0.0, False
    dist = math.sqrt(r2)
    inv = 1.0 / dist
    nx = dx * inv
    ny = dy * inv
    overlap = dist - rsum
    # lever arms to the contact point, the middle of the overlap zone
    ai = ri + 0.5 * overlap
    aj = rj + 0.5 * overlap
    dvx = vel[i, 0] - vel[j, 0]
    dvy = vel[i, 1] - vel[j, 1]
    vn = dvx * nx + dvy * ny
    vt = dvy * nx - dvx * ny - (ai * omega[i] + aj * omega[j])
    fn, ft, mr = contact_law(overlap, vn, vt, omega[i] - omega[j], pair_ft[k], pair_mr[k],
                             kn, pair_cn[k], kt, mu, kr, mu_roll, dt)
    fx = fn * nx - ft * ny
    fy = fn * ny + ft * nx
    excessive = -overlap > max_overlap * 2.0 * min(ri, rj)
    pair_ft[k] = ft
    pair_mr[k] = mr
    pair_fn[k] = fn
    return True, fx, fy, mr - ai * ft, -mr - aj * ft, excessive


@njit(cache=True, inline="never", error_model="numpy", fastmath=FMA)
def _pair_bridge(k, active, fx, fy, pos, radius, pair_i, pair_j, pair_wet, gc, volume,
                 cbrt_volume, theta):
    """The bridge of pair k of a wet bed added to its contact force fx, fy (from
    _pair_force; active: in contact): a contact forms a bridge (pair_wet), whose
    attraction acts in contact, on top of the contact's force, and across the gap until
    it ruptures; the Coulomb and rolling limits stay those of the repulsive force alone
    (pair_fn). gc: gamma cos(theta) per depth [N/m^2]; volume [m^3] and its cube root
    [m]; theta [rad]. Returns (active, fx, fy). Called only for a pair in contact or
    bridged, and not inlined: its code inside the pair loop made the loop several times
    slower, wet or dry."""
    i = U(pair_i[k])
    j = U(pair_j[k])
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    rsum = radius[i] + radius[j]
    dist = math.sqrt(dx * dx + dy * dy)
    r_star = 2.0 * radius[i] * radius[j] / rsum
    if active:  # in contact: the bridge forms, or holds, with its force at contact
        pair_wet[k] = 1
        fb = contact_bridge_force(r_star, gc) / dist
    elif dist - rsum < rupture_gap_cbrt(r_star, cbrt_volume, theta):
        fb = bridge_force(dist - rsum, r_star, volume, gc) / dist
    else:  # ruptured: erased until the two touch again
        pair_wet[k] = 0
        return active, fx, fy
    return True, fx - fb * dx, fy - fb * dy


# the phases are compiled once and called by both loops (not inlined): the same machine
# code, hence the same rounding, for one thread and for a team
KW = dict(cache=True, error_model="numpy", fastmath=FMA)


@njit(**KW)
def _kick_drift(pos, vel, omega, force, torque, inv_mass, inv_inertia, dt):
    """First half kick and drift of every disk (a call's first step; the later ones are
    done by _particles)."""
    half = 0.5 * dt
    for p in range(pos.shape[0]):
        vel[p, 0] += half * force[p, 0] * inv_mass[p]
        vel[p, 1] += half * force[p, 1] * inv_mass[p]
        omega[p] += half * torque[p] * inv_inertia[p]
        pos[p, 0] += dt * vel[p, 0]
        pos[p, 1] += dt * vel[p, 1]


@njit(**KW)
def _drift_walls(walls, wall_spin, wall_swept, body, dt):
    """Drift of the sphero-lines: a turning one (wall_spin: omega [rad/s], pivot x, y
    [m]) first turns by omega dt about its pivot, which then moves with it; every line
    moves with its velocity (columns W_VX, W_VY; the pivot's for a turning one). A line
    that does not turn takes the translation alone, with the arithmetic it always had."""
    for w in range(walls.shape[0]):
        om = wall_spin[w, SPIN_OMEGA]
        if om != 0.0:
            a = om * dt
            c = math.cos(a)
            sn = math.sin(a)
            rx = walls[w, W_X] - wall_spin[w, SPIN_PX]
            ry = walls[w, W_Y] - wall_spin[w, SPIN_PY]
            walls[w, W_X] = wall_spin[w, SPIN_PX] + (c * rx - sn * ry)
            walls[w, W_Y] = wall_spin[w, SPIN_PY] + (sn * rx + c * ry)
            ux = walls[w, W_UX]
            uy = walls[w, W_UY]
            walls[w, W_UX] = c * ux - sn * uy
            walls[w, W_UY] = sn * ux + c * uy
            wall_swept[w] += abs(a)
            wall_spin[w, SPIN_PX] += dt * walls[w, W_VX]
            wall_spin[w, SPIN_PY] += dt * walls[w, W_VY]
        walls[w, W_X] += dt * walls[w, W_VX]
        walls[w, W_Y] += dt * walls[w, W_VY]
    for b in range(body.shape[0]):  # a spring-driven body's reference point and anchor
        body[b, B_X] += dt * body[b, B_VX]
        body[b, B_Y] += dt * body[b, B_VY]
        body[b, B_AX] += dt * body[b, B_AVX]
        body[b, B_AY] += dt * body[b, B_AVY]


@njit(**KW)
def _spring_bodies(body, wall_body, walls, wall_force, params):
    """The kick of each spring-driven body at the end of a step (leapfrog: its velocity
    at the next half step): the disks' reactions on its lines (this step's wall_force),
    the spring K (anchor - reference - offset) plus its dashpot, and gravity. A locked
    direction moves with the anchor. Its lines then take its velocity for the next
    drift (they do not turn)."""
    dt = params[P_DT]
    for b in range(body.shape[0]):
        fx = 0.0
        fy = 0.0
        for w in range(wall_body.shape[0]):
            if wall_body[w] == b + 1:
                fx += wall_force[w, 0]
                fy += wall_force[w, 1]
        k = body[b, B_K]
        c = body[b, B_C]
        sx = k * (body[b, B_AX] - body[b, B_X] - body[b, B_OX]) + c * (
            body[b, B_AVX] - body[b, B_VX])
        sy = k * (body[b, B_AY] - body[b, B_Y] - body[b, B_OY]) + c * (
            body[b, B_AVY] - body[b, B_VY])
        body[b, B_FX] = sx
        body[b, B_FY] = sy
        body[b, B_SUM_X] += sx
        body[b, B_SUM_Y] += sy
        m = body[b, B_MASS]
        if body[b, B_FREE_X] != 0.0:
            body[b, B_VX] += dt * (fx + sx + m * params[P_GX]) / m
        else:
            body[b, B_VX] = body[b, B_AVX]
        if body[b, B_FREE_Y] != 0.0:
            body[b, B_VY] += dt * (fy + sy + m * params[P_GY]) / m
        else:
            body[b, B_VY] = body[b, B_AVY]
        for w in range(wall_body.shape[0]):
            if wall_body[w] == b + 1:
                walls[w, W_VX] = body[b, B_VX]
                walls[w, W_VY] = body[b, B_VY]


@njit(**KW)
def _pairs_rows(k0, k1, hi, pos, vel, omega, force, torque, radius, pair_i, pair_j, pair_cn,
                pair_ft, pair_mr, pair_fn, pair_wet, params, flags):
    """Disk-disk forces of pairs k0..k1-1 whose second member is below `hi`, both sides
    added straight into force and torque in increasing pair order (the serial loop:
    every pair, hi = n; a team member: its own rows)."""
    kn, kt, mu = params[P_KN], params[P_KT], params[P_MU]
    kr, mu_roll, dt, max_overlap = params[P_KR], params[P_MU_ROLL], params[P_DT], \
        params[P_MAX_OVERLAP]
    if params[P_BRIDGE_GC] > 0.0:  # a wet bed: the loop with bridges, apart
        _pairs_rows_wet(k0, k1, hi, pos, vel, omega, force, torque, radius, pair_i, pair_j,
                        pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, params, flags)
        return
    for k in range(U(k0), U(k1)):
        j = U(pair_j[k])
        if j >= hi:  # a pair with a higher domain: its thread computes it
            continue
        active, fx, fy, ti, tj, ov = _pair_force(
            k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn,
            kn, kt, mu, kr, mu_roll, dt, max_overlap)
        if active:
            # written out, not _add_pair: through the inlined helper this loop ran at
            # 0.63 of its speed (compare_versions.py, one and two threads)
            i = U(pair_i[k])
            force[i, 0] += fx
            force[i, 1] += fy
            torque[i] += ti
            force[j, 0] -= fx
            force[j, 1] -= fy
            torque[j] += tj
            if ov:
                flags[F_PAIR_OVERLAP] = 1


@njit(**KW)
def _pairs_rows_wet(k0, k1, hi, pos, vel, omega, force, torque, radius, pair_i, pair_j,
                    pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, params, flags):
    """_pairs_rows of a wet bed: each pair's contact force, then its bridge
    (_pair_bridge). A loop of its own: with the bridges' call inside it, the dry loop
    ran 5 to 15 % slower."""
    kn, kt, mu = params[P_KN], params[P_KT], params[P_MU]
    kr, mu_roll, dt, max_overlap = params[P_KR], params[P_MU_ROLL], params[P_DT], \
        params[P_MAX_OVERLAP]
    gc, volume, theta = params[P_BRIDGE_GC], params[P_BRIDGE_VOLUME], params[P_BRIDGE_THETA]
    cbrt_volume = volume ** (1.0 / 3.0)  # once per call, not per bridge
    for k in range(U(k0), U(k1)):
        j = U(pair_j[k])
        if j >= hi:
            continue
        active, fx, fy, ti, tj, ov = _pair_force(
            k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn,
            kn, kt, mu, kr, mu_roll, dt, max_overlap)
        if active or pair_wet[k] != 0:
            active, fx, fy = _pair_bridge(k, active, fx, fy, pos, radius, pair_i, pair_j,
                                          pair_wet, gc, volume, cbrt_volume, theta)
        if active:
            _add_pair(U(pair_i[k]), j, fx, fy, ti, tj, ov, force, torque, flags)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _add_pair(i, j, fx, fy, ti, tj, ov, force, torque, flags):
    """Pair (i, j)'s force on i, fx, fy, and its torques added to both sides."""
    force[i, 0] += fx
    force[i, 1] += fy
    torque[i] += ti
    force[j, 0] -= fx
    force[j, 1] -= fy
    torque[j] += tj
    if ov:
        flags[F_PAIR_OVERLAP] = 1


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _cross_pair(k, active, fx, fy, ti, tj, ov, pair_j, pair_buf, force, torque, flags):
    """A pair from a lower domain: its i side stored in pair_buf (zeros for an open
    pair), its j side added."""
    pair_buf[k, 0] = fx
    pair_buf[k, 1] = fy
    pair_buf[k, 2] = ti
    if active:
        q = U(pair_j[k])
        force[q, 0] -= fx
        force[q, 1] -= fy
        torque[q] += tj
        if ov:
            flags[F_PAIR_OVERLAP] = 1


@njit(**KW)
def _cross_pairs_wet(c0, c1, pos, vel, omega, force, torque, radius, pair_i, pair_j,
                     pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, pair_buf, cross, params,
                     flags):
    """_pairs_domain's pairs from lower domains in a wet bed, bridges included (a loop
    of its own, as _pairs_rows_wet)."""
    kn, kt, mu = params[P_KN], params[P_KT], params[P_MU]
    kr, mu_roll, dt, max_overlap = params[P_KR], params[P_MU_ROLL], params[P_DT], \
        params[P_MAX_OVERLAP]
    gc, volume, theta = params[P_BRIDGE_GC], params[P_BRIDGE_VOLUME], params[P_BRIDGE_THETA]
    cbrt_volume = volume ** (1.0 / 3.0)
    for c in range(U(c0), U(c1)):
        k = U(cross[c])
        active, fx, fy, ti, tj, ov = _pair_force(
            k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn,
            kn, kt, mu, kr, mu_roll, dt, max_overlap)
        if active or pair_wet[k] != 0:
            active, fx, fy = _pair_bridge(k, active, fx, fy, pos, radius, pair_i, pair_j,
                                          pair_wet, gc, volume, cbrt_volume, theta)
        _cross_pair(k, active, fx, fy, ti, tj, ov, pair_j, pair_buf, force, torque, flags)


@njit(**KW)
def _zero_forces(p0, p1, force, torque):
    for p in range(U(p0), U(p1)):
        force[p, 0] = 0.0
        force[p, 1] = 0.0
        torque[p] = 0.0


@njit(**KW)
def _split(fraction, offsets, entry_weight, disk_weight):
    """The first disk m below which `fraction` of the disks' weight lies: each entry of
    the CSR offsets (pairs by second member: jstart; sphero-line candidates: wstart)
    weighs `entry_weight`, each disk `disk_weight`. A fraction of 1 gives n."""
    n = offsets.shape[0] - 1
    if fraction >= 1.0:
        return n
    target = fraction * (entry_weight * offsets[n] + disk_weight * n)
    lo = 0
    hi = n
    while lo < hi:  # the first m whose weight below it reaches the target
        mid = (lo + hi) // 2
        if entry_weight * offsets[mid] + disk_weight * mid < target:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(**KW)
def _balance(team, share, clock):
    """Move the cumulative shares (2, team+1) of the two phases (row 0 pairs, row 1
    disks) towards equal times, from the cycles (2, team) each thread spent in each
    phase since the last plan: a part's new width goes as its width over its time,
    halfway from the old (no oscillation). Clocks are then cleared; without a cycle
    counter (all zero) the shares stay."""
    for r in range(2):
        ok = True
        for d in range(team):
            if clock[r, d] <= 0:
                ok = False
        if ok:
            speed = (share[r, 1:] - share[r, :-1]) / clock[r]  # width per cycle, as before
            total = speed.sum()
            acc = 0.0
            for d in range(team - 1):
                acc += speed[d] / total
                share[r, d + 1] = 0.5 * share[r, d + 1] + 0.5 * acc
        for d in range(team):
            clock[r, d] = 0


@njit(**KW)
def _plan_team(team, pair_i, pair_j, istart, jstart, jpairs, wstart, cross, bounds, share,
               clock):
    """The work of each thread until the lists change; bounds (4, team+1).

    Row 0: the pair domains (thread d computes the pairs whose second member is in
    [b[d], b[d+1]), by pair count). Row 1: the disk ranges of the per-disk phase (by
    disks and sphero-line candidates). Both follow the shares, which _balance adapts to
    the measured times. cross[:C] holds, domain after domain, the pairs each receives
    from lower ones (i below it) by increasing j then i, from row 2's offsets; cross[C:2C]
    the same pairs by increasing pair index, for the per-disk phase, from row 3's offsets
    (one per disk range)."""
    _balance(team, share, clock)
    for d in range(team + 1):
        bounds[0, d] = _split(share[0, d], jstart, 1, 0)
        # a sphero-line candidate costs about four times a disk's own work
        bounds[1, d] = _split(share[1, d], wstart, 4, 1)
    c = 0
    for d in range(team):
        bounds[2, d] = c
        lo = bounds[0, d]
        if lo == 0:
            continue
        for q in range(U(lo), U(bounds[0, d + 1])):
            for b in range(U(jstart[q]), U(jstart[q + ONE])):
                k = jpairs[b]
                if pair_i[k] >= lo:  # increasing i: the rest are the domain's own
                    break
                cross[c] = k
                c += 1
    bounds[2, team] = c
    u = c
    r = 0
    for d in range(team):  # rows in increasing order: the list comes sorted by k
        hi = bounds[0, d + 1]
        for p in range(U(bounds[0, d]), U(hi)):
            while r <= team and bounds[1, r] <= p:  # disk ranges starting here
                bounds[3, r] = u
                r += 1
            a = istart[p + ONE]
            while a > istart[p] and pair_j[a - 1] >= hi:
                a -= 1
            for k in range(a, istart[p + ONE]):
                cross[u] = k
                u += 1
    while r <= team:
        bounds[3, r] = u
        r += 1


@njit(**KW)
def _pairs_domain(lo, hi, c0, c1, pos, vel, omega, force, torque, radius, pair_i, pair_j,
                  pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, pair_buf, istart, cross,
                  params, flags):
    """Disk-disk forces on the disks [lo, hi) of one thread, summed in the serial order.

    A disk's pairs, in increasing pair index, are those with lower disks (i, q), i < q,
    then its own row (q, j). So the thread first computes the pairs coming from lower
    domains (cross[c0:c1], i < lo), adding their j side and storing their i side in
    pair_buf, then its own pairs in order with both sides added; after a barrier,
    `_particles` adds to each disk the stored pairs with higher domains, which end its
    row."""
    kn, kt, mu = params[P_KN], params[P_KT], params[P_MU]
    kr, mu_roll, dt, max_overlap = params[P_KR], params[P_MU_ROLL], params[P_DT], \
        params[P_MAX_OVERLAP]
    _zero_forces(lo, hi, force, torque)
    if params[P_BRIDGE_GC] > 0.0:  # a wet bed: the loop with bridges, apart (as in rows)
        _cross_pairs_wet(c0, c1, pos, vel, omega, force, torque, radius, pair_i, pair_j,
                         pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, pair_buf, cross,
                         params, flags)
    else:
        for c in range(U(c0), U(c1)):
            k = U(cross[c])
            active, fx, fy, ti, tj, ov = _pair_force(
                k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr,
                pair_fn, kn, kt, mu, kr, mu_roll, dt, max_overlap)
            _cross_pair(k, active, fx, fy, ti, tj, ov, pair_j, pair_buf, force, torque,
                        flags)
    _pairs_rows(istart[lo], istart[hi], hi, pos, vel, omega, force, torque, radius, pair_i,
                pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, params, flags)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _disk_walls(p, fx, fy, tq, ri, cn, pos, vel, omega, walls, turning, wall_spin, wc_w,
                wstart, wc_buf, wall_ft, wall_mr, wall_fn, params, flags):
    """The sphero-line contacts of disk p added to its sums fx, fy, tq, their reactions
    stored in wc_buf, their histories in wall_ft/mr/fn: returns the new sums."""
    dt, kn, kt, mu = params[P_DT], params[P_KN], params[P_KT], params[P_MU]
    kr, mu_roll, max_overlap = params[P_KR], params[P_MU_ROLL], params[P_MAX_OVERLAP]
    px, py, vx, vy, om = pos[p, 0], pos[p, 1], vel[p, 0], vel[p, 1], omega[p]
    for c in range(U(wstart[p]), U(wstart[p + ONE])):
        w = U(wc_w[c])
        dist, nx, ny = spheroline_contact(px, py, walls[w, W_X], walls[w, W_Y],
                                          walls[w, W_UX], walls[w, W_UY], walls[w, W_HALF])
        overlap = dist - (ri + walls[w, W_R])
        if overlap >= 0.0:
            wall_ft[p, w] = wall_mr[p, w] = wall_fn[p, w] = 0.0
            wc_buf[c, 0] = wc_buf[c, 1] = wc_buf[c, 2] = 0.0
            continue
        arm = ri + 0.5 * overlap
        # the line's material velocity at the contact, v + omega x r about its pivot
        # (two lines: as one tuple, LLVM fuses the multiply-adds below otherwise)
        wvx = walls[w, W_VX]
        wvy = walls[w, W_VY]
        mr_old = wall_mr[p, w]
        if turning:  # fixed for the call: the common loop never reads wall_spin
            om_w = wall_spin[w, SPIN_OMEGA]
            wvx -= om_w * (py - arm * ny - wall_spin[w, SPIN_PY])
            wvy += om_w * (px - arm * nx - wall_spin[w, SPIN_PX])
            # the rolling spring resists the spin relative to the line's, om - om_w (a
            # disk carried round without rolling winds none): its increment -k_r om dt
            # in contact_law, plus the line's share here (the still lines' code as it was)
            mr_old += kr * om_w * dt
        dvx = vx - wvx
        dvy = vy - wvy
        vn = dvx * nx + dvy * ny
        vt = dvy * nx - dvx * ny - arm * om
        fn, ft, mr = contact_law(overlap, vn, vt, om, wall_ft[p, w], mr_old,
                                 kn, cn, kt, mu, kr, mu_roll, dt)
        wall_ft[p, w], wall_mr[p, w], wall_fn[p, w] = ft, mr, fn
        cfx, cfy = fn * nx - ft * ny, fn * ny + ft * nx
        fx, fy, tq = fx + cfx, fy + cfy, tq + (mr - arm * ft)
        # reaction on the sphero-line; its torque is about the line's centre
        lx = px - arm * nx - walls[w, W_X]
        ly = py - arm * ny - walls[w, W_Y]
        wc_buf[c, 0], wc_buf[c, 1], wc_buf[c, 2] = -cfx, -cfy, -(lx * cfy - ly * cfx) - mr
        if -overlap > max_overlap * 2.0 * ri:
            flags[F_WALL_OVERLAP] = 1
    return fx, fy, tq


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _disk_bridges(p, fx, fy, ri, pos, walls, wc_w, wstart, wc_buf, wall_wet, params):
    """A wet bed's bridges between disk p and the sphero-lines, after its contacts
    (_disk_walls): each contact forms a bridge, whose attraction acts in contact and
    across the gap until it ruptures; added to the sums fx, fy (along -n, through the
    disk's centre: no torque) and to the reactions in wc_buf. Returns the new sums. A
    bridge to a line acts like one to a grain of twice the radius (r* = 2 r, the limit
    of 2 r1 r2 / (r1 + r2) for a flat side). Apart from _disk_walls for the reason
    given at _pair_bridge."""
    gc, volume, theta = params[P_BRIDGE_GC], params[P_BRIDGE_VOLUME], params[P_BRIDGE_THETA]
    cbrt_volume = volume ** (1.0 / 3.0)
    px, py = pos[p, 0], pos[p, 1]
    for c in range(U(wstart[p]), U(wstart[p + ONE])):
        w = U(wc_w[c])
        dist, nx, ny = spheroline_contact(px, py, walls[w, W_X], walls[w, W_Y],
                                          walls[w, W_UX], walls[w, W_UY], walls[w, W_HALF])
        gap = dist - (ri + walls[w, W_R])
        if gap < 0.0:  # in contact: the bridge forms, or holds, with its force at contact
            wall_wet[p, w] = 1
            fb = contact_bridge_force(2.0 * ri, gc)
        elif wall_wet[p, w] != 0 and gap < rupture_gap_cbrt(2.0 * ri, cbrt_volume, theta):
            fb = bridge_force(gap, 2.0 * ri, volume, gc)
        else:  # never touched, or ruptured: erased until the two touch again
            wall_wet[p, w] = 0
            continue
        arm = ri + 0.5 * gap  # to the contact point, or the middle of the gap
        lx = px - arm * nx - walls[w, W_X]
        ly = py - arm * ny - walls[w, W_Y]
        wc_buf[c, 0] += fb * nx
        wc_buf[c, 1] += fb * ny
        wc_buf[c, 2] += fb * (lx * ny - ly * nx)
        fx, fy = fx - fb * nx, fy - fb * ny
    return fx, fy


@njit(**KW)
def _particles(p0, p1, fuse, u0, u1, cross, pair_i, pair_buf, pos, vel, omega, force,
               torque, radius, mass, inv_mass, inv_inertia, cn_wall, walls, turning,
               wall_spin, pos_build, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn,
               wall_wet, params, flags):
    """Disks p0..p1-1: their pair sums with the higher domains' pairs cross[u0:u1] added
    (a team's), sphero-line contacts and their reactions (_disk_walls), gravity, the
    second half kick, the checks; with `fuse` the next step's half kick and drift
    (_kick_drift's arithmetic). An open pair stored zeros and s + 0.0 is s, so a team's
    sums are the serial loop's."""
    dt, half = params[P_DT], 0.5 * params[P_DT]
    gx, gy = params[P_GX], params[P_GY]
    lim2, u = 0.25 * params[P_SKIN] * params[P_SKIN], u0
    wet = params[P_BRIDGE_GC] > 0.0
    for p in range(U(p0), U(p1)):
        fx, fy, tq = force[p, 0], force[p, 1], torque[p]
        while u < u1 and pair_i[cross[u]] == p:
            k = U(cross[u])
            fx, fy, tq = fx + pair_buf[k, 0], fy + pair_buf[k, 1], tq + pair_buf[k, 2]
            u += 1
        fx, fy, tq = _disk_walls(p, fx, fy, tq, radius[p], cn_wall[p], pos, vel, omega,
                                 walls, turning, wall_spin, wc_w, wstart, wc_buf, wall_ft,
                                 wall_mr, wall_fn, params, flags)
        if wet:
            fx, fy = _disk_bridges(p, fx, fy, radius[p], pos, walls, wc_w, wstart, wc_buf,
                                   wall_wet, params)
        px, py, vx, vy, om = pos[p, 0], pos[p, 1], vel[p, 0], vel[p, 1], omega[p]
        fx, fy = fx + mass[p] * gx, fy + mass[p] * gy
        force[p, 0], force[p, 1], torque[p] = fx, fy, tq
        # each half kick written out whole rounds as in _kick_drift (fused multiply-adds)
        vx += half * fx * inv_mass[p]
        vy += half * fy * inv_mass[p]
        om += half * tq * inv_inertia[p]
        vel[p, 0], vel[p, 1], omega[p] = vx, vy, om
        if not math.isfinite(vx + vy + px + py):  # a NaN or inf anywhere spoils the sum
            flags[F_NOT_FINITE] = 1
        # the next step's half kick and drift: the rebuild test's prediction, done if fused
        nvx = vx + half * fx * inv_mass[p]
        nvy = vy + half * fy * inv_mass[p]
        qx = px + dt * nvx
        qy = py + dt * nvy
        dqx = qx - pos_build[p, 0]
        dqy = qy - pos_build[p, 1]
        if dqx * dqx + dqy * dqy > lim2:
            flags[F_REBUILD] = 1
        if fuse:
            vel[p, 0] = nvx
            vel[p, 1] = nvy
            omega[p] = om + half * tq * inv_inertia[p]
            pos[p, 0] = qx
            pos[p, 1] = qy


@njit(**KW)
def _turning(wall_spin):
    """Does any sphero-line turn? (omega is fixed during a call.)"""
    for w in range(wall_spin.shape[0]):
        if wall_spin[w, SPIN_OMEGA] != 0.0:
            return True
    return False


@njit(**KW)
def _list_stale(pos, vel, force, inv_mass, walls, pos_build, wall_build, wall_spin,
                wall_swept, params, counters):
    """Must the lists be rebuilt before the first step of a call? (The caller may have
    moved things or changed wall velocities since the last call.)"""
    if counters[C_REBUILD] != 0:
        return True
    dt = params[P_DT]
    half = 0.5 * dt
    lim2 = 0.25 * params[P_SKIN] * params[P_SKIN]
    for p in range(pos.shape[0]):
        qx = pos[p, 0] + dt * (vel[p, 0] + half * force[p, 0] * inv_mass[p]) - pos_build[p, 0]
        qy = pos[p, 1] + dt * (vel[p, 1] + half * force[p, 1] * inv_mass[p]) - pos_build[p, 1]
        if qx * qx + qy * qy > lim2:
            return True
    return _walls_moved(walls, wall_build, wall_spin, wall_swept, params)


@njit(**KW)
def _walls_moved(walls, wall_build, wall_spin, wall_swept, params):
    """Will a point of a sphero-line be more than skin/2 from where it was at the last
    build after the next drift? The centre's translation, and for a line that turns a
    bound on the rest: its points lie within half_length + |centre - pivot| of the pivot,
    so the turn since the build moves them by at most that times the angle swept."""
    dt = params[P_DT]
    lim2 = 0.25 * params[P_SKIN] * params[P_SKIN]
    moved = False
    for w in range(walls.shape[0]):
        qx = walls[w, W_X] + dt * walls[w, W_VX] - wall_build[w, 0]
        qy = walls[w, W_Y] + dt * walls[w, W_VY] - wall_build[w, 1]
        swept = wall_swept[w] + abs(wall_spin[w, SPIN_OMEGA] * dt)
        if swept == 0.0:
            if qx * qx + qy * qy > lim2:
                moved = True
        else:
            reach = walls[w, W_HALF] + math.hypot(walls[w, W_X] - wall_spin[w, SPIN_PX],
                                                  walls[w, W_Y] - wall_spin[w, SPIN_PY])
            bound = math.sqrt(qx * qx + qy * qy) + swept * reach
            if bound * bound > lim2:
                moved = True
    return moved


@njit(**KW)
def _wall_sum_part(part, wc_w, wc_buf, wall_force, wstart, bounds, counters):
    """The reactions summed per sphero-line in candidate order, in two parts for a team:
    part 0 (zeroes the sums first) the candidates of thread 0's disks, part 1 the rest.
    The bounds are read here, not by the caller: numba hoists reads that do not depend
    on the loop index out of a parallel loop's body, and would miss the rebuilds."""
    split = wstart[bounds[1, 1]]
    if part == 0:
        _wall_sum_range(0, split, True, wc_w, wc_buf, wall_force)
    else:
        _wall_sum_range(split, counters[C_CANDIDATES], False, wc_w, wc_buf, wall_force)


@njit(**KW)
def _wall_sum_range(c0, c1, reset, wc_w, wc_buf, wall_force):
    """Add the reactions of candidates c0..c1-1 to the per-sphero-line sums (zeroed
    first with `reset`)."""
    if reset:
        for w in range(wall_force.shape[0]):
            wall_force[w, 0] = 0.0
            wall_force[w, 1] = 0.0
            wall_force[w, 2] = 0.0
    for c in range(U(c0), U(c1)):
        w = U(wc_w[c])
        wall_force[w, 0] += wc_buf[c, 0]
        wall_force[w, 1] += wc_buf[c, 1]
        wall_force[w, 2] += wc_buf[c, 2]


@njit(**KW)
def _wall_sums_close(s, wall_force, wall_force_sum, status):
    """Step s done: its reactions go into the running sums for the mean."""
    for w in range(wall_force.shape[0]):
        wall_force_sum[w, 0] += wall_force[w, 0]
        wall_force_sum[w, 1] += wall_force[w, 1]
        wall_force_sum[w, 2] += wall_force[w, 2]
    status[ST_DONE] = s + 1


@njit(**KW)
def _rebuild(disks, pairs, wl, ctl):
    """neighbours.rebuild on the groups: returns OK or an overflow code."""
    p = ctl.params
    code = rebuild(disks.position, disks.radius, disks.mass, wl.walls, p[P_SKIN],
                   p[P_BRIDGE_REACH], p[P_ZETA], p[P_KN], pairs.pair_i, pairs.pair_j,
                   pairs.pair_cn, pairs.pair_ft, pairs.pair_mr, pairs.pair_fn,
                   pairs.pair_wet, pairs.istart, pairs.jstart, pairs.jpairs, pairs.old_j,
                   pairs.old_ft, pairs.old_mr, pairs.old_fn, pairs.old_wet,
                   pairs.old_istart, pairs.cell_head, pairs.cell_next, wl.wc_p, wl.wc_w,
                   wl.wstart, pairs.pos_build, wl.wall_build, ctl.counters)
    if code == OK:  # the lines' turn is counted from this build on
        for w in range(wl.wall_swept.shape[0]):
            wl.wall_swept[w] = 0.0
    return code


@njit(**KW)
def _checks_and_rebuild(disks, pairs, wl, ctl, flags):
    """What a raised flag (of `flags`, this step's four) asks at the end of a step: find
    the disk behind an error, or rebuild the lists (the caller clears the flags).
    Returns OK or the code that ends the call (status then names the disks)."""
    pos, vel, radius = disks.position, disks.velocity, disks.radius
    pair_i, pair_j, walls = pairs.pair_i, pairs.pair_j, wl.walls
    wc_p, wc_w, counters, status = wl.wc_p, wl.wc_w, ctl.counters, ctl.status
    max_overlap = ctl.params[P_MAX_OVERLAP]
    if flags[F_NOT_FINITE]:  # report the lowest index, whatever the thread count
        for p in range(pos.shape[0]):
            if not (math.isfinite(vel[p, 0]) and math.isfinite(vel[p, 1])
                    and math.isfinite(pos[p, 0]) and math.isfinite(pos[p, 1])):
                status[ST_DISK] = p
                status[ST_PARTNER] = -1
                return NOT_FINITE
    if flags[F_PAIR_OVERLAP]:
        for k in range(counters[C_PAIRS]):
            i = pair_i[k]
            j = pair_j[k]
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            ov = (radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy)) / (
                2.0 * min(radius[i], radius[j]))
            if ov > max_overlap:
                status[ST_DISK] = i
                status[ST_PARTNER] = j
                return PAIR_OVERLAP
    if flags[F_WALL_OVERLAP]:
        for c in range(counters[C_CANDIDATES]):
            p = wc_p[c]
            w = wc_w[c]
            dist, nx, ny = spheroline_contact(pos[p, 0], pos[p, 1], walls[w, W_X],
                                              walls[w, W_Y], walls[w, W_UX], walls[w, W_UY],
                                              walls[w, W_HALF])
            if radius[p] + walls[w, W_R] - dist > max_overlap * 2.0 * radius[p]:
                status[ST_DISK] = p
                status[ST_PARTNER] = w
                return WALL_OVERLAP
    if flags[F_REBUILD]:
        return _rebuild(disks, pairs, wl, ctl)
    return OK


@njit(**KW)
def _start(n_steps, drifted, disks, pairs, wl, ctl):
    """Before the first step of a call: the lists rebuilt when stale, the flags cleared,
    and the first half kick and drift (unless `drifted`: a call cut short by a list
    overflow had done them; none for a call of no steps, which only builds the lists).
    Returns OK or the rebuild's error code."""
    params, counters, flags, status = ctl
    status[ST_CODE] = OK
    status[ST_DONE] = 0
    status[ST_PARTNER] = 0
    status[ST_DRIFTED] = 0
    for f in range(flags.shape[0]):
        flags[f] = 0
    if drifted:
        stale = counters[C_REBUILD] != 0
    else:
        stale = _list_stale(disks.position, disks.velocity, disks.force, disks.inv_mass,
                            wl.walls, pairs.pos_build, wl.wall_build, wl.wall_spin,
                            wl.wall_swept, params, counters)
    if stale:
        code = _rebuild(disks, pairs, wl, ctl)
        if code != OK:
            status[ST_CODE] = code
            status[ST_DRIFTED] = 1 if drifted else 0
            return code
    if not drifted and n_steps > 0:
        _kick_drift(disks.position, disks.velocity, disks.spin, disks.force, disks.torque,
                    disks.inv_mass, disks.inv_inertia, params[P_DT])
        _drift_walls(wl.walls, wl.wall_spin, wl.wall_swept, wl.body, params[P_DT])
    return OK


@njit(**KW)
def run_steps(n_steps, drifted, disks, pairs, wl, ctl):
    """Advance n_steps on one thread (see the module docstring for the order of a step).
    disks, pairs, wl, ctl: the Disks, PairList, WallList and Control groups.
    drifted: the previous call ended on a list overflow after the next drift.
    status on return (layout.ST_*): [code, steps done, disk, partner, drifted]; drifted
    = 1 with an overflow code: the positions were already drifted into the next step."""
    pos, vel, omega, force, torque, radius, mass, inv_mass, inv_inertia, cn_wall = disks
    (pos_build, pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_buf, istart, jstart,
     jpairs, old_j, old_ft, old_mr, old_fn, old_istart, cell_head, cell_next, pair_wet,
     old_wet) = pairs
    (walls, wall_build, wc_p, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn, wall_force,
     wall_force_sum, wall_spin, wall_swept, body, wall_body, wall_wet) = wl
    params, counters, flags, status = ctl
    n = pos.shape[0]
    dt = params[P_DT]
    turning = _turning(wall_spin)
    bodies = body.shape[0] > 0
    if _start(n_steps, drifted, disks, pairs, wl, ctl) != OK:
        return
    fl = flags[:N_FLAGS]
    for s in range(n_steps):
        fuse = s + 1 < n_steps
        _zero_forces(0, n, force, torque)
        _pairs_rows(0, counters[C_PAIRS], n, pos, vel, omega, force, torque, radius, pair_i,
                    pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_wet, params, fl)
        # no stored cross pairs on one thread: an empty range (pair_i stands in for cross)
        _particles(0, n, fuse, 0, 0, pair_i, pair_i, pair_buf, pos, vel, omega, force,
                   torque, radius, mass, inv_mass, inv_inertia, cn_wall, walls, turning,
                   wall_spin, pos_build, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn,
                   wall_wet, params, fl)
        _wall_sum_range(0, counters[C_CANDIDATES], True, wc_w, wc_buf, wall_force)
        _wall_sums_close(s, wall_force, wall_force_sum, status)
        if bodies:  # their kick needs this step's reactions, the rebuild test its result
            _spring_bodies(body, wall_body, walls, wall_force, params)
        if _walls_moved(walls, wall_build, wall_spin, wall_swept, params):
            fl[F_REBUILD] = 1
        if fuse:
            _drift_walls(walls, wall_spin, wall_swept, body, dt)
        if fl[F_PAIR_OVERLAP] | fl[F_WALL_OVERLAP] | fl[F_NOT_FINITE] | fl[F_REBUILD]:
            code = _checks_and_rebuild(disks, pairs, wl, ctl, fl)
            for f in range(N_FLAGS):
                fl[f] = 0
            if code != OK:
                status[ST_CODE] = code
                status[ST_DRIFTED] = 1 if fuse else 0
                return


@njit(**KW)
def _stopped(sync):
    """Has the team been told to leave the loop? (A function, so that numba cannot hoist
    the read out of the parallel loop.)"""
    return sync[STOP] != 0


@njit(**KW)
def _team_step_end(s, fuse, team, bounds, wl, ctl, fl):
    """The serial end of step s, done by one thread of the team: the reactions on the
    sphero-lines summed, the spring-driven bodies kicked (their lines' move then tested
    for a rebuild, raising fl[F_REBUILD]) and, with `fuse`, the lines' next drift."""
    params, counters, status = ctl.params, ctl.counters, ctl.status
    if team > 1:
        _wall_sum_part(1, wl.wc_w, wl.wc_buf, wl.wall_force, wl.wstart, bounds, counters)
    _wall_sums_close(s, wl.wall_force, wl.wall_force_sum, status)
    if wl.body.shape[0] > 0:
        _spring_bodies(wl.body, wl.wall_body, wl.walls, wl.wall_force, params)
        if _walls_moved(wl.walls, wl.wall_build, wl.wall_spin, wl.wall_swept, params):
            fl[F_REBUILD] = 1
    if fuse:
        _drift_walls(wl.walls, wl.wall_spin, wl.wall_swept, wl.body, params[P_DT])


@njit(**KW)
def _team_slow_step(fuse, team, sync, cross, bounds, share, clock, disks, pairs, wl, ctl,
                    fl):
    """A step that raised a flag, done by one thread of the team: the checks and the
    rebuild, then either the team told to stop (status names the error) or, after a
    rebuild, the work planned anew."""
    end = _checks_and_rebuild(disks, pairs, wl, ctl, fl)
    if end != OK:
        ctl.status[ST_CODE] = end
        ctl.status[ST_DRIFTED] = 1 if fuse else 0
        sync[STOP] = 1
    elif fl[F_REBUILD]:
        _plan_team(team, pairs.pair_i, pairs.pair_j, pairs.istart, pairs.jstart,
                   pairs.jpairs, wl.wstart, cross, bounds, share, clock)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=FMA)
def run_steps_team(n_steps, drifted, team, sync, cross, bounds, share, clock, disks, pairs,
                   wl, ctl):
    """Advance n_steps with `team` threads in one parallel region (numba must run with
    `team` threads). Scratch: sync int64 (SYNC_SIZE,) for the barrier, cross int64 (pair
    capacity x 2,) and bounds int64 (4, team + 1) for _plan_team, share float64 (2,
    team + 1) and clock int64 (2, team) for _balance (kept across calls); ctl.flags has
    two sets of N_FLAGS, one per step parity. Same results, bit for bit, as run_steps;
    drifted and status as there. Inside the parallel loop, every read of an array that a
    called function may change (the lists, the plan) goes through a function or depends
    on the thread index: numba hoists loop-invariant reads out of a parallel loop's body
    without seeing the writes made inside calls."""
    pos, vel, omega, force, torque, radius, mass, inv_mass, inv_inertia, cn_wall = disks
    (pos_build, pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_buf, istart, jstart,
     jpairs, old_j, old_ft, old_mr, old_fn, old_istart, cell_head, cell_next, pair_wet,
     old_wet) = pairs
    (walls, wall_build, wc_p, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn, wall_force,
     wall_force_sum, wall_spin, wall_swept, body, wall_body, wall_wet) = wl
    params, counters, flags, status = ctl
    turning = _turning(wall_spin)
    bodies = body.shape[0] > 0
    for r in range(SYNC_SIZE):
        sync[r] = 0
    if _start(n_steps, drifted, disks, pairs, wl, ctl) != OK:
        return
    _plan_team(team, pair_i, pair_j, istart, jstart, jpairs, wstart, cross, bounds, share,
               clock)
    for t in prange(team):  # one iteration per thread: the team
        for s in range(n_steps):
            fuse = s + 1 < n_steps
            # the flags of step s: a thread may raise the next step's while another
            # still reads these
            fl = flags[N_FLAGS * (s % 2):N_FLAGS * (s % 2) + N_FLAGS]
            # each thread: the pairs whose second member is in [lo, hi) of row 0, the
            # disks of row 1; planned anew after each rebuild
            c0 = cycles()
            _pairs_domain(bounds[0, t], bounds[0, t + 1], bounds[2, t], bounds[2, t + 1],
                          pos, vel, omega, force, torque, radius, pair_i, pair_j, pair_cn,
                          pair_ft, pair_mr, pair_fn, pair_wet, pair_buf, istart, cross,
                          params, fl)
            c1 = cycles()
            clock[0, t] += c1 - c0
            if not barrier(sync, team):
                break
            c0 = cycles()
            _particles(bounds[1, t], bounds[1, t + 1], fuse, bounds[3, t], bounds[3, t + 1],
                       cross, pair_i, pair_buf, pos, vel, omega, force, torque, radius, mass,
                       inv_mass, inv_inertia, cn_wall, walls, turning, wall_spin,
                       pos_build, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn, wall_wet,
                       params, fl)
            c1 = cycles()
            clock[1, t] += c1 - c0
            last = t == team - 1  # does the serial work: its data are at hand
            if t == 0:
                # with spring-driven bodies the test waits for their kick (below)
                if not bodies and _walls_moved(walls, wall_build, wall_spin, wall_swept,
                                               params):
                    fl[F_REBUILD] = 1
                _wall_sum_part(0, wc_w, wc_buf, wall_force, wstart, bounds, counters)
            if not barrier(sync, team):
                break
            # these flags are written only before the barrier above and cleared only
            # after the one below: every thread reads the same and takes the same path.
            # Spring-driven bodies take the slow path every step: their kick and the
            # rebuild test that follows it are done by `last`, before the third barrier
            slow = bodies or (fl[F_PAIR_OVERLAP] | fl[F_WALL_OVERLAP] | fl[F_NOT_FINITE]
                              | fl[F_REBUILD]) != 0
            if last:  # meanwhile the others go on with the next step's pairs
                _team_step_end(s, fuse, team, bounds, wl, ctl, fl)
            if slow:
                if last:
                    _team_slow_step(fuse, team, sync, cross, bounds, share, clock, disks,
                                    pairs, wl, ctl, fl)
                if not barrier(sync, team):
                    break
                if _stopped(sync):
                    break
                if last:  # everyone has read them
                    for f in range(N_FLAGS):
                        fl[f] = 0
    if sync[TIMED_OUT] != 0:
        status[ST_CODE] = TEAM_FAILED
