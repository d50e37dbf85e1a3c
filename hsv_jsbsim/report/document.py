"""``hsv reproduce``: the paper end to end, its tables and figures beside ours.

The report is a list of stages, one per claim or figure of Wei & Huang's note. Each stage is a
function ``stage(ctx) -> Section`` that computes with the library modules (no physics here),
writes its PNGs and CSVs into the output folder and returns Markdown. The stages run in order
with a progress line each on stderr; :func:`write_report` then writes ``report.md`` and a
self-contained ``report.html`` (figures embedded).

A stage that fails stops the report with its error: nothing is shown that was not computed.
"""

from __future__ import annotations

import base64
import html
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import pandas as pd

from hsv_jsbsim import __version__
from hsv_jsbsim.io.markdown import markdown_table  # re-exported for callers of the 0.1 report module

__all__ = ["Context", "Section", "markdown_table", "run_stages", "write_report"]


@dataclass
class Section:
    """One stage's contribution to the report."""

    title: str
    markdown: str
    figures: list[Path] = field(default_factory=list)
    tables: dict[str, Path] = field(default_factory=dict)
    numbers: dict[str, float] = field(default_factory=dict)


@dataclass
class Context:
    """What every stage gets: the output folder, the quick flag and shared results."""

    out_dir: Path
    quick: bool
    vehicle: object
    results: dict = field(default_factory=dict)

    def table(self, name: str, frame: pd.DataFrame) -> Path:
        path = self.out_dir / f"{name}.csv"
        frame.to_csv(path, index=False, float_format="%.10g")
        return path

    def figure_path(self, name: str) -> Path:
        return self.out_dir / f"{name}.png"


def _progress(i: int, n: int, title: str, status: str, seconds: float) -> None:
    print(f"[{i}/{n}] {title}: {status} ({seconds:.1f} s)", file=sys.stderr, flush=True)


def run_stages(ctx: Context, stages: list[tuple[str, Callable[[Context], Section]]]) -> list[Section]:
    """Run ``stages`` in order with a progress line each on stderr (title, time taken)."""
    sections = []
    for i, (title, fn) in enumerate(stages, start=1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(stages)}] {title} ...", file=sys.stderr, flush=True)
        section = fn(ctx)
        ctx.results[fn.__name__] = section.numbers
        _progress(i, len(stages), title, "done", time.perf_counter() - t0)
        sections.append(section)
    return sections


def _embed(markdown: str, out_dir: Path) -> str:
    """HTML for ``markdown`` (the small subset the stages write), figures inlined as base64."""
    out, in_code, in_table, para = [], False, False, []

    def flush_para():
        if para:
            out.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()

    for line in markdown.splitlines():
        if line.startswith("```"):
            flush_para()
            out.append("</pre>" if in_code else "<pre>")
            in_code = not in_code
            continue
        if in_code:
            out.append(html.escape(line))
            continue
        img = re.fullmatch(r"!\[(.*)\]\((.+)\)", line.strip())
        if img:
            flush_para()
            data = base64.b64encode((out_dir / img.group(2)).read_bytes()).decode()
            out.append(f'<p><img alt="{html.escape(img.group(1))}" src="data:image/png;base64,{data}" '
                       'style="max-width:100%"></p>')
            continue
        if line.startswith("|"):
            flush_para()
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if all(set(c) <= {"-", ":"} for c in cells):
                continue
            if not in_table:
                out.append("<table border='1' cellspacing='0' cellpadding='3'>")
                in_table = True
                out.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
            else:
                out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            out.append("</table>")
            in_table = False
        heading = re.match(r"(#+) (.*)", line)
        if heading:
            flush_para()
            level = len(heading.group(1))
            out.append(f"<h{level}>{_inline(heading.group(2))}</h{level}>")
        elif line.startswith("- "):
            flush_para()
            out.append(f"<ul><li>{_inline(line[2:])}</li></ul>")
        elif not line.strip():
            flush_para()
        else:
            para.append(line)
    flush_para()
    if in_table:
        out.append("</table>")
    return "\n".join(out)


def _inline(text: str) -> str:
    text = html.escape(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", text)
    text = re.sub(r"`(.+?)`", r"<code>\1</code>", text)
    return text


def _relative(path: Path, root: Path) -> str:
    """``path`` relative to the report folder (POSIX separators), for links in the report."""
    return Path(path).resolve().relative_to(Path(root).resolve()).as_posix()


def write_report(ctx: Context, sections: list[Section]) -> Path:
    """Write ``report.md`` and ``report.html`` into ``ctx.out_dir``; return the Markdown path."""
    head = [
        "# Wei & Huang reproduced with hsv_jsbsim",
        "",
        f"hsv_jsbsim {__version__}; vehicle `{getattr(ctx.vehicle, 'name', ctx.vehicle)}`; "
        f"{'quick pass (coarser grids, fewer runs)' if ctx.quick else 'full run'}.",
        "",
    ]
    body = []
    for s in sections:
        body += [f"## {s.title}", "", s.markdown.strip(), ""]
        for fig in s.figures:
            body += [f"![{fig.stem}]({_relative(fig, ctx.out_dir)})", ""]
        if s.tables:
            body += ["Tables: " + ", ".join(f"`{_relative(p, ctx.out_dir)}`" for p in s.tables.values()), ""]
    text = "\n".join(head + body)
    md_path = ctx.out_dir / "report.md"
    md_path.write_text(text)
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>hsv_jsbsim report</title>"
            "<style>body{font-family:sans-serif;max-width:60em;margin:auto} td,th{font-size:90%}</style>"
            "</head><body>" + _embed(text, ctx.out_dir) + "</body></html>")
    (ctx.out_dir / "report.html").write_text(page)
    return md_path
