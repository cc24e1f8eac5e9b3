"""Deprecated path: this module is now `intrudem.study.archive`."""
from .._compat import moved

__getattr__ = moved("intrudem.sweep.archive", "intrudem.study.archive")
