"""Stage 2: the paper's Tables 1 and 2 beside ours; L_beta, N_beta per degree."""

from __future__ import annotations

import numpy as np

from hsv_jsbsim.aero.database import paper_rows, table
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.units import RAD_PER_DEG

TITLE = "2. Aerodynamic Tables 1 and 2"


def stage_tables(ctx: Context) -> Section:
    """Stage 2: the paper's Tables 1 and 2 beside ours; L_beta, N_beta per degree."""
    paper = paper_numbers()
    altitudes, mach = paper.altitudes_m, paper.mach
    beta = np.arange(-5.0, 5.0 + 1e-9, 1.0)
    parts, numbers, tables = [], {}, {}
    mc = fluctuation.mathieu_coefficients(ctx.vehicle, mach, np.array(altitudes), paper.alpha_deg)
    paper_ref = {r["altitude_m"]: r for r in fluctuation.paper_mathieu_reference()}
    rad = RAD_PER_DEG
    for i, alt in enumerate(altitudes):
        ours = table(ctx.vehicle, mach, alt, paper.alpha_deg, beta)
        theirs = paper_rows(ctx.vehicle.name, mach, alt, paper.alpha_deg, beta)
        side = ours.copy()
        for col in ("Cx", "Cy", "Cz", "Cl", "Cm", "Cn", "L_Nm", "N_Nm"):
            side[f"paper_{col}"] = [np.nan if r is None else float(r[col]) for r in theirs]
        name = f"table{i + 1}_{alt / 1000:g}km"
        tables[name] = ctx.table(name, side)
        show = side[
            [
                "beta_deg",
                "Cy",
                "paper_Cy",
                "Cl",
                "paper_Cl",
                "Cn",
                "paper_Cn",
                "L_Nm",
                "paper_L_Nm",
                "N_Nm",
                "paper_N_Nm",
            ]
        ]
        parts.append(
            f"**Table {i + 1}: {alt / 1000:g} km, Mach {mach:g}, alpha {paper.alpha_deg:g}** (ours and the "
            f"paper's, JSBSim signs; `{name}.csv` has every column)\n\n" + markdown_table(show, "{:.4g}")
        )
        ref = paper_ref[float(alt)]
        numbers[f"N_beta_deg_{alt:g}"] = float(mc.N_beta0[i] * rad)
        numbers[f"L_beta_deg_{alt:g}"] = float(mc.L_beta0[i] * rad)
        n_pct = 100.0 * (mc.N_beta0[i] * rad / ref["N_beta_Nm_per_deg"] - 1.0)
        l_pct = 100.0 * (mc.L_beta0[i] * rad / ref["L_beta_Nm_per_deg"] - 1.0)
        numbers[f"N_beta_error_pct_{alt:g}"] = float(n_pct)
        numbers[f"L_beta_error_pct_{alt:g}"] = float(l_pct)
        parts.append(
            f"At {alt / 1000:g} km: N_beta = {mc.N_beta0[i] * rad:.2f} N m/deg (paper {ref['N_beta_Nm_per_deg']:.2f}, "
            f"{n_pct:+.1f} %), L_beta = {mc.L_beta0[i] * rad:.2f} N m/deg (paper {ref['L_beta_Nm_per_deg']:.2f}, "
            f"{l_pct:+.1f} %); "
            f"a = {mc.a[i]:.4g} 1/s^2 (paper's N_beta/I_z: {ref['a_per_s2']:.4g}), b = {mc.b[i]:.4g} 1/s^2, "
            f"natural frequency sqrt(a)/2pi = {mc.natural_frequency_hz[i]:.3f} Hz."
        )
    q = mc.qbar_Pa
    r20, r50 = paper_ref[altitudes[0]], paper_ref[altitudes[1]]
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

**Signs.** The paper's Table 1 has C_n < 0 for beta > 0 yet its text uses
N_beta = +{paper.N_beta_Nm_per_deg[0]:g} N m/deg
(stable); its Cy, Cl, Cn, L, N change sign with beta opposite to JSBSim's convention, so each paper
row above is its row at -beta. Our coefficient magnitudes differ from the paper's mostly through
the reference values (the paper's Table 1 implies S l of about 6.5-7.1 m^3; ours S_ref b_ref =
{ctx.vehicle.s_ref_m2 * ctx.vehicle.b_ref_m:.3f} m^3): compare the dimensional L and N columns.
""")
    return Section(TITLE, "\n\n".join(parts), tables=tables, numbers=numbers)
