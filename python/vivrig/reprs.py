"""How results show themselves in a notebook: one small HTML table, every value escaped (a rig's
name or a run's reason is user text and must not become markup)."""

from __future__ import annotations

from collections.abc import Iterable
from html import escape


def html_table(title: str, rows: Iterable[tuple[str, str]]) -> str:
    """A two-column table with a caption, for `_repr_html_`."""
    cell = "<tr><th style='text-align:left'>{}</th><td style='text-align:right'>{}</td></tr>"
    body = "".join(cell.format(escape(str(k)), escape(str(v))) for k, v in rows)
    return f"<table><caption style='text-align:left'><b>{escape(title)}</b></caption>{body}</table>"
