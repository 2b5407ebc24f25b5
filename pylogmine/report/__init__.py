"""HTML reports (jinja2 + matplotlib, images embedded): `write_report` for a learning run."""

from .learn import render_report, write_report

__all__ = ["render_report", "write_report"]
