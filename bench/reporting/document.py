"""A small document model rendered to Markdown and to standalone HTML (figures embedded).

Blocks: headings, paragraphs, links, tables (a one-line title before each, as every report table
has) and figures (PNG files, embedded in the HTML as base64 so it opens from disk).
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Heading:
    text: str
    level: int = 2


@dataclass
class Paragraph:
    text: str


@dataclass
class Link:
    """A paragraph that is one link (a relative path: the report's folder is its base)."""

    text: str
    href: str
    html_href: str | None = None  # where the HTML rendering links instead (report.md → report.html)


@dataclass
class Table:
    title: str
    header: list[str]
    rows: list[list[str]]


@dataclass
class Figure:
    path: Path
    caption: str


@dataclass
class Document:
    title: str
    blocks: list = field(default_factory=list)

    def add(self, block) -> None:
        self.blocks.append(block)

    def markdown(self, base: Path) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if isinstance(b, Heading):
                out += ["#" * b.level + " " + markdown_text(b.text), ""]
            elif isinstance(b, Paragraph):
                out += [markdown_text(b.text), ""]
            elif isinstance(b, Link):
                out += [f"[{markdown_text(b.text)}]({b.href})", ""]
            elif isinstance(b, Table):
                out += [f"**{markdown_text(b.title)}**", "", "| " + " | ".join(map(markdown_text, b.header)) + " |",
                        "|" + "|".join("---" for _ in b.header) + "|"]
                out += ["| " + " | ".join(markdown_text(c) for c in row) + " |" for row in b.rows]
                out.append("")
            elif isinstance(b, Figure):
                caption = markdown_text(b.caption)
                out += [f"![{caption}]({b.path.relative_to(base).as_posix()})", "", f"*{caption}*", ""]
        return "\n".join(out)

    def html(self) -> str:
        esc = html.escape
        out = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>", f"<title>{esc(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
               "table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}"
               "th,td{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top}th{background:#eee}"
               ".title{font-weight:bold;margin-top:1em}"
               "img{max-width:100%;border:1px solid #ddd}figure{margin:1em 0}"
               "figcaption{font-style:italic;color:#444}</style></head><body>", f"<h1>{esc(self.title)}</h1>"]
        for b in self.blocks:
            if isinstance(b, Heading):
                out.append(f"<h{b.level}>{esc(b.text)}</h{b.level}>")
            elif isinstance(b, Paragraph):
                out.append(f"<p>{esc(b.text)}</p>")
            elif isinstance(b, Link):
                out.append(f"<p><a href='{esc(b.html_href or b.href)}'>{esc(b.text)}</a></p>")
            elif isinstance(b, Table):
                out.append(f"<div class='title'>{esc(b.title)}</div><table><thead><tr>"
                           + "".join(f"<th>{esc(h)}</th>" for h in b.header) + "</tr></thead><tbody>")
                for row in b.rows:
                    cells = "".join(f"<td>{_bold(esc(c))}</td>" for c in row)
                    out.append(f"<tr>{cells}</tr>")
                out.append("</tbody></table>")
            elif isinstance(b, Figure):
                data = base64.b64encode(b.path.read_bytes()).decode()
                out.append(f"<figure><img alt='{esc(b.caption)}' src='data:image/png;base64,{data}'>"
                           f"<figcaption>{esc(b.caption)}</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out)


def markdown_text(text: str) -> str:
    """Stored text made safe for a Markdown line or table cell: ``<`` and ``>`` escaped (a renderer
    shows ``<script>`` as text, never as HTML), ``|`` escaped, line breaks turned into spaces."""
    text = str(text).replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")
    return " ".join(text.splitlines())


def _bold(text: str) -> str:
    """Markdown ``**x**`` (the best value of a column) as HTML bold."""
    if text.startswith("**") and text.endswith("**") and len(text) > 4:
        return f"<b>{text[2:-2]}</b>"
    return text
