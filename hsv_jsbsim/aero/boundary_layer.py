"""Turbulent boundary-layer thickness on a facet, for the correlation time of the p_rms spectrum.

The Laganelli-Wolfe spectrum of the broadband fluctuation model
(:func:`hsv_jsbsim.prms.levels.correlation_time_s`, :func:`hsv_jsbsim.prms.signals.laganelli_tau_s`)
needs the displacement thickness delta* of the turbulent boundary layer under each facet.  This
module gives the classical flat-plate estimate, vectorised, with its ingredients named:

* the reference temperature of Eckert's reference-enthalpy method (E. R. G. Eckert,
  "Engineering relations for friction and heat transfer to surfaces in high velocity flow",
  J. Aeronaut. Sci. 22(8), 585-587, 1955; F. M. White, *Viscous Fluid Flow*, the
  reference-temperature method for compressible flat plates):
  T* = 0.5 (T_w + T_e) + 0.22 (T_aw - T_e).  With the turbulent recovery factor r = 0.89 and
  gamma = 1.4, 0.22 (T_aw - T_e)/T_e = 0.22 * 0.89 * 0.2 M_e^2 = 0.0392 M_e^2, which gives the
  form used here, T*/T_e = 0.5 + 0.039 M_e^2 + 0.5 T_w/T_e (the 0.039 is fixed: it does not
  follow a ``gamma`` argument).  rho* = rho_e T_e/T* (the pressure is constant across the
  layer) and mu* = mu(T*) by Sutherland's law (:func:`hsv_jsbsim.aero.atmosphere.sutherland_viscosity_Pa_s`);
* the 1/7-power-law turbulent flat plate, delta/x = 0.37 Re_x^(-1/5) (Prandtl's estimate from
  the Blasius skin-friction law; H. Schlichting, *Boundary-Layer Theory*, chapter on the
  turbulent flat plate), evaluated with the reference Reynolds number Re_x* = rho* U_e x / mu*;
* the compressible displacement thickness of that velocity profile, u/U_e = eta^(1/7)
  (eta = y/delta), with the Crocco-Busemann temperature profile in Walz's form
  T/T_e = T_w/T_e + (T_aw/T_e - T_w/T_e)(u/U_e) - (T_aw/T_e - 1)(u/U_e)^2,
  T_aw/T_e = 1 + r (gamma - 1)/2 M_e^2 with r = 0.89 (turbulent, about Pr^(1/3)):
  delta*/delta = integral_0^1 (1 - (u/U_e)(T_e/T)) d eta (48-point Gauss-Legendre quadrature;
  1/8 exactly in incompressible flow).

It is an order-of-magnitude model (a flat plate of the facet's running length in the facet's
edge flow, no pressure gradient, no transition), adequate for a correlation time that sets the
spectrum's corner frequency; it is not a boundary-layer solver.  SI units throughout.
"""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.aero.atmosphere import sutherland_viscosity_Pa_s
from hsv_jsbsim.errors import InputError, check_finite

#: Turbulent recovery factor r, about Pr^(1/3) = 0.89 for Pr = 0.71 (air).
RECOVERY_FACTOR_TURBULENT = 0.89

_ETA, _W = np.polynomial.legendre.leggauss(48)
_ETA = 0.5 * (_ETA + 1.0)  # nodes on [0, 1]
_W = 0.5 * _W


def reference_temperature_ratio(mach_e, wall_temperature_ratio):
    """Eckert's reference temperature T*/T_e = 0.5 + 0.039 M_e^2 + 0.5 T_w/T_e [-] (his
    0.5 (T_w + T_e) + 0.22 (T_aw - T_e) with r = 0.89, gamma = 1.4; module docstring)."""
    m = np.asarray(mach_e, dtype=float)
    return 0.5 + 0.039 * m * m + 0.5 * np.asarray(wall_temperature_ratio, dtype=float)


def adiabatic_wall_temperature_ratio(mach_e, gamma=1.4, recovery=RECOVERY_FACTOR_TURBULENT):
    """Adiabatic-wall (recovery) temperature ratio T_aw/T_e = 1 + r (gamma - 1)/2 M_e^2 [-]."""
    m = np.asarray(mach_e, dtype=float)
    return 1.0 + recovery * 0.5 * (gamma - 1.0) * m * m


def displacement_ratio(mach_e, wall_temperature_ratio, gamma=1.4):
    """delta*/delta of the 1/7-power turbulent profile with the Crocco-Busemann temperature [-].

    Equals 1/8 for incompressible flow (M_e = 0, T_w = T_e) and grows with M_e^2.
    """
    m = np.asarray(mach_e, dtype=float)[..., None]
    tw = np.asarray(wall_temperature_ratio, dtype=float)[..., None]
    taw = adiabatic_wall_temperature_ratio(m, gamma)
    u = _ETA ** (1.0 / 7.0)
    t = tw + (taw - tw) * u - (taw - 1.0) * u * u
    return np.sum(_W * (1.0 - u / t), axis=-1)


def displacement_thickness_m(
    x_m, density_kg_m3, velocity_m_s, temperature_K, mach_e, wall_temperature_ratio=1.0, gamma=1.4
):
    """Turbulent flat-plate displacement thickness delta* [m] at running length ``x_m`` [m] (> 0)
    in an edge flow of density rho_e [kg/m^3], speed U_e [m/s], temperature T_e [K] and Mach
    number M_e, with T_w/T_e = ``wall_temperature_ratio``:
    delta* = 0.37 x Re_x*^(-1/5) (delta*/delta), Re_x* = rho* U_e x / mu* at Eckert's reference
    temperature (module docstring).  Vectorised (all arguments broadcast)."""
    x = check_finite("x_m", x_m)
    if np.any(x <= 0):
        raise InputError(f"running length x_m must be positive, got {float(np.min(x))!r}")
    rho = np.asarray(density_kg_m3, dtype=float)
    u = np.asarray(velocity_m_s, dtype=float)
    te = np.asarray(temperature_K, dtype=float)
    ts = te * reference_temperature_ratio(mach_e, wall_temperature_ratio)
    re_x = (rho * te / ts) * u * x / sutherland_viscosity_Pa_s(ts)
    delta = 0.37 * x * re_x ** (-0.2)
    return delta * displacement_ratio(mach_e, wall_temperature_ratio, gamma)
