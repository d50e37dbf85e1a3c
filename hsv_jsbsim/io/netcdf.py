"""The one NetCDF-4 writer and reader of the package (aero databases and their exports).

:func:`write_netcdf` writes through :func:`hsv_jsbsim.io.files.atomic_output` (the file appears
only when complete); :func:`read_netcdf` loads into memory (the file is closed) and gives back
what was written: the per-facet names as ``str`` again.  With ``cf_units=True`` the ``units``
attributes are spelled the CF/UDUNITS way in the file (``degree``, ``radian-1``) and the
package's way in memory (``deg``, ``1/rad``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_output
from hsv_jsbsim.io.jsonsafe import to_jsonable

__all__ = ["CF_UNITS", "netcdf_attrs", "write_netcdf", "read_netcdf"]

#: Dataset units -> CF/UDUNITS spelling.
CF_UNITS = {"deg": "degree", "1/deg": "degree-1", "1/rad": "radian-1", "rad": "radian"}
_FROM_CF_UNITS = {v: k for k, v in CF_UNITS.items()}


def netcdf_attrs(attrs: dict) -> dict:
    """Attributes as values NetCDF can store and any reader understands: booleans as 0/1,
    ``None`` as ``"None"``, dictionaries and lists of strings as JSON text
    (:func:`hsv_jsbsim.io.jsonsafe.to_jsonable`); numbers, strings and numeric lists as they are."""
    out = {}
    for k, value in attrs.items():
        if isinstance(value, bool | np.bool_):
            value = int(value)
        elif value is None:
            value = "None"
        elif isinstance(value, dict):
            value = json.dumps(to_jsonable(value))
        elif isinstance(value, list | tuple) and value and isinstance(value[0], str):
            value = json.dumps(list(value))
        out[k] = value
    return out


def _respell_units(ds: xr.Dataset, table: dict[str, str]) -> None:
    for name in list(ds.data_vars) + list(ds.coords):
        units = ds[name].attrs.get("units")
        if units is not None:
            ds[name].attrs["units"] = table.get(str(units), str(units))


def write_netcdf(ds: xr.Dataset, path, *, cf_units: bool = False) -> Path:
    """Write ``ds`` as NetCDF-4 to ``path`` (InputError if its folder does not exist).

    ``cf_units``: spell the ``units`` attributes the CF way in the file (``ds`` is not changed).
    """
    if cf_units:
        ds = ds.copy()
        for name in list(ds.data_vars) + list(ds.coords):
            ds[name].attrs = dict(ds[name].attrs)
        _respell_units(ds, CF_UNITS)
    with atomic_output(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
    return Path(path)


def read_netcdf(path, *, cf_units: bool = False, what: str = "NetCDF file") -> xr.Dataset:
    """Read a file written by :func:`write_netcdf` (into memory; the file is closed).

    ``cf_units``: spell CF ``units`` the package's way again; ``what`` names the file in the
    InputError raised when it does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r} does not exist")
    ds = xr.load_dataset(path, engine="netcdf4")
    if "facet_name" in ds.coords:
        ds = ds.assign_coords(facet_name=("facet", ds["facet_name"].values.astype(str), ds["facet_name"].attrs))
    if cf_units:
        _respell_units(ds, _FROM_CF_UNITS)
    return ds
