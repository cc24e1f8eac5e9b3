"""Deprecated path: this module is now `intrudem.study.convergence`."""
from ._compat import moved

__getattr__ = moved("intrudem.convergence", "intrudem.study.convergence")
