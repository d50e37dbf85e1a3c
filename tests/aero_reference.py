"""The aero-database code as it was before issue 17 (commit d006f7e), verbatim but for the
module prefixes: the references of the fast paths in tests/test_aero_fast_paths.py.

* :func:`local_flow`: the facet pressure law that computed every field for every call (now
  ``facetflow.local_flow`` and the pressure-only ``facetflow.local_pressure``);
* :func:`damping_derivatives`: the damping derivatives through ``local_flow`` and three-operand
  ``np.einsum`` contractions (now a pressure-only kernel and reductions in the same order);
* :func:`evaluate_grid`: the database grid through ``facetflow.evaluate`` on the broadcast grid,
  every facet at every condition (now ``facetflow.evaluate_grid``, each facet once per distinct
  condition it depends on).

Do not edit these to follow the package: they are the old numbers' definition.
"""

import numpy as np

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import facetflow as ff
from hsv_jsbsim.aero import gasdynamics as gd
from hsv_jsbsim.aero.laganelli import prms
from hsv_jsbsim.names import COEFFICIENTS, DAMPING_DERIVATIVES, STABILITY_DERIVATIVES

_GAMMA = 1.4
_CHUNK_CONDITIONS = 8192  # the old chunk size (the numbers do not depend on it)


def local_flow(mach, theta_rad, base=False, gamma=_GAMMA) -> ff.LocalFlow:
    """Surface state on facets of local inclination ``theta_rad`` [rad] in a stream of Mach
    ``mach`` (> 1); ``base`` marks base facets.  Broadcasts its arguments; see the module
    docstring for the rules and their sources.  Ratios are to the stream reaching the facet.
    """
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

    regime = np.empty(n, dtype=np.int8)
    p = np.empty(n)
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
        shock = gd.oblique_shock(mw, tw, g)
        att = np.asarray(shock.attached, dtype=bool)
        ia = iw[att]
        regime[ia] = ff.REGIME_SHOCK
        p[ia] = np.asarray(shock.p_ratio)[att]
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
            sh_m = gd.oblique_shock(md, np.nextafter(np.nextafter(tmax, 0.0), 0.0), g)
            p_tmax = np.asarray(sh_m.p_ratio)
            cp_m = (p_tmax - 1.0) / q_over_p
            cp_max = np.asarray(gd.stagnation_pressure_coefficient(md, g))
            s_m = np.sin(tmax) ** 2
            weight = (np.sin(td) ** 2 - s_m) / (1.0 - s_m)  # 0 at theta_max, 1 at 90 deg
            cp = cp_m + (cp_max - cp_m) * weight
            pd = 1.0 + q_over_p * cp
            # stagnation pressure / p_inf: behind the detachment-point shock at theta_max (so
            # M_e is continuous there), blended to that behind a normal shock at 90 deg
            p0_m = p_tmax * (1.0 + gh * np.asarray(sh_m.mach2) ** 2) ** (g / (g - 1.0))
            p0_n = 1.0 + q_over_p * cp_max
            p0 = p0_m + (p0_n - p0_m) * weight
            t0 = 1.0 + gh * md * md  # T_0 / T_inf
            msq = np.maximum((np.maximum(p0 / pd, 1.0) ** ((g - 1.0) / g) - 1.0) / gh, 0.0)
            td_ratio = t0 / (1.0 + gh * msq)
            regime[idn] = ff.REGIME_NEWTONIAN
            p[idn] = pd
            temp[idn] = td_ratio
            rho[idn] = pd / td_ratio
            me[idn] = np.sqrt(msq)

    # leeward: Prandtl-Meyer expansion from the freestream (vacuum beyond the maximum turn)
    il = np.flatnonzero(leeward)
    if il.size:
        ex = gd.expansion(m[il], -th[il], g)
        regime[il] = ff.REGIME_EXPANSION
        p[il] = ex.p_ratio
        rho[il] = ex.rho_ratio
        temp[il] = ex.T_ratio
        me[il] = ex.mach2

    # base: Cp = -1/M^2, dead air at the total temperature
    ib = np.flatnonzero(base_leeward)
    if ib.size:
        mb = m[ib]
        pb = np.maximum(1.0 - 0.5 * g, 0.0) * np.ones_like(mb)  # 1 + (g/2 M^2)(-1/M^2)
        tb = 1.0 + gh * mb * mb
        regime[ib] = ff.REGIME_BASE
        p[ib] = pb
        temp[ib] = tb
        rho[ib] = pb / tb
        me[ib] = 0.0

    # V_e from the total enthalpy, conserved across shocks and expansions:
    # V_e^2 / V_inf^2 = (T_0/T_inf - T_e/T_inf) / (T_0/T_inf - 1)
    t0 = 1.0 + gh * m * m
    vel = np.sqrt(np.clip((t0 - temp) / (t0 - 1.0), 0.0, None))
    vel[regime == ff.REGIME_BASE] = 0.0

    return ff.LocalFlow(*(x.reshape(shape) for x in (regime, p, rho, temp, me, vel)))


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
    :data:`ff.SIN_STEP`, :data:`ff.MACH_STEP` relative).
    """
    panels = ff.prepare(vehicle)
    c0 = ff._setup(panels, mach, alpha_rad, beta_rad, None, None, check)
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
    s_hi, s_lo = np.minimum(s0 + ff.SIN_STEP, 1.0), np.maximum(s0 - ff.SIN_STEP, -1.0)
    m_col = np.broadcast_to(m[:, None], s0.shape)
    mach4 = np.stack([m_col, m_col, m_col * (1 + ff.MACH_STEP), m_col * (1 - ff.MACH_STEP)])
    fl = local_flow(mach4, np.arcsin(np.stack([s_hi, s_lo, s0, s0])), e_base[None, :], gamma)
    q_over_p = 0.5 * gamma * m * m
    cp4 = (fl.p_ratio - 1.0) / q_over_p[:, None]  # on the (unchanged) freestream q
    dcp_ds = (cp4[0] - cp4[1]) / (s_hi - s_lo)
    dcp_dm = (cp4[2] - cp4[3]) / (2 * ff.MACH_STEP * m[:, None])
    a_vec = e_n[None, :, :] - s0[..., None] * u[:, None, :]  # (N, E, 3)
    b_vec = dcp_ds[..., None] * a_vec + (dcp_dm * m[:, None])[..., None] * u[:, None, :]
    grad = np.cross(e_r[None], b_vec)  # dCp(centroid)/d omega_hat, (N, E, 3)
    # loads: F = -sum A n Cp, M = -sum A (r x n) Cp - (second-moment term)
    dF = -np.einsum("e,ei,nej->nij", e_a, e_n, grad)  # (N, 3 force, 3 omega)
    rxn = np.cross(e_r, e_n)
    k_e = np.einsum("eik,ekl->eil", ff._skew(e_n), e_j)  # [n]x J
    dM = -np.einsum("e,ei,nej->nij", e_a, rxn, grad) + np.einsum("eik,nekj->nij", k_e, ff._skew(b_vec))
    s_ref, b_ref, c_ref = panels.s_ref_m2, panels.b_ref_m, panels.c_ref_m
    # d omega_hat / d(nondimensional rate): p: 2/b (x), q: 2/c (y), r: 2/b (z)
    scale = np.array([2.0 / b_ref, 2.0 / c_ref, 2.0 / b_ref])
    dF = dF * scale / s_ref  # dF, dM are already d(F/q), d(M/q)
    dM = dM * scale / s_ref
    out = {}
    for j, rate in enumerate("pqr"):
        out[f"CX_{rate}"] = dF[:, 0, j]
        out[f"CY_{rate}"] = dF[:, 1, j]
        out[f"CZ_{rate}"] = dF[:, 2, j]
        out[f"Cl_{rate}"] = dM[:, 0, j] / b_ref
        out[f"Cm_{rate}"] = dM[:, 1, j] / c_ref
        out[f"Cn_{rate}"] = dM[:, 2, j] / b_ref
    return {k: v.reshape(shape) for k, v in out.items()}


def evaluate_grid(panels, mach, alpha_deg, beta_deg, channels, gamma, wall_temperature_ratio, progress):
    """The facet flow over the grid, in chunks of Mach numbers: name -> array (coefficients,
    stability and damping derivatives, ``cp`` and ``prms_over_qbar`` per facet) and the count of
    detached (condition, facet) pairs."""
    nm, na, nb = mach.size, alpha_deg.size, beta_deg.size
    grid_shape = (nm, na, nb, *(v.size for v in channels.values()))
    nfac = panels.n_facets
    chunk = max(1, _CHUNK_CONDITIONS // int(np.prod(grid_shape[1:])))
    out = {k: np.empty(grid_shape) for k in (*COEFFICIENTS, *STABILITY_DERIVATIVES)}
    out.update({k: np.empty((nm, na, nb)) for k in DAMPING_DERIVATIVES})
    out["cp"] = np.empty((*grid_shape, nfac))
    out["prms_over_qbar"] = np.empty((*grid_shape, nfac))
    n_detached = 0
    alpha_rad = np.radians(alpha_deg)
    beta_rad = np.radians(beta_deg)
    ndim = len(grid_shape)
    a_full = aerodb._expand(alpha_rad, 1, ndim)
    b_full = aerodb._expand(beta_rad, 2, ndim)
    ch_full = {name: aerodb._expand(v, 3 + i, ndim) for i, (name, v) in enumerate(channels.items())}
    a3 = aerodb._expand(alpha_rad, 1, 3)
    b3 = aerodb._expand(beta_rad, 2, 3)
    for i0 in range(0, nm, chunk):
        sl = slice(i0, min(nm, i0 + chunk))
        base = ff.evaluate(
            panels,
            aerodb._expand(mach[sl], 0, ndim),
            a_full,
            b_full,
            channels_deg=ch_full,
            gamma=gamma,
            per_facet=True,
            derivatives=True,
            check=False,
        )
        n_detached += base.n_detached
        for k in COEFFICIENTS:
            out[k][sl] = np.broadcast_to(getattr(base, k), out[k][sl].shape)
        out["cp"][sl] = base.cp
        out["prms_over_qbar"][sl] = 2.0 * prms(base.rho_ratio, base.velocity_ratio, base.mach_e, wall_temperature_ratio)
        # stability derivatives (central differences of the facet pressure law, chain rule)
        assert base.d_dalpha is not None and base.d_dbeta is not None  # derivatives=True
        for name, (coef, angle) in STABILITY_DERIVATIVES.items():
            d = (base.d_dalpha if angle == "alpha" else base.d_dbeta)[coef]
            out[name][sl] = np.broadcast_to(d, out[name][sl].shape)
        # damping derivatives at zero deflection (linearised, exact to first order in the rates)
        damp = damping_derivatives(panels, aerodb._expand(mach[sl], 0, 3), a3, b3, gamma=gamma, check=False)
        for name in DAMPING_DERIVATIVES:
            out[name][sl] = np.broadcast_to(damp[name], out[name][sl].shape)
        if progress is not None:
            progress(sl.stop, nm)
    return out, n_detached
