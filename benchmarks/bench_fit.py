"""Speed of the fin fit (issue 17): ``hsv vehicle fit data/vehicles/targets/paper_tables.toml``.

    python benchmarks/bench_fit.py              # the fit and its trade-off, old path and new
    python benchmarks/bench_fit.py --fit-only   # only the fit (the old path's trade-off takes 1-2 min)
    python benchmarks/bench_fit.py --command    # also the whole command in a fresh process

Rows: the example's work (``FitSpec.fit`` and ``FitSpec.tradeoff``) on the batched path
(:mod:`hsv_jsbsim.stability.fin_batch`: many fin-parameter sets per facet-flow call, the
Jacobian's points in one batch) and on the one-set-at-a-time reference path
(``fit_fins(..., _reference=True)``: the candidate vehicle built and ``derivatives`` called for
every evaluation, scipy's own finite differences), timed in the same run, their ratio, and
whether the results are equal (cost, fitted parameters, residuals, the trade-off table).
``--command`` times ``hsv vehicle fit`` itself (imports, figure and files included) against the
target of well under 10 s.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TARGETS = REPO / "data" / "vehicles" / "targets" / "paper_tables.toml"


def _timed(func):
    t0 = time.perf_counter()
    out = func()
    return out, time.perf_counter() - t0


def _same_fit(a, b) -> bool:
    return (
        a.cost == b.cost
        and a.nfev == b.nfev
        and all(a.parameters[k] == b.parameters[k] for k in b.parameters)
        and a.residuals.equals(b.residuals)
    )


def bench_fit(tradeoff=True):
    """Time the example's fit (and trade-off) on both paths; print and return the ratio."""
    from hsv_jsbsim.stability import fins

    spec = fins.load_fit_spec(TARGETS)
    spec.fit(max_nfev=2, warn=False)  # warm-up: imports, the vehicle's mass properties

    def work(reference):
        fit = spec.fit(_reference=reference)
        table = spec.tradeoff(_reference=reference) if tradeoff and spec.tradeoff_overhangs_m else None
        return fit, table

    (fit_new, table_new), t_new = _timed(lambda: work(False))
    (fit_old, table_old), t_old = _timed(lambda: work(True))
    same = _same_fit(fit_new, fit_old)
    if tradeoff:
        same = same and table_new.equals(table_old)
    what = "fit + trade-off" if tradeoff else "fit"
    n_limits = len(spec.tradeoff_overhangs_m) if tradeoff else 0
    print(
        f"fin fit ({TARGETS.name}: {what}, {n_limits} overhang limits): batched {t_new:.2f} s, "
        f"one set at a time (reference) {t_old:.2f} s; ratio {t_old / t_new:.1f}; "
        f"results {'identical' if same else 'DIFFERENT'}"
    )
    return {"new_s": t_new, "reference_s": t_old, "ratio": t_old / t_new, "identical": same}


def bench_command():
    """Wall time of ``hsv vehicle fit`` in a fresh process (best of 2), against < 10 s."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(2):
            t0 = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "hsv_jsbsim.cli",
                    "vehicle",
                    "fit",
                    str(TARGETS),
                    "--out",
                    "fit.toml",
                    "--quiet",
                ],
                cwd=tmp,
                check=True,
                stdout=subprocess.DEVNULL,
            )
            times.append(time.perf_counter() - t0)
    best = float(np.min(times))
    print(f"hsv vehicle fit {TARGETS.name}: {best:.2f} s wall, whole command (target well under 10 s)")
    return {"command_s": best}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fit-only", action="store_true", help="only the fit, not the trade-off sweep")
    ap.add_argument("--command", action="store_true", help="also time the whole command in a fresh process")
    args = ap.parse_args(argv)
    bench_fit(tradeoff=not args.fit_only)
    if args.command:
        bench_command()
    return 0


if __name__ == "__main__":
    sys.exit(main())
