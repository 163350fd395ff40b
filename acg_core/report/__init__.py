"""``acg report``: figures and tables of a run or study directory, from its stores.

:func:`build_report` (:mod:`.build`) reads the directory (:mod:`.data`), computes the tables
(:mod:`.tables`), draws the figures (:mod:`.figures`) and writes them as PNG or SVG files, or
as one self-contained HTML page (:mod:`.html`) with a GIF of each method's final policy on the
target when the policies are stored (:mod:`.watch`); the tables are always written as CSV and
as ``report.json`` too. Nothing is retrained. A replay's report (``acg train``): :mod:`.train`.
"""

from __future__ import annotations

from acg_core.report.build import FORMATS, REPORT_SCHEMA, Report, build_report
from acg_core.report.data import load
from acg_core.report.tables import Tables, text_summary

__all__ = [
    "FORMATS",
    "REPORT_SCHEMA",
    "Report",
    "Tables",
    "build_report",
    "load",
    "text_summary",
]
