"""The 4-state linear periodic lateral model (beta, p, r, phi) and its Floquet growth rate.

Wei & Huang reduce the lateral motion under a p_rms fluctuation to one Mathieu equation,
beta'' = -[a + b sin(w t)] beta, by four simplifications: (1) constant angle of attack,
(2) Ixz = 0, (3)-(4) terms divided by V dropped (side force, damping derivatives, gravity).
This module keeps what they drop and linearises the 6-DOF rigid-body equations about wings-level
flight at (Mach, altitude, alpha_0), beta = 0 (the small-disturbance lateral equations of
Etkin & Reid, *Dynamics of Flight*, 3rd ed., sec. 4.9, written in body rather than stability
axes and without the beta' = v/V approximation of the kinematics), in body axes (x forward, y right,
z down), JSBSim's signs (beta > 0: wind from the right;
L > 0 right wing down; N > 0 nose right), SI units, angles in radians::

    beta' = Y/(m V) + p sin(alpha_0) - r cos(alpha_0) + (g cos(theta_0) / V) phi
    Ix p' - Ixz r' = L,        Iz r' - Ixz p' = N            (Ixz = +int x z dm)
    phi'  = p + r tan(theta_0),                               theta_0 = alpha_0 + gamma_0

    Y = q S (CY_beta beta + (b/2V)(CY_p p + CY_r r) + CY_da da + CY_dr dr)
    L = q S b (Cl_beta beta + (b/2V)(Cl_p p + Cl_r r) + Cl_da da + Cl_dr dr) + L_inj
    N = q S b (Cn_beta beta + (b/2V)(Cn_p p + Cn_r r) + Cn_da da + Cn_dr dr) + N_inj

with the lateral SAS of the JSBSim aircraft (:mod:`hsv_jsbsim.jsbsim.aircraft`, gains from
``vehicle.sas``; degrees over degrees equal radians over radians)::

    sched = min(qbar_ref / qbar, max_factor)                (1 without a schedule)
    da = roll_hold_on sched (kphi (phi_cmd - phi) - kp p)   (aileron channel)
    dr = yaw_damper_on sched kr r - sideslip_on sched kbeta beta + ari_on k_ari da
                                                            (rudder channel)

and the parametric p_rms moments of :mod:`hsv_jsbsim.prms.signals` (model ``"sine"``, phase 0)::

    L_inj = scale L_betaf beta sin(2 pi f t),   N_inj = scale N_betaf beta sin(2 pi f t).

Written as x' = (A0 + scale A1 sin(2 pi f t)) x, x = (beta, p, r, phi); the growth rate is the
largest Floquet exponent (:func:`hsv_jsbsim.stability.mathieu.floquet_growth_rate`) in log10/s.

Sources of the numbers (default ``aero="tables"``): the aerodynamic derivatives are the slopes
of the JSBSim aircraft's own multilinear tables (:func:`_table_derivatives`), so this model and
JSBSim fly the same physics; with ``aero="facet"``: N_betaf, L_betaf, Ix, Iz from
:func:`hsv_jsbsim.prms.levels.mathieu_coefficients` (the same p_rms moments the JSBSim runs
inject); CY_beta, Cl_beta, Cn_beta, the damping derivatives and the channel control derivatives
from :func:`hsv_jsbsim.aero.database.build` at the flight condition and the trim elevator
``elevator_deg`` (control derivatives by central differences over +-``deflection_step_deg`` of
the channel, through the vehicle's mixing); Ixz and the mass from :meth:`Vehicle.mass_properties`;
the freestream from the US Standard Atmosphere 1976; gravity the WGS84 J2 model JSBSim uses
(:func:`hsv_jsbsim.earth.gravity_m_s2` at the equator; the centripetal
relief V^2/(R+h) of a level flight over a round Earth is neglected: it changes the phi-coupling
g/V by under 1.4e-4 1/s at Mach 10).  The "paper" model takes N_beta0 and L_beta0 from
``mathieu_coefficients`` too (zero deflections), so it is the paper's equation to rounding.

``assumptions="paper"`` applies (1)-(4) and no SAS, which leaves
beta' = -r + alpha_0 p, p' = L_beta beta / Ix, r' = N_beta beta / Iz, phi' = p, hence exactly
beta'' = -(a + scale b sin wt) beta with the a, b of ``mathieu_coefficients``.

Also here: :func:`stability_maps` / :func:`maps_table` (k of the full model beside the paper's
over altitude x scale and Mach x altitude), :func:`required_yaw_damper_gain` and
:func:`yaw_damper_study` (the yaw-damper gain that brings k to 0).  The same model with A0
measured on the JSBSim aircraft, and JSBSim runs at given damper gains, are in
:mod:`hsv_jsbsim.jsbsim.linearization`.  Findings on the default
vehicle are in ``docs/lateral.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero.atmosphere import atmosphere, check_altitude
from hsv_jsbsim.aero.components import build_default_components, check_components, vehicle_key
from hsv_jsbsim.earth import gravity_m_s2
from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.names import DAMPING_DERIVATIVES
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.stability import mathieu
from hsv_jsbsim.stability.mechanism import MECHANISMS, linear_mechanism
from hsv_jsbsim.stability.sas import sas_values
from hsv_jsbsim.stability.trim import StaticAero, vertical_trim_grid
from hsv_jsbsim.vehicle.geometry import load_vehicle

__all__ = [
    "STATES",
    "ASSUMPTIONS",
    "MACH_RANGE",
    "ALPHA_RANGE_DEG",
    "MAP_DEFAULTS",
    "MECHANISM_MAP_DEFAULTS",
    "mechanism_map",
    "mechanism_table",
    "surface_demand",
    "classify_conditions",
    "SATURATION_BETA0_DEG",
    "K_NEUTRAL",
    "LateralModel",
    "DampedMathieu",
    "SmallNoiseLyapunov",
    "SMALL_NOISE_VALID_RATIO",
    "YawDamperResult",
    "linear_model",
    "default_steps",
    "schedule_factor",
    "BETA_STEP_DEG",
    "required_yaw_damper_gain",
    "stability_maps",
    "maps_table",
    "yaw_damper_study",
]

#: State order of A0, A1: sideslip [rad], roll rate [rad/s], yaw rate [rad/s], roll angle [rad].
STATES = ("beta", "p", "r", "phi")
ASSUMPTIONS = ("paper", "full")
#: Envelope of the JSBSim aircraft's tables (:data:`hsv_jsbsim.aero.components.DEFAULT_GRID`);
#: JSBSim clamps outside it, so the linear model refuses conditions there.
MACH_RANGE = (5.0, 25.0)
ALPHA_RANGE_DEG = (-10.0, 20.0)
#: Default half-step of the control-derivative central differences [deg of channel].
DEFLECTION_STEP_DEG = 1.0
#: Default half-step of the beta-derivative central differences [deg]: the first beta breakpoint
#: of :data:`hsv_jsbsim.aero.components.DEFAULT_GRID`, so CY_beta, Cl_beta, Cn_beta are the secant
#: slopes JSBSim's tables give for |beta| below it (the same physics as the aircraft).
BETA_STEP_DEG = 0.25

#: The lateral damping derivatives (with respect to p b/2V and r b/2V).
_LATERAL_DAMPING = tuple(n for n, (_, rate) in DAMPING_DERIVATIVES.items() if rate != 1)

_LN10 = np.log(10.0)
_IB, _IP, _IR, _IPHI = range(4)


# ----------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class DampedMathieu:
    """The 1-DOF equation nearest to the lateral model: beta'' + c beta' + (a + b sin wt) beta = 0.

    ``a`` [1/s^2], ``b`` [1/s^2] (per unit fluctuation scale), ``damping`` c [1/s]; arrays of the
    model's condition shape.  ``dutch_roll_frequency_hz`` = sqrt(a)/(2 pi) and ``dutch_roll_damping_ratio``
    = c / (2 sqrt(a)) of the oscillatory (Dutch-roll) eigenpair of A0.  See
    :meth:`LateralModel.damped_mathieu`.
    """

    a: np.ndarray
    b: np.ndarray
    damping: np.ndarray
    dutch_roll_frequency_hz: np.ndarray
    dutch_roll_damping_ratio: np.ndarray

    def growth_rate(self, freq_hz, scale=1.0):
        """k [log10/s] of the damped Mathieu equation at ``scale`` b (:func:`mathieu.growth_rate`)."""
        return mathieu.growth_rate(self.a, np.asarray(scale, dtype=float) * self.b, freq_hz, damping=self.damping)


#: :meth:`LateralModel.small_noise_lyapunov` calls its formula valid where the validity ratio is below
#: this and the Kubo number below 0.2 (:func:`hsv_jsbsim.stability._core.broadband.linear_small_noise`).
SMALL_NOISE_VALID_RATIO = 0.1


@dataclass(frozen=True)
class SmallNoiseLyapunov:
    """Result of :meth:`LateralModel.small_noise_lyapunov` (arrays of the condition shape).

    ``k_log10_per_s``: the small-noise Lyapunov exponent; ``k_unforced_log10_per_s``: Re lam_1 /
    ln 10 of the dominant root it shifts [log10/s]; ``validity_ratio``: rho, the size of the
    second-order terms over the spectral gap; ``kubo_number``: K = alpha tau, the modulation's
    rate on the dominant mode times the correlation time; ``valid``: rho below
    :data:`SMALL_NOISE_VALID_RATIO` and K below 0.2 (see
    :func:`hsv_jsbsim.stability._core.broadband.linear_small_noise`); ``noise_slowness``:
    kappa = tau min|lam_1 - lam_j|; ``k_frozen_log10_per_s``: the quasi-static limit
    E_g[max Re eig(A0 + scale g A1)] / ln 10 that a noise slower than every time scale of the
    model approaches (a diagnostic); ``tau_s`` [s], ``variance`` of the OU process.
    """

    k_log10_per_s: np.ndarray
    k_unforced_log10_per_s: np.ndarray
    validity_ratio: np.ndarray
    valid: np.ndarray  #: bool array (0-d for one condition: ``bool(valid)``)
    tau_s: np.ndarray
    variance: np.ndarray
    kubo_number: np.ndarray
    noise_slowness: np.ndarray
    k_frozen_log10_per_s: np.ndarray


@dataclass(frozen=True)
class LateralModel:
    """x' = (A0 + scale A1 sin(2 pi f t)) x for x = (beta [rad], p [rad/s], r [rad/s], phi [rad]).

    Attributes
    ----------
    A0, A1 : arrays (..., 4, 4) [1/s]; ``...`` is the broadcast shape of the flight conditions.
    B_rudder : array (..., 4): d x'/d(rudder channel) [per rad of rudder] (the yaw-damper input;
        the damper adds ``kr B_rudder`` to the r column of A0).
    mach, altitude_m, alpha_deg : arrays of the condition shape.
    assumptions : "paper" or "full"; roll_hold, yaw_damper : whether each loop is in A0;
    sas : the gains used (``vehicle.sas`` keys, deg/deg and deg/(deg/s));
    coefficients : the :class:`hsv_jsbsim.prms.levels.MathieuCoefficients` (paper's a, b);
    derivatives : dict of the dimensional derivatives and flight-condition values (SI).
    """

    A0: np.ndarray
    A1: np.ndarray
    B_rudder: np.ndarray
    mach: np.ndarray
    altitude_m: np.ndarray
    alpha_deg: np.ndarray
    assumptions: str
    roll_hold: bool
    yaw_damper: bool
    sas: dict
    coefficients: fluctuation.MathieuCoefficients
    derivatives: dict = field(repr=False)

    @property
    def shape(self):
        """Shape of the flight conditions (A0.shape[:-2])."""
        return self.A0.shape[:-2]

    # ------------------------------------------------------------------ growth rates
    def growth_rate(self, freq_hz, scale=1.0, steps_per_period=None):
        """Floquet growth rate k [log10/s] of x' = (A0 + scale A1 sin(2 pi f t)) x.

        ``freq_hz`` a scalar > 0 [Hz]; ``scale`` (the p_rms multiplier of
        ``fluctuation={"scale": ...}``) broadcasts against the condition shape, so an array of
        scales gives a stack (``scale.shape`` broadcast with ``self.shape``).  Computed by
        :func:`hsv_jsbsim.stability.mathieu.floquet_growth_rate` (Magnus-4, batched); ``steps_per_period``
        defaults to :func:`default_steps` (resolves the oscillatory modes; the stiff real roll-hold
        pole is integrated exactly by the exponentials).
        """
        f = check_freq(freq_hz)
        s = check_finite("scale", scale)
        A0, A1 = self._stack(s)
        n = default_steps(A0, A1, f) if steps_per_period is None else steps_per_period
        return mathieu.floquet_growth_rate(A0, A1, f, steps_per_period=n)

    def _stack(self, scale):
        s = np.asarray(scale, dtype=float)[..., None, None]
        A1 = self.A1 * s
        A0 = np.broadcast_to(self.A0, A1.shape)
        return A0, A1

    def paper_growth_rate(self, freq_hz, scale=1.0):
        """The paper's 1-DOF prediction at the same condition: ``mathieu.growth_rate(a, scale b, f)``
        [log10/s] with the a, b of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`."""
        f = check_freq(freq_hz)
        s = check_finite("scale", scale)
        return mathieu.growth_rate(self.coefficients.a, s * self.coefficients.b, f)

    # ------------------------------------------------------------------ broadband and multi-sine
    def lyapunov_broadband(
        self,
        tau_s,
        scale=1.0,
        duration_s=20.0,
        n_paths=16,
        seed=0,
        dt_s=0.001,
        burn_in_fraction=0.1,
        sampling="average",
    ):
        """Largest Lyapunov exponent [log10/s] of x' = (A0 + scale g(t) A1) x under JSBSim's broadband g.

        g is the process :mod:`hsv_jsbsim.jsbsim.simulation` injects (``fluctuation={"model":
        "broadband", "tau_s": tau_s, "scale": scale}``): the unit-variance Ornstein-Uhlenbeck
        process of correlation time ``tau_s`` [s], step-averaged (``sampling``) and held over
        steps of ``dt_s`` [s] (JSBSim's dt, default 1 ms), synthesised by
        :func:`hsv_jsbsim.prms.signals.synthesise`; path i has the seed ``seed + i`` (or
        ``seed[i]`` for a sequence of seeds), so it is the g of a JSBSim run of ``duration_s``
        [s] with that seed.  Each path is integrated exactly for its held g
        (:func:`hsv_jsbsim.stability._core.broadband.linear_lyapunov`), its log-norm growth
        counted after ``burn_in_fraction`` of the duration.

        Returns :class:`hsv_jsbsim.stability.mathieu.LyapunovEstimate`: ``k`` the mean over the
        paths, ``stderr`` std/sqrt(n_paths) [log10/s], ``k_paths`` each path's exponent, the
        ``lambda_per_s`` natural-log values, ``spectrum`` the OU spectrum (variance 1).  Arrays
        of the model's condition shape (the same paths at every condition).
        """
        from hsv_jsbsim.prms.signals import synthesise
        from hsv_jsbsim.stability._core import broadband as _bb

        tau = float(check_finite("tau_s", tau_s))
        if not tau > 0:
            raise InputError(f"tau_s must be positive, got {tau_s!r}")
        sc = float(check_finite("scale", scale))
        dur = float(check_finite("duration_s", duration_s))
        dt = float(check_finite("dt_s", dt_s))
        if not (dt > 0 and dur >= 10 * dt):
            raise InputError(f"need dt_s > 0 and duration_s >= 10 dt_s, got dt_s={dt_s!r}, duration_s={duration_s!r}")
        if not 0.0 <= float(burn_in_fraction) < 1.0:
            raise InputError(f"burn_in_fraction must be in [0, 1), got {burn_in_fraction!r}")
        if np.ndim(seed):
            seeds = [int(x) for x in np.ravel(seed)]
        else:
            if int(n_paths) != n_paths or n_paths < 2:
                raise InputError(f"n_paths must be an integer >= 2 (for a standard error), got {n_paths!r}")
            seeds = [int(seed) + i for i in range(int(n_paths))]
        if len(seeds) < 2:
            raise InputError(f"need at least 2 seeds for a standard error, got {seeds!r}")
        n_steps = int(round(dur / dt))
        burn = int(float(burn_in_fraction) * n_steps)
        spec = {"model": "broadband", "tau_s": tau, "sampling": sampling}
        g = np.stack([synthesise(spec, n_steps, dt, seed=sd) for sd in seeds])
        A0 = self.A0.reshape(-1, 4, 4)
        A1 = self.A1.reshape(-1, 4, 4)
        lam = np.stack([_bb.linear_lyapunov(A0[i], sc * A1[i], g, dt, burn)[0] for i in range(A0.shape[0])])
        lam = lam.reshape((*self.shape, len(seeds)))
        mean = lam.mean(axis=-1)
        se = lam.std(axis=-1, ddof=1) / np.sqrt(len(seeds))
        return _bb.LyapunovEstimate(
            k=_out(mean / _LN10),
            stderr=_out(se / _LN10),
            lambda_per_s=_out(mean),
            stderr_per_s=_out(se),
            n_paths=len(seeds),
            duration_s=n_steps * dt,
            dt_s=dt,
            burn_in_s=burn * dt,
            spectrum={"model": "ou", "tau_s": tau, "variance": 1.0, "sampling": sampling, "seeds": seeds},
            k_paths=lam / _LN10,
        )

    def small_noise_lyapunov(self, tau_s, scale=1.0, variance=1.0):
        """Small-noise (second-order averaging) Lyapunov exponent [log10/s] under an OU modulation.

        x' = (A0 + scale xi(t) A1) x with xi an Ornstein-Uhlenbeck process of correlation time
        ``tau_s`` [s] and ``variance`` (1 for JSBSim's injection: its step-averaged g has the
        low-frequency density 2 tau of the unit-variance process below pi/dt, docs/lateral.md);
        the formula and its validity ratio are those of
        :func:`hsv_jsbsim.stability._core.broadband.linear_small_noise` (the dominant root
        lam_1 of A0 shifted by the modal couplings C_1j C_j1 times the OU integral
        tau / (1 + (lam_1 - lam_j) tau)).  With ``assumptions="paper"`` it equals the 1-DOF
        :func:`hsv_jsbsim.stability.mathieu.asymptotic_lyapunov` (b^2 Phi(2 sqrt a) / (8 a)).
        Cheap (one eigen-decomposition and one 4 x 4 solve per condition); check it against
        :meth:`lyapunov_broadband` where ``valid`` is False.  Returns :class:`SmallNoiseLyapunov`.
        """
        from hsv_jsbsim.stability._core import broadband as _bb

        tau = check_finite("tau_s", tau_s)
        if np.any(tau <= 0):
            raise InputError(f"tau_s must be positive, got {tau_s!r}")
        var = check_finite("variance", variance)
        if np.any(var <= 0):
            raise InputError(f"variance must be positive, got {variance!r}")
        A0, A1 = self._stack(check_finite("scale", scale))
        r = _bb.linear_small_noise(A0, A1, tau, var)
        return SmallNoiseLyapunov(
            k_log10_per_s=_out(r["lambda_per_s"] / _LN10),
            k_unforced_log10_per_s=_out(r["lambda_unforced_per_s"] / _LN10),
            validity_ratio=_out(r["rho"]),
            valid=np.asarray(r["valid"], dtype=bool),
            tau_s=_out(tau),
            variance=_out(var),
            kubo_number=_out(r["kubo"]),
            noise_slowness=_out(r["kappa"]),
            k_frozen_log10_per_s=_out(r["lambda_frozen_per_s"] / _LN10),
        )

    def multi_frequency_growth_rate(
        self, freqs_hz, amplitudes=None, phases_rad=None, scale=1.0, max_common_periods=200, duration_s=None, steps=None
    ):
        """Growth rate [log10/s] of x' = (A0 + scale g(t) A1) x with g = sum_j A_j sin(2 pi f_j t + phi_j).

        The multi-sine of :mod:`hsv_jsbsim.prms.signals` (``amplitudes`` A_j default 1,
        ``phases_rad`` default 0; ``scale`` the peak scale, ``FluctuationSpec.peak_scale``),
        ``freqs_hz`` [Hz].  If the frequencies are commensurate
        (:func:`hsv_jsbsim.stability.mathieu.common_period_s`) with a common period T of at most
        ``max_common_periods`` periods of the slowest, k = ln max|eig M(T)| / (T ln 10) from the
        monodromy over T (exact up to the Magnus-4 error); otherwise the finite-time exponent
        ln ||Phi(t)||_2 / (t ln 10) over ``duration_s`` [s] (default 400 periods of the slowest),
        with an O(1/duration) error.  One kernel for both and for the single sine
        (:func:`hsv_jsbsim.stability._core.floquet.linear_monodromy_g`, g at the Gauss points);
        ``steps`` Magnus-4 steps over the horizon (default 16 per fastest period plus 20 per unit
        of (|Im lam|_max + sqrt(max|scale A1| sum|A_j|)) t, as :func:`default_steps`).
        Returns :class:`hsv_jsbsim.stability.mathieu.MultiFrequencyResult`.
        """
        from hsv_jsbsim.stability._core import floquet as _fl

        freqs = [float(x) for x in np.atleast_1d(check_finite("freqs_hz", freqs_hz)).ravel()]
        if not freqs or any(not f > 0 for f in freqs):
            raise InputError(f"freqs_hz must be positive frequencies, got {freqs_hz!r}")
        amps = (
            [1.0] * len(freqs)
            if amplitudes is None
            else [float(x) for x in np.ravel(check_finite("amplitudes", amplitudes))]
        )
        phases = (
            [0.0] * len(freqs)
            if phases_rad is None
            else [float(x) for x in np.ravel(check_finite("phases_rad", phases_rad))]
        )
        if not len(amps) == len(phases) == len(freqs):
            raise InputError(
                f"freqs_hz, amplitudes and phases_rad need equal lengths, got {len(freqs)}, {len(amps)}, {len(phases)}"
            )
        A0, A1 = self._stack(check_finite("scale", scale))
        T = mathieu.common_period_s(freqs)
        T_slow = 1.0 / min(freqs)
        periodic = T is not None and T <= max_common_periods * T_slow * (1 + 1e-12)
        if periodic:
            horizon = T
        else:
            horizon = 400.0 * T_slow if duration_s is None else float(check_finite("duration_s", duration_s))
            if not horizon > 0:
                raise InputError(f"duration_s must be positive, got {duration_s!r}")
        if steps is None:
            lam = np.linalg.eigvals(A0)
            om = float(np.max(np.abs(lam.imag), initial=0.0))
            amp = float(np.sqrt(np.max(np.abs(A1), initial=0.0) * sum(abs(a) for a in amps)))
            steps = 16.0 * max(freqs) * horizon + 20.0 * (om + amp) * horizon
        n = _fl.checked_steps(float(steps), f"the multi-sine lateral model over {horizon:.3g} s")
        h = horizon / n
        w = [2.0 * np.pi * f for f in freqs]

        def g_at(u):
            t = u * h
            return sum(a * np.sin(wj * t + ph) for a, wj, ph in zip(amps, w, phases, strict=True))

        M, L = _fl.linear_monodromy_g(A0, A1, g_at, horizon, n)
        if not np.all(np.isfinite(M)):
            raise InputError("the multi-sine lateral model's transition matrix overflowed (outside the solver's range)")
        if periodic:
            ln_mu = np.log(np.max(np.abs(np.linalg.eigvals(M)), axis=-1)) + L
            return mathieu.MultiFrequencyResult(_out(ln_mu / (T * _LN10)), "monodromy", T, None)
        ln_norm = np.log(np.linalg.norm(M, ord=2, axis=(-2, -1))) + L
        return mathieu.MultiFrequencyResult(_out(ln_norm / (horizon * _LN10)), "lyapunov", None, horizon)

    # ------------------------------------------------------------------ variants
    def with_yaw_damper(self, kr_deg_per_deg_s):
        """The model with the yaw damper engaged at gain ``kr`` [deg rudder per deg/s of r]
        (replacing any damper already in A0).  ``kr`` broadcasts against the condition shape
        (an array gives a gain sweep: shape ``broadcast(kr, shape)``)."""
        kr = check_finite("kr_deg_per_deg_s", kr_deg_per_deg_s)
        kr_old = float(self.sas.get("yaw_damper_kr_deg_per_deg_s", 0.0)) if self.yaw_damper else 0.0
        dk = (kr - kr_old) * np.asarray(self.derivatives.get("schedule_factor", 1.0), dtype=float)
        shape = np.broadcast_shapes(np.shape(dk), self.shape)
        A0 = np.broadcast_to(self.A0, (*shape, 4, 4)).copy()
        A0[..., :, _IR] += np.broadcast_to(dk, shape)[..., None] * np.broadcast_to(self.B_rudder, (*shape, 4))
        sas = dict(self.sas)
        sas["yaw_damper_enabled"] = 1.0
        sas["yaw_damper_kr_deg_per_deg_s"] = kr if kr.ndim else float(kr)
        A1 = np.broadcast_to(self.A1, (*shape, 4, 4))
        return replace(
            self, A0=A0, A1=A1, B_rudder=np.broadcast_to(self.B_rudder, (*shape, 4)), yaw_damper=True, sas=sas
        )

    def eigenvalues(self):
        """Eigenvalues of A0 [1/s] (..., 4): the unforced modes (Dutch roll, roll, spiral)."""
        return np.linalg.eigvals(self.A0)

    def damped_mathieu(self) -> DampedMathieu:
        """The nearest 1-DOF damped Mathieu equation beta'' + c beta' + (a + b sin wt) beta = 0.

        Project the model onto its Dutch-roll mode (the least-damped complex eigenpair lambda of
        A0, largest Re lambda; its real invariant plane with right basis V (4 x 2) and left basis
        W = V^+ of A0's eigen-decomposition), then write the 2-state system in the coordinates
        (y, y') with y = the sideslip part of the mode, y' its derivative under A0
        (T = [e_beta V; e_beta V A0r]).  There A0 is the companion matrix [[0, 1], [-a, -c]]
        exactly (a = |lambda|^2, c = -2 Re lambda) and the fluctuation enters as
        T W A1 V T^-1; b is minus its (y'', y) entry (the stiffness modulation).  With
        ``assumptions="paper"`` this returns the paper's a, b and c = 0.  Where A0 has no complex
        pair (statically unstable or overdamped) all outputs are NaN.
        """
        lam, vec = np.linalg.eig(self.A0)
        # the least-damped oscillatory pair (largest real part among the complex eigenvalues,
        # positive imaginary part): the Dutch roll that the fluctuation modulates
        cplx = np.abs(lam.imag) > 1e-9 * np.maximum(np.abs(lam), 1e-300)
        score = np.where(cplx & (lam.imag > 0), lam.real, -np.inf)
        idx = np.where(np.any(cplx, axis=-1), np.argmax(score, axis=-1), np.argmax(np.abs(lam.imag), axis=-1))
        lam_dr = np.take_along_axis(lam, idx[..., None], axis=-1)[..., 0]
        osc = np.abs(lam_dr.imag) > 1e-9 * np.maximum(np.abs(lam_dr), 1e-300)
        inv = np.linalg.inv(vec)
        v = np.take_along_axis(vec, idx[..., None, None], axis=-1)[..., 0]  # (..., 4)
        w = np.take_along_axis(inv, idx[..., None, None], axis=-2)[..., 0, :]  # (..., 4)
        V = np.stack([v.real, v.imag], axis=-1)  # (..., 4, 2)
        # left basis of the real plane: rows 2 Re w, -2 Im w (W V = I for v, w with w v = 1, w vbar = 0)
        W = np.stack([2.0 * w.real, -2.0 * w.imag], axis=-2)  # (..., 2, 4)
        A0r = W @ self.A0 @ V
        A1r = W @ self.A1 @ V
        cb = V[..., _IB, :]  # (..., 2)
        T = np.stack([cb, np.einsum("...i,...ij->...j", cb, A0r)], axis=-2)  # (..., 2, 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            det = np.linalg.det(T)
            good = osc & (np.abs(det) > 1e-300)
            Ti = np.linalg.inv(np.where(good[..., None, None], T, np.eye(2)))
            A1c = T @ A1r @ Ti
        a = np.where(osc, np.abs(lam_dr) ** 2, np.nan)
        c = np.where(osc, -2.0 * lam_dr.real, np.nan)
        b = np.where(good, -A1c[..., 1, 0], np.nan)
        with np.errstate(invalid="ignore"):
            fr = np.sqrt(a) / (2.0 * np.pi)
            zeta = c / (2.0 * np.sqrt(a))
        return DampedMathieu(
            a=_out(a), b=_out(b), damping=_out(c), dutch_roll_frequency_hz=_out(fr), dutch_roll_damping_ratio=_out(zeta)
        )


def _out(x):
    x = np.asarray(x, dtype=float)
    return x[()] if x.ndim == 0 else x


def check_freq(freq_hz):
    """A single positive forcing frequency [Hz] as a float; InputError otherwise."""
    f = check_finite("freq_hz", freq_hz)
    if f.size != 1:
        raise InputError(f"freq_hz must be a single value, got shape {f.shape}")
    f = float(f.ravel()[0])
    if not f > 0.0:
        raise InputError(f"freq_hz must be positive, got {f!r}")
    return f


def default_steps(A0, A1, freq_hz):
    """Magnus-4 steps per forcing period for the lateral model (scalar int).

    Magnus-4 with exact exponentials is exact for a constant A, so its error is set by how fast
    A(t) changes and by the oscillation it must follow, not by the stiff real roll-hold pole:
    n = 16 + 20 (|Im lambda|_max + sqrt(max|A1|)) T, with lambda the eigenvalues of A0 and
    max|A1| the fluctuation's largest stiffness entry [1/s^2], over the period T.  Checked
    against four times the steps of :func:`hsv_jsbsim.stability._core.floquet.linear_steps` (spectral-radius
    rule) to 1e-8 log10/s on the default vehicle (tests/test_lateral.py).
    """
    lam = np.linalg.eigvals(np.asarray(A0, dtype=float))
    om = float(np.max(np.abs(lam.imag), initial=0.0))
    amp = float(np.sqrt(np.max(np.abs(A1), initial=0.0)))
    T = 1.0 / float(freq_hz)
    return int(np.ceil(16.0 + 20.0 * (om + amp) * T))


# ----------------------------------------------------------------------------------- builder
def schedule_factor(sas, qbar_Pa):
    """Gain-schedule factor of the lateral loops, ``min(qbar_ref / qbar, max_factor)`` (1 when
    ``sas["gain_schedule_qbar_ref_Pa"]`` is 0), the same as the aircraft's
    ``hsv/sas/schedule-factor`` (:mod:`hsv_jsbsim.jsbsim.aircraft`); ``qbar_Pa`` [Pa] array."""
    q = np.asarray(qbar_Pa, dtype=float)
    qref = float(sas.get("gain_schedule_qbar_ref_Pa", 0.0))
    if qref <= 0.0:
        return np.ones_like(q)
    return np.minimum(qref / np.maximum(q, 1e-6), float(sas.get("gain_schedule_max_factor", 100.0)))


def _aero_derivatives(vehicle, mach, alpha_deg, altitude_m, step_deg, elevator_deg=0.0, beta_step_deg=None):
    """CY_beta, Cl_beta, Cn_beta, damping and control derivatives [per rad] over the broadcast
    (mach, alpha) shape, from one :func:`aerodb.build` over the unique Mach and alpha values at
    the elevator deflection ``elevator_deg`` (coefficients do not depend on altitude).  The
    beta-derivatives are the database's (analytic in the facet pressure law) or, with
    ``beta_step_deg``, central differences over +-beta_step_deg."""
    mach_u, mach_inv = np.unique(mach.ravel(), return_inverse=True)
    alpha_u, alpha_inv = np.unique(alpha_deg.ravel(), return_inverse=True)
    h = float(step_deg)
    betas = [0.0] if beta_step_deg is None else [-float(beta_step_deg), 0.0, float(beta_step_deg)]
    i0 = 0 if beta_step_deg is None else 1
    ds = aerodb.build(
        vehicle,
        mach_u,
        alpha_u,
        betas,
        float(np.ravel(altitude_m)[0]),
        elevator=[float(elevator_deg)],
        aileron=[-h, 0.0, h],
        rudder=[-h, 0.0, h],
    ).isel(elevator=0)
    d0 = ds.isel(beta=i0, aileron=1, rudder=1)
    out = {}

    def pick(arr2d):  # (mach_u, alpha_u) -> condition shape
        return np.asarray(arr2d)[mach_inv, alpha_inv].reshape(mach.shape)

    for k in _LATERAL_DAMPING:
        out[k] = pick(d0[k].values)
    for c in ("CY", "Cl", "Cn"):
        if beta_step_deg is None:
            out[f"{c}_beta"] = pick(d0[f"{c}_beta"].values)
        else:
            v = ds.isel(aileron=1, rudder=1)[c].transpose("mach", "alpha", "beta").values
            out[f"{c}_beta"] = pick((v[..., 2] - v[..., 0]) / (2.0 * np.radians(float(beta_step_deg))))
    h_rad = np.radians(h)
    for chan, tag in (("aileron", "da"), ("rudder", "dr")):
        other = "rudder" if chan == "aileron" else "aileron"
        sl = ds.isel({"beta": i0, other: 1})
        for c in ("CY", "Cl", "Cn"):
            v = sl[c].transpose("mach", "alpha", chan).values
            out[f"{c}_{tag}"] = pick((v[..., 2] - v[..., 0]) / (2.0 * h_rad))
    return out


_TABLE_CACHE: dict = {}


def _table_aero(vehicle):
    """(StaticAero, damping interpolators) of the JSBSim aircraft's tables for ``vehicle``
    (:func:`hsv_jsbsim.aero.components.build_default_components` on ``DEFAULT_GRID``), cached per
    vehicle content (the same key as the simulation's aircraft cache)."""
    key = vehicle_key(vehicle)
    if key not in _TABLE_CACHE:
        comp = build_default_components(vehicle)
        axes, _, _, damping = check_components(vehicle, comp)
        grid3 = (axes["mach"], axes["alpha"], axes["beta"])
        damp = {k: RegularGridInterpolator(grid3, np.asarray(v, dtype=float)) for k, v in damping.items()}
        _TABLE_CACHE.clear()
        _TABLE_CACHE[key] = (StaticAero(vehicle, comp), damp, axes)
    return _TABLE_CACHE[key]


#: Half-step [deg] of the differences through the aircraft's tables: inside every table segment
#: (breakpoints >= 0.25 deg apart), so a difference is the segment's exact slope.
TABLE_STEP_DEG = 0.01


def _table_derivatives(vehicle, mach, alpha_deg, elevator_deg):
    """The derivatives that JSBSim's multilinear tables imply at (mach, alpha_deg, beta 0, the
    elevator ``elevator_deg``, aileron and rudder 0) [per rad]: central differences over
    +-:data:`TABLE_STEP_DEG` of :class:`hsv_jsbsim.stability.trim.StaticAero` (the tables'
    segment slopes: the beta secant over [0, first breakpoint], each surface's secant over the
    deflection segment holding its trim position, linear interpolation in Mach and alpha) and
    the damping derivatives interpolated from their (Mach, alpha, beta) tables."""
    sa, damp, axes = _table_aero(vehicle)
    h = TABLE_STEP_DEG
    hr = np.radians(h)
    m = np.asarray(mach, dtype=float)
    a = np.asarray(alpha_deg, dtype=float)
    e = np.asarray(elevator_deg, dtype=float)
    out = {}
    cp = sa(m, a, h, elevator=e)
    cm = sa(m, a, -h, elevator=e)
    for c in ("CY", "Cl", "Cn"):
        out[f"{c}_beta"] = (cp[c] - cm[c]) / (2.0 * hr)
    for chan, tag in (("aileron", "da"), ("rudder", "dr")):
        cp = sa(m, a, 0.0, elevator=e, **{chan: h})
        cm = sa(m, a, 0.0, elevator=e, **{chan: -h})
        for c in ("CY", "Cl", "Cn"):
            out[f"{c}_{tag}"] = (cp[c] - cm[c]) / (2.0 * hr)
    pts = np.stack(
        [
            np.clip(m, axes["mach"][0], axes["mach"][-1]).ravel(),
            np.clip(a, axes["alpha"][0], axes["alpha"][-1]).ravel(),
            np.zeros(m.size),
        ],
        axis=-1,
    )
    for k in _LATERAL_DAMPING:
        out[k] = damp[k](pts).reshape(m.shape)
    return out


def linear_model(
    vehicle,
    mach,
    altitude_m,
    alpha_deg=0.0,
    assumptions="full",
    *,
    roll_hold=None,
    yaw_damper=None,
    yaw_damper_gain_deg_per_deg_s=None,
    elevator_deg=0.0,
    flight_path_deg=0.0,
    deflection_step_deg=DEFLECTION_STEP_DEG,
    beta_step_deg=BETA_STEP_DEG,
    sas=None,
    aero="tables",
) -> LateralModel:
    """The 4-state linear periodic lateral model of ``vehicle`` (module docstring).

    Parameters
    ----------
    vehicle : Vehicle (:mod:`hsv_jsbsim.vehicle.geometry`) or a name/path for ``load_vehicle``.
    mach : array_like, freestream Mach number in :data:`MACH_RANGE` (the JSBSim tables' range).
    altitude_m : array_like, geometric altitude [m] (US Standard Atmosphere 1976, 0-86 km).
    alpha_deg : array_like, trim angle of attack alpha_0 [deg] in :data:`ALPHA_RANGE_DEG`;
        theta_0 = alpha_0 + gamma_0 (wings level, beta 0).  ``mach``, ``altitude_m`` and
        ``alpha_deg`` broadcast.
    assumptions : "full" (default: everything above, the roll hold as ``vehicle.sas`` says) or
        "paper" (Wei & Huang's (1)-(4), no SAS: reduces exactly to their Mathieu equation).
    roll_hold, yaw_damper : bool, optional -- override the vehicle's SAS switches ("full" only;
        "paper" has no SAS).  ``yaw_damper_gain_deg_per_deg_s`` overrides kr (and engages the
        damper unless ``yaw_damper=False``).
    elevator_deg : float or array broadcastable to the condition shape (``aero="tables"``) --
        elevator channel deflection [deg] at which the aerodynamic derivatives of the "full"
        model are taken (the trim elevator of a JSBSim run,
        ``df.attrs["elevator_trim_deg"]``: it moves the pitch fins, which also act laterally).
    flight_path_deg : float or array broadcastable to the condition shape -- "full" only: the
        flight-path angle gamma_0 [deg] of the reference flight (0: level; negative: descending),
        so that theta_0 = alpha_0 + gamma_0 in the kinematics (phi' = p + r tan theta_0) and the
        gravity coupling (g cos theta_0 / V) phi.  On the 50 -> 20 km glide (gamma_0 down to
        -6.7 deg at alpha_0 5 deg) it moves k by up to 1 % (docs/lateral.md).
    deflection_step_deg : half-step [deg] of the control-derivative central differences.
    beta_step_deg : float or None -- "full" only: take CY_beta, Cl_beta, Cn_beta as central
        differences over +-beta_step_deg (default :data:`BETA_STEP_DEG`, the first beta
        breakpoint of the JSBSim tables, so the model has the secant slope that JSBSim
        interpolates for |beta| below it), or None for the database's analytic derivatives.
    sas : dict, optional -- SAS values (``vehicle.sas`` keys) overriding the vehicle's ("full" only).
    aero : "tables" (default) or "facet" -- "full" only: where the aerodynamic derivatives come
        from.  "tables": the slopes the JSBSim aircraft's multilinear tables imply
        (:func:`_table_derivatives`; the same physics JSBSim flies, including linear
        interpolation between the alpha and Mach breakpoints); "facet": the facet-flow database
        at the exact condition (:func:`aerodb.build`; control derivatives by central
        differences over +-``deflection_step_deg``, beta-derivatives over +-``beta_step_deg``
        or analytic when it is None).

    Returns :class:`LateralModel`.  Raises InputError for an unknown ``assumptions``, a condition
    outside the envelope or non-finite input.
    """
    if assumptions not in ASSUMPTIONS:
        raise InputError(f"unknown assumptions {assumptions!r}; choose one of {ASSUMPTIONS}")
    if aero not in ("tables", "facet"):
        raise InputError(f"unknown aero {aero!r}; choose 'tables' or 'facet'")
    if isinstance(vehicle, (str, bytes)) or hasattr(vehicle, "__fspath__"):
        vehicle = load_vehicle(vehicle)
    m_b, al_b, h_b = _flight_condition(mach, altitude_m, alpha_deg)
    elev = check_finite("elevator_deg", elevator_deg)
    if elev.ndim and aero == "facet":
        raise InputError("an array elevator_deg needs aero='tables' (the facet database takes one deflection)")
    elev = float(elev) if elev.ndim == 0 else np.broadcast_to(elev, np.shape(m_b)).astype(float)
    gam = check_finite("flight_path_deg", flight_path_deg)
    if np.any(np.abs(gam) >= 90.0):
        raise InputError(f"flight_path_deg must be in (-90, 90) deg, got {float(gam.ravel()[0])!r}")
    try:
        gam = np.broadcast_to(gam, np.shape(m_b)).astype(float)
    except ValueError:
        raise InputError(
            f"flight_path_deg of shape {gam.shape} does not broadcast to the condition shape {np.shape(m_b)}"
        ) from None
    if beta_step_deg is not None:
        beta_step_deg = float(check_finite("beta_step_deg", beta_step_deg))
        if not 0.0 < beta_step_deg <= 5.0:
            raise InputError(f"beta_step_deg must be in (0, 5], got {beta_step_deg!r}")
    step = float(check_finite("deflection_step_deg", deflection_step_deg))
    if not 0.0 < step <= 3.0:
        raise InputError(f"deflection_step_deg must be in (0, 3], got {step!r}")
    sas = sas_values(vehicle, sas)
    if assumptions == "paper":
        if roll_hold or yaw_damper or yaw_damper_gain_deg_per_deg_s is not None:
            raise InputError("assumptions='paper' has no SAS (the paper's model): roll_hold/yaw_damper cannot be set")
        if np.any(elev != 0.0):
            raise InputError(
                "assumptions='paper' uses the zero-deflection analytic derivatives of "
                "fluctuation.mathieu_coefficients: elevator_deg applies to 'full'"
            )
        if np.any(gam != 0.0):
            raise InputError("assumptions='paper' has no gravity or roll kinematics: flight_path_deg applies to 'full'")
        rh = yd = False
    else:
        rh = bool(sas["roll_hold_enabled"]) if roll_hold is None else bool(roll_hold)
        if yaw_damper_gain_deg_per_deg_s is not None:
            sas["yaw_damper_kr_deg_per_deg_s"] = float(
                check_finite("yaw_damper_gain_deg_per_deg_s", yaw_damper_gain_deg_per_deg_s)
            )
            yd = True if yaw_damper is None else bool(yaw_damper)
        else:
            yd = bool(sas["yaw_damper_enabled"]) if yaw_damper is None else bool(yaw_damper)

    mc = fluctuation.mathieu_coefficients(vehicle, m_b, h_b, al_b)
    if assumptions == "paper":
        A0, A1, B_r, deriv = _paper_matrices(mc, al_b)
    else:
        if aero == "tables":
            ad = _table_derivatives(vehicle, m_b, al_b, elev)
        else:
            ad = _aero_derivatives(vehicle, m_b, al_b, h_b, step, elev, beta_step_deg)
        A0, A1, B_r, deriv = _full_matrices(vehicle, mc, ad, m_b, al_b, h_b, sas, rh, yd, gam)
    return LateralModel(
        A0=A0,
        A1=A1,
        B_rudder=B_r,
        mach=m_b,
        altitude_m=h_b,
        alpha_deg=al_b,
        assumptions=assumptions,
        roll_hold=rh,
        yaw_damper=yd,
        sas=sas,
        coefficients=mc,
        derivatives=deriv,
    )


def _flight_condition(mach, altitude_m, alpha_deg):
    """The checked, broadcast (mach, alpha_deg, altitude_m) arrays inside the tables' envelope."""
    m = check_finite("mach", mach)
    al = check_finite("alpha_deg", alpha_deg)
    h = check_altitude(altitude_m)
    for name, arr, (lo, hi) in (("mach", m, MACH_RANGE), ("alpha_deg", al, ALPHA_RANGE_DEG)):
        bad = (arr < lo) | (arr > hi)
        if np.any(bad):
            raise InputError(
                f"{name} = {float(arr[bad].ravel()[0])!r} is outside the aero database "
                f"envelope [{lo:g}, {hi:g}] of the JSBSim aircraft"
            )
    shape = np.broadcast_shapes(m.shape, al.shape, h.shape)
    return tuple(np.broadcast_to(x, shape) for x in (m, al, h))


def _paper_matrices(mc, alpha_deg):
    """A0, A1, B_rudder and the derivatives of the paper's model (simplifications (1)-(4), no
    SAS): beta' = -r + alpha_0 p, p' = L_beta beta / Ix, r' = N_beta beta / Iz, phi' = p."""
    shape = alpha_deg.shape
    ix, iz = float(mc.Ix), float(mc.Iz)
    N0, L0 = np.broadcast_to(mc.N_beta0, shape), np.broadcast_to(mc.L_beta0, shape)
    Nf, Lf = np.broadcast_to(mc.N_betaf, shape), np.broadcast_to(mc.L_betaf, shape)
    A0 = np.zeros((*shape, 4, 4))
    A1 = np.zeros((*shape, 4, 4))
    A0[..., _IB, _IP] = np.radians(alpha_deg)
    A0[..., _IB, _IR] = -1.0
    A0[..., _IP, _IB] = L0 / ix
    A0[..., _IR, _IB] = N0 / iz
    A0[..., _IPHI, _IP] = 1.0
    A1[..., _IP, _IB] = Lf / ix
    A1[..., _IR, _IB] = Nf / iz
    deriv = {"N_beta0": N0, "L_beta0": L0, "N_betaf": Nf, "L_betaf": Lf, "Ix": ix, "Iz": iz, "Ixz": 0.0}
    return A0, A1, np.zeros((*shape, 4)), deriv


def _dimensional_derivatives(vehicle, ad, qbar, V):
    """The side force Y [N] and the roll and yaw moments L, N [N m] per unit beta, p, r [rad,
    rad/s] and per rad of aileron (da) and rudder (dr) channel, from the coefficient derivatives
    ``ad`` at dynamic pressure ``qbar`` [Pa] and speed ``V`` [m/s]."""
    S, b = float(vehicle.s_ref_m2), float(vehicle.b_ref_m)
    qS, qSb, rate = qbar * S, qbar * S * b, b / (2.0 * V)
    Y = {
        "beta": qS * ad["CY_beta"],
        "p": qS * ad["CY_p"] * rate,
        "r": qS * ad["CY_r"] * rate,
        "da": qS * ad["CY_da"],
        "dr": qS * ad["CY_dr"],
    }
    L = {
        "beta": qbar * S * b * ad["Cl_beta"],
        "p": qSb * ad["Cl_p"] * rate,
        "r": qSb * ad["Cl_r"] * rate,
        "da": qSb * ad["Cl_da"],
        "dr": qSb * ad["Cl_dr"],
    }
    N = {
        "beta": qbar * S * b * ad["Cn_beta"],
        "p": qSb * ad["Cn_p"] * rate,
        "r": qSb * ad["Cn_r"] * rate,
        "da": qSb * ad["Cn_da"],
        "dr": qSb * ad["Cn_dr"],
    }
    return Y, L, N


def _sas_rows(sas, sched, shape, roll_hold, yaw_damper, lqr=None):
    """The lateral SAS as gain rows on the state [deg/deg = rad/rad]: aileron = K_a x, rudder =
    K_r x (the interconnect included), with the gain-schedule factor ``sched`` and, when given,
    the scheduled LQR gains ``lqr`` (..., 2, 4) (u = -lqr x, :mod:`hsv_jsbsim.stability.schedule`)."""
    K_a = np.zeros((*shape, 4))
    K_r = np.zeros((*shape, 4))
    if lqr is not None:
        K_a -= lqr[..., 0, :]
        K_r -= lqr[..., 1, :]
    if roll_hold:  # da = sched (kphi (phi_cmd - phi) - kp p)  (perturbation about phi_cmd)
        K_a[..., _IPHI] = -sched * sas["roll_hold_kphi_deg_per_deg"]
        K_a[..., _IP] = -sched * sas["roll_hold_kp_deg_per_deg_s"]
    if yaw_damper:  # dr = sched kr r
        K_r[..., _IR] += sched * sas["yaw_damper_kr_deg_per_deg_s"]
    if bool(sas["sideslip_feedback_enabled"]):  # dr = -sched kbeta beta
        K_r[..., _IB] += -sched * sas["sideslip_feedback_kbeta_deg_per_deg"]
    if bool(sas["aileron_rudder_interconnect_enabled"]):  # dr += k_ari da
        K_r += sas["aileron_rudder_interconnect_k_deg_per_deg"] * K_a
    return K_a, K_r


def _full_matrices(vehicle, mc, ad, mach, alpha_deg, altitude_m, sas, roll_hold, yaw_damper, flight_path_deg=0.0):
    """A0, A1, B_rudder and the derivatives of the full model (module docstring) from the
    coefficient derivatives ``ad`` [per rad] (theta_0 = alpha_0 + ``flight_path_deg``)."""
    shape = alpha_deg.shape
    theta0 = np.radians(alpha_deg + flight_path_deg)
    ix, iz = float(mc.Ix), float(mc.Iz)
    Nf, Lf = np.broadcast_to(mc.N_betaf, shape), np.broadcast_to(mc.L_betaf, shape)
    alpha0 = np.radians(alpha_deg)
    mp = vehicle.mass_properties()
    mass = float(mp.mass)
    ixz = float(-np.asarray(mp.inertia)[0, 2])  # +int x z dm (docs/conventions.md)
    V = mach * atmosphere(altitude_m).speed_of_sound_m_s
    qbar = np.broadcast_to(mc.qbar_Pa, shape)
    Y, L, N = _dimensional_derivatives(vehicle, ad, qbar, V)
    g = gravity_m_s2(altitude_m)
    mV = mass * V
    # inverse of [[Ix, -Ixz], [-Ixz, Iz]]
    det = ix * iz - ixz * ixz
    jpp, jpr, jrr = iz / det, ixz / det, ix / det
    A0 = np.zeros((*shape, 4, 4))
    A1 = np.zeros((*shape, 4, 4))
    for col, key in ((_IB, "beta"), (_IP, "p"), (_IR, "r")):
        A0[..., _IB, col] += Y[key] / mV
        A0[..., _IP, col] += jpp * L[key] + jpr * N[key]
        A0[..., _IR, col] += jpr * L[key] + jrr * N[key]
    A0[..., _IB, _IP] += np.sin(alpha0)
    A0[..., _IB, _IR] += -np.cos(alpha0)
    A0[..., _IB, _IPHI] += g * np.cos(theta0) / V
    A0[..., _IPHI, _IP] = 1.0
    A0[..., _IPHI, _IR] = np.tan(theta0)
    # control inputs: d x'/d(channel) [per rad]
    B_a = np.stack(
        [Y["da"] / mV, jpp * L["da"] + jpr * N["da"], jpr * L["da"] + jrr * N["da"], np.zeros(shape)], axis=-1
    )
    B_r = np.stack(
        [Y["dr"] / mV, jpp * L["dr"] + jpr * N["dr"], jpr * L["dr"] + jrr * N["dr"], np.zeros(shape)], axis=-1
    )
    sched = schedule_factor(sas, qbar)
    lqr = None
    if bool(sas.get("lqr_schedule_enabled", 0.0)):
        from hsv_jsbsim.stability.schedule import schedule_for, scheduled_gains  # the design uses this module

        lqr = scheduled_gains(schedule_for(vehicle, sas), mach, qbar)["lateral"]
    K_a, K_r = _sas_rows(sas, sched, shape, roll_hold, yaw_damper, lqr)
    A0 += B_a[..., :, None] * K_a[..., None, :] + B_r[..., :, None] * K_r[..., None, :]
    A1[..., _IP, _IB] = jpp * Lf + jpr * Nf
    A1[..., _IR, _IB] = jpr * Lf + jrr * Nf
    deriv = {
        "N_beta0": N["beta"],
        "L_beta0": L["beta"],
        "N_betaf": Nf,
        "L_betaf": Lf,
        "Ix": ix,
        "Iz": iz,
        "Ixz": ixz,
        "mass_kg": mass,
        "V_m_s": V,
        "qbar_Pa": qbar,
        "g_m_s2": g,
        "Y": Y,
        "L": L,
        "N": N,
        "B_aileron": B_a,
        "aero": ad,
        "schedule_factor": sched,
        "K_aileron": K_a,
        "K_rudder": K_r,
    }
    return A0, A1, B_r, deriv


# ----------------------------------------------------------------------------------- yaw damper
@dataclass(frozen=True)
class YawDamperResult:
    """Smallest yaw-damper gain kr [deg rudder per deg/s of r] that brings k to ``k_target``.

    ``gain`` (NaN if no gain up to ``gain_max`` does), ``k_without`` (k at kr = 0) and ``k_with``
    (k at ``gain``) in log10/s, the sweep ``gains`` / ``k_sweep`` that bracketed it, ``freq_hz``
    and ``scale``.
    """

    gain: float
    k_without: float
    k_with: float
    freq_hz: float
    scale: float
    gains: np.ndarray
    k_sweep: np.ndarray


def required_yaw_damper_gain(
    model: LateralModel, freq_hz, scale=1.0, k_target=0.0, gain_max=10.0, n_sweep=24, rtol=1e-3
) -> YawDamperResult:
    """Smallest kr >= 0 with k(kr) <= ``k_target`` [log10/s] for a single-condition ``model``.

    A vectorised sweep of ``n_sweep`` gains (0 and a geometric series from gain_max 1e-5 to
    ``gain_max``) finds the first gain that reaches the target; the bracket is then refined by
    vectorised multisection (8 interior points per pass, all evaluated in one Floquet stack)
    until its width is below ``rtol`` times the gain.  k at each gain is
    :meth:`LateralModel.growth_rate` of :meth:`LateralModel.with_yaw_damper`.
    """
    if model.shape not in ((), (1,)):
        raise InputError(f"required_yaw_damper_gain needs a single flight condition, got shape {model.shape}")
    f = check_freq(freq_hz)
    s = float(check_finite("scale", scale))
    gmax = float(check_finite("gain_max", gain_max))
    if not gmax > 0:
        raise InputError(f"gain_max must be positive, got {gmax!r}")
    base = model if model.shape == () else _squeeze(model)
    gains = np.concatenate([[0.0], gmax * np.geomspace(1e-5, 1.0, int(n_sweep) - 1)])
    k = base.with_yaw_damper(gains).growth_rate(f, s)
    ok = k <= k_target
    if ok[0]:
        return YawDamperResult(0.0, float(k[0]), float(k[0]), f, s, gains, k)
    if not ok.any():
        return YawDamperResult(float("nan"), float(k[0]), float(np.min(k)), f, s, gains, k)
    i = int(np.argmax(ok))
    lo, hi, k_hi = gains[i - 1], gains[i], k[i]
    while hi - lo > rtol * hi:
        g = np.linspace(lo, hi, 10)[1:-1]
        kk = base.with_yaw_damper(g).growth_rate(f, s)
        okk = kk <= k_target
        if okk.any():
            j = int(np.argmax(okk))
            hi, k_hi = g[j], kk[j]
            lo = g[j - 1] if j > 0 else lo
        else:
            lo = g[-1]
    return YawDamperResult(float(hi), float(k[0]), float(k_hi), f, s, gains, k)


def _squeeze(model):
    return replace(
        model,
        A0=model.A0[0],
        A1=model.A1[0],
        B_rudder=model.B_rudder[0],
        mach=model.mach[0],
        altitude_m=model.altitude_m[0],
        alpha_deg=model.alpha_deg[0],
    )


# ----------------------------------------------------------------------------------- maps
#: Default axes of the stability maps (:func:`stability_maps`).
MAP_DEFAULTS = {
    "altitudes_m": tuple(np.linspace(20000.0, 60000.0, 41)),
    "scales": tuple(np.linspace(0.0, 20.0, 41)),
    "machs": tuple(np.linspace(5.0, 25.0, 21)),
    "mach": 10.0,
    "map_scale": 1.0,
    "alpha_deg": 0.0,
}
#: |k| below this [log10/s] counts as neutral (k = 0 of the undamped Mathieu equation's stable
#: regions, up to the Floquet solver's rounding), i.e. stable.
K_NEUTRAL = 1e-6


def stability_maps(
    vehicle,
    freqs_hz,
    *,
    altitudes_m=None,
    scales=None,
    machs=None,
    mach=None,
    map_scale=None,
    alpha_deg=None,
    progress=None,
    **model_kw,
):
    """k of the full lateral model beside the paper's 1-DOF k, on two maps per frequency.

    * map "altitude-scale": over ``altitudes_m`` x ``scales`` (the p_rms multiplier) at Mach ``mach``;
    * map "mach-altitude": over ``machs`` x ``altitudes_m`` at ``map_scale``.

    Both at the fixed ``alpha_deg`` and zero elevator (the paper's condition; a trimmed flight
    would have alpha rising with altitude -- not modelled here); defaults :data:`MAP_DEFAULTS`;
    ``model_kw`` goes to
    :func:`linear_model` with ``assumptions="full"`` (e.g. ``yaw_damper_gain_deg_per_deg_s``,
    ``roll_hold``).  Returns an ``xarray.Dataset`` with ``k_full_as`` / ``k_paper_as``
    (freq, altitude, scale) and ``k_full_ma`` / ``k_paper_ma`` (freq, mach, altitude) [log10/s],
    the paper's ``a_ma``, ``b_ma`` [1/s^2] and ``disagree_as`` / ``disagree_ma`` (True where one
    model is unstable, k > :data:`K_NEUTRAL`, and the other is not).

    Each map's models are built once for all its points and its k computed in one batched
    Floquet solve per frequency (``docs/lateral.md``); ``progress(done, total)`` is called after
    each frequency.
    """
    d = dict(MAP_DEFAULTS)
    for key, val in (
        ("altitudes_m", altitudes_m),
        ("scales", scales),
        ("machs", machs),
        ("mach", mach),
        ("map_scale", map_scale),
        ("alpha_deg", alpha_deg),
    ):
        if val is not None:
            d[key] = val
    freqs = [check_freq(f) for f in np.atleast_1d(check_finite("freq_hz", freqs_hz))]
    alts = np.atleast_1d(check_finite("altitudes_m", d["altitudes_m"])).astype(float)
    scs = np.atleast_1d(check_finite("scales", d["scales"])).astype(float)
    ms = np.atleast_1d(check_finite("machs", d["machs"])).astype(float)
    for name, arr in (("altitudes_m", alts), ("scales", scs), ("machs", ms)):
        if arr.ndim != 1 or arr.size == 0:
            raise InputError(f"{name} must be a non-empty 1-D list, got shape {arr.shape}")
    m0 = float(check_finite("mach", d["mach"]))
    s_ma = float(check_finite("map_scale", d["map_scale"]))
    al = float(check_finite("alpha_deg", d["alpha_deg"]))
    mod_as = linear_model(vehicle, m0, alts, al, "full", **model_kw)  # (altitude,)
    mod_ma = linear_model(vehicle, ms[:, None], alts[None, :], al, "full", **model_kw)  # (mach, altitude)
    kf_as, kp_as, kf_ma, kp_ma = [], [], [], []
    for i, f in enumerate(freqs):
        kf_as.append(np.asarray(mod_as.growth_rate(f, scs[:, None])).T)  # (altitude, scale)
        kp_as.append(np.asarray(mod_as.paper_growth_rate(f, scs[:, None])).T)
        kf_ma.append(np.asarray(mod_ma.growth_rate(f, s_ma)))
        kp_ma.append(np.asarray(mod_ma.paper_growth_rate(f, s_ma)))
        if progress is not None:
            progress(i + 1, len(freqs))
    kf_as, kp_as, kf_ma, kp_ma = (np.stack(x) for x in (kf_as, kp_as, kf_ma, kp_ma))  # type: ignore[assignment]
    unit = {"units": "log10/s"}
    ds = xr.Dataset(
        {
            "k_full_as": (
                ("freq", "altitude", "scale"),
                kf_as,
                {**unit, "long_name": "k of the 4-state lateral model (full physics, SAS)"},
            ),
            "k_paper_as": (
                ("freq", "altitude", "scale"),
                kp_as,
                {**unit, "long_name": "k of the paper's 1-DOF Mathieu equation"},
            ),
            "k_full_ma": (
                ("freq", "mach", "altitude"),
                kf_ma,
                {**unit, "long_name": "k of the 4-state lateral model (full physics, SAS)"},
            ),
            "k_paper_ma": (
                ("freq", "mach", "altitude"),
                kp_ma,
                {**unit, "long_name": "k of the paper's 1-DOF Mathieu equation"},
            ),
            "a_ma": (
                ("mach", "altitude"),
                np.asarray(mod_ma.coefficients.a),
                {"units": "1/s^2", "long_name": "paper's a"},
            ),
            "b_ma": (
                ("mach", "altitude"),
                np.asarray(mod_ma.coefficients.b),
                {"units": "1/s^2", "long_name": "paper's b (scale 1)"},
            ),
        },
        coords={
            "freq": ("freq", np.array(freqs), {"units": "Hz"}),
            "altitude": ("altitude", alts, {"units": "m"}),
            "scale": ("scale", scs, {"units": "1", "long_name": "p_rms scale factor (b -> scale b)"}),
            "mach": ("mach", ms, {"units": "1"}),
        },
        attrs={
            "vehicle": getattr(vehicle, "name", str(vehicle)),
            "mach_altitude_scale_map_mach": m0,
            "mach_altitude_map_scale": s_ma,
            "alpha_deg": al,
            "k_neutral_log10_per_s": K_NEUTRAL,
            "roll_hold": int(mod_as.roll_hold),
            "yaw_damper": int(mod_as.yaw_damper),
            "yaw_damper_kr_deg_per_deg_s": float(mod_as.sas["yaw_damper_kr_deg_per_deg_s"])
            if mod_as.yaw_damper
            else 0.0,
            "roll_hold_kphi_deg_per_deg": float(mod_as.sas["roll_hold_kphi_deg_per_deg"]),
            "roll_hold_kp_deg_per_deg_s": float(mod_as.sas["roll_hold_kp_deg_per_deg_s"]),
            "lqr_schedule": int(bool(mod_as.sas["lqr_schedule_enabled"])),
        },
    )
    for tag in ("as", "ma"):
        ds[f"disagree_{tag}"] = (ds[f"k_full_{tag}"] > K_NEUTRAL) != (ds[f"k_paper_{tag}"] > K_NEUTRAL)
        ds[f"disagree_{tag}"].attrs["long_name"] = "the two models disagree on stable/unstable"
    return ds


def maps_table(ds):
    """The maps of :func:`stability_maps` as one long ``pandas.DataFrame`` (for CSV): columns
    ``map, freq_hz, mach, altitude_m, scale, k_full_log10_per_s, k_paper_log10_per_s, disagree``."""
    parts = []
    for tag, name in (("as", "altitude-scale"), ("ma", "mach-altitude")):
        df = ds[[f"k_full_{tag}", f"k_paper_{tag}", f"disagree_{tag}"]].to_dataframe().reset_index()
        df = df.rename(
            columns={
                f"k_full_{tag}": "k_full_log10_per_s",
                f"k_paper_{tag}": "k_paper_log10_per_s",
                f"disagree_{tag}": "disagree",
                "freq": "freq_hz",
                "altitude": "altitude_m",
            }
        )
        if tag == "as":
            df["mach"] = ds.attrs["mach_altitude_scale_map_mach"]
        else:
            df["scale"] = ds.attrs["mach_altitude_map_scale"]
        df["map"] = name
        parts.append(
            df[
                [
                    "map",
                    "freq_hz",
                    "mach",
                    "altitude_m",
                    "scale",
                    "k_full_log10_per_s",
                    "k_paper_log10_per_s",
                    "disagree",
                ]
            ]
        )
    return pd.concat(parts, ignore_index=True)


def yaw_damper_study(vehicle, maps, gain_max=10.0, **model_kw):
    """The yaw-damper gain that stabilises the worst case of each frequency's maps.

    ``maps`` is a :func:`stability_maps` Dataset.  For each frequency the worst case is the
    point of the two maps with the largest full-model k (yaw damper as in ``model_kw``); the
    gain is :func:`required_yaw_damper_gain` there (k <= 0).  With that gain the whole
    altitude-scale map is recomputed and its largest k reported (does one gain fix the map?).
    Returns a ``pandas.DataFrame``: ``freq_hz, mach, altitude_m, scale, k_without, gain_deg_per_deg_s,
    k_with, k_map_max_with_gain``.
    """
    rows = []
    al = float(maps.attrs["alpha_deg"])
    for f in maps["freq"].values:
        sub = maps.sel(freq=f)
        cands = []
        i = np.unravel_index(int(np.argmax(sub["k_full_as"].values)), sub["k_full_as"].shape)
        cands.append(
            (
                float(sub["k_full_as"].values[i]),
                float(maps.attrs["mach_altitude_scale_map_mach"]),
                float(sub["altitude"].values[i[0]]),
                float(sub["scale"].values[i[1]]),
            )
        )
        j = np.unravel_index(int(np.argmax(sub["k_full_ma"].values)), sub["k_full_ma"].shape)
        cands.append(
            (
                float(sub["k_full_ma"].values[j]),
                float(sub["mach"].values[j[0]]),
                float(sub["altitude"].values[j[1]]),
                float(maps.attrs["mach_altitude_map_scale"]),
            )
        )
        _k0, m, h, s = max(cands)
        model = linear_model(vehicle, m, h, al, "full", **model_kw)
        res = required_yaw_damper_gain(model, float(f), s, gain_max=gain_max)
        k_map = float("nan")
        if np.isfinite(res.gain):
            mod = linear_model(
                vehicle,
                float(maps.attrs["mach_altitude_scale_map_mach"]),
                maps["altitude"].values,
                al,
                "full",
                **{**model_kw, "yaw_damper_gain_deg_per_deg_s": res.gain},
            )
            k_map = float(np.max(mod.growth_rate(float(f), maps["scale"].values[:, None])))
        rows.append(
            {
                "freq_hz": float(f),
                "mach": m,
                "altitude_m": h,
                "scale": s,
                "k_without": res.k_without,
                "gain_deg_per_deg_s": res.gain,
                "k_with": res.k_with,
                "k_map_max_with_gain": k_map,
            }
        )
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- mechanism map
#: Default axes of :func:`mechanism_map`.
MECHANISM_MAP_DEFAULTS = {
    "machs": tuple(np.linspace(5.0, 25.0, 9)),
    "altitudes_m": tuple(np.linspace(20000.0, 60000.0, 9)),
}


#: Initial sideslip [deg] of the saturation test of :func:`mechanism_map`: the closed-loop
#: response to it must stay inside every surface's limits.  1 deg is the size of the Monte Carlo
#: studies' largest initial sideslip and about 4 times the sideslip the scripts' yaw kick makes.
SATURATION_BETA0_DEG = 1.0
#: Horizon [s] and samples of that response (log-spaced from 1 ms, so fast roots are resolved).
SATURATION_HORIZON_S = 20.0
SATURATION_SAMPLES = 600


def surface_demand(vehicle, model: LateralModel, elevator_deg=0.0, beta0_deg=SATURATION_BETA0_DEG):
    """Peak deflection of every control surface over the closed-loop linear response to an initial
    sideslip ``beta0_deg`` [deg], as a fraction of the limit on its side (> 1: the surface hits a
    stop), over the model's condition shape: an array (..., n_surfaces) in the order of
    ``vehicle.control_surfaces``.

    The unforced model x' = A0 x (A0 holds the SAS) from x0 = (beta0, 0, 0, 0) is solved by
    eigen-decomposition at :data:`SATURATION_SAMPLES` log-spaced times up to
    :data:`SATURATION_HORIZON_S`; the channels are the SAS rows ``K_aileron``, ``K_rudder`` times
    x(t) (the interconnect included), on top of the trim: elevator channel ``elevator_deg``
    [deg] (broadcast to the condition shape), aileron and rudder 0; each surface deflects by its
    mixing gains times the channels.  A growing (unstable) response is evaluated the same way,
    but there the instability, not the saturation, is the mechanism.
    """
    A = np.asarray(model.A0, dtype=float)
    K_a = np.asarray(model.derivatives.get("K_aileron", np.zeros(A.shape[:-1])), dtype=float)
    K_r = np.asarray(model.derivatives.get("K_rudder", np.zeros(A.shape[:-1])), dtype=float)
    w, V = np.linalg.eig(A)
    x0 = np.zeros(A.shape[:-1])
    x0[..., _IB] = np.radians(float(beta0_deg))
    c = np.linalg.solve(V, x0[..., None].astype(complex))[..., 0]  # (..., 4)
    t = np.r_[0.0, np.geomspace(1e-3, SATURATION_HORIZON_S, SATURATION_SAMPLES - 1)]
    modes = c[..., None, :] * np.exp(w[..., None, :] * t[:, None])  # (..., nt, 4)
    X = np.real(np.einsum("...ij,...tj->...ti", V, modes))  # (..., nt, 4) [rad]
    u = {
        "aileron": np.degrees(np.einsum("...ti,...i->...t", X, K_a)),
        "rudder": np.degrees(np.einsum("...ti,...i->...t", X, K_r)),
    }
    elev = np.broadcast_to(np.asarray(elevator_deg, dtype=float), A.shape[:-2])[..., None]
    out = []
    for surf in vehicle.control_surfaces:
        delta = np.zeros(u["aileron"].shape)
        for chan, gain in surf.channels.items():
            g = float(gain)
            if chan == "elevator":
                delta = delta + g * elev
            elif chan in u:
                delta = delta + g * u[chan]
        lo, hi = (float(x) for x in surf.deflection_limits_deg)
        frac = np.maximum(np.where(delta > 0, delta / hi if hi > 0 else np.inf, 0.0),
                          np.where(delta < 0, delta / lo if lo < 0 else np.inf, 0.0))  # fmt: skip
        out.append(frac.max(axis=-1))
    return np.stack(out, axis=-1)


def classify_conditions(
    vehicle, mach, altitude_m, alpha_deg, elevator_deg, *, freq_hz=None, scale=1.0,
    saturation_beta0_deg=SATURATION_BETA0_DEG, **model_kw,
):  # fmt: skip
    """The mechanism of the "full" lateral model at given conditions (arrays broadcast; the core
    of :func:`mechanism_map`, also used at a JSBSim run's own trim by
    :func:`hsv_jsbsim.jsbsim.spotcheck.spot_check_map`).  Returns ``(mechanism, k_unforced,
    k_forced, surface_demand)``: mechanism names (object array; ``control_saturation`` where the
    model is stable but the response to ``saturation_beta0_deg`` [deg] of sideslip drives a
    surface past its limit), the unforced k [log10/s], the forced Floquet k [log10/s] (NaN
    without ``freq_hz`` [Hz]) and the largest surface demand [1] (inf where the closed loop has
    a root in the right half-plane: the response grows without bound)."""
    M, H, A, E = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (mach, altitude_m, alpha_deg, elevator_deg)))
    model = linear_model(vehicle, M, H, A, "full", elevator_deg=E, **model_kw)
    lam = np.asarray(model.eigenvalues())
    k_unforced = lam.real.max(axis=-1) / np.log(10.0)
    k_forced = (
        np.asarray(model.growth_rate(freq_hz, scale), dtype=float) if freq_hz is not None else np.full(M.shape, np.nan)
    )
    mech = np.asarray(linear_mechanism(lam, np.nan_to_num(k_forced, nan=0.0)), dtype=object)
    demand = surface_demand(vehicle, model, E, saturation_beta0_deg).max(axis=-1)
    demand = np.where(lam.real.max(axis=-1) > 0, np.inf, demand)
    mech = np.where((mech == "stable") & (demand > 1.0), "control_saturation", mech).astype(object)
    return mech, k_unforced, k_forced, demand


def mechanism_map(
    vehicle,
    machs=None,
    altitudes_m=None,
    *,
    alpha_deg=0.0,
    trim=True,
    freq_hz=None,
    scale=1.0,
    saturation_beta0_deg=SATURATION_BETA0_DEG,
    **model_kw,
):
    """The mechanism of the 4-state lateral model ("full") over Mach x altitude.

    At each (Mach, altitude) the model is built at the vertical-plane trim of the aircraft's
    tables (:func:`hsv_jsbsim.stability.trim.vertical_trim_grid`, all points at once: alpha and elevator) when ``trim``
    and a trim exists, else at ``alpha_deg`` [deg] with the elevator at 0 (``trimmed`` says
    which).  Without ``freq_hz`` the mechanism is that of the unforced model (``stable``,
    ``static_divergence`` or ``dynamic_instability``: where the vehicle is unstable with no
    fluctuation at all); with ``freq_hz`` [Hz] and ``scale`` (the p_rms multiplier) the forced
    Floquet k is added and ``parametric_resonance`` can appear
    (:func:`hsv_jsbsim.stability.mechanism.linear_mechanism`).  A condition the linear model
    finds stable is ``control_saturation`` when the closed-loop response to an initial sideslip
    of ``saturation_beta0_deg`` [deg] drives a surface past its limit (:func:`surface_demand`:
    with the trim elevator, the pitch fins' aileron share is what is left of their travel).
    ``model_kw`` goes to
    :func:`linear_model` (e.g. ``roll_hold=False``).  Defaults :data:`MECHANISM_MAP_DEFAULTS`.

    Returns an ``xarray.Dataset`` over (mach, altitude): ``mechanism`` (str), ``mechanism_code``
    (index into ``attrs["mechanisms"]``, :data:`hsv_jsbsim.stability.mechanism.MECHANISMS`),
    ``k_unforced`` [log10/s] (largest Re of the eigenvalues / ln 10), ``k_forced`` [log10/s]
    (NaN without ``freq_hz``), ``surface_demand`` [1], ``alpha_deg``, ``elevator_deg`` and ``trimmed`` (bool).
    The trims are solved one point at a time (about 3 s each on the default vehicle).
    """
    if isinstance(vehicle, (str, bytes)) or hasattr(vehicle, "__fspath__"):
        vehicle = load_vehicle(vehicle)
    ms = np.atleast_1d(check_finite("machs", MECHANISM_MAP_DEFAULTS["machs"] if machs is None else machs)).astype(float)
    hs = np.atleast_1d(
        check_finite("altitudes_m", MECHANISM_MAP_DEFAULTS["altitudes_m"] if altitudes_m is None else altitudes_m)
    ).astype(float)
    for name, arr in (("machs", ms), ("altitudes_m", hs)):
        if arr.ndim != 1 or arr.size == 0:
            raise InputError(f"{name} must be a non-empty 1-D list, got shape {arr.shape}")
    al0 = float(check_finite("alpha_deg", alpha_deg))
    f = None if freq_hz is None else check_freq(freq_hz)
    sc = float(check_finite("scale", scale))
    M, H = np.meshgrid(ms, hs, indexing="ij")
    alpha = np.full(M.shape, al0)
    elev = np.zeros(M.shape)
    trimmed = np.zeros(M.shape, dtype=bool)
    if trim:
        comp = build_default_components(vehicle)
        a_t, e_t, _, _ = vertical_trim_grid(vehicle, comp, H, M)
        trimmed = np.isfinite(a_t)
        alpha = np.where(trimmed, a_t, alpha)
        elev = np.where(trimmed, e_t, elev)
    sas = sas_values(vehicle, model_kw.get("sas"))
    mech, k_unforced, k_forced, demand = classify_conditions(
        vehicle, M, H, alpha, elev, freq_hz=f, scale=sc, saturation_beta0_deg=saturation_beta0_deg, **model_kw
    )
    code = np.vectorize(MECHANISMS.index, otypes=[int])(mech)
    unit = {"units": "log10/s"}
    return xr.Dataset(
        {
            "mechanism": (("mach", "altitude"), mech.astype(str), {"long_name": "mechanism of the lateral model"}),
            "mechanism_code": (("mach", "altitude"), code, {"long_name": "index into attrs['mechanisms']"}),
            "k_unforced": (
                ("mach", "altitude"),
                k_unforced,
                {**unit, "long_name": "largest Re(eigenvalue)/ln 10, unforced"},
            ),
            "k_forced": (("mach", "altitude"), k_forced, {**unit, "long_name": "Floquet k with the fluctuation"}),
            "surface_demand": (
                ("mach", "altitude"),
                demand,
                {
                    "units": "1",
                    "long_name": "largest surface deflection / its limit after a "
                    f"{saturation_beta0_deg:g} deg sideslip",
                },
            ),
            "alpha_deg": (("mach", "altitude"), alpha, {"units": "deg", "long_name": "angle of attack of the model"}),
            "elevator_deg": (("mach", "altitude"), elev, {"units": "deg", "long_name": "elevator of the model"}),
            "trimmed": (
                ("mach", "altitude"),
                trimmed,
                {"long_name": "at the tables' vertical trim (else alpha_deg, elevator 0)"},
            ),
        },
        coords={"mach": ("mach", ms, {"units": "1"}), "altitude": ("altitude", hs, {"units": "m"})},
        attrs={
            "saturation_beta0_deg": float(saturation_beta0_deg),
            "vehicle": getattr(vehicle, "name", str(vehicle)),
            "mechanisms": list(MECHANISMS),
            "freq_hz": float("nan") if f is None else float(f),
            "scale": sc,
            "alpha_untrimmed_deg": al0,
            "trim": int(bool(trim)),
            "roll_hold": int(
                bool(sas["roll_hold_enabled"]) if model_kw.get("roll_hold") is None else model_kw["roll_hold"]
            ),
            "yaw_damper": int(
                bool(sas["yaw_damper_enabled"]) if model_kw.get("yaw_damper") is None else model_kw["yaw_damper"]
            ),
            "lqr_schedule": int(bool(sas["lqr_schedule_enabled"])),
        },
    )


def mechanism_table(ds):
    """:func:`mechanism_map` as a long ``pandas.DataFrame`` (for CSV): ``mach, altitude_m,
    trimmed, alpha_deg, elevator_deg, mechanism, k_unforced_log10_per_s, k_forced_log10_per_s,
    surface_demand``."""
    cols = ["trimmed", "alpha_deg", "elevator_deg", "mechanism", "k_unforced", "k_forced", "surface_demand"]
    df = ds[[c for c in cols if c in ds]].to_dataframe().reset_index()
    return df.rename(
        columns={"altitude": "altitude_m", "k_unforced": "k_unforced_log10_per_s", "k_forced": "k_forced_log10_per_s"}
    )
