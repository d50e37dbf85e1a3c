"""What the ``hsv`` commands share: number ranges, ``--vehicle``, ``--out`` and ``--quiet``.

Import rule of :mod:`hsv_jsbsim.commands`: a command module imports only this module, the
standard library, numpy and :mod:`hsv_jsbsim.errors` at its top.  The library modules (the
vehicle with trimesh, the aero database with xarray, scipy, pandas, JSBSim, matplotlib, Dask)
are imported inside the command's handler: ``hsv --help`` registers every command, and those
imports would make it take over a second instead of about 0.1 s (``python -X importtime -m
hsv_jsbsim --help``; ``tests/test_cli.py`` checks it).  That is the only reason for an import
inside a function in this package's command layer.
"""

from __future__ import annotations

import argparse
import re
import sys
from contextlib import contextmanager

import numpy as np

from hsv_jsbsim.errors import InputError

__all__ = [
    "DEFAULT_VEHICLE",
    "parse_range",
    "parse_single",
    "add_vehicle",
    "add_out",
    "add_quiet",
    "add_verbose",
    "add_deprecated_km",
    "plain",
    "jsbsim_console",
    "load_vehicle",
    "check_output_dir",
    "check_number",
    "check_count",
    "progress_callback",
]

#: The shipped vehicle a command uses without ``--vehicle`` (the same name as
#: :data:`hsv_jsbsim.vehicle.geometry.DEFAULT_VEHICLE`, written here so that registering a
#: command does not import the vehicle module; a test checks that they agree).
DEFAULT_VEHICLE = "htv2_like"


#: Most values one range or list option expands to (``--beta=-10:10:1e-9`` would be 2e10).
MAX_RANGE_VALUES = 10_000


def parse_range(text, name="value"):
    """``"a:b:s"`` (inclusive of b), ``"a:b"`` (step 1), ``"a,b,c"`` or ``"a"`` -> 1-D float
    array; InputError naming ``name`` (the option, e.g. ``"--beta"``) if malformed, not finite or
    longer than :data:`MAX_RANGE_VALUES`."""
    text = str(text).strip()
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) not in (2, 3):
                raise InputError(f"{name} range {text!r} must be start:stop or start:stop:step")
            start, stop = parts[0], parts[1]
            step = parts[2] if len(parts) == 3 else 1.0
            if not np.isfinite([start, stop, step]).all():
                raise InputError(f"{name} range {text!r} must be finite")
            if step <= 0 or stop < start:
                raise InputError(f"{name} range {text!r} needs start <= stop and a positive step")
            with np.errstate(over="ignore"):
                count = (stop - start) / step
            if not count < MAX_RANGE_VALUES:  # (inf when the span overflows)
                raise InputError(f"{name} range {text!r} has more than {MAX_RANGE_VALUES} values")
            n = int(np.floor(count + 1e-9)) + 1
            return start + step * np.arange(n)
        values = np.array([float(p) for p in text.split(",") if p.strip() != ""], dtype=float)
        if values.size == 0:
            raise InputError(f"{name} needs at least one value, got {text!r}")
        if values.size > MAX_RANGE_VALUES:
            raise InputError(f"{name} lists more than {MAX_RANGE_VALUES} values")
        if not np.all(np.isfinite(values)):
            raise InputError(f"{name} must be finite, got {text!r}")
        return values
    except InputError:
        raise
    except ValueError:  # float("x"): the user's text, not a bug
        raise InputError(f"{name} must be a number, a list a,b,c or a range start:stop:step, got {text!r}") from None


def parse_single(text, name="value") -> float:
    """One number given as text (see :func:`parse_range`); InputError if it is a list or range."""
    values = parse_range(text, name)
    if values.size != 1:
        raise InputError(f"{name} must be a single value, got {text!r}")
    return float(values[0])


def check_number(value, option: str, lo: float, hi: float, unit: str = "", *, lo_open: bool = False) -> float:
    """``float(value)``; InputError naming ``option`` unless it is finite and in [lo, hi]
    (``lo_open``: (lo, hi])."""
    v = float(value)
    ok = np.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi
    if not ok:
        u = f" {unit}" if unit else ""
        low = f"above {lo:g}" if lo_open else f"from {lo:g}"
        raise InputError(f"{option} = {v!r}{u} is outside the range {low} to {hi:g}{u}")
    return v


def check_count(value, option: str, lo: int, hi: int) -> int:
    """``int(value)``; InputError naming ``option`` unless it is an integer in [lo, hi]."""
    if int(value) != value or not lo <= value <= hi:
        raise InputError(f"{option} must be an integer from {lo} to {hi}, got {value!r}")
    return int(value)


def add_vehicle(parser, help_extra: str = "") -> None:
    """``--vehicle NAME_OR_PATH`` (default :data:`DEFAULT_VEHICLE`)."""
    parser.add_argument(
        "--vehicle",
        default=DEFAULT_VEHICLE,
        metavar="NAME_OR_PATH",
        help="shipped vehicle name (a file in data/vehicles, e.g. htv2_like, htv2_paper_inertia) "
        f"or a .toml / mesh file{help_extra} (default {DEFAULT_VEHICLE})",
    )


def add_out(parser, what: str, *, required: bool = False, default=None, type=str) -> None:
    """``--out PATH``: where the command writes ``what``."""
    extra = "" if required or default is None else f" (default {default})"
    parser.add_argument("--out", required=required, default=default, type=type, help=f"{what}{extra}")


def add_quiet(parser, help_text: str = "no progress bar on stderr") -> None:
    """``--quiet``: no progress on stderr."""
    parser.add_argument("--quiet", action="store_true", help=help_text)


def add_verbose(parser) -> None:
    """``--verbose``: let JSBSim print its own console output (start-up banner, load messages)."""
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="show JSBSim's own console output (start-up banner, model loading); silenced by default",
    )


def jsbsim_console(verbose: bool) -> None:
    """Silence JSBSim's console output (its start-up banner goes to the C++ stdout, i.e. into our
    results) unless ``verbose``: the class-wide ``FGJSBBase.debug_lvl`` decides whether
    ``FGFDMExec`` prints the banner; ``JSBSIM_DEBUG`` is set for worker processes we start."""
    import os

    import jsbsim

    os.environ["JSBSIM_DEBUG"] = "1" if verbose else "0"
    jsbsim.FGJSBBase().debug_lvl = 1 if verbose else 0


class _DeprecatedKm(argparse.Action):
    """A deprecated ``--NAME-km KM`` alias: stores KM * 1000 into the metres option's ``dest``
    and prints one deprecation line on stderr."""

    def __init__(self, option_strings, dest, new_option=None, **kwargs):
        self.new_option = new_option
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(
            f"hsv: warning: {option_string} is deprecated and will be removed; use {self.new_option} "
            f"{values * 1000.0:g} (metres)",
            file=sys.stderr,
        )
        setattr(namespace, self.dest, values * 1000.0)


def add_deprecated_km(parser, old_option: str, new_option: str, dest: str) -> None:
    """Hidden ``old_option`` (kilometres) kept working as an alias of ``new_option`` (metres)."""
    parser.add_argument(
        old_option,
        dest=dest,
        type=float,
        action=_DeprecatedKm,
        new_option=new_option,
        default=argparse.SUPPRESS,
        help=argparse.SUPPRESS,
    )


_ROLE = re.compile(r":(?:func|mod|class|data|meth|attr|ref|doc):`~?([^`]+)`")


def plain(text: str) -> str:
    """``text`` (a docstring paragraph) without reST markup, for argparse help and descriptions:
    ``:func:`x``` -> ``x``, double backquotes dropped."""
    return _ROLE.sub(r"\1", text).replace("``", "")


def load_vehicle(args):
    """The vehicle named by ``args.vehicle`` (:func:`hsv_jsbsim.vehicle.geometry.load_vehicle`)."""
    from hsv_jsbsim.vehicle.geometry import load_vehicle as _load

    return _load(args.vehicle)


def parse_surfaces(text: str, option: str = "--surfaces") -> tuple[str, ...]:
    """The comma-separated surface names of ``option``; InputError if it names none."""
    surfaces = tuple(s.strip() for s in text.split(",") if s.strip())
    if not surfaces:
        raise InputError(f"{option} must name at least one surface")
    return surfaces


def check_output_dir(path, option: str = "--out", needed_bytes: int | None = None) -> None:
    """Make sure the output folder ``path`` can be written, before a long computation
    (:func:`hsv_jsbsim.io.files.check_output_dir`): created (with its parents) if missing, then
    InputError if it is not a folder, takes no file (read-only, no permission) or has less than
    ``needed_bytes`` free.  A folder created here is removed again if the command then fails
    while it is still empty."""
    from hsv_jsbsim.io.files import check_output_dir as _check

    _check(path, needed_bytes=needed_bytes, option=option)


@contextmanager
def progress_callback(desc: str, unit: str = "it", enabled: bool = True, total: int | None = None):
    """:func:`hsv_jsbsim.io.progress.progress_callback` (imported when used: tqdm stays out of
    ``hsv --help``)."""
    from hsv_jsbsim.io.progress import progress_callback as callback

    with callback(desc, unit=unit, enabled=enabled, total=total) as update:
        yield update
