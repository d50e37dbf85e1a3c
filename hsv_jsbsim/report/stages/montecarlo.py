"""Stage 6: a small Monte Carlo over altitude and Mach (k map) with ``hsv mc``'s machinery."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from hsv_jsbsim.batch.runner import load_results, run_study
from hsv_jsbsim.batch.study import load_study
from hsv_jsbsim.io.files import DATA_DIR
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.plots.montecarlo import summarize
from hsv_jsbsim.report.document import Context, Section

TITLE = "6. Monte Carlo over altitude and Mach"

#: The study files of the Monte Carlo stage.
STUDIES_DIR: Path = DATA_DIR / "studies"


def stage_montecarlo(ctx: Context) -> Section:
    """Stage 6: a small Monte Carlo over altitude and Mach (k map)."""
    study_path = STUDIES_DIR / ("reproduce_quick.toml" if ctx.quick else "reproduce.toml")
    study = load_study(study_path)
    out = ctx.out_dir / "montecarlo"
    if out.exists():
        shutil.rmtree(out)
    run_study(study, out, workers=1 if ctx.quick else None, progress=True)
    df = load_results(out)
    paths = summarize(out, ctx.out_dir / "montecarlo_summary")
    figures = [p for p in paths if p.suffix == ".png"]
    cols = [c for c in ("run_id", "altitude_m", "mach", "k_jsbsim", "k_mathieu", "k_lateral", "max_abs_beta_deg",
                        "diverged", "error") if c in df.columns]
    table = df[cols].sort_values("run_id")
    tpath = ctx.table("montecarlo_runs", table)
    n_fail = int(table["error"].fillna("").astype(bool).sum()) if "error" in table else 0
    text = f"""
{len(table)} JSBSim runs over altitude x Mach (study `data/studies/{study_path.name}`: full
physics, sine at 1 Hz, scale 1) on a local Dask cluster, stored as Parquet parts under `montecarlo/` ({n_fail} failed runs recorded with
their error). `hsv mc summarize` made the figures.

{markdown_table(table.drop(columns=[c for c in ("error",) if c in table]), "{:.4g}")}
"""
    dk = np.abs(table["k_jsbsim"].to_numpy(dtype=float) - table["k_lateral"].to_numpy(dtype=float))
    off = table[~(dk <= 0.05)]
    if len(off):
        trim = df.set_index("run_id")["alpha_trim_deg"] if "alpha_trim_deg" in df else None
        lines = [f"run {int(r.run_id)} ({r.altitude_m / 1000:g} km, Mach {r.mach:g}"
                 + (f", trim alpha {trim[r.run_id]:.3g} deg" if trim is not None else "")
                 + f"): k_jsbsim {r.k_jsbsim:.3g}, k_lateral {r.k_lateral:.3g}"
                 + (", diverged" if bool(r.diverged) else "") for r in off.itertuples()]
        text += ("\nWhere JSBSim and the linear lateral model differ by more than 0.05 log10/s: "
                 + "; ".join(lines) + ". A diverged run has left the small-perturbation range of the linear "
                 "model: at high altitude and low Mach the glider trims at a large alpha and elevator, so "
                 "the aileron mixed onto the same fins saturates and the roll hold cannot hold the roll; "
                 "the linear model has no deflection limits.\n")
    k = table["k_jsbsim"].to_numpy(dtype=float)
    numbers = {"n_runs": float(len(table)), "n_failed": float(n_fail)}
    if np.isfinite(k).any():
        numbers["k_max"] = float(np.nanmax(k))
    return Section(TITLE, text, figures=figures, tables={"montecarlo": tpath},
                   numbers=numbers)
