"""Reading the package's TOML input files strictly: the one TOML reader and schema checker.

* :func:`read_toml` parses a file (a syntax error is an InputError naming it);
  :func:`read_toml_extends` also merges the file it ``extends = "<path>"`` (relative to it).
* :func:`check_table` is the declarative check of one table: allowed keys and their types,
  required keys; it raises an InputError naming the file, the key and the allowed keys.
* :class:`Table` reads a table key by key (typed, finite numbers, nested tables) and reports
  the keys it was never asked for: the vehicle files use it.

Types: ``float`` means any finite TOML number (int or float, not bool; returned as float),
``int`` an integer (not bool), ``str``, ``bool``, ``list``, ``dict`` (a sub-table).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from hsv_jsbsim.errors import InputError, check_finite

__all__ = ["read_toml", "read_toml_extends", "check_table", "check_value", "type_name", "Table"]

_TYPE_NAMES = {float: "number", int: "integer", str: "string", bool: "boolean", list: "array", dict: "table"}


def read_toml(path, where: str | None = None) -> dict:
    """Parse the TOML file ``path``; InputError ``"<where>: not valid TOML: ..."`` on a syntax
    error (``where`` defaults to the path)."""
    path = Path(path)
    where = str(path) if where is None else where
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: not valid TOML: {exc}") from None


def read_toml_extends(path: Path, _seen=()) -> dict:
    """:func:`read_toml`, then if the file has ``extends = "<path>"`` (relative to the file), the
    parent's keys overlaid by this file's (top-level keys replace the parent's); cycles and
    missing parents are InputErrors."""
    path = Path(path)
    data = read_toml(path)
    if "extends" in data:
        parent = data.pop("extends")
        if not isinstance(parent, str):
            raise InputError(f"{path}: key 'extends' must be a string (a path), got {parent!r}")
        ppath = (path.parent / parent).resolve()
        if ppath in _seen or ppath == path.resolve():
            raise InputError(f"{path}: 'extends' makes a cycle through {ppath}")
        if not ppath.is_file():
            raise InputError(f"{path}: key 'extends' names {parent!r}, which is not a file ({ppath})")
        base = read_toml_extends(ppath, (*_seen, path.resolve()))
        base.update(data)
        data = base
    return data


def type_name(kind) -> str:
    """The word for a type in messages (``float`` -> ``"number"``)."""
    return _TYPE_NAMES.get(kind, str(kind))


def check_value(value, kind, where: str, key: str):
    """``value`` checked to be a ``kind`` (module docstring); ``float`` numbers returned as finite
    floats. InputError ``"<where>: key '<key>' must be a <type>, got <type> <value>"``."""
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
    if not ok:
        raise InputError(f"{where}: key {key!r} must be a {type_name(kind)}, got {type(value).__name__} {value!r}")
    if kind is float:
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"{where}: key {key!r} must be finite, got {value!r}")
    return value


def check_table(table, allowed: dict, where: str, *, required=(), prefix: str = "") -> dict:
    """Check one TOML table against a schema and return it with numbers as floats.

    Parameters
    ----------
    table : the parsed table (a dict; anything else is an InputError).
    allowed : key -> type (see the module docstring) or ``None`` for any value.
    where : the file (and table) named in the messages, e.g. ``"grid 'x.toml'"``.
    required : keys that must be present.
    prefix : the table's dotted path in the file (``"reference"``), prefixed to key names.

    Raises InputError naming ``where``, the key and, for an unknown key, the allowed keys.
    """

    def name(k):
        return f"{prefix}.{k}" if prefix else k

    if not isinstance(table, dict):
        raise InputError(f"{where}: {prefix or 'top level'} must be a table")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(f"{where}: unknown key {name(unknown[0])!r}; allowed keys: {sorted(allowed)}")
    for k in required:
        if k not in table:
            raise InputError(f"{where}: missing key {name(k)!r}")
    return {k: (v if allowed[k] is None else check_value(v, allowed[k], where, name(k))) for k, v in table.items()}


class Table:
    """A TOML table read strictly: each key is fetched once with its type; leftovers are unknown.

    ``data``: the parsed table; ``where``: its dotted path in the file ("" for the top level);
    ``source``: the file named in messages.  :meth:`finish` raises for keys never fetched.
    """

    def __init__(self, data, where, source):
        if not isinstance(data, dict):
            raise InputError(f"{source}: {where or 'top level'} must be a table")
        self.data = data
        self.where = where
        self.source = source
        self.used = set()

    def key(self, k):
        return f"{self.where}.{k}" if self.where else k

    def has(self, k):
        return k in self.data

    def get(self, k, kind, default=..., positive=False):
        self.used.add(k)
        if k not in self.data:
            if default is ...:
                raise InputError(f"{self.source}: missing key {self.key(k)!r}")
            return default
        val = check_value(self.data[k], kind, self.source, self.key(k))
        if kind is float and positive and not val > 0:
            raise InputError(f"{self.source}: key {self.key(k)!r} must be > 0, got {val!r}")
        return val

    def vector(self, k, n=3, default=...):
        val = self.get(k, list, default)
        if val is default and default is not ...:
            return default
        if len(val) != n or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in val):
            raise InputError(f"{self.source}: key {self.key(k)!r} must be an array of {n} numbers, got {val!r}")
        return check_finite(f"{self.source}: {self.key(k)}", val)

    def sub(self, k, default=...):
        val = self.get(k, dict, default)
        if val is default and default is not ...:
            return None
        return Table(val, self.key(k), self.source)

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise InputError(f"{self.source}: unknown key {self.key(unknown[0])!r}; allowed keys: {sorted(self.used)}")
