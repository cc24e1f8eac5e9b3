"""What follows from an EngineState, and the kernels' scratch.

The per-disk arrays derived from the state (radius [m], mass [kg/m], their inverses,
the disk-sphero-line damping [N s/m^2]), the buffers of the rebuild and of the thread
team, sized to the lists' capacities and regrown with them, and the kernel's argument
groups (kernels/step.py Disks, PairList, WallList, Control) filled by name. None of it
is state: it is made again from the state on `Simulation.from_state`.
"""
from __future__ import annotations

import numpy as np

from ..kernels import step as kstep
from ..kernels.layout import (N_FLAGS, N_STATUS, P_DT, P_KN, P_KR, P_KT, P_MU, P_MU_ROLL,
                              P_ZETA)
from .state import STATE_ARRAYS, ContactLaw, EngineState, disk_inertia, disk_mass

PAIR_ARRAYS = ("pair_i", "pair_j", "pair_cn", "pair_ft", "pair_mr", "pair_fn", "pair_wet")
DERIVED = ("radius", "mass", "inv_mass", "inv_inertia", "cn_wall")  # (N,) each


class Workspace:
    """The derived arrays and the scratch of the kernels for `state`, by the names of
    the kernel groups in `arrays`; `cross` (2 x pair capacity,) int64 is the team's
    list of the pairs across its domains."""

    def __init__(self, state: EngineState):
        mass = disk_mass(state.diameter, state.density)
        n = len(mass)
        self.arrays = {"radius": 0.5 * state.diameter, "mass": mass, "inv_mass": 1.0 / mass,
                       "inv_inertia": 1.0 / disk_inertia(mass, state.diameter),
                       "cn_wall": np.zeros(n),  # set with the law (set_law)
                       "cell_head": np.zeros(4 * n + 64, np.int64),
                       "cell_next": np.zeros(n, np.int64),
                       # one set per step parity: a team raises the next step's while
                       # it reads these
                       "flags": np.zeros(2 * N_FLAGS, np.int64),
                       "status": np.zeros(N_STATUS, np.int64)}
        self.fit_lists(state)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    @property
    def status(self) -> np.ndarray:
        """(N_STATUS,) int64: what the last kernel call returned (layout.ST_*)."""
        return self.arrays["status"]

    def fit_lists(self, state: EngineState):
        """The scratch sized to the capacities of the state's lists."""
        cap = state.pair_i.shape[0]
        a = self.arrays
        a["pair_buf"] = np.zeros((cap, 3))  # a team's pairs across domains: fx, fy, torque_i
        a["old_j"] = np.zeros(cap, np.int64)
        a["old_ft"] = np.zeros(cap)
        a["old_mr"] = np.zeros(cap)
        a["old_fn"] = np.zeros(cap)
        a["old_wet"] = np.zeros(cap, np.uint8)
        a["old_istart"] = np.zeros(state.istart.shape[0], np.int64)
        a["wc_buf"] = np.zeros((state.wc_p.shape[0], 3))
        self.cross = np.zeros(2 * cap, np.int64)

    def grow_pairs(self, state: EngineState, cap: int, keep: int):
        """The pair list's capacity `cap`, its first `keep` entries kept."""
        for name in PAIR_ARRAYS:
            old = getattr(state, name)
            new = np.zeros(cap, old.dtype)
            new[:keep] = old[:keep]
            setattr(state, name, new)
        state.jpairs = np.zeros(cap, np.int64)
        self.fit_lists(state)

    def grow_candidates(self, state: EngineState, cap: int):
        """The disk-sphero-line list's capacity `cap` (rebuilt before it is read)."""
        state.wc_p = np.zeros(cap, np.int64)
        state.wc_w = np.zeros(cap, np.int64)
        self.fit_lists(state)

    def set_law(self, state: EngineState, law: ContactLaw):
        """`law` and the state's time step into the kernel parameters; the disks' damping
        against a sphero-line (of infinite mass), c_n = 2 zeta sqrt(k_n m)."""
        state.law = law
        p = state.params
        p[P_DT] = state.dt
        p[P_KN] = law.kn
        p[P_KT] = law.kt
        p[P_MU] = law.mu
        p[P_KR] = law.kr
        p[P_MU_ROLL] = law.mu_roll
        p[P_ZETA] = law.zeta
        self.arrays["cn_wall"][:] = 2.0 * law.zeta * np.sqrt(law.kn * self.arrays["mass"])

    def renumber(self, order: np.ndarray):
        """The derived arrays in the disks' new order (new disk k is old disk order[k])."""
        for name in DERIVED:
            self.arrays[name] = np.ascontiguousarray(self.arrays[name][order])

    def groups(self, state: EngineState) -> tuple:
        """The kernel's array groups, filled by name from the state, then from here."""
        a = self.arrays
        return tuple(group(*(getattr(state, name) if name in STATE_ARRAYS else a[name]
                             for name in group._fields))
                     for group in (kstep.Disks, kstep.PairList, kstep.WallList, kstep.Control))
