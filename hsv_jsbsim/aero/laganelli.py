"""Laganelli's correlation of the rms wall-pressure fluctuation under a turbulent boundary layer.

Laganelli, Martellucci & Shaw, "Prediction of surface pressure fluctuations in hypersonic
turbulent boundary layers", AIAA J. 21(4), 1983, 495-502::

    p_rms / q_e = 0.006 / F,   F = 0.5 + (Tw/Te) (0.5 + 0.09 M_e^2) + 0.04 M_e^2,

with q_e = rho_e V_e^2 / 2 the local (boundary-layer edge) dynamic pressure; at Tw/Te = 1 this is
Wei & Huang's Eq. 1, ``p_rms = 0.003 rho_e V_e^2 / (1 + 0.13 M_e^2)``.  It is a local-flow
correlation: the aero database stores it per facet (``prms_over_qbar``), and
:mod:`hsv_jsbsim.prms.levels` builds the fluctuating moments on it.
"""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.errors import InputError

__all__ = ["P_REF_PA", "laganelli_factor", "prms", "spl_db"]

#: Reference pressure for the sound pressure level [Pa] (20 micropascal).
P_REF_PA = 20e-6

def _nonneg(name, value, allow_inf=False):
    arr = np.asarray(value, dtype=float)
    if np.isnan(arr).any() or (not allow_inf and np.isinf(arr).any()):
        raise InputError(f"{name} must be finite, got {float(arr[~np.isfinite(arr)].ravel()[0])!r}")
    if (arr < 0).any():
        raise InputError(f"{name} must be >= 0, got {float(arr[arr < 0].ravel()[0])!r}")
    return arr


def laganelli_factor(mach, wall_temperature_ratio=1.0):
    """Laganelli's compressibility / heat-transfer factor
    ``F = 0.5 + (Tw/Te)(0.5 + 0.09 M^2) + 0.04 M^2`` (Laganelli et al. 1983); 1 + 0.13 M^2 at
    Tw/Te = 1.  ``mach`` may be inf (vacuum), which gives F = inf."""
    m = _nonneg("mach", mach, allow_inf=True)
    tw = _nonneg("wall_temperature_ratio", wall_temperature_ratio)
    msq = m * m
    return 0.5 + tw * (0.5 + 0.09 * msq) + 0.04 * msq


def prms(rho, velocity, mach, wall_temperature_ratio=1.0):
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
    wall_temperature_ratio : array_like
        Tw / Te, >= 0; 1 gives the paper's formula.

    All arguments broadcast.  The formula is linear in rho_e V_e^2, so ratios (rho_e/rho_inf,
    V_e/V_inf) give p_rms / (rho_inf V_inf^2).
    """
    r = _nonneg("rho", rho)
    v = _nonneg("velocity", velocity)
    f = laganelli_factor(mach, wall_temperature_ratio)
    with np.errstate(invalid="ignore"):
        out = 0.003 * r * v * v / f
    return np.where(np.isinf(f), 0.0, out)


def spl_db(prms_pa):
    """Sound pressure level [dB re 20 uPa] of an rms pressure [Pa]: ``20 log10(p_rms / 20e-6)``
    (-inf for p_rms = 0)."""
    p = _nonneg("prms_pa", prms_pa)
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(p / P_REF_PA)
