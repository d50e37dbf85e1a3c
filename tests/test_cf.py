"""CF-1.10 NetCDF: the export and aerodb.save pass the IOOS compliance-checker's cf:1.10 suite.

The checker (an independent implementation of the CF conventions, with its own copy of the CF
standard name table and UDUNITS through cf_units) is the reference; a file written by plain
xarray from the same database is checked too, to show the suite does flag what we fix.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import export as vexport
from hsv_jsbsim.io import export, netcdf
from hsv_jsbsim.vehicle import geometry

SUITE = "cf:1.10"

# compliance-checker 6.1 warns, on import, about its own deprecated ioos_sos suite (not ours)
pytestmark = pytest.mark.filterwarnings("ignore:The ioos_sos checker is deprecated:DeprecationWarning")


@pytest.fixture(scope="module")
def db():
    return vexport.load_grid(vexport.SMALL_GRID).build(geometry.default_vehicle())


def cf_report(path, tmp_path):
    """(error messages, warning messages) of the compliance-checker's cf:1.10 suite on ``path``."""
    runner = pytest.importorskip(
        "compliance_checker.runner", reason="IOOS compliance-checker not installed (pip install compliance-checker)"
    )
    runner.CheckSuite.load_all_available_checkers()
    if SUITE not in runner.CheckSuite.checkers:
        pytest.skip(f"compliance-checker has no {SUITE} suite (it has {sorted(runner.CheckSuite.checkers)})")
    out = tmp_path / f"{path.stem}.cf.json"
    runner.ComplianceChecker.run_checker(
        str(path), [SUITE], 0, "normal", output_filename=str(out), output_format="json"
    )
    report = json.loads(out.read_text())[SUITE]

    def msgs(key):
        return [f"{r['name']}: {m}" for r in report[key] for m in r["msgs"]]

    return msgs("high_priorities"), msgs("medium_priorities")


@pytest.mark.slow
def test_plain_xarray_file_fails_the_suite(db, tmp_path):
    """The reference can fail: xarray's defaults (NaN _FillValue on coordinates, Cl and CL) are flagged."""
    path = tmp_path / "plain.nc"
    db.to_netcdf(path, engine="netcdf4")
    errors, warnings = cf_report(path, tmp_path)
    assert any("coordinate variable 'mach' must not have the _FillValue" in e for e in errors)
    assert any("not case sensitive" in w for w in warnings)


@pytest.mark.slow
def test_export_passes_cf_1_10(db, tmp_path):
    path = export.write_netcdf(db, tmp_path / "aero.nc")
    errors, warnings = cf_report(path, tmp_path)
    assert errors == []
    assert warnings == []


@pytest.mark.slow
def test_aerodb_save_passes_cf_1_10(db, tmp_path):
    path = aerodb.save(db, tmp_path / "db.nc")
    errors, warnings = cf_report(path, tmp_path)
    assert errors == []
    assert warnings == []


def test_file_layout_read_with_netcdf4(db, tmp_path):
    """What another reader sees: CF names and attributes; no fill value where none can occur."""
    import netCDF4

    path = export.write_netcdf(db, tmp_path / "aero.nc")
    with netCDF4.Dataset(path) as nc:
        assert nc.Conventions == "CF-1.10"
        names = list(nc.variables)
        assert "Cl_roll" in names and "CL_lift" in names and "Cl" not in names and "CL" not in names
        assert len({n.lower() for n in names}) == len(names)
        for name in ("mach", "alpha", "beta", "rudder", "CX", "Cl_roll", "Cl_p"):
            assert "_FillValue" not in nc.variables[name].ncattrs(), name
        for name, var in nc.variables.items():
            assert "long_name" in var.ncattrs(), name
            if var.dtype != str:
                assert "units" in var.ncattrs(), name
        assert nc.variables["alpha"].units == "degree"
        assert nc.variables["Cn_beta_per_deg"].units == "degree-1"
        np.testing.assert_array_equal(nc.variables["Cl_roll"][:].data, db["Cl"].values)
        np.testing.assert_array_equal(nc.variables["CL_lift"][:].data, db["CL"].values)


def test_round_trip_keeps_python_names_and_nan(db, tmp_path):
    """Names map back on read; a data variable holding NaN keeps a fill value and reads back NaN."""
    ds = db.copy(deep=True)
    ds["CX"].values[0, 0, 0, 0] = np.nan
    ds["pressure_Pa"] = ((), 5474.9, {"units": "Pa", "long_name": "freestream static pressure"})
    path = netcdf.write_netcdf(ds, tmp_path / "nan.nc")
    back = netcdf.read_netcdf(path)
    xr.testing.assert_identical(back, ds)
    import netCDF4

    with netCDF4.Dataset(path) as nc:
        assert np.isnan(nc.variables["CX"]._FillValue)
        assert nc.variables["pressure_Pa"].standard_name == "air_pressure"


def test_file_names_rename_only_case_clashes():
    assert netcdf.file_names(["Cl", "CL", "Cm", "Cl_beta", "CL_alpha"]) == {"Cl": "Cl_roll", "CL": "CL_lift"}
    assert netcdf.file_names(["Cl_beta", "CL_beta"]) == {"Cl_beta": "Cl_roll_beta", "CL_beta": "CL_lift_beta"}
    assert netcdf.file_names(["q", "Q"]) == {"q": "q_1", "Q": "Q_2"}
