"""The numbers the report and ``hsv prms plot`` show that are not a single library call: the
p_rms curves and SPL envelope of Figure 3, the p_rms scale into a Mathieu tongue, how often the
paper's k misjudges a stable point, and the analyses behind the conclusions stage.

Physics comes from the library (:mod:`hsv_jsbsim.prms.levels`, :mod:`hsv_jsbsim.stability`);
these functions choose the grids and reduce the results to the numbers the prose quotes.  The
figures (:mod:`hsv_jsbsim.plots`) only draw what is computed here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.report.verdicts import threshold
from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.stability.mechanism import linear_mechanism

__all__ = [
    "PrmsCurves",
    "SplEnvelope",
    "Figure3Data",
    "prms_vs_qbar",
    "spl_envelope",
    "figure3_data",
    "tongue_scale",
    "paper_k_false_unstable_fraction",
    "jsbsim_errors",
    "ConclusionNumbers",
    "conclusion_numbers",
]


# ----------------------------------------------------------------------------------------
# Figure 3: p_rms against q, and the SPL envelope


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


@dataclass(frozen=True)
class Figure3Data:
    """What Figure 3 shows: the curves, the envelope, and our SPL at the paper's peak point."""

    curves: PrmsCurves
    envelope: SplEnvelope
    at_paper_db: float  #: our peak SPL on the surfaces at the paper's (Mach, altitude)
    paper_peak_db: float  #: the paper's peak [dB]
    paper_peak_mach: float
    paper_peak_altitude_m: float
    alpha_deg: float
    beta_deg: float


def prms_vs_qbar(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    beta_deg=0.0,
    surfaces=("ABD", "ACD"),
    wall_temperature_ratio=None,
    *,
    wall=None,
    wall_temperature_K=None,
) -> PrmsCurves:
    """p_rms [Pa] (area-weighted over each named surface, :func:`fluctuation.facet_prms`) and
    freestream q [Pa] on the grid ``mach x altitude_m``."""
    m = np.atleast_1d(np.asarray(mach, dtype=float))
    h = np.atleast_1d(np.asarray(altitude_m, dtype=float))
    fp = fluctuation.facet_prms(
        vehicle,
        m[:, None],
        h[None, :],
        alpha_deg,
        beta_deg,
        wall_temperature_ratio=wall_temperature_ratio,
        wall=wall,
        wall_temperature_K=wall_temperature_K,
    )
    prms = np.stack([fp.surface_mean_Pa(s) for s in surfaces])
    return PrmsCurves(tuple(surfaces), m, h, np.broadcast_to(fp.qbar_Pa, (m.size, h.size)), prms)


def spl_envelope(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    beta_deg=0.0,
    surfaces=("ABD", "ACD"),
    wall_temperature_ratio=None,
    *,
    wall=None,
    wall_temperature_K=None,
) -> SplEnvelope:
    """Largest SPL [dB] over the named surfaces on the grid ``mach x altitude_m`` and its peak."""
    c = prms_vs_qbar(
        vehicle,
        mach,
        altitude_m,
        alpha_deg,
        beta_deg,
        surfaces,
        wall_temperature_ratio,
        wall=wall,
        wall_temperature_K=wall_temperature_K,
    )
    spl = fluctuation.spl_db(c.prms_Pa)  # (surface, mach, altitude)
    k, i, j = np.unravel_index(int(np.argmax(spl)), spl.shape)
    return SplEnvelope(
        c.surfaces,
        c.mach,
        c.altitude_m,
        spl.max(axis=0),
        float(spl[k, i, j]),
        float(c.mach[i]),
        float(c.altitude_m[j]),
        c.surfaces[k],
    )


def figure3_data(
    vehicle,
    paper,
    mach=(5, 10, 15, 20, 25),
    altitude_m=(10e3, 20e3, 30e3, 40e3, 50e3, 60e3),
    alpha_deg=0.0,
    beta_deg=0.0,
    envelope_mach=None,
    envelope_altitude_m=None,
    surfaces=("ABD", "ACD"),
    *,
    wall=None,
    wall_temperature_K=None,
) -> Figure3Data:
    """The data of Wei & Huang's Figure 3 for ``vehicle`` plus the SPL envelope (default grid
    Mach 5-25 step 0.5, 10-60 km step 1 km) and our SPL at the paper's peak point
    (``paper``: :func:`hsv_jsbsim.report.paper.paper_numbers`); ``wall`` / ``wall_temperature_K``:
    the wall model of Laganelli's F (:func:`hsv_jsbsim.aero.laganelli.prms`; default Tw/Te = 1)."""
    walls = dict(wall=wall, wall_temperature_K=wall_temperature_K)
    curves = prms_vs_qbar(vehicle, mach, altitude_m, alpha_deg, beta_deg, surfaces, **walls)
    em = np.arange(5.0, 25.0 + 1e-9, 0.5) if envelope_mach is None else np.asarray(envelope_mach, float)
    eh = np.arange(10e3, 60e3 + 1e-6, 1e3) if envelope_altitude_m is None else np.asarray(envelope_altitude_m, float)
    env = spl_envelope(vehicle, em, eh, alpha_deg, beta_deg, surfaces, **walls)
    at_paper = spl_envelope(
        vehicle, [paper.peak_mach], [paper.peak_altitude_m], alpha_deg, beta_deg, surfaces, **walls
    ).peak_db
    return Figure3Data(
        curves,
        env,
        at_paper,
        paper.peak_spl_db,
        paper.peak_mach,
        paper.peak_altitude_m,
        float(alpha_deg),
        float(beta_deg),
    )


def prms_table(curves: PrmsCurves) -> pd.DataFrame:
    """Long table of the curves: surface, mach, altitude_m, qbar_Pa, prms_Pa, prms_over_qbar."""
    rows = []
    for k, s in enumerate(curves.surfaces):
        for i, m in enumerate(curves.mach):
            for j, h in enumerate(curves.altitude_m):
                rows.append(
                    (
                        s,
                        m,
                        h,
                        curves.qbar_Pa[i, j],
                        curves.prms_Pa[k, i, j],
                        curves.prms_Pa[k, i, j] / curves.qbar_Pa[i, j],
                    )
                )
    return pd.DataFrame(rows, columns=["surface", "mach", "altitude_m", "qbar_Pa", "prms_Pa", "prms_over_qbar"])


def altitude_spread(frame: pd.DataFrame) -> float:
    """Largest relative spread max/min - 1 of p_rms/q over altitude at fixed surface and Mach."""
    return frame.groupby(["surface", "mach"])["prms_over_qbar"].agg(lambda x: x.max() / x.min() - 1.0).max()


# ----------------------------------------------------------------------------------------
# Mathieu: the tongue scale and the paper's k


def tongue_scale(a, b, freq_hz, k_min=0.02, scale_max=200.0):
    """A p_rms scale s that puts the 1-DOF Mathieu equation (a, s b, f) well inside the first
    instability tongue it reaches: with s0 the smallest scale (0.25 steps up to ``scale_max``)
    where the Floquet k >= ``k_min`` [log10/s], the scale of largest k in [s0, 2 s0]; None if
    there is no s0. Not the tongue's edge, where k is very sensitive to a (the JSBSim tables'
    a differs from the analytic one by about 0.1 %)."""
    scales = np.arange(0.25, scale_max + 1e-9, 0.25)
    k = mathieu.growth_rate(a, scales * b, freq_hz)
    hits = np.flatnonzero(k >= k_min)
    if hits.size == 0:
        return None
    s0 = scales[hits[0]]
    window = (scales >= s0) & (scales <= 2.0 * s0)
    return float(scales[window][int(np.argmax(k[window]))])


def paper_k_false_unstable_fraction(m: int, freq_hz: float = 1.0, a_range=(-10.0, 120.0), b_range=(0.0, 120.0)):
    """Fraction of the truly stable points (Floquet k < 1e-6 log10/s) of an ``m x m`` chart over
    the paper's Figure 4 window that the paper's k = log10(beta(T)/beta(0))/T calls unstable."""
    aa, bb = np.meshgrid(np.linspace(a_range[0], a_range[1], m), np.linspace(b_range[0], b_range[1], m))
    k_exact = mathieu.growth_rate(aa, bb, freq_hz)
    k_paper = mathieu.growth_rate(aa, bb, freq_hz, method="paper")
    stable = k_exact < 1e-6
    return float(np.mean(k_paper[stable] > 0.0))


# ----------------------------------------------------------------------------------------
# The conclusions stage


@dataclass
class ConclusionNumbers:
    """What the conclusions stage quotes (log10/s for k, 1/s^2 for a and b)."""

    a20: float  #: a at the first paper altitude (20 km)
    b20: float
    k_nominal_max: float  #: largest exact k at the operating points, 1/10/100 Hz
    onset: dict  #: freq [Hz] -> :class:`mathieu.OnsetScale` at 20 km (onset of instability)
    tongue_scales: dict  #: freq [Hz] -> :func:`tongue_scale` at 20 km (scale of the largest k), or None
    k_negative_a: float  #: exact k at a = -10, b = 0 (1 Hz)
    unstable_fraction: dict  #: freq [Hz] -> unstable fraction over a, b in 0.5-120
    first_tongue_a: dict  #: freq [Hz] -> a = (pi f)^2 of the first tongue
    a_over_b: float  #: a/b at 20 km
    a_over_b_by_altitude: dict  #: altitude [m] -> a/b at every paper altitude
    jsbsim: dict | None  #: err_paper, err_full, err_1dof, dk_max from stage 5's runs
    yaw_damper: pd.DataFrame  #: :func:`lateral.yaw_damper_study` on the maps
    worst_design_k: float  #: largest k of the full model on the maps over Mach 6-12
    yaw_damper_holds: bool  #: a finite gain exists and brings every case into the neutral band
    worst_mechanism: str  #: :func:`linear_mechanism` of the yaw-damper study's worst case (1st freq)


def jsbsim_errors(frame) -> dict | None:
    """From stage 5's table of JSBSim runs (columns case, assumptions, k_jsbsim, k_mathieu,
    k_lateral; paper and full rows in the same case order): the largest |k_jsbsim - k_mathieu|
    under the paper's assumptions (``err_paper``), |k_jsbsim - k_lateral| (``err_full``) and
    |k_jsbsim - k_mathieu| (``err_1dof``) under full physics, and the largest change of k_jsbsim
    between the two at the same case (``dk_max``) [log10/s]; None if ``frame`` is not a table.
    ``err_paper`` and ``err_full`` are taken over the runs whose 95 % interval can test agreement
    (half-width at most the ``k_agreement`` threshold); the others are listed in
    ``unresolved_paper`` / ``unresolved_full`` as (case, interval low, high, the reference k):
    a run too short to resolve k neither confirms nor refutes the model."""
    if not isinstance(frame, pd.DataFrame):
        return None
    full = frame[frame.assumptions == "full"]
    paper = frame[frame.assumptions == "paper"]
    dk = np.abs(full.k_jsbsim.to_numpy() - paper.k_jsbsim.to_numpy())
    tol = threshold("k_agreement")

    def resolved(sub, ref):
        """The runs whose 95 % interval is narrow enough (half-width <= the agreement threshold)
        to test agreement with ``ref``; the others, as (case, low, high, reference)."""
        if "k_ci_low" not in sub:
            return sub, []
        half = 0.5 * (sub.k_ci_high - sub.k_ci_low)
        ok = ~(half > tol)
        wide = sub[~ok]
        return sub[ok], [
            (str(r.case), float(r.k_ci_low), float(r.k_ci_high), float(getattr(r, ref))) for r in wide.itertuples()
        ]

    full_ok, full_wide = resolved(full, "k_lateral")
    paper_ok, paper_wide = resolved(paper, "k_mathieu")

    def largest(d):
        """The largest finite |difference|, NaN when no run has one (nothing could be tested)."""
        d = np.abs(np.asarray(d, dtype=float))
        d = d[np.isfinite(d)]
        return float(d.max()) if d.size else float("nan")

    with np.errstate(all="ignore"):
        return dict(
            err_paper=largest(paper_ok.k_jsbsim - paper_ok.k_mathieu),
            err_full=largest(full_ok.k_jsbsim - full_ok.k_lateral),
            err_1dof=float(np.nanmax(np.abs(full.k_jsbsim - full.k_mathieu))),
            dk_max=float(np.nanmax(dk)),
            unresolved_paper=paper_wide,
            unresolved_full=full_wide,
        )


def conclusion_numbers(
    vehicle,
    paper,
    quick: bool,
    jsbsim_runs=None,
    freqs_hz=(1.0, 10.0, 100.0),
    k_neutral: float = 1e-6,
    onset_scale_max: float = 200.0,
) -> ConclusionNumbers:
    """The analyses behind the paper's conclusions for ``vehicle`` at the paper's Mach and
    altitudes (``paper``: :func:`hsv_jsbsim.report.paper.paper_numbers`); ``jsbsim_runs`` is
    stage 5's table of runs (or None); ``quick`` uses 4 instead of 6 points per map axis;
    ``k_neutral`` [log10/s] is the neutral band (unstable fractions, the yaw damper's target, the
    onset of instability, searched up to the p_rms scale ``onset_scale_max``)."""
    mc = fluctuation.mathieu_coefficients(vehicle, paper.mach, np.array(paper.altitudes_m), 0.0)
    a20, b20 = float(mc.a[0]), float(mc.b[0])
    k_nominal = [float(mathieu.growth_rate(a, b, f)) for a, b in zip(mc.a, mc.b, strict=True) for f in freqs_hz]
    aa, bb = np.meshgrid(np.linspace(0.5, 120, 200), np.linspace(0.5, 120, 200))
    frac = {f: float(np.mean(mathieu.growth_rate(aa, bb, f) > k_neutral)) for f in freqs_hz}
    n = 4 if quick else 6
    maps = lateral.stability_maps(
        vehicle,
        list(freqs_hz),
        altitudes_m=np.linspace(20e3, 60e3, n),
        scales=np.linspace(0.0, 20.0, n),
        machs=np.linspace(6.0, 25.0, n),
    )
    yd = lateral.yaw_damper_study(vehicle, maps)
    in_design = maps["k_full_ma"].where(maps["mach"] <= 12.0, drop=True)
    holds = bool(np.all(np.isfinite(yd["gain_deg_per_deg_s"])) and np.all(yd["k_with"] <= k_neutral))
    worst = yd.iloc[0]
    wmodel = lateral.linear_model(
        vehicle, float(worst["mach"]), float(worst["altitude_m"]), float(maps.attrs["alpha_deg"]), "full"
    )
    worst_mech = str(
        linear_mechanism(
            wmodel.eigenvalues(), wmodel.growth_rate(float(worst["freq_hz"]), float(worst["scale"])), k_neutral
        )
    )
    onset = {f: mathieu.onset_scale(a20, b20, f, k_neutral=k_neutral, scale_max=onset_scale_max) for f in freqs_hz}
    return ConclusionNumbers(
        a20=a20,
        b20=b20,
        k_nominal_max=max(k_nominal),
        onset=onset,
        tongue_scales={f: tongue_scale(a20, b20, f, scale_max=onset_scale_max) for f in freqs_hz},
        a_over_b_by_altitude={float(h): float(a / b) for h, a, b in zip(paper.altitudes_m, mc.a, mc.b, strict=True)},
        k_negative_a=float(mathieu.growth_rate(-10.0, 0.0, 1.0)),
        unstable_fraction=frac,
        first_tongue_a={f: (np.pi * f) ** 2 for f in freqs_hz},
        a_over_b=a20 / b20,
        jsbsim=jsbsim_errors(jsbsim_runs),
        yaw_damper=yd,
        worst_design_k=float(in_design.max()),
        yaw_damper_holds=holds,
        worst_mechanism=worst_mech,
    )
