"""Speed benchmarks of the aerodynamics stack (issue 3).  Each benchmark is one function that
prints its result and returns a dict; ``main`` runs them all.

    python benchmarks/bench_aero.py            # all benchmarks
    python benchmarks/bench_aero.py kernel     # only the named ones

Kernel: ``hsv_jsbsim.aero.gasdynamics.oblique_shock`` on 10^6 random (Mach, theta) pairs against
pygasflow's ``oblique_shockwave_solver`` on a 10^3 subsample, timed in the same run; the
target is a per-element speed ratio of at least 1000.  pygasflow is a test dependency, so it
is imported here, never by the package.

Database: the benchmark grid's build beside the facet kernel alone on the same grid (issue 17:
at most 0.3 s and 3 times the kernel), and beside a Python loop of scalar calls.
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np


def _best_time(func, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_oblique_shock_kernel(n=10**6, n_ref=10**3, seed=0, repeat=5):
    """Per-element time of oblique_shock (n pairs, best of ``repeat``) and of pygasflow's
    oblique_shockwave_solver (n_ref attached pairs of the same sample, one array call, best of
    2); prints and returns the ratio."""
    from pygasflow.solvers import oblique_shockwave_solver

    from hsv_jsbsim.aero.gasdynamics import oblique_shock

    rng = np.random.default_rng(seed)
    mach = rng.uniform(1.05, 30.0, n)
    theta_rad = rng.uniform(0.0, np.radians(45.0), n)  # about 7 % detached

    result = oblique_shock(mach, theta_rad)  # warm-up, and the attached mask
    t_ours = _best_time(lambda: oblique_shock(mach, theta_rad), repeat) / n

    # pygasflow raises for a whole array if one element is detached: sample attached pairs
    idx = rng.choice(np.flatnonzero(result.attached), n_ref, replace=False)
    m_ref, th_ref_deg = mach[idx], np.degrees(theta_rad[idx])

    def ref():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return oblique_shockwave_solver("mu", m_ref, "theta", th_ref_deg)

    out = ref()
    t_ref = _best_time(ref, 2) / n_ref
    max_rel = max(
        float(np.max(np.abs(ours[idx] / np.asarray(theirs, float) - 1.0)))
        for ours, theirs in ((np.degrees(result.beta_rad), out[4]), (result.p_ratio, out[6]), (result.mach2, out[2]))
    )
    ratio = t_ref / t_ours
    print(
        f"kernel: oblique_shock {t_ours * 1e9:.0f} ns/element over {n} pairs "
        f"({100 * (1 - result.attached.mean()):.1f} % detached); pygasflow "
        f"oblique_shockwave_solver {t_ref * 1e6:.0f} us/element over {n_ref}; "
        f"speed ratio {ratio:.0f} (target >= 1000); max relative difference "
        f"{max_rel:.1e}"
    )
    return {
        "ours_s_per_element": t_ours,
        "pygasflow_s_per_element": t_ref,
        "ratio": ratio,
        "max_rel_difference": max_rel,
    }


def bench_database(repeat=5, n_loop=200, seed=0):
    """The aero database of the default vehicle: Mach 5..25 (21) x alpha -10..20 (31) x beta
    -10..10 (21) x rudder (5 values) = 68355 conditions x 12 facets; target (issue 17) at most
    0.3 s and at most 3 times the facet kernel alone.

    Kernel alone, in the same run: ``facetflow.local_flow`` on the grid's own 820 260
    (Mach, local inclination) pairs, every (condition, facet) once, as one array.  The build
    does more than that (the central differences of the pressure law for the stability and
    damping derivatives, the loads, p_rms); the ratio says how much.  The two are timed in
    alternation, best of ``repeat`` each, after a warm-up.  Then the peak traced memory of one
    more build (tracemalloc), the process's peak RSS, and the old baseline: the same
    per-condition work done by a Python loop of scalar calls on ``n_loop`` random grid points
    (the per-condition speed ratio)."""
    import resource
    import tracemalloc

    from hsv_jsbsim.aero import database as aerodb
    from hsv_jsbsim.aero import facetflow as ff
    from hsv_jsbsim.prms.levels import prms
    from hsv_jsbsim.vehicle.geometry import default_vehicle

    vehicle = default_vehicle()
    grid = dict(
        mach=np.linspace(5.0, 25.0, 21),
        alpha_deg=np.linspace(-10.0, 20.0, 31),
        beta_deg=np.linspace(-10.0, 10.0, 21),
        rudder=np.linspace(-20.0, 20.0, 5),
    )
    n = int(np.prod([v.size for v in grid.values()]))
    panels = ff.prepare(vehicle)
    aerodb.build(vehicle, [10.0], [0.0], [0.0], rudder=[0.0])  # warm-up (lazy imports)

    # the kernel's input: every facet's local inclination at every grid condition
    shape = (*(v.size for v in grid.values()), panels.n_facets)
    per_facet = ff.evaluate(
        panels,
        grid["mach"][:, None, None, None],
        np.radians(grid["alpha_deg"])[None, :, None, None],
        np.radians(grid["beta_deg"])[None, None, :, None],
        channels_deg={"rudder": grid["rudder"][None, None, None, :]},
        per_facet=True,
    )
    theta_rad = np.ascontiguousarray(per_facet.theta_rad)
    mach = np.ascontiguousarray(np.broadcast_to(grid["mach"][:, None, None, None, None], shape))
    base = np.ascontiguousarray(
        np.broadcast_to(np.r_[panels.base, np.zeros(panels.n_facets - panels.base.size, bool)], shape)
    )
    t_build = t_kernel = np.inf
    for _ in range(repeat):
        t_kernel = min(t_kernel, _best_time(lambda: ff.local_flow(mach, theta_rad, base), 1))
        t_build = min(t_build, _best_time(lambda: aerodb.build(vehicle, **grid), 1))
    tracemalloc.start()
    ds = aerodb.build(vehicle, **grid)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    rng = np.random.default_rng(seed)
    pts = [tuple(rng.choice(v) for v in grid.values()) for _ in range(n_loop)]

    def loop():
        for m, a, b, r in pts:
            res = ff.evaluate(
                panels, m, np.radians(a), np.radians(b), channels_deg={"rudder": r}, per_facet=True, derivatives=True
            )
            prms(res.rho_ratio, res.velocity_ratio, res.mach_e)
            ff.damping_derivatives(panels, m, np.radians(a), np.radians(b))

    t_loop = _best_time(loop, 1) / n_loop
    ratio = t_loop / (t_build / n)
    print(
        f"database: {n} conditions x {ds.sizes['facet']} facets in {t_build:.3f} s (target <= 0.3 s), "
        f"{t_build / n * 1e6:.1f} us/condition; facet kernel alone (local_flow on the grid's "
        f"{theta_rad.size} (Mach, theta) pairs) {t_kernel:.3f} s; build / kernel {t_build / t_kernel:.2f} "
        f"(target <= 3); peak traced memory {peak / 2**20:.0f} MiB (Dataset {ds.nbytes / 2**20:.0f} MiB), "
        f"peak RSS {rss_mb:.0f} MiB; Python loop of scalar calls {t_loop * 1e6:.0f} us/condition, "
        f"speed ratio {ratio:.0f}"
    )
    return {
        "seconds": t_build,
        "kernel_seconds": t_kernel,
        "build_over_kernel": t_build / t_kernel,
        "conditions": n,
        "peak_traced_bytes": peak,
        "peak_rss_mib": rss_mb,
        "loop_s_per_condition": t_loop,
        "ratio": ratio,
    }


BENCHMARKS = {
    "kernel": bench_oblique_shock_kernel,
    "database": bench_database,
}


def main(argv=None):
    names = (sys.argv[1:] if argv is None else argv) or list(BENCHMARKS)
    unknown = [name for name in names if name not in BENCHMARKS]
    if unknown:
        print(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    return {name: BENCHMARKS[name]() for name in names} and 0


if __name__ == "__main__":
    sys.exit(main())
