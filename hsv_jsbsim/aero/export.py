"""Exporting a vehicle's aero database: the grid files and what ``hsv export`` does.

The format writers and readers (CSV, DAVE-ML, NetCDF, MATLAB, the JSBSim section) are in
:mod:`hsv_jsbsim.io.export`; this module adds what needs the vehicle: the export grids
(``data/grids/*.toml``, :func:`load_grid`), the build of the database on a grid
(:meth:`ExportGrid.build`), the facet-flow code's own values at the DAVE-ML check points
(:func:`facetflow_reference_values`) and the front door :func:`export_vehicle`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero.validity import check_altitude, check_mach
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io import export as io_export
from hsv_jsbsim.io.daveml import check_inputs
from hsv_jsbsim.io.files import DATA_DIR, check_output_path, data_path
from hsv_jsbsim.io.toml import check_table, read_toml
from hsv_jsbsim.names import CHANNELS, COEFFICIENTS
from hsv_jsbsim.vehicle import geometry

__all__ = [
    "GRIDS_DIR",
    "DEFAULT_GRID",
    "SMALL_GRID",
    "ExportGrid",
    "load_grid",
    "facetflow_reference_values",
    "write_daveml",
    "export",
    "export_vehicle",
]

#: Shipped export grids.
GRIDS_DIR = DATA_DIR / "grids"
DEFAULT_GRID = GRIDS_DIR / "export_default.toml"
SMALL_GRID = GRIDS_DIR / "export_small.toml"


@dataclass(frozen=True)
class ExportGrid:
    """A grid for the exported tables (read from TOML by :func:`load_grid`).

    ``mach`` [-], ``alpha_deg``, ``beta_deg`` [deg], ``deflections_deg`` channel -> values [deg],
    ``altitude_m`` [m] (the facet flow's coefficients barely depend on it; p_rms scales).
    """

    mach: tuple[float, ...]
    alpha_deg: tuple[float, ...]
    beta_deg: tuple[float, ...]
    deflections_deg: dict[str, tuple[float, ...]] = field(default_factory=dict)
    altitude_m: float = 20000.0
    description: str = ""
    source: str = ""

    @property
    def n_conditions(self) -> int:
        """Number of grid points (the product of the axes' lengths)."""
        n = len(self.mach) * len(self.alpha_deg) * len(self.beta_deg)
        for values in self.deflections_deg.values():
            n *= len(values)
        return n

    def min_file_bytes(self, fmt: str) -> int:
        """A lower bound of the size [bytes] of the export in format ``fmt``: the six body-axis
        coefficients at every grid point, 8 bytes each in NetCDF, at least 2 characters each in
        the text formats (CSV, DAVE-ML, JSBSim); 0 for the compressed MATLAB file.  The preflight
        refuses a folder with less free space than this before the build."""
        per_value = {"netcdf": 8, "csv": 2, "daveml": 2, "jsbsim": 2}.get(io_export.check_format(fmt), 0)
        return 6 * per_value * self.n_conditions

    def build(self, vehicle) -> xr.Dataset:
        """The aero database of ``vehicle`` on this grid (:func:`hsv_jsbsim.aero.database.build`)."""
        return aerodb.build(
            vehicle,
            mach=list(self.mach),
            alpha_deg=list(self.alpha_deg),
            beta_deg=list(self.beta_deg),
            altitude_m=self.altitude_m,
            **{k: list(v) for k, v in self.deflections_deg.items()},
        )


#: Keys of a grid file and their TOML types (:func:`hsv_jsbsim.io.toml.check_table`).
_GRID_SCHEMA = {
    "description": str,
    "altitude_m": float,
    "mach": list,
    "alpha_deg": list,
    "beta_deg": list,
    "deflections_deg": dict,
}


def _grid_axis(values, name: str, where: str) -> tuple[float, ...]:
    if (
        not isinstance(values, list)
        or not values
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in values)
    ):
        raise InputError(f"{where}: {name} must be a non-empty list of numbers, got {values!r}")
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{where}: {name} must be finite, got {values!r}")
    if not np.all(np.diff(arr) > 0):
        raise InputError(f"{where}: {name} must be strictly increasing, got {values!r}")
    return tuple(float(x) for x in arr)


def _grid_path(path) -> Path:
    path = Path(path) if path is not None else data_path("grids", DEFAULT_GRID.name)
    if not path.is_file():
        shipped = data_path("grids", f"{path}.toml")
        if path.suffix == "" and shipped.is_file():
            return shipped
        raise InputError(f"grid file {str(path)!r} does not exist")
    return path


def load_grid(path=None) -> ExportGrid:
    """Read an export grid TOML file (default :data:`DEFAULT_GRID`); strict, see that file.

    Keys: ``mach``, ``alpha_deg``, ``beta_deg`` (lists), optional ``altitude_m``, ``description``
    and a table ``[deflections_deg]`` of channel lists (``elevator``, ``aileron``, ``rudder``).
    Raises :class:`InputError` for unknown keys, a Mach number or altitude outside the models'
    range (:mod:`hsv_jsbsim.aero.validity`: supersonic up to Mach 30, 0 to 86 km), |alpha| or
    |beta| >= 90 deg, unsorted or non-finite values.
    """
    path = _grid_path(path)
    where = f"grid {str(path)!r}"
    data = check_table(read_toml(path, where), _GRID_SCHEMA, where, required=("mach", "alpha_deg", "beta_deg"))
    mach = _grid_axis(data["mach"], "mach", where)
    try:
        check_mach(mach)
        check_altitude(data.get("altitude_m", 20000.0))
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    angles = {}
    for key in ("alpha_deg", "beta_deg"):
        angles[key] = _grid_axis(data[key], key, where)
        worst = max(abs(angles[key][0]), abs(angles[key][-1]))
        if worst >= 90.0:
            raise InputError(f"{where}: {key} value {worst!r} is outside |angle| < 90 deg")
    deflections = check_table(
        data.get("deflections_deg", {}), dict.fromkeys(CHANNELS, list), where, prefix="deflections_deg"
    )
    defl = {ch: _grid_axis(deflections[ch], f"deflections_deg.{ch}", where) for ch in CHANNELS if ch in deflections}
    return ExportGrid(
        mach,
        angles["alpha_deg"],
        angles["beta_deg"],
        defl,
        data.get("altitude_m", 20000.0),
        data.get("description", ""),
        str(path),
    )


def facetflow_reference_values(
    vehicle, ds: xr.Dataset, points: list[dict[str, float]], held: dict[str, tuple[float, str]], variables
) -> dict[str, np.ndarray]:
    """The facet-flow code's own coefficients of ``vehicle`` at the check ``points`` (one small
    :func:`hsv_jsbsim.aero.database.build` per point, at the database's altitude; ``held``: the
    single-valued grid dims, from :func:`hsv_jsbsim.io.daveml.check_inputs`)."""
    coefficient_names = [v for v in COEFFICIENTS if v in variables]
    out = {v: np.empty(len(points)) for v in coefficient_names}
    altitude_m = float(ds.attrs.get("altitude_m", 20000.0))
    for k, point in enumerate(points):
        full = {**{d: v for d, (v, _) in held.items()}, **point}
        deflections = {d: [full[d]] for d in full if d not in ("mach", "alpha", "beta")}
        built = aerodb.build(
            vehicle,
            mach=[full["mach"]],
            alpha_deg=[full["alpha"]],
            beta_deg=[full["beta"]],
            altitude_m=altitude_m,
            **deflections,
        )
        for v in coefficient_names:
            out[v][k] = float(np.asarray(built[v].values).ravel()[0])
    return out


def write_daveml(
    ds: xr.Dataset, path, *, vehicle=None, check_points=None, n_check_points: int = 3, variables=None, **header
) -> Path:
    """:func:`hsv_jsbsim.io.export.write_daveml`; with ``vehicle`` (the
    :class:`~hsv_jsbsim.vehicle.geometry.Vehicle` the database was built for) the facet-flow
    values at the check points are computed and quoted in the check cases' descriptions."""
    variables = list(variables) if variables is not None else io_export.table_variables(ds)
    reference = None
    if vehicle is not None:
        check_points, held = check_inputs(io_export.with_units(ds, variables), variables, check_points, n_check_points)
        reference = facetflow_reference_values(vehicle, ds, check_points, held, variables)
    return io_export.write_daveml(
        ds,
        path,
        reference_values=reference,
        check_points=check_points,
        n_check_points=n_check_points,
        variables=variables,
        **header,
    )


def export(ds: xr.Dataset, fmt: str, path, *, vehicle=None, **options) -> Path:
    """Write the aero database ``ds`` in format ``fmt`` (:data:`hsv_jsbsim.io.export.FORMATS`).

    ``vehicle`` is used by the DAVE-ML writer (facet-flow values at its check points);
    ``options`` go to the format's writer.
    """
    if io_export.check_format(fmt) == "daveml":
        check_output_path(path)
        return write_daveml(ds, path, vehicle=vehicle, **options)
    return io_export.export(ds, fmt, path, **options)


def export_vehicle(vehicle=None, fmt: str = "netcdf", path=None, grid=None) -> tuple[Path, xr.Dataset]:
    """Build the database of ``vehicle`` on ``grid`` and export it: what ``hsv export`` does.

    ``vehicle``: a :class:`~hsv_jsbsim.vehicle.geometry.Vehicle`, a shipped name or a file (default the
    default vehicle); ``grid``: an :class:`ExportGrid` or a TOML path (default
    :data:`DEFAULT_GRID`). The format, the output folder and the grid are checked before the
    (longer) build. Returns the written path and the database.
    """
    fmt = io_export.check_format(fmt)
    if path is None:
        raise InputError("an output path is required")
    grid = grid if isinstance(grid, ExportGrid) else load_grid(grid)
    check_output_path(path, needed_bytes=grid.min_file_bytes(fmt))
    vehicle = geometry.default_vehicle() if vehicle is None else geometry.load_vehicle(vehicle)
    ds = grid.build(vehicle)
    return export(ds, fmt, path, vehicle=vehicle), ds
