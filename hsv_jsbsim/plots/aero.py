"""Figures of the aerodynamics and pressure-fluctuation results (matplotlib, drawing only).

:func:`figure3` draws Wei & Huang's Figure 3, p_rms against the freestream dynamic pressure on
the lateral surfaces ABD and ACD for several Mach numbers (lines) over several altitudes
(markers), and a third panel with the sound pressure level over the flight envelope and its peak
beside the paper's.  The numbers it draws are computed by
:func:`hsv_jsbsim.report.analyses.figure3_data`.
"""

from __future__ import annotations

from hsv_jsbsim.plots.layout import colorbar_beside, grid_margins

__all__ = ["figure3"]


def figure3(data, vehicle_name: str):
    """Wei & Huang's Figure 3 plus the SPL envelope panel, drawn from ``data`` (a
    :class:`hsv_jsbsim.report.analyses.Figure3Data`: the p_rms curves, the envelope, our SPL at
    the paper's peak point and the paper's peak); returns the matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    curves, env, at_paper = data.curves, data.envelope, data.at_paper_db
    surfaces = curves.surfaces
    alpha_deg, beta_deg = data.alpha_deg, data.beta_deg

    # the p_rms panels side by side, the envelope below at full width: at a page's text width the
    # legends stay readable (a single row of three panels shrinks them)
    n = len(surfaces)
    # a fixed layout (hsv_jsbsim.plots.layout); the envelope's colour bar in the right margin
    fig = plt.figure(figsize=(10.0, 9.5), layout="none")
    margins = grid_margins(fig, left=0.8, right=1.25, bottom=0.5, top=0.7, wspace=0.95, hspace=0.85, ncols=n, nrows=2)
    grid = fig.add_gridspec(2, n, height_ratios=(1.0, 0.9), **margins)
    axes = [fig.add_subplot(grid[0, i]) for i in range(n)] + [fig.add_subplot(grid[1, :])]
    markers = "osd^v<>ph*"
    for ax, s, p in zip(axes[:n], surfaces, curves.prms_Pa, strict=True):
        for i, mval in enumerate(curves.mach):
            ax.plot(curves.qbar_Pa[i] / 1e3, p[i], "-", color=f"C{i}", label=f"M = {mval:g}")
            for j in range(len(curves.altitude_m)):
                ax.plot(curves.qbar_Pa[i, j] / 1e3, p[i, j], markers[j % len(markers)], color=f"C{i}", mfc="none", ms=5)
        for j, h in enumerate(curves.altitude_m):
            ax.plot([], [], markers[j % len(markers)], color="k", mfc="none", label=f"{h / 1e3:g} km")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"freestream $\bar q$ [kPa]")
        ax.set_ylabel(r"$p_{rms}$ [Pa]")
        ax.set_title(
            f"({'abcdefgh'[list(surfaces).index(s)]}) plane {s}, alpha {alpha_deg:g}, beta {beta_deg:g} deg",
            fontsize=10,
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8.5, ncol=2)
    ax = axes[-1]
    cs = ax.contourf(env.mach, env.altitude_m / 1e3, env.spl_db.T, levels=20, cmap="viridis")
    colorbar_beside(fig, cs, ax, pad=0.45, label="peak SPL on " + "/".join(surfaces) + " [dB re 20 uPa]")
    ax.plot(
        env.peak_mach,
        env.peak_altitude_m / 1e3,
        "r*",
        ms=14,
        clip_on=False,
        zorder=5,
        label=f"ours: {env.peak_db:.1f} dB (M {env.peak_mach:g}, {env.peak_altitude_m / 1e3:g} km, {env.peak_surface})",
    )
    ax.plot(
        data.paper_peak_mach,
        data.paper_peak_altitude_m / 1e3,
        "wo",
        mec="k",
        ms=9,
        clip_on=False,
        zorder=5,
        label=f"paper: about {data.paper_peak_db:g} dB (M {data.paper_peak_mach:g}, "
        f"{data.paper_peak_altitude_m / 1e3:g} km); ours there {at_paper:.1f} dB",
    )
    ax.set_xlabel("Mach number")
    ax.set_ylabel("altitude [km]")
    ax.set_title(f"({'abcdefgh'[len(surfaces)]}) SPL over the envelope")
    ax.legend(fontsize=9, loc="upper right", framealpha=0.9)
    fig.suptitle(f"{vehicle_name}: p_rms = 0.003 rho_e V_e^2 / (1 + 0.13 M_e^2) (Wei & Huang Eq. 1)", fontsize=11)
    return fig
