"""The local clusters' worker processes are forked from one preloaded fork server (issue 17):
``hsv_jsbsim.batch.cluster.start_forkserver`` and ``hsv_jsbsim.batch.forkserver_preload``.

Real processes: a real fork server, a real local Dask cluster, real SIGINTs sent to the fork
server while it imports.  What is checked: the workers are the server's children and have the
run's modules imported before any task reaches them, they ignore SIGINT from their first
instant, a Ctrl-C that lands on the server while it imports is dropped (no traceback, the
server goes on and serves), the runs give the spawned workers' numbers (``==``), and a
process that is not a fork server may import the preload module without any effect.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from faultfs import hsv_env

pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the fork server is POSIX; /proc for the checks"),
    pytest.mark.slow,  # real fork servers and clusters: 2-18 s of CPU each
]


def _python(code: str, timeout=600, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=hsv_env(**env),
        start_new_session=True,  # the SIGINTs of a test stay in its own process group
    )


def test_workers_are_forked_from_the_preloaded_server_and_ignore_sigint():
    out = _python(
        """
        import os, signal, sys
        from multiprocessing import forkserver
        from hsv_jsbsim.batch.cluster import close_local_cluster, start_local_cluster

        def probe():
            return (
                os.getppid(),
                "hsv_jsbsim.batch.worker" in sys.modules,
                "jsbsim" in sys.modules,
                signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
                os.environ.get("JSBSIM_DEBUG"),
            )

        if __name__ == "__main__":
            cluster, client = start_local_cluster(2, dashboard=False)
            try:
                server = forkserver._forkserver._forkserver_pid
                for ppid, has_worker, has_jsbsim, ignores, debug in client.run(probe).values():
                    assert ppid == server, (ppid, server)
                    assert has_worker and has_jsbsim and ignores and debug == "0"
                print("ok", len(client.nthreads()))
            finally:
                close_local_cluster(client, cluster)
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ok", "2"], out.stdout + out.stderr
    assert "Traceback" not in out.stderr, out.stderr


def test_sigint_while_the_fork_server_imports_is_dropped():
    """SIGINT sent to the server every 10 ms from its first instant until a cluster has started
    on it: no KeyboardInterrupt (a server without the blocked-then-ignored SIGINT died in its
    imports with a traceback, and the cluster could not start); it forks a working worker."""
    out = _python(
        """
        import os, signal, threading, time
        from multiprocessing import forkserver
        from hsv_jsbsim.batch import cluster

        if __name__ == "__main__":
            assert cluster.start_forkserver()
            pid = forkserver._forkserver._forkserver_pid
            stop, sent = threading.Event(), [0]

            def pester():
                while not stop.is_set():
                    try:
                        os.kill(pid, signal.SIGINT)
                    except ProcessLookupError:
                        return
                    sent[0] += 1
                    time.sleep(0.01)

            threading.Thread(target=pester, daemon=True).start()
            cl, client = cluster.start_local_cluster(1, dashboard=False)
            try:
                (ppid,) = client.run(os.getppid).values()
                assert ppid == pid, (ppid, pid)
            finally:
                stop.set()
                cluster.close_local_cluster(client, cl)
            assert os.waitpid(pid, os.WNOHANG) == (0, 0), "the fork server died"
            print("sent", sent[0])
        """
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "KeyboardInterrupt" not in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert int(out.stdout.split()[-1]) >= 10, out.stdout


def test_the_runs_equal_those_of_spawned_workers(tmp_path):
    """A small study on forked workers and on spawned ones (``WORKER_START_METHOD``, the code
    before): the same rows, ``==`` (columns that record the machine aside)."""
    out = _python(
        f"""
        import pandas as pd
        from hsv_jsbsim.batch import cluster
        from hsv_jsbsim.batch.runner import load_results, run_study
        from hsv_jsbsim.batch.study import load_study

        STUDY = '''
        [study]
        name = "fork"
        seed = 3
        plan = "grid"
        [simulation]
        duration_s = 3.0
        dt_s = 0.001
        assumptions = "full"
        [nominal]
        fluctuation = "sine"
        freq_hz = 1.0
        prms_scale = 1.0
        [dispersions]
        altitude_m = {{ start = 20000.0, stop = 30000.0, num = 2 }}
        mach = {{ start = 8.0, stop = 10.0, num = 2 }}
        '''

        if __name__ == "__main__":
            study = load_study(STUDY)
            frames = {{}}
            for method in ("spawn", "forkserver"):
                cluster.WORKER_START_METHOD = method
                out = r"{tmp_path}" + "/" + method
                run_study(study, out, workers=2, progress=False)
                frames[method] = load_results(out).sort_values("run_id").reset_index(drop=True)
            drop = ["wall_time_s", "sim_time_s", "worker"]
            a, b = (frames[m].drop(columns=[c for c in drop if c in frames[m]]) for m in ("spawn", "forkserver"))
            pd.testing.assert_frame_equal(a, b, check_exact=True)
            assert len(a) == 4 and (a["error"] == "").all()
            print("equal")
        """
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip().endswith("equal"), out.stdout


def test_a_tmpdir_too_long_for_the_servers_socket_spawns_the_workers(tmp_path):
    """The fork server's Unix socket lives under $TMPDIR; a long $TMPDIR cannot hold it
    ("AF_UNIX path too long": `hsv mc run` failed with an internal error).  Then there is no
    server and the cluster's workers are spawned, and the study runs."""
    tmpdir = tmp_path / ("t" * 110)
    tmpdir.mkdir()
    out = _python(
        """
        from hsv_jsbsim.batch.cluster import close_local_cluster, start_forkserver, start_local_cluster
        assert start_forkserver() is False
        cluster, client = start_local_cluster(1, dashboard=False)
        try:
            assert client.submit(sum, [1, 2]).result() == 3
        finally:
            close_local_cluster(client, cluster)
        print("ok")
        """,
        TMPDIR=tmpdir,
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stdout + out.stderr
    assert list(tmpdir.iterdir()) == []


def test_importing_the_preload_elsewhere_does_nothing():
    out = _python(
        """
        import multiprocessing.forkserver, signal, sys
        import hsv_jsbsim.batch.forkserver_preload
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        assert "hsv_jsbsim.batch.worker" not in sys.modules and "distributed" not in sys.modules
        print("ok")
        """
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stdout + out.stderr


def test_start_forkserver_is_idempotent_and_keeps_the_callers_mask_and_environment():
    out = _python(
        """
        import os, signal
        from multiprocessing import forkserver
        from hsv_jsbsim.batch.cluster import start_forkserver

        os.environ["OMP_NUM_THREADS"] = "7"
        os.environ.pop("PYTHONHASHSEED", None)
        before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
        assert start_forkserver() and start_forkserver()
        assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
        assert os.environ["OMP_NUM_THREADS"] == "7" and "PYTHONHASHSEED" not in os.environ
        print(forkserver._forkserver._forkserver_pid > 0)
        """
    )
    assert out.returncode == 0 and out.stdout.strip() == "True", out.stdout + out.stderr


def test_forked_workers_get_the_environment_of_spawned_ones():
    """The fork server starts with distributed's pre-spawn environment (one BLAS thread, the
    Nanny's hash seed), so a forked worker hashes and threads as a spawned one does; and
    PRE_SPAWN_ENV is what distributed sets."""
    out = _python(
        """
        import os
        from distributed.nanny import _get_env_variables
        from hsv_jsbsim.batch import cluster

        KEYS = sorted(cluster.PRE_SPAWN_ENV)

        def probe():
            return hash("hsv_jsbsim"), [os.environ.get(k) for k in KEYS]

        if __name__ == "__main__":
            want = dict(_get_env_variables("distributed.nanny.pre-spawn-environ"))
            want.setdefault("PYTHONHASHSEED", "6640")
            assert want == cluster.PRE_SPAWN_ENV, (want, cluster.PRE_SPAWN_ENV)
            seen = {}
            for method in ("spawn", "forkserver"):
                cluster.WORKER_START_METHOD = method
                cl, client = cluster.start_local_cluster(1, dashboard=False)
                try:
                    (seen[method],) = client.run(probe).values()
                finally:
                    cluster.close_local_cluster(client, cl)
            assert seen["spawn"] == seen["forkserver"], seen
            print("same")
        """
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip() == "same", out.stdout
