"""Deprecated path: this module is now `intrudem.report.numbers`."""
from ._compat import moved

__getattr__ = moved("intrudem.numbers", "intrudem.report.numbers")
