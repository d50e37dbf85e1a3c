"""Aero tables for other simulators: CSV, DAVE-ML 2.0, NetCDF, MATLAB ``.mat``, JSBSim.

Every writer takes the aero database, the :class:`xarray.Dataset` of :func:`hsv_jsbsim.aero.database.build`
(dims ``mach, alpha, beta, <deflections...>``, coordinates with ``units``), and writes its
*tables*: every data variable without a ``facet`` dimension (the coefficients CX CY CZ Cl Cm Cn
CL CD, the stability derivatives and the damping derivatives). NetCDF, the lossless format,
also carries the per-facet variables.

========  ===========================================================================  =====
format    content                                                                      reader
========  ===========================================================================  =====
csv       plain tidy long table + CSVW ``.csv-metadata.json`` sidecar (exact)          :func:`read_csv`
daveml    ANSI/AIAA S-119 DAVE-ML 2.0 ``DAVEfunc`` with check cases (:mod:`.daveml`)     :func:`read_daveml`
netcdf    CF-1.10 NetCDF-4 (:mod:`.netcdf`), everything, per-facet variables too       :func:`read_netcdf`
mat       MATLAB v5 (scipy.io.savemat), arrays in Simulink n-D Lookup Table order       :func:`read_mat`
jsbsim    the ``<aerodynamics>`` section alone, native N-D tables                       JSBSim
========  ===========================================================================  =====

Table formats (DAVE-ML, MATLAB, JSBSim) need at least two breakpoints per dimension, so a grid
dimension with a single value is held fixed (dropped from the tables; the file says so).

Every file goes through :func:`hsv_jsbsim.io.files.atomic_output` (a temporary name in the
destination folder, renamed into place when complete), so a failure leaves no partial file.

The vehicle-level front door (build the database of a vehicle on an export grid, quote its
facet-flow values in the DAVE-ML check cases) is :mod:`hsv_jsbsim.aero.export`.

Units: as in the database (degrees for angles and deflections, per radian for derivatives
unless named ``_per_deg``); each format states them (CSV column names and CSVW sidecar, DAVE-ML ``units``,
NetCDF/MATLAB attributes).
"""

from __future__ import annotations

import json
from collections.abc import Hashable
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from scipy.io import loadmat, savemat

from hsv_jsbsim import __version__
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io import csvw, jsbsim_xml, netcdf
from hsv_jsbsim.io.daveml import (  # noqa: F401  (re-exported: the public DAVE-ML reader lives here too)
    StaticShot,
    check_inputs,
    check_tables,
    daveml_document,
    evaluate_tables,
    read_daveml,
    read_daveml_checkcases,
    squeeze_singletons,
    table_dims,
    verify_checkcases,
)
from hsv_jsbsim.io.files import atomic_output, atomic_write_text, check_output_path
from hsv_jsbsim.io.jsonsafe import to_jsonable
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS, COEFFICIENTS, DAMPING_NAMES

__all__ = [
    "FORMATS",
    "JSBSIM_PROPERTIES",
    "check_format",
    "table_variables",
    "write_csv",
    "read_csv",
    "csv_metadata_path",
    "write_daveml",
    "read_daveml",
    "read_daveml_checkcases",
    "verify_checkcases",
    "evaluate_tables",
    "write_netcdf",
    "read_netcdf",
    "write_mat",
    "read_mat",
    "jsbsim_aerodynamics",
    "write_jsbsim",
    "export",
]

#: Output formats and their usual file suffix.
FORMATS = {"csv": ".csv", "daveml": ".dml", "netcdf": ".nc", "mat": ".mat", "jsbsim": ".xml"}


#: JSBSim properties feeding each table input by default: JSBSim's flight-condition properties and
#: the channel positions ``fcs/<channel>-pos-deg`` of the aircraft that :mod:`hsv_jsbsim.jsbsim.aircraft`
#: writes (``fcs/elevator-pos-deg`` and ``fcs/rudder-pos-deg`` are also JSBSim's own FCS outputs;
#: ``fcs/aileron-pos-deg`` must be written by the host's FCS). Pass ``properties=`` to
#: :func:`jsbsim_aerodynamics` for an aircraft that names them otherwise.
JSBSIM_PROPERTIES = {
    "mach": "velocities/mach",
    "alpha": "aero/alpha-deg",
    "beta": "aero/beta-deg",
    "elevator": "fcs/elevator-pos-deg",
    "aileron": "fcs/aileron-pos-deg",
    "rudder": "fcs/rudder-pos-deg",
}

_LONG_NAMES = {
    "mach": "Mach number",
    "alpha": "angle of attack",
    "beta": "angle of sideslip (positive with the wind from the right)",
    "elevator": "elevator channel deflection",
    "aileron": "aileron channel deflection",
    "rudder": "rudder channel deflection",
    "CX": "body-axis force coefficient X (forward)",
    "CY": "body-axis force coefficient Y (right)",
    "CZ": "body-axis force coefficient Z (down)",
    "Cl": "rolling-moment coefficient about the CG (right wing down), on S_ref b_ref",
    "Cm": "pitching-moment coefficient about the CG (nose up), on S_ref c_ref",
    "Cn": "yawing-moment coefficient about the CG (nose right), on S_ref b_ref",
    "CL": "lift coefficient (wind axes, up)",
    "CD": "drag coefficient (wind axes, aft)",
}


# --------------------------------------------------------------------------------------------
# the database's tables


def table_variables(ds: xr.Dataset) -> list[str]:
    """The data variables written as tables: all without a ``facet`` dim, coefficients first."""
    names = [str(v) for v in ds.data_vars if "facet" not in ds[v].dims and ds[v].ndim > 0]
    if not names:
        raise InputError("the aero database has no gridded tables (no data variable without a 'facet' dim)")
    first = [v for v in COEFFICIENTS if v in names]
    return first + [v for v in names if v not in first]


def _units(ds: xr.Dataset, name: Hashable) -> str:
    """The units of a variable or coordinate: its ``units`` attribute, else inferred from the schema."""
    units = ds[name].attrs.get("units")
    if units is not None:
        return str(units)
    name = str(name)
    if name == "mach" or name in COEFFICIENTS:
        return "1"
    if name in ("alpha", "beta") or name in CHANNELS:
        return "deg"
    if name.endswith("_per_deg"):
        return "1/deg"
    if "_" in name:  # stability and damping derivatives: per radian
        return "1/rad"
    return "1"


def _long_name(ds: xr.Dataset, name: Hashable) -> str:
    return str(ds[name].attrs.get("long_name", _LONG_NAMES.get(str(name), name)))


def _column_name(ds: xr.Dataset, dim: str) -> str:
    """A grid dim's column/variable name for people: the dim name plus ``_deg`` when in degrees."""
    return f"{dim}_deg" if _units(ds, dim) == "deg" and not dim.endswith("_deg") else dim


def _value_column_name(ds: xr.Dataset, name: str) -> str:
    """A table's CSV column name: per-radian derivatives get ``_per_rad`` (``CY_beta_per_rad``)."""
    return f"{name}_per_rad" if _units(ds, name) == "1/rad" and not name.endswith("_per_rad") else name


def with_units(ds: xr.Dataset, variables) -> xr.Dataset:
    """``ds[variables]`` (plus their coordinates) with ``units`` and ``long_name`` on everything."""
    out = ds[list(variables)].copy()
    for name in list(out.data_vars) + list(out.coords):
        out[name].attrs.setdefault("units", _units(ds, name))
        out[name].attrs.setdefault("long_name", _long_name(ds, name))
    out.attrs = dict(ds.attrs)
    return out


# --------------------------------------------------------------------------------------------
# CSV (plain table) + CSVW metadata sidecar


def _repr_float(x) -> str:
    """Shortest decimal text that reads back as the same double (Python's repr)."""
    return repr(float(x))


def csv_metadata_path(path) -> Path:
    """The CSVW sidecar of a CSV export: ``aero.csv`` -> ``aero.csv-metadata.json``."""
    return csvw.metadata_path(path)


def write_csv(ds: xr.Dataset, path) -> Path:
    """Write the tables as a plain tidy long CSV (one row per grid point, exact doubles) and its
    CSVW metadata sidecar ``<path>-metadata.json`` (:mod:`hsv_jsbsim.io.csvw`).

    The CSV is one header row and the data, nothing else, so any reader takes it with no options
    (``pandas.read_csv(path)``, Excel, MATLAB ``readtable``). Columns: the grid dims (``mach,
    alpha_deg, beta_deg, <deflection>_deg...``, C order, the last dim varying fastest) then every
    table variable, per-radian derivatives with the suffix ``_per_rad`` (``CY_beta_per_rad``,
    ``Cl_p_per_rad``; ``_per_deg`` ones keep their names), so the header row carries the units.
    Variables over fewer dims (the damping derivatives, over mach, alpha, beta) repeat across the
    other dims. Floats are Python ``repr`` (shortest exact text).

    The sidecar (W3C CSVW metadata) gives per column its units (``schema:unitText``), long name
    (``dc:description``), dataset name and dims; the grid columns as the ``primaryKey``; the
    dataset attributes in ``notes``. Both files are written atomically, the CSV last.
    Returns the CSV's path.
    """
    variables = table_variables(ds)
    dims = table_dims(ds, variables)
    columns = {d: _column_name(ds, d) for d in dims}
    var_columns = {v: _value_column_name(ds, v) for v in variables}
    frame = ds[variables].reset_coords(drop=True).to_dataframe(dim_order=dims).rename(columns=var_columns)
    frame.index = frame.index.set_names([columns[d] for d in dims])
    schema = [csvw.column(columns[d], units=_units(ds, d), long_name=_long_name(ds, d), variable=d) for d in dims]
    schema += [
        csvw.column(var_columns[v], units=_units(ds, v), long_name=_long_name(ds, v), variable=v, dims=ds[v].dims)
        for v in variables
    ]
    meta = csvw.table_metadata(
        Path(path).name,
        schema,
        [columns[d] for d in dims],
        title=f"hsv_jsbsim aero database of {ds.attrs.get('vehicle', '?')}",
        description="Tidy long format, one row per grid point (the primary key columns, the last varying "
        "fastest), full double precision. Angles and deflections in deg; derivatives per rad "
        "unless named _per_deg; damping derivatives depend on (mach, alpha, beta) only and repeat.",
        creator=f"hsv_jsbsim {__version__}",
        attrs=ds.attrs,
    )
    with atomic_output(path) as tmp, atomic_output(csv_metadata_path(path)) as tmp_meta:
        Path(tmp_meta).write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            frame.to_csv(f, float_format=_repr_float, lineterminator="\n")
    return Path(path)


def _plain_grid(frame: pd.DataFrame, path: Path) -> tuple[list[str], dict[str, str]]:
    """Without a sidecar: the leading grid columns (``mach``, ``<dim>_deg``) and their dim names."""
    known = {"mach": "mach", "alpha_deg": "alpha", "beta_deg": "beta", **{f"{c}_deg": c for c in CHANNELS}}
    dim_cols = []
    for col in frame.columns:
        if col not in known:
            break
        dim_cols.append(col)
    if not dim_cols:
        raise InputError(
            f"CSV {str(path)!r} has no CSVW metadata ({csvw.metadata_path(path).name}) and its first "
            f"column {frame.columns[0]!r} is not a grid column (mach, alpha_deg, beta_deg, "
            "<channel>_deg): read it as a flat table with pandas.read_csv"
        )
    return dim_cols, {c: known[c] for c in dim_cols}


def read_csv(path) -> xr.Dataset:
    """Read a CSV written by :func:`write_csv` back into the database's tables.

    With its CSVW sidecar the dataset is restored exactly (names, dims, units, long names,
    attributes). Without it the grid is inferred from the leading columns (``mach``,
    ``alpha_deg``, ``beta_deg``, ``<channel>_deg``), every other column is a table over all of
    them, named as in the header, and the dataset's ``note`` attribute says so; InputError if
    no grid can be inferred or the rows are not a complete grid.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"CSV file {str(path)!r} does not exist")
    # pandas >= 3 parses doubles exactly by default (and deprecates the option); older needs asking
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    frame = pd.read_csv(path, **exact)
    meta_path = csvw.metadata_path(path)
    if meta_path.is_file():
        meta = csvw.read_metadata(meta_path, csv_columns=frame.columns)
        cols = meta["tableSchema"]["columns"]
        key = list(meta["tableSchema"].get("primaryKey", []))
        dim_cols = [c for c in cols if c["name"] in key]
        var_cols = [c for c in cols if c["name"] not in key]
        attrs = csvw.attrs_from_notes(meta.get("notes"))
        if not dim_cols:
            raise InputError(f"CSVW metadata {str(meta_path)!r} has no primaryKey naming the grid columns")
    else:
        names, dim_of = _plain_grid(frame, path)
        dim_cols = [
            {
                "name": c,
                csvw.NS + "variable": dim_of[c],
                "schema:unitText": _units_of_column(c),
                "dc:description": _LONG_NAMES.get(dim_of[c], dim_of[c]),
            }
            for c in names
        ]
        var_cols = [
            {
                "name": c,
                csvw.NS + "variable": c,
                csvw.NS + "dims": [dim_of[n] for n in names],
                "schema:unitText": _units_of_column(c),
                "dc:description": _LONG_NAMES.get(c, c),
            }
            for c in frame.columns
            if c not in dim_of
        ]
        attrs = {
            "note": f"read from {path.name} without its CSVW metadata: every column is a table over "
            f"{', '.join(dim_of.values())}; units inferred from the column names"
        }
    var_of = {c["name"]: c.get(csvw.NS + "variable", c["name"]) for c in dim_cols + var_cols}
    dims = [var_of[c["name"]] for c in dim_cols]
    frame = frame.rename(columns={c["name"]: var_of[c["name"]] for c in dim_cols}).set_index(dims)
    full = frame.to_xarray()
    out = xr.Dataset(attrs=attrs)
    for c in var_cols:
        da = full[c["name"]]
        if int(np.prod(da.shape)) != len(frame):
            raise InputError(f"CSV {str(path)!r} is not a complete grid ({len(frame)} rows for shape {da.shape})")
        keep = list(c.get(csvw.NS + "dims", dims))
        for d in [d for d in da.dims if d not in keep]:
            first = da.isel({d: 0})
            if not bool((da == first).all()):
                raise InputError(
                    f"CSV column {c['name']!r} varies along {d!r}, which its metadata says it does not depend on"
                )
            da = first.drop_vars(d)
        out[var_of[c["name"]]] = da.transpose(*keep).assign_attrs(
            units=c.get("schema:unitText", "1"), long_name=c.get("dc:description", c["name"])
        )
    for c in dim_cols:
        out[var_of[c["name"]]].attrs.update(
            units=c.get("schema:unitText", "1"), long_name=c.get("dc:description", c["name"])
        )
    return out


def _units_of_column(name: str) -> str:
    """Units told by a column name alone (no sidecar): ``_deg`` degrees, ``_per_rad`` / ``_per_deg``."""
    if name.endswith("_per_rad"):
        return "1/rad"
    if name.endswith("_per_deg"):
        return "1/deg"
    if name.endswith("_deg"):
        return "deg"
    return "1"


# --------------------------------------------------------------------------------------------
# DAVE-ML


def write_daveml(
    ds: xr.Dataset, path, *, reference_values=None, check_points=None, n_check_points: int = 3, variables=None, **header
) -> Path:
    """Write the tables as a DAVE-ML 2.0 file (see :mod:`hsv_jsbsim.io.daveml` for the content).

    ``reference_values`` (optional): name -> values at the check points, quoted in the check
    cases' descriptions (:func:`hsv_jsbsim.aero.export.write_daveml` passes the facet-flow
    code's own values). ``header``: ``author``, ``organisation``, ``creation_date``.
    """
    variables = list(variables) if variables is not None else table_variables(ds)
    text = daveml_document(
        with_units(ds, variables),
        variables,
        reference_values=reference_values,
        check_points=check_points,
        n_check_points=n_check_points,
        **header,
    )
    return atomic_write_text(path, text)


# --------------------------------------------------------------------------------------------
# NetCDF


def write_netcdf(ds: xr.Dataset, path) -> Path:
    """Write the whole database (tables and per-facet variables) as CF-style NetCDF-4.

    CF-1.10 (:mod:`hsv_jsbsim.io.netcdf`: no ``_FillValue`` on coordinates, ``Cl``/``CL``
    written as ``Cl_roll``/``CL_lift``). Every numeric variable and coordinate gets ``units``
    (UDUNITS spelling: ``1``, ``degree``, ``radian-1``) and ``long_name``; global attributes add
    ``Conventions``, ``title``, ``source``, ``history`` and ``references``. :func:`read_netcdf`
    restores the database's names and unit spelling.
    """
    out = ds.copy()
    for name in list(out.data_vars) + list(out.coords):
        if out[name].dtype.kind in "OUS":
            out[name].attrs.setdefault("long_name", _long_name(ds, name))
            continue
        out[name].attrs["units"] = _units(ds, name)
        out[name].attrs.setdefault("long_name", _long_name(ds, name))
    attrs = netcdf.netcdf_attrs(ds.attrs)
    attrs.update(
        {
            "Conventions": "CF-1.10",
            "title": f"hsv_jsbsim aero database of {ds.attrs.get('vehicle', '?')}",
            "source": f"hsv_jsbsim {__version__} facet-flow aerodynamics ({ds.attrs.get('method', '?')})",
            "history": "written by hsv_jsbsim.io.export.write_netcdf",
            "references": "Q. Wei and X. Huang, Lateral Stability Analysis of Hypersonic Vehicle under "
            "Pressure Fluctuation by Solving Mathieu Differential Equation (Peking University)",
        }
    )
    out.attrs = attrs
    return netcdf.write_netcdf(out, path)


def read_netcdf(path) -> xr.Dataset:
    """Read a file written by :func:`write_netcdf`, units spelled as in the database again."""
    return netcdf.read_netcdf(path, cf_units=True)


# --------------------------------------------------------------------------------------------
# MATLAB

_MAT_README = """hsv_jsbsim aero database tables for MATLAB / Simulink (written by hsv_jsbsim {version}).
Vehicle {vehicle}. Each table T (e.g. CX) is an N-D array with size(T) = [numel(bp1) numel(bp2) ...],
T(i,j,k,...) being the value at (bp1(i), bp2(j), bp3(k), ...): dimension n of the array runs along
breakpoint vector n, which is the order of Simulink's n-D Lookup Table block (Breakpoints 1 = rows
= the first name in breakpoints.<T>). breakpoints.<T> lists the breakpoint vectors of table T in
order, comma separated; these vectors are variables of this file (mach, alpha_deg, beta_deg, and
<channel>_deg for the control deflections), strictly increasing column vectors. units.<name> and
long_names.<name> describe every variable; attrs holds the database attributes (reference area
s_ref_m2, span b_ref_m, chord c_ref_m, CG cg_m in body axes x forward, y right, z down).
Interpolate linearly and clip at the ends (Simulink: Interpolation 'Linear point-slope',
Extrapolation 'Clip') to reproduce the database's multilinear tables.{held}"""


def write_mat(ds: xr.Dataset, path) -> Path:
    """Write the tables as a MATLAB v5 ``.mat`` file (scipy.io.savemat), Simulink n-D order.

    Variables: breakpoint vectors (``mach``, ``alpha_deg``, ``beta_deg``, ``<channel>_deg``,
    columns), one N-D array per table in the database's dim order, and structs ``breakpoints``
    (per table, its breakpoint variables in order), ``units``, ``long_names``, ``attrs``, plus a
    ``README`` text explaining the order. Single-valued grid dims are held fixed (README says so).
    """
    variables = table_variables(ds)
    ds, held = squeeze_singletons(ds, variables)
    check_tables(ds, variables, "MATLAB export")
    dims = table_dims(ds, variables)
    columns = {d: _column_name(ds, d) for d in dims}
    clash = [v for v in variables if v in columns.values()]
    if clash:
        raise InputError(f"MATLAB export: table name(s) {clash} clash with breakpoint vector names")
    mdict: dict[str, object] = {columns[d]: np.asarray(ds[d].values, dtype=float) for d in dims}
    for v in variables:
        mdict[v] = np.asarray(ds[v].values, dtype=float)
    mdict["breakpoints"] = {v: ",".join(columns[str(d)] for d in ds[v].dims) for v in variables}
    mdict["units"] = {**{columns[d]: _units(ds, d) for d in dims}, **{v: _units(ds, v) for v in variables}}
    mdict["long_names"] = {**{columns[d]: _long_name(ds, d) for d in dims}, **{v: _long_name(ds, v) for v in variables}}
    attrs = {}
    for k, v in to_jsonable(ds.attrs).items():
        if k.isidentifier() and v is not None and not isinstance(v, dict):
            attrs[k] = np.asarray(v, dtype=float) if isinstance(v, list) and v and not isinstance(v[0], str) else v
    mdict["attrs"] = attrs
    held_text = ""
    if held:
        held_text = (
            " Held fixed (single-valued on the grid, not a table dimension): "
            + ", ".join(f"{d} = {v!r} {u if u != '1' else ''}".rstrip() for d, (v, u) in held.items())
            + "."
        )
        mdict["held"] = {d: v for d, (v, _) in held.items()}
    mdict["README"] = _MAT_README.format(version=__version__, vehicle=ds.attrs.get("vehicle", "?"), held=held_text)
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        savemat(f, mdict, oned_as="column", long_field_names=True, do_compression=True)
    return Path(path)


def read_mat(path) -> xr.Dataset:
    """Read a file written by :func:`write_mat` back into an :class:`xarray.Dataset`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"MATLAB file {str(path)!r} does not exist")
    m = loadmat(path, simplify_cells=True)
    if "breakpoints" not in m or "README" not in m:
        raise InputError(f"{str(path)!r} is not an hsv_jsbsim MATLAB export (no 'breakpoints' / 'README')")
    units, long_names = m.get("units", {}), m.get("long_names", {})
    dim_of = {}
    for bps in m["breakpoints"].values():
        for col in str(bps).split(","):
            dim_of[col] = col[:-4] if col.endswith("_deg") else col
    out = xr.Dataset(attrs={k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in m.get("attrs", {}).items()})
    for col, dim in dim_of.items():
        out.coords[dim] = (
            dim,
            np.atleast_1d(np.asarray(m[col], dtype=float)).ravel(),
            {"units": units.get(col, "1"), "long_name": long_names.get(col, dim)},
        )
    for v, bps in m["breakpoints"].items():
        dims = [dim_of[c] for c in str(bps).split(",")]
        shape = tuple(out.sizes[d] for d in dims)
        arr = np.asarray(m[v], dtype=float)
        if arr.size != int(np.prod(shape)):
            raise InputError(f"MATLAB table {v!r} has {arr.size} values, its breakpoints give {shape}")
        out[v] = (dims, arr.reshape(shape), {"units": units.get(v, "1"), "long_name": long_names.get(v, v)})
    return out


# --------------------------------------------------------------------------------------------
# JSBSim


def jsbsim_aerodynamics(ds: xr.Dataset, properties: dict | None = None, prefix: str = "aero/coefficient/") -> str:
    """The JSBSim ``<aerodynamics>`` section of the database, for pasting into an aircraft.

    Functions (values are coefficients, properties under ``prefix``): one table per static
    coefficient present (CX CY CZ Cl Cm Cn, and CL CD for output), one per damping derivative
    present, and ``<C>_total`` = static + damping terms (``CX_q q c/2V``; ``Cl_p p b/2V +
    Cl_r r b/2V`` ...; JSBSim's ``aero/ci2vel``, ``aero/bi2vel`` and ``velocities/[pqr]-aero-rad_sec``).
    Axes X, Y, Z (body, forward/right/down: the database's signs) and ROLL, PITCH, YAW multiply
    the totals by ``aero/qbar-psf``, ``metrics/Sw-sqft`` and ``metrics/bw-ft`` or ``metrics/cbarw-ft``.
    The host aircraft must put its AERORP at the database's moment reference point, the CG, and
    use the database's S_ref, b_ref, c_ref (quoted in the section's comment). Stability
    derivatives are not written (the coefficient tables carry them). Table inputs come from
    ``properties`` (dim -> JSBSim property, default :data:`JSBSIM_PROPERTIES`); single-valued
    grid dims are held fixed.
    """
    props = {**JSBSIM_PROPERTIES, **(properties or {})}
    statics = [v for v in COEFFICIENTS if v in ds.data_vars]
    damping = [v for v in DAMPING_NAMES if v in ds.data_vars]
    if not any(v in ds.data_vars for v in BODY_COEFFICIENTS):
        raise InputError("JSBSim export needs the body-axis coefficients CX CY CZ Cl Cm Cn; the database has none")
    ds, held = squeeze_singletons(ds, statics + damping)
    check_tables(ds, statics + damping, "JSBSim export")
    missing = [d for d in table_dims(ds, statics + damping) if d not in props]
    if missing:
        raise InputError(f"JSBSim export: no JSBSim property for the table input(s) {missing}; pass properties=")
    a = ds.attrs
    lines = [
        "<!-- Aerodynamics exported by hsv_jsbsim "
        f"{__version__} from the facet-flow database of {a.get('vehicle', '?')} "
        f"(altitude {a.get('altitude_m', '?')} m).",
        f"     Reference: S_ref = {a.get('s_ref_m2', '?')} m2, b_ref = {a.get('b_ref_m', '?')} m, "
        f"c_ref = {a.get('c_ref_m', '?')} m; moments about the CG {a.get('cg_m', '?')} m (body axes x fwd,",
        "     y right, z down): put the host aircraft's AERORP at that CG. Table inputs: "
        + ", ".join(f"{d} <- {props[d]}" for d in table_dims(ds, statics + damping))
        + ".",
    ]
    if held:
        lines.append(
            "     Held fixed (single grid value): "
            + ", ".join(f"{d} = {v!r} {u if u != '1' else ''}".rstrip() for d, (v, u) in held.items())
            + "."
        )
    lines.append("     Tables interpolate multilinearly and hold their edge values. -->")
    lines.append("<aerodynamics>")
    for v in statics + damping:
        dims = list(ds[v].dims)
        lines.append(
            jsbsim_xml.table_function(
                f"{prefix}{v}",
                [props[d] for d in dims],
                [ds[d].values for d in dims],
                ds[v].values,
                2,
                description=f"{v}: {_long_name(ds, v)} [{_units(ds, v)}]",
            )
        )
    rate = {
        "p": ("velocities/p-aero-rad_sec", "aero/bi2vel"),
        "q": ("velocities/q-aero-rad_sec", "aero/ci2vel"),
        "r": ("velocities/r-aero-rad_sec", "aero/bi2vel"),
    }
    axes = {
        "CX": ("X", "metrics/Sw-sqft"),
        "CY": ("Y", None),
        "CZ": ("Z", None),
        "Cl": ("ROLL", "metrics/bw-ft"),
        "Cm": ("PITCH", "metrics/cbarw-ft"),
        "Cn": ("YAW", "metrics/bw-ft"),
    }
    for c in BODY_COEFFICIENTS:
        if c not in statics:
            continue
        terms = [d for d in damping if d.split("_")[0] == c]
        lines.append(f'  <function name="{prefix}{c}_total">')
        lines.append(jsbsim_xml.elem("description", f"{c} plus its damping terms ({', '.join(terms) or 'none'})", 4))
        lines.append("    <sum>")
        lines.append(jsbsim_xml.elem("property", f"{prefix}{c}", 6))
        for d in terms:
            rate_prop, length_prop = rate[d.split("_")[1]]
            lines.append("      <product>")
            for p in (f"{prefix}{d}", rate_prop, length_prop):
                lines.append(jsbsim_xml.elem("property", p, 8))
            lines.append("      </product>")
        lines.append("    </sum>")
        lines.append("  </function>")
    for c in BODY_COEFFICIENTS:
        if c not in statics:
            continue
        axis, length = axes[c]
        kind = "force" if axis in ("X", "Y", "Z") else "moment"
        lines.append(f'  <axis name="{axis}">')
        lines.append(f'    <function name="aero/{kind}/{axis}_hsv">')
        lines.append(jsbsim_xml.elem("description", f"{axis} {kind} from {c}_total", 6))
        lines.append("      <product>")
        factors = ["aero/qbar-psf", "metrics/Sw-sqft"] + ([length] if kind == "moment" and length else [])
        for p in [*factors, f"{prefix}{c}_total"]:
            lines.append(jsbsim_xml.elem("property", p, 8))
        lines.append("      </product>")
        lines.append("    </function>")
        lines.append("  </axis>")
    lines.append("</aerodynamics>")
    return "\n".join(lines) + "\n"


def write_jsbsim(ds: xr.Dataset, path, properties: dict | None = None) -> Path:
    """Write :func:`jsbsim_aerodynamics` to ``path``."""
    return atomic_write_text(path, jsbsim_aerodynamics(ds, properties))


# --------------------------------------------------------------------------------------------
# the front door


def check_format(fmt: str) -> str:
    """The format key of ``fmt`` (case and spaces ignored); InputError naming the choices."""
    key = str(fmt).strip().lower()
    if key not in FORMATS:
        raise InputError(f"unknown export format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return key


def export(ds: xr.Dataset, fmt: str, path, **options) -> Path:
    """Write the aero database ``ds`` in format ``fmt`` (one of :data:`FORMATS`) to ``path``.

    ``options`` go to the format's writer (``reference_values=`` for DAVE-ML; to quote the
    facet-flow values of a vehicle use :func:`hsv_jsbsim.aero.export.export`).
    """
    fmt = check_format(fmt)
    check_output_path(path)
    writer = {
        "csv": write_csv,
        "daveml": write_daveml,
        "netcdf": write_netcdf,
        "mat": write_mat,
        "jsbsim": write_jsbsim,
    }[fmt]
    return writer(ds, path, **options)
