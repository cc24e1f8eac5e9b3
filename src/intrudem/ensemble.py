"""Deprecated path: this module is now `intrudem.study.ensemble`."""
from ._compat import moved

__getattr__ = moved("intrudem.ensemble", "intrudem.study.ensemble")
