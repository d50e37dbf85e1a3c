"""Plots of a JSBSim time history (:func:`hsv_jsbsim.jsbsim.simulation.simulate`).

:func:`plot_history` draws beta, the roll and yaw rates p and r, the bank angle phi and the
injected roll and yaw moments against time, one panel each, with the run's k in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import save_figure

__all__ = ["plot_history"]

_NEEDED = ("time_s", "beta_deg", "p_rad_s", "r_rad_s", "phi_deg", "L_injected_Nm", "N_injected_Nm")


def plot_history(df, path=None, title=None):
    """Figure of beta [deg], p and r [rad/s], phi [deg], injected L and N [N m] against time [s].

    ``df``: a time history with the columns of :data:`hsv_jsbsim.jsbsim.simulation.COLUMNS` (at least
    those plotted).  ``path``: write the figure there (.png, .pdf, .svg) and return the path;
    otherwise return the matplotlib Figure.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    missing = [c for c in _NEEDED if c not in df.columns]
    if missing:
        raise InputError(f"time history lacks columns {missing} needed for the plot")
    if len(df) == 0:
        raise InputError("time history is empty: nothing to plot")
    t = df["time_s"].to_numpy()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, constrained_layout=True)
    axes[0].plot(t, df["beta_deg"].to_numpy(), lw=0.8)
    axes[0].set_ylabel("beta [deg]")
    axes[1].plot(t, df["p_rad_s"].to_numpy(), lw=0.8, label="p")
    axes[1].plot(t, df["r_rad_s"].to_numpy(), lw=0.8, label="r")
    axes[1].set_ylabel("rate [rad/s]")
    axes[1].legend(loc="upper left", fontsize="small")
    axes[2].plot(t, df["phi_deg"].to_numpy(), lw=0.8)
    axes[2].set_ylabel("phi [deg]")
    axes[3].plot(t, df["L_injected_Nm"].to_numpy(), lw=0.8, label="L (roll)")
    axes[3].plot(t, df["N_injected_Nm"].to_numpy(), lw=0.8, label="N (yaw)")
    axes[3].set_ylabel("injected [N m]")
    axes[3].set_xlabel("time [s]")
    axes[3].legend(loc="upper left", fontsize="small")
    for ax in axes:
        ax.grid(True, lw=0.3)
    if title is None:
        a = df.attrs
        parts = []
        if "altitude_m" in a and "mach" in a and not isinstance(a.get("altitude_m"), (list, np.ndarray)):
            parts.append(f"{a['altitude_m'] / 1000:g} km, Mach {a['mach']:g}")
        fl = a.get("fluctuation")
        if isinstance(fl, dict):
            parts.append(
                f"{fl.get('model')} x{fl.get('scale', 1):g}" + (f" {fl['freq_hz']:g} Hz" if fl.get("freq_hz") else "")
            )
        if a.get("assumptions"):
            parts.append(str(a["assumptions"]))
        k = a.get("k_log10_per_s")
        if k is not None and np.isfinite(k):
            parts.append(f"k = {k:.4g} log10/s")
        if a.get("diverged"):
            parts.append("diverged")
        title = ", ".join(parts)
    if title:
        fig.suptitle(title, fontsize="medium")
    if path is None:
        return fig
    p = Path(path)
    try:
        save_figure(fig, p, dpi=120)
    finally:
        plt.close(fig)
    return p
