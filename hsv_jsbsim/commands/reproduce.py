"""``hsv reproduce [--out DIR] [--quick]``: the paper end to end (see hsv_jsbsim.report.reproduce)."""

from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "reproduce",
        help="redo Wei & Huang end to end; write report.md/report.html with the paper's results beside ours",
    )
    p.add_argument("--out", default="reproduce_out", type=Path, help="output folder (default: reproduce_out)")
    p.add_argument("--quick", action="store_true", help="coarser grids and fewer runs, same stages (< 60 s)")
    p.set_defaults(func=run)


def run(args):
    from hsv_jsbsim.report.reproduce import reproduce

    if args.out.exists() and not args.out.is_dir():
        raise NotADirectoryError(f"--out {args.out} exists and is not a folder")
    path = reproduce(args.out, quick=args.quick)
    print(path)
    return 0
