"""Facet-flow (local-inclination) aerodynamics of a faceted vehicle.

Every flat facet of the closed body, and both faces of every thin control-surface plate, sees the
freestream at a local inclination

    theta = asin(n . w / |w|),    w = u_hat + omega_hat x r,

where ``n`` is the outward unit normal, ``u_hat = (cos a cos b, sin b, sin a cos b)`` the unit
velocity of the vehicle through the air in body axes (x forward, y right, z down; beta > 0 when
the wind comes from the right, so v > 0), ``r`` the facet centroid relative to the CG and
``omega_hat = (p, q, r) / V`` the body rates divided by the airspeed [1/m].  theta > 0 is windward
(the air impinges on the facet).  Each facet then takes its surface state from the freestream
alone (the "tangent-wedge / tangent-expansion" or shock-expansion local-inclination method,
Anderson, *Hypersonic and High-Temperature Gas Dynamics*, 2nd ed., AIAA 2006, ch. 3 and 14):

* windward, attached (0 < theta <= theta_max(M)): the weak oblique shock for a wedge of
  half-angle theta (NACA 1135 eqs. 127-152, :func:`hsv_jsbsim.aero.gasdynamics.oblique_shock`);
* windward, detached (theta > theta_max): a law linear in sin^2(theta) like the modified
  Newtonian Cp = Cp_max sin^2(theta) (Lees 1955; Anderson 2006, ch. 3),
  ``Cp = A + B sin^2(theta)``, whose constants make Cp equal to the oblique-shock value at
  theta_max (so the pressure is continuous at the switch) and to Cp_max, the stagnation value
  behind a normal shock (Rayleigh pitot formula), at theta = 90 deg.  This matching is this
  package's rule (the issue asked for continuity), not a published correlation.  The local Mach number follows
  isentropically from a stagnation pressure blended in the same way, from the one behind the detachment-point oblique
  shock at theta_max (so M_e, T_e, rho_e and V_e are continuous at the switch too) to the one behind a normal shock at
  90 deg (the stagnation streamline crosses the normal part of the bow shock);
* leeward (theta <= 0): an isentropic Prandtl-Meyer expansion through |theta| from the freestream
  (NACA 1135 eq. 171); beyond the maximum turning angle the facet is in vacuum (p = 0);
* base facets (aft-facing: outward normal within :data:`BASE_CONE_DEG` of -x, and leeward):
  the empirical hypersonic base-pressure rule ``Cp_base = -1/M^2`` (about 70 % of the vacuum
  limit -2/(gamma M^2); e.g. Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 16, and the review of
  Lamb & Oberkampf, J. Spacecraft Rockets 32(1), 1995), i.e. p_base/p_inf = 1 - gamma/2.  The
  base is a dead-air region: V_e = 0, M_e = 0, T_e = T_0.  The classification is geometric (a
  property of the facet, not of the flight condition), so a base facet keeps Cp = -1/M^2 over
  all attitudes at which it is leeward and the coefficients stay continuous in alpha and beta
  there.  Only if the flow reaches a base facet's front side (theta > 0, e.g. a normal 30 deg
  off -x at alpha above 60 deg) does it switch to the windward rules, with a jump of 1/M^2 in
  its Cp; a base facet normal to -x (the default vehicle's BCD) is leeward at every
  |alpha|, |beta| < 90 deg.

Forces are ``F = -sum (p_e - p_inf) A n`` and moments ``M = sum r x F`` about the CG, with the
control surfaces' faces (from :meth:`ControlSurface.faces`) included.  A uniform pressure on the
closed body gives no force because ``sum A n = 0``.  Mutual shadowing (a fin behind the body) and
viscous forces are not modelled.

Everything is vectorised over (conditions x facets); the only Python loops run over the handful of
control surfaces.  The flow depends only on ratios to the freestream, so the coefficients do not
depend on altitude; dimensional values (pressures, p_rms, moments) scale with the freestream.

Rotation (damping derivatives): with body rates the relative wind at a point r is ``V w``; both
its direction (the local inclination) and its magnitude (local Mach ``M |w|``) are used, the
static pressure and temperature being the freestream's (quasi-steady treatment).  The
inclination then varies linearly over a flat facet, so :func:`evaluate` with ``rates``
integrates every body triangle and control-surface plate with the 3-point degree-2 rule (exact
for that first-order variation, moment arm included), and :func:`damping_derivatives` gives the
zero-rate derivatives in closed form from each facet's centroid and second moment of area (a
centroid-only evaluation would, for example, give a flat plate pitching about its centroid no
damping at all instead of Ackeret's Cm_q = -2/(3 sqrt(M^2 - 1))).

Public functions: :func:`evaluate` (coefficients, optional per-facet state and alpha/beta
derivatives), :func:`damping_derivatives`, :func:`local_flow` (the per-facet kernel),
:func:`prepare` (vehicle -> :class:`Panels`), :func:`freestream_direction`,
:func:`is_base_facet`, :func:`check_conditions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsv_jsbsim.aero import gasdynamics as gd
from hsv_jsbsim.aero.validity import ANGLE_LIMIT_DEG, check_mach
from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.names import CHANNELS, DAMPING_DERIVATIVES

__all__ = [
    "BASE_CONE_DEG",
    "REGIME_SHOCK",
    "REGIME_NEWTONIAN",
    "REGIME_EXPANSION",
    "REGIME_BASE",
    "CHANNELS",
    "LocalFlow",
    "Panels",
    "FacetAero",
    "freestream_direction",
    "is_base_facet",
    "local_flow",
    "local_pressure",
    "prepare",
    "check_conditions",
    "surface_deflections_deg",
    "evaluate",
    "evaluate_grid",
    "damping_derivatives",
    "DAMPING",
    "SIN_STEP",
    "MACH_STEP",
]

#: A facet whose outward normal lies within this angle of the -x body axis is a base facet [deg].
BASE_CONE_DEG = 30.0

REGIME_SHOCK = 0  #: windward, attached oblique shock
REGIME_NEWTONIAN = 1  #: windward beyond detachment, modified Newtonian matched to the shock
REGIME_EXPANSION = 2  #: leeward, Prandtl-Meyer expansion (p_ratio 0 beyond the maximum turn)
REGIME_BASE = 3  #: aft-facing base facet, Cp = -1/M^2


_GAMMA = 1.4


# ----------------------------------------------------------------------------------------
# local flow kernel


@dataclass(frozen=True)
class LocalFlow:
    """Surface state on facets, as ratios to the (local) freestream; arrays of one shape.

    ``velocity_ratio`` is V_e / V_inf with V_inf the speed of the stream that reaches the facet;
    ``mach`` is M_e (inf in vacuum, 0 on base facets).
    """

    regime: np.ndarray  #: int8, one of the REGIME_* constants
    p_ratio: np.ndarray  #: p_e / p_inf
    rho_ratio: np.ndarray  #: rho_e / rho_inf
    T_ratio: np.ndarray  #: T_e / T_inf
    mach: np.ndarray  #: M_e
    velocity_ratio: np.ndarray  #: V_e / V_inf

    @property
    def detached(self) -> np.ndarray:
        """True where the facet is windward beyond the shock-detachment angle."""
        return self.regime == REGIME_NEWTONIAN


def freestream_direction(alpha_rad, beta_rad):
    """Unit velocity of the vehicle relative to the air in body axes, shape (..., 3):
    ``(cos a cos b, sin b, sin a cos b)`` (x forward, y right, z down; beta > 0 wind from the
    right)."""
    a = np.asarray(alpha_rad, dtype=float)
    b = np.asarray(beta_rad, dtype=float)
    a, b = np.broadcast_arrays(a, b)
    cb = np.cos(b)
    return np.stack([np.cos(a) * cb, np.sin(b), np.sin(a) * cb], axis=-1)


def is_base_facet(normals, cone_deg=BASE_CONE_DEG):
    """True for facets whose outward unit normal lies within ``cone_deg`` of the -x body axis."""
    n = np.asarray(normals, dtype=float)
    return n[..., 0] <= -np.cos(np.radians(cone_deg))


def local_flow(mach, theta_rad, base=False, gamma=_GAMMA) -> LocalFlow:
    """Surface state on facets of local inclination ``theta_rad`` [rad] in a stream of Mach
    ``mach`` (> 1); ``base`` marks base facets.  Broadcasts its arguments; see the module
    docstring for the rules and their sources.  Ratios are to the stream reaching the facet.
    """
    return _surface_state(mach, theta_rad, base, gamma, full=True)


def local_pressure(mach, theta_rad, base=False, gamma=_GAMMA) -> np.ndarray:
    """``local_flow(mach, theta_rad, base, gamma).p_ratio``, bit for bit (the same operations),
    without the other fields: the central differences of the pressure law (angle and damping
    derivatives) need only the pressure."""
    return _surface_state(mach, theta_rad, base, gamma, full=False)


def _surface_state(mach, theta_rad, base, gamma, full):
    """:func:`local_flow` (``full``) or only its ``p_ratio``."""
    mach, theta, base = np.broadcast_arrays(
        np.asarray(mach, dtype=float), np.asarray(theta_rad, dtype=float), np.asarray(base, dtype=bool)
    )
    shape = mach.shape
    m = mach.ravel()
    th = theta.ravel()
    bs = base.ravel()
    n = m.size
    g = float(gamma)
    gh = 0.5 * (g - 1.0)

    p = np.empty(n)
    if full:
        regime = np.empty(n, dtype=np.int8)
        rho = np.empty(n)
        temp = np.empty(n)
        me = np.empty(n)

    windward = th > 0.0
    base_leeward = bs & ~windward
    leeward = ~windward & ~bs

    # windward: oblique shock where attached, matched modified Newtonian beyond
    iw = np.flatnonzero(windward)
    if iw.size:
        mw, tw = m[iw], th[iw]
        if full:
            shock = gd.oblique_shock(mw, tw, g)
            att = np.asarray(shock.attached, dtype=bool)
            p_shock = shock.p_ratio
        else:
            p_shock, att = gd.oblique_shock_pressure(mw, tw, g)
            att = np.asarray(att, dtype=bool)
        ia = iw[att]
        p[ia] = np.asarray(p_shock)[att]
        if full:
            regime[ia] = REGIME_SHOCK
            rho[ia] = np.asarray(shock.rho_ratio)[att]
            temp[ia] = np.asarray(shock.T_ratio)[att]
            me[ia] = np.asarray(shock.mach2)[att]
        if not att.all():
            det = ~att
            idn = iw[det]
            md, td = mw[det], tw[det]
            q_over_p = 0.5 * g * md * md  # freestream q / p_inf
            tmax = np.asarray(gd.max_deflection(md, g))
            # the shock two ulps below the detachment angle: oblique_shock(M, max_deflection(M))
            # is classed detached for about 10 % of Mach numbers through rounding
            t_below = np.nextafter(np.nextafter(tmax, 0.0), 0.0)
            if full:
                sh_m = gd.oblique_shock(md, t_below, g)
                p_tmax = np.asarray(sh_m.p_ratio)
            else:
                p_tmax = np.asarray(gd.oblique_shock_pressure(md, t_below, g)[0])
            cp_m = (p_tmax - 1.0) / q_over_p
            cp_max = np.asarray(gd.stagnation_pressure_coefficient(md, g))
            s_m = np.sin(tmax) ** 2
            weight = (np.sin(td) ** 2 - s_m) / (1.0 - s_m)  # 0 at theta_max, 1 at 90 deg
            cp = cp_m + (cp_max - cp_m) * weight
            pd = 1.0 + q_over_p * cp
            p[idn] = pd
            if full:
                # stagnation pressure / p_inf: behind the detachment-point shock at theta_max (so
                # M_e is continuous there), blended to that behind a normal shock at 90 deg
                p0_m = p_tmax * (1.0 + gh * np.asarray(sh_m.mach2) ** 2) ** (g / (g - 1.0))
                p0_n = 1.0 + q_over_p * cp_max
                p0 = p0_m + (p0_n - p0_m) * weight
                t0 = 1.0 + gh * md * md  # T_0 / T_inf
                msq = np.maximum((np.maximum(p0 / pd, 1.0) ** ((g - 1.0) / g) - 1.0) / gh, 0.0)
                td_ratio = t0 / (1.0 + gh * msq)
                regime[idn] = REGIME_NEWTONIAN
                temp[idn] = td_ratio
                rho[idn] = pd / td_ratio
                me[idn] = np.sqrt(msq)

    # leeward: Prandtl-Meyer expansion from the freestream (vacuum beyond the maximum turn)
    il = np.flatnonzero(leeward)
    if il.size:
        if full:
            ex = gd.expansion(m[il], -th[il], g)
            regime[il] = REGIME_EXPANSION
            p[il] = ex.p_ratio
            rho[il] = ex.rho_ratio
            temp[il] = ex.T_ratio
            me[il] = ex.mach2
        else:
            p[il] = gd.expansion_pressure(m[il], -th[il], g)

    # base: Cp = -1/M^2, dead air at the total temperature
    ib = np.flatnonzero(base_leeward)
    if ib.size:
        mb = m[ib]
        pb = np.maximum(1.0 - 0.5 * g, 0.0) * np.ones_like(mb)  # 1 + (g/2 M^2)(-1/M^2)
        p[ib] = pb
        if full:
            tb = 1.0 + gh * mb * mb
            regime[ib] = REGIME_BASE
            temp[ib] = tb
            rho[ib] = pb / tb
            me[ib] = 0.0
    if not full:
        return p.reshape(shape)

    # V_e from the total enthalpy, conserved across shocks and expansions:
    # V_e^2 / V_inf^2 = (T_0/T_inf - T_e/T_inf) / (T_0/T_inf - 1)
    t0 = 1.0 + gh * m * m
    vel = np.sqrt(np.clip((t0 - temp) / (t0 - 1.0), 0.0, None))
    vel[regime == REGIME_BASE] = 0.0

    return LocalFlow(*(x.reshape(shape) for x in (regime, p, rho, temp, me, vel)))


# ----------------------------------------------------------------------------------------
# vehicle panels


#: Barycentric weights of the three-point, degree-2 triangle rule (Strang & Fix 1973, weights
#: 1/3 each): exact for quadratic integrands, so it integrates the first-order (linear in
#: position) pressure change that a rotation causes, times the moment arm, exactly.
_TRI_RULE = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


def _polygon_rule(vertices):
    """Quadrature of a planar polygon (k, 3) by fan triangles and the 3-point rule: returns the
    barycentric matrix B (Q, k) (points = B @ vertices), weights (Q,) [m^2] summing to its area,
    and the second-moment tensor J = int (r - c)(r - c)^T dA about its centroid c [m^4]."""
    v = np.asarray(vertices, dtype=float)
    k = v.shape[0]
    rows, weights = [], []
    for j in range(1, k - 1):
        tri = (0, j, j + 1)
        area = 0.5 * np.linalg.norm(np.cross(v[j] - v[0], v[j + 1] - v[0]))
        for r in _TRI_RULE:
            b = np.zeros(k)
            b[list(tri)] = r
            rows.append(b)
            weights.append(area / 3.0)
    bmat = np.array(rows)
    w = np.array(weights)
    pts = bmat @ v
    c = (w[:, None] * pts).sum(0) / w.sum()
    d = pts - c
    return bmat, w, np.einsum("q,qi,qj->ij", w, d, d)


@dataclass(frozen=True)
class Panels:
    """The vehicle's flow-facing surfaces prepared for :func:`evaluate` (see :func:`prepare`).

    Body facets are also grouped by identical outward normal: without rotation all facets of a
    group share one inclination, so the flow is solved once per group and the forces and
    moments use the group sums ``sum A n`` and ``sum A (r x n)``.  With rotation the local
    inclination varies over a facet; each body triangle and each control-surface plate is then
    integrated by the 3-point degree-2 rule (``quad_*``), and ``second_moment_m4`` (about each
    facet's centroid) serves the linearised damping derivatives.
    """

    vehicle_name: str
    cg_m: np.ndarray  # (3,)
    s_ref_m2: float
    b_ref_m: float
    c_ref_m: float
    normals: np.ndarray  # (F, 3) body facets
    areas_m2: np.ndarray  # (F,)
    arms_m: np.ndarray  # (F, 3) centroid - CG
    base: np.ndarray  # (F,) bool
    names: np.ndarray  # (F,) str, body facet names
    group_index: np.ndarray  # (F,) group of each facet
    group_normals: np.ndarray  # (G, 3)
    group_base: np.ndarray  # (G,)
    group_an: np.ndarray  # (G, 3) sum A n
    group_arn: np.ndarray  # (G, 3) sum A (r x n)
    second_moment_m4: np.ndarray  # (F, 3, 3) int (r - r_c)(r - r_c)^T dA of each body facet
    quad_arms_m: np.ndarray  # (3F, 3) quadrature points - CG
    quad_weights_m2: np.ndarray  # (3F,)
    quad_facet: np.ndarray  # (3F,) body facet of each point
    surfaces: tuple  # ControlSurface objects
    surface_rules: tuple  # per surface: (B (Q, k), weights (Q,), J (3, 3))
    facet_names: np.ndarray  # (F + 2 K,) body facets then "<surface>+" / "<surface>-" faces

    @property
    def n_facets(self) -> int:
        """Number of per-facet entries: body facets plus two faces per control surface."""
        return len(self.facet_names)


def prepare(vehicle, base_cone_deg=BASE_CONE_DEG) -> Panels:
    """Collect the body facets, control surfaces, CG and reference values of a ``Vehicle``."""
    if isinstance(vehicle, Panels):
        return vehicle
    fs = vehicle.facets
    normals = np.asarray(fs.normals, dtype=float)
    areas = np.asarray(fs.areas_m2, dtype=float)
    cg = np.asarray(vehicle.mass_properties().cg, dtype=float)
    arms = np.asarray(fs.centroids_m, dtype=float) - cg
    base = is_base_facet(normals, base_cone_deg)
    key = np.round(normals, 9) + 0.0  # + 0.0 folds -0.0 into 0.0
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    ng = first.size
    an = areas[:, None] * normals
    arn = areas[:, None] * np.cross(arms, normals)
    group_an = np.zeros((ng, 3))
    group_arn = np.zeros((ng, 3))
    np.add.at(group_an, inverse, an)
    np.add.at(group_arn, inverse, arn)
    # 3-point rule on every body triangle (the FacetSet follows the order of vehicle.faces)
    tri = np.asarray(vehicle.vertices_m, dtype=float)[np.asarray(vehicle.faces)] - cg  # (F, 3, 3)
    qpts = np.einsum("pv,fvi->fpi", _TRI_RULE, tri)  # (F, 3, 3)
    d = qpts - arms[:, None, :]
    second = (areas / 3.0)[:, None, None] * np.einsum("fpi,fpj->fij", d, d)
    surfaces = tuple(vehicle.control_surfaces)
    rules = tuple(_polygon_rule(cs.vertices_m) for cs in surfaces)
    names = np.asarray(fs.names).astype(str)
    cs_names = [f"{cs.name}{side}" for cs in surfaces for side in ("+", "-")]
    return Panels(
        vehicle_name=str(vehicle.name),
        cg_m=cg,
        s_ref_m2=float(vehicle.s_ref_m2),
        b_ref_m=float(vehicle.b_ref_m),
        c_ref_m=float(vehicle.c_ref_m),
        normals=normals,
        areas_m2=areas,
        arms_m=arms,
        base=base,
        names=names,
        group_index=inverse,
        group_normals=normals[first],
        group_base=base[first],
        group_an=group_an,
        group_arn=group_arn,
        second_moment_m4=second,
        quad_arms_m=qpts.reshape(-1, 3),
        quad_weights_m2=np.repeat(areas / 3.0, 3),
        quad_facet=np.repeat(np.arange(areas.size), 3),
        surfaces=surfaces,
        surface_rules=rules,
        facet_names=np.array(list(names) + cs_names, dtype=str),
    )


# ----------------------------------------------------------------------------------------
# input checks


def check_conditions(mach, alpha_rad, beta_rad):
    """Return float arrays of ``mach``, ``alpha_rad``, ``beta_rad``; InputError for a Mach number
    outside the model's range (:func:`hsv_jsbsim.aero.validity.check_mach`: 1 < M <= 30),
    |alpha| or |beta| >= 90 deg or a non-finite value (the message names the value in degrees)."""
    out = [check_mach(mach)]
    for name, value in (("alpha", alpha_rad), ("beta", beta_rad)):
        v = check_finite(f"{name}_deg", value)
        bad = np.abs(v) >= np.radians(ANGLE_LIMIT_DEG)
        if np.any(bad):
            raise InputError(f"{name}_deg must satisfy |{name}| < 90 deg, got {float(np.degrees(v[bad].ravel()[0]))!r}")
        out.append(v)
    return tuple(out)


def surface_deflections_deg(panels, channels_deg, check=True):
    """Deflection [deg] of each control surface from the channel deflections (dict channel ->
    array in degrees, mixed by each surface's gains); InputError for an unknown channel, a
    non-finite value or a surface deflection outside the surface's limits."""
    channels_deg = dict(channels_deg or {})
    for name, value in channels_deg.items():
        if name not in CHANNELS:
            raise InputError(f"unknown control channel {name!r}; expected one of {', '.join(CHANNELS)}")
        channels_deg[name] = check_finite(f"{name} deflection (deg)", value)
    out = []
    for cs in panels.surfaces:
        used = {k: v for k, v in channels_deg.items() if k in cs.channels}
        if used:
            delta = np.asarray(cs.surface_deflection_deg(**used), dtype=float)
        else:
            delta = np.zeros(())
        if check:
            lo, hi = cs.deflection_limits_deg
            bad = (delta < lo - 1e-9) | (delta > hi + 1e-9)
            if np.any(bad):
                given = ", ".join(f"{k} = {float(np.min(v))!r}..{float(np.max(v))!r} deg" for k, v in used.items())
                raise InputError(
                    f"deflection of {cs.name} = {float(delta[bad].ravel()[0])!r} deg (from {given}) "
                    f"is outside its range [{lo}, {hi}] deg"
                )
        out.append(delta)
    return out


# ----------------------------------------------------------------------------------------
# forces and moments


@dataclass(frozen=True)
class FacetAero:
    """Aerodynamic coefficients at a set of conditions (arrays of the broadcast condition
    shape) and, if asked for, the per-facet state (condition shape + (n_facets,)).

    Body axes, JSBSim signs: CX forward, CY right, CZ down on q S_ref; Cl (right wing down) and
    Cn (nose right) on q S_ref b_ref, Cm (nose up) on q S_ref c_ref, about the CG.  Wind axes:
    CL up (perpendicular to the velocity in the body x-z plane), CD against the velocity.
    ``d_dalpha`` / ``d_dbeta`` (with ``derivatives=True``): dicts of the derivatives of all eight
    coefficients per radian.
    """

    CX: np.ndarray
    CY: np.ndarray
    CZ: np.ndarray
    Cl: np.ndarray
    Cm: np.ndarray
    Cn: np.ndarray
    CL: np.ndarray
    CD: np.ndarray
    n_detached: int  #: number of (condition, facet) pairs windward beyond detachment
    facet_names: np.ndarray
    d_dalpha: dict | None = None
    d_dbeta: dict | None = None
    cp: np.ndarray | None = None  #: (p_e - p_inf) / q_inf per facet
    rho_ratio: np.ndarray | None = None  #: rho_e / rho_inf
    velocity_ratio: np.ndarray | None = None  #: V_e / V_inf (freestream speed)
    mach_e: np.ndarray | None = None  #: local Mach number
    theta_rad: np.ndarray | None = None  #: local inclination
    regime: np.ndarray | None = None  #: REGIME_* per facet
    areas_m2: np.ndarray | None = None  #: condition shape + (n_facets,)
    normals: np.ndarray | None = None  #: condition shape + (n_facets, 3)
    arms_m: np.ndarray | None = None  #: centroid - CG, same shape as ``normals``


#: Step in sin(theta) of the central difference of the facet pressure law (derivatives=True).
SIN_STEP = 1e-4
#: Relative Mach step of the central difference dCp/dM in :func:`damping_derivatives`.
MACH_STEP = 1e-4


def _skew(v):
    """Cross-product matrices [v]x (..., 3, 3) with [v]x w = v x w."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2)


def _setup(panels, mach, alpha_rad, beta_rad, channels_deg, rates, check):
    """Validated, flattened conditions shared by :func:`evaluate` and :func:`damping_derivatives`."""
    if check:
        mach, alpha_rad, beta_rad = check_conditions(mach, alpha_rad, beta_rad)
    deltas_deg = surface_deflections_deg(panels, channels_deg, check=check)
    rate_arrays = [np.asarray(r, dtype=float) for r in rates] if rates is not None else []
    mach = np.asarray(mach, dtype=float)
    alpha_rad = np.asarray(alpha_rad, dtype=float)
    beta_rad = np.asarray(beta_rad, dtype=float)
    shape = np.broadcast_shapes(
        mach.shape, alpha_rad.shape, beta_rad.shape, *(d.shape for d in deltas_deg), *(r.shape for r in rate_arrays)
    )
    nc = int(np.prod(shape))

    def flat(x):
        return np.broadcast_to(x, shape).reshape(nc)

    alpha, beta = flat(alpha_rad), flat(beta_rad)
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return dict(
        shape=shape,
        nc=nc,
        flat=flat,
        m=flat(mach),
        alpha=alpha,
        beta=beta,
        ca=ca,
        sa=sa,
        cb=cb,
        sb=sb,
        u=np.stack([ca * cb, sb, sa * cb], axis=-1),
        deltas_deg=deltas_deg,
        rates=[flat(r) for r in rate_arrays],
    )


def evaluate(
    vehicle,
    mach,
    alpha_rad,
    beta_rad,
    channels_deg=None,
    rates=None,
    gamma=_GAMMA,
    per_facet=False,
    derivatives=False,
    check=True,
) -> FacetAero:
    """Facet-flow forces and moments of ``vehicle`` (a ``Vehicle`` or :class:`Panels`).

    Parameters
    ----------
    mach, alpha_rad, beta_rad : array_like
        Freestream Mach number (> 1), angle of attack and sideslip [rad]; broadcast together
        with the channel deflections and rates into the condition shape.
    channels_deg : dict, optional
        Channel deflections [deg], keys among ``elevator``, ``aileron``, ``rudder``.
    rates : tuple of 3 array_like, optional
        Non-dimensional body rates ``(p b/2V, q c/2V, r b/2V)``.  The local inclination then
        varies over each facet; every body triangle and control-surface plate is integrated with
        the 3-point degree-2 rule (exact to first order in the rates).
    gamma : float
        Ratio of specific heats.
    per_facet : bool
        Also return the per-facet state (cp, rho_e/rho_inf, V_e/V_inf, M_e, theta, regime,
        areas, normals, arms).  With ``rates`` these are area-weighted means over each facet's
        quadrature points (``regime`` that of its first point).
    derivatives : bool
        Also return d/dalpha and d/dbeta of the coefficients (not with ``rates``).  Without
        rotation a facet's Cp depends only on (M, s = sin theta) and s = n . u_hat, so
        ``dCp/dalpha = (dCp/ds) (n . du_hat/dalpha)`` exactly; dCp/ds is a central difference
        of the facet pressure law with step :data:`SIN_STEP` (one-sided where s = +-1), and the
        body-axis coefficients are linear in the facets' Cp.  This equals the central
        difference of the coefficients in alpha and beta to second order in the step, at a
        third of the cost of four extra evaluations.
    check : bool
        Validate the inputs (InputError on bad values).

    All (condition x facet) pairs are solved in one vectorised call of :func:`local_flow`.
    """
    panels = prepare(vehicle)
    if derivatives and rates is not None:
        raise ValueError("derivatives=True is not available together with rates")
    c0 = _setup(panels, mach, alpha_rad, beta_rad, channels_deg, rates, check)
    shape = c0["shape"]
    plates = _plates(panels, c0["deltas_deg"])
    if rates is None:
        sol = _solve_uniform(panels, c0, plates, gamma, derivatives)
    else:
        sol = _solve_rotating(panels, c0, plates, gamma)
    c = _coefficients(panels, sol.force, sol.moment)
    _add_wind_axes(c, c0)
    coeffs = {k: v.reshape(shape) for k, v in c.items()}
    d_dalpha = d_dbeta = None
    if derivatives:
        d_dalpha, d_dbeta = _angle_derivatives(panels, c0, plates, sol, c)
    extra = _per_facet_state(panels, c0, plates, sol) if per_facet else {}
    return FacetAero(
        **coeffs, n_detached=sol.n_detached, facet_names=panels.facet_names, d_dalpha=d_dalpha, d_dbeta=d_dbeta, **extra
    )


def _spread(x, from_shape, to_shape, other=(), last=False):
    """Values on a grid of shape ``from_shape`` as values on ``to_shape`` (broadcastable, same
    number of axes), C order: ``x`` is (prod(from_shape), *other), or (*other, prod(from_shape))
    with ``last``, and so is the result.  Rows are repeated where only trailing axes grow,
    tiled where only leading ones do (plain copies of the values), else broadcast."""
    from_shape, to_shape = tuple(from_shape), tuple(to_shape)
    n_to = int(np.prod(to_shape))
    axis = len(other) if last else 0
    x = x.reshape((*other, -1) if last else (-1, *other))
    if from_shape == to_shape:
        return x
    grown = [j for j, (a, b) in enumerate(zip(from_shape, to_shape, strict=True)) if a != b]
    times = n_to // x.shape[axis]
    if all(a == 1 for a in from_shape[grown[0] :]):
        return np.repeat(x, times, axis=axis)
    if all(a == 1 for a in from_shape[: grown[-1] + 1]):
        reps = [1] * x.ndim
        reps[axis] = times
        return np.tile(x, reps)
    if last:
        return np.broadcast_to(x.reshape(other + from_shape), other + to_shape).reshape((*other, n_to))
    return np.broadcast_to(x.reshape(from_shape + other), to_shape + other).reshape((n_to, *other))


def evaluate_grid(
    vehicle,
    mach,
    alpha_rad,
    beta_rad,
    channels_deg=None,
    gamma=_GAMMA,
    per_facet=False,
    derivatives=False,
    check=True,
) -> FacetAero:
    """:func:`evaluate` over the outer product of 1-D axes: the condition shape is
    ``(mach, alpha, beta, *channels_deg)``, the channels in the order given.

    The numbers are those of :func:`evaluate` on the broadcast grid, bit for bit
    (``tests/test_aero_fast_paths.py``); the work is less.  Each body normal group depends only on
    (Mach, alpha, beta), and each control-surface plate only on the channel axes along which its
    deflection changes, so every one is solved once per distinct condition it sees and then
    broadcast (on the default vehicle the body and the pitch rudders do not move with the rudder
    channel: 8 of 12 facets).  The element sines, the pressure law (:func:`local_flow`) and the
    sums over facets are the same floating-point operations in the same order as in
    :func:`evaluate`; only repeated ones are left out.

    Parameters are those of :func:`evaluate`, except that ``mach``, ``alpha_rad``, ``beta_rad``
    [rad] and each entry of ``channels_deg`` [deg] are 1-D axes, and ``rates`` is not taken.
    With ``per_facet`` the per-facet fields are ``cp``, ``rho_ratio``, ``velocity_ratio`` and
    ``mach_e``, those of the aero database (the others are left None: :func:`evaluate` gives
    them).
    """
    panels = prepare(vehicle)
    channels = dict(channels_deg or {})
    axes = {"mach": mach, "alpha_rad": alpha_rad, "beta_rad": beta_rad}
    axes.update({f"{name} deflection (deg)": v for name, v in channels.items()})
    axes = {name: np.asarray(v, dtype=float) for name, v in axes.items()}
    for name, v in axes.items():
        if v.ndim != 1 or v.size == 0:
            raise InputError(f"{name} must be a non-empty 1-D axis, got shape {v.shape}")
    ndim = len(axes)
    shape = tuple(v.size for v in axes.values())
    nc = int(np.prod(shape))

    def along(v, i):
        return v.reshape([v.size if j == i else 1 for j in range(ndim)])

    m_ax, a_ax, b_ax, *ch_ax = (along(v, i) for i, v in enumerate(axes.values()))
    # the (Mach, alpha, beta) conditions, shape (nm, na, nb, 1, ..., 1), flattened to N3
    c3 = _setup(panels, m_ax, a_ax, b_ax, None, None, check)
    shape3, n3, u = c3["shape"], c3["nc"], c3["u"]
    deltas = surface_deflections_deg(panels, dict(zip(channels, ch_ax, strict=True)), check=check)
    plates = _plates(panels, deltas)
    s_rxn = [np.cross(a, n1) for a, n1 in zip(plates.arms_m, plates.normals, strict=True)]

    # one block of elements per part: the body normal groups on the (M, alpha, beta) conditions,
    # then each plate's two faces on the conditions of its own shape (axes along which its
    # deflection is constant are dropped)
    nk = len(panels.surfaces)
    nb = panels.group_normals.shape[0]
    plate_n, plate_rxn, plate_shape = [], [], []
    for k in range(nk):
        d = np.asarray(deltas[k], dtype=float)
        d = d.reshape((1,) * (ndim - d.ndim) + d.shape)
        n1 = plates.normals[k].reshape((*d.shape, 3))
        rxn = s_rxn[k].reshape((*d.shape, 3))
        for j in range(ndim):
            if d.shape[j] > 1 and np.all(d == d.take([0], axis=j)):
                d, n1, rxn = d.take([0], axis=j), n1.take([0], axis=j), rxn.take([0], axis=j)
        plate_n.append(n1)
        plate_rxn.append(rxn)
        plate_shape.append(np.broadcast_shapes(shape3, d.shape))

    def spread3(x, to_shape, tail=(3,)):
        """A (Mach, alpha, beta) array (N3, *tail) as (prod(to_shape), *tail)."""
        return _spread(x, shape3, to_shape, tail)

    plate_n_flat = [_spread(n1, n1.shape[:-1], rs, (3,)) for n1, rs in zip(plate_n, plate_shape, strict=True)]

    def sines(direction):
        """sin(inclination) of every element for a wind ``direction`` (N3, 3): the body block
        (N3, nb), then one (N_k, 2) block per plate."""
        out = [direction @ panels.group_normals.T]
        for n1, rs in zip(plate_n_flat, plate_shape, strict=True):
            s1 = np.einsum("ni,ni->n", n1, spread3(direction, rs))
            out.append(np.stack([s1, -s1], axis=1))
        return out

    blocks = [np.clip(s, -1.0, 1.0) for s in sines(u)]
    sizes = [b.size for b in blocks]
    sin_t = np.concatenate([b.ravel() for b in blocks])
    m_el = np.concatenate([np.repeat(c3["m"], nb)] + [np.repeat(spread3(c3["m"], rs, ()), 2) for rs in plate_shape])
    base = np.concatenate([np.tile(panels.group_base, n3), np.zeros(sin_t.size - nb * n3, dtype=bool)])
    q_over_p = 0.5 * gamma * m_el * m_el
    dcp_ds = None
    flow = local_flow(m_el, np.arcsin(sin_t), base, gamma)
    cp = (flow.p_ratio - 1.0) / q_over_p
    if derivatives:
        s_hi = np.minimum(sin_t + SIN_STEP, 1.0)
        s_lo = np.maximum(sin_t - SIN_STEP, -1.0)
        cp2 = (local_pressure(m_el, np.arcsin(np.stack([s_hi, s_lo])), base, gamma) - 1.0) / q_over_p
        dcp_ds = (cp2[0] - cp2[1]) / (s_hi - s_lo)
    cuts = np.cumsum(sizes)[:-1]

    def split(x):
        """A per-element array as its blocks, (N3, nb) then (N_k, 2)."""
        return [p.reshape(-1, b.shape[1]) for p, b in zip(np.split(x, cuts), blocks, strict=True)]

    # the plates' n and r x n per element, component first: (3, N_k)
    plate_n_t = [np.ascontiguousarray(n1.T) for n1 in plate_n_flat]
    plate_rxn_t = [
        np.ascontiguousarray(_spread(r, r.shape[:-1], rs, (3,)).T) for r, rs in zip(plate_rxn, plate_shape, strict=True)
    ]

    def loads(parts):
        """sum Cp A n and sum Cp A (r x n) over body and plates, (nc, 3) each: the sums of
        :func:`_solve_uniform` in its order, on (3, conditions) arrays that are spread to a
        plate's conditions only when it needs them (long rows, no broadcasting in the sums)."""
        f = np.ascontiguousarray((parts[0] @ panels.group_an).T)
        mo = np.ascontiguousarray((parts[0] @ panels.group_arn).T)
        at = shape3
        for k in range(nk):
            x = parts[1 + k]
            dcp = (x[:, 0] - x[:, 1]) * plates.areas_m2[k]
            fk, mk = dcp * plate_n_t[k], dcp * plate_rxn_t[k]
            to = np.broadcast_shapes(at, plate_shape[k])
            f, mo = (_spread(y, at, to, (3,), last=True) for y in (f, mo))
            fk, mk = (_spread(y, plate_shape[k], to, (3,), last=True) for y in (fk, mk))
            f = f + fk
            mo = mo + mk
            at = to
        return (_spread(y, at, shape, (3,), last=True).T for y in (f, mo))

    full = {key: spread3(c3[key], shape, ()) for key in ("ca", "sa", "cb", "sb")}
    c = _coefficients(panels, *loads(split(cp)))
    _add_wind_axes(c, full)
    d_dalpha = d_dbeta = None
    if derivatives:
        ca, sa, cb, sb = c3["ca"], c3["sa"], c3["cb"], c3["sb"]
        du_da = np.stack([-sa * cb, np.zeros_like(sa), ca * cb], axis=-1)
        du_db = np.stack([-ca * sb, cb, -sa * sb], axis=-1)
        dcp_parts = split(dcp_ds)
        da, db = (
            _coefficients(panels, *loads([x * ds for x, ds in zip(dcp_parts, sines(du), strict=True)]))
            for du in (du_da, du_db)
        )
        _add_wind_axis_derivatives(da, db, c, full)
        d_dalpha, d_dbeta = ({k: v.reshape(shape) for k, v in d.items()} for d in (da, db))
    counts = np.bincount(panels.group_index, minlength=nb)
    det = split(flow.detached)
    n_detached = int((det[0] * counts[None, :]).sum()) * (nc // n3)
    n_detached += sum(int(x.sum()) * (nc // x.shape[0]) for x in det[1:])
    extra = {}
    if per_facet:
        nfb = panels.normals.shape[0]

        def per_facet_field(x):
            parts = split(x)
            out = np.empty((nc, nfb + 2 * nk), dtype=x.dtype)
            out[:, :nfb] = _spread(parts[0][:, panels.group_index], shape3, shape, (nfb,))
            for k in range(nk):
                out[:, nfb + 2 * k : nfb + 2 * k + 2] = _spread(parts[1 + k], plate_shape[k], shape, (2,))
            return out.reshape((*shape, nfb + 2 * nk))

        extra = dict(
            cp=per_facet_field(cp),
            rho_ratio=per_facet_field(flow.rho_ratio),
            velocity_ratio=per_facet_field(flow.velocity_ratio),
            mach_e=per_facet_field(flow.mach),
        )
    return FacetAero(
        **{k: v.reshape(shape) for k, v in c.items()},
        n_detached=n_detached,
        facet_names=panels.facet_names,
        d_dalpha=d_dalpha,
        d_dbeta=d_dbeta,
        **extra,
    )


@dataclass(frozen=True)
class _Plates:
    """Control-surface plates at the distinct deflections (broadcast on use): the unit normal of
    the windward-numbered face (the other face has -n), the centroid arm from the CG [m], the
    plate area [m^2]."""

    normals: list
    arms_m: list
    areas_m2: np.ndarray


def _plates(panels, deltas_deg) -> _Plates:
    s_n, s_arm = [], []
    for cs, d in zip(panels.surfaces, deltas_deg, strict=True):
        normals, centroids, _ = cs.faces(np.radians(d))
        s_n.append(np.asarray(normals, dtype=float)[..., 0, :])
        s_arm.append(np.asarray(centroids, dtype=float)[..., 0, :] - panels.cg_m)
    return _Plates(s_n, s_arm, np.array([float(cs.area_m2) for cs in panels.surfaces]))


def _full(c0, x, tail=(3,)):
    """A small-shape (..., *tail) array broadcast to the conditions, (N, *tail)."""
    return np.broadcast_to(x, c0["shape"] + tail).reshape((c0["nc"], *tail))


@dataclass(frozen=True)
class _Solution:
    """The local flow on every solved element and its integrated loads sum Cp A n and
    sum Cp A (r x n), (N, 3) each.  Uniform flow: one element per body normal group and plate
    face (``loads`` integrates any per-element Cp; ``dcp_ds`` with derivatives).  Rotating:
    one element per quadrature point (``owner`` facet, weight ``weights``, local speed ratio
    ``w_norm``)."""

    flow: LocalFlow
    cp: np.ndarray
    sin_t: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    n_detached: int
    loads: object = None
    dcp_ds: np.ndarray | None = None
    owner: np.ndarray | None = None
    weights: np.ndarray | None = None
    w_norm: np.ndarray | None = None


def _plate_sines(c0, plates, direction):
    """sin(inclination) columns (N, 2K) of both faces of every plate for a wind ``direction``."""
    cols = []
    for n1 in plates.normals:
        s1 = np.einsum("ni,ni->n", _full(c0, n1), direction)
        cols.append(np.stack([s1, -s1], axis=1))
    return cols


def _solve_uniform(panels, c0, plates, gamma, derivatives) -> _Solution:
    """No rotation: every facet of a normal group sees the same inclination."""
    shape, nc, m, u = c0["shape"], c0["nc"], c0["m"], c0["u"]
    q_over_p = 0.5 * gamma * m * m  # (N,)
    nk = len(panels.surfaces)
    nb = panels.group_normals.shape[0]
    sin_t = np.clip(np.concatenate([u @ panels.group_normals.T, *_plate_sines(c0, plates, u)], axis=1), -1.0, 1.0)
    base = np.concatenate([panels.group_base, np.zeros(2 * nk, dtype=bool)])[None, :]
    m_loc = m[:, None]
    dcp_ds = None
    if derivatives:
        s_hi = np.minimum(sin_t + SIN_STEP, 1.0)
        s_lo = np.maximum(sin_t - SIN_STEP, -1.0)
        fl3 = local_flow(m_loc, np.arcsin(np.stack([sin_t, s_hi, s_lo])), base, gamma)
        cp3 = (fl3.p_ratio - 1.0) / q_over_p[:, None]
        cp = cp3[0]
        dcp_ds = (cp3[1] - cp3[2]) / (s_hi - s_lo)
        flow = LocalFlow(
            *(x[0] for x in (fl3.regime, fl3.p_ratio, fl3.rho_ratio, fl3.T_ratio, fl3.mach, fl3.velocity_ratio))
        )
    else:
        flow = local_flow(m_loc, np.arcsin(sin_t), base, gamma)
        cp = (flow.p_ratio - 1.0) / q_over_p[:, None]  # on the freestream q, (N, nb + 2K)
    s_rxn = [np.cross(a, n1) for a, n1 in zip(plates.arms_m, plates.normals, strict=True)]

    def loads(cpx):
        """sum Cp A n and sum Cp A (r x n) over body and plates, (N, 3) each."""
        f = cpx[:, :nb] @ panels.group_an
        mo = cpx[:, :nb] @ panels.group_arn
        for k in range(nk):
            dcp = ((cpx[:, nb + 2 * k] - cpx[:, nb + 2 * k + 1]) * plates.areas_m2[k]).reshape((*shape, 1))
            f = f + (dcp * plates.normals[k]).reshape(nc, 3)
            mo = mo + (dcp * s_rxn[k]).reshape(nc, 3)
        return f, mo

    f, mo = loads(cp)
    counts = np.bincount(panels.group_index, minlength=nb)
    weights = np.concatenate([counts, np.ones(2 * nk, dtype=np.int64)])
    n_detached = int((flow.detached * weights[None, :]).sum())
    return _Solution(flow, cp, sin_t, f, mo, n_detached, loads=loads, dcp_ds=dcp_ds)


def _solve_rotating(panels, c0, plates, gamma) -> _Solution:
    """Body rotation: the inclination varies over each facet; quadrature points per facet."""
    nc, m, u = c0["nc"], c0["m"], c0["u"]
    q_over_p = 0.5 * gamma * m * m  # (N,)
    nk = len(panels.surfaces)
    nfb = panels.normals.shape[0]
    rp, rq, rr = c0["rates"]
    omega_hat = np.stack(
        [2.0 * rp / panels.b_ref_m, 2.0 * rq / panels.c_ref_m, 2.0 * rr / panels.b_ref_m], axis=-1
    )  # (N, 3): omega / V [1/m]
    nq = panels.quad_weights_m2.size
    e_arm = [np.broadcast_to(panels.quad_arms_m, (nc, nq, 3))]
    e_n = [np.broadcast_to(panels.normals[panels.quad_facet], (nc, nq, 3))]
    e_w = [panels.quad_weights_m2]
    e_base = [panels.base[panels.quad_facet]]
    e_owner = [panels.quad_facet]
    for k, (cs, d, (bmat, wq, _)) in enumerate(
        zip(panels.surfaces, c0["deltas_deg"], panels.surface_rules, strict=True)
    ):
        verts = np.asarray(cs.deflected_vertices(np.radians(d)), dtype=float)  # (..., k, 3)
        pts = np.einsum("qv,...vi->...qi", bmat, verts) - panels.cg_m
        pts = _full(c0, pts, pts.shape[-2:])
        n1 = _full(c0, plates.normals[k])[:, None, :]
        for sign, side in ((1.0, 0), (-1.0, 1)):
            e_arm.append(pts)
            e_n.append(np.broadcast_to(sign * n1, pts.shape))
            e_w.append(wq)
            e_base.append(np.zeros(wq.size, dtype=bool))
            e_owner.append(np.full(wq.size, nfb + 2 * k + side))
    arm = np.concatenate(e_arm, axis=1)  # (N, E, 3)
    nrm = np.concatenate(e_n, axis=1)
    wts = np.concatenate(e_w)
    owner = np.concatenate(e_owner)
    base = np.concatenate(e_base)[None, :]
    w = u[:, None, :] + np.cross(omega_hat[:, None, :], arm)
    w_norm = np.linalg.norm(w, axis=-1)
    sin_t = np.clip(np.einsum("nki,nki->nk", nrm, w) / w_norm, -1.0, 1.0)
    flow = local_flow(m[:, None] * w_norm, np.arcsin(sin_t), base, gamma)
    cp = (flow.p_ratio - 1.0) / q_over_p[:, None]
    wcp = cp * wts[None, :]
    f = np.einsum("nk,nki->ni", wcp, nrm)
    mo = np.einsum("nk,nki->ni", wcp, np.cross(arm, nrm))
    det_counts = np.zeros((nc, nfb + 2 * nk))
    np.add.at(det_counts.T, owner, flow.detached.T.astype(float))
    n_detached = int((det_counts > 0).sum())
    return _Solution(flow, cp, sin_t, f, mo, n_detached, owner=owner, weights=wts, w_norm=w_norm)


def _coefficients(panels, fx, mx) -> dict:
    """Body-axis coefficients of the loads sum Cp A n, sum Cp A (r x n) (pressure pushes along -n)."""
    cf = -fx / panels.s_ref_m2
    cm = -mx / panels.s_ref_m2
    return dict(
        CX=cf[:, 0],
        CY=cf[:, 1],
        CZ=cf[:, 2],
        Cl=cm[:, 0] / panels.b_ref_m,
        Cm=cm[:, 1] / panels.c_ref_m,
        Cn=cm[:, 2] / panels.b_ref_m,
    )


def _add_wind_axes(c, c0) -> None:
    """CL (up, perpendicular to the velocity in the body x-z plane) and CD (against it)."""
    ca, sa, cb, sb = c0["ca"], c0["sa"], c0["cb"], c0["sb"]
    cx, cy, cz = c["CX"], c["CY"], c["CZ"]
    c["CL"] = cx * sa - cz * ca
    c["CD"] = -(cx * ca * cb + cy * sb + cz * sa * cb)


def _angle_derivatives(panels, c0, plates, sol, c):
    """d/dalpha and d/dbeta of all eight coefficients [1/rad] (see :func:`evaluate`)."""
    shape = c0["shape"]
    ca, sa, cb, sb = c0["ca"], c0["sa"], c0["cb"], c0["sb"]
    du_da = np.stack([-sa * cb, np.zeros_like(sa), ca * cb], axis=-1)
    du_db = np.stack([-ca * sb, cb, -sa * sb], axis=-1)
    out = []
    for du in (du_da, du_db):
        ds_dangle = np.concatenate([du @ panels.group_normals.T, *_plate_sines(c0, plates, du)], axis=1)
        out.append(_coefficients(panels, *sol.loads(sol.dcp_ds * ds_dangle)))
    da, db = out
    _add_wind_axis_derivatives(da, db, c, c0)
    return ({k: v.reshape(shape) for k, v in da.items()}, {k: v.reshape(shape) for k, v in db.items()})


def _add_wind_axis_derivatives(da, db, c, c0) -> None:
    """dCL and dCD per alpha (``da``) and beta (``db``) from the body-axis derivatives: the
    product rule with the rotation of the wind axes (see :func:`_add_wind_axes`)."""
    ca, sa, cb, sb = c0["ca"], c0["sa"], c0["cb"], c0["sb"]
    cx, cy, cz = c["CX"], c["CY"], c["CZ"]
    da["CL"] = da["CX"] * sa + cx * ca - da["CZ"] * ca + cz * sa
    da["CD"] = -(da["CX"] * ca * cb - cx * sa * cb + da["CY"] * sb + da["CZ"] * sa * cb + cz * ca * cb)
    db["CL"] = db["CX"] * sa - db["CZ"] * ca
    db["CD"] = -(db["CX"] * ca * cb - cx * ca * sb + db["CY"] * sb + cy * cb + db["CZ"] * sa * cb - cz * sa * sb)


def _per_facet_state(panels, c0, plates, sol) -> dict:
    """The per-facet fields of :class:`FacetAero` (body facets, then both faces of each plate)."""
    shape, nc = c0["shape"], c0["nc"]
    nk = len(panels.surfaces)
    nfb = panels.normals.shape[0]
    nf = nfb + 2 * nk
    if sol.owner is None:
        nb = panels.group_normals.shape[0]
        idx = np.concatenate([panels.group_index, nb + np.arange(2 * nk)])  # groups -> facets

        def pick(x):
            return x[:, idx]

        vel = sol.flow.velocity_ratio
    else:
        owner, wts = sol.owner, sol.weights
        wsum = np.zeros(nf)
        np.add.at(wsum, owner, wts)
        first = np.unique(owner, return_index=True)[1]

        def pick(x):
            if x.dtype.kind in "iub":
                return x[:, first]
            acc = np.zeros((nf, nc))
            np.add.at(acc, owner, (x * wts[None, :]).T)
            return acc.T / wsum[None, :]

        vel = sol.flow.velocity_ratio * sol.w_norm
    areas = np.concatenate([panels.areas_m2, np.repeat(plates.areas_m2, 2)])
    normals = np.concatenate(
        [np.broadcast_to(panels.normals, (nc, nfb, 3))]
        + [np.stack([_full(c0, n1), -_full(c0, n1)], axis=1) for n1 in plates.normals],
        axis=1,
    )
    arms = np.concatenate(
        [np.broadcast_to(panels.arms_m, (nc, nfb, 3))]
        + [np.stack([_full(c0, a), _full(c0, a)], axis=1) for a in plates.arms_m],
        axis=1,
    )
    return dict(
        cp=pick(sol.cp).reshape((*shape, nf)),
        rho_ratio=pick(sol.flow.rho_ratio).reshape((*shape, nf)),
        velocity_ratio=pick(vel).reshape((*shape, nf)),
        mach_e=pick(sol.flow.mach).reshape((*shape, nf)),
        theta_rad=pick(np.arcsin(sol.sin_t)).reshape((*shape, nf)),
        regime=pick(sol.flow.regime).reshape((*shape, nf)),
        areas_m2=np.broadcast_to(areas, (*shape, nf)),
        normals=normals.reshape((*shape, nf, 3)),
        arms_m=arms.reshape((*shape, nf, 3)),
    )


#: Damping derivatives returned by :func:`damping_derivatives`: name -> (coefficient, rate).
DAMPING = DAMPING_DERIVATIVES


def damping_derivatives(vehicle, mach, alpha_rad, beta_rad, gamma=_GAMMA, check=True) -> dict:
    """Rate derivatives at zero rate and zero control deflection, per radian of the
    non-dimensional rates (p b/2V, q c/2V, r b/2V): a dict of all 18 ``C*_p``, ``C*_q``, ``C*_r``
    for C in CX CY CZ Cl Cm Cn (arrays of the broadcast condition shape).

    A body rotation omega changes the relative wind at a point r (from the CG) to
    ``V (u_hat + omega_hat x r)``, omega_hat = omega / V.  To first order, on a flat facet of
    normal n with s0 = n . u_hat, ``ds = omega_hat . (r x (n - s0 u_hat))`` and the local Mach
    number changes by ``dM = M omega_hat . (r x u_hat)``, so
    ``dCp = (dCp/ds) ds + (dCp/dM) dM`` is linear in position over the facet.  Its force acts
    at the facet centroid and its moment adds the facet's own second-area-moment term
    ``[n]x J [b]x omega_hat``, b = (dCp/ds)(n - s0 u_hat) + (dCp/dM) M u_hat, with J the second
    moment of area about the centroid: the exact first-order result of :func:`evaluate` with
    ``rates`` (whose 3-point rule integrates it exactly), the limit of its central differences.
    dCp/ds and dCp/dM are central differences of the facet pressure law (steps
    :data:`SIN_STEP`, :data:`MACH_STEP` relative).
    """
    panels = prepare(vehicle)
    c0 = _setup(panels, mach, alpha_rad, beta_rad, None, None, check)
    shape, m, u = c0["shape"], c0["m"], c0["u"]
    nk = len(panels.surfaces)
    # elements: body facets, then the two faces of each undeflected plate
    if nk:
        s_norm = np.array([cs.normal for cs in panels.surfaces], dtype=float)
        s_cen = np.array([cs.centroid_m for cs in panels.surfaces], dtype=float) - panels.cg_m
        s_j = np.array([rule[2] for rule in panels.surface_rules])
        s_area = np.array([float(cs.area_m2) for cs in panels.surfaces])
        e_n = np.concatenate([panels.normals, np.stack([s_norm, -s_norm], 1).reshape(-1, 3)])
        e_r = np.concatenate([panels.arms_m, np.repeat(s_cen, 2, axis=0)])
        e_j = np.concatenate([panels.second_moment_m4, np.repeat(s_j, 2, axis=0)])
        e_a = np.concatenate([panels.areas_m2, np.repeat(s_area, 2)])
        e_base = np.concatenate([panels.base, np.zeros(2 * nk, dtype=bool)])
    else:
        e_n, e_r, e_j, e_a, e_base = (
            panels.normals,
            panels.arms_m,
            panels.second_moment_m4,
            panels.areas_m2,
            panels.base,
        )
    s0 = np.clip(u @ e_n.T, -1.0, 1.0)  # (N, E)
    s_hi, s_lo = np.minimum(s0 + SIN_STEP, 1.0), np.maximum(s0 - SIN_STEP, -1.0)
    m_col = np.broadcast_to(m[:, None], s0.shape)
    mach4 = np.stack([m_col, m_col, m_col * (1 + MACH_STEP), m_col * (1 - MACH_STEP)])
    p4 = local_pressure(mach4, np.arcsin(np.stack([s_hi, s_lo, s0, s0])), e_base[None, :], gamma)
    q_over_p = 0.5 * gamma * m * m
    cp4 = (p4 - 1.0) / q_over_p[:, None]  # on the (unchanged) freestream q
    dcp_ds = (cp4[0] - cp4[1]) / (s_hi - s_lo)
    dcp_dm = (cp4[2] - cp4[3]) / (2 * MACH_STEP * m[:, None])
    # The rest in the layout (element, component, condition), conditions last so that every
    # array operation runs over long rows; element by element the same operations as in
    # (condition, element, component) order.
    u_t = np.ascontiguousarray(u.T)[None]  # (1, 3, N)
    a_vec = e_n[:, :, None] - s0.T[:, None, :] * u_t  # (E, 3, N)
    b_vec = dcp_ds.T[:, None, :] * a_vec + (dcp_dm * m[:, None]).T[:, None, :] * u_t
    grad = np.cross(e_r[:, :, None], b_vec, axis=1)  # dCp(centroid)/d omega_hat, (E, 3 omega, N)
    # loads: F = -sum A n Cp, M = -sum A (r x n) Cp - (second-moment term), (3 force or
    # moment, 3 omega, N).  The terms of the contractions sum_e A n_i grad_j and
    # sum_e sum_k ([n]x J)_ik ([b]x)_kj are formed at once and reduced over the leading axis,
    # which adds them one after another in element (then k) order (bit for bit the einsum
    # "e,ei,nej->nij" and "eik,nekj->nij" of earlier versions, tested)
    rxn = np.cross(e_r, e_n)
    k_e = np.einsum("eik,ekl->eil", _skew(e_n), e_j)  # [n]x J, (E, 3, 3)
    g = grad[:, None, :, :]
    dF = -((e_a[:, None] * e_n)[:, :, None, None] * g).sum(axis=0)
    skew_b = np.zeros((e_n.shape[0], 3, 3, grad.shape[-1]))  # [b]x, (E, k, j, N)
    bx, by, bz = b_vec[:, 0], b_vec[:, 1], b_vec[:, 2]
    skew_b[:, 0, 1], skew_b[:, 0, 2] = -bz, by
    skew_b[:, 1, 0], skew_b[:, 1, 2] = bz, -bx
    skew_b[:, 2, 0], skew_b[:, 2, 1] = -by, bx
    k_e_t = np.ascontiguousarray(k_e.transpose(0, 2, 1))  # (E, k, i): C order, so is the product
    terms = k_e_t[:, :, :, None, None] * skew_b[:, :, None, :, :]  # (E, k, i, j, N)
    dM = -((e_a[:, None] * rxn)[:, :, None, None] * g).sum(axis=0) + terms.reshape((-1, 3, 3, grad.shape[-1])).sum(
        axis=0
    )
    s_ref, b_ref, c_ref = panels.s_ref_m2, panels.b_ref_m, panels.c_ref_m
    # d omega_hat / d(nondimensional rate): p: 2/b (x), q: 2/c (y), r: 2/b (z)
    scale = np.array([2.0 / b_ref, 2.0 / c_ref, 2.0 / b_ref])[:, None]
    dF = dF * scale / s_ref  # dF, dM are already d(F/q), d(M/q)
    dM = dM * scale / s_ref
    out = {}
    for j, rate in enumerate("pqr"):
        out[f"CX_{rate}"] = dF[0, j]
        out[f"CY_{rate}"] = dF[1, j]
        out[f"CZ_{rate}"] = dF[2, j]
        out[f"Cl_{rate}"] = dM[0, j] / b_ref
        out[f"Cm_{rate}"] = dM[1, j] / c_ref
        out[f"Cn_{rate}"] = dM[2, j] / b_ref
    return {k: v.reshape(shape) for k, v in out.items()}
