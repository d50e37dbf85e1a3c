"""Stage 3: the paper's Figure 3 and its 140 dB peak against ours."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hsv_jsbsim.io.files import save_figure
from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.plots.aero import figure3
from hsv_jsbsim.prms.levels import spl_by_wall_model
from hsv_jsbsim.report.analyses import altitude_spread, figure3_data, prms_table
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.verdicts import threshold

TITLE = "3. Pressure fluctuation (Figure 3)"
#: Wall temperatures [K] at which Laganelli's F is also evaluated for the SPL table (a cold,
#: a warm and a hot wall of a hypersonic glider's skin).
WALL_TEMPERATURES_K = (300.0, 1000.0, 1500.0)


def stage_prms(ctx: Context) -> Section:
    """Stage 3: the paper's Figure 3 and its peak SPL against ours."""
    import matplotlib.pyplot as plt

    paper = paper_numbers()
    kwargs = {}
    if ctx.quick:
        kwargs = dict(envelope_mach=np.arange(5.0, 25.1, 2.5), envelope_altitude_m=np.arange(10e3, 60.1e3, 5e3))
    data = figure3_data(ctx.vehicle, paper, surfaces=paper.figure3_surfaces, **kwargs)
    env, at_paper = data.envelope, data.at_paper_db
    fig = figure3(data, ctx.vehicle.name)
    path = ctx.figure_path("figure3_prms")
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    frame = prms_table(data.curves)
    tpath = ctx.table("figure3_prms", frame)
    spread = altitude_spread(frame)
    tol = threshold("altitude_spread_max")
    walls = spl_by_wall_model(
        ctx.vehicle,
        paper.peak_mach,
        paper.peak_altitude_m,
        surfaces=paper.figure3_surfaces,
        wall_temperatures_K=WALL_TEMPERATURES_K,
    )
    wall_frame = pd.DataFrame(
        {
            "wall model of Laganelli's F": list(walls),
            "SPL_dB": list(walls.values()),
            "minus_paper_dB": [x - paper.peak_spl_db for x in walls.values()],
        }
    )
    wpath = ctx.table("spl_by_wall_model", wall_frame)
    text = f"""
p_rms from the paper's Eq. 1 on the two lateral faces {" and ".join(paper.figure3_surfaces)} at alpha 0, beta 0, against
freestream dynamic pressure, for several Mach numbers and altitudes. The largest relative spread
of p_rms/q over altitude at fixed Mach and surface is {spread:.1e}, {"within" if spread <= tol else "beyond"}
the threshold {tol:g} for "independent of altitude" (the paper's observation; conclusion 5). Peak sound
pressure level over the envelope: ours {env.peak_db:.1f} dB at Mach {env.peak_mach:g},
{env.peak_altitude_m / 1000:g} km ({env.peak_surface}); at the paper's point (Mach {paper.peak_mach:g},
{paper.peak_altitude_m / 1000:g} km) ours is {at_paper:.1f} dB against the paper's about {paper.peak_spl_db:g} dB.

Eq. 1 as printed takes the wall at the edge temperature (Tw/Te = 1). Laganelli's F depends on the
wall temperature; at the same point, under other readings of it (the recovery-temperature,
adiabatic wall; given wall temperatures), the lateral faces' level is:

{markdown_table(wall_frame, floatfmt="{:.1f}")}
"""
    return Section(
        TITLE,
        text,
        figures=[path],
        tables={"figure3": tpath, "spl_by_wall_model": wpath},
        numbers={
            "peak_db": env.peak_db,
            "at_paper_db": at_paper,
            "altitude_spread": float(spread),
            "spl_by_wall_model_db": walls,
        },
    )
