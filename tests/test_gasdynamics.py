"""Tests of hsv_jsbsim.aero.gasdynamics against independent references: pygasflow (a test-only
dependency with its own solvers), NACA Report 1135 tables, exact asymptotics (Mach wave,
linearised Ackeret theory, hypersonic limit of Cp_max) and shock-expansion theory for a thin
flat plate."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hsv_jsbsim.aero import gasdynamics as gd
from hsv_jsbsim.errors import InputError

RTOL_PYGASFLOW = 1e-9


@pytest.fixture
def strict_fp():
    """Any floating-point warning, numpy or Python, fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            yield


def _pygasflow_oblique(mach, theta_rad, gamma):
    from pygasflow.solvers import oblique_shockwave_solver

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = oblique_shockwave_solver("mu", mach, "theta", np.degrees(theta_rad), gamma=gamma)
    _mu, _mnu, md, _mnd, beta_deg, _theta_deg, pr, dr, tr, _tpr = (np.asarray(x, float) for x in out)
    return np.radians(beta_deg), md, pr, dr, tr


def _theta_beta_mach(mach, beta_rad, gamma):
    """The forward theta-beta-M relation [rad], Anderson, Modern Compressible Flow, eq. 4.17:
    the definition the cubic solution inverts (pygasflow's version zeroes tiny deflections,
    so it is written out here)."""
    mach, beta_rad = np.broadcast_arrays(mach, beta_rad)
    msq = mach * mach
    rhs = 2.0 / np.tan(beta_rad) * (msq * np.sin(beta_rad) ** 2 - 1.0) / (msq * (gamma + np.cos(2.0 * beta_rad)) + 2.0)
    return np.arctan(rhs)


# ----------------------------------------------------------------------------------------
# oblique shock


@pytest.mark.parametrize("gamma, n", [(1.4, 600), (1.2, 150), (1.3, 150), (5.0 / 3.0, 150)])
def test_oblique_shock_matches_pygasflow(gamma, n):
    rng = np.random.default_rng(1135 + n)
    mach = rng.uniform(1.05, 30.0, n)
    # up to 0.9999 of the detachment angle; below 1 % of it pygasflow's own cubic loses
    # digits (its weak root cancels against the Mach-wave double root) and the small-theta
    # range is tested by test_oblique_shock_small_theta instead
    frac = np.concatenate([rng.uniform(0.01, 0.9999, n - 4), [0.01, 0.5, 0.999, 0.9999]])
    theta = frac * gd.max_deflection(mach, gamma)
    ours = gd.oblique_shock(mach, theta, gamma)
    assert ours.attached.all()
    ref = _pygasflow_oblique(mach, theta, gamma)
    for name, value, expected in zip(("beta", "mach2", "p", "rho", "T"), ours[:5], ref, strict=True):
        np.testing.assert_allclose(value, expected, rtol=RTOL_PYGASFLOW, atol=0, err_msg=name)


def test_oblique_shock_small_theta_and_mach_wave():
    """Down to 1e-12 of the detachment angle: the shock angle satisfies the forward
    theta-beta-M relation, and the pressure rise approaches linear (Ackeret) theory."""
    rng = np.random.default_rng(7)
    mach = rng.uniform(1.05, 30.0, 300)
    theta = 10 ** rng.uniform(-12, -2, 300) * gd.max_deflection(mach)
    shock = gd.oblique_shock(mach, theta)
    residual = _theta_beta_mach(mach, shock.beta_rad, 1.4) - theta
    assert np.all(np.abs(residual) <= 1e-15 + 1e-9 * theta)
    mu = np.arcsin(1.0 / mach)
    assert np.all(shock.beta_rad > mu)
    tiny = theta < 1e-6 * gd.max_deflection(mach)
    assert tiny.sum() > 50
    np.testing.assert_allclose(shock.beta_rad[tiny], mu[tiny], rtol=1e-4, atol=0)

    # first order in theta: p2/p1 - 1 = gamma M^2 theta / sqrt(M^2 - 1) (+ O(theta^2))
    th = np.array([1e-9, 1e-7])
    for m in (1.5, 3.0, 10.0, 25.0):
        s = gd.oblique_shock(m, th)
        ackeret = 1.4 * m * m / np.sqrt(m * m - 1.0)
        np.testing.assert_allclose((s.p_ratio - 1.0) / th, ackeret, rtol=1e-4)

    zero = gd.oblique_shock(np.array([1.5, 10.0]), 0.0)
    np.testing.assert_allclose(zero.beta_rad, np.arcsin(1.0 / np.array([1.5, 10.0])), rtol=1e-15)
    np.testing.assert_allclose(zero.mach2, [1.5, 10.0], rtol=1e-14)
    for ratio in zero.p_ratio, zero.rho_ratio, zero.T_ratio:
        np.testing.assert_allclose(ratio, 1.0, rtol=1e-14)


def test_naca1135_oblique_spot_values():
    # NACA 1135 chart 2/3 and tables: M1 = 10, theta = 10 deg
    shock = gd.oblique_shock(10.0, np.radians(10.0))
    assert round(float(np.degrees(shock.beta_rad)), 3) == 14.427
    assert round(float(shock.p_ratio), 3) == 7.075
    assert round(float(shock.mach2), 3) == 6.657
    assert bool(shock.attached)


def test_max_deflection():
    from pygasflow.shockwave import max_theta_from_mach

    mach = np.array([1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0])
    tmax = gd.max_deflection(mach)
    # pygasflow minimises numerically (bounded Brent, xatol 1e-5 in beta -> ~1e-10 in theta)
    np.testing.assert_allclose(np.degrees(tmax), max_theta_from_mach(mach), rtol=1e-7)
    # NACA 1135 chart 2: 22.97 deg at M = 2, 45.58 deg for M -> inf
    assert round(float(np.degrees(gd.max_deflection(2.0))), 2) == 22.97
    assert round(float(np.degrees(gd.max_deflection(1e6))), 2) == 45.58
    # it is the maximum of the independent forward relation theta(beta)
    for m, t in zip(mach, tmax, strict=True):
        beta = np.linspace(np.arcsin(1.0 / m) + 1e-9, 0.5 * np.pi - 1e-9, 200001)
        theta = _theta_beta_mach(m, beta, 1.4)
        assert np.nanmax(theta) <= t * (1 + 1e-12)
        assert np.nanmax(theta) >= t * (1 - 1e-8)
    # attached just below, detached just above
    s = gd.oblique_shock(mach, np.stack([tmax * (1 - 1e-9), tmax * (1 + 1e-9)]))
    assert s.attached[0].all() and not s.attached[1].any()


def test_detached_elements_are_nan_not_an_error(strict_fp):
    mach = np.array([1.2, 2.0, 3.0, 10.0, 30.0, 5.0])
    theta = np.radians([10.0, 10.0, 40.0, 10.0, 60.0, 100.0])  # 1.2@10 deg, 3@40, 30@60, 5@100
    s = gd.oblique_shock(mach, theta)
    np.testing.assert_array_equal(s.attached, [False, True, False, True, False, False])
    for field in (s.beta_rad, s.mach2, s.p_ratio, s.rho_ratio, s.T_ratio):
        assert np.isnan(field[~s.attached]).all()
        assert np.isfinite(field[s.attached]).all()
    single = gd.oblique_shock(2.0, np.radians(30.0))
    assert not single.attached and np.isnan(single.beta_rad)


def test_broadcasting_and_scalars():
    mach = np.array([2.0, 5.0, 10.0])[:, None]
    theta = np.radians([0.0, 5.0, 10.0, 15.0])
    s = gd.oblique_shock(mach, theta)
    assert all(np.shape(f) == (3, 4) for f in s)
    np.testing.assert_allclose(s.p_ratio[2, 2], gd.oblique_shock(10.0, theta[2]).p_ratio, rtol=0)
    g = gd.oblique_shock(5.0, 0.1, gamma=np.array([1.2, 1.4, 1.67]))
    assert g.p_ratio.shape == (3,)
    assert isinstance(gd.oblique_shock(3.0, 0.1).p_ratio, np.floating)
    assert isinstance(gd.max_deflection(3.0), np.floating)
    e = gd.expansion(mach, theta)
    assert all(np.shape(f) == (3, 4) for f in e)


@settings(max_examples=200, deadline=None, database=None)
@given(
    mach=st.floats(1.01, 40.0),
    frac=st.floats(0.0, 0.99999),
    gamma=st.floats(1.05, 1.7),
)
def test_oblique_shock_properties(mach, frac, gamma):
    tmax = gd.max_deflection(mach, gamma)
    theta = frac * tmax
    s = gd.oblique_shock(mach, theta, gamma)
    assert s.attached
    mu = np.arcsin(1.0 / mach)
    beta_star = np.arcsin(np.sqrt(gd._detachment_sin2_beta(mach * mach, gamma)))
    assert mu * (1 - 1e-14) <= s.beta_rad <= beta_star * (1 + 1e-12)
    assert s.p_ratio >= 1 - 1e-14 and s.rho_ratio >= 1 - 1e-14 and s.T_ratio >= 1 - 1e-14
    assert s.mach2 <= mach * (1 + 1e-14)
    # exact theta-beta-M relation (Anderson eq. 4.17)
    assert abs(_theta_beta_mach(mach, s.beta_rad, gamma) - theta) <= 1e-12 * max(theta, 1e-3)
    # the stronger of two deflections has the larger shock angle
    s2 = gd.oblique_shock(mach, min(theta * 1.01 + 1e-6, 0.99999 * tmax), gamma)
    assert s2.beta_rad >= s.beta_rad


# ----------------------------------------------------------------------------------------
# normal shock


@pytest.mark.parametrize(
    "mach, p, mach2, rho, temp, p0",
    [  # NACA 1135 table II (normal shock), 5 significant digits as printed
        (2.0, 4.5000, 0.57735, 2.6667, 1.6875, 0.72087),
        (3.0, 10.333, 0.47519, 3.8571, 2.6790, 0.32834),
        (5.0, 29.000, 0.41523, 5.0000, 5.8000, 0.061716),
        (10.0, 116.50, 0.38758, 5.7143, 20.388, 0.0030448),
    ],
)
def test_normal_shock_naca1135(mach, p, mach2, rho, temp, p0):
    s = gd.normal_shock(mach)
    for value, table in zip(
        (s.p_ratio, s.mach2, s.rho_ratio, s.T_ratio, s.p0_ratio), (p, mach2, rho, temp, p0), strict=True
    ):
        assert float(value) == pytest.approx(table, rel=6e-5)


def test_normal_shock_matches_pygasflow():
    from pygasflow.solvers import normal_shockwave_solver

    mach = np.random.default_rng(3).uniform(1.001, 30.0, 500)
    for gamma in (1.4, 1.2, 5.0 / 3.0):
        _, m2, pr, dr, tr, tpr = normal_shockwave_solver("mu", mach, gamma=gamma)
        ours = gd.normal_shock(mach, gamma)
        for value, expected in zip(ours, (m2, pr, dr, tr, tpr), strict=True):
            np.testing.assert_allclose(value, expected, rtol=1e-12)


# ----------------------------------------------------------------------------------------
# Prandtl-Meyer


def test_prandtl_meyer_angle():
    from pygasflow.isentropic import prandtl_meyer_angle as pgf_nu

    mach = np.concatenate([[1.0], np.random.default_rng(4).uniform(1.0001, 50.0, 1000)])
    for gamma in (1.4, 1.15, 5.0 / 3.0):
        np.testing.assert_allclose(
            np.degrees(gd.prandtl_meyer_angle(mach, gamma)), pgf_nu(mach, gamma), rtol=1e-12, atol=1e-12
        )
    # NACA 1135 table I: nu(2) = 26.380 deg, nu(3) = 49.757 deg, nu(10) = 102.316 deg
    assert round(float(np.degrees(gd.prandtl_meyer_angle(2.0))), 3) == 26.380
    assert round(float(np.degrees(gd.prandtl_meyer_angle(3.0))), 3) == 49.757
    assert round(float(np.degrees(gd.prandtl_meyer_angle(10.0))), 3) == 102.316
    assert round(float(np.degrees(gd.max_prandtl_meyer_angle())), 3) == 130.454


@pytest.mark.parametrize("gamma", [1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 5.0 / 3.0, 2.0, 3.0])
def test_inverse_prandtl_meyer_round_trip(gamma):
    """The fixed Newton count of the module reaches 1e-10 (in fact ~1e-13) everywhere."""
    assert max(gd.INVERSE_PM_NEWTON_ITERATIONS.values()) <= 8
    nu_max = gd.max_prandtl_meyer_angle(gamma)
    nu = nu_max * np.concatenate(
        [
            np.linspace(0.0, 1.0, 20001)[1:-1],
            10.0 ** -np.linspace(1, 12, 500),  # near sonic
            1.0 - 10.0 ** -np.linspace(1, 6, 500),  # near nu_max (M up to ~1e5)
        ]
    )
    mach = gd.inverse_prandtl_meyer(nu, gamma)
    assert np.all(mach >= 1.0)
    np.testing.assert_allclose(gd.prandtl_meyer_angle(mach, gamma), nu, rtol=0, atol=1e-10)
    m_in = np.concatenate([1.0 + np.logspace(-8, 0, 500), np.linspace(2.0, 60.0, 5000)])
    back = gd.inverse_prandtl_meyer(gd.prandtl_meyer_angle(m_in, gamma), gamma)
    np.testing.assert_allclose(back, m_in, rtol=1e-10)
    assert gd.inverse_prandtl_meyer(0.0, gamma) == 1.0
    assert gd.inverse_prandtl_meyer(nu_max, gamma) == np.inf


def test_inverse_prandtl_meyer_matches_pygasflow():
    from pygasflow.isentropic import m_from_prandtl_meyer_angle

    nu_deg = np.random.default_rng(5).uniform(0.5, 120.0, 200)
    ref = m_from_prandtl_meyer_angle(nu_deg)  # bisection, tolerance ~1e-9 or better
    np.testing.assert_allclose(gd.inverse_prandtl_meyer(np.radians(nu_deg)), ref, rtol=1e-8)


# ----------------------------------------------------------------------------------------
# expansion


def test_expansion_matches_isentropic_relations():
    from pygasflow.isentropic import density_ratio, m_from_prandtl_meyer_angle, pressure_ratio, temperature_ratio

    rng = np.random.default_rng(6)
    mach = rng.uniform(1.05, 8.0, 200)
    turn = rng.uniform(0.0, 0.5, 200)
    e = gd.expansion(mach, turn)
    nu2_deg = np.degrees(gd.prandtl_meyer_angle(mach) + turn)
    m2_ref = m_from_prandtl_meyer_angle(nu2_deg)
    np.testing.assert_allclose(e.mach2, m2_ref, rtol=1e-8)
    # ratios through the stagnation state, from the (exact) downstream Mach number
    for value, func in ((e.p_ratio, pressure_ratio), (e.rho_ratio, density_ratio), (e.T_ratio, temperature_ratio)):
        np.testing.assert_allclose(value, func(e.mach2) / func(mach), rtol=1e-12)
    same = gd.expansion(mach, 0.0)
    np.testing.assert_allclose(same.mach2, mach, rtol=1e-13)
    np.testing.assert_allclose(same.p_ratio, 1.0, rtol=1e-12)


@settings(max_examples=150, deadline=None, database=None)
@given(mach=st.floats(1.01, 30.0), t1=st.floats(0.0, 1.0), t2=st.floats(0.0, 1.0))
def test_expansion_is_additive(mach, t1, t2):
    """Prandtl-Meyer turns add: expanding by t1 then t2 equals expanding by t1 + t2."""
    one = gd.expansion(mach, t1)
    both = gd.expansion(mach, t1 + t2)
    if np.isinf(one.mach2):
        assert np.isinf(both.mach2) and both.p_ratio == 0.0
        return
    two = gd.expansion(one.mach2, t2)
    if np.isinf(both.mach2):
        assert np.isinf(two.mach2) or two.p_ratio < 1e-12
        return
    assert float(two.mach2) == pytest.approx(float(both.mach2), rel=1e-9)
    product = float(one.p_ratio * two.p_ratio)
    assert product == pytest.approx(float(both.p_ratio), rel=1e-8, abs=1e-300)
    assert both.p_ratio <= one.p_ratio * (1 + 1e-12) and one.p_ratio <= 1.0 + 1e-12


def test_expansion_vacuum_limit(strict_fp):
    mach = np.array([20.0, 25.0, 30.0, 10.0, 2.0])
    room = gd.max_prandtl_meyer_angle() - gd.prandtl_meyer_angle(mach)
    assert np.degrees(room[2]) < 10.0  # at Mach 30 only ~9.5 deg of turn is left
    turn = np.array([np.radians(45.0), room[1], np.radians(89.0), room[3] * 1.001, room[4] + 1.0])
    e = gd.expansion(mach, turn)
    np.testing.assert_array_equal(e.mach2, np.inf)
    for ratio in e.p_ratio, e.rho_ratio, e.T_ratio:
        np.testing.assert_array_equal(ratio, 0.0)
    # approaching the limit from below, the pressure falls continuously to zero
    near = gd.expansion(30.0, room[2] * np.array([0.9, 0.99, 0.999, 0.9999]))
    assert np.all(np.diff(near.p_ratio) < 0) and near.p_ratio[-1] < 1e-15
    assert np.all(np.isfinite(near.mach2))


# ----------------------------------------------------------------------------------------
# modified Newtonian


def test_newtonian_cp():
    from pygasflow import pressure_coefficient

    mach = np.array([1.5, 2.0, 5.0, 10.0, 20.0, 30.0])
    cp_max = gd.stagnation_pressure_coefficient(mach)
    np.testing.assert_allclose(cp_max, pressure_coefficient(mach, stagnation=True), rtol=1e-12)
    # hypersonic limit for gamma = 1.4 (Anderson 2006, sec. 3.3): 1.839
    assert round(float(gd.stagnation_pressure_coefficient(1e5)), 3) == 1.839
    theta = np.radians([-30.0, 0.0, 10.0, 45.0, 90.0])
    cp = gd.newtonian_cp(theta, 10.0)
    expected = cp_max[3] * np.array([0.0, 0.0, np.sin(theta[2]) ** 2, 0.5, 1.0])
    np.testing.assert_allclose(cp, expected, rtol=1e-14, atol=0)
    assert gd.newtonian_cp(theta[:, None], mach).shape == (5, 6)


# ----------------------------------------------------------------------------------------
# thin flat plate, shock-expansion theory


def _flat_plate(mach, alpha_rad, gamma=1.4):
    """Lift and drag coefficients of an inviscid thin flat plate (chord 1) from the pressure
    force on its two faces: windward (lower) face compressed by an oblique shock through
    alpha, leeward (upper) face expanded by a Prandtl-Meyer fan through alpha."""
    p_lower = gd.oblique_shock(mach, alpha_rad, gamma).p_ratio
    p_upper = gd.expansion(mach, alpha_rad, gamma).p_ratio
    q_over_p = 0.5 * gamma * mach**2
    # faces' outward normals in wind axes (x downstream, z up): lower face points down-forward
    n_lower = np.array([-np.sin(alpha_rad), -np.cos(alpha_rad)])
    n_upper = -n_lower
    force = -((p_lower - 1.0) * n_lower + (p_upper - 1.0) * n_upper) / q_over_p
    return force[1], force[0]  # c_l (z), c_d (x)


def test_flat_plate_shock_expansion():
    c_l, c_d = _flat_plate(10.0, np.radians(10.0))
    assert round(float(c_l), 4) == 0.0989
    alpha = np.radians([0.5, 2.0, 5.0, 10.0, 20.0, 30.0])
    c_l, c_d = _flat_plate(10.0, alpha)
    np.testing.assert_allclose(c_l / c_d, 1.0 / np.tan(alpha), rtol=1e-12)
    # linear (Ackeret) limit: c_l -> 4 alpha / sqrt(M^2 - 1)
    for m in (2.0, 3.0, 5.0):
        a = np.radians(0.01)
        assert float(_flat_plate(m, a)[0]) == pytest.approx(4 * a / np.sqrt(m * m - 1), rel=1e-3)


# ----------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda: gd.oblique_shock(1.0, 0.1), "mach must be > 1"),
        (lambda: gd.oblique_shock([2.0, 0.8], 0.1), "got 0.8"),
        (lambda: gd.oblique_shock(np.nan, 0.1), "mach must be finite, got nan"),
        (lambda: gd.oblique_shock(3.0, np.inf), "theta_rad must be finite, got inf"),
        (lambda: gd.oblique_shock(3.0, -0.1), "theta_rad must be >= 0"),
        (lambda: gd.oblique_shock(3.0, 0.1, gamma=1.0), "gamma must be > 1"),
        (lambda: gd.max_deflection(0.5), "mach must be > 1"),
        (lambda: gd.normal_shock(1.0), "mach must be > 1"),
        (lambda: gd.prandtl_meyer_angle(0.9), "mach must be >= 1, got 0.9"),
        (lambda: gd.inverse_prandtl_meyer(-0.1), "nu_rad must be in"),
        (lambda: gd.inverse_prandtl_meyer(2.5), "got 2.5"),
        (lambda: gd.expansion(3.0, -0.2), "turn_rad must be >= 0"),
        (lambda: gd.expansion(np.inf, 0.2), "mach must be finite, got inf"),
        (lambda: gd.newtonian_cp(0.1, 1.0), "mach must be > 1"),
        (lambda: gd.newtonian_cp(2.0, 5.0), "theta_rad must be in [-pi/2, pi/2], got 2.0"),
    ],
)
def test_bad_input_raises_input_error(call, fragment):
    with pytest.raises(InputError) as info:
        call()
    assert fragment in str(info.value)
    assert isinstance(info.value, ValueError)
