"""``hsv trajectory SCRIPT.xml``: frozen-time stability along a JSBSim script beside the 6-DOF run.

``hsv trajectory scripts/htv2_like_glide_50km_to_20km_kicks.xml --fluctuation sine --freq 1 --duration 30
--out traj.parquet --windows-out windows.csv --figure traj.png`` runs the script with the p_rms hook and
its no-kick baseline (:func:`hsv_jsbsim.jsbsim.trajectory.run_trajectory`), and prints per window
the JSBSim k with its 95 % interval and verdict, the frozen-time prediction over the window, and
whether they agree or the slow-variation condition fails there
(:func:`hsv_jsbsim.stability.trajectory.stability_along`), then the integrated amplification
over the run.  ``--history RUN.parquet`` takes a recorded run instead of flying the script.
The criteria and the numbers measured on the glide: ``docs/trajectory.md``.
"""

from __future__ import annotations

import math

from hsv_jsbsim.commands._common import add_verbose, check_number, jsbsim_console, plain
from hsv_jsbsim.commands.simulate import _add_fluctuation_args, _check_length, _fluctuation
from hsv_jsbsim.errors import InputError


def _fmt(x, spec="+.4f"):
    return "n/a" if x is None or not math.isfinite(float(x)) else format(float(x), spec)


def _window_line(w):
    ci = f"[{_fmt(w['ci_lo'])}, {_fmt(w['ci_hi'])}]"
    return (
        f"{w['kind']:>7} {w['t0_s']:8.2f}-{w['t1_s']:<8.2f} k JSBSim {_fmt(w['k_jsbsim'])} {ci} {w['verdict']:<12} "
        f"k frozen {_fmt(w['k_pred_window'])}  amp {_fmt(w['amp_pred_decades'], '+.3f')} / "
        f"{_fmt(w['amp_meas_decades'], '+.3f')} dec  {w['mechanism'] or '-'}: {w['status']}"
    )


def _amp_line(label, pred, diff, agree, largest, crit) -> str:
    """One line of the integrated amplification: predicted, difference, within the tolerance."""
    tol = crit.get("amp_tol_decades", 0.2)
    return (
        f"{label}: predicted {_fmt(pred, '+.3f')}, difference {_fmt(diff, '+.3f')} decades "
        f"({'within' if agree else 'outside'} {tol:g}; largest per segment {_fmt(largest, '.3f')})"
    )


def _summary_lines(along):
    s = along.attrs.get("summary") or {}
    crit = along.attrs.get("criteria") or {}
    if not s.get("n_segments"):
        return [
            "no free segment was fitted: nothing to compare with the frozen-time predictions (the run needs a "
            "kick or command change with a free decay after it; the table holds the predictions only)",
            *(f"note: {n}" for n in along.attrs.get("notes", [])),
        ]
    lines = [
        f"integrated amplification over {s.get('n_segments', 0)} free segment(s) "
        f"({_fmt(s.get('amp_span_s'), '.1f')} s): predicted {_fmt(s.get('amp_pred_decades'), '+.3f')}, "
        f"measured {_fmt(s.get('amp_meas_decades'), '+.3f')} decades, difference "
        f"{_fmt(s.get('amp_diff_decades'), '+.3f')} ({'within' if s.get('amp_agree') else 'outside'} "
        f"{crit.get('amp_tol_decades', 0.2):g} decades; largest per segment "
        f"{_fmt(s.get('amp_max_segment_diff_decades'), '.3f')})",
        _amp_line(
            f"  over the {s.get('n_slow_segments', 0)} slowly varying segment(s)",
            s.get("amp_slow_pred_decades"),
            s.get("amp_slow_diff_decades"),
            s.get("amp_slow_agree"),
            s.get("amp_slow_max_segment_diff_decades"),
            crit,
        ),
        _amp_line(
            "  to first order in the slow variation (frozen k + adiabatic correction), all segments",
            s.get("amp_pred_adiabatic_decades"),
            s.get("amp_diff_adiabatic_decades"),
            s.get("amp_adiabatic_agree"),
            s.get("amp_max_segment_diff_adiabatic_decades"),
            crit,
        ),
        f"windows: {s.get('n_windows', 0)} ({s.get('n_forced', 0)} forced, not judged); slowly varying "
        f"{s.get('n_slow', 0)}, of which agree {s.get('n_slow_agree', 0)}; slow variation fails in "
        f"{s.get('n_not_slow', 0)}",
        f"slow variation: {crit.get('slow', '')} (slow_eps {crit.get('slow_eps', 0.05):g}, adiabatic_tol "
        f"{crit.get('adiabatic_tol', 0.05):g})",
        f"agreement: {crit.get('agree', '')} (k_rel_tol {crit.get('k_rel_tol', 0.1):g})",
        f"forced k: {along.attrs.get('k_forced_method', '')}",
    ]
    lines += [f"note: {n}" for n in along.attrs.get("notes") or []]
    return lines


def _segments(values):
    if values is None:
        return None
    if len(values) % 2:
        raise InputError(f"--segments needs pairs T0 T1, got {len(values)} numbers")
    return [(values[i], values[i + 1]) for i in range(0, len(values), 2)]


def _cmd_trajectory(args):
    from pathlib import Path

    from hsv_jsbsim.io.files import check_figure_path, check_output_path, write_csv, write_or_rescue
    from hsv_jsbsim.jsbsim.history import load_history, save_history
    from hsv_jsbsim.jsbsim.trajectory import run_trajectory
    from hsv_jsbsim.stability.trajectory import windows_frame

    fl = _fluctuation(args)
    _check_length(args.duration)
    sample = check_number(args.sample, "--sample", 0.0, 60.0, "s", lo_open=True)
    window = None if args.window is None else check_number(args.window, "--window", 0.0, 1e6, "s", lo_open=True)
    segments = _segments(args.segments)
    for opt, path, suffixes in (
        ("--out", args.out, (".csv", ".parquet")),
        ("--history-out", args.history_out, (".csv", ".parquet")),
        ("--windows-out", args.windows_out, (".csv",)),
    ):
        if path is not None:
            if not str(path).lower().endswith(suffixes):
                raise InputError(f"{opt} {path!r} must end in {' or '.join(suffixes)}")
            check_output_path(path)
    if args.figure is not None:
        check_figure_path(args.figure)
    history = load_history(args.history) if args.history is not None else None
    if history is None and not Path(args.script).is_file():
        raise InputError(f"no JSBSim script {args.script!r}")
    jsbsim_console(args.verbose)
    run = run_trajectory(
        args.script,
        fl,
        args.seed,
        root_dir=args.root,
        baseline=args.baseline,
        duration_s=args.duration,
        beta_limit_deg=args.beta_limit,
        vehicle=args.vehicle,
        sample_s=sample,
        window_s=window,
        segments=segments,
        history=history,
    )
    along = run.along
    h = run.history
    status = f"diverged at t = {h.attrs['diverged_time_s']:.3f} s" if h.attrs.get("diverged") else "completed"
    print(
        f"run: {len(h)} rows to t = {h['time_s'].iloc[-1]:.3f} s, {status}; baseline: "
        f"{along.attrs.get('baseline_script') or 'none'}; {len(along)} instants every {sample:g} s"
    )
    for _, w in windows_frame(along).iterrows():
        print(_window_line(w))
    print("\n".join(_summary_lines(along)), flush=True)
    if args.out is not None:
        write_or_rescue(lambda p: save_history(along, p), args.out, label="trajectory", what="the trajectory table")
        print(f"wrote {args.out}")
    if args.windows_out is not None:
        write_or_rescue(
            lambda p: write_csv(windows_frame(along), p, float_format="%.9g"),
            args.windows_out,
            label="trajectory-windows",
            what="the window table",
        )
        print(f"wrote {args.windows_out}")
    if args.history_out is not None:
        write_or_rescue(lambda p: save_history(h, p), args.history_out, label="trajectory-run", what="the run")
        print(f"wrote {args.history_out}")
    if args.figure is not None:
        from hsv_jsbsim.plots.trajectory import trajectory_figure

        trajectory_figure(along, args.figure)
        print(f"wrote {args.figure}")
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "trajectory",
        help="frozen-time stability along a JSBSim script beside the 6-DOF run",
        description=plain(__doc__.split("\n\n")[0]),
        conflict_handler="resolve",  # --window here is the sliding length, not the fit window of hsv run
    )
    p.add_argument("script", help="JSBSim script (e.g. scripts/htv2_like_glide_50km_to_20km_kicks.xml)")
    p.add_argument("--history", default=None, metavar="RUN", help="a recorded run (.parquet/.csv): skip flying it")
    p.add_argument("--root", default=None, help="JSBSim root (default: the folder above scripts/)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop earlier than the script's end [s]")
    p.add_argument(
        "--beta-limit", type=float, default=30.0, metavar="DEG", help="stop when |beta| exceeds this [deg] (default 30)"
    )
    p.add_argument(
        "--vehicle",
        default=None,
        metavar="NAME_OR_PATH",
        help="vehicle of the predictions (default: the script's aircraft)",
    )
    _add_fluctuation_args(p)
    p.add_argument("--sample", type=float, default=0.1, metavar="S", help="spacing of the prediction instants [s]")
    p.add_argument(
        "--window",
        type=float,
        default=None,
        metavar="S",
        help="sliding-window length [s] (default max(10/f, 10 cycles of the least-stable mode, 1 s))",
    )
    p.add_argument(
        "--segments",
        type=float,
        nargs="+",
        default=None,
        metavar="T",
        help="free segments T0 T1 [T0 T1 ...] [s] (default: from the commands or the kicks)",
    )
    p.add_argument(
        "--baseline",
        default="auto",
        metavar="auto|none|SCRIPT",
        help="the no-kick baseline: auto (<stem>_nokick.xml, or <stem>.xml for <stem>_kicks.xml), none, or a script",
    )
    p.add_argument("--out", default=None, help="the table over time (.parquet or .csv; windows in its metadata)")
    p.add_argument("--windows-out", default=None, metavar="CSV", help="the window table (.csv)")
    p.add_argument("--figure", default=None, metavar="PNG", help="the figure (.png, .pdf, .svg)")
    p.add_argument("--history-out", default=None, metavar="RUN", help="the run's time history (.parquet or .csv)")
    add_verbose(p)
    p.set_defaults(func=_cmd_trajectory)
