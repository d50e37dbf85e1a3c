"""``hsv mathieu``: Floquet growth rate of the lateral Mathieu equation and the stability chart.

    hsv mathieu k --a 40 --b 30 --freq 1 [--damping 0.5] [--method floquet|magnus|paper]
    hsv mathieu chart --freq 1 10 100 --out DIR [--damping C] [--n 400] [--quiet]

``k`` prints a description line and then the growth rate [log10/s] alone on the last line.
``chart`` writes the paper's Figure 4 with the exact k (``DIR/mathieu_stability.png``) and the
chart data as NetCDF, printing the written paths on stdout and its progress (one step per
panel, two panels per frequency) on stderr (``--quiet``: none).
"""

from __future__ import annotations

from hsv_jsbsim.commands._common import add_out, add_quiet, check_output_dir, plain, progress_callback


def _k(args):
    from hsv_jsbsim.stability.mathieu import growth_rate

    k = growth_rate(args.a, args.b, args.freq, damping=args.damping, method=args.method, n_periods=args.periods)
    print(
        f"growth rate k [log10/s] of beta'' + {args.damping:g} beta' + ({args.a:g} + {args.b:g} "
        f"sin(2 pi {args.freq:g} t)) beta = 0, method {args.method}:"
    )
    print(f"{float(k):.12g}")
    return 0


def _chart(args):
    from hsv_jsbsim.plots.mathieu import save_stability_figure

    check_output_dir(args.out)  # before the charts (removed again if they are refused)
    n_panels = 2 * len(args.freq)
    with progress_callback("hsv mathieu chart", unit="panel", enabled=not args.quiet, total=n_panels) as update:
        written = save_stability_figure(
            args.out, freqs_hz=args.freq, damping=args.damping, n=args.n, orders=args.orders, progress=update
        )
    for path in written:
        print(path)
    return 0


def register(subparsers):
    p = subparsers.add_parser(
        "mathieu",
        help="Floquet growth rate and stability charts of the Mathieu equation",
        description=plain(__doc__.split("\n\n")[0]),
    )
    sub = p.add_subparsers(dest="mathieu_command", metavar="SUBCOMMAND")
    pk = sub.add_parser("k", help="growth rate k [log10/s] at one (a, b, f)")
    pk.add_argument("--a", type=float, required=True, help="stationary stiffness a [1/s^2]")
    pk.add_argument("--b", type=float, required=True, help="fluctuating stiffness b [1/s^2]")
    pk.add_argument("--freq", type=float, required=True, help="forcing frequency f [Hz]")
    pk.add_argument("--damping", type=float, default=0.0, help="damping c [1/s] (default 0)")
    pk.add_argument(
        "--method",
        choices=("floquet", "magnus", "paper"),
        default="floquet",
        help="floquet (exact, default), magnus (exact, independent), paper (fragile)",
    )
    pk.add_argument("--periods", type=int, default=10, help="horizon in periods for --method paper")
    pk.set_defaults(func=_k)
    pc = sub.add_parser(
        "chart",
        help="the paper's Figure 4 with exact k and transition curves",
        description="The paper's Figure 4 with the exact Floquet k [log10/s] and the transition curves: "
        "mathieu_stability.png and one NetCDF file per panel in the output directory, the written paths on "
        "stdout, progress (one step per panel, two panels per frequency) on stderr.",
    )
    pc.add_argument(
        "--freq", type=float, nargs="+", default=[1.0, 10.0, 100.0], help="forcing frequencies [Hz] (default 1 10 100)"
    )
    add_out(pc, "output directory", required=True)
    pc.add_argument("--damping", type=float, default=0.0, help="damping c [1/s] (default 0)")
    pc.add_argument("--n", type=int, default=400, help="grid points per axis per panel (default 400)")
    pc.add_argument("--orders", type=int, default=6, help="highest transition-curve order (default 6)")
    add_quiet(pc)
    pc.set_defaults(func=_chart)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])
