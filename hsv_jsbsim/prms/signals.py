"""Fluctuation time signals for the JSBSim runs: precomputed, seeded, one value per time step.

The injected moments of :mod:`hsv_jsbsim.jsbsim.simulation` are built from a dimensionless
modulation ``g[n]`` (one value per JSBSim step n, held over the step) and the fluctuating
derivatives ``N_betaf, L_betaf`` [N m/rad] of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`:

- parametric models (``"sine"``, ``"broadband"``, ``"multi-sine"``)::

      N_inj(t) = scale * N_betaf * beta(t) * g(t),   L_inj(t) = scale * L_betaf * beta(t) * g(t)

  which turns beta'' + a beta = 0 into beta'' + (a + scale * b * g(t)) beta = 0, the
  paper's Eq. (9) for g = sin(2 pi f t) (Wei & Huang, Eqs. 8-9);
- the forced model (``"sine-additive"``)::

      N_inj(t) = scale * N_amp * g(t),   L_inj(t) = scale * L_amp * g(t)

  with N_amp = N_betaf * beta_ref (default beta_ref = the run's initial sideslip), a moment
  of the same size as the parametric term at the start, but independent of beta.

Models and their ``g``:

``"sine"`` / ``"sine-additive"``
    g = c sin(2 pi f t + phase), with c the amplitude convention's peak factor
    (:data:`AMPLITUDES`, the spec's ``amplitude``):

    - ``amplitude="peak"`` (the default): c = 1, the sine's peak is the p_rms model's
      fluctuating derivative (peak = p_rms), the paper's reading of its Eq. 9; its rms is then
      p_rms/sqrt(2), half the energy of the broadband model at the same ``scale``.  The default
      keeps the paper-reproduction numbers;
    - ``amplitude="rms"``: c = sqrt(2), peak = sqrt(2) p_rms, so the sine's rms is p_rms: equal
      rms (equal energy) with the broadband model, whose rms is p_rms under either convention.

    The convention also sizes a given ``N_amplitude_Nm``/``L_amplitude_Nm`` (sine-additive):
    under "rms" those are the moment's rms.  The reduced models read the same factor:
    :attr:`FluctuationSpec.peak_scale` = scale * c is the multiplier of the Mathieu b at the
    sine's peak.
``"multi-sine"``
    g = c sum_i A_i sin(2 pi f_i t + phase_i); amplitudes A_i relative to the p_rms model (each
    component's peak under "peak", each component's rms under "rms"), phases given or drawn
    uniformly from ``seed`` (``random_phase=True``).
``"broadband"``
    g = p'(t)/p_rms, a stationary Gaussian (Ornstein-Uhlenbeck) process of unit variance with
    the Laganelli-Wolfe Lorentzian one-sided spectrum of the wall pressure::

        G(f) = 4 p_rms^2 tau / (1 + (2 pi f tau)^2),   tau = F^1.433 delta* / U_e

    (Laganelli, Martellucci & Shaw, AIAA J. 21(4), 1983; Laganelli & Wolfe, J. Aircraft
    30(6), 1993); its autocorrelation is p_rms^2 exp(-|s|/tau), so the integral of G over f
    is p_rms^2.  It is synthesised exactly (no discretisation error), following Gillespie,
    "Exact numerical simulation of the Ornstein-Uhlenbeck process and its integral",
    Phys. Rev. E 54, 2084 (1996):

    - ``sampling="point"``: g[n] = x(t_n), the AR(1) sequence x[n+1] = rho x[n] +
      sqrt(1 - rho^2) e[n], rho = exp(-dt/tau), x[0] ~ N(0, 1): rms exactly 1, i.e. the
      model's p_rms;
    - ``sampling="average"`` (default): g[n] = the mean of x(t) over the step [t_n, t_n+1),
      drawn jointly with x exactly.  This is the input a step-held (zero-order-hold) moment
      should carry: its spectrum equals G(f) well below the Nyquist frequency even when
      tau << dt, whereas point samples held over a step would overstate the low-frequency
      level by about dt/(2 tau).  Its rms is below 1 by the part of G above Nyquist:
      rms^2 = 2 (tau/dt)^2 (dt/tau - 1 + exp(-dt/tau)).

All arrays are float64, contiguous, made once per run (no per-step allocation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hsv_jsbsim.errors import InputError

__all__ = [
    "AMPLITUDES",
    "MODELS",
    "MIN_STEPS_PER_PERIOD",
    "FluctuationSpec",
    "laganelli_tau_s",
    "ou_average_rms",
    "synthesise",
]

MODELS = ("sine", "sine-additive", "broadband", "multi-sine")
#: dt must give at least this many steps per period of the highest forcing frequency.
MIN_STEPS_PER_PERIOD = 20
SAMPLINGS = ("average", "point")
#: Amplitude conventions of the sine models: "peak" (peak = p_rms, the paper's, default) or "rms"
#: (peak = sqrt(2) p_rms: the rms of the broadband model); module docstring.
AMPLITUDES = ("peak", "rms")
_SINE_MODELS = ("sine", "sine-additive", "multi-sine")

_KEYS = {
    "model",
    "freq_hz",
    "phase_rad",
    "scale",
    "freqs_hz",
    "amplitudes",
    "phases_rad",
    "random_phase",
    "tau_s",
    "sampling",
    "update_interval_s",
    "beta_ref_deg",
    "N_amplitude_Nm",
    "L_amplitude_Nm",
    "amplitude",
}


def laganelli_tau_s(F, delta_star_m, edge_velocity_m_s):
    """Correlation time tau = F^1.433 delta* / U_e [s] of the Laganelli-Wolfe spectrum.

    ``F`` is Laganelli's compressibility factor F = 0.5 + (T_w/T_e)(0.5 + 0.09 M_e^2) +
    0.04 M_e^2 (dimensionless), ``delta_star_m`` the boundary-layer displacement thickness [m],
    ``edge_velocity_m_s`` the boundary-layer edge velocity [m/s].  Vectorised.
    """
    F = np.asarray(F, dtype=float)
    d = np.asarray(delta_star_m, dtype=float)
    u = np.asarray(edge_velocity_m_s, dtype=float)
    if np.any(~np.isfinite(F) | (F <= 0)):
        raise InputError(f"F must be positive, got {F!r}")
    if np.any(~np.isfinite(d) | (d <= 0)):
        raise InputError(f"delta_star_m must be positive, got {d!r}")
    if np.any(~np.isfinite(u) | (u <= 0)):
        raise InputError(f"edge_velocity_m_s must be positive, got {u!r}")
    return F**1.433 * d / u


def ou_average_rms(tau_s, dt_s):
    """rms of the step-averaged unit-variance OU process: sqrt(2 (tau/dt)^2 (dt/tau - 1 + e^(-dt/tau)))."""
    h = dt_s / tau_s
    # -expm1(-h) = 1 - e^-h; h - (1 - e^-h) computed without cancellation for small h
    val = (h + np.expm1(-h)) * 2.0 / h**2 if h > 1e-4 else 1.0 - h / 3.0 + h * h / 12.0
    return math.sqrt(val)


def _ou(n_steps, dt_s, tau_s, rng, sampling):
    """Exact unit-variance OU samples (point) or step averages (average); Gillespie (1996)."""
    mu = math.exp(-dt_s / tau_s)
    n1 = rng.standard_normal(n_steps)
    x0 = rng.standard_normal()
    sig_x = math.sqrt(-math.expm1(-2.0 * dt_s / tau_s))  # sqrt(1 - mu^2)
    # x[n+1] = mu x[n] + sig_x n1[n]; x[0] = x0 (stationary start)
    drive = np.empty(n_steps)
    drive[0] = x0
    drive[1:] = sig_x * n1[:-1]
    from scipy.signal import lfilter  # scipy.signal is heavy: imported where needed

    x = lfilter([1.0], [1.0, -mu], drive)
    if sampling == "point":
        return np.ascontiguousarray(x)
    # integral Y over [t_n, t_n+1] given x[n]: mean tau (1 - mu) x[n]; noise correlated with
    # the noise n1[n] that moves x[n] -> x[n+1] (Gillespie 1996, Eqs. 2.9-2.12, with
    # sigma^2 = c tau / 2 = 1)
    h = dt_s / tau_s
    one_m_mu = -math.expm1(-h)
    var_y = 2.0 * tau_s**2 * (h - 2.0 * one_m_mu + 0.5 * (1.0 - mu * mu))
    if h < 1e-3:  # series for small h (cancellation): 2 tau^2 (h^3/3 - h^4/4 + ...)
        var_y = 2.0 * tau_s**2 * (h**3 / 3.0 - h**4 / 4.0 + 7.0 * h**5 / 60.0)
    cov_xy = tau_s * one_m_mu**2
    sig_y = math.sqrt(max(var_y, 0.0))
    if sig_x > 0.0 and sig_y > 0.0:
        rho_xy = min(cov_xy / (sig_x * sig_y), 1.0)
    else:
        rho_xy = 0.0
    n2 = rng.standard_normal(n_steps)
    y = tau_s * one_m_mu * x + sig_y * (rho_xy * n1 + math.sqrt(max(1.0 - rho_xy**2, 0.0)) * n2)
    return np.ascontiguousarray(y / dt_s)


@dataclass(frozen=True)
class FluctuationSpec:
    """A validated fluctuation request, made from the dict given to ``simulate``.

    Keys (all but ``model`` optional):
    ``model`` (one of :data:`MODELS`); ``scale`` (multiplies the fluctuating derivatives, so the
    Mathieu b becomes scale*b; default 1); ``freq_hz`` and ``phase_rad`` (sine models);
    ``freqs_hz``, ``amplitudes``, ``phases_rad``, ``random_phase`` (multi-sine);
    ``tau_s`` and ``sampling`` (broadband; tau_s default from the flight condition);
    ``update_interval_s`` (how often the coefficients N_betaf, L_betaf are re-evaluated at
    the current Mach, altitude and angle of attack; default 1 s; 0 or None = only at the start);
    ``beta_ref_deg``, ``N_amplitude_Nm``, ``L_amplitude_Nm`` (sine-additive);
    ``amplitude`` (one of :data:`AMPLITUDES`: ``"peak"``, the default, peak = p_rms as in the
    paper, or ``"rms"``, peak = sqrt(2) p_rms, equal rms with the broadband model; it applies to
    the sine models and is accepted, without effect, for broadband, whose rms is p_rms).
    """

    model: str
    scale: float = 1.0
    freq_hz: float | None = None
    phase_rad: float = 0.0
    freqs_hz: tuple = ()
    amplitudes: tuple = ()
    phases_rad: tuple | None = None
    random_phase: bool = False
    tau_s: float | None = None
    sampling: str = "average"
    update_interval_s: float | None = 1.0
    beta_ref_deg: float | None = None
    N_amplitude_Nm: float | None = None
    L_amplitude_Nm: float | None = None
    amplitude: str = "peak"

    @property
    def peak_factor(self) -> float:
        """Peak of the unit-``scale`` modulation's sine (per unit relative amplitude): 1 under
        ``amplitude="peak"``, sqrt(2) under ``"rms"``; 1 for broadband (module docstring)."""
        if self.model in _SINE_MODELS and self.amplitude == "rms":
            return math.sqrt(2.0)
        return 1.0

    @property
    def peak_scale(self) -> float:
        """scale * :attr:`peak_factor`: the factor on the Mathieu b at the sine's peak, i.e. the
        b the reduced models must use (beta'' + (a + peak_scale b sin(w t)) beta = 0)."""
        return self.scale * self.peak_factor

    @property
    def parametric(self) -> bool:
        """True when the moment is proportional to beta (all models but ``sine-additive``)."""
        return self.model != "sine-additive"

    @property
    def periodic_freq_hz(self) -> float | None:
        """The single forcing frequency [Hz] for the stroboscopic growth fit, or None."""
        if self.model in ("sine", "sine-additive"):
            return self.freq_hz
        if self.model == "multi-sine" and len(self.freqs_hz) == 1:
            return self.freqs_hz[0]
        return None

    @property
    def max_freq_hz(self) -> float | None:
        """The highest deterministic forcing frequency [Hz] (None for broadband)."""
        if self.model in ("sine", "sine-additive"):
            return self.freq_hz
        if self.model == "multi-sine":
            return max(self.freqs_hz)
        return None

    @classmethod
    def from_dict(cls, d) -> FluctuationSpec:
        if isinstance(d, FluctuationSpec):
            return d
        if not isinstance(d, dict):
            raise InputError(
                f"fluctuation must be a dict such as {{'model': 'sine', 'freq_hz': 1.0, 'scale': 1.0}}, got {d!r}"
            )
        unknown = set(d) - _KEYS
        if unknown:
            raise InputError(f"unknown fluctuation key(s) {sorted(unknown)}; known: {sorted(_KEYS)}")
        model = d.get("model")
        if model not in MODELS:
            raise InputError(f"unknown fluctuation model {model!r}; choose one of {MODELS}")
        scale = _finite("scale", d.get("scale", 1.0))
        amplitude = d.get("amplitude", "peak")
        if amplitude not in AMPLITUDES:
            raise InputError(
                f"fluctuation amplitude must be one of {AMPLITUDES} (peak = p_rms, or "
                f"peak = sqrt(2) p_rms: equal rms with broadband), got {amplitude!r}"
            )
        kw = {"model": model, "scale": scale, "amplitude": amplitude}
        if model in ("sine", "sine-additive"):
            if d.get("freq_hz") is None:
                raise InputError(f"fluctuation model {model!r} needs freq_hz")
            kw["freq_hz"] = _positive("freq_hz", d["freq_hz"])
            kw["phase_rad"] = _finite("phase_rad", d.get("phase_rad", 0.0))
        elif model == "multi-sine":
            freqs = tuple(float(f) for f in np.atleast_1d(d.get("freqs_hz", ())))
            if not freqs:
                raise InputError("fluctuation model 'multi-sine' needs freqs_hz (a list)")
            for f in freqs:
                _positive("freqs_hz", f)
            amps = d.get("amplitudes")
            amps = (1.0,) * len(freqs) if amps is None else tuple(float(a) for a in np.atleast_1d(amps))
            if len(amps) != len(freqs):
                raise InputError(f"multi-sine: {len(amps)} amplitudes for {len(freqs)} frequencies")
            for a in amps:
                _finite("amplitudes", a)
            phases = d.get("phases_rad")
            if phases is not None:
                phases = tuple(float(p) for p in np.atleast_1d(phases))
                if len(phases) != len(freqs):
                    raise InputError(f"multi-sine: {len(phases)} phases for {len(freqs)} frequencies")
            kw.update(
                freqs_hz=freqs, amplitudes=amps, phases_rad=phases, random_phase=bool(d.get("random_phase", False))
            )
        elif model == "broadband":
            if d.get("tau_s") is not None:
                kw["tau_s"] = _positive("tau_s", d["tau_s"])
            sampling = d.get("sampling", "average")
            if sampling not in SAMPLINGS:
                raise InputError(f"broadband sampling must be one of {SAMPLINGS}, got {sampling!r}")
            kw["sampling"] = sampling
        ui = d.get("update_interval_s", 1.0)
        kw["update_interval_s"] = None if ui in (None, 0, 0.0) else _positive("update_interval_s", ui)
        for key in ("beta_ref_deg", "N_amplitude_Nm", "L_amplitude_Nm"):
            if d.get(key) is not None:
                if model != "sine-additive":
                    raise InputError(f"fluctuation key {key!r} applies to model 'sine-additive' only")
                kw[key] = _finite(key, d[key])
        return cls(**kw)

    def check_dt(self, dt_s: float) -> None:
        """InputError when dt_s gives fewer than :data:`MIN_STEPS_PER_PERIOD` steps per period."""
        fmax = self.max_freq_hz
        if fmax is not None and 1.0 / (fmax * dt_s) < MIN_STEPS_PER_PERIOD - 1e-9:
            raise InputError(
                f"dt_s={dt_s:g} s gives {1.0 / (fmax * dt_s):.3g} steps per period of "
                f"the {fmax:g} Hz fluctuation: at least {MIN_STEPS_PER_PERIOD} are needed "
                f"(dt_s <= {1.0 / (MIN_STEPS_PER_PERIOD * fmax):g} s)"
            )

    def modulation(self, n_steps: int, dt_s: float, seed=None, tau_s=None) -> np.ndarray:
        """The dimensionless g[n] for steps n = 0..n_steps-1 (time t_n = n dt_s); see module doc."""
        return synthesise(self, n_steps, dt_s, seed=seed, tau_s=tau_s)


def _finite(name, v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {v!r}")
    return x


def _positive(name, v):
    x = _finite(name, v)
    if x <= 0.0:
        raise InputError(f"{name} must be positive, got {v!r}")
    return x


def synthesise(spec, n_steps, dt_s, seed=None, tau_s=None) -> np.ndarray:
    """Precompute the modulation g[n], n = 0..n_steps-1, at t_n = n dt_s.

    ``spec`` is a :class:`FluctuationSpec` or its dict (its ``amplitude`` convention sets the
    sines' peak, module docstring); ``seed`` seeds the broadband process
    and random multi-sine phases (numpy ``default_rng``); ``tau_s`` [s] is the broadband
    correlation time when the spec does not give one.
    """
    spec = FluctuationSpec.from_dict(spec)
    n_steps = int(n_steps)
    if n_steps < 1:
        raise InputError(f"n_steps must be at least 1, got {n_steps}")
    dt_s = _positive("dt_s", dt_s)
    t = np.arange(n_steps) * dt_s
    rng = np.random.default_rng(seed)
    if spec.model in ("sine", "sine-additive"):
        g = spec.peak_factor * np.sin(2.0 * np.pi * spec.freq_hz * t + spec.phase_rad)
    elif spec.model == "multi-sine":
        f = np.asarray(spec.freqs_hz)
        amp = np.asarray(spec.amplitudes)
        if spec.phases_rad is not None:
            ph = np.asarray(spec.phases_rad)
        elif spec.random_phase:
            ph = rng.uniform(0.0, 2.0 * np.pi, f.size)
        else:
            ph = np.zeros(f.size)
        g = np.sin(2.0 * np.pi * t[:, None] * f[None, :] + ph[None, :]) @ (spec.peak_factor * amp)
    else:
        tau = spec.tau_s if spec.tau_s is not None else tau_s
        if tau is None:
            raise InputError("broadband fluctuation needs tau_s (the Lorentzian correlation time)")
        tau = _positive("tau_s", tau)
        g = _ou(n_steps, dt_s, tau, rng, spec.sampling)
    return np.ascontiguousarray(g, dtype=np.float64)
