"""``hsv mc``: batch Monte Carlo over altitude and Mach (see :mod:`hsv_jsbsim.batch.runner`).

``hsv mc run STUDY.toml --out DIR [--workers N] [--scheduler tcp://HOST:PORT] [--resume]``
    run a study into a results folder (progress bar on stderr, a summary line on stdout);
``hsv mc summarize DIR [--out DIR2]``
    tables per dispersion and figures (written to DIR/summary or DIR2);
``hsv mc one STUDY.toml --run-id ID``
    re-run one run of a study alone, in this process, and print its row as JSON.

The batch modules (pandas, pyarrow, scipy, JSBSim) are imported inside the handlers: every
command module is imported to build the parser, and ``hsv --help`` must stay fast.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from hsv_jsbsim.commands._common import check_output_dir
from hsv_jsbsim.io.jsonsafe import to_jsonable


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "mc",
        help="batch Monte Carlo studies over altitude x Mach (Dask)",
        description="Batch Monte Carlo studies over the flight envelope.",
    )
    sub = p.add_subparsers(dest="mc_command", metavar="SUBCOMMAND")

    r = sub.add_parser(
        "run",
        help="run a study file into a results folder",
        description="Run a study (TOML, see data/studies/) into a Parquet store. "
        "Default: a local Dask cluster, one single-threaded worker "
        "process per core.",
    )
    r.add_argument("study", metavar="STUDY.toml", help="study file (TOML; examples in data/studies/)")
    r.add_argument("--out", required=True, metavar="DIR", help="results folder")
    r.add_argument(
        "--workers", type=int, default=None, metavar="N", help="local worker processes (default: number of cores)"
    )
    r.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="use an existing Dask cluster, e.g. tcp://127.0.0.1:8786"
    )
    r.add_argument(
        "--resume", action="store_true", help="continue a study already in DIR (runs only the ids not yet stored)"
    )
    r.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true", help="no progress on stderr")
    r.set_defaults(func=_run)

    s = sub.add_parser("summarize", help="tables and figures of a results folder")
    s.add_argument("dir", metavar="DIR", help="results folder written by hsv mc run")
    s.add_argument("--out", default=None, metavar="DIR", help="where to write (default DIR/summary)")
    s.add_argument(
        "--k-threshold",
        type=float,
        default=None,
        metavar="K",
        help="k_jsbsim [log10/s] above which a run counts as unstable (default 0.002)",
    )
    s.set_defaults(func=_summarize)

    o = sub.add_parser("one", help="re-run one run of a study alone and print its row (JSON)")
    o.add_argument("study", metavar="STUDY.toml", help="study file (TOML) the run belongs to")
    o.add_argument(
        "--run-id", type=int, required=True, metavar="ID", help="run id in the study (the run_id column of its results)"
    )
    o.add_argument(
        "--verbose",
        action="store_true",
        help="show JSBSim's own console output (start-up banner, model loading); silenced by default",
    )
    o.set_defaults(func=_one)

    p.set_defaults(func=lambda args: (p.print_help(sys.stderr), 2)[1])


def _run(args) -> int:
    from hsv_jsbsim.batch.cluster import start_forkserver
    from hsv_jsbsim.batch.study import load_study

    # SIGTERM, like Ctrl-C, keeps every finished run: hsv_jsbsim.cli raises it as a
    # KeyboardInterrupt (errors.Terminated), which the runner handles.
    study = load_study(args.study)  # a bad study file is refused before the folder is made
    # and an unwritable or full folder before Dask starts (room at least for the study's copy
    # and its manifest, which holds the study again)
    check_output_dir(args.out, needed_bytes=2 * len(study.source_text.encode()))
    if args.scheduler is None:  # the local cluster's workers: their fork server imports meanwhile
        start_forkserver()
    from hsv_jsbsim.batch.runner import run_study

    outcome = run_study(
        study,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.no_progress,
    )
    print(
        f"{outcome.n_done} runs done ({outcome.n_failed} failed), {outcome.n_skipped} already "
        f"stored, {outcome.n_runs} in the study; results in {outcome.out_dir}"
    )
    return 0


def _summarize(args) -> int:
    from hsv_jsbsim.batch.summary import DEFAULT_K_THRESHOLD
    from hsv_jsbsim.plots.montecarlo import summarize

    thr = DEFAULT_K_THRESHOLD if args.k_threshold is None else args.k_threshold
    if Path(args.dir).is_dir():  # (else summarize says the results folder is missing)
        check_output_dir(args.out if args.out is not None else Path(args.dir) / "summary")
    written = summarize(args.dir, args.out, k_threshold=thr)
    for path in written:
        print(path)
    return 0


def _one(args) -> int:
    from hsv_jsbsim.batch.runner import run_one
    from hsv_jsbsim.batch.study import load_study
    from hsv_jsbsim.commands._common import jsbsim_console

    jsbsim_console(args.verbose)
    spec = load_study(args.study).spec(args.run_id)
    spec["save_history"] = False
    row = run_one(spec)
    row = {**{k: spec[k] for k in spec if k != "save_history"}, **row}
    row = to_jsonable(row)
    print(json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}, indent=1))
    return 0
