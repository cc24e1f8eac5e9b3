"""Settings of a run: the validated schema (`Config`), the presets and the loading of
TOML files and dicts (schema.py); what follows from them: the cell's geometry
(geometry.py: walls, intruder, the hopper's lattice) and the numbers (physics.py:
contact laws, time steps); the checks across sections (checks.py); sweep files and
manifests (sweep.py). The constants and choices are those of docs/model.md;
docs/configuration.md lists every key."""
from .physics import PAPER_DT
from .schema import (FAST_KN, PRESETS, SOFT_FILL_KN, Config, flatten, from_dict, from_toml,
                     load, preset, reference_markdown, usable_threads)
from .._compat import moved

__all__ = ["Config", "FAST_KN", "PAPER_DT", "PRESETS", "SOFT_FILL_KN", "flatten",
           "from_dict", "from_toml", "load", "preset", "reference_markdown",
           "usable_threads"]

# any other name of the old module intrudem.config
__getattr__ = moved("intrudem.config", "intrudem.config.schema")
