"""Render report sections to one self-contained HTML page (figures as PNG files beside it)."""

from __future__ import annotations

import html
import math
import re
from datetime import UTC, datetime

from .model import Section, Table

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#1b1f24;line-height:1.45}
h1{margin-bottom:.2em} h2{border-bottom:2px solid #d0d7de;padding-bottom:.2em;margin-top:2em}
nav ol{columns:2;column-gap:2.5em;padding-left:2em} nav li{break-inside:avoid}
.tw{overflow-x:auto;max-width:100%;margin:0 0 1em}
table{border-collapse:collapse;font-size:.9em}
th,td{border:1px solid #d0d7de;padding:.25em .6em;text-align:right;vertical-align:top}
th{background:#f6f8fa} th.t,td.t{text-align:left} td.t{overflow-wrap:break-word;min-width:6em}
p,figcaption{overflow-wrap:break-word}
@media (max-width:640px){body{margin:1em auto;padding:0 .6em} nav ol{columns:1}
h1{font-size:1.5em} table{font-size:.8em}}
.tcap{font-weight:600;margin:1.2em 0 .3em} figure{margin:1.2em 0}
figure img{max-width:100%;border:1px solid #eaeef2} figcaption{font-size:.9em;color:#57606a}
.note{font-size:.85em;color:#57606a} .verdict td.best{background:#dafbe1;font-weight:600}
.meta{color:#57606a;font-size:.9em} code{background:#f6f8fa;padding:0 .2em}
"""


#: values smaller than this are round-off of a zero (9.1e-13, -7.2e-16) and print as 0
NOISE = 1e-9


def fmt_cell(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "not reached"
        if abs(v) < NOISE:
            return "0"
        if abs(v) >= 1e4:
            return f"{v:,.0f}"
        return f"{v:.4g}"
    return html.escape(str(v))


def _value(v):
    return v["value"] if isinstance(v, dict) and "best" in v else v


_NUMBER = re.compile(r"^\s*[<>≈≤≥]?\s*[-+−]?(\d|\.\d)")


def _text_column(t: Table, j: int) -> bool:
    """A column of words (left-aligned, header too); numbers, printed numbers ('0.447',
    '-1.1 ± j1.5', '<0.1') and '—' align right."""
    vals = [_value(r[j]) for r in t.rows if _value(r[j]) is not None]
    words = [v for v in vals if isinstance(v, str) and not _NUMBER.match(v)]
    return bool(words)


def _table(t: Table) -> str:
    text = [_text_column(t, j) for j in range(len(t.columns))]
    head = "".join(
        ('<th class="t">' if text[j] else "<th>") + f"{html.escape(c)}</th>"
        for j, c in enumerate(t.columns)
    )
    body = []
    for row in t.rows:
        cells = []
        for j, v in enumerate(row):
            cls = ["t"] if text[j] else []
            if isinstance(v, dict) and "best" in v:
                cls.append("best")
                v = v["value"]
            attr = f' class="{" ".join(cls)}"' if cls else ""
            cells.append(f"<td{attr}>{fmt_cell(v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    note = f'<p class="note">{html.escape(t.note)}</p>' if t.note else ""
    cls = ' class="verdict"' if t.title.lower().startswith("verdict") else ""
    # the title stays outside the horizontally scrolling wrapper, so a narrow screen reads it
    return (
        f'<p class="tcap">{html.escape(t.title)}</p><div class="tw"><table{cls}><thead><tr>'
        f"{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>{note}"
    )


def render(title: str, sections: list[Section], meta: str) -> str:
    toc = "".join(f'<li><a href="#{s.key}">{html.escape(s.title)}</a></li>' for s in sections)
    parts = []
    for s in sections:
        parts.append(f'<section id="{s.key}"><h2>{html.escape(s.title)}</h2>')
        parts.extend(f"<p>{p}</p>" for p in s.text)  # section text is trusted, may hold <code>
        parts.extend(_table(t) for t in s.tables)
        for f in s.figures:
            parts.append(
                f'<figure><img src="{html.escape(f.path)}" alt="{html.escape(f.caption)}"'
                f' loading="eager"><figcaption>{html.escape(f.caption)}</figcaption>'
                "</figure>"
            )
        parts.append("</section>")
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>"
        f'<h1>{html.escape(title)}</h1><p class="meta">{html.escape(meta)} — generated {stamp}'
        f" by vsatctl</p><nav><ol>{toc}</ol></nav>{''.join(parts)}</body></html>\n"
    )
