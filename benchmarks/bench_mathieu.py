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
   and max error on the same sample.

Run: ``python benchmarks/bench_mathieu.py``.  Targets: chart < 0.3 s, error <= 1e-6, ratio >= 1000.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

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


def main():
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


if __name__ == "__main__":
    main()
