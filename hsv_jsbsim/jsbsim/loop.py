"""The step loop of a JSBSim run: fluctuation injection, the per-step compensation of the
paper's assumptions, the Python pitch SAS, divergence checks and the record.

One loop (:func:`run_loop`) for every run.  Between recorded rows (every ``record_every``
steps) it reads beta, writes the moments and steps JSBSim, nothing more; a row also reads the
recorded state (:data:`hsv_jsbsim.jsbsim.history.RECORD`), checks alpha and re-evaluates the
fluctuation coefficients when due.  The parts that differ between runs are precomputed before
the loop: the injection (``g``, ``parametric``, ``coeff_fn``), the paper's compensation
(:func:`paper_compensation`, a closure over cached property nodes) and the Python pitch SAS.
Property nodes are cached and their ``get_double_value`` / ``set_double_value`` pre-bound;
nothing is allocated per step but Python floats.  A moment written before ``fdm.run()`` acts
over that step, computed from the state at its start.
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.aero.atmosphere import MAX_ALTITUDE_M
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import (
    CHANNEL_CMD_PROPS,
    CHANNEL_POS_PROPS,
    INJECTED_FORCE_PROPS,
    INJECTED_PITCH_MOMENT_PROP,
    INJECTED_ROLL_MOMENT_PROP,
    INJECTED_YAW_MOMENT_PROP,
)
from hsv_jsbsim.jsbsim.fdm import nodes
from hsv_jsbsim.jsbsim.history import COLUMNS, RECORD, SURFACE_CHANNELS
from hsv_jsbsim.prms.levels import mathieu_coefficients
from hsv_jsbsim.units import DEG_PER_RAD, FT_M, LBF_N, LBFFT_NM

__all__ = ["PAPER_READ", "STOP_TOL_DEG", "CoefficientSchedule", "paper_compensation", "run_loop"]

#: A surface within this of a deflection limit [deg] is at its stop (JSBSim's <clipto> returns
#: the limit itself; 1e-6 deg is far below any commanded motion and far above round-off).
STOP_TOL_DEG = 1e-6

#: Properties the paper's compensation reads every step.
PAPER_READ = (
    "velocities/pi-rad_sec",
    "velocities/qi-rad_sec",
    "velocities/ri-rad_sec",
    "forces/fbx-aero-lbs",
    "forces/fby-aero-lbs",
    "forces/fbz-aero-lbs",
    "moments/m-aero-lbsft",
    "aero/alphadot-rad_sec",
    "moments/l-aero-lbsft",
)


class CoefficientSchedule:
    """N_betaf, L_betaf [N m/rad] at (Mach, altitude, angle of attack), trilinear on a local
    3x3x3 grid of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients` (rebuilt, centred on the
    current condition, when the vehicle leaves it).

    The half-widths (:attr:`DM` relative Mach, :attr:`DH` [m], :attr:`DA` [deg]) keep the
    interpolation error small: N_betaf of the default vehicle at 50 km, Mach 10 goes from 12.8 to
    36.0 N m/rad between alpha 0 and 5 deg with a second difference below 0.9 N m/rad/deg^2, so
    linear interpolation over 0.5 deg is within 0.03 N m/rad of it.  The angle of attack is
    clipped to +-:attr:`ALPHA_CLIP_DEG` (a tumbling vehicle, which the alpha limit stops, stays
    inside the facet flow's |alpha| < 90 deg)."""

    DM = 0.05  # relative Mach half-width of the local grid
    DH = 2000.0  # altitude half-width [m]
    DA = 0.5  # angle-of-attack half-width [deg]
    ALPHA_CLIP_DEG = 80.0

    def __init__(self, vehicle):
        self.vehicle = vehicle
        self.grid: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def _build(self, mach, alt, alpha) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        ms = mach * np.array([1 - self.DM, 1.0, 1 + self.DM])
        hs = np.clip(alt + np.array([-self.DH, 0.0, self.DH]), 0.0, MAX_ALTITUDE_M)
        if hs[0] == hs[1]:
            hs[1] = hs[0] + self.DH
            hs[2] = hs[1] + self.DH
        if hs[2] == hs[1]:
            hs[1] = hs[2] - self.DH
            hs[0] = hs[1] - self.DH
        as_ = alpha + np.array([-self.DA, 0.0, self.DA])
        mc = mathieu_coefficients(self.vehicle, ms[:, None, None], hs[None, :, None], as_[None, None, :])
        self.grid = (ms, hs, as_, np.asarray(mc.N_betaf, float), np.asarray(mc.L_betaf, float))
        return self.grid

    def at(self, mach, alt, alpha_deg):
        """(N_betaf, L_betaf) [N m/rad] at Mach ``mach``, altitude ``alt`` [m] and angle of
        attack ``alpha_deg`` [deg]."""
        a = min(max(float(alpha_deg), -self.ALPHA_CLIP_DEG), self.ALPHA_CLIP_DEG)
        grid = self.grid
        if grid is None or not (
            grid[0][0] <= mach <= grid[0][-1] and grid[1][0] <= alt <= grid[1][-1] and grid[2][0] <= a <= grid[2][-1]
        ):
            grid = self._build(mach, alt, a)
        ms, hs, as_, nf, lf = grid
        i = min(max(int(np.searchsorted(ms, mach) - 1), 0), 1)
        j = min(max(int(np.searchsorted(hs, alt) - 1), 0), 1)
        k = min(max(int(np.searchsorted(as_, a) - 1), 0), 1)
        u = (mach - ms[i]) / (ms[i + 1] - ms[i])
        v = (alt - hs[j]) / (hs[j + 1] - hs[j])
        w = (a - as_[k]) / (as_[k + 1] - as_[k])

        def tri(c):
            c0 = (1 - u) * (1 - v) * c[i, j, k] + u * (1 - v) * c[i + 1, j, k]
            c0 += (1 - u) * v * c[i, j + 1, k] + u * v * c[i + 1, j + 1, k]
            c1 = (1 - u) * (1 - v) * c[i, j, k + 1] + u * (1 - v) * c[i + 1, j, k + 1]
            c1 += (1 - u) * v * c[i, j + 1, k + 1] + u * v * c[i + 1, j + 1, k + 1]
            return float((1 - w) * c0 + w * c1)

        return tri(nf), tri(lf)


def paper_compensation(fdm, paper, node, g_phi, g_theta, g_psi, g_alpha, set_L, set_N):
    """The per-step external reactions of the paper's assumptions (:mod:`hsv_jsbsim.jsbsim.simulation`):
    a function ``comp(n, Li, Ni) -> Li`` that writes the roll, pitch and yaw moments and the
    forces for step ``n`` with the injected moments ``Li``, ``Ni`` [N m] and returns the roll
    moment to record (0 with the roll frozen).  ``paper`` holds the trim's constants."""
    g_pi = node["velocities/pi-rad_sec"].get_double_value
    g_qi = node["velocities/qi-rad_sec"].get_double_value
    g_ri = node["velocities/ri-rad_sec"].get_double_value
    g_fx = node["forces/fbx-aero-lbs"].get_double_value
    g_fy = node["forces/fby-aero-lbs"].get_double_value
    g_fz = node["forces/fbz-aero-lbs"].get_double_value
    g_my = node["moments/m-aero-lbsft"].get_double_value
    g_ad = node["aero/alphadot-rad_sec"].get_double_value
    g_lx = node["moments/l-aero-lbsft"].get_double_value
    set_M = node[INJECTED_PITCH_MOMENT_PROP].set_double_value
    set_Fx = node[INJECTED_FORCE_PROPS["x"]].set_double_value
    set_Fy = node[INJECTED_FORCE_PROPS["y"]].set_double_value
    set_Fz = node[INJECTED_FORCE_PROPS["z"]].set_double_value
    roll_free = paper["roll"] == "free"
    Ixx, Iyy, Izz, Ixz = paper["inertia"]
    alpha_hold = paper["alpha_rad"]
    kp_alpha = Iyy * paper["alpha_hold_omega"] ** 2
    kd_alpha = Iyy * 2.0 * paper["alpha_hold_zeta"] * paper["alpha_hold_omega"]
    GN, GE, GD = paper["G_ned"]
    WN, WE, WD = paper["w_ned"]
    lbf, lbfft = LBF_N, LBFFT_NM
    sin, cos = math.sin, math.cos
    prev = [0.0] * 5  # the aero outputs of the previous step (lx, my, fx, fy, fz)

    def comp(n, Li, Ni):
        ph = g_phi()
        th = g_theta()
        ps = g_psi()
        sph = sin(ph)
        cph = cos(ph)
        sth = sin(th)
        cth = cos(th)
        sps = sin(ps)
        cps = cos(ps)
        r11 = cth * cps
        r12 = cth * sps
        r13 = -sth
        r21 = sph * sth * cps - cph * sps
        r22 = sph * sth * sps + cph * cps
        r23 = sph * cth
        r31 = cph * sth * cps + sph * sps
        r32 = cph * sth * sps - sph * cps
        r33 = cph * cth
        wx = r11 * WN + r12 * WE + r13 * WD
        wy = r21 * WN + r22 * WE + r23 * WD
        wz = r31 * WN + r32 * WE + r33 * WD
        pw = g_pi()
        qw = g_qi()
        rw = g_ri()
        ux = pw - wx
        uy = qw - wy
        uz = rw - wz
        hx = Ixx * pw - Ixz * rw
        hy = Iyy * qw
        hz = Izz * rw - Ixz * pw
        cx = uy * wz - uz * wy
        cy = uz * wx - ux * wz
        cz = ux * wy - uy * wx
        # JSBSim's aero outputs read now belong to the start of the previous step: extrapolate
        # them linearly to this step's start (second-order cancellation)
        lx = g_lx()
        my = g_my()
        fx = g_fx()
        fy = g_fy()
        fz = g_fz()
        if n:
            lx_e = 2.0 * lx - prev[0]
            my_e = 2.0 * my - prev[1]
            fx_e = 2.0 * fx - prev[2]
            fy_e = 2.0 * fy - prev[3]
            fz_e = 2.0 * fz - prev[4]
        else:
            lx_e = lx
            my_e = my
            fx_e = fx
            fy_e = fy
            fz_e = fz
        prev[0] = lx
        prev[1] = my
        prev[2] = fx
        prev[3] = fy
        prev[4] = fz
        if roll_free:
            set_L(Li + (qw * hz - rw * hy) - (Ixx * cx - Ixz * cz))
        else:  # the whole roll moment cancelled: p_rel' = 0, phi stays 0
            Li = 0.0
            set_L((qw * hz - rw * hy) - (Ixx * cx - Ixz * cz) - lx_e * lbfft)
        set_M((rw * hx - pw * hz) - Iyy * cy - my_e * lbfft - kp_alpha * (g_alpha() - alpha_hold) - kd_alpha * g_ad())
        set_N(Ni + (pw * hy - qw * hx) - (Izz * cz - Ixz * cx))
        set_Fx(r11 * GN + r12 * GE + r13 * GD - fx_e * lbf)
        set_Fy(r21 * GN + r22 * GE + r23 * GD - fy_e * lbf)
        set_Fz(r31 * GN + r32 * GE + r33 * GD - fz_e * lbf)
        return Li

    return comp


def run_loop(
    fdm,
    n_steps,
    dt_s,
    *,
    g,
    parametric,
    coeff_fn,
    update_every,
    beta_limit_rad,
    paper=None,
    stop_on_script_end=False,
    record_every=1,
    pitch_sas=None,
    alpha_limit_rad=None,
    surfaces=None,
    extra_record=None,
):
    """Step JSBSim ``n_steps`` times (or until the script ends); return (arrays, diverged, script_ended).

    ``g``: list of the modulation per step (or None: no injection); ``coeff_fn(mach, alt,
    alpha_deg)`` -> (N_coef, L_coef) [N m per unit g (per rad of beta if parametric)] at the
    current Mach, altitude [m] and angle of attack [deg], re-evaluated at the first recorded row
    at or after every ``update_every`` steps; ``paper``: the compensation constants
    of the paper's assumptions or None; ``pitch_sas``: the Python pitch SAS (trim elevator
    [deg], gains [deg/rad, deg/(rad/s)], trim alpha [rad] and q [rad/s]) or None.  The run stops
    (diverged) when |beta| reaches ``beta_limit_rad`` (every step), alpha departs from its
    initial value by ``alpha_limit_rad`` (every row) or a recorded state is non-finite; the
    state that crossed the limit is the last row (with the injected moments of that step, or
    zero with the paper's compensation, which is not applied there).

    At every recorded row (only there) the channel positions ``fcs/<channel>-pos-deg`` (NaN for
    an aircraft without them) and, with ``surfaces`` (a list of (position property, lower,
    upper limit [deg]) of the control surfaces), the number of surfaces within
    :data:`STOP_TOL_DEG` of a limit (NaN without ``surfaces``) are read.

    ``extra_record``: a mapping ``{column: JSBSim property}`` of more columns to record (read
    only at recorded rows, as JSBSim gives them: name the column in the property's unit), after
    the columns of :data:`~hsv_jsbsim.jsbsim.history.COLUMNS` in ``arrays``; InputError for a
    property the aircraft lacks or a column name already taken.
    """
    extra = dict(extra_record or {})
    taken = [c for c in extra if c in COLUMNS]
    if taken:
        raise InputError(f"extra recorded columns {taken} are already columns of every history")
    read_paths = [p for _, p, _ in RECORD]
    read_paths += [p for p in extra.values() if p not in read_paths]
    write_paths = [INJECTED_ROLL_MOMENT_PROP, INJECTED_YAW_MOMENT_PROP]
    if paper is not None:
        read_paths += list(PAPER_READ)
        write_paths += [INJECTED_PITCH_MOMENT_PROP] + [INJECTED_FORCE_PROPS[a] for a in "xyz"]
    node = nodes(fdm, read_paths + write_paths)
    getters = [node[p].get_double_value for _, p, _ in RECORD]
    (g_beta, g_alpha, g_p, g_q, g_r, g_phi, g_theta, g_psi, g_h, g_mach, g_qbar) = getters
    set_L = node[INJECTED_ROLL_MOMENT_PROP].set_double_value
    set_N = node[INJECTED_YAW_MOMENT_PROP].set_double_value
    run = fdm.run
    n_max = int(n_steps)
    stride = max(1, int(record_every))
    cols = [[0.0] * (n_max // stride + 2) for _ in range(len(COLUMNS) + len(extra))]
    (
        c_t,
        c_beta,
        c_alpha,
        c_p,
        c_q,
        c_r,
        c_phi,
        c_theta,
        c_psi,
        c_h,
        c_mach,
        c_qbar,
        c_L,
        c_N,
        c_de,
        c_da,
        c_dr,
        c_stop,
    ) = cols[: len(COLUMNS)]
    extras = [(col, node[p].get_double_value) for col, p in zip(cols[len(COLUMNS) :], extra.values(), strict=True)]
    pm = fdm.get_property_manager()
    nan = math.nan

    def _getter(path):
        return pm.get_node(path).get_double_value if pm.hasNode(path) else (lambda: nan)

    g_de, g_da, g_dr = (_getter(CHANNEL_POS_PROPS[c]) for c in SURFACE_CHANNELS)
    stops = None
    if surfaces is not None:
        stops = [
            (_getter(prop), float(lo) + STOP_TOL_DEG, float(hi) - STOP_TOL_DEG)
            for prop, lo, hi in surfaces
            if pm.hasNode(prop)
        ]
        if len(stops) != len(surfaces):
            stops = None  # a surface the aircraft lacks: saturation unknown
    lim = float(beta_limit_rad)
    alim = math.inf if alpha_limit_rad is None else float(alpha_limit_rad)
    alpha0 = g_alpha()  # the limit applies to the departure from the initial alpha
    inject = g is not None
    comp = None if paper is None else paper_compensation(fdm, paper, node, g_phi, g_theta, g_psi, g_alpha, set_L, set_N)
    pitch = pitch_sas is not None
    if pitch:
        elev = CHANNEL_CMD_PROPS["elevator"]
        set_E = nodes(fdm, [elev])[elev].set_double_value
        e0, ka, kq, a0, q0 = (
            pitch_sas[k] for k in ("elevator_deg", "k_alpha_deg_per_rad", "k_q_deg_per_rad_s", "alpha_rad", "q_rad_s")
        )
    cN = cL = 0.0
    next_update = 0
    diverged = False
    ended = False

    def record(i, n, b, Li, Ni):
        """Fill row ``i`` (step ``n``) of the record; return its alpha [rad]."""
        c_t[i] = n * dt_s
        c_beta[i] = b
        c_alpha[i] = alpha = g_alpha()
        c_p[i] = g_p()
        c_q[i] = g_q()
        c_r[i] = g_r()
        c_phi[i] = g_phi()
        c_theta[i] = g_theta()
        c_psi[i] = g_psi()
        c_h[i] = g_h()
        c_mach[i] = g_mach()
        c_qbar[i] = g_qbar()
        c_L[i] = Li
        c_N[i] = Ni
        c_de[i] = g_de()
        c_da[i] = g_da()
        c_dr[i] = g_dr()
        if stops is None:
            c_stop[i] = nan
        else:
            k = 0
            for get, lo, hi in stops:
                d = get()
                if d <= lo or d >= hi:
                    k += 1
            c_stop[i] = float(k)
        for col, get in extras:
            col[i] = get()
        return alpha

    i = 0
    n = 0
    while n < n_max:
        # a recorded row: coefficient update, checks, the record
        if inject and n >= next_update:
            cN, cL = coeff_fn(g_mach(), g_h() * FT_M, g_alpha() * DEG_PER_RAD)
            next_update += update_every
        b = g_beta()
        if not (-lim < b < lim):  # also catches NaN
            diverged = True
            if comp is not None:  # the crossing state, no compensation applied
                if i < len(c_t):
                    record(i, n, b, 0.0, 0.0)
                    i += 1
                break
        if not inject:
            Ni = Li = 0.0
        elif comp is not None:  # the order of the products of the paper's loop before issue 12
            gn = g[n]
            Ni, Li = (cN * gn * b, cL * gn * b) if parametric else (cN * gn, cL * gn)
        else:
            gb = g[n] * b if parametric else g[n]
            Ni = cN * gb
            Li = cL * gb
        if comp is not None:
            Li = comp(n, Li, Ni)
        elif inject:
            set_N(Ni)
            set_L(Li)
        if pitch:
            set_E(e0 + ka * (g_alpha() - a0) + kq * (g_q() - q0))
        alpha = record(i, n, b, Li, Ni)
        i += 1
        if diverged or not (-alim < alpha - alpha0 < alim):
            diverged = True
            break
        if not run() and stop_on_script_end:
            ended = True
            break
        # the steps up to the next row: beta, the moments, JSBSim
        seg_end = min(n + stride, n_max)
        m = n + 1
        for m in range(n + 1, seg_end):
            b = g_beta()
            if not (-lim < b < lim):
                break
            if comp is not None:
                if inject:
                    gm = g[m]
                    comp(m, cL * gm * b, cN * gm * b) if parametric else comp(m, cL * gm, cN * gm)
                else:
                    comp(m, 0.0, 0.0)
            elif inject:
                gb = g[m] * b if parametric else g[m]
                set_N(cN * gb)
                set_L(cL * gb)
            if pitch:
                set_E(e0 + ka * (g_alpha() - a0) + kq * (g_q() - q0))
            if not run() and stop_on_script_end:
                ended = True
                break
        else:
            m = seg_end
        if ended:
            break
        n = m  # the next row is at step m (the diverged state is recorded there, then stop)
    if not diverged and not ended and i < len(c_t) and (i == 0 or c_t[i - 1] < n_max * dt_s - 1e-12):
        # the state at the end of the run (no moment acts after it)
        record(i, n_max, g_beta(), 0.0, 0.0)
        i += 1
    out, finite = _arrays(cols, i, tuple(extra))
    return out, diverged or not finite, ended


def _arrays(cols, n_rec, extra_names=()):
    """The recorded rows as arrays in the columns' units, cut before the first non-finite row;
    (arrays, whether every row was finite).  ``extra_names``: the columns after :data:`COLUMNS`."""
    out = {}
    extra = tuple((c, None, 1.0) for c in (*COLUMNS[len(RECORD) + 1 :], *extra_names))
    for (name, _, fac), col in zip((("time_s", None, 1.0), *RECORD, *extra), cols, strict=True):
        arr = np.array(col[:n_rec], dtype=float)
        out[name] = arr * fac if fac != 1.0 else arr
    finite = np.ones(n_rec, dtype=bool)
    for name in COLUMNS[: len(RECORD) + 3]:  # the state and the moments (surfaces may be NaN)
        finite &= np.isfinite(out[name])
    if finite.all():
        return out, True
    first = int(np.flatnonzero(~finite)[0])
    return {k: v[:first] for k, v in out.items()}, False
