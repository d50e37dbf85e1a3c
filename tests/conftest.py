"""Shared test fixtures."""

import json
import os
import resource
import subprocess
import sys
import time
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


#: What the tests that run ``hsv`` examples link into their working folder, so that the relative
#: paths of the examples resolve (tests/test_cli_examples.py).
LINKED = ("data", "aircraft", "scripts")


def link_repository(folder: Path) -> None:
    for name in LINKED:
        (folder / name).symlink_to(REPO_ROOT / name)


@pytest.fixture(scope="session")
def quick_reproduction(tmp_path_factory):
    """``hsv reproduce --quick`` (the README's example) run once, as a real process, in a folder
    with links to the repository's data (as for every example): ``(out, proc)``, the report
    folder (the command's default ``--out``, ``reproduce_out``) and the finished process.

    tests/test_reproduce.py checks this report; tests/test_cli_examples.py's ``hsv reproduce
    --quick`` example is this run (both are in the ``test_reproduce`` xdist group, so that the
    worker that makes it serves both)."""
    from faultfs import hsv_env

    folder = tmp_path_factory.mktemp("quick_reproduction")
    link_repository(folder)
    proc = subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", "reproduce", "--quick"],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=600,
        env=hsv_env(),
    )
    return folder / "reproduce_out", proc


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


#: ``HSV_TEST_CPU_LOG=FILE``: append one JSON line per test to FILE with its CPU seconds, this
#: process's and its finished child processes' (``hsv`` subprocesses, Dask workers of a local
#: cluster), and its wall seconds -- set-up, call and tear-down together.  On a machine shared
#: with other work the CPU time says what a test costs where its wall time does not
#: (docs/contributing.md).
CPU_LOG = os.environ.get("HSV_TEST_CPU_LOG")


def _cpu_s() -> tuple[float, float]:
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


if CPU_LOG:

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        (me0, kids0), t0 = _cpu_s(), time.perf_counter()
        yield
        (me1, kids1), t1 = _cpu_s(), time.perf_counter()
        row = {
            "test": item.nodeid,
            "cpu_s": round(me1 - me0, 3),
            "children_cpu_s": round(kids1 - kids0, 3),
            "wall_s": round(t1 - t0, 3),
            "worker": os.environ.get("PYTEST_XDIST_WORKER", "main"),
        }
        with open(CPU_LOG, "a") as fh:  # one short line per write: whole lines from 2 workers
            fh.write(json.dumps(row) + "\n")
