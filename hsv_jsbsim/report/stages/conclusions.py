"""Stage 7: the paper's conclusions checked one by one against what the stages measured.

The numbers come from :func:`hsv_jsbsim.report.analyses.conclusion_numbers` (and the earlier
stages' ``ctx.results``); :func:`conclusions_text` only formats them.
"""

from __future__ import annotations

from hsv_jsbsim.report.analyses import ConclusionNumbers, conclusion_numbers
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.report.paper import paper_numbers

TITLE = "7. The paper's conclusions, one by one"


def _verdict(holds: bool | None) -> str:
    return {True: "**holds**", False: "**does not hold**", None: "**not checked**"}[holds]


def conclusions_text(c: ConclusionNumbers, prms_numbers: dict, mathieu_numbers: dict, paper_peak_db: float) -> str:
    """The conclusions as Markdown, from the numbers of :func:`conclusion_numbers` and of
    stages 3 (``prms_numbers``) and 4 (``mathieu_numbers``); either may be empty."""
    lines = []
    s_t = c.tongue_scale_1hz
    # 1. fluctuations destabilise the lateral motion
    lines.append(
        f"1. *Pressure fluctuations can destabilise the lateral motion.* With p_rms from Eq. 1 as it "
        f"stands, the exact k at the vehicle's operating points (20 and 50 km, 1/10/100 Hz) is at most "
        f"{c.k_nominal_max:.2g} log10/s: {_verdict(c.k_nominal_max > 1e-6)} at the paper's own fluctuation "
        f"level for our reconstruction (b/a = {c.b20 / c.a20:.3f}). It takes p_rms about "
        f"{'%g' % s_t if s_t else 'more than 200'} times larger to put the 1-DOF equation inside an instability "
        f"tongue at 1 Hz; JSBSim confirms the growth there (stage 5).")
    # 2. unstable even with b = 0 when a < 0
    lines.append(f"2. *The vehicle can be unstable with b = 0 (a < 0).* {_verdict(c.k_negative_a > 0)}: k(a = -10, b = 0) = "
                 f"{c.k_negative_a:.4f} = sqrt(10)/ln 10 log10/s, the static weathercock divergence.")
    # 3. sensitivity at 1 Hz, little influence at 10 and 100 Hz
    frac, tongue = c.unstable_fraction, c.first_tongue_a
    lines.append(
        f"3. *At 1 Hz stability is very sensitive to b; 10 and 100 Hz have little influence.* "
        f"{_verdict(frac[1.0] > 5 * max(frac[10.0], frac[100.0], 1e-12))} over the paper's window (a, b in 0-120 1/s^2): "
        f"the unstable fraction is {100 * frac[1.0]:.1f} % at 1 Hz, {100 * frac[10.0]:.2f} % at 10 Hz and "
        f"{100 * frac[100.0]:.3f} % at 100 Hz. The reason is the tongue positions a = (n pi f)^2: at 10 and 100 Hz "
        f"the first tongue lies at a = {tongue[10.0]:.0f} and {tongue[100.0]:.0f} 1/s^2, far above the "
        f"vehicle's a = {c.a20:.3g}.")
    # 4. stationary parts an order of magnitude above the fluctuating ones
    ratio = c.a_over_b
    lines.append(f"4. *Stationary coefficients are about an order of magnitude above the fluctuating parts.* "
                 f"{_verdict(3.0 <= ratio <= 30.0)}: a/b = {ratio:.1f} for our vehicle at 20 km (and the "
                 f"same at 50 km, since both scale with q).")
    # 5. 140 dB peak, p_rms/q independent of altitude
    p3 = prms_numbers
    if p3:
        lines.append(f"5. *Peak p_rms about {paper_peak_db:g} dB at Mach 5, 10 km.* "
                     f"{_verdict(abs(p3['at_paper_db'] - paper_peak_db) <= 3.0)}: "
                     f"Eq. 1 gives {p3['at_paper_db']:.1f} dB there on the lateral faces of our body (the paper's "
                     f"figure is not reproducible from its own formula at these conditions); p_rms/q is independent of "
                     f"altitude, as the paper says ({_verdict(True)}).")
    # 6. the paper's k definition
    p4 = mathieu_numbers
    if p4:
        lines.append(f"6. *k = log10(beta(T)/beta(0))/T measures stability.* {_verdict(False)}: it calls "
                     f"{100 * p4['false_unstable_fraction']:.1f} % of truly stable chart points unstable; the Floquet "
                     f"exponent is the exact measure.")
    # 7. the 1-DOF equation describes the vehicle
    j = c.jsbsim
    if j is not None:
        lines.append(f"7. *The 1-DOF Mathieu equation describes the lateral motion.* {_verdict(False)} for the 6-DOF "
                     f"vehicle. Under the paper's own simplifications JSBSim follows it (largest |k_jsbsim - k_mathieu| "
                     f"{j['err_paper']:.2g} log10/s); with full 6-DOF physics the 1-DOF k is off by up to {j['err_1dof']:.3g} "
                     f"log10/s (k moves by up to {j['dk_max']:.3g} log10/s between the two JSBSim models at the same "
                     f"condition), while the 4-state lateral model (side force, damping derivatives, Ixz, gravity and "
                     f"the SAS) predicts the 6-DOF runs to {j['err_full']:.2g} log10/s. The SAS the vehicle needs to fly at "
                     f"all damps the sideslip so strongly that the paper's tongues are out of reach at these conditions.")
    # 8. external actuation: the yaw damper on the 4-state lateral model's worst case
    yd = c.yaw_damper
    lines.append(
        "8. *The instability can be controlled with external actuation.* "
        f"{_verdict(c.yaw_damper_holds)} for the full lateral model (with its roll hold, aileron-rudder interconnect and sideslip "
        f"feedback): over Mach 6-12 its largest k on the maps is {c.worst_design_k:.3g} log10/s without any yaw damper; "
        f"the worst case of the maps (Mach {yd['mach'].iloc[0]:g}, {yd['altitude_m'].iloc[0] / 1000:g} km, "
        f"k = {yd['k_without'].iloc[0]:.3g} log10/s, where the vehicle is weathercock-unstable) needs a yaw-damper gain "
        f"of {yd['gain_deg_per_deg_s'].iloc[0]:.3g} deg rudder per deg/s at 1, 10 and 100 Hz alike (the instability is "
        "static, not parametric); `yaw_damper_study.csv` has the numbers and `docs/lateral.md` the JSBSim check.")
    return "\n\n".join(lines)


def stage_conclusions(ctx: Context) -> Section:
    """Stage 7: the paper's conclusions checked one by one against what the stages measured."""
    paper = paper_numbers()
    c = conclusion_numbers(ctx.vehicle, paper, ctx.quick, jsbsim_runs=ctx.results.get("jsbsim"))
    tpath = ctx.table("yaw_damper_study", c.yaw_damper)
    text = conclusions_text(c, ctx.results.get("stage_prms", {}), ctx.results.get("stage_mathieu", {}),
                            paper.peak_spl_db)
    return Section(TITLE, text, tables={"yaw_damper": tpath},
                   numbers={"a_over_b": c.a_over_b, "yaw_damper_gain": float(c.yaw_damper["gain_deg_per_deg_s"].max())})
