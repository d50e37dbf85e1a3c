"""Exact Mathieu histories and Floquet exponents for the growth-rate tests, from scipy's
solve_ivp (DOP853) at tight tolerance: an algorithm independent of the package's kernels.

beta'' + c beta' + (a + b sin(2 pi f t)) beta = 0, a and b [1/s^2], c [1/s], f [Hz].
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-10, 1e-14
BETA0_RAD = math.radians(1.0)  # the records' initial sideslip


def mathieu_history(a, b, freq_hz, duration_s, dt_s=1e-3, damping=0.0, x0=(BETA0_RAD, 0.0)):
    """(t [s], beta) sampled every dt_s, as a flight record would be."""
    w = 2.0 * np.pi * freq_hz

    def rhs(t, x):
        return [x[1], -damping * x[1] - (a + b * np.sin(w * t)) * x[0]]

    t = np.arange(0.0, duration_s + dt_s / 2, dt_s)
    sol = solve_ivp(rhs, (0.0, t[-1]), x0, t_eval=t, rtol=RTOL, atol=ATOL, method="DOP853")
    return sol.t, sol.y[0]


def floquet_k(a, b, freq_hz, damping=0.0):
    """Exact growth rate [log10/s]: ln(max |eig M|) / (T ln 10), M the monodromy matrix from the
    two unit initial conditions integrated over one period T."""
    w = 2.0 * np.pi * freq_hz
    period = 1.0 / freq_hz

    def rhs(t, x):
        c = a + b * np.sin(w * t)
        return [x[1], -damping * x[1] - c * x[0], x[3], -damping * x[3] - c * x[2]]

    sol = solve_ivp(rhs, (0.0, period), [1.0, 0.0, 0.0, 1.0], rtol=1e-12, atol=1e-15, method="DOP853")
    monodromy = sol.y[:, -1].reshape(2, 2).T
    return float(np.log(np.max(np.abs(np.linalg.eigvals(monodromy)))) / (period * np.log(10.0)))


def nonlinear_mathieu_history(a, b, freq_hz, duration_s, cubic, dt_s=1e-2, x0=(1e-2, 0.0)):
    """(t [s], beta) of beta'' + (a + b sin(2 pi f t)) (beta + cubic beta^3) = 0: a parametric
    growth detuned by the cubic term (the restoring force hardens with the amplitude), which
    turns into a bounded beating oscillation."""
    w = 2.0 * np.pi * freq_hz

    def rhs(t, x):
        return [x[1], -(a + b * np.sin(w * t)) * (x[0] + cubic * x[0] ** 3)]

    t = np.arange(0.0, duration_s + dt_s / 2, dt_s)
    sol = solve_ivp(rhs, (0.0, t[-1]), x0, t_eval=t, rtol=RTOL, atol=ATOL, method="DOP853")
    return sol.t, sol.y[0]
