"""Broadband and multi-sine forcing of the 4-state lateral model (issue 18, item 3).

Oracles: the 1-DOF asymptotic formula and Monte Carlo of :mod:`hsv_jsbsim.stability.mathieu`
(``assumptions="paper"``), ``scipy.integrate.solve_ivp`` at tight tolerance on one sample path
with the same held g, ``scipy.linalg.expm`` step products; and, marked slow, JSBSim 6-DOF runs
under the same process (the same seeds, tau and dt) beside the 4-state Lyapunov exponent.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.signals import synthesise
from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.stability._core import broadband as bb
from hsv_jsbsim.stability._core import floquet as fl
from hsv_jsbsim.vehicle.geometry import load_vehicle

LN10 = math.log(10.0)
#: the JSBSim trim of htv2_like_low_fins at 20 km, Mach 10 (``simulate(..., hold_mach=True)`` attrs)
LOW_FINS_TRIM = (1.0027854320151965, 2.3136151744068827)


@pytest.fixture(scope="module")
def paper_model():
    return lateral.linear_model(load_vehicle("htv2_like"), 10.0, 20000.0, 0.0, "paper")


@pytest.fixture(scope="module")
def low_fins():
    v = load_vehicle("htv2_like_low_fins")
    return lateral.linear_model(v, 10.0, 20000.0, LOW_FINS_TRIM[0], elevator_deg=LOW_FINS_TRIM[1])


# ----------------------------------------------------------------------------------- small noise
def test_small_noise_of_the_paper_model_is_the_1dof_formula(paper_model):
    """assumptions="paper": the 4-state resolvent formula equals b^2 Phi(2 sqrt a) / (8 a) to rounding."""
    m = lateral.linear_model(
        load_vehicle("htv2_like"), np.array([6.0, 8.0, 10.0]), np.array([20000.0, 30000.0, 20000.0]), 0.0, "paper"
    )
    for scale, tau, valid in ((1.0, 2.4e-4, True), (40.0, 0.02, True), (10.0, 0.3, False)):
        got = m.small_noise_lyapunov(tau, scale)
        want = mathieu.asymptotic_lyapunov(m.coefficients.a, scale * m.coefficients.b, {"model": "ou", "tau_s": tau})
        np.testing.assert_allclose(got.k_log10_per_s, want, rtol=1e-12, atol=0.0)
        np.testing.assert_array_equal(got.k_unforced_log10_per_s, 0.0)
        assert bool(got.valid[2]) == valid  # 20 km, Mach 10: the point the next test checks


@pytest.mark.slow
def test_a_slow_noise_breaks_the_small_noise_formula_and_it_says_so(paper_model):
    """The 1-DOF oscillator at scale 10, tau 0.3 s: rho is small (0.007) but the Kubo number
    alpha tau is 0.41 (the noise turns the oscillator's phase within one correlation time); the
    formula (+0.0098) is 47 % below the 1-DOF Monte Carlo (+0.0144 +- 0.0009)."""
    a, b = paper_model.coefficients.a, paper_model.coefficients.b
    sn = paper_model.small_noise_lyapunov(0.3, 10.0)
    assert float(sn.validity_ratio) < 0.01 and float(sn.kubo_number) > 0.3 and not bool(sn.valid)
    mc = mathieu.lyapunov_broadband(a, 10.0 * b, {"model": "ou", "tau_s": 0.3}, 400.0, 32, seed=5, dt_s=2e-3)
    assert float(mc.k) - float(sn.k_log10_per_s) > 3.0 * float(mc.stderr)


def test_small_noise_with_variance_scales_the_shift(low_fins):
    one = low_fins.small_noise_lyapunov(0.02, 50.0)
    two = low_fins.small_noise_lyapunov(0.02, 50.0, variance=2.0)
    shift = one.k_log10_per_s - one.k_unforced_log10_per_s
    assert shift > 0.05
    assert two.k_log10_per_s - two.k_unforced_log10_per_s == pytest.approx(2.0 * shift, rel=1e-12)
    # scale^2 variance is the same thing
    assert low_fins.small_noise_lyapunov(0.02, 50.0 * math.sqrt(2.0)).k_log10_per_s == pytest.approx(
        float(two.k_log10_per_s), rel=1e-12
    )


# ----------------------------------------------------------------------------------- Monte Carlo
def _ivp_path_log_growth(A0, A1, g, dt, x0):
    """ln |x(T)| / |x(0)| by solve_ivp (DOP853, rtol 1e-12) one held step at a time."""
    x = np.array(x0, dtype=float)
    log = 0.0
    for gk in g:
        A = A0 + gk * A1
        sol = solve_ivp(
            lambda t, y, A=A: A @ y, (0.0, dt), x, method="DOP853", rtol=1e-12, atol=1e-14 * np.abs(x).max()
        )
        x = sol.y[:, -1]
        nrm = np.linalg.norm(x)
        log += math.log(nrm)
        x = x / nrm
    return log


def test_one_path_equals_solve_ivp_and_scipy_expm(low_fins):
    """The chunked, balanced, tree-multiplied estimator on one path: solve_ivp and scipy.linalg.expm agree."""
    dt, n = 1e-3, 300
    g = synthesise({"model": "broadband", "tau_s": 0.02}, n, dt, seed=3)
    A0, A1 = low_fins.A0, 100.0 * low_fins.A1
    lam, t = bb.linear_lyapunov(A0, A1, g[None, :], dt, 0)
    assert t == pytest.approx(n * dt)
    x0 = np.array([1.0, 0.0, 0.0, 0.0])
    want_ivp = _ivp_path_log_growth(A0, A1, g, dt, x0) / (n * dt)
    x = x0.copy()
    log = 0.0
    for gk in g:
        x = expm((A0 + gk * A1) * dt) @ x
        log += math.log(np.linalg.norm(x))
        x /= np.linalg.norm(x)
    want_expm = log / (n * dt)
    assert abs(want_ivp) > 0.5  # a real growth/decay over the path, not a trivial zero
    assert lam[0] == pytest.approx(want_expm, rel=1e-11, abs=1e-11)
    assert lam[0] == pytest.approx(want_ivp, rel=1e-8, abs=1e-8)


def test_paths_are_the_seeds_of_synthesise_and_the_burn_in_is_exact(low_fins):
    """Path i of lyapunov_broadband is the g of a JSBSim run with seed + i (same n_steps, dt, tau)."""
    est = low_fins.lyapunov_broadband(0.02, 80.0, duration_s=2.0, n_paths=3, seed=7, burn_in_fraction=0.25)
    assert est.n_paths == 3 and est.k_paths.shape == (3,)
    assert est.burn_in_s == pytest.approx(0.5) and est.duration_s == pytest.approx(2.0)
    for i in range(3):
        g = synthesise({"model": "broadband", "tau_s": 0.02}, 2000, 1e-3, seed=7 + i)
        lam, t = bb.linear_lyapunov(low_fins.A0, 80.0 * low_fins.A1, g[None, :], 1e-3, 500)
        assert t == pytest.approx(1.5)
        assert est.k_paths[i] == pytest.approx(lam[0] / LN10, rel=1e-13)
    assert float(est.k) == pytest.approx(np.mean(est.k_paths), rel=1e-13)
    assert float(est.stderr) == pytest.approx(np.std(est.k_paths, ddof=1) / math.sqrt(3), rel=1e-12)
    again = low_fins.lyapunov_broadband(0.02, 80.0, duration_s=2.0, seed=[7, 8, 9], burn_in_fraction=0.25)
    np.testing.assert_array_equal(again.k_paths, est.k_paths)


def test_zero_scale_gives_the_unforced_root(low_fins):
    """No fluctuation: the dominant root; the finite-time error is the log-norm ripple of the
    Dutch-roll pair over the counted time (O(1/t): 0.02 after 4.5 s, 0.003 after 36 s)."""
    lam0 = np.max(np.linalg.eigvals(low_fins.A0).real) / LN10
    short = low_fins.lyapunov_broadband(0.02, 0.0, duration_s=5.0, n_paths=2, seed=0)
    long = low_fins.lyapunov_broadband(0.02, 0.0, duration_s=40.0, n_paths=2, seed=0)
    np.testing.assert_allclose(long.k_paths, lam0, atol=0.004)
    assert np.all(np.abs(long.k_paths - lam0) < 0.25 * np.abs(short.k_paths - lam0))


def test_paper_model_mc_matches_the_1dof_mc_within_3_se(paper_model):
    """The 4-state estimator on the paper's model against the existing 1-DOF lyapunov_broadband."""
    a, b = paper_model.coefficients.a, paper_model.coefficients.b
    scale, tau = 40.0, 0.02
    e4 = paper_model.lyapunov_broadband(tau, scale, duration_s=40.0, n_paths=16, seed=0)
    e1 = mathieu.lyapunov_broadband(a, scale * b, {"model": "ou", "tau_s": tau}, 40.0, 16, seed=1, dt_s=1e-3)
    se = math.hypot(float(e4.stderr), float(e1.stderr))
    assert abs(float(e4.k) - float(e1.k)) <= 3.0 * se, (float(e4.k), float(e1.k), se)
    k_sn = float(paper_model.small_noise_lyapunov(tau, scale).k_log10_per_s)
    assert k_sn > 5.0 * se  # a real (positive) exponent, not a test of zero against zero
    assert abs(float(e4.k) - k_sn) <= 3.0 * float(e4.stderr)


def test_small_noise_fails_where_its_ratio_says_invalid(low_fins):
    """At scale 200 (validity ratio about 0.3) the formula overstates the exponent by many SE and
    says it is invalid (the slow test below shows it valid and within 3 SE at scales 25-100)."""
    bad = low_fins.small_noise_lyapunov(0.02, 200.0)
    assert not bool(bad.valid) and float(bad.validity_ratio) > 0.2
    mc_bad = low_fins.lyapunov_broadband(0.02, 200.0, duration_s=40.0, n_paths=16, seed=100)
    assert float(bad.k_log10_per_s) - float(mc_bad.k) > 5.0 * float(mc_bad.stderr)


@pytest.mark.slow
def test_slow_noise_invalid_and_the_frozen_limit(low_fins):
    """Where the noise is slow the small-noise formula fails (and says so) and the frozen,
    quasi-static average E_g[max Re eig(A0 + s g A1)] takes over; where it is fast the frozen
    average is wrong.  Low fins, 20 km: scale 25, tau 0.1 s (Kubo 0.22): formula -1.3999, MC
    -1.3914 +- 0.0019; scale 100, tau 0.5 and 2 s: frozen -0.5405, MC -0.541 +- 0.032 and
    -0.497 +- 0.056; scale 100, tau 0.02 s: frozen -0.54, MC -0.925."""
    sn = low_fins.small_noise_lyapunov(0.1, 25.0)
    assert not bool(sn.valid) and float(sn.validity_ratio) < 0.05  # rho alone would call it valid
    mc = low_fins.lyapunov_broadband(0.1, 25.0, duration_s=100.0, n_paths=32, seed=9)
    assert float(mc.k) - float(sn.k_log10_per_s) > 3.0 * float(mc.stderr)
    for tau in (0.5, 2.0):
        sn = low_fins.small_noise_lyapunov(tau, 100.0)
        mc = low_fins.lyapunov_broadband(tau, 100.0, duration_s=200.0, n_paths=16, seed=3000)
        assert not bool(sn.valid) and float(sn.noise_slowness) > 10.0
        assert abs(float(mc.k) - float(sn.k_frozen_log10_per_s)) <= 3.0 * float(mc.stderr)
        assert float(mc.k) - float(sn.k_log10_per_s) > 5.0 * float(mc.stderr)
    fast = low_fins.small_noise_lyapunov(0.02, 100.0)
    mc = low_fins.lyapunov_broadband(0.02, 100.0, duration_s=100.0, n_paths=16, seed=3000)
    assert float(fast.k_frozen_log10_per_s) - float(mc.k) > 10.0 * float(mc.stderr)


@pytest.mark.slow
def test_small_noise_matches_the_mc_where_valid(low_fins):
    """Scales 25, 50, 100 at tau 0.02 s (ratio 0.005-0.08): the formula within 3 SE of 64 paths x 100 s
    (measured: 0.35, 1.24, 0.12 SE), and the shift it predicts is many SE."""
    for scale in (25.0, 50.0, 100.0):
        sn = low_fins.small_noise_lyapunov(0.02, scale)
        assert bool(sn.valid)
        mc = low_fins.lyapunov_broadband(0.02, scale, duration_s=100.0, n_paths=64, seed=2000)
        se = float(mc.stderr)
        assert abs(float(mc.k) - float(sn.k_log10_per_s)) <= 3.0 * se, (scale, float(mc.k), se)
        assert float(sn.k_log10_per_s - sn.k_unforced_log10_per_s) > 5.0 * se


def test_default_vehicle_small_noise_and_mc_agree(low_fins):
    """The default vehicle (LQR SAS, all roots real): the fluctuation's effect is tiny and both say so."""
    v = load_vehicle("htv2_like")
    m = lateral.linear_model(v, 10.0, 20000.0, 1.1479, elevator_deg=-1.967)
    sn = m.small_noise_lyapunov(0.02, 100.0)
    mc = m.lyapunov_broadband(0.02, 100.0, duration_s=20.0, n_paths=16, seed=100)
    assert bool(sn.valid)
    assert abs(float(mc.k) - float(sn.k_log10_per_s)) <= 3.0 * float(mc.stderr)
    assert abs(float(sn.k_log10_per_s - sn.k_unforced_log10_per_s)) < 0.01


def test_bad_input_is_refused(low_fins):
    with pytest.raises(InputError, match="tau_s"):
        low_fins.lyapunov_broadband(0.0, 1.0)
    with pytest.raises(InputError, match="n_paths"):
        low_fins.lyapunov_broadband(0.02, 1.0, n_paths=1)
    with pytest.raises(InputError, match="burn_in_fraction"):
        low_fins.lyapunov_broadband(0.02, 1.0, burn_in_fraction=1.0)
    with pytest.raises(InputError, match="tau_s"):
        low_fins.small_noise_lyapunov(-1.0)
    with pytest.raises(InputError, match="burn_in_steps"):
        bb.linear_lyapunov(low_fins.A0, low_fins.A1, np.zeros((2, 10)), 1e-3, 10)
    with pytest.raises(InputError, match="freqs_hz"):
        low_fins.multi_frequency_growth_rate([4.9, -1.0])
    with pytest.raises(InputError, match="equal lengths"):
        low_fins.multi_frequency_growth_rate([4.9, 2.45], [1.0])


# ----------------------------------------------------------------------------------- multi-sine
def test_multi_sine_kernel_with_held_g_is_the_product_of_exact_steps(low_fins):
    """linear_monodromy_g with g constant over each step (gamma = 0) is the product of expm steps."""
    n, dt = 50, 1e-3
    g = synthesise({"model": "broadband", "tau_s": 0.02}, n, dt, seed=1)
    A0, A1 = low_fins.A0, 60.0 * low_fins.A1
    M, L = fl.linear_monodromy_g(A0, A1, lambda u: g[np.floor(u).astype(int)], n * dt, n)
    want = np.eye(4)
    for gk in g:
        want = expm((A0 + gk * A1) * dt) @ want
    np.testing.assert_allclose(M * np.exp(L), want, rtol=1e-10, atol=1e-12 * np.abs(want).max())


def test_multi_sine_monodromy_matches_solve_ivp(low_fins):
    freqs, amps, scale = [4.9, 2.45], [1.0, 0.7], 60.0
    res = low_fins.multi_frequency_growth_rate(freqs, amps, phases_rad=[0.3, 0.0], scale=scale)
    assert res.method == "monodromy" and res.period_s == pytest.approx(1.0 / 2.45)
    A0, A1 = low_fins.A0, scale * low_fins.A1

    def rhs(t, y):
        g = amps[0] * np.sin(2 * np.pi * freqs[0] * t + 0.3) + amps[1] * np.sin(2 * np.pi * freqs[1] * t)
        return ((A0 + g * A1) @ y.reshape(4, 4)).ravel()

    sol = solve_ivp(rhs, (0.0, res.period_s), np.eye(4).ravel(), method="DOP853", rtol=1e-12, atol=1e-14)
    M = sol.y[:, -1].reshape(4, 4)
    want = math.log(np.max(np.abs(np.linalg.eigvals(M)))) / (res.period_s * LN10)
    assert float(res.k) == pytest.approx(want, abs=1e-8)
    # the second frequency matters: it is not the single sine's k
    assert abs(float(res.k) - float(low_fins.growth_rate(4.9, scale))) > 0.01


def test_multi_sine_of_one_frequency_is_the_floquet_k(low_fins):
    for f, s in ((4.9, 60.0), (1.0, 10.0)):
        res = low_fins.multi_frequency_growth_rate([f], scale=s)
        assert float(res.k) == pytest.approx(float(low_fins.growth_rate(f, s)), abs=1e-9)


def test_multi_sine_finite_time_exponent_approaches_the_monodromy(low_fins):
    """Forced to the finite-time exponent (no common period allowed) on a commensurate pair: O(1/t) close."""
    mono = low_fins.multi_frequency_growth_rate([4.9, 2.45], scale=60.0)
    ft = low_fins.multi_frequency_growth_rate([4.9, 2.45], scale=60.0, max_common_periods=0)
    assert ft.method == "lyapunov" and ft.duration_s == pytest.approx(400.0 / 2.45)
    assert abs(float(ft.k) - float(mono.k)) < 0.02
    shorter = low_fins.multi_frequency_growth_rate([4.9, 2.45], scale=60.0, max_common_periods=0, duration_s=100 / 2.45)
    assert abs(float(ft.k) - float(mono.k)) < 0.35 * abs(float(shorter.k) - float(mono.k))  # O(1/t)
    incommensurate = low_fins.multi_frequency_growth_rate([4.9, 2.45 * math.sqrt(2.0)], scale=60.0)
    assert incommensurate.method == "lyapunov" and np.isfinite(incommensurate.k)
