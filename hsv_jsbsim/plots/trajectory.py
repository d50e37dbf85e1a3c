"""The figure of stability along a trajectory (numbers from
:func:`hsv_jsbsim.stability.trajectory.stability_along`).

:func:`trajectory_figure` draws four panels against time: (1) altitude [km] and Mach (twin axes)
with alpha and phi; (2) the frozen-time k [log10/s] (unforced dashed, forced solid, with the
first-order adiabatic correction thin green, the paper's 1-DOF dotted, or its range in a note
when it is off the scale) and the JSBSim k of each window as a bar over the window with its 95 %
interval as a box; (3) |beta_free| [deg] on a log scale with the frozen-time envelope, and the
cumulative amplification, predicted and measured [decades]; (4) the mechanism as a colour band
(:data:`hsv_jsbsim.plots.mechanism.COLOURS`) with the spans where the slow-variation condition
fails hatched.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import save_figure
from hsv_jsbsim.plots.mechanism import COLOURS

__all__ = ["trajectory_figure"]

_NEEDED = ("time_s", "altitude_m", "mach", "k_forced_log10_per_s", "mechanism")


def _runs(values):
    """(start index, end index exclusive, value) of the runs of equal values."""
    v = np.asarray(values, dtype=object)
    if v.size == 0:
        return []
    cut = np.flatnonzero(v[1:] != v[:-1]) + 1
    starts = np.r_[0, cut]
    ends = np.r_[cut, v.size]
    return [(int(a), int(b), v[a]) for a, b in zip(starts, ends, strict=True)]


def trajectory_figure(frame, path=None, title=None):
    """Matplotlib figure of a :func:`~hsv_jsbsim.stability.trajectory.stability_along` frame;
    with ``path`` (.png, .pdf, .svg) it is written there and the path returned."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle

    missing = [c for c in _NEEDED if c not in frame.columns]
    if missing:
        raise InputError(f"the trajectory table lacks columns {missing} needed for the figure")
    if len(frame) == 0:
        raise InputError("the trajectory table is empty: nothing to plot")
    t = frame["time_s"].to_numpy(dtype=float)
    win = pd.DataFrame(frame.attrs.get("windows") or [])
    fig, axes = plt.subplots(
        4, 1, figsize=(10, 11), sharex=True, constrained_layout=True, gridspec_kw={"height_ratios": [2, 3, 3, 0.6]}
    )
    # (1) flight condition
    ax = axes[0]
    ax.plot(t, frame["altitude_m"].to_numpy() / 1000.0, color="k", lw=1.2, label="altitude")
    ax.set_ylabel("altitude [km]")
    ax2 = ax.twinx()
    ax2.plot(t, frame["mach"].to_numpy(), color="tab:red", lw=1.0, label="Mach")
    for col, style, lab in (("alpha_deg", "tab:blue", "alpha [deg]"), ("phi_deg", "tab:green", "phi [deg]")):
        if col in frame:
            ax2.plot(t, frame[col].to_numpy(), color=style, lw=0.9, ls="--", label=lab)
    ax2.set_ylabel("Mach, alpha, phi [deg]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper right", fontsize="small", ncol=4)
    # (2) k predicted and measured
    ax = axes[1]
    if "k_unforced_log10_per_s" in frame:
        ax.plot(t, frame["k_unforced_log10_per_s"], color="0.4", ls="--", lw=1.0, label="frozen k, unforced")
    method = frame.attrs.get("k_forced_method") or ""
    ax.plot(t, frame["k_forced_log10_per_s"], color="tab:blue", lw=1.5, label=f"frozen k, forced ({method})")
    if "k_adiabatic_log10_per_s" in frame:
        ax.plot(
            t,
            frame["k_adiabatic_log10_per_s"],
            color="tab:green",
            lw=0.9,
            label="frozen k + first-order adiabatic term",
        )
    if "k_mathieu_log10_per_s" in frame:
        ax.plot(t, frame["k_mathieu_log10_per_s"], color="tab:purple", ls=":", lw=1.2, label="paper 1-DOF k (undamped)")
    if len(win):
        for kind, colour, lw in (("segment", "tab:orange", 2.5), ("sliding", "tab:red", 1.2)):
            sub = win[(win["kind"] == kind) & np.isfinite(win["k_jsbsim"].astype(float))]
            for j, (_, w) in enumerate(sub.iterrows()):
                lo, hi = float(w["ci_lo"]), float(w["ci_hi"])
                if np.isfinite(lo) and np.isfinite(hi):
                    ax.add_patch(
                        Rectangle((w["t0_s"], lo), w["t1_s"] - w["t0_s"], hi - lo, color=colour, alpha=0.12, lw=0)
                    )
                ax.hlines(
                    w["k_jsbsim"],
                    w["t0_s"],
                    w["t1_s"],
                    color=colour,
                    lw=lw,
                    label=f"JSBSim k, {kind} windows (95 % box)" if j == 0 else None,
                )
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("k [log10/s]")
    ax.legend(loc="lower left", fontsize="small")
    ks = np.concatenate(
        [frame["k_forced_log10_per_s"].to_numpy(dtype=float)]
        + ([win["k_jsbsim"].to_numpy(dtype=float)] if len(win) else [])
    )
    ks = ks[np.isfinite(ks)]
    if ks.size:
        lo, hi = np.percentile(ks, [1, 99])
        pad = 0.25 * max(hi - lo, 0.2)
        ax.set_ylim(lo - pad, hi + pad)
        if "k_mathieu_log10_per_s" in frame:  # the paper's k off the scale: say where it is
            km = frame["k_mathieu_log10_per_s"].to_numpy(dtype=float)
            km = km[np.isfinite(km)]
            if km.size and (km.min() > hi + pad or km.max() < lo - pad):
                ax.text(
                    0.99,
                    0.97,
                    f"paper 1-DOF k: {km.min():+.2f} .. {km.max():+.2f} log10/s (off the scale)",
                    transform=ax.transAxes,
                    ha="right",
                    va="top",
                    fontsize="small",
                    color="tab:purple",
                )
    # (3) |beta_free|, its frozen-time envelope, and the cumulative amplification
    ax = axes[2]
    modal = "log10_slow_amp_deg" in frame
    if "log10_beta_free_deg" in frame:
        ax.plot(
            t,
            frame["log10_beta_free_deg"],
            color="0.6" if modal else "k",
            lw=0.8,
            label="log10 |beta_free| [deg] (JSBSim)",
        )
    if modal:
        ax.plot(
            t, frame["log10_slow_amp_deg"], color="k", lw=1.0, label="log10 |w_s . x_free| [deg] (slow mode, JSBSim)"
        )
    if "log10_beta_pred_deg" in frame:
        ax.plot(t, frame["log10_beta_pred_deg"], color="tab:blue", lw=1.4, ls="--", label="frozen-time envelope")
    ax.set_ylabel("log10 amplitude [deg]")
    ax.legend(loc="lower left", fontsize="small")
    if "amp_pred_cum_decades" in frame:
        ax3 = ax.twinx()
        ax3.plot(t, frame["amp_pred_cum_decades"], color="tab:blue", lw=1.0, alpha=0.6, label="sum k dt, frozen k")
        if "amp_pred_adiabatic_cum_decades" in frame:
            ax3.plot(
                t,
                frame["amp_pred_adiabatic_cum_decades"],
                color="tab:green",
                lw=1.0,
                alpha=0.8,
                label="sum k dt, frozen k + adiabatic term",
            )
        ax3.plot(t, frame["amp_meas_cum_decades"], color="tab:orange", lw=1.0, ls="--", label="measured log10 change")
        ax3.set_ylabel("cumulative over the free segments [decades]")
        ax3.legend(loc="upper right", fontsize="small")
    s = frame.attrs.get("summary") or {}
    if s:
        ax.set_title(
            f"over the free segments: measured {s.get('amp_meas_decades', np.nan):+.2f} decades; predicted "
            f"{s.get('amp_pred_decades', np.nan):+.2f} (frozen k, difference "
            f"{s.get('amp_diff_decades', np.nan):+.3f}), "
            f"{s.get('amp_pred_adiabatic_decades', np.nan):+.2f} (with the adiabatic term, difference "
            f"{s.get('amp_diff_adiabatic_decades', np.nan):+.3f})",
            fontsize="small",
        )
    # (4) mechanism band, slow variation failing hatched
    ax = axes[3]
    edges = np.r_[t[0], 0.5 * (t[1:] + t[:-1]), t[-1]] if t.size > 1 else np.array([t[0], t[0] + 1.0])
    mech = frame["mechanism"].astype(str).to_numpy()
    present = []
    for a, b, m in _runs(mech):
        ax.axvspan(edges[a], edges[b], color=COLOURS.get(m, "white"), lw=0)
        if m and m not in present:
            present.append(m)
    if len(win):
        bad = win[~win["slow"].astype(bool) & np.isfinite(win["k_jsbsim"].astype(float))]
        for _, w in bad.iterrows():
            ax.axvspan(w["t0_s"], w["t1_s"], facecolor="none", edgecolor="k", hatch="///", lw=0)
    handles = [Patch(color=COLOURS[m], label=m) for m in present if m in COLOURS]
    handles.append(Patch(facecolor="none", edgecolor="k", hatch="///", label="slow variation fails"))
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    ax.set_yticks([])
    ax.set_ylabel("mechanism", fontsize="small")
    ax.set_xlabel("time [s]")
    for a in axes[:3]:
        a.grid(True, lw=0.3)
    if title is None:
        src = frame.attrs.get("source") or {}
        fl = frame.attrs.get("fluctuation") or {}
        name = Path(str(frame.attrs.get("script") or src.get("script") or "run")).name
        title = f"{name}: {frame.attrs.get('vehicle', '')}"
        if fl:
            title += f", {fl.get('model')}" + (f" {fl['freq_hz']:g} Hz" if fl.get("freq_hz") else "")
            title += f", scale {fl.get('scale', 1.0):g}"
    fig.suptitle(title)
    if path is None:
        return fig
    try:
        save_figure(fig, path, dpi=130)
    finally:
        plt.close(fig)
    return Path(path)
