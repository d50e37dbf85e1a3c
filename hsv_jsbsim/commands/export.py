"""``hsv export``: the aero tables for other simulators (CSV, DAVE-ML, NetCDF, MATLAB, JSBSim)."""

from __future__ import annotations

from hsv_jsbsim.io.formats import DEFAULT_GRID_NAME, FORMATS, SMALL_GRID_NAME


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export",
        help="write the aero database as CSV, DAVE-ML, NetCDF, MATLAB .mat or a JSBSim <aerodynamics> section",
        description=(
            "Build the facet-flow aero database of a vehicle on a grid and write its tables for another "
            "simulator: csv (plain tidy long table with exact doubles, plus a CSVW sidecar <out>-metadata.json), "
            "daveml (ANSI/AIAA S-119 DAVE-ML 2.0 with "
            "check cases), netcdf (CF-1.10, everything), mat (MATLAB/Simulink n-D lookup order), "
            "jsbsim (the <aerodynamics> section alone). The file appears only when complete."
        ),
    )
    # no argparse `choices`: an unknown format is one clear InputError line, like every other bad input
    p.add_argument("--format", required=True, metavar="FORMAT", help=f"one of: {', '.join(FORMATS)}")
    p.add_argument(
        "--vehicle", default=None, metavar="V", help="shipped vehicle name or a .toml / mesh file (default: htv2_like)"
    )
    p.add_argument(
        "--grid",
        default=None,
        metavar="GRID.toml",
        help=f"export grid TOML, or the name of a shipped one (default: {DEFAULT_GRID_NAME}; also {SMALL_GRID_NAME!r})",
    )
    p.add_argument("--out", required=True, metavar="PATH", help="output file (its folder must exist)")
    p.set_defaults(func=run)


def run(args) -> int:
    from hsv_jsbsim.aero.export import export_vehicle
    from hsv_jsbsim.io.export import csv_metadata_path

    path, ds = export_vehicle(args.vehicle, args.format, args.out, args.grid)
    grid = " x ".join(f"{d} {ds.sizes[d]}" for d in ds["CX"].dims)
    print(f"wrote {path} ({args.format.strip().lower()}; {ds.attrs.get('vehicle', '?')} database over {grid})")
    if args.format.strip().lower() == "csv":
        print(f"wrote {csv_metadata_path(path)} (CSVW metadata: units, long names, the database's attributes)")
    return 0
