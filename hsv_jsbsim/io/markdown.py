"""Markdown pipe tables: the one writer for the report, the Monte Carlo summaries and the CLI."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["markdown_table"]


def markdown_table(frame: pd.DataFrame, floatfmt: str = "{:.4g}") -> str:
    """A pipe table of ``frame`` (floats formatted with ``floatfmt``; NaN, a value that does not
    apply, as "n/a"; the index is not written)."""
    cols = list(frame.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for row in frame.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, (float, np.floating)) and not np.isfinite(v):
                cells.append("n/a")
            elif isinstance(v, (float, np.floating)):
                cells.append(floatfmt.format(v))
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
