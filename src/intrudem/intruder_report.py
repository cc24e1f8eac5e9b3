"""Deprecated path: this module is now `intrudem.report.turning`."""
from ._compat import moved

__getattr__ = moved("intrudem.intruder_report", "intrudem.report.turning")
