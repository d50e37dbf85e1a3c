"""Growth rate k [log10 per second] of a lateral oscillation from a time history.

Wei & Huang define the stability index of the Mathieu equation
``beta'' + (a + b sin(w t)) beta = 0`` as::

    k = log10(beta(T) / beta(0)) / T                    (Wei & Huang, text after Eq. 9)

with T "one order of magnitude" longer than the fluctuation period.  Taken literally that
ratio depends on where in the oscillation T falls: the sampled beta(T) can sit near a zero
crossing, and near a tongue edge the growing and decaying Floquet modes beat.  This module
offers the literal definition (``method="paper"``) and two estimators that converge to the
Floquet exponent:

``"stroboscopic"`` (periodic forcing of known frequency f)
    The solution of a linear T-periodic system obeys x(t + T) = M x(t), with M the
    monodromy (one-period) matrix; k = log10(max |eig M|) / T is the Floquet growth rate
    (Floquet theory; e.g. Nayfeh & Mook, *Nonlinear Oscillations*, 1979, sec. 5.2).  The
    state x = (beta, beta') is sampled once per period at P phases within the period
    (beta' from a cubic spline through the samples); for each phase the map M is fitted by
    least squares over all consecutive pairs, each pair scaled to unit norm so that every
    period weighs the same; k is the median over the phases and the quality is their
    spread.  Recovers the Floquet k of the exact Mathieu solution to better than 0.1 %.

``"norm"`` (no single forcing frequency: broadband or multi-sine forcing)
    A straight-line least-squares fit of log10 of the state norm
    ``sqrt(beta^2 + (c beta')^2)``, c = rms(beta)/rms(beta') (1/omega for a harmonic
    oscillator, which removes the oscillation ripple), against time: the slope is the
    largest Lyapunov exponent in log10/s; the fit's R^2 and the slope's standard error are
    the quality.

    When the pairs are collinear (one real Floquet multiplier dominates, e.g. a slow
    non-oscillating decaying mode: median condition number of the normalised pairs above
    :data:`COND_MAX`) the 2-D map is ill-posed (its second eigenvalue is fitted noise, and can
    exceed the true multiplier).  The scalar map beta(t + T) = mu beta(t) per phase, exact for
    one real Floquet mode, is then fitted too; where the two disagree (by more than
    :data:`AGREE_REL` |k| + :data:`AGREE_ABS_LOG10_PER_S`) the scalar result is returned with
    ``method = "stroboscopic-1d"``.

``"auto"`` is ``"stroboscopic"`` when ``freq_hz`` is given, else ``"norm"``.

Every estimate says whether the record is too short to judge: fewer than
:data:`MIN_PERIODS_RELIABLE` forcing periods (stroboscopic, paper) or oscillation cycles
(norm).  Records too short for any fit at all (fewer than :data:`MIN_PERIODS_FIT` periods)
raise :class:`~hsv_jsbsim.errors.InputError`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from hsv_jsbsim.errors import InputError

__all__ = [
    "GrowthEstimate",
    "GrowthWarning",
    "AGREE_ABS_LOG10_PER_S",
    "AGREE_REL",
    "COND_MAX",
    "MIN_PERIODS_FIT",
    "MIN_PERIODS_RELIABLE",
    "estimate_growth",
    "growth_rate",
]

#: Fewer forcing periods (or oscillation cycles) than this: no fit is attempted (InputError).
MIN_PERIODS_FIT = 3
#: Fewer than this: the estimate is returned but flagged ``too_short`` (the paper asks for T
#: about one order of magnitude longer than the fluctuation period).
MIN_PERIODS_RELIABLE = 10
#: Phases per period at which the stroboscopic map is fitted.
N_PHASES = 16
#: Largest condition number of the stroboscopic 2-D map fit (normalised (beta, beta') pairs)
#: before it falls back to the scalar one-period map (``"stroboscopic-1d"``).  A genuine
#: oscillation fills the (beta, beta') plane (condition 1-10); one slow real mode makes the
#: pairs collinear (condition 1e3 and more on the JSBSim records, whose fast modes leave
#: relative traces of 1e-3 and below).
COND_MAX = 100.0
#: With ill-conditioned pairs the 2-D result is kept if it agrees with the scalar map to
#: AGREE_REL |k| + AGREE_ABS_LOG10_PER_S (a resolved real dominant mode: both are exact).
AGREE_REL = 1e-3
AGREE_ABS_LOG10_PER_S = 1e-4

METHODS = ("auto", "stroboscopic", "norm", "paper")


class GrowthWarning(UserWarning):
    """A growth rate was estimated from a record too short to judge."""


@dataclass(frozen=True)
class GrowthEstimate:
    """A growth-rate estimate and how far to trust it.

    Attributes
    ----------
    k_log10_per_s : float
        Growth rate k [log10 per second]; > 0 growing, < 0 decaying.
    method : str
        ``"stroboscopic"``, ``"norm"`` or ``"paper"``.
    n_periods : float
        Length of the fitted window in forcing periods (stroboscopic, paper) or in
        oscillation cycles of beta (norm).
    spread_log10_per_s : float
        Stroboscopic: half the range of k over the :data:`N_PHASES` phase-wise fits.
        Norm: the standard error of the fitted slope.  Paper: NaN.
    r_squared : float
        Norm: coefficient of determination of the straight-line fit of log10 |x|.
        Stroboscopic: the mean R^2 of the one-period-map fits.  Paper: NaN.
    multipliers : tuple
        Stroboscopic: the two Floquet multipliers (eigenvalues of the fitted one-period map,
        median phase).  Otherwise empty.
    condition : float
        Stroboscopic: median condition number of the normalised (beta, beta') pairs of the 2-D
        map fit; above :data:`COND_MAX` the 2-D map is ill-posed (a slow real mode keeps beta
        and beta' collinear) and the scalar map is fitted instead (``method ==
        "stroboscopic-1d"``).  Otherwise NaN.
    too_short : bool
        True when the window holds fewer than :data:`MIN_PERIODS_RELIABLE` periods/cycles.
    window_s : tuple[float, float]
        The time window used [s].
    """

    k_log10_per_s: float
    method: str
    n_periods: float
    spread_log10_per_s: float
    r_squared: float
    multipliers: tuple
    too_short: bool
    window_s: tuple
    condition: float = float("nan")

    def __float__(self) -> float:
        return float(self.k_log10_per_s)


def _prepare(time_s, beta, window_s):
    t = np.asarray(time_s, dtype=float).ravel()
    y = np.asarray(beta, dtype=float).ravel()
    if t.shape != y.shape:
        raise InputError(f"time_s and beta must have the same length, got {t.size} and {y.size}")
    if t.size < 8:
        raise InputError(f"a time history needs at least 8 samples, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise InputError("time_s contains non-finite values")
    if np.any(np.diff(t) <= 0.0):
        raise InputError("time_s must be strictly increasing")
    if window_s is not None:
        t0, t1 = (float(w) for w in window_s)
        if not t1 > t0:
            raise InputError(f"window_s must be (start, end) with end > start, got {window_s!r}")
        sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
        if np.count_nonzero(sel) < 8:
            raise InputError(f"window_s={window_s!r} holds fewer than 8 samples of the record "
                             f"[{t[0]:g}, {t[-1]:g}] s")
        t, y = t[sel], y[sel]
    if not np.all(np.isfinite(y)):
        bad = int(np.flatnonzero(~np.isfinite(y))[0])
        raise InputError(f"beta is not finite at time {t[bad]:g} s: cut the record before "
                         f"divergence (window_s) first")
    return t, y


def _flag(too_short, what, n):
    if too_short:
        warnings.warn(f"growth rate from {n:.3g} {what} (fewer than {MIN_PERIODS_RELIABLE}): "
                      "too short to judge", GrowthWarning, stacklevel=3)


def _stroboscopic(t, y, freq_hz):
    period_s = 1.0 / freq_hz
    span_s = t[-1] - t[0]
    n_samples = int(np.floor(span_s / period_s + 1e-9))  # samples per phase
    if n_samples < MIN_PERIODS_FIT:
        raise InputError(f"record of {span_s:g} s holds {span_s / period_s:.3g} periods of "
                         f"{freq_hz:g} Hz: at least {MIN_PERIODS_FIT} are needed for a "
                         "one-period-map fit")
    spline = CubicSpline(t, y)
    phase_s = np.arange(N_PHASES) * (period_s / N_PHASES)
    # sample times (phase, n); the last one stays inside the record
    ts = t[0] + phase_s[:, None] + period_s * np.arange(n_samples)[None, :]
    ts = np.minimum(ts, t[-1])
    b = spline(ts)
    db = spline(ts, 1)
    scale = np.sqrt(np.mean(y**2)) / max(np.sqrt(np.mean(spline(t, 1) ** 2)), 1e-300)
    x = np.stack([b, scale * db], axis=-1)  # (phase, n, 2)
    z, w = x[:, :-1, :], x[:, 1:, :]
    norm = np.linalg.norm(z, axis=-1, keepdims=True)
    norm = np.where(norm > 0.0, norm, 1.0)
    z, w = z / norm, w / norm
    # conditioning of the 2-D map fit: a slow real (non-oscillating) mode makes (beta, beta')
    # collinear, the pairs matrix rank-deficient and the fitted map's second eigenvalue noise
    sv = np.linalg.svd(z, compute_uv=False)                              # (phase, 2)
    cond = float(np.median(sv[:, 0] / np.maximum(sv[:, -1], 1e-300)))
    ks = np.empty(N_PHASES)
    r2 = np.empty(N_PHASES)
    mults = []
    for j in range(N_PHASES):  # 16 tiny 2x2 least-squares problems
        mt, *_ = np.linalg.lstsq(z[j], w[j], rcond=1e-10)
        eig = np.linalg.eigvals(mt.T)
        mults.append(eig)
        rho = np.max(np.abs(eig))
        ks[j] = np.log10(rho) / period_s if rho > 0.0 else -np.inf
        res = w[j] - z[j] @ mt
        ss_tot = np.sum((w[j] - w[j].mean(axis=0)) ** 2)
        r2[j] = 1.0 - np.sum(res**2) / ss_tot if ss_tot > 0 else np.nan
    order = np.argsort(ks)
    mid = order[N_PHASES // 2]
    k = float(np.median(ks))
    if cond > COND_MAX:
        # collinear pairs: the 2-D map's second eigenvalue is not determined by the data; keep the
        # 2-D result only where it agrees with the scalar map (one real dominant mode, resolved)
        est1 = _stroboscopic_1d(t, y, b, period_s, span_s, cond)
        if not abs(k - est1.k_log10_per_s) <= AGREE_REL * abs(est1.k_log10_per_s) + AGREE_ABS_LOG10_PER_S:
            return est1
    spread = float(0.5 * (ks.max() - ks.min()))
    n_periods = span_s / period_s
    too_short = n_periods < MIN_PERIODS_RELIABLE
    _flag(too_short, "forcing periods", n_periods)
    eig = mults[mid]
    eig = eig[np.argsort(-np.abs(eig))]
    return GrowthEstimate(k, "stroboscopic", float(n_periods), spread, float(np.nanmean(r2)),
                          tuple(complex(e) for e in eig), too_short, (float(t[0]), float(t[-1])), cond)


def _stroboscopic_1d(t, y, b, period_s, span_s, cond):
    """Scalar one-period map beta(t + T) = mu beta(t) per phase (the fallback of the 2-D fit when
    (beta, beta') are collinear): exact for a single real Floquet mode x = e^(m t) P(t), m real."""
    z, w = b[:, :-1], b[:, 1:]                                               # (phase, n - 1)
    norm = np.where(np.abs(z) > 0.0, np.abs(z), 1.0)
    z, w = z / norm, w / norm
    mu = np.sum(z * w, axis=1) / np.maximum(np.sum(z * z, axis=1), 1e-300)  # (phase,)
    with np.errstate(divide="ignore"):
        ks = np.where(mu != 0.0, np.log10(np.abs(mu)) / period_s, -np.inf)
    res = w - mu[:, None] * z
    ss_tot = np.sum((w - w.mean(axis=1, keepdims=True)) ** 2, axis=1)
    r2 = np.where(ss_tot > 0, 1.0 - np.sum(res**2, axis=1) / np.where(ss_tot > 0, ss_tot, 1.0), np.nan)
    k = float(np.median(ks))
    spread = float(0.5 * (ks.max() - ks.min()))
    n_periods = span_s / period_s
    too_short = n_periods < MIN_PERIODS_RELIABLE
    _flag(too_short, "forcing periods", n_periods)
    mid = int(np.argsort(ks)[N_PHASES // 2])
    return GrowthEstimate(k, "stroboscopic-1d", float(n_periods), spread, float(np.nanmean(r2)),
                          (complex(mu[mid]),), too_short, (float(t[0]), float(t[-1])), cond)


def _norm(t, y):
    spline = CubicSpline(t, y)
    dy = spline(t, 1)
    rms_y = np.sqrt(np.mean(y**2))
    rms_dy = np.sqrt(np.mean(dy**2))
    if rms_y == 0.0:
        raise InputError("beta is identically zero: no growth rate can be taken")
    c = rms_y / rms_dy if rms_dy > 0.0 else 0.0
    energy = np.sqrt(y**2 + (c * dy) ** 2)
    if np.any(energy <= 0.0):
        raise InputError("the state norm of beta touches zero: no logarithmic fit possible")
    logn = np.log10(energy)
    span_s = t[-1] - t[0]
    # oscillation cycles: omega ~ 1/c for a harmonic oscillator
    n_cycles = span_s / (2.0 * np.pi * c) if c > 0.0 else 0.0
    crossings = np.count_nonzero(np.signbit(y[1:]) != np.signbit(y[:-1]))
    n_cycles = max(n_cycles, 0.5 * crossings)
    tm = t - t.mean()
    slope = float(np.sum(tm * (logn - logn.mean())) / np.sum(tm**2))
    fit = logn.mean() + slope * tm
    res = logn - fit
    ss_tot = np.sum((logn - logn.mean()) ** 2)
    r2 = float(1.0 - np.sum(res**2) / ss_tot) if ss_tot > 0 else 1.0
    dof = max(t.size - 2, 1)
    # standard error of the slope; samples are correlated, so use the number of cycles
    # (independent stretches), not the number of samples, as the effective count
    n_eff = max(min(t.size, 2.0 * n_cycles), 3.0)
    se = float(np.sqrt(np.sum(res**2) / dof / np.sum(tm**2) * t.size / n_eff))
    too_short = n_cycles < MIN_PERIODS_RELIABLE
    _flag(too_short, "oscillation cycles", n_cycles)
    return GrowthEstimate(slope, "norm", float(n_cycles), se, r2, (), too_short,
                          (float(t[0]), float(t[-1])))


def _paper(t, y, freq_hz):
    if y[0] == 0.0:
        raise InputError("the paper's k = log10(beta(T)/beta(0))/T needs beta(0) != 0")
    span_s = t[-1] - t[0]
    k = float(np.log10(abs(y[-1]) / abs(y[0])) / span_s) if y[-1] != 0.0 else -np.inf
    n_periods = span_s * freq_hz if freq_hz is not None else np.nan
    too_short = bool(freq_hz is not None and n_periods < MIN_PERIODS_RELIABLE)
    _flag(too_short, "forcing periods", n_periods)
    return GrowthEstimate(k, "paper", float(n_periods), np.nan, np.nan, (), too_short,
                          (float(t[0]), float(t[-1])))


def estimate_growth(time_s, beta, freq_hz=None, method="auto", window_s=None) -> GrowthEstimate:
    """Estimate the growth rate of ``beta(t)`` with its quality flags.

    Parameters
    ----------
    time_s : array_like
        Sample times [s], strictly increasing (need not be uniform).
    beta : array_like
        Sideslip (or any oscillating state) at those times, any unit: k does not depend on it.
    freq_hz : float, optional
        Frequency of a periodic parametric forcing [Hz]: enables the stroboscopic method.
    method : {"auto", "stroboscopic", "norm", "paper"}
        See the module docstring.
    window_s : (float, float), optional
        Restrict the fit to this time window [s] (e.g. before the vehicle leaves the
        linear range).

    Returns
    -------
    GrowthEstimate
    """
    if method not in METHODS:
        raise InputError(f"unknown growth-rate method {method!r}; choose one of {METHODS}")
    if freq_hz is not None:
        freq_hz = float(freq_hz)
        if not (np.isfinite(freq_hz) and freq_hz > 0.0):
            raise InputError(f"freq_hz must be a positive frequency, got {freq_hz!r}")
    t, y = _prepare(time_s, beta, window_s)
    if method == "auto":
        method = "stroboscopic" if freq_hz is not None else "norm"
    if method == "stroboscopic":
        if freq_hz is None:
            raise InputError("method='stroboscopic' needs freq_hz, the forcing frequency")
        return _stroboscopic(t, y, freq_hz)
    if method == "norm":
        return _norm(t, y)
    return _paper(t, y, freq_hz)


def growth_rate(time_s, beta, freq_hz=None, method="auto", window_s=None) -> float:
    """Growth rate k [log10 per second] of ``beta(t)``; see :func:`estimate_growth`.

    A record too short to judge (fewer than :data:`MIN_PERIODS_RELIABLE` periods) gives a
    :class:`GrowthWarning`; use :func:`estimate_growth` for the flags and fit quality.
    """
    return estimate_growth(time_s, beta, freq_hz=freq_hz, method=method,
                           window_s=window_s).k_log10_per_s
