"""Writing the report: ``report.html`` (self-contained), ``report.md`` and ``claims.json``.

The HTML embeds every figure as a base64 PNG (``data:`` URI) and its style inline: it opens
from disk, offline, and can be mailed as one file.  The Markdown links the same PNG files
(under ``figures/`` beside it).  ``claims.json`` is a list of objects with exactly the keys
``id, claim, paper, measured, verdict, command``.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from pathlib import Path

from ptc_bringup.paper.claims import CAVEAT, NOT_MEASURED, NOT_REPRODUCED, REPRODUCED
from ptc_bringup.paper.table import Row, Table

_COLOURS = {REPRODUCED: "#1b7f3b", CAVEAT: "#a86400", NOT_REPRODUCED: "#b3261e",
            NOT_MEASURED: "#555555"}
_STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; width: 100%; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.4em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; }
td.verdict { font-weight: bold; white-space: nowrap; }
code { font-size: 0.85em; word-break: break-all; }
figure { display: inline-block; margin: 0.5em; width: 46%; vertical-align: top; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
.note { background: #fff8e1; padding: 0.6em; border-left: 4px solid #a86400; }
"""


@dataclass(frozen=True)
class Figure:
    """A PNG of the report and its caption."""

    path: Path
    caption: str


@dataclass(frozen=True)
class Report:
    """What the report says besides the rows.

    Attributes:
        title: the heading.
        scenario: one line describing the judged variant (law, disturbance, flags).
        notes: paragraphs (what --quick changed, what was not run, disagreements).
        rows: the claims.
        figures: the embedded figures.
        tables: further tables (the baselines, Table 1 against the URDF).
    """

    title: str
    scenario: str
    notes: list[str]
    rows: list[Row]
    figures: list[Figure]
    tables: list[Table] = field(default_factory=list)


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _counts(rows: list[Row]) -> str:
    counts = {verdict: sum(row.verdict == verdict for row in rows)
              for verdict in (REPRODUCED, CAVEAT, NOT_REPRODUCED, NOT_MEASURED)}
    return ", ".join(f"{n} {verdict}" for verdict, n in counts.items())


def render_html(report: Report) -> str:
    """The self-contained HTML page."""
    e = html.escape
    lines = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
             f"<title>{e(report.title)}</title><style>{_STYLE}</style></head><body>",
             f"<h1>{e(report.title)}</h1>", f"<p>{e(report.scenario)}</p>",
             f"<p><b>{e(_counts(report.rows))}</b> (verdicts computed from the measured "
             "numbers by the rules of <code>ptc_bringup/paper/claims.py</code>).</p>"]
    lines += [f"<p class=\"note\">{e(note)}</p>" for note in report.notes]
    lines.append("<table id=\"claims\"><tr><th>claim</th><th>the paper says</th>"
                 "<th>measured</th><th>verdict, and why</th><th>command</th></tr>")
    for row in report.rows:
        origin = "" if row.source == "paper" else " <i>(the suite's finding)</i>"
        lines.append(
            f"<tr id=\"{e(row.id)}\"><td><b>{e(row.claim)}</b>{origin}<br><code>{e(row.id)}"
            f"</code></td><td>{e(row.paper)}</td><td>{e(row.measured)}</td>"
            f"<td class=\"verdict\" style=\"color:{_COLOURS[row.verdict]}\">{e(row.verdict)}"
            f"</td><td><code>{e(row.command)}</code></td></tr>")
        lines.append(f"<tr><td></td><td colspan=\"4\"><i>why:</i> {e(row.why)}</td></tr>")
    lines.append("</table>")
    for table in report.tables:
        lines.append(f"<h2>{e(table.title)}</h2><table><tr>" +
                     "".join(f"<th>{e(cell)}</th>" for cell in table.header) + "</tr>")
        lines += ["<tr>" + "".join(f"<td>{e(cell)}</td>" for cell in row) + "</tr>"
                  for row in table.rows]
        lines.append("</table>")
        lines += [f"<p>{e(sentence)}</p>" for sentence in table.sentences]
    lines.append("<h2>Figures</h2>")
    for figure in report.figures:
        lines.append(f"<figure><img alt=\"{e(figure.caption)}\" src=\"{_data_uri(figure.path)}\">"
                     f"<figcaption>{e(figure.caption)}</figcaption></figure>")
    lines.append("</body></html>")
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(report: Report, base: Path) -> str:
    """The Markdown report; figures linked relative to ``base`` (the report's directory)."""
    lines = [f"# {report.title}", "", report.scenario, "", f"**{_counts(report.rows)}**", ""]
    lines += [f"> {note}\n" for note in report.notes]
    lines += ["| claim | the paper says | measured | verdict | why | command |",
              "|---|---|---|---|---|---|"]
    for row in report.rows:
        claim = row.claim + ("" if row.source == "paper" else " (suite)")
        lines.append(f"| {_cell(claim)} | {_cell(row.paper)} | {_cell(row.measured)} | "
                     f"**{row.verdict}** | {_cell(row.why)} | `{_cell(row.command)}` |")
    for table in report.tables:
        lines += ["", f"## {table.title}", "", "| " + " | ".join(map(_cell, table.header)) + " |",
                  "|" + "---|" * len(table.header)]
        lines += ["| " + " | ".join(map(_cell, row)) + " |" for row in table.rows]
        lines += [""] + [f"{sentence}  " for sentence in table.sentences]
    lines += ["", "## Figures", ""]
    for figure in report.figures:
        lines.append(f"![{figure.caption}]({figure.path.relative_to(base).as_posix()})")
        lines.append("")
    return "\n".join(lines)


def write_report(report: Report, out_dir: Path) -> list[Path]:
    """Write ``report.html``, ``report.md`` and ``claims.json`` into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [out_dir / "report.html", out_dir / "report.md", out_dir / "claims.json"]
    files[0].write_text(render_html(report), encoding="utf-8")
    files[1].write_text(render_markdown(report, out_dir), encoding="utf-8")
    files[2].write_text(json.dumps([row.to_json() for row in report.rows], indent=2) + "\n",
                        encoding="utf-8")
    return files
