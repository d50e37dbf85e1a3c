"""The 4-state lateral model along the 50 -> 20 km glide against JSBSim (issue 18 follow-up).

Independent reference: the JSBSim free response (kicked run minus its no-kick baseline, all four
lateral states) projected on the frozen model's least-stable left eigenvector w_s (gauge: the
mode's sideslip component 1), i.e. the measured amplitude of the slow mode, against the frozen k
plus the first-order adiabatic correction (:func:`hsv_jsbsim.stability.trajectory.adiabatic_correction`)
integrated over each free segment.  The model is built at the baseline's instants with its
flight-path angle (theta_0 = alpha_0 + gamma_0, ``flight_path_deg``), the glide descending at
gamma down to -6.7 deg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hsv_jsbsim.stability import lateral
from hsv_jsbsim.stability.trajectory import adiabatic_correction
from hsv_jsbsim.vehicle.geometry import default_vehicle

REPO = Path(__file__).resolve().parents[1]
GLIDE_KICKS = REPO / "scripts" / "htv2_like_glide_50km_to_20km_kicks.xml"
LN10 = np.log(10.0)


def _slow_amplitude(A0, x):
    """w_s . x per instant [rad] (w_s the least-stable left eigenvector, v_s[beta] = 1)."""
    lam, V = np.linalg.eig(A0)
    j = np.argmax(lam.real, axis=-1)
    n = np.arange(A0.shape[0])
    w = np.linalg.inv(V)[n, j, :] * V[n, 0, j][:, None]
    return np.einsum("ij,ij->i", w, x).real


@pytest.mark.slow
def test_glide_slow_mode_amplitude_is_frozen_k_plus_adiabatic_correction():
    """Over every free segment of the glide (50 -> 20 km, 14 kicks) the slow mode's measured
    amplitude changes by int (k + adiabatic correction) dt within 0.02 decades with gamma_0 in
    the model; without the correction the frozen k misses by more than 0.2 decades where the
    eigenvectors turn, and without gamma_0 (theta_0 = alpha_0) the error is more than twice as
    large.  The change of log10 |beta| alone is not the slow mode's (it misses by > 0.2)."""
    pytest.importorskip("jsbsim")
    from hsv_jsbsim.jsbsim.trajectory import run_trajectory

    run = run_trajectory(GLIDE_KICKS, None, seed=1)
    h, b = run.history, run.baseline
    n = min(len(h), len(b))
    t = b["time_s"].to_numpy()[:n]
    np.testing.assert_allclose(h["time_s"].to_numpy()[:n], t)
    x = np.stack(
        [
            np.radians(h["beta_deg"].to_numpy()[:n] - b["beta_deg"].to_numpy()[:n]),
            h["p_rad_s"].to_numpy()[:n] - b["p_rad_s"].to_numpy()[:n],
            h["r_rad_s"].to_numpy()[:n] - b["r_rad_s"].to_numpy()[:n],
            np.radians(h["phi_deg"].to_numpy()[:n] - b["phi_deg"].to_numpy()[:n]),
        ],
        axis=1,
    )
    cond = [b[c].to_numpy()[:n] for c in ("mach", "altitude_m", "alpha_deg", "elevator_pos_deg")]
    gamma = b["theta_deg"].to_numpy()[:n] - cond[2]
    assert gamma.min() < -5.0  # the glide descends
    v = default_vehicle()
    segs = run.windows
    segs = segs[(segs["kind"] == "segment") & np.isfinite(segs["k_jsbsim"])]
    assert len(segs) >= 12
    err = {}
    for name, fp in (("gamma", gamma), ("level", 0.0)):
        A0 = lateral.linear_model(v, *cond[:3], "full", elevator_deg=cond[3], flight_path_deg=fp).A0
        corr, _, lam = adiabatic_correction(t, A0)
        k = lam.real.max(axis=-1) / LN10
        amp = _slow_amplitude(A0, x)
        d_adiab, d_frozen, d_beta = [], [], []
        for _, s in segs.iterrows():
            i0, i1 = np.searchsorted(t, [s["t0_s"], s["t1_s"]])
            meas = np.log10(abs(amp[i1] / amp[i0]))
            frozen = np.trapezoid(k[i0 : i1 + 1], t[i0 : i1 + 1])
            d_frozen.append(meas - frozen)
            pred = frozen + np.trapezoid(corr[i0 : i1 + 1], t[i0 : i1 + 1])
            d_adiab.append(meas - pred)
            d_beta.append(np.log10(abs(x[i1, 0] / x[i0, 0])) - pred)
        err[name] = (np.abs(d_adiab).max(), np.abs(d_frozen).max(), abs(np.sum(d_adiab)), np.abs(d_beta).max())
    assert err["gamma"][0] <= 0.02, err
    assert err["gamma"][2] <= 0.05, err  # summed over the ~42 decades of the 14 segments
    # sideslip alone is not the slow mode at a segment's start (that mode is mostly roll angle,
    # |beta / phi| ~ 0.004 rad/rad): its change differs from the slow mode's by up to 1.5 decades
    assert err["gamma"][3] > 0.2, err
    assert err["gamma"][1] > 0.2, err
    assert err["level"][0] > 2.0 * err["gamma"][0], err
