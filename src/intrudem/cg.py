"""Deprecated path: this module is now `intrudem.fields.cg`."""
from ._compat import moved

__getattr__ = moved("intrudem.cg", "intrudem.fields.cg")
