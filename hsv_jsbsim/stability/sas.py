"""The stability augmentation: the lateral SAS settings and the one pitch-SAS design.

Lateral loops (roll hold, yaw damper, sideslip feedback, aileron-rudder interconnect, gain
schedule): the settings a vehicle file may give (``vehicle.sas``), with the defaults of
:data:`SAS_DEFAULTS`; the JSBSim aircraft writes them into its FCS and the lateral model uses
the same values (:func:`sas_values`).

Pitch SAS (:func:`pitch_sas_gains`): the angle-of-attack and pitch-rate feedback on the
elevator channel that places the short-period roots.  The default vehicle is statically
unstable in pitch (Cm_alpha > 0 at Mach 10: the CG of a uniform tetrahedron lies aft of the
neutral point), so every full-physics JSBSim run and the aircraft's own FCS need it.  One design,
fed with derivatives from the aircraft's tables (the aircraft writer) or measured on the
JSBSim FDM (a run's trim).
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.units import DEG_PER_RAD

__all__ = [
    "SAS_DEFAULTS",
    "PITCH_SAS_OMEGA_RAD_S",
    "PITCH_SAS_ZETA",
    "sas_values",
    "pitch_sas_gains",
    "pitch_sas_gains_deg",
]

#: SAS values used when the vehicle file gives none (roll hold on, the other loops off, no
#: gain schedule); the keys are every setting a vehicle's ``sas`` table may hold.
SAS_DEFAULTS = {
    "roll_hold_enabled": 1.0,
    "roll_hold_phi_command_deg": 0.0,
    "roll_hold_kphi_deg_per_deg": 1.0,
    "roll_hold_kp_deg_per_deg_s": 0.1,
    "yaw_damper_enabled": 0.0,
    "yaw_damper_kr_deg_per_deg_s": 0.0,
    "sideslip_feedback_enabled": 0.0,
    "sideslip_feedback_kbeta_deg_per_deg": 0.0,
    "aileron_rudder_interconnect_enabled": 0.0,
    "aileron_rudder_interconnect_k_deg_per_deg": 0.0,
    "gain_schedule_qbar_ref_Pa": 0.0,
    "gain_schedule_max_factor": 100.0,
    # the scheduled LQR lateral law and the scheduled pitch gains (hsv_jsbsim.stability.schedule)
    "lqr_schedule_enabled": 0.0,
    "lqr_beta_max_deg": 1.0,
    "lqr_p_max_deg_s": 10.0,
    "lqr_r_max_deg_s": 5.0,
    "lqr_phi_max_deg": 5.0,
    "lqr_aileron_max_deg": 10.0,
    "lqr_rudder_max_deg": 10.0,
    "lqr_omega_max_rad_s": 50.0,
    "pitch_schedule_enabled": 0.0,
}

#: Short-period roots the pitch SAS places: natural frequency [rad/s] and damping ratio.
PITCH_SAS_OMEGA_RAD_S = 2.0 * math.pi * 3.0
PITCH_SAS_ZETA = 0.7


def sas_values(vehicle, overrides=None) -> dict[str, float]:
    """The vehicle's SAS settings: :data:`SAS_DEFAULTS` updated by ``vehicle.sas`` and then by
    ``overrides`` (same keys).  Raises InputError naming an unknown key or a non-finite value."""
    values = dict(SAS_DEFAULTS)
    name = getattr(vehicle, "name", "?")
    for key, val in {**dict(getattr(vehicle, "sas", {}) or {}), **dict(overrides or {})}.items():
        if key not in SAS_DEFAULTS:
            raise InputError(f"vehicle {name!r}: unknown SAS key {key!r} (known: {', '.join(SAS_DEFAULTS)})")
        v = float(val)
        if not math.isfinite(v):
            raise InputError(f"vehicle {name!r}: SAS value {key} = {v!r} is not finite")
        values[key] = v
    return values


def pitch_sas_gains(
    z_alpha_per_s, m_alpha_per_s2, m_q_per_s, m_delta_per_s2_deg, omega_rad_s=PITCH_SAS_OMEGA_RAD_S, zeta=PITCH_SAS_ZETA
) -> dict[str, float]:
    """Gains of the pitch SAS ``elevator = k_alpha alpha + k_q q`` (perturbations) that place the
    short-period roots at ``s^2 + 2 zeta omega s + omega^2``.

    Short-period model (Etkin & Reid, *Dynamics of Flight*, sec. 6.4; speed and pitch attitude
    frozen)::

        alpha' = q - Z_alpha alpha
        q'     = M_alpha alpha + M_q q + M_delta elevator

    ``z_alpha_per_s`` = qbar S CL_alpha / (m V) [1/s] (lift per unit alpha over m V; > 0 for a
    lifting body), ``m_alpha_per_s2`` [1/s^2 per rad of alpha], ``m_q_per_s`` [1/s per rad/s of
    q], ``m_delta_per_s2_deg`` [rad/s^2 per deg of elevator].  The closed-loop matrix
    [[-Z_alpha, 1], [M_alpha + M_delta k_alpha, M_q + M_delta k_q]] has the characteristic
    polynomial s^2 + (Z_alpha - M_q') s - (Z_alpha M_q' + M_alpha'), hence
    ``M_q' = Z_alpha - 2 zeta omega`` and ``M_alpha' = -omega^2 - Z_alpha M_q'``.

    Returns ``{"k_alpha_deg_per_rad", "k_q_deg_per_rad_s"}`` [deg of elevator per rad of alpha,
    per rad/s of q; arrays for array input] (divide by :data:`hsv_jsbsim.units.DEG_PER_RAD` for deg/deg).  Raises
    InputError when the elevator has no pitch authority.
    """
    m_e = np.asarray(m_delta_per_s2_deg, dtype=float)
    if not np.all(np.isfinite(m_e) & (np.abs(m_e) > 0.0)):
        bad = m_e[~(np.isfinite(m_e) & (np.abs(m_e) > 0.0))].ravel()[0] if m_e.ndim else m_e
        raise InputError(
            f"the elevator has no pitch authority (M_delta = {float(bad)!r} rad/s^2 per deg): no pitch SAS possible"
        )
    z_a = np.asarray(z_alpha_per_s, dtype=float)
    mq_total = z_a - 2.0 * zeta * omega_rad_s  # required M_q + M_delta k_q [1/s]
    ma_total = -(omega_rad_s**2) - mq_total * z_a  # required M_alpha + M_delta k_alpha [1/s^2]
    k_a = (ma_total - np.asarray(m_alpha_per_s2, dtype=float)) / m_e
    k_q = (mq_total - np.asarray(m_q_per_s, dtype=float)) / m_e
    return {
        "k_alpha_deg_per_rad": float(k_a) if k_a.ndim == 0 else k_a,
        "k_q_deg_per_rad_s": float(k_q) if k_q.ndim == 0 else k_q,
    }


def pitch_sas_gains_deg(
    z_alpha_per_s, m_alpha_per_s2, m_q_per_s, m_delta_per_s2_deg, omega_rad_s=PITCH_SAS_OMEGA_RAD_S, zeta=PITCH_SAS_ZETA
) -> tuple[float, float]:
    """:func:`pitch_sas_gains` as (k_alpha [deg/deg], k_q [deg per deg/s]), the aircraft FCS's units."""
    g = pitch_sas_gains(z_alpha_per_s, m_alpha_per_s2, m_q_per_s, m_delta_per_s2_deg, omega_rad_s, zeta)
    return g["k_alpha_deg_per_rad"] / DEG_PER_RAD, g["k_q_deg_per_rad_s"] / DEG_PER_RAD
