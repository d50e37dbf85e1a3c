"""Stage 5: JSBSim runs at 20 km, Mach 10 under the paper's assumptions and full physics."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.jsbsim.predictions import predicted_growth
from hsv_jsbsim.jsbsim.simulation import simulate
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.analyses import jsbsim_errors, tongue_scale
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers

TITLE = "5. JSBSim runs with injected fluctuation"


#: Fit window [s] of k in the full-physics runs and the growing case: the SAS damps beta at about
#: 1.4 log10/s, so it reaches round-off (1e-8 deg) within 6 s, and a growing beta must stay in
#: the linear range of the tables (|beta| well under 1 deg); the window starts after the fast
#: SAS modes decay.
GROWTH_WINDOW_S = (1.0, 4.0)
#: Initial sideslip [deg] of the growing (tongue) case: at k ~ 1.2 log10/s it stays below
#: 0.1 deg over the fit window.
GROWING_BETA0_DEG = 1e-6


def _jsbsim_cases(a: float, b: float):
    """The JSBSim cases of stage 5: (label, fluctuation dict or None, dt_s, beta0_deg)."""
    cases = [("no fluctuation", None, 0.001, 1.0)]
    for f, dt in ((1.0, 0.001), (10.0, 0.001), (100.0, 0.00025)):
        cases.append((f"sine {f:g} Hz, scale 1", {"model": "sine", "freq_hz": f, "scale": 1.0}, dt, 1.0))
    s = tongue_scale(a, b, 1.0)
    if s is not None:  # a growing case starts small, so that beta stays in the linear range
        cases.append((f"sine 1 Hz, scale {s:g} (inside a tongue)", {"model": "sine", "freq_hz": 1.0, "scale": s},
                      0.001, GROWING_BETA0_DEG))
    cases.append(("broadband, scale 1", {"model": "broadband", "scale": 1.0}, 0.001, 1.0))
    return cases


def stage_jsbsim(ctx: Context) -> Section:
    """Stage 5: JSBSim runs at 20 km, Mach 10 under the paper's assumptions and full physics."""
    import matplotlib.pyplot as plt

    paper = paper_numbers()
    alt, mach = paper.altitudes_m[0], paper.mach
    mc = fluctuation.mathieu_coefficients(ctx.vehicle, mach, alt, 0.0)
    a, b = float(mc.a), float(mc.b)
    duration = 6.0 if ctx.quick else 20.0
    rows, histories = [], {}
    for label, fl, dt, beta0 in _jsbsim_cases(a, b):
        for assumptions in ("paper", "full"):
            window = GROWTH_WINDOW_S if assumptions == "full" or beta0 == GROWING_BETA0_DEG else None
            df = simulate(ctx.vehicle, alt, mach, alpha_deg=0.0, beta0_deg=beta0, duration_s=duration, dt_s=dt,
                          fluctuation=fl, seed=1, assumptions=assumptions, growth_window_s=window)
            pred = predicted_growth(ctx.vehicle, alt, mach, 0.0, fluctuation=fl, assumptions=assumptions,
                                    tau_s=df.attrs.get("tau_s"), alpha_trim_deg=df.attrs.get("alpha_trim_deg"),
                                    elevator_trim_deg=df.attrs.get("elevator_trim_deg"))
            at = df.attrs
            rows.append(dict(
                case=label, assumptions=assumptions,
                k_jsbsim=float(at.get("k_log10_per_s", np.nan)),
                k_mathieu=np.nan if pred["k_mathieu"] is None else float(pred["k_mathieu"]),
                k_lateral=np.nan if pred["k_lateral"] is None else float(pred["k_lateral"]),
                max_abs_beta_deg=float(np.nanmax(np.abs(df["beta_deg"].to_numpy()))),
                diverged=bool(at.get("diverged", False)),
                altitude_drift_m=float(at.get("altitude_drift_m", np.nan)),
                mach_drift=float(at.get("mach_drift", np.nan)),
            ))
            histories[(label, assumptions)] = df
    frame = pd.DataFrame(rows)
    tpath = ctx.table("jsbsim_runs", frame)
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    for ax, assumptions in zip(axes, ("paper", "full")):
        for (label, asm), df in histories.items():
            if asm == assumptions:
                ax.semilogy(df["time_s"], np.abs(df["beta_deg"]), lw=0.8, label=label)
        ax.set_ylabel("|beta| [deg]")
        ax.set_title(f"JSBSim, 20 km, Mach 10, assumptions = {assumptions!r}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    fpath = ctx.figure_path("jsbsim_beta")
    fig.savefig(fpath, dpi=100)
    plt.close(fig)
    shown = frame[["case", "assumptions", "k_jsbsim", "k_mathieu", "k_lateral", "max_abs_beta_deg", "diverged",
                   "altitude_drift_m", "mach_drift"]]
    errors = jsbsim_errors(frame)
    err_paper, err_full = errors["err_paper"], errors["err_full"]
    text = f"""
The generated JSBSim aircraft flown from a trimmed condition at 20 km, Mach 10, alpha 0 with
beta(0) = 1 deg ({GROWING_BETA0_DEG:g} deg for the growing case), {duration:g} s per run, Adams-Bashforth rotational integrators, the p_rms moments
injected by the per-step Python callback. k [log10/s] from the JSBSim time history
(`hsv_jsbsim.stability.growth.growth_rate`; under full physics and for the growing case fitted over {GROWTH_WINDOW_S[0]:g}-{GROWTH_WINDOW_S[1]:g} s: before the
well-damped sideslip reaches round-off, and while a growing one is still small), beside the 1-DOF Mathieu prediction (a = {a:.4g}, b = {b:.4g}
1/s^2 from the aero database) and the 4-state lateral model (beta, p, r, phi).

{markdown_table(shown, "{:.4g}")}

Under the paper's assumptions (constant alpha, Ixz = 0, no damping derivatives, no side force,
no gravity term, drag cancelled) JSBSim follows the 1-DOF Mathieu equation (largest |k_jsbsim -
k_mathieu| here {err_paper:.2g} log10/s). Under full physics the side force, the damping
derivatives, Ixz and the roll hold change the lateral dynamics, and the 4-state lateral model is
the one that predicts JSBSim (largest |k_jsbsim - k_lateral| {err_full:.2g} log10/s).
"""
    numbers = {"max_err_paper": float(err_paper), "max_err_full": float(err_full)}
    ctx.results["jsbsim"] = frame
    return Section(TITLE, text, figures=[fpath], tables={"jsbsim_runs": tpath},
                   numbers=numbers)
