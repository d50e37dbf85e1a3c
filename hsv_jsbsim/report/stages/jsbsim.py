"""Stage 5: JSBSim runs at 20 km, Mach 10 under the paper's assumptions and full physics.

The 14 runs are independent: they fly in parallel on the worker processes of the cluster that
the whole ``hsv reproduce`` shares (``ctx.cluster``, :func:`hsv_jsbsim.batch.cluster.simulate_many`),
or one after another in this process without one; the numbers are the same, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hsv_jsbsim.batch.cluster import simulate_many
from hsv_jsbsim.io.files import save_figure
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.jsbsim.predictions import predicted_growth_batch, warm_up
from hsv_jsbsim.plots.layout import panel_grid
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.analyses import jsbsim_errors, tongue_scale
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.verdicts import threshold, verdict
from hsv_jsbsim.stability.lateral import BETA_STEP_DEG

TITLE = "5. JSBSim runs with injected fluctuation"


#: Initial sideslip [deg] of the growing (tongue) case: at k ~ 1.2 log10/s it stays below
#: 0.1 deg over the fit window.
GROWING_BETA0_DEG = 1e-6
#: The growing case stops at this |beta| [deg]: the aircraft tables' first beta breakpoint
#: (:data:`hsv_jsbsim.stability.lateral.BETA_STEP_DEG`).  Beyond it JSBSim interpolates another
#: beta segment, the linear theory's k no longer applies, and a fit that ran on to the 30 deg
#: departure limit bent the growth (1.126 against the Mathieu 1.193 log10/s with the fitted fins).
GROWING_BETA_LIMIT_DEG = BETA_STEP_DEG


def _jsbsim_cases(a: float, b: float):
    """The JSBSim cases of stage 5: (label, fluctuation dict or None, dt_s, beta0_deg)."""
    cases: list[tuple[str, dict | None, float, float]] = [("no fluctuation", None, 0.001, 1.0)]
    for f, dt in ((1.0, 0.001), (10.0, 0.001), (100.0, 0.00025)):
        cases.append((f"sine {f:g} Hz, scale 1", {"model": "sine", "freq_hz": f, "scale": 1.0}, dt, 1.0))
    s = tongue_scale(a, b, 1.0)
    if s is not None:  # a growing case starts small, so that beta stays in the linear range
        cases.append(
            (
                f"sine 1 Hz, scale {s:g} (largest 1-DOF k)",
                {"model": "sine", "freq_hz": 1.0, "scale": s},
                0.001,
                GROWING_BETA0_DEG,
            )
        )
    cases.append(("broadband, scale 1", {"model": "broadband", "scale": 1.0}, 0.001, 1.0))
    # the sine at equal rms with the broadband process (peak = sqrt(2) p_rms, prms.signals)
    cases.append(
        (
            "sine 1 Hz, scale 1, equal rms",
            {"model": "sine", "freq_hz": 1.0, "scale": 1.0, "amplitude": "rms"},
            0.001,
            1.0,
        )
    )
    return cases


def _equal_rms_note(frame) -> str:
    """The sine against the broadband model at equal rms (the sine's default amplitude is peak =
    p_rms, so its rms is p_rms/sqrt(2); amplitude "rms" makes it p_rms, the broadband's)."""
    parts = []
    for asm, sub in frame.groupby("assumptions", sort=False):
        k = dict(zip(sub["case"], sub["k_jsbsim"], strict=True))
        bb, peak, rms = k.get("broadband, scale 1"), k.get("sine 1 Hz, scale 1"), k.get("sine 1 Hz, scale 1, equal rms")
        if bb is not None and rms is not None:
            parts.append(
                f"under {asm!r}: sine (peak = p_rms) {peak:.4g}, sine at equal rms {rms:.4g}, "
                f"broadband {bb:.4g} log10/s"
            )
    if not parts:
        return ""
    return (
        "\nFluctuation convention: the sine model's amplitude is by default its peak, p_rms (the paper's "
        "reading), so its rms is p_rms/sqrt(2) while the broadband process's rms is p_rms. The runs at equal "
        "rms (sine peak = sqrt(2) p_rms): " + "; ".join(parts) + ".\n"
    )


def _unresolved_note(errors: dict, tol: float) -> str:
    """A sentence on the runs whose 95 % interval is wider than the agreement threshold (left out of
    the largest differences above): whether each interval holds the model's k."""
    parts = []
    for asm, key, model in (("paper", "unresolved_paper", "Mathieu"), ("full", "unresolved_full", "lateral-model")):
        for case, lo, hi, ref in errors.get(key, []):
            if not np.isfinite(ref):
                parts.append(f"{case!r} under {asm!r} (interval [{lo:.3g}, {hi:.3g}]; no {model} k to compare)")
                continue
            inside = "contains" if lo <= ref <= hi else "excludes"
            parts.append(
                f"{case!r} under {asm!r} (interval [{lo:.3g}, {hi:.3g}], which {inside} the {model} k {ref:.3g})"
            )
    if not parts:
        return ""
    return (
        f"Left out of these largest differences because their 95 % interval is wider than {2 * tol:g} log10/s "
        "(too little of the record carries the exponential to test agreement): " + "; ".join(parts) + ".\n"
    )


def _within(difference: float, tol: float) -> str:
    """ "within" or "beyond" as ``difference`` <= ``tol`` (both log10/s)."""
    return "within" if difference <= tol else "beyond"


def _largest(what: str, difference: float, tol: float, against: str) -> str:
    """ "the largest <what> is <d> log10/s, within/beyond <against>", or that no run could test it."""
    if not np.isfinite(difference):
        return f"no run's 95 % interval is narrow enough to test {what} (see below)"
    return f"the largest {what} is {difference:.2g} log10/s, {_within(difference, tol)} {against}"


def _coincide_note(frame, tol: float) -> str:
    """A sentence per assumptions naming the runs whose k lie within ``tol`` of each other (their
    curves coincide in the figure; markers and line styles tell them apart)."""
    parts = []
    for asm, sub in frame.groupby("assumptions", sort=False):
        k = sub["k_jsbsim"].to_numpy(dtype=float)
        med = np.nanmedian(k) if np.isfinite(k).any() else np.nan
        close = sub[np.abs(k - med) <= tol]
        if len(close) > 1:
            parts.append(
                f"under {asm!r} {len(close)} of {len(sub)} runs have k within {tol:g} log10/s of their "
                f"median {med:.4g} log10/s ({', '.join(close['case'])})"
            )
    if not parts:
        return ""
    return (
        "\nIn the figure the curves of runs with nearly equal k lie on top of each other; line styles and "
        "staggered markers tell them apart: " + "; ".join(parts) + ".\n"
    )


def jsbsim_growth(df) -> dict:
    """k of a JSBSim run as the run itself estimated it (``simulate`` calls
    :func:`hsv_jsbsim.stability.growth.estimate_growth`, which picks its own window): k_jsbsim,
    k_ci_low, k_ci_high [log10/s], k_verdict, k_window_s and k_reason from the history's attrs."""
    at = df.attrs
    lo, hi = at.get("k_ci_log10_per_s") or (np.nan, np.nan)
    window = at.get("k_window_s")
    return dict(
        k_jsbsim=float(at.get("k_log10_per_s", np.nan)),
        k_ci_low=float(lo),
        k_ci_high=float(hi),
        k_verdict=at.get("k_verdict") or verdict(None),
        k_window_s=f"{window[0]:.3g}-{window[1]:.3g}" if window else "",
        k_reason=at.get("k_reason", ""),
    )


def _beta_figure(histories, frame, path):
    """|beta| of every run, one panel per assumptions; runs whose curves coincide are told apart by
    line style and staggered markers, and the panel title gives the spread of their k."""
    import matplotlib.pyplot as plt

    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (1, 1))]
    markers = "os^vDx"
    # a fixed layout (hsv_jsbsim.plots.layout)
    fig, axes = panel_grid(2, 1, (10, 8.5), left=0.8, right=0.15, bottom=0.55, top=0.35, hspace=0.4, sharex=True)
    for ax, assumptions in zip(axes, ("paper", "full"), strict=True):
        runs = [(label, df) for (label, asm), df in histories.items() if asm == assumptions]
        for i, (label, df) in enumerate(runs):
            every = max(len(df) // 12, 1)
            ax.semilogy(
                df["time_s"],
                np.abs(df["beta_deg"]),
                ls=styles[i % len(styles)],
                lw=1.2,
                marker=markers[i % len(markers)],
                ms=5,
                mfc="none",
                markevery=(int(i * every / max(len(runs), 1)), every),
                label=label,
            )
        k = frame.loc[frame.assumptions == assumptions, "k_jsbsim"].to_numpy(dtype=float)
        k = k[np.isfinite(k)]
        spread = f"; k from {k.min():.4g} to {k.max():.4g} log10/s" if k.size else ""
        ax.set_ylabel("|beta| [deg]", fontsize=11)
        ax.set_title(f"JSBSim, 20 km, Mach 10, assumptions = {assumptions!r}{spread}", fontsize=11)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=10)
        ax.legend(fontsize=9, ncol=2, loc="best", framealpha=0.9)
    axes[-1].set_xlabel("time [s]", fontsize=11)
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


def _job(alt: float, mach: float, duration_s: float, case, assumptions: str) -> dict:
    """The ``simulate`` keywords of one stage-5 run (20 km, Mach 10, alpha 0, seed 1)."""
    _, fl, dt, beta0 = case
    job = dict(
        altitude_m=alt,
        mach=mach,
        alpha_deg=0.0,
        beta0_deg=beta0,
        duration_s=duration_s,
        dt_s=dt,
        fluctuation=fl,
        seed=1,
        assumptions=assumptions,
    )
    if beta0 == GROWING_BETA0_DEG:
        job["beta_limit_deg"] = GROWING_BETA_LIMIT_DEG
    return job


def _runs_table(vehicle, alt: float, mach: float, runs, dfs) -> tuple[pd.DataFrame, dict]:
    """The table of stage 5's runs (``runs``: (case, assumptions) pairs; ``dfs`` their
    histories) with the reduced models' predictions for all of them at once
    (:func:`predicted_growth_batch`, each the run's own :func:`predicted_growth` bit for bit);
    and the histories by (label, assumptions)."""
    n = len(runs)
    preds = predicted_growth_batch(
        vehicle,
        [alt] * n,
        [mach] * n,
        [0.0] * n,
        [case[1] for case, _ in runs],
        [asm for _, asm in runs],
        [df.attrs.get("tau_s") for df in dfs],
        alpha_trim_deg=[df.attrs.get("alpha_trim_deg") for df in dfs],
        elevator_trim_deg=[df.attrs.get("elevator_trim_deg") for df in dfs],
    )
    rows, histories = [], {}
    for ((label, *_), assumptions), df, pred in zip(runs, dfs, preds, strict=True):
        at = df.attrs
        rows.append(
            dict(
                case=label,
                assumptions=assumptions,
                **jsbsim_growth(df),
                k_mathieu=np.nan if pred["k_mathieu"] is None else float(pred["k_mathieu"]),
                k_lateral=np.nan if pred["k_lateral"] is None else float(pred["k_lateral"]),
                max_abs_beta_deg=float(np.nanmax(np.abs(df["beta_deg"].to_numpy()))),
                diverged=bool(at.get("diverged", False)),
                altitude_drift_m=float(at.get("altitude_drift_m", np.nan)),
                mach_drift=float(at.get("mach_drift", np.nan)),
            )
        )
        histories[(label, assumptions)] = df
    return pd.DataFrame(rows), histories


def stage_jsbsim(ctx: Context) -> Section:
    """Stage 5: JSBSim runs at 20 km, Mach 10 under the paper's assumptions and full physics."""
    paper = paper_numbers()
    alt, mach = paper.altitudes_m[0], paper.mach
    mc = fluctuation.mathieu_coefficients(ctx.vehicle, mach, alt, 0.0)
    a, b = float(mc.a), float(mc.b)
    duration = 6.0 if ctx.quick else 20.0
    runs = [(case, assumptions) for case in _jsbsim_cases(a, b) for assumptions in ("paper", "full")]
    jobs = [_job(alt, mach, duration, case, assumptions) for case, assumptions in runs]
    with ctx.steps("5. JSBSim runs", len(runs), "run") as update:
        # in parallel on the shared cluster's workers; meanwhile this process builds the lateral
        # model's gain schedule for the predictions (seconds, once)
        dfs = simulate_many(ctx.vehicle, jobs, ctx.cluster, update=update, while_waiting=lambda: warm_up(ctx.vehicle))
    frame, histories = _runs_table(ctx.vehicle, alt, mach, runs, dfs)
    tpath = ctx.table("jsbsim_runs", frame)
    fpath = ctx.figure_path("jsbsim_beta")
    _beta_figure(histories, frame, fpath)
    shown = frame[
        [
            "case",
            "assumptions",
            "k_jsbsim",
            "k_ci_low",
            "k_ci_high",
            "k_verdict",
            "k_mathieu",
            "k_lateral",
            "max_abs_beta_deg",
            "diverged",
        ]
    ]
    errors = jsbsim_errors(frame)
    assert errors is not None  # frame is a table
    tol = threshold("k_agreement")
    err_paper, err_full, err_1dof = errors["err_paper"], errors["err_full"], errors["err_1dof"]
    paper_sentence = _largest("|k_jsbsim - k_mathieu|", err_paper, tol, f"the agreement threshold of {tol:g} log10/s")
    full_sentence = _largest("|k_jsbsim - k_lateral| against the 4-state lateral model", err_full, tol, "it")
    text = f"""
The generated JSBSim aircraft flown from a trimmed condition at 20 km, Mach 10, alpha 0 with
beta(0) = 1 deg ({GROWING_BETA0_DEG:g} deg for the growing case, which stops at
|beta| = {GROWING_BETA_LIMIT_DEG:g} deg, the end of the tables' linear beta range), {duration:g} s per
run, Adams-Bashforth rotational integrators, the p_rms moments
injected by the per-step Python callback. k [log10/s] from the JSBSim time history by
`hsv_jsbsim.stability.growth.estimate_growth`, which chooses its own fit window (it skips the
initial transient and stops where beta reaches a floor or saturates; `jsbsim_runs.csv` has each
window and the reason), with its 95 % interval (k_ci_low, k_ci_high) and the verdict that
interval gives, beside the 1-DOF Mathieu prediction (a = {a:.4g}, b = {b:.4g} 1/s^2 from the aero
database) and the 4-state lateral model (beta, p, r, phi). `jsbsim_runs.csv` also has the
altitude and Mach drift of each run.

{markdown_table(shown, "{:.4g}")}

Under the paper's assumptions (constant alpha, Ixz = 0, no damping derivatives, no side force,
no gravity term, drag cancelled) {paper_sentence}. Under full physics (side force, damping derivatives,
Ixz, the vehicle's SAS) the largest |k_jsbsim - k_mathieu| is {err_1dof:.3g} log10/s
({_within(err_1dof, tol)} it) and {full_sentence}.
{_unresolved_note(errors, tol)}"""
    text += _coincide_note(frame, tol)
    text += _equal_rms_note(frame)
    numbers = {k: float(x) for k, x in (("max_err_paper", err_paper), ("max_err_full", err_full)) if np.isfinite(x)}
    ctx.results["jsbsim"] = frame
    return Section(TITLE, text, figures=[fpath], tables={"jsbsim_runs": tpath}, numbers=numbers)
