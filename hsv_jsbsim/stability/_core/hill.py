"""Hill's method for the Mathieu equation: the monodromy trace and the characteristic values.

Canonical form (Abramowitz & Stegun ch. 20; McLachlan 1947, *Theory and Application of Mathieu
Functions*, ch. IV)::

    y''(z) + (A - 2 q cos 2z) y(z) = 0,          period pi in z.

The paper's equation beta'' + (a + b sin(w t)) beta = 0 maps onto it with w t = 2 z - pi/2,
A = 4 a / w**2, q = 2 b / w**2 (docs/conventions.md); one z-period pi is one forcing period T = 2 pi / w.
Everything here is dimensionless (A, q); :mod:`hsv_jsbsim.stability.mathieu` converts from a, b in 1/s^2.

Two kernels:

* :func:`monodromy_trace` -- the trace of the one-period monodromy matrix from Hill's infinite
  determinant (Whittaker & Watson, *Modern Analysis*, sec. 19.42; McLachlan sec. 4.70)::

      tr M = 2 - 4 Delta(0) sin^2(pi sqrt(A) / 2)

  written without the poles of Delta(0) as ``tr M = 2 - pi^2 h1 (A h1 + q^2 h2 / 2)``.  The
  symmetric Hill matrix (Fourier modes e^{2inz}, n = -N..N) splits by the z -> -z symmetry into
  a cosine and a sine block, det = det(C) det(S); h1, h2 are the determinants of the sine block
  from rows n >= 1 and n >= 2 (row n divided by (2n)^2), and det(C) follows from them.  They come
  from the three-term continuant recurrence run downwards from a truncation order N, started from
  the asymptotic value of the discarded tail (Hurwitz-zeta series), so the work per point is
  3 multiply/adds per order: about 40 orders give 1e-12 on the paper's 1 Hz chart.  Since
  det M = 1 for the undamped equation, tr M gives both Floquet multipliers.
* :func:`characteristic_values` -- a_n(q) and b_n(q) from eigenvalues of the truncated symmetric
  tridiagonal Hill matrices (A&S 20.2.7-20.2.10), batched over q with ``numpy.linalg.eigvalsh``.
  (``scipy.special.mathieu_a/_b`` jump to the wrong order for q above about 15; these do not.)
"""

from __future__ import annotations

import numpy as np
from scipy.special import zeta

#: log|h| above which the continuant is rescaled on the way down (overflow guard).
_RESCALE_LOG = 300.0


def truncation_order(A, q):
    """Truncation order N of the Hill continuant for relative trace error ~1e-12.

    Chosen so that N^2 >> |A| and N^4 >> q^2 (the tail series below converge), calibrated against
    N -> 4N and against a tight-tolerance ``solve_ivp`` monodromy.
    """
    return np.ceil(20.0 + 3.0 * np.sqrt(np.abs(A)) + 4.0 * np.sqrt(np.abs(q))).astype(int)


def _tail_log(A, q2, M, n_terms=8):
    """log of the normalised Hill sub-determinant of rows n >= M (n to infinity).

    Rows n >= M have diagonal 1 - A/(4 n^2) and off-diagonal products q^2 / (16 n^2 (n+1)^2).
    log det = sum log(1 - A/4n^2) + sum log(1 - eps_n rho_{n+1}), eps_n = q^2/((4n^2-A)(4(n+1)^2-A)),
    expanded in 1/n and summed with Hurwitz zeta functions.  Valid for M^2 >> |A|, M^4 >> q^2.
    """
    x = A / 4.0
    out = 0.0
    xk = 1.0
    for k in range(1, n_terms + 1):  # sum_n log(1 - x/n^2) = -sum_k x^k zeta(2k, M) / k
        xk = xk * x
        out = out - xk * (zeta(2 * k, M) / k)
    m = M + 0.5  # (4n^2 - A)(4(n+1)^2 - A) = 16 m^4 [1 - (A+1)/(2m^2) + ...], m = n + 1/2
    out = out - (q2 / 16.0) * (
        zeta(4, m) + (A + 1.0) / 2.0 * zeta(6, m) + (3.0 * A * A + 10.0 * A + 3.0) / 16.0 * zeta(8, m)
    )
    out = out - 1.5 * (q2 * q2 / 256.0) * zeta(8, m)  # second order: eps_n eps_{n+1} + eps_n^2/2
    return out


def monodromy_log_trace(A, q, N=None):
    """Hill-determinant monodromy trace, returned as (X, L) with ``tr M = 2 - X * exp(2 L)``.

    ``A``, ``q`` broadcast (kept unexpanded, so a chart's (1, na) x (nb, 1) grid costs 3 full-size
    operations per order).  ``L`` is the float 0.0 unless the continuant had to be rescaled (very unstable
    points, log|tr| above about 600); then tr overflows a float and callers use the log form.
    ``N`` (int) overrides the truncation order (default: the largest :func:`truncation_order`).
    """
    A = np.asarray(A, dtype=float)
    q2 = np.asarray(q, dtype=float) ** 2
    shape = np.broadcast_shapes(A.shape, q2.shape)
    if N is None:
        N = int(truncation_order(np.max(np.abs(A), initial=0.0), np.sqrt(np.max(q2, initial=0.0))))
    N = int(N)
    # starting values: the exact tail determinants (rows >= N+1 and >= N+2)
    h_hi = np.broadcast_to(np.exp(_tail_log(A, q2, N + 2)), shape).copy()  # h_{n+2}
    h_lo = np.broadcast_to(np.exp(_tail_log(A, q2, N + 1)), shape).copy()  # h_{n+1}
    tmp = np.empty(shape)
    log_scale: float | np.ndarray = 0.0
    # growth bound: h1^2 ~ |tr M| <= exp(pi sqrt(|A| + 2|q|)), so log|h| <= pi/2 sqrt(|A| + 2|q|)
    bound = np.pi / 2.0 * np.sqrt(np.abs(A) + 2.0 * np.sqrt(q2))
    need_rescale = float(np.max(bound, initial=0.0)) > _RESCALE_LOG
    for n in range(N, 0, -1):
        d = 1.0 - A * (1.0 / (4.0 * n * n))  # broadcast-small arrays
        e = q2 * (1.0 / (16.0 * n * n * (n + 1) * (n + 1)))
        np.multiply(d, h_lo, out=tmp)
        np.multiply(e, h_hi, out=h_hi)
        np.subtract(tmp, h_hi, out=h_hi)  # h_n = d_n h_{n+1} - e_n h_{n+2}
        h_hi, h_lo = h_lo, h_hi
        if need_rescale and n % 8 == 0:
            s = np.abs(h_lo) + np.abs(h_hi)
            s = np.where(s > 0, s, 1.0)
            h_lo /= s
            h_hi /= s
            log_scale += np.log(s)
    h1, h2 = h_lo, h_hi
    np.multiply(h1, A, out=tmp)
    np.multiply(h2, 0.5 * q2, out=h2)
    tmp += h2
    tmp *= h1
    tmp *= np.pi**2
    return tmp, log_scale


def monodromy_trace(A, q, N=None):
    """Trace of the one-period monodromy matrix of y'' + (A - 2q cos 2z) y = 0 (may overflow to inf)."""
    X, L = monodromy_log_trace(A, q, N)
    with np.errstate(over="ignore"):
        return 2.0 - X * np.exp(2.0 * L)


def log_floquet_multiplier(A, q, N=None):
    """ln|mu_max| per period from Hill's determinant (>= 0; exactly 0 inside stable regions).

    With det M = 1, |tr M| <= 2 means |mu| = 1 and otherwise |mu_max| = x + sqrt(x^2 - 1),
    x = |tr M|/2, i.e. ln|mu_max| = arccosh(x).  Uses the log form when tr M would overflow.
    """
    X, L = monodromy_log_trace(A, q, N)
    if np.isscalar(L):  # no rescaling: tr = 2 - X is a finite float
        x = np.array(2.0 - X, dtype=float)
        np.abs(x, out=x)
        x *= 0.5
        np.maximum(x, 1.0, out=x)
        return np.arccosh(x, out=x)  # arccosh(1) = 0: |mu| = 1 when |tr| <= 2
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        log_abs_tr_big = np.log(np.abs(X)) + 2.0 * L  # valid when tr is huge
        small = log_abs_tr_big < 30.0
        tr = 2.0 - X * np.exp(np.where(small, 2.0 * L, 0.0))
        x = np.abs(tr) / 2.0
        ln_mu_small = np.where(x > 1.0, np.arccosh(np.maximum(x, 1.0)), 0.0)
    return np.where(small, ln_mu_small, log_abs_tr_big)


def _hill_matrices(q, size, kind):
    """Batched symmetric tridiagonal Hill matrices (..., size, size) for one family (A&S 20.2)."""
    q = np.asarray(q, dtype=float)
    j = np.arange(size)
    if kind == "a_even":  # ce_{2r}: cos(2jz), j >= 0
        diag = (2.0 * j) ** 2
    elif kind in ("a_odd", "b_odd"):  # ce_{2r+1}, se_{2r+1}: cos/sin((2j+1)z)
        diag = (2.0 * j + 1.0) ** 2
    elif kind == "b_even":  # se_{2r+2}: sin((2j+2)z)
        diag = (2.0 * j + 2.0) ** 2
    else:  # pragma: no cover - internal
        raise ValueError(kind)
    mat = np.zeros((*q.shape, size, size))
    mat[..., j, j] = diag
    off = np.broadcast_to(q[..., None], (*q.shape, size - 1)).copy()
    if kind == "a_even":
        off[..., 0] *= np.sqrt(2.0)
    mat[..., j[:-1], j[1:]] = off
    mat[..., j[1:], j[:-1]] = off
    if kind == "a_odd":
        mat[..., 0, 0] += q
    elif kind == "b_odd":
        mat[..., 0, 0] -= q
    return mat


def characteristic_values(q, orders):
    """Mathieu characteristic values a_0..a_orders and b_1..b_orders at each q.

    Returns ``(a_n, b_n)`` with shapes ``(orders+1,) + q.shape`` and ``(orders,) + q.shape``
    (``b_n[0]`` is b_1).  Eigenvalues of truncated Hill matrices of size ``orders//2 + 12 +
    3 sqrt(max|q|)``, which converge super-exponentially in the size (A&S 20.2.7-20.2.10).
    """
    q = np.asarray(q, dtype=float)
    orders = int(orders)
    qmax = float(np.max(np.abs(q), initial=0.0))
    size = orders // 2 + 12 + int(np.ceil(3.0 * np.sqrt(qmax)))
    ev = {
        kind: np.moveaxis(np.linalg.eigvalsh(_hill_matrices(q, size, kind)), -1, 0)
        for kind in ("a_even", "a_odd", "b_odd", "b_even")
    }
    a_n = np.empty((orders + 1, *q.shape))
    b_n = np.empty((orders, *q.shape))
    for n in range(orders + 1):
        a_n[n] = ev["a_even"][n // 2] if n % 2 == 0 else ev["a_odd"][n // 2]
    for n in range(1, orders + 1):
        b_n[n - 1] = ev["b_odd"][n // 2] if n % 2 == 1 else ev["b_even"][n // 2 - 1]
    return a_n, b_n
