"""Stability of the paper's lateral Mathieu equation: exact Floquet growth rate, charts, tongues.

Wei & Huang (Eq. "Mathieu") write the lateral motion as beta'' = -[a + b sin(w_f t)] beta with
a = N_beta0/I_z - alpha_0 L_beta0/I_x and b the fluctuating part [1/s^2].  Here, with damping c
[1/s] and forcing frequency f [Hz] (w = 2 pi f, T = 1/f)::

    beta'' + c beta' + (a + b sin(2 pi f t)) beta = 0.

Growth rate (all in **log10 per second**, the paper's unit): k = ln|mu_max| / (T ln 10), mu the
Floquet multipliers (eigenvalues of the one-period monodromy matrix).  k > 0 is unstable; in the
stable regions of the undamped equation k = 0 exactly, and k = -c/(2 ln 10) with damping.

Methods of :func:`growth_rate`:

* ``"floquet"`` (default): exact.  The damping is removed by beta = exp(-c t/2) y, which gives
  y'' + (a - c^2/4 + b sin) y = 0 and k(a, b, c) = k(a - c^2/4, b, 0) - c/(2 ln 10) exactly; the
  undamped trace tr M comes from Hill's determinant (:mod:`hsv_jsbsim.stability._core.hill`), and
  |mu_max| = x + sqrt(x^2 - 1), x = |tr M|/2 > 1 (else |mu| = 1).
* ``"magnus"``: the monodromy matrix of the damped equation itself by a 4th-order Magnus
  integrator with closed-form 2 x 2 exponentials (:mod:`hsv_jsbsim.stability._core.floquet`); an independent
  exact method, used for cross-checks and for multi-frequency forcing.
* ``"paper"``: the paper's definition, k = log10(|beta(nT)| / |beta(0)|) / (nT) with beta(0) = 1,
  beta'(0) = 0 over ``n_periods`` (default 10) forcing periods: only the end value beta(nT), no
  envelope or sampling within the run.  Computed exactly from the n-th power of the one-period
  monodromy: (beta, beta')(nT) = M^n (1, 0) (with damping, through beta = exp(-c t/2) y), M by
  the sixth-order Magnus integrator (about 1e-11 relative), M^n by binary powering, vectorised
  over points; its cost does not grow with n.  (It used to march classical RK4 over the n
  periods, whose step error moved k by up to 5e-6 log10/s near zeros of beta(nT); kept as the
  private reference ``_k_paper_rk4``.)  **Fragile**: beta crosses zero, so this k swings with
  the horizon and the initial phase and is positive at many stable points (about 22 % on a
  400 x 400 chart).  Kept only to compare with the paper.

The damping identity, det M = exp(-c T), and k(a, -b) = k(a, b) (shift t by T/2) hold for all.

**Range.**  The work of every method grows with the canonical parameters (below) as sqrt|A| and
sqrt|q| (Hill truncation order, Magnus steps per period), so the solvers take
|A| <= :data:`CANONICAL_LIMIT` and |q| <= :data:`CANONICAL_LIMIT` with A = 4 (a - c^2/4) / w^2,
q = 2 b / w^2, w = 2 pi f.  At 1 Hz that is |a - c^2/4| <= 9.9e7 1/s^2 and |b| <= 2.0e8 1/s^2
(the paper's vehicle has a ~ 66 1/s^2); the limits scale with f^2.  Inputs beyond it (or whose
A, q overflow) are refused with an InputError naming them, rather than computed with overflow.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import gcd

import numpy as np
import xarray as xr

from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.stability._core import broadband as _bb
from hsv_jsbsim.stability._core import floquet as _fl
from hsv_jsbsim.stability._core import hill as _hill

LN10 = np.log(10.0)
METHODS = ("floquet", "magnus", "paper")
#: Largest |A| and |q| of the canonical form y'' + (A - 2q cos 2z) y = 0 the solvers take
#: (the module docstring, "Range").
CANONICAL_LIMIT = 1e7
#: Longest horizon (forcing periods) of ``method="paper"`` (its cost grows as log2 of it).
MAX_PAPER_PERIODS = 1_000_000_000
#: Most RK4 steps (periods x steps per period) of the former RK4 ``method="paper"`` (``_k_paper_rk4``).
MAX_PAPER_STEPS = 2_000_000
#: Highest forcing frequency [Hz] (far above any pressure fluctuation; w^2 stays a float).
MAX_FREQ_HZ = 1e9
#: Highest order of :func:`transition_curves`.
MAX_ORDERS = 100

__all__ = [
    "growth_rate",
    "stability_chart",
    "transition_curves",
    "lyapunov_broadband",
    "asymptotic_lyapunov",
    "floquet_growth_rate",
    "multi_frequency_growth_rate",
    "monodromy_matrix",
    "spectral_density",
    "LyapunovEstimate",
    "MultiFrequencyResult",
    "mathieu_parameters",
    "onset_scale",
    "OnsetScale",
]

LyapunovEstimate = _bb.LyapunovEstimate
spectral_density = _bb.spectral_density


# ----------------------------------------------------------------------------------- checks
def _check_freq(freq_hz, name="freq_hz"):
    f = check_finite(name, freq_hz)
    if np.any(f <= 0):
        raise InputError(f"{name} must be positive, got {float(f[f <= 0].ravel()[0])!r}")
    if np.any(f > MAX_FREQ_HZ):
        raise InputError(f"{name} = {float(f[f > MAX_FREQ_HZ].ravel()[0])!r} Hz is above the limit {MAX_FREQ_HZ:g} Hz")
    return f


def _check_range(a, b, f, c=0.0):
    """InputError unless the canonical A = 4 (a - c^2/4)/w^2 and q = 2 b/w^2 (w = 2 pi f) of every
    point are finite with |A|, |q| <= :data:`CANONICAL_LIMIT`."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        a_eff = np.asarray(a, dtype=float) - 0.25 * np.square(np.asarray(c, dtype=float))
        A, q = mathieu_parameters(a_eff, b, f)
        bad = ~(np.abs(A) <= CANONICAL_LIMIT) | ~(np.abs(q) <= CANONICAL_LIMIT)
    if np.any(bad):
        i = np.unravel_index(int(np.argmax(bad)), bad.shape) if bad.ndim else ()
        pick = lambda x: float(np.broadcast_to(x, bad.shape)[i])  # noqa: E731
        raise InputError(
            f"a = {pick(a):g} 1/s^2, b = {pick(b):g} 1/s^2, damping c = {pick(c):g} 1/s at freq_hz = {pick(f):g} Hz "
            f"are outside the Mathieu solvers' range: A = 4 (a - c^2/4) / w^2 = {pick(A):.3g} and q = 2 b / w^2 = "
            f"{pick(q):.3g} (w = 2 pi f) must satisfy |A|, |q| <= {CANONICAL_LIMIT:.0e}"
        )


def _to_result(k):
    k = np.asarray(k, dtype=float)
    return k[()] if k.ndim == 0 else k


def mathieu_parameters(a, b, freq_hz):
    """Canonical Mathieu parameters (A, q) of beta'' + (a + b sin(2 pi f t)) beta = 0.

    y'' + (A - 2 q cos 2z) y = 0 with w t = 2z - pi/2: A = 4 a / w^2, q = 2 b / w^2 (w = 2 pi f).
    """
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    return 4.0 * np.asarray(a, dtype=float) / w**2, 2.0 * np.asarray(b, dtype=float) / w**2


# ----------------------------------------------------------------------------------- kernels
def _ln_mu_hill(a_eff, b, f):
    """ln|mu_max| per period (undamped), binned by Hill truncation order (no per-point loop)."""
    A, q = mathieu_parameters(a_eff, b, f)
    n_lo = int(_hill.truncation_order(np.min(np.abs(A), initial=0.0), np.min(np.abs(q), initial=0.0)))
    n_hi = int(_hill.truncation_order(np.max(np.abs(A), initial=0.0), np.max(np.abs(q), initial=0.0)))
    if n_hi <= 2 * n_lo + 16:
        return _hill.log_floquet_multiplier(A, q, n_hi)  # broadcasting kept lazy
    shape = np.broadcast_shapes(A.shape, q.shape)
    A_f = np.broadcast_to(A, shape).ravel()
    q_f = np.broadcast_to(q, shape).ravel()
    N = _hill.truncation_order(A_f, q_f)
    bins = np.ceil(np.log(N / n_lo) / np.log(1.5)).astype(int)  # orders within a factor 1.5
    out = np.empty(A_f.size)
    for level in np.unique(bins):
        sel = bins == level
        out[sel] = _hill.log_floquet_multiplier(A_f[sel], q_f[sel], int(N[sel].max()))
    return out.reshape(shape)


def monodromy_matrix(a, b, freq_hz, damping=0.0, n_steps=None):
    """One-period monodromy matrix of beta'' + c beta' + (a + b sin 2 pi f t) beta = 0.

    State (beta, beta'); shape ``broadcast(a, b, freq_hz, damping).shape + (2, 2)``; by Magnus-4
    with closed-form 2 x 2 exponentials, ``n_steps`` per period (default: for ~1e-8 log10/s).
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("damping", damping)
    f = _check_freq(freq_hz)
    return _magnus_monodromy(a, b, f, c, n_steps)


def _magnus_monodromy(a, b, f, c, n_steps=None):
    shape = np.broadcast_shapes(a.shape, b.shape, f.shape, c.shape)
    if f.size > 1 and np.ptp(f) > 0:  # different periods: one pass per distinct frequency
        f_b = np.broadcast_to(f, shape)
        out = np.empty((*shape, 2, 2))
        for fv in np.unique(f_b):
            sel = f_b == fv
            out[sel] = _magnus_monodromy(
                np.broadcast_to(a, shape)[sel],
                np.broadcast_to(b, shape)[sel],
                np.asarray(fv),
                np.broadcast_to(c, shape)[sel],
                n_steps,
            )
        return out
    fv = float(f.ravel()[0])
    T = 1.0 / fv
    a_eff = a - 0.25 * c * c
    if n_steps is None:
        n_steps = _fl.mathieu_steps(np.abs(a_eff) + 0.0 * c, [b], [2 * np.pi * fv], T)
    M, L = _fl.mathieu_monodromy(a, [b], [2.0 * np.pi * fv], [0.0], T, n_steps, damping=c)
    with np.errstate(over="ignore"):
        return np.broadcast_to(M * np.exp(L)[..., None, None], (*shape, 2, 2)).copy()


def _ln_mu_from_matrix(M, L):
    """ln of the largest |eigenvalue| of exp(L) M (M renormalised, L its log scale)."""
    ev = np.linalg.eigvals(M)
    return np.log(np.max(np.abs(ev), axis=-1)) + L


def _ln_mu_magnus(a, b, f, c):
    shape = np.broadcast_shapes(a.shape, b.shape, f.shape, c.shape)
    f_b = np.broadcast_to(f, shape)
    out = np.empty(shape)
    for fv in np.unique(f_b):
        sel = f_b == fv
        a_s, b_s, c_s = (np.broadcast_to(x, shape)[sel] for x in (a, b, c))
        T = 1.0 / float(fv)
        n = _fl.mathieu_steps(np.abs(a_s - 0.25 * c_s**2), [b_s], [2 * np.pi * fv], T)
        M, L = _fl.mathieu_monodromy(a_s, [b_s], [2 * np.pi * fv], [0.0], T, n, damping=c_s)
        out[sel] = _ln_mu_from_matrix(M, L)
    return out


def _k_paper(a, b, f, c, n_periods, steps_per_period):
    """Paper's k = log10|beta(NT)/beta(0)| / (NT), beta(0) = 1, beta'(0) = 0, from the monodromy's N-th power.

    beta = exp(-c t/2) y with y'' + (a - c^2/4 + b sin wt) y = 0, y(0) = 1, y'(0) = c/2, so
    beta(NT) = exp(-c N T/2) (P00 + (c/2) P01) with P = M^N, M the one-period monodromy of y
    (sixth-order Magnus, :func:`hsv_jsbsim.stability._core.floquet.hill_monodromy`, about 1e-11
    relative) and M^N by binary powering: exact up to that error, whatever N.  One pass per
    distinct frequency, vectorised over the points.
    """
    shape = np.broadcast_shapes(a.shape, b.shape, f.shape, c.shape)
    a_b, b_b, f_b, c_b = (np.broadcast_to(x, shape).astype(float).ravel() for x in (a, b, f, c))
    a_eff = a_b - 0.25 * c_b * c_b
    out = np.empty(a_b.size)
    for fv in np.unique(f_b):
        sel = f_b == fv
        w = 2.0 * np.pi * float(fv)
        if steps_per_period is None:
            n = _fl.hill_steps(a_eff[sel], b_b[sel], w)
        else:
            with np.errstate(over="ignore", invalid="ignore"):
                nu_T = float(np.sqrt(np.max(np.abs(a_eff[sel]) + np.abs(b_b[sel]), initial=0.0))) / float(fv)
            if not steps_per_period >= nu_T:
                raise InputError(
                    f"steps_per_period = {steps_per_period!r} is too few at {float(fv):g} Hz: the motion turns "
                    f"sqrt(|a - c^2/4| + |b|) T = {nu_T:.3g} rad per period, and a step may take at most 1 rad"
                )
            n = _fl.checked_steps(float(steps_per_period), f"method='paper' at {float(fv):g} Hz")
        M, L = _fl.hill_monodromy(a_eff[sel], b_b[sel], w, n)
        P, L_P = _fl.matrix_power_scaled(M, L, n_periods)
        y = P[..., 0, 0] + 0.5 * c_b[sel] * P[..., 0, 1]
        with np.errstate(divide="ignore"):
            out[sel] = (np.log(np.abs(y)) + L_P) * (float(fv) / n_periods) / LN10 - c_b[sel] / (2.0 * LN10)
    return out.reshape(shape)


def _k_paper_rk4(a, b, f, c, n_periods, steps_per_period):
    """The former ``method="paper"``: k = log10|beta(nT)/beta(0)| / (nT), beta(0) = 1, beta'(0) = 0,
    by classical RK4 over the n periods (time marching, vectorised over points).  Kept as a private
    reference for the tests and the benchmark: its step error is about 1e-8 log10/s (more where
    beta(nT) is near a zero), and it is ~70 times slower than :func:`_k_paper`."""
    shape = np.broadcast_shapes(a.shape, b.shape, f.shape, c.shape)
    a_b, b_b, f_b, c_b = (np.broadcast_to(x, shape).astype(float) for x in (a, b, f, c))
    T = 1.0 / f_b
    if steps_per_period is None:  # resolved RK4: ~1e-7 relative per period
        rate = np.sqrt(np.abs(a_b) + np.abs(b_b) + c_b**2) * T
        steps_per_period = int(np.ceil(max(100.0, 60.0 * float(np.max(rate, initial=0.0)))))
    n = int(n_periods) * int(steps_per_period)
    if n > MAX_PAPER_STEPS:
        raise InputError(
            f"method='paper' with {n_periods} periods of {steps_per_period} RK4 steps needs {n:.3g} steps, more "
            f"than its limit of {MAX_PAPER_STEPS:.0e}: fewer periods (--periods), or the exact method"
        )
    h = n_periods * T / n
    w = 2.0 * np.pi * f_b
    y = np.ones(shape)
    v = np.zeros(shape)
    log_scale = np.zeros(shape)

    def acc(t, y, v):
        return -c_b * v - (a_b + b_b * np.sin(w * t)) * y

    for i in range(n):  # time marching, vectorised over points
        t = i * h
        k1y, k1v = v, acc(t, y, v)
        k2y, k2v = v + 0.5 * h * k1v, acc(t + 0.5 * h, y + 0.5 * h * k1y, v + 0.5 * h * k1v)
        k3y, k3v = v + 0.5 * h * k2v, acc(t + 0.5 * h, y + 0.5 * h * k2y, v + 0.5 * h * k2v)
        k4y, k4v = v + h * k3v, acc(t + h, y + h * k3y, v + h * k3v)
        y = y + h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y)
        v = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if i % 64 == 63:  # linear: rescale against overflow, keep the log
            s = np.maximum(np.abs(y) + np.abs(v) * h, 1e-300)
            y, v = y / s, v / s
            log_scale += np.log(s)
    with np.errstate(divide="ignore"):
        return (np.log(np.abs(y)) + log_scale) / (n_periods * T) / LN10


# ----------------------------------------------------------------------------------- public
def growth_rate(a, b, freq_hz, damping=0.0, method="floquet", n_periods=10, steps_per_period=None):
    """Growth rate k [log10/s] of beta'' + c beta' + (a + b sin(2 pi f t)) beta = 0.

    Parameters
    ----------
    a, b : array_like, 1/s^2 -- stationary and fluctuating stiffness (paper's a, b).
    freq_hz : array_like, Hz -- forcing frequency f (> 0).
    damping : array_like, 1/s -- c (0 in the paper).
    method : "floquet" (exact, default), "magnus" (exact, independent integrator) or "paper"
        (the paper's definition log10|beta(nT)|/(nT) from beta(0) = 1, beta'(0) = 0, fragile; see
        the module docstring).
    n_periods, steps_per_period : only for ``method="paper"``: the horizon n (1 to
        :data:`MAX_PAPER_PERIODS` periods) and the sixth-order Magnus steps per period of the
        monodromy (rounded up to a multiple of 4; default 32 + 13 sqrt(|a - c^2/4| + |b|) T, about
        1e-11 relative; at least sqrt(|a - c^2/4| + |b|) T, one radian per step).

    All array arguments broadcast; returns a float for scalar input, else an array.
    k = ln|mu_max| / (T ln 10); b = 0 gives k = 0 for a > 0 and sqrt(-a)/ln 10 for a < 0.
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("damping", damping)
    f = _check_freq(freq_hz)
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    _check_range(a, b, f, c)
    if method == "floquet":
        k = _ln_mu_hill(a - 0.25 * c * c if np.any(c) else a, b, f) * (f / LN10)
        if np.any(c):
            k = k - c / (2.0 * LN10)
        return _to_result(k)
    if method == "magnus":
        return _to_result(_ln_mu_magnus(a, b, f, c) * f / LN10)
    if int(n_periods) != n_periods or n_periods < 1:
        raise InputError(f"n_periods must be a positive integer, got {n_periods!r}")
    if n_periods > MAX_PAPER_PERIODS:
        raise InputError(f"n_periods = {n_periods!r} is above the limit of {MAX_PAPER_PERIODS:.0e} periods")
    if steps_per_period is not None and (int(steps_per_period) != steps_per_period or steps_per_period < 4):
        raise InputError(f"steps_per_period must be an integer >= 4, got {steps_per_period!r}")
    return _to_result(_k_paper(a, b, f, c, int(n_periods), steps_per_period))


@dataclass(frozen=True)
class OnsetScale:
    """Result of :func:`onset_scale` (arrays of the broadcast condition shape, NaN where none).

    ``scale``: the smallest p_rms scale s at which k(a, s b, f) exceeds ``k_neutral`` (bisected to
    ``rtol``); ``bracket``: (s_lo, s_hi) with s_lo stable and s_hi unstable; ``k_at_onset``: k at
    s_hi [log10/s]; ``scan_step``: the step of the scan that found the bracket (a tongue narrower
    than this in s can be missed: the result is the onset of the first tongue the scan resolves).
    """

    scale: np.ndarray
    bracket: tuple
    k_at_onset: np.ndarray
    scan_step: float


def onset_scale(a, b, freq_hz, damping=0.0, *, scale_max=200.0, scan_step=0.25, k_neutral=1e-6, rtol=1e-9):
    """Smallest fluctuation scale s that makes beta'' + c beta' + (a + s b sin wt) beta = 0 unstable.

    The exact Floquet k (:func:`growth_rate`, Hill determinant) is scanned over s = 0,
    ``scan_step``, ..., ``scale_max`` (vectorised over the conditions and the scan), and the
    first step where k > ``k_neutral`` [log10/s] is refined by bisection until the bracket is
    below ``rtol`` times s.  ``a`` [1/s^2] and ``b`` [1/s^2] (scale 1) broadcast; where ``a < 0``
    (unstable without any fluctuation) the onset is 0; where no scale up to ``scale_max`` is
    unstable it is NaN.  Returns :class:`OnsetScale`.
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("damping", damping)
    f = _check_freq(freq_hz)
    for name, v in (("scale_max", scale_max), ("scan_step", scan_step), ("rtol", rtol)):
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"{name} must be a positive number, got {v!r}")
    if scan_step > scale_max:
        raise InputError(f"scan_step {scan_step!r} must not exceed scale_max {scale_max!r}")
    with np.errstate(over="ignore"):
        _check_range(a, scale_max * b, f, c)
    a, b, c, f = np.broadcast_arrays(a, b, c, f)
    grid = np.arange(0.0, scale_max + 0.5 * scan_step, scan_step)
    k = np.asarray(growth_rate(a[..., None], grid * b[..., None], f[..., None], damping=c[..., None]))
    unstable = k > k_neutral
    found = unstable.any(axis=-1)
    first = np.argmax(unstable, axis=-1)
    hi = np.where(found, grid[first], np.nan)
    lo = np.where(found & (first > 0), grid[np.maximum(first - 1, 0)], np.where(found, 0.0, np.nan))
    at_zero = found & (first == 0)
    todo = found & ~at_zero
    for _ in range(200):
        if not np.any(todo & (hi - lo > rtol * np.maximum(hi, 1e-300))):
            break
        mid = 0.5 * (lo + hi)
        km = np.asarray(growth_rate(a, np.where(todo, mid, 0.0) * b, f, damping=c))
        up = todo & (km > k_neutral)
        hi = np.where(up, mid, hi)
        lo = np.where(todo & ~up, mid, lo)
    k_on = np.where(found, np.asarray(growth_rate(a, np.where(found, hi, 0.0) * b, f, damping=c)), np.nan)
    scale = np.where(at_zero, 0.0, hi)
    return OnsetScale(
        scale=_to_result(scale),
        bracket=(_to_result(lo), _to_result(hi)),
        k_at_onset=_to_result(k_on),
        scan_step=float(scan_step),
    )


def stability_chart(a, b, freq_hz, damping=0.0, method="floquet", **kwargs):
    """k [log10/s] over the grid of 1-D ``a`` and ``b`` [1/s^2] as ``xarray.DataArray`` dims ("b", "a").

    ``freq_hz`` and ``damping`` are scalars; ``method`` and keywords as in :func:`growth_rate`.
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    if a.ndim != 1 or b.ndim != 1:
        raise InputError(f"stability_chart needs 1-D a and b, got shapes {a.shape} and {b.shape}")
    f = float(_check_freq(freq_hz))
    c = float(check_finite("damping", damping))
    k = growth_rate(a[None, :], b[:, None], f, c, method=method, **kwargs)
    k = np.broadcast_to(k, (b.size, a.size))
    return xr.DataArray(
        np.array(k),
        dims=("b", "a"),
        coords={
            "b": ("b", b, {"units": "1/s^2", "long_name": "fluctuating stiffness b"}),
            "a": ("a", a, {"units": "1/s^2", "long_name": "stationary stiffness a"}),
        },
        name="k",
        attrs={"units": "log10/s", "long_name": "growth rate k", "freq_hz": f, "damping_per_s": c, "method": method},
    )


def transition_curves(freq_hz, b, orders=6):
    """Transition curves a = (w^2/4) a_n(q), a = (w^2/4) b_n(q), q = 2 b / w^2, in the (a, b) plane.

    Returns an ``xarray.DataArray`` of a [1/s^2] with dims ("curve", "b"); curves "a0", "b1",
    "a1", ..., "b{orders}", "a{orders}" (coords ``kind`` and ``order`` on "curve", ``q`` on "b").
    Instability tongue n (n >= 1) lies between curves b_n and a_n; a < a_0 is unstable too (for
    q > 0 the order is a0 < b1 < a1 < b2 < a2 < ...).  From eigenvalues of truncated Hill matrices
    (:func:`hsv_jsbsim.stability._core.hill.characteristic_values`), truncation chosen from max|q|.
    """
    f = float(_check_freq(freq_hz))
    b = check_finite("b", b)
    if b.ndim != 1:
        raise InputError(f"transition_curves needs 1-D b, got shape {b.shape}")
    if int(orders) != orders or orders < 0:
        raise InputError(f"orders must be a non-negative integer, got {orders!r}")
    orders = int(orders)
    if orders > MAX_ORDERS:
        raise InputError(f"orders must be at most {MAX_ORDERS}, got {orders!r}")
    _check_range(0.0, b, f)
    w = 2.0 * np.pi * f
    q = 2.0 * b / w**2
    a_n, b_n = _hill.characteristic_values(q, orders)
    names, kinds, ords, rows = ["a0"], ["a"], [0], [a_n[0]]
    for n in range(1, orders + 1):
        names += [f"b{n}", f"a{n}"]
        kinds += ["b", "a"]
        ords += [n, n]
        rows += [b_n[n - 1], a_n[n]]
    return xr.DataArray(
        (w**2 / 4.0) * np.array(rows),
        dims=("curve", "b"),
        coords={
            "curve": names,
            "kind": ("curve", kinds),
            "order": ("curve", ords),
            "b": ("b", b, {"units": "1/s^2"}),
            "q": ("b", q, {"units": "1"}),
        },
        name="a",
        attrs={"units": "1/s^2", "freq_hz": f, "long_name": "stationary stiffness a on the transition curve"},
    )


def floquet_growth_rate(A0, A1, freq_hz, steps_per_period=None):
    """Largest Floquet exponent [log10/s] of x' = (A0 + A1 sin(2 pi f t)) x.

    ``A0``, ``A1``: arrays (..., n, n) in 1/s (broadcast); ``freq_hz`` a scalar > 0.  Monodromy by
    Magnus-4 with batched ``scipy.linalg.expm``; k = ln max|eig M| / (T ln 10), shape ``(...)``.
    The 1-DOF Mathieu case is A0 = [[0, 1], [-a, -c]], A1 = [[0, 0], [-b, 0]].
    """
    A0 = check_finite("A0", A0)
    A1 = check_finite("A1", A1)
    if A0.ndim < 2 or A0.shape[-1] != A0.shape[-2]:
        raise InputError(f"A0 must have shape (..., n, n), got {A0.shape}")
    if A1.ndim < 2 or A1.shape[-2:] != A0.shape[-2:]:
        raise InputError(f"A1 must have shape (..., {A0.shape[-1]}, {A0.shape[-1]}), got {A1.shape}")
    f = _check_freq(freq_hz)
    if f.size != 1:
        raise InputError(f"freq_hz must be a scalar, got shape {f.shape}")
    f = float(f.ravel()[0])
    w = 2.0 * np.pi * f
    if steps_per_period is None:
        steps_per_period = _fl.linear_steps(A0, A1, w)
    else:
        try:
            sp = float(steps_per_period)
        except (TypeError, ValueError, OverflowError):
            sp = np.inf  # a number too large for a float: the step limit below refuses it
        if not (sp >= 1 and (not np.isfinite(sp) or sp == int(sp))):
            raise InputError(f"steps_per_period must be a positive integer, got {steps_per_period!r}")
        steps_per_period = _fl.checked_steps(sp, f"x' = (A0 + A1 sin wt) x at {f:g} Hz")
    M, L = _fl.linear_monodromy(A0, A1, w, int(steps_per_period))
    if not np.all(np.isfinite(M)):
        raise InputError(
            f"x' = (A0 + A1 sin wt) x at {f:g} Hz is outside the Floquet solver's range: its monodromy overflowed "
            f"(largest |entry| of A0 {float(np.max(np.abs(A0))):.3g} 1/s, of A1 {float(np.max(np.abs(A1))):.3g} 1/s)"
        )
    return _to_result(_ln_mu_from_matrix(M, L) * f / LN10)


# ----------------------------------------------------------------------------------- broadband
def asymptotic_lyapunov(a, b, spectrum, damping=0.0):
    """Small-noise Lyapunov exponent [log10/s] of beta'' + c beta' + (a + b xi(t)) beta = 0.

    lambda = -c/2 + b^2 Phi(2 sqrt(a)) / (8 a) [1/s, natural log], returned as k = lambda / ln 10.
    Phi(w) = integral R(tau) e^{-i w tau} dtau is the two-sided spectral density of xi (angular
    frequency; var xi = (1/2pi) integral Phi dw).  ``spectrum``: ``{"model": "ou", "tau_s": ...}``
    or ``{"model": "band-limited-white", "f_max_hz": ...}``, optional ``"variance"`` (default 1).
    See :mod:`hsv_jsbsim.stability._core.broadband`.
    """
    return _to_result(_bb.asymptotic_lyapunov(a, b, spectrum, damping))


def lyapunov_broadband(a, b, spectrum, duration_s, n_paths, seed=None, damping=0.0, dt_s=None):
    """Top Lyapunov exponent of beta'' + c beta' + (a + b xi(t)) beta = 0 by Monte Carlo.

    Returns :class:`LyapunovEstimate` with ``k`` and ``stderr`` in log10/s (also natural-log
    ``lambda_per_s``); renormalised state-norm growth over ``n_paths`` seeded paths of length
    ``duration_s`` [s], spectrum as in :func:`asymptotic_lyapunov`; see
    :func:`hsv_jsbsim.stability._core.broadband.lyapunov_estimate`.
    """
    return _bb.lyapunov_estimate(a, b, spectrum, duration_s, n_paths, seed=seed, damping=damping, dt_s=dt_s)


# ----------------------------------------------------------------------------------- multi-frequency
@dataclass
class MultiFrequencyResult:
    """k [log10/s] under a sum of sinusoids; ``method`` "monodromy" (commensurate frequencies,
    exact over ``period_s``, the common period) or "lyapunov" (finite-time estimate over
    ``duration_s``, error O(1/duration))."""

    k: np.ndarray
    method: str
    period_s: float | None
    duration_s: float | None


def common_period_s(freqs_hz, max_denominator=1000, rtol=1e-9):
    """Common period [s] of sinusoids at ``freqs_hz`` if their ratios are rational within ``rtol``
    with denominators <= ``max_denominator``, else None."""
    fr = []
    for f in freqs_hz:
        x = Fraction(float(f)).limit_denominator(max_denominator)
        if abs(float(x) - f) > rtol * abs(f):
            return None
        fr.append(x)
    num = 0
    den = 1
    for x in fr:  # gcd of rationals p/q: gcd of numerators over lcm of denominators
        den = den * x.denominator // gcd(den, x.denominator)
    for x in fr:
        num = gcd(num, x.numerator * (den // x.denominator))
    return float(Fraction(den, num))


def multi_frequency_growth_rate(
    a, amplitudes, freqs_hz, phases_rad=None, damping=0.0, max_common_periods=200, duration_s=None
):
    """Growth rate [log10/s] of beta'' + c beta' + (a + sum_j b_j sin(2 pi f_j t + phi_j)) beta = 0.

    ``amplitudes`` (1/s^2) and ``freqs_hz`` are sequences of equal length (amplitudes may be arrays
    broadcasting with ``a`` and ``damping``).  If the frequencies are commensurate with a common
    period of at most ``max_common_periods`` periods of the slowest, k is exact from the monodromy
    over that period (Magnus-4); otherwise it is the finite-time Lyapunov exponent
    ln||Phi(t)|| / (t ln 10) over ``duration_s`` (default 400 slowest periods), whose error is
    O(1 / duration).  Returns :class:`MultiFrequencyResult`.
    """
    a = check_finite("a", a)
    c = check_finite("damping", damping)
    freqs = [float(x) for x in np.atleast_1d(_check_freq(freqs_hz, "freqs_hz"))]
    amps = [check_finite(f"amplitudes[{j}]", x) for j, x in enumerate(amplitudes)]
    if len(amps) != len(freqs):
        raise InputError(f"amplitudes ({len(amps)}) and freqs_hz ({len(freqs)}) must have equal length")
    phases = (
        [0.0] * len(freqs) if phases_rad is None else [float(x) for x in check_finite("phases_rad", phases_rad).ravel()]
    )
    if len(phases) != len(freqs):
        raise InputError(f"phases_rad ({len(phases)}) and freqs_hz ({len(freqs)}) must have equal length")
    omegas = [2.0 * np.pi * f for f in freqs]
    T_slow = 1.0 / min(freqs)
    T = common_period_s(freqs)
    a_eff = np.abs(a - 0.25 * c * c)
    if T is not None and T <= max_common_periods * T_slow * (1 + 1e-12):
        n = _fl.mathieu_steps(a_eff, amps, omegas, T)
        M, L = _fl.mathieu_monodromy(a, amps, omegas, phases, T, n, damping=c)
        return MultiFrequencyResult(_to_result(_ln_mu_from_matrix(M, L) / (T * LN10)), "monodromy", T, None)
    if duration_s is None:
        duration_s = 400.0 * T_slow
    duration_s = float(check_finite("duration_s", duration_s))
    if duration_s <= 0:
        raise InputError(f"duration_s must be positive, got {duration_s!r}")
    n = _fl.mathieu_steps(a_eff, amps, omegas, duration_s)
    M, L = _fl.mathieu_monodromy(a, amps, omegas, phases, duration_s, n, damping=c)
    ln_norm = np.log(np.linalg.norm(M, ord=2, axis=(-2, -1))) + L
    return MultiFrequencyResult(_to_result(ln_norm / (duration_s * LN10)), "lyapunov", None, duration_s)
