"""The mechanism map of the lateral model over Mach x altitude (physics in
:func:`hsv_jsbsim.stability.lateral.mechanism_map`).

:func:`mechanism_figure` draws each (Mach, altitude) cell in the colour of its mechanism
(:data:`COLOURS`, a categorical map with a legend naming each mechanism present), hatches the
cells where no vertical trim exists (the model is at the untrimmed alpha there) and writes the
unforced k [log10/s] in each cell.  :func:`save_mechanism_figure` writes it to a PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import save_figure
from hsv_jsbsim.stability.mechanism import MECHANISMS

#: One colour per mechanism (:data:`hsv_jsbsim.stability.mechanism.MECHANISMS`).
COLOURS = {
    "stable": "#d9ead3",
    "static_divergence": "#c44e52",
    "dynamic_instability": "#dd8452",
    "parametric_resonance": "#4c72b0",
    "control_saturation": "#8172b3",
    "departure": "#404040",
}


def _edges(x):
    x = np.asarray(x, dtype=float)
    if x.size == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.r_[x[0] - (mid[0] - x[0]), mid, x[-1] + (x[-1] - mid[-1])]


def mechanism_figure(ds):
    """Matplotlib figure of a :func:`~hsv_jsbsim.stability.lateral.mechanism_map` Dataset."""
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    names = list(ds.attrs.get("mechanisms", MECHANISMS))
    if list(names) != list(MECHANISMS):
        raise InputError(f"the map's mechanisms {names} are not {list(MECHANISMS)}")
    code = np.asarray(ds["mechanism_code"].values, dtype=int)
    cmap = mcolors.ListedColormap([COLOURS[n] for n in MECHANISMS])
    norm = mcolors.BoundaryNorm(np.arange(len(MECHANISMS) + 1) - 0.5, len(MECHANISMS))
    ms = np.asarray(ds["mach"].values, dtype=float)
    hs_km = np.asarray(ds["altitude"].values, dtype=float) / 1000.0
    fig, ax = plt.subplots(figsize=(9.0, 6.0), constrained_layout=True)
    ax.pcolormesh(_edges(ms), _edges(hs_km), code.T, cmap=cmap, norm=norm, edgecolors="white", linewidth=0.5)
    trimmed = np.asarray(ds["trimmed"].values, dtype=bool)
    k0 = np.asarray(ds["k_unforced"].values, dtype=float)
    me, he = _edges(ms), _edges(hs_km)
    for i in range(ms.size):
        for j in range(hs_km.size):
            if bool(ds.attrs.get("trim", 1)) and not trimmed[i, j]:
                ax.add_patch(
                    plt.Rectangle(
                        (me[i], he[j]),
                        me[i + 1] - me[i],
                        he[j + 1] - he[j],
                        fill=False,
                        hatch="//",
                        edgecolor="#7f7f7f",
                        linewidth=0,
                    )
                )
            ax.text(ms[i], hs_km[j], f"{k0[i, j]:+.2f}", ha="center", va="center", fontsize=7)
    present = [n for c, n in enumerate(MECHANISMS) if np.any(code == c)]
    handles = [Patch(facecolor=COLOURS[n], edgecolor="#7f7f7f", label=n.replace("_", " ")) for n in present]
    if bool(ds.attrs.get("trim", 1)) and not trimmed.all():
        handles.append(
            Patch(
                facecolor="white",
                edgecolor="#7f7f7f",
                hatch="//",
                label=f"no vertical trim: alpha {ds.attrs.get('alpha_untrimmed_deg', 0.0):g} deg, elevator 0",
            )
        )
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=9)
    ax.set_xlabel("Mach")
    ax.set_ylabel("altitude [km]")
    f = float(ds.attrs.get("freq_hz", float("nan")))
    forcing = (
        f"with the fluctuation at {f:g} Hz, scale {float(ds.attrs.get('scale', 1.0)):g}"
        if np.isfinite(f)
        else "unforced (no fluctuation)"
    )
    trim = (
        "at the tables' vertical trim"
        if ds.attrs.get("trim", 1)
        else f"at alpha {ds.attrs.get('alpha_untrimmed_deg', 0.0):g} deg"
    )
    sas = "scheduled LQR lateral SAS" if ds.attrs.get("lqr_schedule", 0) else "the vehicle's fixed-gain lateral SAS"
    if not ds.attrs.get("roll_hold", 1) and not ds.attrs.get("lqr_schedule", 0):
        sas = "no roll hold"
    sat = (
        f"; control saturation: a surface at its stop after {float(ds.attrs['saturation_beta0_deg']):g} deg of sideslip"
        if "saturation_beta0_deg" in ds.attrs
        else ""
    )
    ax.set_title(
        f"{ds.attrs.get('vehicle', '')}: mechanism of the 4-state lateral model, {sas}\n{forcing}, {trim}{sat}\n"
        "numbers: unforced k [log10/s] (largest Re of the eigenvalues / ln 10)",
        fontsize=10,
        loc="left",
    )
    return fig


def save_mechanism_figure(ds, path) -> Path:
    """Write :func:`mechanism_figure` of ``ds`` to ``path`` (.png, .pdf, .svg); return the path."""
    import matplotlib.pyplot as plt

    p = Path(path)
    fig = mechanism_figure(ds)
    try:
        save_figure(fig, p, dpi=150)
    finally:
        plt.close(fig)
    return p
