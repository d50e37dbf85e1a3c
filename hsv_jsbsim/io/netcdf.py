"""The one NetCDF-4 writer and reader of the package (aero databases and their exports).

Files follow the CF Metadata Conventions 1.10 (checked with the IOOS compliance-checker's
``cf:1.10`` suite in ``tests/test_cf.py``):

- ``Conventions = "CF-1.10"`` (and a ``history``) unless the dataset sets its own;
- no ``_FillValue`` on coordinate variables (CF 2.5.1), nor on data variables without NaN
  (xarray would write ``_FillValue = NaN`` on every float by default);
- ``units`` spelled the CF/UDUNITS way (:data:`CF_UNITS`: ``degree``, ``radian-1``);
- ``standard_name`` on the variables whose name has one in the CF standard name table
  (:data:`STANDARD_NAMES`; the aero database's ``mach``, ``alpha``, ``beta``, deflections and
  coefficients have none: CF standard name table v93 lists no angle of attack or sideslip);
- names that differ only by case (``Cl`` rolling moment, ``CL`` lift; CF 2.3) renamed in the
  file (:data:`CASE_RENAMES`: ``Cl_roll``, ``CL_lift``).

:func:`write_netcdf` writes through :func:`hsv_jsbsim.io.files.atomic_output` (the file appears
only when complete) and records what it changed in the global attribute ``hsv_jsbsim_netcdf``
(JSON: renamed variables, original attribute values); :func:`read_netcdf` loads into memory (the
file is closed), undoes those changes and gives back exactly what was written, the per-facet
names as ``str`` again.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_output
from hsv_jsbsim.io.jsonsafe import to_jsonable

__all__ = [
    "CF_CONVENTIONS",
    "CF_UNITS",
    "STANDARD_NAMES",
    "CASE_RENAMES",
    "netcdf_attrs",
    "file_names",
    "write_netcdf",
    "read_netcdf",
]

#: The ``Conventions`` attribute written.
CF_CONVENTIONS = "CF-1.10"

#: Dataset units -> CF/UDUNITS spelling.
CF_UNITS = {"deg": "degree", "1/deg": "degree-1", "1/rad": "radian-1", "rad": "radian"}
_FROM_CF_UNITS = {v: k for k, v in CF_UNITS.items()}

#: Variable name -> CF standard name (CF standard name table v93), set when a variable of that
#: name is present and has none.
STANDARD_NAMES = {
    "altitude_m": "altitude",
    "pressure_Pa": "air_pressure",
    "p_Pa": "air_pressure",
    "density_kg_m3": "air_density",
    "rho_kg_m3": "air_density",
    "temperature_K": "air_temperature",
    "speed_of_sound_m_s": "speed_of_sound_in_air",
}

#: Leading coefficient name -> its name in the file when another variable differs from it only
#: by case (``Cl`` vs ``CL``; ``Cl_beta`` vs ``CL_beta`` would become ``Cl_roll_beta``,
#: ``CL_lift_beta``). Names without an entry get ``_<n>`` (n = 1, 2, ...) instead.
CASE_RENAMES = {"Cl": "Cl_roll", "CL": "CL_lift", "Cd": "Cd_2d", "CD": "CD_drag"}

_RECORD = "hsv_jsbsim_netcdf"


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


def file_names(names) -> dict[str, str]:
    """Variable name -> its name in the file, for the names that clash by case with another.

    ``file_names(["Cl", "CL", "Cm"]) == {"Cl": "Cl_roll", "CL": "CL_lift"}``.
    """
    names = list(names)
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(n.lower(), []).append(n)
    taken = {n.lower() for n in names}
    out = {}
    for group in groups.values():
        if len(group) < 2:
            continue
        for i, n in enumerate(group, start=1):
            head, _, tail = n.partition("_")
            new = CASE_RENAMES[head] + ("_" + tail if tail else "") if head in CASE_RENAMES else f"{n}_{i}"
            if new.lower() in taken:
                raise InputError(
                    f"NetCDF: cannot rename {n!r} (clashes by case with another variable) to "
                    f"{new!r}: that name is taken"
                )
            taken.add(new.lower())
            out[n] = new
    return out


def _cf_dataset(ds: xr.Dataset, cf_units: bool = True) -> tuple[xr.Dataset, dict]:
    """``ds`` as written (CF units, standard names, Conventions, case renames) and the record of
    what changed: ``{"renamed": {file: original}, "attrs": {file var: {attr: original | None}},
    "global": {attr: None}}`` (None: the attribute was absent)."""
    out = ds.copy()
    record: dict = {"renamed": {}, "attrs": {}, "global": {}}
    for name in list(out.data_vars) + list(out.coords):
        attrs = dict(out[name].attrs)
        changed = {}
        units = attrs.get("units")
        if cf_units and units is not None and str(units) in CF_UNITS:
            changed["units"] = units
            attrs["units"] = CF_UNITS[str(units)]
        if name in STANDARD_NAMES and "standard_name" not in attrs:
            changed["standard_name"] = None
            attrs["standard_name"] = STANDARD_NAMES[name]
        out[name].attrs = attrs
        if changed:
            record["attrs"][name] = changed
    for key, value in (("Conventions", CF_CONVENTIONS), ("history", "written by hsv_jsbsim.io.netcdf.write_netcdf")):
        if key not in out.attrs:
            out.attrs[key] = value
            record["global"][key] = None
    renames = file_names(list(out.variables))
    if renames:
        out = out.rename(renames)
        record["renamed"] = {new: old for old, new in renames.items()}
        record["attrs"] = {renames.get(k, k): v for k, v in record["attrs"].items()}
    return out, record


def _encoding(ds: xr.Dataset) -> dict:
    """No ``_FillValue`` on coordinates (CF 2.5.1), nor on data variables that hold no NaN."""
    enc = {}
    for name, var in ds.variables.items():
        no_nan = name in ds.coords or var.dtype.kind not in "fc" or not bool(np.isnan(var.values).any())
        if no_nan and "_FillValue" not in var.encoding:
            enc[name] = {"_FillValue": None}
    return enc


def write_netcdf(ds: xr.Dataset, path, *, cf_units: bool = True) -> Path:
    """Write ``ds`` as CF-1.10 NetCDF-4 to ``path`` (InputError if its folder does not exist).

    ``ds`` is not changed; :func:`read_netcdf` gives it back (see the module docstring for what
    the file spells differently). ``cf_units=False`` keeps the ``units`` as spelled in ``ds``
    (``deg`` is then not UDUNITS: the file is no longer CF-clean).
    """
    out, record = _cf_dataset(ds, cf_units)
    out.attrs[_RECORD] = json.dumps(record)
    with atomic_output(path) as tmp:
        out.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=_encoding(out))
    return Path(path)


def _undo(ds: xr.Dataset, record: dict) -> xr.Dataset:
    for name, changed in record.get("attrs", {}).items():
        if name not in ds.variables:
            continue
        attrs = dict(ds[name].attrs)
        for key, original in changed.items():
            if original is None:
                attrs.pop(key, None)
            else:
                attrs[key] = original
        ds[name].attrs = attrs
    for key in record.get("global", {}):
        ds.attrs.pop(key, None)
    renamed = {k: v for k, v in record.get("renamed", {}).items() if k in ds.variables}
    return ds.rename(renamed) if renamed else ds


def read_netcdf(path, *, cf_units: bool = False, what: str = "NetCDF file") -> xr.Dataset:
    """Read a file written by :func:`write_netcdf` (into memory; the file is closed) as it was given.

    Files without the ``hsv_jsbsim_netcdf`` record (other writers) are read as they are, except
    that ``cf_units=True`` spells CF ``units`` the package's way (``degree`` -> ``deg``). ``what``
    names the file in the InputError raised when it does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r} does not exist")
    ds = xr.load_dataset(path, engine="netcdf4")
    if "facet_name" in ds.coords:
        ds = ds.assign_coords(facet_name=("facet", ds["facet_name"].values.astype(str), ds["facet_name"].attrs))
    text = ds.attrs.pop(_RECORD, None)
    if text is not None:
        ds = _undo(ds, json.loads(text))
    elif cf_units:
        for name in list(ds.data_vars) + list(ds.coords):
            units = ds[name].attrs.get("units")
            if units is not None:
                ds[name].attrs["units"] = _FROM_CF_UNITS.get(str(units), str(units))
    return ds
