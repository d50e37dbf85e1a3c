"""Local Dask clusters: the one of ``hsv mc run`` and the one that a whole ``hsv reproduce`` shares.

:func:`start_local_cluster` starts a :class:`distributed.LocalCluster` of single-threaded worker
processes on 127.0.0.1 (every socket on the loopback, the dashboard on a free port, JSBSim's
banner silenced, the workers ignoring Ctrl-C: :mod:`hsv_jsbsim.batch.worker_signals`), with the
workers' scratch space in a folder of its own under ``$TMPDIR`` that :func:`close_local_cluster`
removes, so that nothing of Dask's is left behind.

:class:`SharedCluster` is one such cluster for a command made of several parallel parts (the
JSBSim runs of ``hsv reproduce``'s stage 5 and its Monte Carlo stage 6).  :meth:`~SharedCluster.start`
begins it in a background thread, so that its worker processes start and import the package
while the command's first stages compute in the main thread; :meth:`~SharedCluster.client`
waits for it (and raises what its start raised); :meth:`~SharedCluster.close` stops it once,
also when the command is interrupted (Ctrl-C, SIGTERM: the main thread's clean-up waits for a
start in progress, then closes).  Every part uses the same worker processes, each with its own
JSBSim FDMs (:class:`hsv_jsbsim.jsbsim.fdm.FDMPool`, bit for bit the runs of a fresh FDM).

The worker processes are forked from one fork server per command (:func:`start_forkserver`,
Dask's ``forkserver`` multiprocessing method) that has imported distributed, JSBSim and the
package once (:mod:`hsv_jsbsim.batch.forkserver_preload`): a worker starts in a fraction of a
second instead of importing them itself (1.5-2 s of CPU each).  A command starts the server
as early as it can (``hsv reproduce`` and ``hsv mc run`` before their own imports), so that it
imports while the command does.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import shutil
import signal
import tempfile
import threading
import time

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.progress import note

__all__ = [
    "start_local_cluster",
    "close_local_cluster",
    "SharedCluster",
    "check_workers_option",
    "simulate_many",
    "Background",
    "start_forkserver",
    "FORKSERVER_PRELOAD",
    "WORKER_START_METHOD",
    "PRE_SPAWN_ENV",
]

#: How :func:`start_local_cluster` starts its worker processes: ``"forkserver"`` (forked from the
#: preloaded fork server, :func:`start_forkserver`; spawned where there is none) or ``"spawn"``
#: (each a fresh interpreter that imports the package itself: the old way, kept as the
#: baseline of ``benchmarks/bench_montecarlo.py``).
WORKER_START_METHOD = "forkserver"

#: The environment distributed gives a worker before it spawns it (its
#: ``distributed.nanny.pre-spawn-environ``, and the fixed ``PYTHONHASHSEED`` of its Nanny): one
#: BLAS/OpenMP thread, the malloc trim threshold, one hash seed for every worker.  A forked
#: worker inherits the fork server's, so the server is started with these
#: (``tests/test_forkserver.py`` checks them against distributed's).
PRE_SPAWN_ENV = {
    "MALLOC_TRIM_THRESHOLD_": "65536",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "PYTHONHASHSEED": "6640",
}

#: The module the fork server of the workers imports (:mod:`hsv_jsbsim.batch.forkserver_preload`).
FORKSERVER_PRELOAD = "hsv_jsbsim.batch.forkserver_preload"
_forkserver_lock = threading.Lock()


def start_forkserver() -> bool:
    """Start this process's multiprocessing fork server, preloaded with
    :data:`FORKSERVER_PRELOAD`, unless it runs already; return True if it runs.  It returns at
    once: the server imports in the background (its first fork waits for that).  Callable from
    any thread.

    SIGINT is blocked in the calling thread while the server is spawned (as the standard
    library's resource tracker does), so that the server starts with it blocked: a Ctrl-C
    during the server's start-up is dropped once its preload ignores SIGINT and unblocks it (a
    SIGTERM ends it at once, silently, as it ends a spawned worker).  The server starts with the
    environment distributed gives a spawned worker (:data:`PRE_SPAWN_ENV`; this process's own
    is restored at once).  Where there is no fork server (not POSIX) or it cannot start (its
    Unix socket's path under a long ``$TMPDIR`` is too long), nothing is started and False is
    returned (the workers are spawned)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver, resource_tracker

    with _forkserver_lock:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload([FORKSERVER_PRELOAD])
        # first the resource tracker that the server's start needs: starting it unblocks SIGINT
        # in the calling thread afterwards (multiprocessing.resource_tracker), which would undo
        # the block below
        resource_tracker.ensure_running()
        # the server inherits this process's environment: the workers' (PRE_SPAWN_ENV) for the spawn
        saved = {k: os.environ.get(k) for k in PRE_SPAWN_ENV}
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            os.environ.update(PRE_SPAWN_ENV)
            forkserver.ensure_running()
        except OSError as exc:
            # e.g. "AF_UNIX path too long": its socket lives under $TMPDIR, and a long $TMPDIR
            # (over about 100 characters) cannot hold it; the workers are spawned instead
            logging.getLogger(__name__).debug("no fork server (%s): the workers are spawned", exc)
            return False
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    return True


def check_workers_option(workers) -> int | None:
    """``workers`` (None: one per core) as a positive int; InputError otherwise."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be a positive integer, got {workers!r}")
    return workers


def start_local_cluster(n_workers: int | None = None, dashboard: bool = True):
    """``(cluster, client)``: a new local cluster of ``n_workers`` (default: the number of cores)
    single-threaded worker processes and a client connected to it (module docstring);
    ``dashboard=False``: no Dask dashboard (it costs this process about 0.7 s of CPU)."""
    import dask
    from distributed import Client, LocalCluster

    n = n_workers or os.cpu_count() or 1
    method = "forkserver" if WORKER_START_METHOD == "forkserver" and start_forkserver() else "spawn"
    scratch = tempfile.mkdtemp(prefix="hsv-dask-")
    try:
        # the scheduler's scratch space too (it takes dask's temporary-directory, not local_directory);
        # the workers forked from the preloaded fork server (module docstring)
        with dask.config.set({"temporary-directory": scratch, "distributed.worker.multiprocessing-method": method}):
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0" if dashboard else None,
                silence_logs=logging.CRITICAL,
                local_directory=scratch,
                # JSBSIM_DEBUG=0: JSBSim prints its banner at every FGFDMExec construction otherwise
                env={"JSBSIM_DEBUG": os.environ.get("JSBSIM_DEBUG", "0")},
                # Ctrl-C reaches the workers too (one process group): they ignore it, this process handles it
                preload=["hsv_jsbsim.batch.worker_signals"],
            )
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    cluster._hsv_scratch = scratch  # type: ignore[attr-defined]  # removed by close_local_cluster
    try:
        client = Client(cluster)
    except BaseException:
        close_local_cluster(None, cluster)
        raise
    return cluster, client


def close_local_cluster(client, cluster, timeout_s: float = 10.0) -> None:
    """Close ``client`` (if any) and ``cluster`` (stopping its workers), then remove the workers'
    scratch folder; an error closing them is logged, not raised (nothing of the work is lost)."""
    log = logging.getLogger(__name__)
    try:
        if client is not None:
            try:
                client.close(timeout=timeout_s)
            except Exception:  # a client whose scheduler went away
                log.debug("closing the Dask client failed", exc_info=True)
        if cluster is not None:
            try:
                cluster.close(timeout=timeout_s)
            except Exception:
                log.debug("closing the local Dask cluster failed", exc_info=True)
    finally:
        scratch = getattr(cluster, "_hsv_scratch", None)
        if scratch:
            shutil.rmtree(scratch, ignore_errors=True)


#: Seconds :meth:`SharedCluster.close` waits for the cluster to close (its own timeouts are 10 s
#: each for the client and the cluster; a start in progress takes a few seconds more).
CLOSE_WAIT_S = 40.0


class SharedCluster:
    """One local Dask cluster for the parallel parts of a command (module docstring).

    ``workers``: worker processes (default one per core); ``label``: the prefix of the one line
    said when the cluster is first used (``"hsv reproduce: local Dask cluster of 2 workers
    ready after 3.1 s"``), on stderr when ``progress``.  A context manager: ``with
    SharedCluster(2) as cl: ... cl.client() ...`` starts it in the background at once and
    closes it at the end.
    """

    def __init__(self, workers: int | None = None, *, progress: bool = True, label: str = "hsv"):
        self.workers = check_workers_option(workers)
        self.progress, self.label = progress, label
        self._cluster = self._client = None
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._closer: threading.Thread | None = None
        self._t0: float | None = None
        self._ready_s: float | None = None
        self._said = False
        self._quiet = None  # runner._QuietDask while the cluster lives

    # ------------------------------------------------------------------ life cycle
    def start(self) -> SharedCluster:
        """Begin starting the cluster in a background thread (once)."""
        if self._thread is None:
            self._t0 = time.monotonic()
            self._thread = threading.Thread(target=self._start, name="hsv-dask-start", daemon=True)
            self._thread.start()
        return self

    def _start(self) -> None:
        try:
            from hsv_jsbsim.batch.runner import _check_workers, _QuietDask, run_one

            self._quiet = _QuietDask().__enter__()  # distributed's loggers, for the cluster's life
            self._cluster, self._client = start_local_cluster(self.workers, dashboard=False)
            _check_workers(self._client, run_one)  # the workers import the package now, in parallel
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread by client()
            self._error = exc
        finally:
            self._ready_s = time.monotonic() - (self._t0 or time.monotonic())

    def client(self, *, say: bool = True):
        """The cluster's :class:`distributed.Client`, once it is up (started now if it was not);
        raises what starting it raised.  ``say=False``: not the call that says the cluster is
        ready (a background task's, which should not write into another stage's progress)."""
        if self._closer is not None:
            raise RuntimeError("the shared Dask cluster is closed")
        self.start()
        assert self._thread is not None
        self._thread.join()
        if self._error is not None:
            raise self._error
        if say and not self._said:
            self._said = True
            assert self._client is not None
            n = len(self._client.nthreads())
            note(
                f"{self.label}: local Dask cluster of {n} worker{'s' if n != 1 else ''} ready after "
                f"{self._ready_s:.1f} s (started in the background)",
                enabled=self.progress,
            )
        return self._client

    @property
    def n_workers(self) -> int:
        """The number of worker processes it has (or will have)."""
        if self._client is not None:
            return len(self._client.nthreads())
        return self.workers or os.cpu_count() or 1

    def close(self, wait: bool = True) -> None:
        """Stop the cluster (after a start in progress has finished), once.  ``wait=False``
        closes it in a background thread while the command goes on (``close()`` waits for it,
        at most :data:`CLOSE_WAIT_S`: an interrupted command must end even if Dask cannot say
        goodbye; the worker processes end with this process)."""
        if self._closer is None:
            self._closer = threading.Thread(target=self._close, name="hsv-dask-close", daemon=True)
            self._closer.start()
        if wait:
            self._closer.join(CLOSE_WAIT_S)
            if self._closer.is_alive():
                logging.getLogger(__name__).debug("the local Dask cluster did not close in %s s", CLOSE_WAIT_S)

    def _close(self) -> None:
        try:
            if self._thread is not None:
                self._thread.join()
            close_local_cluster(self._client, self._cluster)
        finally:
            self._client = self._cluster = None
            if self._quiet is not None:
                self._quiet.__exit__(None, None, None)
                self._quiet = None

    def __enter__(self) -> SharedCluster:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def simulate_many(vehicle, jobs: list[dict], cluster: SharedCluster | None = None, *, update=None, while_waiting=None):
    """``simulate(vehicle, **job)`` for every job of ``jobs``; the histories in the jobs' order.

    With ``cluster``, the runs go to its workers, the longest first (most time steps), each in
    its worker's process with that worker's FDMs; without, they fly here one after another.
    Either way each history is bit for bit that of a plain ``simulate`` call on a freshly
    loaded FDM (:func:`hsv_jsbsim.batch.worker.simulate_pooled`; ``tests/test_reproduce_parallel.py``).
    ``update(done, total)`` is called as runs finish; ``while_waiting()``, once the runs are
    submitted, is this process's own work while the workers fly (in a thread of its own, so that
    the progress moves meanwhile).  A run's error is raised here.
    """
    from hsv_jsbsim.batch import worker

    n = len(jobs)
    done = 0

    def _tick():
        nonlocal done
        done += 1
        if update is not None:
            update(done, n)

    if cluster is None:
        if while_waiting is not None:
            while_waiting()
        cache: dict = {}
        out = []
        for job in jobs:
            out.append(worker.simulate_pooled(vehicle, job, cache))
            _tick()
        return out
    from distributed import as_completed

    client = cluster.client()
    shared = client.scatter(vehicle, broadcast=True, hash=False)
    order = sorted(range(n), key=lambda i: -float(jobs[i]["duration_s"]) / float(jobs[i]["dt_s"]))
    futures = {client.submit(worker.simulate_task, shared, jobs[i], pure=False): i for i in order}
    side = Background(while_waiting)  # this process's own work, in a thread: the bar moves meanwhile
    try:
        out = [None] * n
        for f in as_completed(list(futures)):
            out[futures[f]] = f.result()
            f.release()
            _tick()
        side.join()
        return out
    finally:  # an interrupted stage: what is still queued need not run (the cluster may go on)
        left = [f for f in futures if not f.done()]
        try:
            if left:
                client.cancel(left)
            shared.release()
        except Exception:  # a cluster on its way down
            logging.getLogger(__name__).debug("cancelling the runs left failed", exc_info=True)


class Background:
    """``fn(*args)`` in a daemon thread (nothing when ``fn`` is None); :meth:`join` waits for it
    and raises what it raised.  An interrupted caller does not wait: the process is ending."""

    def __init__(self, fn, *args):
        self.error: BaseException | None = None
        self.thread = None
        self.elapsed_s = 0.0  #: how long ``fn`` took [s]
        if fn is not None:
            self.thread = threading.Thread(target=self._run, args=(fn, *args), name="hsv-background", daemon=True)
            self.thread.start()

    def _run(self, fn, *args) -> None:
        t0 = time.perf_counter()
        try:
            fn(*args)
        except BaseException as exc:  # noqa: BLE001 - raised in the caller by join()
            self.error = exc
        finally:
            self.elapsed_s = time.perf_counter() - t0

    def join(self) -> None:
        if self.thread is not None:
            self.thread.join()
        if self.error is not None:
            raise self.error
