"""Progress on long work: the one implementation, on tqdm.

:func:`progress` returns a tqdm bar on stderr.  On a terminal it redraws in place; when stderr
is not a terminal (a pipe, a log file, CI) it prints a plain line per update instead, at most
every ``min_interval_s`` seconds, so piped output shows every step rather than only the first
and last (``docs/cli.md``).  ``enabled=False`` (the commands' ``--quiet`` / ``--no-progress``)
gives a bar that prints nothing but still counts.

:func:`progress_callback` wraps a bar as the ``callback(done, total)`` that library functions
report to (:func:`hsv_jsbsim.aero.database.build`, :func:`hsv_jsbsim.plots.mathieu.stability_figure`);
:func:`note` writes one status line (a stage starting or done) without breaking a bar that is
drawing.  Progress goes to stderr only, never into a result on stdout or an output file.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from tqdm import tqdm

__all__ = ["progress", "progress_callback", "note"]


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
        self._shown_n = -1  # the count of the line last printed (tqdm prints one in __init__)
        super().__init__(*args, **kwargs)

    def display(self, msg=None, pos=None):
        text = msg if msg is not None else self.__str__()
        if text.strip():
            self.fp.write(text + "\n")
            self.fp.flush()
            self._shown_n = self.n
        return True

    def close(self):
        if self.disable:
            return
        real = self.fp
        # no second final line when the last one printed (an update or a refresh) had the final count
        self.fp = _NoBareNewline(real, mute=self._shown_n == self.n)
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


@contextmanager
def progress_callback(
    desc: str, unit: str = "it", enabled: bool = True, total: int | None = None, *, file=None
) -> Iterator[Callable[[int, int], None]]:
    """A ``callback(done, total)`` drawing a :func:`progress` bar (``with progress_callback(...) as
    update: work(progress=update)``); ``enabled=False`` (``--quiet``) draws nothing."""
    with progress(total=total, desc=desc, unit=unit, enabled=enabled, file=file) as bar:

        def update(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)
            if done >= total and getattr(bar, "_shown_n", None) != bar.n:
                bar.refresh()  # the final count even when the last update fell inside min_interval_s

        yield update


def note(message: str, enabled: bool = True, file=None) -> None:
    """One status line on ``file`` (default stderr), through tqdm so that a bar drawing on a
    terminal is redrawn below it rather than overwritten; nothing when not ``enabled``."""
    if enabled:
        tqdm.write(message, file=sys.stderr if file is None else file)
        (sys.stderr if file is None else file).flush()
