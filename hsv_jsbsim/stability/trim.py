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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq, least_squares

from hsv_jsbsim.aero.atmosphere import atmosphere
from hsv_jsbsim.aero.components import channel_limits, check_components
from hsv_jsbsim.earth import OMEGA_EARTH_RAD_S, WGS84_A_M, gravity_m_s2
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS

__all__ = ["StaticAero", "static_coefficients", "vertical_trim", "pitch_trim_elevator", "short_period_derivatives"]


def _clip(x, lo, hi):
    """``np.clip(x, lo, hi)`` (the same min(max(x, lo), hi)) without its dispatch overhead, which
    dominates on the one-point calls of the trim's fallback solver."""
    return np.minimum(np.maximum(x, lo), hi)


def _cell(axis, x):
    """Lower breakpoint index i (0 .. n-2) and fraction t in [0, 1] of each ``x`` (already clipped
    to the axis) in the strictly increasing ``axis``: x = (1 - t) axis[i] + t axis[i + 1]."""
    i = _clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2)
    return i, (x - axis[i]) / (axis[i + 1] - axis[i])


class StaticAero:
    """The aircraft's static coefficients as its JSBSim tables give them (prepared once).

    Multilinear interpolation of the body table over (Mach, alpha, beta) plus each surface's
    table at its own deflection (channel mixing, then the channel and surface limits), with the
    lookups clamped to the grid as JSBSim clamps them.

    The six coefficients of every table are stacked and interpolated together: the cell and the
    weights in (Mach, alpha, beta) are found once per call and shared by the body and all
    surfaces (only the deflection's differs per surface), so one call costs a few array
    operations, not one ``RegularGridInterpolator`` per coefficient and surface (the same
    multilinear interpolation, to rounding: tests/test_trim_fast.py).
    """

    def __init__(self, vehicle, components):
        self.vehicle = vehicle
        self.axes, body, surfaces, _ = check_components(vehicle, components)
        ax = self.axes
        self._grid3 = tuple(np.asarray(ax[k], dtype=float) for k in ("mach", "alpha", "beta"))
        self._defl = np.asarray(ax["deflection"], dtype=float)
        nm, na, nb = (g.size for g in self._grid3)
        nd = self._defl.size
        # (mach, alpha, beta) flattened, the coefficients last: one gather serves all six
        self._body = np.stack([body[c] for c in BODY_COEFFICIENTS], axis=-1).reshape(nm * na * nb, -1)
        self._strides3 = (na * nb, nb, 1)
        bits = np.array([[(k >> (2 - d)) & 1 for k in range(8)] for d in range(3)], dtype=bool)  # (axis, corner)
        self._corner_bits = tuple(bits)
        self._corner_offsets = (bits.T.astype(int) @ np.array(self._strides3))[None, :]
        names = [s.name for s in vehicle.control_surfaces]
        self._surf = (
            np.stack([np.stack([surfaces[n][c] for c in BODY_COEFFICIENTS], axis=-1) for n in names]).reshape(
                len(names), nm * na * nb * nd, -1
            )
            if names
            else None
        )
        self._nd = nd
        self._limits = {c: channel_limits(vehicle, c) for c in CHANNELS}

    def __call__(self, mach, alpha_deg, beta_deg, **channels_deg) -> dict[str, np.ndarray]:
        """``{CX, CY, CZ, Cl, Cm, Cn}`` at broadcast (mach, alpha_deg, beta_deg) and channel deflections [deg]."""
        for key in channels_deg:
            if key not in CHANNELS:
                raise InputError(f"unknown channel {key!r} (channels are {', '.join(CHANNELS)})")
        arrays = np.broadcast_arrays(
            *(np.asarray(x, dtype=float) for x in (mach, alpha_deg, beta_deg)),
            *(np.asarray(channels_deg.get(c, 0.0), dtype=float) for c in CHANNELS),
        )
        shape = arrays[0].shape
        cells = [_cell(g, _clip(x, g[0], g[-1]).ravel()) for g, x in zip(self._grid3, arrays[:3], strict=True)]
        # the 8 corners of each point's (Mach, alpha, beta) cell: flat indices and weights (P, 8)
        flat: np.ndarray = sum(i * st for (i, _), st in zip(cells, self._strides3, strict=True))  # type: ignore[assignment]
        idx = flat[:, None] + self._corner_offsets
        w = np.ones((idx.shape[0], 1))
        for (_, t), bits in zip(cells, self._corner_bits, strict=True):
            w = w * np.where(bits, t[:, None], 1.0 - t[:, None])
        out = np.einsum("pk,pkc->pc", w, self._body[idx])
        if self._surf is not None:
            chans = {}
            for c, v in zip(CHANNELS, arrays[3:], strict=True):
                chans[c] = _clip(v, *self._limits[c]) if self._limits[c] is not None else v
            g = self._defl
            ju = [
                _cell(
                    g,
                    _clip(
                        np.broadcast_to(_clip(sf.surface_deflection_deg(**chans), *sf.deflection_limits_deg), shape),
                        g[0],
                        g[-1],
                    ).ravel(),
                )
                for sf in self.vehicle.control_surfaces
            ]
            j = np.stack([x[0] for x in ju])[:, :, None]  # (surfaces, P, 1)
            u = np.stack([x[1] for x in ju])[:, :, None, None]
            i4 = idx[None] * self._nd + j  # (surfaces, P, 8)
            s_ix = np.arange(self._surf.shape[0])[:, None, None]
            vals = (1.0 - u) * self._surf[s_ix, i4] + u * self._surf[s_ix, i4 + 1]  # (surfaces, P, 8, 6)
            out = out + np.einsum("pk,spkc->pc", w, vals)
        return {c: out[:, n].reshape(shape) for n, c in enumerate(BODY_COEFFICIENTS)}


def static_coefficients(vehicle, components, mach, alpha_deg, beta_deg, **channels_deg) -> dict[str, np.ndarray]:
    """The aircraft's static coefficients ``{CX, CY, CZ, Cl, Cm, Cn}`` as its JSBSim tables give them.

    See :class:`StaticAero` (prepare one to evaluate many times).  Channel keywords:
    ``elevator``, ``aileron``, ``rudder`` [deg]; vectorised over broadcast inputs.
    """
    return StaticAero(vehicle, components)(mach, alpha_deg, beta_deg, **channels_deg)


#: Starting points of the trim search: this many angles of attack evenly inside the table's alpha
#: range, each with the elevator at these fractions of its travel from its lower to its upper stop.
TRIM_STARTS = 9
TRIM_ELEVATOR_STARTS = (0.25, 0.5, 0.75)
#: A trim is accepted when |CL - CL_needed| <= this times max(1, |CL_needed|) and |Cm| <= TRIM_CM_TOL.
TRIM_CL_RTOL = 1e-6
TRIM_CM_TOL = 1e-7
#: Newton iterations of the trim (each with a backtracking line search); the tables are
#: multilinear, so a converging start needs a handful.
TRIM_ITERATIONS = 60
_FD_STEP_DEG = 1e-4


def _lift_needed(vehicle, altitude_m, mach):
    """CL [-] for level flight over the rotating round Earth at ``altitude_m`` [m], ``mach`` (arrays):
    qbar S CL = m (g(h) - (V^2 + (omega r)^2) / r)."""
    atm = atmosphere(altitude_m)
    v = mach * np.asarray(atm.speed_of_sound_m_s, dtype=float)
    qbar = 0.5 * np.asarray(atm.density_kg_m3, dtype=float) * v * v
    r = WGS84_A_M + altitude_m
    g = gravity_m_s2(altitude_m)
    mass = vehicle.mass_properties().mass
    return mass * (g - (v * v + (OMEGA_EARTH_RAD_S * r) ** 2) / r) / (qbar * vehicle.s_ref_m2)


def vertical_trim_grid(vehicle, components, altitude_m, mach, aero=None):
    """Angle of attack and elevator [deg] for level flight (flight-path angle 0, heading north at the
    equator) at every broadcast (``altitude_m`` [m], ``mach``) at once; NaN where no trim exists.

    Solves ``qbar S CL(alpha, elevator) = m (g(h) - (V^2 + (omega r)^2) / r)`` (lift balancing
    weight minus the centrifugal term of the flight over the rotating, round Earth; g from the
    WGS84 J2 gravity JSBSim uses, :func:`hsv_jsbsim.earth.gravity_m_s2`) and ``Cm(alpha,
    elevator) = 0`` at beta 0 on the aircraft's own tables (:class:`StaticAero`), with
    ``CL = CX sin(alpha) - CZ cos(alpha)``, inside the tables' alpha range and the elevator's
    limits.  Newton's method with a forward-difference Jacobian and a backtracking line search,
    vectorised over the points and :data:`TRIM_STARTS` starting alphas; of the starts that meet
    the tolerances (:data:`TRIM_CL_RTOL`, :data:`TRIM_CM_TOL`) the one with the smallest residual
    is kept.  Points where no start converges are retried one by one with scipy's bounded
    trust-region least squares from Newton's best point.  Returns ``(alpha_deg, elevator_deg, cl_residual,
    cm_residual)`` arrays of the broadcast shape (residuals of the best start, trimmed or not).
    """
    altitude_m, mach = np.broadcast_arrays(np.asarray(altitude_m, dtype=float), np.asarray(mach, dtype=float))
    shape = altitude_m.shape
    aero = StaticAero(vehicle, components) if aero is None else aero
    axes = aero.axes
    lim = channel_limits(vehicle, "elevator") or (0.0, 0.0)
    lo = np.array([axes["alpha"][0], lim[0]], dtype=float)
    hi = np.array([axes["alpha"][-1], lim[1]], dtype=float)
    cl_needed = np.broadcast_to(_lift_needed(vehicle, altitude_m, mach), shape).ravel()
    fixed_elevator = lim[0] == lim[1]
    a_st = np.linspace(lo[0], hi[0], TRIM_STARTS + 2)[1:-1]
    e_st = np.array([0.0]) if fixed_elevator else lo[1] + np.asarray(TRIM_ELEVATOR_STARTS) * (hi[1] - lo[1])
    starts = np.stack(np.meshgrid(a_st, e_st, indexing="ij"), axis=-1).reshape(-1, 2)
    n = cl_needed.size
    m = np.repeat(mach.ravel(), len(starts))
    need = np.repeat(cl_needed, len(starts))
    x = np.tile(starts, (n, 1))

    def residual(xv, idx):
        c = aero(m[idx], xv[:, 0], 0.0, elevator=xv[:, 1])
        al = np.radians(xv[:, 0])
        cl = c["CX"] * np.sin(al) - c["CZ"] * np.cos(al)
        return np.stack([cl - need[idx], c["Cm"]], axis=-1)

    def converged(rv, idx):
        return (np.abs(rv[:, 0]) <= TRIM_CL_RTOL * np.maximum(1.0, np.abs(need[idx]))) & (
            np.abs(rv[:, 1]) <= TRIM_CM_TOL
        )

    r = residual(x, np.arange(len(x)))
    active = np.flatnonzero(~converged(r, np.arange(len(x))))
    for _ in range(TRIM_ITERATIONS):  # only the starts still moving are evaluated
        if active.size == 0:
            break
        xa, ra = x[active], r[active]
        cost = np.einsum("ij,ij->i", ra, ra)
        ja = (residual(xa + np.array([_FD_STEP_DEG, 0.0]), active) - ra) / _FD_STEP_DEG
        if fixed_elevator:
            step = np.stack([-ra[:, 0] / np.where(ja[:, 0] != 0, ja[:, 0], np.inf), np.zeros(len(xa))], axis=-1)
        else:
            je = (residual(xa + np.array([0.0, _FD_STEP_DEG]), active) - ra) / _FD_STEP_DEG
            det = ja[:, 0] * je[:, 1] - je[:, 0] * ja[:, 1]
            ok = np.abs(det) > 1e-300
            det = np.where(ok, det, 1.0)
            step = np.stack(
                [
                    (-ra[:, 0] * je[:, 1] + je[:, 0] * ra[:, 1]) / det,
                    (-ja[:, 0] * ra[:, 1] + ja[:, 1] * ra[:, 0]) / det,
                ],
                axis=-1,
            )
            step[~ok] = 0.0
        t = np.ones(len(xa))
        trial, r_trial = xa, ra
        todo = np.arange(len(xa))
        for _ in range(12):  # backtracking: halve the step where the residual grows
            tr = np.clip(xa[todo] + t[todo, None] * step[todo], lo, hi)
            rt = residual(tr, active[todo])
            trial = trial.copy()
            r_trial = r_trial.copy()
            trial[todo], r_trial[todo] = tr, rt
            worse = np.einsum("ij,ij->i", rt, rt) > cost[todo]
            if not worse.any():
                break
            t[todo[worse]] *= 0.5
            todo = todo[worse]
        better = np.einsum("ij,ij->i", r_trial, r_trial) <= cost
        x[active[better]], r[active[better]] = trial[better], r_trial[better]
        moved = better & (np.abs(trial - xa).max(axis=-1) > 1e-13)
        active = active[moved & ~converged(r_trial, active)]
    cost = np.einsum("ij,ij->i", r, r).reshape(n, len(starts))
    ok = ((np.abs(r[:, 0]) <= TRIM_CL_RTOL * np.maximum(1.0, np.abs(need))) & (np.abs(r[:, 1]) <= TRIM_CM_TOL)).reshape(
        n, len(starts)
    )
    best = np.argmin(np.where(ok, cost, np.inf + cost), axis=1)
    pick = np.arange(n) * len(starts) + best
    trimmed = ok[np.arange(n), best]
    alpha, elevator = x[pick, 0].copy(), x[pick, 1].copy()
    res_cl, res_cm = r[pick, 0].copy(), r[pick, 1].copy()
    # where Newton found no trim from any start, scipy's bounded trust-region solver tries once
    # from Newton's best point (a trim against a bound, where the projected Newton step stalls)
    for i in np.flatnonzero(~trimmed):
        mi = np.full(1, mach.ravel()[i])
        ni = np.full(1, cl_needed[i])

        def res1(xv, mi=mi, ni=ni):
            c = aero(mi, xv[0], 0.0, elevator=xv[1])
            al = math.radians(xv[0])
            return np.array([float(c["CX"][0] * math.sin(al) - c["CZ"][0] * math.cos(al)) - ni[0], float(c["Cm"][0])])

        blo, bhi = lo.copy(), hi.copy()
        if fixed_elevator:
            blo[1], bhi[1] = -1e-9, 1e-9
        x0 = np.clip([alpha[i], elevator[i]], blo, bhi)
        sol = least_squares(res1, x0, bounds=(blo, bhi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
        rr = res1(sol.x)
        res_cl[i], res_cm[i] = rr
        if abs(rr[0]) <= TRIM_CL_RTOL * max(1.0, abs(ni[0])) and abs(rr[1]) <= TRIM_CM_TOL:
            alpha[i], elevator[i], trimmed[i] = sol.x[0], sol.x[1], True
    alpha = np.where(trimmed, alpha, np.nan).reshape(shape)
    elevator = np.where(trimmed, elevator, np.nan).reshape(shape)
    return alpha, elevator, res_cl.reshape(shape), res_cm.reshape(shape)


def vertical_trim(vehicle, components, altitude_m: float, mach: float) -> tuple[float, float]:
    """Angle of attack and elevator [deg] for level flight at one (``altitude_m`` [m], ``mach``):
    :func:`vertical_trim_grid` at a single point.  An approximate starting trim for the scripts; a
    run's own drift is what to report.  Raises InputError if no trim exists inside the database
    and the elevator's limits."""
    alpha, elevator, res_cl, res_cm = vertical_trim_grid(vehicle, components, float(altitude_m), float(mach))
    if not np.isfinite(alpha):
        lim = channel_limits(vehicle, "elevator") or (0.0, 0.0)
        axes = check_components(vehicle, components)[0]
        cl_needed = float(_lift_needed(vehicle, np.asarray(float(altitude_m)), np.asarray(float(mach))))
        raise InputError(
            f"no vertical-plane trim of {vehicle.name!r} at altitude {altitude_m} m, Mach {mach} within "
            f"alpha {axes['alpha'][0]}..{axes['alpha'][-1]} deg and elevator {lim[0]}..{lim[1]} deg (needed "
            f"CL = {cl_needed:.4g}; best residuals CL {float(res_cl):.3g}, Cm {float(res_cm):.3g})"
        )
    return float(alpha), float(elevator)


def short_period_derivatives(
    vehicle, components, altitude_m: ArrayLike, mach: ArrayLike, alpha_deg: ArrayLike, elevator_deg: ArrayLike
) -> dict[str, Any]:
    """The short-period derivatives of :func:`hsv_jsbsim.stability.sas.pitch_sas_gains` from the
    aircraft's own tables at (altitude_m, mach, alpha_deg, elevator_deg, beta 0).

    ``Z_a = qbar S CL_alpha / (m V)`` [1/s], ``M_a = qbar S c Cm_alpha / Iyy`` [1/s^2],
    ``M_q = qbar S c Cm_q (c/2V) / Iyy`` [1/s], ``M_e = qbar S c Cm_elevator / Iyy`` [rad/s^2 per
    deg]; CL_alpha, Cm_alpha, Cm_elevator by central differences of :class:`StaticAero`, Cm_q
    interpolated in its table.  Keys ``z_alpha_per_s, m_alpha_per_s2, m_q_per_s,
    m_delta_per_s2_deg``.

    Every argument may be an array (they broadcast); the values are then arrays of the broadcast
    shape (floats for scalar input).
    """
    aero = StaticAero(vehicle, components)
    axes = aero.axes
    h_b, mach_b, alpha_b, elev_b = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (altitude_m, mach, alpha_deg, elevator_deg))
    )
    atm = atmosphere(h_b)
    v = mach_b * np.asarray(atm.speed_of_sound_m_s, dtype=float)
    qbar = 0.5 * np.asarray(atm.density_kg_m3, dtype=float) * v * v
    mp = vehicle.mass_properties()
    iyy = float(mp.inertia[1, 1])
    qsc = qbar * vehicle.s_ref_m2 * vehicle.c_ref_m
    da, de = 0.25, 0.25  # deg
    up = aero(mach_b, alpha_b + da, 0.0, elevator=elev_b)
    dn = aero(mach_b, alpha_b - da, 0.0, elevator=elev_b)

    def cl(c, a_deg):
        a = np.radians(a_deg)
        return np.asarray(c["CX"]) * np.sin(a) - np.asarray(c["CZ"]) * np.cos(a)

    cl_alpha = (cl(up, alpha_b + da) - cl(dn, alpha_b - da)) / np.radians(2 * da)
    cm_alpha = np.asarray(up["Cm"] - dn["Cm"]) / np.radians(2 * da)
    cm_e = np.asarray(
        aero(mach_b, alpha_b, 0.0, elevator=elev_b + de)["Cm"] - aero(mach_b, alpha_b, 0.0, elevator=elev_b - de)["Cm"]
    ) / (2 * de)  # per deg
    pts = np.stack(
        [
            np.clip(mach_b, axes["mach"][0], axes["mach"][-1]).ravel(),
            np.clip(alpha_b, axes["alpha"][0], axes["alpha"][-1]).ravel(),
            np.zeros(mach_b.size),
        ],
        axis=-1,
    )
    cm_q = (
        RegularGridInterpolator(
            (axes["mach"], axes["alpha"], axes["beta"]), check_components(vehicle, components)[3]["Cm_q"]
        )(pts)
    ).reshape(mach_b.shape)
    out = {
        "z_alpha_per_s": qbar * vehicle.s_ref_m2 * cl_alpha / (mp.mass * v),
        "m_alpha_per_s2": qsc * cm_alpha / iyy,
        "m_q_per_s": qsc * cm_q * vehicle.c_ref_m / (2 * v) / iyy,
        "m_delta_per_s2_deg": qsc * cm_e / iyy,  # rad/s^2 per deg of elevator
    }
    return {k: (float(x) if np.ndim(x) == 0 else np.asarray(x)) for k, x in out.items()}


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
