"""The ``hsv`` command: a thin layer that parses arguments and calls one library function.

Each command group lives in its own module under :mod:`hsv_jsbsim.commands`; a module there
defines ``register(subparsers)`` which adds its sub-parser(s) and sets ``func`` (a callable
taking the parsed ``argparse.Namespace`` and returning an exit status or None).  No physics
lives here.

User errors (``ValueError`` and its subclass :class:`hsv_jsbsim.errors.InputError`,
``FileNotFoundError``) print one line on stderr and exit with status 2, no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hsv_jsbsim import __version__

#: Command modules, in the order their commands are listed by ``hsv --help``.
COMMAND_MODULES = (
    "reproduce",
    "geometry",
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        status = args.func(args)
    except (ValueError, FileNotFoundError, NotADirectoryError, IsADirectoryError) as exc:
        print(f"hsv: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hsv: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
