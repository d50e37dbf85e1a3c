"""US Standard Atmosphere 1976, 0 to 86 km geometric altitude, vectorised.

Reference: *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 (NOAA, NASA, USAF), Part 1:
the seven geopotential layers of Table 4 with the hydrostatic equation integrated in closed form
(Eqs. 33a/33b), geopotential altitude from Eq. 18, speed of sound from Eq. 50 and dynamic
viscosity from Sutherland's law, Eq. 51.

The molecular-weight ratio M/M0 that the standard applies between 80 and 86 km (at most
3e-4) is taken as 1, as JSBSim does; everything else follows the standard. The module is
small and self-contained because the maintained Python packages that implement the 1976
standard stop below 86 km; a test checks it against JSBSim's own atmosphere.

All quantities SI: altitude in metres (geometric, above mean sea level), kelvin, pascal,
kg/m^3, m/s, Pa s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsv_jsbsim.aero.validity import ALTITUDE_RANGE_M
from hsv_jsbsim.aero.validity import check_altitude as _check_altitude
from hsv_jsbsim.errors import check_finite
from hsv_jsbsim.units import G0_M_S2

#: Ratio of specific heats of air [-].
GAMMA_AIR = 1.4
#: Universal gas constant used by the 1976 standard [J/(kmol K)].
R_UNIVERSAL = 8314.32
#: Sea-level mean molecular weight of air [kg/kmol].
MOLAR_MASS_AIR = 28.9644
#: Specific gas constant of air [J/(kg K)].
R_AIR = R_UNIVERSAL / MOLAR_MASS_AIR
#: Standard gravity [m/s^2] (:data:`hsv_jsbsim.units.G0_M_S2`).
G0 = G0_M_S2
#: Effective Earth radius for geopotential altitude [m] (1976 standard).
EARTH_RADIUS_M = 6356766.0
#: Highest geometric altitude covered [m] (:data:`hsv_jsbsim.aero.validity.ALTITUDE_RANGE_M`).
MAX_ALTITUDE_M = ALTITUDE_RANGE_M[1]

# Layer bases in geopotential metres and lapse rates in K/m (Table 4 of the standard).
_H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
_LAPSE = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])
_T0_K = 288.15
_P0_PA = 101325.0


def _layer_bases():
    """Base temperature and pressure of each layer, integrated from sea level."""
    t_base = np.empty_like(_H_BASE)
    p_base = np.empty_like(_H_BASE)
    t_base[0], p_base[0] = _T0_K, _P0_PA
    for i in range(1, len(_H_BASE)):
        dh = _H_BASE[i] - _H_BASE[i - 1]
        t_base[i], p_base[i] = _layer_state(t_base[i - 1], p_base[i - 1], _LAPSE[i - 1], dh)
    return t_base, p_base


def _layer_state(t_b, p_b, lapse, dh):
    """Temperature and pressure a geopotential height ``dh`` above a layer base (Eq. 33)."""
    t = t_b + lapse * dh
    gradient = lapse != 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        p_grad = p_b * (t_b / t) ** (G0 / (R_AIR * np.where(gradient, lapse, 1.0)))
    p_iso = p_b * np.exp(-G0 * dh / (R_AIR * t_b))
    return t, np.where(gradient, p_grad, p_iso)


_T_BASE, _P_BASE = _layer_bases()


@dataclass(frozen=True)
class Atmosphere:
    """Atmospheric state at one or more altitudes (arrays of the input's shape)."""

    altitude_m: np.ndarray
    temperature_K: np.ndarray
    pressure_Pa: np.ndarray
    density_kg_m3: np.ndarray
    speed_of_sound_m_s: np.ndarray
    dynamic_viscosity_Pa_s: np.ndarray


def geopotential_altitude_m(altitude_m):
    """Geopotential altitude [m'] of a geometric altitude [m] (1976 standard, Eq. 18)."""
    z = np.asarray(altitude_m, dtype=float)
    return EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z)


def check_altitude(altitude_m, name="altitude_m"):
    """Return ``altitude_m`` as a float array, raising InputError outside 0-86 km
    (:func:`hsv_jsbsim.aero.validity.check_altitude`)."""
    return _check_altitude(altitude_m, name)


def atmosphere(altitude_m) -> Atmosphere:
    """US Standard Atmosphere 1976 at geometric ``altitude_m`` [m], 0 to 86 km.

    Vectorised over any array shape. Raises :class:`~hsv_jsbsim.errors.InputError` for a
    non-finite altitude or one outside 0-86 km.
    """
    z = check_altitude(altitude_m)
    h = geopotential_altitude_m(z)
    layer = np.clip(np.searchsorted(_H_BASE, h, side="right") - 1, 0, len(_H_BASE) - 1)
    t, p = _layer_state(_T_BASE[layer], _P_BASE[layer], _LAPSE[layer], h - _H_BASE[layer])
    rho = p / (R_AIR * t)
    a = np.sqrt(GAMMA_AIR * R_AIR * t)
    return Atmosphere(z, t, p, rho, a, sutherland_viscosity_Pa_s(t))


def sutherland_viscosity_Pa_s(temperature_K):
    """Dynamic viscosity of air [Pa s] by Sutherland's law, mu = 1.458e-6 T^1.5 / (T + 110.4)
    (US Standard Atmosphere 1976, Eq. 51); vectorised over ``temperature_K`` [K]."""
    t = np.asarray(temperature_K, dtype=float)
    return 1.458e-6 * t**1.5 / (t + 110.4)


def dynamic_pressure_Pa(altitude_m, mach):
    """Freestream dynamic pressure q = gamma p M^2 / 2 [Pa] at ``altitude_m`` and ``mach``."""
    atm = atmosphere(altitude_m)
    m = check_finite("mach", mach)
    return 0.5 * GAMMA_AIR * atm.pressure_Pa * m**2
