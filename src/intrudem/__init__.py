"""intrudem: 2D DEM of an intruder moving through a granular bed, and its analysis."""
from .version import __version__
from .engine.simulation import Simulation
from .errors import IntrudemError, SimulationError
from .io.runfile import open_run
from .experiment.folder import open_experiment
from .engine.state import (ContactLaw, Contacts, EngineState, Particles, SpheroLine,
                    cell_walls, critical_time_step, damping_ratio, intruder)
from .engine.trajectories import ConstantVelocity, Cyclic, Fixed

__all__ = ["Simulation", "critical_time_step", "IntrudemError", "SimulationError",
           "ContactLaw", "Contacts", "EngineState", "Particles", "SpheroLine", "cell_walls",
           "damping_ratio", "intruder", "ConstantVelocity", "Cyclic", "Fixed", "open_run",
           "open_experiment",
           "__version__"]
