"""Simulation: disks, sphero-lines and a contact law, advanced by jitted n-step calls.

A Simulation owns an EngineState (state.py: all a run needs to continue bit for bit)
and the collaborators acting on it: the Workspace (workspace.py: derived arrays and the
kernels' scratch), the Team (team.py: the threads of the kernel calls) and the
prescribed Motions (motions.py); stepping.py, springs.py, observables.py and
ordering.py are functions of the state. `run(n)` splits n steps only where a driven
sphero-line's velocity is resampled (every `motion_chunk` steps, at fixed multiples of
the global step count), so a run split into several calls is bit-identical to one
call. Each call of the kernel (kernels/step.py) is one jitted loop over its steps. The
model is docs/model.md.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from ..errors import IntrudemError, check_positive
from ..kernels import step as kstep
from ..kernels.layout import W_UX, W_UY, W_VX, W_VY, W_X, W_Y
from . import bridges as wet, observables as obs, ordering, springs
from .build import initial_state
from .motions import Motions, Trajectory
from .names import body_names, wall_index
from .state import ContactLaw, Contacts, EngineState, Particles, SpheroLine, critical_time_step
from .stepping import advance, change_law, evaluate_initial_forces, run_chunks
from .team import Team, ThreadChooser, checked_threads
from .workspace import Workspace

__all__ = ["Simulation", "ThreadChooser", "Trajectory"]


class _StateArray:
    """A disk array of Simulation.state read as the state's own array (writes go into
    the state) and set in place."""

    def __init__(self, doc: str):
        self.__doc__ = doc

    def __set_name__(self, owner, name: str):
        self.name = name

    def __get__(self, sim, owner=None):
        return self if sim is None else getattr(sim.state, self.name)

    def __set__(self, sim, value):
        getattr(sim.state, self.name)[...] = value


class Simulation:
    """A 2D DEM system of disks and sphero-lines.

    particles: the disks; walls: sphero-lines (fixed unless named in `motions`); law: the
    contact law; dt [s] or dt_fraction of dt_c = sqrt(m_min/k_n) (one of the two);
    gravity [m/s^2]; skin [m] of the Verlet lists (default 0.1 mean diameter);
    threads: 1 for the serial kernel, more for numba threads (same results bit for bit);
    motions: {wall name: trajectory(t) -> centre (x, y) [m]}; rigid bodies of several
    lines are driven with `drive_body`, spring-driven ones set up with `spring_drive`
    (docs/bodies.md); force_dt: accept dt above state.MAX_DT_FRACTION dt_c; max_overlap:
    stop when an overlap exceeds this fraction of a diameter; motion_chunk: the steps
    between two samplings of the driven lines' velocities.
    """

    def __init__(self, particles: Particles, walls: list[SpheroLine], law: ContactLaw, *,
                 dt: float | None = None, dt_fraction: float | None = None,
                 gravity: tuple[float, float] = (0.0, -9.81), skin: float | None = None,
                 threads: int = 1, motions: Mapping[str, Trajectory] | None = None,
                 force_dt: bool = False, max_overlap: float = 0.05, motion_chunk: int = 1000):
        state = initial_state(particles, walls, law, dt=dt, dt_fraction=dt_fraction,
                              force_dt=force_dt, gravity=gravity, skin=skin,
                              max_overlap=max_overlap, motion_chunk=motion_chunk)
        self._attach(state, threads, motions, None)
        advance(self.state, self.work, self.team, 0)  # the lists of the initial state
        evaluate_initial_forces(self.state, self.work, self.team)

    def _attach(self, state: EngineState, threads: int, motions, bodies):
        """The collaborators on `state`: the threads, the prescribed motions (their
        velocities set for the current chunk), the derived arrays and the scratch."""
        self.team = Team(threads)
        self.state = state
        self.prescribed = Motions(state, motions, bodies)
        self.work = Workspace(state)
        self.work.set_law(state, state.law)
        self._chooser = None  # adapt_threads
        self.prescribed.set_velocities(state)

    checked_threads = staticmethod(checked_threads)

    @property
    def threads(self) -> int:
        """Threads of the kernel calls (1: the serial loop)."""
        return self.team.threads

    @threads.setter
    def threads(self, value: int):
        self.team.threads = checked_threads(value)

    motions = property(lambda self: self.prescribed.lines,
                       lambda self, value: setattr(self.prescribed, "lines", value),
                       doc="{name: trajectory} of the driven lines (give it to from_state).")
    body_motions = property(lambda self: self.prescribed.bodies,
                            lambda self, value: setattr(self.prescribed, "bodies", value),
                            doc="{name: (Body, pose motion, line rows)} of the driven bodies.")

    def set_contact_law(self, law: ContactLaw, *, dt: float | None = None,
                        dt_fraction: float | None = None, force_dt: bool = False):
        """Change the contact law (and the time step) keeping every contact history, e.g.
        to stiffen a bed prepared with a soft k_n. Time keeps its value; the motion chunks
        restart from the current step."""
        change_law(self.state, self.work, law, dt=dt, dt_fraction=dt_fraction,
                   force_dt=force_dt)

    # ---------------------------------------------------------------- running
    def adapt_threads(self, every: float = 60.0, probe: float = 0.005) -> "Simulation":
        """From now on run on `threads` threads or on one, whichever is faster at the
        time (see ThreadChooser; results do not depend on it). `thread_note` then says
        which, for progress lines."""
        self._chooser = ThreadChooser(self, self.threads, every=every, probe=probe)
        return self

    @property
    def thread_note(self) -> str:
        """How many threads run, and why (with adapt_threads)."""
        if self._chooser is not None:
            return self._chooser.note
        return f"{self.threads} thread" + ("s" if self.threads > 1 else "")

    def run(self, n_steps: int, keep_mean: bool = False) -> "Simulation":
        """Advance n_steps time steps. Mean sphero-line forces over this call are then in
        `mean_wall_force` (keep_mean: over this call and the previous ones since the last
        call without it)."""
        if n_steps < 0:
            raise IntrudemError(f"n_steps must be >= 0, got {n_steps}")
        if self._chooser is not None and not keep_mean:
            self._chooser.run(n_steps)
            return self
        return self._run(n_steps, keep_mean)

    def _run(self, n_steps: int, keep_mean: bool = False) -> "Simulation":
        """run() on the current thread count (ThreadChooser calls this)."""
        run_chunks(self.state, self.work, self.team, self.prescribed, n_steps, keep_mean)
        return self

    # ---------------------------------------------------------------- motions
    def drive(self, name: str, trajectory: Trajectory | None):
        """Make sphero-line `name` follow trajectory(t) -> centre (x, y) [m] from now on
        (None: hold it still). The motion chunks restart at the current step."""
        self.prescribed.drive(self.state, name, trajectory)

    def place(self, name: str, centre: tuple[float, float]):
        """Move a fixed sphero-line's centre to `centre` [m] at once (e.g. to open a hopper
        outlet by taking its gate away); its contacts open on the next step."""
        self.prescribed.place(self.state, name, centre)

    def turn(self, name: str, omega: float, pivot: tuple[float, float] | None = None):
        """Turn sphero-line `name` at `omega` [rad/s] (counter-clockwise) about `pivot`
        [m] (default its centre) from now on; 0 stops it (a driven line that turns:
        Motions.turn)."""
        self.prescribed.turn(self.state, name, omega, pivot)

    def drive_body(self, body, motion):
        """Drive rigid body `body` (bodies.Body; its lines in the cell as `body.place`
        names them) along motion(t) -> (x, y[, angle]) [m, rad], the pose of its
        reference point (None: hold it still where it is; Motions.drive_body)."""
        self.prescribed.drive_body(self.state, body, motion)

    def spring_drive(self, name: str, mass: float, stiffness: float,
                     anchor_velocity: tuple[float, float], damping: float = 0.0,
                     free: tuple[bool, bool] = (False, True), reference=None,
                     preload: tuple[float, float] = (0.0, 0.0)):
        """Make body `name` (its sphero-lines; see `drive_body`) a rigid body of `mass`
        [kg/m] integrated with the disks, pulled by a linear spring of `stiffness` K
        [N/m per m of depth, N/m^2] (with a dashpot `damping` [N s/m^2]) whose far end
        starts at the reference point (the spring relaxed unless preloaded) and moves at
        `anchor_velocity` [m/s]. `free` (x, y): the directions integrated; a locked one
        moves with the anchor. The body does not turn. Reference point: `reference`
        [m], default the centre of its first line. preload (x, y) [N/m]: the spring's
        force at the start (e.g. the body's weight, so that it hangs still on it)."""
        springs.attach(self.state, self.prescribed, name, mass, stiffness, anchor_velocity,
                       damping, free, reference, preload)

    # ---------------------------------------------------------------- bodies
    def is_spring_driven(self, name: str) -> bool:
        """Is body `name` pulled through a spring (spring_drive)?"""
        return springs.is_spring_driven(self.state, name)

    def body_names(self) -> list[str]:
        """The bodies in the cell: each line's name up to a final ':k' (a plain line is
        a body of its own)."""
        return body_names(self.state)

    def body_pose(self, name: str) -> np.ndarray:
        """(x [m], y [m], angle [rad]) of body `name`'s reference point now (which point:
        observables.body_pose)."""
        return obs.body_pose(self.state, name, self.body_motions)

    def body_load(self, name: str, mean: bool = True) -> np.ndarray:
        """(F_x [N/m], F_y [N/m], torque [N] about the body's reference point) of the disks
        on body `name`: the mean over the last `run` call (mean) or the last step
        (observables.body_load)."""
        return obs.body_load(self.state, name, self.body_motions, mean)

    def spring_force(self, name: str, mean: bool = True) -> np.ndarray:
        """(F_x, F_y) [N/m] of the spring (and dashpot) on spring-driven body `name`: the
        mean over the last `run` call, or at the last step."""
        return springs.spring_force(self.state, name, mean)

    def body_velocity(self, name: str) -> np.ndarray:
        """(v_x, v_y) [m/s] of body `name`'s reference point (a spring-driven body's at
        the last half step, as the leapfrog keeps it) and omega [rad/s]."""
        return obs.body_velocity(self.state, name)

    def anchor_position(self, name: str) -> np.ndarray:
        """(x, y) [m] of the far end of spring-driven body `name`'s spring."""
        return springs.anchor_position(self.state, name)

    def sort_spatially(self) -> np.ndarray:
        """Renumber the disks by height, then x, keeping every contact and its history
        (why: ordering.sort_spatially). Results stay those of the same physics, not the
        same bits. Returns the order: new disk k is old disk order[k]."""
        order = ordering.sort_spatially(self.state, self.work)
        advance(self.state, self.work, self.team, 0)  # rebuilt, histories kept by (i, j)
        return order

    # ---------------------------------------------------------------- liquid bridges
    def set_bridges(self, law: "wet.BridgeLaw | None", *, wet_gaps: bool = False) -> int:
        """Make the bed wet with `law` (engine/bridges.py; None: dry again, every bridge
        erased). From now on each contact forms a bridge; with `wet_gaps` the bed is
        also wetted as it lies, a bridge at every gap below its rupture distance.
        Returns the number of bridges formed at once (0 without wet_gaps); the forces
        are evaluated again, bridges included, for the next half kick."""
        wet.set_bridges(self.state, law, self.work["radius"])
        advance(self.state, self.work, self.team, 0)  # the lists with the bridges' reach
        formed = wet.wet_bed(self.state, self.work["radius"]) if wet_gaps and law else 0
        evaluate_initial_forces(self.state, self.work, self.team)
        return formed

    def bridges(self) -> dict[str, np.ndarray]:
        """The liquid bridges now: i, j (a disk, or -1 - w for sphero-line w), gap [m]
        (<= 0 in contact) and attraction [N/m], (M,) each."""
        return wet.bridges(self.state, self.work["radius"])

    # ---------------------------------------------------------------- exact state
    def snapshot(self) -> EngineState:
        """A copy of the state: everything needed to continue this run bit for bit.
        Trajectories are not included: pass them again to `from_state`."""
        return self.state.copy()

    @classmethod
    def from_state(cls, state: EngineState, *,
                   motions: Mapping[str, Trajectory] | None = None,
                   threads: int = 1, bodies=None) -> "Simulation":
        """A Simulation that continues exactly from `state` (a copy is taken; motions:
        the trajectories of the driven lines, as they were; bodies: {name: (Body, pose
        motion)} of the driven bodies, as they were; spring-driven bodies are state)."""
        if not isinstance(state, EngineState):
            raise IntrudemError(f"from_state needs an EngineState, got {type(state).__name__}")
        sim = cls.__new__(cls)
        # motions attached here keep the driven lines where the state has them
        sim._attach(state.copy(), threads, motions, bodies)
        return sim

    # ---------------------------------------------------------------- read back
    position = _StateArray("(N, 2) [m], the state's own array (writes go into the state).")
    velocity = _StateArray("(N, 2) [m/s], the state's own array.")
    spin = _StateArray("(N,) [rad/s], the state's own array.")

    force = property(lambda self: self.state.force,
                     doc="(N, 2) [N/m] total force on each disk at the last step, gravity "
                         "included.")
    torque = property(lambda self: self.state.torque,
                      doc="(N,) [N] torque on each disk at the last step (N m per metre "
                          "of depth).")
    diameter = property(lambda self: self.state.diameter, doc="(N,) [m].")
    radius = property(lambda self: self.work["radius"], doc="(N,) [m].")
    mass = property(lambda self: self.work["mass"], doc="(N,) [kg/m].")
    law = property(lambda self: self.state.law, doc="The contact law.")
    wall_names = property(lambda self: self.state.wall_names, doc="Names of the lines.")
    dt = property(lambda self: self.state.dt, doc="Time step [s].")
    skin = property(lambda self: self.state.skin, doc="Verlet skin [m].")
    step = property(lambda self: self.state.step, doc="Steps done.")
    time = property(lambda self: self.state.time, doc="Simulated time [s].")

    @property
    def particles(self) -> Particles:
        """The disks as they are now (a copy)."""
        st = self.state
        return Particles(st.position, st.diameter, st.density, st.velocity, st.spin)

    @property
    def walls(self) -> np.ndarray:
        """(W, N_WALL) sphero-line rows [cx, cy, ux, uy, half length, radius, vx, vy]
        (kernels/layout.py W_*; a copy: move lines with `place` or `drive`)."""
        return self.state.walls.copy()

    @property
    def dt_critical(self) -> float:
        """dt_c = sqrt(m_min/k_n) [s]."""
        return critical_time_step(float(self.mass.min()), self.law.kn)

    @property
    def gravity(self) -> tuple[float, float]:
        """Gravitational acceleration (g_x, g_y) [m/s^2]."""
        p = self.state.params
        return float(p[kstep.P_GX]), float(p[kstep.P_GY])

    @property
    def max_overlap(self) -> float:
        """Overlap above which a run stops, as a fraction of a diameter [-]."""
        return float(self.state.params[kstep.P_MAX_OVERLAP])

    @max_overlap.setter
    def max_overlap(self, value: float):
        check_positive("max_overlap", value)
        self.state.params[kstep.P_MAX_OVERLAP] = value

    def wall_index(self, name: str) -> int:
        """Row of sphero-line `name` in `walls`."""
        return wall_index(self.state, name)

    def wall_position(self, name: str) -> np.ndarray:
        """Centre (x, y) [m] of a sphero-line."""
        return self.state.walls[self.wall_index(name), W_X:W_Y + 1].copy()

    def wall_velocity(self, name: str) -> np.ndarray:
        """Velocity (v_x, v_y) [m/s] a sphero-line moves with from now on."""
        return self.state.walls[self.wall_index(name), W_VX:W_VY + 1].copy()

    def wall_axis(self, name: str) -> np.ndarray:
        """Unit vector (u_x, u_y) along a sphero-line's axis now."""
        return self.state.walls[self.wall_index(name), W_UX:W_UY + 1].copy()

    def wall_load(self, name: str) -> np.ndarray:
        """(F_x [N/m], F_y [N/m], torque [N] about the line's centre) of the disks on the
        line at the last step."""
        return self.state.wall_force[self.wall_index(name)].copy()

    def mean_wall_force(self, name: str) -> np.ndarray:
        """The same as `wall_load`, averaged over the steps of the last `run` call."""
        return obs.mean_load(self.state, self.wall_index(name))

    kinetic_energy = property(lambda self: obs.kinetic_energy(self.state, self.work),
                              doc="Translational plus rotational kinetic energy [J/m].")
    potential_energy = property(lambda self: obs.potential_energy(self.state, self.work),
                                doc="Gravitational potential energy of the disks, -sum m "
                                    "g.r [J/m] (zero at the origin).")

    def contacts(self) -> Contacts:
        """All touching pairs (disk-disk and disk-sphero-line) at the current state."""
        return obs.contacts(self.state, self.work)

    def elastic_energy(self, contacts: Contacts | None = None) -> float:
        """Energy stored in the normal, tangential and rolling springs [J/m] (of
        `contacts`, by default those of the current state)."""
        return obs.elastic_energy(self.law, self.contacts() if contacts is None else contacts)
