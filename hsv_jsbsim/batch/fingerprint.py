"""The fingerprint of this package's source code: two processes with the same fingerprint run
the same code.  A module of its own so that a Dask worker can report it without importing the
results store (pyarrow) or the study sampling (scipy.stats)."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__all__ = ["code_fingerprint"]


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 (first 16 hex digits) of this package's Python sources, read once per process
    (near when its modules were imported): two processes with the same fingerprint run the
    same code, whatever ``__version__`` says."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parents[1]
    for p in sorted(pkg.rglob("*.py")):
        h.update(str(p.relative_to(pkg)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]
