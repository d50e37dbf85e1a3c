"""``hsv aero``: facet-flow aerodynamics from the command line.

* ``hsv aero table --mach 10 --altitude 20000 --alpha 0 --beta=-5:5:1 [--csv]``: the layout of
  Wei & Huang's Table 1 (beta, Cx, Cy, Cz, Cl, Cm, Cn, L [N m], N [N m]) for a vehicle, with the
  paper's values beside ours for the default vehicle at Mach 10, alpha 0, 20 or 50 km, and the
  Mathieu coefficients a, b beside the paper's.  ``--csv`` prints ours only, header
  ``beta_deg,Cx,Cy,Cz,Cl,Cm,Cn,L_Nm,N_Nm``.
* ``hsv aero build --out FILE.nc [--mach 5:25:1 --alpha -10:20:1 --beta -10:10:1 --rudder ...]``:
  the aero database (:func:`hsv_jsbsim.aero.database.build`) to NetCDF, with a progress bar on stderr.
* ``hsv aero mathieu --mach 10 --altitude 20000,50000 [--alpha 0]``: a, b [1/s^2] and
  sqrt(a)/(2 pi) [Hz] with their breakdown, beside the paper's.

Ranges are ``start:stop:step`` (inclusive), comma lists or single numbers (write a leading
minus as ``--beta=-5:5:1``).  Library side: :func:`hsv_jsbsim.aero.database.table`, :func:`format_table`,
:func:`format_mathieu`.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from hsv_jsbsim.commands._common import (
    add_out,
    add_quiet,
    add_vehicle,
    load_vehicle,
    parse_range,
    parse_single,
    plain,
    progress_callback,
)

__all__ = ["format_mathieu", "format_table", "parse_range", "register"]

# parse_range is re-exported here for callers of the 0.1 path hsv_jsbsim.commands.aero.parse_range.
_single = parse_single


def _fmt(v, width, zero=1e-12):
    """Fixed 4-decimal cell; round-off below ``zero`` around an exact zero (by symmetry, at
    beta = 0) prints as 0.0000 rather than -0.0000."""
    v = float(v)
    return f"{(0.0 if abs(v) < zero else v):{width}.4f}"


def format_table(df, vehicle, mach, altitude_m, alpha_deg) -> str:
    """Human-readable Table-1 layout, paper rows beside ours where the paper has them."""
    from hsv_jsbsim.aero import database as aerodb
    from hsv_jsbsim.aero.atmosphere import dynamic_pressure_Pa

    qbar = float(dynamic_pressure_Pa(altitude_m, mach))
    lines = [
        f"Aerodynamic coefficients of {vehicle.name} at Mach {mach:g}, altitude {altitude_m:g} m, "
        f"alpha {alpha_deg:g} deg (q = {qbar:.1f} Pa)",
        f"S_ref {vehicle.s_ref_m2:g} m^2, b_ref {vehicle.b_ref_m:g} m, c_ref {vehicle.c_ref_m:g} m; body axes, "
        "JSBSim signs (beta > 0 wind from the right), moments about the CG",
        "",
        f"{'beta(deg)':>9} {'':6}{'Cx':>9}{'Cy':>9}{'Cz':>9}{'Cl':>9}{'Cm':>9}{'Cn':>9}{'L(N m)':>13}{'N(N m)':>13}",
    ]
    paper = aerodb.paper_rows(vehicle.name, mach, altitude_m, alpha_deg, df["beta_deg"].to_numpy())
    for (_, row), prow in zip(df.iterrows(), paper, strict=True):
        vals = [row[c] for c in aerodb.TABLE_COLUMNS[1:]]
        lines.append(
            f"{row['beta_deg']:>9g} {'ours':6}"
            + "".join(_fmt(v, 9) for v in vals[:6])
            + "".join(_fmt(v, 13, zero=1e-6) for v in vals[6:])
        )
        if prow is not None:
            pv = [prow[c] for c in aerodb.TABLE_COLUMNS[1:]]
            lines.append(
                f"{'':>9} {'paper':6}" + "".join(_fmt(v, 9) for v in pv[:6]) + "".join(_fmt(v, 13) for v in pv[6:])
            )
    if any(p is not None for p in paper):
        lines += [
            "",
            "paper: Wei & Huang, Table 1 (20 km) / Table 2 (50 km), data/reference/paper_tables.csv.  Its beta has",
            "the opposite sign to JSBSim's (its Cy, Cl, Cn, L, N change sign with beta the other way; its text's",
            "N_beta = +469.6 N m/deg is the stable JSBSim sign), so each 'paper' row is its row at -beta.",
        ]
    return "\n".join(lines)


def format_mathieu(vehicle, mach, altitudes_m, alpha_deg) -> str:
    """a, b [1/s^2], sqrt(a)/(2 pi) [Hz] and the derivatives behind them, beside the paper's."""
    from hsv_jsbsim.aero.database import PAPER_VEHICLES
    from hsv_jsbsim.prms import levels as fluctuation

    alts = np.atleast_1d(np.asarray(altitudes_m, dtype=float))
    mc = fluctuation.mathieu_coefficients(vehicle, mach, alts, alpha_deg)
    paper = {}
    if vehicle.name in PAPER_VEHICLES and mach == 10.0 and alpha_deg == 0.0:
        paper = {r["altitude_m"]: r for r in fluctuation.paper_mathieu_reference()}
    rad = np.pi / 180.0
    lines = [
        f"Mathieu coefficients of {vehicle.name} at Mach {mach:g}, alpha {alpha_deg:g} deg "
        f"(Wei & Huang: beta'' = -[a + b sin(w_f t)] beta; JSBSim signs, a > 0 stable)",
        f"I_x = {mc.Ix:.4f} kg m^2, I_z = {mc.Iz:.4f} kg m^2, Cn_beta = {float(np.ravel(mc.Cn_beta)[0]):.5f} /rad, "
        f"Cl_beta = {float(np.ravel(mc.Cl_beta)[0]):.5f} /rad",
        "",
        f"{'altitude(m)':>11} {'':6}{'a(1/s^2)':>12}{'b(1/s^2)':>12}{'f=sqrt(a)/2pi(Hz)':>19}"
        f"{'N_beta0(Nm/deg)':>17}{'L_beta0(Nm/deg)':>17}{'N_betaf(Nm/deg)':>17}{'L_betaf(Nm/deg)':>17}",
    ]
    f = mc.natural_frequency_hz
    for i, alt in enumerate(alts):
        # no natural frequency where a < 0 (statically divergent): "n/a", not a NaN
        f_text = f"{f[i]:19.4f}" if np.isfinite(f[i]) else f"{'n/a (a<0)':>19}"
        lines.append(
            f"{alt:>11g} {'ours':6}{mc.a[i]:12.4f}{mc.b[i]:12.4f}{f_text}"
            f"{mc.N_beta0[i] * rad:17.4f}{mc.L_beta0[i] * rad:17.4f}"
            f"{mc.N_betaf[i] * rad:17.4f}{mc.L_betaf[i] * rad:17.4f}"
        )
        p = paper.get(float(alt))
        if p is not None:
            lines.append(
                f"{'':>11} {'paper':6}{p['a_per_s2']:12.4f}{'n/a':>12}{p['natural_frequency_hz']:19.4f}"
                f"{p['N_beta_Nm_per_deg']:17.4f}{p['L_beta_Nm_per_deg']:17.4f}{'n/a':>17}{'n/a':>17}"
            )
    if paper:
        lines += [
            "",
            "paper: a = N_beta/I_z (alpha_0 = 0) from its N_beta (text after Table 2) and I_z = 395.12 kg m^2; it",
            "gives no value of b, only that the fluctuating parts are about an order of magnitude below the",
            "stationary ones (b ~ a/10).",
        ]
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------
# command handlers


def _channels(args, single=False):
    """Channel deflections [deg] given on the command line: a grid each, or one value each
    with ``single``."""
    parse = _single if single else parse_range
    return {
        ch: parse(getattr(args, ch), f"--{ch}")
        for ch in ("elevator", "aileron", "rudder")
        if getattr(args, ch, None) is not None
    }


def _condition(args):
    """The vehicle, a single Mach number and a single alpha [deg] of ``table`` and ``mathieu``."""
    return load_vehicle(args), _single(args.mach, "--mach"), _single(args.alpha, "--alpha")


def _cmd_table(args):
    from hsv_jsbsim.aero import database as aerodb
    from hsv_jsbsim.aero.atmosphere import check_altitude

    vehicle, mach, alpha = _condition(args)
    altitude = _single(args.altitude, "--altitude")
    check_altitude(altitude)
    beta = parse_range(args.beta, "--beta")
    channels = _channels(args, single=True)
    df = aerodb.table(vehicle, mach, altitude, alpha, beta, channels_deg=channels or None)
    if args.csv:
        df.to_csv(
            sys.stdout, index=False, columns=list(aerodb.TABLE_COLUMNS), float_format="%.10g", lineterminator="\n"
        )
        return 0
    print(format_table(df, vehicle, mach, altitude, alpha))
    if not channels:
        print()
        print(format_mathieu(vehicle, mach, [altitude], alpha))
    return 0


def _cmd_build(args):
    from hsv_jsbsim.aero import database as aerodb
    from hsv_jsbsim.aero.validity import check_altitude, check_mach
    from hsv_jsbsim.io.files import check_output_path

    mach = check_mach(parse_range(args.mach, "--mach"), "--mach")
    alpha = parse_range(args.alpha, "--alpha")
    beta = parse_range(args.beta, "--beta")
    altitude = float(check_altitude(_single(args.altitude, "--altitude"), "--altitude"))
    channels = _channels(args)
    n = mach.size * alpha.size * beta.size * int(np.prod([v.size for v in channels.values()] or [1]))
    # before the (longer) build: at least the six body-axis coefficients, float64, per condition
    check_output_path(args.out, needed_bytes=6 * 8 * n)
    vehicle = load_vehicle(args)
    t0 = time.perf_counter()
    with progress_callback(
        f"hsv aero build: {n} conditions, Mach", unit="Mach", enabled=not args.quiet, total=mach.size
    ) as bar:
        ds = aerodb.build(
            vehicle,
            mach,
            alpha,
            beta,
            altitude_m=altitude,
            wall_temperature_ratio=args.wall_temperature_ratio,
            progress=bar,
            **channels,
        )
    path = aerodb.save(ds, args.out)
    dt = time.perf_counter() - t0
    dims = ", ".join(f"{k} {v}" for k, v in ds.sizes.items())
    print(f"wrote {path} ({dims}; {ds.attrs['n_detached']} detached facet conditions; {dt:.2f} s)")
    return 0


def _cmd_mathieu(args):
    from hsv_jsbsim.aero.atmosphere import check_altitude

    vehicle, mach, alpha = _condition(args)
    alts = parse_range(args.altitude, "--altitude")
    check_altitude(alts)
    print(format_mathieu(vehicle, mach, alts, alpha))
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "aero",
        help="facet-flow aerodynamics: tables, database, Mathieu coefficients",
        description=plain(__doc__.split("\n\n")[0]),
    )
    sub = p.add_subparsers(dest="aero_command", metavar="SUBCOMMAND")

    t = sub.add_parser(
        "table",
        help="the paper's Table 1 layout for a vehicle, paper values beside",
        description="Facet-flow coefficients and moments over sideslip in the layout of Wei & Huang's "
        "Table 1, with the paper's values beside ours for the default vehicle.",
    )
    add_vehicle(t)
    t.add_argument("--mach", default="10", help="freestream Mach number [-] (default 10)")
    t.add_argument("--altitude", default="20000", help="geometric altitude [m] (default 20000)")
    t.add_argument("--alpha", default="0", help="angle of attack [deg] (default 0)")
    t.add_argument("--beta", default="-5:5:1", help="sideslip angles [deg], range or list (default -5:5:1)")
    for ch in ("elevator", "aileron", "rudder"):
        t.add_argument(f"--{ch}", default=None, help=f"{ch} channel deflection [deg] (default 0)")
    t.add_argument("--csv", action="store_true", help="CSV (ours only): beta_deg,Cx,Cy,Cz,Cl,Cm,Cn,L_Nm,N_Nm")
    t.set_defaults(func=_cmd_table)

    b = sub.add_parser(
        "build",
        help="build the aero database (NetCDF)",
        description="Build the facet-flow aero database of a vehicle over Mach x alpha x beta (and the "
        "control deflections) and write it as NetCDF, with progress on stderr.",
    )
    add_vehicle(b)
    add_out(b, "output NetCDF file", required=True)
    b.add_argument("--mach", default="5:25:1", help="Mach grid [-] (default 5:25:1)")
    b.add_argument("--alpha", default="-10:20:1", help="alpha grid [deg] (default -10:20:1)")
    b.add_argument("--beta", default="-10:10:1", help="beta grid [deg] (default -10:10:1)")
    b.add_argument("--altitude", default="20000", help="altitude [m] recorded in the file (default 20000)")
    for ch in ("elevator", "aileron", "rudder"):
        b.add_argument(f"--{ch}", default=None, help=f"{ch} deflection grid [deg] (default: no {ch} dimension)")
    b.add_argument(
        "--wall-temperature-ratio",
        type=float,
        default=1.0,
        help="wall-to-edge temperature ratio Tw/Te in the p_rms formula [-] (default 1)",
    )
    add_quiet(b)
    b.set_defaults(func=_cmd_build)

    m = sub.add_parser(
        "mathieu",
        help="Mathieu coefficients a, b beside the paper's",
        description="The Mathieu coefficients a, b [1/s^2] and sqrt(a)/(2 pi) [Hz] of the lateral "
        "equation with their breakdown, beside the paper's.",
    )
    add_vehicle(m)
    m.add_argument("--mach", default="10", help="Mach number [-] (default 10)")
    m.add_argument("--altitude", default="20000,50000", help="altitudes [m] (default 20000,50000)")
    m.add_argument("--alpha", default="0", help="trim angle of attack [deg] (default 0)")
    m.set_defaults(func=_cmd_mathieu)

    def _help(args):
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(func=_help)
