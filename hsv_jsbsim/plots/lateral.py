"""Figures and tables of the lateral model's stability maps (physics in :mod:`hsv_jsbsim.stability.lateral`).

:func:`maps_figure` draws, for one forcing frequency, the two maps of
:func:`hsv_jsbsim.stability.lateral.stability_maps` (altitude x p_rms scale at one Mach; Mach x altitude at
one scale) in three columns: k of the full 4-state lateral model, k of the paper's 1-DOF
Mathieu equation (log10/s, each panel its own colour scale centred on k = 0), and where they disagree on
stable/unstable. :func:`save_maps_figures` writes one PNG per frequency of maps computed by
:func:`hsv_jsbsim.stability.lateral.stability_maps` (``hsv lateral chart`` also writes their
CSV table and NetCDF Dataset).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import make_output_dir, save_figure
from hsv_jsbsim.plots.layout import colorbar_beside, panel_grid
from hsv_jsbsim.stability import lateral

#: Disagreement classes (value, label, colour) of the third column.
CLASSES = (
    (0, "both stable", "#f2f2f2"),
    (1, "both unstable", "#9e9e9e"),
    (2, "only the paper's 1-DOF unstable", "#4c72b0"),
    (3, "only the full model unstable", "#c44e52"),
)


def _classes(k_full, k_paper, eps):
    uf = np.asarray(k_full) > eps
    up = np.asarray(k_paper) > eps
    return np.where(uf & up, 1, np.where(up & ~uf, 2, np.where(uf & ~up, 3, 0)))


def maps_figure(ds, freq_hz):
    """Matplotlib figure of both maps at ``freq_hz`` (a value of ``ds.freq``)."""
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt

    if not np.any(np.isclose(ds["freq"].values, freq_hz)):
        raise InputError(f"freq_hz {freq_hz!r} is not in the maps' frequencies {ds['freq'].values.tolist()}")
    sub = ds.sel(freq=freq_hz, method="nearest")
    eps = float(ds.attrs.get("k_neutral_log10_per_s", lateral.K_NEUTRAL))
    # a fixed layout (hsv_jsbsim.plots.layout): the colour bars of the first two columns sit in
    # the gaps after them
    fig, axes = panel_grid(2, 3, (15, 8.5), left=0.65, right=0.15, bottom=0.55, top=0.8, wspace=1.75, hspace=0.9)
    cmap_cls = mcolors.ListedColormap([c for _, _, c in CLASSES])
    norm_cls = mcolors.BoundaryNorm(np.arange(-0.5, len(CLASSES) + 0.5), len(CLASSES))
    rows = (
        (
            "as",
            sub["scale"].values,
            sub["altitude"].values / 1000.0,
            "p_rms scale factor",
            "altitude [km]",
            f"Mach {ds.attrs['mach_altitude_scale_map_mach']:g}",
        ),
        (
            "ma",
            sub["altitude"].values / 1000.0,
            sub["mach"].values,
            "altitude [km]",
            "Mach",
            f"p_rms scale {ds.attrs['mach_altitude_map_scale']:g}",
        ),
    )
    for r, (tag, x, y, xl, yl, cond) in enumerate(rows):
        kf = sub[f"k_full_{tag}"].values
        kp = sub[f"k_paper_{tag}"].values
        for c, (k, title) in enumerate(((kf, "full lateral model (4 states, SAS)"), (kp, "paper's 1-DOF Mathieu"))):
            # own colour scale per panel (the paper's tongues are far weaker than the full
            # model's divergence); white is k = 0 in both, the black line the neutral contour
            norm = mcolors.TwoSlopeNorm(
                vmin=min(float(np.nanmin(k)), -1e-3), vcenter=0.0, vmax=max(float(np.nanmax(k)), 1e-3)
            )
            ax = axes[r, c]
            mesh = ax.pcolormesh(x, y, k, cmap="RdBu_r", norm=norm, shading="auto", rasterized=True)
            ax.contour(x, y, k, levels=[eps], colors="k", linewidths=0.8)
            ax.set_title(f"k, {title}\n{cond}, {freq_hz:g} Hz", fontsize=9)
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
            colorbar_beside(fig, mesh, ax, label="k [log10/s]")
        ax = axes[r, 2]
        cls = _classes(kf, kp, eps)
        ax.pcolormesh(x, y, cls, cmap=cmap_cls, norm=norm_cls, shading="auto", rasterized=True)
        frac = float(sub[f"disagree_{tag}"].mean())  # computed with the maps (stability.lateral)
        ax.set_title(
            f"disagreement on stable/unstable: {100 * frac:.0f} % of the map\n{cond}, {freq_hz:g} Hz", fontsize=9
        )
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for _, _, c in CLASSES]
    axes[0, 2].legend(handles, [lab for _, lab, _ in CLASSES], loc="upper right", fontsize=7, framealpha=0.9)
    sas = (
        f"roll hold {'on' if ds.attrs['roll_hold'] else 'off'} (kphi {ds.attrs['roll_hold_kphi_deg_per_deg']:g}, "
        f"kp {ds.attrs['roll_hold_kp_deg_per_deg_s']:g}), yaw damper "
        + (f"kr {ds.attrs['yaw_damper_kr_deg_per_deg_s']:g}" if ds.attrs["yaw_damper"] else "off")
    )
    if ds.attrs.get("lqr_schedule", 0):
        extra = [f"yaw damper +kr {ds.attrs['yaw_damper_kr_deg_per_deg_s']:g}"] if ds.attrs["yaw_damper"] else []
        if ds.attrs["roll_hold"]:
            extra.insert(0, "roll hold")
        sas = "scheduled LQR lateral SAS" + (" + " + ", ".join(extra) if extra else "")
    fig.suptitle(
        f"{ds.attrs['vehicle']}: lateral stability at {freq_hz:g} Hz, alpha {ds.attrs['alpha_deg']:g} deg; {sas}",
        fontsize=11,
    )
    return fig


def save_maps_figures(out_dir, ds, progress=None):
    """Write ``lateral_maps_<f>Hz.png`` per frequency of the maps ``ds`` (from
    :func:`lateral.stability_maps`) into ``out_dir`` (created); returns the paths.
    ``progress(done, total)`` is called after each figure (about a second each)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a directory")
    make_output_dir(out)
    paths = []
    freqs = ds["freq"].values
    for i, f in enumerate(freqs):
        fig = maps_figure(ds, float(f))
        p = out / f"lateral_maps_{float(f):g}Hz.png"
        try:
            save_figure(fig, p, dpi=130)
        finally:
            plt.close(fig)
        paths.append(p)
        if progress is not None:
            progress(i + 1, len(freqs))
    return paths
