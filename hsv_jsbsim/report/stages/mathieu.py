"""Stage 4: Figure 4 with exact transition curves and the vehicle's operating points; the
paper's k beside the Floquet k."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hsv_jsbsim.io.files import save_figure
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.plots.mathieu import stability_figure
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.analyses import paper_k_false_unstable_fraction
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.verdicts import threshold
from hsv_jsbsim.stability import mathieu

TITLE = "4. Mathieu stability regions (Figure 4)"


def _operating_points(points, freqs) -> list[tuple]:
    """One row per operating point (label, a, b) and frequency: the Floquet and the paper's k,
    inside a tongue or not, the tongue number sqrt(a)/(pi f) and the onset scale."""
    kn = threshold("k_neutral")
    rows = []
    for label, a, b in points:
        for f in freqs:
            k = float(mathieu.growth_rate(a, b, f))
            onset = mathieu.onset_scale(a, b, f, k_neutral=kn, scale_max=threshold("onset_scale_max")).scale
            rows.append(
                (
                    label,
                    a,
                    b,
                    f,
                    k,
                    float(mathieu.growth_rate(a, b, f, method="paper")),
                    bool(k > kn),
                    float(np.sqrt(a) / (np.pi * f)) if a > 0 else float("nan"),
                    float(onset),
                )
            )
    return rows


def stage_mathieu(ctx: Context) -> Section:
    """Stage 4: Figure 4 with exact transition curves and the vehicle's operating points; the
    paper's k beside the Floquet k."""
    import matplotlib.pyplot as plt

    paper = paper_numbers()
    freqs = paper.figure4_freqs_hz
    mc = fluctuation.mathieu_coefficients(ctx.vehicle, paper.mach, np.array(paper.altitudes_m), 0.0)
    points = [(f"{h / 1000:g} km", float(a), float(b)) for h, a, b in zip(paper.altitudes_m, mc.a, mc.b, strict=True)]
    n = 120 if ctx.quick else 400
    # steps: the chart's panels, then the operating points, then the paper's k over a chart
    n_steps = 2 * len(freqs) + 2
    with ctx.steps("4. Mathieu charts", n_steps, "step") as update:
        fig, _charts = stability_figure(freqs, n=n, points=points, progress=update)
        path = ctx.figure_path("figure4_mathieu")
        try:
            save_figure(fig, path, dpi=110)
        finally:
            plt.close(fig)
        rows = _operating_points(points, freqs)
        update(n_steps - 1, n_steps)
        # the paper's definition over a chart: how often does it call a truly stable point unstable?
        m = 80 if ctx.quick else 200
        false_unstable = paper_k_false_unstable_fraction(m, 1.0)
        update(n_steps, n_steps)
    kn = threshold("k_neutral")
    frame = pd.DataFrame(
        rows,
        columns=[
            "point",
            "a_per_s2",
            "b_per_s2",
            "freq_hz",
            "k_floquet_log10_s",
            "k_paper_log10_s",
            "inside_tongue",
            "tongue_number",
            "onset_scale",
        ],
    )
    inside = frame[frame["inside_tongue"]]
    inside_words = (
        "none of them"
        if inside.empty
        else ", ".join(f"{r.point} at {r.freq_hz:g} Hz (k = {r.k_floquet_log10_s:.3g})" for r in inside.itertuples())
    )
    onsets = frame["onset_scale"].to_numpy(dtype=float)
    onset_words = (
        f"the smallest is {np.nanmin(onsets):.4g}"
        if np.isfinite(onsets).any()
        else f"none is found up to {threshold('onset_scale_max'):g}"
    )
    tpath = ctx.table("figure4_operating_points", frame)
    text = f"""
The exact Floquet growth rate k [log10/s] of beta'' = -[a + b sin(2 pi f t)] beta as colour, with
the exact transition curves (Hill matrices) over it, at {", ".join(f"{f:g}" for f in freqs[:-1])} and
{freqs[-1]:g} Hz, each with an enlarged
panel; the default vehicle's operating points (a, b) at 20 and 50 km, Mach 10, are marked.

{markdown_table(frame, "{:.4g}")}

The columns: k_floquet_log10_s, the exact Floquet k; inside_tongue, whether it exceeds the neutral
band of {kn:g} log10/s; tongue_number, sqrt(a)/(pi f) (tongue n is centred where it equals n, so a
value between two integers lies between tongues n and n + 1 at b = 0); onset_scale, the smallest
p_rms scale that makes the point unstable (bisection on the exact Floquet k). Inside a tongue at the
paper's fluctuation level: {inside_words}. Of the onset scales, {onset_words}.

The paper's k = log10(beta(T)/beta(0))/T is ill-defined because beta crosses zero: on a {m} x {m}
chart at 1 Hz over its window, {100 * false_unstable:.1f} % of the truly stable points
(Floquet k = 0) come out with the paper's k > 0.
"""
    numbers = {f"k_{r[0]}_{r[3]:g}": r[4] for r in rows}
    numbers["false_unstable_fraction"] = false_unstable
    return Section(TITLE, text, figures=[path], tables={"operating_points": tpath}, numbers=numbers)
