"""JSBSim 6-DOF runs under broadband and multi-sine forcing beside the 4-state lateral model
(issue 18, item 3; design notes section 3.3).

Each broadband case flies 12 seeds of ``simulate(..., fluctuation={"model": "broadband", ...},
seed=i)`` and takes each run's k (``estimate_growth``'s auto window, norm fit); the prediction is
the 4-state Lyapunov exponent (:meth:`LateralModel.lyapunov_broadband`) at the run's trim, tau and
dt.  Standard errors: std/sqrt(n) over the seeds, combined in quadrature with the Monte Carlo's.
A paired check integrates the 4-state model with each run's own g (``synthesise`` with the run's
seed, tau, dt) from the run's initial state and fits the same window: the seed noise cancels.
All slow (JSBSim runs, about a minute of CPU in all).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hsv_jsbsim.prms.signals import synthesise
from hsv_jsbsim.stability import lateral
from hsv_jsbsim.stability._core.floquet import expm_batched
from hsv_jsbsim.stability.growth import estimate_growth
from hsv_jsbsim.vehicle.geometry import load_vehicle

pytest.importorskip("jsbsim")
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("test_broadband_jsbsim")]

SEEDS = tuple(range(12))
ALT_M, MACH = 20000.0, 10.0


def _simulate(vehicle, fluctuation, seed, duration_s, beta0_deg):
    from hsv_jsbsim.jsbsim.simulation import simulate

    return simulate(
        vehicle,
        ALT_M,
        MACH,
        0.0,
        beta0_deg=beta0_deg,
        duration_s=duration_s,
        hold_mach=True,
        fluctuation=fluctuation,
        seed=seed,
    )


def _model_beta(A0, A1, g, dt, beta0_deg):
    """beta [deg] of x' = (A0 + g_k A1) x, g held over each step, x0 = (beta0, 0, 0, 0): exact steps."""
    E = expm_batched((A0[None] + g[:, None, None] * A1[None]) * dt)
    x = np.array([math.radians(beta0_deg), 0.0, 0.0, 0.0])
    out = np.empty(g.size + 1)
    out[0] = x[0]
    for k in range(g.size):
        x = E[k] @ x
        out[k + 1] = x[0]
    return np.degrees(out)


def _case(vehicle_name, fluctuation, duration_s, beta0_deg, mc_paths=32, mc_duration_s=40.0):
    vehicle = load_vehicle(vehicle_name)
    runs = [_simulate(vehicle, fluctuation, seed, duration_s, beta0_deg) for seed in SEEDS]
    a = runs[0].attrs
    model = lateral.linear_model(vehicle, MACH, ALT_M, a["alpha_trim_deg"], elevator_deg=a["elevator_trim_deg"])
    scale, tau, dt = float(fluctuation["scale"]), float(a["tau_s"]), float(a["dt_s"])
    n = int(round(duration_s / dt))
    k_js, k_pair = [], []
    for seed, df in zip(SEEDS, runs, strict=True):
        assert not df.attrs["diverged"] and df.attrs["tau_s"] == tau and df.attrs["k_method"] == "norm"
        g = synthesise(fluctuation, n, dt, seed=seed, tau_s=tau)
        beta = _model_beta(model.A0, scale * model.A1, g, dt, beta0_deg)
        t = np.arange(n + 1) * dt
        np.testing.assert_allclose(df["time_s"].to_numpy(), t, atol=1e-9)
        k_js.append(df.attrs["k_log10_per_s"])
        k_pair.append(estimate_growth(t, beta, window_s=tuple(df.attrs["k_window_s"])).k_log10_per_s)
    unforced = _simulate(vehicle, None, None, duration_s, beta0_deg).attrs["k_log10_per_s"]
    mc = model.lyapunov_broadband(tau, scale, duration_s=mc_duration_s, n_paths=mc_paths, seed=1000, dt_s=dt)
    k_js, k_pair = np.array(k_js), np.array(k_pair)
    return {
        "k": k_js,
        "mean": float(k_js.mean()),
        "se": float(k_js.std(ddof=1) / math.sqrt(k_js.size)),
        "pair_diff_mean": float((k_js - k_pair).mean()),
        "pair_diff_se": float((k_js - k_pair).std(ddof=1) / math.sqrt(k_js.size)),
        "k_unforced_jsbsim": float(unforced),
        "lyapunov": float(mc.k),
        "lyapunov_se": float(mc.stderr),
        "k_unforced_model": float(np.max(np.linalg.eigvals(model.A0).real) / math.log(10.0)),
        "small_noise": model.small_noise_lyapunov(tau, scale),
        "tau_s": tau,
    }


def _report(name, c):
    se = math.hypot(c["se"], c["lyapunov_se"])
    sn = c["small_noise"]
    print(
        f"\n{name}: tau {c['tau_s']:.4g} s; JSBSim k = {c['mean']:.5f} +- {c['se']:.5f} (12 seeds); 4-state Lyapunov "
        f"{c['lyapunov']:.5f} +- {c['lyapunov_se']:.5f}; difference {(c['mean'] - c['lyapunov']) / se:+.2f} SE; "
        f"unforced JSBSim {c['k_unforced_jsbsim']:.5f}, model {c['k_unforced_model']:.5f}; small-noise "
        f"{float(sn.k_log10_per_s):.5f} (ratio {float(sn.validity_ratio):.3f}); paired JSBSim - model "
        f"{c['pair_diff_mean']:+.5f} +- {c['pair_diff_se']:.5f}"
    )
    return se


def test_default_vehicle_machinery():
    """Default vehicle (LQR SAS, slowest root -2.0 1/s real), physical tau (Laganelli-Wolfe at the
    start condition, about 0.24 ms), scale 100.  The fluctuation barely moves k (predicted
    shift 2e-4 or less); the test checks the pipe: the shift JSBSim sees (its k minus its own
    unforced k) equals the model's (Lyapunov minus the unforced root) within 3 SE, and the
    absolute k within 3 SE plus the model's unforced offset from JSBSim (0.0037 log10/s here,
    the same without any fluctuation)."""
    c = _case("htv2_like", {"model": "broadband", "scale": 100.0}, duration_s=5.0, beta0_deg=1.0, mc_paths=16)
    se = _report("default vehicle", c)
    shift_js = c["mean"] - c["k_unforced_jsbsim"]
    shift_model = c["lyapunov"] - c["k_unforced_model"]
    assert abs(shift_js - shift_model) <= 3.0 * se, (shift_js, shift_model, se)
    offset = c["k_unforced_jsbsim"] - c["k_unforced_model"]
    assert abs(offset) < 0.005  # the unforced model against JSBSim: 0.4 %
    assert abs(c["mean"] - c["lyapunov"] - offset) <= 3.0 * se
    assert bool(c["small_noise"].valid)


@pytest.fixture(scope="module")
def low_fins_100():
    return _case("htv2_like_low_fins", {"model": "broadband", "scale": 100.0, "tau_s": 0.02}, 8.0, 0.2)


def test_low_fins_discriminating_case(low_fins_100):
    """htv2_like_low_fins at 20 km (Dutch roll -3.3 +- 15.3j 1/s), tau 0.02 s, scale 100: the model
    predicts k -1.42 -> -0.92 log10/s, a shift many times the seed spread; JSBSim's mean k over 12
    seeds is the 4-state Lyapunov exponent within 3 SE, and far from the unforced root."""
    c = low_fins_100
    se = _report("low fins, scale 100", c)
    assert abs(c["mean"] - c["lyapunov"]) <= 3.0 * se
    assert c["lyapunov"] - c["k_unforced_model"] > 5.0 * se  # discriminating: the shift is > 5 SE
    assert c["mean"] - c["k_unforced_jsbsim"] > 5.0 * c["se"]  # JSBSim sees the shift itself
    # the same g in the 4-state model, fitted on each run's own window: the seed noise cancels
    assert abs(c["pair_diff_mean"]) <= 3.0 * c["pair_diff_se"] + 0.01
    # the small-noise formula is valid here (ratio 0.08) and within 3 SE too
    assert bool(c["small_noise"].valid)
    assert abs(c["mean"] - float(c["small_noise"].k_log10_per_s)) <= 3.0 * se


def test_low_fins_where_the_small_noise_formula_fails():
    """Scale 200 (validity ratio 0.31): the small-noise formula predicts +0.50 log10/s, the Monte
    Carlo +0.11; JSBSim's mean over 12 seeds is within 3 SE of the Monte Carlo and more than 3 SE
    below the formula -- the run that shows where the small-noise prediction is not valid."""
    c = _case("htv2_like_low_fins", {"model": "broadband", "scale": 200.0, "tau_s": 0.02}, 8.0, 0.2)
    se = _report("low fins, scale 200", c)
    sn = c["small_noise"]
    assert not bool(sn.valid)
    assert abs(c["mean"] - c["lyapunov"]) <= 3.0 * se
    assert float(sn.k_log10_per_s) - c["mean"] > 3.0 * math.hypot(c["se"], 0.0)


def test_low_fins_multi_sine():
    """Multi-sine 4.9 + 2.45 Hz (commensurate: the monodromy over 1/2.45 s), scale 60: one JSBSim
    run's norm k agrees with the 4-state monodromy k within its 95 % interval (or 10 %), and the
    second frequency moves the model's k by more than that interval (not the single sine's k)."""
    vehicle = load_vehicle("htv2_like_low_fins")
    fluct = {"model": "multi-sine", "freqs_hz": [4.9, 2.45], "scale": 60.0}
    df = _simulate(vehicle, fluct, 0, 8.0, 0.2)
    a = df.attrs
    model = lateral.linear_model(vehicle, MACH, ALT_M, a["alpha_trim_deg"], elevator_deg=a["elevator_trim_deg"])
    res = model.multi_frequency_growth_rate([4.9, 2.45], [1.0, 1.0], scale=60.0)
    assert res.method == "monodromy"
    k, (lo, hi) = a["k_log10_per_s"], a["k_ci_log10_per_s"]
    half = 0.5 * (hi - lo)
    print(f"\nmulti-sine: JSBSim k {k:.5f} [{lo:.5f}, {hi:.5f}], 4-state monodromy {float(res.k):.5f}")
    assert not a["diverged"]
    assert abs(k - float(res.k)) <= max(half, 0.1 * abs(float(res.k)))
    assert abs(float(model.growth_rate(4.9, 60.0)) - float(res.k)) > 2.0 * half
