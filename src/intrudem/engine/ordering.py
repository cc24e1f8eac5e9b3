"""Renumbering the disks of an EngineState by height, keeping every contact and its
history (Simulation.sort_spatially)."""
from __future__ import annotations

import numpy as np

from ..kernels.layout import C_PAIRS, C_REBUILD
from .state import EngineState
from .workspace import Workspace

# the state's arrays with a row per disk
PER_DISK = ("position", "velocity", "spin", "diameter", "force", "torque", "pos_build",
            "wall_ft", "wall_mr", "wall_fn", "wall_wet")


def sort_spatially(state: EngineState, work: Workspace) -> np.ndarray:
    """Renumber the disks by height, then x: each disk's rows move with it and the pair
    list is renumbered and sorted again; the lists are to be rebuilt (the flag is set).
    Returns the order: new disk k is old disk order[k].

    Neighbours then have close indices: the pair list walks memory in order, and the
    index ranges of a thread team are horizontal bands with few pairs across them (a
    hopper-filled bed otherwise mixes its indices: 13 % of the pairs crossed the middle
    of the 1600-disk bed, 1.5 % once sorted). Results stay those of the same physics,
    not the same bits (sums run in another order)."""
    st = state
    n = len(st.diameter)
    order = np.lexsort((st.position[:, 0], st.position[:, 1]))
    new_index = np.empty(n, np.int64)
    new_index[order] = np.arange(n)
    for name in PER_DISK:
        setattr(st, name, np.ascontiguousarray(getattr(st, name)[order]))
    work.renumber(order)
    # the pair list, renumbered and sorted again by (i, j) with i < j; swapping a
    # pair turns its normal and tangent around: F_t keeps its value, M_r (on i)
    # changes sign
    k = int(st.counters[C_PAIRS])
    i, j = new_index[st.pair_i[:k]], new_index[st.pair_j[:k]]
    ft, mr, fn = st.pair_ft[:k].copy(), st.pair_mr[:k].copy(), st.pair_fn[:k].copy()
    wet = st.pair_wet[:k].copy()
    swap = i > j
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    mr = np.where(swap, -mr, mr)
    rows = np.lexsort((j, i))
    st.pair_i[:k], st.pair_j[:k] = i[rows], j[rows]
    st.pair_ft[:k], st.pair_mr[:k], st.pair_fn[:k] = ft[rows], mr[rows], fn[rows]
    st.pair_wet[:k] = wet[rows]
    st.istart[:] = np.searchsorted(st.pair_i[:k], np.arange(n + 1))
    st.counters[C_REBUILD] = 1
    return order
