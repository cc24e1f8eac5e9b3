"""Old import paths of intrudem 0.2, kept for one version: each forwards to the module's
new place in the layout (docs/architecture.md) with a DeprecationWarning."""
from __future__ import annotations

import importlib
import warnings


def moved(old: str, new: str):
    """A module `__getattr__` for the old module `old` that forwards to `new`."""

    def __getattr__(name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        warnings.warn(f"{old} moved to {new}; the old path goes in intrudem 0.4",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(new), name)

    return __getattr__
