"""``hsv reproduce [--out DIR] [--quick] [--vehicle V] [--workers N] [--quiet]``: the paper end to
end (see :mod:`hsv_jsbsim.report.reproduce`).  Progress on stderr: a line as each stage starts and
ends, a line when the shared local Dask cluster is ready, and a bar for the long stages' steps
(``--quiet``: none); the report's path on stdout."""

from __future__ import annotations

from pathlib import Path

from hsv_jsbsim.commands._common import (
    add_out,
    add_quiet,
    add_vehicle,
    add_verbose,
    check_output_dir,
    jsbsim_console,
)


def register(sub):
    p = sub.add_parser(
        "reproduce",
        help="redo Wei & Huang end to end; write report.md/report.html with the paper's results beside ours",
        description="Redo Wei & Huang end to end into the output folder: report.md, a self-contained "
        "report.html, the figures (PNG) and the CSVs behind every table, with the paper's results beside "
        "ours; the report's path on stdout. On stderr, a line as each of the 7 stages starts and ends "
        "(with its time [s]) and a progress bar over the steps of the long ones (the Figure 4 charts, "
        "the JSBSim runs, the Monte Carlo runs). The JSBSim runs of stages 5 and 6 fly in parallel on one local "
        "Dask cluster (--workers processes), started in the background with the first stage.",
    )
    add_out(p, "output folder", default="reproduce_out", type=Path)
    p.add_argument("--quick", action="store_true", help="coarser grids and fewer runs, same stages (< 60 s)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes of the local Dask cluster that the JSBSim runs of stages 5 and 6 share "
        "(default: number of cores)",
    )
    add_vehicle(p)
    add_verbose(p)
    add_quiet(p, help_text="no progress on stderr (neither the stage lines nor the bars)")
    p.set_defaults(func=run)


def run(args):
    from hsv_jsbsim.batch.cluster import check_workers_option, start_forkserver  # inside: see commands._common

    check_workers_option(args.workers)  # before the folder is made
    check_output_dir(args.out)
    start_forkserver()  # the workers' fork server imports while this process does
    from hsv_jsbsim.report.reproduce import reproduce

    jsbsim_console(args.verbose)
    path = reproduce(args.out, quick=args.quick, vehicle=args.vehicle, progress=not args.quiet, workers=args.workers)
    print(path)
    return 0
