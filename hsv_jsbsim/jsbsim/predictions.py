"""What the reduced models predict for a JSBSim run's condition, to print beside its k.

:func:`predicted_growth` gives the growth rate [log10/s] of the paper's 1-DOF Mathieu equation
(:mod:`hsv_jsbsim.stability.mathieu` with the a, b of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`)
and of the 4-state lateral model (:mod:`hsv_jsbsim.stability.lateral`) for the fluctuation model of a run
of :func:`hsv_jsbsim.jsbsim.simulation.simulate`; :func:`table_mathieu_a` the 1-DOF a that the JSBSim
aircraft's tables imply at small beta.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import replace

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
    :mod:`hsv_jsbsim.stability.lateral`: the Floquet k for single-frequency and unforced runs,
    :meth:`~hsv_jsbsim.stability.lateral.LateralModel.multi_frequency_growth_rate` for
    ``"multi-sine"``, and for ``"broadband"`` the small-noise Lyapunov exponent
    (:meth:`~hsv_jsbsim.stability.lateral.LateralModel.small_noise_lyapunov`, the same OU
    spectrum; ``lateral_note`` gives its validity ratio, and where it is not valid the Monte
    Carlo :meth:`~hsv_jsbsim.stability.lateral.LateralModel.lyapunov_broadband` is the
    reference); None only for broadband without a ``tau_s``.
    ``k_lateral_unforced``: the largest real part of the lateral model's unforced eigenvalues
    / ln 10 [log10/s]; ``mechanism_linear``: :func:`hsv_jsbsim.stability.mechanism.linear_mechanism`
    of those eigenvalues and the forced k (the lateral model's), with ``mechanism_linear_note``;
    ``mechanism_paper``: :func:`~hsv_jsbsim.stability.mechanism.paper_mechanism` of the 1-DOF a, k.
    ``k_mathieu_table`` (sine only, with ``aircraft_xml``): the same 1-DOF k with the a that the
    aircraft's tables give at small beta (:func:`table_mathieu_a`).

    The lateral model of ``assumptions="full"`` is built at the run's trim: pass
    ``alpha_trim_deg`` and ``elevator_trim_deg`` (a run's ``attrs``); without them the
    vertical-plane trim of the aircraft's tables (:func:`hsv_jsbsim.stability.trim.vertical_trim`,
    the same equations as the run's trim without the Mach-hold force) is used, and alpha_deg with
    elevator 0 where no trim exists (``lateral_note`` says which).  The k_mathieu stays at
    ``alpha_deg`` (the paper's condition).

    For many runs, :func:`predicted_growth_batch` gives the same dicts, bit for bit, with the
    coefficients and linear models built once for all of them.
    """
    out = predicted_growth_batch(
        vehicle,
        [altitude_m],
        [mach],
        [alpha_deg],
        [fluctuation],
        [assumptions],
        [tau_s],
        variance,
        alpha_trim_deg=[alpha_trim_deg],
        elevator_trim_deg=[elevator_trim_deg],
    )[0]
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    if spec is not None and spec.model == "sine" and aircraft_xml is not None:
        a_tab = table_mathieu_a(vehicle, aircraft_xml, mach, altitude_m, alpha_deg)
        if a_tab is not None:
            table = {
                "a_table_per_s2": a_tab,
                "k_mathieu_table": float(mathieu.growth_rate(a_tab, spec.peak_scale * out["b_per_s2"], spec.freq_hz)),
            }
            keys = list(out)  # the table's k after k_mathieu's note, before the lateral model
            at = keys.index("lateral_note") + 1
            out = {k: out[k] for k in keys[:at]} | table | {k: out[k] for k in keys[at:]}
    return out


def _predicted_growth_reference(
    vehicle,
    altitude_m,
    mach,
    alpha_deg=0.0,
    fluctuation=None,
    assumptions="full",
    tau_s=None,
    variance=1.0,
    *,
    alpha_trim_deg=None,
    elevator_trim_deg=None,
) -> dict:
    """The per-run computation that :func:`predicted_growth` did before 0.3 (scalar calls of
    ``mathieu_coefficients`` and ``linear_model`` for one run), kept as the reference of
    :func:`predicted_growth_batch` (``tests/test_predictions_batch.py``: equal to 1e-12; not bit
    for bit, because numpy evaluates some operations on scalars, e.g. ``x ** y``, with the C
    library instead of its array loops, 1 ulp apart)."""
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    mc = mathieu_coefficients(vehicle, float(mach), float(altitude_m), float(alpha_deg))
    out = _mathieu_part(float(mc.a), float(mc.b), spec, tau_s, variance)
    al_lat, elevator, trim_note = _lateral_condition(
        vehicle, altitude_m, mach, alpha_deg, assumptions, alpha_trim_deg, elevator_trim_deg
    )
    kw = {} if elevator is None else {"elevator_deg": elevator}
    model = lateral.linear_model(
        vehicle, float(mach), float(altitude_m), alpha_deg=al_lat, assumptions=assumptions, **kw
    )
    _lateral_part(out, model, spec, assumptions, al_lat, elevator, trim_note, tau_s=tau_s, variance=variance)
    return out


def warm_up(vehicle, assumptions=("paper", "full")) -> None:
    """Build what :func:`predicted_growth` keeps between calls for ``vehicle`` (seconds, once per
    process: the aircraft tables' aerodynamics and, for ``"full"``, the SAS gain schedule of the
    lateral model, :func:`hsv_jsbsim.stability.schedule.schedule_for`), e.g. while JSBSim runs fly
    in other processes.  Changes no number; an error is left to the predictions themselves."""
    for asm in assumptions:
        with contextlib.suppress(InputError):
            lateral.linear_model(vehicle, 10.0, 20000.0, 0.0, asm)


def predicted_growth_batch(
    vehicle,
    altitude_m,
    mach,
    alpha_deg,
    fluctuations,
    assumptions="full",
    tau_s=None,
    variance=1.0,
    *,
    alpha_trim_deg=None,
    elevator_trim_deg=None,
) -> list[dict]:
    """:func:`predicted_growth` of many runs of one vehicle at once: element ``i`` of the list
    equals ``predicted_growth(vehicle, altitude_m[i], mach[i], alpha_deg[i], fluctuations[i],
    assumptions[i], tau_s[i], variance, alpha_trim_deg=alpha_trim_deg[i],
    elevator_trim_deg=elevator_trim_deg[i])`` bit for bit (``tests/test_predictions_batch.py``).

    ``altitude_m`` [m], ``mach``, ``alpha_deg`` [deg]: sequences of one value per run;
    ``fluctuations``: one fluctuation dict (or None) per run; ``assumptions``, ``tau_s`` [s],
    ``alpha_trim_deg`` and ``elevator_trim_deg`` [deg]: one value for all runs or a sequence
    (None entries as in :func:`predicted_growth`).  No ``aircraft_xml`` (the table a is a
    database build per run).

    What is built once for all runs: the Mathieu coefficients
    (:func:`hsv_jsbsim.prms.levels.mathieu_coefficients` over every run's condition, one facet-flow
    evaluation) and the lateral models (:func:`hsv_jsbsim.stability.lateral.linear_model`, one call
    per assumptions over every run's trim, and their eigenvalues).  What stays per run: the
    Floquet growth rates of the 1-DOF equation and of the lateral model, whose kernels choose
    their truncation order, step count and scaling from the largest system they are given, so
    that a run's k would otherwise depend on which other runs share the call (about 1e-10
    log10/s for the lateral k); per run it is the same k whatever the batch, bit for bit (the
    Monte Carlo determinism of ``tests/test_determinism.py``).  The per-run part costs about 2 ms
    a run; the coefficients and models, built per run, about 15 ms (paper) to 150 ms (full) a run.
    A bad condition raises InputError for the batch (run the runs one by one to tell which).
    """
    n = len(fluctuations)
    alt = np.array([float(x) for x in altitude_m], dtype=float)
    ma = np.array([float(x) for x in mach], dtype=float)
    al = np.array([float(x) for x in alpha_deg], dtype=float)
    if not (alt.shape == ma.shape == al.shape == (n,)):
        raise InputError(
            f"predicted_growth_batch: altitude_m, mach, alpha_deg and fluctuations need one value per run, "
            f"got {alt.size}, {ma.size}, {al.size} and {n}"
        )

    def per_run(x, name):
        if x is None or isinstance(x, (str, int, float)):
            return [x] * n
        x = list(x)
        if len(x) != n:
            raise InputError(f"predicted_growth_batch: {name} needs one value per run ({n}), got {len(x)}")
        return x

    asms, taus = per_run(assumptions, "assumptions"), per_run(tau_s, "tau_s")
    trims, elevs = per_run(alpha_trim_deg, "alpha_trim_deg"), per_run(elevator_trim_deg, "elevator_trim_deg")
    if n == 0:
        return []
    specs = [FluctuationSpec.from_dict(f) if f is not None else None for f in fluctuations]
    mc = mathieu_coefficients(vehicle, ma, alt, al)
    outs = [_mathieu_part(float(mc.a[i]), float(mc.b[i]), specs[i], taus[i], variance) for i in range(n)]
    conds = [_lateral_condition(vehicle, alt[i], ma[i], al[i], asms[i], trims[i], elevs[i]) for i in range(n)]
    for asm in dict.fromkeys(asms):  # one linear model per assumptions, over its runs
        idx = [i for i in range(n) if asms[i] == asm]
        kw = {}
        if asm == "full":
            kw["elevator_deg"] = np.array([0.0 if conds[i][1] is None else conds[i][1] for i in idx])
        model = lateral.linear_model(
            vehicle, ma[idx], alt[idx], alpha_deg=np.array([conds[i][0] for i in idx]), assumptions=asm, **kw
        )
        lam = np.asarray(model.eigenvalues())
        for j, i in enumerate(idx):
            one = replace(model, A0=np.array(model.A0[j]), A1=np.array(model.A1[j]))
            al_i, el_i, note_i = conds[i]
            _lateral_part(outs[i], one, specs[i], asm, al_i, el_i, note_i, lam=lam[j], tau_s=taus[i], variance=variance)
    return outs


def _mathieu_part(a: float, b: float, spec, tau_s, variance) -> dict:
    """The 1-DOF part of :func:`predicted_growth`: a, b [1/s^2], ``k_mathieu`` and its note."""
    out = {"a_per_s2": a, "b_per_s2": b, "k_mathieu": None, "mathieu_note": "", "k_lateral": None, "lateral_note": ""}
    scale = spec.peak_scale if spec is not None else 0.0  # b at the sine's peak (amplitude convention)
    if spec is None or spec.model == "sine-additive":
        out["k_mathieu"] = float(mathieu.growth_rate(a, 0.0, 1.0))
        out["mathieu_note"] = "b = 0" if spec is None else "forced term: k of the unforced equation"
    elif spec.model == "sine":
        out["k_mathieu"] = float(mathieu.growth_rate(a, scale * b, spec.freq_hz))
        out["mathieu_note"] = f"scale*b = {scale * b:.6g} 1/s^2, f = {spec.freq_hz:g} Hz"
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
    return out


def _lateral_condition(vehicle, altitude_m, mach, alpha_deg, assumptions, alpha_trim_deg, elevator_trim_deg):
    """Where :func:`predicted_growth` builds the lateral model: ``(alpha [deg], elevator [deg] or
    None for the model's default 0, the note's trim clause)``."""
    trim_note = ""
    elevator = None
    al_lat = float(alpha_deg)
    if assumptions == "full":
        if alpha_trim_deg is not None or elevator_trim_deg is not None:
            al_lat = float(alpha_deg if alpha_trim_deg is None else alpha_trim_deg)
            elevator = float(0.0 if elevator_trim_deg is None else elevator_trim_deg)
            trim_note = f", at the run's trim alpha {al_lat:.4f} deg, elevator {elevator:.4f} deg"
        else:
            try:
                comp = build_default_components(vehicle)
                al_lat, elevator = vertical_trim(vehicle, comp, float(altitude_m), float(mach))
                trim_note = f", at the tables' vertical trim alpha {al_lat:.4f} deg, elevator {elevator:.4f} deg"
            except InputError:
                trim_note = f", untrimmed (no vertical trim): alpha {al_lat:g} deg, elevator 0"
    return al_lat, elevator, trim_note


def _lateral_part(
    out: dict, model, spec, assumptions, al_lat, elevator, trim_note, lam=None, tau_s=None, variance=1.0
) -> None:
    """The lateral part of :func:`predicted_growth`, added to ``out``: the lateral model's k (at one
    condition; broadband: the small-noise formula with the OU ``tau_s`` [s] and ``variance``), its
    unforced roots (``lam``: their eigenvalues when already computed) and the mechanisms."""
    scale = spec.peak_scale if spec is not None else 0.0
    lam = np.asarray(model.eigenvalues() if lam is None else lam)
    out["k_lateral_unforced"] = float(np.max(lam.real) / math.log(10.0))
    out["lateral_alpha_deg"] = al_lat
    out["lateral_elevator_deg"] = float(0.0 if elevator is None else elevator)
    tau = None if spec is None or spec.model != "broadband" else (spec.tau_s if spec.tau_s is not None else tau_s)
    if spec is None or spec.model in ("sine", "sine-additive"):
        f = spec.freq_hz if spec is not None else 1.0
        s = scale if spec is not None and spec.parametric else 0.0
        out["k_lateral"] = float(model.growth_rate(f, s))
        out["lateral_note"] = f"4-state lateral model ({assumptions}{trim_note})"
        k_forced, forced_note = out["k_lateral"], "forced k of the lateral model"
    elif spec.model == "multi-sine":
        res = model.multi_frequency_growth_rate(
            list(spec.freqs_hz), list(spec.amplitudes), phases_rad=spec.phases_rad, scale=scale
        )
        out["k_lateral"] = float(res.k)
        out["lateral_note"] = f"4-state lateral model, multi-sine ({res.method}; {assumptions}{trim_note})"
        k_forced, forced_note = out["k_lateral"], "forced k of the lateral model"
    elif tau is not None:
        sn = model.small_noise_lyapunov(float(tau), scale, variance=float(variance))
        out["k_lateral"] = float(sn.k_log10_per_s)
        verdict = "valid" if bool(sn.valid) else "NOT valid: use LateralModel.lyapunov_broadband"
        out["lateral_note"] = (
            f"4-state small-noise Lyapunov exponent, OU tau = {float(tau):.3g} s, validity ratio "
            f"{float(sn.validity_ratio):.3g}, Kubo number {float(sn.kubo_number):.3g} ({verdict}; "
            f"{assumptions}{trim_note})"
        )
        k_forced, forced_note = out["k_lateral"], "forced k of the lateral model"
    else:
        out["lateral_note"] = "broadband: no tau_s"
        k_forced = out["k_mathieu"] if out["k_mathieu"] is not None else 0.0
        forced_note = "no forced k (unforced roots only)"
    out["mechanism_linear"] = str(linear_mechanism(lam, k_forced))
    out["mechanism_linear_note"] = (
        f"unforced roots of the 4-state lateral model ({assumptions}{trim_note}) and the {forced_note}"
    )
    a = out["a_per_s2"]
    out["mechanism_paper"] = (
        str(paper_mechanism(a, out["k_mathieu"]))
        if out["k_mathieu"] is not None
        else ("static_divergence" if a < 0 else "undetermined")
    )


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
