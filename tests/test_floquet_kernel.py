"""The n x n Floquet kernel's pieces (issue 17 speed-up) against independent references.

``expm_batched`` (Paterson-Stockmeyer Taylor, degree and scaling from the norm) against
``scipy.linalg.expm``; ``balancing_scales`` is exact (powers of 2) and shrinks the norm;
``linear_monodromy`` on a stiff, badly scaled system against ``solve_ivp``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from hsv_jsbsim.stability._core import floquet as fl


@pytest.mark.parametrize("scale", [1e-6, 0.05, 0.7, 3.0])
def test_expm_batched_matches_scipy(scale):
    rng = np.random.default_rng(11)
    X = rng.normal(size=(30, 4, 4)) * scale  # 1-norms up to about 4 x 3 scale: 0 to 5 squarings
    got = fl.expm_batched(X)
    ref = np.array([expm(x) for x in X])
    err = np.abs(got - ref).max(axis=(-2, -1)) / np.abs(ref).max(axis=(-2, -1))
    assert err.max() < 1e-14 * max(1.0, 4 * scale) ** 2
    fixed = fl.expm_batched(X, degree=18)  # a fixed degree (more terms than needed) agrees too
    np.testing.assert_allclose(fixed, got, rtol=0, atol=1e-14 * max(1.0, 4 * scale) ** 2 * np.abs(ref).max())


def test_expm_plan_meets_its_bound():
    for norm in (0.0, 1e-9, 0.01, 0.3, 1.0, 2.5, 17.0, 1e3):
        s, m, q = fl._expm_plan(norm)
        th = norm / 2.0**s
        assert th <= 1.0 and 1 <= q <= m <= 18
        assert th ** (m + 1) / np.prod(np.arange(1.0, m + 2)) * np.exp(th) <= 2.0**-54


def test_expm_batched_overflowed_input_gives_nan():
    assert np.all(np.isnan(fl.expm_batched(np.full((2, 3, 3), np.inf))))


def test_balancing_scales_exact_and_balanced():
    rng = np.random.default_rng(2)
    Z = np.abs(rng.normal(size=(50, 4, 4))) * np.array([1.0, 1e3, 1e3, 1e-2])[:, None]
    d = fl.balancing_scales(Z)
    assert np.all(np.log2(d) == np.round(np.log2(d)))  # powers of 2: D^-1 Z D is exact
    B = Z * (d[..., None, :] / d[..., :, None])
    off = ~np.eye(4, dtype=bool)
    # each scaling minimises the off-diagonal sum of its row and column: the total never grows
    total = lambda X: np.where(off, X, 0.0).sum(axis=(-2, -1))  # noqa: E731
    assert np.all(total(B) <= total(Z) * (1 + 1e-12)) and np.median(total(B) / total(Z)) < 0.5
    r = np.where(off, B, 0).sum(-1)
    c = np.where(off, B, 0).sum(-2)
    assert np.all((r / c < 4.01) & (c / r < 4.01))
    # eigenvalues unchanged to rounding (a similarity)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(B)), np.sort_complex(np.linalg.eigvals(Z)), rtol=1e-9)


@pytest.mark.slow
def test_linear_monodromy_stiff_unbalanced_against_solve_ivp():
    # a lateral-like system: rad and rad/s states, a fast real pole and a 6 rad/s oscillation
    A0 = np.array(
        [
            [-0.05, 0.02, -1.0, 0.002],
            [-900.0, -60.0, 3.0, -200.0],
            [40.0, -0.5, -0.4, -1.0],
            [0.0, 1.0, 0.0, 0.0],
        ]
    )
    A1 = np.zeros((4, 4))
    A1[1, 0], A1[2, 0] = 300.0, 15.0
    w = 2 * np.pi * 1.0
    M, L = fl.linear_monodromy(A0, A1, w, fl.linear_steps(A0, A1, w))

    def rhs(t, y):
        return ((A0 + A1 * np.sin(w * t)) @ y.reshape(4, 4)).ravel()

    sol = solve_ivp(rhs, (0.0, 1.0), np.eye(4).ravel(), method="Radau", rtol=1e-12, atol=1e-14)
    ref = sol.y[:, -1].reshape(4, 4)
    ln_mu = np.log(np.max(np.abs(np.linalg.eigvals(M)))) + L
    ln_ref = np.log(np.max(np.abs(np.linalg.eigvals(ref))))
    assert ln_mu == pytest.approx(ln_ref, abs=1e-7)
