"""The n-step velocity-Verlet loop (MODEL.md section 5), one jitted call between records.

Order inside a step: half kick and drift of the disks, drift of the sphero-lines, disk-disk
forces, disk-sphero-line forces with gravity and the second half kick, reactions on the
sphero-lines, error checks, and a rebuild of the lists when the positions of the *next*
force evaluation would be more than skin/2 from those of the last build (the prediction
uses the exact arithmetic of the next drift, so the criterion is never late).

With `gathered=False` (one thread) pair forces are accumulated directly; with
`gathered=True` (several threads) they are stored per pair and gathered per particle in
increasing pair order, which is the serial order, so results are bit-identical for any
thread count.
"""
import math

from numba import njit, prange

from .contact import FMA, contact_law, spheroline_contact
from .neighbours import OK, rebuild

# rows of `params`
P_DT, P_GX, P_GY, P_KN, P_KT, P_MU, P_KR, P_MU_ROLL, P_ZETA, P_SKIN, P_MAX_OVERLAP = range(11)
N_PARAMS = 11
# status codes beyond those of neighbours.rebuild
NOT_FINITE = 3
PAIR_OVERLAP = 4
WALL_OVERLAP = 5


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def _pair_force(k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr,
                kn, kt, mu, kr, mu_roll, dt, max_overlap):
    """Force on i from j for pair k: (active, fx, fy, torque_i, torque_j, fn, ft, mr,
    excessive), excessive when the overlap exceeds max_overlap times the smaller diameter."""
    i = pair_i[k]
    j = pair_j[k]
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    ri = radius[i]
    rj = radius[j]
    rsum = ri + rj
    r2 = dx * dx + dy * dy
    if r2 >= rsum * rsum:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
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
    return True, fx, fy, mr - ai * ft, -mr - aj * ft, fn, ft, mr, excessive


@njit(cache=True, parallel=True, error_model="numpy", fastmath=FMA)
def run_steps(n_steps, gathered, pos, vel, omega, force, torque, radius, mass, inv_mass,
         inv_inertia, cn_wall, walls, pos_build, wall_build,
         pair_i, pair_j, pair_cn, pair_ft, pair_mr, pair_fn, pair_buf, pair_active,
         istart, jstart, jpairs, old_j, old_ft, old_mr, old_fn, old_istart,
         cell_head, cell_next, wc_p, wc_w, wstart, wc_buf, wall_ft, wall_mr, wall_fn,
         wall_force, wall_force_sum, params, counters, flags, status):
    """Advance n_steps (see the module docstring for the order of a step).

    gathered=False: direct accumulation, for one thread; True: per-pair store and gather,
    for several threads. Both sum each particle's forces in the same order.
    status on return: [code, steps done, particle, partner]."""
    dt = params[P_DT]
    half = 0.5 * dt
    gx = params[P_GX]
    gy = params[P_GY]
    kn = params[P_KN]
    kt = params[P_KT]
    mu = params[P_MU]
    kr = params[P_KR]
    mu_roll = params[P_MU_ROLL]
    zeta = params[P_ZETA]
    skin = params[P_SKIN]
    max_overlap = params[P_MAX_OVERLAP]
    lim2 = 0.25 * skin * skin
    n = pos.shape[0]
    nw = walls.shape[0]
    status[0] = OK
    status[1] = 0

    # the caller may have moved things or changed wall velocities since the last call
    stale = counters[2] != 0
    if not stale:
        for p in range(n):
            qx = pos[p, 0] + dt * (vel[p, 0] + half * force[p, 0] * inv_mass[p]) - pos_build[p, 0]
            qy = pos[p, 1] + dt * (vel[p, 1] + half * force[p, 1] * inv_mass[p]) - pos_build[p, 1]
            if qx * qx + qy * qy > lim2:
                stale = True
                break
        for w in range(nw):
            qx = walls[w, 0] + dt * walls[w, 6] - wall_build[w, 0]
            qy = walls[w, 1] + dt * walls[w, 7] - wall_build[w, 1]
            if qx * qx + qy * qy > lim2:
                stale = True
    if stale:
        code = rebuild(pos, radius, mass, walls, skin, zeta, kn, pair_i, pair_j, pair_cn,
                       pair_ft, pair_mr, pair_fn, istart, jstart, jpairs, old_j, old_ft,
                       old_mr, old_fn, old_istart, cell_head, cell_next, wc_p, wc_w, wstart,
                       pos_build, wall_build, counters)
        if code != OK:
            status[0] = code
            return

    for s in range(n_steps):
        for p in prange(n):
            vel[p, 0] += half * force[p, 0] * inv_mass[p]
            vel[p, 1] += half * force[p, 1] * inv_mass[p]
            omega[p] += half * torque[p] * inv_inertia[p]
            pos[p, 0] += dt * vel[p, 0]
            pos[p, 1] += dt * vel[p, 1]
        for w in range(nw):
            walls[w, 0] += dt * walls[w, 6]
            walls[w, 1] += dt * walls[w, 7]
        for f in range(4):
            flags[f] = 0
        npairs = counters[0]

        if not gathered:
            for p in range(n):
                force[p, 0] = 0.0
                force[p, 1] = 0.0
                torque[p] = 0.0
            for k in range(npairs):
                active, fx, fy, ti, tj, fn, ft, mr, ov = _pair_force(
                    k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr,
                    kn, kt, mu, kr, mu_roll, dt, max_overlap)
                pair_ft[k] = ft
                pair_mr[k] = mr
                pair_fn[k] = fn
                if active:
                    i = pair_i[k]
                    j = pair_j[k]
                    force[i, 0] += fx
                    force[i, 1] += fy
                    torque[i] += ti
                    force[j, 0] -= fx
                    force[j, 1] -= fy
                    torque[j] += tj
                    if ov:
                        flags[0] = 1
        else:
            for k in prange(npairs):
                active, fx, fy, ti, tj, fn, ft, mr, ov = _pair_force(
                    k, pos, vel, omega, radius, pair_i, pair_j, pair_cn, pair_ft, pair_mr,
                    kn, kt, mu, kr, mu_roll, dt, max_overlap)
                pair_ft[k] = ft
                pair_mr[k] = mr
                pair_fn[k] = fn
                pair_active[k] = active
                pair_buf[k, 0] = fx
                pair_buf[k, 1] = fy
                pair_buf[k, 2] = ti
                pair_buf[k, 3] = tj
                if ov:
                    flags[0] = 1

        for p in prange(n):
            if gathered:  # same summation order as the serial loop: increasing pair index
                fx = 0.0
                fy = 0.0
                tq = 0.0
                a = istart[p]
                a1 = istart[p + 1]
                b = jstart[p]
                b1 = jstart[p + 1]
                while a < a1 or b < b1:
                    if b >= b1 or (a < a1 and a < jpairs[b]):
                        if pair_active[a]:
                            fx += pair_buf[a, 0]
                            fy += pair_buf[a, 1]
                            tq += pair_buf[a, 2]
                        a += 1
                    else:
                        k = jpairs[b]
                        if pair_active[k]:
                            fx -= pair_buf[k, 0]
                            fy -= pair_buf[k, 1]
                            tq += pair_buf[k, 3]
                        b += 1
            else:
                fx = force[p, 0]
                fy = force[p, 1]
                tq = torque[p]
            px = pos[p, 0]
            py = pos[p, 1]
            vx = vel[p, 0]
            vy = vel[p, 1]
            om = omega[p]
            ri = radius[p]
            for c in range(wstart[p], wstart[p + 1]):
                w = wc_w[c]
                dist, nx, ny = spheroline_contact(px, py, walls[w, 0], walls[w, 1],
                                                  walls[w, 2], walls[w, 3], walls[w, 4])
                overlap = dist - (ri + walls[w, 5])
                if overlap >= 0.0:
                    wall_ft[p, w] = 0.0
                    wall_mr[p, w] = 0.0
                    wall_fn[p, w] = 0.0
                    wc_buf[c, 0] = 0.0
                    wc_buf[c, 1] = 0.0
                    wc_buf[c, 2] = 0.0
                    continue
                arm = ri + 0.5 * overlap
                dvx = vx - walls[w, 6]
                dvy = vy - walls[w, 7]
                vn = dvx * nx + dvy * ny
                vt = dvy * nx - dvx * ny - arm * om
                fn, ft, mr = contact_law(overlap, vn, vt, om, wall_ft[p, w], wall_mr[p, w],
                                         kn, cn_wall[p], kt, mu, kr, mu_roll, dt)
                wall_ft[p, w] = ft
                wall_mr[p, w] = mr
                wall_fn[p, w] = fn
                cfx = fn * nx - ft * ny
                cfy = fn * ny + ft * nx
                fx += cfx
                fy += cfy
                tq += mr - arm * ft
                # reaction on the sphero-line; its torque is about the line's centre
                lx = px - arm * nx - walls[w, 0]
                ly = py - arm * ny - walls[w, 1]
                wc_buf[c, 0] = -cfx
                wc_buf[c, 1] = -cfy
                wc_buf[c, 2] = -(lx * cfy - ly * cfx) - mr
                if -overlap > max_overlap * 2.0 * ri:
                    flags[1] = 1
            m = mass[p]
            fx += m * gx
            fy += m * gy
            force[p, 0] = fx
            force[p, 1] = fy
            torque[p] = tq
            vx += half * fx * inv_mass[p]
            vy += half * fy * inv_mass[p]
            vel[p, 0] = vx
            vel[p, 1] = vy
            omega[p] = om + half * tq * inv_inertia[p]
            if not math.isfinite(vx + vy + px + py):  # a NaN or inf anywhere spoils the sum
                flags[2] = 1
            qx = px + dt * (vx + half * fx * inv_mass[p]) - pos_build[p, 0]
            qy = py + dt * (vy + half * fy * inv_mass[p]) - pos_build[p, 1]
            if qx * qx + qy * qy > lim2:
                flags[3] = 1

        for w in range(nw):
            wall_force[w, 0] = 0.0
            wall_force[w, 1] = 0.0
            wall_force[w, 2] = 0.0
        for c in range(counters[1]):
            w = wc_w[c]
            wall_force[w, 0] += wc_buf[c, 0]
            wall_force[w, 1] += wc_buf[c, 1]
            wall_force[w, 2] += wc_buf[c, 2]
        for w in range(nw):
            wall_force_sum[w, 0] += wall_force[w, 0]
            wall_force_sum[w, 1] += wall_force[w, 1]
            wall_force_sum[w, 2] += wall_force[w, 2]
        status[1] = s + 1

        if flags[2]:  # report the lowest index, whatever the thread count
            for p in range(n):
                if not (math.isfinite(vel[p, 0]) and math.isfinite(vel[p, 1])
                        and math.isfinite(pos[p, 0]) and math.isfinite(pos[p, 1])):
                    status[0] = NOT_FINITE
                    status[2] = p
                    status[3] = -1
                    return
        if flags[0]:
            for k in range(npairs):
                i = pair_i[k]
                j = pair_j[k]
                dx = pos[i, 0] - pos[j, 0]
                dy = pos[i, 1] - pos[j, 1]
                ov = (radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy)) / (
                    2.0 * min(radius[i], radius[j]))
                if ov > max_overlap:
                    status[0] = PAIR_OVERLAP
                    status[2] = i
                    status[3] = j
                    return
        if flags[1]:
            for c in range(counters[1]):
                p = wc_p[c]
                w = wc_w[c]
                dist, nx, ny = spheroline_contact(pos[p, 0], pos[p, 1], walls[w, 0],
                                                  walls[w, 1], walls[w, 2], walls[w, 3],
                                                  walls[w, 4])
                if radius[p] + walls[w, 5] - dist > max_overlap * 2.0 * radius[p]:
                    status[0] = WALL_OVERLAP
                    status[2] = p
                    status[3] = w
                    return

        moved = flags[3] != 0
        for w in range(nw):
            qx = walls[w, 0] + dt * walls[w, 6] - wall_build[w, 0]
            qy = walls[w, 1] + dt * walls[w, 7] - wall_build[w, 1]
            if qx * qx + qy * qy > lim2:
                moved = True
        if moved:
            code = rebuild(pos, radius, mass, walls, skin, zeta, kn, pair_i, pair_j, pair_cn,
                           pair_ft, pair_mr, pair_fn, istart, jstart, jpairs, old_j, old_ft,
                           old_mr, old_fn, old_istart, cell_head, cell_next, wc_p, wc_w,
                           wstart, pos_build, wall_build, counters)
            if code != OK:
                status[0] = code
                return
