"""HTML tables of the report (cells escaped)."""

from __future__ import annotations

import html

__all__ = ["html_table"]


def html_table(header, rows) -> str:
    """A ``<table>`` with the header row ``header`` and the body ``rows`` (any values,
    shown as ``str``, escaped)."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
