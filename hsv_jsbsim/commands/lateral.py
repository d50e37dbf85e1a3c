"""The 4-state linear periodic lateral model (beta, p, r, phi).

    hsv lateral k --mach 10 --altitude 20000 --freq 1 --scale 1 [--assumptions full|paper]
    hsv lateral chart --freq 1 10 100 [--out DIR] [--mach 10] [--map-scale 1] ...
    hsv lateral mechanism [--out DIR] [--freq HZ --scale S] [--no-trim] [--mach-min 5 ...]
    hsv lateral yaw-damper --freq 1 10 100 [--out DIR]
    hsv lateral yaw-damper-check --mach 10 --altitude 20000 --freq 1 --scale 1

Altitudes are in metres (``--altitude``, ``--alt-min``, ``--alt-max``); the kilometre options
of earlier releases (``--altitude-km``, ``--alt-min-km``, ``--alt-max-km``) still work, with a
deprecation note on stderr.

``k`` prints the Floquet growth rate [log10/s] of the lateral model beside the paper's 1-DOF
prediction and the nearest damped Mathieu equation; ``chart`` writes the stability maps (k of
the full model next to the paper's, and where they disagree; PNG per frequency, CSV, NetCDF);
``mechanism`` writes the map of the lateral model's mechanism over Mach x altitude at the tables'
vertical trim (unforced unless ``--freq`` is given: where the vehicle is unstable without any
fluctuation; CSV + PNG); ``yaw-damper`` prints the yaw-damper gain that stabilises the worst case of the maps at each
frequency; ``yaw-damper-check`` finds the gain at one condition (JSBSim's trim) and flies
multiples of it in JSBSim.
"""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.commands._common import (
    add_deprecated_km,
    add_out,
    add_quiet,
    add_vehicle,
    add_verbose,
    check_count,
    check_output_dir,
    jsbsim_console,
    load_vehicle,
    plain,
    progress_callback,
)
from hsv_jsbsim.errors import InputError

_vehicle = load_vehicle


def _model_kw(args):
    kw = {}
    if getattr(args, "no_roll_hold", False):
        kw["roll_hold"] = False
    if getattr(args, "yaw_damper_gain", None) is not None:
        kw["yaw_damper_gain_deg_per_deg_s"] = args.yaw_damper_gain
    return kw


def _k(args):
    from hsv_jsbsim.stability import lateral

    kw = _model_kw(args) if args.assumptions == "full" else {}
    m = lateral.linear_model(_vehicle(args), args.mach, args.altitude, args.alpha, args.assumptions, **kw)
    k = float(m.growth_rate(args.freq, args.scale))
    kp = float(m.paper_growth_rate(args.freq, args.scale))
    dm = m.damped_mathieu()
    ev = m.eigenvalues()
    print(
        f"lateral model ({args.assumptions}) at Mach {args.mach:g}, {args.altitude:g} m, alpha {args.alpha:g} deg; "
        f"sine {args.freq:g} Hz, scale {args.scale:g}"
    )
    print(f"  paper's a = {float(m.coefficients.a):.6g} 1/s^2, b = {float(m.coefficients.b):.6g} 1/s^2 (scale 1)")
    print("  eigenvalues of A0 [1/s]: " + ", ".join(f"{complex(e):.4g}" for e in ev))
    if np.isfinite(float(dm.a)):
        print(
            f"  nearest damped Mathieu: a = {float(dm.a):.6g} 1/s^2, b = {float(dm.b):.6g} 1/s^2, "
            f"c = {float(dm.damping):.6g} 1/s"
        )
    else:
        print("  nearest damped Mathieu: none (every root of A0 is real: no oscillation to compare)")
    print(f"  paper's 1-DOF k = {kp:.6g} log10/s")
    print("  lateral-model k [log10/s]:")
    print(f"{k:.10g}")
    return 0


#: Most points along one axis of a map (``--n-alt``, ``--n-scale``, ``--n-mach``).
MAX_MAP_POINTS = 500


def _counts(args):
    """InputError unless every ``--n-...`` of the command is an integer from 1 to :data:`MAX_MAP_POINTS`."""
    for name in ("n_alt", "n_scale", "n_mach"):
        if hasattr(args, name):
            check_count(getattr(args, name), "--" + name.replace("_", "-"), 1, MAX_MAP_POINTS)


def _maps_kw(args):
    _counts(args)
    return {
        "altitudes_m": np.linspace(args.alt_min, args.alt_max, args.n_alt),
        "scales": np.linspace(0.0, args.scale_max, args.n_scale),
        "machs": np.linspace(args.mach_min, args.mach_max, args.n_mach),
        "mach": args.mach,
        "map_scale": args.map_scale,
        "alpha_deg": args.alpha,
        **_model_kw(args),
    }


def _stability_maps(veh, args, kw):
    """:func:`hsv_jsbsim.stability.lateral.stability_maps` with its progress (one step per
    frequency; the first also designs the vehicle's SAS schedule, about 1-2 s) on stderr."""
    from hsv_jsbsim.stability import lateral

    with progress_callback("lateral maps", unit="freq", enabled=not args.quiet, total=len(args.freq)) as update:
        return lateral.stability_maps(veh, args.freq, progress=update, **kw)


def _write_maps(out_dir, ds):
    """``lateral_maps.csv`` (:func:`lateral.maps_table`) and ``lateral_maps.nc`` of the maps."""
    from pathlib import Path

    from hsv_jsbsim.io.files import atomic_output, write_csv
    from hsv_jsbsim.stability import lateral

    paths = [Path(out_dir) / "lateral_maps.csv", Path(out_dir) / "lateral_maps.nc"]
    write_csv(lateral.maps_table(ds), paths[0], float_format="%.10g")
    with atomic_output(paths[1]) as tmp:
        ds.assign({k: ds[k].astype("int8") for k in ("disagree_as", "disagree_ma")}).to_netcdf(tmp, engine="netcdf4")
    return paths


def _chart(args):
    from hsv_jsbsim.plots.lateral import save_maps_figures

    check_output_dir(args.out)  # before the maps
    ds = _stability_maps(_vehicle(args), args, _maps_kw(args))
    n_fig = int(ds.sizes["freq"])
    with progress_callback("lateral figures", unit="figure", enabled=not args.quiet, total=n_fig) as update:
        paths = save_maps_figures(args.out, ds, progress=update)
    paths += _write_maps(args.out, ds)
    for f in ds["freq"].values:
        s = ds.sel(freq=f)
        for tag, name in (("as", "altitude x scale"), ("ma", "Mach x altitude")):
            dis = float(s[f"disagree_{tag}"].mean())
            print(
                f"{float(f):g} Hz, {name}: k_full in [{float(s[f'k_full_{tag}'].min()):.4g}, "
                f"{float(s[f'k_full_{tag}'].max()):.4g}], k_paper in [{float(s[f'k_paper_{tag}'].min()):.4g}, "
                f"{float(s[f'k_paper_{tag}'].max()):.4g}] log10/s; disagree on {100 * dis:.1f} % of the map"
            )
    for p in paths:
        print(p)
    return 0


#: SAS overrides of ``hsv lateral mechanism --no-sas``: every lateral loop off.
BARE_AIRFRAME_SAS = {
    "sideslip_feedback_enabled": 0.0,
    "aileron_rudder_interconnect_enabled": 0.0,
    "lqr_schedule_enabled": 0.0,
}


def _schedule(args):
    from pathlib import Path

    from hsv_jsbsim.io.files import atomic_output
    from hsv_jsbsim.stability.schedule import design_schedule, schedule_summary

    check_output_dir(args.out)
    ds = design_schedule(_vehicle(args))
    out = Path(args.out)
    nc = out / "sas_schedule.nc"
    with atomic_output(nc) as tmp:
        flags = {k: ds[k].astype("i1") for k in ("trimmed", "in_atmosphere", "stabilisable")}
        ds.assign(flags).to_netcdf(tmp)
    flat = ds.drop_vars(["gain_lateral", "gain_lateral_normalised", "channel", "state"]).to_dataframe().reset_index()
    for c in ds["channel"].values:
        for x in ds["state"].values:
            flat[f"G_{c}_{x}"] = ds["gain_lateral_normalised"].sel(channel=c, state=x).values.ravel()
    flat["qbar_Pa"] = 10.0 ** flat["log10_qbar"]
    csv = out / "sas_schedule.csv"
    with atomic_output(csv) as tmp:
        flat.to_csv(tmp, index=False, float_format="%.10g")
    print(schedule_summary(ds))
    print(nc)
    print(csv)
    return 0


def _mechanism(args):
    from pathlib import Path

    from hsv_jsbsim.plots.mechanism import save_mechanism_figure
    from hsv_jsbsim.stability import lateral

    check_output_dir(args.out)
    if args.jsbsim_check < 0:
        raise InputError(f"--jsbsim-check must be >= 0 runs per region, got {args.jsbsim_check}")
    veh = _vehicle(args)
    kw = _model_kw(args)
    if args.no_sas:
        kw.update(roll_hold=False, yaw_damper=False, sas=dict(BARE_AIRFRAME_SAS))
    _counts(args)
    ds = lateral.mechanism_map(
        veh,
        np.linspace(args.mach_min, args.mach_max, args.n_mach),
        np.linspace(args.alt_min, args.alt_max, args.n_alt),
        alpha_deg=args.alpha,
        trim=not args.no_trim,
        freq_hz=args.freq,
        scale=args.scale,
        saturation_beta0_deg=args.beta0,
        **kw,
    )
    from hsv_jsbsim.io.files import write_csv

    csv = Path(args.out) / "mechanism_map.csv"
    write_csv(lateral.mechanism_table(ds), csv, float_format="%.10g")
    png = save_mechanism_figure(ds, Path(args.out) / "mechanism_map.png")
    mech = ds["mechanism"].values.ravel()
    for name in sorted(set(mech)):
        print(f"{name}: {int((mech == name).sum())} of {mech.size} points")
    if not args.no_trim:
        n = int((~ds["trimmed"].values).sum())
        if n:
            where = ", ".join(
                f"Mach {float(m):g} {float(h) / 1000:g} km"
                for m, h in zip(
                    *(ds[c].broadcast_like(ds["trimmed"]).values[~ds["trimmed"].values] for c in ("mach", "altitude")),
                    strict=True,
                )
            )
            print(f"no vertical trim at {n} points (model at alpha {args.alpha:g} deg, elevator 0): {where}")
        tr = ds["trimmed"].values
        share = float(np.mean(ds["mechanism"].values[tr] == "stable")) if tr.any() else float("nan")
        print(f"flyable (stable, no surface at a stop after {args.beta0:g} deg of sideslip): "
              f"{100 * share:.0f} % of the {int(tr.sum())} trimmed points")  # fmt: skip
    print(csv)
    print(png)
    if args.jsbsim_check:
        if args.freq is not None or args.no_sas:
            raise InputError(
                "--jsbsim-check flies the aircraft with its own SAS and no fluctuation: drop --freq/--no-sas"
            )
        from hsv_jsbsim.jsbsim.spotcheck import pick_spot_points, spot_check_map

        n_runs = len(pick_spot_points(ds, args.jsbsim_check))
        with progress_callback("JSBSim spot checks", unit="run", enabled=not args.quiet, total=n_runs) as update:
            chk = spot_check_map(veh, ds, per_region=args.jsbsim_check, progress=update)
        out = Path(args.out) / "mechanism_jsbsim_check.csv"
        chk.to_csv(out, index=False, float_format="%.10g")
        for r in chk.itertuples():
            print(f"  JSBSim Mach {r.mach:g} {r.altitude_m / 1000:g} km: predicted {r.predicted} "
                  f"(map: {r.predicted_map}), observed {r.observed}: {'agree' if r.agree else 'DISAGREE'}")  # fmt: skip
        print(f"JSBSim agrees with the linear model at {int(chk['agree'].sum())} of {len(chk)} points")
        print(out)
    return 0


def _yaw_damper(args):
    from hsv_jsbsim.stability import lateral

    if args.out:
        check_output_dir(args.out)  # before the maps
    veh = _vehicle(args)
    kw = _maps_kw(args)
    model_kw = {k: v for k, v in kw.items() if k in ("roll_hold",)}
    maps = _stability_maps(veh, args, kw)
    df = lateral.yaw_damper_study(veh, maps, gain_max=args.gain_max, **model_kw)
    print(
        f"yaw-damper gain kr [deg rudder per deg/s of r] that brings the worst case of the maps to k <= 0 "
        f"(gain_max {args.gain_max:g}; NaN: none does):"
    )
    print(df.to_string(index=False, float_format=lambda x: f"{x:.5g}"))
    if args.out:
        from pathlib import Path

        from hsv_jsbsim.io.files import write_csv

        p = Path(args.out) / "yaw_damper_study.csv"
        write_csv(df, p, float_format="%.10g")
        print(p)
    return 0


def _yaw_damper_check(args):
    from hsv_jsbsim.jsbsim import linearization
    from hsv_jsbsim.stability import lateral

    veh = _vehicle(args)
    jsbsim_console(args.verbose)
    lin_j = linearization.jsbsim_linearization(veh, args.mach, args.altitude, args.alpha)
    tr = lin_j.derivatives["jsbsim_trim"]
    model = lateral.linear_model(
        veh, args.mach, args.altitude, tr["alpha_trim_deg"], elevator_deg=tr["elevator_trim_deg"]
    )
    res = lateral.required_yaw_damper_gain(model, args.freq, args.scale, gain_max=args.gain_max)
    print(
        f"Mach {args.mach:g}, {args.altitude:g} m, JSBSim trim alpha {tr['alpha_trim_deg']:.4g} deg, elevator "
        f"{tr['elevator_trim_deg']:.4g} deg; sine {args.freq:g} Hz, scale {args.scale:g}"
    )
    print(
        f"  lateral model: k = {res.k_without:.5g} log10/s without the yaw damper; required kr = {res.gain:.5g} "
        f"deg/(deg/s) (k = {res.k_with:.3g})"
    )
    if not np.isfinite(res.gain):
        return 0
    gains = [f * res.gain for f in args.factors]
    df = linearization.yaw_damper_jsbsim_check(
        veh,
        args.mach,
        args.altitude,
        args.freq,
        args.scale,
        gains,
        alpha_deg=args.alpha,
        duration_s=args.duration,
        dt_s=args.dt,
    )
    print("  JSBSim runs (k over whole periods from 2 s; log10/s):")
    print(
        df[["gain_deg_per_deg_s", "k_jsbsim", "k_lateral", "diverged"]].to_string(
            index=False, float_format=lambda x: f"{x:.5g}"
        )
    )
    return 0


def _add_common(p, alpha=True):
    add_vehicle(p)
    if alpha:
        p.add_argument("--alpha", type=float, default=0.0, metavar="DEG", help="trim angle of attack [deg] (default 0)")


def _add_condition(p):
    """``--mach`` and ``--altitude`` [m] of one flight condition (``--altitude-km``: deprecated)."""
    p.add_argument("--mach", type=float, default=10.0, help="flight Mach number [-] (default 10)")
    p.add_argument("--altitude", type=float, default=20000.0, metavar="M", help="altitude [m] (default 20000)")
    add_deprecated_km(p, "--altitude-km", "--altitude", "altitude")


def _add_altitude_range(p):
    p.add_argument(
        "--alt-min", type=float, default=20000.0, metavar="M", help="lowest altitude of the maps [m] (default 20000)"
    )
    p.add_argument(
        "--alt-max", type=float, default=60000.0, metavar="M", help="highest altitude of the maps [m] (default 60000)"
    )
    add_deprecated_km(p, "--alt-min-km", "--alt-min", "alt_min")
    add_deprecated_km(p, "--alt-max-km", "--alt-max", "alt_max")


def _add_mach_range(p, n_mach):
    p.add_argument("--mach-min", type=float, default=5.0, help="lowest Mach number of the Mach axis [-] (default 5)")
    p.add_argument("--mach-max", type=float, default=25.0, help="highest Mach number of the Mach axis [-] (default 25)")
    p.add_argument("--n-mach", type=int, default=n_mach, help=f"number of Mach points [-] (default {n_mach})")


def _add_sas(p):
    p.add_argument("--no-roll-hold", action="store_true", help="switch the roll-attitude hold off")
    p.add_argument(
        "--yaw-damper-gain",
        type=float,
        default=None,
        metavar="KR",
        help="engage the yaw damper with this kr [deg rudder per deg/s of r]",
    )


def _add_maps(p):
    p.add_argument(
        "--freq",
        type=float,
        nargs="+",
        default=[1.0, 10.0, 100.0],
        metavar="HZ",
        help="forcing frequencies [Hz] (default 1 10 100)",
    )
    p.add_argument("--mach", type=float, default=10.0, help="Mach of the altitude x scale map [-] (default 10)")
    p.add_argument(
        "--map-scale", type=float, default=1.0, help="p_rms scale of the Mach x altitude map [-] (default 1)"
    )
    _add_altitude_range(p)
    p.add_argument("--n-alt", type=int, default=41, help="number of altitude points [-] (default 41)")
    p.add_argument(
        "--scale-max", type=float, default=20.0, help="largest p_rms scale of the altitude x scale map [-] (default 20)"
    )
    p.add_argument("--n-scale", type=int, default=41, help="number of scale points [-] (default 41)")
    _add_mach_range(p, 21)
    add_quiet(p)


def register(subparsers):
    p = subparsers.add_parser(
        "lateral",
        help="4-state linear periodic lateral model: k, stability maps, yaw damper",
        description=plain(__doc__.split("\n\n")[0]),
    )
    sub = p.add_subparsers(dest="lateral_command", metavar="SUBCOMMAND")
    pk = sub.add_parser(
        "k",
        help="growth rate k [log10/s] of the lateral model at one condition",
        description="Growth rate k [log10/s] of the 4-state lateral model at one flight condition, "
        "beside the paper's 1-DOF k and the nearest damped Mathieu equation.",
    )
    _add_common(pk)
    _add_condition(pk)
    pk.add_argument("--freq", type=float, required=True, metavar="HZ", help="forcing frequency [Hz]")
    pk.add_argument("--scale", type=float, default=1.0, help="p_rms scale factor [-] (default 1)")
    pk.add_argument(
        "--assumptions",
        choices=("full", "paper"),
        default="full",
        help="full physics with SAS, or the paper's simplifications (default full)",
    )
    _add_sas(pk)
    pk.set_defaults(func=_k)
    pc = sub.add_parser(
        "chart",
        help="stability maps: full model vs the paper's 1-DOF, and their disagreement",
        description="Stability maps of the lateral model beside the paper's 1-DOF model (PNG per "
        "frequency, CSV, NetCDF), with progress on stderr.",
    )
    _add_common(pc)
    _add_maps(pc)
    _add_sas(pc)
    add_out(pc, "output directory", default="lateral_maps")
    pc.set_defaults(func=_chart)
    pm = sub.add_parser("mechanism", help="map of the lateral model's mechanism over Mach x altitude (CSV + PNG)")
    _add_common(pm)
    pm.add_argument("--freq", type=float, default=None, metavar="HZ", help="forcing frequency [Hz] (default: unforced)")
    pm.add_argument("--scale", type=float, default=1.0, help="p_rms scale with --freq [-] (default 1)")
    pm.add_argument("--no-trim", action="store_true", help="at --alpha and elevator 0 instead of the vertical trim")
    _add_mach_range(pm, 9)
    _add_altitude_range(pm)
    pm.add_argument("--n-alt", type=int, default=9, help="number of altitude points [-] (default 9)")
    _add_sas(pm)
    pm.add_argument(
        "--no-sas", action="store_true", help="the bare airframe: every lateral loop off (the scheduled LQR too)"
    )
    pm.add_argument(
        "--beta0",
        type=float,
        default=1.0,
        metavar="DEG",
        help="initial sideslip [deg] of the saturation test (default 1)",
    )
    pm.add_argument(
        "--jsbsim-check",
        type=int,
        default=0,
        metavar="N",
        help="fly JSBSim (no fluctuation, the aircraft's SAS) at N trimmed points of each region [-] (default 0)",
    )
    add_quiet(pm)
    add_out(pm, "output directory", default="mechanism_map")
    pm.set_defaults(func=_mechanism)
    ps = sub.add_parser("schedule", help="the scheduled SAS gains of a vehicle over Mach x qbar (NetCDF + CSV)")
    _add_common(ps)
    add_out(ps, "output directory", default="sas_schedule")
    ps.set_defaults(func=_schedule)
    py = sub.add_parser("yaw-damper", help="yaw-damper gain that stabilises the maps' worst case per frequency")
    _add_common(py)
    _add_maps(py)
    py.add_argument("--no-roll-hold", action="store_true", help="switch the roll-attitude hold off")
    py.add_argument("--gain-max", type=float, default=10.0, help="largest gain tried [deg/(deg/s)] (default 10)")
    add_out(py, "also write yaw_damper_study.csv into this folder")
    py.set_defaults(func=_yaw_damper)
    pj = sub.add_parser("yaw-damper-check", help="required yaw-damper gain at one condition, flown in JSBSim")
    _add_common(pj)
    _add_condition(pj)
    pj.add_argument("--freq", type=float, default=1.0, metavar="HZ", help="forcing frequency [Hz] (default 1)")
    pj.add_argument("--scale", type=float, default=1.0, help="p_rms scale [-] (default 1)")
    pj.add_argument(
        "--factors",
        type=float,
        nargs="+",
        default=[0.75, 1.25],
        help="fly these multiples of the required gain [-] (default 0.75 1.25)",
    )
    pj.add_argument("--duration", type=float, default=20.0, metavar="S", help="simulated time per run [s] (default 20)")
    pj.add_argument(
        "--dt",
        type=float,
        default=0.001,
        metavar="S",
        help="JSBSim time step [s] (default 0.001; a strong yaw damper puts a root near -1/dt: "
        "Mach 25 at 20 km needs 0.00025)",
    )
    pj.add_argument(
        "--gain-max", type=float, default=10.0, help="largest gain searched [deg rudder per deg/s of r] (default 10)"
    )
    add_verbose(pj)
    pj.set_defaults(func=_yaw_damper_check)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])
