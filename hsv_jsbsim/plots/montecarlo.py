"""Summary tables and figures of a Monte Carlo results folder (``hsv mc summarize``).

:func:`summarize` reads a store with :func:`hsv_jsbsim.batch.runner.load_results` and writes

* ``table_<input>.csv`` for every sampled input: per value (or per quantile bin when an input
  takes more than :data:`MAX_LEVELS` values) the number of runs, failed, diverged and unstable
  runs, the unstable fraction with its 95 % Wilson score interval (Wilson, JASA 22, 1927;
  scipy ``binomtest(...).proportion_ci(method="wilson")``), and the mean, standard deviation,
  minimum and maximum of ``k_jsbsim`` with the mean ``k_mathieu``, ``k_lateral`` and
  ``max_abs_beta_deg``;
* ``summary.md``: the counts, the overall unstable fraction with its interval and the tables;
* ``k_map.png``: k over altitude x Mach, JSBSim beside the 1-DOF Mathieu prediction: filled
  contours when the study is a grid over both (averaged over any other sampled input), a
  scatter coloured by k otherwise;
* ``k_scatter.png``: k_jsbsim against k_mathieu (and k_lateral where available) with the 1:1 line;
* ``histograms.png``: histograms of k_jsbsim and of max |beta|;
* ``unstable_fraction.png``: the unstable fraction against each sampled input, with intervals.

A run is *unstable* when it diverged or its k_jsbsim exceeds ``k_threshold`` (log10/s; default
0.002, the resolution the JSBSim-run tests hold k = 0 to).  Failed runs count in ``failed``
and in no other column.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError

DEFAULT_K_THRESHOLD = 0.002
#: An input with more distinct values than this is tabulated by quantile bins.
MAX_LEVELS = 12
N_BINS = 8

_LABELS = {"altitude_m": "altitude [km]", "mach": "Mach", "alpha_deg": "alpha [deg]",
           "cg_offset_m": "CG offset [m]", "prms_scale": "p_rms scale",
           "fluctuation": "fluctuation model", "freq_hz": "frequency [Hz]",
           "beta0_deg": "initial beta [deg]"}


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (scipy's implementation); NaN for n = 0."""
    if n == 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest

    ci = binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence,
                                                          method="wilson")
    return (float(ci.low), float(ci.high))


def classify(df: pd.DataFrame, k_threshold: float = DEFAULT_K_THRESHOLD) -> pd.DataFrame:
    """Add boolean columns ``ok`` (no error) and ``unstable`` (ok and (diverged or k > thr))."""
    out = df.copy()
    out["ok"] = out["error"].fillna("") == ""
    div = out["diverged"].fillna(False).astype(bool)
    out["unstable"] = out["ok"] & (div | (out["k_jsbsim"] > k_threshold))
    return out


def dispersion_table(df: pd.DataFrame, name: str) -> pd.DataFrame:
    """One row per value (or quantile bin) of input ``name``; ``df`` from :func:`classify`."""
    col = df[name]
    if col.nunique() > MAX_LEVELS and col.dtype.kind == "f":
        key = pd.qcut(col, q=N_BINS, duplicates="drop")
    else:
        key = col
    rows = []
    for level, g in df.groupby(key, observed=True, sort=True):
        ok = g[g["ok"]]
        n_ok, n_uns = len(ok), int(ok["unstable"].sum())
        lo, hi = wilson_interval(n_uns, n_ok)
        rows.append({
            name: str(level) if isinstance(level, pd.Interval) else level,
            "n": len(g), "failed": int((~g["ok"]).sum()),
            "diverged": int(ok["diverged"].fillna(False).astype(bool).sum()),
            "unstable": n_uns, "unstable_frac": n_uns / n_ok if n_ok else math.nan,
            "ci95_low": lo, "ci95_high": hi,
            "k_jsbsim_mean": ok["k_jsbsim"].mean(), "k_jsbsim_std": ok["k_jsbsim"].std(),
            "k_jsbsim_min": ok["k_jsbsim"].min(), "k_jsbsim_max": ok["k_jsbsim"].max(),
            "k_mathieu_mean": ok["k_mathieu"].mean(), "k_lateral_mean": ok["k_lateral"].mean(),
            "max_abs_beta_deg_mean": ok["max_abs_beta_deg"].mean(),
        })
    return pd.DataFrame(rows)


def summarize(results_dir, out_dir=None, k_threshold: float = DEFAULT_K_THRESHOLD) -> list[Path]:
    """Write the tables and figures of a results folder; return the paths written."""
    from hsv_jsbsim.batch.runner import load_results

    if not math.isfinite(k_threshold):
        raise InputError(f"--k-threshold must be finite, got {k_threshold!r}")
    df = load_results(results_dir)
    if df.empty:
        raise InputError(f"results folder {str(results_dir)!r} holds no runs yet")
    out = Path(out_dir) if out_dir is not None else Path(results_dir) / "summary"
    out.mkdir(parents=True, exist_ok=True)
    df = classify(df, k_threshold)
    sampled = [s for s in (df.attrs.get("sampled") or []) if s in df.columns]
    written: list[Path] = []

    tables = {}
    for name in sampled or ["fluctuation"]:
        t = dispersion_table(df, name)
        tables[name] = t
        p = out / f"table_{name}.csv"
        t.to_csv(p, index=False)
        written.append(p)

    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[df["ok"]]
    written.append(_k_map(ok, df.attrs.get("plan"), sampled, out / "k_map.png", plt))
    written.append(_k_scatter(ok, out / "k_scatter.png", plt))
    written.append(_histograms(ok, out / "histograms.png", plt))
    written.append(_unstable_fraction(tables, out / "unstable_fraction.png", plt))

    n_ok, n_uns = len(ok), int(ok["unstable"].sum())
    lo, hi = wilson_interval(n_uns, n_ok)
    lines = [f"# Monte Carlo study {df.attrs.get('study_name')!r}", "",
             f"- runs stored: {len(df)} of {df.attrs.get('n_runs')} (plan {df.attrs.get('plan')}; "
             f"written by hsv_jsbsim {df.attrs.get('hsv_jsbsim_version')})",
             f"- failed: {int((~df['ok']).sum())}; diverged: "
             f"{int(ok['diverged'].fillna(False).astype(bool).sum())}",
             f"- unstable (diverged or k_jsbsim > {k_threshold:g} log10/s): {n_uns} of {n_ok}"
             + (f" = {n_uns / n_ok:.3f}, 95 % Wilson interval [{lo:.3f}, {hi:.3f}]" if n_ok else ""),
             ""]
    if ok["k_mathieu"].notna().any():
        both = ok[ok["k_mathieu"].notna()]
        agree = ((both["k_jsbsim"] > k_threshold) == (both["k_mathieu"] > k_threshold)).mean()
        lines.append(f"- JSBSim and the 1-DOF Mathieu prediction agree on stable/unstable in "
                     f"{agree:.1%} of {len(both)} runs")
    if ok["k_lateral"].isna().all():
        lines.append("- k_lateral: not available (NaN) for these runs")
    lines.append("")
    for name, t in tables.items():
        lines += [f"## by {name}", "", _markdown(t), ""]
    p = out / "summary.md"
    p.write_text("\n".join(lines))
    written.append(p)
    plt.close("all")
    return written


def _markdown(t: pd.DataFrame) -> str:
    def fmt(v):
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            return str(int(v)) if v.is_integer() and abs(v) < 1e9 else f"{v:.4g}"
        return str(v)

    head = "| " + " | ".join(t.columns) + " |"
    sep = "|" + "---|" * len(t.columns)
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in t.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def _norm(values):
    from matplotlib.colors import TwoSlopeNorm

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    span = max(abs(lo), abs(hi), 1e-6)
    return TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span)


def _k_map(ok, plan, sampled, path, plt):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True, constrained_layout=True)
    alt_km = ok["altitude_m"] / 1000.0
    grid = (plan == "grid" and ok["altitude_m"].nunique() >= 2 and ok["mach"].nunique() >= 2)
    both = pd.concat([ok["k_jsbsim"], ok["k_mathieu"]])
    norm = _norm(both)
    for ax, col, title in zip(axes, ("k_jsbsim", "k_mathieu"), ("JSBSim", "1-DOF Mathieu")):
        if ok[col].notna().sum() == 0:
            ax.text(0.5, 0.5, f"no {col} values", ha="center", va="center", transform=ax.transAxes)
        elif grid:
            piv = ok.pivot_table(index="altitude_m", columns="mach", values=col, aggfunc="mean")
            m, a = np.meshgrid(piv.columns.to_numpy(float), piv.index.to_numpy(float) / 1000.0)
            cs = ax.contourf(m, a, piv.to_numpy(float), levels=15, cmap="RdBu_r", norm=norm)
            ax.plot(m.ravel(), a.ravel(), "k.", ms=2)
            fig.colorbar(cs, ax=ax, label="k [log10/s]")
        else:
            sc = ax.scatter(ok["mach"], alt_km, c=ok[col], cmap="RdBu_r", norm=norm, s=18,
                            edgecolors="k", linewidths=0.3)
            fig.colorbar(sc, ax=ax, label="k [log10/s]")
        ax.set_xlabel("Mach")
        ax.set_title(f"k from {title}")
    axes[0].set_ylabel("altitude [km]")
    others = [s for s in sampled if s not in ("altitude_m", "mach")]
    if others:
        fig.suptitle(f"{'mean over' if grid else 'sampled over'} {', '.join(others)}", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _k_scatter(ok, path, plt):
    fig, ax = plt.subplots(figsize=(5.5, 5), constrained_layout=True)
    vals = [ok["k_jsbsim"]]
    m = ok["k_mathieu"].notna() & ok["k_jsbsim"].notna()
    ax.scatter(ok.loc[m, "k_mathieu"], ok.loc[m, "k_jsbsim"], s=16, label="1-DOF Mathieu")
    vals.append(ok.loc[m, "k_mathieu"])
    lat = ok["k_lateral"].notna() & ok["k_jsbsim"].notna()
    if lat.any():
        ax.scatter(ok.loc[lat, "k_lateral"], ok.loc[lat, "k_jsbsim"], s=16, marker="x",
                   label="4-state lateral model")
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
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _histograms(ok, path, plt):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, col, label in ((axes[0], "k_jsbsim", "k from JSBSim [log10/s]"),
                           (axes[1], "max_abs_beta_deg", "max |beta| [deg]")):
        v = ok[col].to_numpy(float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(30, max(5, int(np.sqrt(v.size)) + 1)), color="C0", edgecolor="k",
                    linewidth=0.4)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _unstable_fraction(tables, path, plt):
    n = len(tables)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.8), squeeze=False, constrained_layout=True)
    for ax, (name, t) in zip(axes[0], tables.items()):
        x = np.arange(len(t))
        f = t["unstable_frac"].to_numpy(float)
        err = np.vstack([f - t["ci95_low"].to_numpy(float), t["ci95_high"].to_numpy(float) - f])
        ax.errorbar(x, f, yerr=np.nan_to_num(err), fmt="o", capsize=3)
        labels = [(f"{v / 1000:g}" if name == "altitude_m" and not isinstance(v, str) else
                   (f"{v:g}" if isinstance(v, float) else str(v))) for v in t[name]]
        ax.set_xticks(x, labels, rotation=45 if len(t) > 6 else 0, fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(_LABELS.get(name, name))
        ax.set_ylabel("unstable fraction (95 % Wilson CI)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
