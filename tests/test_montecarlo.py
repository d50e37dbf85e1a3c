"""Tests of the Monte Carlo studies (issue 7): study files, sampling, store, execution.

The real-component tests at the end run real JSBSim studies on a real Dask cluster started as
separate processes (``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1), kill a
worker and the whole ``hsv mc run`` process with SIGKILL, and check that every run is stored
exactly once with the numbers of an uninterrupted run.  Every process a test starts is stopped
in a ``finally``.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from faultfs import run_cli
from hsv_jsbsim.batch import runner as mc
from hsv_jsbsim.batch.envelope import flight_envelope
from hsv_jsbsim.batch.store import ResultStore, schema
from hsv_jsbsim.batch.study import LHS_SPAWN_KEY, load_study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_output

REPO = Path(__file__).resolve().parents[1]


def study_text(
    disp: str = "", study: str = "", sim: str = "", nominal: str = "freq_hz = 5.0", outputs: str = ""
) -> str:
    return f"""
[study]
name = "t"
seed = 7
{study}
[simulation]
duration_s = 2.0
{sim}
[nominal]
{nominal}
[dispersions]
{disp}
[outputs]
{outputs}
"""


def parse(text: str, envelope: bool = False):
    return load_study(text, check_envelope=envelope)


# ============================================================================ study files
def test_grid_is_the_full_factorial():
    st = parse(
        study_text(
            "altitude_m = {start = 20000.0, stop = 40000.0, num = 3}\n"
            "mach = [8.0, 12.0]\nbeta0_deg = {start = 0.5, stop = 1.5, step = 0.5}"
        )
    )
    assert st.n_runs == 3 * 2 * 3
    got = {(s["altitude_m"], s["mach"], s["beta0_deg"]) for s in st.specs()}
    want = set(itertools.product([20000.0, 30000.0, 40000.0], [8.0, 12.0], [0.5, 1.0, 1.5]))
    assert got == want
    assert [s["run_id"] for s in st.specs()] == list(range(18))
    # fixed inputs come from [nominal] or the documented defaults
    assert {s["freq_hz"] for s in st.specs()} == {5.0}
    assert {s["fluctuation"] for s in st.specs()} == {"sine"}
    assert st.sampled == ["altitude_m", "mach", "beta0_deg"]


def test_seeds_come_from_seedsequence_spawn_and_one_run_rebuilds_alone():
    st = parse(study_text("mach = [8.0, 9.0, 10.0, 11.0]"))
    children = np.random.SeedSequence(7).spawn(4)
    for spec, child in zip(st.specs(), children, strict=True):
        w = child.generate_state(2, dtype=np.uint32)
        assert spec["seed"] == ((int(w[0]) << 32) | int(w[1])) & (2**63 - 1)
    assert len({s["seed"] for s in st.specs()}) == 4
    assert st.spec(2) == st.specs()[2]
    assert parse(study_text("mach = [8.0, 9.0, 10.0, 11.0]")).spec(3) == st.spec(3)
    with pytest.raises(InputError, match="run id 4"):
        st.spec(4)


def test_latin_hypercube_puts_one_sample_in_every_stratum():
    from scipy import stats

    n = 20
    st = parse(
        study_text(
            'mach = {dist = "uniform", low = 6.0, high = 14.0}\n'
            'beta0_deg = {dist = "truncnorm", mean = 1.0, std = 0.5, low = 0.2, high = 2.0}\n'
            'fluctuation = ["sine", "none"]',
            study=f'plan = "lhs"\nruns = {n}',
        )
    )
    specs = st.specs()
    u_mach = (np.array([s["mach"] for s in specs]) - 6.0) / 8.0
    beta = np.array([s["beta0_deg"] for s in specs])
    u_beta = stats.truncnorm.cdf(beta, (0.2 - 1.0) / 0.5, (2.0 - 1.0) / 0.5, loc=1.0, scale=0.5)
    for u in (u_mach, u_beta):
        assert sorted(np.floor(u * n).astype(int)) == list(range(n))
    models = [s["fluctuation"] for s in specs]
    assert models.count("sine") == models.count("none") == n // 2
    assert np.all((beta >= 0.2) & (beta <= 2.0))
    # the design is scipy's Latin hypercube drawn from the documented generator
    from scipy.stats import qmc

    rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=LHS_SPAWN_KEY))
    u = qmc.LatinHypercube(d=3, rng=rng).random(n)  # (mach, fluctuation, beta0) order
    np.testing.assert_allclose([s["mach"] for s in specs], 6.0 + 8.0 * u[:, 0], rtol=1e-15)
    assert (
        parse(
            study_text(
                'mach = {dist = "uniform", low = 6.0, high = 14.0}\n'
                'beta0_deg = {dist = "truncnorm", mean = 1.0, std = 0.5, low = 0.2, high = 2.0}\n'
                'fluctuation = ["sine", "none"]',
                study=f'plan = "lhs"\nruns = {n}',
            )
        ).specs()
        == specs
    )


def test_random_plan_matches_the_distribution_and_runs_do_not_depend_on_the_count():
    from scipy import stats

    disp = 'beta0_deg = {dist = "truncnorm", mean = 1.0, std = 0.5, low = 0.0, high = 2.5}'
    big = parse(study_text(disp, study='plan = "random"\nruns = 2000')).specs()
    small = parse(study_text(disp, study='plan = "random"\nruns = 5')).specs()
    assert small == big[:5]
    x = np.array([s["beta0_deg"] for s in big])
    ref = stats.truncnorm((0.0 - 1.0) / 0.5, (2.5 - 1.0) / 0.5, loc=1.0, scale=0.5)
    assert np.all((x >= 0.0) & (x <= 2.5))
    assert abs(x.mean() - ref.mean()) < 4 * ref.std() / math.sqrt(x.size)
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3


def test_fingerprint_ignores_layout_and_run_settings_but_not_the_runs():
    a = parse(study_text("mach = [8.0, 10.0]"))
    b = parse("# a comment\n" + study_text("mach = [8.0, 10.0]", study="retries = 5", outputs="part_rows = 3"))
    c = parse(study_text("mach = [8.0, 11.0]"))
    assert a.fingerprint() == b.fingerprint() != c.fingerprint()


BAD_STUDIES = [
    (study_text(study='colour = "red"'), r"unknown key 'colour' in \[study\]"),
    ("[study]\nname='t'\nseed=1\n[extras]\nx=1\n", r"unknown section \[extras\]"),
    (study_text("speed = [1.0]"), r"unknown key 'speed' in \[dispersions\]"),
    (study_text('mach = {dist = "uniform", low = 8.0, high = 9.0, mode = 8.5}'), "unknown key 'mode'"),
    (study_text('mach = "ten"'), "mach must be a number"),
    (study_text(nominal='altitude_m = "high"\nfreq_hz = 5.0'), r"\[nominal\] altitude_m must be a number"),
    (study_text(study="runs = 2.5"), "runs must be an integer"),
    (study_text(outputs='save_histories = "yes"'), "save_histories must be a bool"),
    (study_text("mach = [8.0, true]"), r"mach\[1\] must be a number"),
    (study_text("mach = []"), "empty list"),
    (study_text("mach = {start = 8.0, stop = 12.0, num = 0}"), "empty range"),
    (study_text("mach = {start = 12.0, stop = 8.0, step = 1.0}"), "empty range"),
    (study_text("mach = {start = 8.0, stop = 8.0, num = 3}"), "empty range"),
    (study_text('mach = {dist = "uniform", low = 9.0, high = 8.0}'), "empty interval"),
    (study_text('mach = {dist = "gamma", k = 2.0}'), "unknown distribution 'gamma'"),
    (study_text('mach = {dist = "uniform", low = 8.0, high = 9.0}'), "full grid cannot enumerate"),
    (study_text("mach = [8.0, 9.0]", study="runs = 3"), "the grid has 2 points"),
    (study_text("mach = [8.0]", study='plan = "lhs"'), "runs is needed"),
    (study_text('fluctuation = ["sine", "gusty"]'), "fluctuation model 'gusty'"),
    (study_text("mach = [0.8, 10.0]"), r"mach: the list \[0.8, 10\] lies outside"),
    (study_text("altitude_m = [20000.0, 90000.0]"), r"altitude_m: the list .* outside .*\[0, 86000\]"),
    (study_text("prms_scale = [-1.0, 1.0]"), r"prms_scale: the list \[-1, 1\]"),
    (study_text("freq_hz = [5.0, 100.0]", nominal="", sim="dt_s = 0.001"), "20 steps per period"),
    (study_text("mach = [8.0]", nominal="freq_hz = 5.0\nmach = 9.0"), "both in"),
]


@pytest.mark.parametrize("text, message", BAD_STUDIES)
def test_bad_study_files_raise_one_clear_error(text, message):
    with pytest.raises(InputError, match=message):
        parse(text)


def _tree(root: Path) -> dict:
    """Every file under ``root`` with its size and modification time."""
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file()}


def test_loading_a_study_writes_nothing(tmp_path, monkeypatch):
    """Parsing, with the envelope check, resolves no aircraft: for a shipped vehicle without a
    committed aircraft (whose aircraft a run would write into the cache) the study folder,
    the working folder, the aircraft cache and the repository's aircraft are left as they were."""
    cache = tmp_path / "cache"
    cache.mkdir()
    monkeypatch.setenv("HSV_JSBSIM_CACHE", str(cache))
    monkeypatch.chdir(tmp_path)
    assert not (REPO / "aircraft" / "htv2_paper_inertia").exists()
    path = tmp_path / "study.toml"
    path.write_text(study_text("mach = [8.0, 10.0]", study='vehicle = "htv2_paper_inertia"', nominal="freq_hz = 5.0"))
    before, repo_before = _tree(tmp_path), _tree(REPO / "aircraft")
    st = load_study(path)  # check_envelope=True
    assert st.n_runs == 2 and st.config["study"]["vehicle"] == "htv2_paper_inertia"
    assert _tree(tmp_path) == before
    assert _tree(REPO / "aircraft") == repo_before


# ============================================================================ progress bar
def test_progress_line_reports_done_failed_rate_and_eta():
    buf = io.StringIO()  # not a terminal: one plain line per update
    bar = mc._progress(100, done=10, failed=0, stream=buf, min_interval_s=0.0)
    bar.start_t -= 20.0  # started 20 s ago
    mc._advance(bar, done=50, failed=3)
    mc._close_progress(bar)
    lines = buf.getvalue().strip().splitlines()
    assert len(lines) >= 2 and "10/100" in lines[0] and "0 failed" in lines[0]
    # 40 new runs in 20 s = 2 runs/s (the 10 already stored do not count); 50 left -> 25 s
    assert re.search(r"\b50/100 \[00:20<00:25, +2\.00runs/s, 3 failed\]", lines[-1]), lines
    assert lines[-1] != lines[-2]  # the final state once
    assert "\r" not in buf.getvalue()


# ============================================================================ store
def test_store_refuses_other_studies_and_foreign_folders(tmp_path):
    a = parse(study_text("mach = [8.0, 10.0]"))
    b = parse(study_text("mach = [8.0, 11.0]"))
    out = tmp_path / "out"
    first = ResultStore.create(out, a)
    with pytest.raises(InputError, match="already holds this study: pass --resume"):
        ResultStore.create(out, a)
    with pytest.raises(InputError, match="holds a different study"):
        ResultStore.create(out, b, resume=True)
    # while one writer holds the folder, a second (an hsv mc run --resume) is refused
    with pytest.raises(InputError, match="another process is writing"):
        ResultStore.create(out, a, resume=True)
    first.close()
    ResultStore.create(out, a, resume=True).close()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not empty and holds no study"):
        ResultStore.create(foreign, a)
    with pytest.raises(InputError, match="holds a different study"):
        mc.run_study(b, out, resume=True, progress=False)


def test_store_parts_are_atomic_and_each_run_is_written_once(tmp_path):
    st = parse(study_text("mach = [8.0, 10.0, 12.0]"))
    store = ResultStore.create(tmp_path / "o", st)
    specs = st.specs()

    def row(s):
        return mc._complete_row(s, {"k_jsbsim": 0.1, "k_mathieu": 0.1, "diverged": False})

    store.write_rows([row(specs[0]), row(specs[2])])
    with pytest.raises(RuntimeError, match="run 2 is already stored"):
        store.write_rows([row(specs[2])])
    # a temporary left by a killed writer (an atomic write that never finished) is never
    # read and is removed on reopen
    tmp = atomic_output(store.results_dir / "part-0000001-x.parquet").__enter__()
    tmp.write_bytes(b"half a file")
    old_tmp = store.results_dir / ".part-0000001-y.parquet.abcd.tmp"  # 0.1 stores' naming
    old_tmp.write_bytes(b"half a file")
    store.close()
    again = ResultStore.create(tmp_path / "o", st, resume=True)
    again.close()
    assert not tmp.exists() and not old_tmp.exists()
    assert again.stored_ids() == {0, 2}
    df = mc.load_results(tmp_path / "o")
    assert list(df.columns) == schema().names
    assert df["run_id"].tolist() == [0, 2]
    assert df.attrs["fingerprint"] == st.fingerprint()
    assert df.attrs["hsv_jsbsim_version"]
    manifest = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert manifest["fingerprint"] == st.fingerprint()
    assert (tmp_path / "o" / "study.toml").read_text() == st.source_text


def test_unreachable_scheduler_is_one_clear_error_before_any_run(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    st = parse(study_text("mach = [8.0, 10.0]"))
    with pytest.raises(InputError, match="unreachable"):
        mc.run_study(st, tmp_path / "o", scheduler=f"tcp://127.0.0.1:{port}", progress=False)
    assert not (tmp_path / "o").exists()
    with pytest.raises(InputError, match="tcp://HOST:PORT"):
        mc.check_scheduler("127.0.0.1:8786")


# ============================================================================ machinery (fake runs)
def flaky_run(marker_dir: str, spec: dict) -> dict:
    """A stand-in for run_one (machinery tests): run 3 always fails, even runs fail once."""
    rid = spec["run_id"]
    if rid == 3:
        raise RuntimeError(f"run {rid} cannot work")
    mark = Path(marker_dir) / f"attempt-{rid}"
    if rid % 2 == 0 and not mark.exists():
        mark.write_text("1")
        raise ValueError(f"transient failure of run {rid}")
    return {
        "k_jsbsim": spec["mach"] / 100.0,
        "k_mathieu": 0.0,
        "k_lateral": math.nan,
        "max_abs_beta_deg": 1.0,
        "diverged": False,
        "sim_time_s": 0.0,
    }


@pytest.mark.slow
def test_retries_then_failures_are_recorded_and_the_batch_goes_on(tmp_path):
    import functools

    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        st = parse(study_text("mach = [6.0, 7.0, 8.0, 9.0, 10.0, 11.0]", study="retries = 1"))
        buf = io.StringIO()
        out = mc.run_study(
            st, tmp_path / "o", workers=2, stream=buf, run_fn=functools.partial(flaky_run, str(tmp_path))
        )
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    df = mc.load_results(tmp_path / "o")
    assert df["run_id"].tolist() == list(range(6))
    assert (out.n_done, out.n_failed) == (6, 1)
    bad = df.set_index("run_id").loc[3]
    assert bad["error"] == "RuntimeError: run 3 cannot work"
    assert math.isnan(bad["k_jsbsim"]) and pd.isna(bad["diverged"])
    good = df[df["run_id"] != 3]
    assert (good["error"] == "").all()
    assert np.allclose(good["k_jsbsim"], good["mach"] / 100.0)
    last = buf.getvalue().strip().splitlines()[-1]
    assert "6/6 [" in last and "1 failed]" in last, last


# ============================================================================ real components
# A 20-run study of real JSBSim runs (2.5 s simulated each), run on a real Dask cluster of
# separate processes, then interrupted by SIGKILL in two ways.  Parts hold 2 rows so that a
# kill lands between parts.
REAL_STUDY = """
[study]
name = "real-components"
seed = 424242
plan = "grid"
retries = 1
[simulation]
duration_s = 3.4
dt_s = 0.002
assumptions = "paper"
[nominal]
fluctuation = "sine"
freq_hz = 3.0
prms_scale = 10.0
alpha_deg = 0.0
beta0_deg = 0.3
[dispersions]
altitude_m = [16000.0, 18000.0, 20000.0, 25000.0]
mach = [6.0, 7.0, 8.0, 9.0, 10.0]
[outputs]
part_rows = 2
flush_interval_s = 0.5
"""
N_REAL = 20
#: columns that depend on the machine, not on the run
NOT_REPRODUCIBLE = ["wall_time_s", "sim_time_s", "worker"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    """Stop a process we started, and anything left in its session (by its group id)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)  # its own session (start_new_session=True)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _wait_port(port: int, timeout_s: float = 60.0) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1.0):
                return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"nothing listens on 127.0.0.1:{port} after {timeout_s} s")


def _stored_ids(out: Path, column: str = "run_id") -> list:
    """Every run id (or another column) in every part file, duplicates kept, read straight
    from the Parquet files."""
    import pyarrow.parquet as pq

    ids = []
    for p in sorted((out / "results").glob("part-*.parquet")):
        ids += pq.read_table(p, columns=[column]).column(0).to_pylist()
    return ids


def _wait_parts(out: Path, proc, n_min: int, timeout_s: float = 120.0) -> list[int]:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if (out / "results").is_dir():
            ids = _stored_ids(out)
            if len(ids) >= n_min:
                return ids
        if proc.poll() is not None:
            raise AssertionError(f"hsv mc run ended (status {proc.returncode}) before {n_min} runs were stored")
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n_min} runs stored after {timeout_s} s")


class DaskCluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 (``python -m
    distributed.cli.*``, which works whether or not the ``dask`` entry point is on PATH).
    Every listening socket, the HTTP ones included, is bound to 127.0.0.1: ``--no-dashboard``
    alone still serves HTTP on 0.0.0.0:8787."""

    def __init__(self, tmp: Path, n_workers: int = 2):
        self.tmp, self.n_workers = tmp, n_workers
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.scheduler = None
        self.workers: list[subprocess.Popen] = []
        self._logs = []

    def _popen(self, args, name):
        log = open(self.tmp / f"{name}.log", "wb")  # noqa: SIM115 - closed by __exit__
        self._logs.append(log)
        return subprocess.Popen(
            [sys.executable, "-m", *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            env=dict(os.environ, JSBSIM_DEBUG="0"),
        )

    def __enter__(self):
        try:
            self.scheduler = self._popen(
                [
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    str(self.port),
                    "--no-dashboard",
                    "--dashboard-address",
                    "127.0.0.1:0",
                ],
                "scheduler",
            )
            _wait_port(self.port)
            for i in range(self.n_workers):
                self.workers.append(
                    self._popen(
                        [
                            "distributed.cli.dask_worker",
                            self.address,
                            "--nthreads",
                            "1",
                            "--no-nanny",
                            "--host",
                            "127.0.0.1",
                            "--no-dashboard",
                            "--dashboard-address",
                            "127.0.0.1:0",
                            "--name",
                            f"w{i}",
                            "--local-directory",
                            str(self.tmp / f"w{i}"),
                        ],
                        f"worker{i}",
                    )
                )
            from distributed import Client

            with Client(self.address, timeout="30s") as c:
                c.wait_for_workers(self.n_workers, timeout=90)
                self.worker_addresses = {v["name"]: k for k, v in c.scheduler_info()["workers"].items()}
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        for p in self.workers + ([self.scheduler] if self.scheduler else []):
            _stop(p)
        for log in self._logs:
            log.close()


def _hsv(*args) -> list[str]:
    return [sys.executable, "-m", "hsv_jsbsim", "mc", *args]


def _assert_same_code(*outs: Path) -> None:
    """Results can only be identical if the same sources ran (a guard for a tree being edited)."""
    codes = {json.loads((o / "manifest.json").read_text())["code_fingerprint"] for o in outs}
    resumed = [json.loads((o / "manifest.json").read_text()).get("resumed_with_code") for o in outs]
    assert len(codes) == 1 and not any(resumed), (
        f"the package sources changed during the test ({codes}, {resumed}): rerun it"
    )


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=NOT_REPRODUCIBLE).reset_index(drop=True)


@pytest.fixture(scope="module")
def real_study(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("study") / "real.toml"
    path.write_text(REAL_STUDY)
    return path


@pytest.fixture(scope="module")
def reference(real_study, tmp_path_factory):
    """The study run uninterrupted through ``hsv mc run --scheduler`` on a real Dask cluster."""
    tmp = tmp_path_factory.mktemp("reference")
    out = tmp / "out"
    with DaskCluster(tmp) as cluster:
        res = subprocess.run(
            _hsv("run", str(real_study), "--out", str(out), "--scheduler", cluster.address),
            capture_output=True,
            text=True,
            timeout=600,
        )
    assert res.returncode == 0, res.stderr
    return out, res


@pytest.mark.slow
def test_a_study_on_an_external_dask_cluster_stores_every_run_once(reference, real_study):
    out, res = reference
    assert sorted(_stored_ids(out)) == list(range(N_REAL))
    df = mc.load_results(out)
    assert (df["error"] == "").all(), df["error"].unique()
    assert df["worker"].str.startswith("tcp://127.0.0.1:").all()
    assert df["worker"].nunique() == 2  # both external workers took runs
    last = res.stderr.strip().splitlines()[-1]  # the progress bar, on stderr
    assert f"{N_REAL}/{N_REAL} [" in last and "0 failed]" in last, res.stderr
    assert f"{N_REAL} runs done (0 failed)" in res.stdout
    st = load_study(real_study)
    pd.testing.assert_frame_equal(
        df[["run_id", "seed", "altitude_m", "mach"]],
        pd.DataFrame({k: [s[k] for s in st.specs()] for k in ("run_id", "seed", "altitude_m", "mach")}),
    )
    # the stored numbers are those of the physics modules for each run's own condition:
    # k_mathieu from one vectorised evaluation over all 20 conditions here ...
    from hsv_jsbsim.jsbsim import simulation
    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.stability import mathieu
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    v = load_vehicle("htv2_like")
    c = fluctuation.mathieu_coefficients(v, df["mach"].to_numpy(), df["altitude_m"].to_numpy(), 0.0)
    k_m = mathieu.growth_rate(c.a, df["prms_scale"].to_numpy() * c.b, 3.0)
    np.testing.assert_allclose(df["k_mathieu"], k_m, rtol=1e-12, atol=1e-15)
    assert (df["k_mathieu"] > 0.1).sum() >= 3 and (df["k_mathieu"] == 0).sum() >= 3
    # ... and a JSBSim run flown again directly with simulation.simulate, in this process,
    # from the run's stored inputs and seed: the same k and the same max |beta|
    row = df.set_index("run_id").loc[13]
    again = simulation.simulate(
        v,
        row["altitude_m"],
        row["mach"],
        alpha_deg=row["alpha_deg"],
        beta0_deg=row["beta0_deg"],
        duration_s=3.4,
        dt_s=0.002,
        fluctuation={"model": "sine", "freq_hz": 3.0, "scale": 10.0},
        seed=int(row["seed"]),
        assumptions="paper",
    )
    assert again.attrs["k_log10_per_s"] == row["k_jsbsim"]
    assert again["beta_deg"].abs().max() == row["max_abs_beta_deg"]
    # any single run re-run alone through the study (hsv mc one) gives the same row
    one = subprocess.run(
        _hsv("one", str(real_study), "--run-id", "7"),
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, JSBSIM_DEBUG="0"),
    )
    assert one.returncode == 0, one.stderr
    got = json.loads(one.stdout)
    ref = df.set_index("run_id").loc[7]
    for k in ("seed", "altitude_m", "mach", "k_jsbsim", "k_mathieu", "k_lateral", "max_abs_beta_deg"):
        assert got[k] == ref[k], k
    assert got["diverged"] == bool(ref["diverged"])


@pytest.mark.slow
def test_a_killed_worker_does_not_lose_runs(real_study, reference, tmp_path):
    out = tmp_path / "out"
    with DaskCluster(tmp_path) as cluster:
        proc = subprocess.Popen(
            _hsv("run", str(real_study), "--out", str(out), "--scheduler", cluster.address, "--no-progress"),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        killed = cluster.worker_addresses["w0"]
        try:
            t_end = time.monotonic() + 120  # until w0 has finished a stored run
            while killed not in _stored_ids(out, column="worker"):
                assert proc.poll() is None and time.monotonic() < t_end, "no run by w0 stored"
                time.sleep(0.05)
            assert len(_stored_ids(out)) < N_REAL, "the kill came too late to test anything"
            victim = cluster.workers[0]
            victim.send_signal(signal.SIGKILL)
            victim.wait(timeout=10)
            _, stderr = proc.communicate(timeout=600)
        finally:
            _stop(proc)
        assert proc.returncode == 0, stderr
    ids = _stored_ids(out)
    assert sorted(ids) == list(range(N_REAL))
    df = mc.load_results(out)
    assert (df["error"] == "").all(), df["error"].unique()
    assert 0 < (df["worker"] == killed).sum() < N_REAL  # it worked, then died mid-study
    _assert_same_code(out, reference[0])
    # bit for bit (issue 16): the runs a dead worker left were redone elsewhere, after other runs
    pd.testing.assert_frame_equal(_comparable(df), _comparable(mc.load_results(reference[0])), check_exact=True)


@pytest.mark.slow
def test_kill_9_of_the_whole_run_then_resume_stores_each_run_exactly_once(real_study, reference, tmp_path, capfd):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        _hsv("run", str(real_study), "--out", str(out), "--workers", "2"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        before = _wait_parts(out, proc, 4)
        proc.send_signal(signal.SIGKILL)  # the client and, with it, its cluster
        proc.wait(timeout=10)
        t_end = time.monotonic() + 30  # its worker processes follow it
        while _group_alive(proc.pid) and time.monotonic() < t_end:
            time.sleep(0.1)
        assert not _group_alive(proc.pid), "worker processes outlived the killed hsv mc run"
    finally:
        _stop(proc)
    partial = _stored_ids(out)
    assert len(partial) == len(set(partial)) and set(before) <= set(partial)
    assert len(partial) < N_REAL, "the kill came too late to test anything"
    refused = run_cli(capfd, "mc", "run", real_study, "--out", out)  # refused before any work: here
    assert refused.returncode == 2 and "pass --resume" in refused.stderr
    res = subprocess.run(
        _hsv("run", str(real_study), "--out", str(out), "--workers", "2", "--resume"),
        capture_output=True,
        text=True,
        timeout=600,
        start_new_session=True,
    )
    assert res.returncode == 0, res.stderr
    assert f"{N_REAL - len(partial)} runs done (0 failed), {len(partial)} already stored" in res.stdout
    ids = _stored_ids(out)
    assert sorted(ids) == list(range(N_REAL))  # each run exactly once
    _assert_same_code(out, reference[0])
    pd.testing.assert_frame_equal(
        _comparable(mc.load_results(out)), _comparable(mc.load_results(reference[0])), check_exact=True
    )


@pytest.mark.slow
def test_summarize_writes_tables_and_figures(reference, tmp_path, capfd):
    res = run_cli(capfd, "mc", "summarize", reference[0], "--out", tmp_path / "s")  # here: not about the process
    assert res.returncode == 0, res.stderr
    names = {Path(line).name for line in res.stdout.split()}
    assert {
        "table_altitude_m.csv",
        "table_mach.csv",
        "k_map.png",
        "k_scatter.png",
        "histograms.png",
        "unstable_fraction.png",
        "summary.md",
    } <= names
    df = mc.load_results(reference[0])
    t = pd.read_csv(tmp_path / "s" / "table_mach.csv")
    assert t["n"].tolist() == [4] * 5 and t["mach"].tolist() == [6.0, 7.0, 8.0, 9.0, 10.0]
    unstable = (df["diverged"].astype(bool) | (df["k_jsbsim"] > 0.002)).groupby(df["mach"]).sum()
    assert t["unstable"].tolist() == unstable.tolist()
    from scipy.stats import binomtest

    for _, r in t.iterrows():
        ci = binomtest(int(r["unstable"]), int(r["n"])).proportion_ci(method="wilson")
        assert r["ci95_low"] == pytest.approx(ci.low) and r["ci95_high"] == pytest.approx(ci.high)


def test_bad_inputs_at_the_command_line_are_one_line_and_status_2(real_study, tmp_path, capfd):
    """Refused before any work (the command in this process, its file descriptors' output)."""
    bad = tmp_path / "bad.toml"
    bad.write_text(
        REAL_STUDY.replace(
            "mach = [6.0, 7.0, 8.0, 9.0, 10.0]", 'mach = {dist = "uniform", low = 4.0, high = 9.0}'
        ).replace('plan = "grid"', 'plan = "lhs"\nruns = 8')
    )
    res = run_cli(capfd, "mc", "run", bad, "--out", tmp_path / "o")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0
    assert "mach: the uniform distribution [4, 9] lies outside the flight envelope" in res.stderr
    assert not (tmp_path / "o").exists()
    res = run_cli(
        capfd, "mc", "run", real_study, "--out", tmp_path / "o", "--scheduler", f"tcp://127.0.0.1:{_free_port()}"
    )
    assert res.returncode == 2 and "unreachable" in res.stderr


# ============================================================================ envelope, CG, histories
def test_the_example_studies_parse_and_smoke_is_12_runs_over_altitude_and_mach():
    studies = sorted((REPO / "data" / "studies").glob("*.toml"))
    assert len(studies) >= 3
    for path in studies:
        st = load_study(path)
        assert st.n_runs >= 1 and st.source_text == path.read_text()
    smoke = load_study(REPO / "data" / "studies" / "smoke.toml")
    assert smoke.n_runs == 12 and smoke.sampled == ["altitude_m", "mach"]


def test_the_envelope_is_the_aircraft_tables_and_distributions_must_stay_inside():
    from hsv_jsbsim.jsbsim import simulation

    env = flight_envelope("htv2_like")
    tables = simulation.aircraft_envelope(simulation.resolve_aircraft("htv2_like").xml_path)
    assert env["mach"] == tables["mach"] and env["alpha_deg"] == tables["alpha_deg"]
    assert env["beta0_deg"] == tables["beta_deg"] and env["altitude_m"] == (0.0, 86000.0)
    lo, hi = env["mach"]
    ok = f'mach = {{dist = "uniform", low = {lo}, high = {hi}}}'
    assert load_study(study_text(ok, study='plan = "random"\nruns = 3')).n_runs == 3
    cases = [
        (f'mach = {{dist = "uniform", low = {lo}, high = {hi + 0.5}}}', "mach: the uniform distribution"),
        ('mach = {dist = "normal", mean = 10.0, std = 0.1}', "normal distribution is unbounded"),
        (f"beta0_deg = [1.0, {env['beta0_deg'][1] + 1}]", "beta0_deg: the list"),
        (
            f'alpha_deg = {{dist = "truncnorm", mean = 0.0, std = 1.0, low = {env["alpha_deg"][0] - 1}, high = 1.0}}',
            "alpha_deg: the truncnorm distribution",
        ),
    ]
    for disp, message in cases:
        with pytest.raises(InputError, match=message):
            load_study(study_text(disp, study='plan = "random"\nruns = 3'))
    with pytest.raises(InputError, match=r"holds 2\.5 periods"):
        load_study(study_text("mach = [8.0]", nominal="freq_hz = 1.25"))


@pytest.mark.slow
def test_a_cg_offset_moves_the_cg_of_the_jsbsim_aircraft_by_that_much():
    from hsv_jsbsim.batch import worker as mcrun
    from hsv_jsbsim.jsbsim import simulation
    from hsv_jsbsim.jsbsim.aircraft import load_aircraft

    cache: dict = {}
    cg_x_in = []
    for offset in (0.0, 0.05):
        ref = simulation.resolve_aircraft(mcrun._vehicle("htv2_like", offset, cache))
        fdm = load_aircraft(ref.root_dir, ref.name)
        fdm["ic/h-sl-ft"], fdm["ic/mach"] = 65000.0, 8.0
        fdm.run_ic()  # JSBSim computes the mass balance here
        cg_x_in.append(fdm["inertia/cg-x-in"])
        mass = fdm["inertia/mass-slugs"]
    # JSBSim's structural x points aft, in inches: a CG 5 cm forward is 0.05/0.0254 in less
    # (JSBSim converts metres to inches with 39.3700787, 2e-9 off the exact 1/0.0254)
    assert cg_x_in[1] - cg_x_in[0] == pytest.approx(-0.05 / 0.0254, rel=1e-8)
    assert mcrun._vehicle("htv2_like", 0.05, cache).mass_properties().mass == pytest.approx(
        mcrun._vehicle("htv2_like", 0.0, cache).mass_properties().mass
    )
    assert mass > 0


@pytest.mark.slow
def test_time_histories_are_kept_when_asked_one_file_per_run(tmp_path):
    text = REAL_STUDY.replace(
        "[dispersions]\naltitude_m = [16000.0, 18000.0, 20000.0, 25000.0]\nmach = [6.0, 7.0, 8.0, 9.0, 10.0]",
        "[dispersions]\nmach = [7.0, 9.0]",
    ).replace("part_rows = 2", "part_rows = 2\nsave_histories = true")
    st = load_study(text)
    assert st.n_runs == 2 and st.save_histories
    mc.run_study(st, tmp_path / "o", workers=1, progress=False)
    df = mc.load_results(tmp_path / "o")
    import pyarrow.parquet as pq

    files = sorted((tmp_path / "o" / "histories").glob("run-*.parquet"))
    assert [f.name for f in files] == ["run-0000000.parquet", "run-0000001.parquet"]
    for f, (_, row) in zip(files, df.iterrows(), strict=True):
        h = pd.read_parquet(f)
        assert {"time_s", "beta_deg", "N_injected_Nm"} <= set(h.columns)
        if not row["diverged"]:
            assert h["time_s"].iloc[-1] == pytest.approx(3.4, abs=0.003)
        assert h["beta_deg"].abs().max() == row["max_abs_beta_deg"]
        meta = json.loads(pq.read_schema(f).metadata[b"hsv_jsbsim_run"])
        assert meta["run_id"] == row["run_id"] and meta["attrs"]["mach"] == row["mach"]


# ============================================================================ summaries
def test_summary_tables_count_unstable_runs_with_the_wilson_interval_closed_form():
    """The per-value table on a synthetic store: counts by hand, and the 95 % Wilson score
    interval from its closed form (Wilson 1927), not from scipy."""
    from scipy.stats import norm

    from hsv_jsbsim.batch import summary

    k = [0.01, 0.0, 0.05, -0.01, math.nan, 0.0]
    df = pd.DataFrame(
        {
            "altitude_m": [20000.0] * 3 + [30000.0] * 3,
            "k_jsbsim": k,
            "k_mathieu": [0.0] * 6,
            "k_lateral": [math.nan] * 6,
            "max_abs_beta_deg": [1.0] * 6,
            "diverged": pd.array([False, True, False, False, None, False], dtype="boolean"),
            "error": ["", "", "", "", "RuntimeError: x", ""],
        }
    )
    df.attrs.update(sampled=["altitude_m"], study_name="s", n_runs=6, plan="grid")
    t = summary.dispersion_table(summary.classify(df, 0.002), "altitude_m")
    assert t["n"].tolist() == [3, 3] and t["failed"].tolist() == [0, 1]
    assert t["unstable"].tolist() == [3, 0]  # k > 0.002 or diverged; failed never
    z = norm.ppf(0.975)
    for (_, r), (s, n) in zip(t.iterrows(), [(3, 3), (0, 2)], strict=True):
        p = s / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        assert r["ci95_low"] == pytest.approx(centre - half, abs=1e-12)
        assert r["ci95_high"] == pytest.approx(centre + half, abs=1e-12)
    text = summary.summary_markdown(summary.classify(df, 0.002), {"altitude_m": t}, 0.002)
    assert "| 20000 | 3 | 0 |" in text and "| 30000 | 3 | 1 |" in text
    assert "unstable (diverged or k_jsbsim > 0.002 log10/s): 3 of 5" in text


@pytest.mark.slow
def test_a_real_row_carries_the_mechanism_and_the_interval_of_k():
    """One smoke run (30 km, Mach 8, shortened): its row has every store column, the interval
    brackets k_jsbsim, the verdict is one of the estimator's, and the mechanisms are those of
    the stability.mechanism functions applied to the row's own numbers (the 1-DOF a < 0 at the
    trim alpha: a static divergence; the 4-state model with the roll hold: stable)."""
    import math

    from hsv_jsbsim.batch import worker
    from hsv_jsbsim.prms.levels import mathieu_coefficients
    from hsv_jsbsim.stability.growth import VERDICTS
    from hsv_jsbsim.stability.mechanism import MECHANISMS, paper_mechanism, run_mechanism
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    smoke = load_study(REPO / "data" / "studies" / "smoke.toml")
    spec = next(s for s in smoke.specs() if s["altitude_m"] == 30000.0 and s["mach"] == 8.0)
    spec = dict(spec, duration_s=4.0)
    out = worker.evaluate(spec, {})
    row = mc._complete_row(spec, dict(out, error="", wall_time_s=0.0, worker="here"))
    assert set(row) == set(schema().names)
    lo, hi = row["k_jsbsim_ci_lo"], row["k_jsbsim_ci_hi"]
    assert lo <= row["k_jsbsim"] <= hi and row["k_jsbsim_verdict"] in VERDICTS
    a = float(mathieu_coefficients(load_vehicle("htv2_like"), 8.0, 30000.0, row["alpha_trim_deg"]).a)
    # the default's fitted fins keep the 1-DOF a > 0 at the trim alpha here (the 0.1 fins made it
    # negative: tests/test_mechanism.py); the row's paper mechanism is the one of its a and k
    assert a > 0 and row["mechanism_paper"] == paper_mechanism(a, row["k_mathieu"]) != "static_divergence"
    assert row["mechanism_linear"] == "stable" and row["k_lateral_unforced"] < 0
    assert row["mechanism"] in MECHANISMS
    assert row["mechanism"] == run_mechanism(
        row["mechanism_linear"], departed=row["diverged"], saturated_share=row["saturated_share"]
    )
    assert 0.0 <= row["saturated_share"] <= 1.0 and row["resonance_bounded"] is None
    assert math.isnan(row["saturation_amplitude_deg"]) or row["saturation_amplitude_deg"] > 0
