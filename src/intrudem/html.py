"""Deprecated path: this module is now `intrudem.report.html`."""
from ._compat import moved

__getattr__ = moved("intrudem.html", "intrudem.report.html")
