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

from ..errors import IntrudemError, SimulationError, check_positive
from ..kernels import neighbours, step as kstep
from ..kernels.contact import wall_geometry
from .trajectories import pose
from .state import (STATE_ARRAYS, ContactLaw, Contacts, EngineState, Particles, SpheroLine,
                    body_of, check_time_step, critical_time_step, disk_inertia, disk_mass)

Trajectory = Callable[[float], tuple[float, float]]

_CAUSE = ("probable cause: the time step is too large for the stiffness (reduce dt), or "
          "k_n is too soft for the load (raise k_n)")


class Simulation:
    """A 2D DEM system of disks and sphero-lines.

    particles: the disks; walls: sphero-lines (fixed unless named in `motions`); law: the
    contact law; dt [s] or dt_fraction of dt_c = sqrt(m_min/k_n) (one of the two);
    gravity [m/s^2]; skin [m] of the Verlet lists (default 0.1 mean diameter);
    threads: 1 for the serial kernel, more for numba threads (same results bit for bit);
    motions: {wall name: trajectory(t) -> centre (x, y) [m]}; rigid bodies of several
    lines are driven with `drive_body`, spring-driven ones set up with `spring_drive`
    (docs/bodies.md); force_dt: accept
    dt > 0.2 dt_c; max_overlap: stop when an overlap exceeds this fraction of a diameter.
    """

    def __init__(self, particles: Particles, walls: list[SpheroLine], law: ContactLaw, *,
                 dt: float | None = None, dt_fraction: float | None = None,
                 gravity: tuple[float, float] = (0.0, -9.81), skin: float | None = None,
                 threads: int = 1, motions: Mapping[str, Trajectory] | None = None,
                 force_dt: bool = False, max_overlap: float = 0.05, motion_chunk: int = 1000):
        wall_names = [w.name for w in walls]
        if len(set(wall_names)) != len(wall_names):
            raise IntrudemError(f"sphero-line names must be unique, got {wall_names}")
        n = len(particles)
        dt = self._checked_time_step(float(particles.mass.min()), law, dt, dt_fraction,
                                     force_dt)
        self.threads = self.checked_threads(threads)
        if motion_chunk < 1:
            raise IntrudemError("motion_chunk must be >= 1")
        skin = (0.1 * float(particles.diameter.mean()) if skin is None
                else check_positive("skin", skin, "m"))
        rows = np.array([w.row() for w in walls]) if walls else np.zeros((0, 8))
        nw = rows.shape[0]
        params = np.zeros(kstep.N_PARAMS)
        params[kstep.P_GX], params[kstep.P_GY] = gravity
        params[kstep.P_SKIN] = skin
        params[kstep.P_MAX_OVERLAP] = max_overlap
        pair_cap, wall_cap = neighbours.initial_capacity(n)
        counters = np.zeros(5, np.int64)
        counters[2] = 1  # lists must be built before the first step
        self.state = EngineState(
            position=particles.position.copy(), velocity=particles.velocity.copy(),
            spin=particles.spin.copy(), force=np.zeros((n, 2)), torque=np.zeros(n),
            diameter=particles.diameter.copy(), walls=rows, wall_force=np.zeros((nw, 3)),
            wall_force_sum=np.zeros((nw, 3)), params=params, pos_build=np.zeros((n, 2)),
            pair_i=np.zeros(pair_cap, np.int64), pair_j=np.zeros(pair_cap, np.int64),
            pair_cn=np.zeros(pair_cap), istart=np.zeros(n + 1, np.int64),
            jstart=np.zeros(n + 1, np.int64), jpairs=np.zeros(pair_cap, np.int64),
            pair_ft=np.zeros(pair_cap), pair_mr=np.zeros(pair_cap),
            pair_fn=np.zeros(pair_cap), wall_build=np.zeros((nw, 2)),
            wc_p=np.zeros(wall_cap, np.int64), wc_w=np.zeros(wall_cap, np.int64),
            wstart=np.zeros(n + 1, np.int64), wall_ft=np.zeros((n, nw)),
            wall_mr=np.zeros((n, nw)), wall_fn=np.zeros((n, nw)), counters=counters,
            wall_spin=np.zeros((nw, 3)), wall_swept=np.zeros(nw),
            body=np.zeros((0, kstep.N_BODY)), wall_body=np.zeros(nw, np.int64),
            law=law, wall_names=wall_names, dt=dt, skin=skin,
            motion_chunk=int(motion_chunk), density=float(particles.density))
        self._setup(motions)
        self._advance(0)  # builds the lists and the forces of the initial state
        self._evaluate_initial_forces()

    def _setup(self, motions: Mapping[str, Trajectory] | None, bodies=None):
        """What follows from the state: the derived per-disk arrays, the scratch, the
        motions (their velocities set for the current chunk)."""
        st = self.state
        self.motions = dict(motions or {})
        for name in self.motions:
            self.wall_index(name)  # a one-line error for an unknown name
        self.body_motions: dict = {}  # name -> (Body, pose motion, line indices)
        for name, (body, motion) in dict(bodies or {}).items():
            idx = self._body_lines(body.name, body)
            self._refuse_driven(idx, body.name)
            self.body_motions[name] = (body, motion, idx)
        mass = disk_mass(st.diameter, st.density)
        # derived from the state, and the kernels' scratch, by the names of the kernel
        # groups (kernels/step.py)
        self._work = {"radius": 0.5 * st.diameter, "mass": mass, "inv_mass": 1.0 / mass,
                      "inv_inertia": 1.0 / disk_inertia(mass, st.diameter),
                      "cn_wall": np.zeros(len(mass)),
                      "cell_head": np.zeros(4 * len(mass) + 64, np.int64),
                      "cell_next": np.zeros(len(mass), np.int64),
                      "flags": np.zeros(8, np.int64),  # four per step parity (the team)
                      # [code, steps done, disk, partner, drifted] (kernels/step.py)
                      "status": np.zeros(5, np.int64)}
        self._alloc_scratch()
        self._sync = np.zeros(kstep.SYNC_SIZE, np.int64)  # the thread team's barrier
        self._shares: dict = {}  # the team's load balance, by team size
        self._chooser = None  # adapt_threads
        self._apply_law(st.law)
        self._set_motion_velocities()

    @staticmethod
    def checked_threads(threads: int) -> int:
        """`threads` as an int, refused below 1 or above the threads numba has here."""
        if threads < 1:
            raise IntrudemError(f"threads must be >= 1, got {threads}")
        if threads > numba.config.NUMBA_NUM_THREADS:
            raise IntrudemError(f"threads = {threads} exceeds the "
                                f"{numba.config.NUMBA_NUM_THREADS} threads numba can use here")
        return int(threads)

    @staticmethod
    def _checked_time_step(min_mass: float, law: ContactLaw, dt, dt_fraction,
                           force_dt: bool) -> float:
        """The time step [s] given as dt or as a fraction of dt_c, refused above
        state.MAX_DT_FRACTION dt_c unless forced."""
        if (dt is None) == (dt_fraction is None):
            raise IntrudemError("give exactly one of dt [s] and dt_fraction (of dt_c)")
        dt_c = critical_time_step(min_mass, law.kn)
        value = float(dt) if dt is not None else float(dt_fraction) * dt_c
        check_time_step(value, dt_c, force_dt)
        return value

    def set_contact_law(self, law: ContactLaw, *, dt: float | None = None,
                        dt_fraction: float | None = None, force_dt: bool = False):
        """Change the contact law (and the time step) keeping every contact history, e.g.
        to stiffen a bed prepared with a soft k_n. Time keeps its value; the motion chunks
        restart from the current step."""
        st = self.state
        st.t0, st.step0 = self.time, st.step
        st.dt = self._checked_time_step(float(self.mass.min()), law, dt, dt_fraction,
                                        force_dt)
        self._apply_law(law)
        st.counters[2] = 1  # the rebuild recomputes the pair damping coefficients

    def _apply_law(self, law: ContactLaw):
        """Copy the law and the time step into the kernel parameters."""
        st = self.state
        st.law = law
        p = st.params
        p[kstep.P_DT] = st.dt
        p[kstep.P_KN] = law.kn
        p[kstep.P_KT] = law.kt
        p[kstep.P_MU] = law.mu
        p[kstep.P_KR] = law.kr
        p[kstep.P_MU_ROLL] = law.mu_roll
        p[kstep.P_ZETA] = law.zeta
        self._work["cn_wall"][:] = 2.0 * law.zeta * np.sqrt(law.kn * self.mass)

    def drive(self, name: str, trajectory: Trajectory | None):
        """Make sphero-line `name` follow trajectory(t) -> centre (x, y) [m] from now on
        (None: hold it still). The motion chunks restart at the current step."""
        w = self.wall_index(name)
        self._refuse_driven([w], name)
        st = self.state
        st.t0, st.step0 = self.time, st.step
        if trajectory is None:
            self.motions.pop(name, None)
            st.walls[w, 6:8] = 0.0
        else:
            self.motions[name] = trajectory
        self._set_motion_velocities()
        st.counters[2] = 1

    # ---------------------------------------------------------------- buffers
    def _alloc_scratch(self):
        """The kernels' scratch sized to the lists' capacities."""
        cap = self.state.pair_i.shape[0]
        w = self._work
        w["pair_buf"] = np.zeros((cap, 3))  # a team's pairs across domains: fx, fy, torque_i
        w["old_j"] = np.zeros(cap, np.int64)
        w["old_ft"] = np.zeros(cap)
        w["old_mr"] = np.zeros(cap)
        w["old_fn"] = np.zeros(cap)
        w["old_istart"] = np.zeros(self.state.istart.shape[0], np.int64)
        w["wc_buf"] = np.zeros((self.state.wc_p.shape[0], 3))
        self._cross = np.zeros(2 * cap, np.int64)  # the team's pairs across domains

    def _grow_pairs(self, cap: int, keep: int):
        """Pair list capacity `cap`, the first `keep` entries kept."""
        st = self.state
        for name in ("pair_i", "pair_j", "pair_cn", "pair_ft", "pair_mr", "pair_fn"):
            old = getattr(st, name)
            new = np.zeros(cap, old.dtype)
            new[:keep] = old[:keep]
            setattr(st, name, new)
        st.jpairs = np.zeros(cap, np.int64)
        self._alloc_scratch()

    def _grow_wall_candidates(self, cap: int):
        st = self.state
        st.wc_p = np.zeros(cap, np.int64)
        st.wc_w = np.zeros(cap, np.int64)
        self._alloc_scratch()

    # ---------------------------------------------------------------- stepping
    def _groups(self):
        """The kernel's array groups (kernels/step.py), filled by name from the state,
        then from the derived arrays and the scratch."""
        st, work = self.state, self._work
        return tuple(group(*(getattr(st, name) if name in STATE_ARRAYS else work[name]
                             for name in group._fields))
                     for group in (kstep.Disks, kstep.PairList, kstep.WallList, kstep.Control))

    def _advance(self, n_steps: int):
        """One or more kernel calls for n_steps, regrowing the lists when they overflow."""
        st = self.state
        remaining = n_steps
        drifted = False  # a call ended by a list overflow had begun the next step
        while True:
            groups = self._groups()
            if self.threads > 1:
                numba.set_num_threads(self.threads)
                bounds = np.zeros((4, self.threads + 1), np.int64)  # the team's plan
                share, clock = self._balance(self.threads)
                kstep.run_steps_team(remaining, drifted, self.threads, self._sync,
                                     self._cross, bounds, share, clock, *groups)
            else:
                kstep.run_steps(remaining, drifted, *groups)
            status = self._work["status"]
            drifted = bool(status[4])
            code, done = int(status[0]), int(status[1])
            st.step += done
            st.steps_in_mean += done
            remaining -= done
            if code == neighbours.OK:
                return
            if code == neighbours.PAIR_OVERFLOW:
                self._grow_pairs(int(1.5 * st.counters[4]) + 64, keep=int(st.counters[0]))
                st.counters[2] = 1
            elif code == neighbours.WALL_OVERFLOW:
                self._grow_wall_candidates(int(1.5 * st.counters[4]) + 64)
                st.counters[2] = 1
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
        status = self._work["status"]
        p, other = int(status[2]), int(status[3])
        where = f"step {self.step} (t = {self.time:.6g} s)"
        limit = 100 * self.max_overlap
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
        st = self.state
        st.params[kstep.P_DT] = 0.0
        try:
            self._advance(1)
        finally:
            st.params[kstep.P_DT] = st.dt
        st.step -= 1
        self._clear_means()
        st.counters[2] = 1  # rebuild with the real dt's prediction on the next call

    def _clear_means(self):
        """Start the means of the loads (and of the spring forces) afresh."""
        st = self.state
        st.wall_force_sum[:] = 0.0
        st.body[:, kstep.B_SUM_X:kstep.B_SUM_Y + 1] = 0.0
        st.steps_in_mean = 0

    def _set_motion_velocities(self):
        """Velocity of each driven line over the current motion chunk [m/s], and each
        driven body's velocity and angular velocity [rad/s]: on a chunk boundary its
        lines are put exactly where its pose motion has them."""
        st = self.state
        c = st.motion_chunk
        k0 = st.step0 + ((st.step - st.step0) // c) * c
        t0 = st.t0 + (k0 - st.step0) * st.dt
        t1 = st.t0 + (k0 + c - st.step0) * st.dt
        for name, trajectory in self.motions.items():
            w = self.wall_index(name)
            a = trajectory(t0)
            b = trajectory(t1)
            if st.step == k0:  # on a chunk boundary the line sits exactly on the path
                if st.wall_spin[w, 0] != 0.0:  # a turning line: the path is its pivot's
                    st.walls[w, 0:2] += np.asarray(a) - st.wall_spin[w, 1:3]
                    st.wall_spin[w, 1:3] = a
                else:
                    st.walls[w, 0], st.walls[w, 1] = a
            st.walls[w, 6] = (b[0] - a[0]) / (t1 - t0)
            st.walls[w, 7] = (b[1] - a[1]) / (t1 - t0)
        for name, (body, motion, idx) in self.body_motions.items():
            a, b = pose(motion, t0), pose(motion, t1)
            if st.step == k0:
                st.walls[idx, 0:6] = body.rows(a[:2], a[2])
                st.wall_spin[idx, 1] = a[0]
                st.wall_spin[idx, 2] = a[1]
            st.wall_spin[idx, 0] = (b[2] - a[2]) / (t1 - t0)
            st.walls[idx, 6] = (b[0] - a[0]) / (t1 - t0)
            st.walls[idx, 7] = (b[1] - a[1]) / (t1 - t0)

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
        st = self.state
        if not keep_mean:
            self._clear_means()
        remaining = int(n_steps)
        while remaining > 0:
            self._set_motion_velocities()
            to_boundary = st.motion_chunk - (st.step - st.step0) % st.motion_chunk
            driven = self.motions or self.body_motions
            n = min(remaining, to_boundary) if driven else remaining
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
        self._refuse_driven([w], name)
        st = self.state
        st.walls[w, 0:2] = centre
        st.walls[w, 6:8] = 0.0
        st.counters[2] = 1

    def turn(self, name: str, omega: float, pivot: tuple[float, float] | None = None):
        """Turn sphero-line `name` at `omega` [rad/s] (counter-clockwise) about `pivot`
        [m] (default its centre) from now on; 0 stops it. The pivot moves with the line's
        velocity: the trajectory of a driven line that turns is its pivot's path (drive
        it after turn(), with a path that starts at the pivot). A disk touching the line
        meets its material velocity v + omega x r."""
        w = self.wall_index(name)
        self._refuse_driven([w], name)
        if not math.isfinite(omega):
            raise IntrudemError(f"sphero-line {name!r}: omega must be finite, got {omega!r}")
        st = self.state
        centre = st.walls[w, 0:2]
        p = centre if pivot is None else np.asarray(pivot, dtype=float)
        if not np.all(np.isfinite(p)):
            raise IntrudemError(f"sphero-line {name!r}: the pivot must be finite")
        st.wall_spin[w] = (float(omega), float(p[0]), float(p[1]))
        st.counters[2] = 1

    def wall_axis(self, name: str) -> np.ndarray:
        """Unit vector (u_x, u_y) along a sphero-line's axis now."""
        return self.state.walls[self.wall_index(name), 2:4].copy()

    # ---------------------------------------------------------------- bodies (issue 16)
    def _body_lines(self, name: str, body=None) -> np.ndarray:
        """Indices of body `name`'s sphero-lines: the line called `name`, or those called
        `name:0`, `name:1`, ... (as Body.place names them; as many as `body` has)."""
        names = self.wall_names
        idx = [k for k, n in enumerate(names) if body_of(n) == name]
        if not idx:
            raise IntrudemError(f"no body or sphero-line called {name!r}; known: {names}")
        if body is not None and len(idx) != len(body.segments):
            raise IntrudemError(f"body {name!r} has {len(body.segments)} segments but the "
                                f"cell has {len(idx)} sphero-lines of that name")
        return np.array(idx, dtype=np.int64)

    def _refuse_driven(self, idx, name: str):
        """A one-line error when a line of `idx` is already driven some other way."""
        st = self.state
        for w in idx:
            if st.wall_body[w] != 0:
                raise IntrudemError(f"{name!r}: sphero-line {st.wall_names[w]!r} is driven "
                                    "by a spring")
            if any(w in lines for _, _, lines in self.body_motions.values()):
                raise IntrudemError(f"{name!r}: sphero-line {st.wall_names[w]!r} belongs "
                                    "to a driven body")

    def drive_body(self, body, motion):
        """Drive rigid body `body` (bodies.Body; its lines in the cell as `body.place`
        names them) along motion(t) -> (x, y[, angle]) [m, rad], the pose of its
        reference point (trajectories.pose; None: hold it still where it is). On each
        motion chunk its lines translate and turn about the reference point at the
        chunk's mean rates, so the pose is exact at the chunk boundaries; the disks
        meet the material velocity v + omega x r."""
        idx = self._body_lines(body.name, body)
        st = self.state
        previous = self.body_motions.pop(body.name, None)
        try:
            self._refuse_driven(idx, body.name)
            if motion is not None:
                pose(motion, self.time)
        except (TypeError, ValueError, IntrudemError) as err:
            if previous is not None:
                self.body_motions[body.name] = previous
            raise IntrudemError(f"body {body.name!r}: {err}") from None
        for w in idx:
            self.motions.pop(st.wall_names[w], None)
        if motion is None:
            st.walls[idx, 6:8] = 0.0
            st.wall_spin[idx, 0] = 0.0
        else:
            self.body_motions[body.name] = (body, motion, idx)
        st.t0, st.step0 = self.time, st.step
        self._set_motion_velocities()
        st.counters[2] = 1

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
        idx = self._body_lines(name)
        self._refuse_driven(idx, name)
        st = self.state
        if any(st.wall_names[w] in self.motions or st.wall_spin[w, 0] != 0.0 for w in idx):
            raise IntrudemError(f"body {name!r} is driven or turning; a spring-driven body "
                                "must be neither")
        check_positive(f"body {name!r}: mass", mass, "kg/m")
        for what, v in (("stiffness", stiffness), ("damping", damping)):
            if not (math.isfinite(v) and v >= 0.0):
                raise IntrudemError(f"body {name!r}: {what} must be >= 0, got {v!r}")
        # the body's own stability: its contacts' and its spring's periods resolved
        dt_body = min(math.sqrt(mass / st.law.kn),
                      math.sqrt(mass / stiffness) if stiffness > 0 else math.inf)
        if st.dt > 0.2 * dt_body:
            raise IntrudemError(f"body {name!r}: dt = {st.dt:.3g} s exceeds 0.2 "
                                f"sqrt(m / k) = {0.2 * dt_body:.3g} s for its mass {mass:g} "
                                "kg/m; give it more mass or a softer spring")
        va = np.asarray(anchor_velocity, dtype=float)
        f0 = np.asarray(preload, dtype=float)
        if f0.shape != (2,) or not np.all(np.isfinite(f0)) or (stiffness == 0 and f0.any()):
            raise IntrudemError(f"body {name!r}: preload must be a finite (x, y) pair, "
                                "zero without a spring")
        ref = (st.walls[idx[0], 0:2] if reference is None
               else np.asarray(reference, dtype=float))
        if va.shape != (2,) or ref.shape != (2,) or not np.all(np.isfinite([*va, *ref])):
            raise IntrudemError(f"body {name!r}: anchor_velocity and reference must be "
                                "finite (x, y) pairs")
        row = np.zeros(kstep.N_BODY)
        row[kstep.B_MASS], row[kstep.B_K], row[kstep.B_C] = mass, stiffness, damping
        row[kstep.B_X:kstep.B_Y + 1] = ref
        row[kstep.B_AX:kstep.B_AY + 1] = ref
        row[kstep.B_AVX:kstep.B_AVY + 1] = va
        if stiffness > 0:  # the anchor's offset at zero force: K (0 - offset) = preload
            row[kstep.B_OX:kstep.B_OY + 1] = -f0 / stiffness
        row[kstep.B_FREE_X], row[kstep.B_FREE_Y] = float(free[0]), float(free[1])
        # starts at rest in its free directions, with the anchor in the locked ones
        row[kstep.B_VX] = 0.0 if free[0] else va[0]
        row[kstep.B_VY] = 0.0 if free[1] else va[1]
        st.body = np.vstack([st.body, row])
        st.wall_body[idx] = len(st.body)
        st.walls[idx, 6:8] = row[kstep.B_VX:kstep.B_VY + 1]
        st.counters[2] = 1

    def is_spring_driven(self, name: str) -> bool:
        """Is body `name` pulled through a spring (spring_drive)?"""
        return bool(self.state.wall_body[self._body_lines(name)[0]] != 0)

    def _spring_index(self, name: str) -> int:
        idx = self._body_lines(name)
        b = int(self.state.wall_body[idx[0]])
        if b == 0:
            raise IntrudemError(f"body {name!r} is not spring-driven")
        return b - 1

    def body_names(self) -> list[str]:
        """The bodies in the cell: each line's name up to a final ':k' (a plain line is
        a body of its own)."""
        return list(dict.fromkeys(body_of(n) for n in self.wall_names))

    def body_pose(self, name: str) -> np.ndarray:
        """(x [m], y [m], angle [rad]) of body `name`'s reference point now: a driven
        body's from its motion (the angle its turn since the start, unwrapped), a
        spring-driven one's from its integration (angle 0: it does not turn). Any other
        has no reference point of its own: a turning line's pivot, a still line's centre,
        the mean of several lines' centres, with the first line's axis angle (drive the
        body, even with a still motion, to have its own)."""
        st = self.state
        if name in self.body_motions:
            return np.array(pose(self.body_motions[name][1], self.time))
        idx = self._body_lines(name)
        if st.wall_body[idx[0]] != 0:  # it does not turn: its angle stays 0
            ref = st.body[st.wall_body[idx[0]] - 1, kstep.B_X:kstep.B_Y + 1]
            return np.array([ref[0], ref[1], 0.0])
        if st.wall_spin[idx[0], 0] != 0.0:  # a turning line: its pivot
            ref = st.wall_spin[idx[0], 1:3]
        elif len(idx) > 1:
            ref = st.walls[idx, 0:2].mean(axis=0)
        else:
            ref = st.walls[idx[0], 0:2]
        u = st.walls[idx[0], 2:4]
        return np.array([ref[0], ref[1], math.atan2(u[1], u[0])])

    def body_load(self, name: str, mean: bool = True) -> np.ndarray:
        """(F_x [N/m], F_y [N/m], torque [N] about the body's reference point) of the disks
        on body `name`: the mean over the last `run` call (mean) or the last step. A
        mean's torque takes each line's lever arm now: exact for a body that does not
        turn or whose lines are centred on the reference, otherwise off by about
        (lever arm) x omega x (the call's duration) relative."""
        st = self.state
        idx = self._body_lines(name)
        f = (st.wall_force_sum[idx] / max(st.steps_in_mean, 1) if mean
             else st.wall_force[idx])
        arm = st.walls[idx, 0:2] - self.body_pose(name)[:2]
        torque = f[:, 2].sum() + (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0]).sum()
        return np.array([f[:, 0].sum(), f[:, 1].sum(), torque])

    def spring_force(self, name: str, mean: bool = True) -> np.ndarray:
        """(F_x, F_y) [N/m] of the spring (and dashpot) on spring-driven body `name`: the
        mean over the last `run` call, or at the last step."""
        st = self.state
        row = st.body[self._spring_index(name)]
        if mean:
            return row[kstep.B_SUM_X:kstep.B_SUM_Y + 1] / max(st.steps_in_mean, 1)
        return row[kstep.B_FX:kstep.B_FY + 1].copy()

    def body_velocity(self, name: str) -> np.ndarray:
        """(v_x, v_y) [m/s] of body `name`'s reference point (a spring-driven body's at
        the last half step, as the leapfrog keeps it) and omega [rad/s]."""
        st = self.state
        idx = self._body_lines(name)
        w = idx[0]
        if st.wall_body[w] != 0:
            v = st.body[st.wall_body[w] - 1, kstep.B_VX:kstep.B_VY + 1]
        else:
            v = st.walls[w, 6:8]
        return np.array([v[0], v[1], st.wall_spin[w, 0]])

    def anchor_position(self, name: str) -> np.ndarray:
        """(x, y) [m] of the far end of spring-driven body `name`'s spring."""
        row = self.state.body[self._spring_index(name)]
        return row[kstep.B_AX:kstep.B_AY + 1].copy()

    def sort_spatially(self) -> np.ndarray:
        """Renumber the disks by height, then x, keeping every contact and its history.

        Neighbours then have close indices: the pair list walks memory in order, and the
        index ranges of a thread team are horizontal bands with few pairs across them
        (a hopper-filled bed otherwise mixes its indices: 13 % of the pairs crossed the
        middle of the 1600-disk bed, 1.5 % once sorted). Results stay those of the same
        physics, not the same bits (sums run in another order). Returns the order: new
        disk k is old disk order[k]."""
        st = self.state
        n = len(st.diameter)
        order = np.lexsort((st.position[:, 0], st.position[:, 1]))
        new_index = np.empty(n, np.int64)
        new_index[order] = np.arange(n)
        for name in ("position", "velocity", "spin", "diameter", "force", "torque",
                     "pos_build", "wall_ft", "wall_mr", "wall_fn"):
            setattr(st, name, np.ascontiguousarray(getattr(st, name)[order]))
        for name in ("radius", "mass", "inv_mass", "inv_inertia", "cn_wall"):
            self._work[name] = np.ascontiguousarray(self._work[name][order])
        # the pair list, renumbered and sorted again by (i, j) with i < j; swapping a
        # pair turns its normal and tangent around: F_t keeps its value, M_r (on i)
        # changes sign
        k = int(st.counters[0])
        i, j = new_index[st.pair_i[:k]], new_index[st.pair_j[:k]]
        ft, mr, fn = st.pair_ft[:k].copy(), st.pair_mr[:k].copy(), st.pair_fn[:k].copy()
        swap = i > j
        i, j = np.where(swap, j, i), np.where(swap, i, j)
        mr = np.where(swap, -mr, mr)
        rows = np.lexsort((j, i))
        st.pair_i[:k], st.pair_j[:k] = i[rows], j[rows]
        st.pair_ft[:k], st.pair_mr[:k], st.pair_fn[:k] = ft[rows], mr[rows], fn[rows]
        st.istart[:] = np.searchsorted(st.pair_i[:k], np.arange(n + 1))
        st.counters[2] = 1
        self._advance(0)  # lists rebuilt at once, histories carried over by (i, j)
        return order

    @property
    def max_overlap(self) -> float:
        """Overlap above which a run stops, as a fraction of a diameter [-]."""
        return float(self.state.params[kstep.P_MAX_OVERLAP])

    @max_overlap.setter
    def max_overlap(self, value: float):
        check_positive("max_overlap", value)
        self.state.params[kstep.P_MAX_OVERLAP] = value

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
        sim.threads = cls.checked_threads(threads)
        sim.state = state.copy()
        # motions attached here keep the driven lines where the state has them
        sim._setup(motions, bodies)
        return sim

    # ---------------------------------------------------------------- read back
    @property
    def position(self) -> np.ndarray:
        """(N, 2) [m], the state's own array (writes go into the state)."""
        return self.state.position

    @position.setter
    def position(self, value):
        self.state.position[...] = value

    @property
    def velocity(self) -> np.ndarray:
        """(N, 2) [m/s], the state's own array."""
        return self.state.velocity

    @velocity.setter
    def velocity(self, value):
        self.state.velocity[...] = value

    @property
    def spin(self) -> np.ndarray:
        """(N,) [rad/s], the state's own array."""
        return self.state.spin

    @spin.setter
    def spin(self, value):
        self.state.spin[...] = value

    @property
    def force(self) -> np.ndarray:
        """(N, 2) [N/m] total force on each disk at the last step, gravity included."""
        return self.state.force

    @property
    def torque(self) -> np.ndarray:
        """(N,) [N] torque on each disk at the last step (N m per metre of depth)."""
        return self.state.torque

    @property
    def diameter(self) -> np.ndarray:
        """(N,) [m]."""
        return self.state.diameter

    @property
    def radius(self) -> np.ndarray:
        """(N,) [m]."""
        return self._work["radius"]

    @property
    def mass(self) -> np.ndarray:
        """(N,) [kg/m]."""
        return self._work["mass"]

    @property
    def particles(self) -> Particles:
        """The disks as they are now (a copy)."""
        st = self.state
        return Particles(st.position, st.diameter, st.density, st.velocity, st.spin)

    @property
    def law(self) -> ContactLaw:
        return self.state.law

    @property
    def wall_names(self) -> list[str]:
        return self.state.wall_names

    @property
    def walls(self) -> np.ndarray:
        """(W, 8) sphero-line rows [cx, cy, ux, uy, half length, radius, vx, vy] (a copy;
        move lines with `place` or `drive`)."""
        return self.state.walls.copy()

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self.state.dt

    @property
    def dt_critical(self) -> float:
        """dt_c = sqrt(m_min/k_n) [s]."""
        return critical_time_step(float(self.mass.min()), self.law.kn)

    @property
    def skin(self) -> float:
        """Verlet skin [m]."""
        return self.state.skin

    @property
    def step(self) -> int:
        return self.state.step

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        st = self.state
        return st.t0 + (st.step - st.step0) * st.dt

    @property
    def gravity(self) -> tuple[float, float]:
        """Gravitational acceleration (g_x, g_y) [m/s^2]."""
        p = self.state.params
        return float(p[kstep.P_GX]), float(p[kstep.P_GY])

    def wall_index(self, name: str) -> int:
        try:
            return self.wall_names.index(name)
        except ValueError:
            raise IntrudemError(f"no sphero-line called {name!r}; known: "
                                f"{self.wall_names}") from None

    def wall_position(self, name: str) -> np.ndarray:
        """Centre (x, y) [m] of a sphero-line."""
        return self.state.walls[self.wall_index(name), :2].copy()

    def wall_velocity(self, name: str) -> np.ndarray:
        """Velocity (v_x, v_y) [m/s] a sphero-line moves with from now on."""
        return self.state.walls[self.wall_index(name), 6:8].copy()

    def wall_load(self, name: str) -> np.ndarray:
        """(F_x [N/m], F_y [N/m], torque [N] about the line's centre) of the disks on the
        line at the last step."""
        return self.state.wall_force[self.wall_index(name)].copy()

    def mean_wall_force(self, name: str) -> np.ndarray:
        """The same as `wall_load`, averaged over the steps of the last `run` call."""
        k = max(self.state.steps_in_mean, 1)
        return self.state.wall_force_sum[self.wall_index(name)] / k

    @property
    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J/m]."""
        st = self.state
        v2 = np.einsum("ij,ij->i", st.velocity, st.velocity)
        return float(0.5 * np.sum(self.mass * v2)
                     + 0.5 * np.sum(st.spin ** 2 / self._work["inv_inertia"]))

    @property
    def potential_energy(self) -> float:
        """Gravitational potential energy of the disks, -sum m g.r [J/m] (zero at the
        origin)."""
        gx, gy = self.gravity
        pos = self.state.position
        return float(-np.sum(self.mass * (gx * pos[:, 0] + gy * pos[:, 1])))

    def contacts(self) -> Contacts:
        """All touching pairs (disk-disk and disk-sphero-line) at the current state."""
        st, radius = self.state, self.radius
        npairs = int(st.counters[0])
        i = st.pair_i[:npairs]
        j = st.pair_j[:npairs]
        branch = st.position[i] - st.position[j]
        dist = np.hypot(branch[:, 0], branch[:, 1])
        overlap = dist - radius[i] - radius[j]
        touch = overlap < 0
        i, j, dist, overlap, branch = i[touch], j[touch], dist[touch], overlap[touch], branch[touch]
        normal = branch / dist[:, None]
        point = st.position[i] - (radius[i] + 0.5 * overlap)[:, None] * normal
        sel = np.nonzero(touch)[0]
        fn, ft, mr = st.pair_fn[sel], st.pair_ft[sel], st.pair_mr[sel]

        nwc = int(st.counters[1])
        wp, ww = st.wc_p[:nwc], st.wc_w[:nwc]
        wn = np.zeros((nwc, 2))
        wov = np.zeros(nwc)
        wall_geometry(st.position, radius, st.walls, wp, ww, wov, wn)
        wt = wov < 0
        wp, ww, wn, wov = wp[wt], ww[wt], wn[wt], wov[wt]
        wpoint = st.position[wp] - (radius[wp] + 0.5 * wov)[:, None] * wn

        fn_all = np.concatenate([fn, st.wall_fn[wp, ww]])
        ft_all = np.concatenate([ft, st.wall_ft[wp, ww]])
        with np.errstate(invalid="ignore", divide="ignore"):
            mu_star = np.where(fn_all > 0, ft_all / (self.law.mu * fn_all), 0.0)
        if self.law.mu == 0:
            mu_star = np.zeros_like(fn_all)
        return Contacts(
            i=np.concatenate([i, wp]), j=np.concatenate([j, -1 - ww]),
            point=np.concatenate([point, wpoint]), normal=np.concatenate([normal, wn]),
            overlap=np.concatenate([overlap, wov]), normal_force=fn_all,
            tangential_force=ft_all,
            rolling_moment=np.concatenate([mr, st.wall_mr[wp, ww]]), mu_star=mu_star,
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
