"""``hsv vehicle fit TARGETS.toml --out VEHICLE.toml``: fin design to target derivatives.

Reads a targets file (:func:`hsv_jsbsim.stability.fins.load_fit_spec`; example
``data/vehicles/targets/paper_tables.toml``), fits the chosen fins' parameters on the
facet-flow model (:func:`hsv_jsbsim.stability.fins.fit_fins`), prints the fitted parameters,
the residuals and the active bounds, and writes

* ``VEHICLE.toml``: a normal vehicle file that ``extends`` the base vehicle and replaces its
  control surfaces (mass properties unchanged: fins are massless);
* ``VEHICLE_fit.md``: the same summary, the residual table and, if the targets file gives
  ``tradeoff_overhangs_m``, the trade-off table;
* ``VEHICLE_tradeoff.csv`` and ``VEHICLE_tradeoff.png``: match error against overhang (the
  Pareto sweep over the overhang limit), when asked for.

Targets not met within the bounds: the best fit is still written, the warning is printed on
stderr (``hsv: warning: ...``) and the exit status is 3 (``--allow-unmet``: 0).  Progress over
the trade-off's fits goes to stderr (``--quiet``: none).  The example takes a few seconds (the
fits evaluate their fin layouts in batches: :mod:`hsv_jsbsim.stability.fin_batch`).
"""

from __future__ import annotations

import sys

from hsv_jsbsim.commands._common import add_quiet, plain, progress_callback
from hsv_jsbsim.errors import InputError

#: Exit status when the fit could not meet the targets within the bounds.
EXIT_UNMET = 3


def _cmd_fit(args):
    import warnings
    from pathlib import Path

    from hsv_jsbsim.io.files import atomic_write_text, check_output_path, save_figure
    from hsv_jsbsim.io.markdown import markdown_table
    from hsv_jsbsim.stability import fins
    from hsv_jsbsim.vehicle.fins import vehicle_toml_text
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    out = Path(args.out)
    if out.suffix.lower() != ".toml":
        raise InputError(f"--out {out} must be a .toml file (a vehicle file)")
    check_output_path(out)
    spec = fins.load_fit_spec(args.targets)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", fins.UnreachableTargetWarning)
        fit = spec.fit()
    for w in caught:
        if issubclass(w.category, fins.UnreachableTargetWarning):
            print(f"hsv: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    summary = fit.summary()
    print(summary)
    header = (
        f"Fitted by `hsv vehicle fit {Path(args.targets).name}` (hsv_jsbsim.stability.fins.fit_fins) on the\n"
        f"facet-flow model.  Fins are massless: mass properties are those of the base vehicle.\n\n" + summary
    )
    text = vehicle_toml_text(
        spec.base_vehicle_path, out, spec.name, spec.description, fit.vehicle.control_surfaces, header=header
    )
    atomic_write_text(out, text)
    check = load_vehicle(out)  # the file must read back
    stem = out.with_suffix("")
    report = [
        f"# Fin fit: {spec.name}",
        "",
        f"Targets: `{spec.source}`; base vehicle: `{spec.base_vehicle_path}`.",
        "",
        "```",
        summary,
        "```",
        "",
        "## Residuals",
        "",
        markdown_table(fit.residuals.drop(columns=["unit"]), floatfmt="{:.5g}"),
    ]
    if spec.tradeoff_overhangs_m:
        n_limits = len(spec.tradeoff_overhangs_m)
        with progress_callback("trade-off fits", unit="limit", enabled=not args.quiet, total=n_limits) as update:
            table = spec.tradeoff(progress=update)
        csv_path = Path(f"{stem}_tradeoff.csv")
        png_path = Path(f"{stem}_tradeoff.png")
        atomic_write_text(csv_path, table.to_csv(index=False, float_format="%.6g", lineterminator="\n"))
        import matplotlib.pyplot as plt

        from hsv_jsbsim.plots.fins import tradeoff_figure

        fig = tradeoff_figure(table, title=f"{spec.name}: match error against overhang ({Path(args.targets).name})")
        try:
            save_figure(fig, png_path, dpi=120)
        finally:
            plt.close(fig)
        report += [
            "",
            "## Trade-off: match error against overhang",
            "",
            markdown_table(table, floatfmt="{:.4g}"),
            "",
            f"![trade-off]({png_path.name})",
        ]
        print()
        print("trade-off (match error against overhang):")
        print(markdown_table(table))
        print(f"wrote {csv_path} and {png_path}")
    md_path = Path(f"{stem}_fit.md")
    atomic_write_text(md_path, "\n".join(report) + "\n")
    print(f"wrote {out} (vehicle {check.name!r}, {len(check.control_surfaces)} control surfaces) and {md_path}")
    return 0 if fit.met or args.allow_unmet else EXIT_UNMET


def register(subparsers):
    p = subparsers.add_parser(
        "vehicle",
        help="vehicle design: fit fins to target stability derivatives",
        description=plain(__doc__.split("\n\n")[0]),
    )
    sub = p.add_subparsers(dest="vehicle_command", metavar="SUBCOMMAND")
    f = sub.add_parser("fit", help="fit fin parameters to target derivatives; write a vehicle TOML")
    f.add_argument("targets", metavar="TARGETS.toml", help="targets file (see data/vehicles/targets/paper_tables.toml)")
    f.add_argument("--out", required=True, help="the fitted vehicle file to write (.toml)")
    f.add_argument("--allow-unmet", action="store_true", help="exit 0 even if targets are not met (still warns)")
    add_quiet(f, "no progress on stderr over the trade-off's fits")
    f.set_defaults(func=_cmd_fit)

    def _help(args):
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(func=_help)
