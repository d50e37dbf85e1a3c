"""Stability along a trajectory: frozen-time predictions beside the growth measured in windows.

A JSBSim run along a script (a glide, a pull-up, a bank reversal) changes its flight condition
as it flies.  :func:`stability_along` compares, along such a run's time history,

* the **frozen-time predictions** at instants every ``sample_s``: the 4-state lateral model
  (:func:`hsv_jsbsim.stability.lateral.linear_model`, one vectorised call for all instants) at
  the instant's Mach, altitude, angle of attack and elevator deflection, its least-stable root,
  the unforced k, the forced k (:func:`forced_growth`: Floquet for a sine, the 4-state
  monodromy for a multi-sine, the 4-state small-noise Lyapunov exponent for broadband, with its
  validity flag), the paper's 1-DOF a, b and k, the Dutch-roll frequency and damping,
  the mechanism (:func:`hsv_jsbsim.stability.mechanism.linear_mechanism`, then
  ``control_saturation`` where the surface demand exceeds 1, as
  :func:`hsv_jsbsim.stability.lateral.classify_conditions` decides it) and the slow-variation
  measures (:func:`slow_variation`);
* the **measured k** of windows of the free response (:func:`compare_along`): in each free
  segment (between kicks or command changes) the whole segment, the automatic window of
  :func:`hsv_jsbsim.stability.growth.estimate_growth` (interval and verdict), and sliding windows
  of length W with 50 % overlap when the segment is at least 2 W long;
* the **like-for-like prediction of a window**: the least-squares slope of log A(t) over
  [t0, t1], where d log A/dt = k(t), is the weighted mean (:func:`ls_slope_kernel`)

      k_window = int k(s) K(s) ds,   K(s) = 6 (s - t0)(t1 - s) / W^3,   int K ds = 1,

  exact for the state-norm fit whatever k(t) does (integrate the slope formula by parts), and
  equal to k at the window centre when k is linear in t;
* the **integrated amplification**: the predicted int k dt beside the measured change of
  log10 of the state norm sqrt(beta^2 + (c beta')^2) (c = rms beta / rms beta', as the
  state-norm fit takes it), each end averaged over one cycle.  When the condition does not vary
  slowly, this comparison is the one that holds (WKB: the amplitude follows exp(int lambda dt)
  to first order even where a windowed rate blurs).

**Slow-variation criterion** (columns ``eps_adiabatic``, ``delta_period``; window flag ``slow``):

1. eps_adiabatic(t) = |d lambda_s/dt| / |lambda_s|^2 <= ``slow_eps`` (0.05), lambda_s the
   least-stable root of A0 (tracked through the instants by continuity): the frozen mode's rate
   changes little over one of its own time constants.  This is the WKB / adiabatic condition
   |omega'|/omega^2 << 1 (Bender & Orszag, *Advanced Mathematical Methods for Scientists and
   Engineers*, 1978, sec. 10.1; Landau & Lifshitz, *Mechanics*, sec. 49); Desoer (1969, IEEE
   Trans. Autom. Control 14:780, "Slowly varying system x' = A(t) x") proves that frozen-time
   stability carries over when ||A'|| is small against the frozen stability margin.
2. With a periodic forcing of period T_f: delta_period = T_f |dk/dt| ln 10 / |lambda_s| <=
   ``slow_eps``, k the frozen forced (Floquet) exponent: the system must look frozen over the
   period that the monodromy (and the one-period map fit) assumes, as far as its growth goes.
   (The matrices' own rate ||A'||/||A||, column ``A_rate_per_s``, is not the measure: on the
   glide it follows qbar, 4-6 %/s, 9-22 % per 1 Hz period, and is dominated by the stiff roll
   entries, while the frozen k changes by 1-2 % per period and JSBSim follows it.)
3. In a window: max k - min k of the frozen prediction <= ``k_rel_tol`` |k_window| (10 %), so
   that one k describes the window.

4. In a window: the first-order adiabatic correction of the least-stable mode,
   -Re(w_s . dv_s/dt) / ln 10 (:func:`adiabatic_correction`: the rotation of its eigenvector,
   the term by which the amplitude of x' = A(t) x departs from exp(int lambda_s dt) at first
   order in A'), kernel-averaged over the window, is at most ``adiabatic_tol`` |k_window|
   (default half of ``k_rel_tol``, 5 %: the other half of the agreement's 10 % is left to the
   model's own error at fixed conditions, 2-4 % against JSBSim on the default vehicle).  Measured
   on the default vehicle's glide: below 45 km the eigenvalue barely moves (eps <= 0.007) but
   the eigenvectors turn with the qbar schedule, and this term (-0.03 to -0.13 log10/s) is what
   separates the JSBSim k from the frozen k; criterion 1 alone does not see it.

A window is ``slow`` when 1 and 2 hold at all its instants and 3 and 4 hold.  ``agree`` is the issue's
criterion |k_JSBSim - k_window| <= max(``k_rel_tol`` |k_window|, the half-width of the window's
95 % interval).  A window that overlaps a command change or a kick (``forced``) holds a
particular solution, not a free growth: it is reported but not judged.

The module is pure numpy/pandas on a time history; :func:`hsv_jsbsim.jsbsim.trajectory.run_trajectory`
runs a script and its no-kick baseline and calls :func:`stability_along`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
from scipy.integrate import simpson
from scipy.interpolate import CubicSpline

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.levels import mathieu_coefficients
from hsv_jsbsim.prms.signals import FluctuationSpec
from hsv_jsbsim.stability import mathieu
from hsv_jsbsim.stability.growth import FLOOR_MARGIN_DECADES, GrowthWarning, estimate_growth
from hsv_jsbsim.stability.lateral import ALPHA_RANGE_DEG, MACH_RANGE, linear_model, surface_demand
from hsv_jsbsim.stability.mechanism import linear_mechanism, run_mechanism
from hsv_jsbsim.vehicle.geometry import available_vehicles, load_vehicle

__all__ = [
    "SLOW_EPS",
    "K_REL_TOL",
    "AMP_TOL_DECADES",
    "KICK_RISE_DECADES",
    "KICK_BLOCK_S",
    "SETTLE_RATIO",
    "BROADBAND_METHOD",
    "ls_slope_kernel",
    "window_prediction",
    "slow_variation",
    "matrix_rate",
    "adiabatic_correction",
    "forced_growth",
    "frozen_predictions",
    "free_segments",
    "compare_along",
    "stability_along",
]

#: Threshold of the slow-variation measures eps_adiabatic and delta_period [1] (module docstring).
SLOW_EPS = 0.05
#: Relative tolerance on k [1]: of the agreement, and of the frozen k's range within a window.
K_REL_TOL = 0.1
#: Tolerance of the integrated amplification over the run [decades] (issue 18).
AMP_TOL_DECADES = 0.2
#: A rise of the block envelope of the free response by more than this [decades] within one
#: block of :data:`KICK_BLOCK_S` is a kick (5 log10/s: far above any free growth of the
#: vehicles, far below a kick's rise from the baseline's round-off, about 8 decades).
KICK_RISE_DECADES = 0.5
KICK_BLOCK_S = 0.1
#: A free segment starts when the other modes have decayed to this share of the least-stable
#: one (their transient would otherwise bias the window's k and amplification; 1 %: 0.004 decade).
SETTLE_RATIO = 0.01
#: A free segment that decays by more than this [decades] is cut before its floor (:func:`_floor_cut`).
FLOOR_DECADES = 3.0
#: A shorter decay is cut at its floor too when it then flattens (:func:`_flattens`): it drops by
#: more than this [decades] and its last quarter's slope is below this share of its first's.
PLATEAU_MIN_DROP_DECADES = 2.0
PLATEAU_SLOPE_RATIO = 0.2
#: A free segment shorter than this [s] after the settle and floor cuts is not fitted.
MIN_SEGMENT_S = 1.0
#: The broadband forced k used (:func:`forced_growth`), written in the ``k_forced_method`` column.
BROADBAND_METHOD = "small-noise 4-state (second-order averaging, OU process of unit variance)"

_LN10 = math.log(10.0)
_INSTANT_COLUMNS = ("mach", "altitude_m", "alpha_deg", "theta_deg", "phi_deg", "elevator_pos_deg", "qbar_Pa")
#: The free state, in the order of the lateral model (beta, p, r, phi) and its units there.
_STATE_COLUMNS = (("beta_deg", math.pi / 180.0), ("p_rad_s", 1.0), ("r_rad_s", 1.0), ("phi_deg", math.pi / 180.0))
_W_COLUMNS = tuple(f"w_slow_{n}_{part}" for n in ("beta", "p", "r", "phi") for part in ("re", "im"))


# ------------------------------------------------------------------------------------ kernels
def ls_slope_kernel(time_s, t0, t1):
    """The weight K(s) = 6 (s - t0)(t1 - s) / W^3 [1/s] at ``time_s`` (0 outside [t0, t1]) of the
    least-squares slope over [t0, t1] of a curve f with f' = k: slope = int k K ds (module docstring)."""
    s = np.asarray(time_s, dtype=float)
    w = float(t1) - float(t0)
    if not w > 0:
        raise InputError(f"window (t0, t1) = ({t0!r}, {t1!r}) must have t1 > t0")
    return np.where((s >= t0) & (s <= t1), 6.0 * (s - t0) * (t1 - s) / w**3, 0.0)


def window_prediction(time_s, k_log10_per_s, t0, t1, n=401):
    """(k_window, k_min, k_max) [log10/s] of the frozen-time k over [t0, t1] [s]: the
    least-squares-slope kernel mean (:func:`ls_slope_kernel`, Simpson's rule: exact for a k linear
    over the window) and the range, with k interpolated linearly between the instants ``time_s``
    on ``n`` (odd) points (NaN where k is NaN)."""
    t = np.asarray(time_s, dtype=float)
    k = np.asarray(k_log10_per_s, dtype=float)
    s = np.linspace(float(t0), float(t1), int(n))
    ks = np.interp(s, t, k)
    if not np.all(np.isfinite(ks)):
        return math.nan, math.nan, math.nan
    kern = ls_slope_kernel(s, t0, t1)
    return float(simpson(ks * kern, x=s)), float(ks.min()), float(ks.max())


def _integral(time_s, k, t0, t1, n=401):
    """int_t0^t1 k dt [decades] with k interpolated linearly between the instants."""
    if not t1 > t0:
        return 0.0
    s = np.linspace(float(t0), float(t1), int(n))
    return float(np.trapezoid(np.interp(s, time_s, k), s))


def slow_variation(time_s, lambda_slow, k_forced_log10_per_s=None, freq_hz=None, eigenvalues=None):
    """(eps_adiabatic, delta_period) [1] at the instants ``time_s`` [s].

    eps_adiabatic = |d lambda_s/dt| / |lambda_s|^2 with ``lambda_slow`` [1/s] (complex) the
    least-stable root; with ``eigenvalues`` (n, m) the derivative follows the root nearest to
    lambda_s at the neighbouring instants (a central difference that does not jump when another
    root becomes the least stable).  delta_period = T_f |dk/dt| ln 10 / |lambda_s| with
    T_f = 1/``freq_hz`` and k the frozen forced exponent ``k_forced_log10_per_s`` [log10/s]: the
    change of the frozen Floquet exponent over one forcing period, on the scale of the mode's
    own rate (NaN without a frequency).  Derivatives by central differences (one-sided at the ends).
    """
    t = np.asarray(time_s, dtype=float)
    lam = np.asarray(lambda_slow, dtype=complex)
    n = t.size
    if n < 2:
        return np.full(n, np.nan), np.full(n, np.nan)
    if eigenvalues is not None:
        ev = np.asarray(eigenvalues, dtype=complex)
        idx_prev = np.r_[0, np.arange(n - 1)]
        idx_next = np.r_[np.arange(1, n), n - 1]

        def near(j):
            d = np.abs(ev[j] - lam[:, None])
            return np.take_along_axis(ev[j], np.argmin(d, axis=-1)[:, None], axis=-1)[:, 0]

        dlam = (near(idx_next) - near(idx_prev)) / (t[idx_next] - t[idx_prev])
    else:
        dlam = np.gradient(lam, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = np.abs(dlam) / np.abs(lam) ** 2
    delta = np.full(n, np.nan)
    if freq_hz is not None and k_forced_log10_per_s is not None:
        k = np.asarray(k_forced_log10_per_s, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.abs(np.gradient(k, t)) * _LN10 / (float(freq_hz) * np.abs(lam))
    return eps, delta


def matrix_rate(time_s, *matrices):
    """Sum over ``matrices`` (each (n, m, m)) of ||A'|| / ||A|| [1/s] (Frobenius norms, central
    differences): how fast the model's matrices change (informational: on a glide it is set by
    qbar, 4-6 %/s, and dominated by the stiff roll entries, which do not move the slowest mode)."""
    t = np.asarray(time_s, dtype=float)
    out = np.zeros(t.size)
    if t.size < 2:
        return np.full(t.size, np.nan)
    for A in matrices:
        A = np.asarray(A, dtype=float)
        norm = np.linalg.norm(A, axis=(-2, -1))
        rate = np.linalg.norm(np.gradient(A, t, axis=0), axis=(-2, -1))
        with np.errstate(divide="ignore", invalid="ignore"):
            out += np.where(norm > 0, rate / norm, 0.0)
    return out


def adiabatic_correction(time_s, A0):
    """First-order adiabatic correction [log10/s] of the least-stable root's growth rate, at the
    instants ``time_s`` [s] of the matrices ``A0`` (n, m, m): -Re(w_s . dv_s/dt) / ln 10.

    Writing x = sum_j c_j v_j(t) in the frozen right eigenvectors v_j of A0(t) (left w_j,
    w_j v_k = delta_jk), c_s' = (lambda_s - w_s v_s') c_s - sum_{j != s} (w_s v_j') c_j: to first
    order in A0' the amplitude of the least-stable mode grows at Re(lambda_s - w_s v_s'), the
    frozen rate plus the eigenvector-rotation term (the adiabatic theorem; Kato 1950, J. Phys.
    Soc. Japan 5:435; for x' = A(t) x, Desoer 1969).  The gauge of v_s is its sideslip
    component = 1, so that c_s is the sideslip amplitude a beta record measures.  The derivative
    follows the root nearest to lambda_s at the neighbouring instants (central differences).
    Returns (correction, lambda_s, eigenvalues); NaN where the mode has no sideslip component.
    """
    t = np.asarray(time_s, dtype=float)
    A = np.asarray(A0, dtype=float)
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    n = t.size
    i_s = np.argmax(lam.real, axis=-1)
    lam_s = lam[np.arange(n), i_s]
    if n < 2:
        return np.full(n, np.nan), lam_s, lam

    def mode(j):  # (v, w) at instants j of the root nearest lambda_s, gauge v[beta] = 1
        k = np.argmin(np.abs(lam[j] - lam_s[:, None]), axis=-1)
        v = V[j, :, k]
        w = W[j, k, :]
        a = v[:, 0]
        small = np.abs(a) <= 1e-9 * np.linalg.norm(v, axis=-1)
        a = np.where(small, np.nan, a)
        return v / a[:, None], w * a[:, None]

    prev = np.r_[0, np.arange(n - 1)]
    nxt = np.r_[np.arange(1, n), n - 1]
    _, w_s = mode(np.arange(n))
    dv = (mode(nxt)[0] - mode(prev)[0]) / (t[nxt] - t[prev])[:, None]
    corr = -np.real(np.einsum("ni,ni->n", w_s, dv)) / _LN10
    return corr, lam_s, lam


def slow_left_eigenvector(A0):
    """The least-stable mode's left eigenvector w_s of ``A0`` (n, m, m), complex (n, m), in the
    gauge of :func:`adiabatic_correction` (w_s v_s = 1 with the right eigenvector's sideslip
    component v_s[0] = 1): for a state x (rad, rad/s) near that mode, w_s . x is the mode's
    amplitude in sideslip [rad], whose log grows at Re(lambda_s - w_s v_s') (a complex pair: its
    modulus, free of the oscillation).  NaN where the mode has no sideslip component."""
    A = np.asarray(A0, dtype=float)
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    n = np.arange(A.shape[0])
    j = np.argmax(lam.real, axis=-1)
    a = V[n, 0, j]
    a = np.where(np.abs(a) <= 1e-9 * np.linalg.norm(V[n, :, j], axis=-1), np.nan, a)
    w = W[n, j, :] * a[:, None]
    # of a complex pair (equal real parts) always the member with Im lambda >= 0, so that w_s
    # is continuous from one instant to the next
    return np.where((lam[n, j].imag < 0)[:, None], np.conj(w), w)


def slow_mode_amplitude(time_s, state, predictions):
    """|w_s . x| at ``time_s`` [s] of the free ``state`` (n, 4: beta, p, r, phi in rad and rad/s),
    w_s (the ``w_slow_*`` columns of ``predictions``) linear between the prediction instants:
    the least-stable mode's amplitude [rad] (:func:`slow_left_eigenvector`), what the frozen k
    plus the adiabatic correction predicts, unlike |beta| where other modes or the mode's own
    roll-angle share dominate sideslip (docs/trajectory.md)."""
    t = np.asarray(time_s, dtype=float)
    pt = predictions["time_s"].to_numpy(dtype=float)
    w = np.empty((t.size, 4), dtype=complex)
    for i, name in enumerate(("beta", "p", "r", "phi")):
        re = predictions[f"w_slow_{name}_re"].to_numpy(dtype=float)
        im = predictions[f"w_slow_{name}_im"].to_numpy(dtype=float)
        w[:, i] = np.interp(t, pt, re) + 1j * np.interp(t, pt, im)
    return np.abs(np.einsum("ni,ni->n", w, np.asarray(state, dtype=float)))


# ------------------------------------------------------------------------------ predictions
def forced_growth(model, spec, tau_s=None):
    """(k_forced [log10/s], method str, valid bool array) of the 4-state ``model`` under ``spec``.

    * none or ``sine-additive`` (a forced, not parametric, term): the unforced k;
    * ``sine``: the Floquet k of the 4-state model at ``spec.peak_scale``
      (:meth:`~hsv_jsbsim.stability.lateral.LateralModel.growth_rate`);
    * ``multi-sine``: the 4-state monodromy over the common period (a finite-time exponent when
      the frequencies are incommensurate,
      :meth:`~hsv_jsbsim.stability.lateral.LateralModel.multi_frequency_growth_rate`);
    * ``broadband``: :data:`BROADBAND_METHOD`, the 4-state small-noise Lyapunov exponent under the
      OU process of correlation time ``tau_s`` and unit variance (JSBSim's injection,
      :meth:`~hsv_jsbsim.stability.lateral.LateralModel.small_noise_lyapunov`); ``valid`` is its
      validity flag (the second-order terms small against the spectral gap and a Kubo number
      below 0.2), True for the other methods.
    """
    lam = np.asarray(model.eigenvalues())
    k_unf = lam.real.max(axis=-1) / _LN10
    yes = np.ones(np.shape(k_unf), dtype=bool)
    if spec is None or spec.model == "sine-additive":
        return k_unf, ("unforced" if spec is None else "unforced (forced, not parametric, term)"), yes
    if spec.model == "sine":
        return np.asarray(model.growth_rate(spec.freq_hz, spec.peak_scale), dtype=float), "floquet 4-state", yes
    if spec.model == "broadband":
        if tau_s is None:
            raise InputError("a broadband fluctuation needs tau_s (the run's attrs['tau_s'])")
        sn = model.small_noise_lyapunov(float(tau_s), spec.scale, variance=1.0)
        k = np.broadcast_to(np.asarray(sn.k_log10_per_s, dtype=float), np.shape(k_unf))
        valid = np.broadcast_to(np.asarray(sn.valid, dtype=bool), np.shape(k_unf))
        return np.array(k), BROADBAND_METHOD, np.array(valid)
    res = model.multi_frequency_growth_rate(spec.freqs_hz, spec.amplitudes, spec.phases_rad, scale=spec.peak_scale)
    k = np.broadcast_to(np.asarray(res.k, dtype=float), np.shape(k_unf))
    return np.array(k), "multi-sine 4-state", yes


def _paper_k(a, b, spec, tau_s):
    """The paper's 1-DOF k [log10/s] (undamped) at a, b [1/s^2] under ``spec``."""
    if spec is None or spec.model == "sine-additive":
        return np.asarray(mathieu.growth_rate(a, 0.0 * a, 1.0), dtype=float)
    if spec.model == "sine":
        return np.asarray(mathieu.growth_rate(a, spec.peak_scale * b, spec.freq_hz), dtype=float)
    if spec.model == "broadband":
        if tau_s is None:
            return np.full(np.shape(a), np.nan)
        return np.asarray(
            mathieu.asymptotic_lyapunov(a, spec.scale * b, {"model": "ou", "tau_s": float(tau_s), "variance": 1.0}),
            dtype=float,
        )
    amps = [spec.peak_scale * float(x) * b for x in spec.amplitudes]
    return np.asarray(mathieu.multi_frequency_growth_rate(a, amps, spec.freqs_hz, spec.phases_rad).k, dtype=float)


def frozen_predictions(vehicle, instants, fluctuation=None, tau_s=None, injection_alpha_deg=None) -> pd.DataFrame:
    """The frozen-time predictions at the ``instants`` (a frame with ``time_s, mach, altitude_m,
    alpha_deg, elevator_deg`` [s, -, m, deg, deg]).

    One :func:`hsv_jsbsim.stability.lateral.linear_model` ("full", ``aero="tables"``) over all
    instants at their Mach, altitude, alpha and elevator deflection.  The fluctuation matrix A1
    uses N_betaf, L_betaf of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients` at
    ``injection_alpha_deg`` (a float: the alpha at which the run's injection evaluates them; None:
    each instant's own alpha), so the model carries the moments the run injected.  Instants
    outside the tables' envelope (Mach, alpha) get NaN and ``mechanism`` "".

    Columns added: ``lambda_slow_re_per_s, lambda_slow_im_rad_s, mode_gap_per_s`` (Re lambda_s
    minus the largest real part of the other roots [1/s]: the rate at which the other modes die
    out relative to it), ``k_unforced_log10_per_s,
    k_forced_log10_per_s, k_forced_method, k_forced_valid`` (whether the forced k's method holds
    there: the small-noise formula's validity for broadband, True otherwise), ``a_per_s2, b_per_s2,
    k_mathieu_log10_per_s,
    N_betaf_Nm, dutch_roll_freq_hz, dutch_roll_zeta, mechanism, surface_demand, eps_adiabatic,
    delta_period`` (:func:`slow_variation`), ``A_rate_per_s`` (:func:`matrix_rate`),
    ``flight_path_deg`` (gamma_0 = theta - alpha of the instant: the model's theta_0 = alpha_0 +
    gamma_0, ``linear_model(flight_path_deg=...)``; 0 without a ``theta_deg`` column) and
    ``w_slow_{beta,p,r,phi}_{re,im}`` (:func:`slow_left_eigenvector`: w_s . x, x in rad and
    rad/s, is the least-stable mode's amplitude).
    """
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    out = instants.copy()
    M = out["mach"].to_numpy(dtype=float)
    H = out["altitude_m"].to_numpy(dtype=float)
    A = out["alpha_deg"].to_numpy(dtype=float)
    E = out["elevator_deg"].to_numpy(dtype=float)
    ok = (
        np.isfinite(M)
        & np.isfinite(H)
        & np.isfinite(A)
        & np.isfinite(E)
        & (M >= MACH_RANGE[0])
        & (M <= MACH_RANGE[1])
        & (A >= ALPHA_RANGE_DEG[0])
        & (A <= ALPHA_RANGE_DEG[1])
        & (H >= 0.0)
    )
    n = len(out)
    nan = np.full(n, np.nan)
    cols = {
        "lambda_slow_re_per_s": nan.copy(),
        "lambda_slow_im_rad_s": nan.copy(),
        "mode_gap_per_s": nan.copy(),
        "k_unforced_log10_per_s": nan.copy(),
        "k_forced_log10_per_s": nan.copy(),
        "k_adiabatic_corr_log10_per_s": nan.copy(),
        "k_adiabatic_log10_per_s": nan.copy(),
        "a_per_s2": nan.copy(),
        "b_per_s2": nan.copy(),
        "k_mathieu_log10_per_s": nan.copy(),
        "N_betaf_Nm": nan.copy(),
        "dutch_roll_freq_hz": nan.copy(),
        "dutch_roll_zeta": nan.copy(),
        "surface_demand": nan.copy(),
        "eps_adiabatic": nan.copy(),
        "delta_period": nan.copy(),
        "A_rate_per_s": nan.copy(),
        **{c: nan.copy() for c in _W_COLUMNS},
    }
    mech = np.full(n, "", dtype=object)
    valid = np.zeros(n, dtype=bool)
    method = ""
    G = out["theta_deg"].to_numpy(dtype=float) - A if "theta_deg" in out else np.zeros(len(out))
    ok &= np.isfinite(G) & (np.abs(G) < 90.0)
    out["flight_path_deg"] = G
    if np.any(ok):
        model = linear_model(vehicle, M[ok], H[ok], A[ok], "full", elevator_deg=E[ok], flight_path_deg=G[ok])
        a_inj = A[ok] if injection_alpha_deg is None else np.full(int(ok.sum()), float(injection_alpha_deg))
        mc = mathieu_coefficients(vehicle, M[ok], H[ok], a_inj)
        Nf, Lf = np.asarray(mc.N_betaf, dtype=float), np.asarray(mc.L_betaf, dtype=float)
        d = model.derivatives
        ix, iz, ixz = float(d["Ix"]), float(d["Iz"]), float(d["Ixz"])
        det = ix * iz - ixz * ixz
        A1 = np.zeros_like(model.A1)
        A1[..., 1, 0] = (iz * Lf + ixz * Nf) / det
        A1[..., 2, 0] = (ixz * Lf + ix * Nf) / det
        from dataclasses import replace

        model = replace(model, A1=A1)
        t_ok = out["time_s"].to_numpy(dtype=float)[ok]
        corr, lam_s, lam = adiabatic_correction(t_ok, model.A0)
        w_slow = slow_left_eigenvector(model.A0)
        tol = 1e-9 * np.maximum(np.abs(lam_s), 1e-300)[:, None]
        own = (np.abs(lam - lam_s[:, None]) <= tol) | (np.abs(lam - np.conj(lam_s)[:, None]) <= tol)
        gap = lam_s.real - np.where(own, -np.inf, lam.real).max(axis=-1)
        k_unf = lam.real.max(axis=-1) / _LN10
        k_f, method, k_valid = forced_growth(model, spec, tau_s)
        dm = model.damped_mathieu()
        a_p = np.asarray(model.coefficients.a, dtype=float)
        b_p = Nf / float(mc.Iz) - np.radians(A[ok]) * Lf / float(mc.Ix)
        m_lin = np.asarray(linear_mechanism(lam, np.nan_to_num(k_f, nan=0.0)), dtype=object)
        demand = surface_demand(vehicle, model, E[ok]).max(axis=-1)
        demand = np.where(lam.real.max(axis=-1) > 0, np.inf, demand)
        m_lin = np.where((m_lin == "stable") & (demand > 1.0), "control_saturation", m_lin)
        f = spec.periodic_freq_hz if spec is not None else None
        eps, delta = slow_variation(t_ok, lam_s, k_f, f, eigenvalues=lam)
        a_rate = matrix_rate(t_ok, model.A0, model.A1)
        vals = {
            "lambda_slow_re_per_s": lam_s.real,
            "lambda_slow_im_rad_s": np.abs(lam_s.imag),
            "mode_gap_per_s": gap,
            "k_unforced_log10_per_s": k_unf,
            "k_forced_log10_per_s": k_f,
            "k_adiabatic_corr_log10_per_s": corr,
            "k_adiabatic_log10_per_s": k_f + corr,
            "a_per_s2": a_p,
            "b_per_s2": b_p,
            "k_mathieu_log10_per_s": _paper_k(a_p, b_p, spec, tau_s),
            "N_betaf_Nm": Nf,
            "dutch_roll_freq_hz": dm.dutch_roll_frequency_hz,
            "dutch_roll_zeta": dm.dutch_roll_damping_ratio,
            "surface_demand": demand,
            "eps_adiabatic": eps,
            "delta_period": delta,
            "A_rate_per_s": a_rate,
        }
        for key, v in vals.items():
            cols[key][ok] = np.asarray(v, dtype=float)
        mech[ok] = m_lin
        valid[ok] = k_valid
        for i, name in enumerate(("beta", "p", "r", "phi")):
            cols[f"w_slow_{name}_re"][ok] = w_slow[:, i].real
            cols[f"w_slow_{name}_im"][ok] = w_slow[:, i].imag
    for key, v in cols.items():
        out[key] = v
    out["k_forced_method"] = method
    out["k_forced_valid"] = valid
    out["mechanism"] = mech
    return out


# ------------------------------------------------------------------------------ segments
def _block_envelope(t, y, block_s):
    """(block start times, log10 max |y| per block; -inf for an all-zero block)."""
    idx = np.floor((t - t[0]) / block_s + 1e-9).astype(int)
    starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
    peak = np.maximum.reduceat(np.abs(y), starts)
    with np.errstate(divide="ignore"):
        return t[starts], np.log10(peak)


def _command_spans(history, margin_s, baseline=None):
    """Spans [s] where any recorded command column (``*_cmd_deg``) changes, or differs from the
    ``baseline``'s (a kick: the rudder command held for 0.2 s), widened by ``margin_s`` after the
    last such row; None without command columns."""
    cmd = [c for c in history.columns if c.endswith("_cmd_deg")]
    if not cmd:
        return None
    t = history["time_s"].to_numpy(dtype=float)
    vals = history[cmd].to_numpy(dtype=float)
    flag = np.r_[False, np.any(np.abs(np.diff(vals, axis=0)) > 0, axis=1)]
    if baseline is not None and all(c in baseline for c in cmd):
        base = baseline[cmd].to_numpy(dtype=float)[: len(vals)]
        flag[: len(base)] |= np.any(np.abs(vals[: len(base)] - base) > 0, axis=1)
    rows = np.flatnonzero(flag)
    if rows.size == 0:
        return []
    groups = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)
    return [(float(t[max(g[0] - 1, 0)]), float(t[g[-1]]) + margin_s) for g in groups]


def free_segments(time_s, beta_free, *, history=None, segments=None, baseline=None):
    """(segments, forced_spans): the free-response stretches [(t0, t1), ...] [s] and the spans
    that are forced (a command change or a kick).

    ``segments`` given: those, and no forced spans.  Else with recorded command columns in
    ``history`` (``*_cmd_deg``, :func:`hsv_jsbsim.jsbsim.simulation.run_script`'s
    ``record_properties``): a segment starts two recorded rows after the last change of any
    command (or the last row where a command differs from the ``baseline``'s) and ends at the
    next one.  Else kicks are detected as rises of the block envelope
    of |beta_free| by more than :data:`KICK_RISE_DECADES` within one :data:`KICK_BLOCK_S` block;
    a segment runs from one kick's envelope peak to the next kick.
    """
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(beta_free, dtype=float)
    if segments is not None:
        segs = []
        for s in segments:
            t0, t1 = (float(x) for x in s)
            if not t1 > t0:
                raise InputError(f"segment {s!r} must be (t0, t1) with t1 > t0")
            segs.append((t0, t1))
        return segs, []
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    spans = _command_spans(history, 2.0 * dt, baseline) if history is not None else None
    if spans is None:
        tb, env = _block_envelope(t, y, KICK_BLOCK_S)
        with np.errstate(invalid="ignore"):
            rise = np.diff(env, prepend=-np.inf)  # -inf - -inf (zero blocks): NaN, no kick
        kicks = np.flatnonzero((rise > KICK_RISE_DECADES) & np.isfinite(env))
        spans = []
        for j, i in enumerate(kicks):
            end = kicks[j + 1] if j + 1 < len(kicks) else env.size
            peak = i + int(np.argmax(env[i:end]))
            t_start = tb[i - 1] if i > 0 else tb[0]
            t_peak = tb[peak + 1] if peak + 1 < tb.size else t[-1]
            spans.append((float(t_start), float(t_peak)))
    segs = []
    edges = [t[0], *[x for s in spans for x in s], t[-1]]
    for a, b in zip(edges[0::2], edges[1::2], strict=False):
        if b - a > 8 * dt:
            segs.append((float(a), float(b)))
    return segs, spans


# ------------------------------------------------------------------------------ windows
def _estimate(t, y, freq_hz, window_s=None):
    """estimate_growth with the state-norm fallback of a too-short periodic window; (est, note)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GrowthWarning)
        try:
            return estimate_growth(t, y, freq_hz=freq_hz, window_s=window_s), ""
        except InputError as exc:
            if freq_hz is None:
                raise
            return estimate_growth(t, y, freq_hz=None, window_s=window_s), f"state-norm fit: {exc}"


def _floor_cut(t, y, floor=None):
    """(end [s], floor level [log10 of y] or None) of a free decay before its floor.

    A segment that ends in a decay more than :data:`FLOOR_DECADES` below its peak, with its
    lowest block envelope (:data:`KICK_BLOCK_S` blocks) over its last second within one decade
    of its lowest level after the peak (it did not grow back), ends where the envelope first
    comes within :data:`~hsv_jsbsim.stability.growth.FLOOR_MARGIN_DECADES` of that last-second
    level: the floor of the difference to the baseline (the kick's small permanent change of
    the longitudinal state, about 1e-9 deg on the default vehicle, below which
    beta - beta_baseline is no longer the lateral mode); also one that drops less than that but
    flattens at its end (:func:`_flattens`).  A clean decay loses its last two decades, never more.
    With ``floor`` (the run's floor level, log10) instead: where the
    envelope, after its peak, first comes within the margin of that level.
    """
    tb, env = _block_envelope(t, y, KICK_BLOCK_S)
    if floor is not None:
        fin = np.isfinite(env)
        if not fin.any():
            return float(t[-1]), None
        i_peak = int(np.argmax(np.where(fin, env, -np.inf)))
        low = np.flatnonzero((np.arange(env.size) >= i_peak) & fin & ~(env > floor + FLOOR_MARGIN_DECADES))
        return (float(tb[low[0]]) if low.size else float(t[-1])), None
    fin = np.isfinite(env)
    if fin.sum() < 4:
        return float(t[-1]), None
    i_peak = int(np.argmax(np.where(fin, env, -np.inf)))
    top = float(env[i_peak])
    tail = env[(tb >= t[-1] - 1.0) & fin]
    level = float(np.min(tail)) if tail.size else float(env[fin][-1])
    after = (np.arange(env.size) >= i_peak) & fin
    lowest = float(np.min(env[after]))
    if level - lowest > 1.0 or (top - level <= FLOOR_DECADES and not _flattens(tb[after], env[after])):
        return float(t[-1]), None
    below = np.flatnonzero(after & ~(env > level + FLOOR_MARGIN_DECADES))
    return (float(tb[below[0]]) if below.size else float(t[-1])), level


def _flattens(tb, env):
    """Whether a decay's block envelope ``env`` (log10, at ``tb`` [s], from its peak on) drops by
    more than :data:`PLATEAU_MIN_DROP_DECADES` and then flattens: the slope of its last quarter
    is below :data:`PLATEAU_SLOPE_RATIO` of that of its first quarter (least squares).  A floor
    reached after less than :data:`FLOOR_DECADES` of decay (a segment that starts late); a clean
    exponential keeps its slope, a growth has no drop."""
    n = env.size
    if n < 8 or float(env[0] - np.min(env)) <= PLATEAU_MIN_DROP_DECADES:
        return False
    q = max(n // 4, 2)
    head = np.polyfit(tb[:q], env[:q], 1)[0]
    tail = np.polyfit(tb[-q:], env[-q:], 1)[0]
    return bool(head < 0 and abs(tail) < PLATEAU_SLOPE_RATIO * abs(head))


def _fit_freq(pred, freq_hz, t0, t1):
    """(freq_hz or None, note): the one-period map fits an oscillation; where the frozen
    least-stable mode is real over the segment (an overdamped decay, beta and beta' collinear)
    its 2-D map is ill-posed and the state-norm fit is used, and the note says so."""
    if freq_hz is None or "lambda_slow_im_rad_s" not in pred:
        return freq_hz, ""
    sel = (pred["time_s"] >= t0) & (pred["time_s"] <= t1)
    im = pred.loc[sel, "lambda_slow_im_rad_s"].to_numpy(dtype=float)
    if im.size and np.all(np.isfinite(im)) and np.median(im) == 0.0:
        return None, "state-norm fit: the frozen least-stable mode is real (no oscillation for the one-period map)"
    return freq_hz, ""


def _log_norm(t, y):
    """log10 of the state norm sqrt(y^2 + (c y')^2), c = rms y / rms y' (the state-norm fit's)."""
    dy = CubicSpline(t, y)(t, 1)
    rms_y, rms_dy = np.sqrt(np.mean(y**2)), np.sqrt(np.mean(dy**2))
    c = rms_y / rms_dy if rms_dy > 0 else 0.0
    with np.errstate(divide="ignore"):
        return np.log10(np.sqrt(y**2 + (c * dy) ** 2))


def _cycle_s(pred, freq_hz, t0, t1):
    """The averaging span [s] at a window's ends: the longest of one forcing period and one cycle
    of the least-stable mode when it oscillates (both ripple the state norm), at least
    :data:`KICK_BLOCK_S`."""
    h = KICK_BLOCK_S
    if freq_hz:
        h = max(h, 1.0 / float(freq_hz))
    if "lambda_slow_im_rad_s" in pred:
        sel = (pred["time_s"] >= t0) & (pred["time_s"] <= t1)
        im = pred.loc[sel, "lambda_slow_im_rad_s"].to_numpy(dtype=float)
        im = im[np.isfinite(im) & (im > 0)]
        if im.size:
            h = max(h, 2.0 * np.pi / float(np.median(im)))
    return h


def _window_length(pred, freq_hz, t0, t1, window_s):
    """The sliding window length W [s]: ``window_s``, else max(10 forcing periods, 10 cycles of
    the least-stable mode when it oscillates, 1 s) (:data:`~hsv_jsbsim.stability.growth.MIN_PERIODS_RELIABLE`
    periods; ``freq_hz`` None where the state-norm fit is used)."""
    if window_s is not None:
        return float(window_s)
    w = 1.0
    if freq_hz:
        w = max(w, 10.0 / float(freq_hz))
    sel = (pred["time_s"] >= t0) & (pred["time_s"] <= t1)
    if "lambda_slow_im_rad_s" in pred:
        im = pred.loc[sel, "lambda_slow_im_rad_s"].to_numpy(dtype=float)
        im = im[np.isfinite(im) & (im > 0)]
        if im.size:
            w = max(w, 10.0 * 2.0 * np.pi / float(np.median(im)))
    return w


def compare_along(
    time_s,
    beta_free,
    predictions,
    *,
    freq_hz=None,
    segments,
    forced_spans=(),
    window_s=None,
    slow_eps=SLOW_EPS,
    k_rel_tol=K_REL_TOL,
    surfaces_at_stop=None,
    departed=False,
    k_column="k_forced_log10_per_s",
    settle=True,
    adiabatic_tol=None,
    log_amp=None,
):
    """(windows, summary): the measured k of the free response ``beta_free`` (any unit) at
    ``time_s`` [s] in windows of the free ``segments``, beside the frozen-time ``predictions``
    (a frame with ``time_s``, ``k_column`` [log10/s], ``eps_adiabatic``, ``delta_period``,
    optionally ``mechanism`` and ``dutch_roll_freq_hz``).

    With ``settle`` (and a ``mode_gap_per_s`` column) each segment starts ln(1/:data:`SETTLE_RATIO`)
    / gap later, when the other modes of the frozen model have died out to :data:`SETTLE_RATIO`
    of the least-stable one (at most half the segment); a decay is cut before its floor
    (:func:`_floor_cut`: its own, and the run's, the median of the segments' floors), a
    saturated growth below its plateau, and a segment left shorter than :data:`MIN_SEGMENT_S`
    is reported unfitted.  Per segment three kinds of window,
    each fitted by :func:`~hsv_jsbsim.stability.growth.estimate_growth` (the state-norm fit where
    the frozen least-stable mode is real, :func:`_fit_freq`): ``"segment"``, the whole trimmed
    segment (its amplification is the one summed over the run); ``"auto"``, the estimator's own
    window inside it; and when the segment is at least 2 W long, ``"sliding"`` windows of
    length W (``window_s`` or max(10/f, 10 cycles of the least-stable mode, 1 s)) with 50 %
    overlap.
    Window columns: ``window_id, kind, segment, t0_s, t1_s, k_jsbsim, ci_lo, ci_hi, verdict,
    method, too_short, k_pred_window, k_pred_min, k_pred_max, amp_pred_decades,
    amp_meas_decades, eps_max, delta_max, slow, forced, agree, mechanism, mechanism_run,
    status, reason``.  ``summary``: the integrated amplification summed over the ``"segment"``
    windows (the whole free response, each stretch once; ``amp_agree`` within
    :data:`AMP_TOL_DECADES`), with the first-order adiabatic correction (``*_adiabatic_*``) and
    over the slowly varying segments only (``amp_slow_*``); per segment, the largest difference
    and how many segments agree within :data:`AMP_TOL_DECADES`; and the window counts.

    ``log_amp``: log10 of the least-stable mode's amplitude at ``time_s``
    (:func:`slow_mode_amplitude`): the measured amplification is its change (and
    ``amp_meas_beta_decades`` that of the sideslip state norm); None: the sideslip state norm's.
    """
    adiabatic_tol = 0.5 * k_rel_tol if adiabatic_tol is None else float(adiabatic_tol)
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(beta_free, dtype=float)
    pt = predictions["time_s"].to_numpy(dtype=float)
    kp = predictions[k_column].to_numpy(dtype=float)
    eps = predictions["eps_adiabatic"].to_numpy(dtype=float)
    dper = predictions["delta_period"].to_numpy(dtype=float)
    kc = (
        predictions["k_adiabatic_corr_log10_per_s"].to_numpy(dtype=float)
        if "k_adiabatic_corr_log10_per_s" in predictions
        else None
    )
    mech_i = predictions["mechanism"].to_numpy(dtype=object) if "mechanism" in predictions else None
    stop = None if surfaces_at_stop is None else np.asarray(surfaces_at_stop, dtype=float)
    rows = []

    def judge(kind, seg, t0, t1, est, note, h):
        kw, kmin, kmax = window_prediction(pt, kp, t0, t1)
        inside = (pt >= t0) & (pt <= t1)
        e_max = float(np.nanmax(eps[inside])) if np.any(inside & np.isfinite(eps)) else math.nan
        d_max = float(np.nanmax(dper[inside])) if np.any(inside & np.isfinite(dper)) else math.nan
        c1 = not (e_max > slow_eps)
        c2 = not (d_max > slow_eps)
        c3 = bool(np.isfinite(kw) and (kmax - kmin) <= k_rel_tol * abs(kw))
        if kc is not None:
            cw = window_prediction(pt, np.nan_to_num(kc, nan=0.0), t0, t1)[0]
        else:
            cw = math.nan
        c4 = not (abs(cw) > adiabatic_tol * abs(kw))
        slow = bool(c1 and c2 and c3 and c4 and np.isfinite(kw))
        forced = any(a < t1 and b > t0 for a, b in forced_spans)
        sel = (t >= t0) & (t <= t1)
        ln_beta = _log_norm(t[sel], y[sel])
        ln = ln_beta if log_amp is None else np.asarray(log_amp, dtype=float)[sel]
        ts = t[sel]
        h = min(h, 0.25 * (t1 - t0))
        a0 = float(np.mean(ln[ts <= t0 + h]))
        a1 = float(np.mean(ln[ts >= t1 - h]))
        amp_meas = a1 - a0
        amp_meas_beta = float(np.mean(ln_beta[ts >= t1 - h])) - float(np.mean(ln_beta[ts <= t0 + h]))
        amp_pred = _integral(pt, kp, t0 + 0.5 * h, t1 - 0.5 * h)
        amp_ad = amp_pred + (
            _integral(pt, np.nan_to_num(kc, nan=0.0), t0 + 0.5 * h, t1 - 0.5 * h) if kc is not None else 0.0
        )
        k = float(est.k_log10_per_s) if est is not None else math.nan
        lo, hi = (float(x) for x in est.k_ci_log10_per_s) if est is not None else (math.nan, math.nan)
        half = 0.5 * (hi - lo) if np.isfinite(lo) and np.isfinite(hi) else 0.0
        agree = bool(np.isfinite(k) and np.isfinite(kw) and abs(k - kw) <= max(k_rel_tol * abs(kw), half))
        if mech_i is not None and np.any(inside):
            vals, counts = np.unique(mech_i[inside].astype(str), return_counts=True)
            mech = str(vals[np.argmax(counts)])
        else:
            mech = ""
        share = float(np.mean(stop[sel] > 0)) if stop is not None and np.all(np.isfinite(stop[sel])) else 0.0
        at_end = bool(departed and t1 >= t[-1] - 1e-9)
        mrun = run_mechanism(mech, departed=at_end, saturated_share=share) if mech else ""
        why = []
        if not c1:
            why.append(f"eps_adiabatic {e_max:.3g} > {slow_eps:g}")
        if not c2:
            why.append(f"delta_period {d_max:.3g} > {slow_eps:g}")
        if not c4:
            why.append(f"adiabatic correction {cw:+.3f} beyond {100 * adiabatic_tol:g} % of {kw:+.3f}")
        if np.isfinite(kw) and not c3:
            why.append(f"frozen k ranges {kmin:+.3f}..{kmax:+.3f} (more than {100 * k_rel_tol:g} % of {kw:+.3f})")
        if est is None:
            status = "no fit"
        elif forced:
            status = "forced (a command change or kick in the window): not judged"
        elif not np.isfinite(kw):
            status = "no prediction (outside the model's envelope)"
        elif not slow:
            status = "slow variation fails: " + "; ".join(why) + ("; k agrees" if agree else "; k differs")
        else:
            status = "agree" if agree else "disagree"
        rows.append(
            {
                "kind": kind,
                "segment": seg,
                "t0_s": float(t0),
                "t1_s": float(t1),
                "k_jsbsim": k,
                "ci_lo": lo,
                "ci_hi": hi,
                "verdict": est.verdict if est is not None else "undetermined",
                "method": est.method if est is not None else "",
                "too_short": bool(est.too_short) if est is not None else True,
                "k_pred_window": kw,
                "k_pred_min": kmin,
                "k_pred_max": kmax,
                "k_adiabatic_corr": cw,
                "amp_pred_decades": amp_pred,
                "amp_pred_adiabatic_decades": amp_ad,
                "amp_meas_decades": amp_meas,
                "amp_meas_beta_decades": amp_meas_beta,
                "eps_max": e_max,
                "delta_max": d_max,
                "slow": slow,
                "forced": bool(forced),
                "agree": agree,
                "mechanism": mech,
                "mechanism_run": mrun,
                "status": status,
                "reason": "; ".join(x for x in (note, est.reason if est is not None else "") if x),
            }
        )

    gap_i = predictions["mode_gap_per_s"].to_numpy(dtype=float) if "mode_gap_per_s" in predictions else None
    trimmed, floors = [], []
    for i, (s0, s1) in enumerate(segments):
        if gap_i is not None and settle:
            g = float(np.interp(s0, pt, gap_i))
            if np.isfinite(g) and g > 0:
                s0 = min(s0 + math.log(1.0 / SETTLE_RATIO) / g, 0.5 * (s0 + s1))
        sel = (t >= s0) & (t <= s1)
        if np.count_nonzero(sel) < 8 or not np.any(y[sel] != 0):
            continue
        s1_cut, low = _floor_cut(t[sel], y[sel])
        if low is not None:
            floors.append(low)
        trimmed.append((i, s0, min(s1, s1_cut)))
    # the run's floor: the median level at which its decays flatten (one floor for the run: the
    # kicks' permanent change of the longitudinal state is about the same each time)
    floor = float(np.median(floors)) if floors else None
    for i, s0, s1 in trimmed:
        sel = (t >= s0) & (t <= s1)
        if floor is not None and np.count_nonzero(sel) >= 8:
            s1 = min(s1, _floor_cut(t[sel], y[sel], floor)[0])
            sel = (t >= s0) & (t <= s1)
        ts, ys = t[sel], y[sel]
        if ts.size < 8 or s1 - s0 < MIN_SEGMENT_S:
            why = f"{s1 - s0:.3g} s of free response above the floor" + (
                f" (10^{floor:.1f} + {FLOOR_MARGIN_DECADES:g} decades)" if floor is not None else ""
            )
            rows.append(_failed_row("segment", i, s0, max(s1, s0 + 1e-9), f"{why}: shorter than {MIN_SEGMENT_S:g} s"))
            continue
        f_fit, note0 = _fit_freq(predictions, freq_hz, s0, s1)
        try:
            est, note = _estimate(ts, ys, f_fit)
            note = "; ".join(x for x in (note0, note) if x)
        except InputError as exc:
            rows.append(_failed_row("auto", i, s0, s1, str(exc)))
            continue
        if est.saturated:  # a growth that stopped on a plateau: the segment ends below it
            s1 = float(est.window_s[1])
            sel = (t >= s0) & (t <= s1)
            ts, ys = t[sel], y[sel]
        h = _cycle_s(predictions, freq_hz, s0, s1)
        try:
            e_seg, note_seg = _estimate(ts, ys, f_fit, window_s=(s0, s1))
            judge("segment", i, s0, s1, e_seg, "; ".join(x for x in (note0, note_seg) if x), h)
        except InputError as exc:
            rows.append(_failed_row("segment", i, s0, s1, str(exc)))
        w0, w1 = (float(x) for x in est.window_s)
        judge("auto", i, w0, w1, est, note, _cycle_s(predictions, freq_hz, w0, w1))
        W = min(_window_length(predictions, f_fit, s0, s1, window_s), s1 - s0)
        if s1 - s0 >= 2.0 * W:
            n = int(np.floor((s1 - s0 - W) / (0.5 * W) + 1e-9)) + 1
            for j in range(n):
                a = s0 + 0.5 * W * j
                try:
                    e2, note2 = _estimate(ts, ys, f_fit, window_s=(a, a + W))
                    note2 = "; ".join(x for x in (note0, note2) if x)
                except InputError as exc:
                    rows.append(_failed_row("sliding", i, a, a + W, str(exc)))
                    continue
                judge("sliding", i, a, a + W, e2, note2, min(h, 0.25 * W))
    windows = pd.DataFrame(rows, columns=_WINDOW_COLUMNS[1:])
    if not rows:  # no free segment (e.g. the run ends before its first kick): typed empty columns
        windows = windows.astype({c: type(v) for c, v in _failed_row("segment", 0, 0.0, 0.0, "").items()})
    windows.insert(0, "window_id", np.arange(len(windows)))
    auto = windows[(windows["kind"] == "segment") & np.isfinite(windows["amp_meas_decades"])]
    judged = windows[~windows["forced"] & np.isfinite(windows["k_jsbsim"]) & np.isfinite(windows["k_pred_window"])]
    pred_sum = float(auto["amp_pred_decades"].sum())
    meas_sum = float(auto["amp_meas_decades"].sum())
    ad_sum = float(auto["amp_pred_adiabatic_decades"].sum())
    slow_seg = auto[auto["slow"]]
    summary = {
        "amp_pred_adiabatic_decades": ad_sum,
        "amp_diff_adiabatic_decades": meas_sum - ad_sum,
        "amp_slow_pred_decades": float(slow_seg["amp_pred_decades"].sum()),
        "amp_slow_meas_decades": float(slow_seg["amp_meas_decades"].sum()),
        "amp_slow_diff_decades": float((slow_seg["amp_meas_decades"] - slow_seg["amp_pred_decades"]).sum()),
        "n_slow_segments": int(len(slow_seg)),
        "amp_pred_decades": pred_sum,
        "amp_meas_decades": meas_sum,
        "amp_diff_decades": meas_sum - pred_sum,
        "amp_agree": bool(len(auto) and abs(meas_sum - pred_sum) <= AMP_TOL_DECADES),
        "n_segments_amp_agree": int(
            (np.abs(auto["amp_meas_decades"] - auto["amp_pred_decades"]) <= AMP_TOL_DECADES).sum()
        ),
        "amp_max_segment_diff_decades": float(
            np.max(np.abs(auto["amp_meas_decades"] - auto["amp_pred_decades"])) if len(auto) else math.nan
        ),
        "amp_adiabatic_agree": bool(len(auto) and abs(meas_sum - ad_sum) <= AMP_TOL_DECADES),
        "amp_max_segment_diff_adiabatic_decades": float(
            np.max(np.abs(auto["amp_meas_decades"] - auto["amp_pred_adiabatic_decades"])) if len(auto) else math.nan
        ),
        "amp_slow_agree": bool(
            len(slow_seg)
            and abs(float((slow_seg["amp_meas_decades"] - slow_seg["amp_pred_decades"]).sum())) <= AMP_TOL_DECADES
        ),
        "amp_slow_max_segment_diff_decades": float(
            np.max(np.abs(slow_seg["amp_meas_decades"] - slow_seg["amp_pred_decades"])) if len(slow_seg) else math.nan
        ),
        "amp_tol_decades": AMP_TOL_DECADES,
        "amp_span_s": float((auto["t1_s"] - auto["t0_s"]).sum()),
        "n_windows": int(len(windows)),
        "n_segments": int(len(auto)),
        "n_judged": int(len(judged)),
        "n_slow": int(judged["slow"].sum()),
        "n_slow_agree": int((judged["slow"] & judged["agree"]).sum()),
        "n_not_slow": int((~judged["slow"]).sum()),
        "n_forced": int(windows["forced"].sum()),
    }
    return windows, summary


_WINDOW_COLUMNS = (
    "window_id",
    "kind",
    "segment",
    "t0_s",
    "t1_s",
    "k_jsbsim",
    "ci_lo",
    "ci_hi",
    "verdict",
    "method",
    "too_short",
    "k_pred_window",
    "k_pred_min",
    "k_pred_max",
    "k_adiabatic_corr",
    "amp_pred_decades",
    "amp_pred_adiabatic_decades",
    "amp_meas_decades",
    "amp_meas_beta_decades",
    "eps_max",
    "delta_max",
    "slow",
    "forced",
    "agree",
    "mechanism",
    "mechanism_run",
    "status",
    "reason",
)


def _failed_row(kind, seg, t0, t1, reason):
    nan = math.nan
    return {
        "kind": kind,
        "segment": seg,
        "t0_s": float(t0),
        "t1_s": float(t1),
        "k_jsbsim": nan,
        "ci_lo": nan,
        "ci_hi": nan,
        "verdict": "undetermined",
        "method": "",
        "too_short": True,
        "k_pred_window": nan,
        "k_pred_min": nan,
        "k_pred_max": nan,
        "k_adiabatic_corr": nan,
        "amp_pred_decades": nan,
        "amp_pred_adiabatic_decades": nan,
        "amp_meas_decades": nan,
        "amp_meas_beta_decades": nan,
        "eps_max": nan,
        "delta_max": nan,
        "slow": False,
        "forced": False,
        "agree": False,
        "mechanism": "",
        "mechanism_run": "",
        "status": "no fit",
        "reason": reason,
    }


# ------------------------------------------------------------------------------ instants
def _instants(history, sample_s):
    """Bin means over blocks of ``sample_s`` [s] of the condition columns: the instants."""
    t = history["time_s"].to_numpy(dtype=float)
    idx = np.floor((t - t[0]) / sample_s + 1e-9).astype(int)
    cnt = np.bincount(idx)
    keep = cnt > 0
    out = {"time_s": (np.bincount(idx, t) / np.maximum(cnt, 1))[keep]}
    for c in _INSTANT_COLUMNS:
        if c in history:
            v = history[c].to_numpy(dtype=float)
            out["elevator_deg" if c == "elevator_pos_deg" else c] = (np.bincount(idx, v) / np.maximum(cnt, 1))[keep]
    frame = pd.DataFrame(out)
    if "elevator_deg" not in frame:
        frame["elevator_deg"] = 0.0
    frame["elevator_deg"] = frame["elevator_deg"].fillna(0.0)
    return frame


def _cumulative(pred, t, y, windows, freq_hz, sample_s, log_amp=None):
    """Per instant: the segment window holding it (``window_id``, -1 if none), the cumulative
    predicted and measured amplification [decades] over the segment windows up to it, and the
    frozen-time envelope log10 |beta_free| [deg]: the largest |beta_free| over the window's first
    instant plus int k dt from there (NaN outside the segment windows)."""
    pt = pred["time_s"].to_numpy(dtype=float)
    kp = pred["k_forced_log10_per_s"].to_numpy(dtype=float)
    ka = (
        np.where(np.isfinite(pred["k_adiabatic_log10_per_s"]), pred["k_adiabatic_log10_per_s"], kp)
        if "k_adiabatic_log10_per_s" in pred
        else kp
    )
    wid = np.full(pt.size, -1)
    cum_p = np.full(pt.size, np.nan)
    cum_pa = np.full(pt.size, np.nan)
    cum_m = np.full(pt.size, np.nan)
    env_p = np.full(pt.size, np.nan)
    base_p = base_m = base_pa = 0.0
    last_t1 = -np.inf
    auto = windows[(windows["kind"] == "segment") & np.isfinite(windows["amp_meas_decades"])].sort_values("t0_s")
    for _, w in auto.iterrows():
        t0, t1 = w["t0_s"], w["t1_s"]
        inside = (pt >= t0) & (pt <= t1)
        gap = (pt < t0) & (pt > last_t1)
        if np.isfinite(last_t1):
            cum_p[gap], cum_m[gap], cum_pa[gap] = base_p, base_m, base_pa
        wid[inside] = int(w["window_id"])
        h = min(_cycle_s(pred, freq_hz, t0, t1), 0.25 * (t1 - t0))
        sel = (t >= t0) & (t <= t1)
        ts = t[sel]
        ln = _log_norm(ts, y[sel]) if log_amp is None else np.asarray(log_amp, dtype=float)[sel]
        a0 = float(np.mean(ln[ts <= t0 + h]))
        lo, hi = t0 + 0.5 * h, t1 - 0.5 * h  # the span of the averaged end points
        for j in np.flatnonzero(inside):
            tj = min(max(pt[j], lo), hi)
            m = np.abs(ts - tj) <= 0.5 * h
            cum_m[j] = base_m + (float(np.mean(ln[m])) - a0 if np.any(m) else np.nan)
            cum_p[j] = base_p + _integral(pt, kp, lo, tj)
            cum_pa[j] = base_pa + _integral(pt, ka, lo, tj)
            # the frozen-time envelope from the window's first instant: of the slow mode's
            # amplitude [deg of sideslip] when it is measured, else of beta_free
            j0 = int(np.flatnonzero(inside)[0])
            near0 = (t >= pt[j0] - 0.5 * sample_s) & (t < pt[j0] + 0.5 * sample_s)
            start = (
                np.log10(np.max(np.abs(y[near0])))
                if log_amp is None
                else float(np.max(np.asarray(log_amp)[near0])) + math.log10(180.0 / math.pi)
            )
            env_p[j] = start + _integral(pt, kp, pt[j0], pt[j])
        base_p += float(w["amp_pred_decades"])
        base_pa += float(w["amp_pred_adiabatic_decades"])
        base_m += float(w["amp_meas_decades"])
        last_t1 = t1
    if np.isfinite(last_t1):
        after = pt > last_t1
        cum_p[after], cum_m[after], cum_pa[after] = base_p, base_m, base_pa
    return wid, cum_p, cum_m, env_p, cum_pa


# ------------------------------------------------------------------------------ entry point
def _vehicle_for(history, vehicle):
    if vehicle is not None:
        return load_vehicle(vehicle) if isinstance(vehicle, (str, bytes)) or hasattr(vehicle, "__fspath__") else vehicle
    name = str(history.attrs.get("aircraft") or "")
    base = name[: -len("_paper")] if name.endswith("_paper") else name
    if base not in available_vehicles():
        raise InputError(
            f"the history's aircraft {name!r} is no known vehicle: pass vehicle= (a Vehicle, name or file)"
        )
    return load_vehicle(base)


def _subtract_baseline(history, baseline):
    """(n, beta - beta_baseline over the first n rows): the rows where both are on one time grid
    (the last row of a run that stopped is recorded off the grid, so one row may be dropped)."""
    t = history["time_s"].to_numpy(dtype=float)
    tb = baseline["time_s"].to_numpy(dtype=float)
    m = min(t.size, tb.size)
    same = np.abs(t[:m] - tb[:m]) <= 1e-9
    n = m if same.all() else int(np.argmin(same))
    if n < 8 or n < m - 1:
        raise InputError(
            "the baseline must be recorded on the run's time grid (the same script without its kicks, the same "
            f"dt and record_every): the times differ from row {n} (t = {t[n]:g} s against {tb[n]:g} s)"
        )
    return n, history["beta_deg"].to_numpy(dtype=float)[:n] - baseline["beta_deg"].to_numpy(dtype=float)[:n]


def stability_along(
    history,
    vehicle=None,
    fluctuation="attrs",
    *,
    baseline=None,
    sample_s=0.1,
    segments=None,
    window_s=None,
    tau_s=None,
    slow_eps=SLOW_EPS,
    k_rel_tol=K_REL_TOL,
    injection_alpha_deg="attrs",
    adiabatic_tol=None,
) -> pd.DataFrame:
    """Frozen-time stability predictions along a run beside the growth measured in windows.

    Parameters
    ----------
    history : DataFrame
        A run's time history (:data:`hsv_jsbsim.jsbsim.history.COLUMNS`, optionally command
        columns ``*_cmd_deg``) with its attrs.
    vehicle : Vehicle, name or file, optional
        Default: the vehicle of ``attrs["aircraft"]`` (without ``_paper``).
    fluctuation : dict or None
        Default ``attrs["fluctuation"]``; None: no fluctuation.
    baseline : DataFrame, optional
        The same script without its kicks, on the same time grid: the free response is
        beta - beta_baseline, and the frozen models are taken at the baseline's condition (the
        unperturbed flight) (exact by superposition while the motion is linear, the
        parametric moment included; it removes the drifting offsets of a glide or a steady bank).
        Without it beta is used as it is, and ``attrs["notes"]`` says so.
    sample_s : float
        Spacing [s] of the prediction instants (bin means of the condition over each span).
    segments : [(t0, t1), ...], optional
        The free segments [s]; default from the command columns or the kicks (:func:`free_segments`).
    window_s : float, optional
        Length [s] of the sliding windows (default max(10/f, 10 cycles of the least-stable mode, 1 s);
        10/f only where the one-period map is fitted).
    tau_s : float, optional
        Broadband correlation time [s]; default ``attrs["tau_s"]`` (the run draws one tau at its start).
    slow_eps, k_rel_tol, adiabatic_tol : float
        Thresholds of the slow-variation criterion and of the agreement (module docstring;
        ``adiabatic_tol`` defaults to half of ``k_rel_tol``).
    injection_alpha_deg : float, None or "attrs"
        The alpha [deg] at which the run's injection evaluates N_betaf, L_betaf; None: each
        instant's own alpha (the injection of :func:`~hsv_jsbsim.jsbsim.simulation.run_script`
        follows the angle of attack).  "attrs" (default): ``attrs["injection_alpha_deg"]`` when
        the run recorded one, the history's first alpha when ``attrs["injection_follows_alpha"]``
        is False (a run of an injection frozen at its start alpha), else None.

    Returns
    -------
    DataFrame over the instants: the columns of :func:`frozen_predictions` plus ``window_id``
    (the segment window holding the instant, -1 if none), ``amp_pred_cum_decades``,
    ``amp_meas_cum_decades`` (cumulative over the segment windows), ``log10_beta_free_deg``
    (log10 of the largest |beta_free| [deg] over the instant's span), ``log10_beta_pred_deg`` (the
    frozen-time envelope: that at a segment window's first instant plus int k dt), ``beta_deg`` (the mean
    beta over it).  ``attrs``: ``windows`` (the window table of :func:`compare_along`, as a list of
    records), ``summary``, ``criteria``, ``vehicle``, ``fluctuation``, ``tau_s``,
    ``injection_alpha_deg``, ``notes``.  :func:`hsv_jsbsim.jsbsim.history.save_history` writes it.
    """
    if not isinstance(history, pd.DataFrame) or not {"time_s", "beta_deg"} <= set(history.columns):
        raise InputError("history must be a run's time history (a DataFrame with time_s and beta_deg)")
    if len(history) < 8:
        raise InputError(f"the history holds {len(history)} rows: at least 8 are needed")
    sample_s = float(sample_s)
    if not (math.isfinite(sample_s) and sample_s > 0):
        raise InputError(f"sample_s must be a positive time step [s], got {sample_s!r}")
    for name, v in (("slow_eps", slow_eps), ("k_rel_tol", k_rel_tol)):
        if not (math.isfinite(float(v)) and float(v) > 0):
            raise InputError(f"{name} must be positive, got {v!r}")
    if window_s is not None and not (math.isfinite(float(window_s)) and float(window_s) > 0):
        raise InputError(f"window_s must be a positive length [s], got {window_s!r}")
    attrs = dict(history.attrs)
    v = _vehicle_for(history, vehicle)
    fl = attrs.get("fluctuation") if isinstance(fluctuation, str) and fluctuation == "attrs" else fluctuation
    spec = FluctuationSpec.from_dict(fl) if fl else None
    tau = tau_s if tau_s is not None else attrs.get("tau_s")
    if spec is not None and spec.model == "broadband" and spec.tau_s is not None:
        tau = spec.tau_s if tau_s is None else tau_s
    notes = []
    if baseline is not None:
        n, y = _subtract_baseline(history, baseline)
        hist = history.iloc[:n]
        notes.append("free response: beta - beta of the no-kick baseline")
    else:
        hist = history
        y = history["beta_deg"].to_numpy(dtype=float)
        notes.append("no baseline: beta as it is (its floor is the run's own offsets and drifts)")
    t = hist["time_s"].to_numpy(dtype=float)
    if isinstance(injection_alpha_deg, str) and injection_alpha_deg == "attrs":
        if attrs.get("injection_alpha_deg") is not None:
            inj_alpha = float(attrs["injection_alpha_deg"])
        elif attrs.get("injection_follows_alpha") is False:
            inj_alpha = float(hist["alpha_deg"].iloc[0])
        else:  # the runs' injection follows the angle of attack (CoefficientSchedule, since 0.2)
            inj_alpha = None
    else:
        inj_alpha = None if injection_alpha_deg is None else float(injection_alpha_deg)
    notes.append(
        "A1 at each instant's alpha"
        if inj_alpha is None
        else f"A1 (N_betaf, L_betaf) at the injection's alpha {inj_alpha:.4g} deg"
    )
    # the linearisation point: the unperturbed flight (the baseline's condition, so that the kick's
    # own coupling into alpha and the elevator does not move the frozen model)
    inst = _instants(baseline.iloc[: len(hist)] if baseline is not None else hist, sample_s)
    pred = frozen_predictions(v, inst, spec, tau, inj_alpha)
    freq = spec.periodic_freq_hz if spec is not None else None
    segs, spans = free_segments(t, y, history=hist, segments=segments, baseline=baseline)
    stop = hist["surfaces_at_stop"].to_numpy(dtype=float) if "surfaces_at_stop" in hist else None
    log_amp = None
    if all(c in hist for c, _ in _STATE_COLUMNS) and (
        baseline is None or all(c in baseline for c, _ in _STATE_COLUMNS)
    ):
        # the measured amplification is that of the least-stable mode, w_s . x of the free state
        x = np.stack([hist[c].to_numpy(dtype=float) * f for c, f in _STATE_COLUMNS], axis=1)
        if baseline is not None:
            x = x - np.stack([baseline[c].to_numpy(dtype=float)[: len(hist)] * f for c, f in _STATE_COLUMNS], axis=1)
        with np.errstate(divide="ignore"):
            log_amp = np.log10(slow_mode_amplitude(t, x, pred))
        notes.append("measured amplification: the least-stable mode's amplitude w_s . x of the free state")
    else:
        notes.append("measured amplification: the sideslip state norm (the history lacks p, r or phi)")
    windows, summary = compare_along(
        t,
        y,
        pred,
        freq_hz=freq,
        segments=segs,
        forced_spans=spans,
        window_s=window_s,
        slow_eps=slow_eps,
        k_rel_tol=k_rel_tol,
        adiabatic_tol=adiabatic_tol,
        surfaces_at_stop=stop,
        departed=bool(attrs.get("diverged")),
        log_amp=log_amp,
    )
    wid, cum_p, cum_m, env_p, cum_pa = _cumulative(pred, t, y, windows, freq, sample_s, log_amp)
    pred["window_id"] = wid
    pred["log10_beta_pred_deg"] = env_p
    pred["amp_pred_cum_decades"] = cum_p
    pred["amp_pred_adiabatic_cum_decades"] = cum_pa
    pred["amp_meas_cum_decades"] = cum_m
    idx = np.floor((t - t[0]) / sample_s + 1e-9).astype(int)
    keep = np.bincount(idx) > 0
    peak = np.zeros(idx.max() + 1)
    np.maximum.at(peak, idx, np.abs(y))
    with np.errstate(divide="ignore"):
        pred["log10_beta_free_deg"] = np.log10(peak[keep])
    if log_amp is not None:
        amp = np.zeros(idx.max() + 1)
        np.maximum.at(amp, idx, np.nan_to_num(10.0 ** np.asarray(log_amp), nan=0.0))
        with np.errstate(divide="ignore"):
            pred["log10_slow_amp_deg"] = np.log10(amp[keep] * (180.0 / math.pi))
    cnt = np.bincount(idx)
    pred["beta_deg"] = (np.bincount(idx, hist["beta_deg"].to_numpy(dtype=float)) / np.maximum(cnt, 1))[keep]
    if summary["n_not_slow"]:
        notes.append(
            f"{summary['n_not_slow']} judged window(s) fail the slow-variation condition: there the "
            "integrated amplification is the comparison that holds"
        )
    pred.attrs = {
        "windows": windows.to_dict(orient="records"),
        "summary": summary,
        "segments": [list(s) for s in segs],
        "forced_spans": [list(s) for s in spans],
        "criteria": {
            "slow_eps": float(slow_eps),
            "k_rel_tol": float(k_rel_tol),
            "adiabatic_tol": float(0.5 * k_rel_tol if adiabatic_tol is None else adiabatic_tol),
            "amp_tol_decades": AMP_TOL_DECADES,
            "slow": "eps_adiabatic = |dlambda_s/dt|/|lambda_s|^2 <= slow_eps and delta_period = "
            "T_f |dk/dt| ln10/|lambda_s| <= slow_eps at every instant of the window, "
            "max k - min k <= k_rel_tol |k_window|, and the first-order adiabatic correction "
            "-Re(w_s v_s')/ln10 (kernel mean over the window) <= adiabatic_tol |k_window| (WKB/adiabatic: "
            "Bender & Orszag 1978 sec. 10.1; Kato 1950; Desoer 1969, IEEE TAC 14:780)",
            "agree": "|k_jsbsim - k_window| <= max(k_rel_tol |k_window|, CI half-width)",
        },
        "vehicle": getattr(v, "name", str(v)),
        "fluctuation": fl,
        "tau_s": tau,
        "injection_alpha_deg": inj_alpha,
        "k_forced_method": str(pred["k_forced_method"].iloc[0]) if len(pred) else "",
        "sample_s": sample_s,
        "source": {k: attrs.get(k) for k in ("script", "aircraft", "dt_s", "seed") if k in attrs},
        "notes": notes,
    }
    return pred


def windows_frame(frame) -> pd.DataFrame:
    """The window table of a :func:`stability_along` frame (``attrs["windows"]``) as a DataFrame."""
    return pd.DataFrame(frame.attrs.get("windows") or [], columns=list(_WINDOW_COLUMNS))
