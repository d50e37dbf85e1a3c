"""Shared test fixtures."""

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO_ROOT = Path(__file__).resolve().parents[1]
#: The paper's source and the DAVE-ML DTD, outside the clone: ``../shared`` beside it, or the
#: folder named by HSV_SHARED_DIR (a git worktree sits elsewhere); tests that need it skip.
SHARED_DIR = Path(os.environ.get("HSV_SHARED_DIR", REPO_ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    return SHARED_DIR


@pytest.fixture
def mounts():
    """Real tmpfs mounts for the fault tests (:class:`faultfs.Mounts`), unmounted at the end;
    a test skips, with the reason, where it cannot mount (not root, no capability)."""
    from faultfs import Mounts

    m = Mounts()
    try:
        yield m
    finally:
        m.close()


#: Modules whose module-scoped fixtures are expensive (a whole ``hsv reproduce``, a wheel build,
#: JSBSim runs, a Dask cluster): their tests run in one pytest-xdist worker (``--dist loadgroup``
#: in pyproject.toml), so that the fixture is made once, not once per worker.  Every other test
#: goes to whichever worker is free.
ONE_WORKER_MODULES = (
    "test_reproduce",
    "test_wheel",
    "test_lateral",
    "test_montecarlo",
    "test_determinism",
    "test_store_faults",
    "test_simulation",
    "test_reproduce_parallel",
    "test_predictions_batch",
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module.__name__.rsplit(".", 1)[-1] if item.module is not None else ""
        if module in ONE_WORKER_MODULES:
            item.add_marker(pytest.mark.xdist_group(module))
