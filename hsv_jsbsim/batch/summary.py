"""Statistics of a Monte Carlo results folder: the tables and text of ``hsv mc summarize``.

:func:`classify` marks each run ``ok`` (no error) and ``unstable``: it diverged or its
``k_jsbsim`` exceeds ``k_threshold`` (log10/s; default :data:`DEFAULT_K_THRESHOLD` = 0.002, the
resolution the JSBSim-run tests hold k = 0 to).  Failed runs count in ``failed`` and in no
other column.  :func:`dispersion_table` gives per value of a sampled input (or per quantile
bin when it takes more than :data:`MAX_LEVELS` values) the number of runs, failed, diverged and
unstable runs, the unstable fraction with its 95 % Wilson score interval (Wilson, JASA 22,
1927; scipy ``binomtest(...).proportion_ci(method="wilson")``), and the mean, standard
deviation, minimum and maximum of ``k_jsbsim`` with the mean ``k_mathieu``, ``k_lateral`` and
``max_abs_beta_deg``.  :func:`write_tables` and :func:`write_markdown` write them (``table_<input>.csv``,
``summary.md``); :mod:`hsv_jsbsim.plots.montecarlo` draws the figures from the same numbers.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_write_text, write_csv
from hsv_jsbsim.io.markdown import markdown_table

__all__ = [
    "DEFAULT_K_THRESHOLD",
    "MAX_LEVELS",
    "N_BINS",
    "wilson_interval",
    "classify",
    "dispersion_table",
    "tables_by_input",
    "is_altitude_mach_grid",
    "k_grid",
    "summary_markdown",
    "write_tables",
    "write_markdown",
    "check_k_threshold",
    "sampled_inputs",
]

DEFAULT_K_THRESHOLD = 0.002
#: An input with more distinct values than this is tabulated by quantile bins.
MAX_LEVELS = 12
N_BINS = 8


def check_k_threshold(k_threshold: float) -> float:
    """``k_threshold`` [log10/s] as a float; InputError unless finite."""
    if not math.isfinite(k_threshold):
        raise InputError(f"--k-threshold must be finite, got {k_threshold!r}")
    return float(k_threshold)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (scipy's implementation); NaN for n = 0."""
    if n == 0:
        return (math.nan, math.nan)
    ci = binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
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
        rows.append(
            {
                name: str(level) if isinstance(level, pd.Interval) else level,
                "n": len(g),
                "failed": int((~g["ok"]).sum()),
                "diverged": int(ok["diverged"].fillna(False).astype(bool).sum()),
                "unstable": n_uns,
                "unstable_frac": n_uns / n_ok if n_ok else math.nan,
                "ci95_low": lo,
                "ci95_high": hi,
                "k_jsbsim_mean": ok["k_jsbsim"].mean(),
                "k_jsbsim_std": ok["k_jsbsim"].std(),
                "k_jsbsim_min": ok["k_jsbsim"].min(),
                "k_jsbsim_max": ok["k_jsbsim"].max(),
                "k_mathieu_mean": ok["k_mathieu"].mean(),
                "k_lateral_mean": ok["k_lateral"].mean(),
                "max_abs_beta_deg_mean": ok["max_abs_beta_deg"].mean(),
            }
        )
    return pd.DataFrame(rows)


def sampled_inputs(df: pd.DataFrame) -> list[str]:
    """The study's sampled inputs present in ``df`` (from its ``attrs``)."""
    return [s for s in (df.attrs.get("sampled") or []) if s in df.columns]


def tables_by_input(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """:func:`dispersion_table` of every sampled input (of ``fluctuation`` when none is)."""
    return {name: dispersion_table(df, name) for name in sampled_inputs(df) or ["fluctuation"]}


def is_altitude_mach_grid(ok: pd.DataFrame, plan: str | None) -> bool:
    """Whether the runs are a grid over altitude and Mach (at least two values of each)."""
    return plan == "grid" and ok["altitude_m"].nunique() >= 2 and ok["mach"].nunique() >= 2


def k_grid(ok: pd.DataFrame, col: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mach, altitude_km, k)`` 2-D arrays of ``col`` on the altitude x Mach grid, averaged
    over every other sampled input."""
    piv = ok.pivot_table(index="altitude_m", columns="mach", values=col, aggfunc="mean")
    m, a = np.meshgrid(piv.columns.to_numpy(float), piv.index.to_numpy(float) / 1000.0)
    return m, a, piv.to_numpy(float)


def _integers_as_int(t: pd.DataFrame) -> pd.DataFrame:
    """Integer-valued floats (counts, grid values such as 20000 m) written without exponent."""

    def cell(v):
        if isinstance(v, float) and math.isfinite(v) and v.is_integer() and abs(v) < 1e9:
            return int(v)
        return v

    return pd.DataFrame({c: pd.Series([cell(v) for v in t[c]], dtype=object) for c in t.columns})


def summary_markdown(df: pd.DataFrame, tables: dict[str, pd.DataFrame], k_threshold: float) -> str:
    """The text of ``summary.md``: counts, the unstable fraction with its Wilson interval, the
    agreement of JSBSim with the 1-DOF prediction and one table per sampled input."""
    ok = df[df["ok"]]
    n_ok, n_uns = len(ok), int(ok["unstable"].sum())
    lo, hi = wilson_interval(n_uns, n_ok)
    lines = [
        f"# Monte Carlo study {df.attrs.get('study_name')!r}",
        "",
        f"- runs stored: {len(df)} of {df.attrs.get('n_runs')} (plan {df.attrs.get('plan')}; "
        f"written by hsv_jsbsim {df.attrs.get('hsv_jsbsim_version')})",
        f"- failed: {int((~df['ok']).sum())}; diverged: {int(ok['diverged'].fillna(False).astype(bool).sum())}",
        f"- unstable (diverged or k_jsbsim > {k_threshold:g} log10/s): {n_uns} of {n_ok}"
        + (f" = {n_uns / n_ok:.3f}, 95 % Wilson interval [{lo:.3f}, {hi:.3f}]" if n_ok else ""),
        "",
    ]
    if ok["k_mathieu"].notna().any():
        both = ok[ok["k_mathieu"].notna()]
        agree = ((both["k_jsbsim"] > k_threshold) == (both["k_mathieu"] > k_threshold)).mean()
        lines.append(
            f"- JSBSim and the 1-DOF Mathieu prediction agree on stable/unstable in {agree:.1%} of {len(both)} runs"
        )
    if ok["k_lateral"].isna().all():
        lines.append("- k_lateral: not available (NaN) for these runs")
    for col, what in (("mechanism", "mechanism of the runs"), ("mechanism_paper", "mechanism of the 1-DOF form")):
        if col in ok and (ok[col].astype(str) != "").any():
            counts = ok[col].astype(str).replace("", "n/a").value_counts()
            lines.append(f"- {what} ({col}): " + ", ".join(f"{n} {int(c)}" for n, c in counts.items()))
    lines.append("")
    for name, t in tables.items():
        lines += [f"## by {name}", "", markdown_table(_integers_as_int(t)), ""]
    return "\n".join(lines)


def write_tables(df: pd.DataFrame, out: Path) -> tuple[dict[str, pd.DataFrame], list[Path]]:
    """Write ``table_<input>.csv`` per sampled input into ``out``; ``df`` from :func:`classify`.
    Returns the tables and the paths written."""
    tables = tables_by_input(df)
    written = []
    for name, t in tables.items():
        p = Path(out) / f"table_{name}.csv"
        write_csv(t, p)
        written.append(p)
    return tables, written


def write_markdown(df: pd.DataFrame, tables: dict[str, pd.DataFrame], out: Path, k_threshold: float) -> Path:
    """Write :func:`summary_markdown` to ``out/summary.md``; returns its path."""
    p = Path(out) / "summary.md"
    atomic_write_text(p, summary_markdown(df, tables, k_threshold))
    return p
