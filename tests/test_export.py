"""Exports of the aero database: CSV, DAVE-ML 2.0, NetCDF, MATLAB .mat, JSBSim <aerodynamics>.

Every format is read back by something other than its writer where one exists: Python's csv
module, the netCDF4 library, scipy.io.loadmat, lxml against the DAVE-ML DTD (through the XML
catalog in ../shared/reference/daveml), a hand-written multilinear interpolation, and JSBSim
itself (a minimal aircraft written here, with the exported section pasted in).
"""

from __future__ import annotations

import csv
import itertools
import json
import os
import re
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hsv_jsbsim import cli
from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import export as vexport
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io import export
from hsv_jsbsim.vehicle import geometry
from jsbsim_minimal import write_minimal_aircraft

REPO_ROOT = Path(__file__).resolve().parents[1]
DAVEML_DIR = REPO_ROOT.parent / "shared" / "reference" / "daveml"
NS = {"d": "http://daveml.org/2010/DAVEML"}


# --------------------------------------------------------------------------------------------
# fixtures: real databases from the facet-flow code on small grids


@pytest.fixture(scope="module")
def vehicle():
    return geometry.default_vehicle()


@pytest.fixture(scope="module")
def db(vehicle):
    """The shipped small export grid: (mach, alpha, beta, rudder), 3 x 3 x 3 x 3."""
    return vexport.load_grid(vexport.SMALL_GRID).build(vehicle)


@pytest.fixture(scope="module")
def db6(vehicle):
    """Six table dims (more than JSBSim's named lookups): mach, alpha, beta and all channels."""
    return aerodb.build(
        vehicle,
        mach=[8.0, 10.0, 12.0],
        alpha_deg=[-3.0, 0.0, 3.0],
        beta_deg=[-2.0, 0.0, 2.0],
        elevator=[-5.0, 5.0],
        aileron=[-4.0, 0.0, 4.0],
        rudder=[-6.0, 6.0],
    )


def tables(ds):
    return export.table_variables(ds)


def hand_multilinear(values, breakpoints, point):
    """Textbook multilinear interpolation: sum over the 2^n cell corners of product weights."""
    idx, frac = [], []
    for bp, x in zip(breakpoints, point, strict=True):
        x = min(max(x, bp[0]), bp[-1])
        i = min(max(int(np.searchsorted(bp, x, side="right")) - 1, 0), len(bp) - 2)
        idx.append(i)
        frac.append((x - bp[i]) / (bp[i + 1] - bp[i]))
    total = 0.0
    for corner in itertools.product((0, 1), repeat=len(breakpoints)):
        w = 1.0
        for c, f in zip(corner, frac, strict=True):
            w *= f if c else 1.0 - f
        total += w * values[tuple(i + c for i, c in zip(idx, corner, strict=True))]
    return total


def test_tables_are_the_gridded_variables(db):
    names = tables(db)
    assert names[:8] == ["CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"]
    assert "Cl_p" in names and "Cn_beta_per_deg" in names
    assert "cp" not in names and "prms_over_qbar" not in names


# --------------------------------------------------------------------------------------------
# CSV


def test_csv_round_trip_is_exact(db, tmp_path):
    path = export.write_csv(db, tmp_path / "aero.csv")
    back = export.read_csv(path)
    for v in tables(db):
        assert back[v].dims == db[v].dims
        np.testing.assert_array_equal(back[v].values, db[v].values, err_msg=v)
        assert back[v].attrs["units"] == db[v].attrs["units"]
    for d in db["CX"].dims:
        np.testing.assert_array_equal(back[d].values, db[d].values)
        assert back[d].attrs["units"] == db[d].attrs["units"]


def test_csv_is_tidy_long_with_units_in_the_header(db, tmp_path):
    path = export.write_csv(db, tmp_path / "aero.csv")
    text = path.read_text()
    assert not any(line.startswith("#") for line in text.splitlines())  # header row and data only
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert header[:4] == ["mach", "alpha_deg", "beta_deg", "rudder_deg"]
    assert header[4:12] == ["CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"]
    assert "CY_beta_per_rad" in header and "Cm_q_per_rad" in header and "CY_beta_per_deg" in header
    assert len(body) == db["CX"].size  # one row per grid point
    assert all(len(r) == len(header) for r in body)
    # read with the standard library: row k is grid point k in C order (the last dim fastest)
    shape = db["CX"].shape
    for k in (0, 1, 5, len(body) - 1):
        i = np.unravel_index(k, shape)
        row = dict(zip(header, body[k], strict=True))
        assert float(row["mach"]) == db["mach"].values[i[0]]
        assert float(row["rudder_deg"]) == db["rudder"].values[i[3]]
        assert float(row["Cn"]) == db["Cn"].values[i]
        assert float(row["Cl_p_per_rad"]) == db["Cl_p"].values[i[:3]]  # damping: over (mach, alpha, beta)
        assert float(row["Cn_beta_per_deg"]) == db["Cn_beta_per_deg"].values[i]


def test_pandas_reads_the_csv_with_no_options_and_its_values_equal_the_netcdf(db, tmp_path):
    """Issue 15's Done-when: pandas.read_csv(path), nothing else; the NetCDF export read by netCDF4."""
    import netCDF4
    import pandas as pd

    csv_path = export.write_csv(db, tmp_path / "aero.csv")
    nc_path = export.write_netcdf(db, tmp_path / "aero.nc")
    frame = pd.read_csv(csv_path)
    assert len(frame) == db["CX"].size
    nc_name = {"Cl": "Cl_roll", "CL": "CL_lift"}  # the CF file's names for the case clash
    shape = db["CX"].shape
    exact = int(pd.__version__.split(".")[0]) >= 3  # pandas 2's default float parser may miss by 1 ulp
    with netCDF4.Dataset(nc_path) as nc:
        for d, col in zip(db["CX"].dims, frame.columns[:4], strict=True):
            grid = np.asarray(nc.variables[d][:])
            expected = grid[np.unravel_index(np.arange(len(frame)), shape)[db["CX"].dims.index(d)]]
            np.testing.assert_array_equal(frame[col].to_numpy(), expected, err_msg=col)
        for v in tables(db):
            col = f"{v}_per_rad" if db[v].attrs["units"] == "1/rad" else v
            values = np.asarray(nc.variables[nc_name.get(v, v)][:])
            values = np.broadcast_to(values.reshape(values.shape + (1,) * (len(shape) - values.ndim)), shape).ravel()
            if exact:
                np.testing.assert_array_equal(frame[col].to_numpy(), values, err_msg=v)
            else:
                np.testing.assert_array_max_ulp(frame[col].to_numpy(), values, maxulp=1)


def test_csvw_sidecar_describes_every_column_in_order(db, tmp_path):
    path = export.write_csv(db, tmp_path / "aero.csv")
    meta_path = tmp_path / "aero.csv-metadata.json"
    assert export.csv_metadata_path(path) == meta_path
    meta = json.loads(meta_path.read_text())
    assert meta["@context"] == "http://www.w3.org/ns/csvw"
    assert meta["url"] == "aero.csv"
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    columns = meta["tableSchema"]["columns"]
    assert [c["name"] for c in columns] == header
    assert meta["tableSchema"]["primaryKey"] == header[:4]
    by_name = {c["name"]: c for c in columns}
    assert by_name["alpha_deg"]["schema:unitText"] == "deg"
    assert by_name["Cl_p_per_rad"]["schema:unitText"] == "1/rad"
    assert by_name["Cn_beta_per_deg"]["schema:unitText"] == "1/deg"
    assert by_name["Cm"]["dc:description"] == db["Cm"].attrs["long_name"]
    for c in columns:
        assert c["titles"] == c["name"] and c["datatype"] == "double" and c["dc:description"], c["name"]
    notes = {n["schema:name"]: n.get("schema:value") for n in meta["notes"]}
    assert notes["s_ref_m2"] == db.attrs["s_ref_m2"]
    assert notes["cg_m"] == {"@list": list(db.attrs["cg_m"])}


def test_an_independent_csvw_processor_validates_and_reads_the_export(db, tmp_path):
    """The csvw library (cldf/csvw, a CSVW implementation) validates the pair and types the cells."""
    csvw = pytest.importorskip("csvw", reason="the csvw library is not installed (pip install csvw)")
    path = export.write_csv(db, tmp_path / "aero.csv")
    assert csvw.CSVW(str(export.csv_metadata_path(path)), validate=True).is_valid
    table = csvw.Table.from_file(export.csv_metadata_path(path))
    rows = list(table.iterdicts(strict=True))
    assert len(rows) == db["CX"].size
    np.testing.assert_array_equal([r["Cn"] for r in rows], db["Cn"].values.ravel())
    # and it does check: a sidecar naming a column the CSV lacks is refused
    meta = json.loads(export.csv_metadata_path(path).read_text())
    meta["tableSchema"]["columns"][5].update(name="CYY", titles="CYY")
    export.csv_metadata_path(path).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="CYY"):
        list(csvw.Table.from_file(export.csv_metadata_path(path)).iterdicts(strict=True))


def test_csv_without_its_sidecar_reads_as_a_grid_over_the_leading_columns(db, tmp_path):
    path = export.write_csv(db, tmp_path / "aero.csv")
    export.csv_metadata_path(path).unlink()
    back = export.read_csv(path)
    assert "without its CSVW metadata" in back.attrs["note"]
    assert back["Cn"].dims == db["Cn"].dims
    np.testing.assert_array_equal(back["Cn"].values, db["Cn"].values)
    np.testing.assert_array_equal(back["alpha"].values, db["alpha"].values)
    assert back["alpha"].attrs["units"] == "deg" and back["Cl_p_per_rad"].attrs["units"] == "1/rad"
    # damping derivatives: over every grid dim, repeated along the rudder
    np.testing.assert_array_equal(back["Cl_p_per_rad"].isel(rudder=2).values, db["Cl_p"].values)
    (tmp_path / "flat.csv").write_text("x,y\n1.0,2.0\n")
    with pytest.raises(InputError, match=r"no CSVW metadata.*flat table"):
        export.read_csv(tmp_path / "flat.csv")


def test_csv_header_that_disagrees_with_its_sidecar_is_refused(db, tmp_path):
    path = export.write_csv(db, tmp_path / "aero.csv")
    meta = json.loads(export.csv_metadata_path(path).read_text())
    meta["tableSchema"]["columns"][4], meta["tableSchema"]["columns"][5] = (
        meta["tableSchema"]["columns"][5],
        meta["tableSchema"]["columns"][4],
    )
    export.csv_metadata_path(path).write_text(json.dumps(meta))
    with pytest.raises(InputError, match="does not match the columns of its CSVW metadata"):
        export.read_csv(path)
    export.csv_metadata_path(path).write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        export.read_csv(path)


# --------------------------------------------------------------------------------------------
# NetCDF


def test_netcdf_round_trip_and_cf_attributes(db, tmp_path):
    import netCDF4

    path = export.write_netcdf(db, tmp_path / "aero.nc")
    back = export.read_netcdf(path)
    for v in db.data_vars:  # everything, per-facet variables included
        np.testing.assert_array_equal(back[v].values, db[v].values, err_msg=v)
        assert back[v].attrs["units"] == db[v].attrs["units"]
    # the netCDF4 library's own view: CF units and long_name on every numeric variable
    with netCDF4.Dataset(path) as nc:
        assert nc.Conventions.startswith("CF-")
        for name, var in nc.variables.items():
            if var.dtype == str:
                continue
            assert var.units and var.long_name, name
        assert nc.variables["alpha"].units == "degree"
        assert nc.variables["CY_beta"].units == "radian-1"
        assert nc.variables["CX"].units == "1"
        np.testing.assert_array_equal(nc.variables["Cm"][:].data, db["Cm"].values)


# --------------------------------------------------------------------------------------------
# MATLAB


def test_mat_loads_with_scipy_in_simulink_order(db6, tmp_path):
    from scipy.io import loadmat

    path = export.write_mat(db6, tmp_path / "aero.mat")
    m = loadmat(path)  # scipy's plain reader, not ours
    dims = db6["CX"].dims
    names = {
        "mach": "mach",
        "alpha": "alpha_deg",
        "beta": "beta_deg",
        "elevator": "elevator_deg",
        "aileron": "aileron_deg",
        "rudder": "rudder_deg",
    }
    for d in dims:
        np.testing.assert_array_equal(m[names[d]].ravel(), db6[d].values)
    for v in tables(db6):
        arr = m[v]
        # size(T) = [numel(bp1) numel(bp2) ...]: array dimension n runs along breakpoint n
        assert arr.shape == db6[v].shape, v
        np.testing.assert_array_equal(arr, db6[v].values, err_msg=v)
    # T(i,j,k,...) at (bp1(i), bp2(j), ...), spot-checked at a corner that C/F confusion would swap
    i = (2, 0, 1, 1, 0, 1)
    assert m["Cn"][i] == db6["Cn"].values[i]
    readme = str(m["README"][0])
    assert "n-D Lookup Table" in readme and "breakpoints" in readme
    assert str(m["breakpoints"]["CX"][0, 0][0]) == "mach,alpha_deg,beta_deg,elevator_deg,aileron_deg,rudder_deg"
    assert str(m["breakpoints"]["Cl_p"][0, 0][0]) == "mach,alpha_deg,beta_deg"
    back = export.read_mat(path)
    for v in tables(db6):
        np.testing.assert_array_equal(back[v].values, db6[v].values, err_msg=v)
        assert back[v].dims == db6[v].dims


# --------------------------------------------------------------------------------------------
# DAVE-ML


@pytest.fixture(scope="module")
def dml(db, vehicle, tmp_path_factory):
    return vexport.write_daveml(db, tmp_path_factory.mktemp("dml") / "aero.dml", vehicle=vehicle)


def _validate_with_dtd(path: Path) -> tuple[bool, str]:
    """lxml DTD validation offline, the public/system identifiers resolved by the XML catalog."""
    code = textwrap.dedent(
        """
        import sys
        from lxml import etree
        parser = etree.XMLParser(dtd_validation=True, load_dtd=True, no_network=True, resolve_entities=True)
        try:
            doc = etree.parse(sys.argv[1], parser)
        except etree.XMLSyntaxError as exc:
            print("INVALID", exc); sys.exit(1)
        print("VALID", doc.docinfo.public_id, doc.docinfo.system_url)
        """
    )
    env = {**os.environ, "XML_CATALOG_FILES": str(DAVEML_DIR / "catalog.xml")}
    res = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, env=env, timeout=120)
    return res.returncode == 0, res.stdout + res.stderr


@pytest.mark.skipif(
    not (DAVEML_DIR / "catalog.xml").is_file(),
    reason=f"the DAVE-ML 2.0 DTD and XML catalog are not at {DAVEML_DIR} (../shared/reference/daveml)",
)
def test_daveml_is_valid_against_the_dtd(dml, tmp_path):
    pytest.importorskip("lxml")
    ok, out = _validate_with_dtd(dml)
    assert ok, out
    assert "-//AIAA//DTD for Flight Dynamic Models - Functions 2.0//EN" in out
    # the validation really runs: a header without its author is refused
    broken = tmp_path / "broken.dml"
    broken.write_text(re.sub(r"<author [^>]*/>", "", dml.read_text(), count=1))
    ok, out = _validate_with_dtd(broken)
    assert not ok and "INVALID" in out


def test_daveml_round_trip_is_exact(db, dml):
    back = export.read_daveml(dml)
    for v in tables(db):
        assert back[v].dims == db[v].dims, v
        np.testing.assert_array_equal(back[v].values, db[v].values, err_msg=v)
        assert back[v].attrs["units"] == db[v].attrs["units"], v
    for d in db["CX"].dims:
        np.testing.assert_array_equal(back[d].values, db[d].values)
    assert back["alpha"].attrs["daveml_name"] == "angleOfAttack"
    assert back["CX"].attrs["daveml_name"] == "aeroBodyForceCoefficient_X"


def test_daveml_table_order_is_last_breakpoint_fastest(db, dml):
    root = ET.parse(dml).getroot()
    gt = root.find("d:griddedTableDef[@gtID='Cn_table']", NS)
    refs = [b.get("bpID") for b in gt.find("d:breakpointRefs", NS)]
    assert refs == ["mach_bp", "alpha_bp", "beta_bp", "rudder_bp"]
    data = np.array(gt.find("d:dataTable", NS).text.split(), dtype=float)
    # value k sits at the grid point whose last index changes with every step of k
    assert data[1] == db["Cn"].values[0, 0, 0, 1]
    assert data[3] == db["Cn"].values[0, 0, 1, 0]
    assert data[27] == db["Cn"].values[1, 0, 0, 0]
    np.testing.assert_array_equal(data, db["Cn"].values.ravel(order="C"))


def test_daveml_meets_the_consumer_checklist(dml):
    """The README's list (NASA DAVEtools, simupy-flight) beyond what the DTD can check."""
    text = dml.read_text()
    assert '<!DOCTYPE DAVEfunc PUBLIC "-//AIAA//DTD for Flight Dynamic Models - Functions 2.0//EN"' in text
    root = ET.parse(dml).getroot()
    assert root.tag == "{http://daveml.org/2010/DAVEML}DAVEfunc"
    assert all(
        el.tag.startswith("{http://www.w3.org/1998/Math/MathML}") for el in root.iter() if el.tag.endswith("math")
    )
    header = root.find("d:fileHeader", NS)
    author = header.find("d:author", NS)
    assert author.get("name") and author.get("org")
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", header.find("d:creationDate", NS).get("date"))
    assert header.find("d:reference", NS) is not None and header.find("d:modificationRecord", NS) is not None
    assert "reference values" in header.find("d:description", NS).text.lower()
    variables = {v.get("varID"): v for v in root.findall("d:variableDef", NS)}
    inputs = {k for k, v in variables.items() if v.find("d:isInput", NS) is not None}
    outputs = {k for k, v in variables.items() if v.find("d:isOutput", NS) is not None}
    assert inputs == {"mach", "alpha", "beta", "rudder"}
    assert all(variables[k].get("units") for k in variables)
    bps = {}
    for bp in root.findall("d:breakpointDef", NS):
        vals = np.array(bp.find("d:bpVals", NS).text.split(), dtype=float)
        assert np.all(np.diff(vals) > 0)
        bps[bp.get("bpID")] = vals
    gts = {gt.get("gtID"): gt for gt in root.findall("d:griddedTableDef", NS)}
    fed = set()
    for fn in root.findall("d:function", NS):
        gt = gts[fn.find("d:functionDefn/d:griddedTableRef", NS).get("gtID")]
        refs = [b.get("bpID") for b in gt.find("d:breakpointRefs", NS)]
        ivs = [iv.get("varID") for iv in fn.findall("d:independentVarRef", NS)]
        assert [r.removesuffix("_bp") for r in refs] == ivs  # matched by position
        n = len(gt.find("d:dataTable", NS).text.split())
        assert n == int(np.prod([len(bps[r]) for r in refs]))
        fed.add(fn.find("d:dependentVarRef", NS).get("varID"))
    assert fed == outputs
    by_name = {v.get("name"): k for k, v in variables.items()}
    shots = root.findall("d:checkData/d:staticShot", NS)
    assert len(shots) >= 3
    for shot in shots:
        sig_in = shot.findall("d:checkInputs/d:signal", NS)
        names_in = {by_name[s.findtext("d:signalName", namespaces=NS)] for s in sig_in}
        assert names_in == inputs  # every model input
        for s in sig_in:
            vid = by_name[s.findtext("d:signalName", namespaces=NS)]
            assert s.findtext("d:signalUnits", namespaces=NS) == variables[vid].get("units")
            x = float(s.findtext("d:signalValue", namespaces=NS))
            bp = bps[f"{vid}_bp"]
            assert bp[0] < x < bp[-1] and not np.any(np.isclose(x, bp))  # inside, off the grid
        for s in shot.findall("d:checkOutputs/d:signal", NS):
            vid = by_name[s.findtext("d:signalName", namespaces=NS)]
            assert vid in outputs
            assert s.findtext("d:signalUnits", namespaces=NS) == variables[vid].get("units")
            assert float(s.findtext("d:tol", namespaces=NS)) > 0


def test_daveml_check_cases_evaluate_to_the_stored_values(dml):
    back = export.read_daveml(dml)
    shots = export.read_daveml_checkcases(dml)
    assert len(shots) == 3
    for shot in shots:
        for v, (expected, tol) in shot.outputs.items():
            dims = back[v].dims
            got = hand_multilinear(back[v].values, [back[d].values for d in dims], [shot.inputs[d] for d in dims])
            assert abs(got - expected) <= tol, (shot.name, v, got, expected, tol)
    rows = export.verify_checkcases(dml)
    assert rows and all(r["ok"] for r in rows)


def test_daveml_check_cases_catch_a_transposed_table(dml, tmp_path):
    """A table written in the wrong order is still DTD-valid; its check cases fail."""
    root = ET.parse(dml).getroot()
    gt = root.find("d:griddedTableDef[@gtID='Cn_table']", NS)
    shape = [3, 3, 3, 3]
    good = np.array(gt.find("d:dataTable", NS).text.split(), dtype=float).reshape(shape)
    wrong = " ".join(repr(float(x)) for x in good.ravel(order="F"))
    text = dml.read_text()
    start = text.index("<dataTable>", text.index('gtID="Cn_table"')) + len("<dataTable>")
    end = text.index("</dataTable>", start)
    bad = tmp_path / "transposed.dml"
    bad.write_text(text[:start] + wrong + text[end:])
    failed = {r["output"] for r in export.verify_checkcases(bad) if not r["ok"]}
    assert failed == {"Cn"}


def _quoted(shot, name):
    """The facet-flow value of ``name`` quoted in a check case's description."""
    return float(re.search(rf"\b{name}=([-+0-9.eE]+)", shot.description).group(1))


def test_daveml_quotes_the_facet_flow_values_at_the_check_points(dml, vehicle):
    """The shots' descriptions give the facet-flow code's own values at the check inputs."""
    for shot in export.read_daveml_checkcases(dml):
        p = shot.inputs
        direct = aerodb.build(
            vehicle, mach=[p["mach"]], alpha_deg=[p["alpha"]], beta_deg=[p["beta"]], rudder=[p["rudder"]]
        )
        for c in ("CX", "Cn", "CD"):
            assert _quoted(shot, c) == pytest.approx(float(direct[c].values.ravel()[0]), rel=1e-12, abs=1e-15)


def test_io_daveml_quotes_the_reference_values_it_is_given_and_nothing_without(db, tmp_path):
    """The io layer computes no facet flow: it quotes the caller's reference values verbatim."""
    variables = ["CX", "Cn"]
    points, held = export.check_inputs(db, variables, n_check_points=2)
    assert held == {} and len(points) == 2 and set(points[0]) == {"mach", "alpha", "beta", "rudder"}
    given = {"CX": np.array([0.125, -0.5]), "Cn": np.array([1e-3, 2.5e-4])}
    quoted = export.read_daveml_checkcases(
        export.write_daveml(db, tmp_path / "ref.dml", variables=variables, check_points=points, reference_values=given)
    )
    for k, shot in enumerate(quoted):
        assert {c: _quoted(shot, c) for c in variables} == {c: float(given[c][k]) for c in variables}
        assert shot.inputs == pytest.approx(points[k], rel=0, abs=0)
    plain = export.read_daveml_checkcases(
        export.write_daveml(db, tmp_path / "plain.dml", variables=variables, check_points=points)
    )
    assert all("facet-flow code" not in s.description for s in plain)
    assert [s.outputs for s in plain] == [s.outputs for s in quoted]


def test_daveml_check_values_converge_to_the_facet_flow(vehicle, tmp_path):
    """Tables of a smooth function interpolate it to second order: shrinking the cell 5 times
    around the check points shrinks |table - facet flow| about 25 times."""
    errors = []
    for h in (0.5, 0.1):
        ds = aerodb.build(
            vehicle, mach=[10 - h, 10 + h], alpha_deg=[1 - h, 1 + h], beta_deg=[-1 - h, -1 + h], rudder=[2 - h, 2 + h]
        )
        path = vexport.write_daveml(ds, tmp_path / f"cell_{h}.dml", vehicle=vehicle)
        shots = export.read_daveml_checkcases(path)
        errors.append(np.array([[s.outputs[c][0] - _quoted(s, c) for c in ("CX", "CY", "Cl", "Cn")] for s in shots]))
    coarse, fine = np.abs(errors[0]), np.abs(errors[1])
    assert np.all(fine > 0)
    assert np.all(coarse / fine > 12.0), coarse / fine


def test_read_daveml_reads_other_writers_files(tmp_path):
    """A hand-written file in the style of the DAVE-ML examples: the simple function form
    (independentVarPts / dependentVarPts), a shared-breakpoint table with comma-separated data
    and comments, 2010 namespace; values known by construction."""
    text = """<?xml version="1.0"?>
<DAVEfunc xmlns="http://daveml.org/2010/DAVEML">
  <fileHeader><author name="A. Nonymous" org="Elsewhere"/><creationDate date="2024-01-02"/></fileHeader>
  <variableDef name="angleOfAttack" varID="ALPHA" units="deg"/>
  <variableDef name="mach" varID="MACH" units="nd"/>
  <variableDef name="liftCoefficient" varID="CL0" units="nd"/>
  <variableDef name="pitchCoefficient" varID="CM" units="nd"/>
  <breakpointDef bpID="ALPHA1"><bpVals>-4, 0, 4</bpVals></breakpointDef>
  <breakpointDef bpID="MACH1"><bpVals>2 4</bpVals></breakpointDef>
  <griddedTableDef gtID="CM_t">
    <breakpointRefs><bpRef bpID="MACH1"/><bpRef bpID="ALPHA1"/></breakpointRefs>
    <dataTable> <!-- mach 2 --> 0.1, 0.0, -0.1,
                <!-- mach 4 --> 0.2, 0.0, -0.2 </dataTable>
  </griddedTableDef>
  <function name="CL vs alpha">
    <independentVarPts varID="ALPHA">-4 0 4</independentVarPts>
    <dependentVarPts varID="CL0">-0.4 0.0 0.4</dependentVarPts>
  </function>
  <function name="CM">
    <independentVarRef varID="MACH"/><independentVarRef varID="ALPHA"/>
    <dependentVarRef varID="CM"/>
    <functionDefn><griddedTableRef gtID="CM_t"/></functionDefn>
  </function>
</DAVEfunc>
"""
    path = tmp_path / "other.dml"
    path.write_text(text)
    ds = export.read_daveml(path)
    np.testing.assert_array_equal(ds["CM"].values, [[0.1, 0.0, -0.1], [0.2, 0.0, -0.2]])
    assert ds["CM"].dims == ("MACH", "ALPHA")
    np.testing.assert_array_equal(ds["CL0"].values, [-0.4, 0.0, 0.4])
    assert ds["ALPHA"].attrs["units"] == "deg" and ds["CM"].attrs["units"] == "1"
    assert export.evaluate_tables(ds, {"MACH": 3.0, "ALPHA": 2.0})["CM"] == pytest.approx(-0.075)
    assert export.evaluate_tables(ds, {"MACH": 9.0, "ALPHA": -9.0})["CM"] == pytest.approx(0.2)  # clamped
    with pytest.raises(InputError, match="expected 6"):
        path.write_text(text.replace("0.2, 0.0, -0.2", "0.2, 0.0"))
        export.read_daveml(path)


def test_daveml_holds_single_valued_dims(vehicle, tmp_path):
    ds = aerodb.build(vehicle, mach=[10.0], alpha_deg=[-2.0, 2.0], beta_deg=[-2.0, 0.0, 2.0])
    path = export.write_daveml(ds, tmp_path / "held.dml")
    back = export.read_daveml(path)
    assert back["CX"].dims == ("alpha", "beta")
    np.testing.assert_array_equal(back["CX"].values, ds["CX"].values[0])
    assert "mach = 10.0" in back.attrs["description"]
    assert all(r["ok"] for r in export.verify_checkcases(path))


# --------------------------------------------------------------------------------------------
# JSBSim: the exported section pasted into a minimal aircraft


def _jsbsim_with(ds, tmp_path, name="exported"):
    jsbsim = pytest.importorskip("jsbsim")
    section = tmp_path / "aero_section.xml"
    export.write_jsbsim(ds, section)
    write_minimal_aircraft(
        tmp_path,
        name,
        aerodynamics_section=section.read_text(),
        s_ref_m2=ds.attrs["s_ref_m2"],
        b_ref_m=ds.attrs["b_ref_m"],
        c_ref_m=ds.attrs["c_ref_m"],
        inertia_kg_m2=(25.0, 390.0, 395.0),
        mass_kg=731.0,
        description="minimal aircraft around exported aero",
    )
    fdm = jsbsim.FGFDMExec(str(tmp_path))
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    fdm["fcs/aileron-pos-deg"] = 0.0  # the host aircraft's FCS writes this channel position
    return fdm


def _set(fdm, point, rates_rad_s=(0.0, 0.0, 0.0)):
    """Set the flight condition through JSBSim's ic (position, Mach, then angles) and read it back."""
    fdm["ic/h-sl-ft"] = 20000.0 / 0.3048
    fdm["ic/mach"] = point["mach"]
    fdm["ic/alpha-deg"] = point["alpha"]
    fdm["ic/beta-deg"] = point["beta"]
    fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = rates_rad_s
    for ch in ("elevator", "aileron", "rudder"):
        if ch in point:
            fdm[export.JSBSIM_PROPERTIES[ch]] = point[ch]
    fdm.run_ic()
    return {d: fdm[export.JSBSIM_PROPERTIES[d]] for d in point}


def test_jsbsim_section_of_a_single_point_grid_is_constants(vehicle, tmp_path):
    """Every dimension held fixed (found by the fuzzer, tests/test_fuzz.py): each coefficient is
    a constant ``<value>``, which JSBSim loads and returns."""
    ds = aerodb.build(vehicle, mach=[10.0], alpha_deg=[2.0], beta_deg=[1.0])
    fdm = _jsbsim_with(ds, tmp_path, name="one_point")
    _set(fdm, {"mach": 12.0, "alpha": 0.0, "beta": 0.0})  # anywhere: the tables are constants
    for c in ("CX", "CY", "Cn", "CL"):
        assert fdm[f"aero/coefficient/{c}"] == pytest.approx(float(ds[c].values.ravel()[0]), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("which", ["db", "db6"])
def test_jsbsim_section_gives_the_same_coefficients(which, request, tmp_path):
    ds = request.getfixturevalue(which)
    fdm = _jsbsim_with(ds, tmp_path)
    dims = list(ds["CX"].dims)
    statics = ["CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"]
    rng = np.random.default_rng(8)
    # grid points: JSBSim returns the database values
    for k in (0, 7, ds["CX"].size // 2, ds["CX"].size - 1):
        i = np.unravel_index(k, ds["CX"].shape)
        point = {d: float(ds[d].values[j]) for d, j in zip(dims, i, strict=True)}
        _set(fdm, point)
        for c in statics:
            assert fdm[f"aero/coefficient/{c}"] == pytest.approx(float(ds[c].values[i]), rel=1e-9, abs=1e-12), (
                c,
                point,
            )
        for c in ("Cl_p", "Cm_q", "CY_r"):
            assert fdm[f"aero/coefficient/{c}"] == pytest.approx(float(ds[c].values[i[:3]]), rel=1e-9, abs=1e-12)
    # off the grid: multilinear interpolation of the database at JSBSim's own inputs
    for _ in range(4):
        point = {d: float(rng.uniform(ds[d].values[0], ds[d].values[-1])) for d in dims}
        got = _set(fdm, point)
        for c in statics:
            want = hand_multilinear(ds[c].values, [ds[d].values for d in dims], [got[d] for d in dims])
            assert fdm[f"aero/coefficient/{c}"] == pytest.approx(want, rel=1e-9, abs=1e-12), (c, got)


def test_jsbsim_section_adds_damping_and_drives_the_axes(db, tmp_path):
    fdm = _jsbsim_with(db, tmp_path)
    point = {"mach": 9.3, "alpha": 1.7, "beta": -2.2, "rudder": 3.1}
    rates = (0.4, -0.3, 0.2)
    got = _set(fdm, point, rates)
    dims = list(db["CX"].dims)
    v_m_s = fdm["velocities/vt-fps"] * 0.3048
    p, q, r = fdm["velocities/p-aero-rad_sec"], fdm["velocities/q-aero-rad_sec"], fdm["velocities/r-aero-rad_sec"]
    assert p != 0.0 and q != 0.0 and r != 0.0
    half_b = db.attrs["b_ref_m"] / (2 * v_m_s)
    half_c = db.attrs["c_ref_m"] / (2 * v_m_s)

    def table(name):
        dd = list(db[name].dims)
        return hand_multilinear(db[name].values, [db[d].values for d in dd], [got[d] for d in dd])

    want = {
        "CX": table("CX") + table("CX_q") * q * half_c,
        "CY": table("CY") + (table("CY_p") * p + table("CY_r") * r) * half_b,
        "CZ": table("CZ") + table("CZ_q") * q * half_c,
        "Cl": table("Cl") + (table("Cl_p") * p + table("Cl_r") * r) * half_b,
        "Cm": table("Cm") + table("Cm_q") * q * half_c,
        "Cn": table("Cn") + (table("Cn_p") * p + table("Cn_r") * r) * half_b,
    }
    assert dims == ["mach", "alpha", "beta", "rudder"]
    for c, value in want.items():
        assert fdm[f"aero/coefficient/{c}_total"] == pytest.approx(value, rel=1e-9, abs=1e-12), c
    # JSBSim's own body forces and moments (AERORP at the CG): qbar S C, qbar S b C, qbar S c C
    qs_n = fdm["aero/qbar-psf"] * 47.880258889 * db.attrs["s_ref_m2"]
    lbf, lbf_ft = 4.4482216152605, 4.4482216152605 * 0.3048
    assert fdm["forces/fbx-aero-lbs"] * lbf == pytest.approx(qs_n * want["CX"], rel=1e-6)
    assert fdm["forces/fby-aero-lbs"] * lbf == pytest.approx(qs_n * want["CY"], rel=1e-6)
    assert fdm["forces/fbz-aero-lbs"] * lbf == pytest.approx(qs_n * want["CZ"], rel=1e-6)
    assert fdm["moments/l-aero-lbsft"] * lbf_ft == pytest.approx(qs_n * db.attrs["b_ref_m"] * want["Cl"], rel=1e-6)
    assert fdm["moments/m-aero-lbsft"] * lbf_ft == pytest.approx(qs_n * db.attrs["c_ref_m"] * want["Cm"], rel=1e-6)
    assert fdm["moments/n-aero-lbsft"] * lbf_ft == pytest.approx(qs_n * db.attrs["b_ref_m"] * want["Cn"], rel=1e-6)


def test_jsbsim_channel_properties_match_the_aircraft_writer():
    from hsv_jsbsim.jsbsim import aircraft as jsbsim_model

    for ch, prop in jsbsim_model.CHANNEL_POS_PROPS.items():
        assert export.JSBSIM_PROPERTIES[ch] == prop


# --------------------------------------------------------------------------------------------
# grids, the command and bad input


def test_shipped_grids_are_inside_the_default_vehicle_limits(vehicle):
    for path in sorted(vexport.GRIDS_DIR.glob("*.toml")):
        grid = vexport.load_grid(path)
        assert grid.mach[0] > 1.0
        if not grid.deflections_deg:
            continue
        names = list(grid.deflections_deg)
        combos = np.array(list(itertools.product(*grid.deflections_deg.values())))
        for surface in vehicle.control_surfaces:
            delta = surface.surface_deflection_deg(**{n: combos[:, k] for k, n in enumerate(names)})
            lo, hi = surface.deflection_limits_deg
            assert np.all((delta >= lo) & (delta <= hi)), (path.name, surface.name)


def test_cli_export_writes_a_valid_round_trip(tmp_path, capsys, vehicle):
    out = tmp_path / "small.dml"
    assert cli.main(["export", "--format", "daveml", "--grid", "export_small", "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    back = export.read_daveml(out)
    direct = vexport.load_grid(vexport.SMALL_GRID).build(vehicle)
    np.testing.assert_array_equal(back["Cn"].values, direct["Cn"].values)
    assert all(r["ok"] for r in export.verify_checkcases(out))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.dml"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--format", "xlsx"], "unknown export format 'xlsx'"),
        (["--format", "csv", "--grid", "subsonic"], "outside the facet-flow model's range"),
    ],
)
def test_cli_bad_input_is_one_line_and_leaves_nothing(argv, message, tmp_path, capsys):
    (tmp_path / "subsonic.toml").write_text("mach = [0.8, 2.0]\nalpha_deg = [0.0, 1.0]\nbeta_deg = [0.0, 1.0]\n")
    argv = [a if a != "subsonic" else str(tmp_path / "subsonic.toml") for a in argv]
    out = tmp_path / "aero.out"
    assert cli.main(["export", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["subsonic.toml"]


def test_missing_output_folder_is_refused_before_the_build(tmp_path, capsys):
    out = tmp_path / "no_such_folder" / "aero.csv"
    assert cli.main(["export", "--format", "csv", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "output folder" in err and "does not exist" in err
    assert not out.parent.exists()


def test_library_bad_input(db, tmp_path):
    with pytest.raises(InputError, match="unknown export format 'hdf'"):
        vexport.export(db, "hdf", tmp_path / "x.h5")
    with pytest.raises(InputError, match="output folder"):
        vexport.export(db, "csv", tmp_path / "missing" / "x.csv")
    with pytest.raises(InputError, match="supersonic"):
        (tmp_path / "g.toml").write_text("mach = [1.0, 3.0]\nalpha_deg = [0.0]\nbeta_deg = [0.0]\n")
        vexport.load_grid(tmp_path / "g.toml")
    with pytest.raises(InputError, match="unknown key"):
        (tmp_path / "g2.toml").write_text("mach = [2.0]\nalpha_deg = [0.0]\nbeta_deg = [0.0]\nbetas = [1.0]\n")
        vexport.load_grid(tmp_path / "g2.toml")
    bad = db.copy(deep=True)
    bad["CX"].values[0, 1, 2, 0] = np.nan
    with pytest.raises(InputError, match=r"non-finite value at mach=8\.0, alpha=0\.0, beta=4\.0"):
        export.write_jsbsim(bad, tmp_path / "nan.xml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.toml", "g2.toml"]


def test_a_failure_while_writing_leaves_no_partial_file(db, tmp_path, monkeypatch):
    target = tmp_path / "aero.nc"
    target_before = tmp_path / "keep.csv"
    export.write_csv(db, target_before)
    before = target_before.read_bytes()

    def half_written(self, path, **kwargs):
        Path(path).write_bytes(b"CDF\x01 partial")
        raise OSError("disk full")

    kept = ["keep.csv", "keep.csv-metadata.json"]  # the CSV and its CSVW sidecar
    meta_before = (tmp_path / kept[1]).read_bytes()
    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_written)
    with pytest.raises(OSError, match="disk full"):
        export.write_netcdf(db, target)
    assert sorted(p.name for p in tmp_path.iterdir()) == kept
    # an existing file is replaced only by a complete one
    monkeypatch.setattr("pandas.DataFrame.to_csv", lambda *a, **k: (_ for _ in ()).throw(OSError("disk full")))
    with pytest.raises(OSError):
        export.write_csv(db, target_before)
    assert target_before.read_bytes() == before
    assert (tmp_path / kept[1]).read_bytes() == meta_before  # neither file replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == kept
