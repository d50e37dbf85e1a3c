"""Surface pressure fluctuation (steady part): p_rms per facet and the paper's Mathieu
coefficients a and b.

The rms wall-pressure fluctuation under a turbulent boundary layer is Laganelli's correlation
(Laganelli, Martellucci & Shaw, "Prediction of surface pressure fluctuations in hypersonic
turbulent boundary layers", AIAA J. 21(4), 1983, 495-502), defined in
:mod:`hsv_jsbsim.aero.laganelli` (the aero database stores it per facet) and re-exported here::

    p_rms / q_e = 0.006 / F,   F = 0.5 + (Tw/Te) (0.5 + 0.09 M_e^2) + 0.04 M_e^2,

with q_e = rho_e V_e^2 / 2 the local dynamic pressure.  For Tw/Te = 1, F = 1 + 0.13 M_e^2 and
this is Wei & Huang's Eq. 1, ``p_rms = 0.003 rho_e V_e^2 / (1 + 0.13 M_e^2)``.  (The note calls
that the adiabatic-wall case; strictly an adiabatic wall has
Tw/Te = 1 + r (gamma-1)/2 M_e^2, so Tw/Te = 1 is the paper's form rather than a true adiabatic
wall.)  Every function here that computes p_rms takes the wall one of three ways (at most one;
none is the paper's wall; :func:`hsv_jsbsim.aero.laganelli.wall_temperature_ratio_of`):
``wall="paper"`` (Tw/Te = 1, the default), ``wall="adiabatic"`` (the turbulent recovery
temperature at each facet's edge Mach number), ``wall_temperature_K=T_w`` (a given wall
temperature [K] over each facet's edge temperature T_e), or ``wall_temperature_ratio`` (Tw/Te
itself).  :func:`spl_by_wall_model` gives the lateral-face SPL under each, beside the paper's
"about 140 dB at Mach 5, 10 km".

Mathieu coefficients (Wei & Huang, Eqs. 2-5 and the text after Eq. 5, their Mathieu equation
beta'' = -[a + b sin(w_f t)] beta):

    a = N_beta0 / I_z - alpha_0 L_beta0 / I_x,   b = N_betaf / I_z - alpha_0 L_betaf / I_x  [1/s^2]

Sign convention (this package, JSBSim's): beta > 0 when the wind comes from the right, N > 0
nose right, L > 0 right wing down, derivatives per radian.  With beta' = -r + alpha_0 p,
r' = N_beta beta / I_z and p' = L_beta beta / I_x this gives beta'' = -a beta, so a > 0
(weathercock-stable, Cn_beta > 0 dominating) is an oscillation at sqrt(a)/(2 pi) Hz; that is the
sign the paper's equations and its text (N_beta = +469.6 N m/deg, L_beta = +513.2 N m/deg at
20 km) use.  The paper's Tables 1 and 2 print C_y, C_l, C_n, L, N with the opposite sign for
positive beta; all three lateral quantities flip together, which is what a sideslip angle of the
opposite sign (beta_table = -beta_JSBSim) gives, so the tables correspond to
dN/dbeta_JSBSim = +469.6 N m/deg: stable, consistent with the text.

The fluctuating derivatives: p_rms of every facet (control-surface faces included) is applied as
a pressure acting in phase on all facets (the note's single-frequency model), giving moments
``M_f(beta) = -sum p_rms A (r x n)``; N_betaf and L_betaf are their central-difference
beta-gradients at beta = 0.  The windward lateral face has the larger p_rms, so N_betaf has the
sign of the steady N_beta.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hsv_jsbsim.aero import facetflow
from hsv_jsbsim.aero.atmosphere import atmosphere, check_altitude
from hsv_jsbsim.aero.boundary_layer import displacement_thickness_m
from hsv_jsbsim.aero.laganelli import (  # noqa: F401  (public here too)
    P_REF_PA,
    WALL_MODELS,
    laganelli_factor,
    prms,
    spl_db,
    wall_temperature_ratio_of,
)
from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.io.reference import paper_tables
from hsv_jsbsim.prms.signals import laganelli_tau_s
from hsv_jsbsim.units import DEG_PER_RAD

__all__ = [
    "P_REF_PA",
    "laganelli_factor",
    "prms",
    "spl_db",
    "FacetPrms",
    "facet_prms",
    "MathieuCoefficients",
    "mathieu_coefficients",
    "paper_mathieu_reference",
    "correlation_time_s",
    "spl_by_wall_model",
]

#: Beta step of the central differences for the Mathieu derivatives [rad].
BETA_STEP_RAD = 1e-5


# ----------------------------------------------------------------------------------------
# per-facet p_rms of a vehicle


@dataclass(frozen=True)
class FacetPrms:
    """p_rms on every facet (body facets, then both faces of each control surface).

    Arrays have the broadcast condition shape + (n_facets,); ``qbar_Pa`` the condition shape.
    """

    prms_Pa: np.ndarray
    prms_over_qbar: np.ndarray
    qbar_Pa: np.ndarray
    facet_names: np.ndarray
    areas_m2: np.ndarray
    normals: np.ndarray
    arms_m: np.ndarray  #: facet centroid - CG [m]

    def surface_mean_Pa(self, name):
        """Area-weighted mean p_rms [Pa] over the facets named ``name`` (e.g. "ABD")."""
        mask = self.facet_names == name
        if not mask.any():
            raise InputError(f"no facet named {name!r}; facets are {sorted(set(self.facet_names.tolist()))}")
        a = self.areas_m2[..., mask]
        return (self.prms_Pa[..., mask] * a).sum(axis=-1) / a.sum(axis=-1)


def edge_temperature_K(mach, temperature_K, velocity_ratio, mach_e, gamma=1.4):
    """Edge temperature T_e [K] of a facet: T_inf ((V_e/V_inf) M_inf / M_e)^2 (V_e = M_e a_e,
    a ~ sqrt(T)); the total temperature T_inf (1 + (gamma-1)/2 M_inf^2) where M_e = 0 (dead
    air), 0 where M_e = inf (expanded to vacuum).  Broadcast."""
    m = np.asarray(mach, dtype=float)
    me = np.asarray(mach_e, dtype=float)
    t_inf = np.asarray(temperature_K, dtype=float)
    vr = np.asarray(velocity_ratio, dtype=float)
    ok = np.isfinite(me) & (me > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        te = t_inf * (vr * m / np.where(ok, me, 1.0)) ** 2
    te = np.where(ok, te, np.where(me == 0, t_inf * (1.0 + 0.5 * (gamma - 1.0) * m * m), 0.0))
    return te


def facet_prms(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    beta_deg=0.0,
    wall_temperature_ratio=None,
    channels_deg=None,
    gamma=1.4,
    check=True,
    *,
    wall=None,
    wall_temperature_K=None,
) -> FacetPrms:
    """p_rms [Pa] on every facet of ``vehicle`` at the given flight conditions (broadcast
    together): facet flow from :func:`hsv_jsbsim.aero.facetflow.evaluate`, then :func:`prms` with the
    local rho_e, V_e, M_e; freestream from the US Standard Atmosphere 1976.  The wall: at most one
    of ``wall_temperature_ratio`` (Tw/Te), ``wall`` ("paper": Tw/Te = 1, the default;
    "adiabatic": the recovery temperature at each facet's M_e) and ``wall_temperature_K`` (T_w [K]
    over each facet's :func:`edge_temperature_K`); module docstring."""

    atm = atmosphere(altitude_m)
    alpha = np.radians(check_finite("alpha_deg", alpha_deg))
    beta = np.radians(check_finite("beta_deg", beta_deg))
    res = facetflow.evaluate(
        vehicle, mach, alpha, beta, channels_deg=channels_deg, gamma=gamma, per_facet=True, check=check
    )
    shape = res.CX.shape
    m = np.broadcast_to(np.asarray(mach, dtype=float), shape)
    p_inf = np.broadcast_to(atm.pressure_Pa, np.broadcast_shapes(np.shape(atm.pressure_Pa), shape))
    qbar = 0.5 * gamma * p_inf * m * m
    te = None
    if wall_temperature_K is not None:
        t_inf = np.broadcast_to(atm.temperature_K, np.broadcast_shapes(np.shape(atm.temperature_K), shape))
        te = edge_temperature_K(m[..., None], t_inf[..., None], res.velocity_ratio, res.mach_e, gamma)
    tw = wall_temperature_ratio_of(res.mach_e, wall_temperature_ratio, wall, wall_temperature_K, te, gamma)
    ratio = 2.0 * prms(res.rho_ratio, res.velocity_ratio, res.mach_e, tw)
    assert res.areas_m2 is not None and res.normals is not None and res.arms_m is not None  # per_facet=True
    return FacetPrms(
        prms_Pa=ratio * qbar[..., None],
        prms_over_qbar=ratio,
        qbar_Pa=qbar,
        facet_names=res.facet_names,
        areas_m2=res.areas_m2,
        normals=res.normals,
        arms_m=res.arms_m,
    )


# ----------------------------------------------------------------------------------------
# Mathieu coefficients


@dataclass(frozen=True)
class MathieuCoefficients:
    """The paper's a and b [1/s^2] and their breakdown (arrays of the broadcast condition shape).

    Derivatives are per radian of sideslip in JSBSim signs (see the module docstring):
    N_beta0, L_beta0 steady; N_betaf, L_betaf the p_rms-driven (fluctuation amplitude) parts.
    """

    a: np.ndarray  #: N_beta0/I_z - alpha_0 L_beta0/I_x [1/s^2]
    b: np.ndarray  #: N_betaf/I_z - alpha_0 L_betaf/I_x [1/s^2]
    N_beta0: np.ndarray  #: [N m/rad]
    L_beta0: np.ndarray  #: [N m/rad]
    N_betaf: np.ndarray  #: [N m/rad]
    L_betaf: np.ndarray  #: [N m/rad]
    Ix: float  #: [kg m^2]
    Iz: float  #: [kg m^2]
    Cn_beta: np.ndarray  #: [1/rad]
    Cl_beta: np.ndarray  #: [1/rad]
    qbar_Pa: np.ndarray  #: freestream dynamic pressure [Pa]
    mach: np.ndarray
    altitude_m: np.ndarray
    alpha_deg: np.ndarray

    @property
    def natural_frequency_hz(self):
        """sqrt(a) / (2 pi) [Hz]; NaN where a <= 0 (no oscillation: statically unstable)."""
        a = np.asarray(self.a, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.where(a > 0, np.sqrt(np.where(a > 0, a, 0.0)) / (2 * np.pi), np.nan)


def mathieu_coefficients(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    *,
    wall_temperature_ratio=None,
    gamma=1.4,
    beta_step_rad=BETA_STEP_RAD,
    wall=None,
    wall_temperature_K=None,
) -> MathieuCoefficients:
    """Wei & Huang's Mathieu coefficients a and b [1/s^2] of ``vehicle`` (a ``Vehicle``) at
    ``mach``, ``altitude_m`` [m] and trim angle of attack ``alpha_deg`` (broadcast together),
    about beta = 0 with zero control deflections.

    N_beta0, L_beta0 = (Cn_beta, Cl_beta) q S_ref b_ref from the facet flow; N_betaf, L_betaf
    from the p_rms moments (module docstring); central differences with step ``beta_step_rad``.
    I_x, I_z are the vehicle's inertia about the CG (``inertia[0, 0]``, ``inertia[2, 2]``).
    The wall of the p_rms (``wall_temperature_ratio``, ``wall``, ``wall_temperature_K``) as in
    :func:`facet_prms`; default the paper's Tw/Te = 1.
    """

    check_altitude(altitude_m)
    mach_arr, alpha_rad, _ = facetflow.check_conditions(mach, np.radians(check_finite("alpha_deg", alpha_deg)), 0.0)
    panels = facetflow.prepare(vehicle)
    h = float(beta_step_rad)
    beta = np.array([h, -h]).reshape((2,) + (1,) * np.broadcast(mach_arr, alpha_rad, altitude_m).ndim)
    fp = facet_prms(
        panels,
        mach_arr,
        altitude_m,
        np.degrees(alpha_rad),
        np.degrees(beta),
        wall_temperature_ratio=wall_temperature_ratio,
        gamma=gamma,
        check=False,
        wall=wall,
        wall_temperature_K=wall_temperature_K,
    )
    res = facetflow.evaluate(panels, mach_arr, alpha_rad, beta, gamma=gamma, check=False)
    qbar = fp.qbar_Pa[0]
    qsb = qbar * panels.s_ref_m2 * panels.b_ref_m
    cn_beta = (res.Cn[0] - res.Cn[1]) / (2 * h)
    cl_beta = (res.Cl[0] - res.Cl[1]) / (2 * h)
    # moments of the p_rms field, -sum p_rms A (r x n)
    mf = -np.einsum("...k,...k,...ki->...i", fp.prms_Pa, fp.areas_m2, np.cross(fp.arms_m, fp.normals))
    l_f = (mf[0, ..., 0] - mf[1, ..., 0]) / (2 * h)
    n_f = (mf[0, ..., 2] - mf[1, ..., 2]) / (2 * h)
    inertia = np.asarray(vehicle.mass_properties().inertia)
    ix, iz = float(inertia[0, 0]), float(inertia[2, 2])
    n0 = cn_beta * qsb
    l0 = cl_beta * qsb
    a0 = np.broadcast_to(alpha_rad, n0.shape)
    return MathieuCoefficients(
        a=n0 / iz - a0 * l0 / ix,
        b=n_f / iz - a0 * l_f / ix,
        N_beta0=n0,
        L_beta0=l0,
        N_betaf=n_f,
        L_betaf=l_f,
        Ix=ix,
        Iz=iz,
        Cn_beta=cn_beta,
        Cl_beta=cl_beta,
        qbar_Pa=qbar,
        mach=np.broadcast_to(mach_arr, n0.shape),
        altitude_m=np.broadcast_to(np.asarray(altitude_m, dtype=float), n0.shape),
        alpha_deg=np.degrees(a0),
    )


def paper_mathieu_reference():
    """The paper's numbers behind a (Wei & Huang, Tables 1-2 and the text after them), as a list
    of dicts per altitude: ``altitude_m, N_beta_Nm_per_deg, L_beta_Nm_per_deg, Iz_kg_m2,
    Ix_kg_m2, a_per_s2, natural_frequency_hz`` with a = N_beta [per rad] / I_z (alpha_0 = 0).
    N_beta and L_beta are the central differences of the tables' N and L over beta = -1..1 deg,
    sign-flipped to JSBSim's convention (module docstring); they equal the text's values."""
    tab = paper_tables()
    ix, iz = 24.8675, 395.1200  # the paper's inertia matrix, kg m^2
    out = []
    for alt, grp in tab.groupby("altitude_m"):
        g = grp.set_index("beta_deg")
        n_beta = -(g.loc[1.0, "N_Nm"] - g.loc[-1.0, "N_Nm"]) / 2.0
        l_beta = -(g.loc[1.0, "L_Nm"] - g.loc[-1.0, "L_Nm"]) / 2.0
        a = n_beta * DEG_PER_RAD / iz
        out.append(
            dict(
                altitude_m=float(alt),
                N_beta_Nm_per_deg=float(n_beta),
                L_beta_Nm_per_deg=float(l_beta),
                Iz_kg_m2=iz,
                Ix_kg_m2=ix,
                a_per_s2=float(a),
                natural_frequency_hz=float(np.sqrt(a) / (2 * np.pi)),
            )
        )
    return out


# ----------------------------------------------------------------------------------------
# Correlation time of the broadband (Laganelli-Wolfe) spectrum


def correlation_time_s(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    beta_deg=0.0,
    surfaces=("ABD", "ACD"),
    wall_temperature_ratio=None,
    gamma=1.4,
    *,
    wall=None,
    wall_temperature_K=None,
):
    """Correlation time tau [s] of the broadband p_rms model on each named body surface, the
    tau = F^1.433 delta*/U_e of :func:`hsv_jsbsim.prms.signals.laganelli_tau_s` (the Laganelli-Wolfe
    Lorentzian G(f) = 4 p_rms^2 tau / (1 + (2 pi f tau)^2), whose autocorrelation is
    p_rms^2 exp(-|s|/tau); sources there), averaged over the surface's facets weighted by area.

    Per facet, at the flight condition (``mach``, ``altitude_m`` [m], ``alpha_deg``, ``beta_deg``
    [deg], zero control deflections; broadcast together):

    * edge state from :func:`hsv_jsbsim.aero.facetflow.evaluate`: U_e = (V_e/V_inf) M_inf a_inf,
      rho_e = (rho_e/rho_inf) rho_inf, T_e = T_inf ((V_e/V_inf) M_inf / M_e)^2 (V_e = M_e a_e),
      freestream from the US Standard Atmosphere 1976;
    * delta* from :func:`hsv_jsbsim.aero.boundary_layer.displacement_thickness_m` at the running length
      x = x_nose - x_centroid [m] (nose to facet centroid along the body x axis);
    * F = :func:`laganelli_factor` (M_e, T_w/T_e) with the same wall as :func:`facet_prms`
      (``wall_temperature_ratio``, ``wall`` or ``wall_temperature_K``; default Tw/Te = 1), which
      also sets the wall of delta*.

    Returns an array of the broadcast condition shape plus one trailing axis over ``surfaces``.
    InputError for a surface name that is not on the body, or a surface with a facet that has no
    attached boundary layer at that condition (a base facet, M_e = 0, or one expanded to vacuum).
    """

    atm = atmosphere(altitude_m)
    alpha = np.radians(check_finite("alpha_deg", alpha_deg))
    beta = np.radians(check_finite("beta_deg", beta_deg))
    m_inf = check_finite("mach", mach)
    res = facetflow.evaluate(vehicle, m_inf, alpha, beta, gamma=gamma, per_facet=True)
    fs = vehicle.facets
    nose_x = float(np.max(np.asarray(vehicle.vertices_m)[:, 0]))
    n_body = len(fs)
    names = np.asarray(res.facet_names).astype(str)
    x_run = nose_x - np.asarray(fs.centroids_m)[:, 0]
    shape = np.broadcast_shapes(res.CX.shape, np.shape(atm.temperature_K), np.shape(m_inf))
    m = np.broadcast_to(m_inf, shape)[..., None]
    t_inf = np.broadcast_to(atm.temperature_K, shape)[..., None]
    a_inf = np.broadcast_to(atm.speed_of_sound_m_s, shape)[..., None]
    rho_inf = np.broadcast_to(atm.density_kg_m3, shape)[..., None]
    out = []
    for s in surfaces:
        mask = names[:n_body] == s
        if not mask.any():
            raise InputError(f"no body surface named {s!r}; surfaces are {sorted(set(names[:n_body].tolist()))}")
        k = int(mask.sum())

        def on_surface(values, mask=mask, k=k):
            return np.broadcast_to(values[..., :n_body][..., mask], (*shape, k))

        me = on_surface(res.mach_e)
        if not np.all(np.isfinite(me) & (me > 0)):
            raise InputError(
                f"surface {s!r} has a facet without an attached boundary layer at this condition "
                "(a base facet, M_e = 0, or one expanded to vacuum); no correlation time"
            )
        vr = on_surface(res.velocity_ratio)
        ue = vr * m * a_inf
        te = edge_temperature_K(m, t_inf, vr, me, gamma)
        rho_e = on_surface(res.rho_ratio) * rho_inf
        tw = wall_temperature_ratio_of(me, wall_temperature_ratio, wall, wall_temperature_K, te, gamma)
        dstar = displacement_thickness_m(x_run[mask], rho_e, ue, te, me, tw, gamma)
        tau = laganelli_tau_s(laganelli_factor(me, tw), dstar, ue)
        area = np.asarray(fs.areas_m2)[mask]
        out.append(np.sum(tau * area, axis=-1) / area.sum())
    return np.stack(out, axis=-1)


# ----------------------------------------------------------------------------------------
# The lateral-face SPL under each wall model


def spl_by_wall_model(
    vehicle, mach=5.0, altitude_m=10000.0, alpha_deg=0.0, beta_deg=0.0, surfaces=("ABD", "ACD"), wall_temperatures_K=()
) -> dict:
    """SPL [dB re 20 uPa] of the lateral faces of ``vehicle`` at one flight condition under each
    wall model of Laganelli's F: ``{"paper": ..., "adiabatic": ..., "T_w = 1000 K": ...}``
    (one entry per temperature in ``wall_temperatures_K`` [K]), each the larger over
    ``surfaces`` of the SPL of the surface's area-weighted mean p_rms (the number
    ``hsv prms plot`` prints beside the paper's "about 140 dB at Mach 5, 10 km").

    Eq. 1 as printed (``"paper"``, Tw/Te = 1) gives about 154 dB there on the default vehicle; the
    recovery-temperature wall (``"adiabatic"``) about 143 dB."""
    walls: list[tuple[str, dict[str, Any]]] = [("paper", {"wall": "paper"}), ("adiabatic", {"wall": "adiabatic"})]
    walls += [(f"T_w = {float(t):g} K", {"wall_temperature_K": float(t)}) for t in wall_temperatures_K]
    out = {}
    for label, kw in walls:
        fp = facet_prms(vehicle, float(mach), float(altitude_m), float(alpha_deg), float(beta_deg), **kw)
        out[label] = float(max(spl_db(fp.surface_mean_Pa(s)) for s in surfaces))
    return out
