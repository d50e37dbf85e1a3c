"""Trims and derivatives of the JSBSim aircraft's tables (no JSBSim needed).

:class:`StaticAero` evaluates the aircraft's static coefficients as its multilinear JSBSim
tables give them (channel mixing, limits and JSBSim's clamping included);
:func:`vertical_trim` (level flight over the round, rotating Earth), :func:`pitch_trim_elevator`
(Cm = 0) and :func:`short_period_derivatives` (for the pitch SAS of
:mod:`hsv_jsbsim.stability.sas`) solve on them.  The trims of a loaded JSBSim FDM are in
:mod:`hsv_jsbsim.jsbsim.trim`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq, least_squares

from hsv_jsbsim.aero.atmosphere import atmosphere
from hsv_jsbsim.aero.components import channel_limits, check_components
from hsv_jsbsim.earth import OMEGA_EARTH_RAD_S, WGS84_A_M, gravity_m_s2
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS

__all__ = ["StaticAero", "static_coefficients", "vertical_trim", "pitch_trim_elevator", "short_period_derivatives"]


class StaticAero:
    """The aircraft's static coefficients as its JSBSim tables give them (prepared once).

    Multilinear interpolation of the body table over (Mach, alpha, beta) plus each surface's
    table at its own deflection (channel mixing, then the channel and surface limits), with the
    lookups clamped to the grid as JSBSim clamps them.
    """

    def __init__(self, vehicle, components):
        self.vehicle = vehicle
        self.axes, body, surfaces, _ = check_components(vehicle, components)
        ax = self.axes
        grid3 = (ax["mach"], ax["alpha"], ax["beta"])
        self._body = {c: RegularGridInterpolator(grid3, body[c]) for c in BODY_COEFFICIENTS}
        self._surf = {
            s.name: {c: RegularGridInterpolator(grid3 + (ax["deflection"],), surfaces[s.name][c]) for c in BODY_COEFFICIENTS}
            for s in vehicle.control_surfaces
        }
        self._limits = {c: channel_limits(vehicle, c) for c in CHANNELS}

    def __call__(self, mach, alpha_deg, beta_deg, **channels_deg) -> dict[str, np.ndarray]:
        """``{CX, CY, CZ, Cl, Cm, Cn}`` at broadcast (mach, alpha_deg, beta_deg) and channel deflections [deg]."""
        ax = self.axes
        for key in channels_deg:
            if key not in CHANNELS:
                raise InputError(f"unknown channel {key!r} (channels are {', '.join(CHANNELS)})")
        arrays = np.broadcast_arrays(
            *(np.asarray(x, dtype=float) for x in (mach, alpha_deg, beta_deg)),
            *(np.asarray(channels_deg.get(c, 0.0), dtype=float) for c in CHANNELS),
        )
        m, a, b = arrays[:3]
        shape = m.shape
        pts3 = np.stack(
            [np.clip(x, ax[k][0], ax[k][-1]).ravel() for x, k in ((m, "mach"), (a, "alpha"), (b, "beta"))], axis=-1
        )
        chans = {}
        for c, v in zip(CHANNELS, arrays[3:]):
            chans[c] = np.clip(v, *self._limits[c]) if self._limits[c] is not None else v
        out = {c: self._body[c](pts3) for c in BODY_COEFFICIENTS}
        for s in self.vehicle.control_surfaces:
            d = np.clip(s.surface_deflection_deg(**chans), *s.deflection_limits_deg)
            d = np.clip(np.broadcast_to(d, shape), ax["deflection"][0], ax["deflection"][-1]).ravel()
            pts4 = np.concatenate([pts3, d[:, None]], axis=-1)
            for c in BODY_COEFFICIENTS:
                out[c] = out[c] + self._surf[s.name][c](pts4)
        return {c: v.reshape(shape) for c, v in out.items()}


def static_coefficients(vehicle, components, mach, alpha_deg, beta_deg, **channels_deg) -> dict[str, np.ndarray]:
    """The aircraft's static coefficients ``{CX, CY, CZ, Cl, Cm, Cn}`` as its JSBSim tables give them.

    See :class:`StaticAero` (prepare one to evaluate many times).  Channel keywords:
    ``elevator``, ``aileron``, ``rudder`` [deg]; vectorised over broadcast inputs.
    """
    return StaticAero(vehicle, components)(mach, alpha_deg, beta_deg, **channels_deg)


def static_coefficients(vehicle, components, mach, alpha_deg, beta_deg, **channels_deg) -> dict[str, np.ndarray]:
    """The aircraft's static coefficients ``{CX, CY, CZ, Cl, Cm, Cn}`` as its JSBSim tables give them.

    See :class:`StaticAero` (prepare one to evaluate many times).  Channel keywords:
    ``elevator``, ``aileron``, ``rudder`` [deg]; vectorised over broadcast inputs.
    """
    return StaticAero(vehicle, components)(mach, alpha_deg, beta_deg, **channels_deg)


def vertical_trim(vehicle, components, altitude_m: float, mach: float) -> tuple[float, float]:
    """Angle of attack and elevator [deg] for level flight (flight-path angle 0) heading north at the equator.

    Solves ``qbar S CL(alpha, elevator) = m (g(h) - (V^2 + (omega r)^2) / r)`` (lift balancing
    weight minus the centrifugal term of the flight over the rotating, round Earth; g from the
    WGS84 J2 gravity JSBSim uses, :func:`hsv_jsbsim.earth.gravity_m_s2`) and ``Cm(alpha, elevator) = 0`` at beta 0 on the aircraft's own
    tables (:func:`static_coefficients`), with ``CL = CX sin(alpha) - CZ cos(alpha)``.  An
    approximate starting trim for the scripts; a run's own drift is what to report.  Raises
    InputError if no trim exists inside the database and the elevator's limits.
    """
    atm = atmosphere(altitude_m)
    v = float(mach) * float(atm.speed_of_sound_m_s)
    qbar = 0.5 * float(atm.density_kg_m3) * v * v
    r = WGS84_A_M + float(altitude_m)
    g = float(gravity_m_s2(altitude_m))
    mass = vehicle.mass_properties().mass
    cl_needed = mass * (g - (v * v + (OMEGA_EARTH_RAD_S * r) ** 2) / r) / (qbar * vehicle.s_ref_m2)
    aero = StaticAero(vehicle, components)
    axes = aero.axes
    lim = channel_limits(vehicle, "elevator") or (0.0, 0.0)
    lo = np.array([axes["alpha"][0], lim[0]])
    hi = np.array([axes["alpha"][-1], lim[1]])

    def residual(x):
        c = aero(mach, x[0], 0.0, elevator=x[1])
        al = math.radians(x[0])
        cl = c["CX"] * math.sin(al) - c["CZ"] * math.cos(al)
        return np.array([float(cl) - cl_needed, float(c["Cm"])])

    if lim[0] == lim[1]:
        lo[1], hi[1] = -1e-9, 1e-9
    best = None
    for a0 in np.linspace(lo[0], hi[0], 7)[1:-1]:
        sol = least_squares(residual, [a0, 0.0], bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    res = residual(best.x)
    if not (abs(res[0]) <= 1e-6 * max(1.0, abs(cl_needed)) and abs(res[1]) <= 1e-7):
        raise InputError(
            f"no vertical-plane trim of {vehicle.name!r} at altitude {altitude_m} m, Mach {mach} within "
            f"alpha {lo[0]}..{hi[0]} deg and elevator {lim[0]}..{lim[1]} deg (needed CL = {cl_needed:.4g}; "
            f"best residuals CL {res[0]:.3g}, Cm {res[1]:.3g})"
        )
    return float(best.x[0]), float(best.x[1])


def short_period_derivatives(vehicle, components, altitude_m: float, mach: float, alpha_deg: float,
                             elevator_deg: float) -> dict[str, float]:
    """The short-period derivatives of :func:`hsv_jsbsim.stability.sas.pitch_sas_gains` from the
    aircraft's own tables at (altitude_m, mach, alpha_deg, elevator_deg, beta 0).

    ``Z_a = qbar S CL_alpha / (m V)`` [1/s], ``M_a = qbar S c Cm_alpha / Iyy`` [1/s^2],
    ``M_q = qbar S c Cm_q (c/2V) / Iyy`` [1/s], ``M_e = qbar S c Cm_elevator / Iyy`` [rad/s^2 per
    deg]; CL_alpha, Cm_alpha, Cm_elevator by central differences of :class:`StaticAero`, Cm_q
    interpolated in its table.  Keys ``z_alpha_per_s, m_alpha_per_s2, m_q_per_s,
    m_delta_per_s2_deg``.
    """
    aero = StaticAero(vehicle, components)
    axes = aero.axes
    atm = atmosphere(altitude_m)
    v = float(mach) * float(atm.speed_of_sound_m_s)
    qbar = 0.5 * float(atm.density_kg_m3) * v * v
    mp = vehicle.mass_properties()
    iyy = float(mp.inertia[1, 1])
    qsc = qbar * vehicle.s_ref_m2 * vehicle.c_ref_m
    da, de = 0.25, 0.25  # deg
    up = aero(mach, alpha_deg + da, 0.0, elevator=elevator_deg)
    dn = aero(mach, alpha_deg - da, 0.0, elevator=elevator_deg)

    def cl(c, a_deg):
        a = math.radians(a_deg)
        return float(c["CX"]) * math.sin(a) - float(c["CZ"]) * math.cos(a)

    cl_alpha = (cl(up, alpha_deg + da) - cl(dn, alpha_deg - da)) / math.radians(2 * da)
    cm_alpha = float(up["Cm"] - dn["Cm"]) / math.radians(2 * da)
    cm_e = float(aero(mach, alpha_deg, 0.0, elevator=elevator_deg + de)["Cm"]
                 - aero(mach, alpha_deg, 0.0, elevator=elevator_deg - de)["Cm"]) / (2 * de)  # per deg
    pt = [[np.clip(mach, axes["mach"][0], axes["mach"][-1]), np.clip(alpha_deg, axes["alpha"][0], axes["alpha"][-1]), 0.0]]
    cm_q = float(RegularGridInterpolator((axes["mach"], axes["alpha"], axes["beta"]),
                                         check_components(vehicle, components)[3]["Cm_q"])(pt)[0])
    z_a = qbar * vehicle.s_ref_m2 * cl_alpha / (mp.mass * v)
    m_a = qsc * cm_alpha / iyy
    m_q = qsc * cm_q * vehicle.c_ref_m / (2 * v) / iyy
    m_e = qsc * cm_e / iyy  # rad/s^2 per deg of elevator
    return {"z_alpha_per_s": z_a, "m_alpha_per_s2": m_a, "m_q_per_s": m_q, "m_delta_per_s2_deg": m_e}


def pitch_trim_elevator(vehicle, components, mach: float, alpha_deg: float) -> float:
    """Elevator [deg] that makes Cm = 0 at (mach, alpha_deg, beta 0) on the aircraft's tables.

    Raises InputError if no elevator within the limits trims the pitching moment.
    """
    lim = channel_limits(vehicle, "elevator")
    if lim is None:
        raise InputError(f"vehicle {vehicle.name!r} has no elevator channel to trim the pitching moment")

    aero = StaticAero(vehicle, components)

    def cm(e):
        return float(aero(mach, alpha_deg, 0.0, elevator=e)["Cm"])

    e = np.linspace(lim[0], lim[1], 41)
    c = aero(mach, alpha_deg, 0.0, elevator=e)["Cm"]
    sign_change = np.flatnonzero(np.sign(c[:-1]) * np.sign(c[1:]) <= 0)
    if sign_change.size == 0:
        raise InputError(
            f"no elevator within {lim[0]}..{lim[1]} deg trims Cm of {vehicle.name!r} at Mach {mach}, "
            f"alpha {alpha_deg} deg (Cm from {c.min():.3g} to {c.max():.3g})"
        )
    # The root nearest zero deflection.
    i = sign_change[np.argmin(np.abs(e[sign_change]))]
    if c[i] == 0.0:
        return float(e[i])
    return float(brentq(cm, e[i], e[i + 1], xtol=1e-12, rtol=1e-14))

