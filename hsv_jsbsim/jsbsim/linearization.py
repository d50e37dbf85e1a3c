"""The lateral model measured on the JSBSim aircraft, and JSBSim runs at given yaw-damper gains.

:func:`jsbsim_linearization` is :func:`hsv_jsbsim.stability.lateral.linear_model` with A0 taken
from the JSBSim aircraft itself by finite differences; :func:`yaw_damper_jsbsim_check` flies
the aircraft with the yaw damper at each gain beside the lateral model's k.  Findings on the
default vehicle are in ``docs/lateral.md``.
"""

from __future__ import annotations

import copy
import warnings
from dataclasses import replace

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import check_finite
from hsv_jsbsim.jsbsim.aircraft import (
    CHANNEL_CMD_PROPS,
    INJECTED_FORCE_PROPS,
    SAS_YAW_DAMPER_GAIN_PROP,
    SAS_YAW_DAMPER_ON_PROP,
)
from hsv_jsbsim.jsbsim.fdm import arc_pitch_rate, load, set_initial_conditions
from hsv_jsbsim.jsbsim.simulation import resolve_aircraft, simulate
from hsv_jsbsim.stability import growth, lateral
from hsv_jsbsim.stability.lateral import check_freq

__all__ = ["JSBSIM_FD_STEPS", "jsbsim_linearization", "yaw_damper_jsbsim_check"]

#: Perturbations of the JSBSim finite-difference linearisation (beta [deg], p [rad/s],
#: r [rad/s], phi [deg]): small enough for the tables' first segment (0.25 deg in beta) and
#: for the deflection the SAS answers with (the scheduled LQR moves the surfaces by up to ~9 deg
#: per deg of beta: a 0.01 deg step put the beta column off by 0.28 % through the tables'
#: beta x deflection cross terms, 0.001 deg by 7e-6), large enough against rounding (the state
#: derivatives are ~1e-12 at trim).
JSBSIM_FD_STEPS = (0.001, 1e-4, 1e-4, 0.01)


def jsbsim_linearization(
    vehicle, mach, altitude_m, alpha_deg=0.0, *, yaw_damper_gain_deg_per_deg_s=None, root_dir=None
) -> lateral.LateralModel:
    """The lateral model with A0 measured on the JSBSim aircraft itself.

    Trims the aircraft as :func:`hsv_jsbsim.jsbsim.simulation.simulate` does (``assumptions="full"``,
    ``hold_mach=True``; alpha and elevator from its ``attrs``), then sets JSBSim's initial
    conditions at the trim with each lateral state perturbed by +-:data:`JSBSIM_FD_STEPS` (in
    JSBSim's order, :func:`hsv_jsbsim.jsbsim.fdm.set_initial_conditions`) and takes central
    differences of ``aero/betadot-rad_sec``, ``accelerations/pdot-rad_sec2``,
    ``accelerations/rdot-rad_sec2`` and ``velocities/phidot-rad_sec`` (JSBSim evaluates its FCS,
    tables and equations of motion in ``run_ic``): the aircraft's own A0, SAS included.  A1 is
    that of :func:`linear_model` (the injected moments go through the same inertia).

    Use: the difference between this A0 and :func:`linear_model`'s is the aircraft's table
    discretisation (multilinear tables on the breakpoints of
    :data:`hsv_jsbsim.aero.components.DEFAULT_GRID`); the difference between this model's k and a
    JSBSim run's k is what the Floquet chain (frames, inertia, SAS, injection, integrator) adds.
    """
    trim = simulate(
        vehicle,
        float(altitude_m),
        float(mach),
        alpha_deg=float(alpha_deg),
        beta0_deg=0.0,
        duration_s=0.001,
        dt_s=0.001,
        hold_mach=True,
        root_dir=root_dir,
    ).attrs
    ref = resolve_aircraft(vehicle, "full", root_dir)
    fdm = load(ref)
    fdm.set_dt(0.001)
    fdm[CHANNEL_CMD_PROPS["elevator"]] = float(trim["elevator_trim_deg"])
    fdm[INJECTED_FORCE_PROPS["x"]] = float(trim.get("trim_force_x_N", 0.0))
    if yaw_damper_gain_deg_per_deg_s is not None:
        fdm[SAS_YAW_DAMPER_ON_PROP] = 1.0
        fdm[SAS_YAW_DAMPER_GAIN_PROP] = float(yaw_damper_gain_deg_per_deg_s)
    alpha_trim = float(trim["alpha_trim_deg"])
    h_m, m = float(altitude_m), float(mach)

    def derivs(beta_deg=0.0, p=0.0, r=0.0, phi_deg=0.0):
        def ic(q):
            set_initial_conditions(fdm, h_m, m, alpha_trim, beta_deg, q, phi_deg=phi_deg, p_rad_s=p, r_rad_s=r)

        ic(0.0)
        ic(arc_pitch_rate(fdm))  # the curved level path
        return np.array(
            [
                fdm["aero/betadot-rad_sec"],
                fdm["accelerations/pdot-rad_sec2"],
                fdm["accelerations/rdot-rad_sec2"],
                fdm["velocities/phidot-rad_sec"],
            ]
        )

    h = JSBSIM_FD_STEPS
    keys = ("beta_deg", "p", "r", "phi_deg")
    to_si = (np.radians(h[0]), h[1], h[2], np.radians(h[3]))
    A0 = np.empty((4, 4))
    for j, key in enumerate(keys):
        A0[:, j] = (derivs(**{key: h[j]}) - derivs(**{key: -h[j]})) / (2.0 * to_si[j])
    kw = (
        {}
        if yaw_damper_gain_deg_per_deg_s is None
        else {"yaw_damper_gain_deg_per_deg_s": yaw_damper_gain_deg_per_deg_s}
    )
    base = lateral.linear_model(
        vehicle, float(mach), float(altitude_m), alpha_trim, "full", elevator_deg=float(trim["elevator_trim_deg"]), **kw
    )
    deriv = dict(base.derivatives)
    deriv.update(
        jsbsim_trim={k: trim[k] for k in ("alpha_trim_deg", "elevator_trim_deg", "trim_force_x_N") if k in trim}
    )
    return replace(base, A0=A0, derivatives=deriv)


def yaw_damper_jsbsim_check(
    vehicle,
    mach,
    altitude_m,
    freq_hz,
    scale,
    gains_deg_per_deg_s,
    *,
    alpha_deg=0.0,
    duration_s=20.0,
    dt_s=0.001,
    beta0_deg=0.1,
    fit_start_s=2.0,
    root_dir=None,
):
    """JSBSim runs with the yaw damper engaged at each gain, beside the lateral model's k.

    For each gain kr [deg rudder per deg/s of r] a copy of ``vehicle`` with
    ``sas = {..., yaw_damper_enabled: 1, yaw_damper_kr_deg_per_deg_s: kr}`` is flown by
    :func:`hsv_jsbsim.jsbsim.simulation.simulate` (``assumptions="full"``, ``hold_mach=True``, sine
    fluctuation at ``freq_hz`` and ``scale``; the aircraft's SAS properties take the gain).  k of
    the run is log10 |beta(t1)/beta(t0)| / (t1 - t0) over whole forcing periods from
    ``fit_start_s`` (the fast roll and yaw-damper modes have decayed; the slow mode left is
    real, so beta keeps its sign) to the end of the run or the last sample under 6 deg.  The
    model's k is :func:`linear_model` at the run's trim alpha and elevator with the same gain.
    Returns a ``pandas.DataFrame``: ``gain_deg_per_deg_s, k_jsbsim, k_lateral, diverged,
    alpha_trim_deg, elevator_trim_deg, window_start_s, window_end_s``.
    """
    f = check_freq(freq_hz)
    rows = []
    for kr in np.atleast_1d(check_finite("gains_deg_per_deg_s", gains_deg_per_deg_s)).astype(float):
        veh = copy.copy(vehicle)
        veh.sas = dict(getattr(vehicle, "sas", {}) or {}, yaw_damper_enabled=1.0, yaw_damper_kr_deg_per_deg_s=float(kr))
        df = simulate(
            veh,
            float(altitude_m),
            float(mach),
            alpha_deg=float(alpha_deg),
            beta0_deg=float(beta0_deg),
            duration_s=float(duration_s),
            dt_s=float(dt_s),
            fluctuation={"model": "sine", "freq_hz": f, "scale": float(scale)},
            beta_limit_deg=6.0,
            hold_mach=True,
            root_dir=root_dir,
        )
        at, et = float(df.attrs["alpha_trim_deg"]), float(df.attrs["elevator_trim_deg"])
        t = df["time_s"].to_numpy()
        b = df["beta_deg"].to_numpy()
        ok = np.abs(b) < 6.0
        t_end = float(t[ok][-1]) if ok.any() else float(t[0])
        n = int(np.floor((t_end - fit_start_s) * f + 1e-9))
        k_j = float("nan")
        t1 = fit_start_s + n / f
        if n >= 1:
            sel = (t >= fit_start_s - 1e-9) & (t <= t1 + 1e-9)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                k_j = growth.estimate_growth(t[sel], b[sel], freq_hz=f, method="paper").k_log10_per_s
        model = lateral.linear_model(
            vehicle,
            float(mach),
            float(altitude_m),
            at,
            "full",
            elevator_deg=et,
            yaw_damper_gain_deg_per_deg_s=float(kr),
        )
        rows.append(
            {
                "gain_deg_per_deg_s": float(kr),
                "k_jsbsim": float(k_j),
                "k_lateral": float(model.growth_rate(f, float(scale))),
                "diverged": bool(df.attrs["diverged"]),
                "alpha_trim_deg": at,
                "elevator_trim_deg": et,
                "window_start_s": float(fit_start_s),
                "window_end_s": float(t1) if n >= 1 else float("nan"),
            }
        )
    return pd.DataFrame(rows)
