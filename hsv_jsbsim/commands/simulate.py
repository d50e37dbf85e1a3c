"""``hsv simulate``, ``hsv run`` and ``hsv plot``: JSBSim runs with injected fluctuation moments.

``hsv simulate --altitude 20000 --mach 10 --beta0 1 --duration 20 --fluctuation sine --freq 1
--scale 1 [--assumptions full|paper] --out run.parquet`` flies the vehicle's JSBSim aircraft
(:func:`hsv_jsbsim.jsbsim.simulation.simulate`); ``hsv run scripts/FILE.xml [--fluctuation ...] --out
run.csv`` runs a JSBSim script with the injection hook (:func:`~hsv_jsbsim.jsbsim.simulation.run_script`);
both print the run's growth rate k with its 95 % interval, verdict and reason beside the 4-state
lateral model's unforced and forced k and the 1-DOF Mathieu k
(:func:`~hsv_jsbsim.jsbsim.predictions.predicted_growth`), and the mechanism of each and of the run
(:func:`~hsv_jsbsim.jsbsim.predictions.run_mechanism_attrs`, also written into the saved history's attrs).  ``hsv plot
run.parquet --out run.png`` draws beta, p, r, phi and the injected moments
(:func:`hsv_jsbsim.plots.simulation.plot_history`).
"""

from __future__ import annotations

import math

from hsv_jsbsim.commands._common import add_out, add_vehicle, add_verbose, check_number, jsbsim_console, plain
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.signals import AMPLITUDES, MODELS


def _add_fluctuation_args(p):
    g = p.add_argument_group("fluctuation (injected moments; see hsv_jsbsim.prms.signals)")
    g.add_argument("--fluctuation", choices=("none", *MODELS), default="none", help="fluctuation model (default none)")
    g.add_argument("--freq", type=float, default=None, metavar="HZ", help="forcing frequency [Hz] (sine models)")
    g.add_argument("--phase", type=float, default=0.0, metavar="RAD", help="phase [rad] (sine models)")
    g.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="factor on the fluctuating derivatives [-] (Mathieu b -> scale*b; default 1)",
    )
    g.add_argument(
        "--amplitude",
        choices=AMPLITUDES,
        default="peak",
        help="sine amplitude convention: peak = p_rms (the paper's reading, default) or rms "
        "(peak = sqrt(2) p_rms: equal rms with the broadband model)",
    )
    g.add_argument("--freqs", type=float, nargs="+", default=None, metavar="HZ", help="multi-sine frequencies [Hz]")
    g.add_argument("--amplitudes", type=float, nargs="+", default=None, help="multi-sine relative amplitudes [-]")
    g.add_argument(
        "--tau",
        type=float,
        default=None,
        metavar="S",
        help="broadband correlation time tau [s] (Laganelli-Wolfe F^1.433 delta*/U_e)",
    )
    g.add_argument(
        "--sampling",
        choices=("average", "point"),
        default="average",
        help="broadband: step averages (default) or point samples of the OU process",
    )
    g.add_argument(
        "--update-interval",
        type=float,
        default=1.0,
        metavar="S",
        help="re-evaluate the fluctuation coefficients every S seconds (0: never; default 1)",
    )
    g.add_argument("--seed", type=int, default=None, help="random seed (broadband, random phases)")
    g.add_argument(
        "--window",
        type=float,
        nargs=2,
        default=None,
        metavar=("T0", "T1"),
        help="time window [s] of the growth-rate fit (default: automatic)",
    )


def _fluctuation(args):
    if args.fluctuation == "none":
        return None
    d = {
        "model": args.fluctuation,
        "scale": args.scale,
        "update_interval_s": args.update_interval,
        "amplitude": args.amplitude,
    }
    if args.fluctuation in ("sine", "sine-additive"):
        if args.freq is None:
            raise InputError(f"--fluctuation {args.fluctuation} needs --freq HZ")
        d["freq_hz"] = args.freq
        d["phase_rad"] = args.phase
    elif args.fluctuation == "multi-sine":
        if not args.freqs:
            raise InputError("--fluctuation multi-sine needs --freqs HZ [HZ ...]")
        d["freqs_hz"] = args.freqs
        if args.amplitudes is not None:
            d["amplitudes"] = args.amplitudes
    elif args.fluctuation == "broadband":
        if args.tau is not None:
            d["tau_s"] = args.tau
        d["sampling"] = args.sampling
    return d


def _fmt_k(k):
    return "n/a" if k is None or not math.isfinite(k) else f"{k:+.5f} log10/s"


def _k_jsbsim_line(a):
    """``k JSBSim: k [95 %: lo, hi], verdict (reason)`` from a run's attrs."""
    k = a.get("k_log10_per_s")
    ci = a.get("k_ci_log10_per_s") or [math.nan, math.nan]
    lo, hi = (math.nan if x is None else float(x) for x in ci)
    interval = f" [95 %: {lo:+.4f}, {hi:+.4f}]" if math.isfinite(lo) and math.isfinite(hi) else " [95 %: none]"
    reason = a.get("k_reason") or a.get("k_note") or ""
    method = f"{a.get('k_method')}: " if a.get("k_method") else ""
    return f"k JSBSim:            {_fmt_k(k)}{interval}, {a.get('k_verdict', 'undetermined')} ({method}{reason})"


def _report(df, pred):
    a = df.attrs
    lines = []
    status = f"diverged at t = {a['diverged_time_s']:.3f} s" if a.get("diverged") else "completed"
    lines.append(f"run: {len(df)} rows to t = {df['time_s'].iloc[-1]:.3f} s, {status}")
    if "altitude_drift_m" in a:
        lines.append(
            f"drift: altitude {a['altitude_drift_m']:+.3f} m, Mach {a['mach_drift']:+.5f}, "
            f"alpha {a['alpha_drift_deg']:+.5f} deg"
        )
    if a.get("alpha_trim_deg") is not None:
        lines.append(f"trim: alpha {a['alpha_trim_deg']:.5f} deg, elevator {a.get('elevator_trim_deg', 0.0):.4f} deg")
    lines.append(_k_jsbsim_line(a))
    if pred is not None:
        lines.append(
            f"k lateral, unforced: {_fmt_k(pred.get('k_lateral_unforced'))} (largest Re of the 4-state "
            "model's eigenvalues / ln 10)"
        )
        if pred["k_lateral"] is not None:
            lines.append(f"k lateral, forced:   {_fmt_k(pred['k_lateral'])} ({pred['lateral_note']})")
        else:
            lines.append(f"k lateral, forced:   {pred['lateral_note']}")
        lines.append(
            f"k 1-DOF Mathieu:     {_fmt_k(pred['k_mathieu'])} (a = {pred['a_per_s2']:.6g} 1/s^2, "
            f"b = {pred['b_per_s2']:.6g} 1/s^2; {pred['mathieu_note']})"
        )
        if pred.get("k_mathieu_table") is not None:
            lines.append(
                f"k 1-DOF, table a:    {_fmt_k(pred['k_mathieu_table'])} (a = {pred['a_table_per_s2']:.6g} 1/s^2:"
                " the aircraft's tables at |beta| below their first breakpoint)"
            )
        lines.append(f"mechanism, lateral:  {pred['mechanism_linear']} ({pred['mechanism_linear_note']})")
        lines.append(
            f"mechanism, 1-DOF:    {pred['mechanism_paper']}"
            + (
                " (a < 0: negative restoring stiffness, no fluctuation needed)"
                if pred["mechanism_paper"] == "static_divergence"
                else ""
            )
        )
    if a.get("mechanism"):
        extra = []
        if a.get("diverged"):
            extra.append("stopped at the beta/alpha limit")
        share = a.get("saturated_share")
        if share is not None and math.isfinite(share):
            extra.append(f"surfaces at a stop over {100 * share:.1f} % of the rows")
        if a.get("resonance_bounded") is True:
            extra.append(f"bounded: |beta| stopped growing near {a['saturation_amplitude_deg']:.3g} deg")
        elif a.get("resonance_bounded") is False:
            extra.append("not bounded")
        lines.append(f"mechanism of the run: {a['mechanism']}" + (f" ({'; '.join(extra)})" if extra else ""))
    return "\n".join(lines)


def _predict(
    vehicle,
    altitude_m,
    mach,
    alpha_deg,
    fluctuation,
    assumptions,
    tau_s,
    variance,
    aircraft_xml=None,
    attrs=None,
    df=None,
):
    """The reduced models' k for a run; the lateral model at the run's own trim (``attrs``).
    With the run's history ``df``, its mechanism (``run_mechanism_attrs``) goes into its attrs."""
    if vehicle is None:
        return None
    from hsv_jsbsim.jsbsim.predictions import predicted_growth, run_mechanism_attrs

    attrs = attrs or {}
    pred = predicted_growth(
        vehicle,
        altitude_m,
        mach,
        alpha_deg,
        fluctuation,
        assumptions,
        tau_s=tau_s,
        variance=variance,
        aircraft_xml=aircraft_xml,
        alpha_trim_deg=attrs.get("alpha_trim_deg"),
        elevator_trim_deg=attrs.get("elevator_trim_deg"),
    )
    if df is not None:
        df.attrs.update(run_mechanism_attrs(df.attrs, pred))
    return pred


#: The variance of g handed to the broadband prediction (``predicted_growth(..., variance=)``),
#: as the batch worker does: the small-noise formula needs g's spectral density at 2 omega
#: (a few Hz), far below pi/dt, where the step-averaged OU sequence the run injects keeps the
#: density 2 tau of the unit-variance process (measured: dt sum_k R_k = 4.77e-4 s against
#: 2 tau = 4.78e-4 s, tau 2.39e-4 s, dt 1 ms, 2e6 steps), not 2 tau var_avg with the averaged
#: sequence's own variance (``ou_average_rms**2``, 0.37 there), which this command and ``hsv run``
#: used before issue 18.
BROADBAND_VARIANCE = 1.0


def history_min_bytes(duration_s, dt_s) -> int:
    """A lower bound of the size [bytes] of a full-length run's time history: one row every
    :func:`hsv_jsbsim.jsbsim.simulation.default_record_every` steps (fewer than with a forcing
    frequency or broadband), every column of :data:`~hsv_jsbsim.jsbsim.simulation.COLUMNS` at
    least 4 bytes (CSV: a digit, a point, a digit and a comma; Parquet: float32 or more).  A run
    that diverges early writes less; the preflight asks for room for a run that does not."""
    from hsv_jsbsim.jsbsim.simulation import COLUMNS, default_record_every

    if not (math.isfinite(duration_s) and math.isfinite(dt_s) and duration_s > 0 and dt_s > 0):
        return 0  # the run's own checks say what is wrong
    rows = int(duration_s / (dt_s * default_record_every(dt_s))) + 1
    return 4 * len(COLUMNS) * rows


def _check_length(duration_s, dt_s=None):
    """InputError unless the run's length and step count are in range
    (:func:`hsv_jsbsim.jsbsim.limits.check_run_length`), before JSBSim starts."""
    if duration_s is None:
        return
    from hsv_jsbsim.jsbsim.limits import check_run_length

    dt = None if dt_s is None else check_number(dt_s, "--dt", 0.0, 0.1, "s", lo_open=True)
    check_run_length(check_number(duration_s, "--duration", 0.0, 1e300, "s", lo_open=True), dt, what="--duration")


def _check_out(args, duration_s=None):
    """Preflight of ``--out``: its suffix, its folder (writable, room for the history)."""
    if args.out is None:
        return
    if not str(args.out).lower().endswith((".csv", ".parquet")):
        raise InputError(f"--out {args.out!r} must end in .csv or .parquet")
    from hsv_jsbsim.io.files import check_output_path

    need = history_min_bytes(duration_s, args.dt) if duration_s is not None and hasattr(args, "dt") else None
    check_output_path(args.out, needed_bytes=need)


def _save(df, args, command):
    """Write the history to ``--out``; if the file system refuses (full, read-only, the folder
    gone), to a rescue file in the system's temporary folder, and say where (exit status 2)."""
    from hsv_jsbsim.io.files import write_or_rescue
    from hsv_jsbsim.jsbsim.simulation import save_history

    write_or_rescue(lambda p: save_history(df, p), args.out, label=command, what="the run's time history")
    print(f"wrote {args.out}")


def _cmd_simulate(args):
    from hsv_jsbsim.aero.validity import check_altitude, check_mach
    from hsv_jsbsim.jsbsim.simulation import resolve_aircraft, simulate

    fl = _fluctuation(args)
    check_mach(args.mach, "--mach")
    check_altitude(args.altitude, "--altitude")
    _check_length(args.duration, args.dt)
    _check_out(args, args.duration)
    jsbsim_console(args.verbose)
    df = simulate(
        args.vehicle,
        args.altitude,
        args.mach,
        alpha_deg=args.alpha,
        beta0_deg=args.beta0,
        duration_s=args.duration,
        dt_s=args.dt,
        fluctuation=fl,
        seed=args.seed,
        assumptions=args.assumptions,
        root_dir=args.root,
        beta_limit_deg=args.beta_limit,
        hold_mach=args.hold_mach,
        growth_window_s=args.window,
    )
    ref = resolve_aircraft(args.vehicle, args.assumptions, args.root)
    pred = _predict(
        ref.vehicle,
        args.altitude,
        args.mach,
        args.alpha,
        fl,
        args.assumptions,
        df.attrs.get("tau_s"),
        BROADBAND_VARIANCE,
        aircraft_xml=ref.xml_path,
        attrs=df.attrs,
        df=df,
    )
    print(_report(df, pred), flush=True)
    if args.out is not None:
        _save(df, args, "simulate")
    return 0


def _cmd_run(args):
    from hsv_jsbsim.jsbsim.simulation import run_script
    from hsv_jsbsim.vehicle.geometry import available_vehicles, load_vehicle

    fl = _fluctuation(args)
    _check_length(args.duration)
    _check_out(args)  # (the script's time step and length are known once it is loaded)
    jsbsim_console(args.verbose)
    df = run_script(
        args.script,
        fluctuation=fl,
        seed=args.seed,
        root_dir=args.root,
        duration_s=args.duration,
        beta_limit_deg=args.beta_limit,
        growth_window_s=args.window,
    )
    name = df.attrs["aircraft"]
    base = name[: -len("_paper")] if name.endswith("_paper") else name
    pred = None
    if base in available_vehicles() and len(df):
        row = df.iloc[0]
        pred = _predict(
            load_vehicle(base),
            float(row["altitude_m"]),
            float(row["mach"]),
            float(row["alpha_deg"]),
            fl,
            "full",
            df.attrs.get("tau_s"),
            BROADBAND_VARIANCE,
            df=df,
        )
    print(_report(df, pred))
    if pred is not None:
        print(
            "(predictions at the script's initial condition, with the vehicle file's SAS gains: a script that"
            " sets other gains is not what the lateral model describes)",
            flush=True,
        )
    if args.out is not None:
        _save(df, args, "run")
    return 0


def _cmd_plot(args):
    from hsv_jsbsim.io.files import check_figure_path
    from hsv_jsbsim.jsbsim.simulation import load_history
    from hsv_jsbsim.plots.simulation import plot_history

    check_figure_path(args.out)
    df = load_history(args.history)
    plot_history(df, args.out)
    print(f"wrote {args.out}")
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "simulate",
        help="JSBSim run from a trimmed condition with injected fluctuation",
        description=plain(__doc__.split("\n\n")[0]),
    )
    add_vehicle(p, ", or a JSBSim aircraft XML")
    p.add_argument("--root", default=None, help="JSBSim root folder holding aircraft/<name>/ (default: repo or cache)")
    p.add_argument("--altitude", type=float, default=20000.0, metavar="M", help="initial altitude [m] (default 20000)")
    p.add_argument("--mach", type=float, default=10.0, help="initial Mach number [-] (default 10)")
    p.add_argument(
        "--alpha",
        type=float,
        default=0.0,
        metavar="DEG",
        help="angle of attack [deg]: trim guess (full) or held value (paper); default 0",
    )
    p.add_argument("--beta0", type=float, default=1.0, metavar="DEG", help="initial sideslip [deg] (default 1)")
    p.add_argument("--duration", type=float, default=20.0, metavar="S", help="simulated time [s] (default 20)")
    p.add_argument("--dt", type=float, default=0.001, metavar="S", help="JSBSim time step [s] (default 0.001)")
    p.add_argument(
        "--assumptions",
        choices=("full", "paper"),
        default="full",
        help="full 6-DOF with SAS, or the paper's simplifications (default full)",
    )
    p.add_argument(
        "--beta-limit", type=float, default=30.0, metavar="DEG", help="stop when |beta| exceeds this [deg] (default 30)"
    )
    p.add_argument("--hold-mach", action="store_true", help="full: cancel the trim drag with a constant force")
    _add_fluctuation_args(p)
    add_out(p, "write the time history (.csv or .parquet)")
    add_verbose(p)
    p.set_defaults(func=_cmd_simulate)

    r = subparsers.add_parser(
        "run",
        help="run a JSBSim script with the fluctuation hook active",
        description="Run a JSBSim script with the p_rms injection hook, e.g. "
        "hsv run scripts/htv2_like_20km_mach10_yaw_kick.xml --fluctuation sine "
        "--freq 1 --out kick.csv",
    )
    r.add_argument("script", help="JSBSim script (e.g. scripts/htv2_like_20km_mach10_yaw_kick.xml)")
    r.add_argument("--root", default=None, help="JSBSim root (default: the folder above scripts/)")
    r.add_argument("--duration", type=float, default=None, metavar="S", help="stop earlier than the script's end [s]")
    r.add_argument("--beta-limit", type=float, default=30.0, metavar="DEG", help="stop when |beta| exceeds this")
    _add_fluctuation_args(r)
    add_out(r, "write the time history (.csv or .parquet)")
    add_verbose(r)
    r.set_defaults(func=_cmd_run)

    q = subparsers.add_parser("plot", help="plot a time history written by hsv simulate / hsv run")
    q.add_argument("history", help="run.parquet or run.csv")
    add_out(q, "image file (.png, .pdf, .svg)", required=True)
    q.set_defaults(func=_cmd_plot)
