"""What a Simulation reports, read from an EngineState and its Workspace: energies per
metre of depth [J/m], the contact table, the loads on the sphero-lines and bodies, the
bodies' poses and velocities. Nothing here changes the state."""
from __future__ import annotations

import math

import numpy as np

from ..kernels.contact import wall_geometry
from ..kernels.layout import (B_VX, B_VY, B_X, B_Y, C_CANDIDATES, C_PAIRS, P_GX, P_GY,
                              SPIN_OMEGA, SPIN_PX, SPIN_PY, W_UX, W_UY, W_VX, W_VY, W_X,
                              W_Y)
from .names import body_lines
from .state import ContactLaw, Contacts, EngineState
from .trajectories import pose
from .workspace import Workspace


def kinetic_energy(state: EngineState, work: Workspace) -> float:
    """Translational plus rotational kinetic energy [J/m]."""
    v2 = np.einsum("ij,ij->i", state.velocity, state.velocity)
    return float(0.5 * np.sum(work["mass"] * v2)
                 + 0.5 * np.sum(state.spin ** 2 / work["inv_inertia"]))


def potential_energy(state: EngineState, work: Workspace) -> float:
    """Gravitational potential energy of the disks, -sum m g.r [J/m] (zero at the
    origin)."""
    gx, gy = float(state.params[P_GX]), float(state.params[P_GY])
    pos = state.position
    return float(-np.sum(work["mass"] * (gx * pos[:, 0] + gy * pos[:, 1])))


def contacts(state: EngineState, work: Workspace) -> Contacts:
    """All touching pairs (disk-disk, then disk-sphero-line) of the state."""
    st, radius = state, work["radius"]
    npairs = int(st.counters[C_PAIRS])
    i = st.pair_i[:npairs]
    j = st.pair_j[:npairs]
    branch = st.position[i] - st.position[j]
    dist = np.hypot(branch[:, 0], branch[:, 1])
    overlap = dist - radius[i] - radius[j]
    touch = overlap < 0
    i, j, dist, overlap = i[touch], j[touch], dist[touch], overlap[touch]
    branch = branch[touch]
    normal = branch / dist[:, None]
    point = st.position[i] - (radius[i] + 0.5 * overlap)[:, None] * normal
    sel = np.nonzero(touch)[0]
    fn, ft, mr = st.pair_fn[sel], st.pair_ft[sel], st.pair_mr[sel]

    nwc = int(st.counters[C_CANDIDATES])
    wp, ww = st.wc_p[:nwc], st.wc_w[:nwc]
    wn = np.zeros((nwc, 2))
    wov = np.zeros(nwc)
    wall_geometry(st.position, radius, st.walls, wp, ww, wov, wn)
    wt = wov < 0
    wp, ww, wn, wov = wp[wt], ww[wt], wn[wt], wov[wt]
    wpoint = st.position[wp] - (radius[wp] + 0.5 * wov)[:, None] * wn

    law = st.law
    fn_all = np.concatenate([fn, st.wall_fn[wp, ww]])
    ft_all = np.concatenate([ft, st.wall_ft[wp, ww]])
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_star = np.where(fn_all > 0, ft_all / (law.mu * fn_all), 0.0)
    if law.mu == 0:
        mu_star = np.zeros_like(fn_all)
    return Contacts(
        i=np.concatenate([i, wp]), j=np.concatenate([j, -1 - ww]),
        point=np.concatenate([point, wpoint]), normal=np.concatenate([normal, wn]),
        overlap=np.concatenate([overlap, wov]), normal_force=fn_all,
        tangential_force=ft_all,
        rolling_moment=np.concatenate([mr, st.wall_mr[wp, ww]]), mu_star=mu_star,
        wall_names=list(st.wall_names))


def elastic_energy(law: ContactLaw, c: Contacts) -> float:
    """Energy stored in the normal, tangential and rolling springs of contacts c [J/m]."""
    e = 0.5 * law.kn * np.sum(c.overlap ** 2)
    if law.kt > 0:
        e += 0.5 * np.sum(c.tangential_force ** 2) / law.kt
    if law.kr > 0:
        e += 0.5 * np.sum(c.rolling_moment ** 2) / law.kr
    return float(e)


def mean_load(state: EngineState, w) -> np.ndarray:
    """The loads (F_x [N/m], F_y [N/m], torque [N]) of rows w of wall_force, averaged
    over the steps of the mean."""
    return state.wall_force_sum[w] / max(state.steps_in_mean, 1)


def body_pose(state: EngineState, name: str, bodies: dict) -> np.ndarray:
    """(x [m], y [m], angle [rad]) of body `name`'s reference point now; bodies: the
    driven ones (Motions.bodies). A driven body's from its motion (the angle its turn
    since the start, unwrapped), a spring-driven one's from its integration (angle 0: it
    does not turn). Any other has no reference point of its own: a turning line's pivot,
    a still line's centre, the mean of several lines' centres, with the first line's
    axis angle (drive the body, even with a still motion, to have its own)."""
    if name in bodies:
        return np.array(pose(bodies[name][1], state.time))
    idx = body_lines(state, name)
    if state.wall_body[idx[0]] != 0:  # it does not turn: its angle stays 0
        ref = state.body[state.wall_body[idx[0]] - 1, B_X:B_Y + 1]
        return np.array([ref[0], ref[1], 0.0])
    if state.wall_spin[idx[0], SPIN_OMEGA] != 0.0:  # a turning line: its pivot
        ref = state.wall_spin[idx[0], SPIN_PX:SPIN_PY + 1]
    elif len(idx) > 1:
        ref = state.walls[idx, W_X:W_Y + 1].mean(axis=0)
    else:
        ref = state.walls[idx[0], W_X:W_Y + 1]
    u = state.walls[idx[0], W_UX:W_UY + 1]
    return np.array([ref[0], ref[1], math.atan2(u[1], u[0])])


def body_load(state: EngineState, name: str, bodies: dict, mean: bool = True) -> np.ndarray:
    """(F_x [N/m], F_y [N/m], torque [N] about the reference point) of the disks on body
    `name`: the mean over the steps of the mean, or at the last step. A mean's torque
    takes each line's lever arm now: exact for a body that does not turn or whose lines
    are centred on the reference, otherwise off by about (lever arm) x omega x (the
    call's duration) relative."""
    idx = body_lines(state, name)
    f = mean_load(state, idx) if mean else state.wall_force[idx]
    arm = state.walls[idx, W_X:W_Y + 1] - body_pose(state, name, bodies)[:2]
    torque = f[:, 2].sum() + (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0]).sum()
    return np.array([f[:, 0].sum(), f[:, 1].sum(), torque])


def body_velocity(state: EngineState, name: str) -> np.ndarray:
    """(v_x, v_y) [m/s] of body `name`'s reference point and omega [rad/s]."""
    w = body_lines(state, name)[0]
    if state.wall_body[w] != 0:
        v = state.body[state.wall_body[w] - 1, B_VX:B_VY + 1]
    else:
        v = state.walls[w, W_VX:W_VY + 1]
    return np.array([v[0], v[1], state.wall_spin[w, SPIN_OMEGA]])
