"""Figure of a fin fit's trade-off: match error against the trailing-edge overhang (drawing only).

The numbers come from :func:`hsv_jsbsim.stability.fins.overhang_tradeoff`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tradeoff_figure"]


def tradeoff_figure(table, title: str = ""):
    """Each equality target's |error| [%] and the rms error against the overhang reached [m]
    (one point per overhang limit of the sweep; open markers where a target is not met);
    returns the matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    x = np.asarray(table["overhang_m"], dtype=float)
    cols = [c for c in table.columns if c.startswith("error_pct: ")]
    for i, c in enumerate(cols):
        ax.plot(
            x,
            np.abs(np.asarray(table[c], dtype=float)),
            "o-",
            color=f"C{i}",
            ms=4,
            lw=1,
            label=c.removeprefix("error_pct: "),
        )
    ax.plot(x, np.asarray(table["rms_error_pct"], dtype=float), "k-", lw=2, label="rms")
    unmet = ~np.asarray(table["met"], dtype=bool)
    if unmet.any():
        ax.plot(
            x[unmet],
            np.asarray(table["rms_error_pct"], dtype=float)[unmet],
            "ko",
            mfc="none",
            ms=9,
            label="targets not met",
        )
    ax.set_yscale("log")
    ax.set_xlabel("trailing-edge overhang behind the base [m]")
    ax.set_ylabel("|match error| [%]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or "fin fit: match error against overhang", fontsize=9)
    fig.tight_layout()
    return fig
