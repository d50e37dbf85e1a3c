"""Laganelli's correlation of the rms wall-pressure fluctuation under a turbulent boundary layer.

Laganelli, Martellucci & Shaw, "Prediction of surface pressure fluctuations in hypersonic
turbulent boundary layers", AIAA J. 21(4), 1983, 495-502::

    p_rms / q_e = 0.006 / F,   F = 0.5 + (Tw/Te) (0.5 + 0.09 M_e^2) + 0.04 M_e^2,

with q_e = rho_e V_e^2 / 2 the local (boundary-layer edge) dynamic pressure; at Tw/Te = 1 this is
Wei & Huang's Eq. 1, ``p_rms = 0.003 rho_e V_e^2 / (1 + 0.13 M_e^2)``.  It is a local-flow
correlation: the aero database stores it per facet (``prms_over_qbar``), and
:mod:`hsv_jsbsim.prms.levels` builds the fluctuating moments on it.

The wall temperature T_w enters only through F.  Three wall models (:data:`WALL_MODELS`,
:func:`wall_temperature_ratio_of`):

* ``wall="paper"`` (the default everywhere): T_w/T_e = 1, Eq. 1 as printed;
* ``wall="adiabatic"``: the recovery (adiabatic-wall) temperature of a turbulent flat plate,
  T_w/T_e = T_aw/T_e = 1 + r (gamma - 1)/2 M_e^2 with r = Pr^(1/3) = 0.89
  (:func:`hsv_jsbsim.aero.boundary_layer.adiabatic_wall_temperature_ratio`), at the facet's own
  edge Mach number; a hot wall makes F larger and p_rms smaller (about 14 dB at Mach 5, 10 km);
* ``wall_temperature_K=T_w``: a given wall temperature [K], T_w/T_e from the local edge
  temperature T_e.
"""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.aero.boundary_layer import RECOVERY_FACTOR_TURBULENT, adiabatic_wall_temperature_ratio
from hsv_jsbsim.errors import InputError

__all__ = ["P_REF_PA", "WALL_MODELS", "laganelli_factor", "prms", "spl_db", "wall_temperature_ratio_of"]

#: Wall models of :func:`wall_temperature_ratio_of` ("paper": T_w/T_e = 1, Eq. 1 as printed;
#: "adiabatic": the turbulent recovery temperature at the local edge Mach number).
WALL_MODELS = ("paper", "adiabatic")

#: Reference pressure for the sound pressure level [Pa] (20 micropascal).
P_REF_PA = 20e-6


def _nonneg(name, value, allow_inf=False):
    arr = np.asarray(value, dtype=float)
    if np.isnan(arr).any() or (not allow_inf and np.isinf(arr).any()):
        raise InputError(f"{name} must be finite, got {float(arr[~np.isfinite(arr)].ravel()[0])!r}")
    if (arr < 0).any():
        raise InputError(f"{name} must be >= 0, got {float(arr[arr < 0].ravel()[0])!r}")
    return arr


def wall_temperature_ratio_of(
    mach,
    wall_temperature_ratio=None,
    wall=None,
    wall_temperature_K=None,
    edge_temperature_K=None,
    gamma=1.4,
    recovery=RECOVERY_FACTOR_TURBULENT,
):
    """T_w/T_e [-] of the wall at the local edge Mach number ``mach`` (broadcast): the wall
    arguments of :func:`prms` and of :mod:`hsv_jsbsim.prms.levels`.

    At most one way of giving the wall (none: ``wall="paper"``):

    * ``wall_temperature_ratio``: T_w/T_e itself (>= 0);
    * ``wall_temperature_K``: T_w [K] (> 0), divided by ``edge_temperature_K`` (T_e [K], > 0,
      needed then);
    * ``wall`` (when neither of the above is given): ``"paper"`` gives 1 (Wei & Huang's Eq. 1 as
      printed), ``"adiabatic"`` the turbulent recovery temperature
      T_aw/T_e = 1 + r (gamma - 1)/2 M_e^2, r = ``recovery`` (default 0.89 = Pr^(1/3), Pr = 0.71).

    ``mach`` may be inf (a facet expanded to vacuum): the adiabatic ratio is then inf, and so is F
    (p_rms = 0).  InputError names an unknown ``wall``, two ways given at once, or a bad value.
    """
    ratio = wall_temperature_ratio
    given = [
        n for n, v in (("wall_temperature_ratio", ratio), ("wall_temperature_K", wall_temperature_K)) if v is not None
    ]
    if len(given) > 1 or (given and wall not in (None, "paper")):
        raise InputError(
            f"give the wall one way: wall={wall!r}, " + ", ".join(f"{n}=..." for n in given) + " (choose one)"
        )
    if ratio is not None:
        return _nonneg("wall_temperature_ratio", ratio)
    if wall_temperature_K is not None:
        tw = _nonneg("wall_temperature_K", wall_temperature_K)
        if (tw <= 0).any():
            raise InputError(f"wall_temperature_K must be > 0 K, got {float(tw[tw <= 0].ravel()[0])!r}")
        if edge_temperature_K is None:
            raise InputError("wall_temperature_K needs the edge temperature edge_temperature_K [K]")
        te = _nonneg("edge_temperature_K", edge_temperature_K, allow_inf=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(te > 0, tw / np.where(te > 0, te, 1.0), np.inf)
    wall = "paper" if wall is None else wall
    if wall not in WALL_MODELS:
        raise InputError(f"unknown wall model {wall!r}; choose one of {WALL_MODELS} or give wall_temperature_K")
    m = _nonneg("mach", mach, allow_inf=True)
    if wall == "paper":
        return np.ones_like(m)
    return adiabatic_wall_temperature_ratio(m, gamma, recovery)


def laganelli_factor(mach, wall_temperature_ratio=1.0):
    """Laganelli's compressibility / heat-transfer factor
    ``F = 0.5 + (Tw/Te)(0.5 + 0.09 M^2) + 0.04 M^2`` (Laganelli et al. 1983); 1 + 0.13 M^2 at
    Tw/Te = 1 (give other walls through :func:`wall_temperature_ratio_of`).  ``mach`` may be inf
    (vacuum), which gives F = inf."""
    m = _nonneg("mach", mach, allow_inf=True)
    tw = _nonneg("wall_temperature_ratio", wall_temperature_ratio, allow_inf=True)
    msq = m * m
    with np.errstate(invalid="ignore"):
        f = 0.5 + tw * (0.5 + 0.09 * msq) + 0.04 * msq
    # NaN only from 0 * inf (T_w/T_e = 0 at M = inf, or M = 0 with an infinite ratio): F = inf
    return np.where(np.isnan(f), np.inf, f) if np.isnan(f).any() else f


def prms(
    rho,
    velocity,
    mach,
    wall_temperature_ratio=None,
    *,
    wall=None,
    wall_temperature_K=None,
    edge_temperature_K=None,
    gamma=1.4,
):
    """Rms surface pressure fluctuation [Pa] under a turbulent boundary layer,
    ``p_rms = 0.006 (rho_e V_e^2 / 2) / F`` (Laganelli et al. 1983; Wei & Huang Eq. 1 at
    Tw/Te = 1: ``0.003 rho_e V_e^2 / (1 + 0.13 M_e^2)``).

    Parameters
    ----------
    rho : array_like
        Local (boundary-layer edge) density rho_e [kg/m^3], >= 0.
    velocity : array_like
        Local edge speed V_e [m/s], >= 0.
    mach : array_like
        Local edge Mach number M_e, >= 0 (inf allowed: a facet in vacuum, p_rms = 0).
    wall_temperature_ratio : array_like, optional
        Tw / Te, >= 0; 1 gives the paper's formula.
    wall : {"paper", "adiabatic"}, optional
        A wall model instead of a ratio (:func:`wall_temperature_ratio_of`); default "paper".
    wall_temperature_K, edge_temperature_K : array_like, optional
        A given wall temperature T_w [K] and the local edge temperature T_e [K] it is divided by.
    gamma : float
        Ratio of specific heats of the adiabatic wall's recovery temperature.

    The wall is given one way at most (InputError otherwise); none gives Tw/Te = 1.  All
    arguments broadcast.  The formula is linear in rho_e V_e^2, so ratios (rho_e/rho_inf,
    V_e/V_inf) give p_rms / (rho_inf V_inf^2).
    """
    r = _nonneg("rho", rho)
    v = _nonneg("velocity", velocity)
    tw = wall_temperature_ratio_of(mach, wall_temperature_ratio, wall, wall_temperature_K, edge_temperature_K, gamma)
    f = laganelli_factor(mach, tw)
    with np.errstate(invalid="ignore"):
        out = 0.003 * r * v * v / f
    return np.where(np.isinf(f), 0.0, out)


def spl_db(prms_pa):
    """Sound pressure level [dB re 20 uPa] of an rms pressure [Pa]: ``20 log10(p_rms / 20e-6)``
    (-inf for p_rms = 0)."""
    p = _nonneg("prms_pa", prms_pa)
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(p / P_REF_PA)
