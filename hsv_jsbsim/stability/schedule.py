"""The scheduled stability augmentation: LQR lateral gains and pole-placement pitch gains over
Mach x dynamic pressure.

Why a schedule.  The aerodynamic authority of every surface scales with the dynamic pressure
qbar (a factor 6000 between 20 km, Mach 25 and 60 km, Mach 5), the trim angle of attack moves
from 0 to 18 deg over the study envelope, and the default vehicle's weathercock stiffness
Cn_beta changes sign near Mach 14 at low alpha.  One set of gains cannot hold all of that; a
table of gains over the two variables that set the linear models can.

Method (one design per breakpoint of :data:`SCHEDULE_MACHS` x :data:`SCHEDULE_LOG10_QBAR`):

1. The flight condition: the altitude where the US Standard Atmosphere 1976 gives the static
   pressure ``p = 2 qbar / (gamma M^2)`` (:func:`altitude_for_qbar_m`), clipped to the
   atmosphere's 0-86 km (``in_atmosphere`` says where it was not), and the vertical-plane trim
   of the aircraft's tables there (:func:`hsv_jsbsim.stability.trim.vertical_trim_grid`).
   Where no level trim exists (high, slow: lift cannot carry the weight) the design uses the
   trim of the nearest breakpoint in log qbar of the same Mach that has one (``trimmed`` False),
   i.e. the largest-alpha condition the vehicle can fly.
2. Lateral: the bare airframe's 4-state model x = (beta, p, r, phi) with inputs u = (aileron,
   rudder) channel deflections (:func:`hsv_jsbsim.stability.lateral.linear_model` with every
   lateral loop off, at the trim alpha and elevator), and the linear-quadratic regulator
   u = -K x minimising int (x' Q x + u' R u) dt with Bryson's rule weights
   (Bryson & Ho, *Applied Optimal Control*, 1975, sec. 5.4; Q = diag(1/x_max^2), R =
   diag(1/u_max^2), :data:`LQR_DEFAULTS`).  The Riccati equation is solved for all breakpoints
   at once through the stable invariant subspace of the Hamiltonian matrix (Laub 1979,
   :func:`lqr_gains`; checked against ``scipy.linalg.solve_continuous_are`` in the tests).
   Where the closed loop would be faster than ``omega_max_rad_s`` (high qbar: the authority is
   large, so the optimal loop is fast) the control weight R is raised by the smallest factor
   rho >= 1 that brings every closed-loop root below omega_max (bisection on log rho): the
   roots must stay well inside what JSBSim's fixed-step integration resolves (|lambda| dt = 0.05
   at omega_max = 50 1/s, dt = 1 ms).  Full-state LQR has at least 60 deg of phase margin and an
   infinite upward gain margin in each channel at the design point (Safonov & Athans 1977).
3. Pitch: the short-period pole placement of :func:`hsv_jsbsim.stability.sas.pitch_sas_gains`
   (omega 3 Hz, zeta 0.7) on the tables' derivatives at the trim.

Tabulation.  The tables hold the normalised gains ``G = K qbar / QBAR_REF_PA`` and the law
multiplies back by ``QBAR_REF_PA / max(qbar, qbar_min)``, ``qbar_min`` the lowest breakpoint.
Where the bandwidth limit holds (high qbar: rho > 1) K falls as 1/qbar and G is constant; at low
qbar K tends to Bryson's bound ratios (about 9 deg of aileron per deg of sideslip on the default
vehicle at 316 Pa) and G grows with qbar, by a factor of about 1.8 per quarter-decade
breakpoint, so that the interpolated gain between two breakpoints is up to about 4 % above
their log-linear trend; the mechanism map, whose cells fall between the breakpoints, checks the
loop there.  Interpolation is bilinear in (Mach, log10 qbar) with the
ends held, exactly what JSBSim's ``<table>`` does; :func:`scheduled_gains` evaluates it for the
lateral model and :mod:`hsv_jsbsim.jsbsim.aircraft` writes the same tables into the aircraft's
flight control, so the linear model and the 6-DOF runs fly the same law.

The law (degrees of channel deflection, angles in degrees, rates in deg/s)::

    aileron = -s (G_a,beta beta + G_a,p p + G_a,r r + G_a,phi (phi - phi_cmd))
    rudder  = -s (G_r,beta beta + G_r,p p + G_r,r r + G_r,phi (phi - phi_cmd))
    elevator = s (G_alpha (alpha - alpha_cmd) + G_q q)          (pitch, when scheduled)
    s = QBAR_REF_PA / max(qbar, qbar_min)

Where no gains can work the design says so (``max_real_closed_per_s`` >= 0: not stabilisable
by this law), and :func:`hsv_jsbsim.stability.lateral.mechanism_map` maps where the surfaces
saturate.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from hsv_jsbsim.aero.atmosphere import MAX_ALTITUDE_M, atmosphere
from hsv_jsbsim.aero.components import build_default_components, vehicle_key
from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.stability.sas import PITCH_SAS_OMEGA_RAD_S, PITCH_SAS_ZETA, SAS_DEFAULTS, pitch_sas_gains, sas_values
from hsv_jsbsim.stability.trim import short_period_derivatives, vertical_trim_grid
from hsv_jsbsim.units import DEG_PER_RAD

__all__ = [
    "SCHEDULE_MACHS",
    "SCHEDULE_LOG10_QBAR",
    "QBAR_REF_PA",
    "LQR_DEFAULTS",
    "GAMMA_AIR",
    "CHANNELS",
    "STATES",
    "altitude_for_qbar_m",
    "lqr_gains",
    "bandwidth_limited_lqr",
    "design_schedule",
    "schedule_for",
    "remember_schedule",
    "scheduled_gains",
    "gain_scale",
]

#: Mach breakpoints of the schedule (the JSBSim tables' range, 5-25).
SCHEDULE_MACHS = (5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0)
#: log10 of the dynamic-pressure breakpoints [log10 Pa]: 316 Pa to 3.16 MPa in quarter decades
#: (the study envelope, Mach 5-25 at 20-60 km, spans 380 Pa to 2.4 MPa).
SCHEDULE_LOG10_QBAR = tuple(float(x) for x in np.round(np.arange(2.5, 6.5001, 0.25), 6))
#: Reference dynamic pressure of the normalised gains [Pa].
QBAR_REF_PA = 1.0e5
#: Ratio of specific heats of the atmosphere model (qbar = gamma p M^2 / 2).
GAMMA_AIR = 1.4
#: Input channels and states of the lateral gain matrix, in its row and column order.
CHANNELS = ("aileron", "rudder")
STATES = ("beta", "p", "r", "phi")

#: Bryson's-rule bounds of the lateral LQR (the vehicle file's ``[sas]`` ``lqr_*`` keys
#: override them): the largest acceptable sideslip [deg], roll rate [deg/s], yaw rate [deg/s],
#: roll angle [deg], aileron and rudder channel deflection [deg], and the fastest closed-loop
#: root [1/s].
LQR_DEFAULTS = {k: v for k, v in SAS_DEFAULTS.items() if k.startswith("lqr_") and k != "lqr_schedule_enabled"}

#: log10 range of the control-weight factor rho the bandwidth limit searches, and its steps.
_RHO_LOG10_MAX = 12.0
_RHO_BISECTIONS = 48


def altitude_for_qbar_m(qbar_Pa, mach):
    """Geometric altitude [m] where flight at ``mach`` has dynamic pressure ``qbar_Pa`` [Pa] in the
    US Standard Atmosphere 1976: the static pressure p = 2 qbar / (gamma M^2), inverted by
    interpolation in log p on a 1 m grid (p falls monotonically with height).  Returns
    ``(altitude_m, inside)``: altitudes clipped to 0..86 km and whether the pressure lies in
    that range.  Arrays broadcast."""
    q = check_finite("qbar_Pa", qbar_Pa)
    m = check_finite("mach", mach)
    if np.any(q <= 0) or np.any(m <= 0):
        raise InputError("qbar_Pa and mach must be > 0")
    p = 2.0 * q / (GAMMA_AIR * m * m)
    h = np.arange(0.0, MAX_ALTITUDE_M + 0.5, 1.0)
    logp = np.log(np.asarray(atmosphere(h).pressure_Pa, dtype=float))
    lp = np.log(p)
    inside = (lp <= logp[0]) & (lp >= logp[-1])
    alt = np.interp(-lp, -logp, h)  # np.interp needs increasing abscissae
    return alt, inside


def lqr_gains(A, B, Q, R):
    """The LQR gain K (u = -K x) of x' = A x + B u for the cost int (x'Qx + u'Ru) dt, for stacks of
    systems: ``A`` (..., n, n), ``B`` (..., n, m), ``Q`` (n, n) or (..., n, n), ``R`` (m, m) or
    (..., m, m).  Returns ``(K, P)``, K (..., m, n), P the Riccati solution (..., n, n).

    The stabilising solution of A'P + PA - P B R^-1 B' P + Q = 0 from the stable invariant
    subspace of the Hamiltonian H = [[A, -B R^-1 B'], [-Q, -A']] (Laub, IEEE TAC 24, 1979):
    the eigenvectors [X1; X2] of its n left-half-plane eigenvalues give P = X2 X1^-1.  NaN where
    (A, B) is not stabilisable (fewer than n stable eigenvalues or X1 singular).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    shape = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], np.shape(Q)[:-2], np.shape(R)[:-2])
    A = np.broadcast_to(A, (*shape, n, n))
    B = np.broadcast_to(B, (*shape, n, m))
    Q = np.broadcast_to(np.asarray(Q, dtype=float), (*shape, n, n))
    R = np.broadcast_to(np.asarray(R, dtype=float), (*shape, m, m))
    Rinv_Bt = np.linalg.solve(R, np.swapaxes(B, -1, -2))
    H = np.zeros((*shape, 2 * n, 2 * n))
    H[..., :n, :n] = A
    H[..., :n, n:] = -B @ Rinv_Bt
    H[..., n:, :n] = -Q
    H[..., n:, n:] = -np.swapaxes(A, -1, -2)
    w, V = np.linalg.eig(H)
    order = np.argsort(w.real, axis=-1)[..., :n]  # the n most stable eigenvalues
    Vs = np.take_along_axis(V, order[..., None, :], axis=-1)
    ws = np.take_along_axis(w, order, axis=-1)
    X1, X2 = Vs[..., :n, :], Vs[..., n:, :]
    ok = np.all(ws.real < 0, axis=-1)
    cond = np.linalg.cond(X1)
    ok &= np.isfinite(cond) & (cond < 1e12)
    X1 = np.where(ok[..., None, None], X1, np.eye(n))
    P = np.real(np.swapaxes(np.linalg.solve(np.swapaxes(X1, -1, -2), np.swapaxes(X2, -1, -2)), -1, -2))
    P = 0.5 * (P + np.swapaxes(P, -1, -2))
    K = Rinv_Bt @ P
    K = np.where(ok[..., None, None], K, np.nan)
    P = np.where(ok[..., None, None], P, np.nan)
    return K, P


def bandwidth_limited_lqr(A, B, Q, R, omega_max_rad_s):
    """:func:`lqr_gains` with the control weight raised to ``rho R`` by the smallest rho >= 1 that
    keeps every closed-loop root's modulus at or below ``omega_max_rad_s`` [1/s] (bisection on
    log10 rho over [0, 12]; rho = 1 where the plain design already does).  Returns
    ``(K, rho, closed_loop_eigenvalues)`` stacked like ``A``.  Where even rho = 1e12 is too
    fast (the open loop itself has roots above omega_max), rho = 1e12 is kept."""
    wmax = float(check_finite("omega_max_rad_s", omega_max_rad_s))
    if not wmax > 0:
        raise InputError(f"omega_max_rad_s must be > 0, got {omega_max_rad_s!r}")
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    R = np.asarray(R, dtype=float)

    def fast(log_rho):
        K, _ = lqr_gains(A, B, Q, R * (10.0**log_rho)[..., None, None])
        lam = np.linalg.eigvals(A - B @ np.nan_to_num(K))
        return ~(np.abs(lam).max(axis=-1) <= wmax), K, lam

    shape = A.shape[:-2]
    lo = np.zeros(shape)
    too_fast, K, lam = fast(lo)
    hi = np.where(too_fast, _RHO_LOG10_MAX, 0.0)
    for _ in range(_RHO_BISECTIONS):
        mid = 0.5 * (lo + hi)
        f_mid, _, _ = fast(mid)
        lo = np.where(too_fast & f_mid, mid, lo)
        hi = np.where(too_fast & ~f_mid, mid, hi)
    _, K, lam = fast(hi)
    return K, 10.0**hi, lam


def _weights(sas):
    """Q (4x4, per rad^2 of the states) and R (2x2, per rad^2 of the channels) of Bryson's rule."""
    bounds_deg = [sas[k] for k in ("lqr_beta_max_deg", "lqr_p_max_deg_s", "lqr_r_max_deg_s", "lqr_phi_max_deg")]
    chan_deg = [sas["lqr_aileron_max_deg"], sas["lqr_rudder_max_deg"]]
    for key in (*LQR_DEFAULTS,):
        if not sas[key] > 0:
            raise InputError(f"SAS value {key} = {sas[key]!r} must be > 0")
    Q = np.diag([(DEG_PER_RAD / b) ** 2 for b in bounds_deg])
    R = np.diag([(DEG_PER_RAD / c) ** 2 for c in chan_deg])
    return Q, R


def _fill_along(values, ok, axis=-1):
    """``values`` with the entries where ``ok`` is False replaced by the nearest ok entry along
    ``axis`` (index distance; ties take the lower index); rows with no ok entry are left as they are."""
    v = np.moveaxis(np.asarray(values, dtype=float).copy(), axis, -1)
    good = np.moveaxis(np.asarray(ok, dtype=bool), axis, -1)
    idx = np.arange(v.shape[-1])
    for row in np.ndindex(v.shape[:-1]):
        g = good[row]
        if g.any() and not g.all():
            src = idx[g]
            nearest = src[np.abs(idx[:, None] - src[None, :]).argmin(axis=1)]
            v[row] = v[row][nearest]
    return np.moveaxis(v, -1, axis)


def design_schedule(vehicle, machs=SCHEDULE_MACHS, log10_qbar=SCHEDULE_LOG10_QBAR, sas=None) -> xr.Dataset:
    """Design the scheduled SAS of ``vehicle`` over ``machs`` x ``log10_qbar`` [log10 Pa] (module
    docstring).  ``sas``: SAS values (``vehicle.sas`` keys) overriding the vehicle's (the
    ``lqr_*`` weights).

    Returns an ``xarray.Dataset`` over (mach, log10_qbar[, channel, state]):
    ``gain_lateral_normalised`` G [deg/deg, deg per deg/s] (K qbar / QBAR_REF_PA),
    ``gain_lateral`` K (at the breakpoint's qbar), ``gain_pitch_alpha_normalised`` and
    ``gain_pitch_q_normalised`` (the pitch law's G_alpha [deg/deg], G_q [deg per deg/s]),
    ``altitude_m``, ``alpha_deg``, ``elevator_deg``, ``trimmed``, ``in_atmosphere``,
    ``rho`` (the control-weight factor of the bandwidth limit), ``stabilisable`` (the LQR
    exists; where it does not, the gains are 0), ``max_real_closed_per_s`` and
    ``max_abs_closed_per_s`` (the closed-loop lateral roots at the design point [1/s]) and
    ``max_real_open_per_s`` (the bare airframe's).
    """
    from hsv_jsbsim.stability import lateral  # lateral evaluates schedules: import here, not at the top

    values = sas_values(vehicle, sas)
    Q, R = _weights(values)
    ms = np.asarray(check_finite("machs", machs), dtype=float)
    lq = np.asarray(check_finite("log10_qbar", log10_qbar), dtype=float)
    for name, arr in (("machs", ms), ("log10_qbar", lq)):
        if arr.ndim != 1 or arr.size < 2 or np.any(np.diff(arr) <= 0):
            raise InputError(f"{name} must be a strictly increasing 1-D list of at least 2 breakpoints, got {arr!r}")
    lo, hi = lateral.MACH_RANGE
    if ms[0] < lo or ms[-1] > hi:
        raise InputError(f"schedule Mach breakpoints {ms[0]:g}..{ms[-1]:g} outside the tables' {lo:g}..{hi:g}")
    M, LQ = np.meshgrid(ms, lq, indexing="ij")
    qbar = 10.0**LQ
    H, inside = altitude_for_qbar_m(qbar, M)
    comp = build_default_components(vehicle)
    a_t, e_t, _, _ = vertical_trim_grid(vehicle, comp, H, M)
    trimmed = np.isfinite(a_t) & inside
    alpha = np.where(trimmed, a_t, 0.0)
    elev = np.where(trimmed, e_t, 0.0)
    alpha = _fill_along(alpha, trimmed)
    elev = _fill_along(elev, trimmed)
    bare = {
        "roll_hold_enabled": 0.0,
        "yaw_damper_enabled": 0.0,
        "sideslip_feedback_enabled": 0.0,
        "aileron_rudder_interconnect_enabled": 0.0,
        "lqr_schedule_enabled": 0.0,
    }
    model = lateral.linear_model(
        vehicle, M, H, alpha, "full", elevator_deg=elev, roll_hold=False, yaw_damper=False, sas={**values, **bare}
    )
    A = np.asarray(model.A0)
    B = np.stack([model.derivatives["B_aileron"], model.B_rudder], axis=-1)
    K, rho, lam = bandwidth_limited_lqr(A, B, Q, R, values["lqr_omega_max_rad_s"])
    # where (A, B) cannot be stabilised the LQR has no solution: no feedback there (gain 0, the
    # bare airframe's roots), said by stabilisable = False and max_real_closed_per_s >= 0
    stabilisable = np.all(np.isfinite(K), axis=(-2, -1))
    K = np.where(stabilisable[..., None, None], K, 0.0)
    lam = np.where(stabilisable[..., None], lam, np.linalg.eigvals(A))
    lam_open = np.linalg.eigvals(A)
    norm = qbar / QBAR_REF_PA
    G = K * norm[..., None, None]
    sp = short_period_derivatives(vehicle, comp, H, M, alpha, elev)
    try:
        pg = pitch_sas_gains(
            sp["z_alpha_per_s"], sp["m_alpha_per_s2"], sp["m_q_per_s"], sp["m_delta_per_s2_deg"],
            PITCH_SAS_OMEGA_RAD_S, PITCH_SAS_ZETA,
        )  # fmt: skip
        g_alpha = pg["k_alpha_deg_per_rad"] / DEG_PER_RAD * norm
        g_q = pg["k_q_deg_per_rad_s"] / DEG_PER_RAD * norm
    except InputError:  # no elevator authority: no pitch schedule
        g_alpha = np.zeros(M.shape)
        g_q = np.zeros(M.shape)
    dims = ("mach", "log10_qbar")
    ds = xr.Dataset(
        {
            "gain_lateral_normalised": (
                (*dims, "channel", "state"),
                G,
                {"units": "deg/deg (rates: deg per deg/s)", "long_name": "K qbar / qbar_ref, u = -K x"},
            ),
            "gain_lateral": ((*dims, "channel", "state"), K, {"units": "deg/deg", "long_name": "LQR gain K"}),
            "gain_pitch_alpha_normalised": (dims, g_alpha, {"units": "deg/deg", "long_name": "k_alpha qbar/qbar_ref"}),
            "gain_pitch_q_normalised": (dims, g_q, {"units": "deg/(deg/s)", "long_name": "k_q qbar/qbar_ref"}),
            "altitude_m": (dims, H, {"units": "m"}),
            "alpha_deg": (dims, alpha, {"units": "deg", "long_name": "design angle of attack"}),
            "elevator_deg": (dims, elev, {"units": "deg", "long_name": "design elevator"}),
            "trimmed": (dims, trimmed, {"long_name": "a level trim exists at the breakpoint"}),
            "in_atmosphere": (dims, inside, {"long_name": "the pressure lies in the 0-86 km atmosphere"}),
            "rho": (dims, rho, {"units": "1", "long_name": "control-weight factor of the bandwidth limit"}),
            "stabilisable": (dims, stabilisable, {"long_name": "the LQR exists (gains 0 where not)"}),
            "max_real_closed_per_s": (dims, lam.real.max(axis=-1), {"units": "1/s"}),
            "max_abs_closed_per_s": (dims, np.abs(lam).max(axis=-1), {"units": "1/s"}),
            "max_real_open_per_s": (dims, lam_open.real.max(axis=-1), {"units": "1/s"}),
        },
        coords={
            "mach": ("mach", ms, {"units": "1"}),
            "log10_qbar": ("log10_qbar", lq, {"units": "log10(Pa)"}),
            "channel": ("channel", list(CHANNELS)),
            "state": ("state", list(STATES)),
        },
        attrs={
            "vehicle": getattr(vehicle, "name", "?"),
            "qbar_ref_Pa": QBAR_REF_PA,
            "method": "Bryson-weighted LQR on the bare 4-state lateral model, bandwidth-limited; "
            "pitch: short-period pole placement (hsv_jsbsim.stability.schedule)",
            **{k: float(values[k]) for k in LQR_DEFAULTS},
            "pitch_omega_rad_s": PITCH_SAS_OMEGA_RAD_S,
            "pitch_zeta": PITCH_SAS_ZETA,
        },
    )
    return ds


_SCHEDULE_CACHE: dict = {}


def schedule_for(vehicle, sas=None) -> xr.Dataset:
    """:func:`design_schedule` of ``vehicle`` at the default breakpoints, cached per vehicle content
    and SAS weights (the design takes a few seconds)."""
    values = sas_values(vehicle, sas)
    key = (vehicle_key(vehicle), tuple(float(values[k]) for k in LQR_DEFAULTS))
    if key not in _SCHEDULE_CACHE:
        if len(_SCHEDULE_CACHE) > 8:
            _SCHEDULE_CACHE.clear()
        _SCHEDULE_CACHE[key] = design_schedule(vehicle, sas=sas)
    return _SCHEDULE_CACHE[key]


def remember_schedule(vehicle, schedule: xr.Dataset, sas=None) -> None:
    """Keep ``schedule`` as :func:`schedule_for` of ``vehicle`` and ``sas``: a
    :func:`design_schedule` of them computed elsewhere (``hsv reproduce`` designs it in an idle
    worker process while its first stages compute, the same numbers bit for bit)."""
    values = sas_values(vehicle, sas)
    key = (vehicle_key(vehicle), tuple(float(values[k]) for k in LQR_DEFAULTS))
    if len(_SCHEDULE_CACHE) > 8:
        _SCHEDULE_CACHE.clear()
    _SCHEDULE_CACHE.setdefault(key, schedule)


def gain_scale(schedule: xr.Dataset, qbar_Pa):
    """The law's factor ``QBAR_REF_PA / max(qbar, qbar_min)`` [1] (module docstring)."""
    qmin = 10.0 ** float(schedule["log10_qbar"].values[0])
    return float(schedule.attrs["qbar_ref_Pa"]) / np.maximum(np.asarray(qbar_Pa, dtype=float), qmin)


def _bilinear(schedule, var, mach, qbar_Pa):
    """Bilinear interpolation of ``schedule[var]`` over (mach, log10 qbar) with the ends held, as
    JSBSim's two-dimensional ``<table>`` does; extra trailing dims kept."""
    ms = schedule["mach"].values
    lq = schedule["log10_qbar"].values
    table = np.asarray(schedule[var].values, dtype=float)
    m = np.clip(np.asarray(mach, dtype=float), ms[0], ms[-1])
    x = np.clip(np.log10(np.maximum(np.asarray(qbar_Pa, dtype=float), 1e-300)), lq[0], lq[-1])
    m, x = np.broadcast_arrays(m, x)
    i = np.clip(np.searchsorted(ms, m, side="right") - 1, 0, len(ms) - 2)
    j = np.clip(np.searchsorted(lq, x, side="right") - 1, 0, len(lq) - 2)
    u = (m - ms[i]) / (ms[i + 1] - ms[i])
    v = (x - lq[j]) / (lq[j + 1] - lq[j])
    extra = table.ndim - 2
    u = u.reshape(u.shape + (1,) * extra)
    v = v.reshape(v.shape + (1,) * extra)
    return (
        (1 - u) * (1 - v) * table[i, j]
        + u * (1 - v) * table[i + 1, j]
        + (1 - u) * v * table[i, j + 1]
        + u * v * table[i + 1, j + 1]
    )


def scheduled_gains(schedule: xr.Dataset, mach, qbar_Pa) -> dict[str, np.ndarray]:
    """The gains the scheduled law applies at (``mach``, ``qbar_Pa`` [Pa]) (arrays broadcast):
    ``lateral`` (..., 2, 4) K [deg/deg: rows aileron, rudder; columns beta, p, r, phi], and
    ``pitch_alpha``, ``pitch_q`` (...) [deg/deg, deg per deg/s]; u = -K x for the lateral law."""
    s = gain_scale(schedule, qbar_Pa)
    lat = _bilinear(schedule, "gain_lateral_normalised", mach, qbar_Pa)
    s_b = np.broadcast_to(s, lat.shape[:-2])
    return {
        "lateral": lat * s_b[..., None, None],
        "pitch_alpha": _bilinear(schedule, "gain_pitch_alpha_normalised", mach, qbar_Pa) * s_b,
        "pitch_q": _bilinear(schedule, "gain_pitch_q_normalised", mach, qbar_Pa) * s_b,
    }


def schedule_summary(schedule: xr.Dataset) -> str:
    """A few lines on a designed schedule: breakpoints, trimmed share, closed-loop roots."""
    tr = schedule["trimmed"].values
    re = schedule["max_real_closed_per_s"].values
    ab = schedule["max_abs_closed_per_s"].values
    inside = schedule["in_atmosphere"].values
    lines = [
        f"schedule of {schedule.attrs.get('vehicle', '?')}: {schedule.sizes['mach']} Mach x "
        f"{schedule.sizes['log10_qbar']} qbar breakpoints ({10 ** schedule['log10_qbar'].values[0]:.4g} to "
        f"{10 ** schedule['log10_qbar'].values[-1]:.4g} Pa)",
        f"  in the atmosphere: {inside.sum()} of {inside.size}; level trim: {tr.sum()}",
        "  closed-loop lateral roots (in the atmosphere): "
        f"slowest Re {np.nanmax(np.where(inside, re, -np.inf)):.3g} 1/s, "
        f"fastest |root| {np.nanmax(np.where(inside, ab, 0)):.3g} 1/s",
    ]
    if math.isfinite(float(np.nanmax(re))) and np.nanmax(np.where(inside, re, -np.inf)) >= 0:
        lines.append("  WARNING: some breakpoints are not stabilised by the law (max Re >= 0)")
    return "\n".join(lines)
