"""Progress on long work: the one implementation, on tqdm.

:func:`progress` returns a tqdm bar on stderr.  On a terminal it redraws in place; when stderr
is not a terminal (a pipe, a log file, CI) it prints a plain line per update instead, at most
every ``min_interval_s`` seconds, so piped output shows every step rather than only the first
and last (``docs/cli.md``).  ``enabled=False`` (the commands' ``--quiet`` / ``--no-progress``)
gives a bar that prints nothing but still counts.
"""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

__all__ = ["progress"]


#: The line form's format: the counts, rate and times without the bar graphics.
LINE_FORMAT = "{desc}: {percentage:3.0f}% {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


class _NoBareNewline:
    """File wrapper that drops the bare newline tqdm writes after its final line (and, with
    ``mute``, everything: the final state was the line last printed)."""

    def __init__(self, fp, mute=False):
        self._fp = fp
        self._mute = mute

    def write(self, s):
        if s != "\n" and not self._mute:
            self._fp.write(s)

    def flush(self):
        self._fp.flush()


class _LineBar(tqdm):
    """tqdm that writes one plain line per refresh (no carriage returns) for non-terminals,
    and a final line with the final counts when closed."""

    fp: Any  # the output stream (tqdm sets it)

    def __init__(self, *args, **kwargs):
        if kwargs.get("total") is not None:
            kwargs.setdefault("bar_format", LINE_FORMAT)
        kwargs["dynamic_ncols"] = False
        super().__init__(*args, **kwargs)

    def display(self, msg=None, pos=None):
        text = msg if msg is not None else self.__str__()
        if text.strip():
            self.fp.write(text + "\n")
            self.fp.flush()
        return True

    def close(self):
        if self.disable:
            return
        real = self.fp
        self.fp = _NoBareNewline(real, mute=self.last_print_n == self.n)
        try:
            super().close()
        finally:
            self.fp = real


def progress(
    total: int | None = None,
    desc: str = "",
    unit: str = "it",
    *,
    enabled: bool = True,
    min_interval_s: float = 1.0,
    file=None,
    **kwargs,
) -> tqdm:
    """A progress bar for ``total`` steps (use as a context manager; ``.update(n)``,
    ``.set_postfix_str(s)``).  Written to ``file`` (default stderr)."""
    fp = sys.stderr if file is None else file
    interactive = hasattr(fp, "isatty") and fp.isatty()
    cls = tqdm if interactive else _LineBar
    return cls(
        total=total,
        desc=desc,
        unit=unit,
        file=fp,
        disable=not enabled,
        mininterval=min_interval_s if not interactive else 0.1,
        **kwargs,
    )
