"""Write failures lose nothing (issue 16, item 2), on real file systems and real ``hsv`` processes.

* **Before the work**: every command that writes checks its output folder (exists or can be
  made, takes a file, has room for the estimated size where known) before it computes; on a
  read-only mount or a full disk it exits with status 2 and one line, having written nothing.
* **During the write**: a write that still fails (the disk fills while the file is written)
  gives one line, status 2, and no partial file; ``hsv simulate`` and ``hsv run`` write the
  computed history to a named rescue file in the system's temporary folder and say where.
* Every writer of the package goes through :mod:`hsv_jsbsim.io.files` (a source scan).

The mounts are real tmpfs file systems mounted in the test (read-only, or a few kilobytes),
which needs root; elsewhere the tests skip with the reason (``tests/faultfs.py``).  A refusal
before the work runs the command in this process (:func:`faultfs.run_cli`: ``cli.main`` with
the file descriptors' output captured, JSBSim's console too); a write that fails during the
work runs a real ``hsv`` process (its reference run, onto a roomy disk, runs here).
"""

from __future__ import annotations

import errno
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from faultfs import (
    REPO_ROOT,
    assert_one_error_line,
    files_under,
    fill,
    partial_files,
    run_cli,
    run_hsv,
)
from hsv_jsbsim import cli
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io import files

SCRIPT = REPO_ROOT / "scripts" / "htv2_like_20km_mach10_yaw_kick.xml"
STUDY = REPO_ROOT / "data" / "studies" / "smoke.toml"
TARGETS = REPO_ROOT / "data" / "vehicles" / "targets" / "paper_weathercock.toml"


def _reference(argv, capsys) -> None:
    """The same command onto a roomy disk, here through :func:`hsv_jsbsim.cli.main` (the
    reference numbers; the process with the fault is the real one): status 0."""
    status = cli.main([str(a) for a in argv])
    assert status == 0, capsys.readouterr().err[-3000:]
    capsys.readouterr()


def _history(folder: Path) -> Path:
    """A small time history for ``hsv plot`` (columns it needs)."""
    t = np.linspace(0.0, 1.0, 11)
    path = folder / "history.csv"
    pd.DataFrame({"time_s": t, "beta_deg": np.sin(t), "p_rad_s": t, "r_rad_s": t, "phi_deg": t}).to_csv(
        path, index=False
    )
    return path


#: (id, argv with OUT for the output inside the mount) of every command that writes
WRITERS = [
    ("simulate", ["simulate", "--duration", "2", "--out", "OUT/run.csv"]),
    ("export-csv", ["export", "--format", "csv", "--grid", "export_small", "--out", "OUT/aero.csv"]),
    ("run", ["run", SCRIPT, "--duration", "2", "--out", "OUT/kick.parquet"]),
    ("export-netcdf", ["export", "--format", "netcdf", "--grid", "export_small", "--out", "OUT/aero.nc"]),
    ("export-daveml", ["export", "--format", "daveml", "--grid", "export_small", "--out", "OUT/aero.dml"]),
    ("aero-build", ["aero", "build", "--quiet", "--mach", "5:6:1", "--out", "OUT/aero.nc"]),
    ("prms-plot", ["prms", "plot", "--out", "OUT/fig3.png"]),
    ("plot", ["plot", "HISTORY", "--out", "OUT/run.png"]),
    ("mathieu-chart", ["mathieu", "chart", "--n", "40", "--out", "OUT/chart"]),
    (
        "lateral-chart",
        ["lateral", "chart", "--quiet", "--freq", "1", "--n-alt", "3", "--n-scale", "3", "--out", "OUT/maps"],
    ),
    ("lateral-mechanism", ["lateral", "mechanism", "--n-alt", "2", "--n-mach", "2", "--out", "OUT/mech"]),
    ("build-aircraft", ["build-aircraft", "--no-scripts", "--root", "OUT/jsbsim"]),
    ("reproduce", ["reproduce", "--quick", "--out", "OUT/report"]),
    ("mc-run", ["mc", "run", STUDY, "--no-progress", "--out", "OUT/mc"]),
    ("vehicle-fit", ["vehicle", "fit", TARGETS, "--allow-unmet", "--out", "OUT/fitted.toml"]),
]


def _argv(template, out: Path, tmp_path: Path):
    argv = []
    for a in template:
        a = str(a)
        if a == "HISTORY":
            a = str(_history(tmp_path))
        argv.append(a.replace("OUT", str(out)))
    return argv


@pytest.mark.parametrize("name, template", [pytest.param(n, t, id=n) for n, t in WRITERS])
def test_read_only_folder_is_refused_before_the_work(name, template, mounts, tmp_path, capfd):
    """A read-only output folder: one line naming it, status 2, before any computation (the
    message is the preflight's: ``cannot write into`` / ``cannot create``, not the write's
    ``could not write``), and nothing written."""
    ro = mounts.tmpfs(tmp_path / "ro", size="1m", read_only=True)
    proc = run_cli(capfd, *_argv(template, ro, tmp_path))
    line = assert_one_error_line(proc, "Read-only file system", str(ro))
    assert "cannot write into" in line or "cannot create" in line, line
    assert files_under(ro) == []
    assert proc.stdout == ""  # nothing computed, nothing printed


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--duration", "20", "--out", "OUT/run.csv"],
        ["aero", "build", "--quiet", "--out", "OUT/aero.nc"],
        ["export", "--format", "netcdf", "--out", "OUT/aero.nc"],
    ],
    ids=["simulate", "aero-build", "export"],
)
def test_too_small_disk_is_refused_before_the_work(argv, mounts, tmp_path, capfd):
    """A 64 KiB file system and an output whose estimated size is larger: refused up front,
    naming the folder, its free space and the estimate."""
    small = mounts.tmpfs(tmp_path / "small", size="64k")
    proc = run_cli(capfd, *[a.replace("OUT", str(small)) for a in argv])
    assert_one_error_line(proc, str(small), "free, too little for the output (about")
    assert files_under(small) == [] and proc.stdout == ""


@pytest.mark.parametrize(
    "argv",
    [
        ["mathieu", "chart", "--n", "40", "--out", "OUT/chart"],
        ["mc", "run", str(STUDY), "--no-progress", "--out", "OUT/mc"],
    ],
    ids=["mathieu-chart", "mc-run"],
)
def test_full_disk_is_refused_before_the_work(argv, mounts, tmp_path, capfd):
    """A disk with no room left: even an output of unknown size is refused (it needs at least
    one block), and the output folder the preflight made is removed again."""
    full = mounts.tmpfs(tmp_path / "full", size="64k")
    filler = fill(full)
    proc = run_cli(capfd, *[a.replace("OUT", str(full)) for a in argv])
    assert_one_error_line(proc, str(full), "free, too little")
    assert files_under(full) == [filler] and sorted(full.iterdir()) == [filler]


@pytest.mark.slow
def test_disk_full_while_writing_netcdf_leaves_no_partial_file(mounts, tmp_path, capsys):
    """The estimate fits, the file does not: netCDF4 fails inside HDF5 ("NetCDF: HDF error",
    no errno); the user sees the file system's reason, one line, and no partial file."""
    from hsv_jsbsim.aero.export import SMALL_GRID, load_grid

    estimate = load_grid(SMALL_GRID).min_file_bytes("netcdf")
    reference = tmp_path / "reference.nc"
    _reference(["export", "--format", "netcdf", "--grid", "export_small", "--out", reference], capsys)
    size = reference.stat().st_size
    assert estimate + files.MIN_FREE_BYTES < 32 * 1024 < size  # the set-up: passes the preflight, cannot fit
    disk = mounts.tmpfs(tmp_path / "disk", size="32k")
    proc = run_hsv("export", "--format", "netcdf", "--grid", "export_small", "--out", disk / "aero.nc")
    assert_one_error_line(proc, f"could not write '{disk / 'aero.nc'}'", "No space left on device", "no partial file")
    assert files_under(disk) == []


def _simulate_argv(out, duration):
    return [
        "simulate",
        "--duration",
        str(duration),
        "--beta0",
        "2",
        "--fluctuation",
        "sine",
        "--freq",
        "1",
        "--out",
        out,
    ]


@pytest.mark.slow
def test_simulate_rescues_its_history_when_the_disk_fills(mounts, tmp_path, capsys):
    """``hsv simulate`` onto a disk that passes the preflight but fills during the write: the
    report is printed, the history goes to a rescue file in $TMPDIR named on the one error line,
    and it holds exactly the numbers of the same run written to a roomy disk."""
    from hsv_jsbsim.commands.simulate import history_min_bytes
    from hsv_jsbsim.jsbsim.simulation import load_history

    duration = 5.0
    reference = tmp_path / "reference.csv"
    _reference(_simulate_argv(reference, duration), capsys)
    size = reference.stat().st_size
    estimate = history_min_bytes(duration, 0.001)
    disk_kib = 64
    assert estimate + files.MIN_FREE_BYTES < disk_kib * 1024 < size  # the set-up
    disk = mounts.tmpfs(tmp_path / "disk", size=f"{disk_kib}k")
    rescue_dir = tmp_path / "tmpdir"
    rescue_dir.mkdir()
    proc = run_hsv(*_simulate_argv(disk / "run.csv", duration), TMPDIR=rescue_dir)
    line = assert_one_error_line(proc, f"could not write '{disk / 'run.csv'}'", "No space left on device", "saved to")
    rescued = Path(re.search(r"saved to '([^']+)'", line).group(1))
    assert rescued.parent == rescue_dir and rescued.name.startswith("hsv-rescue-simulate-")
    assert "k JSBSim:" in proc.stdout  # the report was printed before the write
    assert files_under(disk) == []  # no partial file on the full disk
    got, want = load_history(rescued), load_history(reference)
    pd.testing.assert_frame_equal(got, want)
    assert got.attrs["k_log10_per_s"] == want.attrs["k_log10_per_s"]


@pytest.mark.slow
def test_run_rescues_its_history_when_the_disk_fills(mounts, tmp_path, capsys):
    """The same for ``hsv run`` (a JSBSim script), to Parquet."""
    from hsv_jsbsim.jsbsim.simulation import load_history

    argv = ["run", SCRIPT, "--duration", "4"]
    reference = tmp_path / "reference.parquet"
    _reference([*argv, "--out", reference], capsys)
    assert reference.stat().st_size > 48 * 1024
    disk = mounts.tmpfs(tmp_path / "disk", size="48k")
    rescue_dir = tmp_path / "tmpdir"
    rescue_dir.mkdir()
    proc = run_hsv(*argv, "--out", disk / "kick.parquet", TMPDIR=rescue_dir)
    line = assert_one_error_line(proc, "No space left on device", "saved to")
    rescued = Path(re.search(r"saved to '([^']+)'", line).group(1))
    assert files_under(disk) == []
    pd.testing.assert_frame_equal(load_history(rescued), load_history(reference))


# ------------------------------------------------------------------------------------------
# the helper itself, on real file systems (in-process)


def test_write_or_rescue_when_the_folder_turned_read_only(mounts, tmp_path, monkeypatch):
    """The folder passed the preflight, then its file system was remounted read-only (a real
    remount): the result goes to the rescue file, and the error says where."""
    disk = mounts.tmpfs(tmp_path / "disk", size="1m")
    files.check_output_path(disk / "out.txt")
    mounts.remount_read_only(disk)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)  # re-read TMPDIR
    with pytest.raises(files.OutputError) as info:
        files.write_or_rescue(lambda p: files.atomic_write_text(p, "the result\n"), disk / "out.txt", label="test")
    assert info.value.errno == errno.EROFS
    rescued = Path(re.search(r"saved to '([^']+)'", str(info.value)).group(1))
    assert rescued.read_text() == "the result\n" and rescued.parent == tmp_path
    assert files_under(disk) == []


def test_write_or_rescue_when_the_folder_was_deleted(tmp_path, monkeypatch):
    out = tmp_path / "gone" / "out.txt"
    out.parent.mkdir()
    out.parent.rmdir()  # deleted while the command ran
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)
    with pytest.raises(files.OutputError, match="saved to"):
        files.write_or_rescue(lambda p: files.atomic_write_text(p, "x"), out, label="test")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith("hsv-rescue-test-")]


def test_atomic_output_names_the_full_disk_behind_a_library_error(mounts, tmp_path):
    """netCDF4 reports a full disk as "NetCDF: HDF error" (RuntimeError) or "Permission denied":
    atomic_output asks the file system while the temporary still holds its space."""
    import xarray as xr

    disk = mounts.tmpfs(tmp_path / "disk", size="16k")
    ds = xr.Dataset({"x": ("n", np.arange(20000.0))})
    with pytest.raises(files.OutputError) as info, files.atomic_output(disk / "x.nc") as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")
    assert info.value.errno == errno.ENOSPC and "x.nc" in str(info.value)
    assert files_under(disk) == []


def test_a_bug_while_writing_is_not_taken_for_the_file_system(tmp_path):
    """On a healthy disk, an exception inside the write is re-raised as it is (a bug stays a
    traceback at the CLI), and the temporary is gone."""
    with pytest.raises(ZeroDivisionError), files.atomic_output(tmp_path / "x.txt") as tmp:
        tmp.write_text("half")
        1 / 0  # noqa: B018
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_inside_a_write_removes_the_temporary(tmp_path):
    with pytest.raises(KeyboardInterrupt), files.atomic_output(tmp_path / "x.txt") as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_folder_fault_reads_the_file_system(mounts, tmp_path):
    assert files.folder_fault(tmp_path) is None
    ro = mounts.tmpfs(tmp_path / "ro", size="64k", read_only=True)
    assert files.folder_fault(ro) == errno.EROFS
    full = mounts.tmpfs(tmp_path / "full", size="64k")
    fill(full)
    assert files.folder_fault(full) == errno.ENOSPC


def test_preflight_of_output_files_and_folders(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        files.check_output_path(tmp_path / "missing" / "x.csv")
    with pytest.raises(InputError, match="must end in one of"):
        files.check_figure_path(tmp_path / "figure.xyz")
    with pytest.raises(InputError, match=r"too little for the output \(about"):
        files.check_output_path(tmp_path / "x.nc", needed_bytes=2**62)
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        files.check_output_dir(tmp_path / "a_file")
    assert files.check_output_dir(tmp_path / "new" / "deeper").is_dir()


def test_folders_made_for_a_failed_command_are_removed_if_empty(tmp_path):
    kept = tmp_path / "kept"
    with pytest.raises(InputError), files.removing_created_dirs_on_failure():
        files.check_output_dir(tmp_path / "a" / "b")
        files.make_output_dir(kept)
        (kept / "finished.csv").write_text("done\n")
        raise InputError("refused after the folders were made")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept"]  # a/b gone, kept holds work
    with files.removing_created_dirs_on_failure():
        files.make_output_dir(tmp_path / "ok")
    assert (tmp_path / "ok").is_dir()


def test_a_refused_chart_leaves_no_output_folder(tmp_path, capfd):
    """``hsv mathieu chart --n 0``: the preflight made the folder, the chart refused n: gone."""
    proc = run_cli(capfd, "mathieu", "chart", "--n", "0", "--out", tmp_path / "chart")
    assert_one_error_line(proc, "n must be an integer")
    assert not (tmp_path / "chart").exists()


# ------------------------------------------------------------------------------------------
# every writer goes through hsv_jsbsim.io.files

#: a call that writes a file or makes a folder
_WRITE = re.compile(
    r"\.(to_csv|to_netcdf|to_parquet|savefig|write_text|write_bytes|mkdir|write_table)\(|\bopen\([^)]*['\"][wa]b?['\"]|savemat\("
)
#: ... into a temporary of atomic_output, an in-memory sink or a stream: allowed
_INTO_TEMPORARY = re.compile(
    r"\(\s*(tmp|tmp_meta|side_tmp|f|sink|sys\.stdout)\b|Path\((tmp|side_tmp|tmp_meta)\)|\bfh\b|,\s*tmp\)"
    r"|\.to_csv\(\s*(\)|[a-z_]+=)"
)


def test_every_writer_goes_through_io_files():
    offenders = []
    for path in sorted((REPO_ROOT / "hsv_jsbsim").rglob("*.py")):
        rel = path.relative_to(REPO_ROOT)
        if rel.as_posix() in ("hsv_jsbsim/io/files.py", "hsv_jsbsim/batch/store.py"):
            continue  # the helper itself; the results store (its own durable layout, on atomic_write_bytes)
        lines = path.read_text().splitlines()
        for n, line in enumerate(lines, 1):
            code = line.split("#", 1)[0]
            if not _WRITE.search(code):
                continue
            statement = " ".join(x.split("#", 1)[0].strip() for x in lines[n - 1 : n + 2])  # a call over 3 lines
            if not _INTO_TEMPORARY.search(statement):
                offenders.append(f"{rel}:{n}: {line.strip()}")
    assert not offenders, "writes that bypass hsv_jsbsim.io.files:\n" + "\n".join(offenders)


def test_estimates_are_lower_bounds():
    """The preflight refuses only what cannot fit: each estimate is below the real size."""
    from hsv_jsbsim.aero.export import SMALL_GRID, load_grid
    from hsv_jsbsim.commands.simulate import history_min_bytes

    grid = load_grid(SMALL_GRID)
    assert grid.min_file_bytes("netcdf") == 6 * 8 * grid.n_conditions
    assert grid.min_file_bytes("mat") == 0
    from hsv_jsbsim.jsbsim.simulation import COLUMNS

    assert history_min_bytes(20.0, 0.001) == 4 * len(COLUMNS) * 2001  # a row every 10 ms
    assert history_min_bytes(math.nan, 0.001) == 0


MC_STUDY = """
[study]
name = "disk-full"
vehicle = "htv2_like"
plan = "grid"
seed = 16
retries = 0

[simulation]
duration_s = 6.0
dt_s = 0.002

[nominal]
fluctuation = "sine"
freq_hz = 1.0
beta0_deg = 1.0

[dispersions]
altitude_m = { start = 20000.0, stop = 30000.0, num = 3 }
mach = [6.0, 8.0, 10.0, 12.0]

[outputs]
part_rows = 1
"""


@pytest.mark.slow
def test_mc_run_disk_full_mid_study_keeps_what_is_stored(mounts, tmp_path):
    """The disk fills after a few parts: one line naming the part, status 2, no partial file;
    after room is made, ``--resume`` completes the study with every run stored once."""
    from hsv_jsbsim.batch.store import load_results

    study = tmp_path / "study.toml"
    study.write_text(MC_STUDY)
    disk = mounts.tmpfs(tmp_path / "disk", size="48k")  # the manifest, the study and a few parts
    results = disk / "results"
    proc = run_hsv("mc", "run", study, "--workers", "2", "--no-progress", "--out", results)
    assert_one_error_line(proc, "could not write", "No space left on device", "no partial file")
    assert partial_files(disk) == []
    kept = sorted(int(i) for i in load_results(results)["run_id"])
    assert 0 < len(kept) < 12
    subprocess.run(["mount", "-o", "remount,size=4m", str(disk)], check=True)  # room made
    done = run_hsv("mc", "run", study, "--workers", "2", "--no-progress", "--resume", "--out", results)
    assert done.returncode == 0, done.stderr
    assert sorted(int(i) for i in load_results(results)["run_id"]) == list(range(12))
