"""Faults of the Monte Carlo store and its cluster that lose nothing (issue 16, items 3 and 4).

* **The store heals**: on ``--resume`` a part file that is truncated, corrupt or from a different
  study is found (its SHA-256 against its name, then its columns, study fingerprint and run
  ids), reported in one line, renamed ``*.set-aside`` (never deleted), and its runs are run
  again; the results and the summary then equal an uninterrupted study's.
* **The lock**: ``DIR/.lock`` is gone when a study ends (finished or failed cleanly); one left by
  a process killed with SIGKILL is recognised by its pid and taken over with a message; one
  held by a live process refuses a second writer, naming its pid.
* **A 0.1 store** (a real one, ``tests/data/mc_store_0_1``) is read, and refused on resume in
  one line that says what to do.
* **A dead scheduler**: killing an external ``dask scheduler`` mid-study ends ``hsv mc run`` in
  one line (exit status 2) saying what is stored and how to resume; nothing stored is lost, no
  run is stored as failed, and ``--resume`` on a new cluster completes each run exactly once.

Every fault is real: files cut and bytes flipped on disk, processes killed with SIGKILL.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.batch import runner as mc
from hsv_jsbsim.batch.store import LOCK, SET_ASIDE, ResultStore
from hsv_jsbsim.batch.study import load_study
from hsv_jsbsim.batch.summary import DEFAULT_K_THRESHOLD, classify, summary_markdown, tables_by_input
from hsv_jsbsim.errors import InputError
from test_determinism import _row, _stored, assert_frames_equal
from test_montecarlo import DaskCluster, _hsv, _stop, _stored_ids, _wait_parts

DATA = Path(__file__).resolve().parent / "data"


def study_text(name: str = "faults", mach: str = "[8.0, 10.0]") -> str:
    return f"""
[study]
name = "{name}"
seed = 5
plan = "grid"
retries = 0
[simulation]
duration_s = 2.0
assumptions = "paper"
[nominal]
freq_hz = 2.0
fluctuation = "sine"
[dispersions]
altitude_m = [20000.0, 22000.0, 24000.0, 26000.0]
mach = {mach}
[outputs]
part_rows = 2
"""


def fake_rows(study, ids):
    """Store rows for ``ids`` of ``study`` with outputs made from the inputs (no JSBSim)."""
    specs = study.specs()
    return [
        mc._complete_row(specs[i], {"k_jsbsim": specs[i]["mach"] / 100.0, "k_mathieu": 0.0, "diverged": False})
        for i in ids
    ]


def summary_of(out: Path) -> str:
    """The summary's Markdown (its tables and counts) of a results folder."""
    df = classify(mc.load_results(out), DEFAULT_K_THRESHOLD)
    return summary_markdown(df, tables_by_input(df), DEFAULT_K_THRESHOLD)


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def flip_a_byte(path: Path) -> None:
    """Flip the bits of one byte in the middle of the file (inside the column data)."""
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))


def _holder_process(out: Path, study_path: Path) -> subprocess.Popen:
    """A real process that opens the store for writing (takes its lock) and then sleeps."""
    code = (
        "import sys, time\n"
        "from hsv_jsbsim.batch.store import ResultStore\n"
        "from hsv_jsbsim.batch.study import load_study\n"
        f"s = ResultStore.create({str(out)!r}, load_study({str(study_path)!r}, check_envelope=False), resume=True)\n"
        "print('locked', flush=True)\n"
        "time.sleep(120)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


# ============================================================================ the lock
@pytest.mark.slow
def test_the_lock_is_gone_after_a_study_and_a_killed_writers_lock_is_taken_over(tmp_path):
    study_path = tmp_path / "s.toml"
    study_path.write_text(study_text())
    st = load_study(study_path, check_envelope=False)
    out = tmp_path / "out"
    store = ResultStore.create(out, st)
    info = json.loads((out / LOCK).read_text())
    assert info["pid"] == os.getpid()  # the holder is named in the file
    store.write_rows(fake_rows(st, [0, 1]))
    store.close()
    assert not (out / LOCK).exists()  # a finished (or cleanly failed) study leaves no lock

    holder = _holder_process(out, study_path)  # a live writer: a second one is refused, naming it
    try:
        with pytest.raises(InputError, match=rf"another process is writing .*pid {holder.pid} on "):
            ResultStore.create(out, st, resume=True)
        holder.send_signal(signal.SIGKILL)  # killed while it held the lock: its .lock stays
        holder.wait(timeout=10)
    finally:
        _stop(holder)
    assert json.loads((out / LOCK).read_text())["pid"] == holder.pid
    again = ResultStore.create(out, st, resume=True)
    assert len(again.notes) == 1, again.notes
    assert f"took over the stale .lock of process {holder.pid} " in again.notes[0]
    assert "which is no longer running" in again.notes[0]
    assert json.loads((out / LOCK).read_text())["pid"] == os.getpid()
    assert again.stored_ids() == {0, 1}  # nothing lost
    again.close()
    assert not (out / LOCK).exists()


# ============================================================================ healing
def test_bad_parts_are_found_set_aside_and_their_runs_run_again(tmp_path):
    st = load_study(study_text(), check_envelope=False)
    other = load_study(study_text(name="another", mach="[7.0, 9.0]"), check_envelope=False)
    whole = tmp_path / "whole"  # the uninterrupted study
    store = ResultStore.create(whole, st)
    for ids in ([0, 1], [2, 3], [4, 5], [6, 7]):
        store.write_rows(fake_rows(st, ids))
    store.close()
    out = tmp_path / "out"
    shutil.copytree(whole, out)
    parts = ResultStore.open(out).part_files()
    assert len(parts) == 4
    truncate(parts[0])
    flip_a_byte(parts[1])
    parts[2].unlink()  # replaced by a part of another study, holding its runs 4 and 5
    foreign = ResultStore.create(tmp_path / "other", other)
    shutil.copy(foreign.write_rows(fake_rows(other, [4, 5])), parts[2].parent)
    foreign.close()

    good, bad = ResultStore.open(out).audit()
    assert list(good) == [parts[3]]
    reasons = [r for _, r in bad]
    assert reasons[0] == "truncated or corrupt (its SHA-256 does not match its name)"
    assert reasons[1] == "truncated or corrupt (its SHA-256 does not match its name)"
    assert reasons[2].startswith("from a different study (fingerprint ")
    with pytest.raises(
        InputError, match=r"part part-0000000-\w+\.parquet is truncated or corrupt .*and 2 more.*--resume"
    ):
        mc.load_results(out)  # reading refuses a store with a bad part, naming it

    store = ResultStore.create(out, st, resume=True)
    assert len(store.notes) == 3 and all(n.startswith("set aside results/part-") for n in store.notes), store.notes
    assert "its runs will be run again" in store.notes[0]
    assert store.stored_ids() == {6, 7}
    aside = sorted(p.name for p in (out / "results").iterdir() if p.name.endswith(SET_ASIDE))
    assert len(aside) == 3  # renamed, not deleted
    assert sorted(p.name[: -len(SET_ASIDE)] for p in (out / "results").glob(f"*{SET_ASIDE}")) == sorted(
        [parts[0].name, parts[1].name, next(p.name for p, r in bad if r.startswith("from a different"))]
    )
    store.write_rows(fake_rows(st, [0, 1, 2, 3, 4, 5]))  # the runs again
    store.close()
    assert_frames_equal(mc.load_results(out), mc.load_results(whole))
    assert summary_of(out) == summary_of(whole)


def test_a_legacy_part_without_checksum_is_still_checked_by_reading(tmp_path):
    """Parts of 0.2 stores written before the checksums (12 random hex digits in the name)
    are accepted when sound and caught by the Parquet reader when truncated."""
    st = load_study(study_text(), check_envelope=False)
    store = ResultStore.create(tmp_path / "o", st)
    a = store.write_rows(fake_rows(st, [0, 1]))
    b = store.write_rows(fake_rows(st, [2, 3]))
    store.close()
    a_old = a.with_name(a.name[: -len("abcd.parquet")] + ".parquet")  # 12 hex digits left
    b_old = b.with_name(b.name[: -len("abcd.parquet")] + ".parquet")
    a.rename(a_old)
    b.rename(b_old)
    truncate(b_old)
    good, bad = ResultStore.open(tmp_path / "o").audit()
    assert list(good) == [a_old]
    assert bad == [(b_old, "truncated or corrupt (not a readable Parquet file)")]


# ============================================================================ the 0.1 schema
def test_a_store_of_0_1_is_read_and_refused_on_resume_in_one_line(tmp_path, capsys):
    out = tmp_path / "store01"
    shutil.copytree(DATA / "mc_store_0_1", out)
    df = mc.load_results(out)  # readable: 0.1's columns, the newer ones empty
    assert df["run_id"].tolist() == [0, 1] and df["k_jsbsim"].notna().all()
    assert df["mechanism"].isna().all()
    sigterm = signal.getsignal(signal.SIGTERM)
    try:
        status = cli.main(["mc", "run", str(out / "study.toml"), "--out", str(out), "--resume"])
    finally:
        signal.signal(signal.SIGTERM, sigterm)
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert err[0].startswith(f"hsv: error: output folder '{out}' was written by hsv_jsbsim 0.1.0, whose results")
    assert "without k_jsbsim_ci_lo" in err[0] and "cannot resume it; run the study again into a new --out" in err[0]
    assert sorted(p.name for p in (out / "results").iterdir()) == sorted(
        p.name for p in (DATA / "mc_store_0_1" / "results").iterdir()
    )  # nothing touched


# ============================================================================ real runs, real processes
@pytest.fixture(scope="module")
def fault_study(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("faults") / "faults.toml"
    path.write_text(study_text())
    return path


@pytest.fixture(scope="module")
def uninterrupted(fault_study, tmp_path_factory) -> Path:
    """The study run uninterrupted, each run on an FDM of its own, in this process (a study
    gives these numbers bit for bit on any cluster: tests/test_determinism.py)."""
    study = load_study(fault_study)
    out = tmp_path_factory.mktemp("uninterrupted") / "out"
    _stored(study, [_row(spec, {}) for spec in study.specs()], out)
    assert not (out / LOCK).exists()
    return out


@pytest.mark.slow
def test_resume_after_sigkill_and_corrupt_parts_heals_and_equals_the_uninterrupted_study(
    fault_study, uninterrupted, tmp_path
):
    """``hsv mc run`` killed with SIGKILL, then two of its parts damaged on disk and a third
    replaced by another study's: ``--resume`` takes over the dead process's lock, sets the three
    aside (one line each), runs their runs again, and the results and summary equal those of the
    uninterrupted study."""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        _hsv("run", str(fault_study), "--out", str(out), "--workers", "1", "--no-progress"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        _wait_parts(out, proc, 6)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        _stop(proc)
    assert json.loads((out / LOCK).read_text())["pid"] == proc.pid  # its lock stays behind
    store = ResultStore.open(out)
    parts = store.part_files()
    assert 3 <= len(parts) and len(_stored_ids(out)) < 8, "the kill came too late to test anything"
    truncate(parts[0])
    flip_a_byte(parts[1])
    other = load_study(study_text(name="another", mach="[7.0, 9.0]"), check_envelope=False)
    foreign = ResultStore.create(tmp_path / "other", other)
    moved_in = shutil.copy(foreign.write_rows(fake_rows(other, [7])), out / "results")
    foreign.close()

    res = subprocess.run(
        _hsv("run", str(fault_study), "--out", str(out), "--workers", "1", "--no-progress", "--resume"),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    notes = [line for line in res.stderr.splitlines() if line.startswith("hsv mc run: ")]
    assert len(notes) == 4, res.stderr
    assert notes[0].startswith(f"hsv mc run: took over the stale .lock of process {proc.pid} ")
    assert "which is no longer running" in notes[0]
    set_aside = {Path(line.split()[5]).name: line for line in notes[1:]}
    assert set(set_aside) == {parts[0].name, parts[1].name, Path(moved_in).name}, notes
    assert "truncated or corrupt" in set_aside[parts[0].name] and "truncated or corrupt" in set_aside[parts[1].name]
    assert "from a different study" in set_aside[Path(moved_in).name]
    assert len(list((out / "results").glob(f"*{SET_ASIDE}"))) == 3
    assert not (out / LOCK).exists()
    assert sorted(_stored_ids(out)) == list(range(8))  # each run exactly once
    assert_frames_equal(mc.load_results(out), mc.load_results(uninterrupted))
    assert summary_of(out) == summary_of(uninterrupted)


@pytest.mark.slow
def test_a_dead_scheduler_ends_the_run_in_one_line_and_a_new_cluster_finishes_it(fault_study, uninterrupted, tmp_path):
    out = tmp_path / "out"
    (tmp_path / "first").mkdir()
    with DaskCluster(tmp_path / "first") as first:
        proc = subprocess.Popen(
            _hsv("run", str(fault_study), "--out", str(out), "--scheduler", first.address, "--no-progress"),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            _wait_parts(out, proc, 2)
            first.scheduler.send_signal(signal.SIGKILL)
            first.scheduler.wait(timeout=10)
            killed_at = time.monotonic()
            stdout, stderr = proc.communicate(timeout=120)  # bounded: it must end by itself
        finally:
            _stop(proc)
        waited_s = time.monotonic() - killed_at
    stored = mc.load_results(out)
    assert proc.returncode == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr  # one line, no traceback, no Dask log
    assert lines[0].startswith(f"hsv: error: lost the Dask scheduler {first.address} (the connection to it broke): ")
    assert f"{len(stored)} of 8 runs are stored in {out}" in lines[0]
    assert f"resume with: hsv mc run {fault_study} --out {out} --resume --scheduler {first.address}" in lines[0]
    assert stdout == ""
    assert 2 <= len(stored) < 8 and (stored["error"] == "").all()  # nothing stored as a failure
    assert not (out / LOCK).exists()
    print(f"hsv mc run ended {waited_s:.1f} s after the scheduler was killed")

    with DaskCluster(tmp_path) as second:
        res = subprocess.run(
            _hsv(
                "run", str(fault_study), "--out", str(out), "--scheduler", second.address, "--no-progress", "--resume"
            ),
            capture_output=True,
            text=True,
            timeout=600,
        )
    assert res.returncode == 0, res.stderr
    assert f"{8 - len(stored)} runs done (0 failed), {len(stored)} already stored" in res.stdout
    ids = _stored_ids(out)
    assert sorted(ids) == list(range(8))  # each run exactly once
    again = mc.load_results(out)
    assert_frames_equal(again[again["run_id"].isin(stored["run_id"])], stored)  # nothing stored was changed
    assert_frames_equal(again, mc.load_results(uninterrupted))
