"""The main job: the report on a robot (parameters, modes, open-loop run, power balance)."""

from .compute import ReportData, build_report
from .html import summary, write_report

__all__ = ["ReportData", "build_report", "summary", "write_report"]
