"""Tests of hsv_jsbsim.prms.signals: the precomputed fluctuation modulations.

The Ornstein-Uhlenbeck sequences are checked against moments computed here independently:
the point samples against the OU autocorrelation exp(-|s|/tau), the step averages against a
numerical double integral (scipy dblquad) of that autocorrelation over two steps, and the
low-frequency spectrum against the Laganelli-Wolfe Lorentzian G(0) = 4 p_rms^2 tau.
"""

import numpy as np
import pytest
from scipy.integrate import dblquad
from scipy.signal import welch

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.signals import FluctuationSpec, laganelli_tau_s, ou_average_rms, synthesise

N = 400_000


def _cov_average_exact(tau, dt, lag):
    """Cov of the step means of a unit-variance OU process, lag in steps, by double quadrature."""
    val, _ = dblquad(lambda v, u: np.exp(-abs(lag * dt + v - u) / tau), 0.0, dt, 0.0, dt, epsabs=1e-14, epsrel=1e-12)
    return val / dt**2


def test_sine_is_the_exact_sine():
    g = synthesise({"model": "sine", "freq_hz": 2.5, "phase_rad": 0.3}, 1000, 1e-3)
    t = np.arange(1000) * 1e-3
    np.testing.assert_allclose(g, np.sin(2 * np.pi * 2.5 * t + 0.3), atol=1e-15)
    assert g.dtype == np.float64 and g.flags.c_contiguous


def test_multi_sine_is_the_sum():
    spec = {"model": "multi-sine", "freqs_hz": [1.0, 3.0], "amplitudes": [1.0, 0.5], "phases_rad": [0.0, 1.0]}
    g = synthesise(spec, 500, 2e-3)
    t = np.arange(500) * 2e-3
    np.testing.assert_allclose(g, np.sin(2 * np.pi * t) + 0.5 * np.sin(6 * np.pi * t + 1.0), atol=1e-14)
    # random phases: seeded and reproducible, different seeds differ
    spec = {"model": "multi-sine", "freqs_hz": [1.0, 3.0], "random_phase": True}
    a, b, c = (synthesise(spec, 200, 1e-3, seed=s) for s in (1, 1, 2))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("tau, dt", [(0.01, 0.001), (0.001, 0.001)])
def test_ou_point_samples_have_unit_variance_and_ou_correlation(tau, dt):
    g = synthesise({"model": "broadband", "tau_s": tau, "sampling": "point"}, N, dt, seed=7)
    rho = np.exp(-dt / tau)
    # standard errors of the sample variance / lag-1 correlation of an AR(1) sequence
    n_eff = N * (1 - rho**2) / (1 + rho**2)
    assert np.var(g) == pytest.approx(1.0, abs=5 * np.sqrt(2.0 / n_eff))
    r1 = np.mean(g[1:] * g[:-1]) / np.var(g)
    assert r1 == pytest.approx(rho, abs=5 * np.sqrt((1 - rho**2) / N) + 5e-3)


@pytest.mark.parametrize("tau, dt", [(0.01, 0.001), (0.001, 0.001), (1e-5, 0.001)])
def test_ou_step_averages_match_the_exact_covariance(tau, dt):
    g = synthesise({"model": "broadband", "tau_s": tau}, N, dt, seed=11)
    var0 = _cov_average_exact(tau, dt, 0)
    cov1 = _cov_average_exact(tau, dt, 1)
    assert ou_average_rms(tau, dt) ** 2 == pytest.approx(var0, rel=1e-7)
    assert np.var(g) == pytest.approx(var0, rel=0.02)
    assert np.mean(g[1:] * g[:-1]) == pytest.approx(cov1, abs=0.01 * var0)


def test_step_averages_keep_the_lorentzian_level_when_tau_is_below_dt():
    # tau << dt: point samples would be white with variance 1 (one-sided level 2 dt = 2e-3),
    # the averages keep G(0) = 4 tau (p_rms = 1)
    tau, dt = 1e-5, 1e-3
    g = synthesise({"model": "broadband", "tau_s": tau}, N, dt, seed=3)
    f, pxx = welch(g, fs=1.0 / dt, nperseg=4096)
    low = (f > 0) & (f < 20.0)
    level = np.mean(pxx[low])
    assert level == pytest.approx(4 * tau, rel=0.1)
    gp = synthesise({"model": "broadband", "tau_s": tau, "sampling": "point"}, N, dt, seed=3)
    f, pxx = welch(gp, fs=1.0 / dt, nperseg=4096)
    assert np.mean(pxx[low]) == pytest.approx(2 * dt, rel=0.1)


def test_broadband_is_seeded():
    spec = {"model": "broadband", "tau_s": 0.01}
    np.testing.assert_array_equal(synthesise(spec, 1000, 1e-3, seed=5), synthesise(spec, 1000, 1e-3, seed=5))
    assert not np.allclose(synthesise(spec, 1000, 1e-3, seed=5), synthesise(spec, 1000, 1e-3, seed=6))


def test_laganelli_tau():
    assert laganelli_tau_s(2.0, 1e-3, 1000.0) == pytest.approx(2.0**1.433 * 1e-6, rel=1e-12)
    with pytest.raises(InputError, match="delta_star"):
        laganelli_tau_s(2.0, -1e-3, 1000.0)


def test_spec_properties_and_dt_check():
    s = FluctuationSpec.from_dict({"model": "sine", "freq_hz": 10.0, "scale": 2.0})
    assert s.parametric and s.periodic_freq_hz == 10.0 and s.scale == 2.0
    s.check_dt(0.005)  # exactly 20 steps per period
    with pytest.raises(InputError, match="steps per period"):
        s.check_dt(0.0051)
    assert not FluctuationSpec.from_dict({"model": "sine-additive", "freq_hz": 1.0}).parametric
    assert FluctuationSpec.from_dict({"model": "multi-sine", "freqs_hz": [1, 2]}).periodic_freq_hz is None
    assert FluctuationSpec.from_dict({"model": "broadband", "tau_s": 1e-3}).max_freq_hz is None


@pytest.mark.parametrize(
    "d, match",
    [
        ({"model": "sinus"}, "unknown fluctuation model"),
        ({"model": "sine"}, "freq_hz"),
        ({"model": "sine", "freq_hz": -1.0}, "positive"),
        ({"model": "sine", "freq_hz": 1.0, "frequency": 2.0}, "unknown fluctuation key"),
        ({"model": "multi-sine", "freqs_hz": [1, 2], "amplitudes": [1.0]}, "amplitudes"),
        ({"model": "broadband", "sampling": "mean"}, "sampling"),
        ({"model": "sine", "freq_hz": 1.0, "scale": float("nan")}, "finite"),
        ({"model": "sine", "freq_hz": 1.0, "N_amplitude_Nm": 3.0}, "sine-additive"),
        ({"model": "sine", "freq_hz": 1.0, "amplitude": "energy"}, "amplitude"),
        ("sine", "dict"),
    ],
)
def test_bad_specs(d, match):
    with pytest.raises(InputError, match=match):
        FluctuationSpec.from_dict(d)


def test_broadband_needs_tau():
    with pytest.raises(InputError, match="tau_s"):
        synthesise({"model": "broadband"}, 10, 1e-3)
