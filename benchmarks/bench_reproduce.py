"""Benchmark of ``hsv reproduce`` (issue 17): the time of each stage, and the ratio to the targets.

Runs the real command, ``python -m hsv_jsbsim reproduce [--quick] --out TMP``, as a user does
(imports, the local Dask cluster, every stage, the report), ``--repeat`` times each (the fastest
kept: the machine is shared), and prints from its stderr the time of each stage (the ``[i/7] ...:
done (x s)`` lines of :func:`hsv_jsbsim.report.document.run_stages`) and the ``cluster`` line of
the shared local cluster (started in the background while the first stages run), then the wall
time of the whole command beside its target: <= 15 s for the default pass, <= 6 s for
``--quick`` (ratio = time / target: at most 1 meets it), and the CPU time of all its processes
(the command, the Dask workers), which a loaded machine does not inflate as much as the wall
time (sampled from /proc for every process of the command's session: the fork server and its
workers are not waited for by the command, so its children's rusage misses them).  The load
of the machine is printed
beside it (the 1-minute load average, and the speed-up two CPU-bound processes get right now,
2.0 on two idle cores: ``benchmarks/bench_montecarlo.py``'s ``machine_ceiling``).

Usage: ``python benchmarks/bench_reproduce.py [--repeat 1] [--only quick|default] [--workers N]
[--repo PATH] [--baseline PATH]`` (``--repo``: the source tree to time; ``--baseline``: another
one, e.g. a checkout of the commit before, run alternately with it, and the ratios).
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


def _session_cpu(sid: int, seen: dict) -> None:
    """Add to ``seen`` (pid -> [CPU seconds, parent pid, command line]) every process of session ``sid`` (its own user +
    system time, read from /proc: the fork server and its workers are not children that the
    command waits for, so ``RUSAGE_CHILDREN`` misses them)."""
    tick = os.sysconf("SC_CLK_TCK")
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid:  # field 6 of stat: the session id
            pid, ppid = int(d), int(fields[1])
            try:  # read each time: a process seen between its fork and its exec shows its parent's
                cmd = Path(f"/proc/{d}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                cmd = ""
            old = seen.get(pid, [0.0, ppid, ""])
            seen[pid] = [max(old[0], (int(fields[11]) + int(fields[12])) / tick), ppid, cmd or old[2]]


def _roles(main_pid: int, seen: dict) -> dict:
    """CPU seconds of the command's processes by role: the command itself, the fork server, the
    workers (its children, or the command's spawned children), the rest (resource tracker)."""
    server = next((p for p, (_, pp, cmd) in seen.items() if pp == main_pid and "forkserver" in cmd), None)
    out = {"command": 0.0, "fork server": 0.0, "workers": 0.0, "other": 0.0}
    for pid, (cpu, ppid, cmd) in seen.items():
        if pid == main_pid:
            out["command"] += cpu
        elif pid == server:
            out["fork server"] += cpu
        elif ppid == server or (ppid == main_pid and "spawn_main" in cmd):
            out["workers"] += cpu
        else:
            out["other"] += cpu
    return out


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
        # cwd: ``python -m`` puts the working folder first on the path, so run from the tree; a
        # session of its own, whose processes' CPU time is sampled from /proc (_session_cpu)
        with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
            proc = subprocess.Popen(argv, stdout=out, stderr=err, text=True, env=env, cwd=repo, start_new_session=True)
            seen: dict = {}
            while proc.poll() is None:
                _session_cpu(proc.pid, seen)
                time.sleep(0.05)
            wall = time.perf_counter() - t0
            err.seek(0)
            stderr = err.read()
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        waited = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
        cpu = max(waited, sum(v[0] for v in seen.values()))
        roles = _roles(proc.pid, seen)
    if proc.returncode != 0:
        raise SystemExit(f"hsv reproduce failed ({proc.returncode}):\n{stderr[-3000:]}")
    stages = [(int(i), title, float(s)) for i, _, title, s in _DONE.findall(stderr)]
    cl = _CLUSTER.search(stderr)
    return {
        "wall": wall,
        "cpu": cpu,
        "stages": stages,
        "cluster": (int(cl.group(1)), float(cl.group(2))) if cl else None,
        "roles": roles,
    }


def _report(mode: str, best: dict) -> None:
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
    print("  of which " + ", ".join(f"{k} {v:.1f} s" for k, v in best["roles"].items()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs of each mode (the fastest is shown)")
    ap.add_argument("--only", choices=("quick", "default"), help="one mode only")
    ap.add_argument("--workers", type=int, help="hsv reproduce --workers N (default: the command's)")
    ap.add_argument(
        "--repo",
        type=Path,
        default=Path(__file__).resolve().parents[1],
        help="the source tree to run (default: this checkout)",
    )
    ap.add_argument(
        "--baseline",
        type=Path,
        help="another source tree (e.g. a checkout of an earlier commit) run alternately with --repo "
        "in the same session; its rows and the ratios repo / baseline are printed too",
    )
    args = ap.parse_args(argv)
    modes = [args.only] if args.only else ["quick", "default"]
    trees = [args.repo.resolve()] + ([args.baseline.resolve()] if args.baseline else [])
    print(f"source tree {trees[0]}; load average (1 min) {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    ceiling = machine_ceiling()
    for mode in modes:
        runs: dict = {t: [] for t in trees}
        for _ in range(args.repeat):
            for t in trees:  # alternately, so that both see the same load
                runs[t].append(run_once(mode, args.workers, t))
        best = {t: min(r, key=lambda x: x["wall"]) for t, r in runs.items()}
        for t in trees:
            if len(trees) > 1:
                print(f"\n[{'this tree' if t == trees[0] else 'baseline'} {t}]", end="")
            _report(mode, best[t])
        if len(trees) > 1:
            a, b = best[trees[0]], best[trees[1]]
            print(
                f"  ratio this / baseline: wall {a['wall'] / b['wall']:.3f}, CPU {a['cpu'] / b['cpu']:.3f}; "
                + ", ".join(
                    f"stage {i} {sa / sb:.2f}"
                    for (i, _, sa), (_, _, sb) in zip(a["stages"], b["stages"], strict=False)
                    if sb > 0
                )
            )
    print(
        f"\nmachine_ceiling = {ceiling:.3f}   (two CPU-bound processes side by side vs one after the "
        f"other, measured before the runs; 2.0 on two idle cores); load average now {os.getloadavg()[0]:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
