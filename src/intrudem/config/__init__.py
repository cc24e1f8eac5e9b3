"""Settings of a run: the validated schema (`Config`, schema.py), the presets and the
loading of TOML files and dicts (schema.py), and the cell's geometry that follows from
them (geometry.py: walls, intruder, the hopper's lattice), the numbers that follow from
them (physics.py: contact laws, time steps) and the checks across sections (checks.py). The constants and choices
are those of docs/model.md; docs/configuration.md lists every key."""
from .physics import PAPER_DT
from .schema import (FAST_KN, PRESETS, SOFT_FILL_KN, Config, flatten, from_dict, from_toml,
                     load, preset, reference_markdown, usable_threads)
from .._compat import moved

__all__ = ["Config", "FAST_KN", "PAPER_DT", "PRESETS", "SOFT_FILL_KN", "flatten",
           "from_dict", "from_toml", "load", "preset", "reference_markdown",
           "usable_threads"]

# any other name of the old module intrudem.config
__getattr__ = moved("intrudem.config", "intrudem.config.schema")
