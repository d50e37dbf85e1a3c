"""Code health (issue 15, item 6): ruff lint and format pass, and the pre-commit hooks run the
versions CI runs.

``.ci/run`` runs ``ruff check .``, ``ruff format --check .`` and ``mypy`` after the test suite
and fails on any of them; the ruff checks are here too so that a plain ``python -m pytest``
shows them (they take a second).  They are skipped, with the reason, when ruff is not installed
or is not the version the test extra pins (another release may judge the same code otherwise).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


def _pins() -> dict[str, str]:
    """name -> exact version of the ``==`` pins in the test extra."""
    extra = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    return {m.group(1).lower(): m.group(2) for m in (re.fullmatch(r"([\w.-]+)==([\w.]+)", r) for r in extra) if m}


def _hooks() -> dict[str, dict]:
    config = yaml.safe_load((REPO / ".pre-commit-config.yaml").read_text())
    return {h["id"]: h for repo in config["repos"] for h in repo["hooks"]}


def test_ruff_and_mypy_are_pinned_in_the_test_extra():
    pins = _pins()
    assert {"ruff", "mypy"} <= set(pins), pins


def test_the_pre_commit_hooks_run_the_pinned_versions():
    pins, hooks = _pins(), _hooks()
    assert {"ruff-check", "ruff-format", "mypy"} <= set(hooks), sorted(hooks)
    for hook_id in ("ruff-check", "ruff-format"):
        assert hooks[hook_id]["additional_dependencies"] == [f"ruff=={pins['ruff']}"], hook_id
    assert hooks["ruff-check"]["entry"].startswith("ruff check")
    assert hooks["ruff-format"]["entry"].startswith("ruff format")
    # mypy needs the package's dependencies: it runs in the contributor's environment, where
    # the test extra installs the pinned mypy, over the whole package ([tool.mypy] files)
    assert hooks["mypy"]["language"] == "system" and hooks["mypy"]["entry"] == "mypy"
    assert hooks["mypy"]["pass_filenames"] is False


def _ruff(*args) -> subprocess.CompletedProcess:
    if importlib.util.find_spec("ruff") is None:
        pytest.skip("ruff is not installed (it is in the test extra: pip install -e '.[test]')")
    installed, pinned = importlib.metadata.version("ruff"), _pins()["ruff"]
    if installed != pinned:
        pytest.skip(f"ruff {installed} is installed, the project pins ruff {pinned}")
    return subprocess.run([sys.executable, "-m", "ruff", *args], cwd=REPO, capture_output=True, text=True, timeout=300)


def test_ruff_check_passes():
    proc = _ruff("check", "--no-cache", ".")
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-2000:]


def test_ruff_format_check_passes():
    proc = _ruff("format", "--check", "--no-cache", ".")
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-2000:]


def test_the_package_ships_its_type_marker():
    """``py.typed`` (PEP 561) beside the package; tests/test_wheel.py checks the wheel has it."""
    assert (REPO / "hsv_jsbsim" / "py.typed").is_file()
