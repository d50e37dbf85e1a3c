"""What the reduced models predict for a JSBSim run's condition, to print beside its k.

:func:`predicted_growth` gives the growth rate [log10/s] of the paper's 1-DOF Mathieu equation
(:mod:`hsv_jsbsim.stability.mathieu` with the a, b of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`)
and of the 4-state lateral model (:mod:`hsv_jsbsim.stability.lateral`) for the fluctuation model of a run
of :func:`hsv_jsbsim.jsbsim.simulation.simulate`; :func:`table_mathieu_a` the 1-DOF a that the JSBSim
aircraft's tables imply at small beta.
"""

from __future__ import annotations

import math

import numpy as np

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero.components import build_default_components
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.simulation import aircraft_envelope
from hsv_jsbsim.prms.levels import mathieu_coefficients
from hsv_jsbsim.prms.signals import FluctuationSpec
from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.stability.mechanism import linear_mechanism, paper_mechanism, run_mechanism
from hsv_jsbsim.stability.trim import vertical_trim


def table_mathieu_a(vehicle, xml_path, mach, altitude_m, alpha_deg=0.0):
    """The paper's a [1/s^2] that a JSBSim aircraft flies for |beta| below its first positive
    beta breakpoint beta_1: its tables interpolate Cn and Cl linearly in beta, so its
    Cn_beta, Cl_beta there are the secants C(beta_1)/beta_1 of the aero database (aerodb.build
    at 0 and beta_1), not the derivatives at 0 of ``mathieu_coefficients`` (2 % apart for
    beta_1 = 1 deg on the default vehicle, whose Cn stiffens with beta).  None for an aircraft
    whose breakpoints cannot be read."""
    env = aircraft_envelope(xml_path)
    if env is None:
        return None
    pos = [b for b in env["beta_breakpoints_deg"] if b > 0]
    if not pos:
        return None
    beta1 = min(pos)
    mc = mathieu_coefficients(vehicle, float(mach), float(altitude_m), float(alpha_deg))
    ds = aerodb.build(
        vehicle, mach=[float(mach)], alpha_deg=[float(alpha_deg)], beta_deg=[0.0, beta1], altitude_m=float(altitude_m)
    )
    b1 = math.radians(beta1)
    cn = np.asarray(ds["Cn"].values, dtype=float).ravel()
    cl = np.asarray(ds["Cl"].values, dtype=float).ravel()
    n0 = float(mc.N_beta0) * ((cn[1] - cn[0]) / b1) / float(mc.Cn_beta)
    l0 = float(mc.L_beta0) * ((cl[1] - cl[0]) / b1) / float(mc.Cl_beta) if float(mc.Cl_beta) else 0.0
    return n0 / float(mc.Iz) - math.radians(float(alpha_deg)) * l0 / float(mc.Ix)


def predicted_growth(
    vehicle,
    altitude_m,
    mach,
    alpha_deg=0.0,
    fluctuation=None,
    assumptions="full",
    tau_s=None,
    variance=1.0,
    aircraft_xml=None,
    *,
    alpha_trim_deg=None,
    elevator_trim_deg=None,
) -> dict:
    """Growth rates [log10/s] that the reduced models predict for a run's condition.

    ``k_mathieu``: the paper's 1-DOF equation beta'' + (a + scale b g(t)) beta = 0 with a, b of
    :func:`hsv_jsbsim.prms.levels.mathieu_coefficients` at (mach, altitude_m, alpha_deg):
    :func:`hsv_jsbsim.stability.mathieu.growth_rate` for ``"sine"``; the unforced equation (b = 0) for no
    fluctuation and for ``"sine-additive"`` (a forced, not parametric, term does not change k);
    :func:`~hsv_jsbsim.stability.mathieu.multi_frequency_growth_rate` for ``"multi-sine"``;
    :func:`~hsv_jsbsim.stability.mathieu.asymptotic_lyapunov` with the OU spectrum (``tau_s``,
    ``variance`` of g) for ``"broadband"``.  ``k_lateral``: the 4-state lateral model of
    :mod:`hsv_jsbsim.stability.lateral` for single-frequency and unforced runs (None for broadband and
    multi-sine, and ``lateral_note`` says so).
    ``k_lateral_unforced``: the largest real part of the lateral model's unforced eigenvalues
    / ln 10 [log10/s]; ``mechanism_linear``: :func:`hsv_jsbsim.stability.mechanism.linear_mechanism`
    of those eigenvalues and the forced k (the lateral model's; the 1-DOF k for broadband and
    multi-sine, where the lateral model has none), with ``mechanism_linear_note``;
    ``mechanism_paper``: :func:`~hsv_jsbsim.stability.mechanism.paper_mechanism` of the 1-DOF a, k.
    ``k_mathieu_table`` (sine only, with ``aircraft_xml``): the same 1-DOF k with the a that the
    aircraft's tables give at small beta (:func:`table_mathieu_a`).

    The lateral model of ``assumptions="full"`` is built at the run's trim: pass
    ``alpha_trim_deg`` and ``elevator_trim_deg`` (a run's ``attrs``); without them the
    vertical-plane trim of the aircraft's tables (:func:`hsv_jsbsim.stability.trim.vertical_trim`,
    the same equations as the run's trim without the Mach-hold force) is used, and alpha_deg with
    elevator 0 where no trim exists (``lateral_note`` says which).  The k_mathieu stays at
    ``alpha_deg`` (the paper's condition).
    """
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    mc = mathieu_coefficients(vehicle, float(mach), float(altitude_m), float(alpha_deg))
    a, b = float(mc.a), float(mc.b)
    out = {"a_per_s2": a, "b_per_s2": b, "k_mathieu": None, "mathieu_note": "", "k_lateral": None, "lateral_note": ""}
    scale = spec.peak_scale if spec is not None else 0.0  # b at the sine's peak (amplitude convention)
    if spec is None or spec.model == "sine-additive":
        out["k_mathieu"] = float(mathieu.growth_rate(a, 0.0, 1.0))
        out["mathieu_note"] = "b = 0" if spec is None else "forced term: k of the unforced equation"
    elif spec.model == "sine":
        out["k_mathieu"] = float(mathieu.growth_rate(a, scale * b, spec.freq_hz))
        out["mathieu_note"] = f"scale*b = {scale * b:.6g} 1/s^2, f = {spec.freq_hz:g} Hz"
        if aircraft_xml is not None:
            a_tab = table_mathieu_a(vehicle, aircraft_xml, mach, altitude_m, alpha_deg)
            if a_tab is not None:
                out["a_table_per_s2"] = a_tab
                out["k_mathieu_table"] = float(mathieu.growth_rate(a_tab, scale * b, spec.freq_hz))
    elif spec.model == "multi-sine":
        res = mathieu.multi_frequency_growth_rate(
            a, [scale * amp * b for amp in spec.amplitudes], list(spec.freqs_hz), phases_rad=spec.phases_rad
        )
        out["k_mathieu"] = float(res.k)
        out["mathieu_note"] = f"multi-sine ({res.method})"
    elif spec.model == "broadband":
        tau = spec.tau_s if spec.tau_s is not None else tau_s
        if tau is None:
            out["mathieu_note"] = "broadband: no tau_s"
        else:
            out["k_mathieu"] = float(
                mathieu.asymptotic_lyapunov(
                    a, scale * b, {"model": "ou", "tau_s": float(tau), "variance": float(variance)}
                )
            )
            out["mathieu_note"] = f"small-noise Lyapunov exponent, OU tau = {float(tau):.3g} s"
    trim_note = ""
    kw = {}
    al_lat = float(alpha_deg)
    if assumptions == "full":
        if alpha_trim_deg is not None or elevator_trim_deg is not None:
            al_lat = float(alpha_deg if alpha_trim_deg is None else alpha_trim_deg)
            kw["elevator_deg"] = float(0.0 if elevator_trim_deg is None else elevator_trim_deg)
            trim_note = f", at the run's trim alpha {al_lat:.4f} deg, elevator {kw['elevator_deg']:.4f} deg"
        else:
            try:
                comp = build_default_components(vehicle)
                al_lat, kw["elevator_deg"] = vertical_trim(vehicle, comp, float(altitude_m), float(mach))
                trim_note = (
                    f", at the tables' vertical trim alpha {al_lat:.4f} deg, elevator {kw['elevator_deg']:.4f} deg"
                )
            except InputError:
                trim_note = f", untrimmed (no vertical trim): alpha {al_lat:g} deg, elevator 0"
    model = lateral.linear_model(
        vehicle, float(mach), float(altitude_m), alpha_deg=al_lat, assumptions=assumptions, **kw
    )
    lam = np.asarray(model.eigenvalues())
    out["k_lateral_unforced"] = float(np.max(lam.real) / math.log(10.0))
    out["lateral_alpha_deg"] = al_lat
    out["lateral_elevator_deg"] = float(kw.get("elevator_deg", 0.0))
    if spec is None or spec.model in ("sine", "sine-additive"):
        f = spec.freq_hz if spec is not None else 1.0
        s = scale if spec is not None and spec.parametric else 0.0
        out["k_lateral"] = float(model.growth_rate(f, s))
        out["lateral_note"] = f"4-state lateral model ({assumptions}{trim_note})"
        k_forced, forced_note = out["k_lateral"], "forced k of the lateral model"
    else:
        out["lateral_note"] = f"lateral model: single-frequency only, not {spec.model!r}"
        k_forced = out["k_mathieu"] if out["k_mathieu"] is not None else 0.0
        forced_note = (
            "forced k of the 1-DOF equation (the lateral model is single-frequency only)"
            if out["k_mathieu"] is not None
            else "no forced k (unforced roots only)"
        )
    out["mechanism_linear"] = str(linear_mechanism(lam, k_forced))
    out["mechanism_linear_note"] = (
        f"unforced roots of the 4-state lateral model ({assumptions}{trim_note}) and the {forced_note}"
    )
    out["mechanism_paper"] = (
        str(paper_mechanism(a, out["k_mathieu"]))
        if out["k_mathieu"] is not None
        else ("static_divergence" if a < 0 else "undetermined")
    )
    return out


def run_mechanism_attrs(attrs, pred) -> dict:
    """What a run did, classified: the attrs to add to a run's history (``df.attrs``).

    ``attrs``: the run's attrs (:func:`hsv_jsbsim.jsbsim.history.history`: ``diverged``,
    ``saturated_share``, ``k_verdict``, ``saturation_amplitude_deg``); ``pred``: its
    :func:`predicted_growth`.  Returns ``mechanism``
    (:func:`hsv_jsbsim.stability.mechanism.run_mechanism` of ``pred["mechanism_linear"]`` with
    the run's departure and saturation), ``mechanism_linear``, ``mechanism_paper`` and
    ``resonance_bounded``: for a parametric resonance, True when beta grew and then stopped
    growing without reaching a limit (``attrs["beta_bounded"]``, amplitude
    ``saturation_amplitude_deg``) -- a bounded oscillation, e.g. a tongue detuned by the
    tables' Cn(beta) nonlinearity -- False when it diverged or grew to the end; None otherwise.
    """
    share = attrs.get("saturated_share")
    share = 0.0 if share is None or not math.isfinite(float(share)) else float(share)
    departed = bool(attrs.get("diverged", False))
    mech = run_mechanism(pred["mechanism_linear"], departed=departed, saturated_share=share)
    bounded = None
    if mech == "parametric_resonance":
        bounded = bool(not departed and attrs.get("beta_bounded", False))
    return {
        "mechanism": mech,
        "mechanism_linear": pred["mechanism_linear"],
        "mechanism_paper": pred["mechanism_paper"],
        "resonance_bounded": bounded,
        "k_lateral_unforced": pred["k_lateral_unforced"],
    }
