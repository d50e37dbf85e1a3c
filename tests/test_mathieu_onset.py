"""The onset scale of instability (conclusion 1 of the report) against independent references."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import mathieu


def _k_solve_ivp(a, b, f):
    w, T = 2 * math.pi * f, 1.0 / f
    rhs = lambda t, y: [y[1], -(a + b * math.sin(w * t)) * y[0]]  # noqa: E731
    M = np.column_stack(
        [
            solve_ivp(rhs, (0, T), y0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
            for y0 in ([1.0, 0.0], [0.0, 1.0])
        ]
    )
    return math.log(max(abs(np.linalg.eigvals(M)))) / (T * math.log(10))


def test_onset_brackets_the_stability_boundary_by_solve_ivp():
    """At the paper's condition (a = 66.24, b = 2.23 1/s^2, 1 Hz) the onset is about 34 times p_rms:
    the bracket's lower end is stable and its upper end unstable by an independent integration."""
    r = mathieu.onset_scale(66.24, 2.23, 1.0)
    lo, hi = r.bracket
    assert 30.0 < r.scale < 40.0
    assert hi - lo <= 1e-8 * hi
    assert abs(_k_solve_ivp(66.24, lo * 0.999 * 2.23, 1.0)) < 1e-9
    assert _k_solve_ivp(66.24, hi * 1.001 * 2.23, 1.0) > 1e-6


def test_onset_matches_the_first_tongue_boundary_for_small_modulation():
    """In the standard form y'' + (delta - 2 q cos 2 tau) y = 0 (tau = w t / 2, a time shift turns
    the sine into the cosine) delta = 4a/w^2 and q = 2 s b/w^2; the first tongue's upper edge is
    the characteristic value a_1(q) = 1 + q - q^2/8 - ... (Abramowitz & Stegun sec. 20.2, the power
    series of a_1), i.e. delta = 1 + eps/2 - eps^2/32 with eps = 2 q."""
    f = 1.0
    w = 2 * math.pi * f
    a = (w / 2) ** 2 * 1.004  # 0.4 % above the tongue tip
    b = 0.01
    eps = np.linspace(0, 0.05, 200001)
    delta = 1 + eps / 2 - eps**2 / 32
    eps_on = eps[np.argmin(abs(delta - 4 * a / w**2))]
    expected = eps_on * w**2 / (4 * b)
    r = mathieu.onset_scale(a, b, f, scan_step=0.01, scale_max=20.0)
    assert r.scale == pytest.approx(expected, rel=2e-3)


def test_onset_is_vectorised_zero_when_statically_unstable_and_nan_when_never():
    r = mathieu.onset_scale([66.24, -5.0, 66.24], [2.23, 2.23, 2.23], [1.0, 1.0, 10.0])
    assert r.scale[1] == 0.0
    assert np.isnan(r.scale[2])  # the 10 Hz tongues lie far above a = 66 for s <= 200
    assert r.scale[0] == pytest.approx(mathieu.onset_scale(66.24, 2.23, 1.0).scale, rel=1e-12)


def test_damping_delays_the_onset():
    undamped = mathieu.onset_scale(66.24, 2.23, 1.0).scale
    damped = mathieu.onset_scale(66.24, 2.23, 1.0, damping=0.5).scale
    assert damped > undamped


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"scale_max": 0.0}, "scale_max"),
        ({"scan_step": -1.0}, "scan_step"),
        ({"scan_step": 500.0}, "scan_step"),
        ({"rtol": float("nan")}, "rtol"),
    ],
)
def test_bad_input(kw, match):
    with pytest.raises(InputError, match=match):
        mathieu.onset_scale(66.24, 2.23, 1.0, **kw)
