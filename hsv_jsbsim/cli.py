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
* Ctrl-C (SIGINT) prints ``hsv: interrupted`` and exits with 130, SIGTERM prints
  ``hsv: terminated`` and exits with 143 (128 + the signal number, as a shell reports a
  process killed by it): both unwind the command like an error (a KeyboardInterrupt, so that
  a batch keeps its finished runs), so no temporary file and no empty output folder it made is
  left; a second signal while the first is being handled is ignored (the clean-up finishes);
* a closed output pipe (``hsv ... | head``) exits quietly with 0;
* anything else (a plain ``ValueError`` from numpy, a ``ZeroDivisionError``, ...) is a bug in
  hsv_jsbsim: its traceback is printed with one line asking to report it, exit status 1.
"""

from __future__ import annotations

import argparse
import errno
import gc
import importlib
import os
import signal
import sys
import threading
import traceback

from hsv_jsbsim import __version__
from hsv_jsbsim.errors import InputError, Terminated
from hsv_jsbsim.io.files import OutputError, removing_created_dirs_on_failure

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
    "trajectory",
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
    system, a full disk; an :class:`~hsv_jsbsim.io.files.OutputError`), which the user fixes,
    not the program."""
    if isinstance(exc, OutputError):
        return True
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


#: Delay [s] before a signal that arrived inside an import (or a GC callback) is delivered again.
_IMPORT_RETRY_S = 0.05


def _gc_callback_codes() -> set:
    """The code objects of the functions in :data:`gc.callbacks` (bound methods included)."""
    codes = set()
    for cb in gc.callbacks:
        code = getattr(getattr(cb, "__func__", cb), "__code__", None)
        if code is not None:
            codes.add(code)
    return codes


def _in_swallowing_frame(frame) -> bool:
    """True if ``frame`` (or a caller) runs where Python swallows an exception: the import
    machinery running a module's code (libraries that catch every exception around their
    optional imports), a garbage-collector callback (distributed's GC diagnosis, in every
    process that runs a local Dask cluster) or a ``__del__`` method ("Exception ignored in")."""
    gc_codes = _gc_callback_codes()
    while frame is not None:
        code = frame.f_code
        if "importlib._bootstrap" in code.co_filename or code in gc_codes or code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


class _Signals:
    """SIGINT and SIGTERM handlers for one :func:`main` call: the first signal raises
    KeyboardInterrupt (SIGINT) or :class:`~hsv_jsbsim.errors.Terminated` (SIGTERM) in the main
    thread; later ones are ignored, so that the clean-up it starts (temporary files, the Dask
    cluster of ``hsv mc run``, the results store) runs to its end.

    A signal that arrives while a module is being imported is delivered again a moment later,
    once the import is done: an exception raised inside an import leaves a half-made module
    behind (a later NameError in scipy), and some libraries catch every exception around their
    optional imports (trimesh turns it into a placeholder module), which swallowed Ctrl-C.  The
    same holds for a signal inside a garbage-collector callback or a ``__del__`` method, where
    Python prints "Exception ignored" and goes on (``hsv reproduce`` then ran to its end)."""

    def __init__(self):
        self.raised = False
        self.active = False
        self.previous = {}

    def _again(self, signum):
        if self.active and not self.raised:
            os.kill(os.getpid(), signum)

    def _handle(self, signum, frame):
        if self.raised:
            return
        if _in_swallowing_frame(frame):
            timer = threading.Timer(_IMPORT_RETRY_S, self._again, (signum,))
            timer.daemon = True
            timer.start()
            return
        self.raised = True
        raise Terminated(signum) if signum == signal.SIGTERM else KeyboardInterrupt()

    def __enter__(self):
        self.active = True
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                if signal.getsignal(sig) is signal.SIG_IGN:  # e.g. started with nohup: leave it
                    continue
                self.previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        self.active = False
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False


def main(argv: list[str] | None = None) -> int:
    with _Signals():
        try:
            return _main(argv)
        except KeyboardInterrupt as exc:
            if isinstance(exc, Terminated):
                print("hsv: terminated", file=sys.stderr)
                return 128 + int(signal.SIGTERM)
            print("hsv: interrupted", file=sys.stderr)
            return 128 + int(signal.SIGINT)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        with removing_created_dirs_on_failure():
            status = args.func(args)
    except InputError as exc:
        print(f"hsv: error: {_one_line(exc)}", file=sys.stderr)
        return 2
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
