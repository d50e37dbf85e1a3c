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


@pytest.mark.parametrize("roots, k_forced, expected", [
    ([-1 + 3j, -1 - 3j, -5.0, -0.1], 0.0, "stable"),
    ([-1 + 3j, -1 - 3j, -5.0, +0.3], 0.0, "static_divergence"),          # a real root in the RHP
    ([+0.2 + 3j, +0.2 - 3j, -5.0, -0.1], 0.0, "dynamic_instability"),    # an unstable Dutch roll
    ([-1e-3 + 3j, -1e-3 - 3j, -5.0, -0.1], 0.05, "parametric_resonance"),
    ([+0.2 + 3j, +0.2 - 3j, -5.0, +0.3], 0.5, "static_divergence"),      # precedence: no fluctuation needed
    ([-1 + 3j, -1 - 3j, -5.0, 1e-8], 0.0, "stable"),                     # inside the neutral band
])
def test_linear_mechanism_from_known_roots(roots, k_forced, expected):
    lam = np.linalg.eigvals(_companion(roots))
    assert mech.linear_mechanism(lam, k_forced) == expected


def test_linear_mechanism_is_vectorised():
    lam = np.stack([np.linalg.eigvals(_companion(r)) for r in
                    ([-1 + 3j, -1 - 3j], [0.5, -2.0], [0.1 + 1j, 0.1 - 1j])])
    got = mech.linear_mechanism(lam, [0.0, 0.0, 0.0])
    assert got.tolist() == ["stable", "static_divergence", "dynamic_instability"]


def _floquet_k_solve_ivp(a, b, f):
    """Largest Floquet exponent [log10/s] of beta'' = -(a + b sin wt) beta by solve_ivp (independent)."""
    w, T = 2 * math.pi * f, 1.0 / f
    rhs = lambda t, y: [y[1], -(a + b * math.sin(w * t)) * y[0]]  # noqa: E731
    M = np.column_stack([solve_ivp(rhs, (0, T), y0, rtol=1e-11, atol=1e-13).y[:, -1] for y0 in ([1, 0], [0, 1])])
    return math.log(max(abs(np.linalg.eigvals(M)))) / (T * math.log(10))


@pytest.mark.parametrize("a, b, expected", [
    ((math.pi * 1.0) ** 2, 2.0, "parametric_resonance"),   # the first tongue of f = 1 Hz (w/2 = sqrt(a))
    (60.0, 2.0, "stable"),                                  # between tongues
    (-5.0, 0.0, "static_divergence"),                       # negative stiffness
])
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


@pytest.mark.parametrize("call, match", [
    (lambda: mech.linear_mechanism(np.array([]), 0.0), "eigenvalues"),
    (lambda: mech.linear_mechanism([np.nan], 0.0), "finite"),
    (lambda: mech.linear_mechanism([1.0], np.nan), "k_forced"),
    (lambda: mech.run_mechanism("wobbly", departed=False), "unknown mechanism"),
    (lambda: mech.run_mechanism("stable", departed=False, saturated_share=2.0), "saturated_share"),
])
def test_bad_input(call, match):
    with pytest.raises(InputError, match=match):
        call()
