"""The paper's k (``growth_rate(method="paper")``) from the N-th power of the monodromy (issue 17).

Oracles: ``solve_ivp`` (DOP853, rtol 1e-13) over the N periods from beta = 1, beta' = 0, exact
solutions for b = 0, and the former RK4 path (``mathieu._k_paper_rk4``, kept as a private
reference): on the report's chart and at its operating points the two agree to the RK4's own step
error, and the share of truly stable points the paper's k calls unstable is the same number.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import mathieu as m
from hsv_jsbsim.stability._core import floquet as fl

LN10 = np.log(10.0)


def ivp_monodromy(a, b, f, c=0.0):
    w = 2 * np.pi * f

    def rhs(t, y):
        q = a + b * np.sin(w * t)
        return [y[1], -q * y[0] - c * y[1], y[3], -q * y[2] - c * y[3]]

    sol = solve_ivp(rhs, (0.0, 1.0 / f), [1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-13, atol=1e-16)
    return sol.y[:, -1].reshape(2, 2).T


def ivp_beta(a, b, f, c=0.0, n_periods=10):
    """beta(nT) and max |beta(t)| over [0, nT] from beta(0) = 1, beta'(0) = 0 (tight solve_ivp)."""
    w = 2 * np.pi * f

    def rhs(t, y):
        return [y[1], -(a + b * np.sin(w * t)) * y[0] - c * y[1]]

    sol = solve_ivp(rhs, (0.0, n_periods / f), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-16, dense_output=True)
    t = np.linspace(0.0, n_periods / f, 40 * n_periods + 1)
    return sol.y[0, -1], float(np.max(np.abs(sol.sol(t)[0])))


RNG = np.random.default_rng(17)
POINTS = [
    (120.0, 120.0, 1.0),
    (40.0, 30.0, 1.0),
    (-10.0, 120.0, 1.0),
    (66.7, 2.24, 10.0),
    (0.96, 0.032, 100.0),
    (3000.0, 2500.0, 1.0),
    (-250.0, 10.0, 1.0),
    (5e4, 2e4, 100.0),
    (1e4, 1e4, 0.5),
] + [(RNG.uniform(-50, 500), RNG.uniform(-300, 300), float(RNG.choice([0.5, 1.0, 3.0, 10.0]))) for _ in range(10)]


# ------------------------------------------------------------------ the kernel
@pytest.mark.parametrize("a, b, f", POINTS)
def test_hill_monodromy_against_solve_ivp(a, b, f):
    ref = ivp_monodromy(a, b, f)
    M, L = fl.hill_monodromy(a, b, 2 * np.pi * f)
    M = M * np.exp(L)
    assert np.abs(M - ref).max() <= 5e-11 * np.abs(ref).max()
    assert np.linalg.det(M) == pytest.approx(1.0, abs=1e-9 * np.abs(M).max() ** 2)


def test_hill_monodromy_is_sixth_order_and_vectorised():
    a, b, f = 40.0, 30.0, 1.0
    ref = ivp_monodromy(a, b, f)
    err = []
    for n in (40, 80):
        M, L = fl.hill_monodromy(a, b, 2 * np.pi * f, n)
        err.append(np.abs(M * np.exp(L) - ref).max())
    assert 40 < err[0] / err[1] < 90  # 2^6 = 64
    aa, bb = np.meshgrid([-10.0, 5.0, 60.0], [0.0, 50.0])
    M, L = fl.hill_monodromy(aa, bb, 2 * np.pi)
    assert M.shape == (2, 3, 2, 2) and L.shape == (2, 3)
    one = fl.hill_monodromy(60.0, 50.0, 2 * np.pi, fl.hill_steps(aa, bb, 2 * np.pi))
    np.testing.assert_allclose(M[1, 2] * np.exp(L[1, 2]), one[0] * np.exp(one[1]), rtol=1e-13, atol=1e-13)


def test_very_unstable_monodromy_does_not_overflow():
    M, L = fl.hill_monodromy(-4e6, 1e3, 2 * np.pi)  # |mu| = exp(2000): far beyond a float
    assert np.all(np.isfinite(M)) and np.isfinite(L)
    ln_mu = np.log(np.max(np.abs(np.linalg.eigvals(M)))) + L
    assert ln_mu == pytest.approx(m.growth_rate(-4e6, 1e3, 1.0) * LN10, rel=1e-12)  # Hill's determinant


def test_matrix_power_scaled_matches_matrix_power():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(5, 3, 3))
    for n in (1, 2, 7, 10, 33):
        P, L = fl.matrix_power_scaled(X, np.zeros(5), n)
        np.testing.assert_allclose(P * np.exp(L)[:, None, None], np.linalg.matrix_power(X, n), rtol=1e-12)
    P, L = fl.matrix_power_scaled(np.eye(2) * 1e200, 10.0, 1000)  # would overflow unscaled
    assert np.allclose(P, np.eye(2)) and L == pytest.approx(1000 * (10.0 + 200 * LN10))
    with pytest.raises(InputError, match="positive"):
        fl.matrix_power_scaled(X, np.zeros(5), 0)


# ------------------------------------------------------------------ the paper's k: the oracle
@pytest.mark.parametrize("a, b, f, c", [(*p, 0.0) for p in POINTS[:12]] + [(*p, 0.7) for p in POINTS[:5]])
def test_paper_k_against_solve_ivp_over_ten_periods(a, b, f, c):
    beta, beta_max = ivp_beta(a, b, f, c)
    k = m.growth_rate(a, b, f, damping=c, method="paper")
    # |beta(NT)| agrees to 1e-10 of the largest |beta| on the way (the reference's own accuracy)
    assert abs(10 ** (k * 10 / f) - abs(beta)) <= 1e-10 * beta_max
    if abs(beta) > 1e-3 * beta_max:
        assert k == pytest.approx(np.log10(abs(beta)) * f / 10, abs=1e-9)


def test_paper_k_exact_for_b_zero_and_horizon():
    # b = 0, a = -4: beta = cosh(2 t); a = 4: beta = cos(2 t) (neutral, yet k != 0)
    for n in (1, 5, 10, 37):
        assert m.growth_rate(-4.0, 0.0, 1.0, method="paper", n_periods=n) == pytest.approx(
            np.log10(np.cosh(2.0 * n)) / n, rel=1e-12
        )
        assert m.growth_rate(4.0, 0.0, 1.0, method="paper", n_periods=n) == pytest.approx(
            np.log10(abs(np.cos(2.0 * n))) / n, abs=1e-11
        )
    # damped, b = 0, a = 4: beta = exp(-ct/2) (cos wd t + c/(2 wd) sin wd t), wd^2 = 4 - c^2/4
    c = 0.6
    wd = np.sqrt(4.0 - c * c / 4)
    t = 10.0
    beta = np.exp(-c * t / 2) * (np.cos(wd * t) + c / (2 * wd) * np.sin(wd * t))
    assert m.growth_rate(4.0, 0.0, 1.0, damping=c, method="paper") == pytest.approx(np.log10(abs(beta)) / t, abs=1e-12)


def test_paper_k_long_horizon_tends_to_the_floquet_k():
    a, b = 40.0, 30.0  # inside the first tongue: k_paper -> k_floquet as 1/N
    k = m.growth_rate(a, b, 1.0)
    k_long = m.growth_rate(a, b, 1.0, method="paper", n_periods=100_000)
    assert k_long == pytest.approx(k, abs=1e-5)


# ------------------------------------------------------------------ old (RK4) against new
def _chart(n):
    return np.meshgrid(np.linspace(-10.0, 120.0, n), np.linspace(0.0, 120.0, n))


def _compare_with_rk4(aa, bb, f=1.0):
    k_new = m.growth_rate(aa, bb, f, method="paper")
    k_old = m._k_paper_rk4(*(np.asarray(x, dtype=float) for x in (aa, bb, f, 0.0)), 10, None)
    return k_new, k_old


def test_paper_k_matches_the_former_rk4_on_a_chart_subgrid():
    aa, bb = _chart(200)
    aa, bb = aa[::9, ::9], bb[::9, ::9]  # 23 x 23 of the report's 200 x 200 chart
    k_new, k_old = _compare_with_rk4(aa, bb)
    beta = 10 ** (10 * k_new)  # |beta(10 T)|
    # the RK4's step error: about 1e-7 of beta's size on the way, so ~1e-8 log10/s in k where
    # beta(10 T) is not near a zero (the old numbers' median difference is 2e-10)
    ok = beta > 1e-2
    assert np.max(np.abs(k_new - k_old)[ok]) < 1e-7
    assert np.median(np.abs(k_new - k_old)) < 1e-9
    np.testing.assert_array_equal(k_new > 0, k_old > 0)


def test_paper_k_matches_the_former_rk4_at_the_operating_points():
    from hsv_jsbsim.prms import levels as fluctuation
    from hsv_jsbsim.report.paper import paper_numbers
    from hsv_jsbsim.vehicle.geometry import default_vehicle

    paper = paper_numbers()
    mc = fluctuation.mathieu_coefficients(default_vehicle(), paper.mach, np.array(paper.altitudes_m), 0.0)
    for a, b in zip(mc.a, mc.b, strict=True):
        for f in paper.figure4_freqs_hz:
            k_new, k_old = _compare_with_rk4(np.asarray(float(a)), np.asarray(float(b)), f)
            assert k_new == pytest.approx(float(k_old), abs=1e-9)


@pytest.mark.slow
def test_false_unstable_share_is_unchanged_on_the_quick_chart():
    # the report's --quick chart (80 x 80, 1 Hz): the same points called unstable
    aa, bb = _chart(80)
    k_new, k_old = _compare_with_rk4(aa, bb)
    stable = m.growth_rate(aa, bb, 1.0) < 1e-6
    np.testing.assert_array_equal(k_new > 0, k_old > 0)
    assert np.mean(k_new[stable] > 0) == np.mean(k_old[stable] > 0)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "kw, word",
    [
        ({"n_periods": 0}, "n_periods"),
        ({"n_periods": 10**10}, "n_periods"),
        ({"steps_per_period": 3}, "steps_per_period"),
        ({"steps_per_period": 8}, "too few"),  # 120 + 120 at 1 Hz turns 15.5 rad per period
    ],
)
def test_paper_bad_input(kw, word):
    with pytest.raises(InputError, match=word):
        m.growth_rate(120.0, 120.0, 1.0, method="paper", **kw)
