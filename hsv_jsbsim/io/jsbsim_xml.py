"""Small, deterministic XML text builders for JSBSim files (the aircraft writer and the export).

JSBSim reads plain XML; these helpers write it as text (not through an XML library) so the
output is byte-for-byte reproducible: fixed indentation, attributes in the order given, and
floats written with :func:`fmt` (Python's shortest repr that round-trips exactly, so JSBSim's
``strtod`` reads back the very same double).

Tables are written compactly by default (``compact=True``, :func:`fmt_compact`): the same
shortest digits without a leading ``0`` before the point (``-.0683`` for ``-0.0683``), without
``.0`` on whole numbers (``10``) and with a bare exponent (``1e-5`` for ``1e-05``), and the data
lines of ``<tableData>`` not indented.  The numbers are the same decimals, hence the same doubles
(JSBSim's table reader, ``FGTable``, trims every data line and reads the numbers with C++
``operator>>``); the aircraft's text is 12 % shorter and JSBSim loads it in about 0.9 of the
time (``benchmarks/bench_jsbsim.py --load-only``).  ``compact=False`` writes the indented layout
of earlier versions.

N-dimensional tables follow JSBSim 1.3.3's layout (measured on this machine, see
``docs/jsbsim_aircraft.md``): for a table over ``(row, column, table, axis4)`` the outermost
``<tableData breakPoint=...>`` level runs over the *last* axis (``axis4``), the next level over
``table``, and each innermost 2-D block holds a header line of column breakpoints followed by
one line per row breakpoint: ``row_value v(col_0) v(col_1) ...``.  JSBSim interpolates
multilinearly and clamps at the edges.
"""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

import numpy as np

#: JSBSim's ``lookup`` attribute for each table axis, in the order of the data array's axes.
LOOKUP_NAMES = ("row", "column", "table", "axis4", "axis5")


def fmt(value) -> str:
    """Shortest exact decimal text of a float (``repr``), with ``-0.0`` written as ``0.0``."""
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"cannot write a non-finite number {v!r} into JSBSim XML")
    return repr(v + 0.0)


def _compact(text: str) -> str:
    """The shortest-repr text ``text`` without the characters that do not change its value: a
    leading ``0`` before the point, a trailing ``.0``, an exponent's ``+`` and leading zeros."""
    mantissa, e, exponent = text.partition("e")
    if mantissa.endswith(".0"):
        mantissa = mantissa[:-2]
    elif mantissa.startswith("0."):
        mantissa = mantissa[1:]
    elif mantissa.startswith("-0."):
        mantissa = "-" + mantissa[2:]
    return f"{mantissa}e{int(exponent)}" if e else mantissa


def fmt_compact(value) -> str:
    """:func:`fmt` without the characters that do not change the value: ``.5`` for ``0.5``,
    ``-.25``, ``10`` for ``10.0``, ``0`` for ``0.0``, ``1e-5`` for ``1e-05``, ``1e16`` for
    ``1e+16``.  The same decimal number, so ``float(fmt_compact(x)) == x`` exactly."""
    return _compact(fmt(value))


def fmt_array(values, compact: bool = False) -> list[str]:
    """:func:`fmt` (or with ``compact`` :func:`fmt_compact`) over an array (flattened, C order)."""
    arr = np.asarray(values, dtype=float).ravel() + 0.0
    if not np.all(np.isfinite(arr)):
        raise ValueError("cannot write non-finite numbers into JSBSim XML")
    if compact:
        return [_compact(repr(v)) for v in arr.tolist()]
    return [repr(v) for v in arr.tolist()]


def attrs(**kwargs) -> str:
    """`` key="value"`` text for attributes (order as given, None skipped)."""
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in kwargs.items() if v is not None)


def elem(tag: str, text, indent: int = 0, **attributes) -> str:
    """One line ``<tag attrs>text</tag>`` (numbers formatted with :func:`fmt`)."""
    if isinstance(text, (float, int, np.floating, np.integer)) and not isinstance(text, bool):
        text = fmt(text)
    return f"{' ' * indent}<{tag}{attrs(**attributes)}>{escape(str(text))}</{tag}>"


def location(name: str | None, xyz, unit: str, indent: int) -> str:
    """A JSBSim ``<location>`` element with x, y, z children (structural frame)."""
    pad = " " * indent
    x, y, z = (fmt(c) for c in np.asarray(xyz, dtype=float))
    return f"{pad}<location{attrs(name=name, unit=unit)}><x>{x}</x><y>{y}</y><z>{z}</z></location>"


def table(lookups, breakpoints, data, indent: int, compact: bool = True) -> str:
    """A JSBSim ``<table>`` over 1 to 5 axes.

    Parameters
    ----------
    lookups : sequence of str
        The property of each axis, in the order of ``data``'s axes (row first).
    breakpoints : sequence of 1-D arrays
        Strictly increasing breakpoints of each axis (at least 2 each for axes 1 and 2).
    data : ndarray
        Values with shape ``tuple(len(b) for b in breakpoints)``.
    compact : bool
        Numbers as :func:`fmt_compact` and data lines not indented (see the module docstring);
        False: :func:`fmt` and indented data lines.  The same doubles either way.
    """
    data = np.asarray(data, dtype=float)
    ndim = data.ndim
    if ndim != len(lookups) or ndim != len(breakpoints) or not 1 <= ndim <= len(LOOKUP_NAMES):
        raise ValueError("table: lookups, breakpoints and data dimensions disagree")
    if data.shape != tuple(len(b) for b in breakpoints):
        raise ValueError(f"table: data shape {data.shape} does not match the breakpoints")
    pad = " " * indent
    lines = [f"{pad}<table>"]
    for i, prop in enumerate(lookups):
        lookup = LOOKUP_NAMES[i] if ndim > 1 else None
        lines.append(elem("independentVar", prop, indent + 2, lookup=lookup))
    data_pad = "" if compact else f"{pad}    "
    if ndim == 1:
        lines.append(f"{pad}  <tableData>")
        for b, v in zip(fmt_array(breakpoints[0], compact), fmt_array(data, compact), strict=True):
            lines.append(f"{data_pad}{b} {v}")
        lines.append(f"{pad}  </tableData>")
    else:
        _table_levels(lines, breakpoints, data, indent + 2, breakpoint=None, compact=compact)
    lines.append(f"{pad}</table>")
    return "\n".join(lines)


def _table_levels(lines, breakpoints, data, indent, breakpoint, compact):
    pad = " " * indent
    data_pad = "" if compact else f"{pad}  "
    open_tag = f"{pad}<tableData{attrs(breakPoint=breakpoint)}>"
    if data.ndim == 2:
        lines.append(open_tag)
        lines.append(data_pad + " ".join(fmt_array(breakpoints[1], compact)))
        rows = fmt_array(breakpoints[0], compact)
        values = np.asarray(fmt_array(data, compact), dtype=object).reshape(data.shape)
        for r, row in zip(rows, values, strict=True):
            lines.append(f"{data_pad}{r} " + " ".join(row))
        lines.append(f"{pad}</tableData>")
        return
    # The outermost level runs over the last axis.
    last = breakpoints[-1]
    if breakpoint is not None:
        lines.append(open_tag)
        inner_indent = indent + 2
    else:
        inner_indent = indent
    for k, bp in enumerate(fmt_array(last, compact)):
        _table_levels(lines, breakpoints[:-1], data[..., k], inner_indent, breakpoint=bp, compact=compact)
    if breakpoint is not None:
        lines.append(f"{pad}</tableData>")


def nd_table(lookups, breakpoints, data, indent: int, compact: bool = True) -> str:
    """A JSBSim table over any number of axes, built on :func:`table`.

    Up to ``len(LOOKUP_NAMES)`` axes: one native ``<table>``. More: an exact multilinear split,
    ``<interpolate1d>`` over the first axis between the (N-1)-axis tables at each of its
    breakpoints (interpolate1d is linear and holds its end values, as tables do).
    """
    if len(lookups) <= len(LOOKUP_NAMES):
        return table(lookups, breakpoints, data, indent, compact)
    pad = " " * indent
    lines = [f"{pad}<interpolate1d>", elem("property", lookups[0], indent + 2)]
    for k, bp in enumerate(np.asarray(breakpoints[0], dtype=float)):
        lines.append(elem("value", float(bp), indent + 2))
        lines.append(nd_table(lookups[1:], breakpoints[1:], data[k], indent + 2, compact))
    lines.append(f"{pad}</interpolate1d>")
    return "\n".join(lines)


def table_function(
    name: str, lookups, breakpoints, data, indent: int, description: str | None = None, compact: bool = True
) -> str:
    """A JSBSim ``<function name=...>`` whose value is the N-D table ``data`` (:func:`nd_table`).

    The ``<function>`` tags sit at ``indent``; the optional ``<description>`` line and the table
    at ``indent + 2``. ``lookups``: the property of each axis, in the order of ``data``'s axes;
    ``breakpoints``: each axis's strictly increasing breakpoints. This is the one writer of a
    tabulated aerodynamic function, used by the export's ``<aerodynamics>`` section (and meant
    for the aircraft writer's).  With no axes (``data`` a single value: every grid dimension held
    fixed) the function is that constant, ``<value>``.  ``compact``: see :func:`table`.
    """
    pad = " " * indent
    lines = [f"{pad}<function{attrs(name=name)}>"]
    if description is not None:
        lines.append(elem("description", description, indent + 2))
    if len(lookups) == 0 and np.ndim(data) == 0:
        lines.append(elem("value", float(data), indent + 2))
    else:
        lines.append(nd_table(lookups, breakpoints, data, indent + 2, compact))
    lines.append(f"{pad}</function>")
    return "\n".join(lines)
