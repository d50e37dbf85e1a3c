"""``hsv prms plot --out FILE.png``: Wei & Huang's Figure 3 (p_rms against the freestream dynamic
pressure on the lateral planes ABD and ACD, several Mach numbers and altitudes) and the peak
sound pressure level over the flight envelope beside the paper's "about 140 dB at Mach 5, 10 km".
The peak is also printed.

``hsv prms spl [--mach 5 --altitude 10000] [--wall-temperature K ...]`` prints the SPL of the lateral
faces at one flight condition under each wall model of Laganelli's F (``paper``: Tw/Te = 1, Eq. 1
as printed; ``adiabatic``: the turbulent recovery temperature; each given wall temperature),
beside the paper's "about 140 dB" (:func:`hsv_jsbsim.prms.levels.spl_by_wall_model`).
"""

from __future__ import annotations

import sys

from hsv_jsbsim.commands._common import (
    add_out,
    add_vehicle,
    check_count,
    load_vehicle,
    parse_range,
    parse_single,
    parse_surfaces,
    plain,
)
from hsv_jsbsim.errors import InputError

#: Highest ``--dpi`` (a 10 x 8 inch figure at 1200 dpi is 115 megapixels).
MAX_DPI = 1200
#: Most Mach x altitude points of the SPL envelope (the default grid has 41 x 51).
MAX_ENVELOPE_POINTS = 1_000_000


def _cmd_plot(args):
    from hsv_jsbsim.aero.atmosphere import check_altitude
    from hsv_jsbsim.io.files import check_figure_path, save_figure
    from hsv_jsbsim.plots.aero import figure3
    from hsv_jsbsim.report.analyses import figure3_data
    from hsv_jsbsim.report.paper import paper_numbers

    check_figure_path(args.out)  # before the computation
    vehicle = load_vehicle(args)
    mach = parse_range(args.mach, "--mach")
    alts = parse_range(args.altitude, "--altitude")
    em = parse_range(args.envelope_mach, "--envelope-mach")
    eh = parse_range(args.envelope_altitude, "--envelope-altitude")
    for a in (alts, eh):
        check_altitude(a)
    check_count(args.dpi, "--dpi", 10, MAX_DPI)
    if em.size * eh.size > MAX_ENVELOPE_POINTS:
        raise InputError(
            f"the SPL envelope --envelope-mach x --envelope-altitude has {em.size * eh.size} points, more than "
            f"{MAX_ENVELOPE_POINTS}"
        )
    alpha = parse_single(args.alpha, "--alpha")
    beta = parse_single(args.beta, "--beta")
    surfaces = parse_surfaces(args.surfaces)
    paper = paper_numbers()
    data = figure3_data(vehicle, paper, mach, alts, alpha, beta, em, eh, surfaces, wall=args.wall)
    env, at_paper = data.envelope, data.at_paper_db
    fig = figure3(data, vehicle.name)
    save_figure(fig, args.out, dpi=args.dpi)
    print(f"wrote {args.out}")
    print(
        f"peak SPL on {'/'.join(surfaces)} over Mach {em.min():g}-{em.max():g}, "
        f"{eh.min() / 1e3:g}-{eh.max() / 1e3:g} km (alpha {alpha:g}, beta {beta:g} deg): "
        f"{env.peak_db:.1f} dB re 20 uPa at Mach {env.peak_mach:g}, {env.peak_altitude_m / 1e3:g} km "
        f"on {env.peak_surface}"
    )
    print(
        f"at Mach {paper.peak_mach:g}, {paper.peak_altitude_m / 1e3:g} km: ours {at_paper:.1f} dB, "
        f"paper about {paper.peak_spl_db:g} dB (its peak)"
    )
    return 0


def _cmd_spl(args):
    from hsv_jsbsim.aero.atmosphere import check_altitude
    from hsv_jsbsim.prms.levels import spl_by_wall_model
    from hsv_jsbsim.report.paper import paper_numbers

    mach = parse_single(args.mach, "--mach")
    altitude = parse_single(args.altitude, "--altitude")
    check_altitude(altitude)
    alpha = parse_single(args.alpha, "--alpha")
    beta = parse_single(args.beta, "--beta")
    surfaces = parse_surfaces(args.surfaces)
    for t in args.wall_temperature:
        if not t > 0:
            raise InputError(f"--wall-temperature must be > 0 K, got {t!r}")
    spl = spl_by_wall_model(load_vehicle(args), mach, altitude, alpha, beta, surfaces, args.wall_temperature)
    paper = paper_numbers()
    print(
        f"SPL on {'/'.join(surfaces)} at Mach {mach:g}, {altitude / 1e3:g} km (alpha {alpha:g}, beta {beta:g} deg), "
        f"dB re 20 uPa, by the wall of Laganelli's F:"
    )
    labels = {"paper": "paper (Tw/Te = 1, Eq. 1 as printed)", "adiabatic": "adiabatic (recovery temperature, r = 0.89)"}
    for k, v in spl.items():
        print(f"  {labels.get(k, k):<45s} {v:6.1f} dB")
    print(
        f"  {f'the paper (its peak, Mach {paper.peak_mach:g}, {paper.peak_altitude_m / 1e3:g} km)':<45s} "
        f"{paper.peak_spl_db:6.1f} dB"
    )
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "prms", help="pressure fluctuation p_rms: the paper's Figure 3", description=plain(__doc__.split("\n\n")[0])
    )
    sub = p.add_subparsers(dest="prms_command", metavar="SUBCOMMAND")
    q = sub.add_parser("plot", help="Figure 3 (p_rms vs q on ABD and ACD) and the SPL envelope")
    add_out(q, "output image (PNG, PDF, SVG ...)", required=True)
    add_vehicle(q)
    q.add_argument("--mach", default="5:25:5", help="Mach numbers of the curves [-] (default 5:25:5)")
    q.add_argument(
        "--altitude", default="10000:60000:10000", help="altitudes [m] along each curve (default 10000:60000:10000)"
    )
    q.add_argument("--envelope-mach", default="5:25:0.5", help="Mach grid of the SPL envelope [-] (default 5:25:0.5)")
    q.add_argument(
        "--envelope-altitude",
        default="10000:60000:1000",
        help="altitude grid [m] of the envelope (default 10000:60000:1000)",
    )
    q.add_argument("--alpha", default="0", help="angle of attack [deg] (default 0)")
    q.add_argument("--beta", default="0", help="sideslip [deg] (default 0)")
    q.add_argument("--surfaces", default="ABD,ACD", help="named surfaces (default ABD,ACD)")
    q.add_argument(
        "--wall",
        choices=("paper", "adiabatic"),
        default="paper",
        help="wall temperature in Laganelli's F: paper (Tw/Te = 1, Eq. 1 as printed; default) or "
        "adiabatic (the turbulent recovery temperature)",
    )
    q.add_argument("--dpi", type=int, default=120, help="resolution of a raster image [dots per inch] (default 120)")
    q.set_defaults(func=_cmd_plot)

    w = sub.add_parser("spl", help="lateral-face SPL at one condition under each wall model of Laganelli's F")
    add_vehicle(w)
    w.add_argument("--mach", default="5", help="freestream Mach number [-] (default 5, the paper's peak)")
    w.add_argument("--altitude", default="10000", help="altitude [m] (default 10000)")
    w.add_argument("--alpha", default="0", help="angle of attack [deg] (default 0)")
    w.add_argument("--beta", default="0", help="sideslip [deg] (default 0)")
    w.add_argument("--surfaces", default="ABD,ACD", help="named surfaces (default ABD,ACD)")
    w.add_argument(
        "--wall-temperature",
        type=float,
        nargs="*",
        default=[],
        metavar="K",
        help="also these wall temperatures [K] (Tw/Te from each facet's edge temperature)",
    )
    w.set_defaults(func=_cmd_spl)

    def _help(args):
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(func=_help)
