"""DAVE-ML 2.0 (ANSI/AIAA S-119-2011) writer and reader for the aero database.

A DAVE-ML file is a ``DAVEfunc`` document in the ``http://daveml.org/2010/DAVEML`` namespace:
``fileHeader`` (author, creation date, description, references, modification records), one
``variableDef`` per input and output (units, AIAA standard names where they exist),
``breakpointDef`` (strictly increasing breakpoints), ``griddedTableDef`` (values with the last
``bpRef`` varying fastest, i.e. numpy C order), one ``function`` per output tying its inputs (by
position) to the table's breakpoints, and ``checkData`` static check cases.

References
----------
- ANSI/AIAA S-119-2011, *Flight Dynamic Model Exchange Standard*, and the DAVE-ML 2.0.2 DTD
  (``DAVEfunc.dtd``, ``http://daveml.org/DTDs/2p0/DAVEfunc.dtd``).
- E. B. Jackson, B. L. Hildreth, "Flight Dynamic Model Exchange using XML", AIAA 2002-4482.

Check cases: the expected outputs written into ``checkData`` are what a conforming DAVE-ML
consumer computes from these tables at the check inputs: multilinear interpolation between the
breakpoints (the DAVE-ML default ``interpolate="linear"``), evaluated here with
:class:`scipy.interpolate.RegularGridInterpolator`. The check inputs are off the grid, inside
the table (consumers clamp at the edges). When the caller passes ``reference_values`` (the
facet-flow code's own values at the same points, computed by
:func:`hsv_jsbsim.aero.export.write_daveml`), they are quoted in each shot's description with
their difference from the table: that difference is the tables' interpolation error, not a
fault of the consumer.

Only the standard library (:mod:`xml.etree.ElementTree`) is used to write and read; validation
against the DTD is a test (with lxml and the XML catalog of the DTD folder).
"""

from __future__ import annotations

import datetime as _dt
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from hsv_jsbsim import __version__
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS

DAVEML_NS = "http://daveml.org/2010/DAVEML"
MATHML_NS = "http://www.w3.org/1998/Math/MathML"
XLINK_NS = "http://www.w3.org/1999/xlink"
DTD_PUBLIC_ID = "-//AIAA//DTD for Flight Dynamic Models - Functions 2.0//EN"
DTD_SYSTEM_ID = "http://www.daveml.org/DTDs/2p0/DAVEfunc.dtd"

#: AIAA S-119 standard variable names for the database's inputs and outputs. Names marked in
#: :data:`STANDARD_AIAA` carry ``<isStdAIAA/>``: their sign convention is the standard's (body
#: axes x forward, y right, z down; beta positive with the wind from the right).
AIAA_NAMES = {
    "mach": "mach",
    "alpha": "angleOfAttack",
    "beta": "angleOfSideslip",
    "elevator": "elevatorDeflection",
    "aileron": "aileronDeflection",
    "rudder": "rudderDeflection",
    "CX": "aeroBodyForceCoefficient_X",
    "CY": "aeroBodyForceCoefficient_Y",
    "CZ": "aeroBodyForceCoefficient_Z",
    "Cl": "aeroBodyMomentCoefficient_Roll",
    "Cm": "aeroBodyMomentCoefficient_Pitch",
    "Cn": "aeroBodyMomentCoefficient_Yaw",
    "CL": "totalCoefficientOfLift",
    "CD": "totalCoefficientOfDrag",
}
#: The deflections are named like the standard's but their signs follow the vehicle's channel
#: mixing (see the vehicle file), so they are not flagged as standard.
STANDARD_AIAA = frozenset(AIAA_NAMES) - set(CHANNELS)

#: Units spelled the DAVE-ML way (``nd`` non-dimensional, ``_`` for "per") and back.
_UNITS_TO_DAVEML = {"1": "nd", "": "nd", "deg": "deg", "rad": "rad", "1/rad": "1_rad", "1/deg": "1_deg"}
_UNITS_FROM_DAVEML = {"nd": "1", "deg": "deg", "rad": "rad", "1_rad": "1/rad", "1_deg": "1/deg"}

#: Default absolute tolerance of a check-case output, relative to the largest |value| of its table.
CHECK_RELATIVE_TOLERANCE = 1e-9


def daveml_units(units: str) -> str:
    """Dataset units (``"1"``, ``"deg"``, ``"1/rad"``) spelled as DAVE-ML units (``"nd"``, ...)."""
    units = str(units).strip()
    return _UNITS_TO_DAVEML.get(units, units.replace("/", "_").replace(" ", ""))


def dataset_units(units: str) -> str:
    """DAVE-ML units spelled as the dataset's units (inverse of :func:`daveml_units`)."""
    units = str(units).strip()
    return _UNITS_FROM_DAVEML.get(units, units)


@dataclass
class StaticShot:
    """One DAVE-ML static check case: inputs and expected outputs keyed by ``varID``.

    ``outputs`` maps varID -> (expected value, absolute tolerance); values in the units of the
    variable's definition.
    """

    name: str
    inputs: dict[str, float]
    outputs: dict[str, tuple[float, float]]
    description: str = ""
    units: dict[str, str] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# helpers


def _fmt(values) -> str:
    """Shortest round-trip decimal text of a float array (repr of each double), space separated."""
    return " ".join(repr(float(x)) for x in np.asarray(values, dtype=float).ravel().tolist())


def _var_units(ds: xr.Dataset, name: str) -> str:
    return str(ds[name].attrs.get("units", "1"))


def _clean_text(text: str) -> str:
    return " ".join(str(text).split())


def multilinear(values: np.ndarray, breakpoints: list[np.ndarray], points: np.ndarray) -> np.ndarray:
    """Multilinear interpolation of a gridded table, clamped at the edges (DAVE-ML default).

    ``values`` has shape ``tuple(len(b) for b in breakpoints)``; ``points`` is (n, ndim) in the
    breakpoints' units. Returns (n,). Clamping ("extrapolate=neither") holds the edge value.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    lo = np.array([b[0] for b in breakpoints])
    hi = np.array([b[-1] for b in breakpoints])
    pts = np.clip(pts, lo, hi)
    interp = RegularGridInterpolator(tuple(breakpoints), np.asarray(values, dtype=float), method="linear")
    return interp(pts)


def default_check_points(coords: dict[str, np.ndarray], n_points: int = 3) -> list[dict[str, float]]:
    """Off-grid check inputs strictly inside the table: each input at a fraction of a cell.

    Point j puts input d in cell ``(j + d) mod (n_d - 1)`` at fraction ``0.3 + 0.4 j/(n-1)``
    of the way through it (never on a breakpoint), so the points differ in every input.
    """
    points = []
    for j in range(n_points):
        frac = 0.3 + (0.4 * j / (n_points - 1) if n_points > 1 else 0.2)
        point = {}
        for d, (name, bp) in enumerate(coords.items()):
            bp = np.asarray(bp, dtype=float)
            cell = (j + d) % (len(bp) - 1)
            point[name] = float(bp[cell] + frac * (bp[cell + 1] - bp[cell]))
        points.append(point)
    return points


def table_dims(ds: xr.Dataset, variables) -> list[str]:
    """The dims of the tables ``variables``, in order of first appearance."""
    dims: list[str] = []
    for v in variables:
        for d in ds[v].dims:
            if d not in dims:
                dims.append(str(d))
    return dims


def squeeze_singletons(ds: xr.Dataset, variables) -> tuple[xr.Dataset, dict[str, tuple[float, str]]]:
    """Drop the table dims that have a single breakpoint (a table needs two).

    Returns the dataset without them and ``{dim: (held value, units)}``.
    """
    held = {
        d: (float(ds[d].values[0]), str(ds[d].attrs.get("units", "1")))
        for d in table_dims(ds, variables)
        if ds.sizes[d] == 1
    }
    if held:
        ds = ds.isel(dict.fromkeys(held, 0), drop=True)
    return ds, held


def check_tables(ds: xr.Dataset, variables, what: str = "DAVE-ML") -> None:
    """InputError unless every table has >= 2 finite, strictly increasing breakpoints per dim
    and finite values (naming the first bad grid point)."""
    for dim in table_dims(ds, variables):
        bp = np.asarray(ds[dim].values, dtype=float)
        if bp.size < 2 or not np.all(np.isfinite(bp)) or not np.all(np.diff(bp) > 0):
            raise InputError(
                f"{what} breakpoints of {dim!r} must be at least 2 finite, strictly increasing values, "
                f"got {bp.tolist()}"
            )
    for v in variables:
        arr = np.asarray(ds[v].values, dtype=float)
        if not np.all(np.isfinite(arr)):
            idx = np.unravel_index(np.flatnonzero(~np.isfinite(arr))[0], arr.shape)
            where = ", ".join(f"{d}={float(ds[d].values[i])!r}" for d, i in zip(ds[v].dims, idx, strict=True))
            raise InputError(f"{what}: table {v!r} has a non-finite value at {where}")


# --------------------------------------------------------------------------------------------
# writer


def check_inputs(
    ds: xr.Dataset, variables, check_points: list[dict[str, float]] | None = None, n_check_points: int = 3
) -> tuple[list[dict[str, float]], dict[str, tuple[float, str]]]:
    """The check inputs of the DAVE-ML file of the tables ``variables`` and the held inputs.

    Returns ``(points, held)``: ``points`` one dict table input -> value (dataset units) per
    check case, ``check_points`` validated (InputError for a missing input or a value outside the
    table) or :func:`default_check_points`; ``held`` the single-valued dims
    (:func:`squeeze_singletons`). A caller that quotes reference values in the check cases
    (``reference_values`` of :func:`daveml_document`) evaluates them at ``{**held, **point}``.
    """
    ds, held = squeeze_singletons(ds[list(variables)].assign_attrs(ds.attrs), variables)
    check_tables(ds, variables)
    inputs = table_dims(ds, variables)
    if not inputs:
        raise InputError(
            "a DAVE-ML export needs at least one grid axis with two or more values (a gridded table needs "
            f"breakpoints); every axis of this grid has one: {', '.join(f'{d} = {v!r}' for d, (v, _) in held.items())}"
        )
    coords = {d: np.asarray(ds[d].values, dtype=float) for d in inputs}
    if check_points is None:
        check_points = default_check_points(coords, n_check_points)
    for k, point in enumerate(check_points):
        missing = [d for d in inputs if d not in point]
        if missing:
            raise InputError(f"check point {k} lacks input(s) {missing}")
        for d in inputs:
            if not coords[d][0] <= point[d] <= coords[d][-1]:
                raise InputError(
                    f"check point {k}: {d}={point[d]!r} is outside the table "
                    f"[{coords[d][0]!r}, {coords[d][-1]!r}] (consumers clamp at the edges)"
                )
    return list(check_points), held


def daveml_document(
    ds: xr.Dataset,
    variables: list[str],
    *,
    reference_values: dict[str, np.ndarray] | None = None,
    check_points: list[dict[str, float]] | None = None,
    n_check_points: int = 3,
    author: str = "hsv_jsbsim",
    organisation: str = "hsv_jsbsim developers",
    creation_date: str | None = None,
) -> str:
    """The DAVE-ML 2.0 text of the gridded tables ``variables`` of the aero database ``ds``.

    Parameters
    ----------
    ds : the aero database (schema of :mod:`hsv_jsbsim.aero.database`); every variable in
        ``variables`` is a table over grid dims (mach, alpha, beta, deflections...).
    reference_values : optional name -> values at the check points (one per point, in order):
        the facet-flow code's own coefficients there (:func:`hsv_jsbsim.aero.export.write_daveml`
        computes them), quoted in the shots' descriptions beside the table values.
    check_points : check inputs as dicts dim -> value (dataset units); default
        :func:`default_check_points` (off-grid, inside the table); see :func:`check_inputs`.
    """
    check_points, held = check_inputs(ds, variables, check_points, n_check_points)
    ds, _ = squeeze_singletons(ds[list(variables)].assign_attrs(ds.attrs), variables)
    inputs = table_dims(ds, variables)
    coords = {d: np.asarray(ds[d].values, dtype=float) for d in inputs}
    creation_date = creation_date or _dt.date.today().isoformat()
    expected = {
        v: multilinear(
            ds[v].values,
            [coords[str(d)] for d in ds[v].dims],
            np.array([[p[str(d)] for d in ds[v].dims] for p in check_points]),
        )
        for v in variables
    }

    root = ET.Element("DAVEfunc", {"xmlns": DAVEML_NS})
    _file_header(root, ds, variables, held, author, organisation, creation_date, reference_values is not None)
    names = _variable_defs(root, ds, inputs, variables)
    _breakpoint_defs(root, ds, inputs, coords, names)
    _gridded_tables(root, ds, variables)
    _functions(root, ds, variables, coords, names)
    _check_data(root, ds, inputs, variables, names, check_points, expected, reference_values)

    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<!DOCTYPE DAVEfunc PUBLIC "{DTD_PUBLIC_ID}"\n  "{DTD_SYSTEM_ID}">\n'
        f"{body}\n"
    )


def _variable_defs(root, ds, inputs, variables) -> dict[str, str]:
    """``variableDef`` of every input then every output; returns varID -> DAVE-ML name."""
    names = {}
    for d in inputs:
        names[d] = AIAA_NAMES.get(d, d)
        units = daveml_units(ds[d].attrs.get("units", "1"))
        var = ET.SubElement(root, "variableDef", {"name": names[d], "varID": d, "units": units})
        desc = ds[d].attrs.get("long_name", d)
        if d in CHANNELS:
            desc += "; sign as in the vehicle's channel mixing (surface deflection = gain x channel)"
        ET.SubElement(var, "description").text = _clean_text(desc)
        ET.SubElement(var, "isInput")
        if d in STANDARD_AIAA:
            ET.SubElement(var, "isStdAIAA")
    for v in variables:
        names[v] = AIAA_NAMES.get(v, v)
        attrs = {"name": names[v], "varID": v, "units": daveml_units(_var_units(ds, v))}
        if v in BODY_COEFFICIENTS:
            attrs["axisSystem"] = "body"
        var = ET.SubElement(root, "variableDef", attrs)
        ET.SubElement(var, "description").text = _clean_text(ds[v].attrs.get("long_name", v))
        ET.SubElement(var, "isOutput")
        if v in STANDARD_AIAA:
            ET.SubElement(var, "isStdAIAA")
    return names


def _breakpoint_defs(root, ds, inputs, coords, names) -> None:
    for d in inputs:
        bp = ET.SubElement(
            root,
            "breakpointDef",
            {"name": f"{d} breakpoints", "bpID": f"{d}_bp", "units": daveml_units(ds[d].attrs.get("units", "1"))},
        )
        ET.SubElement(bp, "description").text = f"Breakpoints of {names[d]} ({d})"
        ET.SubElement(bp, "bpVals").text = _fmt(coords[d])


def _gridded_tables(root, ds, variables) -> None:
    for v in variables:
        gt = ET.SubElement(
            root,
            "griddedTableDef",
            {"name": f"{v} table", "gtID": f"{v}_table", "units": daveml_units(_var_units(ds, v))},
        )
        dims = list(ds[v].dims)
        ET.SubElement(
            gt, "description"
        ).text = f"{v} over ({', '.join(dims)}); values with the last breakpoint varying fastest"
        refs = ET.SubElement(gt, "breakpointRefs")
        for d in dims:
            ET.SubElement(refs, "bpRef", {"bpID": f"{d}_bp"})
        ET.SubElement(gt, "dataTable").text = _fmt(np.ascontiguousarray(ds[v].values))


def _functions(root, ds, variables, coords, names) -> None:
    for v in variables:
        fn = ET.SubElement(root, "function", {"name": f"{v}_function"})
        ET.SubElement(fn, "description").text = f"{names[v]} by multilinear interpolation of {v}_table"
        for d in ds[v].dims:
            ET.SubElement(
                fn,
                "independentVarRef",
                {
                    "varID": d,
                    "min": repr(float(coords[d][0])),
                    "max": repr(float(coords[d][-1])),
                    "extrapolate": "neither",
                    "interpolate": "linear",
                },
            )
        ET.SubElement(fn, "dependentVarRef", {"varID": v})
        defn = ET.SubElement(fn, "functionDefn", {"name": f"{v}_defn"})
        ET.SubElement(defn, "griddedTableRef", {"gtID": f"{v}_table"})


def _check_data(root, ds, inputs, variables, names, check_points, expected, reference_values) -> None:
    """``checkData``: one static shot per check point, expected outputs = the tables' multilinear
    interpolation, tolerance relative to each table's largest |value|."""
    tolerance = {v: float(max(CHECK_RELATIVE_TOLERANCE * np.max(np.abs(ds[v].values)), 1e-15)) for v in variables}
    check = ET.SubElement(root, "checkData")
    for k, point in enumerate(check_points):
        shot = ET.SubElement(check, "staticShot", {"name": f"off-grid point {k + 1}"})
        text = (
            "Expected outputs are the multilinear interpolation of this file's tables at the inputs "
            "(what a conforming DAVE-ML consumer computes); each tol is "
            f"{CHECK_RELATIVE_TOLERANCE:g} times the largest |value| of the output's table."
        )
        if reference_values is not None:
            parts = []
            for v, vals in reference_values.items():
                parts.append(f"{v}={float(vals[k])!r} (table - facet flow = {expected[v][k] - vals[k]:.3e})")
            text += (
                " The facet-flow code (hsv_jsbsim.aero.database.build) computed directly at these inputs gives "
                + "; ".join(parts)
                + "; the differences are the tables' interpolation error."
            )
        ET.SubElement(shot, "description").text = text
        cin = ET.SubElement(shot, "checkInputs")
        for d in inputs:
            sig = ET.SubElement(cin, "signal")
            ET.SubElement(sig, "signalName").text = names[d]
            ET.SubElement(sig, "signalUnits").text = daveml_units(ds[d].attrs.get("units", "1"))
            ET.SubElement(sig, "signalValue").text = repr(float(point[d]))
        cout = ET.SubElement(shot, "checkOutputs")
        for v in variables:
            sig = ET.SubElement(cout, "signal")
            ET.SubElement(sig, "signalName").text = names[v]
            ET.SubElement(sig, "signalUnits").text = daveml_units(_var_units(ds, v))
            ET.SubElement(sig, "signalValue").text = repr(float(expected[v][k]))
            ET.SubElement(sig, "tol").text = repr(tolerance[v])


def _file_header(root, ds, variables, held, author, organisation, creation_date, with_facetflow):
    header = ET.SubElement(
        root, "fileHeader", {"name": f"hsv_jsbsim aero database: {ds.attrs.get('vehicle', 'vehicle')}"}
    )
    ET.SubElement(header, "author", {"name": author, "org": organisation})
    ET.SubElement(header, "creationDate", {"date": creation_date})
    ET.SubElement(header, "fileVersion").text = f"hsv_jsbsim {ds.attrs.get('hsv_jsbsim_version', __version__)}"
    a = ds.attrs
    desc = (
        f"Aerodynamic coefficient tables of the vehicle {a.get('vehicle', '?')!s} from facet-flow "
        f"theory (method: {a.get('method', '?')}; oblique shock / Prandtl-Meyer per facet, "
        f"gamma = {a.get('gamma', '?')}), altitude {a.get('altitude_m', '?')} m. Body axes x forward, "
        "y right, z down; CX, CY, CZ force coefficients on S_ref; Cl, Cn on S_ref*b_ref; Cm on "
        f"S_ref*c_ref; moments about the CG. S_ref = {a.get('s_ref_m2', '?')} m2, b_ref = "
        f"{a.get('b_ref_m', '?')} m, c_ref = {a.get('c_ref_m', '?')} m, CG = {a.get('cg_m', '?')} m "
        "(body axes). Damping derivatives are per radian of the non-dimensional rates p b_ref/2V, "
        "q c_ref/2V, r b_ref/2V. Tables interpolate multilinearly and hold their edge values. "
        "Reference values of the check cases: the expected outputs are the multilinear interpolation "
        "of these tables at off-grid inputs"
        + (
            ", and each shot's description quotes the facet-flow code's own values at the same inputs."
            if with_facetflow
            else "."
        )
    )
    if held:
        desc += (
            " Inputs held fixed (a single value on the grid, so not a table dimension): "
            + ", ".join(f"{d} = {v!r} {u if u != '1' else ''}".strip() for d, (v, u) in held.items())
            + "."
        )
    ET.SubElement(header, "description").text = desc
    ref = ET.SubElement(
        header,
        "reference",
        {
            "refID": "WeiHuang",
            "author": "Qingkai Wei and Xun Huang",
            "title": "Lateral Stability Analysis of Hypersonic Vehicle under Pressure Fluctuation by "
            "Solving Mathieu Differential Equation",
            "date": "undated (the note's own copy gives no year)",
        },
    )
    ET.SubElement(ref, "description").text = (
        "Peking University note whose facet-flow vehicle model and lateral-stability analysis "
        "hsv_jsbsim reproduces and extends."
    )
    mod = ET.SubElement(header, "modificationRecord", {"modID": "A", "date": creation_date, "refID": "WeiHuang"})
    ET.SubElement(mod, "author", {"name": author, "org": organisation})
    ET.SubElement(mod, "description").text = (
        f"Generated by hsv_jsbsim {__version__} (hsv export --format daveml) from the aero database "
        f"of {a.get('vehicle', '?')}: tables {', '.join(variables)}."
    )


# --------------------------------------------------------------------------------------------
# reader


def _strip(tag: str) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _children(elem, name):
    return [c for c in elem if _strip(c.tag) == name]


def _child(elem, name):
    for c in elem:
        if _strip(c.tag) == name:
            return c
    return None


def _numbers(text: str | None, what: str) -> np.ndarray:

    # DAVE-ML allows comma or white-space separation; XML comments were already dropped by the parser
    tokens = [t for t in re.split(r"[\s,]+", text or "") if t]
    try:
        return np.array([float(t) for t in tokens], dtype=float)
    except ValueError as exc:
        raise InputError(f"DAVE-ML {what}: not a list of numbers ({exc})") from None


def _parse(path) -> ET.Element:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"DAVE-ML file {str(path)!r} does not exist")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"DAVE-ML file {str(path)!r} is not well-formed XML: {exc}") from None
    if _strip(root.tag) != "DAVEfunc":
        raise InputError(f"{str(path)!r} is not a DAVE-ML file (root element {_strip(root.tag)!r}, expected DAVEfunc)")
    return root


def read_daveml(path) -> xr.Dataset:
    """Read the gridded tables of a DAVE-ML 2.0 file into an :class:`xarray.Dataset`.

    One data variable per ``function`` with a gridded table (named by its output ``varID``),
    dims named by the input ``varID``s matched to the table's ``bpRef``s by position, values
    reshaped with the last breakpoint varying fastest. Coordinates and variables carry
    ``units`` (dataset spelling: ``"1"``, ``"deg"``, ``"1/rad"``) and ``long_name`` (the
    variable's description), plus ``daveml_name`` (the variableDef's ``name``). If one input is
    used with breakpoint sets of different values, its dims are named ``<varID>__<bpID>``.
    Functions defined by ungridded tables and variables defined by MathML calculations are not
    tables and are listed in the attribute ``not_read``.
    """
    root = _parse(path)
    variables = {}
    for vd in _children(root, "variableDef"):
        desc = _child(vd, "description")
        variables[vd.get("varID")] = {
            "name": vd.get("name"),
            "units": vd.get("units", ""),
            "description": _clean_text(desc.text) if desc is not None and desc.text else vd.get("name"),
            "calculation": _child(vd, "calculation") is not None,
        }
    breakpoints = {}
    for bd in _children(root, "breakpointDef"):
        vals = _numbers(_child(bd, "bpVals").text, f"breakpointDef {bd.get('bpID')!r}")
        if vals.size < 1 or not np.all(np.diff(vals) > 0):
            raise InputError(f"DAVE-ML breakpointDef {bd.get('bpID')!r} is not strictly increasing")
        breakpoints[bd.get("bpID")] = vals
    tables = {gt.get("gtID"): gt for gt in _children(root, "griddedTableDef")}

    # first pass: which breakpoint set each input uses, to name the dims
    specs = []
    not_read = []
    for fn in _children(root, "function"):
        dep = _child(fn, "dependentVarRef")
        ivrefs = _children(fn, "independentVarRef")
        defn = _child(fn, "functionDefn")
        if dep is None or defn is None:  # simple form independentVarPts / dependentVarPts
            ivpts = _children(fn, "independentVarPts")
            dvpts = _child(fn, "dependentVarPts")
            if dvpts is None:
                not_read.append(fn.get("name"))
                continue
            in_ids = [iv.get("varID") for iv in ivpts]
            bps = [_numbers(iv.text, f"independentVarPts of {fn.get('name')!r}") for iv in ivpts]
            specs.append(
                (
                    dvpts.get("varID"),
                    in_ids,
                    [f"{fn.get('name')}:{i}" for i in range(len(bps))],
                    bps,
                    _numbers(dvpts.text, f"dependentVarPts of {fn.get('name')!r}"),
                )
            )
            continue
        table = _child(defn, "griddedTableDef")
        if table is None:
            table = _child(defn, "griddedTable")
        ref = _child(defn, "griddedTableRef")
        if table is None and ref is not None:
            table = tables.get(ref.get("gtID"))
            if table is None:
                raise InputError(f"DAVE-ML function {fn.get('name')!r} refers to a missing table {ref.get('gtID')!r}")
        if table is None:
            not_read.append(fn.get("name"))
            continue
        bp_ids = [b.get("bpID") for b in _children(_child(table, "breakpointRefs"), "bpRef")]
        in_ids = [iv.get("varID") for iv in ivrefs]
        if len(bp_ids) != len(in_ids):
            raise InputError(
                f"DAVE-ML function {fn.get('name')!r}: {len(in_ids)} inputs but its table has "
                f"{len(bp_ids)} breakpoint sets"
            )
        missing = [b for b in bp_ids if b not in breakpoints]
        if missing:
            raise InputError(f"DAVE-ML function {fn.get('name')!r} uses undefined breakpoints {missing}")
        data = _numbers(_child(table, "dataTable").text, f"dataTable of {fn.get('name')!r}")
        specs.append((dep.get("varID"), in_ids, bp_ids, [breakpoints[b] for b in bp_ids], data))

    # an input used with one set of breakpoint values (under any bpID) names its dim by its varID
    uses: dict[str, set] = {}
    for _, in_ids, _, bps, _ in specs:
        for i, vals in zip(in_ids, bps, strict=True):
            uses.setdefault(i, set()).add(tuple(vals.tolist()))

    data_vars: dict[str, tuple] = {}
    coords: dict[str, tuple] = {}
    for out_id, in_ids, bp_ids, bps, data in specs:
        shape = tuple(len(b) for b in bps)
        if data.size != int(np.prod(shape)):
            raise InputError(
                f"DAVE-ML table of {out_id!r} has {data.size} values, expected {int(np.prod(shape))} "
                f"(the product of the breakpoint counts {shape})"
            )
        dims = []
        for i, b, vals in zip(in_ids, bp_ids, bps, strict=True):
            dim = i if len(uses[i]) == 1 else f"{i}__{b}".replace(":", "_").replace(" ", "_")
            dims.append(dim)
            info = variables.get(i, {"name": i, "units": "", "description": i})
            if dim in coords and not np.array_equal(coords[dim][1], vals):
                raise InputError(f"DAVE-ML input {i!r} has conflicting breakpoints")
            coords[dim] = (
                dim,
                vals,
                {"units": dataset_units(info["units"]), "long_name": info["description"], "daveml_name": info["name"]},
            )
        info = variables.get(out_id, {"name": out_id, "units": "", "description": out_id})
        data_vars[out_id] = (
            dims,
            data.reshape(shape),
            {"units": dataset_units(info["units"]), "long_name": info["description"], "daveml_name": info["name"]},
        )
    not_read += [v for v, info in variables.items() if info["calculation"]]
    header = _child(root, "fileHeader")
    attrs: dict[str, object] = {"daveml_file": str(path)}
    if header is not None:
        attrs["daveml_header_name"] = header.get("name", "")
        desc = _child(header, "description")
        if desc is not None and desc.text:
            attrs["description"] = _clean_text(desc.text)
    if not_read:
        attrs["not_read"] = list(not_read)
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def read_daveml_checkcases(path) -> list[StaticShot]:
    """The static check cases of a DAVE-ML file, signals resolved to ``varID`` values.

    A signal given by ``signalName`` is matched to the variableDef with that ``name`` (or, failing
    that, that ``varID``), as consumers do; ``signalUnits`` must equal the variable's units.
    """
    root = _parse(path)
    by_name: dict[str, str] = {}
    units: dict[str, str] = {}
    for vd in _children(root, "variableDef"):
        var_id = vd.get("varID")
        if var_id is None:  # required by the DTD
            raise InputError(f"{path}: a variableDef has no varID")
        by_name.setdefault(vd.get("name", var_id), var_id)
        units[var_id] = vd.get("units", "")
    shots: list[StaticShot] = []
    check = _child(root, "checkData")
    if check is None:
        return shots

    def resolve(sig):
        name_el = _child(sig, "signalName")
        if name_el is not None:
            name = (name_el.text or "").strip()
            vid = by_name.get(name, name if name in units else None)
            if vid is None:
                raise InputError(f"DAVE-ML check-case signal {name!r} names no variableDef")
            given = (_child(sig, "signalUnits").text or "").strip()
            if given != units[vid]:
                raise InputError(f"DAVE-ML check-case signal {name!r} has units {given!r}, variable has {units[vid]!r}")
        else:
            id_el = _child(sig, "varID")
            if id_el is None:
                id_el = _child(sig, "signalID")
            vid = (id_el.text or "").strip()
            if vid not in units:
                raise InputError(f"DAVE-ML check-case signal {vid!r} names no variableDef")
        value = float(_child(sig, "signalValue").text)
        tol_el = _child(sig, "tol")
        return vid, value, (float(tol_el.text) if tol_el is not None else 0.0)

    for shot in _children(check, "staticShot"):
        desc = _child(shot, "description")
        inputs = {}
        outputs = {}
        cin = _child(shot, "checkInputs")
        for sig in _children(cin, "signal") if cin is not None else []:
            vid, value, _ = resolve(sig)
            inputs[vid] = value
        for sig in _children(_child(shot, "checkOutputs"), "signal"):
            vid, value, tol = resolve(sig)
            outputs[vid] = (value, tol)
        shots.append(
            StaticShot(
                shot.get("name"),
                inputs,
                outputs,
                _clean_text(desc.text) if desc is not None and desc.text else "",
                dict(units),
            )
        )
    return shots


def evaluate_tables(tables: xr.Dataset, inputs: dict[str, float]) -> dict[str, float]:
    """Evaluate every table of ``tables`` (from :func:`read_daveml`) at ``inputs`` (varID -> value).

    Multilinear interpolation, inputs clamped to the breakpoint range (DAVE-ML ``extrapolate``
    default "neither").
    """
    out: dict[str, float] = {}
    for v in tables.data_vars:
        dims = [str(d) for d in tables[v].dims]
        missing = [d.split("__")[0] for d in dims if d.split("__")[0] not in inputs]
        if missing:
            raise InputError(f"evaluating {v!r} needs input(s) {missing}")
        point = np.array([[inputs[d.split("__")[0]] for d in dims]])
        out[str(v)] = float(multilinear(tables[v].values, [tables[d].values for d in dims], point)[0])
    return out


def verify_checkcases(path) -> list[dict]:
    """Evaluate a DAVE-ML file's check cases through :func:`read_daveml`; one row per output.

    Rows: ``shot``, ``output``, ``expected``, ``computed``, ``tol``, ``ok`` (|computed -
    expected| <= tol).
    """
    tables = read_daveml(path)
    rows = []
    for shot in read_daveml_checkcases(path):
        computed = evaluate_tables(tables[[v for v in shot.outputs if v in tables]], shot.inputs)
        for v, (expected, tol) in shot.outputs.items():
            got = computed.get(v, float("nan"))
            rows.append(
                {
                    "shot": shot.name,
                    "output": v,
                    "expected": expected,
                    "computed": got,
                    "tol": tol,
                    "ok": bool(abs(got - expected) <= tol),
                }
            )
    return rows
