"""The verdicts of the report: their thresholds (one data file) and their words (one function).

Every verdict the report prints is ``verdict(holds)`` with ``holds`` computed in that run by
comparing a number against a threshold of ``data/reference/verdict_thresholds.toml``
(:func:`thresholds`; each threshold there carries the reason for its value).  No other module
of :mod:`hsv_jsbsim.report` writes a verdict word (``tests/test_report_verdicts.py`` greps for
them).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import data_path, read_toml

__all__ = ["Threshold", "thresholds", "threshold", "verdict"]

THRESHOLDS_FILE = ("reference", "verdict_thresholds.toml")


@dataclass(frozen=True)
class Threshold:
    """One threshold of a verdict: its value, its unit and why it has that value."""

    name: str
    value: float
    unit: str
    reason: str


@lru_cache(maxsize=1)
def thresholds() -> dict[str, Threshold]:
    """Every threshold of ``data/reference/verdict_thresholds.toml`` by name (read once).

    Raises InputError for an entry without a finite ``value`` or without a ``reason``."""
    raw = read_toml(data_path(*THRESHOLDS_FILE))
    out = {}
    for name, entry in raw.items():
        if not isinstance(entry, dict) or "value" not in entry:
            raise InputError(f"threshold {name!r} in {'/'.join(THRESHOLDS_FILE)} has no value")
        reason = str(entry.get("reason", "")).strip()
        if not reason:
            raise InputError(f"threshold {name!r} in {'/'.join(THRESHOLDS_FILE)} has no reason")
        value = float(entry["value"])
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"threshold {name!r} must be finite, got {entry['value']!r}")
        out[name] = Threshold(name, value, str(entry.get("unit", "")), reason)
    return out


def threshold(name: str) -> float:
    """The value of the threshold ``name`` (see :func:`thresholds`)."""
    t = thresholds()
    if name not in t:
        raise InputError(f"unknown verdict threshold {name!r}; known: {', '.join(sorted(t))}")
    return t[name].value


def verdict(holds: bool | None) -> str:
    """The words of a computed verdict: ``True`` -> "holds", ``False`` -> "does not hold",
    ``None`` (the numbers needed were not computed) -> "undetermined"."""
    if holds is None:
        return "undetermined"
    return "holds" if bool(holds) else "does not hold"
