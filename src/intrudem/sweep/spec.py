"""Deprecated path: this module is now `intrudem.config.sweep`."""
from .._compat import moved

__getattr__ = moved("intrudem.sweep.spec", "intrudem.config.sweep")
