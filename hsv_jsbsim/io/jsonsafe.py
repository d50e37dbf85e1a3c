"""JSON-safe values: the one converter from what the package computes to what ``json`` writes.

numpy scalars and arrays become Python numbers and lists, tuples lists, paths strings,
dictionary keys strings; non-finite floats stay floats (``json`` writes them as ``NaN`` /
``Infinity``, which Python, pandas and most JSON readers of scientific tools accept; use
``allow_nan=False`` at the call site where a strict reader is the target).  Anything else is
written as its ``repr`` so that metadata never makes a write fail.
"""

from __future__ import annotations

from pathlib import PurePath

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(obj):
    """``obj`` with every value converted to a JSON-serialisable Python value (recursively)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, PurePath):
        return str(obj)
    if obj is None or isinstance(obj, (str, bool, int, float)):
        return obj
    return repr(obj)
