"""Stage 8: the paper's conclusions checked one by one against what the stages measured.

The numbers come from :func:`hsv_jsbsim.report.analyses.conclusion_numbers` (and the earlier
stages' ``ctx.results``); every verdict is :func:`hsv_jsbsim.report.verdicts.verdict` of a
comparison of those numbers with a threshold of ``data/reference/verdict_thresholds.toml``
(:func:`conclusion_verdicts`), and :func:`conclusions_text` only formats them.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hsv_jsbsim.report.analyses import ConclusionNumbers, conclusion_numbers
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.verdicts import threshold, verdict

TITLE = "8. The paper's conclusions, one by one"


def _sas_words(vehicle) -> str:
    """The lateral SAS loops the vehicle's ``[sas]`` engages, in words."""
    from hsv_jsbsim.stability.sas import sas_values

    v = sas_values(vehicle)
    loops = [
        name
        for key, name in (
            ("lqr_schedule_enabled", "scheduled LQR lateral law"),
            ("roll_hold_enabled", "roll hold"),
            ("aileron_rudder_interconnect_enabled", "aileron-rudder interconnect"),
            ("sideslip_feedback_enabled", "sideslip feedback"),
            ("yaw_damper_enabled", "yaw damper"),
        )
        if v[key]
    ]
    return "its " + ", ".join(loops) if loops else "no lateral SAS"


def _v(holds: bool | None) -> str:
    return f"**{verdict(holds)}**"


def _finite(x) -> bool:
    return x is not None and math.isfinite(float(x))


def _wall_sentence(p3: dict, paper_peak_db: float) -> str:
    """The SPL under the other wall models of stage 3, nearest to the paper's first (no verdict:
    the paper does not say which wall it meant)."""
    walls = {k: x for k, x in (p3.get("spl_by_wall_model_db") or {}).items() if k != "paper"}
    if not walls:
        return ""
    near = sorted(walls.items(), key=lambda kv: abs(kv[1] - paper_peak_db))
    listed = ", ".join(f"{k} {x:.1f} dB" for k, x in near)
    return (
        f" With other readings of Laganelli's wall-temperature factor the level is {listed} "
        f"(stage 3); the paper does not say which wall it assumed."
    )


def conclusion_verdicts(c: ConclusionNumbers, prms_numbers: dict, mathieu_numbers: dict, paper_peak_db: float) -> dict:
    """Whether each checkable conclusion holds (True/False), or None where its numbers were not
    computed, from the numbers and the thresholds of ``verdict_thresholds.toml``.  Conclusion 4
    ("about an order of magnitude") has no verdict: the report shows a/b and the claim."""
    kn = threshold("k_neutral")
    out: dict[str, bool | None] = {
        "1_paper_level": c.k_nominal_max > kn,
        "1_any_scale": any(_finite(o.scale) for o in c.onset.values()),
        "2": c.k_negative_a > kn,
    }
    frac = c.unstable_fraction
    others = max(v for f, v in frac.items() if f != 1.0) if len(frac) > 1 else None
    out["3"] = (
        None
        if 1.0 not in frac or others is None
        else bool(frac[1.0] >= threshold("frequency_sensitivity_ratio") * others and frac[1.0] > 0.0)
    )
    p3 = prms_numbers or {}
    out["5a"] = abs(p3["at_paper_db"] - paper_peak_db) <= threshold("spl_tolerance_db") if "at_paper_db" in p3 else None
    out["5b"] = p3["altitude_spread"] <= threshold("altitude_spread_max") if "altitude_spread" in p3 else None
    p4 = mathieu_numbers or {}
    out["6"] = (
        p4["false_unstable_fraction"] <= threshold("false_unstable_fraction_max")
        if "false_unstable_fraction" in p4
        else None
    )
    out["7"] = None if c.jsbsim is None else bool(c.jsbsim["err_1dof"] <= threshold("k_agreement"))
    out["8"] = bool(c.yaw_damper_holds)
    return {k: (None if v is None else bool(v)) for k, v in out.items()}


def _onset_words(o, scale_max: float) -> str:
    if _finite(o.scale):
        return f"{float(o.scale):.4g} (k just above it {float(o.k_at_onset):.2g} log10/s)"
    return f"none up to scale {scale_max:g}"


def _tongue_case(frame) -> dict:
    """Stage 5's run inside the 1-DOF tongue: assumptions -> (k, lo, hi, verdict), or {}."""
    if not isinstance(frame, pd.DataFrame) or "case" not in frame:
        return {}
    rows = frame[frame["case"].str.contains("largest 1-DOF k", regex=False)]
    return {r.assumptions: (r.case, r.k_jsbsim, r.k_ci_low, r.k_ci_high, r.k_verdict) for r in rows.itertuples()}


def conclusions_text(
    c: ConclusionNumbers,
    prms_numbers: dict,
    mathieu_numbers: dict,
    paper_peak_db: float,
    jsbsim_runs=None,
    sas_words: str = "its lateral SAS",
) -> str:
    """The conclusions as Markdown, from the numbers of :func:`conclusion_numbers`, of stages 3
    (``prms_numbers``) and 4 (``mathieu_numbers``; either may be empty) and stage 5's table of
    runs (``jsbsim_runs``, or None); ``sas_words`` names the vehicle's lateral SAS
    (:func:`_sas_words`)."""
    v = conclusion_verdicts(c, prms_numbers, mathieu_numbers, paper_peak_db)
    kn, smax = threshold("k_neutral"), threshold("onset_scale_max")
    lines = []
    # 1. fluctuations destabilise the lateral motion
    freqs = sorted(c.onset)
    onset = "; ".join(f"{f:g} Hz: {_onset_words(c.onset[f], smax)}" for f in freqs)
    tongue = "; ".join(
        f"{f:g} Hz: " + (f"{c.tongue_scales[f]:g}" if c.tongue_scales[f] is not None else f"none up to {smax:g}")
        for f in freqs
    )
    tc = _tongue_case(jsbsim_runs)
    confirm = ""
    if "paper" in tc:
        label, k, lo, hi, verd = tc["paper"]
        confirm = (
            f" JSBSim under the paper's assumptions at that scale ({label}, stage 5): k = {k:.4g} log10/s, "
            f"95 % interval [{lo:.4g}, {hi:.4g}], estimator verdict '{verd}'."
        )
    lines.append(
        f"1. *Pressure fluctuations can destabilise the lateral motion.* At the paper's own fluctuation level "
        f"(p_rms from Eq. 1 as it stands) the exact Floquet k at the vehicle's operating points (20 and 50 km, "
        f"1/10/100 Hz) is at most {c.k_nominal_max:.3g} log10/s against the neutral band {kn:g} log10/s: "
        f"{_v(v['1_paper_level'])} at that level for our reconstruction (b/a = {c.b20 / c.a20:.3f} at 20 km). "
        f"With a larger fluctuation it {_v(v['1_any_scale'])} in the 1-DOF equation: the **onset** of instability "
        f"(the smallest p_rms scale with k > {kn:g} log10/s, bisection on the exact Floquet k at 20 km) is at "
        f"{onset}. Separately, the scale of the **largest k** within [s0, 2 s0], s0 the first scale of a 0.25 grid "
        f"with k >= 0.02 log10/s (`tongue_scale`, used for the growing case of stage 5, well inside the tongue), is "
        f"{tongue}.{confirm}"
    )
    # 2. unstable even with b = 0 when a < 0
    lines.append(
        f"2. *The vehicle can be unstable with b = 0 (a < 0).* {_v(v['2'])}: k(a = -10, b = 0) = "
        f"{c.k_negative_a:.4f} log10/s (closed form sqrt(10)/ln 10 = {math.sqrt(10) / math.log(10):.4f}) "
        f"against the neutral band {kn:g} log10/s."
    )
    # 3. sensitivity at 1 Hz, little influence at 10 and 100 Hz
    frac, ta = c.unstable_fraction, c.first_tongue_a
    shares = ", ".join(f"{100 * frac[f]:.3g} % at {f:g} Hz" for f in sorted(frac))
    tongues = ", ".join(f"a = {ta[f]:.4g} 1/s^2 at {f:g} Hz" for f in sorted(ta))
    lines.append(
        f"3. *At 1 Hz stability is very sensitive to b; 10 and 100 Hz have little influence.* {_v(v['3'])} over the "
        f"paper's window (a, b in 0.5-120 1/s^2, 200 x 200 points), read as: the unstable share at 1 Hz is at least "
        f"{threshold('frequency_sensitivity_ratio'):g} times the larger of the others. The unstable share is {shares}. "
        f"The first tongue sits at a = (pi f)^2: {tongues}; the vehicle's a is {c.a20:.3g} 1/s^2 at 20 km."
    )
    # 4. stationary parts an order of magnitude above the fluctuating ones: the number and the claim
    ratios = ", ".join(f"{r:.3g} at {h / 1000:g} km" for h, r in sorted(c.a_over_b_by_altitude.items()))
    lines.append(
        f"4. *Stationary coefficients are about an order of magnitude above the fluctuating parts.* "
        f"The paper claims a/b of about 10 (one decade). Ours: a/b = {ratios}, i.e. log10(a/b) = "
        f"{math.log10(c.a_over_b):.2f} decades at 20 km. No verdict is computed here: "
        f"whether {c.a_over_b:.3g} is 'about an order of magnitude' is the reader's judgement."
    )
    # 5. 140 dB peak, p_rms/q independent of altitude
    p3 = prms_numbers or {}
    if "at_paper_db" in p3:
        spread = (
            f"its largest relative spread over altitude is {p3['altitude_spread']:.2g} against the threshold "
            f"{threshold('altitude_spread_max'):g}: {_v(v['5b'])}"
            if "altitude_spread" in p3
            else f"its spread over altitude was not computed: {_v(None)}"
        )
        lines.append(
            f"5. *Peak p_rms about {paper_peak_db:g} dB at Mach 5, 10 km; p_rms/q independent of altitude.* "
            f"Eq. 1 gives {p3['at_paper_db']:.1f} dB there on the lateral faces of our body, "
            f"{p3['at_paper_db'] - paper_peak_db:+.1f} dB from the paper's against a tolerance of "
            f"+-{threshold('spl_tolerance_db'):g} dB: {_v(v['5a'])}. For p_rms/q, {spread}."
            + _wall_sentence(p3, paper_peak_db)
        )
    # 6. the paper's k definition
    p4 = mathieu_numbers or {}
    if "false_unstable_fraction" in p4:
        lines.append(
            f"6. *k = log10(beta(T)/beta(0))/T measures stability.* It calls "
            f"{100 * p4['false_unstable_fraction']:.1f} % of the truly stable points of the 1 Hz chart "
            f"unstable, against at most {100 * threshold('false_unstable_fraction_max'):g} % for an index "
            f"that measures stability: {_v(v['6'])}. The Floquet exponent is the exact measure."
        )
    # 7. the 1-DOF equation describes the vehicle
    j = c.jsbsim
    if j is not None:
        tol = threshold("k_agreement")
        full_tongue = ""
        if "full" in tc:
            label, k, lo, hi, verd = tc["full"]
            full_tongue = (
                f" At the 1-DOF tongue scale ({label}) full-physics JSBSim gives k = {k:.4g} log10/s "
                f"(95 % interval [{lo:.4g}, {hi:.4g}], estimator verdict '{verd}')."
            )
        lines.append(
            f"7. *The 1-DOF Mathieu equation describes the lateral motion.* With full 6-DOF physics the 1-DOF k is off "
            f"JSBSim's by up to {j['err_1dof']:.3g} log10/s against the agreement threshold {tol:g} log10/s: "
            f"{_v(v['7'])} for the 6-DOF vehicle. Under the paper's own simplifications "
            + (
                f"the largest |k_jsbsim - k_mathieu| is {j['err_paper']:.2g} log10/s"
                if _finite(j["err_paper"])
                else "no run resolves k well enough to compare with the Mathieu k"
            )
            + f"; k moves by up to {j['dk_max']:.3g} log10/s between the two JSBSim models at the same condition; "
            + (
                "the 4-state lateral model (side force, damping derivatives, Ixz, gravity and the SAS) is off the "
                f"6-DOF runs by up to {j['err_full']:.2g} log10/s (runs whose interval can test it; stage 5)."
                if _finite(j["err_full"])
                else "no full-physics run resolves k well enough to test the 4-state lateral model (stage 5)."
            )
            + full_tongue
        )
    # 8. external actuation: the yaw damper on the 4-state lateral model's worst case
    yd = c.yaw_damper
    gains = ", ".join(f"{g:.4g} at {f:g} Hz" for f, g in zip(yd["freq_hz"], yd["gain_deg_per_deg_s"], strict=True))
    k_with = float(np.nanmax(yd["k_with"])) if len(yd) else float("nan")
    lines.append(
        "8. *The instability can be controlled with external actuation.* "
        f"{_v(c.yaw_damper_holds)} for the full lateral model (with {sas_words}), read as: a finite "
        f"yaw-damper gain brings the worst case of the maps into the neutral "
        f"band (k <= {kn:g} log10/s). Over Mach 6-12 its largest k on the maps is {c.worst_design_k:.3g} log10/s "
        f"without any yaw damper; the worst case (Mach {yd['mach'].iloc[0]:g}, {yd['altitude_m'].iloc[0] / 1000:g} km, "
        f"k = {yd['k_without'].iloc[0]:.3g} log10/s, computed mechanism `{c.worst_mechanism}`) needs a yaw-damper "
        f"gain of {gains} deg rudder per deg/s, which leaves at most k = {k_with:.3g} log10/s; "
        "`yaw_damper_study.csv` has the numbers and `docs/lateral.md` the JSBSim check."
    )
    return "\n\n".join(lines)


def stage_conclusions(ctx: Context) -> Section:
    """Stage 8: the paper's conclusions checked one by one against what the stages measured."""
    paper = paper_numbers()
    runs = ctx.results.get("jsbsim")
    c = conclusion_numbers(
        ctx.vehicle,
        paper,
        ctx.quick,
        jsbsim_runs=runs,
        k_neutral=threshold("k_neutral"),
        onset_scale_max=threshold("onset_scale_max"),
    )
    tpath = ctx.table("yaw_damper_study", c.yaw_damper)
    p3, p4 = ctx.results.get("stage_prms", {}), ctx.results.get("stage_mathieu", {})
    text = conclusions_text(c, p3, p4, paper.peak_spl_db, jsbsim_runs=runs, sas_words=_sas_words(ctx.vehicle))
    verdicts = conclusion_verdicts(c, p3, p4, paper.peak_spl_db)
    numbers = {"a_over_b": c.a_over_b, "yaw_damper_gain": float(c.yaw_damper["gain_deg_per_deg_s"].max())}
    for f, o in c.onset.items():
        if _finite(o.scale):
            numbers[f"onset_scale_{f:g}hz"] = float(o.scale)
    numbers.update({f"holds_{k}": float(h) for k, h in verdicts.items() if h is not None})
    return Section(TITLE, text, tables={"yaw_damper": tpath}, numbers=numbers)
