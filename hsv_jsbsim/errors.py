"""Exceptions shared by the package.

Bad user input raises :class:`InputError` (a ``ValueError``) with a message that names the
offending value, key or facet.  The ``hsv`` command turns it into one line on stderr and
exit status 2.
"""

import numpy as np


class InputError(ValueError):
    """Bad input from a user: a value, file or key that cannot be used as given."""


def check_finite(name, value):
    """Raise InputError if any element of ``value`` is not finite; return it as a float array."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = float(arr[~np.isfinite(arr)].ravel()[0])
        raise InputError(f"{name} must be finite, got {bad!r}")
    return arr
