"""Names shared across the chain: control channels, aerodynamic coefficients, derivatives.

One definition each, used by the facet-flow code, the aero database, the JSBSim aircraft
writer, the lateral model and the exports, so that a name means the same thing everywhere.
Signs follow JSBSim (``docs/conventions.md``): beta > 0 with the wind from the right,
Cn_beta > 0 weathercock-stable, a positive deflection of a channel as JSBSim's FCS has it.
"""

from __future__ import annotations

__all__ = [
    "CHANNELS",
    "BODY_COEFFICIENTS",
    "WIND_COEFFICIENTS",
    "COEFFICIENTS",
    "STABILITY_DERIVATIVES",
    "DAMPING_DERIVATIVES",
    "DAMPING_NAMES",
    "RATE_NAMES",
]

#: Control channels, in table order (the FCS commands ``fcs/<channel>-cmd-deg``).
CHANNELS = ("elevator", "aileron", "rudder")
#: Body-axis force and moment coefficients (JSBSim axes X, Y, Z, ROLL, PITCH, YAW).
BODY_COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
#: Wind-axis lift and drag coefficients.
WIND_COEFFICIENTS = ("CL", "CD")
#: Every coefficient of the aero database.
COEFFICIENTS = BODY_COEFFICIENTS + WIND_COEFFICIENTS
#: Static stability derivatives: name -> (coefficient, angle).
STABILITY_DERIVATIVES = {
    "CY_beta": ("CY", "beta"),
    "Cl_beta": ("Cl", "beta"),
    "Cn_beta": ("Cn", "beta"),
    "CL_alpha": ("CL", "alpha"),
    "CD_alpha": ("CD", "alpha"),
    "Cm_alpha": ("Cm", "alpha"),
}
#: Damping derivatives: name -> (coefficient, rate index 0 = p b/2V, 1 = q c/2V, 2 = r b/2V).
DAMPING_DERIVATIVES = {
    "Cl_p": ("Cl", 0),
    "Cl_r": ("Cl", 2),
    "Cn_p": ("Cn", 0),
    "Cn_r": ("Cn", 2),
    "CY_p": ("CY", 0),
    "CY_r": ("CY", 2),
    "Cm_q": ("Cm", 1),
    "CZ_q": ("CZ", 1),
    "CX_q": ("CX", 1),
}
#: The damping-derivative names in table order.
DAMPING_NAMES = tuple(DAMPING_DERIVATIVES)
#: The non-dimensional rates the damping derivatives are taken with respect to.
RATE_NAMES = ("p b/2V", "q c/2V", "r b/2V")
