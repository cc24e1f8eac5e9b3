"""Sphero-lines and bodies of an EngineState by name, with one-line errors for unknown
names. A body is a line NAME or the lines NAME:0, NAME:1, ... (state.body_of)."""
from __future__ import annotations

import numpy as np

from ..errors import IntrudemError
from .state import EngineState, body_of


def wall_index(state: EngineState, name: str) -> int:
    """Row of sphero-line `name` in state.walls."""
    try:
        return state.wall_names.index(name)
    except ValueError:
        raise IntrudemError(f"no sphero-line called {name!r}; known: "
                            f"{state.wall_names}") from None


def body_lines(state: EngineState, name: str, body=None) -> np.ndarray:
    """(K,) int64 rows of body `name`'s sphero-lines: the line called `name`, or those
    called `name:0`, `name:1`, ... (as Body.place names them; as many as `body` has)."""
    names = state.wall_names
    idx = [k for k, n in enumerate(names) if body_of(n) == name]
    if not idx:
        raise IntrudemError(f"no body or sphero-line called {name!r}; known: {names}")
    if body is not None and len(idx) != len(body.segments):
        raise IntrudemError(f"body {name!r} has {len(body.segments)} segments but the "
                            f"cell has {len(idx)} sphero-lines of that name")
    return np.array(idx, dtype=np.int64)


def body_names(state: EngineState) -> list[str]:
    """The bodies in the cell: each line's name up to a final ':k' (a plain line is a
    body of its own)."""
    return list(dict.fromkeys(body_of(n) for n in state.wall_names))
