"""hsv_jsbsim.io.files: the one place the data folder is found, TOML read and outputs written."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import export
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io import files as datafiles
from hsv_jsbsim.io import netcdf, toml
from hsv_jsbsim.vehicle import geometry


def test_every_shipped_data_path_lies_in_the_data_folder():
    data = datafiles.DATA_DIR
    assert data.is_dir() and data == datafiles.data_path()
    for path in (
        geometry.VEHICLES_DIR,
        geometry.PAPER_REFERENCE_PATH,
        export.GRIDS_DIR,
        export.DEFAULT_GRID,
        export.SMALL_GRID,
        aerodb.PAPER_TABLES_PATH,
    ):
        assert path.exists(), path
        assert data in path.parents, path


@pytest.fixture
def no_data_folder(tmp_path, monkeypatch):
    missing = tmp_path / "not_here" / "data"
    monkeypatch.setattr(datafiles, "DATA_DIR", missing)
    return missing


@pytest.mark.parametrize(
    "call",
    [
        geometry.default_vehicle,
        geometry.available_vehicles,
        lambda: geometry.load_vehicle("htv2_like"),
        geometry.paper_mass_properties,
        export.load_grid,
        lambda: export.load_grid("export_small"),
        aerodb.paper_tables,
    ],
)
def test_a_missing_data_folder_is_one_clear_error(no_data_folder, call):
    with pytest.raises(FileNotFoundError, match=r"data folder .*not_here.* is missing.*pip install -e"):
        call()


def test_a_missing_data_folder_at_the_cli_is_one_line_exit_2(no_data_folder):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(["geometry"])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and "data folder" in lines[0] and "Traceback" not in err.getvalue()


def test_read_toml_names_the_file_on_a_syntax_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("x = [1, 2\n")
    with pytest.raises(InputError, match=r"bad\.toml: not valid TOML"):
        datafiles.read_toml(bad)
    with pytest.raises(InputError, match=r"^grid 'g': not valid TOML"):
        datafiles.read_toml(bad, "grid 'g'")
    good = tmp_path / "good.toml"
    good.write_text("x = [1, 2]\n[t]\ny = 'z'\n")
    assert datafiles.read_toml(good) == {"x": [1, 2], "t": {"y": "z"}}


def test_output_checks_and_atomic_write(tmp_path):
    with pytest.raises(InputError, match=r"output folder .* does not exist"):
        datafiles.check_output_path(tmp_path / "nope" / "x.nc")
    with pytest.raises(InputError, match="is a folder"):
        datafiles.check_output_path(tmp_path)
    target = tmp_path / "x.txt"
    with pytest.raises(RuntimeError), datafiles.atomic_output(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    with datafiles.atomic_output(target) as tmp:
        tmp.write_text("whole")
    assert target.read_text() == "whole" and [p.name for p in tmp_path.iterdir()] == ["x.txt"]


# --------------------------------------------------------------------------------------------
# io.toml: the one schema checker of the package's TOML files


_SCHEMA = {"mach": list, "altitude_m": float, "name": str, "count": int, "on": bool, "sub": dict, "free": None}


def test_check_table_names_the_file_the_key_and_the_allowed_keys():
    where = "grid 'g.toml'"
    with pytest.raises(InputError) as err:
        toml.check_table({"mach": [2.0], "betas": [1.0]}, _SCHEMA, where)
    msg = str(err.value)
    assert msg.startswith("grid 'g.toml': unknown key 'betas'") and "allowed keys: ['altitude_m', 'count'" in msg
    with pytest.raises(InputError, match=r"^grid 'g.toml': missing key 'mach'$"):
        toml.check_table({"name": "x"}, _SCHEMA, where, required=("mach",))
    with pytest.raises(InputError, match=r"key 'sub.altitude_m' must be a number, got str '20'"):
        toml.check_table({"altitude_m": "20"}, _SCHEMA, where, prefix="sub")
    with pytest.raises(InputError, match=r"key 'count' must be a integer, got bool True"):
        toml.check_table({"count": True}, _SCHEMA, where)
    with pytest.raises(InputError, match=r"key 'altitude_m' must be finite, got inf"):
        toml.check_table({"altitude_m": float("inf")}, _SCHEMA, where)
    with pytest.raises(InputError, match=r"^grid 'g.toml': deflections must be a table$"):
        toml.check_table([1.0], _SCHEMA, where, prefix="deflections")


def test_check_table_returns_numbers_as_floats_and_keeps_the_rest():
    out = toml.check_table({"altitude_m": 20000, "count": 3, "on": False, "free": {"a": [1]}}, _SCHEMA, "f")
    assert out == {"altitude_m": 20000.0, "count": 3, "on": False, "free": {"a": [1]}}
    assert type(out["altitude_m"]) is float and type(out["count"]) is int


def test_read_toml_extends_overlays_the_parent_and_refuses_cycles(tmp_path):
    (tmp_path / "base.toml").write_text("a = 1\nb = 2\n")
    (tmp_path / "child.toml").write_text('extends = "base.toml"\nb = 3\n')
    assert toml.read_toml_extends(tmp_path / "child.toml") == {"a": 1, "b": 3}
    (tmp_path / "loop.toml").write_text('extends = "loop.toml"\n')
    with pytest.raises(InputError, match="makes a cycle"):
        toml.read_toml_extends(tmp_path / "loop.toml")
    assert datafiles.read_toml is toml.read_toml  # io.files keeps the old import path working


# --------------------------------------------------------------------------------------------
# io.netcdf: the one NetCDF writer and reader


def test_netcdf_round_trip_is_exact_and_cf_units_are_what_a_plain_netcdf_reader_sees(tmp_path):
    import netCDF4
    import xarray as xr

    rng = np.random.default_rng(1)
    ds = xr.Dataset(
        {
            "CY_beta": (("mach", "facet"), rng.normal(size=(3, 2)), {"units": "1/rad"}),
            "cp": (("mach", "facet"), rng.normal(size=(3, 2)), {"units": "1"}),
        },
        coords={
            "mach": ("mach", [2.0, 5.0, 10.0], {"units": "1"}),
            "alpha": ((), 3.0, {"units": "deg"}),
            "facet_name": ("facet", np.array(["ABD", "ACD"])),
        },
        attrs={"vehicle": "v"},
    )
    plain = netcdf.write_netcdf(ds, tmp_path / "plain.nc")
    back = netcdf.read_netcdf(plain)
    assert back.identical(ds) and back["facet_name"].dtype.kind == "U"
    cf = netcdf.write_netcdf(ds, tmp_path / "cf.nc", cf_units=True)
    assert ds["CY_beta"].attrs["units"] == "1/rad"  # the caller's dataset is not changed
    with netCDF4.Dataset(cf) as raw:  # an independent reader sees the UDUNITS spelling
        assert raw["CY_beta"].units == "radian-1" and raw["alpha"].units == "degree" and raw["cp"].units == "1"
    assert netcdf.read_netcdf(cf, cf_units=True).identical(ds)
    with pytest.raises(InputError, match=r"^aero database '.*nope.nc' does not exist$"):
        netcdf.read_netcdf(tmp_path / "nope.nc", what="aero database")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cf.nc", "plain.nc"]
