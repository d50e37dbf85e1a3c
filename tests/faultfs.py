"""Helpers of the fault tests (tests/test_write_faults.py, tests/test_interrupts.py): real file
systems mounted in the test (a read-only or a tiny tmpfs, as root) and real ``hsv`` processes.

Nothing here mocks a file system or a process: a mount that cannot be made skips the test with
the reason (not root, no ``mount``, a container without the capability).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def hsv_env(**extra) -> dict:
    """The environment of an ``hsv`` subprocess: this checkout first on the path, Agg plots."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    env.update({k: str(v) for k, v in extra.items()})
    return env


def hsv_cmd(*argv) -> list[str]:
    """``python -m hsv_jsbsim ARGV``: the ``hsv`` entry point of this checkout."""
    return [sys.executable, "-m", "hsv_jsbsim", *map(str, argv)]


def run_hsv(*argv, timeout=600, **env) -> subprocess.CompletedProcess:
    return subprocess.run(hsv_cmd(*argv), capture_output=True, text=True, timeout=timeout, env=hsv_env(**env))


def run_cli(capfd, *argv) -> subprocess.CompletedProcess:
    """``hsv ARGV`` in this process (:func:`hsv_jsbsim.cli.main`), with what it wrote to the file
    descriptors 1 and 2 (``capfd``: JSBSim's console output too), as a finished process: for
    the checks that are about the command, not about the process (a refusal before the work).
    """
    from hsv_jsbsim import cli

    capfd.readouterr()
    status = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    return subprocess.CompletedProcess(["hsv", *map(str, argv)], status, out, err)


def error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("hsv: error: ")]


def assert_one_error_line(proc, *needles) -> str:
    """Exit status 2, no traceback, exactly one ``hsv: error: ...`` line containing ``needles``."""
    err = proc.stderr
    assert "Traceback" not in err, err
    assert proc.returncode == 2, f"exit status {proc.returncode}\n{err}"
    lines = error_lines(err)
    assert len(lines) == 1, f"expected one error line:\n{err}"
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    return lines[0]


def files_under(folder) -> list[Path]:
    return sorted(p for p in Path(folder).rglob("*") if p.is_file())


def partial_files(folder) -> list[Path]:
    """Temporaries of an interrupted write (``.<name>.<pid>.<hex>.part``, ``*.tmp``)."""
    return [p for p in files_under(folder) if p.name.endswith((".part", ".tmp"))]


class Mounts:
    """tmpfs mounts made by a test, unmounted at its end."""

    def __init__(self):
        self.points: list[Path] = []

    def tmpfs(self, where: Path, size: str = "64k", read_only: bool = False) -> Path:
        """Mount a tmpfs of ``size`` on the new folder ``where`` (read-only with ``read_only``)."""
        if os.geteuid() != 0:
            pytest.skip("mounting a tmpfs needs root (run the fault tests as root, e.g. in CI's container)")
        if shutil.which("mount") is None:
            pytest.skip("no mount command on this system")
        where.mkdir(parents=True, exist_ok=True)
        opts = f"size={size}" + (",ro" if read_only else "")
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(where)], capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here (as root): {proc.stderr.strip() or proc.returncode}")
        self.points.append(where)
        return where

    def remount_read_only(self, where: Path) -> None:
        subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True, capture_output=True)

    def close(self):
        for p in reversed(self.points):
            subprocess.run(["umount", str(p)], capture_output=True)
            if os.path.ismount(p):  # still busy: detach it
                subprocess.run(["umount", "-l", str(p)], capture_output=True)


def fill(folder: Path) -> Path:
    """Write a filler file into ``folder`` until its file system is full; returns its path."""
    filler = folder / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    try:
        while os.write(fd, bytes(4096)) > 0:
            pass
    except OSError:  # ENOSPC: full
        pass
    finally:
        os.close(fd)
    return filler
