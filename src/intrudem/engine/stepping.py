"""Steps of an EngineState: n steps as one jitted kernel call, or several where a list
overflows (the lists are regrown and the call goes on where it stopped, bit for bit) or
where the driven lines' velocities are sampled again (a motion chunk ends); the forces
of the initial state; the means of the loads started afresh; a change of the law."""
from __future__ import annotations

from ..kernels import neighbours
from ..kernels.layout import (B_SUM_X, B_SUM_Y, C_NEEDED, C_PAIRS, C_REBUILD, P_DT, ST_CODE,
                              ST_DONE, ST_DRIFTED)
from .build import checked_time_step
from .messages import blowup
from .motions import Motions, restart_chunks
from .state import ContactLaw, EngineState
from .team import Team
from .workspace import Workspace


def advance(state: EngineState, work: Workspace, team: Team, n_steps: int):
    """n_steps steps: one kernel call, or more when the lists overflow (regrown to 1.5
    times the size needed). An error of the kernel raises a SimulationError."""
    remaining = n_steps
    drifted = False  # a call ended by a list overflow had begun the next step
    while True:
        team.call(remaining, drifted, work.groups(state), work.cross)
        status = work.status
        drifted = bool(status[ST_DRIFTED])
        code, done = int(status[ST_CODE]), int(status[ST_DONE])
        state.step += done
        state.steps_in_mean += done
        remaining -= done
        if code == neighbours.OK:
            return
        if code == neighbours.PAIR_OVERFLOW:
            work.grow_pairs(state, int(1.5 * state.counters[C_NEEDED]) + 64,
                            keep=int(state.counters[C_PAIRS]))
            state.counters[C_REBUILD] = 1
        elif code == neighbours.WALL_OVERFLOW:
            work.grow_candidates(state, int(1.5 * state.counters[C_NEEDED]) + 64)
            state.counters[C_REBUILD] = 1
        else:
            raise blowup(code, status, state, team.threads)


def run_chunks(state: EngineState, work: Workspace, team: Team, motions: Motions,
               n_steps: int, keep_mean: bool = False):
    """n_steps steps, one kernel call per motion chunk (only where something is
    driven); the means of the loads over them (keep_mean: also over the steps before,
    since the last clear_means)."""
    if not keep_mean:
        clear_means(state)
    remaining = int(n_steps)
    while remaining > 0:
        motions.set_velocities(state)
        n = motions.steps_in_chunk(state, remaining)
        advance(state, work, team, n)
        remaining -= n
    motions.set_velocities(state)


def change_law(state: EngineState, work: Workspace, law: ContactLaw, *,
               dt: float | None, dt_fraction: float | None, force_dt: bool):
    """A new contact law and time step (dt [s] or a fraction of dt_c), every contact
    history kept; time keeps its value, the motion chunks restart from the current
    step."""
    restart_chunks(state)
    state.dt = checked_time_step(float(work["mass"].min()), law, dt, dt_fraction, force_dt)
    work.set_law(state, law)
    state.counters[C_REBUILD] = 1  # the rebuild recomputes the pair damping coefficients


def evaluate_initial_forces(state: EngineState, work: Workspace, team: Team):
    """The forces of the initial state, so that the first half kick uses them: one step
    with dt = 0 leaves positions, velocities and histories as they are."""
    state.params[P_DT] = 0.0
    try:
        advance(state, work, team, 1)
    finally:
        state.params[P_DT] = state.dt
    state.step -= 1
    clear_means(state)
    state.counters[C_REBUILD] = 1  # rebuild with the real dt's prediction on the next call


def clear_means(state: EngineState):
    """Start the means of the loads (and of the spring forces) afresh."""
    state.wall_force_sum[:] = 0.0
    state.body[:, B_SUM_X:B_SUM_Y + 1] = 0.0
    state.steps_in_mean = 0
