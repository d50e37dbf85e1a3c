"""Stability along a trajectory (hsv_jsbsim.stability.trajectory): synthetic records with a known
k(t), checked against closed forms and an independent least-squares fit; no JSBSim here
(tests/test_trajectory_jsbsim.py runs the scripts)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import trajectory as tr

LN10 = math.log(10.0)


def _synthetic(k_fn, t_end=40.0, dt=0.002, freq_osc_hz=2.0, sample_s=0.1):
    """beta = 10**(int_0^t k) sin(w t) and the prediction frame of the known k(t), with
    lambda_s = k ln 10 + i w (an oscillatory least-stable mode)."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    k = k_fn(t)
    logamp = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(t))])
    w = 2.0 * np.pi * freq_osc_hz
    beta = 10.0**logamp * np.sin(w * t + 0.3)
    pt = np.arange(0.0, t_end + 1e-9, sample_s)
    kp = k_fn(pt)
    lam = kp * LN10 + 1j * w
    eps, delta = tr.slow_variation(pt, lam)
    pred = pd.DataFrame(
        {
            "time_s": pt,
            "k_forced_log10_per_s": kp,
            "eps_adiabatic": eps,
            "delta_period": delta,
            "mechanism": "stable",
            "dutch_roll_freq_hz": freq_osc_hz,
            "lambda_slow_im_rad_s": w,
        }
    )
    return t, beta, pred


def test_kernel_is_the_least_squares_slope():
    # the slope of a straight-line fit of f = int k over [t0, t1] equals int k K ds (np.polyfit oracle)
    t0, t1 = 2.0, 7.0
    s = np.linspace(t0, t1, 20001)

    def k(x):
        return -0.4 + 0.3 * np.sin(1.3 * x) + 0.05 * x**2

    f = np.concatenate([[0.0], np.cumsum(0.5 * (k(s)[1:] + k(s)[:-1]) * np.diff(s))])
    slope = np.polyfit(s, f, 1)[0]
    kern = tr.ls_slope_kernel(s, t0, t1)
    assert np.trapezoid(kern, s) == pytest.approx(1.0, abs=1e-8)
    assert np.trapezoid(k(s) * kern, s) == pytest.approx(slope, rel=2e-4)  # O(h/W): discrete vs continuous
    # window_prediction on coarse instants: the same to the interpolation error
    pt = np.arange(0.0, 10.0, 0.05)
    kw, kmin, kmax = tr.window_prediction(pt, k(pt), t0, t1)
    assert kw == pytest.approx(slope, abs=2e-4)
    assert kmin == pytest.approx(k(s).min(), abs=1e-3) and kmax == pytest.approx(k(s).max(), abs=1e-3)
    # linear k: the kernel mean is k at the window centre, exactly
    kw_lin, _, _ = tr.window_prediction(pt, -1.0 + 0.1 * pt, t0, t1)
    assert kw_lin == pytest.approx(-1.0 + 0.1 * 4.5, abs=1e-12)
    with pytest.raises(InputError, match="t1 > t0"):
        tr.ls_slope_kernel(s, 3.0, 3.0)


def test_slow_variation_closed_form():
    t = np.linspace(0.0, 10.0, 101)
    lam = (-1.0 + 0.05 * t) + 3.0j  # d lambda/dt = 0.05 1/s^2
    eps, delta = tr.slow_variation(t, lam)
    np.testing.assert_allclose(eps, 0.05 / np.abs(lam) ** 2, rtol=1e-9)
    assert np.all(np.isnan(delta))
    # delta_period = T_f |dk/dt| ln10 / |lambda|: k = Re lambda / ln 10, T_f = 0.5 s
    _, d = tr.slow_variation(t, lam, lam.real / LN10, freq_hz=2.0)
    np.testing.assert_allclose(d, 0.5 * 0.05 / np.abs(lam), rtol=1e-9)
    # A(t) = (1 + 0.1 t) A: ||A'||/||A|| = 0.1/(1 + 0.1 t), twice for two such matrices
    A = (1.0 + 0.1 * t)[:, None, None] * np.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_allclose(tr.matrix_rate(t, A, A)[1:-1], 2 * 0.1 / (1.0 + 0.1 * t[1:-1]), rtol=1e-9)


def test_slowly_varying_k_window_and_integral():
    # k from -0.5 to -0.3 log10/s over 40 s: eps ~ 7e-5, slow everywhere, but over the whole
    # segment the frozen k ranges over more than 10 % of its mean (criterion 3)
    def k_fn(x):
        return -0.5 + 0.005 * x

    t, beta, pred = _synthetic(k_fn)
    windows, summary = tr.compare_along(t, beta, pred, segments=[(0.5, 39.5)])
    seg = windows[windows["kind"] == "segment"].iloc[0]
    assert seg["t1_s"] - seg["t0_s"] > 30.0  # a clean decay of 16 decades: the last two cut as a floor would be
    sliding = windows[windows["kind"] == "sliding"]
    assert len(sliding) >= 5
    assert sliding["slow"].all() and not windows["forced"].any()
    assert not seg["slow"] and seg["status"].startswith("slow variation fails: frozen k ranges")
    assert (windows["eps_max"] < 1e-3).all()
    # every window: the measured k is the kernel prediction (linear k: k at the centre) to 1 %
    centre = k_fn(0.5 * (windows["t0_s"] + windows["t1_s"]))
    np.testing.assert_allclose(windows["k_pred_window"], centre, atol=1e-6)
    assert np.all(np.abs(windows["k_jsbsim"] - windows["k_pred_window"]) <= 0.01 + 0.01 * np.abs(centre))
    assert windows["agree"].all()
    assert set(sliding["status"]) == {"agree"}
    # integrated amplification: exact int k dt against the measured change, to 0.02 decade
    for _, w in windows.iterrows():
        assert w["amp_meas_decades"] == pytest.approx(w["amp_pred_decades"], abs=0.02)
    assert summary["amp_agree"] and abs(summary["amp_diff_decades"]) < 0.02
    assert summary["n_slow"] == summary["n_slow_agree"] >= len(sliding)


def test_fast_change_is_flagged_and_the_integral_still_holds():
    # k jumps from -0.3 to +0.3 log10/s over ~0.5 s at t = 20 s: eps ~ 0.3 there
    def k_fn(x):
        return 0.3 * np.tanh((x - 20.0) / 0.25)

    t, beta, pred = _synthetic(k_fn, freq_osc_hz=0.5)
    assert pred["eps_adiabatic"].max() > 5 * tr.SLOW_EPS
    windows, summary = tr.compare_along(t, beta, pred, segments=[(0.5, 39.5)], window_s=4.0)
    over = windows[(windows["t0_s"] < 20.0) & (windows["t1_s"] > 20.0)]
    clear = windows[(windows["t1_s"] < 18.0) | (windows["t0_s"] > 22.0)]
    assert len(over) and len(clear)
    assert not over["slow"].any()
    assert all(s.startswith("slow variation fails") for s in over["status"])
    assert clear["slow"].all() and clear["agree"].all()
    # WKB: the amplitude follows exp(int lambda dt) across the jump
    assert summary["amp_agree"], summary
    assert summary["n_not_slow"] >= len(over)  # (and the auto window just after the jump: k ranges there)


def test_free_segments_from_kicks_and_override():
    dt = 0.001
    t = np.arange(0.0, 20.0, dt)
    y = np.zeros_like(t)
    for t_kick in (2.0, 11.0):  # a kick: 0 before, then a decay at -1 log10/s
        on = t >= t_kick
        y[on] += 0.1 * 10.0 ** (-(t[on] - t_kick)) * np.sin(9.0 * (t[on] - t_kick) + 0.2)
    segs, spans = tr.free_segments(t, y)
    assert len(spans) == 2
    assert spans[0][0] <= 2.0 <= spans[0][1] and spans[1][0] <= 11.0 <= spans[1][1]
    assert segs[-2][0] == pytest.approx(spans[0][1]) and segs[-2][1] == pytest.approx(spans[1][0])
    over, none = tr.free_segments(t, y, segments=[(3.0, 9.0)])
    assert over == [(3.0, 9.0)] and none == []
    with pytest.raises(InputError, match="t1 > t0"):
        tr.free_segments(t, y, segments=[(3.0, 2.0)])


def test_command_columns_give_the_segments():
    t = np.arange(0.0, 10.0, 0.01)
    hist = pd.DataFrame({"time_s": t, "phi_cmd_deg": np.where(t < 4.0, 0.0, np.minimum((t - 4.0) * 10.0, 30.0))})
    segs, spans = tr.free_segments(t, np.sin(t), history=hist)
    assert len(spans) == 1
    assert spans[0][0] == pytest.approx(4.0, abs=0.011) and spans[0][1] == pytest.approx(7.0 + 0.02, abs=0.011)
    assert segs[0][1] == pytest.approx(spans[0][0]) and segs[1][0] == pytest.approx(spans[0][1])


@pytest.mark.slow
def test_stability_along_constant_condition_default_vehicle():
    # a synthetic run at one condition whose beta decays at the frozen model's own slowest root:
    # the whole pipeline (linear_model at the instants, mechanism, segments=, windows) without JSBSim
    from hsv_jsbsim.stability.lateral import linear_model

    mach, alt, alpha = 10.0, 30000.0, 2.0
    model = linear_model("htv2_like", mach, alt, alpha, "full")
    lam = np.linalg.eigvals(model.A0)
    ls = lam[np.argmax(lam.real)]
    dt = 0.01
    t = np.arange(0.0, 8.0, dt)
    beta = 0.1 * np.real(np.exp(ls * t))
    n = t.size
    hist = pd.DataFrame(
        {
            "time_s": t,
            "beta_deg": beta,
            "mach": np.full(n, mach),
            "altitude_m": np.full(n, alt),
            "alpha_deg": np.full(n, alpha),
            "phi_deg": np.zeros(n),
            "elevator_pos_deg": np.zeros(n),
            "qbar_Pa": np.full(n, float(model.derivatives["qbar_Pa"])),
            "surfaces_at_stop": np.zeros(n),
        }
    )
    hist.attrs = {"aircraft": "htv2_like", "fluctuation": None}
    fr = tr.stability_along(hist, sample_s=0.2, segments=[(0.5, 6.0)])
    k0 = ls.real / LN10
    np.testing.assert_allclose(fr["k_unforced_log10_per_s"], k0, rtol=1e-9)
    np.testing.assert_allclose(fr["k_forced_log10_per_s"], k0, rtol=1e-9)
    assert (fr["k_forced_method"] == "unforced").all()
    assert set(fr["mechanism"]) <= {"stable", "control_saturation"}
    w = tr.windows_frame(fr)
    assert len(w) >= 1 and (w["t0_s"] >= 0.5).all() and (w["t1_s"] <= 6.0 + 1e-9).all()
    auto = w[w["kind"] == "auto"].iloc[0]
    assert auto["k_jsbsim"] == pytest.approx(k0, rel=0.01)
    assert auto["slow"] and auto["agree"]
    assert fr.attrs["summary"]["amp_agree"]
    assert fr.attrs["injection_alpha_deg"] is None  # the injection follows alpha
    hist.attrs["injection_follows_alpha"] = False  # a run whose injection kept its start alpha
    assert tr.stability_along(hist, sample_s=1.0, segments=[(0.5, 6.0)]).attrs["injection_alpha_deg"] == alpha
    with pytest.raises(InputError, match="sample_s"):
        tr.stability_along(hist, sample_s=0.0)
    bad = hist.copy()
    bad.attrs = {"aircraft": "nonexistent_vehicle"}
    with pytest.raises(InputError, match="no known vehicle"):
        tr.stability_along(bad)


def test_forced_growth_on_the_paper_model_is_the_1dof_equation():
    # assumptions="paper" is beta'' + (a + b g) beta = 0 exactly: the 4-state Floquet k is the
    # Hill-method 1-DOF k, and the 4-state small-noise broadband exponent is the 1-DOF
    # small-noise formula on the paper's a, b (independent routes to one number)
    from hsv_jsbsim.prms.signals import FluctuationSpec
    from hsv_jsbsim.stability import mathieu
    from hsv_jsbsim.stability.lateral import linear_model

    model = linear_model("htv2_like", np.array([8.0, 10.0]), np.array([25000.0, 30000.0]), 1.0, "paper")
    a, b = model.coefficients.a, model.coefficients.b
    sine = FluctuationSpec.from_dict({"model": "sine", "freq_hz": 1.0, "scale": 3.0})
    k, method, valid = tr.forced_growth(model, sine)
    assert method == "floquet 4-state" and valid.all()
    np.testing.assert_allclose(k, mathieu.growth_rate(a, 3.0 * b, 1.0), atol=1e-7)
    bb = FluctuationSpec.from_dict({"model": "broadband", "scale": 50.0})
    k, method, valid = tr.forced_growth(model, bb, tau_s=0.01)
    assert method == tr.BROADBAND_METHOD and valid.shape == k.shape
    ref = mathieu.asymptotic_lyapunov(a, 50.0 * b, {"model": "ou", "tau_s": 0.01, "variance": 1.0})
    assert np.all(ref > 0)
    np.testing.assert_allclose(k, ref, rtol=1e-6)
    with pytest.raises(InputError, match="tau_s"):
        tr.forced_growth(model, bb)
    k0, method, _ = tr.forced_growth(model, None)
    assert method == "unforced"
    np.testing.assert_allclose(k0, np.linalg.eigvals(model.A0).real.max(-1) / LN10)


def test_a_short_decay_into_a_floor_is_cut_and_a_clean_one_is_not():
    """A free segment that starts late decays only 2.6 decades before the floor of the difference
    to its baseline, then sits flat on it (the pull-up script): it is cut where it comes within
    2 decades of the floor (before, the 19 s of floor were fitted as k = -0.05 against a
    frozen -0.88, 'disagree'); a clean exponential of the same 2.6 decades keeps all of it."""
    t = np.arange(0.0, 21.0, 0.01)
    clean = 10.0 ** (-6.2 - 0.9 * t) * (1.0 + 0.3 * np.sin(2.0 * np.pi * t))
    floored = clean + 10.0**-8.8 * (1.0 + 0.01 * np.sin(0.3 * t))
    end_f, level = tr._floor_cut(t, floored)
    assert level is not None and level == pytest.approx(-8.8, abs=0.1)
    assert 0.5 < end_f < 1.5  # within 2 decades of the floor: about 0.7 s after the start
    t_c = t[t <= 2.9]
    end_c, level_c = tr._floor_cut(t_c, clean[: t_c.size])
    assert level_c is None and end_c == t_c[-1]
