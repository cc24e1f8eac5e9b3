"""Reports of a run: every analysis in stages (pulloff.py; a turning or spring-driven
intruder's torque and slips in turning.py), the headline rows (numbers.py), the
stiffness study's verdicts for the run (verdicts.py), and one page writer
(page.py: summary.json and report.html from templates/, html.py)."""
from .pulloff import Report, ReportMaps, ReportResults, render_html
from .._compat import moved

__all__ = ["Report", "ReportMaps", "ReportResults", "render_html"]

# any other name of the old module intrudem.report
__getattr__ = moved("intrudem.report", "intrudem.report.pulloff")
