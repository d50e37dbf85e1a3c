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

The window (when ``window_s`` is not given; ``"paper"`` always uses the whole record)
    The record is cut at its first non-finite sample (a divergence).  Its amplitude envelope
    E = log10 max|beta| over blocks of one forcing period (or one oscillation cycle, at least)
    is split into straight pieces by optimal segmentation (least squares plus a penalty per
    piece, dynamic programming).  Trailing pieces that are flat (less than
    :data:`FLAT_DECADES` over the piece) and either :data:`FLOOR_DECADES` below the record's
    peak (a floor: round-off, trim residual, noise) or within :data:`PLATEAU_DECADES` of it after
    a growth (saturation: a bounded oscillation), and a leading flat floor (a quiet start
    before a kick), are dropped, with a margin (:data:`FLOOR_MARGIN_DECADES`,
    :data:`SATURATION_MARGIN_DECADES`) so that the floor or the saturation does not bend the
    fit.  The fit window is the last remaining piece (the mode left once the initial
    transients have died), extended back over earlier pieces of the same slope.  A floor too
    short for a piece (reached in the decay's last cycle) is found on the envelope at half-cycle
    resolution, where it stops decreasing (:func:`_short_floor`).  A growth that saturates into
    a bounded but not flat oscillation (a beat: the envelope rises from more than
    :data:`SATURATION_RISE_DECADES` below its maximum, then stays within
    :data:`PLATEAU_DECADES` of it with no trend, :func:`_bounded_saturation`) is fitted on the
    growth, :data:`BEAT_MARGIN_DECADES` below the beat's bound (``saturated``, with the bound as
    ``plateau_amplitude``).

The 95 % interval ``k_ci_log10_per_s``
    A standard error and the Student t quantile.  Stroboscopic: error propagation (delta
    method, :func:`_stroboscopic_se`) of sample errors whose covariance between phases is
    estimated from the one-period map's residuals (white noise, a floor or a misfit alike),
    independent from period to period; the phases are not counted as independent.  (A
    jackknife over the pairs is 3 times too wide: a sample enters two consecutive pairs with
    opposite signs, which telescopes in the full fit but not in the deletions.)  With 0.2 %
    white noise sampled at 100 Hz the noisy spline derivative makes it about 2.5 times too wide
    (conservative).  Norm: a delete-one-block jackknife over blocks of one
    oscillation cycle (which removes the within-cycle correlation of the residuals).  With
    fewer than 3 one-period pairs (the map exactly determined), the stroboscopic interval takes
    the state-norm fit's half-width over the same window.  The white-error interval is kept
    when it is no wider than the state-norm fit's, or when the residuals do not reject white
    errors; otherwise (a record over many decades whose misfit scales with the amplitude, the
    JSBSim records: white errors give +-1e4 log10/s) the errors are modelled as white plus
    amplitude-scaled (maximum likelihood), and the interval never exceeds the state-norm fit's
    (:func:`_robust_interval`; the reason says which).  Residuals correlated from period to
    period widen it by the AR(1) factor (:func:`_serial_inflation`).
    ``tests/test_growth.py`` checks the coverage on noisy exact Mathieu records.

The verdict
    ``"neutral"`` when the interval lies inside +-:data:`K_NEUTRAL_LOG10_PER_S`; else
    ``"growing"`` when its lower bound is > 0, ``"decaying"`` when its upper bound is < 0, and
    ``"undetermined"`` when it straddles 0 (or no interval can be formed).

Every estimate says whether the record is too short to judge: fewer than
:data:`MIN_PERIODS_RELIABLE` forcing periods (stroboscopic, paper) or oscillation cycles
(norm).  Records too short for any fit at all (fewer than :data:`MIN_PERIODS_FIT` periods)
raise :class:`~hsv_jsbsim.errors.InputError`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.special import stdtrit

from hsv_jsbsim.errors import InputError

__all__ = [
    "GrowthEstimate",
    "GrowthWarning",
    "AGREE_ABS_LOG10_PER_S",
    "AGREE_REL",
    "COND_MAX",
    "MIN_PERIODS_FIT",
    "MIN_PERIODS_RELIABLE",
    "K_NEUTRAL_LOG10_PER_S",
    "METHODS",
    "VERDICTS",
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

#: An earlier piece of a decaying envelope whose decay is faster than the last piece's by more
#: than this fraction is an initial transient (:func:`_window_pieces`): the overdamped records of
#: a full-state regulator decay first at the fast roots' rates (e.g. -2.7 log10/s over 1.5 s) and
#: then at the slowest one's (-0.87), and the 3-standard-error merge of a 3-block piece had
#: joined the two (k -1.12, 29 % off).
TRANSIENT_DECAY_FACTOR = 0.5

METHODS = ("auto", "stroboscopic", "norm", "paper")
VERDICTS = ("growing", "decaying", "neutral", "undetermined")

#: Tolerance band around k = 0 [log10/s] of the "neutral" verdict: a decade in 1000 s, a 0.23 %
#: change of amplitude per second, invisible in a flight record of minutes (JSBSim's own
#: integrator drift on an undamped mode is about 1e-6 log10/s, see the simulation module).
K_NEUTRAL_LOG10_PER_S = 1e-3
#: Confidence level of ``k_ci_log10_per_s``.
CI_LEVEL = 0.95
#: A piece of the envelope changing by less than this [decades] is flat (floor or plateau).
FLAT_DECADES = 1.0
#: A flat piece this far [decades] below the record's peak envelope is a floor.
FLOOR_DECADES = 3.0
#: A flat piece within this [decades] of the peak, after a growth, is a saturation plateau.
PLATEAU_DECADES = 1.0
#: The fit stops this far [decades] above a floor (1 %: a bias below 0.005 decade).
FLOOR_MARGIN_DECADES = 2.0
#: ... and this far below a saturation plateau (tanh: 0.3 % off linear at a tenth of its limit).
SATURATION_MARGIN_DECADES = 1.0
#: Envelope noise [decades] below which pieces are not split further (the segmentation's scale).
ENVELOPE_NOISE_MIN_DECADES = 0.05
#: Adjacent pieces whose slopes agree to this relative tolerance are fitted together.
SLOPE_AGREE_REL = 0.1
#: A bounded stretch after a growth is a saturation only when the growth, continued over it,
#: would have risen this far [decades] beyond PLATEAU_DECADES above the maximum.
SATURATION_EXTRA_DECADES = 1.0
#: The fit stops this far [decades] below the bound of a bounded (beating) saturation.  A beat
#: is a parametric growth detuned by a nonlinearity (beta'' + (a + b sin w t)(beta - c beta^3)
#: = 0): the frequency shift grows as A^2 and the loss of growth rate near the tongue's centre as
#: the shift squared, about (A / A_bound)^4 / 2: 0.4 % at half a decade below the bound.
BEAT_MARGIN_DECADES = 0.5
#: ... and only after the envelope rose from more than this [decades] below its maximum.
SATURATION_RISE_DECADES = 1.0
#: A decay's last cycle is a (short) floor when it sits this many robust standard deviations ...
SHORT_FLOOR_SIGMAS = 4.0
#: ... and at least this far [decades] above the extrapolated decay line.
SHORT_FLOOR_MIN_DECADES = 0.2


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
    condition : float
        See above.
    k_ci_log10_per_s : tuple[float, float]
        95 % confidence interval of k [log10/s] (see the module docstring); (nan, nan) when
        none can be formed.
    verdict : str
        One of :data:`VERDICTS`, decided from the interval.
    reason : str
        Why this window, and why this verdict.
    saturated : bool
        True when the automatic window found a trailing saturation: the envelope grew, then
        stayed within :data:`PLATEAU_DECADES` of its peak to the end of the record, flat or
        beating (a bounded oscillation, e.g. a parametric resonance detuned by a nonlinearity).  k is
        fitted below it and does not change.  False with a given ``window_s``.
    plateau_amplitude : float
        The plateau's level: 10 ** (the lowest mean log10 of the block peaks |beta| of its flat
        pieces), or for a bounded beating oscillation its bound (the largest block peak), in the
        record's own unit (deg for a beta record); NaN when not saturated.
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
    k_ci_log10_per_s: tuple = (float("nan"), float("nan"))
    verdict: str = "undetermined"
    reason: str = ""
    saturated: bool = False
    plateau_amplitude: float = float("nan")

    @property
    def reliable(self) -> bool:
        """True when the window is long enough and the verdict is determined."""
        return (not self.too_short) and self.verdict != "undetermined"

    def __float__(self) -> float:
        return float(self.k_log10_per_s)


def _prepare(time_s, beta, window_s):
    """Validated (t, y, note): cut at the first non-finite beta (note says so), then windowed."""
    t = np.asarray(time_s, dtype=float).ravel()
    y = np.asarray(beta, dtype=float).ravel()
    if t.shape != y.shape:
        raise InputError(f"time_s and beta must have the same length, got {t.size} and {y.size}")
    if t.size == 0:
        raise InputError("the record is empty: time_s and beta hold no samples")
    if not np.all(np.isfinite(t)):
        raise InputError("time_s contains non-finite values")
    if np.any(np.diff(t) <= 0.0):
        raise InputError("time_s must be strictly increasing")
    finite = np.isfinite(y)
    if not finite.any():
        raise InputError(f"beta is NaN/inf at all {y.size} samples: nothing to fit")
    note = ""
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        if bad == 0:
            raise InputError(f"beta is not finite at the first sample (t = {t[0]:g} s)")
        note = f"beta is not finite from t = {t[bad]:g} s (a divergence): fitted up to the first non-finite sample"
        t, y = t[:bad], y[:bad]
    if t.size < 8:
        raise InputError(f"a time history needs at least 8 samples, got {t.size}" + (f" ({note})" if note else ""))
    if np.all(y == y[0]):
        raise InputError(f"beta is constant ({y[0]:g}) over the record: no growth rate can be taken")
    if window_s is not None:
        t0, t1 = (float(w) for w in window_s)
        if not t1 > t0:
            raise InputError(f"window_s must be (start, end) with end > start, got {window_s!r}")
        sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
        if np.count_nonzero(sel) < 8:
            raise InputError(f"window_s={window_s!r} holds fewer than 8 samples of the record [{t[0]:g}, {t[-1]:g}] s")
        t, y = t[sel], y[sel]
    return t, y, note


def _interval(k, se, dof):
    """(lo, hi) at CI_LEVEL from a standard error with Student t quantile; NaN when undefined."""
    if not (np.isfinite(k) and np.isfinite(se) and dof >= 1):
        return (float("nan"), float("nan"))
    q = float(stdtrit(dof, 0.5 + CI_LEVEL / 2.0))
    return (float(k - q * se), float(k + q * se))


def _eig2_rho(m):
    """Largest eigenvalue modulus of 2x2 matrices (..., 2, 2), closed form."""
    tr = m[..., 0, 0] + m[..., 1, 1]
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    disc = np.sqrt((0.25 * tr * tr - det).astype(complex))
    return np.maximum(np.abs(0.5 * tr + disc), np.abs(0.5 * tr - disc))


def _solve2(a, b):
    """a^-1 b for 2x2 matrices (..., 2, 2) in closed form: a singular a gives inf/NaN, not an
    exception (the caller turns a non-finite k into an infinite standard error)."""
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    adj = np.stack(
        [np.stack([a[..., 1, 1], -a[..., 0, 1]], axis=-1), np.stack([-a[..., 1, 0], a[..., 0, 0]], axis=-1)], axis=-2
    )
    return (adj @ b) / det[..., None, None]


def _jackknife_se(values, axis=-1):
    n = values.shape[axis]
    mean = np.mean(values, axis=axis, keepdims=True)
    return np.sqrt((n - 1) / n * np.sum((values - mean) ** 2, axis=axis))


def _flag(too_short, what, n):
    if too_short:
        warnings.warn(
            f"growth rate from {n:.3g} {what} (fewer than {MIN_PERIODS_RELIABLE}): too short to judge",
            GrowthWarning,
            stacklevel=3,
        )


def _stroboscopic(t, y, freq_hz, error_model="white"):
    period_s = 1.0 / freq_hz
    span_s = t[-1] - t[0]
    n_samples = int(np.floor(span_s / period_s + 1e-9))  # samples per phase
    if n_samples < MIN_PERIODS_FIT:
        raise InputError(
            f"record of {span_s:g} s holds {span_s / period_s:.3g} periods of "
            f"{freq_hz:g} Hz: at least {MIN_PERIODS_FIT} are needed for a "
            "one-period-map fit"
        )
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
    sv = np.linalg.svd(z, compute_uv=False)  # (phase, 2)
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
    if z.shape[1] >= 3:
        ci = _interval(k, _stroboscopic_se(x, period_s, error_model), z.shape[1] - 2)
    else:
        ci = (float("nan"), float("nan"))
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
    return GrowthEstimate(
        k,
        "stroboscopic",
        float(n_periods),
        spread,
        float(np.nanmean(r2)),
        tuple(complex(e) for e in eig),
        too_short,
        (float(t[0]), float(t[-1])),
        cond,
        ci,
    )


def _map_k(x, period_s):
    """k [log10/s] of the one-period map fitted to the normalised pairs of x (..., n, 2)."""
    z, w = x[..., :-1, :], x[..., 1:, :]
    norm = np.linalg.norm(z, axis=-1, keepdims=True)
    norm = np.where(norm > 0.0, norm, 1.0)
    z, w = z / norm, w / norm
    aa = np.einsum("...ni,...nj->...ij", z, z)
    bb = np.einsum("...ni,...nj->...ij", z, w)
    with np.errstate(all="ignore"):
        mt = _solve2(aa, bb)
        return np.log10(_eig2_rho(mt)) / period_s, np.swapaxes(mt, -1, -2)


def _map_k_gradient(x, period_s):
    """d k / d x (phase, n, 2) of :func:`_map_k`, by central differences; a sample x_n enters
    only the pairs n - 1 and n, so each perturbation updates the normal equations locally."""
    h = 1e-6 * np.sqrt(np.mean(x**2, axis=(1, 2)))[:, None, None, None]  # (P, 1, 1, 1)
    nrm = np.linalg.norm(x, axis=-1)  # (P, n)
    nrm = np.where(nrm > 0.0, nrm, 1.0)
    z = x[:, :-1] / nrm[:, :-1, None]
    w = x[:, 1:] / nrm[:, :-1, None]
    aa = np.einsum("pni,pnj->pij", z, z)
    bb = np.einsum("pni,pnj->pij", z, w)
    # perturbed samples: (P, n, coordinate c, sign s, 2)
    delta = np.stack([np.eye(2), -np.eye(2)], axis=1)[None, None] * h[..., None]  # (P,1,2,2,2)
    xn = x[:, :, None, None, :] + delta
    d_aa = np.zeros((*xn.shape[:4], 2, 2))
    d_bb = np.zeros_like(d_aa)
    # pair n - 1 (n >= 1): w_(n-1) = x_n / |x_(n-1)|
    w_new = xn[:, 1:] / nrm[:, :-1, None, None, None]
    d_bb[:, 1:] += z[:, :, None, None, :, None] * (w_new - w[:, :, None, None, :])[..., None, :]
    # pair n (n <= N - 2): z_n = x_n / |x_n|, w_n = x_(n+1) / |x_n|
    xs = xn[:, :-1]
    ns = np.linalg.norm(xs, axis=-1, keepdims=True)
    z_new, w_new = xs / ns, x[:, 1:, None, None, :] / ns
    d_aa[:, :-1] += z_new[..., :, None] * z_new[..., None, :] - (z[..., :, None] * z[..., None, :])[:, :, None, None]
    d_bb[:, :-1] += z_new[..., :, None] * w_new[..., None, :] - (z[..., :, None] * w[..., None, :])[:, :, None, None]
    with np.errstate(all="ignore"):
        mt = _solve2(aa[:, None, None, None] + d_aa, bb[:, None, None, None] + d_bb)
        k = np.log10(_eig2_rho(mt)) / period_s  # (P, n, 2, 2)
    return (k[..., 0] - k[..., 1]) / (2.0 * h[..., 0])


#: Exponents gamma and weights lam of the error models var(e_n) ~ 1 + lam (|x_n| / rms|x|)^(2 gamma)
#: tried by :func:`_error_profile`: lam = 0 white noise (absolute errors: noise, a floor), lam =
#: inf errors scaling with the amplitude (a misfit of the one-period map: modes the 2-D map
#: leaves out, a nonlinearity), and mixtures of the two.
ERROR_GAMMAS = (0.5, 1.0, 1.5, 2.0)
ERROR_WEIGHTS = (*(10.0 ** np.arange(-4.0, 17.0, 1.0)), np.inf)


def _error_profile(x, res, rho):
    """(s, lr): relative error scale s (phase, n) of the samples, sqrt(1 + lam a_n^(2 gamma))
    with a_n = |x_n| / rms |x| (or a_n^gamma for lam = inf), (gamma, lam) from
    :data:`ERROR_GAMMAS` x :data:`ERROR_WEIGHTS` by maximum likelihood of the one-period map's
    residuals, and the likelihood-ratio statistic per phase of that model against white errors.

    A residual R_n = e_(n+1) - A e_n has variance ~ s_(n+1)^2 + rho^2 s_n^2 times the phase's
    error variance; the Gaussian profile likelihood over that variance picks the model.  White
    noise gives lam ~ 0; a misfit that scales with the amplitude (the JSBSim records: a 2-D map
    of a 4-state system, decaying over 7 decades) gives a large lam, plus the white part of a
    floor near the end; a white-noise model alone would apply the residuals of the first,
    largest periods to the last, smallest ones and inflate the interval by orders of magnitude.
    """
    amp = np.linalg.norm(x, axis=-1)  # (P, n)
    amp = amp / max(float(np.sqrt(np.mean(amp**2))), 1e-300)
    amp = np.maximum(amp, 1e-150)
    r2 = np.sum(res**2, axis=-1)  # (P, n - 1)

    def nll(s):
        d = s[:, 1:] ** 2 + (rho[:, None] * s[:, :-1]) ** 2
        sigma2 = np.mean(r2 / d, axis=1, keepdims=True)
        if not np.all(sigma2 > 0.0):
            return np.inf
        # -2 log L per phase, up to a constant (2 coordinates, variance at its maximum)
        return 2.0 * float(np.sum(np.log(sigma2 * d))) / amp.shape[0]

    white = nll(np.ones_like(amp))
    if not np.isfinite(white):
        return np.ones_like(amp), 0.0
    best, best_s = white, np.ones_like(amp)
    for gamma in ERROR_GAMMAS:
        for lam in ERROR_WEIGHTS:
            s = amp**gamma if np.isinf(lam) else np.sqrt(1.0 + lam * amp ** (2.0 * gamma))
            s = s / np.sqrt(np.mean(s**2))
            v = nll(s)
            if v < best - 1e-12:
                best, best_s = v, s
    return best_s, white - best


#: Likelihood-ratio statistic (per phase) above which white sample errors are rejected in
#: favour of errors scaling with the amplitude (chi-square, 1 dof, 99 %).
WHITE_REJECT_LR = 6.63


def _stroboscopic_se(x, period_s, error_model="white"):
    """Standard error [log10/s] of the phase-mean k by error propagation (delta method).

    The samples x (phase, n, 2) are taken to carry errors e_pn = s_pn u_pn, independent from
    period to period, with a scale s_pn (:func:`_error_profile`: white, or proportional to the
    amplitude, or between) and a covariance S_pq of u between phases p and q estimated from the
    one-period map's residuals R_n = x_(n+1) - A x_n = e_(n+1) - A e_n:
    S_pq = mean_n R_pn R_qn' / (s_p,n+1 s_q,n+1 + rho_p rho_q s_pn s_qn) (exact for isotropic
    errors).  The gradient of each phase's k with respect to its samples is taken by central
    differences; Var(mean k) = mean_pq sum_n s_pn s_qn g_pn' S_pq g_qn.  The residual-based S
    holds noise and any misfit (a floor, a nonlinearity) alike, and the cross-phase term counts
    correlated errors (a smooth floor) as one, not 16, observations.
    """
    k_p, a_p = _map_k(x, period_s)  # (P,), (P, 2, 2)
    if not np.all(np.isfinite(k_p)):
        return float("inf")
    n_phase, n_samp, _ = x.shape
    res = x[:, 1:, :] - np.einsum("pij,pnj->pni", a_p, x[:, :-1, :])  # (P, n - 1, 2)
    rho = 10.0 ** (k_p * period_s)
    s = np.ones(x.shape[:2])
    if error_model == "amplitude":
        s, lr = _error_profile(x, res, rho)
        if not lr > WHITE_REJECT_LR:
            return float("nan")  # the data do not reject white errors: no amplitude model
    dof = max(n_samp - 1 - 2, 1)
    d = (
        s[:, None, 1:] * s[None, :, 1:] + (rho[:, None] * rho[None, :])[..., None] * s[:, None, :-1] * s[None, :, :-1]
    )  # (P, P, n - 1)
    s_pq = np.einsum("pni,qnj,pqn->pqij", res, res, 1.0 / d) / dof  # (P, P, 2, 2)
    grad = _map_k_gradient(x, period_s) * s[..., None]  # (P, n, 2)
    if not np.all(np.isfinite(grad)):
        return float("inf")
    var = np.einsum("pni,pqij,qnj->", grad, s_pq, grad) / n_phase**2
    return float(np.sqrt(max(var, 0.0) * _serial_inflation(res, s, rho)))


#: Largest lag-1 correlation of the residuals credited by :func:`_serial_inflation`.
SERIAL_CORR_MAX = 0.9


def _serial_inflation(res, s, rho):
    """Variance factor (1 + r) / (1 - r) for residuals correlated from period to period.

    r is the lag-1 autocorrelation of the scaled residuals R_n / sqrt(s_(n+1)^2 + rho^2 s_n^2),
    pooled over the phases and both coordinates, clipped to [0, :data:`SERIAL_CORR_MAX`].
    Independent sample errors give r = -rho / (1 + rho^2) <= 0 (consecutive residuals share
    one sample, with opposite signs): no change.  A smooth misfit (a nonlinearity such as a
    saturation setting in, a transient left in the window) gives residuals that drift together
    and r > 0: the errors are not independent and their effective number is smaller (AR(1)
    effective sample size; e.g. Box, Jenkins & Reinsel, *Time Series Analysis*, sec. 2.1).
    """
    u = res / np.sqrt(s[:, 1:] ** 2 + (rho[:, None] * s[:, :-1]) ** 2)[..., None]  # (P, n - 1, 2)
    if u.shape[1] < 3:
        return 1.0
    u = u - u.mean(axis=1, keepdims=True)
    den = float(np.sum(u * u))
    if not den > 0.0:
        return 1.0
    r = float(np.sum(u[:, 1:] * u[:, :-1])) / den
    r = min(max(r, 0.0), SERIAL_CORR_MAX)
    return (1.0 + r) / (1.0 - r)


def _stroboscopic_1d(t, y, b, period_s, span_s, cond):
    """Scalar one-period map beta(t + T) = mu beta(t) per phase (the fallback of the 2-D fit when
    (beta, beta') are collinear): exact for a single real Floquet mode x = e^(m t) P(t), m real."""
    z, w = b[:, :-1], b[:, 1:]  # (phase, n - 1)
    norm = np.where(np.abs(z) > 0.0, np.abs(z), 1.0)
    z, w = z / norm, w / norm
    mu = np.sum(z * w, axis=1) / np.maximum(np.sum(z * z, axis=1), 1e-300)  # (phase,)
    with np.errstate(divide="ignore"):
        ks = np.where(mu != 0.0, np.log10(np.abs(mu)) / period_s, -np.inf)
    res = w - mu[:, None] * z
    ss_tot = np.sum((w - w.mean(axis=1, keepdims=True)) ** 2, axis=1)
    r2 = np.where(ss_tot > 0, 1.0 - np.sum(res**2, axis=1) / np.where(ss_tot > 0, ss_tot, 1.0), np.nan)
    k = float(np.median(ks))
    ci = (float("nan"), float("nan"))
    if z.shape[1] >= 3:
        szw, szz = np.sum(z * w, axis=1, keepdims=True), np.sum(z * z, axis=1, keepdims=True)
        with np.errstate(all="ignore"):
            mu_i = (szw - z * w) / (szz - z * z)
            k_i = np.log10(np.abs(mu_i)) / period_s
        if np.all(np.isfinite(k_i)):
            ci = _interval(k, float(_jackknife_se(np.mean(k_i, axis=0))), z.shape[1] - 1)
    spread = float(0.5 * (ks.max() - ks.min()))
    n_periods = span_s / period_s
    too_short = n_periods < MIN_PERIODS_RELIABLE
    _flag(too_short, "forcing periods", n_periods)
    mid = int(np.argsort(ks)[N_PHASES // 2])
    return GrowthEstimate(
        k,
        "stroboscopic-1d",
        float(n_periods),
        spread,
        float(np.nanmean(r2)),
        (complex(mu[mid]),),
        too_short,
        (float(t[0]), float(t[-1])),
        cond,
        ci,
    )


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
    # delete-one-cycle jackknife of the slope (blocks of one oscillation cycle, at least 4)
    n_blocks = int(np.clip(np.floor(n_cycles), 4, 400))
    grp = np.minimum(((t - t[0]) / span_s * n_blocks).astype(int), n_blocks - 1)
    sums = np.stack([np.bincount(grp, v, minlength=n_blocks) for v in (np.ones_like(t), t, logn, t * t, t * logn)])
    rest = sums.sum(axis=1, keepdims=True) - sums
    n_, st, sl, stt, stl = rest
    with np.errstate(all="ignore"):
        s_i = (stl - st * sl / n_) / (stt - st * st / n_)
    ci = (
        _interval(slope, float(_jackknife_se(s_i)), n_blocks - 1)
        if np.all(np.isfinite(s_i))
        else (float("nan"), float("nan"))
    )
    too_short = n_cycles < MIN_PERIODS_RELIABLE
    _flag(too_short, "oscillation cycles", n_cycles)
    return GrowthEstimate(
        slope, "norm", float(n_cycles), se, r2, (), too_short, (float(t[0]), float(t[-1])), float("nan"), ci
    )


def _paper(t, y, freq_hz):
    if y[0] == 0.0:
        raise InputError("the paper's k = log10(beta(T)/beta(0))/T needs beta(0) != 0")
    span_s = t[-1] - t[0]
    k = float(np.log10(abs(y[-1]) / abs(y[0])) / span_s) if y[-1] != 0.0 else -np.inf
    n_periods = span_s * freq_hz if freq_hz is not None else np.nan
    too_short = bool(freq_hz is not None and n_periods < MIN_PERIODS_RELIABLE)
    _flag(too_short, "forcing periods", n_periods)
    return GrowthEstimate(k, "paper", float(n_periods), np.nan, np.nan, (), too_short, (float(t[0]), float(t[-1])))


def _cycle_s(t, y):
    """Oscillation cycle [s] of beta, 2 pi rms(beta)/rms(beta') over the stretch within 2 decades
    of the peak (inf when beta' vanishes, 0 when the stretch is too short)."""
    ay = np.abs(y)
    big = np.flatnonzero(ay >= 1e-2 * ay.max())
    seg = slice(big[0], big[-1] + 1)
    ts, ys = t[seg], y[seg]
    if ts.size < 4:
        return 0.0
    dy = np.gradient(ys, ts)
    rms_y, rms_dy = np.sqrt(np.mean(ys**2)), np.sqrt(np.mean(dy**2))
    return 2.0 * np.pi * rms_y / rms_dy if rms_dy > 0 else np.inf


def _block_s(t, y, freq_hz):
    """Envelope block length [s]: one forcing period and at least one oscillation cycle
    (:func:`_cycle_s`), within [4 dt, span/12]."""
    span = t[-1] - t[0]
    block = max(_cycle_s(t, y), 1.0 / freq_hz if freq_hz else 0.0, 4.0 * np.median(np.diff(t)))
    return min(block, span / 12.0)


def _envelope(t, y, block_s):
    """Block times (start, end) [s] and log10 max |beta| per block."""
    n = max(int(np.floor((t[-1] - t[0]) / block_s + 1e-9)), 1)
    starts = np.searchsorted(t, t[0] + block_s * np.arange(n) - 1e-12)
    starts = np.unique(starts)
    peak = np.maximum.reduceat(np.abs(y), starts)
    top = peak.max()
    with np.errstate(divide="ignore"):
        env = np.log10(np.maximum(peak, top * 1e-30))
    t_start = t[starts]
    t_end = np.r_[t[starts[1:] - 1], t[-1]]
    return t_start, t_end, env


def _segment(x, e, penalty, min_len=3, max_seg=6):
    """Optimal split of e(x) into straight pieces (least squares + penalty per piece): list of
    (i, j) block ranges [i, j)."""
    n = e.size
    if n < 2 * min_len:
        return [(0, n)]
    c = [np.r_[0.0, np.cumsum(v)] for v in (np.ones(n), x, e, x * x, x * e, e * e)]
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    s0, s1, s2, s11, s12, s22 = (cc[j] - cc[i] for cc in c)
    with np.errstate(all="ignore"):
        sxx = s11 - s1 * s1 / s0
        sxy = s12 - s1 * s2 / s0
        cost = (s22 - s2 * s2 / s0) - np.where(sxx > 0, sxy * sxy / sxx, 0.0)
    cost = np.where(j - i >= min_len, np.maximum(cost, 0.0), np.inf)
    best = cost[0].copy()  # best[j]: one piece over [0, j)
    back = [np.zeros(n + 1, dtype=int)]
    totals = [best[n] + penalty]
    for _ in range(1, max_seg):
        cand = best[:, None] + cost  # (i, j): pieces over [0, i) then [i, j)
        arg = np.argmin(cand, axis=0)
        best = cand[arg, np.arange(n + 1)]
        back.append(arg)
        totals.append(best[n] + penalty * len(back))
    k = int(np.argmin(totals))
    cuts, end = [], n
    for level in range(k, 0, -1):
        start = int(back[level][end])
        cuts.append((start, end))
        end = start
    cuts.append((0, end))
    return cuts[::-1]


def _bounded_saturation(x, env):
    """(i_sat, peak) when the envelope saturates into a bounded oscillation, else None.

    The rule: the envelope rises from more than :data:`SATURATION_RISE_DECADES` below its
    maximum to within :data:`PLATEAU_DECADES` of it (first at block i_sat), and
    from there to the end stays bounded: no trend of more than :data:`FLAT_DECADES` over the
    stretch, its median within :data:`PLATEAU_DECADES` of the maximum, and long enough that the
    growth, continued, would have risen :data:`SATURATION_EXTRA_DECADES` above the maximum.  A
    beating oscillation (a parametric growth detuned by a nonlinearity: the envelope swings by a
    decade or more between beats) qualifies; an unbounded growth, or a growth followed by a
    decay, does not.
    """
    n = env.size
    top = float(env.max())
    low = np.flatnonzero(env < top - SATURATION_RISE_DECADES)
    if low.size == 0:
        return None
    near = np.flatnonzero(env[low[0] :] >= top - PLATEAU_DECADES)
    if near.size == 0:  # a decay: the envelope never comes back up
        return None
    i_sat = int(low[0] + near[0])
    i_min = int(low[0] + np.argmin(env[low[0] : i_sat]))
    if n - i_sat < 3 or i_sat - i_min < 1:
        return None
    rest_x, rest_e = x[i_sat:], env[i_sat:]
    trend = float(np.polyfit(rest_x, rest_e, 1)[0]) * (rest_x[-1] - rest_x[0])
    rise_rate = (env[i_sat] - env[i_min]) / (x[i_sat] - x[i_min])
    if (
        abs(trend) > FLAT_DECADES
        or np.median(rest_e) < top - PLATEAU_DECADES
        or rise_rate * (rest_x[-1] - rest_x[0]) < PLATEAU_DECADES + SATURATION_EXTRA_DECADES
    ):
        return None
    return i_sat, top


def _short_floor(t, y, t0, t1, half_cycle_s, peak):
    """(floor, t_cut) for a decay whose last cycle sits on a floor too short for a piece of the
    segmentation, else None: floor = log10 max |beta| over the last cycle, t_cut [s] where the
    decay line is :data:`FLOOR_MARGIN_DECADES` above it.

    The envelope at half-cycle resolution (blocks of half a cycle hold one peak of |beta| each)
    is fitted by a straight line over the blocks a decade or more above the last cycle's level;
    the last cycle is a floor when it sits :data:`SHORT_FLOOR_SIGMAS` robust standard deviations
    (and at least :data:`SHORT_FLOOR_MIN_DECADES`) above that line's extrapolation, at least
    :data:`FLOOR_DECADES` below the record's peak: the envelope stopped decreasing.
    """
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if np.count_nonzero(sel) < 16 or not np.isfinite(half_cycle_s) or half_cycle_s <= 0.0:
        return None
    ts, te, fe = _envelope(t[sel], y[sel], max(half_cycle_s, 2.0 * np.median(np.diff(t))))
    if fe.size < 8:
        return None
    xm = 0.5 * (ts + te)
    level = float(np.max(fe[-2:]))
    if level > peak - FLOOR_DECADES:
        return None
    fit = np.flatnonzero(fe[:-2] >= level + 1.0)
    if fit.size < 4:
        return None
    p = np.polyfit(xm[fit], fe[fit], 1)
    if p[0] >= 0.0:
        return None
    res = fe[fit] - np.polyval(p, xm[fit])
    sigma = 1.4826 * float(np.median(np.abs(res - np.median(res))))
    excess = float(np.max(fe[-2:] - np.polyval(p, xm[-2:])))
    if excess < max(SHORT_FLOOR_SIGMAS * sigma, SHORT_FLOOR_MIN_DECADES):
        return None
    return level, float((level + FLOOR_MARGIN_DECADES - p[1]) / p[0])


def _auto_window(t, y, freq_hz):
    """(t0, t1, why, plateau): the part of the record that carries the exponential (module
    docstring) and the trailing saturation plateau's level [log10 of the record's unit] or None."""
    block_s = _block_s(t, y, freq_hz)
    ts, te, env = _envelope(t, y, block_s)
    x = 0.5 * (ts + te)
    n = env.size
    if n < 6:
        return t[0], t[-1], "the whole record (too short to look for transients or floors)", None
    peak = env.max()
    bounded = None
    sat = _bounded_saturation(x, env)
    if sat is not None and not _flat_plateau_at_end(x, env, block_s):
        # the part after i_sat is a bounded (beating) oscillation, not the exponential: look for
        # the window in the growth before it
        i_sat, bounded = sat
        # the fit stops BEAT_MARGIN_DECADES below the bound (the detuning's effect on k there)
        i_cut = i_sat + int(np.flatnonzero(env[i_sat:] >= bounded - BEAT_MARGIN_DECADES)[0])
        why_sat = (
            f"stopped {BEAT_MARGIN_DECADES:g} decade below the bound {10.0**bounded:.2g} of "
            f"the bounded oscillation the record saturates into from t = {ts[i_sat]:.3g} s "
            f"(within {PLATEAU_DECADES:g} decade of that bound to the end)"
        )
        ts, te, env, x = ts[:i_cut], te[:i_cut], env[:i_cut], x[:i_cut]
        n = i_cut
        if n < 6:
            return t[0], float(te[-1]), why_sat, bounded
    t0, t1, why_w, plateau = _window_pieces(t, y, ts, te, env, x, block_s, peak)
    if bounded is not None:
        return t0, t1, "; ".join([w for w in (why_w,) if w != ONE_EXPONENTIAL] + [why_sat]), bounded
    return t0, t1, why_w, plateau


ONE_EXPONENTIAL = "the whole record follows one exponential"


def _flat_plateau_at_end(x, env, block_s):
    """True when the envelope's trailing pieces hold a flat plateau the piece logic handles."""
    n = env.size
    noise = 1.4826 * np.median(np.abs(np.diff(env, 2))) / np.sqrt(6.0)
    sigma = max(noise, ENVELOPE_NOISE_MIN_DECADES)
    segs = _segment(x, env, penalty=6.0 * sigma**2 * np.log(n))
    if len(segs) < 2:
        return False
    i, j = segs[-1]
    d = float(np.polyfit(x[i:j], env[i:j], 1)[0]) * (x[j - 1] - x[i])
    return abs(d) < FLAT_DECADES and np.mean(env[i:j]) > env.max() - PLATEAU_DECADES


def _window_pieces(t, y, ts, te, env, x, block_s, peak):
    """(t0, t1, why, plateau) from the straight pieces of the envelope (module docstring)."""
    n = env.size
    noise = 1.4826 * np.median(np.abs(np.diff(env, 2))) / np.sqrt(6.0)
    sigma = max(noise, ENVELOPE_NOISE_MIN_DECADES)
    segs = _segment(x, env, penalty=6.0 * sigma**2 * np.log(n))

    def fit(seg):
        i, j = seg
        xs, es = x[i:j], env[i:j]
        p = np.polyfit(xs, es, 1)
        sxx = float(np.sum((xs - xs.mean()) ** 2))
        res = es - np.polyval(p, xs)
        s_res = max(float(np.sqrt(np.sum(res**2) / max(j - i - 2, 1))), ENVELOPE_NOISE_MIN_DECADES)
        # the slope's standard error, white (independent blocks) or random walk (broadband
        # forcing: independent steps, whose robust spread is taken from the first differences)
        d1 = np.diff(es)
        step = 1.4826 * float(np.median(np.abs(d1 - np.median(d1))))
        se_rw = step / (block_s * np.sqrt(j - i))
        return float(p[0]), float(np.mean(es)), float(p[0] * (xs[-1] - xs[0])), max(s_res / np.sqrt(sxx), se_rw)

    info = [fit(s) for s in segs]
    why, floor_end, plateau, floor_start = [], None, None, None
    grew = [d > FLAT_DECADES for _, _, d, _ in info]
    while len(segs) > 1:
        _, level, d, _ = info[-1]
        if abs(d) < FLAT_DECADES and level < peak - FLOOR_DECADES:
            floor_end = level if floor_end is None else min(floor_end, level)
        elif abs(d) < FLAT_DECADES and level > peak - PLATEAU_DECADES and any(grew[: len(segs) - 1]):
            plateau = level if plateau is None else min(plateau, level)
        else:
            break
        segs, info = segs[:-1], info[:-1]
    while len(segs) > 1:
        _, level, d, _ = info[0]
        if abs(d) < FLAT_DECADES and level < peak - FLOOR_DECADES:
            floor_start = level
            segs, info = segs[1:], info[1:]
        else:
            break
    # the last piece, extended back over pieces of the same slope (to SLOPE_AGREE_REL, or within
    # 3 standard errors of the two slopes: a random-walk envelope under broadband forcing)
    k = len(segs) - 1
    first = k
    s_last, se_last = info[k][0], info[k][3]
    while first > 0:
        s_prev, se_prev = info[first - 1][0], info[first - 1][3]
        tol = SLOPE_AGREE_REL * abs(s_last) + K_NEUTRAL_LOG10_PER_S + 3.0 * np.hypot(se_prev, se_last)
        opposite = s_prev * s_last < 0.0 and abs(info[first - 1][2]) > FLAT_DECADES  # a kick
        # a decay that was faster before is the transient of faster modes (a sum of decaying
        # modes decays at the slowest one's rate once the others have died), however short and
        # uncertain that earlier piece: never part of the window
        faster_decay = s_last < 0.0 and s_prev < (1.0 + TRANSIENT_DECAY_FACTOR) * s_last
        if abs(s_prev - s_last) > tol or opposite or faster_decay:
            break
        first -= 1
    i0, i1 = segs[first][0], segs[k][1]
    t_start = float(ts[i0])
    if info[k][2] < -FLAT_DECADES and int(np.argmax(env[:i1])) >= i0:
        # a decay starts at its peak (the end of the excitation), to the sample
        i0 = int(np.argmax(env[:i1]))
        inside = (t >= ts[i0]) & (t <= te[i0])
        t_start = float(t[inside][np.argmax(np.abs(y[inside]))])
    if first > 0 or floor_start is not None:
        why.append(
            f"skipped {t_start - t[0]:.3g} s of initial transient"
            + (" and quiet start" if floor_start is not None else "")
        )
    if floor_end is not None:
        keep = np.flatnonzero(env[i0:i1] >= floor_end + FLOOR_MARGIN_DECADES)
        if keep.size:
            i1 = i0 + int(keep[-1]) + 1
        why.append(
            f"stopped {FLOOR_MARGIN_DECADES:g} decades above the floor at "
            f"{10.0**floor_end:.2g} ({peak - floor_end:.1f} decades below the peak)"
        )
    if plateau is not None:
        keep = np.flatnonzero(env[i0:i1] <= plateau - SATURATION_MARGIN_DECADES)
        if keep.size:
            i1 = i0 + int(keep[-1]) + 1
        why.append(f"stopped {SATURATION_MARGIN_DECADES:g} decade below the saturation plateau at {10.0**plateau:.2g}")
    t_end = float(te[i1 - 1])
    if floor_end is None and info[k][2] < -FLAT_DECADES:
        short = _short_floor(t, y, t_start, t_end, 0.5 * _cycle_s(t, y), peak)
        if short is not None and short[1] > t_start:
            t_end = min(t_end, short[1])
            why.append(
                f"stopped {FLOOR_MARGIN_DECADES:g} decades above the floor at "
                f"{10.0 ** short[0]:.2g} ({peak - short[0]:.1f} decades below the peak) "
                "that the envelope reaches in its last cycle"
            )
    if not why:
        why.append(ONE_EXPONENTIAL)
    return t_start, t_end, "; ".join(why), plateau


def _verdict(ci):
    lo, hi = ci
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "undetermined", "no confidence interval could be formed"
    band = K_NEUTRAL_LOG10_PER_S
    txt = f"95 % interval [{lo:.4g}, {hi:.4g}] log10/s"
    if -band <= lo and hi <= band:
        return "neutral", f"{txt} lies within +-{band:g} log10/s"
    if lo > 0.0:
        return "growing", f"{txt} lies above 0"
    if hi < 0.0:
        return "decaying", f"{txt} lies below 0"
    return "undetermined", f"{txt} straddles 0 beyond the neutral band +-{band:g} log10/s"


def estimate_growth(time_s, beta, freq_hz=None, method="auto", window_s=None) -> GrowthEstimate:
    """Estimate the growth rate of ``beta(t)`` with its window, 95 % interval and verdict.

    Parameters
    ----------
    time_s : array_like
        Sample times [s], strictly increasing (need not be uniform).
    beta : array_like
        Sideslip (or any oscillating state) at those times, any unit: k does not depend on it.
        A record that turns NaN/inf (a divergence) is fitted up to the first non-finite sample.
    freq_hz : float, optional
        Frequency of a periodic parametric forcing [Hz]: enables the stroboscopic method.
    method : {"auto", "stroboscopic", "norm", "paper"}
        See the module docstring.
    window_s : (float, float), optional
        Fit exactly this time window [s]; default: found from the record (module docstring).

    Returns
    -------
    GrowthEstimate

    Raises
    ------
    InputError
        Empty, constant, all-NaN or too short a record (fewer than 8 samples, or fewer than
        :data:`MIN_PERIODS_FIT` forcing periods for ``"stroboscopic"``), or a bad argument.
    """
    if method not in METHODS:
        raise InputError(f"unknown growth-rate method {method!r}; choose one of {METHODS}")
    if freq_hz is not None:
        freq_hz = float(freq_hz)
        if not (np.isfinite(freq_hz) and freq_hz > 0.0):
            raise InputError(f"freq_hz must be a positive frequency, got {freq_hz!r}")
    if method == "stroboscopic" and freq_hz is None:
        raise InputError("method='stroboscopic' needs freq_hz, the forcing frequency")
    t, y, note = _prepare(time_s, beta, window_s)
    notes = [note] if note else []
    if method == "paper":
        est = _paper(t, y, freq_hz)
        why = "the given window" if window_s is not None else "the whole record (the paper's definition)"
        return replace(
            est,
            reason=_sentence(
                [
                    f"window {est.window_s[0]:g}-{est.window_s[1]:g} s: {why}",
                    *notes,
                    "the paper's end-point ratio has no interval",
                ]
            ),
        )
    chosen = method
    if method == "auto":
        chosen = "stroboscopic" if freq_hz is not None else "norm"
    if chosen == "stroboscopic" and (t[-1] - t[0]) * freq_hz < MIN_PERIODS_FIT - 1e-9:
        _stroboscopic(t, y, freq_hz)  # raises the InputError naming the periods
    if window_s is None:
        t0, t1, why, plateau = _auto_window(t, y, freq_hz)
        sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
        if np.count_nonzero(sel) >= 8:
            t, y = t[sel], y[sel]
    else:
        why, plateau = "the given window", None
    notes.insert(0, f"window {t[0]:g}-{t[-1]:g} s: {why}")
    if chosen == "stroboscopic" and (t[-1] - t[0]) * freq_hz < MIN_PERIODS_FIT - 1e-9:
        if method == "stroboscopic":
            _stroboscopic(t, y, freq_hz)  # raises the InputError naming the periods
        notes.append(
            f"{(t[-1] - t[0]) * freq_hz:.3g} forcing periods in the window (fewer than "
            f"{MIN_PERIODS_FIT}): state-norm fit instead of the one-period map"
        )
        chosen = "norm"
    est = _stroboscopic(t, y, freq_hz) if chosen == "stroboscopic" else _norm(t, y)
    if chosen == "stroboscopic":
        est, note = _robust_interval(t, y, freq_hz, est)
        if note:
            notes.append(note)
    verdict, vwhy = _verdict(est.k_ci_log10_per_s)
    sat = {} if plateau is None else {"saturated": True, "plateau_amplitude": float(10.0**plateau)}
    return replace(est, verdict=verdict, reason=_sentence([*notes, vwhy]), **sat)


def _half_width(ci):
    lo, hi = ci
    return 0.5 * (hi - lo) if np.isfinite(lo) and np.isfinite(hi) else np.inf


def _robust_interval(t, y, freq_hz, est):
    """(est, note): the stroboscopic estimate with an interval that never exceeds what the
    state-norm fit over the same window supports.

    The one-period map's interval (white sample errors, :func:`_stroboscopic_se`) is kept when
    it is no wider than the state-norm fit's, or when the residuals do not reject white errors
    (likelihood ratio, :data:`WHITE_REJECT_LR`).  Otherwise the white model is the wrong one: on a
    record that decays (or grows) over many decades with a misfit proportional to the amplitude
    (the JSBSim records) it applies the residuals of the largest periods to the smallest
    samples, where k is most sensitive, and the interval blows up by orders of magnitude.  The
    errors are then taken to scale with the amplitude (exponent by maximum likelihood,
    :func:`_error_profile`); if that interval is still wider than the state-norm fit's (or none
    can be formed: fewer than 3 one-period pairs), the state-norm fit's half-width is used.
    """
    norm_half = _half_width(_quiet_norm(t, y).k_ci_log10_per_s)
    half = _half_width(est.k_ci_log10_per_s)
    if half <= norm_half:
        return est, ""
    k = est.k_log10_per_s
    if np.isfinite(half):
        amp = _quiet_stroboscopic(t, y, freq_hz, "amplitude")
        amp_half = _half_width(amp.k_ci_log10_per_s)
        if amp.method != est.method or not np.isfinite(amp_half):
            return est, ""  # white errors not rejected by the residuals: keep their interval
        if amp_half <= norm_half:
            return replace(est, k_ci_log10_per_s=amp.k_ci_log10_per_s), (
                f"the one-period map's interval for white sample errors (half-width {half:.3g} "
                "log10/s) is wider than the state-norm fit's: sample errors scaling with the "
                "amplitude (with a white part: a floor, noise) instead"
            )
    if not np.isfinite(norm_half):
        return est, ""
    why = (
        "too few periods for the one-period map's own interval"
        if not np.isfinite(half)
        else f"the one-period map's interval (half-width {half:.3g} log10/s) is wider than the "
        "state-norm fit's, for white or amplitude-scaled sample errors"
    )
    return (
        replace(est, k_ci_log10_per_s=(k - norm_half, k + norm_half)),
        f"{why}: its half-width is the state-norm fit's",
    )


def _quiet_norm(t, y):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GrowthWarning)
        return _norm(t, y)


def _quiet_stroboscopic(t, y, freq_hz, error_model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GrowthWarning)
        return _stroboscopic(t, y, freq_hz, error_model)


def _sentence(parts):
    text = "; ".join(p for p in parts if p)
    return text[:1].upper() + text[1:] + "."


def growth_rate(time_s, beta, freq_hz=None, method="auto", window_s=None) -> float:
    """Growth rate k [log10 per second] of ``beta(t)``; see :func:`estimate_growth`.

    A record too short to judge (fewer than :data:`MIN_PERIODS_RELIABLE` periods) gives a
    :class:`GrowthWarning`; use :func:`estimate_growth` for the flags and fit quality.
    """
    return estimate_growth(time_s, beta, freq_hz=freq_hz, method=method, window_s=window_s).k_log10_per_s
