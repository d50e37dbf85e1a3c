"""Stage 7 (beyond the paper): stability along the 50 km -> 20 km glide script.

The glide with a yaw kick every few seconds (``scripts/<vehicle>_glide_50km_to_20km_kicks.xml``)
and its no-kick baseline fly with the paper's 1 Hz fluctuation, on the shared cluster's
workers when there is one; :func:`hsv_jsbsim.stability.trajectory.stability_along` compares the
frozen-time 4-state prediction with the JSBSim growth in windows along the run and the
integrated amplification (``docs/trajectory.md``).  The verdicts compare its numbers with the
thresholds ``trajectory_k_rel_tol`` and ``trajectory_amp_tol_decades`` of
``data/reference/verdict_thresholds.toml``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.verdicts import threshold, verdict

TITLE = "7. Stability along a trajectory (beyond the paper)"

#: Flight time [s] of the glide flown (the first kicks of the 110-s glide; the whole glide is
#: ``hsv trajectory``, docs/trajectory.md) in the default and the quick reproduction.
DURATION_S = 27.0
QUICK_DURATION_S = 19.0

#: The fluctuation of the runs: the paper's level at 1 Hz.
FLUCTUATION = {"model": "sine", "freq_hz": 1.0, "scale": 1.0}
SEED = 0

_SHOWN = ["kind", "t0_s", "t1_s", "k_jsbsim", "ci_lo", "ci_hi", "k_pred_window", "amp_pred_decades", "amp_meas_decades"]


def glide_scripts(vehicle) -> tuple[Path, Path]:
    """(the kicks script, its baseline) of ``vehicle``'s glide: the repository's when its
    committed aircraft is this vehicle, else written once beside the vehicle's cached aircraft
    (:func:`hsv_jsbsim.jsbsim.simulation.resolve_aircraft`)."""
    from hsv_jsbsim.jsbsim.aircraft import build_aircraft_files, write_files
    from hsv_jsbsim.jsbsim.simulation import resolve_aircraft
    from hsv_jsbsim.jsbsim.trajectory import baseline_script

    root = resolve_aircraft(vehicle).root_dir
    script = root / "scripts" / f"{vehicle.name}_glide_50km_to_20km_kicks.xml"
    if not script.is_file():
        files = build_aircraft_files(vehicle, paper=False)
        write_files({k: v for k, v in files.items() if k.startswith("scripts/")}, root)
    base = baseline_script(script)
    assert base is not None, f"the script writer wrote {script.name} without its baseline"
    return script, base


def _fly(ctx: Context, scripts, duration_s: float):
    """The histories of ``scripts`` (same fluctuation, seed and duration), on the cluster's
    workers in parallel when there is one."""
    from hsv_jsbsim.jsbsim.simulation import COMMAND_PROPERTIES, run_script

    kw = dict(duration_s=duration_s, record_properties=COMMAND_PROPERTIES)
    if ctx.cluster is None:
        return [run_script(s, FLUCTUATION, SEED, **kw) for s in scripts]
    client = ctx.cluster.client()
    futures = [client.submit(run_script, s, FLUCTUATION, SEED, pure=False, **kw) for s in scripts]
    try:
        return [f.result() for f in futures]
    finally:
        client.cancel([f for f in futures if not f.done()])


def stage_trajectory(ctx: Context) -> Section:
    """Stage 7: the frozen-time 4-state prediction beside JSBSim along the glide script."""
    import matplotlib.pyplot as plt

    from hsv_jsbsim.io.files import save_figure
    from hsv_jsbsim.plots.trajectory import trajectory_figure
    from hsv_jsbsim.stability.trajectory import stability_along, windows_frame

    duration = QUICK_DURATION_S if ctx.quick else DURATION_S
    k_tol = threshold("trajectory_k_rel_tol")
    amp_tol = threshold("trajectory_amp_tol_decades")
    with ctx.steps("7. glide runs and analysis", 3, "step") as update:
        script, base_script = glide_scripts(ctx.vehicle)
        update(1, 3)
        history, baseline = _fly(ctx, (script, base_script), duration)
        update(2, 3)
        along = stability_along(history, ctx.vehicle, FLUCTUATION, baseline=baseline, k_rel_tol=k_tol)
        update(3, 3)
    windows = windows_frame(along)
    s = along.attrs["summary"]
    fpath = ctx.figure_path("trajectory_glide")
    fig = trajectory_figure(along, title=f"{script.name}: first {duration:g} s, sine 1 Hz, scale 1")
    try:
        save_figure(fig, fpath, dpi=100)
    finally:
        plt.close(fig)
    along_path = ctx.table("trajectory_glide", along)
    wpath = ctx.table("trajectory_windows", windows)

    judged = windows[~windows["forced"].astype(bool)] if len(windows) else windows
    slow = judged[judged["slow"].astype(bool)] if len(judged) else judged
    fitted = slow[np.isfinite(slow["k_jsbsim"].to_numpy(dtype=float))] if len(slow) else slow
    k_holds = None if fitted.empty else bool(fitted["agree"].astype(bool).all())
    diff = float(s.get("amp_slow_diff_decades", np.nan))
    amp_holds = None if not np.isfinite(diff) else bool(abs(diff) <= amp_tol)
    segs = windows[windows["kind"] == "segment"] if len(windows) else windows
    rel = (
        (segs["k_jsbsim"] - segs["k_pred_window"]).abs() / segs["k_pred_window"].abs()
        if len(segs)
        else pd.Series(dtype=float)
    )
    worst = float(np.nanmax(rel.to_numpy(dtype=float))) if len(rel) and np.isfinite(rel).any() else float("nan")
    not_slow = len(judged) - len(slow)
    n_agree = int(fitted["agree"].astype(bool).sum()) if len(fitted) else 0
    k_line = (
        f"- JSBSim k within {100 * k_tol:g} % of the frozen-time prediction or within the window's interval, "
        f"where the conditions vary slowly: {_v(k_holds)} ({n_agree} of {len(fitted)} windows; the largest "
        f"relative difference of a whole segment is {100 * worst:.2g} %)."
    )
    pred, meas = s.get("amp_slow_pred_decades", float("nan")), s.get("amp_slow_meas_decades", float("nan"))
    amp_line = (
        f"- Integrated amplification over the slowly varying free segments within {amp_tol:g} decades: "
        f"{_v(amp_holds)} (predicted {pred:.3f}, measured {meas:.3f} decades, difference {diff:+.3f}; over all "
        f"{s.get('n_segments', 0)} free segments, to first order in the slow variation (frozen k plus the "
        f"adiabatic correction), predicted {s.get('amp_pred_adiabatic_decades', float('nan')):.3f} against "
        f"{s.get('amp_meas_decades', float('nan')):.3f}). The amplification measured is that of the least-stable "
        "mode, w_s . x of the free (beta, p, r, phi)."
    )
    alt = along["altitude_m"].to_numpy(dtype=float)
    text = f"""
What a GNC engineer asks next, which the paper does not: along a trajectory, does the frozen-time
prediction hold? The vehicle flies `{script.name}` (a yaw kick every few seconds, from 50 km,
Mach 10) and its no-kick baseline `{base_script.name}` with the paper's fluctuation at 1 Hz, scale 1,
for the first {duration:g} s ({alt.max() / 1000:.1f} to {alt.min() / 1000:.1f} km; the whole glide:
`hsv trajectory {_shown_path(script)} --fluctuation sine --freq 1`, docs/trajectory.md). The free response is
beta - beta of the baseline. At every 0.1 s the 4-state lateral model is built at the
instantaneous Mach, altitude, alpha and elevator (forced k: {along.attrs.get("k_forced_method", "")}), and the
JSBSim growth rate is measured in windows of each free decay (whole segment, the estimator's own
window, sliding windows), each with its 95 % interval; the prediction of a window is the
least-squares-slope kernel mean of the frozen k over it.

{markdown_table(segs[_SHOWN] if len(segs) else segs, "{:.4g}")}

Windows judged: {len(judged)}; slowly varying (the criterion: docs/trajectory.md; each window's
measures in `trajectory_windows.csv`): {len(slow)}; not slowly varying: {not_slow}.

{k_line}
{amp_line}
"""
    numbers = {
        "n_windows_judged": len(judged),
        "n_windows_slow": len(slow),
        "k_agree": k_holds,
        "amp_slow_diff_decades": diff,
        "amp_agree": amp_holds,
        "max_segment_rel_diff": worst,
        "duration_s": duration,
    }
    ctx.results["trajectory"] = numbers
    return Section(
        TITLE,
        text,
        figures=[fpath],
        tables={"trajectory_glide": along_path, "trajectory_windows": wpath},
        numbers=numbers,
    )


def _shown_path(path: Path) -> str:
    """``scripts/NAME`` for a script of the repository, else the full path."""
    from hsv_jsbsim.io.files import RESOURCE_ROOT

    try:
        return str(path.resolve().relative_to(Path(RESOURCE_ROOT).resolve()))
    except ValueError:
        return str(path)


def _v(holds: bool | None) -> str:
    return f"**{verdict(holds)}**"
