"""Tests of the Mathieu stability toolkit (issue 4) against independent oracles.

Oracles: scipy ``solve_ivp`` (DOP853, rtol 1e-12) monodromy matrices, exact solutions for b = 0,
``scipy.special.mathieu_a/mathieu_b`` for q < 10, numerical Fourier integrals of R(tau), and the
small-noise stochastic-averaging formula.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.special import mathieu_a, mathieu_b

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import mathieu as m
from hsv_jsbsim.stability._core import hill
from hsv_jsbsim.stability._core.broadband import autocorrelation, sample_paths

LN10 = np.log(10.0)


def ivp_monodromy(a, b, f, c=0.0, extra=(), period=None):
    """Monodromy of beta'' + c beta' + (a + b sin 2 pi f t + sum b_j sin(2 pi f_j t)) beta = 0."""
    w = 2 * np.pi * f
    T = 1.0 / f if period is None else period

    def rhs(t, y):
        q = a + b * np.sin(w * t) + sum(bj * np.sin(2 * np.pi * fj * t) for bj, fj in extra)
        return [y[1], -q * y[0] - c * y[1], y[3], -q * y[2] - c * y[3]]

    sol = solve_ivp(rhs, (0.0, T), [1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[:, -1].reshape(2, 2).T, T


def ivp_k(a, b, f, c=0.0, **kw):
    M, T = ivp_monodromy(a, b, f, c, **kw)
    return np.log(np.max(np.abs(np.linalg.eigvals(M)))) / (T * LN10)


# ------------------------------------------------------------------ exact cases and identities
@pytest.mark.parametrize("method", ["floquet", "magnus"])
def test_b_zero_exact(method):
    f = 1.0
    a_pos = np.array([0.5, 20.0, 117.0, 3000.0])
    assert np.all(m.growth_rate(a_pos, 0.0, f, method=method) == pytest.approx(0.0, abs=1e-12))
    # tongue tips a = (pi n f)^2 are double multipliers mu = +-1: k = arccosh(|tr|/2) has
    # sqrt(rounding) sensitivity there, so ~1e-8 is the attainable zero
    tips = (np.pi * f * np.arange(1, 5)) ** 2
    assert np.all(m.growth_rate(tips, 0.0, f, method=method) == pytest.approx(0.0, abs=1e-7))
    a_neg = np.array([-0.1, -4.0, -10.0, -250.0])
    k = m.growth_rate(a_neg, 0.0, f, method=method)
    np.testing.assert_allclose(k, np.sqrt(-a_neg) / LN10, rtol=1e-9)


def test_very_unstable_does_not_overflow():
    k = m.growth_rate([-1e7, -4e6], [0.0, 1e3], 1.0)
    np.testing.assert_allclose(k, np.sqrt([1e7, 4e6]) / LN10, rtol=1e-6)


def test_floquet_against_solve_ivp():
    rng = np.random.default_rng(7)
    pts = [(rng.uniform(-10, 120), rng.uniform(0, 120), 1.0) for _ in range(12)]
    pts += [
        (40.0, 30.0, 1.0),
        (9.87, 5.0, 1.0),
        (-10.0, 50.0, 1.0),
        (0.3, 100.0, 1.0),
        (500.0, 400.0, 1.0),
        (4000.0, 9000.0, 10.0),
        (-3.0, 120.0, 10.0),
        (5e4, 2e4, 100.0),
        (3000.0, 2500.0, 1.0),
    ]
    a, b, f = (np.array(x) for x in zip(*pts, strict=True))
    k_ref = np.array([ivp_k(*p) for p in pts])
    np.testing.assert_allclose(m.growth_rate(a, b, f), k_ref, rtol=0, atol=2e-8)
    np.testing.assert_allclose(m.growth_rate(a, b, f, method="magnus"), k_ref, rtol=0, atol=2e-7)


def test_large_a_trace_accurate():
    # many oscillations per period: a = 2e4 1/s^2 at 1 Hz is 22 oscillations; compare traces
    for a, b in [(2.0e4, 3.0e3), (8.1e3, 6.0e3)]:
        M, _ = ivp_monodromy(a, b, 1.0)
        A, q = m.mathieu_parameters(a, b, 1.0)
        assert hill.monodromy_trace(A, q) == pytest.approx(np.trace(M), abs=1e-8 * max(1, abs(np.trace(M))))


def test_damping_identity_and_det():
    c_vals = np.array([0.3, 1.0, 2.5])
    for a, b, f in [(40.0, 30.0, 1.0), (12.0, 3.0, 1.0), (-2.0, 20.0, 2.0)]:
        k_direct = np.array([ivp_k(a, b, f, c) for c in c_vals])  # damped ODE integrated as is
        k_ident = m.growth_rate(a - c_vals**2 / 4, b, f) - c_vals / (2 * LN10)
        np.testing.assert_allclose(k_ident, k_direct, atol=2e-8)
        np.testing.assert_allclose(m.growth_rate(a, b, f, damping=c_vals), k_direct, atol=2e-8)
        np.testing.assert_allclose(m.growth_rate(a, b, f, damping=c_vals, method="magnus"), k_direct, atol=2e-7)
        M = m.monodromy_matrix(a, b, f, damping=c_vals)
        np.testing.assert_allclose(np.linalg.det(M), np.exp(-c_vals / f), rtol=1e-10)
        np.testing.assert_allclose(
            M, np.stack([ivp_monodromy(a, b, f, c)[0] for c in c_vals]), rtol=1e-7, atol=1e-7 * np.abs(M).max()
        )


def test_stable_damped_region_is_minus_c_over_2ln10():
    c = 0.4
    assert m.growth_rate(20.0, 5.0, 1.0, damping=c) == pytest.approx(-c / (2 * LN10), abs=1e-14)


def test_even_in_b():
    a = np.array([5.0, 12.0, 40.0, -3.0, 90.0])
    b = np.array([3.0, 8.0, 30.0, 20.0, 60.0])
    for method in ("floquet", "magnus"):
        np.testing.assert_allclose(
            m.growth_rate(a, -b, 1.0, method=method), m.growth_rate(a, b, 1.0, method=method), atol=1e-9
        )
    assert m.growth_rate(40.0, -30.0, 1.0) == pytest.approx(ivp_k(40.0, -30.0, 1.0), abs=2e-8)


# ------------------------------------------------------------------ transition curves and tongues
def test_transition_curves_match_scipy_below_q10():
    f = 1.0
    w = 2 * np.pi * f
    q = np.array([0.0, 0.3, 1.0, 4.0, 9.5])
    cur = m.transition_curves(f, q * w**2 / 2, orders=6)
    np.testing.assert_allclose(cur["q"].values, q)
    for n in range(7):
        A_ref = mathieu_a(n, q)
        np.testing.assert_allclose(cur.sel(curve=f"a{n}").values * 4 / w**2, A_ref, rtol=1e-10, atol=1e-10)
        if n:
            np.testing.assert_allclose(
                cur.sel(curve=f"b{n}").values * 4 / w**2, mathieu_b(n, q), rtol=1e-10, atol=1e-10
            )


@pytest.mark.parametrize("q", [0.4, 2.0, 7.0, 18.0, 30.0])
def test_tongues_inside_unstable_outside_stable(q):
    f = 2.0
    w = 2 * np.pi * f
    b = q * w**2 / 2
    cur = m.transition_curves(f, [b], orders=6).isel(b=0)
    val = {str(n): float(v) for n, v in zip(cur["curve"].values, cur.values, strict=True)}
    for n in range(1, 6):
        lo, hi = val[f"b{n}"], val[f"a{n}"]
        assert lo < hi
        inside = 0.5 * (lo + hi)
        above = hi + 0.05 * (val[f"b{n + 1}"] - hi)  # stable band (a_n, b_{n+1})
        below = lo - 0.05 * (lo - val[f"a{n - 1}"])  # stable band (a_{n-1}, b_n)
        k = m.growth_rate(np.array([inside, above, below]), b, f)
        assert k[0] > 0
        assert k[1] == 0.0 and k[2] == 0.0
        if n in (1, 5):  # independent check with solve_ivp
            assert ivp_k(inside, b, f) > 0
            for a_out in (above, below):
                M, _ = ivp_monodromy(a_out, b, f)
                assert abs(np.trace(M)) < 2.0


def test_scipy_mathieu_wrong_above_q15_ours_consistent():
    # the documented scipy failure: our b_1 separates tongue 1 (unstable) from the stable band
    f = 1.0
    w = 2 * np.pi * f
    q = 25.0
    b = q * w**2 / 2
    cur = m.transition_curves(f, [b], orders=3).isel(b=0)
    a1 = float(cur.sel(curve="a1"))
    assert m.growth_rate(a1 - 1e-6 * abs(a1), b, f) > 0 and ivp_k(a1 - 1e-6 * abs(a1), b, f) > 0


# ------------------------------------------------------------------ general n x n
def test_floquet_growth_rate_2x2_matches_growth_rate():
    a = np.array([40.0, 9.0, -5.0, 100.0])
    b = np.array([30.0, 4.0, 10.0, 80.0])
    c = np.array([0.5, 0.0, 0.2, 1.0])
    A0 = np.zeros((4, 2, 2))
    A0[:, 0, 1] = 1.0
    A0[:, 1, 0] = -a
    A0[:, 1, 1] = -c
    A1 = np.zeros((4, 2, 2))
    A1[:, 1, 0] = -b
    np.testing.assert_allclose(m.floquet_growth_rate(A0, A1, 1.0), m.growth_rate(a, b, 1.0, c), atol=1e-7)


def test_floquet_growth_rate_coupled_3x3_against_solve_ivp():
    rng = np.random.default_rng(3)
    A0 = rng.normal(size=(3, 3)) * 2.0
    A1 = rng.normal(size=(3, 3)) * 3.0
    f = 0.7
    w = 2 * np.pi * f

    def rhs(t, y):
        return ((A0 + A1 * np.sin(w * t)) @ y.reshape(3, 3)).ravel()

    sol = solve_ivp(rhs, (0, 1 / f), np.eye(3).ravel(), method="DOP853", rtol=1e-12, atol=1e-14)
    Mref = sol.y[:, -1].reshape(3, 3)
    k_ref = np.log(np.max(np.abs(np.linalg.eigvals(Mref)))) * f / LN10
    assert m.floquet_growth_rate(A0, A1, f) == pytest.approx(k_ref, abs=1e-7)
    # block-diagonal 4 x 4 of two Mathieu oscillators: the larger k
    A0b = np.zeros((4, 4))
    A1b = np.zeros((4, 4))
    for i, (a, b) in enumerate([(40.0, 30.0), (9.0, 4.0)]):
        A0b[2 * i, 2 * i + 1] = 1.0
        A0b[2 * i + 1, 2 * i] = -a
        A1b[2 * i + 1, 2 * i] = -b
    assert m.floquet_growth_rate(A0b, A1b, 1.0) == pytest.approx(max(ivp_k(40, 30, 1), ivp_k(9, 4, 1)), abs=1e-7)


# ------------------------------------------------------------------ paper's method
def test_paper_method_exact_solution_and_fragility():
    # b = 0, a = -4: beta = cosh(2 t); k = log10(cosh(20)) / 10 over ten 1-s periods
    assert m.growth_rate(-4.0, 0.0, 1.0, method="paper") == pytest.approx(np.log10(np.cosh(20.0)) / 10, rel=1e-7)
    # a = 4: beta = cos(2t): k = log10|cos 20| / 10 although the system is neutrally stable
    assert m.growth_rate(4.0, 0.0, 1.0, method="paper") == pytest.approx(np.log10(abs(np.cos(20.0))) / 10, rel=1e-6)
    # on the truly stable points of the 1 Hz chart the paper's k is often positive (issue: ~22 %)
    a, b = np.meshgrid(np.linspace(-10, 120, 60), np.linspace(0, 120, 60))
    stable = m.growth_rate(a, b, 1.0) == 0.0
    k_paper = m.growth_rate(a[stable], b[stable], 1.0, method="paper", steps_per_period=200)
    assert 0.15 < np.mean(k_paper > 0) < 0.3


# ------------------------------------------------------------------ multi-frequency
def test_multi_frequency_commensurate_and_not():
    assert m.common_period_s([1.0, 1.5]) == pytest.approx(2.0)
    assert m.common_period_s([1.0, np.sqrt(2.0)]) is None
    r = m.multi_frequency_growth_rate(40.0, [30.0, 10.0], [1.0, 3.0])
    assert r.method == "monodromy" and r.period_s == pytest.approx(1.0)
    assert r.k == pytest.approx(ivp_k(40.0, 30.0, 1.0, extra=[(10.0, 3.0)]), abs=1e-7)
    r = m.multi_frequency_growth_rate(20.0, [10.0, 8.0], [1.0, 1.5])
    assert r.period_s == pytest.approx(2.0)
    assert r.k == pytest.approx(ivp_k(20.0, 10.0, 1.0, extra=[(8.0, 1.5)], period=2.0), abs=1e-7)
    r = m.multi_frequency_growth_rate(40.0, [30.0, 0.0], [1.0, np.sqrt(2.0)], duration_s=400.0)
    assert r.method == "lyapunov"
    assert r.k == pytest.approx(m.growth_rate(40.0, 30.0, 1.0), abs=5e-3)


# ------------------------------------------------------------------ broadband
@pytest.mark.parametrize(
    "spec",
    [
        {"model": "ou", "tau_s": 0.25},
        {"model": "ou", "tau_s": 0.05, "variance": 2.0},
        {"model": "band-limited-white", "f_max_hz": 1.0},
    ],
)
def test_spectral_density_convention(spec):
    # Phi(w) = int R(tau) e^{-i w tau} dtau (numerically), and var = (1/2pi) int Phi dw
    var = spec.get("variance", 1.0)
    if spec["model"] == "ou":
        for w in (0.3, 4.0):
            val, _ = quad(lambda t, w=w: 2 * autocorrelation(spec, t) * np.cos(w * t), 0, np.inf, limit=2000)
            assert m.spectral_density(spec, w) == pytest.approx(val, rel=1e-6)
    if spec["model"] == "band-limited-white":  # sinc transform: check the total and the band edge
        W = 2 * np.pi * spec["f_max_hz"]
        assert float(m.spectral_density(spec, 0.5 * W)) * 2 * W / (2 * np.pi) == pytest.approx(var)
        assert float(m.spectral_density(spec, 1.1 * W)) == 0.0
    else:
        tot, _ = quad(lambda w: m.spectral_density(spec, w), -np.inf, np.inf)
        assert tot / (2 * np.pi) == pytest.approx(var, rel=1e-8)


@pytest.mark.parametrize("spec", [{"model": "ou", "tau_s": 0.2}, {"model": "band-limited-white", "f_max_hz": 1.0}])
def test_sampled_paths_have_the_spectrum_covariance(spec):
    rng = np.random.default_rng(11)
    dt = 0.02
    x = sample_paths(spec, 64, 4000, dt, rng)
    assert x.var() == pytest.approx(1.0, rel=0.05)
    for lag_s in (0.1, 0.3):
        lag = int(round(lag_s / dt))
        r = np.mean(x[:, :-lag] * x[:, lag:])
        assert r == pytest.approx(float(autocorrelation(spec, lag * dt)), abs=0.04)


@pytest.mark.parametrize(
    "spec,b", [({"model": "ou", "tau_s": 0.25}, 0.8), ({"model": "band-limited-white", "f_max_hz": 1.0}, 0.8)]
)
@pytest.mark.slow
def test_broadband_matches_small_noise_asymptotics(spec, b):
    a = 4.0
    est = m.lyapunov_broadband(a, b, spec, duration_s=1500.0, n_paths=80, seed=2024)
    k_asym = m.asymptotic_lyapunov(a, b, spec)
    assert est.k > 0
    assert abs(est.k - k_asym) <= 0.05 * abs(k_asym) + 3 * est.stderr
    # damping shifts the exponent by -c/(2 ln 10), in both
    c = 0.004
    est_c = m.lyapunov_broadband(a, b, spec, duration_s=1500.0, n_paths=80, seed=2024, damping=c)
    assert est_c.k == pytest.approx(est.k - c / (2 * LN10), abs=3 * est.stderr)
    assert m.asymptotic_lyapunov(a, b, spec, damping=c) == pytest.approx(k_asym - c / (2 * LN10))


# ------------------------------------------------------------------ bad input and CLI
@pytest.mark.parametrize(
    "call,word",
    [
        (lambda: m.growth_rate(1.0, 1.0, 0.0), "freq_hz"),
        (lambda: m.growth_rate(1.0, 1.0, -2.0), "freq_hz"),
        (lambda: m.growth_rate(np.nan, 1.0, 1.0), "a"),
        (lambda: m.growth_rate(1.0, np.inf, 1.0), "b"),
        (lambda: m.growth_rate(1.0, 1.0, 1.0, damping=np.nan), "damping"),
        (lambda: m.growth_rate(1.0, 1.0, 1.0, method="euler"), "method"),
        (lambda: m.stability_chart([1.0, 2.0], [0.0, 1.0], 0.0), "freq_hz"),
        (lambda: m.transition_curves(-1.0, [1.0]), "freq_hz"),
        (lambda: m.floquet_growth_rate(np.eye(2), np.eye(2), 0.0), "freq_hz"),
        (lambda: m.floquet_growth_rate(np.ones((2, 3)), np.ones((2, 3)), 1.0), "A0"),
        (lambda: m.lyapunov_broadband(4.0, 1.0, {"model": "ou", "tau_s": 0.1}, -5.0, 10, 0), "duration_s"),
        (lambda: m.lyapunov_broadband(4.0, 1.0, {"model": "ou", "tau_s": 0.1}, 5.0, -3, 0), "n_paths"),
        (lambda: m.lyapunov_broadband(4.0, 1.0, {"model": "pink"}, 5.0, 10, 0), "model"),
        (lambda: m.asymptotic_lyapunov(4.0, 1.0, {"model": "ou", "tau_s": -1.0}), "tau_s"),
        (lambda: m.asymptotic_lyapunov(-4.0, 1.0, {"model": "ou", "tau_s": 1.0}), "a"),
        (lambda: m.multi_frequency_growth_rate(4.0, [1.0], [0.0]), "freqs_hz"),
    ],
)
def test_bad_input(call, word):
    with pytest.raises(InputError, match=word):
        call()


def test_cli_k_prints_number_last(capsys):
    from hsv_jsbsim.cli import main

    assert main(["mathieu", "k", "--a", "40", "--b", "30", "--freq", "1", "--damping", "0.5"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert float(last) == pytest.approx(ivp_k(40.0, 30.0, 1.0, 0.5), abs=1e-9)
    assert main(["mathieu", "k", "--a", "40", "--b", "30", "--freq", "0"]) == 2
    assert "freq_hz" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_chart_writes_figure(tmp_path):
    import xarray as xr

    from hsv_jsbsim.cli import main

    assert main(["mathieu", "chart", "--freq", "1", "10", "--out", str(tmp_path), "--n", "40"]) == 0
    png = tmp_path / "mathieu_stability.png"
    assert png.stat().st_size > 10_000
    chart = xr.open_dataarray(tmp_path / "mathieu_chart_1hz.nc")
    assert chart.dims == ("b", "a") and chart.shape == (40, 40)
    i, j = 25, 30
    assert float(chart[i, j]) == pytest.approx(ivp_k(float(chart["a"][j]), float(chart["b"][i]), 1.0), abs=1e-8)


def test_plot_accepts_operating_points():
    import matplotlib.pyplot as plt

    from hsv_jsbsim.plots.mathieu import stability_figure

    fig, charts = stability_figure([1.0], n=20, points=[("20 km", 40.0, 5.0), ("50 km", 0.5, 0.01)])
    ax = fig.axes[0]
    assert any(t.get_text() == "20 km" for t in ax.texts)
    assert charts[(1.0, "main")].dims == ("b", "a")
    plt.close(fig)
    with pytest.raises(InputError):
        stability_figure([1.0], n=20, points=[("bad", 1.0)])
