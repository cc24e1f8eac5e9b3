"""Deprecated path: this module is now `intrudem.engine.trajectories`."""
from ._compat import moved

__getattr__ = moved("intrudem.trajectories", "intrudem.engine.trajectories")
