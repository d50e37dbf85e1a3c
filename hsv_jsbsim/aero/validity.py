"""The flight conditions the models hold for: the one place their ranges are defined.

Every command and library entry point that takes a flight condition checks it here, and a value
outside is refused with an :class:`~hsv_jsbsim.errors.InputError` naming the value and the range
(``hsv`` prints it as one line, exit status 2), before anything is computed.

* **geometric altitude**, 0 to 86 000 m (:data:`ALTITUDE_RANGE_M`, :func:`check_altitude`): the
  US Standard Atmosphere 1976 (:mod:`hsv_jsbsim.aero.atmosphere`), whose seven layers end at
  86 km, where the molecular weight stops being constant;
* **freestream Mach number**, above 1 and at most 30 (:data:`MACH_RANGE`, :func:`check_mach`): the
  facet flow (:mod:`hsv_jsbsim.aero.facetflow`: oblique shock, Prandtl-Meyer expansion, modified
  Newtonian) is a supersonic theory; Mach 30 is above circular orbital speed everywhere in the
  atmosphere model (at least 30 x 274 m/s = 8.2 km/s > 7.9 km/s), so no vehicle flying in it
  goes faster;
* **angle of attack and sideslip**, below 90 deg in size (:data:`ANGLE_LIMIT_DEG`, checked by
  :func:`hsv_jsbsim.aero.facetflow.check_conditions`): the inclination of each face to the flow.

The gas is perfect with gamma = 1.4 over the whole range, as in Wei & Huang: real-gas effects
(vibrational excitation from about Mach 6-8, dissociation beyond) are not modelled, and the
numbers at high Mach carry that assumption.  The JSBSim aircraft's tables cover a narrower box
(Mach 5 to 25: :func:`hsv_jsbsim.batch.envelope.flight_envelope`), which ``hsv simulate``,
``hsv lateral`` and ``hsv mc`` check as well.
"""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.errors import InputError, check_finite

__all__ = [
    "ALTITUDE_RANGE_M",
    "MACH_RANGE",
    "ANGLE_LIMIT_DEG",
    "check_altitude",
    "check_mach",
]

#: Geometric altitudes [m] of the US Standard Atmosphere 1976 model, both ends included.
ALTITUDE_RANGE_M = (0.0, 86000.0)
#: Freestream Mach numbers of the facet-flow model: above the lower end (supersonic), up to and
#: including the upper end.
MACH_RANGE = (1.0, 30.0)
#: |alpha| and |beta| [deg] must stay below this.
ANGLE_LIMIT_DEG = 90.0


def check_altitude(altitude_m, name: str = "altitude_m") -> np.ndarray:
    """``altitude_m`` [m] as a float array; InputError if not finite or outside
    :data:`ALTITUDE_RANGE_M` (the US Standard Atmosphere 1976)."""
    z = check_finite(name, altitude_m)
    lo, hi = ALTITUDE_RANGE_M
    bad = (z < lo) | (z > hi)
    if np.any(bad):
        raise InputError(
            f"{name} = {float(z[bad].ravel()[0])!r} m is outside the US Standard Atmosphere 1976 "
            f"range {lo:.0f} to {hi:.0f} m"
        )
    return z


def check_mach(mach, name: str = "mach") -> np.ndarray:
    """``mach`` [-] as a float array; InputError if not finite or outside :data:`MACH_RANGE`
    (supersonic, at most Mach 30)."""
    m = check_finite(name, mach)
    lo, hi = MACH_RANGE
    bad = (m <= lo) | (m > hi)
    if np.any(bad):
        raise InputError(
            f"{name} = {float(m[bad].ravel()[0])!r} is outside the facet-flow model's range "
            f"{lo:g} < Mach <= {hi:g} (oblique-shock / Prandtl-Meyer theory: supersonic only; "
            f"Mach {hi:g} is above orbital speed in the atmosphere)"
        )
    return m
