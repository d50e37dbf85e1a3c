"""Stage 6: a small Monte Carlo over altitude and Mach (k map) with ``hsv mc``'s machinery."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.batch.runner import load_results, run_study
from hsv_jsbsim.batch.study import load_study
from hsv_jsbsim.io.files import DATA_DIR
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.plots.montecarlo import summarize
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.verdicts import threshold
from hsv_jsbsim.stability import lateral
from hsv_jsbsim.stability.mechanism import linear_mechanism, paper_mechanism, run_mechanism

TITLE = "6. Monte Carlo over altitude and Mach"

#: The study files of the Monte Carlo stage.
STUDIES_DIR: Path = DATA_DIR / "studies"


#: What each mechanism name means (a glossary for the flags; the flag itself is computed).
MECHANISM_MEANING = {
    "stable": "no unforced root in the right half-plane and no Floquet growth",
    "static_divergence": "a real unforced root in the right half-plane: unstable without any fluctuation",
    "dynamic_instability": "an unforced complex pair in the right half-plane: unstable without any fluctuation",
    "parametric_resonance": "unforced stable, Floquet-unstable with the fluctuation: inside a tongue",
    "control_saturation": "control surfaces at a stop for a significant share of the run",
    "departure": "the run hit its sideslip or angle-of-attack limit where the linear model predicts stable",
}


def computed_mechanisms(vehicle, df: pd.DataFrame, k_neutral: float) -> pd.DataFrame:
    """The mechanism of each run computed here from its stored inputs, for results without a
    ``mechanism`` column: :func:`linear_mechanism` of the 4-state lateral model at the run's
    Mach, altitude and trim alpha (elevator 0: the trim elevator is not stored), with the forced
    Floquet k for a sine fluctuation (0 otherwise), then :func:`run_mechanism` with
    ``departed`` = the run's diverged flag (surface saturation is not stored: share 0).
    Columns run_id, mechanism_linear, k_unforced_log10_per_s, mechanism."""
    rows = []
    for r in df.itertuples():
        alpha = float(getattr(r, "alpha_trim_deg", np.nan))
        if not np.isfinite(alpha):
            alpha = float(getattr(r, "alpha_deg", 0.0))
        model = lateral.linear_model(vehicle, float(r.mach), float(r.altitude_m), alpha, "full")
        lam = model.eigenvalues()
        sine = str(getattr(r, "fluctuation", "")) == "sine"
        k_forced = float(model.growth_rate(float(r.freq_hz), float(r.prms_scale))) if sine else 0.0
        lin = str(linear_mechanism(lam, k_forced, k_neutral))
        rows.append(
            dict(
                run_id=r.run_id,
                mechanism_linear=lin,
                k_unforced_log10_per_s=float(np.max(lam.real) / np.log(10.0)),
                mechanism=run_mechanism(lin, departed=bool(r.diverged)),
            )
        )
    return pd.DataFrame(rows)


def mechanism_1dof(vehicle, df: pd.DataFrame, k_neutral: float) -> list:
    """The mechanism of each run's 1-DOF prediction: :func:`paper_mechanism` of the paper's a at
    the run's Mach, altitude and trim alpha (where the Monte Carlo worker evaluates ``k_mathieu``
    for full-physics runs; the nominal alpha where no trim is stored) and its ``k_mathieu``
    (a < 0: static divergence, whatever the fluctuation); "" where k_mathieu is NaN."""
    out = []
    for r in df.itertuples():
        k = float(r.k_mathieu)
        if not np.isfinite(k):
            out.append("")
            continue
        alpha = float(getattr(r, "alpha_trim_deg", np.nan))
        if not np.isfinite(alpha):
            alpha = float(getattr(r, "alpha_deg", 0.0))
        a = float(fluctuation.mathieu_coefficients(vehicle, float(r.mach), float(r.altitude_m), alpha).a)
        out.append(str(paper_mechanism(a, k, k_neutral)))
    return out


def stage_montecarlo(ctx: Context) -> Section:
    """Stage 6: a small Monte Carlo over altitude and Mach (k map)."""
    study_path = STUDIES_DIR / ("reproduce_quick.toml" if ctx.quick else "reproduce.toml")
    study = load_study(study_path)
    out = ctx.out_dir / "montecarlo"
    if out.exists():
        shutil.rmtree(out)
    if ctx.cluster is not None:  # the cluster hsv reproduce shares (stage 5's workers)
        run_study(study, out, client=ctx.cluster.client(), progress=ctx.progress)
    else:
        run_study(study, out, workers=1 if ctx.quick else None, progress=ctx.progress)
    df = load_results(out)
    kn = threshold("k_neutral")
    if "mechanism" in df.columns:
        source = "the `mechanism` column of the Monte Carlo results"
    else:
        source = (
            "computed here from each run's stored inputs (4-state lateral model at its Mach, altitude and "
            "trim alpha; elevator 0 and no surface-saturation flag, since the results store neither)"
        )
        df = df.merge(computed_mechanisms(ctx.vehicle, df, kn), on="run_id", how="left")
    df["mechanism_1dof"] = mechanism_1dof(ctx.vehicle, df, kn)
    paths = summarize(out, ctx.out_dir / "montecarlo_summary")
    figures = [p for p in paths if p.suffix == ".png"]
    cols = [
        c
        for c in (
            "run_id",
            "altitude_m",
            "mach",
            "k_jsbsim",
            "k_mathieu",
            "k_lateral",
            "max_abs_beta_deg",
            "diverged",
            "mechanism",
            "mechanism_1dof",
            "error",
        )
        if c in df.columns
    ]
    table = df[cols].sort_values("run_id")
    tpath = ctx.table("montecarlo_runs", table)
    n_fail = int(table["error"].fillna("").astype(bool).sum()) if "error" in table else 0
    text = f"""
{len(table)} JSBSim runs over altitude x Mach (study `data/studies/{study_path.name}`: full
physics, sine at 1 Hz, scale 1) on a local Dask cluster, stored as Parquet parts under `montecarlo/`
({n_fail} failed runs recorded with
their error). `hsv mc summarize` made the figures.

{markdown_table(table.drop(columns=[c for c in ("error",) if c in table]), "{:.4g}")}
"""
    tol = threshold("k_agreement")
    dk = np.abs(table["k_jsbsim"].to_numpy(dtype=float) - table["k_lateral"].to_numpy(dtype=float))
    mech = table["mechanism"].fillna("unknown").astype(str)
    flagged = table[
        (mech != "stable").to_numpy()
        | table["diverged"].astype(bool).to_numpy()
        | (table["mechanism_1dof"].astype(str) != "stable").to_numpy()
        | (table["k_jsbsim"].to_numpy(dtype=float) > kn)
        | ~(dk <= tol)
    ]
    counts = ", ".join(f"{n} {name}" for name, n in mech.value_counts().sort_index().items())
    counts_1dof = ", ".join(
        f"{n} {name}" for name, n in table["mechanism_1dof"].value_counts().sort_index().items() if name
    )
    text += (
        f"\nMechanism of each run ({source}): {counts}. Mechanism of the 1-DOF prediction "
        f"(`mechanism_1dof`: the paper's a at the run's condition and k_mathieu): {counts_1dof}.\n"
    )
    if len(flagged):
        trim = df.set_index("run_id")["alpha_trim_deg"] if "alpha_trim_deg" in df else None
        lines = []
        for r in flagged.itertuples():
            d = abs(float(r.k_jsbsim) - float(r.k_lateral))
            lines.append(
                f"- run {int(r.run_id)} ({r.altitude_m / 1000:g} km, Mach {r.mach:g}"
                + (f", trim alpha {trim[r.run_id]:.3g} deg" if trim is not None else "")
                + f"): k_jsbsim {r.k_jsbsim:.3g}, k_lateral {r.k_lateral:.3g} log10/s (difference "
                + (
                    f"{d:.3g}, {'within' if d <= tol else 'beyond'} the agreement threshold {tol:g})"
                    if np.isfinite(d)
                    else "not computed)"
                )
                + f"; diverged: {bool(r.diverged)}; mechanism `{r.mechanism}`: "
                + MECHANISM_MEANING.get(str(r.mechanism), "no computed flag")
                + (f"; 1-DOF prediction k_mathieu {r.k_mathieu:.3g}: `{r.mechanism_1dof}`" if r.mechanism_1dof else "")
            )
        text += (
            "\nEvery run that is not `stable` (in the 6-DOF run or in its 1-DOF prediction), diverged, grew, "
            "or where JSBSim and the linear lateral model differ beyond the threshold, with its computed flags:\n\n"
            + "\n".join(lines)
            + "\n"
        )
    k = table["k_jsbsim"].to_numpy(dtype=float)
    numbers = {"n_runs": float(len(table)), "n_failed": float(n_fail)}
    if np.isfinite(k).any():
        numbers["k_max"] = float(np.nanmax(k))
    return Section(TITLE, text, figures=figures, tables={"montecarlo": tpath}, numbers=numbers)
