"""Benchmark of ``hsv reproduce`` (issue 17): the time of each stage, and the ratio to the targets.

Runs the real command, ``python -m hsv_jsbsim reproduce [--quick] --out TMP``, as a user does
(imports, the local Dask cluster, every stage, the report), ``--repeat`` times each (the fastest
kept: the machine is shared), and prints from its stderr the time of each stage (the ``[i/7] ...:
done (x s)`` lines of :func:`hsv_jsbsim.report.document.run_stages`) and the ``cluster`` line of
the shared local cluster (started in the background while the first stages run), then the wall
time of the whole command beside its target: <= 15 s for the default pass, <= 6 s for
``--quick`` (ratio = time / target: at most 1 meets it), and the CPU time of all its processes
(the command, the Dask workers), which a loaded machine does not inflate as much as the wall
time.  The load of the machine is printed
beside it (the 1-minute load average, and the speed-up two CPU-bound processes get right now,
2.0 on two idle cores: ``benchmarks/bench_montecarlo.py``'s ``machine_ceiling``).

Usage: ``python benchmarks/bench_reproduce.py [--repeat 1] [--only quick|default] [--workers N]
[--repo PATH]`` (``--repo``: another source tree to time, e.g. a checkout of the commit before).
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_montecarlo import machine_ceiling

TARGETS_S = {"default": 15.0, "quick": 6.0}
_DONE = re.compile(r"^\[(\d+)/(\d+)\] (.*): done \(([\d.]+) s\)$", re.M)
_CLUSTER = re.compile(r"^hsv reproduce: local Dask cluster of (\d+) workers? ready after ([\d.]+) s", re.M)


def run_once(mode: str, workers: int | None, repo: Path) -> dict:
    """One ``hsv reproduce`` (``mode`` "quick" or "default") of the source tree ``repo`` into a
    fresh folder: its wall time, each stage's time [s] and the cluster's start-up line."""
    env = dict(
        os.environ,
        MPLBACKEND="Agg",
        PYTHONPATH=os.pathsep.join(filter(None, [str(repo), os.environ.get("PYTHONPATH")])),
    )
    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        argv = [sys.executable, "-m", "hsv_jsbsim", "reproduce", "--out", str(Path(tmp) / "out")]
        if mode == "quick":
            argv.append("--quick")
        if workers is not None:
            argv += ["--workers", str(workers)]
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        # cwd: ``python -m`` puts the working folder first on the path, so run from the tree
        proc = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=1800, cwd=repo)
        wall = time.perf_counter() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    if proc.returncode != 0:
        raise SystemExit(f"hsv reproduce failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    stages = [(int(i), title, float(s)) for i, _, title, s in _DONE.findall(proc.stderr)]
    cl = _CLUSTER.search(proc.stderr)
    return {
        "wall": wall,
        "cpu": cpu,
        "stages": stages,
        "cluster": (int(cl.group(1)), float(cl.group(2))) if cl else None,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs of each mode (the fastest is shown)")
    ap.add_argument("--only", choices=("quick", "default"), help="one mode only")
    ap.add_argument("--workers", type=int, help="hsv reproduce --workers N (default: the command's)")
    ap.add_argument(
        "--repo",
        type=Path,
        default=Path(__file__).resolve().parents[1],
        help="the source tree to run (default: this checkout; another one, e.g. a checkout of an "
        "earlier commit, gives the before-and-after in the same session)",
    )
    args = ap.parse_args(argv)
    modes = [args.only] if args.only else ["quick", "default"]
    print(f"source tree {args.repo}; load average (1 min) {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    ceiling = machine_ceiling()
    for mode in modes:
        best = min(
            (run_once(mode, args.workers, args.repo.resolve()) for _ in range(args.repeat)), key=lambda r: r["wall"]
        )
        print(f"\nhsv reproduce{' --quick' if mode == 'quick' else ''}:")
        for i, title, s in best["stages"]:
            print(f"  stage {i} {title:<48s} {s:6.1f} s")
        if best["cluster"] is not None:
            n, s = best["cluster"]
            print(f"  local Dask cluster ({n} workers) ready after {s:.1f} s (in the background)")
        target = TARGETS_S[mode]
        print(
            f"  whole command {best['wall']:.1f} s; target <= {target:g} s; ratio {best['wall'] / target:.2f} "
            f"({'meets' if best['wall'] <= target else 'misses'} it)"
        )
        print(
            f"  CPU time of all its processes {best['cpu']:.1f} s (wall x cores used: "
            f"{best['cpu'] / best['wall']:.2f}; on {os.cpu_count()} idle cores the wall time is at least "
            f"{best['cpu'] / (os.cpu_count() or 1):.1f} s)"
        )
    print(
        f"\nmachine_ceiling = {ceiling:.3f}   (two CPU-bound processes side by side vs one after the "
        f"other, measured before the runs; 2.0 on two idle cores); load average now {os.getloadavg()[0]:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
