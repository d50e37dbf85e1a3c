"""Why a flight condition is unstable: the mechanism behind a positive growth rate.

A positive k means different things to a designer depending on where it comes from, and the
paper's 1-DOF equation cannot tell them apart.  This module names the mechanism from the
linear models (unforced eigenvalues, forced Floquet exponent) and, for a 6-DOF run, from what the
run did (limits hit, surfaces at their stops):

``stable``
    every unforced root in the left half-plane and the forced Floquet exponent not positive;
``static_divergence``
    a real unforced root in the right half-plane (in the paper's 1-DOF form ``a < 0``: the
    restoring stiffness is negative, e.g. through the ``-alpha0 L_beta / Ix`` term at a trimmed
    alpha); the fluctuation has nothing to do with it;
``dynamic_instability``
    an unforced complex pair in the right half-plane (an unstable Dutch roll); again no
    fluctuation needed;
``parametric_resonance``
    unforced stable, Floquet-unstable with the fluctuation: the condition sits inside a tongue
    of the Mathieu chart.  This is the only mechanism the paper is about;
``control_saturation``
    (runs only) the control surfaces sat at a stop for a significant share of the run
    (:data:`SATURATION_SHARE`), so the linear models, which have no limits, do not apply;
``departure``
    (runs only) the run hit its sideslip or angle-of-attack limit.

Thresholds (each with its reason):

* :data:`K_NEUTRAL_LOG10_PER_S`: a growth rate within +-1e-6 log10/s of zero is neutral.  The
  undamped Mathieu equation's stable regions have k = 0 exactly; the Floquet kernel returns
  them as ~1e-9..1e-8 log10/s near the tongue tips, so 1e-6 separates rounding from physics
  (a growth of 1e-6 log10/s doubles an amplitude in 3.5 days of flight).
* :data:`REAL_ROOT_RTOL`: a root whose imaginary part is below 1e-9 of its modulus is real
  (LAPACK returns real roots of real matrices with exactly zero or round-off imaginary parts).
* :data:`SATURATION_SHARE`: surfaces at a stop for more than 10 % of the run.
* :data:`BOUNDED_GROWTH_DECADES`, :data:`BOUNDED_SETTLE_DECADES`: a run's |beta| that grew by
  more than one decade above its start and then grew by less than 0.3 decade (a factor 2) from
  the first half of the record to the second is a bounded oscillation
  (:func:`bounded_growth`).  One decade is far above the initial transient of a stable run
  (which decays from its start) and 0.3 decade over half a record is far below what any
  resolved exponential growth adds (k = 0.1 log10/s adds 1 decade over 20 s): a growth that
  stopped, whether on a flat plateau or a beating envelope (a tongue detuned by the
  tables' Cn(beta) nonlinearity beats between ~0.2 and ~1 deg).
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.errors import InputError, check_finite

__all__ = [
    "MECHANISMS",
    "K_NEUTRAL_LOG10_PER_S",
    "REAL_ROOT_RTOL",
    "SATURATION_SHARE",
    "linear_mechanism",
    "paper_mechanism",
    "run_mechanism",
    "bounded_growth",
    "BOUNDED_GROWTH_DECADES",
    "BOUNDED_SETTLE_DECADES",
]

#: Every mechanism name, in the order of :func:`linear_mechanism`'s precedence (a condition
#: that is both statically divergent and inside a tongue is reported as static divergence:
#: the instability needs no fluctuation).
MECHANISMS = (
    "stable",
    "static_divergence",
    "dynamic_instability",
    "parametric_resonance",
    "control_saturation",
    "departure",
)
#: |k| at or below this [log10/s] is neutral (see the module docstring for the reason).
K_NEUTRAL_LOG10_PER_S = 1e-6
#: A root with |Im| <= this times |root| is real.
REAL_ROOT_RTOL = 1e-9
#: Share of a run's samples with a surface at a stop above which the run is control-saturated.
SATURATION_SHARE = 0.10

#: Decades of growth of |beta| above its start for a grown-then-bounded record.
BOUNDED_GROWTH_DECADES = 1.0
#: At most this many decades of growth of the peak |beta| from the first half to the second.
BOUNDED_SETTLE_DECADES = 0.3

_LN10 = math.log(10.0)


def linear_mechanism(eigenvalues, k_forced_log10_per_s, k_neutral_log10_per_s=K_NEUTRAL_LOG10_PER_S):
    """Mechanism of each condition from the linear models, as a string array (or a str).

    Parameters
    ----------
    eigenvalues : complex array (..., n)
        Roots of the unforced system x' = A0 x [1/s] (e.g. ``LateralModel.eigenvalues()``).
    k_forced_log10_per_s : array broadcastable to (...)
        The Floquet growth rate with the fluctuation on [log10/s] (``LateralModel.growth_rate``).
    k_neutral_log10_per_s : float
        The neutral band; a root's growth rate is Re(root) / ln 10 [log10/s].

    Returns ``"static_divergence"`` if a real root grows faster than the neutral band,
    else ``"dynamic_instability"`` if a complex root does, else ``"parametric_resonance"`` if
    the forced k is above the band, else ``"stable"``.
    """
    lam = np.asarray(eigenvalues)
    if lam.ndim < 1 or lam.shape[-1] == 0:
        raise InputError(f"eigenvalues must have shape (..., n) with n >= 1, got {lam.shape}")
    if not np.all(np.isfinite(lam)):
        raise InputError("eigenvalues must be finite")
    k_forced = check_finite("k_forced_log10_per_s", k_forced_log10_per_s)
    tol = float(check_finite("k_neutral_log10_per_s", k_neutral_log10_per_s))
    if tol < 0:
        raise InputError(f"k_neutral_log10_per_s must be >= 0, got {tol!r}")
    growing = lam.real / _LN10 > tol
    real = np.abs(lam.imag) <= REAL_ROOT_RTOL * np.abs(lam)
    static = np.any(growing & real, axis=-1)
    dynamic = np.any(growing & ~real, axis=-1)
    static, dynamic, k_forced = np.broadcast_arrays(static, dynamic, k_forced)
    out = np.select(
        [static, dynamic, k_forced > tol],
        ["static_divergence", "dynamic_instability", "parametric_resonance"],
        "stable",
    )
    return out[()] if out.ndim == 0 else out


def paper_mechanism(a, k_log10_per_s, k_neutral_log10_per_s=K_NEUTRAL_LOG10_PER_S):
    """Mechanism in the paper's 1-DOF form beta'' = -[a + b sin(w t)] beta.

    ``a`` [1/s^2] < 0 is a static divergence (the unforced equation has the real root
    +sqrt(-a)); otherwise ``k`` [log10/s] above the neutral band is a parametric resonance
    (undamped, a >= 0: the unforced roots are on the imaginary axis, so any growth comes from
    the modulation); else stable.  String array (or str) of the broadcast shape.
    """
    a = check_finite("a", a)
    k = check_finite("k_log10_per_s", k_log10_per_s)
    tol = float(k_neutral_log10_per_s)
    a, k = np.broadcast_arrays(a, k)
    out = np.select([a < 0, k > tol], ["static_divergence", "parametric_resonance"], "stable")
    return out[()] if out.ndim == 0 else out


def run_mechanism(predicted, *, departed, saturated_share=0.0):
    """Mechanism of one 6-DOF run: what the run did first, then what the linear model says.

    ``departed`` (bool): the run hit its beta or alpha limit; ``saturated_share`` [0..1]: share
    of the run with a control surface at a stop; ``predicted``: the :func:`linear_mechanism` of
    the run's condition.  A departure is reported as ``"departure"`` only when the linear model
    does not explain it (a predicted instability that departs keeps its predicted name: the
    limit is where it ended, not why); saturation above :data:`SATURATION_SHARE` overrides a
    ``stable`` or ``parametric_resonance`` prediction, since the linear models assume no limits.
    """
    if predicted not in MECHANISMS:
        raise InputError(f"unknown mechanism {predicted!r} (one of {', '.join(MECHANISMS)})")
    share = float(saturated_share)
    if not (0.0 <= share <= 1.0) or math.isnan(share):
        raise InputError(f"saturated_share must be in [0, 1], got {saturated_share!r}")
    if share > SATURATION_SHARE and predicted in ("stable", "parametric_resonance"):
        return "control_saturation"
    if departed and predicted == "stable":
        return "departure"
    return predicted


def bounded_growth(time_s, beta, plateau_amplitude=float("nan")):
    """(bounded, amplitude): did ``beta`` grow and then stop growing, and at what level.

    ``plateau_amplitude``: the trailing saturation plateau the growth estimator found
    (:attr:`hsv_jsbsim.stability.growth.GrowthEstimate.plateau_amplitude`, the record's unit);
    when finite, the record is bounded at that level.  Otherwise the envelope test: the peak
    |beta| grew more than :data:`BOUNDED_GROWTH_DECADES` above the start (the peak over the
    first 2 % of the record) and the second half's peak is at most
    :data:`BOUNDED_SETTLE_DECADES` above the first half's; the amplitude is the second half's
    peak |beta| (the record's unit).  (False, NaN) otherwise or for fewer than 8 samples.
    """
    t = np.asarray(time_s, dtype=float)
    y = np.abs(np.asarray(beta, dtype=float))
    if t.shape != y.shape or t.ndim != 1:
        raise InputError(f"time_s and beta must be 1-D of one length, got {t.shape} and {y.shape}")
    amp = float(plateau_amplitude)
    if math.isfinite(amp):
        return True, amp
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 8 or not t[-1] > t[0]:
        return False, float("nan")
    span = t[-1] - t[0]
    start = float(np.max(y[t <= t[0] + 0.02 * span]))
    mid = t[0] + 0.5 * span
    first, second = float(np.max(y[t <= mid])), float(np.max(y[t > mid]))
    if not (start > 0 and second > 0):
        return False, float("nan")
    grew = math.log10(max(first, second) / start) > BOUNDED_GROWTH_DECADES
    settled = math.log10(second / first) <= BOUNDED_SETTLE_DECADES
    return (True, second) if grew and settled else (False, float("nan"))
