"""``hsv reproduce [--out DIR] [--quick] [--vehicle V]``: the paper end to end (see
:mod:`hsv_jsbsim.report.reproduce`)."""

from __future__ import annotations

from pathlib import Path

from hsv_jsbsim.commands._common import add_out, add_vehicle, add_verbose, check_output_dir, jsbsim_console


def register(sub):
    p = sub.add_parser(
        "reproduce",
        help="redo Wei & Huang end to end; write report.md/report.html with the paper's results beside ours",
    )
    add_out(p, "output folder", default="reproduce_out", type=Path)
    p.add_argument("--quick", action="store_true", help="coarser grids and fewer runs, same stages (< 60 s)")
    add_vehicle(p)
    add_verbose(p)
    p.set_defaults(func=run)


def run(args):
    from hsv_jsbsim.report.reproduce import reproduce  # inside: see hsv_jsbsim.commands._common

    check_output_dir(args.out)
    jsbsim_console(args.verbose)
    path = reproduce(args.out, quick=args.quick, vehicle=args.vehicle)
    print(path)
    return 0
