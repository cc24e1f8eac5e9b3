"""Deprecated path: this module is now `intrudem.engine.bodies`."""
from ._compat import moved

__getattr__ = moved("intrudem.bodies", "intrudem.engine.bodies")
