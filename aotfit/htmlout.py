"""HTML for notebooks: one definition of how a result becomes a plain table.

The results of both packages show themselves in Jupyter through ``_repr_html_``; they
build it with :func:`html_table`: escaped cells, no script, no style sheet, nothing that
executes (a notebook that is not trusted shows it as it is).
"""

from __future__ import annotations

import html
import math
import re
from typing import Any, Sequence

__all__ = ["html_table"]


def _cell(x: Any) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return html.escape(str(x))


_NUMBER = re.compile(r"^[+\-−]?[0-9.][0-9.,e+\-−%]*( ?[–…-] ?[+\-−]?[0-9.][0-9.,e+\-−%]*)?$")


def _td(x: Any) -> str:
    """A cell: numbers (and ranges of them) right-aligned, text left-aligned."""
    text = _cell(x)
    align = "right" if _NUMBER.match(text) or text == "–" else "left"
    return f"<td style='text-align:{align}'>{text}</td>"


def html_table(
    headers: Sequence[str], rows: Sequence[Sequence[Any]], caption: str = "", notes=()
) -> str:
    """A plain ``<table>`` (escaped cells, right-aligned numbers), a caption and notes."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(_td(c) for c in r) + "</tr>" for r in rows)
    cap = f"<caption style='text-align:left'>{html.escape(caption)}</caption>" if caption else ""
    more = "".join(f"<p style='margin:0.2em 0'>{html.escape(n)}</p>" for n in notes)
    table = f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    return f"<div>{table}{more}</div>"
