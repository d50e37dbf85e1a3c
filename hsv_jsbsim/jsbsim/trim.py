"""Trims of a loaded JSBSim FDM (the full model, and the paper's held path).

:func:`trim_full` finds (alpha, elevator) of the level flight with JSBSim's own equations and
measures the short-period derivatives there; :func:`trim_paper` finds the external force and
moment that hold the paper's constant path.  The trims of the aircraft's tables alone (no
JSBSim) are in :mod:`hsv_jsbsim.stability.trim`; gravity is JSBSim's own (WGS84 J2,
:func:`hsv_jsbsim.earth.gravity_m_s2`), read through the accelerations it computes.
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import CHANNEL_CMD_PROPS, INJECTED_FORCE_PROPS, INJECTED_PITCH_MOMENT_PROP
from hsv_jsbsim.jsbsim.fdm import arc_pitch_rate, set_initial_conditions
from hsv_jsbsim.units import DEG_PER_RAD, FT_M, LBF_N, LBFFT_NM, SLUG_FT2_KG_M2, SLUG_KG

__all__ = ["Q_STEP_RAD_S", "trim_full", "trim_paper", "ned_to_body"]

#: Half-step [rad/s] of the pitch-rate central difference of :func:`trim_full`.
Q_STEP_RAD_S = 1e-3


def ned_to_body(phi, theta, psi):
    """NED -> body rotation matrix of the 3-2-1 Euler angles [rad] (Stevens & Lewis eq. 1.3-20)."""
    sph, cph, sth, cth, sps, cps = (
        math.sin(phi),
        math.cos(phi),
        math.sin(theta),
        math.cos(theta),
        math.sin(psi),
        math.cos(psi),
    )
    return np.array(
        [
            [cth * cps, cth * sps, -sth],
            [sph * sth * cps - cph * sps, sph * sth * sps + cph * cps, sph * cth],
            [cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth],
        ]
    )


def trim_full(fdm, altitude_m, mach, alpha_deg, hold_mach):
    """Newton trim of (alpha, elevator command) zeroing JSBSim's wdot and qdot at beta 0.

    Lift balances weight minus the centrifugal term at ``altitude_m`` (the level flight over
    the round Earth, pitch rate :func:`~hsv_jsbsim.jsbsim.fdm.arc_pitch_rate`), the pitching
    moment is zero; ``alpha_deg`` is the starting guess.  ``hold_mach`` adds the constant forward
    force equal to the trim drag.  Besides the trim, the returned dict holds the short-period
    derivatives JSBSim's equations give there, for :func:`hsv_jsbsim.stability.sas.pitch_sas_gains`:
    ``dqdot_dalpha_per_s2_deg``, ``dqdot_delevator_per_s2_deg`` and ``dwdot_dalpha_m_s2_deg`` (the
    Newton Jacobian), ``dqdot_dq_per_s`` (a central difference in q at the trim) and
    ``z_alpha_per_s`` = -(dwdot/dalpha)/V.  Raises InputError when no trim is found.
    """
    elev_prop = CHANNEL_CMD_PROPS["elevator"]
    fx_prop = INJECTED_FORCE_PROPS["x"]
    x = np.array([float(alpha_deg), 0.0])
    fdm[fx_prop] = 0.0

    def resid(xv):
        fdm[elev_prop] = xv[1]
        set_initial_conditions(fdm, altitude_m, mach, xv[0], 0.0, 0.0)
        set_initial_conditions(fdm, altitude_m, mach, xv[0], 0.0, arc_pitch_rate(fdm))
        return np.array([fdm["accelerations/wdot-ft_sec2"] * FT_M, fdm["accelerations/qdot-rad_sec2"]])

    f = resid(x)
    ok = False
    for _ in range(12):
        jac = np.empty((2, 2))
        for j, h in enumerate((1e-3, 1e-3)):
            d = np.zeros(2)
            d[j] = h
            jac[:, j] = (resid(x + d) - f) / h
        if abs(np.linalg.det(jac)) < 1e-300 or not np.all(np.isfinite(jac)):
            break
        step = np.linalg.solve(jac, -f)
        step = np.clip(step, -5.0, 5.0)
        x = x + step
        f = resid(x)
        if abs(f[0]) < 1e-7 and abs(f[1]) < 1e-9:
            ok = True
            break
    if not ok:
        raise InputError(
            f"cannot trim at altitude {altitude_m} m, Mach {mach}: residual wdot "
            f"{f[0]:.3g} m/s^2, qdot {f[1]:.3g} rad/s^2 at alpha {x[0]:.3g} deg, elevator {x[1]:.3g} deg"
        )
    fx = 0.0
    if hold_mach:
        u0 = fdm["accelerations/udot-ft_sec2"]
        fdm[fx_prop] = 1000.0
        fdm.run_ic()
        u1 = fdm["accelerations/udot-ft_sec2"]
        fx = -u0 / (u1 - u0) * 1000.0
        fdm[fx_prop] = fx
        fdm.run_ic()
    # the pitch-rate damping JSBSim's equations give at the trim (damping terms and the q u of
    # the body-axis equations), by a central difference in q about the level-flight rate
    q0 = arc_pitch_rate(fdm)
    v_m_s = fdm["velocities/vt-fps"] * FT_M
    qdot = []
    for dq in (Q_STEP_RAD_S, -Q_STEP_RAD_S):
        set_initial_conditions(fdm, altitude_m, mach, float(x[0]), 0.0, q0 + dq)
        qdot.append(fdm["accelerations/qdot-rad_sec2"])
    set_initial_conditions(fdm, altitude_m, mach, float(x[0]), 0.0, q0)
    m_q = (qdot[0] - qdot[1]) / (2.0 * Q_STEP_RAD_S)
    return {
        "alpha_trim_deg": float(x[0]),
        "elevator_trim_deg": float(x[1]),
        "trim_force_x_N": float(fx),
        "trim_residual_wdot_m_s2": float(f[0]),
        "trim_residual_qdot_rad_s2": float(f[1]),
        "dqdot_dalpha_per_s2_deg": float(jac[1, 0]),
        "dqdot_delevator_per_s2_deg": float(jac[1, 1]),
        "dwdot_dalpha_m_s2_deg": float(jac[0, 0]),
        "dqdot_dq_per_s": float(m_q),
        "z_alpha_per_s": float(-jac[0, 0] * DEG_PER_RAD / v_m_s),
    }


def trim_paper(fdm, altitude_m, mach, alpha_deg):
    """External force and pitching moment that hold the trimmed path at alpha = alpha_deg
    (the paper's assumptions, elevator 0: :mod:`hsv_jsbsim.jsbsim.simulation`).

    Returns (info, G_ned [N], w_path_ned [rad/s]) for the per-step compensation."""
    fx, fy, fz = (INJECTED_FORCE_PROPS[a] for a in "xyz")
    mprop = INJECTED_PITCH_MOMENT_PROP
    fdm[CHANNEL_CMD_PROPS["elevator"]] = 0.0
    for p in (fx, fy, fz, mprop):
        fdm[p] = 0.0
    set_initial_conditions(fdm, altitude_m, mach, alpha_deg, 0.0, 0.0)
    set_initial_conditions(fdm, altitude_m, mach, alpha_deg, 0.0, arc_pitch_rate(fdm))
    mass_kg = fdm["inertia/mass-slugs"] * SLUG_KG
    f_ext = np.array([-fdm["forces/fbx-aero-lbs"], -fdm["forces/fby-aero-lbs"], -fdm["forces/fbz-aero-lbs"]]) * LBF_N
    m_ext = -fdm["moments/m-aero-lbsft"] * LBFFT_NM
    for _ in range(4):
        fdm[fx], fdm[fy], fdm[fz], fdm[mprop] = f_ext[0], f_ext[1], f_ext[2], m_ext
        fdm.run_ic()
        acc = (
            np.array(
                [
                    fdm["accelerations/udot-ft_sec2"],
                    fdm["accelerations/vdot-ft_sec2"],
                    fdm["accelerations/wdot-ft_sec2"],
                ]
            )
            * FT_M
        )
        qdot = fdm["accelerations/qdot-rad_sec2"]
        if np.max(np.abs(acc)) < 1e-9 and abs(qdot) < 1e-11:
            break
        f_ext = f_ext - mass_kg * acc
        m_ext = m_ext - fdm["inertia/iyy-slugs_ft2"] * SLUG_FT2_KG_M2 * qdot
    f_aero = np.array([fdm["forces/fbx-aero-lbs"], fdm["forces/fby-aero-lbs"], fdm["forces/fbz-aero-lbs"]]) * LBF_N
    tlb = ned_to_body(fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], fdm["attitude/psi-rad"])
    g_ned = tlb.T @ (f_ext + f_aero)
    w_body = np.array([fdm["velocities/pi-rad_sec"], fdm["velocities/qi-rad_sec"], fdm["velocities/ri-rad_sec"]])
    w_ned = tlb.T @ w_body
    info = {
        "alpha_trim_deg": float(alpha_deg),
        "elevator_trim_deg": 0.0,
        "trim_force_x_N": float(f_ext[0]),
        "trim_force_z_N": float(f_ext[2]),
        "trim_pitch_moment_Nm": float(m_ext),
        "trim_residual_wdot_m_s2": float(acc[2]),
        "trim_residual_qdot_rad_s2": float(qdot),
    }
    return info, g_ned, w_ned
