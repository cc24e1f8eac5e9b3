"""Simulation: disks, sphero-lines and a contact law, advanced by jitted n-step calls.

`run(n)` splits n steps only where a driven sphero-line's velocity is resampled (every
`motion_chunk` steps, at fixed multiples of the global step count), so a run split into
several calls is bit-identical to one call. Each call of the kernel is one jitted loop.
"""
from __future__ import annotations

import math
import time as _time
from typing import Callable, Mapping

import numba
import numpy as np

from .errors import IntrudemError, SimulationError
from .kernels import neighbours, step as kstep
from .kernels.contact import wall_geometry
from .state import ContactLaw, Contacts, Particles, SpheroLine

Trajectory = Callable[[float], tuple[float, float]]

_CAUSE = ("probable cause: the time step is too large for the stiffness (reduce dt), or "
          "k_n is too soft for the load (raise k_n)")


def critical_time_step(min_mass: float, kn: float) -> float:
    """dt_c = sqrt(m_min / k_n) [s]."""
    return math.sqrt(min_mass / kn)


class Simulation:
    """A 2D DEM system of disks and sphero-lines.

    particles: the disks; walls: sphero-lines (fixed unless named in `motions`); law: the
    contact law; dt [s] or dt_fraction of dt_c = sqrt(m_min/k_n) (one of the two);
    gravity [m/s^2]; skin [m] of the Verlet lists (default 0.1 mean diameter);
    threads: 1 for the serial kernel, more for numba threads (same results bit for bit);
    motions: {wall name: trajectory(t) -> centre (x, y) [m]}; force_dt: accept
    dt > 0.2 dt_c; max_overlap: stop when an overlap exceeds this fraction of a diameter.
    """

    max_dt_fraction = 0.2

    def __init__(self, particles: Particles, walls: list[SpheroLine], law: ContactLaw, *,
                 dt: float | None = None, dt_fraction: float | None = None,
                 gravity: tuple[float, float] = (0.0, -9.81), skin: float | None = None,
                 threads: int = 1, motions: Mapping[str, Trajectory] | None = None,
                 force_dt: bool = False, max_overlap: float = 0.05, motion_chunk: int = 1000):
        self.particles = particles
        self.wall_names = [w.name for w in walls]
        if len(set(self.wall_names)) != len(self.wall_names):
            raise IntrudemError(f"sphero-line names must be unique, got {self.wall_names}")
        n = len(particles)
        mass = particles.mass
        self._check_time_step(law, dt, dt_fraction, force_dt)
        if threads < 1:
            raise IntrudemError(f"threads must be >= 1, got {threads}")
        if threads > numba.config.NUMBA_NUM_THREADS:
            raise IntrudemError(f"threads = {threads} exceeds the {numba.config.NUMBA_NUM_THREADS}"
                                " threads numba can use here")
        self.threads = int(threads)
        if motion_chunk < 1:
            raise IntrudemError("motion_chunk must be >= 1")
        self.motion_chunk = int(motion_chunk)
        self.motions = dict(motions or {})
        for name in self.motions:
            if name not in self.wall_names:
                raise IntrudemError(f"motion given for unknown sphero-line {name!r}; "
                                    f"known: {self.wall_names}")
        d_mean = float(particles.diameter.mean())
        self.skin = 0.1 * d_mean if skin is None else float(skin)
        if not self.skin > 0:
            raise IntrudemError(f"skin must be > 0, got {self.skin}")

        self.step = 0
        # time = _t0 + (step - _step0) dt, so that dt may change (set_contact_law)
        self._t0 = 0.0
        self._step0 = 0
        # state, structure of arrays (positions interleaved x, y for the pair gathers)
        self.position = particles.position.copy()
        self.velocity = particles.velocity.copy()
        self.spin = particles.spin.copy()
        self.diameter = particles.diameter.copy()
        self.radius = 0.5 * self.diameter
        self.mass = mass
        self.inv_mass = 1.0 / mass
        self.inv_inertia = 1.0 / particles.inertia
        self.cn_wall = np.zeros(n)
        self.force = np.zeros((n, 2))
        self.torque = np.zeros(n)
        self.walls = (np.array([w.row() for w in walls]) if walls
                      else np.zeros((0, 8)))
        nw = self.walls.shape[0]
        self.params = np.zeros(kstep.N_PARAMS)
        p = self.params
        p[kstep.P_GX], p[kstep.P_GY] = gravity
        p[kstep.P_SKIN] = self.skin
        p[kstep.P_MAX_OVERLAP] = max_overlap
        self._apply_law(law)
        # lists and histories
        self.pos_build = np.zeros((n, 2))
        self.wall_build = np.zeros((nw, 2))
        self.istart = np.zeros(n + 1, np.int64)
        self.old_istart = np.zeros(n + 1, np.int64)
        self.jstart = np.zeros(n + 1, np.int64)
        self.cell_head = np.zeros(4 * n + 64, np.int64)
        self.cell_next = np.zeros(n, np.int64)
        self.wstart = np.zeros(n + 1, np.int64)
        self.wall_ft = np.zeros((n, nw))
        self.wall_mr = np.zeros((n, nw))
        self.wall_fn = np.zeros((n, nw))
        self.wall_force = np.zeros((nw, 3))
        self.wall_force_sum = np.zeros((nw, 3))
        self.counters = np.zeros(5, np.int64)
        self.counters[2] = 1  # lists must be built before the first step
        self.flags = np.zeros(8, np.int64)  # four per step parity (the team)
        self.status = np.zeros(4, np.int64)
        self._sync = np.zeros(kstep.SYNC_SIZE, np.int64)  # the thread team's barrier
        self._shares: dict = {}  # the team's load balance, by team size
        self._chooser = None  # adapt_threads
        pair_cap, wall_cap = neighbours.initial_capacity(n)
        self._alloc_pairs(pair_cap)
        self._alloc_wall_candidates(wall_cap)
        self._steps_in_mean = 0
        self._set_motion_velocities()
        self._advance(0)  # builds the lists and the forces of the initial state
        self._evaluate_initial_forces()

    def _check_time_step(self, law: ContactLaw, dt, dt_fraction, force_dt: bool):
        """Set self.dt and self.dt_critical, refusing dt > 0.2 dt_c unless forced."""
        self.dt_critical = critical_time_step(float(self.particles.mass.min()), law.kn)
        if (dt is None) == (dt_fraction is None):
            raise IntrudemError("give exactly one of dt [s] and dt_fraction (of dt_c)")
        value = float(dt) if dt is not None else float(dt_fraction) * self.dt_critical
        if not (math.isfinite(value) and value > 0):
            raise IntrudemError(f"time step must be > 0, got {value}")
        if value > self.max_dt_fraction * self.dt_critical and not force_dt:
            raise IntrudemError(
                f"time step {value:.3g} s is {value / self.dt_critical:.3g} dt_c, above the "
                f"stable limit {self.max_dt_fraction} dt_c (dt_c = sqrt(m_min/k_n) = "
                f"{self.dt_critical:.3g} s): use dt <= {self.max_dt_fraction * self.dt_critical:.3g}"
                f" s or a fraction near 0.1, or force it")
        self.dt = value

    def set_contact_law(self, law: ContactLaw, *, dt: float | None = None,
                        dt_fraction: float | None = None, force_dt: bool = False):
        """Change the contact law (and the time step) keeping every contact history, e.g.
        to stiffen a bed prepared with a soft k_n. Time keeps its value; the motion chunks
        restart from the current step."""
        self._t0, self._step0 = self.time, self.step
        self._check_time_step(law, dt, dt_fraction, force_dt)
        self._apply_law(law)
        self.counters[2] = 1  # the rebuild recomputes the pair damping coefficients

    def _apply_law(self, law: ContactLaw):
        """Copy the law and self.dt into the kernel parameters."""
        self.law = law
        p = self.params
        p[kstep.P_DT] = self.dt
        p[kstep.P_KN] = law.kn
        p[kstep.P_KT] = law.kt
        p[kstep.P_MU] = law.mu
        p[kstep.P_KR] = law.kr
        p[kstep.P_MU_ROLL] = law.mu_roll
        p[kstep.P_ZETA] = law.zeta
        self.cn_wall[:] = 2.0 * law.zeta * np.sqrt(law.kn * self.mass)

    def drive(self, name: str, trajectory: Trajectory | None):
        """Make sphero-line `name` follow trajectory(t) -> centre (x, y) [m] from now on
        (None: hold it still). The motion chunks restart at the current step."""
        w = self.wall_index(name)
        self._t0, self._step0 = self.time, self.step
        if trajectory is None:
            self.motions.pop(name, None)
            self.walls[w, 6:8] = 0.0
        else:
            self.motions[name] = trajectory
        self._set_motion_velocities()
        self.counters[2] = 1

    # ---------------------------------------------------------------- buffers
    def _alloc_pairs(self, cap: int, keep: int = 0):
        def grow(old, shape, dtype=np.float64):
            new = np.zeros(shape, dtype)
            if old is not None and keep:
                new[:keep] = old[:keep]
            return new
        g = lambda name, shape, dtype=np.float64: grow(getattr(self, name, None), shape, dtype)
        self.pair_i = g("pair_i", cap, np.int64)
        self.pair_j = g("pair_j", cap, np.int64)
        self.pair_cn = g("pair_cn", cap)
        self.pair_ft = g("pair_ft", cap)
        self.pair_mr = g("pair_mr", cap)
        self.pair_fn = g("pair_fn", cap)
        self.pair_buf = np.zeros((cap, 3))  # a team's pairs across domains: fx, fy, torque_i
        self.jpairs = np.zeros(cap, np.int64)
        self.old_j = np.zeros(cap, np.int64)
        self.old_ft = np.zeros(cap)
        self.old_mr = np.zeros(cap)
        self.old_fn = np.zeros(cap)
        self._cross = np.zeros(2 * cap, np.int64)  # the team's pairs across domains

    def _alloc_wall_candidates(self, cap: int):
        self.wc_p = np.zeros(cap, np.int64)
        self.wc_w = np.zeros(cap, np.int64)
        self.wc_buf = np.zeros((cap, 3))

    # ---------------------------------------------------------------- stepping
    def _kernel_args(self):
        return (self.position, self.velocity, self.spin, self.force, self.torque, self.radius,
                self.mass, self.inv_mass, self.inv_inertia, self.cn_wall, self.walls,
                self.pos_build, self.wall_build, self.pair_i, self.pair_j, self.pair_cn,
                self.pair_ft, self.pair_mr, self.pair_fn, self.pair_buf,
                self.istart, self.jstart, self.jpairs, self.old_j, self.old_ft, self.old_mr,
                self.old_fn, self.old_istart, self.cell_head, self.cell_next, self.wc_p,
                self.wc_w, self.wstart, self.wc_buf, self.wall_ft, self.wall_mr, self.wall_fn,
                self.wall_force, self.wall_force_sum, self.params, self.counters, self.flags,
                self.status)

    def _advance(self, n_steps: int):
        """One or more kernel calls for n_steps, regrowing the lists when they overflow."""
        remaining = n_steps
        drifted = False  # a call ended by a list overflow had begun the next step
        while True:
            if self.threads > 1:
                numba.set_num_threads(self.threads)
                bounds = np.zeros((4, self.threads + 1), np.int64)  # the team's plan
                share, clock = self._balance(self.threads)
                if self._cross.shape[0] < 2 * self.pair_i.shape[0]:  # lists from a state
                    self._cross = np.zeros(2 * self.pair_i.shape[0], np.int64)
                kstep.run_steps_team(remaining, drifted, self.threads, self._sync,
                                     self._cross, bounds, share, clock,
                                     *self._kernel_args())
            else:
                kstep.run_steps(remaining, drifted, *self._kernel_args())
            drifted = bool(self.status[3])
            code, done = int(self.status[0]), int(self.status[1])
            self.step += done
            self._steps_in_mean += done
            remaining -= done
            if code == neighbours.OK:
                return
            if code == neighbours.PAIR_OVERFLOW:
                self._alloc_pairs(int(1.5 * self.counters[4]) + 64, keep=int(self.counters[0]))
                self.counters[2] = 1
            elif code == neighbours.WALL_OVERFLOW:
                self._alloc_wall_candidates(int(1.5 * self.counters[4]) + 64)
                self.counters[2] = 1
            else:
                self._raise_blowup(code)

    def _balance(self, team: int):
        """The team's load-balance state for `team` threads, kept across calls: the
        cumulative shares of the work (2, team+1) and the cycles spent (2, team)."""
        if team not in self._shares:
            share = np.tile(np.linspace(0.0, 1.0, team + 1), (2, 1))
            self._shares[team] = (share, np.zeros((2, team), np.int64))
        return self._shares[team]

    def _raise_blowup(self, code: int):
        p, other = int(self.status[2]), int(self.status[3])
        where = f"step {self.step} (t = {self.time:.6g} s)"
        limit = 100 * self.params[kstep.P_MAX_OVERLAP]
        if code == kstep.TEAM_FAILED:
            raise SimulationError(f"{where}: the {self.threads} threads did not all start "
                                  "(numba gave the parallel region fewer threads); use "
                                  "threads = 1")
        if code == kstep.NOT_FINITE:
            raise SimulationError(f"{where}: disk {p} has a non-finite position or velocity; "
                                  f"{_CAUSE}")
        if code == kstep.PAIR_OVERLAP:
            raise SimulationError(f"{where}: disks {p} and {other} overlap by more than "
                                  f"{limit:g} % of a diameter; {_CAUSE}")
        raise SimulationError(f"{where}: disk {p} overlaps sphero-line "
                              f"{self.wall_names[other]!r} by more than {limit:g} % of its "
                              f"diameter; {_CAUSE}")

    def _evaluate_initial_forces(self):
        """Forces of the initial state, so that the first half kick uses them: one step
        with dt = 0 leaves positions, velocities and histories as they are."""
        dt = self.params[kstep.P_DT]
        self.params[kstep.P_DT] = 0.0
        try:
            self._advance(1)
        finally:
            self.params[kstep.P_DT] = dt
        self.step -= 1
        self.wall_force_sum[:] = 0.0
        self._steps_in_mean = 0
        self.counters[2] = 1  # rebuild with the real dt's prediction on the next call

    def _set_motion_velocities(self):
        """Velocity of each driven line over the current motion chunk [m/s]."""
        c = self.motion_chunk
        k0 = self._step0 + ((self.step - self._step0) // c) * c
        t0 = self._t0 + (k0 - self._step0) * self.dt
        t1 = self._t0 + (k0 + c - self._step0) * self.dt
        for name, trajectory in self.motions.items():
            w = self.wall_names.index(name)
            a = trajectory(t0)
            b = trajectory(t1)
            if self.step == k0:  # on a chunk boundary the line sits exactly on the path
                self.walls[w, 0], self.walls[w, 1] = a
            self.walls[w, 6] = (b[0] - a[0]) / (t1 - t0)
            self.walls[w, 7] = (b[1] - a[1]) / (t1 - t0)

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
        """run() on the current thread count."""
        if not keep_mean:
            self.wall_force_sum[:] = 0.0
            self._steps_in_mean = 0
        remaining = int(n_steps)
        while remaining > 0:
            self._set_motion_velocities()
            to_boundary = self.motion_chunk - (self.step - self._step0) % self.motion_chunk
            n = min(remaining, to_boundary) if self.motions else remaining
            self._advance(n)
            remaining -= n
        self._set_motion_velocities()
        return self

    def place(self, name: str, centre: tuple[float, float]):
        """Move a fixed sphero-line's centre to `centre` [m] at once (e.g. to open a hopper
        outlet by taking its gate away); its contacts open on the next step."""
        w = self.wall_index(name)
        if name in self.motions:
            raise IntrudemError(f"sphero-line {name!r} is driven; use drive() instead")
        self.walls[w, 0:2] = centre
        self.walls[w, 6:8] = 0.0
        self.counters[2] = 1

    def sort_spatially(self) -> np.ndarray:
        """Renumber the disks by height, then x, keeping every contact and its history.

        Neighbours then have close indices: the pair list walks memory in order, and the
        index ranges of a thread team are horizontal bands with few pairs across them
        (a hopper-filled bed otherwise mixes its indices: 13 % of the pairs crossed the
        middle of the 1600-disk bed, 1.5 % once sorted). Results stay those of the same
        physics, not the same bits (sums run in another order). Returns the order: new
        disk k is old disk order[k]."""
        n = len(self.mass)
        order = np.lexsort((self.position[:, 0], self.position[:, 1]))
        new_index = np.empty(n, np.int64)
        new_index[order] = np.arange(n)
        for name in ("position", "velocity", "spin", "diameter", "radius", "mass",
                     "inv_mass", "inv_inertia", "cn_wall", "force", "torque", "pos_build",
                     "wall_ft", "wall_mr", "wall_fn"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))
        self.particles = Particles(self.position, self.diameter, self.particles.density,
                                   self.velocity, self.spin)
        # the pair list, renumbered and sorted again by (i, j) with i < j; swapping a
        # pair turns its normal and tangent around: F_t keeps its value, M_r (on i)
        # changes sign
        k = int(self.counters[0])
        i, j = new_index[self.pair_i[:k]], new_index[self.pair_j[:k]]
        ft, mr, fn = self.pair_ft[:k].copy(), self.pair_mr[:k].copy(), self.pair_fn[:k].copy()
        swap = i > j
        i, j = np.where(swap, j, i), np.where(swap, i, j)
        mr = np.where(swap, -mr, mr)
        rows = np.lexsort((j, i))
        self.pair_i[:k], self.pair_j[:k] = i[rows], j[rows]
        self.pair_ft[:k], self.pair_mr[:k], self.pair_fn[:k] = ft[rows], mr[rows], fn[rows]
        self.istart[:] = np.searchsorted(self.pair_i[:k], np.arange(n + 1))
        self.counters[2] = 1
        self._advance(0)  # lists rebuilt at once, histories carried over by (i, j)
        return order

    @property
    def max_overlap(self) -> float:
        """Overlap above which a run stops, as a fraction of a diameter [-]."""
        return float(self.params[kstep.P_MAX_OVERLAP])

    @max_overlap.setter
    def max_overlap(self, value: float):
        if not value > 0:
            raise IntrudemError(f"max_overlap must be > 0, got {value}")
        self.params[kstep.P_MAX_OVERLAP] = value

    # ---------------------------------------------------------------- exact state
    _SCALARS = ("step", "_t0", "_step0", "dt", "_steps_in_mean", "skin", "motion_chunk")

    def state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue this run bit for bit: every array the kernels
        read or write (lists, contact histories, accumulators) and the clock, as copies.
        Trajectories are not included: pass them again to `from_state`."""
        out = {k: v.copy() for k, v in vars(self).items()
               if isinstance(v, np.ndarray) and not k.startswith("_")}  # _: scratch
        for k in self._SCALARS:
            out[k] = np.array(getattr(self, k))
        law = self.law
        out["law"] = np.array([law.kn, law.kt, law.restitution, law.mu, law.kr, law.mu_roll,
                               float(law.exact_restitution)])
        out["density"] = np.array(self.particles.density)
        out["wall_names"] = np.array(self.wall_names, dtype=np.bytes_)
        return out

    @classmethod
    def from_state(cls, state: Mapping[str, np.ndarray], *,
                   motions: Mapping[str, Trajectory] | None = None,
                   threads: int = 1) -> "Simulation":
        """A Simulation that continues exactly from `state()` (motions: the trajectories
        of the driven lines, as they were)."""
        try:
            names = [bytes(b).decode() for b in state["wall_names"]]
            walls = []
            for (cx, cy, ux, uy, half, r, _, _), nm in zip(state["walls"], names):
                walls.append(SpheroLine((cx - half * ux, cy - half * uy),
                                        (cx + half * ux, cy + half * uy), 2.0 * r, nm))
            values = [float(v) for v in state["law"]]  # a 7th entry since exact e
            law = ContactLaw(*values[:6], exact_restitution=len(values) > 6 and values[6] > 0)
            particles = Particles(state["position"], state["diameter"],
                                  float(state["density"]), state["velocity"], state["spin"])
            # motions are attached after the state is in place: the constructor would
            # otherwise put the driven lines back where their trajectories start
            sim = cls(particles, walls, law, dt=float(state["dt"]), force_dt=True,
                      threads=threads,
                      max_overlap=float(state["params"][kstep.P_MAX_OVERLAP]))
            for k, v in state.items():
                if k in ("flags", "status"):  # scratch, whose size may have changed
                    continue
                if k in cls._SCALARS:
                    setattr(sim, k, type(getattr(sim, k))(v[()]))
                elif isinstance(getattr(sim, k, None), np.ndarray):
                    old = getattr(sim, k)
                    if old.dtype != v.dtype or old.ndim != v.ndim:
                        raise IntrudemError(f"state array {k!r} has the wrong type")
                    setattr(sim, k, np.array(v, copy=True))
        except KeyError as err:
            raise IntrudemError(f"incomplete simulation state: {err.args[0]!r} is missing"
                                ) from None
        for name, trajectory in (motions or {}).items():
            sim.wall_index(name)
            sim.motions[name] = trajectory
        return sim

    # ---------------------------------------------------------------- read back
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._t0 + (self.step - self._step0) * self.dt

    @property
    def gravity(self) -> tuple[float, float]:
        """Gravitational acceleration (g_x, g_y) [m/s^2]."""
        return float(self.params[kstep.P_GX]), float(self.params[kstep.P_GY])

    def wall_index(self, name: str) -> int:
        try:
            return self.wall_names.index(name)
        except ValueError:
            raise IntrudemError(f"no sphero-line called {name!r}; known: {self.wall_names}")

    def wall_position(self, name: str) -> np.ndarray:
        """Centre (x, y) [m] of a sphero-line."""
        return self.walls[self.wall_index(name), :2].copy()

    def wall_load(self, name: str) -> np.ndarray:
        """(F_x [N/m], F_y [N/m], torque [N] about the line's centre) of the disks on the
        line at the last step."""
        return self.wall_force[self.wall_index(name)].copy()

    def mean_wall_force(self, name: str) -> np.ndarray:
        """The same as `wall_load`, averaged over the steps of the last `run` call."""
        k = max(self._steps_in_mean, 1)
        return self.wall_force_sum[self.wall_index(name)] / k

    @property
    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J/m]."""
        v2 = np.einsum("ij,ij->i", self.velocity, self.velocity)
        return float(0.5 * np.sum(self.mass * v2)
                     + 0.5 * np.sum(self.spin ** 2 / self.inv_inertia))

    @property
    def potential_energy(self) -> float:
        """Gravitational potential energy of the disks, -sum m g.r [J/m] (zero at the
        origin)."""
        gx, gy = self.gravity
        return float(-np.sum(self.mass * (gx * self.position[:, 0] + gy * self.position[:, 1])))

    def contacts(self) -> Contacts:
        """All touching pairs (disk-disk and disk-sphero-line) at the current state."""
        npairs = int(self.counters[0])
        i = self.pair_i[:npairs]
        j = self.pair_j[:npairs]
        branch = self.position[i] - self.position[j]
        dist = np.hypot(branch[:, 0], branch[:, 1])
        overlap = dist - self.radius[i] - self.radius[j]
        touch = overlap < 0
        i, j, dist, overlap, branch = i[touch], j[touch], dist[touch], overlap[touch], branch[touch]
        normal = branch / dist[:, None]
        point = self.position[i] - (self.radius[i] + 0.5 * overlap)[:, None] * normal
        sel = np.nonzero(touch)[0]
        fn, ft, mr = self.pair_fn[sel], self.pair_ft[sel], self.pair_mr[sel]

        nwc = int(self.counters[1])
        wp, ww = self.wc_p[:nwc], self.wc_w[:nwc]
        wn = np.zeros((nwc, 2))
        wov = np.zeros(nwc)
        wall_geometry(self.position, self.radius, self.walls, wp, ww, wov, wn)
        wt = wov < 0
        wp, ww, wn, wov = wp[wt], ww[wt], wn[wt], wov[wt]
        wpoint = self.position[wp] - (self.radius[wp] + 0.5 * wov)[:, None] * wn

        fn_all = np.concatenate([fn, self.wall_fn[wp, ww]])
        ft_all = np.concatenate([ft, self.wall_ft[wp, ww]])
        with np.errstate(invalid="ignore", divide="ignore"):
            mu_star = np.where(fn_all > 0, ft_all / (self.law.mu * fn_all), 0.0)
        if self.law.mu == 0:
            mu_star = np.zeros_like(fn_all)
        return Contacts(
            i=np.concatenate([i, wp]), j=np.concatenate([j, -1 - ww]),
            point=np.concatenate([point, wpoint]), normal=np.concatenate([normal, wn]),
            overlap=np.concatenate([overlap, wov]), normal_force=fn_all,
            tangential_force=ft_all,
            rolling_moment=np.concatenate([mr, self.wall_mr[wp, ww]]), mu_star=mu_star,
            wall_names=list(self.wall_names))

    def elastic_energy(self, contacts: Contacts | None = None) -> float:
        """Energy stored in the normal, tangential and rolling springs [J/m] (of
        `contacts`, by default those of the current state)."""
        c = self.contacts() if contacts is None else contacts
        e = 0.5 * self.law.kn * np.sum(c.overlap ** 2)
        if self.law.kt > 0:
            e += 0.5 * np.sum(c.tangential_force ** 2) / self.law.kt
        if self.law.kr > 0:
            e += 0.5 * np.sum(c.rolling_moment ** 2) / self.law.kr
        return float(e)


class ThreadChooser:
    """Runs a Simulation on `threads` threads or on one, whichever is faster right now.

    Results are bit-identical for any thread count, so the choice costs nothing but time.
    A team of threads only pays when it has the cores to itself: with another job on the
    machine it can be many times slower than one thread (each barrier waits for a
    thread the system has put aside). So every `every` seconds of wall time the first
    steps of a call, `probe` seconds' worth at the current rate, run on the other count,
    and the count with the higher latest rate [steps/s] is kept. The probe is short
    because the other count may be a hundred times slower (then it costs about a second
    a minute). A count's first probe (numba loading its code) is not timed. `note` says
    what runs, for progress lines."""

    def __init__(self, sim: Simulation, threads: int, every: float = 60.0,
                 probe: float = 0.005):
        self.sim, self.threads = sim, max(int(threads), 1)
        self.every, self.probe = float(every), float(probe)
        self.rate: dict[int, float] = {}
        self.current = self.threads
        self._seen: set[int] = set()
        self._next_probe = 0.0

    def _timed(self, count: int, n_steps: int, keep_mean: bool):
        self.sim.threads = count
        t0 = _time.perf_counter()
        self.sim._run(n_steps, keep_mean=keep_mean)
        elapsed = _time.perf_counter() - t0
        if count not in self._seen:
            self._seen.add(count)  # loading or compiling: not a rate
        elif elapsed > 0 and n_steps > 0:
            self.rate[count] = n_steps / elapsed

    def run(self, n_steps: int) -> Simulation:
        """sim.run(n_steps), the mean wall forces over all of them."""
        if self.threads == 1:
            self.sim.threads = 1
            return self.sim._run(n_steps)
        other = 1 if self.current == self.threads else self.threads
        known = self.current in self.rate
        if known and (other not in self.rate or _time.monotonic() >= self._next_probe):
            probe = max(min(int(self.probe * self.rate[self.current]), n_steps), 1)
            self._timed(other, probe, keep_mean=False)
            if other in self.rate:
                self._next_probe = _time.monotonic() + self.every
                self.current = max(self.rate, key=self.rate.get)
            self._timed(self.current, n_steps - probe, keep_mean=True)
        else:
            self._timed(self.current, n_steps, keep_mean=False)
        return self.sim

    @property
    def note(self) -> str:
        if self.threads == 1:
            return "1 thread"
        if self.current == 1 and self.threads in self.rate and 1 in self.rate:
            return (f"1 thread: {self.threads} threads ran at {self.rate[self.threads]:,.0f}"
                    " steps/s, slower (another job on the cores?)")
        return f"{self.current} threads" if self.current > 1 else "1 thread"
