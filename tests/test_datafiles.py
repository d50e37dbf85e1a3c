"""hsv_jsbsim.io.files: the one place the data folder is found, TOML read and outputs written."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import pytest

from hsv_jsbsim import cli

from hsv_jsbsim.aero import database as aerodb

from hsv_jsbsim.io import files as datafiles

from hsv_jsbsim.aero import export

from hsv_jsbsim.vehicle import geometry
from hsv_jsbsim.errors import InputError


def test_every_shipped_data_path_lies_in_the_data_folder():
    data = datafiles.DATA_DIR
    assert data.is_dir() and data == datafiles.data_path()
    for path in (geometry.VEHICLES_DIR, geometry.PAPER_REFERENCE_PATH, export.GRIDS_DIR, export.DEFAULT_GRID,
                 export.SMALL_GRID, aerodb.PAPER_TABLES_PATH):
        assert path.exists(), path
        assert data in path.parents, path


@pytest.fixture
def no_data_folder(tmp_path, monkeypatch):
    missing = tmp_path / "not_here" / "data"
    monkeypatch.setattr(datafiles, "DATA_DIR", missing)
    return missing


@pytest.mark.parametrize("call", [
    geometry.default_vehicle,
    geometry.available_vehicles,
    lambda: geometry.load_vehicle("htv2_like"),
    geometry.paper_mass_properties,
    export.load_grid,
    lambda: export.load_grid("export_small"),
    aerodb.paper_tables,
])
def test_a_missing_data_folder_is_one_clear_error(no_data_folder, call):
    with pytest.raises(FileNotFoundError, match="data folder .*not_here.* is missing.*pip install -e"):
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
    with pytest.raises(InputError, match="output folder .* does not exist"):
        datafiles.check_output_path(tmp_path / "nope" / "x.nc")
    with pytest.raises(InputError, match="is a folder"):
        datafiles.check_output_path(tmp_path)
    target = tmp_path / "x.txt"
    with pytest.raises(RuntimeError):
        with datafiles.atomic_output(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    with datafiles.atomic_output(target) as tmp:
        tmp.write_text("whole")
    assert target.read_text() == "whole" and [p.name for p in tmp_path.iterdir()] == ["x.txt"]
