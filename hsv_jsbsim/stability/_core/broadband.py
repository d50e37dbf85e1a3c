"""Mathieu/Hill equation under broadband (random) parametric excitation.

    beta'' + c beta' + (a + b xi(t)) beta = 0,     xi a stationary Gaussian process, E[xi] = 0.

Spectrum objects are plain dicts (the "model" key picks the family; the variance of xi is 1 unless
"variance" is given):

* ``{"model": "ou", "tau_s": 0.05}`` -- Ornstein-Uhlenbeck (Lorentzian spectrum):
  R(tau) = var exp(-|tau| / tau_s),  Phi(w) = 2 var tau_s / (1 + w^2 tau_s^2).
* ``{"model": "band-limited-white", "f_max_hz": 50}`` -- flat spectrum for |f| < f_max:
  R(tau) = var sin(W tau) / (W tau),  Phi(w) = pi var / W for |w| < W = 2 pi f_max, else 0.

Convention: Phi is the two-sided spectral density in angular frequency,
Phi(w) = integral R(tau) exp(-i w tau) dtau, so that var = (1 / 2 pi) integral Phi(w) dw.

Two results:

* :func:`asymptotic_lyapunov` -- the small-noise top Lyapunov exponent (stochastic averaging;
  Stratonovich 1967, *Topics in the Theory of Random Noise* vol. 2; Arnold, Papanicolaou & Wihstutz
  1986, SIAM J. Appl. Math. 46, 427)::

      lambda = -c/2 + b^2 Phi(2 sqrt(a)) / (8 a)            [1/s, natural log]

  returned, like the Floquet k, in log10 per second: k = lambda / ln 10.
* :func:`lyapunov_estimate` -- Monte Carlo: the growth of the state norm of many independent
  paths, renormalised as it goes, with the standard error across paths.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import scipy.fft

from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.stability._core.floquet import _cos_sinc, chain_product_scaled

LN10 = np.log(10.0)
MODELS = ("ou", "band-limited-white")
_BATCH_ELEMENTS = 2_000_000  # floats of noise held at once (paths x steps)
_CHUNK_ELEMENTS = 400_000  # points x paths x steps of step matrices formed at once


def normalize_spectrum(spectrum):
    """Validate a spectrum dict and fill defaults; returns a new dict (see module docstring)."""
    if not isinstance(spectrum, dict) or "model" not in spectrum:
        raise InputError(f"spectrum must be a dict with a 'model' key among {MODELS}, got {spectrum!r}")
    spec = dict(spectrum)
    model = str(spec["model"]).lower().replace("_", "-")
    if model in ("lorentzian", "ornstein-uhlenbeck"):
        model = "ou"
    if model in ("blw", "band-limited", "white"):
        model = "band-limited-white"
    if model not in MODELS:
        raise InputError(f"spectrum model must be one of {MODELS}, got {spectrum['model']!r}")
    spec["model"] = model
    var = float(spec.get("variance", 1.0))
    if not np.isfinite(var) or var <= 0:
        raise InputError(f"spectrum variance must be positive and finite, got {spec.get('variance')!r}")
    spec["variance"] = var
    key = "tau_s" if model == "ou" else "f_max_hz"
    if key not in spec:
        raise InputError(f"spectrum model {model!r} needs {key!r}")
    val = float(spec[key])
    if not np.isfinite(val) or val <= 0:
        raise InputError(f"spectrum {key} must be positive and finite, got {spec[key]!r}")
    spec[key] = val
    return spec


def spectral_density(spectrum, omega_rad_s):
    """Two-sided spectral density Phi(w) = integral R(tau) e^{-i w tau} dtau [variance * s]."""
    spec = normalize_spectrum(spectrum)
    w = np.asarray(omega_rad_s, dtype=float)
    var = spec["variance"]
    if spec["model"] == "ou":
        tau = spec["tau_s"]
        return 2.0 * var * tau / (1.0 + (w * tau) ** 2)
    W = 2.0 * np.pi * spec["f_max_hz"]
    return np.where(np.abs(w) < W, np.pi * var / W, 0.0)


def autocorrelation(spectrum, tau_s):
    """Autocorrelation R(tau) = E[xi(t) xi(t + tau)] [variance]."""
    spec = normalize_spectrum(spectrum)
    tau = np.asarray(tau_s, dtype=float)
    var = spec["variance"]
    if spec["model"] == "ou":
        return var * np.exp(-np.abs(tau) / spec["tau_s"])
    W = 2.0 * np.pi * spec["f_max_hz"]
    return var * np.sinc(W * tau / np.pi)


def asymptotic_lyapunov(a, b, spectrum, damping=0.0):
    """Small-noise top Lyapunov exponent of beta'' + c beta' + (a + b xi) beta = 0 [log10/s].

    k = (-c/2 + b^2 Phi(2 sqrt(a)) / (8 a)) / ln 10, Phi the two-sided density (module docstring).
    Valid for a > 0, b^2 Phi / a^(3/2) << 1 and c << sqrt(a).  Vectorised over a, b, damping.
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("damping", damping)
    if np.any(a <= 0):
        raise InputError(f"asymptotic_lyapunov needs a > 0 (an oscillator), got a={float(a[a <= 0].ravel()[0])!r}")
    lam = -0.5 * c + b * b * spectral_density(spectrum, 2.0 * np.sqrt(a)) / (8.0 * a)
    return lam / LN10


def default_dt(a, b, spectrum, damping=0.0):
    """Default time step [s]: resolve the oscillation (1/40 rad of sqrt|a| + |b| sigma) and the noise
    (tau_s / 20 for OU; 1 / (8 f_max) for band-limited white)."""
    spec = normalize_spectrum(spectrum)
    sigma = np.sqrt(spec["variance"])
    rate = float(
        np.sqrt(
            np.max(
                np.abs(np.asarray(a, float))
                + 3.0 * sigma * np.abs(np.asarray(b, float))
                + 0.25 * np.asarray(damping, float) ** 2,
                initial=0.0,
            )
        )
    )
    dt = 0.025 / max(rate, 1e-12)
    if spec["model"] == "ou":
        dt = min(dt, spec["tau_s"] / 20.0)
    else:
        dt = min(dt, 1.0 / (8.0 * spec["f_max_hz"]))
    return dt


def sample_paths(spectrum, n_paths, n_steps, dt_s, rng):
    """Paths of xi sampled every dt_s: array (n_paths, n_steps), stationary from t = 0.

    OU: the exact AR(1) recursion x_{n+1} = rho x_n + sqrt(1 - rho^2) sigma z_n, rho = exp(-dt/tau).
    Band-limited white: spectral synthesis with Gaussian Fourier coefficients on the grid
    1 / (L dt), L >= n_steps (exactly Gaussian and stationary; covariance periodic over L dt).
    """
    spec = normalize_spectrum(spectrum)
    var = spec["variance"]
    if spec["model"] == "ou":
        rho = np.exp(-dt_s / spec["tau_s"])
        x0 = rng.standard_normal(n_paths) * np.sqrt(var)
        z = rng.standard_normal((n_paths, n_steps)) * np.sqrt(var * (1.0 - rho * rho))
        from scipy.signal import lfilter  # scipy.signal is heavy (about 0.5 s): imported where needed

        out, _ = lfilter([1.0], [1.0, -rho], z, axis=-1, zi=(rho * x0)[:, None])
        return out
    L = scipy.fft.next_fast_len(max(n_steps, 2), real=True)
    f = np.fft.rfftfreq(L, dt_s)
    df = 1.0 / (L * dt_s)
    f_max = spec["f_max_hz"]
    if f_max >= 0.5 / dt_s:
        raise InputError(f"band-limited white f_max_hz={f_max} must be below the Nyquist 1/(2 dt)={0.5 / dt_s}")
    c2 = np.where(f < f_max, var * df / f_max, 0.0)  # one-sided variance per line: 2 Phi df
    c2[0] *= 0.5
    coef = np.sqrt(c2)
    zr = rng.standard_normal((n_paths, f.size))
    zi = rng.standard_normal((n_paths, f.size))
    Z = (0.5 * L) * coef * (zr - 1j * zi)
    Z[:, 0] = L * coef[0] * zr[:, 0]
    return scipy.fft.irfft(Z, n=L, axis=-1)[:, :n_steps]


@dataclass
class LyapunovEstimate:
    """Top Lyapunov exponent from renormalised state-norm growth over many paths.

    ``k``, ``stderr``: log10 per second (mean over paths and its standard error, std/sqrt(n));
    ``lambda_per_s``, ``stderr_per_s``: the same in natural log per second;
    ``k_paths``: per-path estimates (log10/s), shape ``point_shape + (n_paths,)``.
    """

    k: np.ndarray
    stderr: np.ndarray
    lambda_per_s: np.ndarray
    stderr_per_s: np.ndarray
    n_paths: int
    duration_s: float
    dt_s: float
    burn_in_s: float
    spectrum: dict = field(default_factory=dict)
    k_paths: np.ndarray | None = None


def lyapunov_estimate(a, b, spectrum, duration_s, n_paths, seed=None, damping=0.0, dt_s=None, burn_in_fraction=0.1):
    """Monte Carlo top Lyapunov exponent of beta'' + c beta' + (a + b xi(t)) beta = 0.

    Each path integrates the state (beta, beta') with exact 2 x 2 step propagators for xi held
    constant over each step (xi sampled on the grid, see :func:`sample_paths`); the damping is
    removed exactly by beta = exp(-c t/2) y (y'' + (a - c^2/4 + b xi) y = 0, lambda = lambda_y - c/2).
    The norm of (y, y'/sqrt|a - c^2/4|) is renormalised every chunk of steps and its log growth
    after a burn-in (``burn_in_fraction`` of the duration, discarded) divided by the remaining time
    is the path's exponent.  The same noise paths serve every (a, b, c) point (common random
    numbers), so a, b, damping may be broadcastable arrays.
    """
    spec = normalize_spectrum(spectrum)
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("damping", damping)
    duration_s = float(check_finite("duration_s", duration_s))
    if duration_s <= 0:
        raise InputError(f"duration_s must be positive, got {duration_s!r}")
    if int(n_paths) != n_paths or n_paths < 2:
        raise InputError(f"n_paths must be an integer >= 2 (for a standard error), got {n_paths!r}")
    n_paths = int(n_paths)
    if not 0.0 <= burn_in_fraction < 1.0:
        raise InputError(f"burn_in_fraction must be in [0, 1), got {burn_in_fraction!r}")
    if dt_s is None:
        dt_s = default_dt(a, b, spec, c)
    dt_s = float(dt_s)
    if not np.isfinite(dt_s) or dt_s <= 0:
        raise InputError(f"dt_s must be positive, got {dt_s!r}")
    n_steps = max(int(np.ceil(duration_s / dt_s)), 2)
    dt_s = duration_s / n_steps
    n_burn = int(burn_in_fraction * n_steps)
    rng = np.random.default_rng(seed)

    shape = np.broadcast_shapes(a.shape, b.shape, c.shape)
    a_eff = (np.broadcast_to(a, shape) - 0.25 * np.broadcast_to(c, shape) ** 2).ravel()
    b_f = np.broadcast_to(b, shape).ravel()
    npts = a_eff.size
    omega_s = np.sqrt(np.where(np.abs(a_eff) > 0, np.abs(a_eff), 1.0))  # norm scale, rad/s

    # batches of paths: memory ~ npts * batch * chunk
    batch = max(1, min(n_paths, _BATCH_ELEMENTS // max(n_steps, 1)))
    chunk = max(8, min(1024, _CHUNK_ELEMENTS // max(npts * batch, 1)))
    if _first_counted(n_burn, chunk) >= n_steps:
        n_burn = 0
    logs = np.empty((npts, n_paths))
    for p0 in range(0, n_paths, batch):
        pb = min(batch, n_paths - p0)
        xi = sample_paths(spec, pb, n_steps, dt_s, rng)  # (pb, n_steps)
        phi = rng.uniform(0.0, 2.0 * np.pi, pb)
        v = np.empty((npts, pb, 2))
        v[..., 0] = np.cos(phi)
        v[..., 1] = np.sin(phi) * omega_s[:, None]
        log_norm = np.zeros((npts, pb))
        for k0 in range(0, n_steps, chunk):
            k1 = min(k0 + chunk, n_steps)
            q = a_eff[:, None, None] + b_f[:, None, None] * xi[None, :, k0:k1]  # (npts, pb, K)
            C, S = _cos_sinc(q * dt_s * dt_s)
            E = np.empty((*C.shape, 2, 2))
            E[..., 0, 0] = C
            E[..., 0, 1] = S * dt_s
            E[..., 1, 0] = -S * dt_s * q
            E[..., 1, 1] = C
            P, P_log = chain_product_scaled(E)  # (npts, pb, 2, 2), (npts, pb)
            v = np.einsum("...ij,...j->...i", P, v)
            nrm = np.hypot(v[..., 0], v[..., 1] / omega_s[:, None])
            v = v / nrm[..., None]
            if k1 > n_burn:
                if k0 >= n_burn:
                    log_norm += np.log(nrm) + P_log
                else:  # burn-in ends inside this chunk: restart the count at its end
                    log_norm[:] = 0.0
        logs[:, p0 : p0 + pb] = log_norm
    t_eff = dt_s * (n_steps - _first_counted(n_burn, chunk))
    lam_paths = logs / t_eff - 0.5 * np.broadcast_to(c, shape).ravel()[:, None]
    lam = lam_paths.mean(axis=-1)
    se = lam_paths.std(axis=-1, ddof=1) / np.sqrt(n_paths)
    out_shape = shape
    return LyapunovEstimate(
        k=(lam / LN10).reshape(out_shape),
        stderr=(se / LN10).reshape(out_shape),
        lambda_per_s=lam.reshape(out_shape),
        stderr_per_s=se.reshape(out_shape),
        n_paths=n_paths,
        duration_s=duration_s,
        dt_s=dt_s,
        burn_in_s=dt_s * _first_counted(n_burn, chunk),
        spectrum=spec,
        k_paths=(lam_paths / LN10).reshape((*out_shape, n_paths)),
    )


def _first_counted(n_burn, chunk):
    """First step index whose growth is counted: the first chunk boundary at or after n_burn."""
    return int(np.ceil(n_burn / chunk) * chunk) if n_burn > 0 else 0


# ----------------------------------------------------------------------------------- linear systems
#: floats of step matrices (paths x steps x n x n) that :func:`linear_lyapunov` forms at once:
#: small enough that a chunk's arrays stay near the processor's cache
_LINEAR_CHUNK_FLOATS = 1 << 19


def linear_lyapunov(A0, A1, g_paths, dt_s, burn_in_steps=0, x0=None):
    """Top Lyapunov exponent of x' = (A0 + g(t) A1) x for step-held g, path by path.

    ``A0``, ``A1``: (n, n) [1/s] (one condition; the modulation's scale is in A1 or in g);
    ``g_paths``: (n_paths, n_steps), the dimensionless g held over each step [t_k, t_k + dt_s)
    (what JSBSim injects: :func:`hsv_jsbsim.prms.signals.synthesise`); ``dt_s`` [s];
    ``burn_in_steps``: steps whose growth is not counted (the initial vector turning into the
    Oseledets direction); ``x0``: the initial vector (n,) (default the first state, sideslip).

    Every step's propagator is exact for the held g: E_k = expm((A0 + g_k A1) dt) (batched,
    :func:`hsv_jsbsim.stability._core.floquet.expm_batched`, after an exact power-of-2 balancing
    of the state); the ordered product of a chunk of steps is a pairwise tree
    (:func:`chain_product_scaled`, no overflow), the state is advanced by each chunk's product and
    renormalised, and log|x| grows by the chunk's log-norm.  The path's exponent is that log
    growth after the burn-in divided by the counted time (natural log per second).  No Python loop
    over steps: O(n_steps / chunk) array operations.

    Returns ``(lambda_paths [1/s] of shape (n_paths,), counted time [s])``.
    """
    from hsv_jsbsim.stability._core.floquet import balancing_scales, expm_batched

    A0 = np.asarray(A0, dtype=float)
    A1 = np.asarray(A1, dtype=float)
    g = np.atleast_2d(np.asarray(g_paths, dtype=float))
    n = A0.shape[-1]
    if A0.shape != (n, n) or A1.shape != (n, n):
        raise InputError(f"A0 and A1 must both have shape (n, n), got {A0.shape} and {A1.shape}")
    check_finite("g_paths", g)
    n_paths, n_steps = g.shape
    burn = int(burn_in_steps)
    if not 0 <= burn < n_steps:
        raise InputError(f"burn_in_steps must be in [0, n_steps = {n_steps}), got {burn_in_steps!r}")
    dt = float(dt_s)
    g_max = float(np.max(np.abs(g), initial=0.0))
    d = balancing_scales(np.abs(A0) + g_max * np.abs(A1))
    Ab0 = A0 * (d[None, :] / d[:, None]) * dt
    Ab1 = A1 * (d[None, :] / d[:, None]) * dt
    norm1 = lambda X: float(np.max(np.sum(np.abs(X), axis=-2)))  # noqa: E731
    bound = norm1(Ab0) + g_max * norm1(Ab1)  # every step's 1-norm is below it: one scaling for all
    v = np.zeros((n_paths, n)) if x0 is None else np.broadcast_to(np.asarray(x0, float) / d, (n_paths, n)).copy()
    if x0 is None:
        v[:, 0] = 1.0 / d[0]
    v /= np.linalg.norm(v * d, axis=-1, keepdims=True)
    chunk = max(8, min(4096, _LINEAR_CHUNK_FLOATS // (n_paths * n * n)))
    edges = sorted({*range(0, n_steps, chunk), burn, n_steps})
    log_norm = np.zeros(n_paths)
    for k0, k1 in itertools.pairwise(edges):
        X = Ab0 + g[:, k0:k1, None, None] * Ab1  # (paths, K, n, n)
        P, P_log = chain_product_scaled(expm_batched(X, norm=bound))
        v = np.einsum("pij,pj->pi", P, v)
        nrm = np.linalg.norm(v * d, axis=-1)
        v = v / nrm[:, None]
        if k0 >= burn:
            log_norm += np.log(nrm) + P_log
    t_count = dt * (n_steps - burn)
    return log_norm / t_count, t_count


def _dominant_mode(A0, A1):
    """Eigen-data of the dominant mode of A0 (..., n, n): (lam_1, v_1, w_1, lam, C) with w_1 v_1 = 1,
    lam all eigenvalues and C = W A1 V in the modal coordinates (W = V^-1).  The dominant mode has
    the largest real part; among modes within 1e-9 of it (a tie: the paper's undamped oscillator
    beside its two neutral roll modes) the one the modulation couples most, |A1 v| |w A1|, and
    of a complex pair the one with Im > 0.  (Rows of W for defective other roots may be
    meaningless; only w_1 and the coupling test of the validity ratio read them.)"""
    lam, V = np.linalg.eig(A0)
    with np.errstate(over="ignore", invalid="ignore"):  # defective non-dominant roots: their rows are unused
        W = np.linalg.inv(V)
        C = W @ A1.astype(complex) @ V
    re = lam.real
    scale = np.maximum(np.max(np.abs(lam), axis=-1, keepdims=True), 1e-300)
    tie = re >= np.max(re, axis=-1, keepdims=True) - 1e-9 * scale
    couple = np.linalg.norm(A1 @ V, axis=-2)  # how much the modulation moves each (unit) eigenvector
    couple = couple * (1.0 + 1e-6 * (lam.imag > 0))  # a pair: the Im > 0 member
    idx = np.argmax(np.where(tie, couple, -np.inf), axis=-1)
    lam1 = np.take_along_axis(lam, idx[..., None], axis=-1)[..., 0]
    v1 = np.take_along_axis(V, idx[..., None, None], axis=-1)[..., 0]
    w1 = np.take_along_axis(W, idx[..., None, None], axis=-2)[..., 0, :]
    return lam1, v1, w1, lam, C, idx


def linear_small_noise(A0, A1, tau_s, variance=1.0):
    """Small-noise top Lyapunov exponent of x' = (A0 + xi(t) A1) x, xi Ornstein-Uhlenbeck [1/s].

    xi stationary Gaussian with R(u) = variance exp(-|u|/tau_s).  Second-order averaging in the
    modal coordinates z = W x (W = V^-1, A0 V = V diag(lam)), C = W A1 V, lam_1 the dominant root
    (:func:`_dominant_mode`): with z_j = y_j z_1, y_j to first order in xi and (log z_1)' averaged,

        lambda_top = Re lam_1 + Re sum_{j != 1} C_1j C_j1 int_0^inf R(u) e^{(lam_j - lam_1) u} du
                   = Re lam_1 + variance Re sum_{j != 1} C_1j C_j1 tau / (1 + (lam_1 - lam_j) tau),

    the sum taking the conjugate of a complex lam_1 too (C_11 only adds a random walk to log|z_1|,
    no drift).  Evaluated without the other eigenvectors, as a resolvent (exact also when the
    other roots are defective):

        sum = w_1 A1 [(s I - A0)^-1 - tau v_1 w_1] A1 v_1,   s = lam_1 + 1/tau.

    For the undamped oscillator beta'' + (a + b xi) beta = 0 this is b^2 Phi(2 sqrt a) / (8 a)
    (:func:`asymptotic_lyapunov`; Stratonovich 1967; Arnold, Papanicolaou & Wihstutz 1986); for
    linear systems see Arnold, Kliemann & Oeljeklaus 1986 (Lecture Notes in Math. 1186) -- the
    4-state form here is derived for this project and checked against :func:`linear_lyapunov`
    (tests/test_broadband_lateral.py).

    Validity, two conditions (measured against :func:`linear_lyapunov`, docs/lateral.md):

    * rho = variance sum_{j != 1} |C_1j C_j1| |tau / (1 + (lam_1 - lam_j) tau)| / gap, gap the
      smallest |Re(lam_1 - lam_j)| over the coupled other roots (2 |Im lam_1| for the conjugate of
      a pair): the second-order terms small against the gap (rho < 0.1);
    * the Kubo number K = alpha tau, alpha = sqrt(variance) max(|C_11|, max_j sqrt|C_1j C_j1|)
      the modulation's rate on the dominant mode: the noise must not turn or damp that mode much
      within one correlation time (K < 0.2).  This is the expansion parameter alpha tau_c of van
      Kampen's cumulant expansion (Physica 74, 215 and 239, 1974); a slow noise (large tau) breaks
      it however small rho, through the phase diffusion of the Dutch-roll pair (Im C_11).

    Diagnostics: kappa = tau min_j |lam_1 - lam_j| (the noise's slowness against the modes it
    couples) and the quasi-static limit E_g[max Re eig(A0 + sqrt(variance) g A1)] (g ~ N(0, 1),
    Gauss-Hermite), the growth of frozen systems averaged over the noise, which a noise slower
    than every time scale of the model approaches (kappa >> 1).

    ``A0``, ``A1`` (..., n, n) [1/s] broadcast; ``tau_s`` [s] and ``variance`` scalars or arrays of
    the condition shape.  Returns a dict of arrays: ``lambda_per_s`` (the formula),
    ``lambda_unforced_per_s`` (Re lam_1), ``rho``, ``kubo``, ``kappa``, ``lambda_frozen_per_s``
    and ``valid`` (bool) [1/s for the rates].
    """
    A0, A1 = np.broadcast_arrays(np.asarray(A0, dtype=float), np.asarray(A1, dtype=float))
    n = A0.shape[-1]
    tau = np.broadcast_to(np.asarray(tau_s, dtype=float), A0.shape[:-2])
    var = np.broadcast_to(np.asarray(variance, dtype=float), A0.shape[:-2])
    if np.any(~np.isfinite(tau) | (tau <= 0)):
        raise InputError(f"tau_s must be positive and finite, got {tau_s!r}")
    lam1, v1, w1, lam, C, idx = _dominant_mode(A0, A1)
    s = lam1 + 1.0 / tau
    Au = np.einsum("...ij,...j->...i", A1.astype(complex), v1)  # A1 v_1
    R_Au = np.linalg.solve(s[..., None, None] * np.eye(n) - A0, Au[..., None])[..., 0]
    wA = np.einsum("...i,...ij->...j", w1, A1.astype(complex))  # w_1 A1
    c11 = np.einsum("...i,...i->...", wA, v1)
    total = np.einsum("...i,...i->...", wA, R_Au) - tau * c11 * c11
    lam_top = lam1.real + var * total.real
    # validity ratio from the modal terms
    c1j = np.take_along_axis(C, idx[..., None, None], axis=-2)[..., 0, :]  # C_1j
    cj1 = np.take_along_axis(C, idx[..., None, None], axis=-1)[..., 0]  # C_j1
    with np.errstate(over="ignore", invalid="ignore"):
        prod = np.nan_to_num(np.abs(c1j * cj1), nan=0.0, posinf=0.0)
    mask = np.arange(n) != idx[..., None]
    big = np.max(np.where(mask, prod, 0.0), axis=-1, keepdims=True)
    coupled = mask & (prod > 1e-9 * np.maximum(big, 1e-300))
    conj = np.abs(lam - np.conj(lam1)[..., None]) <= 1e-9 * np.maximum(np.abs(lam1)[..., None], 1e-300)
    conj &= np.abs(lam1.imag)[..., None] > 0
    gap_j = np.where(conj, 2.0 * np.abs(lam1.imag)[..., None], np.abs(lam1.real[..., None] - lam.real))
    gap = np.min(np.where(coupled, gap_j, np.inf), axis=-1)
    tau_e = tau[..., None]
    size = var * np.sum(np.where(coupled, prod * np.abs(tau_e / (1.0 + (lam1[..., None] - lam) * tau_e)), 0.0), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(gap > 0, size / gap, np.where(size > 0, np.inf, 0.0))
        dist = np.abs(lam1[..., None] - lam)
        kappa = tau * np.min(np.where(coupled, dist, np.inf), axis=-1)
        c11 = np.abs(np.take_along_axis(c1j, idx[..., None], axis=-1)[..., 0])
        alpha = np.sqrt(var) * np.maximum(c11, np.sqrt(np.max(np.where(coupled, prod, 0.0), axis=-1)))
        kubo = alpha * tau
    nodes, weights = np.polynomial.hermite_e.hermegauss(_FROZEN_NODES)
    weights = weights / weights.sum()
    g = np.sqrt(var)[..., None, None, None] * nodes[:, None, None]  # (..., nodes, 1, 1)
    top = np.max(np.linalg.eigvals(A0[..., None, :, :] + g * A1[..., None, :, :]).real, axis=-1)
    valid = (rho < SMALL_NOISE_RHO_MAX) & (kubo < SMALL_NOISE_KUBO_MAX)
    return {
        "lambda_per_s": lam_top,
        "lambda_unforced_per_s": lam1.real,
        "rho": rho,
        "kubo": kubo,
        "kappa": kappa,
        "lambda_frozen_per_s": np.sum(weights * top, axis=-1),
        "valid": valid,
    }


#: Gauss-Hermite nodes of the frozen average in :func:`linear_small_noise`
_FROZEN_NODES = 40
#: :func:`linear_small_noise` is valid where rho is below this ...
SMALL_NOISE_RHO_MAX = 0.1
#: ... and its Kubo number below this
SMALL_NOISE_KUBO_MAX = 0.2
