"""intrudem: 2D DEM of an intruder moving through a granular bed, and its analysis."""
__version__ = "0.2.0"  # first: the modules below record it in their files

from .engine import Simulation  # noqa: E402
from .errors import IntrudemError, SimulationError  # noqa: E402
from .io.runfile import open_run  # noqa: E402
from .state import (ContactLaw, Contacts, EngineState, Particles, SpheroLine,  # noqa: E402
                    cell_walls, critical_time_step, damping_ratio, intruder)
from .trajectories import ConstantVelocity, Cyclic, Fixed  # noqa: E402

__all__ = ["Simulation", "critical_time_step", "IntrudemError", "SimulationError",
           "ContactLaw", "Contacts", "EngineState", "Particles", "SpheroLine", "cell_walls",
           "damping_ratio", "intruder", "ConstantVelocity", "Cyclic", "Fixed", "open_run",
           "__version__"]
