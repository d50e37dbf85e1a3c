"""Benchmark of the Monte Carlo batch (issues 7, 17): scaling from 1 to 2 workers, and overhead.

The same 40-run study (altitude x Mach grid, 10 s of simulated flight per run at dt = 1 ms,
parametric sine at 1 Hz, the paper's assumptions so that no run stops early) runs on a local
Dask cluster of 1 and of 2 single-threaded worker processes, alternately, ``--repeat`` times
each, into fresh folders; the fastest of each is kept (the machine is shared).  Printed:

* ``speedup_2_vs_1``: wall time of the whole ``run_study`` call with 1 worker / with 2 workers
  (target >= 1.85), and the same for the run phase alone (after the cluster is up, before it is
  closed: the part that grows with the number of runs).  The whole call carries the cluster's
  fixed start-up and shut-down F (about 2.5 s: the worker processes start and import the
  package), so with a 1-worker run phase R its speed-up is at most (F + R) / (F + R/2): about
  1.7 for the default 40 runs of about 0.27 s each, 1.9 for ``--runs 120``;
* ``machine_ceiling``: the speed-up the machine gives at that moment to two independent
  CPU-bound pure-Python processes (2.0 on two idle cores), the baseline for the above, and
  ``efficiency`` = speedup / ceiling; the load average says how busy the machine was;
* ``overhead_fraction``: with 1 worker, the share of the run phase spent outside the JSBSim runs
  themselves, 1 - sum(sim_time_s) / run_phase (target < 0.03), split into the part inside
  ``run_one`` on the worker (outside ``simulate``) and the part outside it (scheduling, the
  client's reduced-model predictions of the last part, writing); ``predictions_s`` is all the
  time the client spent predicting (most of it while the worker flies the next runs); and the
  same share of the whole call, cluster start-up and shut-down included.

The worker processes are forked from a preloaded fork server (:func:`hsv_jsbsim.batch.cluster.start_forkserver`,
issue 17); the baseline in the same run spawns them (each imports the package itself:
``WORKER_START_METHOD = "spawn"``, the code before), and its rows are printed beside
(``spawn:``).  The fork server starts once per process: the first call of each method is printed
on its own line (``first call``), since ``hsv mc run`` (one call per command) pays that start
(it begins it before its own imports).

Every number is a ratio of times measured in the same run.  Usage:
``python benchmarks/bench_montecarlo.py [--runs 40] [--duration 10] [--repeat 2]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

STUDY = """
[study]
name = "bench"
seed = 11
plan = "grid"
retries = 0
[simulation]
duration_s = {duration}
dt_s = 0.001
assumptions = "paper"
[nominal]
fluctuation = "sine"
freq_hz = 1.0
prms_scale = 1.0
[dispersions]
altitude_m = {{ start = 20000.0, stop = 35000.0, num = {n_alt} }}
mach = {{ start = 6.0, stop = 10.0, num = {n_mach} }}
[outputs]
part_rows = 64
"""


def _spin(n: int) -> float:
    t = time.perf_counter()
    s = 0
    for i in range(n):
        s += i * i
    return time.perf_counter() - t


def machine_ceiling(n: int = 4_000_000) -> float:
    """Speed-up this machine gives right now to two independent CPU-bound processes: the time
    of two fixed pure-Python loops one after the other / the time of the two side by side (2.0
    on two idle cores; less when other work shares them)."""
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(2) as pool:
        pool.map(_spin, [1000, 1000])  # start-up out of the timing
        t = time.perf_counter()
        pool.map(_spin, [n], chunksize=1)
        pool.map(_spin, [n], chunksize=1)
        serial = time.perf_counter() - t
        t = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        parallel = time.perf_counter() - t
    return serial / parallel


def _once(study, out, workers, method="forkserver"):
    from hsv_jsbsim.batch import cluster
    from hsv_jsbsim.batch.runner import load_results, run_study

    cluster.WORKER_START_METHOD = method
    t0 = time.perf_counter()
    outcome = run_study(study, out, workers=workers, progress=False)
    elapsed = time.perf_counter() - t0
    df = load_results(out)
    assert len(df) == study.n_runs and (df["error"] == "").all(), df["error"].unique()
    return {
        "elapsed": elapsed,
        "startup": outcome.startup_s,
        "phase": outcome.run_phase_s,
        "sim": float(df["sim_time_s"].sum()),
        "run_one": float(df["wall_time_s"].sum()),
        "predictions": float(getattr(outcome, "predictions_s", 0.0)),
        "load": os.getloadavg()[0],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40, help="runs (a multiple of 5)")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=2, help="repeats of each worker count")
    args = ap.parse_args(argv)
    from hsv_jsbsim.batch.study import load_study

    n_alt = 5
    study = load_study(STUDY.format(duration=args.duration, n_alt=n_alt, n_mach=max(1, args.runs // n_alt)))
    tmp = Path(tempfile.mkdtemp(prefix="bench_mc_"))
    best: dict[tuple[str, int], dict] = {}
    first: dict[str, dict] = {}
    methods = ("spawn", "forkserver")
    try:
        ceilings, ceiling_loads = [], []
        for rep in range(args.repeat):
            ceilings.append(machine_ceiling())
            ceiling_loads.append(os.getloadavg()[0])
            for method in methods:
                for workers in (1, 2):
                    r = _once(study, tmp / f"{method}-w{workers}-{rep}", workers, method)
                    print(
                        f"{method}: workers={workers} repeat={rep}: {study.n_runs} runs of {args.duration:g} s: "
                        f"{r['elapsed']:.2f} s in all, start-up {r['startup']:.2f} s, run phase "
                        f"{r['phase']:.2f} s; sum of JSBSim runs {r['sim']:.2f} s, of run_one "
                        f"{r['run_one']:.2f} s, client predictions {r['predictions']:.2f} s; load {r['load']:.2f}"
                    )
                    first.setdefault(method, r)
                    key = (method, workers)
                    if key not in best or r["elapsed"] < best[key]["elapsed"]:
                        best[key] = r
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ceiling = max(ceilings)
    for method in methods:
        one, two = best[(method, 1)], best[(method, 2)]
        speedup = one["elapsed"] / two["elapsed"]
        tag = "" if method == "forkserver" else "spawn: "
        print(
            f"{tag}speedup_2_vs_1 = {speedup:.3f}   (whole call, workers {method}; target >= 1.85; machine_ceiling "
            f"{ceiling:.3f}, efficiency {speedup / ceiling:.3f}); start-up 1 worker {one['startup']:.2f} s, "
            f"2 workers {two['startup']:.2f} s"
        )
        print(f"{tag}speedup_2_vs_1_run_phase = {one['phase'] / two['phase']:.3f}")
    for w in (1, 2):
        print(
            f"whole call, {w} worker{'s' if w > 1 else ''}: forkserver / spawn = "
            f"{best[('forkserver', w)]['elapsed'] / best[('spawn', w)]['elapsed']:.3f}"
        )
    print(
        f"first call of the process (1 worker; the fork server starts in it): forkserver "
        f"{first['forkserver']['elapsed']:.2f} s (start-up {first['forkserver']['startup']:.2f} s), spawn "
        f"{first['spawn']['elapsed']:.2f} s (start-up {first['spawn']['startup']:.2f} s)"
    )
    one = best[("forkserver", 1)]
    print(
        f"machine_ceiling = {ceiling:.3f}   (two CPU-bound pure-Python processes side by "
        f"side vs one after the other, same run: the most any 2-worker run could gain now; "
        f"load average {min(ceiling_loads):.2f}-{max(ceiling_loads):.2f} on {os.cpu_count()} cores)"
    )
    print(
        f"overhead_fraction = {1 - one['sim'] / one['phase']:.4f}   (1 worker, run phase, outside "
        f"the JSBSim runs; target < 0.03)"
    )
    print(
        f"  of which outside run_one (scheduling, the last part's predictions, writing) = "
        f"{1 - one['run_one'] / one['phase']:.4f}, inside run_one outside simulate = "
        f"{(one['run_one'] - one['sim']) / one['phase']:.4f}; the client predicted for "
        f"{one['predictions']:.2f} s in all ({one['predictions'] / one['phase']:.4f} of the run phase, "
        f"mostly while the worker flew)"
    )
    print(
        f"overhead_fraction_whole_call = {1 - one['sim'] / one['elapsed']:.4f}   (cluster start-up "
        f"and shut-down included: start-up {one['startup']:.2f} s, shut-down "
        f"{one['elapsed'] - one['startup'] - one['phase']:.2f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
