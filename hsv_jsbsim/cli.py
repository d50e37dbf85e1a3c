"""The ``hsv`` command: a thin layer that parses arguments and calls one library function.

Each command group lives in its own module under :mod:`hsv_jsbsim.commands`; a module there
defines ``register(subparsers)`` which adds its sub-parser(s) and sets ``func`` (a callable
taking the parsed ``argparse.Namespace`` and returning an exit status or None).  No physics
lives here.

Exit status and what the user sees (:func:`main`):

* a user error, :class:`hsv_jsbsim.errors.InputError` or the user's own file-system error
  (a missing file, a permission, a folder where a file was wanted or the other way round, a
  read-only or full disk: :func:`is_user_os_error`), prints one line ``hsv: error: ...`` on
  stderr and exits with 2, no traceback;
* Ctrl-C prints ``hsv: interrupted`` and exits with 130;
* a closed output pipe (``hsv ... | head``) exits quietly with 0;
* anything else (a plain ``ValueError`` from numpy, a ``ZeroDivisionError``, ...) is a bug in
  hsv_jsbsim: its traceback is printed with one line asking to report it, exit status 1.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import sys
import traceback

from hsv_jsbsim import __version__
from hsv_jsbsim.errors import InputError

#: Where a bug is reported (the line printed under an unexpected traceback).
ISSUE_TRACKER = "the hsv_jsbsim issue tracker (see README.md)"

#: errno values of an OSError that is the user's file system, not a bug: missing file or
#: folder, permission, file/folder mix-up, read-only file system, disk full or over quota.
USER_OS_ERRNOS = frozenset(
    {
        errno.ENOENT,
        errno.EACCES,
        errno.EPERM,
        errno.EISDIR,
        errno.ENOTDIR,
        errno.EROFS,
        errno.ENOSPC,
        errno.EDQUOT,
        errno.EEXIST,
        errno.ENOTEMPTY,
        errno.ENAMETOOLONG,
    }
)

#: Command modules, in the order their commands are listed by ``hsv --help``.
COMMAND_MODULES = (
    "reproduce",
    "geometry",
    "vehicle",
    "aero",
    "prms",
    "mathieu",
    "build_aircraft",
    "simulate",
    "lateral",
    "mc",
    "export",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hsv",
        description="Hypersonic-vehicle lateral stability under pressure fluctuation, on JSBSim.",
    )
    parser.add_argument("--version", action="version", version=f"hsv_jsbsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"hsv_jsbsim.commands.{name}")
        except ModuleNotFoundError as exc:  # a command group not built yet
            if exc.name == f"hsv_jsbsim.commands.{name}":
                continue
            raise
        module.register(sub)
    return parser


def is_user_os_error(exc: BaseException) -> bool:
    """True if ``exc`` is an OSError of the user's own file system (:data:`USER_OS_ERRNOS`:
    FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError, a read-only file
    system, a full disk), which the user fixes, not the program."""
    if isinstance(exc, (FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError)):
        return True
    return isinstance(exc, OSError) and not isinstance(exc, BrokenPipeError) and exc.errno in USER_OS_ERRNOS


def _one_line(exc: BaseException) -> str:
    """``exc`` as one line: its message, or for an OSError without one its strerror and file."""
    text = str(exc)
    if isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        text = f"{exc.strerror}: {exc.filename!s}"
        if exc.filename2 is not None:
            text += f" -> {exc.filename2!s}"
    return " ".join(text.split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        status = args.func(args)
    except InputError as exc:
        print(f"hsv: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hsv: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    except Exception as exc:  # noqa: BLE001 - the one place that decides user error or bug
        if is_user_os_error(exc):
            print(f"hsv: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        traceback.print_exc(file=sys.stderr)
        print(
            f"hsv: internal error ({type(exc).__name__}): this is a bug in hsv_jsbsim; please report it at "
            f"{ISSUE_TRACKER} with the command you ran and the traceback above.",
            file=sys.stderr,
        )
        return 1
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
