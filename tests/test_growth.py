"""Tests of hsv_jsbsim.stability.growth against exact solutions.

The reference growth rate is the Floquet exponent computed here from the monodromy matrix of
the Mathieu equation beta'' + (a + b sin(2 pi f t)) beta = 0, integrated over one period with
scipy's DOP853 at rtol 1e-12 (an independent algorithm: two fundamental solutions over one
period, eigenvalues of the 2x2 matrix); the time histories fed to the estimator are separate
DOP853 solutions at rtol 1e-10, atol 1e-14 sampled every millisecond, as a JSBSim run would be
(tests/growth_records.py).
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from growth_records import floquet_k, mathieu_history, nonlinear_mathieu_history
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability.growth import GrowthWarning, estimate_growth, growth_rate

# (a [1/s^2], b [1/s^2], f [Hz]): first tongue (a near (pi f)^2), its edge, second tongue
# (a near (2 pi f)^2), a damped case and a 10 Hz case
UNSTABLE = [
    (9.87, 3.0, 1.0, 0.0),
    (12.0, 5.0, 1.0, 0.0),
    (9.87, 1.0, 1.0, 0.0),
    (39.5, 10.0, 1.0, 0.0),
    (42.0, 20.0, 1.0, 0.0),
    (9.87, 4.0, 1.0, 0.1),
    (987.0, 200.0, 10.0, 0.0),
]


@pytest.mark.parametrize("a, b, f, c", UNSTABLE)
def test_stroboscopic_recovers_floquet_k(a, b, f, c):
    k_exact = floquet_k(a, b, f, c)
    assert k_exact > 0.005
    t, beta = mathieu_history(a, b, f, duration_s=min(20.0, 200.0 / f), damping=c)
    est = estimate_growth(t, beta, freq_hz=f)
    assert est.method == "stroboscopic"
    assert not est.too_short
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=1e-3)
    assert growth_rate(t, np.degrees(beta), freq_hz=f) == pytest.approx(k_exact, rel=1e-3)
    # the first tongue has negative real multipliers, the second positive ones
    m = est.multipliers[0]
    assert abs(m.imag) < 1e-6 * abs(m)


@pytest.mark.parametrize("a, b", [(8.0, 2.0), (5.0, 0.0), (20.0, 3.0)])
def test_stroboscopic_zero_on_stable_undamped(a, b):
    assert abs(floquet_k(a, b, 1.0)) < 1e-9
    t, beta = mathieu_history(a, b, 1.0, duration_s=20.0)
    assert abs(growth_rate(t, beta, freq_hz=1.0)) < 1e-5


def test_stroboscopic_independent_of_window_start_and_sampling():
    a, b = 12.0, 5.0
    k_exact = floquet_k(a, b, 1.0)
    t, beta = mathieu_history(a, b, 1.0, duration_s=20.0)
    k_late = growth_rate(t, beta, freq_hz=1.0, window_s=(3.37, 20.0))
    assert k_late == pytest.approx(k_exact, rel=1e-3)
    # irregular sampling (every third sample dropped)
    keep = np.arange(t.size) % 3 != 1
    assert growth_rate(t[keep], beta[keep], freq_hz=1.0) == pytest.approx(k_exact, rel=1e-3)


def test_envelope_methods_are_biased_near_tongue_edge_but_stroboscopic_is_not():
    # the motivation for the stroboscopic fit: close to the tongue edge the paper's end-point
    # ratio is off by several per cent, the one-period map is not
    a, b = 39.5, 10.0
    k_exact = floquet_k(a, b, 1.0)
    t, beta = mathieu_history(a, b, 1.0, duration_s=20.0)
    k_paper = growth_rate(t, beta, freq_hz=1.0, method="paper")
    assert abs(k_paper - k_exact) > 0.1 * k_exact
    assert growth_rate(t, beta, freq_hz=1.0) == pytest.approx(k_exact, rel=1e-3)


def test_norm_fit_on_exponential_oscillation():
    # beta = exp(sigma t) cos(omega t): exact k = sigma / ln 10
    t = np.arange(0.0, 30.0, 1e-3)
    for sigma in (0.2, 0.0, -0.1):
        beta = np.exp(sigma * t) * np.cos(7.0 * t + 0.3)
        est = estimate_growth(t, beta)
        assert est.method == "norm"
        assert est.k_log10_per_s == pytest.approx(sigma / np.log(10.0), abs=2e-4)
        assert not est.too_short


def test_norm_fit_on_random_parametric_oscillator():
    # beta'' + (a + eps xi(t)) beta = 0 with a piecewise-constant random stiffness: the fit
    # reports a finite slope with a standard error, and a good R^2 on a growing case
    rng = np.random.default_rng(3)
    a, dt = 25.0, 0.01
    t = np.arange(0.0, 200.0, dt)
    xi = rng.standard_normal(t.size) * 10.0
    x, v = 1.0, 0.0
    out = np.empty(t.size)
    for n in range(t.size):  # test-only reference integrator (symplectic Euler)
        out[n] = x
        v -= (a + xi[n]) * x * dt
        x += v * dt
    est = estimate_growth(t, out)
    assert np.isfinite(est.k_log10_per_s) and est.spread_log10_per_s > 0
    assert est.n_periods > 100


def test_paper_definition_is_literal():
    t = np.linspace(0.0, 12.0, 5001)
    beta = np.exp(0.4 * t) * np.cos(3.0 * t)
    expected = np.log10(abs(beta[-1]) / abs(beta[0])) / 12.0
    assert growth_rate(t, beta, freq_hz=1.0, method="paper") == pytest.approx(expected, rel=1e-12)


def test_too_short_is_flagged_and_too_few_periods_refused():
    t, beta = mathieu_history(12.0, 5.0, 1.0, duration_s=5.0)
    with pytest.warns(GrowthWarning):
        est = estimate_growth(t, beta, freq_hz=1.0)
    assert est.too_short and est.n_periods == pytest.approx(5.0)
    with pytest.raises(InputError, match="periods"):
        growth_rate(t[t <= 2.5], beta[t <= 2.5], freq_hz=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t, beta = mathieu_history(12.0, 5.0, 1.0, duration_s=12.0)
        assert not estimate_growth(t, beta, freq_hz=1.0).too_short


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_s": [0, 1, 2], "beta": [1, 2]}, "same length"),
        ({"time_s": np.r_[0.0, np.arange(10.0)], "beta": np.ones(11)}, "increasing"),
        ({"time_s": [], "beta": []}, "empty"),
        ({"time_s": np.arange(20.0), "beta": np.full(20, 0.3)}, "constant"),
        ({"time_s": np.arange(20.0), "beta": np.zeros(20)}, "constant"),
        ({"time_s": np.arange(20.0), "beta": np.full(20, np.nan)}, "NaN"),
        ({"time_s": np.arange(5.0), "beta": np.arange(5.0)}, "at least 8 samples"),
        (
            {"time_s": np.arange(20.0), "beta": np.r_[np.cos(np.arange(5.0)), np.full(15, np.nan)]},
            "at least 8 samples.*not finite from t = 5",
        ),
        ({"time_s": np.arange(20.0), "beta": np.r_[np.nan, np.cos(np.arange(19.0))]}, "first sample"),
        ({"time_s": np.arange(20.0), "beta": np.ones(20), "method": "slope"}, "unknown"),
        ({"time_s": np.arange(20.0), "beta": np.ones(20), "freq_hz": 0.0}, "positive"),
        ({"time_s": np.arange(20.0), "beta": np.ones(20), "method": "stroboscopic"}, "freq_hz"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        growth_rate(**kwargs)


def _slow_real_mode_record(f_hz=1.0, duration_s=20.0):
    """beta(t) of x' = (A0 + A1 sin(2 pi f t)) x, a 4-state periodic system whose slowest Floquet
    mode is real and decays slowly (A0: -0.03 1/s real, -4 +- 20j, -60, mixed by a fixed change
    of coordinates), solved by solve_ivp (DOP853, rtol 1e-12); returns (t, beta, exact k) with k
    from the monodromy matrix (independent solve_ivp over one period)."""

    D = np.zeros((4, 4))
    D[0, 0] = -0.03
    D[1, 1], D[1, 2], D[2, 1], D[2, 2] = -4.0, 20.0, -20.0, -4.0
    D[3, 3] = -60.0
    rng = np.random.default_rng(11)
    T = rng.normal(size=(4, 4)) + 3.0 * np.eye(4)
    A0 = T @ D @ np.linalg.inv(T)
    A1 = 0.05 * (T @ rng.normal(size=(4, 4)) @ np.linalg.inv(T))
    w = 2.0 * np.pi * f_hz

    def rhs(t, y):
        return ((A0 + A1 * np.sin(w * t)) @ y.reshape(4, -1)).ravel()

    mono = solve_ivp(rhs, (0.0, 1.0 / f_hz), np.eye(4).ravel(), method="DOP853", rtol=1e-12, atol=1e-14)
    mult = np.linalg.eigvals(mono.y[:, -1].reshape(4, 4))
    lead = mult[np.argmax(np.abs(mult))]
    t = np.arange(0.0, duration_s + 5e-4, 1e-3)
    sol = solve_ivp(rhs, (0.0, duration_s), [1.0, 0.5, -0.3, 0.2], method="DOP853", rtol=1e-12, atol=1e-15, t_eval=t)
    return t, sol.y[0], float(np.log10(np.abs(lead)) * f_hz), lead


@pytest.mark.parametrize("f_hz", [1.0, 10.0])
def test_slow_real_mode_is_ill_conditioned_and_recovered(f_hz, monkeypatch):
    """A slow non-oscillating decaying mode (Floquet multiplier real, k about -0.013 log10/s):
    the (beta, beta') pairs are collinear, which the estimate flags (condition > COND_MAX); its
    k is the exact one, from the 2-D map where it agrees with the scalar map and from the scalar
    map (``stroboscopic-1d``) otherwise -- forced here -- both within 0.1 %."""
    from hsv_jsbsim.stability import growth

    t, beta, k_exact, lead = _slow_real_mode_record(f_hz)
    assert abs(lead.imag) < 1e-9 and -0.02 < k_exact < -0.005  # a slow real decaying mode
    sel = t >= 2.0  # the fast modes have decayed
    est = growth.estimate_growth(t[sel], beta[sel], freq_hz=f_hz)
    assert est.condition > growth.COND_MAX
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=1e-3)
    monkeypatch.setattr(growth, "AGREE_REL", -1.0)  # never accept the 2-D result: the fallback
    est1 = growth.estimate_growth(t[sel], beta[sel], freq_hz=f_hz)
    assert est1.method == "stroboscopic-1d"
    assert est1.k_log10_per_s == pytest.approx(k_exact, rel=1e-3)
    assert abs(est1.multipliers[0]) == pytest.approx(abs(lead), rel=1e-4)


def test_oscillation_is_well_conditioned():
    """A damped Mathieu oscillation fills the (beta, beta') plane: condition well under COND_MAX."""
    from hsv_jsbsim.stability import growth

    t, beta = mathieu_history(20.0, 3.0, 1.0, duration_s=20.0, damping=0.2)
    est = growth.estimate_growth(t, beta, freq_hz=1.0)
    assert est.method == "stroboscopic" and est.condition < growth.COND_MAX


# ---------------------------------------------------------------------------------------------
# The window, the interval and the verdict (issue 13): exact Mathieu records (solve_ivp, rtol
# 1e-10, atol 1e-14) spoilt as flight records are -- floors, noise, initial transients,
# saturation, divergence -- against the exact Floquet exponent.

K_REL = 0.01  # stated tolerance on k against the exact Floquet exponent, spoilt records


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GrowthWarning)
        return fn(*args, **kwargs)


def _fast_mode(t, amplitude):
    """An initial transient: a fast decaying extra mode (40 rad/s, 4 decades per second)."""
    return amplitude * np.exp(-4.0 * np.log(10.0) * t) * np.cos(40.0 * t)


@pytest.mark.parametrize("freq_hz", [1.0, None])
def test_decay_into_a_floor(freq_hz):
    """A damped Mathieu decay (about 13 decades in 20 s) onto a floor of 1e-8 times a random
    constant-ish offset plus white noise: the fit stops above the floor and gets k."""
    a, b, c = 20.0, 3.0, 3.0
    k_exact = floquet_k(a, b, 1.0, c)
    t, beta = mathieu_history(a, b, 1.0, 20.0, dt_s=0.01, damping=c)
    rng = np.random.default_rng(5)
    floor = 1e-8 * rng.uniform(1.0, 3.0) * (1.0 + 0.1 * np.sin(0.3 * t)) + 1e-10 * rng.standard_normal(t.size)
    est = _quiet(estimate_growth, t, beta + floor, freq_hz=freq_hz)
    assert k_exact < -0.5
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=K_REL)
    lo, hi = est.k_ci_log10_per_s
    assert lo <= k_exact <= hi and hi < 0
    assert est.verdict == "decaying"
    assert est.window_s[1] < 15.0 and "floor" in est.reason
    # the whole record, forced, is fooled by the floor: what the automatic window prevents
    k_whole = _quiet(growth_rate, t, beta + floor, freq_hz=freq_hz, window_s=(0.0, 20.0))
    assert abs(k_whole - k_exact) > 0.1 * abs(k_exact)


@pytest.mark.parametrize("freq_hz", [1.0, None])
def test_growth_after_a_transient_into_saturation(freq_hz):
    """Inside the first tongue, with a fast extra mode at the start and a tanh saturation at
    1e-2 (a bounded oscillation after the growth): the window skips both."""
    a, b = 9.87, 3.0
    k_exact = floquet_k(a, b, 1.0)
    t, beta = mathieu_history(a, b, 1.0, 40.0, dt_s=0.01, x0=(1e-5, 0.0))
    spoilt = 1e-2 * np.tanh((beta + _fast_mode(t, 3e-3)) / 1e-2)
    rng = np.random.default_rng(6)
    spoilt = spoilt + 1e-9 * rng.standard_normal(t.size)
    est = _quiet(estimate_growth, t, spoilt, freq_hz=freq_hz)
    assert k_exact > 0.1
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=K_REL)
    lo, hi = est.k_ci_log10_per_s
    assert lo <= k_exact <= hi and lo > 0
    assert est.verdict == "growing"
    assert est.window_s[0] > 0.3 and "transient" in est.reason
    inside = (t >= est.window_s[0]) & (t <= est.window_s[1])
    assert "saturation" in est.reason and np.max(np.abs(spoilt[inside])) < 1.5e-3
    # the bounded oscillation is reported with its amplitude: the block peaks of tanh-limited
    # beta sit just under the limit 1e-2 (never above it)
    assert est.saturated and 0.7e-2 < est.plateau_amplitude <= 1e-2


def test_no_plateau_in_a_decay_or_a_pure_growth():
    """A decay onto a floor and an unbounded growth are not saturated (NaN amplitude)."""
    t, beta = mathieu_history(20.0, 3.0, 1.0, 20.0, dt_s=0.01, damping=3.0)
    est = _quiet(estimate_growth, t, beta + 1e-9, freq_hz=1.0)
    assert not est.saturated and np.isnan(est.plateau_amplitude)
    t, beta = mathieu_history(9.87, 3.0, 1.0, 20.0, dt_s=0.01, x0=(1e-5, 0.0))
    est = _quiet(estimate_growth, t, beta, freq_hz=1.0)
    assert not est.saturated and np.isnan(est.plateau_amplitude)


def test_divergence_to_nan_is_fitted_up_to_the_first_nan():
    a, b = 12.0, 5.0
    k_exact = floquet_k(a, b, 1.0)
    t, beta = mathieu_history(a, b, 1.0, 20.0, dt_s=0.01)
    beta = beta.copy()
    beta[t > 14.0] = np.nan
    est = _quiet(estimate_growth, t, beta, freq_hz=1.0)
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=1e-3)
    assert est.window_s[1] <= 14.0 and est.verdict == "growing"
    assert "not finite from t = 14.01 s" in est.reason and "first non-finite" in est.reason


@pytest.mark.parametrize("a, b", [(20.0, 3.0), (8.0, 2.0)])
def test_stable_undamped_is_neutral(a, b):
    """k = 0 exactly (stable undamped Mathieu): the interval lies in the neutral band."""
    from hsv_jsbsim.stability.growth import K_NEUTRAL_LOG10_PER_S

    assert abs(floquet_k(a, b, 1.0)) < 1e-9
    t, beta = mathieu_history(a, b, 1.0, 20.0, dt_s=0.01)
    rng = np.random.default_rng(7)
    noisy = beta + 1e-4 * np.max(np.abs(beta)) * rng.standard_normal(t.size)
    est = estimate_growth(t, noisy, freq_hz=1.0)
    lo, hi = est.k_ci_log10_per_s
    assert -K_NEUTRAL_LOG10_PER_S <= lo <= 0.0 <= hi <= K_NEUTRAL_LOG10_PER_S, est
    assert est.verdict == "neutral"
    # without the forcing frequency the state norm keeps the quasi-periodic Floquet ripple: the
    # interval is wider, but holds 0 and never gives a sign
    est = estimate_growth(t, noisy)
    assert est.k_ci_log10_per_s[0] <= 0.0 <= est.k_ci_log10_per_s[1]
    assert est.verdict in ("neutral", "undetermined")


def test_undamped_oscillation_is_neutral_without_forcing_frequency():
    t = np.arange(0.0, 30.0, 0.01)
    rng = np.random.default_rng(12)
    est = estimate_growth(t, np.cos(7.0 * t + 0.2) + 1e-4 * rng.standard_normal(t.size))
    assert est.method == "norm" and est.verdict == "neutral", est


def test_weak_growth_in_heavy_noise_is_undetermined():
    """Near a tongue edge (k about +0.01 log10/s) with noise as large as the signal over 8
    periods: the interval straddles 0, the verdict is undetermined, not a confident sign."""
    a, b = 9.87, 0.25
    k_exact = floquet_k(a, b, 1.0)
    assert 0.0 < k_exact < 0.03
    t, beta = mathieu_history(a, b, 1.0, 8.0, dt_s=0.01)
    rng = np.random.default_rng(8)
    n_undetermined = 0
    for _ in range(10):
        est = _quiet(estimate_growth, t, beta + 0.5 * np.max(np.abs(beta)) * rng.standard_normal(t.size), freq_hz=1.0)
        n_undetermined += est.verdict == "undetermined"
        assert est.verdict != "decaying"
    assert n_undetermined >= 8


@pytest.mark.slow
def test_interval_coverage_stroboscopic():
    """Over 120 noisy copies of an exact damped Mathieu record the 95 % interval holds the exact
    Floquet k in 90-99.5 % of cases (the jackknife standard error is honest)."""
    a, b, c = 20.0, 3.0, 0.3
    k_exact = floquet_k(a, b, 1.0, c)
    t, beta = mathieu_history(a, b, 1.0, 12.0, dt_s=0.01, damping=c)
    rng = np.random.default_rng(9)
    noise = 2e-5 * np.max(np.abs(beta)) * rng.standard_normal((120, t.size))
    ests = [_quiet(estimate_growth, t, beta + e, freq_hz=1.0, window_s=(0.0, 12.0)) for e in noise]
    ci = np.array([e.k_ci_log10_per_s for e in ests])
    cover = np.mean((ci[:, 0] <= k_exact) & (k_exact <= ci[:, 1]))
    print(
        f"stroboscopic 95 % interval coverage {cover:.3f}, median half-width "
        f"{np.median(np.diff(ci, axis=1)) / 2:.2e} log10/s, k exact {k_exact:.5f}"
    )
    assert 0.90 <= cover <= 0.995


def test_interval_coverage_norm():
    """Same for the state-norm fit on beta = exp(sigma t) cos(omega t) + white noise."""
    sigma, omega = -0.3, 9.0
    k_exact = sigma / np.log(10.0)
    t = np.arange(0.0, 10.0, 0.01)
    beta = np.exp(sigma * t) * np.cos(omega * t + 0.4)
    rng = np.random.default_rng(10)
    noise = 1e-3 * rng.standard_normal((120, t.size))
    ests = [_quiet(estimate_growth, t, beta + e, window_s=(0.0, 10.0)) for e in noise]
    ci = np.array([e.k_ci_log10_per_s for e in ests])
    cover = np.mean((ci[:, 0] <= k_exact) & (k_exact <= ci[:, 1]))
    print(
        f"norm 95 % interval coverage {cover:.3f}, median half-width {np.median(np.diff(ci, axis=1)) / 2:.2e} log10/s"
    )
    assert 0.90 <= cover <= 0.995


def _jsbsim_like_decay(dt_s=0.01, duration_s=20.0, k=-1.43, seed=13):
    """The shape of the default JSBSim record at 20 km, Mach 10: a Dutch-roll decay at k from
    1 deg onto a floor that creeps from 1.4e-8 to 4.6e-8 deg, with a 1 Hz forcing ripple."""
    t = np.arange(0.0, duration_s + dt_s / 2, dt_s)
    rng = np.random.default_rng(seed)
    decay = 10.0 ** (k * t) * np.cos(11.3 * t) * (1.0 + 0.02 * np.sin(2.0 * np.pi * t))
    floor = (1.4e-8 + 1.6e-9 * t) * (1.0 + 0.05 * rng.standard_normal(t.size))
    return t, decay + floor


def test_jsbsim_shaped_decay_onto_a_creeping_floor():
    """The record that fooled the old window (the whole-record fit gave -0.025): k within 1 %."""
    t, beta = _jsbsim_like_decay()
    for fr in (1.0, None):
        est = _quiet(estimate_growth, t, beta, freq_hz=fr)
        assert est.k_log10_per_s == pytest.approx(-1.43, rel=0.01), est
        assert est.verdict == "decaying" and est.window_s[1] < 6.0
    assert abs(_quiet(growth_rate, t, beta, freq_hz=1.0, window_s=(0.0, 20.0))) < 0.2


@pytest.mark.slow
def test_real_jsbsim_records():
    """The default simulate record at 20 km, Mach 10 and the yaw-kick script: k within 3 % of
    the 4-state lateral model's at the run's trim (-0.868 log10/s: the scheduled SAS's slowest
    root), decaying, without a window.  The record is overdamped (four real roots): it decays at
    -2.7 log10/s for the first 1.5 s (the fast roots), then at the slowest root's rate; a window
    that kept the transient gave -1.12."""
    pytest.importorskip("jsbsim")
    from pathlib import Path

    from hsv_jsbsim.jsbsim.simulation import run_script, simulate
    from hsv_jsbsim.stability.lateral import linear_model
    from hsv_jsbsim.vehicle.geometry import default_vehicle

    root = Path(__file__).resolve().parents[1]
    first = simulate(default_vehicle(), 20000.0, 10.0)
    at = first.attrs
    k_lat = float(
        linear_model(
            default_vehicle(), 10.0, 20000.0, at["alpha_trim_deg"], elevator_deg=at["elevator_trim_deg"]
        ).growth_rate(1.0, 0.0)
    )
    assert k_lat == pytest.approx(-0.868, abs=0.005)
    records = [first, run_script(root / "scripts" / "htv2_like_20km_mach10_yaw_kick.xml", root_dir=root)]
    for n, df in enumerate(records):
        est = _quiet(estimate_growth, df["time_s"].to_numpy(), df["beta_deg"].to_numpy())
        print(f"JSBSim record: k {est.k_log10_per_s:.4f} {est.k_ci_log10_per_s}, {est.verdict}: {est.reason}")
        assert est.verdict == "decaying"
        if n == 0:  # 1 deg of sideslip at the run's own trim: 7 decades above the floor
            assert est.k_log10_per_s == pytest.approx(k_lat, rel=0.03)
        else:  # the script's kick: 5 decades above the offset its trim leaves; the interval says so
            lo, hi = est.k_ci_log10_per_s
            assert lo <= k_lat <= hi and est.k_log10_per_s == pytest.approx(k_lat, rel=0.1)


@pytest.mark.parametrize("freq_hz, dt_s", [(1.0, 0.01), (10.0, 0.002)])
def test_decay_reaching_a_floor_in_its_last_cycle(freq_hz, dt_s):
    """The shape of the full-physics JSBSim records at 20 km, Mach 10 (sine, scale 1): a clean
    decay from 1 deg at -1.42 log10/s over 7.7 decades onto a round-off floor of ~1.4e-8 reached
    only 0.4 s before the end (too short for a piece of the envelope).  The one-period map's
    white-error interval was +-25 (1 Hz) and +-1e5 log10/s (10 Hz), "undetermined", and at 10 Hz
    the floor's pairs pulled k to -1.55; the exact Floquet k, "decaying", a tight interval."""
    a, b, c = 230.0, 20.0, 2.0 * 1.42 * np.log(10.0)
    k_exact = floquet_k(a, b, freq_hz, c)
    t, beta = mathieu_history(a, b, freq_hz, 5.95, dt_s=dt_s, damping=c, x0=(1.0, 0.0))
    rng = np.random.default_rng(3)
    floor = -1.4e-8 * (1.0 + 0.3 * np.sin(0.7 * t)) + 2e-10 * rng.standard_normal(t.size)
    assert 5.4 < t[np.flatnonzero(np.abs(beta) > 1.4e-8)[-1]] < 5.6  # the floor's last 0.4 s
    est = _quiet(estimate_growth, t, beta + floor, freq_hz=freq_hz)
    print(f"{freq_hz:g} Hz: k {est.k_log10_per_s:.5f} (exact {k_exact:.5f}) {est.k_ci_log10_per_s}: {est.reason}")
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=K_REL)
    lo, hi = est.k_ci_log10_per_s
    assert lo <= k_exact <= hi < 0.0 and hi - lo < 0.1 * abs(k_exact)
    assert est.verdict == "decaying"
    assert "floor" in est.reason and est.window_s[1] < 5.0


def test_growth_into_a_bounded_beat():
    """The shape of the paper-mode JSBSim record at scale 35: a parametric growth from 0.01 at the
    Floquet k that a hardening cubic term detunes into a beat between about 0.02 and 0.84 (the
    envelope swings by more than a decade, never settling).  The old window fitted a decaying
    stretch at the end, between two beats ("undetermined"; "decaying" on the JSBSim record); the
    growth is the exponential, the beat a saturation."""
    a, b = 66.24, 77.92
    k_exact = floquet_k(a, b, 1.0)
    t, beta = nonlinear_mathieu_history(a, b, 1.0, 60.0, cubic=0.1)
    late = t > 10.0
    block_peaks = np.abs(beta[late]).reshape(-1, 100).max(axis=1)
    assert np.log10(block_peaks.max() / block_peaks.min()) > 1.0  # a beat, not a plateau
    est = _quiet(estimate_growth, t, beta, freq_hz=1.0)
    print(f"beat: k {est.k_log10_per_s:.5f} (exact {k_exact:.5f}) {est.k_ci_log10_per_s}: {est.reason}")
    assert est.k_log10_per_s == pytest.approx(k_exact, rel=0.02)
    lo, hi = est.k_ci_log10_per_s
    assert 0.0 < lo <= k_exact <= hi
    assert est.verdict == "growing" and est.window_s[1] < 8.0
    assert est.saturated and "bounded oscillation" in est.reason
    assert est.plateau_amplitude == pytest.approx(np.max(np.abs(beta)), rel=0.2)


def test_bounded_beat_is_not_confused_with_a_decay_or_a_growth():
    """Neither a growth followed by a decay of many decades, nor a pure growth, is a saturation."""
    t, beta = mathieu_history(9.87, 3.0, 1.0, 30.0, dt_s=0.01, x0=(1e-5, 0.0))
    pulse = beta * np.where(t < 15.0, 1.0, 10.0 ** (-0.6 * (t - 15.0)))
    for record in (beta, pulse):
        est = _quiet(estimate_growth, t, record, freq_hz=1.0)
        assert not est.saturated, est
