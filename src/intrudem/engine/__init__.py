"""The engine: the state of a run (`EngineState` and its parts, state.py; a new one:
build.py), the rigid bodies of sphero-lines (bodies.py), the intruder's prescribed
motions (trajectories.py) and `Simulation` (simulation.py), which steps the state with
the kernels through its collaborators: workspace.py (derived arrays, scratch, kernel
groups), team.py (threads), motions.py (prescribed motions), springs.py
(spring-driven bodies), bridges.py (liquid bridges), stepping.py (kernel calls), observables.py (what it reports),
ordering.py (renumbering), names.py (lookups), messages.py (errors that end a run).
The model it integrates is docs/model.md."""
from .bridges import BridgeLaw
from .simulation import Simulation
from .state import (ContactLaw, Contacts, EngineState, Particles, SpheroLine, cell_walls,
                    critical_time_step, damping_ratio, intruder)
from .trajectories import ConstantVelocity, Cyclic, Fixed

__all__ = ["Simulation", "BridgeLaw", "ContactLaw", "Contacts", "EngineState", "Particles", "SpheroLine",
           "cell_walls", "critical_time_step", "damping_ratio", "intruder",
           "ConstantVelocity", "Cyclic", "Fixed"]
