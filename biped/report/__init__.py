"""``biped report``: one self-contained HTML page per run folder.

``write_report(folder)`` reads a folder that ``biped learn``, ``sweep``,
``compare``, ``robustness`` or ``analyze`` wrote (:mod:`biped.report.read`,
files only) and writes ``folder/report.html`` (:mod:`biped.report.page`,
Jinja2 templates in ``templates/``).
"""

from biped.report.page import REPORT_NAME, render, write_report
from biped.report.read import TOP_DEFAULT, read_folder

__all__ = ["REPORT_NAME", "TOP_DEFAULT", "read_folder", "render", "write_report"]
