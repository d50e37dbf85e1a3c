"""Benchmark: the 400 x 400 stability chart at 1 Hz (issue 4 speed and accuracy targets).

Prints, all measured in this run:

1. the chart time of ``hsv_jsbsim.stability.mathieu.stability_chart`` over a in [-10, 120], b in [0, 120]
   1/s^2 (best of 5 after a warm-up);
2. the max |k error| [log10/s] on 240 sampled grid points against an independent monodromy from
   ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12, atol 1e-14, both unit initial states);
3. the per-point time of the paper's approach -- ``solve_ivp`` (RK45, default tolerances, like
   MATLAB's ode45) over ten periods from beta = 1, beta' = 0 for one point at a time -- and its
   ratio to the chart's per-point time;
4. the plain vectorised classical RK4 baseline (100 steps per period, one-period monodromy) time
   and max error on the same sample;
5. the paper's k over ``hsv reproduce``'s stage-4 chart (200 x 200, a in [-10, 120], b in
   [0, 120] 1/s^2, 1 Hz, ten periods): from the monodromy's tenth power
   (``growth_rate(method="paper")``) against the former RK4 march over the ten periods
   (``mathieu._k_paper_rk4``), their time ratio, the largest and median |difference| and the
   share of truly stable points each calls unstable (issue 17);
6. ``hsv lateral chart``'s maps on the default grids (``lateral.stability_maps``, 1, 10 and
   100 Hz, the vehicle's SAS schedule designed beforehand) in one batch against the same maps one
   point at a time (one ``linear_model`` per point, one Floquet solve per point and scale, the
   batch's step count): the per-point time is measured on a sample of ``--per-point-sample``
   points of each map and frequency and scaled to the whole map; their ratio (issue 17).

Run: ``python benchmarks/bench_mathieu.py [--paper-n 200] [--per-point-sample 24]``.  Targets:
chart < 0.3 s, error <= 1e-6, ratio >= 1000; the paper's k chart at least 20 times faster than
the RK4; the lateral maps <= 1.5 s.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.stability.mathieu import stability_chart

LN10 = np.log(10.0)
F_HZ = 1.0
W = 2.0 * np.pi * F_HZ
T = 1.0 / F_HZ


def k_solve_ivp(a, b):
    """k [log10/s] from a tight solve_ivp monodromy (independent oracle)."""

    def rhs(t, y):
        q = a + b * np.sin(W * t)
        return [y[1], -q * y[0], y[3], -q * y[2]]

    sol = solve_ivp(rhs, (0.0, T), [1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14)
    m = sol.y[:, -1].reshape(2, 2).T
    return np.log(np.max(np.abs(np.linalg.eigvals(m)))) / (T * LN10)


def k_paper_point(a, b):
    """The paper's per-point approach: solve_ivp over ten periods, k = log10|beta(T)| / T."""

    def rhs(t, y):
        return [y[1], -(a + b * np.sin(W * t)) * y[0]]

    sol = solve_ivp(rhs, (0.0, 10 * T), [1.0, 0.0])
    return np.log10(abs(sol.y[0, -1])) / (10 * T)


def rk4_chart(a, b, steps=100):
    """Plain vectorised classical RK4 one-period monodromy, k from its eigenvalues."""
    h = T / steps
    y = np.stack(
        np.broadcast_arrays(np.ones_like(a * b), np.zeros_like(a * b), np.zeros_like(a * b), np.ones_like(a * b))
    )
    for i in range(steps):
        t = i * h

        def f(t, y):
            q = a + b * np.sin(W * t)
            return np.stack([y[1], -q * y[0], y[3], -q * y[2]])

        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    tr = y[0] + y[3]
    det = y[0] * y[3] - y[1] * y[2]
    disc = np.sqrt((tr * tr - 4 * det).astype(complex))
    mu = np.maximum(np.abs((tr + disc) / 2), np.abs((tr - disc) / 2))
    return np.log(mu) / (T * LN10)


def paper_k_rows(n):
    """Row 5: the paper's k over the n x n stage-4 chart, monodromy power against the former RK4."""
    aa, bb = np.meshgrid(np.linspace(-10.0, 120.0, n), np.linspace(0.0, 120.0, n))
    mathieu.growth_rate(aa[:4, :4], bb[:4, :4], F_HZ, method="paper")  # warm-up
    t0 = time.perf_counter()
    k_new = mathieu.growth_rate(aa, bb, F_HZ, method="paper")
    t_new = time.perf_counter() - t0
    t0 = time.perf_counter()
    k_old = mathieu._k_paper_rk4(aa, bb, np.asarray(F_HZ), np.asarray(0.0), 10, None)
    t_old = time.perf_counter() - t0
    stable = mathieu.growth_rate(aa, bb, F_HZ) < 1e-6
    d = np.abs(k_new - k_old)
    print(
        f"paper's k, {n}x{n} chart at 1 Hz, ten periods: monodromy power {t_new:.3f} s, former RK4 {t_old:.2f} s, "
        f"ratio {t_old / t_new:.0f}"
    )
    print(
        f"  |k_monodromy - k_rk4|: max {d.max():.2e}, median {np.median(d):.2e} log10/s (the RK4's step error; "
        f"largest where beta(10 T) is near a zero); stable points called unstable: "
        f"{np.mean(k_new[stable] > 0):.6f} (monodromy) vs {np.mean(k_old[stable] > 0):.6f} (RK4)"
    )
    return t_old / t_new


def lateral_rows(sample):
    """Row 6: the default lateral maps in one batch against one point at a time (sampled)."""
    from hsv_jsbsim.stability.schedule import schedule_for
    from hsv_jsbsim.vehicle.geometry import default_vehicle

    veh = default_vehicle()
    freqs = [1.0, 10.0, 100.0]
    d = lateral.MAP_DEFAULTS
    alts, scales, machs = (np.asarray(d[k]) for k in ("altitudes_m", "scales", "machs"))
    m0 = float(d["mach"])
    t0 = time.perf_counter()
    schedule_for(veh)  # designed once per vehicle (cached), as the command's first step does
    t_sched = time.perf_counter() - t0
    t0 = time.perf_counter()
    lateral.stability_maps(veh, freqs)
    t_batch = time.perf_counter() - t0
    rng = np.random.default_rng(3)
    t_point = 0.0
    for f in freqs:
        b_as = lateral.linear_model(veh, m0, alts, 0.0, "full")
        n_as = lateral.default_steps(*b_as._stack(scales[:, None]), f)
        b_ma = lateral.linear_model(veh, machs[:, None], alts[None, :], 0.0, "full")
        n_ma = lateral.default_steps(b_ma.A0, b_ma.A1, f)
        t0 = time.perf_counter()
        for _ in range(sample):
            h, s = float(rng.choice(alts)), float(rng.choice(scales))
            one = lateral.linear_model(veh, m0, h, 0.0, "full")
            one.growth_rate(f, s, steps_per_period=n_as)
            mathieu.growth_rate(one.coefficients.a, s * one.coefficients.b, f)
        t_point += (time.perf_counter() - t0) / sample * alts.size * scales.size
        t0 = time.perf_counter()
        for _ in range(sample):
            m, h = float(rng.choice(machs)), float(rng.choice(alts))
            one = lateral.linear_model(veh, m, h, 0.0, "full")
            one.growth_rate(f, 1.0, steps_per_period=n_ma)
            mathieu.growth_rate(one.coefficients.a, one.coefficients.b, f)
        t_point += (time.perf_counter() - t0) / sample * machs.size * alts.size
    n_pts = alts.size * scales.size + machs.size * alts.size
    print(
        f"lateral maps, default grids ({n_pts} points x {len(freqs)} frequencies): batch {t_batch:.2f} s "
        f"(+ the SAS schedule design {t_sched:.2f} s, once per vehicle); one point at a time "
        f"{t_point:.1f} s (from {sample} points per map and frequency); ratio {t_point / t_batch:.0f}"
    )
    return t_batch


def main():
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--paper-n", type=int, default=200, help="grid points per axis of the paper's k chart")
    ap.add_argument("--per-point-sample", type=int, default=24, help="points timed one at a time per map")
    args = ap.parse_args()
    a = np.linspace(-10.0, 120.0, 400)
    b = np.linspace(0.0, 120.0, 400)
    stability_chart(a, b, F_HZ)  # warm-up
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        chart = stability_chart(a, b, F_HZ)
        times.append(time.perf_counter() - t0)
    t_chart = min(times)
    n_pts = a.size * b.size
    print(
        f"chart 400x400 at 1 Hz: {t_chart:.4f} s (best of 5; median {np.median(times):.4f} s), "
        f"{t_chart / n_pts * 1e6:.3f} us/point"
    )

    rng = np.random.default_rng(20240401)
    ia = rng.integers(0, a.size, 240)
    ib = rng.integers(0, b.size, 240)
    k_ref = np.array([k_solve_ivp(a[i], b[j]) for i, j in zip(ia, ib, strict=True)])
    k_ours = chart.values[ib, ia]
    err = np.abs(k_ours - k_ref)
    print(f"max |k error| vs solve_ivp (DOP853 rtol 1e-12) on {ia.size} points: {err.max():.3e} log10/s")

    n_paper = 100
    t0 = time.perf_counter()
    for i, j in zip(ia[:n_paper], ib[:n_paper], strict=True):
        k_paper_point(a[i], b[j])
    t_paper = (time.perf_counter() - t0) / n_paper
    ratio = t_paper / (t_chart / n_pts)
    print(f"per-point solve_ivp over ten periods (paper's approach): {t_paper * 1e3:.3f} ms/point")
    print(f"speed ratio per point (solve_ivp / chart): {ratio:.0f}")

    t0 = time.perf_counter()
    k_rk4 = rk4_chart(a[None, :], b[:, None])
    t_rk4 = time.perf_counter() - t0
    err_rk4 = np.abs(k_rk4[ib, ia] - k_ref).max()
    print(f"baseline vectorised RK4 (100 steps/period) chart: {t_rk4:.3f} s, max error {err_rk4:.3e} log10/s")
    ok = t_chart < 0.3 and err.max() <= 1e-6 and ratio >= 1000
    print(f"targets (chart < 0.3 s, error <= 1e-6, ratio >= 1000): {'met' if ok else 'NOT met'}")
    paper_ratio = paper_k_rows(args.paper_n)
    t_maps = lateral_rows(args.per_point_sample)
    print(
        f"targets (paper's k >= 20 x the RK4, lateral maps <= 1.5 s): "
        f"{'met' if paper_ratio >= 20 and t_maps <= 1.5 else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
