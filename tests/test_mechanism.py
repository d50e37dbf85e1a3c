"""Mechanism classification against systems whose roots and Floquet exponents are known exactly."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import mechanism as mech


def _companion(roots):
    """A real matrix whose eigenvalues are exactly ``roots`` (a conjugate-closed set)."""
    c = np.real(np.poly(roots))
    n = len(roots)
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -c[:0:-1]
    return A


@pytest.mark.parametrize(
    "roots, k_forced, expected",
    [
        ([-1 + 3j, -1 - 3j, -5.0, -0.1], 0.0, "stable"),
        ([-1 + 3j, -1 - 3j, -5.0, +0.3], 0.0, "static_divergence"),  # a real root in the RHP
        ([+0.2 + 3j, +0.2 - 3j, -5.0, -0.1], 0.0, "dynamic_instability"),  # an unstable Dutch roll
        ([-1e-3 + 3j, -1e-3 - 3j, -5.0, -0.1], 0.05, "parametric_resonance"),
        ([+0.2 + 3j, +0.2 - 3j, -5.0, +0.3], 0.5, "static_divergence"),  # precedence: no fluctuation needed
        ([-1 + 3j, -1 - 3j, -5.0, 1e-8], 0.0, "stable"),  # inside the neutral band
    ],
)
def test_linear_mechanism_from_known_roots(roots, k_forced, expected):
    lam = np.linalg.eigvals(_companion(roots))
    assert mech.linear_mechanism(lam, k_forced) == expected


def test_linear_mechanism_is_vectorised():
    lam = np.stack([np.linalg.eigvals(_companion(r)) for r in ([-1 + 3j, -1 - 3j], [0.5, -2.0], [0.1 + 1j, 0.1 - 1j])])
    got = mech.linear_mechanism(lam, [0.0, 0.0, 0.0])
    assert got.tolist() == ["stable", "static_divergence", "dynamic_instability"]


def _floquet_k_solve_ivp(a, b, f):
    """Largest Floquet exponent [log10/s] of beta'' = -(a + b sin wt) beta by solve_ivp (independent)."""
    w, T = 2 * math.pi * f, 1.0 / f
    rhs = lambda t, y: [y[1], -(a + b * math.sin(w * t)) * y[0]]  # noqa: E731
    M = np.column_stack([solve_ivp(rhs, (0, T), y0, rtol=1e-11, atol=1e-13).y[:, -1] for y0 in ([1, 0], [0, 1])])
    return math.log(max(abs(np.linalg.eigvals(M)))) / (T * math.log(10))


@pytest.mark.parametrize(
    "a, b, expected",
    [
        ((math.pi * 1.0) ** 2, 2.0, "parametric_resonance"),  # the first tongue of f = 1 Hz (w/2 = sqrt(a))
        (60.0, 2.0, "stable"),  # between tongues
        (-5.0, 0.0, "static_divergence"),  # negative stiffness
    ],
)
def test_paper_mechanism_of_the_mathieu_equation(a, b, expected):
    k = _floquet_k_solve_ivp(a, b, 1.0)
    assert mech.paper_mechanism(a, k) == expected
    A0 = np.array([[0.0, 1.0], [-a, 0.0]])
    assert mech.linear_mechanism(np.linalg.eigvals(A0), k) == expected


def test_run_mechanism_limits_and_saturation():
    assert mech.run_mechanism("stable", departed=False) == "stable"
    assert mech.run_mechanism("stable", departed=True) == "departure"
    assert mech.run_mechanism("static_divergence", departed=True) == "static_divergence"
    assert mech.run_mechanism("parametric_resonance", departed=False, saturated_share=0.5) == "control_saturation"
    assert mech.run_mechanism("stable", departed=False, saturated_share=0.05) == "stable"


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: mech.linear_mechanism(np.array([]), 0.0), "eigenvalues"),
        (lambda: mech.linear_mechanism([np.nan], 0.0), "finite"),
        (lambda: mech.linear_mechanism([1.0], np.nan), "k_forced"),
        (lambda: mech.run_mechanism("wobbly", departed=False), "unknown mechanism"),
        (lambda: mech.run_mechanism("stable", departed=False, saturated_share=2.0), "saturated_share"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(InputError, match=match):
        call()


# ----------------------------------------------------------------------------- bounded growth
def _grow(t, k_log10_per_s, beta0=0.01, f_osc=1.5):
    return beta0 * 10.0 ** (k_log10_per_s * t) * np.sin(2 * math.pi * f_osc * t + 0.3)


def test_bounded_growth_of_a_saturating_and_a_beating_record():
    t = np.arange(0.0, 60.0, 0.01)
    # a growth limited by tanh at 1 deg: bounded just under the limit
    sat = np.tanh(_grow(t, 0.4))
    ok, amp = mech.bounded_growth(t, sat)
    assert ok and 0.9 < amp <= 1.0
    # a growth that stops and beats between about 0.2 and 1.1 deg (the envelope a detuned
    # tongue gives): bounded, at the second half's peak
    env = np.minimum(0.01 * 10.0 ** (0.4 * t), 0.65 + 0.45 * np.cos(2 * math.pi * t / 20.0))
    beat = env * np.sin(2 * math.pi * 1.5 * t)
    ok, amp = mech.bounded_growth(t, beat)
    assert ok and amp == pytest.approx(np.max(np.abs(beat[t > 30.0])))
    # the estimator's plateau, when it found one, is the amplitude
    assert mech.bounded_growth(t, beat, plateau_amplitude=0.8) == (True, 0.8)


@pytest.mark.parametrize("k", [0.05, -0.5])
def test_unbounded_or_decaying_records_are_not_bounded(k):
    """An exponential that keeps growing (0.05 log10/s adds 1.5 decades over 30 s) and a
    decay from the start are not bounded."""
    t = np.arange(0.0, 60.0, 0.01)
    ok, amp = mech.bounded_growth(t, _grow(t, k))
    assert not ok and math.isnan(amp)


# --------------------------------------------------- the paper's 1-DOF form at the trim alpha
@pytest.mark.slow
@pytest.mark.parametrize("altitude_m", [25000.0, 30000.0, 35000.0])
def test_25_to_35_km_the_one_dof_form_diverges_statically(altitude_m):
    """The 0.1 vehicle (preset htv2_like_low_fins, L_beta 2.9 times the paper's): at the tables'
    vertical trim (Mach 8) the -alpha0 L_beta/Ix term makes the 1-DOF a < 0: its k is the real
    root sqrt(-a) (closed form of beta'' = -a beta, b = 0 here) and the mechanism is a static
    divergence; the 4-state model with the roll hold is stable.  The default's fitted fins keep
    a > 0 there, and its scheduled SAS keeps the 4-state model stable."""
    from hsv_jsbsim.aero.components import build_default_components
    from hsv_jsbsim.jsbsim.predictions import predicted_growth
    from hsv_jsbsim.stability.trim import vertical_trim
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    v = load_vehicle("htv2_like_low_fins")
    alpha, _ = vertical_trim(v, build_default_components(v), altitude_m, 8.0)
    pred = predicted_growth(v, altitude_m, 8.0, alpha_deg=alpha)  # unforced: b = 0
    a = pred["a_per_s2"]
    assert a < 0
    assert pred["k_mathieu"] == pytest.approx(math.sqrt(-a) / math.log(10.0), rel=1e-6)
    assert pred["mechanism_paper"] == "static_divergence"
    assert pred["mechanism_linear"] == "stable" and pred["k_lateral_unforced"] < 0
    d = load_vehicle("htv2_like")
    alpha, _ = vertical_trim(d, build_default_components(d), altitude_m, 8.0)
    pred = predicted_growth(d, altitude_m, 8.0, alpha_deg=alpha)
    assert pred["a_per_s2"] > 0 and pred["mechanism_paper"] != "static_divergence"
    assert pred["mechanism_linear"] == "stable" and pred["k_lateral_unforced"] < 0
