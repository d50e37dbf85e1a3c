"""Monodromy matrices of linear periodic systems by the fourth-order Magnus integrator.

Fourth-order Magnus method with two Gauss-Legendre nodes (Blanes, Casas, Oteo & Ros 2009,
*Physics Reports* 470, eq. 253; Iserles & Norsett 1999)::

    Omega_k = h/2 (A(t_k1) + A(t_k2)) + (sqrt(3)/12) h^2 [A(t_k2), A(t_k1)],
    t_k1,2 = t_k + h (1/2 -+ sqrt(3)/6),       x(t_k + h) = exp(Omega_k) x(t_k).

The step matrices of all points and all steps are formed at once (vectorised over the leading
"point" dimensions and over a chunk of steps), and their ordered product is taken by pairwise
(tree) multiplication, so the Python-level work is O(log steps) array operations per chunk.
Products are renormalised per chunk with the log scale kept aside, so strongly unstable systems
do not overflow.

* :func:`mathieu_monodromy` -- 2 x 2 Hill equations beta'' + q(t) beta = 0 with
  q(t) = a + sum_j b_j sin(w_j t + phi_j); the exponential of the traceless 2 x 2 Omega is closed
  form: Omega^2 = -theta^2 I, exp(Omega) = cos(theta) I + sin(theta)/theta Omega (cosh/sinh when
  theta^2 < 0).
* :func:`linear_monodromy` -- general x' = (A0 + A1 sin(w t)) x, A0, A1 of shape (..., n, n),
  with a batched scaled-and-squared Taylor exponential (:func:`expm_batched`);
  :func:`linear_monodromy_g` the same kernel for any scalar modulation g(t) (a sum of sines).
* :func:`hill_monodromy` -- the undamped single-frequency Hill equation
  y'' + (a + b sin(w t)) y = 0 by the **sixth-order** Magnus integrator with three Gauss-Legendre
  nodes (Blanes et al. 2009, eqs. 251 and 257), written out in the three components of sl(2) and
  using the equation's time-reversal symmetry, so that only two quarter periods are integrated
  (the paper's k from the N-th power of the monodromy, ``mathieu.growth_rate(method="paper")``).
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.errors import InputError

_G1 = 0.5 - np.sqrt(3.0) / 6.0
_G2 = 0.5 + np.sqrt(3.0) / 6.0
_C4 = np.sqrt(3.0) / 12.0
#: elements per chunk of step matrices (memory bound: ~8 arrays of this many floats)
_CHUNK_ELEMENTS = 1_000_000
#: elements per chunk of :func:`linear_monodromy`'s step matrices: small enough that a chunk's
#: arrays stay in the processor's cache (numpy's stacked small-matrix products are about three
#: times slower on arrays of 8 MB than of 1 MB)
_LINEAR_CHUNK_ELEMENTS = 1 << 17
#: Most Magnus-4 steps one monodromy takes (the solvers' range: about a minute of work, and
#: round-off over more steps would swamp the growth rate); :func:`mathieu_steps` and
#: :func:`linear_steps` refuse a system that needs more.
MAX_STEPS = 2_000_000


def checked_steps(n: float, what: str) -> int:
    """``ceil(n)`` as an int; InputError if above :data:`MAX_STEPS` (or not finite)."""
    if not n <= MAX_STEPS:  # also catches inf and NaN
        raise InputError(
            f"{what} needs {n:.3g} Magnus-4 steps, more than the Floquet solver's limit of {MAX_STEPS:.0e}: "
            "the forcing period is too long (frequency too low) or the stiffness too large for one period "
            "to be integrated"
        )
    return int(np.ceil(n))


#: Unit roundoff target of :func:`expm_batched`'s Taylor remainder (half the double's epsilon).
_EXPM_TOL = 2.0**-54
_INV_FACT_18 = [1.0 / math.factorial(k) for k in range(19)]


def _expm_plan(norm, degree=None):
    """(s, m, q) for :func:`expm_batched`: 2^-s scaling, Taylor degree m, Paterson-Stockmeyer
    block size q; the fewest matrix products (q - 1 powers, ceil((m + 1)/q) - 1 Horner steps,
    s squarings) among the scalings that bring the 1-norm theta = norm 2^-s to at most 1 with the
    remainder bound theta^(m+1)/(m+1)! e^theta <= 2^-54 (m <= 18; ``degree`` fixes m)."""
    best = None
    s0 = max(0, math.ceil(math.log2(norm))) if norm > 1.0 else 0
    for s in range(s0, s0 + 8):
        th = norm / 2.0**s
        if degree is None:
            m = 1
            while m < 18 and th ** (m + 1) * _INV_FACT_18[m + 1] * math.exp(th) > _EXPM_TOL:
                m += 1
        else:
            m = int(degree)
        q = max(1, round(math.sqrt(m)))
        cost = (q - 1) + (-(-(m + 1) // q) - 1) + s
        if best is None or cost < best[0]:
            best = (cost, s, m, q)
        if th == 0.0:
            break
    assert best is not None  # the loop runs at least once
    return best[1:]


def expm_batched(X, degree=None, norm=None):
    """exp of a stack of square matrices (..., n, n): scaling and squaring with a Taylor core.

    One scaling 2^-s for the whole stack (from the largest 1-norm), a Taylor polynomial of degree
    m (default: the smallest with remainder theta^(m+1)/(m+1)! e^theta below 2^-54 for the scaled
    norm theta <= 1; at most 18) evaluated by Paterson-Stockmeyer (about 2 sqrt(m) products
    instead of m), then s squarings (Higham 2005, SIAM J. Matrix Anal. Appl. 26, 1179, sec. 2;
    Paterson & Stockmeyer 1973); (s, m) minimise the number of products.  Vectorised over the
    stack; much faster than ``scipy.linalg.expm`` for many tiny matrices, and within a few
    rounding errors of it (tests/test_floquet_kernel.py).  ``norm``: an upper bound on the
    stack's largest 1-norm, if the caller knows one (else it is computed).
    """
    X = np.asarray(X, dtype=float)
    norm = float(np.max(np.sum(np.abs(X), axis=-2), initial=0.0)) if norm is None else float(norm)
    if not np.isfinite(norm):  # an overflowed stack: NaN out, for the caller's finiteness check
        return np.full(X.shape, np.nan)
    s, m, q = _expm_plan(norm, degree)
    Y = X * (1.0 / 2.0**s) if s else X
    powers = [Y]
    for _ in range(2, q + 1):
        powers.append(np.matmul(powers[-1], Y))
    r = m // q
    # every block sum_{0 < j < q} c_{iq+j} Y^j at once: one (blocks x q-1) by (q-1 x stack) product
    coef = np.array(
        [[_INV_FACT_18[i * q + j] if i * q + j <= m else 0.0 for j in range(1, q)] for i in range(r + 1)]
    ).reshape(r + 1, q - 1)
    if q > 1:
        blocks = np.tensordot(coef, np.stack(powers[: q - 1]), axes=1)
    else:
        blocks = np.zeros((r + 1, *Y.shape))

    def block(i):  # sum_{j < q} c_{iq+j} Y^j
        B = blocks[i]
        np.einsum("...ii->...i", B)[...] += _INV_FACT_18[i * q]
        return B

    r = m // q
    E = block(r)
    for i in range(r - 1, -1, -1):
        E = np.matmul(powers[q - 1], E)
        E += block(i)
    if s:
        T = np.empty_like(E)
        for _ in range(s):
            np.matmul(E, E, out=T)
            E, T = T, E
    return E


def chain_product(E):
    """Ordered product E[..., K-1, :, :] @ ... @ E[..., 0, :, :] over axis -3 (pairwise tree)."""
    E = np.asarray(E)
    while E.shape[-3] > 1:
        K = E.shape[-3]
        if K % 2:
            eye = np.broadcast_to(np.eye(E.shape[-1]), (*E.shape[:-3], 1, *E.shape[-2:]))
            E = np.concatenate([E, eye], axis=-3)
        E = np.matmul(E[..., 1::2, :, :], E[..., 0::2, :, :])
    return E[..., 0, :, :]


#: Largest (and inverse of the smallest) entry :func:`chain_product_scaled` lets a partial
#: product reach before it renormalises: the product of two such n x n matrices stays finite.
_SCALE_LIMIT = 1e150


def chain_product_scaled(E):
    """:func:`chain_product` that cannot overflow or underflow: ``(P, log_scale)`` with the
    product equal to ``P * exp(log_scale)[..., None, None]``.  Each tree level whose partial
    products leave [1/:data:`_SCALE_LIMIT`, :data:`_SCALE_LIMIT`] is renormalised by each
    product's largest entry (a strongly unstable or damped system over a long chunk of steps)."""
    E = np.asarray(E, dtype=float)
    logs = np.zeros(E.shape[:-2])
    while E.shape[-3] > 1:
        K = E.shape[-3]
        if K % 2:
            eye = np.broadcast_to(np.eye(E.shape[-1]), (*E.shape[:-3], 1, *E.shape[-2:]))
            E = np.concatenate([E, eye], axis=-3)
            logs = np.concatenate([logs, np.zeros((*logs.shape[:-1], 1))], axis=-1)
        E = np.matmul(E[..., 1::2, :, :], E[..., 0::2, :, :])
        logs = logs[..., 1::2] + logs[..., 0::2]
        s = np.max(np.abs(E), axis=(-2, -1))
        if np.any((s > _SCALE_LIMIT) | ((s < 1.0 / _SCALE_LIMIT) & (s > 0))):
            s = np.where((s > 0) & np.isfinite(s), s, 1.0)  # an overflowed step stays inf: callers check
            E = E / s[..., None, None]
            logs = logs + np.log(s)
    return E[..., 0, :, :], logs[..., 0]


def _accumulate(M, log_scale, P, P_log=0.0):
    """M <- P exp(P_log) @ M, renormalised by its largest entry; returns (M, log_scale)."""
    M = np.matmul(P, M)
    s = np.max(np.abs(M), axis=(-2, -1))
    s = np.where((s > 0) & np.isfinite(s), s, 1.0)
    return M / s[..., None, None], log_scale + np.log(s) + P_log


def _cos_sinc(x):
    """C = cos(sqrt x), S = sin(sqrt x)/sqrt x, continued to cosh/sinh for x < 0 (elementwise)."""
    r = np.sqrt(np.abs(x))
    pos = x >= 0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        C = np.where(pos, np.cos(r), np.cosh(r))
        S = np.where(pos, np.sin(r), np.sinh(r)) / np.where(r > 0, r, 1.0)
    S = np.where(r > 1e-8, S, 1.0 - x / 6.0)
    return C, S


def mathieu_monodromy(a, amplitudes, omegas_rad_s, phases_rad, period_s, n_steps, damping=0.0):
    """Monodromy of beta'' + c beta' + (a + sum_j b_j sin(w_j t + phi_j)) beta = 0 over [0, period_s].

    Parameters
    ----------
    a : array, 1/s^2; amplitudes : sequence of arrays b_j, 1/s^2 (broadcast with a);
    omegas_rad_s, phases_rad : sequences of floats (rad/s, rad); period_s : float, s;
    n_steps : int, Magnus-4 steps over the period; damping : array c, 1/s (broadcast).

    With damping, A(t) = [[0, 1], [-q, -c]] and [A2, A1] = [[dq, 0], [-c dq, -dq]] (dq = q2 - q1),
    so Omega = [[D, h], [-h qbar - c D, -D - c h]] (D = sqrt(3)/12 h^2 dq), whose exponential is
    exp(-c h/2) (cos(theta) I + sin(theta)/theta (Omega + c h/2 I)) with
    theta^2 = h^2 qbar - D^2 - c^2 h^2 / 4; det exp(Omega) = exp(-c h) exactly.

    Returns ``(M, log_scale)``: M of shape ``shape + (2, 2)`` for state (beta, beta'), and the true
    monodromy is ``M * exp(log_scale)[..., None, None]``.
    """
    a = np.asarray(a, dtype=float)
    c = np.asarray(damping, dtype=float)
    bs = [np.asarray(b, dtype=float) for b in amplitudes]
    shape = np.broadcast_shapes(a.shape, c.shape, *[b.shape for b in bs])
    a_e = np.broadcast_to(a, shape)[..., None]
    ch2 = np.broadcast_to(c, shape)[..., None] * (0.5 * float(period_s) / int(n_steps))
    bs_e = [np.broadcast_to(b, shape)[..., None] for b in bs]
    n_steps = int(n_steps)
    h = float(period_s) / n_steps
    npts = max(int(np.prod(shape)), 1)
    chunk = max(1, min(n_steps, _CHUNK_ELEMENTS // npts))
    M = np.broadcast_to(np.eye(2), (*shape, 2, 2)).copy()
    log_scale = np.zeros(shape)
    for k0 in range(0, n_steps, chunk):
        k = np.arange(k0, min(k0 + chunk, n_steps))
        t1 = (k + _G1) * h
        t2 = (k + _G2) * h
        q1 = a_e + 0.0 * t1
        q2 = a_e + 0.0 * t2
        for b, w, ph in zip(bs_e, omegas_rad_s, phases_rad, strict=True):
            q1 = q1 + b * np.sin(w * t1 + ph)
            q2 = q2 + b * np.sin(w * t2 + ph)
        qbar = 0.5 * (q1 + q2)
        D = _C4 * h * h * (q2 - q1)
        # traceless part of Omega: [[D + ch/2, h], [-h qbar - c D, -D - ch/2]], square -theta^2 I
        C, S = _cos_sinc(h * h * qbar - D * D - ch2 * ch2)
        decay = np.exp(-ch2)
        C = C * decay
        S = S * decay
        E = np.empty((*C.shape, 2, 2))
        E[..., 0, 0] = C + S * (D + ch2)
        E[..., 0, 1] = S * h
        E[..., 1, 0] = -S * (h * qbar + 2.0 * ch2 / h * D)
        E[..., 1, 1] = C - S * (D + ch2)
        M, log_scale = _accumulate(M, log_scale, *chain_product_scaled(E))
    return M, log_scale


def mathieu_steps(a, amplitudes, omegas_rad_s, period_s):
    """Magnus-4 steps over ``period_s`` for about 1e-8 log10/s growth-rate error (scalar int).

    Global error of Magnus-4 scales as (h nu)^4 with nu = sqrt(|a| + sum|b_j|) the local
    oscillation rate; 40 steps per radian of nu T (plus 64 per forcing period) was calibrated
    against the Hill-determinant trace and a tight-tolerance ``solve_ivp``.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        amp = np.abs(np.asarray(a, dtype=float))
        for b in amplitudes:
            amp = amp + np.abs(np.asarray(b, dtype=float))
        nu = float(np.sqrt(np.max(amp, initial=0.0)))
        w = float(max(omegas_rad_s, default=0.0))
        n = 64.0 * max(1.0, w * period_s / (2.0 * np.pi)) + 40.0 * nu * period_s
    return checked_steps(n, f"the Mathieu equation (sqrt(|a| + sum |b|) = {nu:.3g} 1/s over {float(period_s):.3g} s)")


def linear_monodromy(A0, A1, omega_rad_s, n_steps):
    """Monodromy of x' = (A0 + A1 sin(w t)) x over one period 2 pi / w by Magnus-4.

    ``A0``, ``A1``: arrays (..., n, n) (broadcast); returns ``(M, log_scale)`` as in
    :func:`mathieu_monodromy`.  Uses [A(t2), A(t1)] = (s2 - s1) [A1, A0] (s_i = sin(w t_i)), so
    Omega_k = h A0 + h (s1 + s2)/2 A1 + (sqrt(3)/12) h^2 (s2 - s1) [A1, A0].  The sine case of
    :func:`linear_monodromy_g` (the same kernel, bit for bit).
    """
    period = 2.0 * np.pi / float(omega_rad_s)
    n_steps = int(n_steps)
    h = period / n_steps
    w = float(omega_rad_s)
    return linear_monodromy_g(A0, A1, lambda u: np.sin(w * u * h), period, n_steps)


def linear_monodromy_g(A0, A1, g_at, duration_s, n_steps):
    """Transition matrix of x' = (A0 + g(t) A1) x over [0, duration_s] by Magnus-4.

    ``A0``, ``A1``: arrays (..., n, n) [1/s] (broadcast); ``g_at(u)``: the scalar modulation g at
    the times t = u h (``u`` an array of step units, h = duration_s / n_steps; the Gauss nodes
    are u = k + 1/2 -+ sqrt(3)/6 for step k), dimensionless; ``n_steps`` Magnus-4 steps.  With
    [A(t2), A(t1)] = (g2 - g1) [A1, A0]::

        Omega_k = h A0 + alpha_k A1 + gamma_k [A1, A0],
        alpha_k = h (g1 + g2) / 2,   gamma_k = (sqrt(3)/12) h^2 (g2 - g1).

    g = sin(w t) over one period is :func:`linear_monodromy`; a sum of sines over their common
    period is the multi-sine monodromy; a g held constant over each step (g1 = g2: gamma = 0) makes
    each step's exponential exact.  Returns ``(M, log_scale)`` as in :func:`mathieu_monodromy`.
    """
    A0 = np.asarray(A0, dtype=float)
    A1 = np.asarray(A1, dtype=float)
    A0, A1 = np.broadcast_arrays(A0, A1)
    lead = A0.shape[:-2]
    n = A0.shape[-1]
    # integrate D^-1 x instead of x (D diagonal, powers of 2: exact): same monodromy, smaller step norms
    d = balancing_scales(np.abs(A0) + np.abs(A1))
    A0 = A0 * (d[..., None, :] / d[..., :, None])
    A1 = A1 * (d[..., None, :] / d[..., :, None])
    with np.errstate(over="ignore", invalid="ignore"):
        comm = A1 @ A0 - A0 @ A1
    n_steps = int(n_steps)
    h = float(duration_s) / n_steps
    npts = max(int(np.prod(lead)), 1) * n * n
    chunk = max(1, min(n_steps, _LINEAR_CHUNK_ELEMENTS // npts))
    M = np.broadcast_to(np.eye(n), (*lead, n, n)).copy()
    log_scale = np.zeros(lead)
    with np.errstate(over="ignore", invalid="ignore"):  # a system beyond range overflows: the caller checks M
        M, log_scale = _linear_chunks(A0, A1, comm, g_at, h, n_steps, chunk, M, log_scale)
        M = M * (d[..., :, None] / d[..., None, :])  # back to x: D M D^-1 (exact)
    return M, log_scale


def balancing_scales(Z, sweeps=12):
    """Diagonal scales d (..., n), powers of 2, that balance the non-negative matrices Z (..., n, n):
    the off-diagonal row and column sums of D^-1 Z D (entries Z_ij d_j / d_i) agree within a
    factor 4 (Parlett & Reinsch 1969, vectorised over the stack; rows or columns that are zero
    keep scale 1).  Multiplying by powers of 2 is exact, so a similarity by D changes no number,
    only the norms the matrix exponential sees (the lateral model mixes rad and rad/s states:
    its 1-norm is many times its spectral radius)."""
    Z = np.array(Z, dtype=float)
    n = Z.shape[-1]
    idx = np.arange(n)
    Z[..., idx, idx] = 0.0
    logd = np.zeros(Z.shape[:-1])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for _ in range(int(sweeps)):
            changed = False
            for i in range(n):
                d = np.exp2(logd)
                c = np.einsum("...j,...j->...", Z[..., :, i], 1.0 / d) * d[..., i]  # column i of D^-1 Z D
                r = np.einsum("...j,...j->...", Z[..., i, :], d) / d[..., i]  # row i
                ok = (c > 0) & (r > 0) & np.isfinite(c) & np.isfinite(r)
                f = np.where(ok, np.round(0.5 * np.log2(np.where(ok, r, 1.0) / np.where(ok, c, 1.0))), 0.0)
                f = np.clip(f, -64, 64)
                if np.any(f):
                    changed = True
                    logd[..., i] += f
            if not changed:
                break
    return np.exp2(logd)


def _linear_chunks(A0, A1, comm, g_at, h, n_steps, chunk, M, log_scale):
    """The chunked step products of :func:`linear_monodromy_g` (``g_at`` as there).

    The 1-norm of every step's Omega is bounded once, h |A0| + max|alpha| |A1| + max|gamma| |C|
    over the points, which fixes the exponential's scaling and degree for all chunks; where that
    bound times the chunk's steps is below 300 the chunk's product cannot overflow (its norm is
    at most exp(300)) and is taken without the per-level renormalisation.
    """
    k_all = np.arange(n_steps)
    g1_all = np.asarray(g_at(k_all + _G1), dtype=float)
    g2_all = np.asarray(g_at(k_all + _G2), dtype=float)
    a_max = float(np.max(np.abs(0.5 * h * (g1_all + g2_all))))
    g_max = float(np.max(np.abs(_C4 * h * h * (g2_all - g1_all))))
    norm1 = lambda X: np.max(np.sum(np.abs(X), axis=-2), axis=-1)  # noqa: E731
    bound = float(np.max(h * norm1(A0) + a_max * norm1(A1) + g_max * norm1(comm), initial=0.0))
    safe = bound * chunk < 300.0
    terms = np.stack([h * A0, A1, comm])  # Omega_k = (1, alpha_k, gamma_k) . terms
    for k0 in range(0, n_steps, chunk):
        s1 = g1_all[k0 : k0 + chunk]
        s2 = g2_all[k0 : k0 + chunk]
        coef = np.stack([np.ones(s1.size), 0.5 * h * (s1 + s2), _C4 * h * h * (s2 - s1)], axis=-1)
        E = expm_batched(np.tensordot(coef, terms, axes=1), norm=bound)  # (steps, ..., n, n)
        if safe:
            P, P_log = _chain_product_first(E), 0.0
        else:
            P, P_log = chain_product_scaled(np.moveaxis(E, 0, -3))
        M, log_scale = _accumulate(M, log_scale, P, P_log)
    return M, log_scale


def _chain_product_first(E):
    """Ordered product E[K-1] @ ... @ E[0] over the first axis (pairwise tree, contiguous halves)."""
    while E.shape[0] > 1:
        if E.shape[0] % 2:
            E = np.concatenate([E, np.broadcast_to(np.eye(E.shape[-1]), (1, *E.shape[1:]))])
        E = np.matmul(E[1::2], E[0::2])
    return E[0]


def linear_steps(A0, A1, omega_rad_s):
    """Magnus-4 steps per period for x' = (A0 + A1 sin wt) x (scalar int): 40 per unit of
    rho T, rho the largest spectral radius of A0 + s A1 over s in [-1, 1] (sampled), plus 16."""
    A0 = np.asarray(A0, dtype=float)
    A1 = np.asarray(A1, dtype=float)
    rho = 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        for s in (-1.0, -0.5, 0.0, 0.5, 1.0):
            m = A0 + s * A1
            if not np.all(np.isfinite(m)):
                rho = np.inf
                break
            ev = np.linalg.eigvals(m)
            rho = max(rho, float(np.max(np.abs(ev), initial=0.0)))
        period = 2.0 * np.pi / float(omega_rad_s)
        n = 16.0 + 40.0 * rho * period
    return checked_steps(n, f"x' = (A0 + A1 sin wt) x (spectral radius {rho:.3g} 1/s over the period {period:.3g} s)")


# ----------------------------------------------------------------------------------- Hill, sixth order
_S15 = np.sqrt(15.0)
_GL6 = (0.5 - _S15 / 10.0, 0.5, 0.5 + _S15 / 10.0)
#: 1/k! for the Taylor polynomials of cosh(sqrt x) and sinh(sqrt x)/sqrt x
_INV_FACTORIAL = np.cumprod([1.0] + [1.0 / k for k in range(1, 16)])
#: degree of those polynomials in x, and the largest |x| they are used for: the first dropped term
#: is below 0.05^7 / 14! ~ 1e-20, far under rounding (beyond it the closed form is used)
_SERIES_DEGREE = 6
_SERIES_MAX_X = 0.05
#: elements (steps x points) per block of step maps of :func:`hill_monodromy`
_HILL_BLOCK_ELEMENTS = 1 << 15


def _cosh_sinhc(x):
    """C = cosh(sqrt x), S = sinh(sqrt x)/sqrt x (cos / sin continued for x < 0), elementwise."""
    if float(np.max(np.abs(x), initial=0.0)) <= _SERIES_MAX_X:  # Taylor in x: no branch, no transcendental
        C = _INV_FACTORIAL[2 * _SERIES_DEGREE]
        S = _INV_FACTORIAL[2 * _SERIES_DEGREE + 1]
        for j in range(_SERIES_DEGREE - 1, -1, -1):
            C = C * x + _INV_FACTORIAL[2 * j]
            S = S * x + _INV_FACTORIAL[2 * j + 1]
        return C, S
    return _cos_sinc(-x)


def _hill_step_maps(a, b, h, s2, u, v):
    """Sixth-order Magnus step maps of y'' + (a + b sin wt) y = 0 as the four entries (e00, e01, e10, e11).

    ``a``, ``b`` [1/s^2] and the step terms broadcast: s2 = sin(w t_2) at the middle node,
    u = -(sqrt(15)/3) h (sin w t_3 - sin w t_1), v = -(10/3) h (sin w t_3 - 2 sin w t_2 + sin w t_1).
    With A(t) = [[0, 1], [-q, 0]], the Magnus terms alpha_1 = h A(t_2), alpha_2 = (0, 0, b u),
    alpha_3 = (0, 0, b v) in components (x, y, z) of [[x, y], [z, -x]], and
    Omega = alpha_1 + alpha_3/12 + [-20 alpha_1 - alpha_3 + C_1, alpha_2 + C_2] / 240,
    C_1 = [alpha_1, alpha_2], C_2 = -[alpha_1, 2 alpha_3 + C_1] / 60, expanded by hand (all
    commutators of sl(2) elements with x = 0).  exp(Omega) = cosh(r) I + sinh(r)/r Omega,
    r^2 = x^2 + y z (Omega^2 = r^2 I); det = 1 exactly.
    """
    q2 = a + b * s2
    z2 = b * u
    z3 = b * v
    c = h * h / 30.0
    ox = z2 * (-20.0 * h - (40.0 * h * c) * q2 + c * z3) * (1.0 / 240.0)
    oy = h + (c / 120.0) * (h * z2 * z2 - 20.0 * z3)
    oz = (
        -h * q2
        + z3 * (1.0 / 12.0)
        + (1.0 / 120.0) * ((-2.0 * h * h / 3.0) * q2 * z3 + (h / 30.0) * z3 * z3 - h * z2 * z2 * (1.0 + c * q2))
    )
    C, S = _cosh_sinhc(ox * ox + oy * oz)
    Sx = S * ox
    return C + Sx, S * oy, S * oz, C - Sx


def _mul2(B, A):
    """Entrywise 2 x 2 product B @ A of tuples (m00, m01, m10, m11) of arrays."""
    b00, b01, b10, b11 = B
    a00, a01, a10, a11 = A
    return b00 * a00 + b01 * a10, b00 * a01 + b01 * a11, b10 * a00 + b11 * a10, b10 * a01 + b11 * a11


def _tree2(E):
    """Ordered product E[K-1] @ ... @ E[0] over axis 0 of the four entry arrays (pairwise)."""
    while E[0].shape[0] > 1:
        if E[0].shape[0] % 2:
            E = tuple(
                np.concatenate([m, np.full((1, *m.shape[1:]), v)]) for m, v in zip(E, (1.0, 0.0, 0.0, 1.0), strict=True)
            )
        E = _mul2(tuple(m[1::2] for m in E), tuple(m[0::2] for m in E))
    return tuple(m[0] for m in E)


def _renormalise2(M, log_scale):
    s = np.maximum(np.maximum(np.abs(M[0]), np.abs(M[1])), np.maximum(np.abs(M[2]), np.abs(M[3])))
    s = np.where((s > 0) & np.isfinite(s), s, 1.0)
    return tuple(m / s for m in M), log_scale + np.log(s)


def _hill_quarter(a, b, omega_rad_s, n_quarter, nu_h):
    """Phi(T/4, 0) of y'' + (a + b sin wt) y = 0 (1-D a, b) in ``n_quarter`` Magnus-6 steps.

    Blocks of K steps x all points (K from the memory budget: K = 1, a plain march over steps
    vectorised over the points, for a big grid; a pairwise tree over the steps for a few points),
    renormalised at least every ``150 / nu_h`` steps (``nu_h`` = the largest sqrt(|a| + |b|) h,
    so no partial product can overflow).  Returns (entries, log_scale).
    """
    P = a.size
    h = 0.5 * np.pi / float(omega_rad_s) / n_quarter
    safe = max(1, int(150.0 / max(nu_h, 1e-12)))
    K = int(min(n_quarter, safe, max(1, _HILL_BLOCK_ELEMENTS // max(P, 1))))
    M = (np.ones(P), np.zeros(P), np.zeros(P), np.ones(P))
    log_scale = np.zeros(P)
    since = 0
    for k0 in range(0, n_quarter, K):
        k = np.arange(k0, min(k0 + K, n_quarter), dtype=float)[:, None]
        t1, t2, t3 = ((k + g) * h for g in _GL6)
        s1, s2, s3 = np.sin(omega_rad_s * t1), np.sin(omega_rad_s * t2), np.sin(omega_rad_s * t3)
        u = (-_S15 / 3.0 * h) * (s3 - s1)
        v = (-10.0 / 3.0 * h) * (s3 - 2.0 * s2 + s1)
        E = _hill_step_maps(a[None, :], b[None, :], h, s2, u, v)
        M = _mul2(_tree2(E), M)
        since += k.shape[0]
        if since + K > safe or k0 + K >= n_quarter:
            M, log_scale = _renormalise2(M, log_scale)
            since = 0
    return M, log_scale


def hill_steps(a, b, omega_rad_s, min_steps=None):
    """Sixth-order Magnus steps per period for y'' + (a + b sin wt) y = 0 (scalar int, a multiple of 4).

    32 + 13 nu T with nu = sqrt(max |a| + |b|) [1/s], T = 2 pi / w: about 1e-11 relative error of
    the monodromy's entries (calibrated against ``solve_ivp`` DOP853 at rtol 1e-13; the error
    falls as the sixth power of the step).
    """
    with np.errstate(over="ignore", invalid="ignore"):
        nu = float(
            np.sqrt(np.max(np.abs(np.asarray(a, dtype=float)) + np.abs(np.asarray(b, dtype=float)), initial=0.0))
        )
        n = 32.0 + 13.0 * nu * 2.0 * np.pi / float(omega_rad_s)
    n = checked_steps(n, f"the Hill equation (sqrt(|a| + |b|) = {nu:.3g} 1/s at w = {float(omega_rad_s):.3g} rad/s)")
    return 4 * -(-n // 4)


def hill_monodromy(a, b, omega_rad_s, n_steps=None):
    """One-period monodromy of y'' + (a + b sin(w t)) y = 0 over [0, 2 pi / w], sixth-order Magnus.

    ``a``, ``b`` [1/s^2]: arrays (broadcast); ``omega_rad_s`` a scalar; ``n_steps`` per period
    (rounded up to a multiple of 4; default :func:`hill_steps`).  State (y, y').

    q(t) = a + b sin(w t) is even about T/4, so Phi(T/2, T/4) = R Phi(T/4, 0)^-1 R with
    R = diag(1, -1), and q(t + T/2) is q(t) with -b: with F(b) = Phi(T/4, 0) = [[f00, f01], [f10, f11]]
    (det 1), the half-period map is G(b) = R F^-1 R F = [[d, 2 f01 f11], [2 f00 f10, d]],
    d = f00 f11 + f01 f10, and M = G(-b) G(b).  Only the two quarter periods F(b) and F(-b) are
    integrated, vectorised over all points.

    Returns ``(M, log_scale)`` as in :func:`mathieu_monodromy`.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    shape = np.broadcast_shapes(a.shape, b.shape)
    w = float(omega_rad_s)
    n = hill_steps(a, b, w) if n_steps is None else 4 * -(-int(n_steps) // 4)
    n_quarter = n // 4
    with np.errstate(over="ignore", invalid="ignore"):
        nu = float(np.sqrt(np.max(np.abs(a) + np.abs(b), initial=0.0)))
    nu_h = nu * 0.5 * np.pi / w / n_quarter
    a_f = np.broadcast_to(a, shape).ravel()
    b_f = np.broadcast_to(b, shape).ravel()
    halves = []
    log_scale = np.zeros(a_f.size)
    for sign in (1.0, -1.0):
        (f00, f01, f10, f11), lf = _hill_quarter(a_f, sign * b_f, w, n_quarter, nu_h)
        d = f00 * f11 + f01 * f10
        halves.append((d, 2.0 * f01 * f11, 2.0 * f00 * f10, d))
        log_scale = log_scale + 2.0 * lf
    M, log_scale = _renormalise2(_mul2(halves[1], halves[0]), log_scale)
    return np.stack(M, axis=-1).reshape(*shape, 2, 2), log_scale.reshape(shape)


def matrix_power_scaled(M, log_scale, n):
    """``(P, log_P)`` with (M exp(log_scale))^n = P exp(log_P) for a stack M (..., k, k), integer n >= 1.

    Binary powering (about 2 log2 n products), each partial product renormalised by its largest entry.
    """
    n = int(n)
    if n < 1:
        raise InputError(f"the power must be a positive integer, got {n!r}")
    M = np.asarray(M, dtype=float)
    log_scale = np.asarray(log_scale, dtype=float)

    def scaled(X, L):
        s = np.max(np.abs(X), axis=(-2, -1))
        s = np.where((s > 0) & np.isfinite(s), s, 1.0)
        return X / s[..., None, None], L + np.log(s)

    result, result_log = None, None
    base, base_log = scaled(M, log_scale)
    while True:
        if n & 1:
            if result is None:
                result, result_log = base, base_log
            else:
                result, result_log = scaled(np.matmul(base, result), result_log + base_log)
        n >>= 1
        if not n:
            return result, result_log
        base, base_log = scaled(np.matmul(base, base), 2.0 * base_log)
