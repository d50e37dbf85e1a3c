"""The package installs from a wheel and runs outside the clone (issue 15, item 1).

``python -m build`` makes an sdist and, from it, a wheel; the wheel goes into a fresh virtual
environment in ``tmp_path`` (outside the clone), where ``hsv reproduce --quick`` and
``hsv export --format daveml`` must find the vehicles, studies, grids, references, aircraft and
scripts the wheel ships in ``hsv_jsbsim/_data``.  To stay fast and offline the venv is made
without pip (the test environment's pip installs into it, ``pip --python``), the wheel is installed
with ``--no-deps`` and the venv finds the dependencies in the site-packages of the environment
running the tests, appended to its path by a ``.pth`` file (plain path lines: the ``.pth`` files
there, among them the clone's editable install, are not processed); the test checks that the
venv's interpreter imports ``hsv_jsbsim`` from the wheel, not from the clone.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _env() -> dict:
    """The environment for the venv's commands: no PYTHONPATH (it would put the clone first)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    return env


def _run(args, cwd, timeout=600) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(a) for a in args], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{args} failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel ``python -m build`` makes from the clone (through its sdist)."""
    if importlib.util.find_spec("build") is None:
        pytest.fail("the `build` package is needed (it is in the test extra: pip install -e '.[test]')")
    out = tmp_path_factory.mktemp("dist")
    args = [sys.executable, "-m", "build", "--outdir", out]
    if importlib.util.find_spec("hatchling") is not None:
        args.append("--no-isolation")  # the backend is here already: no download
    _run(args, cwd=REPO_ROOT)
    wheels = sorted(out.glob("hsv_jsbsim-*.whl"))
    assert len(wheels) == 1, list(out.iterdir())
    return wheels[0]


def test_the_wheel_ships_the_data_aircraft_and_scripts(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder, inside in (
        ("data", "hsv_jsbsim/_data"),
        ("aircraft", "hsv_jsbsim/_data/aircraft"),
        ("scripts", "hsv_jsbsim/_data/scripts"),
    ):
        committed = [p for p in (REPO_ROOT / folder).rglob("*") if p.is_file() and "__pycache__" not in p.parts]
        assert committed, folder
        for p in committed:
            assert f"{inside}/{p.relative_to(REPO_ROOT / folder).as_posix()}" in names, p
    assert "hsv_jsbsim/py.typed" in names
    assert not any(n.startswith(("data/", "aircraft/", "scripts/", "tests/")) for n in names)


def test_the_wheel_runs_in_a_fresh_venv_outside_the_clone(wheel, tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)  # this environment's pip installs into it (--python)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    python, hsv = bindir / "python", bindir / "hsv"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index", wheel], cwd=tmp_path)
    site = Path(
        _run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp_path).stdout.strip()
    )
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "zz_test_dependencies.pth").write_text("".join(f"{d}\n" for d in sorted(deps)))

    where = _run(
        [
            python,
            "-c",
            "import hsv_jsbsim, hsv_jsbsim.io.files as f; "
            "print(hsv_jsbsim.__file__); print(f.DATA_DIR); print(f.RESOURCE_ROOT)",
        ],
        cwd=tmp_path,
    )
    package_file, data_dir, resource_root = (Path(line) for line in where.stdout.split())
    assert env_dir.resolve() in package_file.resolve().parents, package_file
    assert REPO_ROOT not in package_file.resolve().parents
    assert data_dir == package_file.parent / "_data" and resource_root == data_dir

    out = tmp_path / "X"
    _run([hsv, "reproduce", "--quick", "--out", out], cwd=tmp_path)
    report = out / "report.md"
    assert report.is_file() and report.stat().st_size > 0
    assert str(REPO_ROOT) not in report.read_text()

    dml = out / "aero.dml"
    _run([hsv, "export", "--format", "daveml", "--grid", "export_small", "--out", dml], cwd=tmp_path)
    assert dml.is_file() and "<DAVEfunc" in dml.read_text()
