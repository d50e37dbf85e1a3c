"""Tests of hsv_jsbsim.stability.growth against exact solutions.

The reference growth rate is the Floquet exponent computed here from the monodromy matrix of
the Mathieu equation beta'' + (a + b sin(2 pi f t)) beta = 0, integrated over one period with
scipy's DOP853 at rtol 1e-12 (an independent algorithm: two fundamental solutions over one
period, eigenvalues of the 2x2 matrix); the time histories fed to the estimator are separate
DOP853 solutions at rtol 1e-11 sampled every millisecond, as a JSBSim run would be.
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability.growth import GrowthWarning, estimate_growth, growth_rate


def mathieu_history(a, b, freq_hz, duration_s, dt_s=1e-3, damping=0.0, x0=(np.radians(1.0), 0.0)):
    w = 2.0 * np.pi * freq_hz

    def rhs(t, x):
        return [x[1], -damping * x[1] - (a + b * np.sin(w * t)) * x[0]]

    t = np.arange(0.0, duration_s + dt_s / 2, dt_s)
    sol = solve_ivp(rhs, (0.0, t[-1]), x0, t_eval=t, rtol=1e-11, atol=1e-15, method="DOP853")
    return sol.t, sol.y[0]


def floquet_k(a, b, freq_hz, damping=0.0):
    """log10 of the largest Floquet multiplier modulus per second, from the monodromy matrix."""
    w = 2.0 * np.pi * freq_hz
    period = 1.0 / freq_hz

    def rhs(t, x):
        c = a + b * np.sin(w * t)
        return [x[1], -damping * x[1] - c * x[0], x[3], -damping * x[3] - c * x[2]]

    sol = solve_ivp(rhs, (0.0, period), [1.0, 0.0, 0.0, 1.0], rtol=1e-12, atol=1e-15,
                    method="DOP853")
    monodromy = sol.y[:, -1].reshape(2, 2).T
    return np.log10(np.max(np.abs(np.linalg.eigvals(monodromy)))) / period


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
        ({"time_s": np.arange(10.0), "beta": np.r_[np.ones(9), np.nan]}, "not finite"),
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
    from scipy.integrate import solve_ivp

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
    sol = solve_ivp(rhs, (0.0, duration_s), [1.0, 0.5, -0.3, 0.2], method="DOP853", rtol=1e-12, atol=1e-15,
                    t_eval=t)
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
