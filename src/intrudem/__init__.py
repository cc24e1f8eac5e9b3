"""intrudem: 2D DEM of an intruder moving through a granular bed, and its analysis."""
from .engine import Simulation, critical_time_step
from .errors import IntrudemError, SimulationError
from .state import (ContactLaw, Contacts, Particles, SpheroLine, cell_walls, damping_ratio,
                    intruder)
from .trajectories import ConstantVelocity, Cyclic, Fixed

__version__ = "0.1.0"

__all__ = ["Simulation", "critical_time_step", "IntrudemError", "SimulationError",
           "ContactLaw", "Contacts", "Particles", "SpheroLine", "cell_walls", "damping_ratio",
           "intruder", "ConstantVelocity", "Cyclic", "Fixed", "__version__"]
