"""Figures of the aerodynamics and pressure-fluctuation results (matplotlib, no physics here).

* :func:`prms_vs_qbar` / :func:`spl_envelope`: the data (from :func:`hsv_jsbsim.prms.levels.facet_prms`);
* :func:`figure3`: Wei & Huang's Figure 3, p_rms against the freestream dynamic pressure on the
  lateral surfaces ABD and ACD for several Mach numbers (lines) over several altitudes (markers),
  and a third panel with the sound pressure level peak over the flight envelope beside the
  paper's "about 140 dB at M = 5 and 10 km".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsv_jsbsim.prms import levels as fluctuation

__all__ = ["PAPER_PEAK_SPL_DB", "PAPER_PEAK_MACH", "PAPER_PEAK_ALTITUDE_M", "PrmsCurves", "SplEnvelope",
           "prms_vs_qbar", "spl_envelope", "figure3"]

#: Wei & Huang (text after Fig. 3): "the peak p_rms is about 140 dB, achieved at M = 5 and 10 km".
PAPER_PEAK_SPL_DB = 140.0
PAPER_PEAK_MACH = 5.0
PAPER_PEAK_ALTITUDE_M = 10000.0


@dataclass(frozen=True)
class PrmsCurves:
    """Area-weighted mean p_rms [Pa] on named surfaces, arrays (surface, mach, altitude)."""

    surfaces: tuple
    mach: np.ndarray
    altitude_m: np.ndarray
    qbar_Pa: np.ndarray  #: (mach, altitude)
    prms_Pa: np.ndarray  #: (surface, mach, altitude)


@dataclass(frozen=True)
class SplEnvelope:
    """Peak sound pressure level [dB re 20 uPa] over named surfaces on a Mach x altitude grid."""

    surfaces: tuple
    mach: np.ndarray
    altitude_m: np.ndarray
    spl_db: np.ndarray  #: (mach, altitude), the largest over the surfaces
    peak_db: float
    peak_mach: float
    peak_altitude_m: float
    peak_surface: str


def prms_vs_qbar(vehicle, mach, altitude_m, alpha_deg=0.0, beta_deg=0.0, surfaces=("ABD", "ACD"),
                 wall_temperature_ratio=1.0) -> PrmsCurves:
    """p_rms [Pa] (area-weighted over each named surface) and freestream q [Pa] on the grid
    ``mach x altitude_m``."""
    m = np.atleast_1d(np.asarray(mach, dtype=float))
    h = np.atleast_1d(np.asarray(altitude_m, dtype=float))
    fp = fluctuation.facet_prms(vehicle, m[:, None], h[None, :], alpha_deg, beta_deg,
                                wall_temperature_ratio=wall_temperature_ratio)
    prms = np.stack([fp.surface_mean_Pa(s) for s in surfaces])
    return PrmsCurves(tuple(surfaces), m, h, np.broadcast_to(fp.qbar_Pa, (m.size, h.size)), prms)


def spl_envelope(vehicle, mach, altitude_m, alpha_deg=0.0, beta_deg=0.0, surfaces=("ABD", "ACD"),
                 wall_temperature_ratio=1.0) -> SplEnvelope:
    """Largest SPL [dB] over the named surfaces on the grid ``mach x altitude_m`` and its peak."""
    c = prms_vs_qbar(vehicle, mach, altitude_m, alpha_deg, beta_deg, surfaces, wall_temperature_ratio)
    spl = fluctuation.spl_db(c.prms_Pa)  # (surface, mach, altitude)
    k, i, j = np.unravel_index(int(np.argmax(spl)), spl.shape)
    return SplEnvelope(c.surfaces, c.mach, c.altitude_m, spl.max(axis=0), float(spl[k, i, j]),
                       float(c.mach[i]), float(c.altitude_m[j]), c.surfaces[k])


def figure3(vehicle, mach=(5, 10, 15, 20, 25), altitude_m=(10e3, 20e3, 30e3, 40e3, 50e3, 60e3),
            alpha_deg=0.0, beta_deg=0.0, envelope_mach=None, envelope_altitude_m=None, surfaces=("ABD", "ACD")):
    """Wei & Huang's Figure 3 for ``vehicle`` plus the SPL envelope panel; returns
    ``(figure, PrmsCurves, SplEnvelope, spl_at_paper_point_db)``, the last being our peak SPL on
    ``surfaces`` at the paper's point (Mach 5, 10 km)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    curves = prms_vs_qbar(vehicle, mach, altitude_m, alpha_deg, beta_deg, surfaces)
    em = np.arange(5.0, 25.0 + 1e-9, 0.5) if envelope_mach is None else np.asarray(envelope_mach, float)
    eh = np.arange(10e3, 60e3 + 1e-6, 1e3) if envelope_altitude_m is None else np.asarray(envelope_altitude_m, float)
    env = spl_envelope(vehicle, em, eh, alpha_deg, beta_deg, surfaces)
    at_paper = spl_envelope(vehicle, [PAPER_PEAK_MACH], [PAPER_PEAK_ALTITUDE_M], alpha_deg, beta_deg, surfaces).peak_db

    fig, axes = plt.subplots(1, len(surfaces) + 1, figsize=(5.0 * (len(surfaces) + 1), 4.4))
    markers = "osd^v<>ph*"
    for ax, s, p in zip(axes, surfaces, curves.prms_Pa):
        for i, mval in enumerate(curves.mach):
            ax.plot(curves.qbar_Pa[i] / 1e3, p[i], "-", color=f"C{i}", label=f"M = {mval:g}")
            for j, h in enumerate(curves.altitude_m):
                ax.plot(curves.qbar_Pa[i, j] / 1e3, p[i, j], markers[j % len(markers)], color=f"C{i}",
                        mfc="none", ms=5)
        for j, h in enumerate(curves.altitude_m):
            ax.plot([], [], markers[j % len(markers)], color="k", mfc="none", label=f"{h / 1e3:g} km")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"freestream $\bar q$ [kPa]")
        ax.set_ylabel(r"$p_{rms}$ [Pa]")
        ax.set_title(f"({'abcdefgh'[list(surfaces).index(s)]}) plane {s}, alpha {alpha_deg:g}, beta {beta_deg:g} deg")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    ax = axes[-1]
    cs = ax.contourf(env.mach, env.altitude_m / 1e3, env.spl_db.T, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="peak SPL on " + "/".join(surfaces) + " [dB re 20 uPa]")
    ax.plot(env.peak_mach, env.peak_altitude_m / 1e3, "r*", ms=12,
            label=f"ours: {env.peak_db:.1f} dB (M {env.peak_mach:g}, {env.peak_altitude_m / 1e3:g} km, {env.peak_surface})")
    ax.plot(PAPER_PEAK_MACH, PAPER_PEAK_ALTITUDE_M / 1e3, "wo", mec="k", ms=8,
            label=f"paper: about {PAPER_PEAK_SPL_DB:g} dB (M 5, 10 km); ours there {at_paper:.1f} dB")
    ax.set_xlabel("Mach number")
    ax.set_ylabel("altitude [km]")
    ax.set_title(f"({'abcdefgh'[len(surfaces)]}) SPL over the envelope")
    ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{vehicle.name}: p_rms = 0.003 rho_e V_e^2 / (1 + 0.13 M_e^2) (Wei & Huang Eq. 1)", fontsize=10)
    fig.tight_layout()
    return fig, curves, env, at_paper
