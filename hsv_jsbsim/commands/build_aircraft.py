"""``hsv build-aircraft``: write the JSBSim aircraft (and its paper-assumptions variant and scripts)."""

from __future__ import annotations

from pathlib import Path

from hsv_jsbsim.commands._common import add_vehicle, check_output_dir, load_vehicle
from hsv_jsbsim.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "build-aircraft",
        help="write a JSBSim aircraft from a vehicle and its facet-flow aero database",
        description=(
            "Build the vehicle's aero database on the default grid and write DIR/aircraft/<name>/<name>.xml "
            "(plus initialisation files), the Ixz = 0 variant DIR/aircraft/<name>_paper/ for the paper's "
            "assumptions, and the example scripts DIR/scripts/<name>_*.xml. Nothing is written if any "
            "part fails."
        ),
    )
    add_vehicle(p)
    p.add_argument("--root", default=".", help="JSBSim root directory to write into (default: the current directory)")
    p.add_argument("--no-paper", action="store_true", help="do not write the Ixz = 0 variant <name>_paper")
    p.add_argument("--no-scripts", action="store_true", help="do not write the example scripts")
    p.set_defaults(func=run)


def run(args) -> int:
    from hsv_jsbsim.jsbsim.aircraft import build_aircraft_files, write_files

    check_output_dir(args.root, option="--root")  # before the build
    vehicle = load_vehicle(args)
    try:
        files = build_aircraft_files(vehicle, paper=not args.no_paper, scripts=not args.no_scripts)
    except InputError as exc:
        if args.no_scripts:
            raise
        raise InputError(f"{exc} (the example scripts need these trims; --no-scripts skips them)") from None
    paths = write_files(files, Path(args.root))
    for path in paths:
        print(f"{path}  ({path.stat().st_size / 1e6:.2f} MB)")
    return 0
