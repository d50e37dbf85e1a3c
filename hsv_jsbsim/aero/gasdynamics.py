"""Gas-dynamics kernels for a calorically perfect gas: oblique and normal shocks, Prandtl-Meyer
expansions and the modified-Newtonian pressure coefficient.

Every function is numpy-vectorised and broadcasts its arguments against each other (``gamma``
included); a scalar call returns numpy scalars.  Angles are in radians, ratios are
downstream / upstream and dimensionless.  No per-element Python loop and no iterative solver is
used where a closed form exists; the only iteration is the fixed, vectorised Newton loop of
:func:`inverse_prandtl_meyer`, which has no closed form.

References
----------
- NACA Report 1135, *Equations, tables and charts for compressible flow*, Ames Research Staff,
  1953: isentropic flow, normal shock (incl. the Rayleigh pitot formula), oblique shock
  (incl. the detachment condition) and Prandtl-Meyer sections; its tables are the test data.
- Anderson, J. D., *Modern Compressible Flow*, 3rd ed., McGraw-Hill, 2003: normal shock
  (ch. 3), theta-beta-M relation (eq. 4.17), Prandtl-Meyer function (eq. 4.44).
- Thompson, P. A., *Compressible-Fluid Dynamics*, McGraw-Hill, 1972, and Emanuel, G.,
  *Analytical Fluid Dynamics*, 2nd ed., CRC, 2001: the trigonometric (Cardano) solution of
  the theta-beta-M cubic,
  ``tan(beta) = (M^2 - 1 + 2 lambda cos((4 pi delta + acos chi)/3))
  / (3 (1 + (g-1)/2 M^2) tan theta)`` with ``delta = 1`` for the weak shock.  This module
  evaluates that formula in an algebraically rearranged, cancellation-free form (see
  :func:`oblique_shock`).
- Hall, I. M., "Inversion of the Prandtl-Meyer relation", *Aeronautical Journal* 79, 1975,
  p. 417: initial guess for the inverse Prandtl-Meyer function (gamma = 1.4).
- Anderson, J. D., *Hypersonic and High-Temperature Gas Dynamics*, 2nd ed., AIAA, 2006,
  sec. 3.2: modified Newtonian theory, ``Cp = Cp_max sin^2(theta)``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from hsv_jsbsim.errors import InputError

__all__ = [
    "ObliqueShock",
    "NormalShock",
    "Expansion",
    "oblique_shock",
    "oblique_shock_pressure",
    "max_deflection",
    "normal_shock",
    "prandtl_meyer_angle",
    "max_prandtl_meyer_angle",
    "inverse_prandtl_meyer",
    "expansion",
    "expansion_pressure",
    "stagnation_pressure_coefficient",
    "newtonian_cp",
    "INVERSE_PM_NEWTON_ITERATIONS",
]

#: Below this deflection [rad] the oblique shock is taken as the Mach wave (the closed form
#: divides by tan(theta) and squares it, which would underflow).
_THETA_MACH_WAVE_RAD = 1e-100

#: Number of vectorised Newton steps in :func:`inverse_prandtl_meyer` when every gamma is 1.4
#: (Hall's initial guess) and otherwise (asymptotic initial guess).  Enough for an error in nu
#: below 1e-14 rad and a relative error in Mach below 1e-13 for 1.05 <= gamma <= 3
#: (checked in tests/test_gasdynamics.py; 2 and 5 steps already suffice).
INVERSE_PM_NEWTON_ITERATIONS = {"hall": 3, "generic": 6}

_SQRT3 = np.sqrt(3.0)

#: Elements per block in :func:`oblique_shock` (temporaries stay in the CPU cache).
_BLOCK = 4096


class ObliqueShock(NamedTuple):
    """Weak attached oblique shock; NaN everywhere (``attached`` False) where detached."""

    beta_rad: np.ndarray  #: shock-wave angle to the upstream flow [rad]
    mach2: np.ndarray  #: downstream Mach number
    p_ratio: np.ndarray  #: p2 / p1
    rho_ratio: np.ndarray  #: rho2 / rho1
    T_ratio: np.ndarray  #: T2 / T1
    attached: np.ndarray  #: bool, True where theta <= max_deflection(mach)


class NormalShock(NamedTuple):
    """Normal-shock jump (NACA 1135; Anderson 2003, ch. 3)."""

    mach2: np.ndarray  #: downstream Mach number
    p_ratio: np.ndarray  #: p2 / p1
    rho_ratio: np.ndarray  #: rho2 / rho1
    T_ratio: np.ndarray  #: T2 / T1
    p0_ratio: np.ndarray  #: stagnation-pressure ratio p02 / p01


class Expansion(NamedTuple):
    """Isentropic Prandtl-Meyer expansion; vacuum is mach2 = inf and zero ratios."""

    mach2: np.ndarray  #: downstream Mach number (inf in vacuum)
    p_ratio: np.ndarray  #: p2 / p1
    rho_ratio: np.ndarray  #: rho2 / rho1
    T_ratio: np.ndarray  #: T2 / T1


# ----------------------------------------------------------------------------------------
# input checks


def _as_float(name, value):
    arr = np.asarray(value, dtype=float)
    finite = np.isfinite(arr)
    if not finite.all():
        bad = arr[~finite].ravel()[0]
        raise InputError(f"{name} must be finite, got {float(bad)!r}")
    return arr


def _check_mach(mach, *, allow_sonic=False):
    m = _as_float("mach", mach)
    bad = (m < 1.0) if allow_sonic else (m <= 1.0)
    if bad.any():
        need = ">= 1" if allow_sonic else "> 1 (the theory is supersonic only)"
        raise InputError(f"mach must be {need}, got {float(m[bad].ravel()[0])!r}")
    return m


def _check_nonnegative(name, value, why):
    """Finite float array ``value``; InputError naming ``name`` if an element is < 0."""
    arr = _as_float(name, value)
    if (arr < 0).any():
        raise InputError(f"{name} must be >= 0 ({why}), got {float(arr[arr < 0].ravel()[0])!r}")
    return arr


def _check_gamma(gamma):
    g = _as_float("gamma", gamma)
    bad = g <= 1.0
    if bad.any():
        raise InputError(f"gamma must be > 1, got {float(g[bad].ravel()[0])!r}")
    return g


def _out(x):
    """0-d arrays to numpy scalars, anything else unchanged."""
    return x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x


def _blocked(core, *args):
    """Evaluate ``core`` (a function of 1-D arrays returning a tuple of 1-D arrays) on the
    broadcast of ``args`` in blocks of :data:`_BLOCK` elements, so that the kernel's many
    temporaries stay in the CPU cache (a loop over blocks, never over elements).  Arguments of
    size 1 are passed as numpy scalars.  Returns the outputs in the broadcast shape (numpy
    scalars for a scalar call)."""
    shape = np.broadcast_shapes(*(a.shape for a in args))
    size = int(np.prod(shape))
    # numpy scalars (size-1 arguments, sliced never: see the ndim test below) or 1-D arrays
    flat: list[Any] = [
        np.float64(a.ravel()[0]) if (a.size == 1 and size > 1) else np.broadcast_to(a, shape).ravel() for a in args
    ]
    outs: list[np.ndarray] = []
    for lo in range(0, size, _BLOCK) if size else [0]:
        hi = min(lo + _BLOCK, size)
        res = core(*(a if a.ndim == 0 else a[lo:hi] for a in flat))
        if not outs:
            outs = [np.empty(size, dtype=np.asarray(r).dtype) for r in res]
        for o, r in zip(outs, res, strict=True):
            o[lo:hi] = r
    return [_out(o.reshape(shape)) for o in outs]


# ----------------------------------------------------------------------------------------
# normal and oblique shocks


def _shock_pressure(mn1_sq, g):
    """Normal-shock pressure ratio from the upstream normal Mach number squared (NACA 1135)."""
    return 1.0 + 2.0 * g / (g + 1.0) * (mn1_sq - 1.0)


def _shock_jump(mn1_sq, g):
    """Normal-shock relations from the upstream normal Mach number squared (NACA 1135;
    Anderson 2003, ch. 3): p, rho, T ratios and the downstream normal Mach number squared."""
    p = _shock_pressure(mn1_sq, g)
    rho = (g + 1.0) * mn1_sq / ((g - 1.0) * mn1_sq + 2.0)
    mn2_sq = ((g - 1.0) * mn1_sq + 2.0) / (2.0 * g * mn1_sq - (g - 1.0))
    return p, rho, p / rho, mn2_sq


def normal_shock(mach, gamma=1.4):
    """Normal-shock jump conditions (NACA 1135; Anderson 2003, ch. 3).

    Parameters
    ----------
    mach : array_like
        Upstream Mach number, > 1.
    gamma : array_like
        Ratio of specific heats, > 1.

    Returns
    -------
    NormalShock
        ``mach2, p_ratio, rho_ratio, T_ratio, p0_ratio`` (downstream / upstream).
    """
    m = _check_mach(mach)
    g = _check_gamma(gamma)
    m, g = np.broadcast_arrays(m, g)
    msq = m * m
    p, rho, t, mn2_sq = _shock_jump(msq, g)
    # entropy jump (NACA 1135): p02/p01 = rho^(g/(g-1)) * p^(-1/(g-1))
    p0 = rho ** (g / (g - 1.0)) * p ** (-1.0 / (g - 1.0))
    return NormalShock(*(_out(x) for x in (np.sqrt(mn2_sq), p, rho, t, p0)))


def _detachment_sin2_beta(msq, g):
    """sin^2 of the shock angle at maximum deflection (NACA 1135, detachment
    condition d(theta)/d(beta) = 0)."""
    gp1 = g + 1.0
    root = np.sqrt(gp1 * (gp1 * msq * msq + 8.0 * (g - 1.0) * msq + 16.0))
    return (gp1 * msq - 4.0 + root) / (4.0 * g * msq)


def _tan_theta_from_beta(msq, s2, g):
    """tan of the deflection from M^2 and sin^2(beta): the theta-beta-M relation (Anderson 2003
    eq. 4.17), tan(theta) = 2 cot(beta) (M^2 sin^2 beta - 1) / (M^2 (g + cos 2 beta) + 2)."""
    cot = np.sqrt((1.0 - s2) / s2)
    return 2.0 * cot * (msq * s2 - 1.0) / (msq * (g + 1.0 - 2.0 * s2) + 2.0)


def _theta_from_beta(msq, s2, g):
    """Deflection [rad] from M^2 and sin^2(beta) (:func:`_tan_theta_from_beta`)."""
    return np.arctan(_tan_theta_from_beta(msq, s2, g))


def max_deflection(mach, gamma=1.4):
    """Maximum flow deflection [rad] for an attached oblique shock, in closed form.

    The shock angle at detachment is (NACA 1135, from d(theta)/d(beta) = 0)
    ``sin^2 beta* = ((g+1) M^2 - 4 + sqrt((g+1)((g+1) M^4 + 8 (g-1) M^2 + 16))) / (4 g M^2)``,
    and the deflection follows from the theta-beta-M relation (Anderson 2003, eq. 4.17).

    Parameters
    ----------
    mach : array_like
        Upstream Mach number, > 1.
    gamma : array_like
        Ratio of specific heats, > 1.
    """
    m = _check_mach(mach)
    g = _check_gamma(gamma)
    msq = m * m
    return _out(_theta_from_beta(msq, _detachment_sin2_beta(msq, g), g))


def oblique_shock(mach, theta_rad, gamma=1.4):
    """Weak attached oblique shock for a flow deflection ``theta_rad``, in closed form.

    The shock angle is the weak root of the theta-beta-M cubic in its trigonometric solution
    (Thompson 1972; Emanuel 2001)::

        lambda^2 = m^2 - 3 A B u,        m = M^2 - 1,  u = tan^2(theta),
        A = 1 + (g-1)/2 M^2,  B = 1 + (g+1)/2 M^2,  C = 1 + (g-1)/2 M^2 + (g+1)/4 M^4,
        chi = (m^3 - 9 A C u) / lambda^3,
        tan(beta) = (m + 2 lambda cos((4 pi + acos chi)/3)) / (3 A tan(theta)).

    The published form cancels catastrophically for small theta (numerator and denominator
    both vanish).  Here it is evaluated in an equivalent cancellation-free form: with
    ``phi = acos(chi)/3``, the numerator is
    ``2 m sin^2(phi/2) + (m - lambda) cos(phi) + sqrt(3) lambda sin(phi)`` with
    ``m - lambda = 3 A B u / (m + lambda)``, and ``1 - chi`` is obtained without subtraction
    as ``4.5 A^2 u (3 + B^2 u (m + 2 lambda) / (m + lambda)^2) / lambda^3``; then
    ``acos(chi) = 2 atan2(sqrt(1 - chi), sqrt(1 + chi))``.  Every term is positive, so the
    result keeps full double precision down to theta -> 0 (the Mach wave).

    The downstream state follows from the normal-shock relations at ``M sin(beta)``
    (NACA 1135; Anderson 2003, sec. 4.3) and ``M2 = Mn2 / sin(beta - theta)``.

    Parameters
    ----------
    mach : array_like
        Upstream Mach number, > 1.
    theta_rad : array_like
        Flow deflection (wedge half-angle, local surface inclination) [rad], >= 0.  A negative
        deflection is an expansion, not a shock: it raises InputError (use :func:`expansion`).
        ``theta_rad = 0`` gives the Mach wave, ``beta = asin(1/M)`` and unit ratios.
    gamma : array_like
        Ratio of specific heats, > 1.

    Returns
    -------
    ObliqueShock
        ``beta_rad, mach2, p_ratio, rho_ratio, T_ratio, attached``.  Where
        ``theta_rad > max_deflection(mach, gamma)`` (detached, including theta >= pi/2) the
        values are NaN and ``attached`` is False (the test is made on tan(theta), so it agrees
        with max_deflection to rounding); no exception or warning is raised for them.
    """
    m1 = _check_mach(mach)
    th = _check_nonnegative("theta_rad", theta_rad, "a shock; a negative deflection is an expansion")
    g = _check_gamma(gamma)
    return ObliqueShock(*_blocked(_oblique_block, m1, th, g))


def oblique_shock_pressure(mach, theta_rad, gamma=1.4):
    """``(p_ratio, attached)`` of :func:`oblique_shock`, bit for bit (the same operations),
    without the shock angle and the downstream Mach number, density and temperature: for
    pressure-only work such as central differences of a pressure law."""
    m1 = _check_mach(mach)
    th = _check_nonnegative("theta_rad", theta_rad, "a shock; a negative deflection is an expansion")
    g = _check_gamma(gamma)
    return tuple(_blocked(_oblique_pressure_block, m1, th, g))


def _oblique_pressure_block(m1, th, g):
    return _oblique_block(m1, th, g, full=False)


def _oblique_block(m1, th, g, full=True):
    """Weak oblique shock on 1-D arrays (see :func:`oblique_shock` for the formulas); with
    ``full=False`` only ``(p_ratio, attached)``."""
    msq = m1 * m1
    # detachment (see max_deflection): tan(theta_max); attached iff tan(theta) <= it
    tan_max = _tan_theta_from_beta(msq, _detachment_sin2_beta(msq, g), g)
    t = np.tan(th)
    attached = (t <= tan_max) & (th < 0.5 * np.pi)
    mach_wave = th < _THETA_MACH_WAVE_RAD
    # placeholder deflection (half the maximum) for elements whose result is replaced
    # afterwards, so that the closed form sees only admissible values (no warnings)
    safe = attached & ~mach_wave
    all_safe = np.all(safe)
    if not all_safe:
        t = np.where(safe, t, 0.5 * tan_max)

    m = msq - 1.0
    gh = 0.5 * (g - 1.0)
    a = 1.0 + gh * msq
    b = a + msq
    u = t * t
    abu3 = 3.0 * a * b * u
    lam = np.sqrt(np.maximum(m * m - abu3, 0.0))
    s = m + lam
    one_minus_chi = 4.5 * a * a * u * (3.0 + b * b * u * (m + 2.0 * lam) / (s * s)) / (lam * lam * lam)
    np.clip(one_minus_chi, 0.0, 2.0, out=one_minus_chi)  # rounding at the detachment point
    # phi/2 = acos(chi)/6 = atan2(sqrt(1 - chi), sqrt(1 + chi)) / 3
    half_phi = np.arctan2(np.sqrt(one_minus_chi), np.sqrt(2.0 - one_minus_chi)) * (1.0 / 3.0)
    h = np.sin(half_phi)
    c = np.cos(half_phi)
    hh = h * h
    # 2 m sin^2(phi/2) + (m - lambda) cos(phi) + sqrt(3) lambda sin(phi)
    num = 2.0 * m * hh + (abu3 / s) * (1.0 - 2.0 * hh) + (2.0 * _SQRT3) * lam * h * c
    den = 3.0 * a * t
    r = np.hypot(num, den)
    sb = num / r
    if not full:
        if np.any(mach_wave):
            sb = np.where(mach_wave, 1.0 / m1, sb)
        p = _shock_pressure(msq * sb * sb, g)
        return (p if all_safe else np.where(attached, p, np.nan)), attached
    beta = np.arctan2(num, den)
    cb = den / r
    if np.any(mach_wave):
        sb = np.where(mach_wave, 1.0 / m1, sb)
        cb = np.where(mach_wave, np.sqrt(m) / m1, cb)
        beta = np.where(mach_wave, np.arcsin(1.0 / m1), beta)
        t = np.where(mach_wave, 0.0, t)

    p, rho, temp, mn2_sq = _shock_jump(msq * sb * sb, g)
    # M2 = Mn2 / sin(beta - theta), sin(beta - theta) = cos(theta) (sin beta - cos beta tan theta)
    mach2 = np.sqrt(mn2_sq * (1.0 + t * t)) / (sb - cb * t)

    fields = [beta, mach2, p, rho, temp]
    if not all_safe:
        fields = [np.where(attached, x, np.nan) for x in fields]
    return (*fields, attached)


# ----------------------------------------------------------------------------------------
# Prandtl-Meyer expansion


def _k(g):
    return (g + 1.0) / (g - 1.0)


def max_prandtl_meyer_angle(gamma=1.4):
    """Prandtl-Meyer angle at infinite Mach number [rad]: (pi/2)(sqrt((g+1)/(g-1)) - 1)."""
    g = _check_gamma(gamma)
    return _out(0.5 * np.pi * (np.sqrt(_k(g)) - 1.0))


def prandtl_meyer_angle(mach, gamma=1.4):
    """Prandtl-Meyer function nu(M) [rad] (NACA 1135; Anderson 2003, eq. 4.44),
    ``nu = sqrt(k) atan(sqrt((M^2 - 1)/k)) - atan(sqrt(M^2 - 1))``, ``k = (g+1)/(g-1)``.

    Parameters
    ----------
    mach : array_like
        Mach number, >= 1 (nu(1) = 0).
    gamma : array_like
        Ratio of specific heats, > 1.
    """
    m = _check_mach(mach, allow_sonic=True)
    g = _check_gamma(gamma)
    k = _k(g)
    w = np.sqrt((m - 1.0) * (m + 1.0))
    sk = np.sqrt(k)
    return _out(sk * np.arctan(w / sk) - np.arctan(w))


def _hall_mach(nu, nu_max):
    """Hall (1975) rational approximation of M(nu) for gamma = 1.4 (max error about 0.05 %)."""
    y = (nu / nu_max) ** (2.0 / 3.0)
    return (1.0 + y * (1.3604 + y * (0.0962 - 0.5127 * y))) / (1.0 - y * (0.6722 + 0.3278 * y))


def inverse_prandtl_meyer(nu_rad, gamma=1.4):
    """Mach number M >= 1 with prandtl_meyer_angle(M, gamma) = nu_rad.

    There is no closed form.  The iteration variable is ``psi = atan(sqrt(M^2 - 1))`` in
    [0, pi/2), in which nu(psi) is smooth, increasing and convex with slope
    ``(k-1) sin^2 psi / (k cos^2 psi + sin^2 psi) <= k - 1``, ``k = (g+1)/(g-1)``, so Newton's
    method converges monotonically once above the root.  Initial guess: Hall's (1975)
    approximation for gamma = 1.4, otherwise the smaller of the two asymptotic estimates
    ``psi = (3 nu / (1 - 1/k))^(1/3)`` (small nu) and ``psi = pi/2 - (nu_max - nu)/(k - 1)``
    (nu near nu_max).  A fixed number of vectorised Newton steps
    (:data:`INVERSE_PM_NEWTON_ITERATIONS`: 3 with Hall's guess, 6 otherwise) follows; the
    round trip is accurate to about 1e-14 rad in nu and 1e-13 relative in M (tested).

    Parameters
    ----------
    nu_rad : array_like
        Prandtl-Meyer angle [rad], 0 <= nu_rad <= nu_max; nu_max gives M = inf.
    gamma : array_like
        Ratio of specific heats, > 1.
    """
    nu = _as_float("nu_rad", nu_rad)
    g = _check_gamma(gamma)
    nu, g = np.broadcast_arrays(nu, g)
    k = _k(g)
    sk = np.sqrt(k)
    nu_max = 0.5 * np.pi * (sk - 1.0)
    bad = (nu < 0) | (nu > nu_max)
    if bad.any():
        i = np.flatnonzero(bad.ravel())[0]
        raise InputError(
            f"nu_rad must be in [0, {float(nu_max.ravel()[i])!r}] (the maximum Prandtl-Meyer "
            f"angle), got {float(nu.ravel()[i])!r}"
        )
    return _blocked(lambda x, y: (_inverse_pm_block(x, y),), nu, g)[0]


def _inverse_pm_block(nu, g):
    """Inverse Prandtl-Meyer function on validated 1-D arrays, 0 <= nu <= nu_max."""
    k = _k(g)
    sk = np.sqrt(k)
    nu_max = 0.5 * np.pi * (sk - 1.0)
    sonic = nu <= 0.0
    infinite = nu >= nu_max
    nus = np.where(sonic | infinite, 0.5 * nu_max, nu)

    half_pi = 0.5 * np.pi
    psi_hi = half_pi - (nu_max - nus) / (k - 1.0)
    psi_lo = np.cbrt(3.0 * nus / (1.0 - 1.0 / k))
    psi = np.minimum(psi_hi, psi_lo)
    hall = np.asarray(g == 1.4)
    if hall.any():
        mh = _hall_mach(nus, nu_max)
        psi = np.where(hall, np.arccos(1.0 / mh), psi)
    psi = np.clip(psi, 1e-8, half_pi)

    n_iter = INVERSE_PM_NEWTON_ITERATIONS["hall" if hall.all() else "generic"]
    for _ in range(n_iter):
        sp = np.sin(psi)
        cp = np.cos(psi)
        s2 = sp * sp
        slope = (k - 1.0) * s2 / (k * cp * cp + s2)
        nu_psi = sk * np.arctan2(sp, sk * cp) - psi
        psi = np.clip(psi - (nu_psi - nus) / slope, 1e-8, half_pi)

    # M = 1/cos(psi) = sqrt(1 + tan^2 psi); 1/cos is accurate also for psi -> pi/2
    mach = 1.0 / np.cos(psi)
    return np.where(sonic, 1.0, np.where(infinite, np.inf, mach))


def expansion(mach, turn_rad, gamma=1.4):
    """Isentropic Prandtl-Meyer expansion of a supersonic stream turned away by ``turn_rad``.

    ``nu2 = nu(M1) + turn``, ``M2 = nu^-1(nu2)`` (Anderson 2003, sec. 4.14), and the isentropic
    ratios ``T2/T1 = (1 + (g-1)/2 M1^2) / (1 + (g-1)/2 M2^2)``, ``p2/p1 = (T2/T1)^(g/(g-1))``,
    ``rho2/rho1 = (T2/T1)^(1/(g-1))`` (NACA 1135, isentropic flow).

    A turn at or beyond ``nu_max - nu(M1)`` expands the flow to vacuum: ``mach2 = inf`` and
    ``p_ratio = rho_ratio = T_ratio = 0``, without error or warning.  At Mach 20-30
    (gamma = 1.4) that limit is only 14.3-9.5 degrees.  A zero turn returns the upstream
    state exactly.

    Parameters
    ----------
    mach : array_like
        Upstream Mach number, > 1.
    turn_rad : array_like
        Expansion turning angle [rad], >= 0 (0 leaves the flow unchanged).
    gamma : array_like
        Ratio of specific heats, > 1.
    """
    m1 = _check_mach(mach)
    turn = _check_nonnegative("turn_rad", turn_rad, "an expansion; compressions go through oblique_shock")
    g = _check_gamma(gamma)
    return Expansion(*_blocked(_expansion_block, m1, turn, g))


def expansion_pressure(mach, turn_rad, gamma=1.4):
    """``p_ratio`` of :func:`expansion`, bit for bit (the same operations), without the
    downstream density (one power fewer): for pressure-only work."""
    m1 = _check_mach(mach)
    turn = _check_nonnegative("turn_rad", turn_rad, "an expansion; compressions go through oblique_shock")
    g = _check_gamma(gamma)
    return _blocked(_expansion_pressure_block, m1, turn, g)[0]


def _expansion_pressure_block(m1, turn, g):
    return _expansion_block(m1, turn, g, full=False)


def _expansion_block(m1, turn, g, full=True):
    """Prandtl-Meyer expansion on validated 1-D arrays (see :func:`expansion`); with
    ``full=False`` only ``(p_ratio,)``."""
    k = _k(g)
    sk = np.sqrt(k)
    nu_max = 0.5 * np.pi * (sk - 1.0)
    w = np.sqrt((m1 - 1.0) * (m1 + 1.0))
    nu2 = sk * np.arctan(w / sk) - np.arctan(w) + turn
    vacuum = nu2 >= nu_max
    m2 = _inverse_pm_block(np.where(vacuum, nu_max, nu2), g)
    finite = ~(vacuum | np.isinf(m2))
    gh = 0.5 * (g - 1.0)
    m2_safe = np.where(finite, m2, 1.0)
    temp = np.where(finite, (1.0 + gh * m1 * m1) / (1.0 + gh * m2_safe * m2_safe), 0.0)
    no_turn = turn == 0.0
    if np.any(no_turn):
        m2 = np.where(no_turn, m1, m2)
        temp = np.where(no_turn, 1.0, temp)
    p = temp ** (g / (g - 1.0))
    if not full:
        return (p,)
    rho = temp ** (1.0 / (g - 1.0))
    return m2, p, rho, temp


# ----------------------------------------------------------------------------------------
# modified Newtonian


def stagnation_pressure_coefficient(mach, gamma=1.4):
    """Cp at the stagnation point behind a normal shock, ``(p02/p_inf - 1) / (g/2 M^2)``, with
    the Rayleigh pitot formula (NACA 1135)
    ``p02/p_inf = ((g+1)^2 M^2 / (4 g M^2 - 2 (g-1)))^(g/(g-1)) (1 - g + 2 g M^2)/(g+1)``.
    Anderson (2006) sec. 3.2; tends to 1.839 as M -> inf for gamma = 1.4."""
    m = _check_mach(mach)
    g = _check_gamma(gamma)
    msq = m * m
    pitot = ((g + 1.0) ** 2 * msq / (4.0 * g * msq - 2.0 * (g - 1.0))) ** (g / (g - 1.0)) * (
        (1.0 - g + 2.0 * g * msq) / (g + 1.0)
    )
    return _out((pitot - 1.0) / (0.5 * g * msq))


def newtonian_cp(theta_rad, mach, gamma=1.4):
    """Modified-Newtonian pressure coefficient ``Cp = Cp_max sin^2(theta)`` for
    ``theta > 0``, 0 on shadowed surfaces (``theta <= 0``); Anderson (2006) sec. 3.2.

    Parameters
    ----------
    theta_rad : array_like
        Local inclination of the surface to the freestream [rad], in [-pi/2, pi/2]
        (positive: windward, the flow impinges on the surface).
    mach : array_like
        Freestream Mach number, > 1.
    gamma : array_like
        Ratio of specific heats, > 1.
    """
    th = _as_float("theta_rad", theta_rad)
    bad = np.abs(th) > 0.5 * np.pi * (1.0 + 1e-12)
    if bad.any():
        raise InputError(f"theta_rad must be in [-pi/2, pi/2], got {float(th[bad].ravel()[0])!r}")
    cp_max = np.asarray(stagnation_pressure_coefficient(mach, gamma))
    sn = np.sin(th)
    return _out(np.where(th > 0, cp_max * sn * sn, 0.0))
