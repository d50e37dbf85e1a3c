"""``hsv reproduce``: the paper end to end, its tables and figures beside ours.

The report is a list of stages, one per claim or figure of Wei & Huang's note. Each stage is a
function ``stage(ctx) -> Section`` that computes with the library modules (no physics here),
writes its PNGs and CSVs into the output folder and returns Markdown. The stages run in order
with a progress line each on stderr (a stage starting, a stage done and its time), and the long
stages show their steps as a progress bar (:meth:`Context.steps`, :mod:`hsv_jsbsim.io.progress`);
``Context.progress = False`` (``hsv reproduce --quiet``) silences both.  :func:`write_report`
then writes ``report.md`` and a self-contained ``report.html`` (rendered by markdown-it-py with
tables, figures embedded).

A stage that fails stops the report with its error: nothing is shown that was not computed.
"""

from __future__ import annotations

import base64
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd
from markdown_it import MarkdownIt

from hsv_jsbsim import __version__
from hsv_jsbsim.io.files import atomic_write_text, write_csv
from hsv_jsbsim.io.markdown import markdown_table  # re-exported for callers of the 0.1 report module
from hsv_jsbsim.io.progress import note, progress_callback

if TYPE_CHECKING:
    from hsv_jsbsim.batch.cluster import SharedCluster
    from hsv_jsbsim.vehicle.geometry import Vehicle

__all__ = ["Context", "Section", "markdown_table", "markdown_to_html", "run_stages", "write_report"]


@dataclass
class Section:
    """One stage's contribution to the report."""

    title: str
    markdown: str
    figures: list[Path] = field(default_factory=list)
    tables: dict[str, Path] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)  # the numbers behind the text (JSON)


@dataclass
class Context:
    """What every stage gets: the output folder, the quick flag, shared results, whether to
    show progress on stderr, and the local Dask cluster that the stages' JSBSim runs share
    (``cluster``, a :class:`hsv_jsbsim.batch.cluster.SharedCluster`; None: the runs of stage 5
    fly in this process and stage 6 starts a cluster of its own)."""

    out_dir: Path
    quick: bool
    vehicle: Vehicle
    results: dict = field(default_factory=dict)
    progress: bool = True
    cluster: SharedCluster | None = None

    def steps(self, desc: str, total: int, unit: str = "step"):
        """A ``callback(done, total)`` drawing the progress of a long part of a stage on stderr
        (:func:`hsv_jsbsim.io.progress.progress_callback`; nothing when ``progress`` is False).
        Use as ``with ctx.steps("JSBSim runs", 14, "run") as update: ... update(i, 14)``."""
        return progress_callback(desc, unit=unit, enabled=self.progress, total=total)

    def table(self, name: str, frame: pd.DataFrame) -> Path:
        path = self.out_dir / f"{name}.csv"
        write_csv(frame, path, float_format="%.10g")
        return path

    def figure_path(self, name: str) -> Path:
        return self.out_dir / f"{name}.png"


def run_stages(
    ctx: Context,
    stages: Sequence[tuple[str, Callable[[Context], Section]]],
    after_stage: Callable[[Callable[[Context], Section]], None] | None = None,
) -> list[Section]:
    """Run ``stages`` in order with a progress line each on stderr as it starts and when it is
    done (title, time taken), unless ``ctx.progress`` is False; ``after_stage(fn)`` is called
    after each stage function ``fn``."""
    sections = []
    for i, (title, fn) in enumerate(stages, start=1):
        t0 = time.perf_counter()
        note(f"[{i}/{len(stages)}] {title} ...", enabled=ctx.progress)
        section = fn(ctx)
        ctx.results[fn.__name__] = section.numbers
        note(f"[{i}/{len(stages)}] {title}: done ({time.perf_counter() - t0:.1f} s)", enabled=ctx.progress)
        sections.append(section)
        if after_stage is not None:
            after_stage(fn)
    return sections


def markdown_to_html(markdown: str, out_dir: Path) -> str:
    """HTML body of ``markdown`` rendered by markdown-it-py (CommonMark with GFM tables), each
    image's file (relative to ``out_dir``) inlined as a base64 data URI."""
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    tokens = md.parse(markdown)
    for tok in tokens:
        for child in tok.children or ():
            if child.type == "image":
                src = child.attrGet("src")
                data = base64.b64encode((Path(out_dir) / str(src)).read_bytes()).decode()
                child.attrSet("src", f"data:image/png;base64,{data}")
    return md.renderer.render(tokens, md.options, {})


_STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;line-height:1.5;max-width:64em;
margin:2em auto;padding:0 1.5em;color:#222}
h1{font-size:1.7em;border-bottom:2px solid #ccc;padding-bottom:.3em}
h2{font-size:1.35em;margin-top:2em;border-bottom:1px solid #ddd;padding-bottom:.2em}
table{border-collapse:collapse;margin:1em 0;font-size:85%;display:block;overflow-x:auto;max-width:100%}
th,td{border:1px solid #bbb;padding:.25em .55em;text-align:right}
th{white-space:nowrap}
th{background:#f0f0f0}
tr:nth-child(even) td{background:#fafafa}
td:first-child,th:first-child{text-align:left}
img{max-width:100%;height:auto;display:block;margin:1em auto}
code{background:#f3f3f3;padding:0 .25em;border-radius:3px;font-size:90%}
ol li,ul li{margin:.6em 0}
"""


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
    atomic_write_text(md_path, text)
    page = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>hsv_jsbsim report</title>"
        f"<style>{_STYLE}</style></head><body>\n" + markdown_to_html(text, ctx.out_dir) + "</body></html>\n"
    )
    atomic_write_text(ctx.out_dir / "report.html", page)
    return md_path
