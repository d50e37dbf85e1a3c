"""The public API, the deprecation aliases of the 0.1 module paths, and the import layers."""

import importlib
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import hsv_jsbsim
from hsv_jsbsim import _deprecated

ROOT = Path(__file__).resolve().parents[1]


def test_public_names_resolve_lazily_to_documented_objects():
    code = "import sys, hsv_jsbsim; print(int('hsv_jsbsim.jsbsim.simulation' in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "0"  # importing the package does not import JSBSim's side
    for name in hsv_jsbsim._API:
        obj = getattr(hsv_jsbsim, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
    assert set(hsv_jsbsim._API) <= set(dir(hsv_jsbsim))
    with pytest.raises(AttributeError, match="no_such_name"):
        hsv_jsbsim.no_such_name  # noqa: B018


def test_issue_named_api_is_present():
    required = [
        "Vehicle",
        "MassProperties",
        "load_vehicle",
        "default_vehicle",
        "atmosphere",
        "build_database",
        "mathieu_coefficients",
        "mathieu_growth_rate",
        "stability_chart",
        "transition_curves",
        "linear_model",
        "estimate_growth",
        "simulate",
        "run_script",
        "write_aircraft",
        "load_study",
        "run_study",
        "load_results",
        "read_daveml",
        "reproduce",
        "InputError",
    ]
    assert set(required) <= set(hsv_jsbsim.__all__)


@pytest.mark.parametrize("old", sorted(_deprecated.MOVED))
def test_old_module_paths_import_with_a_deprecation_warning(old):
    # a fresh interpreter, so the alias is imported for the first time there
    code = (
        f"import warnings; warnings.simplefilter('error', DeprecationWarning)\n"
        f"try:\n    import {old}\nexcept DeprecationWarning as w:\n    print(w)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert _deprecated.MOVED[old] in out.stdout and "deprecated" in out.stdout


@pytest.mark.parametrize("old", sorted(_deprecated.MOVED))
def test_an_old_path_is_the_new_module(old):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        alias = importlib.import_module(old)
    new = importlib.import_module(_deprecated.MOVED[old])
    public = [n for n in dir(new) if not n.startswith("__")]
    assert public and all(hasattr(alias, n) for n in public)


def test_import_layers_hold():
    """The [tool.importlinter] layers contract of pyproject.toml (a new cycle or an upward import fails)."""
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("lint-imports (import-linter, in the test extra) is not installed")
    out = subprocess.run([exe, "--no-cache"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-3000:]
