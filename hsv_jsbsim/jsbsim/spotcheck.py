"""JSBSim runs that check a mechanism map: does the 6-DOF aircraft do what the linear model says?

:func:`hsv_jsbsim.stability.lateral.mechanism_map` names the mechanism of every (Mach, altitude)
cell from the 4-state lateral model (unforced roots, and the closed-loop response to an initial
sideslip for the surfaces' limits).  :func:`spot_check_map` flies the JSBSim aircraft, with its
own SAS and no fluctuation, from the same trim with the same initial sideslip at a few cells of
each region and classifies what each run did (:func:`observed_mechanism`), independently of the
prediction:

``control_saturation``
    a control surface reached a stop while |beta| was still within :data:`GROWTH_FACTOR` times
    its initial value (the limit was hit by the response to the disturbance, not by a growth
    that had already begun; the linear map's test is the same event: a surface reaches its
    limit);
``static_divergence`` / ``dynamic_instability``
    the run departed (its sideslip or alpha limit) or its growth estimate says ``growing``;
    static when beta kept its sign over the growth (fewer than two sign changes from 5 % of the
    record to where |beta| first exceeds 5 times its initial value), dynamic otherwise;
``stable``
    none of these.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.simulation import simulate
from hsv_jsbsim.stability.lateral import SATURATION_BETA0_DEG, classify_conditions

__all__ = ["GROWTH_FACTOR", "SPOT_DURATION_S", "observed_mechanism", "pick_spot_points", "spot_check_map"]

#: A stop reached while |beta| <= this times |beta0| is a saturation of the response itself.
GROWTH_FACTOR = 2.0
#: Length [s] of each spot-check run (the slowest closed-loop root of the default vehicle's SAS,
#: about -1.7 1/s, decays by e^-17 over it; an unstable root of 0.1 1/s grows by e^1).
SPOT_DURATION_S = 10.0


def observed_mechanism(df: pd.DataFrame, beta0_deg: float) -> str:
    """The mechanism of one JSBSim run (a :func:`hsv_jsbsim.jsbsim.simulation.simulate` history),
    from what it did (module docstring)."""
    beta = np.asarray(df["beta_deg"].values, dtype=float)
    stop = np.asarray(df["surfaces_at_stop"].values, dtype=float) if "surfaces_at_stop" in df else np.zeros(beta.size)
    b0 = abs(float(beta0_deg))
    if b0 <= 0 or beta.size < 2:
        raise InputError(f"need a run with an initial sideslip and at least 2 samples (beta0 {beta0_deg!r} deg)")
    hit = np.flatnonzero(stop > 0)
    if hit.size and np.nanmax(np.abs(beta[: hit[0] + 1])) <= GROWTH_FACTOR * b0:
        return "control_saturation"
    growing = bool(df.attrs.get("diverged", False)) or df.attrs.get("k_verdict") == "growing"
    if not growing:
        return "control_saturation" if hit.size else "stable"
    # the growth phase: from 5 % of the record to where |beta| first passes 5 beta0 (what follows a
    # departure, the vehicle tumbling with its surfaces at the stops, says nothing of the root)
    big = np.flatnonzero(np.abs(beta) > 5.0 * b0)
    end = int(big[0]) if big.size else beta.size
    tail = beta[int(0.05 * end) : end]
    s = np.sign(tail[np.abs(tail) > 1e-9 * b0])
    changes = int(np.count_nonzero(s[1:] != s[:-1]))
    return "dynamic_instability" if changes >= 2 else "static_divergence"


def pick_spot_points(ds, per_region: int = 2) -> list[tuple[float, float, str]]:
    """Up to ``per_region`` cells of each mechanism of a mechanism map ``ds`` (trimmed cells only,
    spread evenly over the region's cells in (Mach, altitude) order): ``(mach, altitude_m,
    predicted mechanism)``."""
    if per_region < 1:
        raise InputError(f"per_region must be >= 1, got {per_region!r}")
    mech = np.asarray(ds["mechanism"].values)
    trimmed = np.asarray(ds["trimmed"].values, dtype=bool)
    ms, hs = ds["mach"].values, ds["altitude"].values
    out = []
    for name in sorted(set(mech[trimmed].ravel())):
        cells = np.argwhere((mech == name) & trimmed)
        take = np.unique(np.round(np.linspace(0, len(cells) - 1, min(per_region, len(cells)))).astype(int))
        out += [(float(ms[i]), float(hs[j]), str(name)) for i, j in cells[take]]
    return out


def spot_check_map(vehicle, ds, per_region: int = 2, duration_s: float = SPOT_DURATION_S, dt_s: float = 0.001,
                   progress=None) -> pd.DataFrame:  # fmt: skip
    """JSBSim runs at :func:`pick_spot_points` of the mechanism map ``ds`` of ``vehicle`` (full
    physics, the aircraft's SAS, no fluctuation, the initial sideslip of the map's saturation
    test ``ds.attrs["saturation_beta0_deg"]``).  ``progress``: optional callable(done, total).

    The prediction a run is judged against is the lateral model's at the run's own trim
    (:func:`hsv_jsbsim.stability.lateral.classify_conditions` at its ``alpha_trim_deg``,
    ``elevator_trim_deg``): JSBSim's trim zeroes the body-axis wdot, the map's the vertical
    force, and the two differ where drag is large or the flight is nearly orbital (up to 7 deg
    of alpha at 60 km, Mach 25), which is a difference of trims, not of dynamics.

    Returns one row per run: ``mach, altitude_m, predicted_map`` (the map's cell),
    ``predicted`` (at the run's trim), ``observed``, ``agree`` (observed == predicted),
    ``k_jsbsim_log10_per_s`` (the run's growth estimate), ``k_verdict``,
    ``k_linear_log10_per_s`` (the unforced k at the run's trim), ``surface_demand``,
    ``alpha_map_deg``, ``saturated_share``, ``max_abs_beta_deg``, ``alpha_trim_deg``,
    ``elevator_trim_deg``.
    """
    beta0 = float(ds.attrs.get("saturation_beta0_deg", SATURATION_BETA0_DEG))
    pts = pick_spot_points(ds, per_region)
    rows = []
    for n, (m, h, pred) in enumerate(pts):
        df = simulate(vehicle, h, m, beta0_deg=beta0, duration_s=duration_s, dt_s=dt_s)
        obs = observed_mechanism(df, beta0)
        k = df.attrs.get("k_log10_per_s")
        a_run, e_run = float(df.attrs["alpha_trim_deg"]), float(df.attrs["elevator_trim_deg"])
        mech_run, k_run, _, demand_run = classify_conditions(vehicle, m, h, a_run, e_run, saturation_beta0_deg=beta0)
        rows.append(
            {
                "mach": m,
                "altitude_m": h,
                "predicted_map": pred,
                "predicted": str(mech_run),
                "observed": obs,
                "agree": obs == str(mech_run),
                "k_jsbsim_log10_per_s": float(k) if k is not None else math.nan,
                "k_verdict": df.attrs.get("k_verdict"),
                "k_linear_log10_per_s": float(k_run),
                "surface_demand": float(demand_run),
                "alpha_map_deg": float(ds["alpha_deg"].sel(mach=m, altitude=h)),
                "saturated_share": float(df.attrs.get("saturated_share", math.nan)),
                "max_abs_beta_deg": float(np.nanmax(np.abs(df["beta_deg"].values))),
                "alpha_trim_deg": float(df.attrs.get("alpha_trim_deg", math.nan)),
                "elevator_trim_deg": float(df.attrs.get("elevator_trim_deg", math.nan)),
            }
        )
        if progress is not None:
            progress(n + 1, len(pts))
    return pd.DataFrame(rows)
