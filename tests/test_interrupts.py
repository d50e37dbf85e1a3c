"""Clean interrupts (issue 16, item 5): real signals sent to real ``hsv`` processes.

Ctrl-C in a terminal sends SIGINT to the whole foreground process group (here: the ``hsv``
process and, for ``hsv mc run``, the worker processes of its local Dask cluster), so SIGINT is
sent to the group; SIGTERM (``kill PID``) to the process, and for ``hsv mc run`` also to the
group (``kill -- -PGID``, what a service manager does).  Each time: exit status 130 (SIGINT) or
143 (SIGTERM), the one line ``hsv: interrupted`` / ``hsv: terminated`` last on stderr, no
traceback (from the workers neither), no temporary file left (in the output folder and in
$TMPDIR), no empty output folder the command made, and a results store that resumes to a
complete study with every run stored once.

A signal is sent once the command is busy with its work (its progress shows, or it has used a
few seconds of CPU time); the workloads are long enough that it is still busy then.  Nothing
here asserts on timing; the generous timeouts only keep a hung process from hanging the suite.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from faultfs import files_under, hsv_cmd, hsv_env, partial_files, run_hsv

pytestmark = pytest.mark.slow

WAIT_S = 300.0  # longest wait for a process to get busy, or to exit after a signal


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _as_a_foreground_job() -> None:
    """In the child before exec: SIGINT and SIGQUIT at their defaults, as a shell sets them for a
    foreground job.  A suite started in the background (``pytest &``, nohup) has them ignored,
    and an ignored disposition is inherited through exec: Python would then never see the
    Ctrl-C these tests send."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGQUIT, signal.SIG_DFL)


def _ignoring_sigint() -> None:
    """In the child before exec: SIGINT ignored, as nohup or a background job starts it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Hsv:
    """An ``hsv`` process in its own process group (as a shell job), its stderr collected."""

    def __init__(self, argv, tmpdir: Path, *, sigint_ignored: bool = False):
        if not Path("/proc/self/stat").exists():
            pytest.skip("needs /proc (Linux) to see when the process is busy")
        self.err = ""
        self.proc = subprocess.Popen(
            hsv_cmd(*argv),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            env=hsv_env(TMPDIR=tmpdir),
            preexec_fn=_ignoring_sigint if sigint_ignored else _as_a_foreground_job,
        )
        os.set_blocking(self.proc.stderr.fileno(), False)

    def _read(self):
        try:
            chunk = self.proc.stderr.read()
        except TypeError:  # nothing available yet
            chunk = None
        if chunk:
            self.err += chunk

    def wait_busy(self, *, stderr_marker: str | None = None, cpu_s: float = 0.0, runs_done: int = 0):
        """Until ``stderr_marker`` shows on stderr (if given), the process has used ``cpu_s`` and
        (``hsv mc run``) its progress shows ``runs_done`` runs finished."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < WAIT_S:
            assert self.proc.poll() is None, f"the process ended before the signal:\n{self.err}"
            self._read()
            done = [int(n) for n in re.findall(r" (\d+)/\d+ \[", self.err)]
            if (
                (stderr_marker is None or stderr_marker in self.err)
                and _cpu_seconds(self.proc.pid) >= cpu_s
                and (not runs_done or (done and done[-1] >= runs_done))
            ):
                return
            time.sleep(0.2)
        pytest.fail(f"not busy after {WAIT_S:g} s:\n{self.err}")

    def signal(self, sig, group: bool) -> tuple[int, str, str]:
        assert self.proc.poll() is None, "the process ended before the signal"
        (os.killpg if group else os.kill)(self.proc.pid, sig)
        try:
            out, rest = self.proc.communicate(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.communicate()
            pytest.fail(f"still running {WAIT_S:g} s after the signal:\n{self.err}")
        self.err += rest or ""
        return self.proc.returncode, out, self.err


def _assert_clean_exit(status, err, sig):
    want_status, want_line = (130, "hsv: interrupted") if sig == signal.SIGINT else (143, "hsv: terminated")
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert status == want_status, f"exit status {status}\n{err}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines[-1] == want_line, err
    assert sum(ln.startswith("hsv: ") for ln in lines) == 1, err  # that one line, no error lines


#: (id, argv with OUT, how to tell it is busy, the output it must not leave half-written)
COMMANDS = {
    "simulate": (["simulate", "--duration", "600", "--out", "OUT/run.csv"], {"cpu_s": 5.0}),
    "aero-build": (
        ["aero", "build", "--mach", "5:25:0.25", "--alpha=-10:20:0.5", "--beta=-10:10:0.5", "--out", "OUT/aero.nc"],
        {"stderr_marker": "hsv aero build", "cpu_s": 3.0},
    ),
    "mathieu-chart": (
        ["mathieu", "chart", "--n", "1200", "--out", "OUT/chart"],
        {"stderr_marker": "hsv mathieu chart", "cpu_s": 4.0},
    ),
    "lateral-chart": (["lateral", "chart", "--out", "OUT/maps"], {"stderr_marker": "lateral maps", "cpu_s": 4.0}),
    "reproduce": (["reproduce", "--quick", "--out", "OUT/report"], {"stderr_marker": "[2/", "cpu_s": 4.0}),
}


def test_a_command_started_with_sigint_ignored_keeps_it_ignored(tmp_path):
    """The nohup / background-job convention: a process started with SIGINT ignored leaves it
    ignored, so a Ctrl-C meant for the terminal's foreground job does not end it."""
    job = Hsv(["mathieu", "chart", "--n", "300", "--out", tmp_path / "chart"], tmp_path, sigint_ignored=True)
    job.wait_busy(stderr_marker="hsv mathieu chart", cpu_s=2.0)
    status, _, err = job.signal(signal.SIGINT, True)
    assert status == 0, f"exit status {status}\n{err}"
    assert "hsv: interrupted" not in err, err
    assert (tmp_path / "chart").is_dir()


@pytest.mark.parametrize(
    "name, sig, group",
    [
        ("simulate", signal.SIGINT, True),
        ("simulate", signal.SIGTERM, False),
        ("aero-build", signal.SIGINT, True),
        ("mathieu-chart", signal.SIGTERM, False),
        ("lateral-chart", signal.SIGINT, True),
        ("reproduce", signal.SIGTERM, False),
    ],
    ids=lambda x: {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM", True: "group", False: "process"}.get(x, x),
)
def test_a_signal_ends_a_command_cleanly(name, sig, group, tmp_path):
    argv, busy = COMMANDS[name]
    out, tmpdir = tmp_path / "out", tmp_path / "tmpdir"
    out.mkdir()
    tmpdir.mkdir()
    job = Hsv([a.replace("OUT", str(out)) for a in argv], tmpdir)
    job.wait_busy(**busy)
    status, _, err = job.signal(sig, group)
    _assert_clean_exit(status, err, sig)
    assert partial_files(out) == [] and files_under(tmpdir) == []
    # what is there is complete work (a finished stage's tables); the command's own output
    # folder, if it made one and wrote nothing into it, is gone
    for d in out.iterdir():
        assert d.is_file() or any(d.iterdir()), f"empty output folder {d} left behind"


# ------------------------------------------------------------------------------------------
# hsv mc run: the workers of the local Dask cluster get Ctrl-C too

#: 6 runs of 12 500 steps each (a few tenths of a second of JSBSim apiece, a second or more with
#: the predictions): a signal once the first run is stored lands while the others are going (it
#: is sent within 0.05 s of the part), and the resume has only a few runs left to do
N_RUNS = 6
STUDY = """
[study]
name = "interrupted"
vehicle = "htv2_like"
plan = "grid"
seed = 16
retries = 0

[simulation]
duration_s = 25.0
dt_s = 0.002

[nominal]
fluctuation = "sine"
freq_hz = 1.0
beta0_deg = 1.0

[dispersions]
altitude_m = { start = 20000.0, stop = 30000.0, num = 2 }
mach = [6.0, 8.0, 10.0]

[outputs]
part_rows = 1
"""


def _wait_for_a_part(job: Hsv, results: Path) -> None:
    """Until the store holds a part (a run stored): sooner than the progress line, which a
    non-terminal shows every 10 s, by which time a fast study may be done."""
    t0 = time.monotonic()
    while not list((results / "results").glob("part-*.parquet")):
        assert job.proc.poll() is None, f"the process ended before the signal:\n{job.err}"
        assert time.monotonic() - t0 < WAIT_S, f"no part after {WAIT_S:g} s:\n{job.err}"
        time.sleep(0.05)


def _stored_run_ids(results: Path) -> list[int]:
    from hsv_jsbsim.batch.store import load_results

    return sorted(int(i) for i in load_results(results)["run_id"])


@pytest.mark.parametrize(
    "sig, group",
    [(signal.SIGINT, True), (signal.SIGTERM, False), (signal.SIGTERM, True)],
    ids=["SIGINT-group", "SIGTERM-process", "SIGTERM-group"],
)
def test_mc_run_interrupted_keeps_its_store_and_resumes(sig, group, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    results, tmpdir = tmp_path / "results", tmp_path / "tmpdir"
    tmpdir.mkdir()
    job = Hsv(["mc", "run", study, "--workers", "2", "--out", results], tmpdir)
    job.wait_busy(stderr_marker="hsv mc run:")
    _wait_for_a_part(job, results)  # one run stored, the others going
    status, _, err = job.signal(sig, group)
    _assert_clean_exit(status, err, sig)  # no worker tracebacks either
    assert partial_files(results) == []
    # no temporaries of ours in $TMPDIR: only Dask's scratch folder, without a worker's data
    leftovers = [p for p in files_under(tmpdir) if "dask-scratch-space" not in p.parts]
    assert leftovers == [], leftovers
    stored = _stored_run_ids(results) if (results / "results").is_dir() else []
    assert len(set(stored)) == len(stored) < N_RUNS
    done = run_hsv("mc", "run", study, "--workers", "2", "--resume", "--no-progress", "--out", results, TMPDIR=tmpdir)
    assert done.returncode == 0, done.stderr
    assert _stored_run_ids(results) == list(range(N_RUNS))  # every run once: the kept ones and the rest
    assert f"{len(stored)} already stored" in done.stdout


@pytest.mark.parametrize("cpu_s", [0.4, 0.7, 0.9, 1.0, 1.1, 1.2, 1.4])
def test_ctrl_c_while_the_libraries_load_is_not_lost(cpu_s, tmp_path):
    """Ctrl-C in the first second, while Python imports the libraries: some of them catch every
    exception around their optional imports (trimesh), which swallowed it (the study then ran to
    the end, status 0), and one raised inside scipy's import left it half made (a NameError,
    status 1). The signal is delivered again once the import is done: status 130 whenever it
    lands."""
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    tmpdir = tmp_path / "tmpdir"
    tmpdir.mkdir()
    job = Hsv(["mc", "run", study, "--workers", "2", "--no-progress", "--out", tmp_path / "results"], tmpdir)
    job.wait_busy(cpu_s=cpu_s)
    status, _, err = job.signal(signal.SIGINT, True)
    _assert_clean_exit(status, err, signal.SIGINT)


def test_mc_run_interrupted_while_dask_starts_leaves_nothing(tmp_path):
    """Ctrl-C before any run started: the results folder the preflight made is gone again (or,
    if the store had started, it is a store that resumes)."""
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    results, tmpdir = tmp_path / "results", tmp_path / "tmpdir"
    tmpdir.mkdir()
    job = Hsv(["mc", "run", study, "--workers", "2", "--no-progress", "--out", results], tmpdir)
    job.wait_busy(cpu_s=1.5)  # importing and starting the cluster
    status, _, err = job.signal(signal.SIGINT, True)
    _assert_clean_exit(status, err, signal.SIGINT)
    assert partial_files(tmp_path) == []
    assert not results.exists() or (results / "manifest.json").is_file(), sorted(results.iterdir())
