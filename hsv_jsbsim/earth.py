"""The Earth JSBSim flies over: WGS84 ellipsoid, J2 gravity and rotation (one definition).

JSBSim's default gravity model is the WGS84 J2 model (``FGInertia::GetGravityJ2``):
the gravitational acceleration at a distance r from the Earth's centre and geocentric
latitude phi has the ECEF components (k = 3/2 J2 (a/r)^2)::

    g_equatorial = GM/r^2 (1 + k (1 - 5 sin^2 phi)) cos(phi)
    g_polar      = GM/r^2 (1 + k (3 - 5 sin^2 phi)) sin(phi)

(Vallado, *Fundamentals of Astrodynamics*, sec. 8.6.1), so at the equator (every run of this
package starts at latitude 0) g = GM/r^2 (1 + k) with r = a + h.  Only gravitation: the centrifugal
term of the Earth's rotation (:data:`OMEGA_EARTH_RAD_S`) is separate, as in JSBSim.

Measured against JSBSim's own ``accelerations/gravity-ft_sec2`` on a loaded aircraft in
``tests/test_simulation.py`` (see also ``docs/jsbsim_facts.md``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["GM_M3_S2", "WGS84_A_M", "WGS84_B_M", "J2", "OMEGA_EARTH_RAD_S", "gravity_m_s2"]

#: Earth's gravitational parameter [m^3/s^2] (WGS84, as JSBSim 1.3: 14.0764417572e15 ft^3/s^2).
GM_M3_S2 = 3.986004418e14
#: WGS84 semi-major (equatorial) axis [m].
WGS84_A_M = 6378137.0
#: WGS84 semi-minor (polar) axis [m].
WGS84_B_M = 6356752.3142
#: Second zonal harmonic of the Earth's gravity field (JSBSim's value).
J2 = 1.0826266836e-3
#: Earth's rotation rate [rad/s] (JSBSim's value).
OMEGA_EARTH_RAD_S = 7.292115e-5


def gravity_m_s2(altitude_m, latitude_deg=0.0):
    """Magnitude of the J2 gravitational acceleration [m/s^2] at ``altitude_m`` [m] above the
    WGS84 ellipsoid at geodetic latitude ``latitude_deg`` [deg] (arrays broadcast).

    At the equator r = a + h exactly; elsewhere the point is placed on the ellipsoid normal
    (geodetic to ECEF) and its geocentric latitude used in the J2 formula of the module
    docstring; JSBSim's ``accelerations/gravity-ft_sec2`` is this magnitude.
    """
    h = np.asarray(altitude_m, dtype=float)
    lat = np.radians(np.asarray(latitude_deg, dtype=float))
    e2 = 1.0 - (WGS84_B_M / WGS84_A_M) ** 2
    n = WGS84_A_M / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    rho = (n + h) * np.cos(lat)
    z = (n * (1.0 - e2) + h) * np.sin(lat)
    r = np.hypot(rho, z)
    s = z / r
    c = rho / r
    k = 1.5 * J2 * (WGS84_A_M / r) ** 2
    gm_r2 = GM_M3_S2 / r**2
    equatorial = gm_r2 * (1.0 + k * (1.0 - 5.0 * s * s)) * c
    polar = gm_r2 * (1.0 + k * (3.0 - 5.0 * s * s)) * s
    g = np.hypot(equatorial, polar)
    return g[()] if g.ndim == 0 else g
