"""Deprecated path: this module is now `intrudem.fields.surface`."""
from ._compat import moved

__getattr__ = moved("intrudem.surface", "intrudem.fields.surface")
