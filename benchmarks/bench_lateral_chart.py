"""Benchmark of the whole ``hsv lateral chart`` command (issue 17: <= 1.5 s for the default grid).

Runs ``python -m hsv_jsbsim lateral chart --out TMP --quiet`` as a user does, ``--repeat`` times
(the fastest kept: the machine is shared), and prints its wall and CPU time beside the target,
then where the CPU time goes, measured in one process with the same calls as the command:

* ``imports``: the command's modules (numpy, scipy, xarray, pandas, trimesh, matplotlib, the
  lateral model) and, for scale, the bare interpreter and ``import matplotlib.pyplot`` alone;
* ``maps``: :func:`hsv_jsbsim.stability.lateral.stability_maps` on the default grid;
* ``figures``: the three PNGs (:func:`hsv_jsbsim.plots.lateral.save_maps_figures`);
* ``tables``: the CSV and the NetCDF file (xarray's ``to_netcdf`` imports ``dask.distributed``
  to choose its file lock, when dask is installed: printed on its own).

``--repo PATH`` adds another source tree (e.g. a checkout of the commit before) timed
alternately with this one in the same run, and the ratio of each row (this / that).

Usage: ``python benchmarks/bench_lateral_chart.py [--repeat 3] [--repo PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 1.5

_DRIVER = r"""
import json, sys, time, tempfile
t0 = time.process_time()
import numpy, scipy.linalg, xarray, pandas, matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from hsv_jsbsim import cli
from hsv_jsbsim.commands import lateral as cmd
from hsv_jsbsim.plots.lateral import save_maps_figures
from hsv_jsbsim.stability import lateral
t1 = time.process_time()
args = cli.build_parser().parse_args(["lateral", "chart", "--out", sys.argv[1], "--quiet"])
ds = cmd._stability_maps(cmd._vehicle(args), args, cmd._maps_kw(args))
t2 = time.process_time()
save_maps_figures(args.out, ds)
t3 = time.process_time()
import dask.distributed  # what xarray's to_netcdf imports to choose its lock
t4 = time.process_time()
cmd._write_maps(args.out, ds)
t5 = time.process_time()
print(json.dumps(dict(imports=t1 - t0, maps=t2 - t1, figures=t3 - t2, distributed=t4 - t3, tables=t5 - t4)))
"""


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _env(repo: Path) -> dict:
    return dict(
        os.environ,
        MPLBACKEND="Agg",
        PYTHONPATH=os.pathsep.join(filter(None, [str(repo), os.environ.get("PYTHONPATH")])),
    )


def _timed(argv, repo: Path) -> tuple[float, float, str]:
    c0, t0 = _children_cpu(), time.perf_counter()
    p = subprocess.run(argv, capture_output=True, text=True, env=_env(repo), cwd=repo, timeout=900)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if p.returncode != 0:
        raise SystemExit(f"{argv} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return wall, cpu, p.stdout


def measure(repo: Path) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_lateral_") as tmp:
        wall, cpu, _ = _timed(
            [sys.executable, "-m", "hsv_jsbsim", "lateral", "chart", "--out", tmp + "/a", "--quiet"], repo
        )
        _, bare, _ = _timed([sys.executable, "-c", "pass"], repo)
        _, pyplot, _ = _timed([sys.executable, "-c", "import matplotlib.pyplot"], repo)
        _, _, out = _timed([sys.executable, "-c", _DRIVER, tmp + "/b"], repo)
    parts = json.loads(out.strip().splitlines()[-1])
    return dict(wall=wall, cpu=cpu, interpreter=bare, pyplot_alone=pyplot, **parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--repo", type=Path, help="another source tree, timed alternately (the baseline)")
    args = ap.parse_args(argv)
    here = Path(__file__).resolve().parents[1]
    trees = [here] + ([args.repo.resolve()] if args.repo else [])
    print(f"load average (1 min) {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    best: dict[Path, dict] = {}
    for _ in range(args.repeat):
        for tree in trees:
            r = measure(tree)
            for k, v in r.items():
                best.setdefault(tree, {})
                best[tree][k] = min(v, best[tree].get(k, float("inf")))
    rows = ["wall", "cpu", "interpreter", "pyplot_alone", "imports", "maps", "figures", "distributed", "tables"]
    head = f"{'(fastest of ' + str(args.repeat) + ') [s]':<28s}" + "".join(f"{str(t)[-24:]:>26s}" for t in trees)
    print(head + ("   ratio" if len(trees) == 2 else ""))
    for k in rows:
        vals = [best[t][k] for t in trees]
        line = f"{k:<28s}" + "".join(f"{v:26.2f}" for v in vals)
        if len(trees) == 2:
            line += f"   {vals[0] / vals[1]:.3f}"
        print(line)
    b = best[here]
    print(
        f"whole command: {b['wall']:.2f} s wall, {b['cpu']:.2f} s CPU; target <= {TARGET_S:g} s; ratio "
        f"{b['wall'] / TARGET_S:.2f} (wall), {b['cpu'] / TARGET_S:.2f} (CPU); its floor without the figures: "
        f"imports {b['imports']:.2f} + maps {b['maps']:.2f} + tables {b['distributed'] + b['tables']:.2f} s CPU"
    )
    print(f"load average now {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
