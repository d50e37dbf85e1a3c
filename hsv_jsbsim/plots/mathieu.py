"""Plots for the Mathieu stability toolkit (physics in :mod:`hsv_jsbsim.stability.mathieu`).

:func:`stability_figure` redraws the paper's Figure 4 ("Stability region of Eq. (Mathieu)" at
1, 10 and 100 Hz, each with an enlarged panel): the exact Floquet growth rate k [log10/s] as
colour, the exact transition curves a = (w^2/4) a_n(q), (w^2/4) b_n(q) over it, and optional
operating points (label, a, b) such as the default vehicle's at 20 and 50 km.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_output, make_output_dir, save_figure
from hsv_jsbsim.plots.layout import colorbar_beside, panel_grid
from hsv_jsbsim.stability import mathieu

#: main-panel window of the paper's Figure 4 [1/s^2]
A_RANGE = (-10.0, 120.0)
B_RANGE = (0.0, 120.0)
#: Forcing frequencies [Hz] a chart takes (its windows are in 1/s^2: beyond 1 MHz a panel of the
#: paper's window is a point of the canonical plane, and the zoom window underflows).
FREQ_RANGE_HZ = (1e-6, 1e6)
#: Most grid points per axis of a panel (400 is the paper's figure; 2000^2 points take seconds).
MAX_N = 2000


def default_zoom(freq_hz):
    """Enlarged-panel window ((a_min, a_max), (b_min, b_max)) [1/s^2] for a forcing frequency.

    Near the first tongue (a = pi^2 f^2, half width ~ b/2) when it lies in the main window, else
    near a = 0, where the a_0 curve (a ~ -b^2 / (2 w^2) for small q) bends the a < 0 boundary.
    """
    a1 = (np.pi * freq_hz) ** 2
    if a1 < 0.5 * A_RANGE[1]:
        return (-0.2 * a1 - 1.0, 2.0 * a1), (0.0, a1)
    w = 2.0 * np.pi * freq_hz
    da = max(B_RANGE[1] ** 2 / (2.0 * w * w), 0.05)
    return (-3.0 * da, 1.5 * da), B_RANGE


def _panel(ax, chart, curves, points, title):
    import matplotlib.colors as mcolors

    k = chart.values
    kmax = max(float(np.nanmax(k)), 1e-6)
    kmin = float(np.nanmin(k))
    # undamped: k >= 0, white where stable (k = 0); a decay slower than the colour scale's floor
    # (1e-6 log10/s, e.g. a damping of 1e-300) is drawn as neutral too (a colour bar spanning a
    # subnormal range cannot be drawn)
    if kmin >= -1e-6:
        norm, cmap = mcolors.Normalize(vmin=0.0, vmax=kmax), "Reds"
    else:  # damped: blue decaying, red growing, white at k = 0
        norm, cmap = mcolors.TwoSlopeNorm(vmin=kmin, vcenter=0.0, vmax=max(kmax, -1e-3 * kmin)), "RdBu_r"
    mesh = ax.pcolormesh(chart["a"], chart["b"], k, cmap=cmap, norm=norm, shading="auto", rasterized=True)
    a_lo, a_hi = float(chart["a"].min()), float(chart["a"].max())
    b_lo, b_hi = float(chart["b"].min()), float(chart["b"].max())
    for name in curves["curve"].values:
        cur = curves.sel(curve=name)
        style = "-" if str(cur["kind"].values) == "a" else "--"
        ax.plot(cur.values, curves["b"].values, style, color="k", lw=0.8)
    for label, pa, pb in points or ():
        if a_lo <= pa <= a_hi and b_lo <= pb <= b_hi:
            # clip_on=False: a point on the panel's edge (b ~ 0) is drawn whole, not halved
            ax.plot([pa], [pb], "o", ms=6, mfc="gold", mec="k", clip_on=False, zorder=5)
            ax.annotate(
                str(label), (pa, pb), textcoords="offset points", xytext=(4, 4), fontsize=9, annotation_clip=False
            )
    ax.set_xlim(a_lo, a_hi)
    ax.set_ylim(b_lo, b_hi)
    ax.set_xlabel("a [1/s$^2$]")
    ax.set_ylabel("b [1/s$^2$]")
    ax.set_title(title, fontsize=10)
    return mesh


def stability_figure(
    freqs_hz=(1.0, 10.0, 100.0),
    damping=0.0,
    n=400,
    zoom=None,
    points=None,
    orders=6,
    a_range=A_RANGE,
    b_range=B_RANGE,
    progress=None,
):
    """The paper's Figure 4 with the exact k: one row per frequency, main and enlarged panels.

    Parameters
    ----------
    freqs_hz : sequence of forcing frequencies [Hz].
    damping : c [1/s] (0 in the paper).
    n : grid points per axis per panel.
    zoom : optional dict freq -> ((a_min, a_max), (b_min, b_max)) for the enlarged panels
        (default :func:`default_zoom`).
    points : optional list of (label, a, b) operating points [1/s^2], marked on every panel.
    orders : transition curves a_0 .. a_orders, b_1 .. b_orders (solid a_n, dashed b_n).
    progress : optional ``callback(done, total)``, called after each panel (``total`` = 2 per
        frequency), e.g. :func:`hsv_jsbsim.io.progress.progress_callback`.

    Returns ``(figure, charts)`` with ``charts`` a dict (freq, "main" | "zoom") -> DataArray.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)

    freqs = [float(f) for f in np.atleast_1d(freqs_hz)]
    if not freqs:
        raise InputError("freqs_hz must name at least one frequency")
    for f in freqs:
        if not FREQ_RANGE_HZ[0] <= f <= FREQ_RANGE_HZ[1]:
            lo, hi = FREQ_RANGE_HZ
            raise InputError(f"freq_hz = {f!r} is outside the range of a stability chart, {lo:g} to {hi:g} Hz")
    if not (np.isfinite(n) and int(n) == n and 8 <= n <= MAX_N):
        raise InputError(f"n must be an integer from 8 to {MAX_N}, got {n!r}")
    if points is not None:
        for p in points:
            if len(p) != 3:
                raise InputError(f"each operating point must be (label, a, b), got {p!r}")
    # a fixed layout (hsv_jsbsim.plots.layout): each panel's colour bar in the gap right of it
    fig, axes = panel_grid(
        len(freqs),
        2,
        (10, 3.6 * len(freqs)),
        left=0.65,
        right=1.05,
        bottom=0.5,
        top=0.72,
        wspace=1.65,
        hspace=0.75,
        squeeze=False,
    )
    charts = {}
    letters = "abcdefghijklmnopqrstuvwxyz"
    for row, f in enumerate(freqs):
        windows = {"main": (a_range, b_range), "zoom": (zoom or {}).get(f, default_zoom(f))}
        for col, (key, (ar, br)) in enumerate(windows.items()):
            a = np.linspace(ar[0], ar[1], int(n))
            b = np.linspace(br[0], br[1], int(n))
            chart = mathieu.stability_chart(a, b, f, damping)
            charts[(f, key)] = chart
            curves = mathieu.transition_curves(f, np.linspace(br[0], br[1], 300), orders)
            label = letters[2 * row + col]
            title = f"({label}) Stability region of {f:g} Hz" if key == "main" else f"({label}) Enlarged, {f:g} Hz"
            mesh = _panel(axes[row, col], chart, curves, points, title)
            colorbar_beside(fig, mesh, axes[row, col], label="k [log$_{10}$/s]")
            if progress is not None:
                progress(2 * row + col + 1, 2 * len(freqs))
    fig.suptitle(
        "Floquet growth rate k of $\\beta'' + c\\beta' + (a + b\\,\\sin 2\\pi f t)\\beta = 0$"
        f" (c = {damping:g} 1/s); lines: transition curves (solid a$_n$, dashed b$_n$)",
        fontsize=10,
    )
    return fig, charts


def save_stability_figure(out_dir, freqs_hz=(1.0, 10.0, 100.0), points=None, **kwargs):
    """Write ``mathieu_stability.png`` and one ``mathieu_chart_<f>hz[_zoom].nc`` per panel into
    ``out_dir`` (created); returns the list of written paths.  ``kwargs`` go to
    :func:`stability_figure` (``progress`` among them)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    fig, charts = stability_figure(freqs_hz, points=points, **kwargs)  # checks its inputs first
    import matplotlib.pyplot as plt

    make_output_dir(out)
    written = [out / "mathieu_stability.png"]
    try:
        save_figure(fig, written[0], dpi=150)
    finally:
        plt.close(fig)
    for (f, key), chart in charts.items():
        path = out / f"mathieu_chart_{f:g}hz{'' if key == 'main' else '_zoom'}.nc"
        with atomic_output(path) as tmp:
            chart.to_netcdf(tmp, engine="netcdf4")
        written.append(path)
    return written
