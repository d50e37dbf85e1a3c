"""Batch Monte Carlo over the flight envelope: many JSBSim runs, on Dask, resumable.

A study file (:mod:`hsv_jsbsim.batch.study`) gives the dispersions and the sampling plan; every run is
one call of :func:`run_one` on a picklable run specification (a dict made by
:meth:`Study.specs`), which returns one result row (a dict).  :func:`run_study` sends the runs to
Dask, by default a :class:`distributed.LocalCluster` of single-threaded worker processes (as many
as cores, or ``workers``), or to an existing cluster (``scheduler="tcp://HOST:PORT"``, the
same study unchanged); it writes each finished row to the Parquet store of
:mod:`hsv_jsbsim.batch.store` as runs complete and shows a progress bar on stderr
(:func:`hsv_jsbsim.io.progress.progress`: runs done of the total, failed runs, rate, elapsed time
and ETA).

What happens to a run:

* the JSBSim FDM cannot be pickled, so everything JSBSim is built inside the worker process:
  the vehicle and its JSBSim aircraft (resolved, or written once, on the worker's first run of
  that vehicle) are kept between runs there (one cache per worker thread), and so is the
  loaded ``FGFDMExec`` of each aircraft
  (:class:`hsv_jsbsim.jsbsim.fdm.FDMPool`: built in the worker on its first run, reset for each
  later one so that a run's numbers are bit for bit those of a freshly loaded FDM,
  :func:`hsv_jsbsim.jsbsim.fdm.reset_state`);
* an exception in a run makes Dask re-run it, up to the study's ``retries`` (an
  :class:`~hsv_jsbsim.errors.InputError`, a condition the physics refuses such as one the glider
  cannot be trimmed at, is deterministic and recorded at once); a worker that dies
  (a crash, ``kill -9``) has its tasks rescheduled on the other workers by the Dask scheduler
  (up to ``distributed.scheduler.allowed-failures`` deaths per task, 3 by default); a run that
  still fails is stored with its error text and NaN results, and the batch goes on;
* a Dask scheduler that dies (or whose connection breaks) ends the study within seconds:
  :class:`ClusterLost`, one line saying how many runs are stored and the command that resumes
  (every run whose result had reached this process is stored first; Dask cancels the rest, and
  they are never stored as failures); so does an external cluster left without a worker for
  :data:`WORKER_WAIT_S`;
* the workers fly the runs only: this process adds the reduced-model predictions
  (``k_mathieu``, ``k_lateral``, the mechanisms) to the runs of a part just before it writes
  the part, for all of them at once (:func:`hsv_jsbsim.batch.worker.predict_rows`; each row bit
  for bit that run's own), and builds the predictions' one-time set-up while the first runs
  fly; a prediction that raises stores its run as failed with that error;
* the row holds the run id and seed, every input, ``k_jsbsim`` (the growth rate of beta in the
  JSBSim run, :func:`hsv_jsbsim.stability.growth.growth_rate`), ``k_mathieu`` (the 1-DOF Mathieu/Floquet
  prediction for the same condition: :func:`hsv_jsbsim.stability.mathieu.growth_rate` of the a, b of
  :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`, Wei & Huang Eq. 9), ``k_lateral`` (the
  4-state lateral Floquet model of :mod:`hsv_jsbsim.stability.lateral`), max |beta|, the diverged flag,
  the error text and the wall time.

``--resume`` submits only the ids not yet stored, so after a ``kill -9`` at any moment and a
resume the store holds every run exactly once, with the numbers an uninterrupted study gives,
bit for bit: each run depends only on its own spec and seed, not on the worker, the runs that
worker flew before, the number of workers or the cluster (``tests/test_determinism.py``).
"""

from __future__ import annotations

import logging
import math
import socket
import sys
import time
from concurrent.futures import CancelledError
from pathlib import Path
from urllib.parse import urlparse

from hsv_jsbsim import __version__
from hsv_jsbsim.batch import worker
from hsv_jsbsim.batch.cluster import Background, check_workers_option, close_local_cluster, start_local_cluster
from hsv_jsbsim.batch.envelope import check_envelope, flight_envelope
from hsv_jsbsim.batch.fingerprint import code_fingerprint
from hsv_jsbsim.batch.store import ResultStore, load_results
from hsv_jsbsim.batch.study import INPUTS, Study, load_study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.progress import progress as progress_bar

__all__ = [
    "run_one",
    "run_study",
    "load_results",
    "check_scheduler",
    "ClusterLost",
    "StudyOutcome",
    "check_envelope",
    "flight_envelope",
]

#: Seconds allowed to reach a ``--scheduler`` address before it is declared unreachable.
SCHEDULER_TIMEOUT_S = 5.0
#: Seconds to wait for the first worker of an external cluster.
WORKER_WAIT_S = 60.0
#: Times a finished run whose result cannot be fetched is waited for again before its fetch
#: error is stored (a result lost with its worker is recomputed by the scheduler).
MAX_REQUEUE = 5
#: Seconds between two progress lines when stderr is not a terminal (a log file, CI).
PROGRESS_INTERVAL_S = 10.0
#: Seconds between two checks that the cluster still has workers, while no run finishes.
HEALTH_INTERVAL_S = 1.0


class ClusterLost(InputError):
    """The Dask cluster went away in the middle of a study: its scheduler died or the connection
    to it broke, or it kept no worker for :data:`WORKER_WAIT_S`.  Not a bug, not lost work: what
    had finished is stored, and the message says how to resume.  (An :class:`InputError`, so that
    ``hsv`` reports it in one line with exit status 2, like a full disk.)"""


class _Gone(Exception):
    """Raised inside :func:`run_study` when the cluster is gone; ``what`` says how."""

    def __init__(self, what: str):
        super().__init__(what)
        self.what = what


def _note(stream, text: str) -> None:
    """One line for the user on ``stream`` (stderr by default), prefixed ``hsv mc run:``."""
    print(f"hsv mc run: {text}", file=sys.stderr if stream is None else stream, flush=True)


class _QuietDask:
    """Silence the ``distributed`` loggers of this process while a study runs (a lost scheduler
    makes the client log its reconnection attempts with tracebacks; :class:`ClusterLost` says it
    in one line), and restore their levels after."""

    def __enter__(self):
        import distributed  # noqa: F401 - its import configures the levels this overrides

        names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
        self._levels = {n: logging.getLogger(n).level for n in names}
        for n in names:
            logging.getLogger(n).setLevel(logging.CRITICAL + 1)
        return self

    def __exit__(self, *exc):
        for n, level in self._levels.items():
            logging.getLogger(n).setLevel(level)


def _connected(client) -> bool:
    """False once ``client`` has lost its scheduler (reconnecting, closing or closed), after
    waiting out a reconnection in progress (at most the client's connect timeout)."""
    deadline = time.monotonic() + SCHEDULER_TIMEOUT_S + 1.0
    while getattr(client, "status", "running") in ("connecting", "newly-created") and time.monotonic() < deadline:
        time.sleep(0.05)
    return getattr(client, "status", "running") == "running"


# ============================================================================ per-run work
#: What runs in a worker process lives in :mod:`hsv_jsbsim.batch.worker` (a worker imports that
#: module, not this one); the old private names stay here.
_worker_cache = worker.worker_cache
_run_without_predictions = worker.run_without_predictions
_worker_address = worker.worker_address
_run_on_worker = worker.run_on_worker
_worker_info = worker.worker_info


def run_one(spec: dict) -> dict:
    """Run one Monte Carlo case and return its result row.

    ``spec`` is a dict from :meth:`hsv_jsbsim.batch.study.Study.specs`: ``run_id``, ``seed``, every
    input of :data:`hsv_jsbsim.batch.study.INPUTS` (``altitude_m`` [m], ``mach``, ``alpha_deg``,
    ``cg_offset_m`` [m], ``prms_scale``, ``fluctuation``, ``freq_hz`` [Hz], ``beta0_deg``),
    ``vehicle``, ``duration_s``, ``dt_s``, ``assumptions`` and ``save_history``.  Returns a dict
    with the store's output columns (growth rates in log10/s, ``max_abs_beta_deg``,
    ``diverged``, ``wall_time_s``, ``sim_time_s``) and, when ``save_history``, the time history
    as a DataFrame under ``"history"``.  Any exception propagates (Dask retries the run).
    (A study's workers run :func:`hsv_jsbsim.batch.worker.run_without_predictions` instead, and
    its client adds the predictions: the same row, bit for bit.)
    """
    t0 = time.perf_counter()
    row = worker.evaluate(spec, worker.worker_cache())
    row["wall_time_s"] = time.perf_counter() - t0
    return row


# ============================================================================ scheduler
def check_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> str:
    """InputError unless ``address`` (``tcp://HOST:PORT``) accepts a connection within
    ``timeout_s``; returns the address."""
    if not isinstance(address, str) or "://" not in address:
        raise InputError(f"scheduler address {address!r} must look like tcp://HOST:PORT")
    url = urlparse(address)
    if url.scheme != "tcp":
        raise InputError(f"scheduler address {address!r}: only tcp:// is supported")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host, port = None, None
    if not host or not port:
        raise InputError(f"scheduler address {address!r} must look like tcp://HOST:PORT")
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        raise InputError(f"scheduler {address} is unreachable ({exc.strerror or exc}) within {timeout_s:g} s") from None
    return address


# ============================================================================ progress bar
def _progress(
    total: int, done: int, failed: int, stream=None, enabled: bool = True, min_interval_s: float = PROGRESS_INTERVAL_S
):
    """The study's progress bar (:func:`hsv_jsbsim.io.progress.progress`) at ``done`` of ``total``
    runs (``done`` already stored), with ``failed`` in its postfix; the rate and the ETA are
    the average over this session's runs (``smoothing=0``)."""
    bar = progress_bar(
        total,
        desc="hsv mc run",
        unit="runs",
        enabled=enabled,
        min_interval_s=0.1 if min_interval_s is None else min_interval_s,
        file=sys.stderr if stream is None else stream,
        initial=done,
        smoothing=0,
        miniters=1,
        postfix=f"{failed} failed",
    )
    return bar


def _advance(bar, done: int, failed: int) -> None:
    """Move ``bar`` to ``done`` runs, ``failed`` of them failed."""
    bar.set_postfix_str(f"{failed} failed", refresh=False)
    if done > bar.n:
        bar.update(done - bar.n)


def _close_progress(bar) -> None:
    """Close the bar (:mod:`hsv_jsbsim.io.progress` prints the final state on a terminal and in
    the line form alike)."""
    bar.close()


# ============================================================================ the batch
class StudyOutcome:
    """What :func:`run_study` did: counts, the store folder and times [s]: ``elapsed_s`` in
    all, ``startup_s`` starting or connecting to the cluster (and the workers' imports),
    ``run_phase_s`` from then to the last row written (opening the store, sampling, submitting,
    running, predicting, writing; the rest of ``elapsed_s`` is closing the cluster), and
    ``predictions_s``, the time this process spent on the reduced-model predictions (their
    one-time set-up while the cluster starts, each part's while the workers fly the next runs)."""

    def __init__(
        self,
        out_dir,
        n_runs,
        n_skipped,
        n_done,
        n_failed,
        elapsed_s,
        n_workers,
        startup_s=0.0,
        run_phase_s=0.0,
        predictions_s=0.0,
    ):
        self.out_dir, self.n_runs, self.n_skipped = Path(out_dir), n_runs, n_skipped
        self.n_done, self.n_failed, self.elapsed_s = n_done, n_failed, elapsed_s
        self.n_workers, self.startup_s, self.run_phase_s = n_workers, startup_s, run_phase_s
        self.predictions_s = predictions_s

    def __repr__(self):
        return (
            f"StudyOutcome(out_dir={str(self.out_dir)!r}, n_runs={self.n_runs}, "
            f"skipped={self.n_skipped}, done={self.n_done}, failed={self.n_failed}, "
            f"elapsed_s={self.elapsed_s:.2f}, workers={self.n_workers})"
        )


_failed_row = worker.failed_row


def _complete_row(spec: dict, out: dict) -> dict:
    """The store row: identity and inputs from the spec (authoritative), outputs from the run."""
    row: dict[str, object] = {"run_id": int(spec["run_id"]), "seed": int(spec["seed"])}
    for k in INPUTS:
        row[k] = spec[k]
    for k in (
        "k_jsbsim",
        "k_mathieu",
        "k_lateral",
        "k_jsbsim_ci_lo",
        "k_jsbsim_ci_hi",
        "k_lateral_unforced",
        "saturated_share",
        "saturation_amplitude_deg",
        "max_abs_beta_deg",
        "alpha_trim_deg",
        "wall_time_s",
        "sim_time_s",
    ):
        v = out.get(k, math.nan)
        row[k] = math.nan if v is None else float(v)
    for k in ("k_jsbsim_verdict", "mechanism", "mechanism_linear", "mechanism_paper"):
        row[k] = str(out.get(k) or "")
    rb = out.get("resonance_bounded")
    row["resonance_bounded"] = None if rb is None else bool(rb)
    d = out.get("diverged")
    row["diverged"] = None if d is None else bool(d)
    row["error"] = str(out.get("error") or "")
    row["note"] = str(out.get("note") or "")
    row["worker"] = str(out.get("worker") or "")
    return row


def run_study(
    study,
    out_dir,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    run_fn=None,
    stream=None,
    client=None,
) -> StudyOutcome:
    """Run a study (a :class:`Study` or the path of its TOML file) into ``out_dir``.

    ``workers``: the number of single-threaded worker processes of the local cluster (default:
    the number of cores); ``scheduler``: ``tcp://HOST:PORT`` of an existing Dask scheduler to use
    instead (its workers must import this package); ``client``: a connected
    :class:`distributed.Client` to use instead of either, left open (``hsv reproduce`` shares
    one cluster between its stages: :class:`hsv_jsbsim.batch.cluster.SharedCluster`);
    ``resume``: continue a study already in ``out_dir``, running only the ids not yet stored.
    ``run_fn`` replaces :func:`run_one` (a picklable top-level callable with the same contract,
    for tests of the machinery).  Every bad input raises InputError before any run starts.
    Returns a :class:`StudyOutcome`.
    """
    if client is not None and (workers is not None or scheduler is not None):
        raise InputError("give a Dask client, or --workers / --scheduler, not both")
    study, done = _prepare(study, out_dir, workers, scheduler, resume)
    if len(done) >= study.n_runs:  # nothing left: no cluster needed
        return _nothing_left(study, out_dir, resume, progress, stream)
    run_fn = run_one if run_fn is None else run_fn
    t_start = time.monotonic()
    given = client
    cluster = store = bar = collector = None
    gone = None
    cache: dict = {}  # the predictions' vehicles and models in this process
    # the predictions' one-time set-up (seconds for "full": the SAS gain schedule) while the
    # cluster starts, so that parts stream as runs finish from the first one on
    warm = Background(_warm_predictions, run_fn, study, done, cache)
    quiet = _QuietDask().__enter__()
    try:
        if given is None:
            cluster, client = _connect(scheduler, workers, progress, stream)
        try:
            code = _check_workers(client, run_fn)
            n_workers = len(client.nthreads())
        except (OSError, CancelledError) as exc:  # the scheduler went away while we asked it
            if _connected(client):
                raise
            raise _Gone(f"while checking its workers ({type(exc).__name__})") from None
        warm.join()
        t_submit = time.monotonic()
        # the cluster is up and checked: now open (or start) the store, sample, submit
        store = ResultStore.create(out_dir, study, resume=resume, code=code)
        for text in store.notes:
            _note(stream, text)
        stored, stored_failed = store.stored_ids(), store.n_failed()
        bar = _progress(study.n_runs, len(stored), stored_failed, stream, enabled=progress)
        collector = _Collector(store, study.config["outputs"], bar, len(stored), stored_failed, client, cache)
        collector.predictions_s = warm.elapsed_s
        collector.collect(_submit(client, study, stored, run_fn))
        run_phase_s = time.monotonic() - t_submit
    except _Gone as exc:
        gone = exc
    finally:
        try:
            _finish(collector, bar, None if given is not None else client, cluster, store)
        finally:
            if gone is None:  # a lost client logs its cancelled reconnection later still
                quiet.__exit__(None, None, None)
    if gone is not None:
        raise ClusterLost(_lost_message(gone.what, scheduler, study, out_dir, store, collector)) from None
    assert collector is not None  # set before any run is submitted; only a lost cluster leaves it unset
    return StudyOutcome(
        out_dir,
        study.n_runs,
        len(stored),
        collector.n_done,
        collector.n_failed,
        time.monotonic() - t_start,
        n_workers,
        t_submit - t_start,
        run_phase_s,
        collector.predictions_s,
    )


def _warm_predictions(run_fn, study: Study, done: set[int], cache: dict) -> None:
    """:func:`hsv_jsbsim.batch.worker.warm_predictions` for the first run not yet stored (only for
    the real :func:`run_one`: a replaced ``run_fn`` has no predictions to add)."""
    if run_fn is not run_one:
        return
    first = next((i for i in range(study.n_runs) if i not in done), None)
    if first is not None:
        worker.warm_predictions(study.spec(first), cache)


def _lost_message(what: str, scheduler, study: Study, out_dir, store, collector) -> str:
    """The one line of :class:`ClusterLost`: what happened, what is stored, how to resume."""
    where = f"the Dask scheduler {scheduler}" if scheduler else "the local Dask cluster"
    n_stored = len(store.stored_ids()) if store is not None else 0
    new = f", {collector.n_done} of them in this session" if collector is not None else ""
    src = study.source_path or "STUDY.toml"
    again = f" --scheduler {scheduler}" if scheduler else ""
    return (
        f"lost {where} {what}: {n_stored} of {study.n_runs} runs are stored in {out_dir}{new}; "
        f"start the cluster again, then resume with: hsv mc run {src} --out {out_dir} --resume{again}"
    )


def _prepare(study, out_dir, workers, scheduler, resume) -> tuple[Study, set[int]]:
    """Every check that needs no cluster, writing nothing: the study (parsed if a path), the
    worker options, the scheduler's address and the results folder.  Returns the study and
    the run ids already stored."""
    if not isinstance(study, Study):
        study = load_study(study)
    if workers is not None and scheduler is not None:
        raise InputError("give either --workers (local cluster) or --scheduler, not both")
    check_workers_option(workers)
    if scheduler is not None:
        check_scheduler(scheduler)
    existing = ResultStore.check(out_dir, study, resume=resume)  # before starting anything
    done = ResultStore.open(out_dir).stored_ids() if existing is not None else set()
    return study, done


def _nothing_left(study: Study, out_dir, resume: bool, progress: bool, stream) -> StudyOutcome:
    """A resumed study whose runs are all stored: show the final progress line, run nothing."""
    store = ResultStore.create(out_dir, study, resume=resume)
    try:
        for text in store.notes:
            _note(stream, text)
        n_stored = len(store.stored_ids())
        _close_progress(_progress(study.n_runs, n_stored, store.n_failed(), stream, enabled=progress))
    finally:
        store.close()
    return StudyOutcome(out_dir, study.n_runs, n_stored, 0, 0, 0.0, 0)


def _connect(scheduler: str | None, workers: int | None, progress: bool, stream):
    """``(cluster, client)``: a new local cluster of ``workers`` single-threaded processes
    (cluster None when connecting to ``scheduler`` instead)."""
    from distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"scheduler {scheduler} is unreachable: {exc}") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except TimeoutError:
            _close_client(client)
            raise InputError(f"scheduler {scheduler} has no workers (waited {WORKER_WAIT_S:g} s)") from None
        except (OSError, CancelledError) as exc:
            _close_client(client)
            raise InputError(f"scheduler {scheduler} went away while waiting for its workers ({exc})") from None
        return None, client
    cluster, client = start_local_cluster(workers)
    if progress:
        print(f"Dask dashboard: {client.dashboard_link}", file=sys.stderr if stream is None else stream)
    return cluster, client


def _check_workers(client, run_fn) -> str:
    """InputError unless every worker runs this package's version and one source tree;
    returns that source fingerprint (this process's for a replaced ``run_fn``)."""
    try:
        infos = client.run(worker.worker_info) if run_fn is run_one else {}
    except ImportError as exc:
        raise InputError(f"a worker of the cluster cannot import hsv_jsbsim: {exc}") from None
    bad = {w: i["version"] for w, i in infos.items() if i["version"] != __version__}
    if bad:
        w, v = next(iter(bad.items()))
        raise InputError(f"worker {w} runs hsv_jsbsim {v}, this client {__version__}")
    codes = sorted({i["code"] for i in infos.values()})
    if len(codes) > 1:
        raise InputError(
            f"the workers run different hsv_jsbsim sources (fingerprints "
            f"{', '.join(codes)}): restart them so one study runs one code"
        )
    return codes[0] if codes else code_fingerprint()


def _submit(client, study: Study, stored: set[int], run_fn) -> dict:
    """Submit every run not yet stored; returns ``{future key: (future, spec)}``.  The real
    :func:`run_one` runs without its predictions on the workers (the collector adds them)."""
    tag = study.fingerprint()[:12]
    task = worker.run_without_predictions if run_fn is run_one else run_fn
    futures = {}
    for s in study.specs():
        if s["run_id"] in stored:
            continue
        f = client.submit(
            worker.run_on_worker, task, s, key=f"hsv-mc-{tag}-{s['run_id']}", retries=study.retries, pure=False
        )
        futures[f.key] = (f, s)
    return futures


class _Collector:
    """Collects finished runs as they complete and writes them to the store in parts of
    ``part_rows`` rows, or sooner after ``flush_interval_s`` seconds."""

    def __init__(
        self, store: ResultStore, outputs: dict, bar, n_stored: int, n_stored_failed: int, client=None, cache=None
    ):
        self.store, self.bar, self.client = store, bar, client
        self.part_rows, self.flush_interval_s = outputs["part_rows"], outputs["flush_interval_s"]
        self.n_stored = n_stored
        self.n_stored_failed = int(n_stored_failed)
        self.n_done = self.n_failed = 0
        self.buffer: list[tuple[dict, dict]] = []  # (spec, run output) until the next part
        self.first_buffered: float | None = None
        self.cache: dict = {} if cache is None else cache  # the predictions' vehicles and models
        self.predictions_s = 0.0  # time spent predicting in this process
        self.requeued: dict[str, int] = {}
        self._health_t = time.monotonic()
        self._workerless_since: float | None = None

    def _check_health(self) -> None:
        """Raise :class:`_Gone` when the client has lost its scheduler, or when the cluster has
        had no worker for :data:`WORKER_WAIT_S` (checked every :data:`HEALTH_INTERVAL_S`)."""
        if self.client is None or time.monotonic() - self._health_t < HEALTH_INTERVAL_S:
            return
        self._health_t = time.monotonic()
        if not _connected(self.client):
            raise _Gone("(the connection to it broke)")
        try:
            n = len(self.client.nthreads())
        except (OSError, CancelledError):
            if not _connected(self.client):
                raise _Gone("(the connection to it broke)") from None
            raise
        if n:
            self._workerless_since = None
        elif self._workerless_since is None:
            self._workerless_since = time.monotonic()
        elif time.monotonic() - self._workerless_since > WORKER_WAIT_S:
            raise _Gone(f"(it has had no worker for {WORKER_WAIT_S:g} s)")

    def collect(self, futures: dict) -> None:
        """Wait for every future of ``futures`` (from :func:`_submit`), storing each row."""
        from distributed import as_completed

        ac = as_completed([f for f, _ in futures.values()])
        while not ac.is_empty():
            batch = ac.next_batch(block=False)
            if not batch:
                self._check_health()
                time.sleep(0.05)
            for f in batch:
                out = self._result(f)
                if out is None:  # to be fetched again
                    ac.add(f)
                    continue
                spec = futures.pop(f.key)[1]
                f.release()
                self._add(spec, out)
            self.flush(force=False)
            _advance(self.bar, self.n_stored + self.n_done, self.n_stored_failed + self.n_failed)
        self.flush(force=True)

    def _result(self, f) -> dict | None:
        """The output of a completed future, a failed row, or None when its result was lost
        with its worker and the scheduler computes it again."""
        if f.status == "error":
            return _failed_row(f.exception())
        if f.status == "cancelled":
            # not the run's doing: the client lost its scheduler (Dask cancels every future),
            # or the cluster dropped it; never stored as a failure (a resume runs it)
            if self.client is not None and self.client.status == "running":
                raise _Gone("(it cancelled a run)")
            raise _Gone("(the connection to it broke)")
        if f.status != "finished":
            # "lost"/"pending": it finished on a worker that died before its result was
            # fetched, and the scheduler is computing it again: wait for that
            self.requeued[f.key] = self.requeued.get(f.key, 0) + 1
            return None
        try:
            return f.result()
        except Exception as exc:  # noqa: BLE001 - lost after the status check
            self.requeued[f.key] = self.requeued.get(f.key, 0) + 1
            if self.requeued[f.key] <= MAX_REQUEUE:
                return None
            return _failed_row(exc)

    def _add(self, spec: dict, out: dict) -> None:
        self.n_done += 1
        self.n_failed += bool(out.get("error"))
        self.buffer.append((spec, out))
        if self.first_buffered is None:
            self.first_buffered = time.monotonic()

    def flush(self, force: bool) -> None:
        """Write the buffered runs as one part when full, old enough or ``force``: their
        predictions first (:meth:`_predict`), then each saved history, then the rows."""
        if not self.buffer:
            return
        first = self.first_buffered  # set with the first buffered row
        age_s = 0.0 if first is None else time.monotonic() - first
        if force or len(self.buffer) >= self.part_rows or age_s >= self.flush_interval_s:
            self._predict()
            rows = []
            for spec, out in self.buffer:
                history = out.pop("history", None)
                if history is not None:
                    self.store.write_history(spec["run_id"], history)
                rows.append(_complete_row(spec, out))
            self.store.write_rows(rows)
            self.buffer, self.first_buffered = [], None

    def _predict(self) -> None:
        """The reduced-model predictions of the buffered runs that lack them, all at once
        (:func:`hsv_jsbsim.batch.worker.predict_rows`); a run whose prediction raised is stored
        as failed with that error, as if its worker had raised it (an InputError at once; any
        other error is not the run's to retry here: it would raise again)."""
        pending = [i for i, (_, out) in enumerate(self.buffer) if worker.PENDING in out]
        if not pending:
            return
        t0 = time.perf_counter()
        try:
            errors = worker.predict_rows([self.buffer[i][1] for i in pending], self.cache)
        finally:
            self.predictions_s += time.perf_counter() - t0
        for i, err in zip(pending, errors, strict=True):
            if err is not None:
                spec, out = self.buffer[i]
                self.buffer[i] = (spec, dict(_failed_row(err), worker=out.get("worker", "")))
                self.n_failed += 1


def _finish(collector, bar, client, cluster, store) -> None:
    """Keep what finished (an interrupted study: Ctrl-C, SIGTERM), close the progress bar, the
    client, the cluster and the store's lock."""
    try:
        if collector is not None and store is not None:
            collector.flush(force=True)
    finally:
        if bar is not None:
            _close_progress(bar)
        try:
            if cluster is not None:
                close_local_cluster(client, cluster, timeout_s=SCHEDULER_TIMEOUT_S)
            elif client is not None:
                _close_client(client)
        finally:
            if store is not None:
                store.close()


def _close_client(client) -> None:
    """Close the Dask client within :data:`SCHEDULER_TIMEOUT_S` (a lost scheduler would
    otherwise be waited for); an error closing it is not the study's."""
    try:
        client.close(timeout=SCHEDULER_TIMEOUT_S)
    except Exception:  # the client of a dead scheduler
        logging.getLogger(__name__).debug("closing the Dask client failed", exc_info=True)
