"""Exceptions shared by the package.

Bad user input raises :class:`InputError` (a ``ValueError``) with a message that names the
offending value, key or facet.  The ``hsv`` command turns it into one line on stderr and
exit status 2.  :class:`Terminated` is the SIGTERM counterpart of KeyboardInterrupt.
"""

import numpy as np


class InputError(ValueError):
    """Bad input from a user: a value, file or key that cannot be used as given."""


class Terminated(KeyboardInterrupt):
    """SIGTERM received by the ``hsv`` command (``signum``), raised in its main thread.

    A :class:`KeyboardInterrupt`, so that code which keeps finished work on Ctrl-C (a Monte
    Carlo study flushing its finished runs, a write deleting its temporary file) keeps it on a
    polite kill too; the command exits with status 143 instead of 130."""

    def __init__(self, signum: int = 15):
        super().__init__(signum)
        self.signum = signum


def check_finite(name, value):
    """Raise InputError if any element of ``value`` is not finite; return it as a float array."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = float(arr[~np.isfinite(arr)].ravel()[0])
        raise InputError(f"{name} must be finite, got {bad!r}")
    return arr
