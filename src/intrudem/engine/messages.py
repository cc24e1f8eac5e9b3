"""The errors that end a run: what the kernel's status names (the code, the disk and its
partner), said in one line with the step, the time and the probable cause."""
from __future__ import annotations

import numpy as np

from ..errors import SimulationError
from ..kernels import step as kstep
from ..kernels.layout import P_MAX_OVERLAP, ST_DISK, ST_PARTNER
from .state import EngineState

CAUSE = ("probable cause: the time step is too large for the stiffness (reduce dt), or "
         "k_n is too soft for the load (raise k_n)")


def blowup(code: int, status: np.ndarray, state: EngineState, threads: int) -> SimulationError:
    """The error for a kernel's error `code` (kernels/step.py NOT_FINITE, PAIR_OVERLAP,
    WALL_OVERLAP, TEAM_FAILED), status (N_STATUS,) naming the disks."""
    p, other = int(status[ST_DISK]), int(status[ST_PARTNER])
    where = f"step {state.step} (t = {state.time:.6g} s)"
    limit = 100 * float(state.params[P_MAX_OVERLAP])
    if code == kstep.TEAM_FAILED:
        return SimulationError(f"{where}: the {threads} threads did not all start (numba "
                               "gave the parallel region fewer threads); use threads = 1")
    if code == kstep.NOT_FINITE:
        return SimulationError(f"{where}: disk {p} has a non-finite position or velocity; "
                               f"{CAUSE}")
    if code == kstep.PAIR_OVERLAP:
        return SimulationError(f"{where}: disks {p} and {other} overlap by more than "
                               f"{limit:g} % of a diameter; {CAUSE}")
    return SimulationError(f"{where}: disk {p} overlaps sphero-line "
                           f"{state.wall_names[other]!r} by more than {limit:g} % of its "
                           f"diameter; {CAUSE}")
