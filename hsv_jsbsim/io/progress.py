"""Progress on long work: the one implementation, on tqdm.

:func:`progress` returns a tqdm bar on stderr.  On a terminal it redraws in place; when stderr
is not a terminal (a pipe, a log file, CI) it prints a plain line per update instead, at most
every ``min_interval_s`` seconds, so piped output shows every step rather than only the first
and last (``docs/cli.md``).  ``enabled=False`` (the commands' ``--quiet`` / ``--no-progress``)
gives a bar that prints nothing but still counts.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

__all__ = ["progress"]


class _LineBar(tqdm):
    """tqdm that writes one plain line per refresh (no carriage returns) for non-terminals."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("ncols", 100)
        kwargs["dynamic_ncols"] = False
        super().__init__(*args, **kwargs)

    @property
    def format_dict(self):
        d = super().format_dict
        d["ncols"] = 0  # no bar graphics: just the counts, rate and times
        return d

    def display(self, msg=None, pos=None):
        if self.disable:
            return
        self.fp.write((msg if msg is not None else self.__str__()) + "\n")
        self.fp.flush()


def progress(total: int | None = None, desc: str = "", unit: str = "it", *, enabled: bool = True,
             min_interval_s: float = 1.0, file=None, **kwargs) -> tqdm:
    """A progress bar for ``total`` steps (use as a context manager; ``.update(n)``,
    ``.set_postfix_str(s)``).  Written to ``file`` (default stderr)."""
    fp = sys.stderr if file is None else file
    interactive = hasattr(fp, "isatty") and fp.isatty()
    cls = tqdm if interactive else _LineBar
    return cls(total=total, desc=desc, unit=unit, file=fp, disable=not enabled,
               mininterval=min_interval_s if not interactive else 0.1, **kwargs)
