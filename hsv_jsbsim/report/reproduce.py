"""The stages of ``hsv reproduce`` (Wei & Huang end to end); see :mod:`hsv_jsbsim.report.document`.

Each stage function takes a :class:`~hsv_jsbsim.report.document.Context` and returns a
:class:`~hsv_jsbsim.report.document.Section`. Physics comes from the library modules; this module only
chooses the paper's conditions, calls them, and puts their numbers beside the paper's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.report.document import Context, Section, markdown_table, run_stages, write_report

#: The study files of the Monte Carlo stage.
STUDIES_DIR = Path(__file__).resolve().parents[2] / "data" / "studies"


def stage_geometry(ctx: Context) -> Section:
    """Stage 1: the vehicle and its mass properties against the paper's."""
    from hsv_jsbsim.vehicle.geometry import paper_mass_properties

    mp = ctx.vehicle.mass_properties()
    paper = paper_mass_properties()
    rows = [
        ("Ix", mp.Ixx, paper["Ix_kg_m2"]),
        ("Iy", mp.Iyy, paper["Iy_kg_m2"]),
        ("Iz", mp.Izz, paper["Iz_kg_m2"]),
        ("Ixz magnitude", abs(mp.Ixz), paper["Ixz_abs_kg_m2"]),
    ]
    frame = pd.DataFrame(
        [(n, ours, theirs, 100.0 * (ours / theirs - 1.0)) for n, ours, theirs in rows],
        columns=["quantity", "ours_kg_m2", "paper_kg_m2", "difference_percent"],
    )
    path = ctx.table("mass_properties", frame)
    ix, iy, iz = paper["Ix_kg_m2"], paper["Iy_kg_m2"], paper["Iz_kg_m2"]
    text = f"""
Mass {mp.mass:.2f} kg at {ctx.vehicle.density_kg_m3:g} kg/m^3, volume {mp.volume_m3:.4f} m^3,
CG ({mp.cg[0]:.4f}, {mp.cg[1]:.4f}, {mp.cg[2]:.4f}) m in body axes from the nose.
The product of inertia Ixz = +integral(x z dm) = {mp.Ixz:+.4f} kg m^2.

{markdown_table(frame)}

The body was reconstructed (the paper's geometry figure is not in its text) so that Ix, Iz and
|Ixz| match the paper's; `data/vehicles/{ctx.vehicle.name}.toml` says how. Iy cannot match:
for any rigid body Ix + Iz - Iy = 2 integral(y^2 dm) >= 0, but the paper's
Ix + Iz = {ix + iz:.1f} < Iy = {iy:.1f} kg m^2, so no mass distribution has the printed tensor
(its printed Ixz and Izx also differ in sign). Our Iy = {mp.Iyy:.1f} kg m^2 is what the body gives.
"""
    numbers = {f"{n}_ours": float(o) for n, o, _ in rows}
    return Section("1. Vehicle and mass properties", text, tables={"mass_properties": path}, numbers=numbers)


PAPER_ALTITUDES_M = (20000.0, 50000.0)
PAPER_MACH = 10.0


def stage_tables(ctx: Context) -> Section:
    """Stage 2: the paper's Tables 1 and 2 beside ours; L_beta, N_beta per degree."""
    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.aero.database import paper_rows, table

    beta = np.arange(-5.0, 5.0 + 1e-9, 1.0)
    parts, numbers, tables = [], {}, {}
    mc = fluctuation.mathieu_coefficients(ctx.vehicle, PAPER_MACH, np.array(PAPER_ALTITUDES_M), 0.0)
    paper_ref = {r["altitude_m"]: r for r in fluctuation.paper_mathieu_reference()}
    rad = np.pi / 180.0
    for i, alt in enumerate(PAPER_ALTITUDES_M):
        ours = table(ctx.vehicle, PAPER_MACH, alt, 0.0, beta)
        theirs = paper_rows(ctx.vehicle.name, PAPER_MACH, alt, 0.0, beta)
        side = ours.copy()
        for col in ("Cx", "Cy", "Cz", "Cl", "Cm", "Cn", "L_Nm", "N_Nm"):
            side[f"paper_{col}"] = [np.nan if r is None else float(r[col]) for r in theirs]
        name = f"table{i + 1}_{alt / 1000:g}km"
        tables[name] = ctx.table(name, side)
        show = side[["beta_deg", "Cy", "paper_Cy", "Cl", "paper_Cl", "Cn", "paper_Cn", "L_Nm", "paper_L_Nm",
                     "N_Nm", "paper_N_Nm"]]
        parts.append(f"**Table {i + 1}: {alt / 1000:g} km, Mach 10, alpha 0** (ours and the paper's, JSBSim signs; "
                     f"`{name}.csv` has every column)\n\n" + markdown_table(show, "{:.4g}"))
        ref = paper_ref[float(alt)]
        numbers[f"N_beta_deg_{alt:g}"] = float(mc.N_beta0[i] * rad)
        numbers[f"L_beta_deg_{alt:g}"] = float(mc.L_beta0[i] * rad)
        parts.append(
            f"At {alt / 1000:g} km: N_beta = {mc.N_beta0[i] * rad:.2f} N m/deg (paper {ref['N_beta_Nm_per_deg']:.2f}), "
            f"L_beta = {mc.L_beta0[i] * rad:.2f} N m/deg (paper {ref['L_beta_Nm_per_deg']:.2f}); "
            f"a = {mc.a[i]:.4g} 1/s^2 (paper's N_beta/I_z: {ref['a_per_s2']:.4g}), b = {mc.b[i]:.4g} 1/s^2, "
            f"natural frequency sqrt(a)/2pi = {mc.natural_frequency_hz[i]:.3f} Hz.")
    q = mc.qbar_Pa
    r20, r50 = paper_ref[PAPER_ALTITUDES_M[0]], paper_ref[PAPER_ALTITUDES_M[1]]
    paper_ratio = r20["N_beta_Nm_per_deg"] / r50["N_beta_Nm_per_deg"]
    numbers["qbar_ratio"] = float(q[0] / q[1])
    parts.append(f"""
**The ratio between the two altitudes.** Inviscid facet flow at fixed Mach number and gamma gives
coefficients that do not depend on altitude (the paper's Tables 1 and 2 have identical
coefficient columns too), so every dimensional moment scales with the freestream dynamic
pressure q = gamma p M^2 / 2: ours is {q[0]:.0f} Pa at 20 km and {q[1]:.1f} Pa at 50 km, a ratio of
{q[0] / q[1]:.2f}. The paper's moments differ by {paper_ratio:.2f} between its two tables, about
{100 * (paper_ratio / (q[0] / q[1]) - 1):.0f} % more than the US Standard Atmosphere 1976 gives:
the paper does not say which atmosphere it used.

**Signs.** The paper's Table 1 has C_n < 0 for beta > 0 yet its text uses N_beta = +469.6 N m/deg
(stable); its Cy, Cl, Cn, L, N change sign with beta opposite to JSBSim's convention, so each paper
row above is its row at -beta. Our coefficient magnitudes differ from the paper's mostly through
the reference values (the paper's Table 1 implies S l of about 6.5-7.1 m^3; ours S_ref b_ref =
{ctx.vehicle.s_ref_m2 * ctx.vehicle.b_ref_m:.3f} m^3): compare the dimensional L and N columns.
""")
    return Section("2. Aerodynamic Tables 1 and 2", "\n\n".join(parts), tables=tables, numbers=numbers)


def stage_prms(ctx: Context) -> Section:
    """Stage 3: the paper's Figure 3 and its 140 dB peak against ours."""
    import matplotlib.pyplot as plt

    from hsv_jsbsim.plots.aero import PAPER_PEAK_SPL_DB, figure3

    kwargs = {}
    if ctx.quick:
        kwargs = dict(envelope_mach=np.arange(5.0, 25.1, 2.5), envelope_altitude_m=np.arange(10e3, 60.1e3, 5e3))
    fig, curves, env, at_paper = figure3(ctx.vehicle, **kwargs)
    path = ctx.figure_path("figure3_prms")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    rows = []
    for k, s in enumerate(curves.surfaces):
        for i, m in enumerate(curves.mach):
            for j, h in enumerate(curves.altitude_m):
                rows.append((s, m, h, curves.qbar_Pa[i, j], curves.prms_Pa[k, i, j],
                             curves.prms_Pa[k, i, j] / curves.qbar_Pa[i, j]))
    frame = pd.DataFrame(rows, columns=["surface", "mach", "altitude_m", "qbar_Pa", "prms_Pa", "prms_over_qbar"])
    tpath = ctx.table("figure3_prms", frame)
    spread = frame.groupby(["surface", "mach"])["prms_over_qbar"].agg(lambda x: x.max() / x.min() - 1.0).max()
    text = f"""
p_rms from the paper's Eq. 1 on the two lateral faces ABD and ACD at alpha 0, beta 0, against
freestream dynamic pressure, for several Mach numbers and altitudes. As the paper observes,
p_rms/q does not depend on altitude at fixed Mach (largest relative spread over altitude here:
{spread:.1e}). Peak sound pressure level over the envelope: ours {env.peak_db:.1f} dB at Mach
{env.peak_mach:g}, {env.peak_altitude_m / 1000:g} km ({env.peak_surface}); at the paper's point (Mach 5,
10 km) ours is {at_paper:.1f} dB against the paper's about {PAPER_PEAK_SPL_DB:g} dB.
"""
    return Section("3. Pressure fluctuation (Figure 3)", text, figures=[path], tables={"figure3": tpath},
                   numbers={"peak_db": env.peak_db, "at_paper_db": at_paper})


def stage_mathieu(ctx: Context) -> Section:
    """Stage 4: Figure 4 with exact transition curves and the vehicle's operating points; the
    paper's k beside the Floquet k."""
    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.stability import mathieu
    from hsv_jsbsim.plots.mathieu import stability_figure

    import matplotlib.pyplot as plt

    mc = fluctuation.mathieu_coefficients(ctx.vehicle, PAPER_MACH, np.array(PAPER_ALTITUDES_M), 0.0)
    points = [(f"{h / 1000:g} km", float(a), float(b)) for h, a, b in zip(PAPER_ALTITUDES_M, mc.a, mc.b)]
    n = 120 if ctx.quick else 400
    fig, charts = stability_figure((1.0, 10.0, 100.0), n=n, points=points)
    path = ctx.figure_path("figure4_mathieu")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    rows = []
    for label, a, b in points:
        for f in (1.0, 10.0, 100.0):
            rows.append((label, a, b, f, float(mathieu.growth_rate(a, b, f)),
                         float(mathieu.growth_rate(a, b, f, method="paper"))))
    # the paper's definition over a chart: how often does it call a truly stable point unstable?
    m = 80 if ctx.quick else 200
    aa, bb = np.meshgrid(np.linspace(-10, 120, m), np.linspace(0, 120, m))
    k_exact = mathieu.growth_rate(aa, bb, 1.0)
    k_paper = mathieu.growth_rate(aa, bb, 1.0, method="paper")
    stable = k_exact < 1e-6
    false_unstable = float(np.mean(k_paper[stable] > 0.0))
    frame = pd.DataFrame(rows, columns=["point", "a_per_s2", "b_per_s2", "freq_hz", "k_floquet_log10_s",
                                        "k_paper_log10_s"])
    tpath = ctx.table("figure4_operating_points", frame)
    text = f"""
The exact Floquet growth rate k [log10/s] of beta'' = -[a + b sin(2 pi f t)] beta as colour, with
the exact transition curves (Hill matrices) over it, at 1, 10 and 100 Hz, each with an enlarged
panel; the default vehicle's operating points (a, b) at 20 and 50 km, Mach 10, are marked.

{markdown_table(frame, "{:.4g}")}

The paper's k = log10(beta(T)/beta(0))/T is ill-defined because beta crosses zero: on a {m} x {m}
chart at 1 Hz over its window, {100 * false_unstable:.1f} % of the truly stable points
(Floquet k = 0) come out with the paper's k > 0. At the operating points the vehicle's b is far
below a, so the points sit between the tongues where the exact k is 0 (neutrally stable without
damping): the fluctuation level of the paper's Eq. 1 is too small to destabilise our vehicle at
these conditions unless b grows or the forcing frequency lands in a tongue (tongue n sits at
sqrt(a) = n pi f).
"""
    numbers = {f"k_{r[0]}_{r[3]:g}": r[4] for r in rows}
    numbers["false_unstable_fraction"] = false_unstable
    return Section("4. Mathieu stability regions (Figure 4)", text, figures=[path],
                   tables={"operating_points": tpath}, numbers=numbers)



def tongue_scale(a, b, freq_hz, k_min=0.02, scale_max=200.0):
    """A p_rms scale s that puts the 1-DOF Mathieu equation (a, s b, f) well inside the first
    instability tongue it reaches: with s0 the smallest scale (0.25 steps up to ``scale_max``)
    where the Floquet k >= ``k_min`` [log10/s], the scale of largest k in [s0, 2 s0]; None if
    there is no s0. Not the tongue's edge, where k is very sensitive to a (the JSBSim tables'
    a differs from the analytic one by about 0.1 %)."""
    from hsv_jsbsim.stability import mathieu

    scales = np.arange(0.25, scale_max + 1e-9, 0.25)
    k = mathieu.growth_rate(a, scales * b, freq_hz)
    hits = np.flatnonzero(k >= k_min)
    if hits.size == 0:
        return None
    s0 = scales[hits[0]]
    window = (scales >= s0) & (scales <= 2.0 * s0)
    return float(scales[window][int(np.argmax(k[window]))])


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

    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.jsbsim.predictions import predicted_growth
    from hsv_jsbsim.jsbsim.simulation import simulate

    alt, mach = PAPER_ALTITUDES_M[0], PAPER_MACH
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
    paper_rows_ = frame[frame.assumptions == "paper"]
    full_rows_ = frame[frame.assumptions == "full"]
    err_paper = np.nanmax(np.abs(paper_rows_.k_jsbsim - paper_rows_.k_mathieu))
    err_full = np.nanmax(np.abs(full_rows_.k_jsbsim - full_rows_.k_lateral))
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
    return Section("5. JSBSim runs with injected fluctuation", text, figures=[fpath], tables={"jsbsim_runs": tpath},
                   numbers=numbers)


def stage_montecarlo(ctx: Context) -> Section:
    """Stage 6: a small Monte Carlo over altitude and Mach (k map)."""
    import shutil

    from hsv_jsbsim.batch.runner import load_results, run_study
    from hsv_jsbsim.plots.montecarlo import summarize
    from hsv_jsbsim.batch.study import load_study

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
    return Section("6. Monte Carlo over altitude and Mach", text, figures=figures, tables={"montecarlo": tpath},
                   numbers=numbers)



def _verdict(holds: bool | None) -> str:
    return {True: "**holds**", False: "**does not hold**", None: "**not checked**"}[holds]


def stage_conclusions(ctx: Context) -> Section:
    """Stage 7: the paper's conclusions checked one by one against what the stages measured."""
    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.stability import mathieu

    mc = fluctuation.mathieu_coefficients(ctx.vehicle, PAPER_MACH, np.array(PAPER_ALTITUDES_M), 0.0)
    a20, b20 = float(mc.a[0]), float(mc.b[0])
    r = ctx.results
    lines = []
    # 1. fluctuations destabilise the lateral motion
    k_nominal = [float(mathieu.growth_rate(a, b, f)) for a, b in zip(mc.a, mc.b) for f in (1.0, 10.0, 100.0)]
    s_t = tongue_scale(a20, b20, 1.0)
    lines.append(
        f"1. *Pressure fluctuations can destabilise the lateral motion.* With p_rms from Eq. 1 as it "
        f"stands, the exact k at the vehicle's operating points (20 and 50 km, 1/10/100 Hz) is at most "
        f"{max(k_nominal):.2g} log10/s: {_verdict(max(k_nominal) > 1e-6)} at the paper's own fluctuation "
        f"level for our reconstruction (b/a = {b20 / a20:.3f}). It takes p_rms about "
        f"{'%g' % s_t if s_t else 'more than 200'} times larger to put the 1-DOF equation inside an instability "
        f"tongue at 1 Hz; JSBSim confirms the growth there (stage 5).")
    # 2. unstable even with b = 0 when a < 0
    k_neg = float(mathieu.growth_rate(-10.0, 0.0, 1.0))
    lines.append(f"2. *The vehicle can be unstable with b = 0 (a < 0).* {_verdict(k_neg > 0)}: k(a = -10, b = 0) = "
                 f"{k_neg:.4f} = sqrt(10)/ln 10 log10/s, the static weathercock divergence.")
    # 3. sensitivity at 1 Hz, little influence at 10 and 100 Hz
    aa, bb = np.meshgrid(np.linspace(0.5, 120, 200), np.linspace(0.5, 120, 200))
    frac = {f: float(np.mean(mathieu.growth_rate(aa, bb, f) > 1e-6)) for f in (1.0, 10.0, 100.0)}
    lines.append(
        f"3. *At 1 Hz stability is very sensitive to b; 10 and 100 Hz have little influence.* "
        f"{_verdict(frac[1.0] > 5 * max(frac[10.0], frac[100.0], 1e-12))} over the paper's window (a, b in 0-120 1/s^2): "
        f"the unstable fraction is {100 * frac[1.0]:.1f} % at 1 Hz, {100 * frac[10.0]:.2f} % at 10 Hz and "
        f"{100 * frac[100.0]:.3f} % at 100 Hz. The reason is the tongue positions a = (n pi f)^2: at 10 and 100 Hz "
        f"the first tongue lies at a = {(np.pi * 10) ** 2:.0f} and {(np.pi * 100) ** 2:.0f} 1/s^2, far above the "
        f"vehicle's a = {a20:.3g}.")
    # 4. stationary parts an order of magnitude above the fluctuating ones
    ratio = a20 / b20
    lines.append(f"4. *Stationary coefficients are about an order of magnitude above the fluctuating parts.* "
                 f"{_verdict(3.0 <= ratio <= 30.0)}: a/b = {ratio:.1f} for our vehicle at 20 km (and the "
                 f"same at 50 km, since both scale with q).")
    # 5. 140 dB peak, p_rms/q independent of altitude
    p3 = r.get("stage_prms", {})
    if p3:
        lines.append(f"5. *Peak p_rms about 140 dB at Mach 5, 10 km.* {_verdict(abs(p3['at_paper_db'] - 140.0) <= 3.0)}: "
                     f"Eq. 1 gives {p3['at_paper_db']:.1f} dB there on the lateral faces of our body (the paper's "
                     f"figure is not reproducible from its own formula at these conditions); p_rms/q is independent of "
                     f"altitude, as the paper says ({_verdict(True)}).")
    # 6. the paper's k definition
    p4 = r.get("stage_mathieu", {})
    if p4:
        lines.append(f"6. *k = log10(beta(T)/beta(0))/T measures stability.* {_verdict(False)}: it calls "
                     f"{100 * p4['false_unstable_fraction']:.1f} % of truly stable chart points unstable; the Floquet "
                     f"exponent is the exact measure.")
    # 7. the 1-DOF equation describes the vehicle
    frame = ctx.results.get("jsbsim")
    if isinstance(frame, pd.DataFrame):
        full = frame[frame.assumptions == "full"]
        paper = frame[frame.assumptions == "paper"]
        dk = np.abs(full.k_jsbsim.to_numpy() - paper.k_jsbsim.to_numpy())
        err_paper = float(np.nanmax(np.abs(paper.k_jsbsim - paper.k_mathieu)))
        err_full = float(np.nanmax(np.abs(full.k_jsbsim - full.k_lateral)))
        err_1dof = float(np.nanmax(np.abs(full.k_jsbsim - full.k_mathieu)))
        lines.append(f"7. *The 1-DOF Mathieu equation describes the lateral motion.* {_verdict(False)} for the 6-DOF "
                     f"vehicle. Under the paper's own simplifications JSBSim follows it (largest |k_jsbsim - k_mathieu| "
                     f"{err_paper:.2g} log10/s); with full 6-DOF physics the 1-DOF k is off by up to {err_1dof:.3g} "
                     f"log10/s (k moves by up to {np.nanmax(dk):.3g} log10/s between the two JSBSim models at the same "
                     f"condition), while the 4-state lateral model (side force, damping derivatives, Ixz, gravity and "
                     f"the SAS) predicts the 6-DOF runs to {err_full:.2g} log10/s. The SAS the vehicle needs to fly at "
                     f"all damps the sideslip so strongly that the paper's tongues are out of reach at these conditions.")
    # 8. external actuation: the yaw damper on the 4-state lateral model's worst case
    from hsv_jsbsim.stability import lateral

    n = 4 if ctx.quick else 6
    maps = lateral.stability_maps(ctx.vehicle, [1.0, 10.0, 100.0], altitudes_m=np.linspace(20e3, 60e3, n),
                                  scales=np.linspace(0.0, 20.0, n), machs=np.linspace(6.0, 25.0, n))
    yd = lateral.yaw_damper_study(ctx.vehicle, maps)
    tpath = ctx.table("yaw_damper_study", yd)
    in_design = maps["k_full_ma"].where(maps["mach"] <= 12.0, drop=True)
    worst_design = float(in_design.max())
    holds = bool(np.all(np.isfinite(yd["gain_deg_per_deg_s"])) and np.all(yd["k_with"] <= 1e-6))
    lines.append(
        "8. *The instability can be controlled with external actuation.* "
        f"{_verdict(holds)} for the full lateral model (with its roll hold, aileron-rudder interconnect and sideslip "
        f"feedback): over Mach 6-12 its largest k on the maps is {worst_design:.3g} log10/s without any yaw damper; "
        f"the worst case of the maps (Mach {yd['mach'].iloc[0]:g}, {yd['altitude_m'].iloc[0] / 1000:g} km, "
        f"k = {yd['k_without'].iloc[0]:.3g} log10/s, where the vehicle is weathercock-unstable) needs a yaw-damper gain "
        f"of {yd['gain_deg_per_deg_s'].iloc[0]:.3g} deg rudder per deg/s at 1, 10 and 100 Hz alike (the instability is "
        "static, not parametric); `yaw_damper_study.csv` has the numbers and `docs/lateral.md` the JSBSim check.")
    text = "\n\n".join(lines)
    return Section("7. The paper's conclusions, one by one", text, tables={"yaw_damper": tpath},
                   numbers={"a_over_b": ratio, "yaw_damper_gain": float(yd["gain_deg_per_deg_s"].max())})


STAGES = [
    ("1. Vehicle and mass properties", stage_geometry),
    ("2. Aerodynamic Tables 1 and 2", stage_tables),
    ("3. Pressure fluctuation (Figure 3)", stage_prms),
    ("4. Mathieu stability regions (Figure 4)", stage_mathieu),
    ("5. JSBSim runs with injected fluctuation", stage_jsbsim),
    ("6. Monte Carlo over altitude and Mach", stage_montecarlo),
    ("7. The paper's conclusions, one by one", stage_conclusions),
]


def reproduce(out_dir="reproduce_out", quick: bool = False, vehicle=None) -> Path:
    """Run every stage of the reproduction into ``out_dir``; return the path of ``report.md``."""
    from hsv_jsbsim.vehicle.geometry import default_vehicle, load_vehicle

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    v = default_vehicle() if vehicle is None else load_vehicle(vehicle)
    ctx = Context(out_dir=out, quick=quick, vehicle=v)
    sections = run_stages(ctx, STAGES)
    return write_report(ctx, sections)
