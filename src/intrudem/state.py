"""Deprecated path: this module is now `intrudem.engine.state`."""
from ._compat import moved

__getattr__ = moved("intrudem.state", "intrudem.engine.state")
