"""Contact law and sphero-line geometry for 2D disks (docs/model.md: Contact geometry,
Contact law, Sphero-lines).

Only arrays and scalars come in; nothing of intrudem outside kernels/ is imported here.
"""
import math

from numba import njit

from .layout import W_HALF, W_R, W_UX, W_UY, W_X, W_Y

# Fused multiply-add only: no reassociation, NaN and inf keep their meaning, and the
# same expression rounds the same way in every caller (results stay bit-reproducible).
FMA = {"contract"}


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def contact_law(overlap, vn, vt, dw, ft_old, mr_old, kn, cn, kt, mu, kr, mu_roll, dt):
    """Forces of one contact from its kinematics and history.

    overlap [m] (<= 0 in contact), vn, vt [m/s] normal and tangential relative velocity
    at the contact point, dw [rad/s] relative spin, ft_old [N/m] and mr_old [N] stored
    tangential force and rolling moment. Returns (F_n [N/m] >= 0, F_t [N/m], M_r [N]).
    """
    fn = max(-kn * overlap - cn * vn, 0.0)  # never attractive: the dashpot may not pull
    lim = mu * fn
    ft = min(max(ft_old - kt * vt * dt, -lim), lim)  # min/max: no mispredicted branches
    lim = mu_roll * fn
    mr = min(max(mr_old - kr * dw * dt, -lim), lim)
    return fn, ft, mr


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def spheroline_contact(px, py, cx, cy, ux, uy, half_length):
    """Distance from a point to a segment and the normal pointing from it to the point.

    Segment: centre (cx, cy) [m], unit axis (ux, uy), half length [m] (caps excluded).
    Returns (distance [m], nx, ny). The flat side's normal is +-v, v = u rotated +90 deg;
    beyond the ends the normal is along the branch from the nearer end (the cap).
    """
    rx = px - cx
    ry = py - cy
    s = rx * ux + ry * uy
    if s <= -half_length or s >= half_length:
        if s <= -half_length:
            ex = cx - half_length * ux
            ey = cy - half_length * uy
        else:
            ex = cx + half_length * ux
            ey = cy + half_length * uy
        bx = px - ex
        by = py - ey
        dist = math.sqrt(bx * bx + by * by)
        if dist > 0.0:
            return dist, bx / dist, by / dist
        return 0.0, -uy, ux
    h = -rx * uy + ry * ux  # CO . v with v = (-uy, ux)
    if h >= 0.0:
        return h, -uy, ux
    return -h, uy, -ux


@njit(cache=True)
def wall_geometry(pos, radius, walls, wc_p, wc_w, overlap, normal):
    """Overlap (C,) [m] (< 0 when touching) and unit normal (C, 2) of each disk-sphero-line
    candidate c = (wc_p[c], wc_w[c]), by the geometry the stepping uses."""
    for c in range(wc_p.shape[0]):
        p = wc_p[c]
        w = wc_w[c]
        dist, nx, ny = spheroline_contact(pos[p, 0], pos[p, 1], walls[w, W_X],
                                          walls[w, W_Y], walls[w, W_UX], walls[w, W_UY],
                                          walls[w, W_HALF])
        overlap[c] = dist - (radius[p] + walls[w, W_R])
        normal[c, 0] = nx
        normal[c, 1] = ny
