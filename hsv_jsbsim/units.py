"""Units and frames: the one place every conversion factor and axis convention is defined.

The package works in SI (m, kg, s, N, Pa, K, rad); degrees appear only at the edges, in names
ending in ``_deg``.  JSBSim works in English units and in its own structural frame, so every
module that talks to JSBSim converts with the exact factors below (NIST SP 811: the
international foot, the avoirdupois pound, standard gravity), never with its own literals.

Frames (``docs/conventions.md`` draws them):

* **body axes** (this package, flight dynamics): x forward, y right, z down;
* **JSBSim structural frame** (``<location unit="M">`` in the aircraft file): x aft, y right,
  z up, origin at the nose; :func:`body_to_structural` / :func:`structural_to_body` convert
  positions (a rotation of pi about y, the same map both ways).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "FT_M",
    "LBF_N",
    "SLUG_KG",
    "SLUG_FT2_KG_M2",
    "LBFFT_NM",
    "PSF_PA",
    "G0_M_S2",
    "DEG_PER_RAD",
    "RAD_PER_DEG",
    "body_to_structural",
    "structural_to_body",
]

#: Standard gravity [m/s^2] (defines the pound-force; also JSBSim's and the US 1976 g0).
G0_M_S2 = 9.80665
#: International foot [m].
FT_M = 0.3048
#: Pound-force [N] (avoirdupois pound 0.45359237 kg times standard gravity).
LBF_N = 0.45359237 * G0_M_S2
#: Slug [kg] (1 lbf s^2 / ft).
SLUG_KG = LBF_N / FT_M
#: Slug ft^2 [kg m^2] (moments of inertia).
SLUG_FT2_KG_M2 = SLUG_KG * FT_M**2
#: Pound-force foot [N m] (moments).
LBFFT_NM = LBF_N * FT_M
#: Pound-force per square foot [Pa] (dynamic pressure).
PSF_PA = LBF_N / FT_M**2
#: Degrees per radian, radians per degree.
DEG_PER_RAD = 180.0 / math.pi
RAD_PER_DEG = math.pi / 180.0


def body_to_structural(xyz_body_m) -> np.ndarray:
    """Body axes (x forward, y right, z down) [m] -> JSBSim structural frame (x aft, y right,
    z up) [m]; any leading shape ``(3, ...)``.  ``+ 0.0`` turns ``-0.0`` into ``0.0`` so that
    written files do not carry negative zeros."""
    x, y, z = np.asarray(xyz_body_m, dtype=float)
    return np.array([-x, y, -z]) + 0.0


def structural_to_body(xyz_structural_m) -> np.ndarray:
    """JSBSim structural frame -> body axes [m] (the inverse of :func:`body_to_structural`,
    which is its own inverse)."""
    return body_to_structural(xyz_structural_m)
