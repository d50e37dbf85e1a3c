"""Batch Monte Carlo over the flight envelope: many JSBSim runs, on Dask, resumable.

A study file (:mod:`hsv_jsbsim.batch.study`) gives the dispersions and the sampling plan; every run is
one call of :func:`run_one` on a picklable run specification (a dict made by
:meth:`Study.specs`), which returns one result row (a dict).  :func:`run_study` sends the runs to
Dask, by default a :class:`distributed.LocalCluster` of single-threaded worker processes (as many
as cores, or ``workers``), or to an existing cluster (``scheduler="tcp://HOST:PORT"``, the
same study unchanged); it writes each finished row to the Parquet store of
:mod:`hsv_jsbsim.batch.store` as runs complete and shows a progress bar on stderr.

What happens to a run:

* the JSBSim FDM cannot be pickled, so everything JSBSim is built inside the worker process:
  the vehicle, its JSBSim aircraft (resolved, or written once, on the worker's first run of
  that vehicle) and the reduced-model coefficients per condition are kept between runs there
  (one cache per worker thread), and so is the loaded ``FGFDMExec`` of each aircraft
  (:class:`hsv_jsbsim.jsbsim.simulation.FDMPool`: built in the worker on its first run, reset to its
  as-loaded state for each later one);
* an exception in a run makes Dask re-run it, up to the study's ``retries`` (an
  :class:`~hsv_jsbsim.errors.InputError`, a condition the physics refuses such as one the glider
  cannot be trimmed at, is deterministic and recorded at once); a worker that dies
  (a crash, ``kill -9``) has its tasks rescheduled on the other workers by the Dask scheduler
  (up to ``distributed.scheduler.allowed-failures`` deaths per task, 3 by default); a run that
  still fails is stored with its error text and NaN results, and the batch goes on;
* the row holds the run id and seed, every input, ``k_jsbsim`` (the growth rate of beta in the
  JSBSim run, :func:`hsv_jsbsim.stability.growth.growth_rate`), ``k_mathieu`` (the 1-DOF Mathieu/Floquet
  prediction for the same condition: :func:`hsv_jsbsim.stability.mathieu.growth_rate` of the a, b of
  :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`, Wei & Huang Eq. 9), ``k_lateral`` (the
  4-state lateral Floquet model of :mod:`hsv_jsbsim.stability.lateral`), max |beta|, the diverged flag,
  the error text and the wall time.

``--resume`` submits only the ids not yet stored, so after a ``kill -9`` at any moment and a
resume the store holds every run exactly once, with the numbers an uninterrupted study gives
(each run depends only on its own spec and seed).
"""

from __future__ import annotations

import math
import os
import socket
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlparse

import pandas as pd

from hsv_jsbsim import __version__
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.batch.store import ResultStore, code_fingerprint
from hsv_jsbsim.batch.study import INPUTS, Study, load_study

__all__ = ["run_one", "run_study", "load_results", "check_envelope", "flight_envelope",
           "check_scheduler", "Progress", "StudyOutcome"]

#: Seconds allowed to reach a ``--scheduler`` address before it is declared unreachable.
SCHEDULER_TIMEOUT_S = 5.0
#: Seconds to wait for the first worker of an external cluster.
WORKER_WAIT_S = 60.0
#: Times a finished run whose result cannot be fetched is waited for again before its fetch
#: error is stored (a result lost with its worker is recomputed by the scheduler).
MAX_REQUEUE = 5


# ============================================================================ per-run work
_LOCAL = threading.local()


def _worker_cache() -> dict:
    """Objects kept between runs in this worker thread (vehicles, aircraft, predictions)."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    return cache


def run_one(spec: dict) -> dict:
    """Run one Monte Carlo case and return its result row.

    ``spec`` is a dict from :meth:`hsv_jsbsim.batch.study.Study.specs`: ``run_id``, ``seed``, every
    input of :data:`hsv_jsbsim.batch.study.INPUTS` (``altitude_m`` [m], ``mach``, ``alpha_deg``,
    ``cg_offset_m`` [m], ``prms_scale``, ``fluctuation``, ``freq_hz`` [Hz], ``beta0_deg``),
    ``vehicle``, ``duration_s``, ``dt_s``, ``assumptions`` and ``save_history``.  Returns a dict
    with the store's output columns (growth rates in log10/s, ``max_abs_beta_deg``,
    ``diverged``, ``wall_time_s``, ``sim_time_s``) and, when ``save_history``, the time history
    as a DataFrame under ``"history"``.  Any exception propagates (Dask retries the run).
    """
    from hsv_jsbsim.batch import worker as mcrun

    t0 = time.perf_counter()
    row = mcrun.evaluate(spec, _worker_cache())
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def _worker_address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:  # not inside a Dask worker
        return f"pid:{os.getpid()}"


def _run_on_worker(run_fn, spec: dict) -> dict:
    """The Dask task: ``run_fn(spec)`` plus the worker's address.

    An :class:`InputError` (a condition the physics refuses, e.g. one the glider cannot be
    trimmed at) is deterministic, so it is returned as the run's error at once instead of
    being retried; any other exception propagates and Dask retries the run.
    """
    try:
        row = run_fn(spec)
    except InputError as exc:
        row = _failed_row(exc)
    row["worker"] = _worker_address()
    return row


def _worker_info() -> dict:
    """Run on every worker before the study: the package version, and the imports every run
    needs done once (so a run's wall time is the run's)."""
    import importlib

    import hsv_jsbsim

    from hsv_jsbsim.batch.store import code_fingerprint

    for name in ("jsbsim.simulation", "prms.levels", "stability.mathieu", "stability.growth", "batch.worker"):
        importlib.import_module(f"hsv_jsbsim.{name}")
    return {"version": hsv_jsbsim.__version__, "code": code_fingerprint(), "pid": os.getpid()}


# ============================================================================ envelope
def flight_envelope(vehicle: str = "htv2_like") -> dict[str, tuple[float, float]]:
    """The flight envelope [lo, hi] of each enveloped input for a vehicle's JSBSim runs.

    Mach, alpha and the initial sideslip must lie inside the aero database that the vehicle's
    JSBSim aircraft is built from (JSBSim clamps tables at their edges, so a run outside them
    would silently use edge values); altitude inside the atmosphere model, 0-86 km.
    """
    from hsv_jsbsim.batch import worker as mcrun

    return mcrun.envelope(vehicle)


def check_envelope(study: Study) -> None:
    """InputError if any possible sample of the study lies outside :func:`flight_envelope`."""
    from hsv_jsbsim.batch.study import _check_interval

    env = flight_envelope(study.config["study"]["vehicle"])
    for name, (lo, hi) in env.items():
        _check_interval(study.dispersions[name], name, lo, hi,
                        what=f"the flight envelope of vehicle {study.config['study']['vehicle']!r}")
    from hsv_jsbsim.stability.growth import MIN_PERIODS_FIT

    dur = study.config["simulation"]["duration_s"]
    fmin = study.dispersions["freq_hz"].support()[0]
    if dur * fmin < MIN_PERIODS_FIT:
        raise InputError(f"[simulation] duration_s={dur:g} s holds {dur * fmin:.3g} periods of the "
                         f"lowest frequency {fmin:g} Hz; k needs at least {MIN_PERIODS_FIT}")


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
        raise InputError(f"scheduler {address} is unreachable ({exc.strerror or exc}) within "
                         f"{timeout_s:g} s") from None
    return address


# ============================================================================ progress bar
class Progress:
    """A one-line progress bar: runs done of total, failed, rate and ETA, on ``stream``.

    On a terminal the line is redrawn in place (at most 10 times per second); otherwise a
    line is printed every ``interval_s`` seconds and at the end.
    """

    def __init__(self, total: int, already_done: int = 0, stream=None, interval_s: float = 10.0,
                 width: int = 28):
        self.total, self.initial = total, already_done
        self.done, self.failed = already_done, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval_s = 0.1 if self.tty else interval_s
        self.width = width
        self.t0 = time.monotonic()
        self._last = -math.inf

    def update(self, done: int | None = None, failed: int | None = None, force=False) -> None:
        if done is not None:
            self.done = done
        if failed is not None:
            self.failed = failed
        now = time.monotonic()
        if force or now - self._last >= self.interval_s:
            self._last = now
            self._draw(now)

    def line(self, now: float | None = None) -> str:
        now = time.monotonic() if now is None else now
        elapsed = max(now - self.t0, 1e-9)
        new = self.done - self.initial
        rate = new / elapsed
        remaining = self.total - self.done
        eta = _hms(remaining / rate) if rate > 0 else "--:--:--"
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        return (f"[{'#' * fill}{'.' * (self.width - fill)}] {self.done}/{self.total} runs, "
                f"{self.failed} failed, {rate:.2f} runs/s, ETA {eta}")

    def _draw(self, now) -> None:
        text = self.line(now)
        if self.tty:
            self.stream.write("\r" + text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        self._draw(time.monotonic())
        if self.tty:
            self.stream.write("\n")
        self.stream.flush()


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


# ============================================================================ the batch
class StudyOutcome:
    """What :func:`run_study` did: counts, the store folder and times [s]: ``elapsed_s`` in
    all, ``startup_s`` starting or connecting to the cluster (and the workers' imports),
    ``run_phase_s`` from then to the last row written (opening the store, sampling, submitting,
    running, writing; the rest of ``elapsed_s`` is closing the cluster)."""

    def __init__(self, out_dir, n_runs, n_skipped, n_done, n_failed, elapsed_s, n_workers,
                 startup_s=0.0, run_phase_s=0.0):
        self.out_dir, self.n_runs, self.n_skipped = Path(out_dir), n_runs, n_skipped
        self.n_done, self.n_failed, self.elapsed_s = n_done, n_failed, elapsed_s
        self.n_workers, self.startup_s, self.run_phase_s = n_workers, startup_s, run_phase_s

    def __repr__(self):
        return (f"StudyOutcome(out_dir={str(self.out_dir)!r}, n_runs={self.n_runs}, "
                f"skipped={self.n_skipped}, done={self.n_done}, failed={self.n_failed}, "
                f"elapsed_s={self.elapsed_s:.2f}, workers={self.n_workers})")


def _failed_row(exc: BaseException) -> dict:
    text = f"{type(exc).__name__}: {exc}".strip()
    return {"k_jsbsim": math.nan, "k_mathieu": math.nan, "k_lateral": math.nan,
            "max_abs_beta_deg": math.nan, "alpha_trim_deg": math.nan, "diverged": None,
            "error": text, "note": "", "wall_time_s": math.nan, "sim_time_s": math.nan,
            "worker": ""}


def _complete_row(spec: dict, out: dict) -> dict:
    """The store row: identity and inputs from the spec (authoritative), outputs from the run."""
    row = {"run_id": int(spec["run_id"]), "seed": int(spec["seed"])}
    for k in INPUTS:
        row[k] = spec[k]
    for k in ("k_jsbsim", "k_mathieu", "k_lateral", "max_abs_beta_deg", "alpha_trim_deg",
              "wall_time_s", "sim_time_s"):
        v = out.get(k, math.nan)
        row[k] = math.nan if v is None else float(v)
    d = out.get("diverged")
    row["diverged"] = None if d is None else bool(d)
    row["error"] = str(out.get("error") or "")
    row["note"] = str(out.get("note") or "")
    row["worker"] = str(out.get("worker") or "")
    return row


def run_study(study, out_dir, *, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, progress: bool = True, run_fn=None,
              stream=None) -> StudyOutcome:
    """Run a study (a :class:`Study` or the path of its TOML file) into ``out_dir``.

    ``workers``: the number of single-threaded worker processes of the local cluster (default:
    the number of cores); ``scheduler``: ``tcp://HOST:PORT`` of an existing Dask scheduler to use
    instead (its workers must import this package); ``resume``: continue a study already in
    ``out_dir``, running only the ids not yet stored.  ``run_fn`` replaces :func:`run_one` (a
    picklable top-level callable with the same contract, for tests of the machinery).  Every
    bad input raises InputError before any run starts.  Returns a :class:`StudyOutcome`.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    if workers is not None and scheduler is not None:
        raise InputError("give either --workers (local cluster) or --scheduler, not both")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers must be a positive integer, got {workers!r}")
    if scheduler is not None:
        check_scheduler(scheduler)
    existing = ResultStore.check(out_dir, study, resume=resume)   # before starting anything
    run_fn = run_one if run_fn is None else run_fn
    done = ResultStore.open(out_dir).stored_ids() if existing is not None else set()
    if len(done) >= study.n_runs:  # nothing left: no cluster needed
        store = ResultStore.create(out_dir, study, resume=resume)
        if progress:
            bar = Progress(study.n_runs, already_done=len(done), stream=stream)
            bar.failed = store.n_failed()
            bar.close()
        store.close()
        return StudyOutcome(out_dir, study.n_runs, len(done), 0, 0, 0.0, 0)
    cfg = study.config["outputs"]
    t_start = time.monotonic()
    n_done = n_failed = 0
    bar = None

    from distributed import Client, LocalCluster, as_completed

    cluster = client = store = None
    buffer: list[dict] = []
    first_buffered = None
    try:
        if scheduler is None:
            import logging

            n = workers or os.cpu_count() or 1
            # every socket on 127.0.0.1, the dashboard on a free port; JSBSIM_DEBUG=0: JSBSim
            # prints its banner at every FGFDMExec construction otherwise, into our stdout
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.CRITICAL,
                                   env={"JSBSIM_DEBUG": os.environ.get("JSBSIM_DEBUG", "0")})
            client = Client(cluster)
            if progress:
                print(f"Dask dashboard: {client.dashboard_link}",
                      file=sys.stderr if stream is None else stream)
        else:
            try:
                client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
            except (OSError, TimeoutError) as exc:
                raise InputError(f"scheduler {scheduler} is unreachable: {exc}") from None
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise InputError(f"scheduler {scheduler} has no workers (waited "
                                 f"{WORKER_WAIT_S:g} s)") from None
        try:
            infos = client.run(_worker_info) if run_fn is run_one else {}
        except ImportError as exc:
            raise InputError(f"a worker of the cluster cannot import hsv_jsbsim: {exc}") from None
        bad = {w: i["version"] for w, i in infos.items() if i["version"] != __version__}
        if bad:
            w, v = next(iter(bad.items()))
            raise InputError(f"worker {w} runs hsv_jsbsim {v}, this client {__version__}")
        codes = sorted({i["code"] for i in infos.values()})
        if len(codes) > 1:
            raise InputError(f"the workers run different hsv_jsbsim sources (fingerprints "
                             f"{', '.join(codes)}): restart them so one study runs one code")
        code = codes[0] if codes else code_fingerprint()
        n_workers = len(client.nthreads())
        t_submit = time.monotonic()
        startup_s = t_submit - t_start
        # the cluster is up and checked: now open (or start) the store, sample, submit
        store = ResultStore.create(out_dir, study, resume=resume, code=code)
        stored = store.stored_ids()
        stored_failed = store.n_failed()
        specs = [s for s in study.specs() if s["run_id"] not in stored]
        if progress:
            bar = Progress(study.n_runs, already_done=len(stored), stream=stream)
            bar.failed = stored_failed
        tag = study.fingerprint()[:12]
        futures = {}
        for s in specs:
            f = client.submit(_run_on_worker, run_fn, s, key=f"hsv-mc-{tag}-{s['run_id']}",
                              retries=study.retries, pure=False)
            futures[f.key] = (f, s)
        ac = as_completed([f for f, _ in futures.values()])
        requeued: dict[str, int] = {}
        if bar:
            bar.update(force=True)
        while not ac.is_empty():
            batch = ac.next_batch(block=False)
            if not batch:
                time.sleep(0.05)
            for f in batch:
                spec = futures[f.key][1]
                status = f.status
                if status == "error":
                    out = _failed_row(f.exception())
                elif status == "cancelled":
                    out = _failed_row(RuntimeError("the run was cancelled by the cluster"))
                elif status != "finished":
                    # "lost"/"pending": it finished on a worker that died before its result
                    # was fetched, and the scheduler is computing it again: wait for that
                    requeued[f.key] = requeued.get(f.key, 0) + 1
                    ac.add(f)
                    continue
                else:
                    try:
                        out = f.result()
                    except Exception as exc:  # noqa: BLE001 - lost after the status check
                        requeued[f.key] = requeued.get(f.key, 0) + 1
                        if requeued[f.key] <= MAX_REQUEUE:
                            ac.add(f)
                            continue
                        out = _failed_row(exc)
                    history = out.pop("history", None)
                    if history is not None:
                        store.write_history(spec["run_id"], history)
                futures.pop(f.key)
                row = _complete_row(spec, out)
                f.release()
                n_done += 1
                n_failed += bool(row["error"])
                buffer.append(row)
                if first_buffered is None:
                    first_buffered = time.monotonic()
            if buffer and (len(buffer) >= cfg["part_rows"]
                           or time.monotonic() - first_buffered >= cfg["flush_interval_s"]):
                store.write_rows(buffer)
                buffer, first_buffered = [], None
            if bar:
                bar.update(done=len(stored) + n_done, failed=stored_failed + n_failed)
        store.write_rows(buffer)
        buffer = []
        run_phase_s = time.monotonic() - t_submit
    finally:
        if buffer and store is not None:  # interrupted (Ctrl-C, SIGTERM): keep what finished
            store.write_rows(buffer)
        if bar:
            bar.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        if store is not None:
            store.close()
    return StudyOutcome(out_dir, study.n_runs, len(stored), n_done, n_failed,
                        time.monotonic() - t_start, n_workers, startup_s, run_phase_s)


def load_results(out_dir) -> pd.DataFrame:
    """The results of a study folder as a DataFrame, one row per stored run, sorted by run_id.

    Columns: ``run_id, seed``, every input (``altitude_m, mach, alpha_deg, cg_offset_m,
    prms_scale, fluctuation, freq_hz, beta0_deg``), ``k_jsbsim, k_mathieu, k_lateral``
    [log10/s], ``max_abs_beta_deg, diverged`` (nullable boolean, NA for failed runs),
    ``error`` (empty when the run succeeded), ``wall_time_s, sim_time_s, worker``.
    ``attrs`` holds the study (``study``, its ``fingerprint``, ``sampled`` inputs, ``plan``,
    ``n_runs``) and the ``hsv_jsbsim_version`` that wrote it.
    """
    return ResultStore.open(out_dir).read()

