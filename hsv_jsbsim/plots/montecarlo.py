"""Figures of a Monte Carlo results folder, and ``hsv mc summarize`` (tables and figures).

:func:`summarize` reads a store with :func:`hsv_jsbsim.batch.store.load_results`, writes the
tables of :mod:`hsv_jsbsim.batch.summary` (``table_<input>.csv`` per sampled input,
``summary.md``: counts, unstable fractions with their 95 % Wilson intervals, k statistics) and
draws, from the same numbers,

* ``k_map.png``: k over altitude x Mach, JSBSim beside the 1-DOF Mathieu prediction, drawn as
  the sampled points coloured by k (marker by ``mechanism`` when the results have that column;
  on a grid with other sampled inputs, one point per node with the mean,
  :func:`hsv_jsbsim.batch.summary.k_grid`);
* ``k_scatter.png``: k_jsbsim against k_mathieu (and k_lateral where available) with the 1:1 line;
* ``histograms.png``: histograms of k_jsbsim and of max |beta|;
* ``unstable_fraction.png``: the unstable fraction against each sampled input, with intervals.

The statistics are computed in :mod:`hsv_jsbsim.batch.summary`; this module only draws.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.batch.store import load_results
from hsv_jsbsim.batch.summary import (
    DEFAULT_K_THRESHOLD,
    MAX_LEVELS,  # noqa: F401  (a name hsv_jsbsim.plots_mc (0.1) exposed)
    N_BINS,  # noqa: F401  (a name hsv_jsbsim.plots_mc (0.1) exposed)
    check_k_threshold,
    classify,
    dispersion_table,  # noqa: F401  (a name hsv_jsbsim.plots_mc (0.1) exposed)
    is_altitude_mach_grid,
    k_grid,
    sampled_inputs,
    wilson_interval,  # noqa: F401  (a name hsv_jsbsim.plots_mc (0.1) exposed)
    write_markdown,
    write_tables,
)
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import make_output_dir, save_figure
from hsv_jsbsim.plots.layout import colorbar_beside, panel_grid

__all__ = ["summarize", "DEFAULT_K_THRESHOLD"]

_LABELS = {
    "altitude_m": "altitude [km]",
    "mach": "Mach",
    "alpha_deg": "alpha [deg]",
    "cg_offset_m": "CG offset [m]",
    "prms_scale": "p_rms scale",
    "fluctuation": "fluctuation model",
    "freq_hz": "frequency [Hz]",
    "beta0_deg": "initial beta [deg]",
}


def summarize(results_dir, out_dir=None, k_threshold: float = DEFAULT_K_THRESHOLD) -> list[Path]:
    """Write the tables and figures of a results folder (into ``out_dir``, default
    ``results_dir/summary``); return the paths written."""
    k_threshold = check_k_threshold(k_threshold)
    df = load_results(results_dir)
    if df.empty:
        raise InputError(f"results folder {str(results_dir)!r} holds no runs yet")
    out = Path(out_dir) if out_dir is not None else Path(results_dir) / "summary"
    make_output_dir(out)
    df = classify(df, k_threshold)
    tables, written = write_tables(df, out)

    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[df["ok"]]
    written.append(_k_map(ok, df.attrs.get("plan"), sampled_inputs(df), out / "k_map.png", plt))
    written.append(_k_scatter(ok, out / "k_scatter.png", plt))
    written.append(_histograms(ok, out / "histograms.png", plt))
    written.append(_unstable_fraction(tables, out / "unstable_fraction.png", plt))
    written.append(write_markdown(df, tables, out, k_threshold))
    plt.close("all")
    return written


def _norm(values):
    from matplotlib.colors import TwoSlopeNorm

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    span = max(abs(lo), abs(hi), 1e-6)
    return TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span)


#: Marker of each mechanism on the k maps (``mechanism`` column, when the results have it).
_MECHANISM_MARKERS = {
    "stable": "o",
    "static_divergence": "s",
    "dynamic_instability": "D",
    "parametric_resonance": "^",
    "control_saturation": "v",
    "departure": "X",
}


def _k_map(ok, plan, sampled, path, plt):
    """k over Mach x altitude drawn as the sampled points (coloured by k; marker by mechanism when
    the results carry one), not as contours interpolated between a few points."""
    alt_km = ok["altitude_m"] / 1000.0
    others = [s for s in sampled if s not in ("altitude_m", "mach")]
    # a fixed layout (hsv_jsbsim.plots.layout): each panel's colour bar in the gap right of it;
    # room at the top for the suptitle when there is one
    fig, axes = panel_grid(
        1,
        2,
        (11, 4.8),
        left=0.6,
        right=1.25,
        bottom=0.5,
        top=0.35 + (0.25 if others else 0.0),
        wspace=1.25,
        sharey=True,
    )
    averaged = bool(others) and is_altitude_mach_grid(ok, plan)
    both = pd.concat([ok["k_jsbsim"], ok["k_mathieu"]])
    norm = _norm(both)
    has_mech = "mechanism" in ok.columns and not averaged
    for ax, col, title in zip(axes, ("k_jsbsim", "k_mathieu"), ("JSBSim", "1-DOF Mathieu"), strict=True):
        sc = None
        if ok[col].notna().sum() == 0:
            ax.text(0.5, 0.5, f"no {col} values", ha="center", va="center", transform=ax.transAxes)
        elif averaged:  # one point per grid node: the mean over the other sampled inputs
            m, a, k = k_grid(ok, col)
            sc = ax.scatter(
                m.ravel(),
                a.ravel(),
                c=k.ravel(),
                cmap="RdBu_r",
                norm=norm,
                s=90,
                edgecolors="k",
                linewidths=0.6,
                clip_on=False,
                zorder=3,
            )
        elif has_mech:
            mech = ok["mechanism"].fillna("unknown").astype(str)
            for name in sorted(mech.unique()):
                sel = (mech == name).to_numpy()
                sc = ax.scatter(
                    ok.loc[sel, "mach"],
                    alt_km[sel],
                    c=ok.loc[sel, col],
                    cmap="RdBu_r",
                    norm=norm,
                    s=90,
                    marker=_MECHANISM_MARKERS.get(name, "P"),
                    edgecolors="k",
                    linewidths=0.6,
                    clip_on=False,
                    zorder=3,
                    label=name.replace("_", " "),
                )
            ax.legend(fontsize=8, loc="best", title="mechanism", title_fontsize=8, framealpha=0.9)
        else:
            sc = ax.scatter(
                ok["mach"],
                alt_km,
                c=ok[col],
                cmap="RdBu_r",
                norm=norm,
                s=90,
                edgecolors="k",
                linewidths=0.6,
                clip_on=False,
                zorder=3,
            )
        if sc is not None:
            colorbar_beside(fig, sc, ax, label="k [log10/s]")
        ax.margins(0.08)
        ax.grid(alpha=0.3)
        ax.set_xlabel("Mach")
        ax.set_title(f"k from {title} (each point a run)" if not averaged else f"k from {title} (grid means)")
    axes[0].set_ylabel("altitude [km]")
    if others:
        fig.suptitle(f"{'mean over' if averaged else 'sampled over'} {', '.join(others)}", fontsize=9)
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path


def _k_scatter(ok, path, plt):
    fig, ax = panel_grid(1, 1, (5.5, 5), left=0.85, right=0.2, bottom=0.55, top=0.4)  # hsv_jsbsim.plots.layout
    vals = [ok["k_jsbsim"]]
    m = ok["k_mathieu"].notna() & ok["k_jsbsim"].notna()
    ax.scatter(ok.loc[m, "k_mathieu"], ok.loc[m, "k_jsbsim"], s=16, label="1-DOF Mathieu")
    vals.append(ok.loc[m, "k_mathieu"])
    lat = ok["k_lateral"].notna() & ok["k_jsbsim"].notna()
    if lat.any():
        ax.scatter(ok.loc[lat, "k_lateral"], ok.loc[lat, "k_jsbsim"], s=16, marker="x", label="4-state lateral model")
        vals.append(ok.loc[lat, "k_lateral"])
    v = pd.concat(vals).to_numpy(float)
    v = v[np.isfinite(v)]
    lo, hi = (float(v.min()), float(v.max())) if v.size else (-1.0, 1.0)
    pad = 0.05 * max(hi - lo, 1e-3)
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=1, label="1:1")
    ax.set_xlabel("predicted k [log10/s]")
    ax.set_ylabel("k from JSBSim [log10/s]")
    ax.legend(fontsize=8)
    ax.set_title("JSBSim against the reduced models")
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path


def _hist_panel(ax, values, label):
    """A histogram of the finite ``values`` on ``ax``.  When they are all equal to within 1e-9 of
    their size (every run's max |beta| is its initial sideslip, say) one bar is drawn over a
    readable range and the value is written on the panel, instead of an axis of 1e-12 wide bins
    with an offset label."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size:
        lo, hi = float(v.min()), float(v.max())
        if hi - lo <= 1e-9 * max(abs(lo), abs(hi), 1e-300):
            mid = 0.5 * (lo + hi)
            half = max(0.05 * abs(mid), 1e-3)
            ax.hist(v, bins=1, range=(mid - half, mid + half), color="C0", edgecolor="k", linewidth=0.4)
            ax.set_xlim(mid - 4 * half, mid + 4 * half)
            ax.ticklabel_format(axis="x", useOffset=False)
            ax.text(0.03, 0.95, f"all {v.size} runs: {mid:.6g}", transform=ax.transAxes, va="top", fontsize="small")
        else:
            ax.hist(v, bins=min(30, max(5, int(np.sqrt(v.size)) + 1)), color="C0", edgecolor="k", linewidth=0.4)
    ax.set_xlabel(label)
    ax.set_ylabel("runs")


def _histograms(ok, path, plt):
    fig, axes = panel_grid(1, 2, (10, 4), left=0.75, right=0.2, bottom=0.55, top=0.2, wspace=0.85)
    for ax, col, label in (
        (axes[0], "k_jsbsim", "k from JSBSim [log10/s]"),
        (axes[1], "max_abs_beta_deg", "max |beta| [deg]"),
    ):
        _hist_panel(ax, ok[col].to_numpy(float), label)
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path


def _unstable_fraction(tables, path, plt):
    n = len(tables)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.8), squeeze=False, constrained_layout=True)
    for ax, (name, t) in zip(axes[0], tables.items(), strict=True):
        x = np.arange(len(t))
        f = t["unstable_frac"].to_numpy(float)
        err = np.vstack([f - t["ci95_low"].to_numpy(float), t["ci95_high"].to_numpy(float) - f])
        ax.errorbar(x, f, yerr=np.nan_to_num(err), fmt="o", capsize=3)
        labels = [
            (
                f"{v / 1000:g}"
                if name == "altitude_m" and not isinstance(v, str)
                else (f"{v:g}" if isinstance(v, float) else str(v))
            )
            for v in t[name]
        ]
        ax.set_xticks(x, labels, rotation=45 if len(t) > 6 else 0, fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(_LABELS.get(name, name))
        ax.set_ylabel("unstable fraction (95 % Wilson CI)")
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path
