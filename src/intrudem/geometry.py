"""Deprecated path: this module is now `intrudem.config.geometry`."""
from ._compat import moved

__getattr__ = moved("intrudem.geometry", "intrudem.config.geometry")
