"""Write a complete JSBSim aircraft from a vehicle and its aerodynamic database.

:func:`write_aircraft` turns a :class:`hsv_jsbsim.vehicle.geometry.Vehicle` and the component
database of :func:`hsv_jsbsim.aero.database.build_components` into
``root_dir/aircraft/<name>/<name>.xml`` (plus initialisation files), which JSBSim 1.3.3 loads
with ``jsbsim.FGFDMExec(root_dir).load_model(name)``.  The aircraft has:

* ``metrics``: S_ref, b_ref, c_ref of the vehicle; the aerodynamic reference point is the CG
  (the database's moments are about the CG).
* ``mass_balance`` with ``negated_crossproduct_inertia="false"``, so ``<ixz>`` is the textbook
  product +int x z dm (= ``-MassProperties.inertia[0, 2]``), the CG in JSBSim's structural frame
  (x aft, y right, z up: ``(-x_b, y_b, -z_b)`` of the body-axes CG).  Only this module converts
  between the frames.
* empty ``propulsion`` (a glider) and three STRUCTURE contact points at the body's nose and its
  two aft corners, valid for JSBSim but never touching in flight.
* a flight-control system (``<flight_control>``) with the three channels elevator, aileron and
  rudder (command ``fcs/<channel>-cmd-deg`` [deg], written by users and scripts), the lateral
  stability augmentation added to the commands, channel limits, then the mixing of every channel
  into every control surface (``ControlSurface.channels``: surface deflection = sum of gain x
  channel deflection) clipped to the surface's ``deflection_limits_deg`` (``fcs/<surface>-pos-deg``).
* the lateral SAS (gains from ``vehicle.sas``, keys :data:`hsv_jsbsim.vehicle.geometry.SAS_KEYS`), each
  loop switchable and its gains writable at run time:

  - roll-attitude hold on the aileron channel:
    ``aileron_sas_deg = roll_hold_on * sched * (kphi * (phi_cmd_deg - phi_deg) - kp * p_deg_s)``;
  - yaw damper on the rudder channel: ``rudder_sas_deg = yaw_damper_on * sched * kr * r_deg_s``
    (the sign convention of the vehicle file: the gain's sign makes the loop damping);
  - and, not from the vehicle file and off by default, a pitch SAS (angle-of-attack hold) on the
    elevator channel, :data:`PITCH_SAS_PROPS` (the default vehicle is statically unstable in
    pitch; the example scripts need it in plain JSBSim).

  and, on the rudder channel, sideslip feedback ``- on * sched * kbeta * beta_deg`` and the
  aileron-rudder interconnect ``on * k_ari * aileron_deg`` (yaw-free roll control); the feedback
  gains are scheduled with ``sched = min(qbar_ref / qbar, max_factor)``
  (:data:`SAS_SCHEDULE_FACTOR_PROP`; 1 without a schedule).  The default vehicle's gains make it
  laterally stable from 20 to 50 km (see ``docs/jsbsim_aircraft.md``).

* aerodynamics in JSBSim body axes X (forward), Y (right), Z (down) and ROLL, PITCH, YAW:
  each static coefficient C (CX CY CZ Cl Cm Cn) is the closed body's table over (Mach, alpha,
  beta) plus, for each control surface, its own table over (Mach, alpha, beta, own deflection)
  (exact, because facet forces are additive); the force is ``qbar S C``, the moments
  ``qbar S b Cl``, ``qbar S c Cm``, ``qbar S b Cn``.  The damping-derivative terms are
  ``qbar S b (Cl_p p + Cl_r r) b/2V`` etc. (Etkin & Reid, *Dynamics of Flight*, 3rd ed., ch. 5),
  with the derivatives tabulated over (Mach, alpha, beta).  All tables are JSBSim's native
  N-dimensional tables (multilinear, clamped at the edges).
* ``external_reactions``: body-frame moments (roll, pitch, yaw) and forces (x, y, z) acting at
  the CG whose magnitudes, in SI, are the properties :data:`INJECTED_ROLL_MOMENT_PROP` etc.,
  written by the simulation each step (the p_rms fluctuation moments; the drag cancellation of
  the paper's assumptions through :data:`DRAG_CANCEL_FORCE_PROP`).
* multiplier switches for the paper's simplifications (Wei & Huang's assumptions (1)-(4)):
  :data:`SWITCH_DAMPING_PROP` multiplies every damping-derivative term and
  :data:`SWITCH_SIDE_FORCE_PROP` every side-force term (both 1 by default); ``ixz_zero=True``
  writes the variant with Ixz = 0 (by default named ``<name>_paper``).

Units: the XML states lengths in metres and mass in kilograms (JSBSim converts those exactly to
1e-9), but the reference area in ft^2 and the inertia in slug ft^2 converted here with the exact
factors, because JSBSim 1.3.3's own M2->FT2 factor is 3e-9 off and its KG*M2->SLUG*FT2 factor
(0.7374957594) is 9e-5 below the exact 0.7375621493 (measured on this machine).

The generated text is deterministic (no time stamps, floats as Python's shortest exact repr), so
the repository's ``aircraft/htv2_like/`` can be kept equal to a fresh :func:`write_aircraft` run.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hsv_jsbsim import __version__
from hsv_jsbsim.aero.atmosphere import dynamic_pressure_Pa
from hsv_jsbsim.aero.components import DEFAULT_GRID, build_default_components, channel_limits, check_components
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_write_text, make_output_dir
from hsv_jsbsim.io.jsbsim_xml import attrs, elem, fmt, location, table, table_function
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS
from hsv_jsbsim.names import DAMPING_DERIVATIVES as NAMES_DAMPING
from hsv_jsbsim.stability.sas import (
    PITCH_SAS_OMEGA_RAD_S,
    PITCH_SAS_ZETA,
    SAS_DEFAULTS,
    pitch_sas_gains_deg,
    sas_values,
)
from hsv_jsbsim.stability.schedule import schedule_for
from hsv_jsbsim.stability.trim import (
    StaticAero,
    pitch_trim_elevator,
    short_period_derivatives,
    static_coefficients,
    vertical_trim,
)
from hsv_jsbsim.units import DEG_PER_RAD, FT_M, G0_M_S2, LBF_N, PSF_PA, SLUG_FT2_KG_M2, SLUG_KG, body_to_structural

__all__ = [
    "AXES",
    "CHANNELS",
    "CHANNEL_CMD_PROPS",
    "CHANNEL_POS_PROPS",
    "CHANNEL_SAS_PROPS",
    "COEFFICIENT_PROPS",
    "DAMPING_DERIVATIVES",
    "DEFAULT_GRID",
    "DRAG_CANCEL_FORCE_PROP",
    "FT_M",
    "GLIDE_ALPHA_DEG",
    "GLIDE_LOW_ALPHA_DEG",
    "GLIDE_SWITCH_ALTITUDE_M",
    "INIT_CONDITIONS",
    "INJECTED_FORCE_PROPS",
    "INJECTED_FORCE_X_PROP",
    "INJECTED_FORCE_Y_PROP",
    "INJECTED_FORCE_Z_PROP",
    "INJECTED_MOMENT_PROPS",
    "INJECTED_PITCH_MOMENT_PROP",
    "INJECTED_ROLL_MOMENT_PROP",
    "INJECTED_YAW_MOMENT_PROP",
    "LBF_N",
    "PITCH_SAS_OMEGA_RAD_S",
    "PITCH_SAS_PROPS",
    "PITCH_SAS_REFERENCE",
    "PITCH_SAS_ZETA",
    "SAS_DEFAULTS",
    "SAS_PROPS",
    "SAS_BETA_PROP",
    "SAS_ROLL_HOLD_ON_PROP",
    "SAS_SCHEDULE_FACTOR_PROP",
    "SAS_YAW_DAMPER_GAIN_PROP",
    "SAS_YAW_DAMPER_ON_PROP",
    "SCRIPT_BETA_LIMIT_DEG",
    "SCRIPT_INTEGRATORS",
    "SLUG_FT2_KG_M2",
    "SLUG_KG",
    "SWITCH_DAMPING_PROP",
    "SWITCH_SIDE_FORCE_PROP",
    "StaticAero",
    "aircraft_files",
    "aircraft_xml",
    "build_aircraft_files",
    "build_default_components",
    "check_components",
    "load_aircraft",
    "paper_name",
    "pitch_sas_gains",
    "pitch_trim_elevator",
    "script_texts",
    "static_coefficients",
    "surface_position_prop",
    "vertical_trim",
    "write_aircraft",
    "write_files",
    "write_scripts",
]

# unit conversions: the exact factors of hsv_jsbsim.units
_N_TO_LBF = 1.0 / LBF_N
_NM_TO_LBFFT = 1.0 / (LBF_N * FT_M)

# ---------------------------------------------------------------------------------------------
# property names (the interface to simulation.py, lateral.py and the scripts)
# ---------------------------------------------------------------------------------------------

#: Injected body-frame roll moment [N m] (positive right wing down), written each step.
INJECTED_ROLL_MOMENT_PROP = "hsv/injection/roll-moment-Nm"
#: Injected body-frame pitch moment [N m] (positive nose up).
INJECTED_PITCH_MOMENT_PROP = "hsv/injection/pitch-moment-Nm"
#: Injected body-frame yaw moment [N m] (positive nose right).
INJECTED_YAW_MOMENT_PROP = "hsv/injection/yaw-moment-Nm"
#: Injected body-frame forces at the CG [N]: x forward, y right, z down.
INJECTED_FORCE_X_PROP = "hsv/injection/force-x-N"
INJECTED_FORCE_Y_PROP = "hsv/injection/force-y-N"
INJECTED_FORCE_Z_PROP = "hsv/injection/force-z-N"
#: The drag cancellation of the paper's assumptions: a forward body-x force [N] at the CG
#: (set it to the aerodynamic drag, ``-forces/fbx-aero-lbs`` converted to N).
DRAG_CANCEL_FORCE_PROP = INJECTED_FORCE_X_PROP
#: Moment properties by body axis name.
INJECTED_MOMENT_PROPS = {
    "roll": INJECTED_ROLL_MOMENT_PROP,
    "pitch": INJECTED_PITCH_MOMENT_PROP,
    "yaw": INJECTED_YAW_MOMENT_PROP,
}
#: Force properties by body axis.
INJECTED_FORCE_PROPS = {"x": INJECTED_FORCE_X_PROP, "y": INJECTED_FORCE_Y_PROP, "z": INJECTED_FORCE_Z_PROP}

#: Multiplier of every damping-derivative term (1 = on, 0 = the paper's "terms divided by V dropped").
SWITCH_DAMPING_PROP = "hsv/switch/damping"
#: Multiplier of every side-force (body Y) term, static and damping.
SWITCH_SIDE_FORCE_PROP = "hsv/switch/side-force"

#: SAS properties (writable at run time): on/off switches (0/1), the roll command and the gains.
SAS_PROPS = {
    "roll_hold_enabled": "hsv/sas/roll-hold-on",
    "roll_hold_phi_command_deg": "hsv/sas/roll-hold-phi-cmd-deg",
    "roll_hold_kphi_deg_per_deg": "hsv/sas/roll-hold-kphi-deg_deg",
    "roll_hold_kp_deg_per_deg_s": "hsv/sas/roll-hold-kp-deg_dps",
    "yaw_damper_enabled": "hsv/sas/yaw-damper-on",
    "yaw_damper_kr_deg_per_deg_s": "hsv/sas/yaw-damper-gain",
    "sideslip_feedback_enabled": "hsv/sas/sideslip-feedback-on",
    "sideslip_feedback_kbeta_deg_per_deg": "hsv/sas/sideslip-feedback-kbeta-deg_deg",
    "aileron_rudder_interconnect_enabled": "hsv/sas/ari-on",
    "aileron_rudder_interconnect_k_deg_per_deg": "hsv/sas/ari-k-deg_deg",
    "gain_schedule_qbar_ref_Pa": "hsv/sas/schedule-qbar-ref-Pa",
    "gain_schedule_max_factor": "hsv/sas/schedule-max-factor",
    "lqr_schedule_enabled": "hsv/sas/lqr-on",
    "pitch_schedule_enabled": "hsv/sas/pitch-schedule-on",
}
#: The scheduled laws (hsv_jsbsim.stability.schedule): log10 of qbar [log10 Pa] (the tables'
#: column variable), the gain factor qbar_ref / max(qbar, qbar_min) and each normalised gain
#: ``hsv/sas/lqr-g-<channel>-<state>`` (lateral) and ``hsv/sas/pitch-g-alpha|q`` (pitch).
SAS_LOG10_QBAR_PROP = "hsv/sas/log10-qbar-Pa"
SAS_LQR_SCALE_PROP = "hsv/sas/lqr-scale"
SAS_LQR_GAIN_PROPS = {
    (c, x): f"hsv/sas/lqr-g-{c}-{x}" for c in ("aileron", "rudder") for x in ("beta", "p", "r", "phi")
}
SAS_PITCH_GAIN_PROPS = {"alpha": "hsv/sas/pitch-g-alpha", "q": "hsv/sas/pitch-g-q"}
#: The gain-schedule factor the lateral loops use (read-only FCS output):
#: ``min(qbar_ref / qbar, max_factor)``, or 1 when ``gain_schedule_qbar_ref_Pa`` is 0.
SAS_SCHEDULE_FACTOR_PROP = "hsv/sas/schedule-factor"
#: The sideslip the sideslip feedback uses [rad] (FCS output): atan2(v, sqrt(u^2 + w^2)) of the
#: propagated body velocity, i.e. aero/beta-rad without wind but of the current time step.
SAS_BETA_PROP = "hsv/sas/beta-rad"
#: Pitch SAS (angle-of-attack hold on the elevator channel; not in the vehicle file): the default
#: vehicle is statically unstable in pitch (Cm_alpha > 0), so plain-JSBSim scripts need it.  Off by
#: default (simulation.py drives the elevator command itself).  Law, degrees::
#:
#:     elevator_sas = on * (kalpha (alpha - alpha_cmd) + kq sqrt(qbar_ref / qbar) q)
#:
#: with the gains of :func:`pitch_sas_gains` at ``qbar_ref``: the short-period roots keep their
#: damping ratio while their frequency scales with sqrt(qbar), as the instability's own rate does.
PITCH_SAS_PROPS = {
    "enabled": "hsv/sas/pitch-hold-on",
    "alpha_command_deg": "hsv/sas/pitch-hold-alpha-cmd-deg",
    "kalpha_deg_per_deg": "hsv/sas/pitch-hold-kalpha-deg_deg",
    "kq_deg_per_deg_s": "hsv/sas/pitch-hold-kq-deg_dps",
    "qbar_ref_Pa": "hsv/sas/pitch-hold-qbar-ref-Pa",
}
SAS_ROLL_HOLD_ON_PROP = SAS_PROPS["roll_hold_enabled"]
SAS_YAW_DAMPER_ON_PROP = SAS_PROPS["yaw_damper_enabled"]
#: The yaw damper's gain [deg of rudder per deg/s of yaw rate]; sweep it by writing this property.
SAS_YAW_DAMPER_GAIN_PROP = SAS_PROPS["yaw_damper_kr_deg_per_deg_s"]
#: Channel commands [deg] (inputs: pilot, script or trim) and positions after SAS and limits [deg].
CHANNEL_CMD_PROPS = {c: f"fcs/{c}-cmd-deg" for c in CHANNELS}
CHANNEL_SAS_PROPS = {
    "elevator": "fcs/elevator-sas-deg",
    "aileron": "fcs/aileron-sas-deg",
    "rudder": "fcs/rudder-sas-deg",
}
CHANNEL_POS_PROPS = {c: f"fcs/{c}-pos-deg" for c in CHANNELS}


def surface_position_prop(surface_name: str) -> str:
    """The property holding a control surface's deflection [deg]: ``fcs/<surface>-pos-deg``."""
    return f"fcs/{surface_name}-pos-deg"


#: JSBSim body axes and the static coefficient on each (:data:`hsv_jsbsim.names.BODY_COEFFICIENTS`).
AXES = dict(zip(("X", "Y", "Z", "ROLL", "PITCH", "YAW"), BODY_COEFFICIENTS, strict=True))
#: Static coefficient properties (body + all surfaces; no damping terms), e.g. ``hsv/aero/CX``.
COEFFICIENT_PROPS = {c: f"hsv/aero/{c}" for c in AXES.values()}
#: JSBSim's aerodynamic body rates and reference length of each rate index of
#: :data:`hsv_jsbsim.names.DAMPING_DERIVATIVES` (0: p b/2V, 1: q c/2V, 2: r b/2V).
_RATE_TERMS = (
    ("velocities/p-aero-rad_sec", "b"),
    ("velocities/q-aero-rad_sec", "c"),
    ("velocities/r-aero-rad_sec", "b"),
)
#: Damping derivatives per axis: (derivative, rate property, reference length b or c).
DAMPING_DERIVATIVES = {
    axis: tuple(
        (name, *_RATE_TERMS[i]) for name, (c, i) in sorted(NAMES_DAMPING.items(), key=lambda kv: kv[1][1]) if c == coef
    )
    for axis, coef in AXES.items()
}
_DAMPING_NAMES = tuple(d for terms in DAMPING_DERIVATIVES.values() for d, _, _ in terms)
_LOOKUP_MACH, _LOOKUP_ALPHA, _LOOKUP_BETA = "velocities/mach", "aero/alpha-deg", "aero/beta-deg"
_REF_LENGTH_PROP = {"b": "aero/bi2vel", "c": "aero/ci2vel"}  # b/(2V), c/(2V) [s]
_MOMENT_LENGTH_PROP = {"ROLL": "metrics/bw-ft", "PITCH": "metrics/cbarw-ft", "YAW": "metrics/bw-ft"}

#: Initialisation files written beside the aircraft: name -> (altitude [m], Mach, alpha [deg]).
#: alpha is the flight condition's initial angle of attack (0: the paper's cases are at alpha 0).
INIT_CONDITIONS = {
    "init_20km_mach10": (20000.0, 10.0, 0.0),
    "init_50km_mach10": (50000.0, 10.0, 0.0),
}

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")


def paper_name(name: str) -> str:
    """Name of the paper-assumptions variant (Ixz = 0) of aircraft ``name``."""
    return f"{name}_paper"


# ---------------------------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------------------------


def _check_name(what: str, name: str) -> str:
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise InputError(f"{what} {name!r} cannot be a JSBSim property/file name (letters, digits, '_', '-', '.')")
    return name


# ---------------------------------------------------------------------------------------------
# XML sections
# ---------------------------------------------------------------------------------------------


def _metrics(vehicle, cg_s) -> str:
    s_ft2 = vehicle.s_ref_m2 / FT_M**2
    return "\n".join(
        [
            "  <metrics>",
            f"    <!-- S_ref = {fmt(vehicle.s_ref_m2)} m^2, written in ft^2 with the exact factor -->",
            elem("wingarea", s_ft2, 4, unit="FT2"),
            elem("wingspan", vehicle.b_ref_m, 4, unit="M"),
            elem("chord", vehicle.c_ref_m, 4, unit="M"),
            "    <!-- moments of the aero database are about the CG: AERORP = CG -->",
            location("AERORP", cg_s, "M", 4),
            location("EYEPOINT", cg_s, "M", 4),
            location("VRP", cg_s, "M", 4),
            "  </metrics>",
        ]
    )


def _mass_balance(mp, cg_s, ixz_zero: bool) -> str:
    inertia = np.asarray(mp.inertia, dtype=float)
    to_slug_ft2 = 1.0 / SLUG_FT2_KG_M2
    ixx, iyy, izz = inertia[0, 0], inertia[1, 1], inertia[2, 2]
    # Products +int(ab dm) = -(tensor off-diagonal); the frame flip x,z -> -x,-z keeps ixz, flips ixy, iyz.
    ixz = 0.0 if ixz_zero else -inertia[0, 2]
    ixy_struct = inertia[0, 1]  # -(-int xy dm) with x -> -x
    iyz_struct = inertia[1, 2]
    lines = [
        '  <mass_balance negated_crossproduct_inertia="false">',
        "    <!-- body axes, kg m^2: "
        f"Ixx={fmt(ixx)} Iyy={fmt(iyy)} Izz={fmt(izz)} Ixz=+int(xz dm)={fmt(-inertia[0, 2])}"
        f"{' (set to 0: paper assumption)' if ixz_zero else ''};"
        " written in slug ft^2 with the exact factor -->",
        elem("ixx", ixx * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("iyy", iyy * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("izz", izz * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("ixy", ixy_struct * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("ixz", ixz * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("iyz", iyz_struct * to_slug_ft2, 4, unit="SLUG*FT2"),
        elem("emptywt", mp.mass, 4, unit="KG"),
        location("CG", cg_s, "M", 4),
        "  </mass_balance>",
    ]
    return "\n".join(lines)


def _ground_reactions(vehicle, mass_kg) -> str:
    v = np.asarray(vehicle.vertices_m, dtype=float)
    nose = v[np.argmax(v[:, 0])]
    aft = v[v[:, 0] <= v[:, 0].min() + 1e-9 * max(1.0, np.ptp(v[:, 0]))]
    # The two aft corners farthest left and right (the lowest points if several).
    left = aft[np.lexsort((-aft[:, 2], aft[:, 1]))][0]
    right = aft[np.lexsort((-aft[:, 2], -aft[:, 1]))][0]
    weight_n = mass_kg * G0_M_S2
    spring = 20.0 * weight_n  # N/m: 5 cm static compression shared by the contacts
    damping = 2.0 * math.sqrt(spring * mass_kg)  # critical damping of the whole mass on one contact
    lines = [
        "  <ground_reactions>",
        "    <!-- structure contacts at the body's nose and aft corners; never touch in flight -->",
    ]
    for name, p in (("NOSE", nose), ("AFT_LEFT", left), ("AFT_RIGHT", right)):
        lines += [
            f'    <contact type="STRUCTURE" name="{name}">',
            location(None, body_to_structural(p), "M", 6),
            elem("static_friction", 0.8, 6),
            elem("dynamic_friction", 0.5, 6),
            elem("spring_coeff", spring, 6, unit="N/M"),
            elem("damping_coeff", damping, 6, unit="N/M/SEC"),
            "    </contact>",
        ]
    lines.append("  </ground_reactions>")
    return "\n".join(lines)


def _fcs_function(name: str, expr: str, indent: int, clip=None) -> str:
    pad = " " * indent
    out = [f'{pad}<fcs_function name="{name}">', f"{pad}  <function>{expr}</function>"]
    if clip is not None:
        out.append(f"{pad}  <clipto><min>{fmt(clip[0])}</min><max>{fmt(clip[1])}</max></clipto>")
    out.append(f"{pad}</fcs_function>")
    return "\n".join(out)


def _p(name: str) -> str:
    return f"<property>{name}</property>"


def _v(value) -> str:
    return f"<value>{fmt(value)}</value>"


def _flight_control(
    vehicle, sas: dict[str, float], pitch: dict[str, float], schedule=None, compact: bool = True
) -> str:
    L = ['  <flight_control name="hsv_fcs">']
    L.append("    <!-- switches and injection inputs (declared here so that the aerodynamics and")
    L.append("         external reactions can read them); all SI, all writable at run time -->")
    for prop in (SWITCH_DAMPING_PROP, SWITCH_SIDE_FORCE_PROP):
        L.append(elem("property", prop, 4, value="1"))
    for prop in (*INJECTED_MOMENT_PROPS.values(), *INJECTED_FORCE_PROPS.values()):
        L.append(elem("property", prop, 4, value="0"))
    for c in CHANNELS:
        L.append(elem("property", CHANNEL_CMD_PROPS[c], 4, value="0"))
    L.append("    <!-- lateral SAS (gains from the vehicle file's [sas] table) -->")
    for key, prop in SAS_PROPS.items():
        L.append(elem("property", prop, 4, value=fmt(sas[key])))
    L.append("    <!-- pitch SAS (off by default; gains designed at the 20 km, Mach 10 trim) -->")
    for key, prop in PITCH_SAS_PROPS.items():
        L.append(elem("property", prop, 4, value=fmt(pitch[key])))

    r2d = _v(DEG_PER_RAD)
    S = SAS_PROPS
    L.append('    <channel name="lateral_sas">')
    qbar_pa = "<product>" + _p("aero/qbar-psf") + _v(LBF_N / FT_M**2) + "</product>"
    sched_expr = (
        "<ifthen><gt>"
        + _p(S["gain_schedule_qbar_ref_Pa"])
        + _v(0.0)
        + "</gt>"
        + "<min><quotient>"
        + _p(S["gain_schedule_qbar_ref_Pa"])
        + "<max>"
        + qbar_pa
        + _v(1e-6)
        + "</max></quotient>"
        + _p(S["gain_schedule_max_factor"])
        + "</min>"
        + _v(1.0)
        + "</ifthen>"
    )
    L.append("      <!-- gain schedule of the lateral loops: min(qbar_ref / qbar, max_factor), 1 if qbar_ref = 0 -->")
    L.append(_fcs_function(SAS_SCHEDULE_FACTOR_PROP, sched_expr, 6))
    beta_expr = (
        "<atan2>"
        + _p("velocities/v-fps")
        + "<pow><sum>"
        + "<pow>"
        + _p("velocities/u-fps")
        + _v(2.0)
        + "</pow>"
        + "<pow>"
        + _p("velocities/w-fps")
        + _v(2.0)
        + "</pow>"
        + "</sum>"
        + _v(0.5)
        + "</pow></atan2>"
    )
    L.append(
        "      <!-- sideslip of the propagated state, atan2(v, sqrt(u^2 + w^2)) [rad] (no wind: = aero/beta-rad, which"
    )
    L.append("           FGAuxiliary computes after the FCS and would reach the loop one time step late) -->")
    L.append(_fcs_function(SAS_BETA_PROP, beta_expr, 6))
    roll_expr = (
        "<product>"
        + _p(S["roll_hold_enabled"])
        + _p(SAS_SCHEDULE_FACTOR_PROP)
        + "<difference>"
        + "<product>"
        + _p(S["roll_hold_kphi_deg_per_deg"])
        + "<difference>"
        + _p(S["roll_hold_phi_command_deg"])
        + "<product>"
        + _p("attitude/phi-rad")
        + r2d
        + "</product>"
        + "</difference></product>"
        + "<product>"
        + _p(S["roll_hold_kp_deg_per_deg_s"])
        + _p("velocities/p-rad_sec")
        + r2d
        + "</product>"
        + "</difference></product>"
    )
    lqr_terms = {"aileron": "", "rudder": ""}
    if schedule is not None:
        L.extend(_schedule_functions(schedule, 6, compact))
        state_expr = {
            "beta": "<product>" + _p(SAS_BETA_PROP) + r2d + "</product>",
            "p": "<product>" + _p("velocities/p-rad_sec") + r2d + "</product>",
            "r": "<product>" + _p("velocities/r-rad_sec") + r2d + "</product>",
            "phi": "<difference><product>" + _p("attitude/phi-rad") + r2d + "</product>"
            + _p(S["roll_hold_phi_command_deg"]) + "</difference>",
        }  # fmt: skip
        for c in lqr_terms:
            fb = "".join(
                "<product>" + _p(SAS_LQR_GAIN_PROPS[(c, x)]) + state_expr[x] + "</product>" for x in state_expr
            )
            lqr_terms[c] = (
                "<product>" + _v(-1.0) + _p(S["lqr_schedule_enabled"]) + _p(SAS_LQR_SCALE_PROP)
                + "<sum>" + fb + "</sum></product>"
            )  # fmt: skip
        roll_expr = "<sum>" + roll_expr + lqr_terms["aileron"] + "</sum>"
        L.append("      <!-- aileron SAS, degrees: roll-attitude hold on * sched * (kphi (phi_cmd - phi) - kp p)")
        L.append("           - lqr_on * s * (G_beta beta + G_p p + G_r r + G_phi (phi - phi_cmd)) (scheduled LQR) -->")
    else:
        L.append("      <!-- roll-attitude hold: on * sched * (kphi (phi_cmd - phi) - kp p), degrees -->")
    L.append(_fcs_function(CHANNEL_SAS_PROPS["aileron"], roll_expr, 6))
    yaw_expr = (
        "<sum>"
        + "<product>"
        + _p(S["yaw_damper_enabled"])
        + _p(SAS_SCHEDULE_FACTOR_PROP)
        + _p(S["yaw_damper_kr_deg_per_deg_s"])
        + _p("velocities/r-rad_sec")
        + r2d
        + "</product>"
        + "<product>"
        + _v(-1.0)
        + _p(S["sideslip_feedback_enabled"])
        + _p(SAS_SCHEDULE_FACTOR_PROP)
        + _p(S["sideslip_feedback_kbeta_deg_per_deg"])
        + _p(SAS_BETA_PROP)
        + r2d
        + "</product>"
        + "<product>"
        + _p(S["aileron_rudder_interconnect_enabled"])
        + _p(S["aileron_rudder_interconnect_k_deg_per_deg"])
        + "<sum>"
        + _p(CHANNEL_CMD_PROPS["aileron"])
        + _p(CHANNEL_SAS_PROPS["aileron"])
        + "</sum></product>"
        + lqr_terms["rudder"]
        + "</sum>"
    )
    L.append(
        "      <!-- rudder SAS, degrees: yaw damper on * sched * kr r, sideslip feedback - on * sched * kbeta beta,"
    )
    L.append(
        "           aileron-rudder interconnect on * k_ari * (aileron command + aileron SAS)"
        + (
            " - lqr_on * s * (G_beta beta + G_p p + G_r r + G_phi (phi - phi_cmd)) -->"
            if schedule is not None
            else " -->"
        )
    )
    L.append(_fcs_function(CHANNEL_SAS_PROPS["rudder"], yaw_expr, 6))
    L.append("    </channel>")
    P = PITCH_SAS_PROPS
    pitch_expr = (
        "<product>"
        + _p(P["enabled"])
        + "<sum>"
        + "<product>"
        + _p(P["kalpha_deg_per_deg"])
        + "<difference>"
        + "<product>"
        + _p("aero/alpha-rad")
        + r2d
        + "</product>"
        + _p(P["alpha_command_deg"])
        + "</difference></product>"
        + "<product>"
        + _p(P["kq_deg_per_deg_s"])
        + _p("velocities/q-rad_sec")
        + r2d
        + "<pow><quotient>"
        + _p(P["qbar_ref_Pa"])
        + "<max><product>"
        + _p("aero/qbar-psf")
        + _v(LBF_N / FT_M**2)
        + "</product>"
        + _v(1.0)
        + "</max>"
        + "</quotient>"
        + _v(0.5)
        + "</pow></product>"
        + (
            "<product>"
            + _p(SAS_PROPS["pitch_schedule_enabled"])
            + _p(SAS_LQR_SCALE_PROP)
            + "<sum>"
            + "<product>"
            + _p(SAS_PITCH_GAIN_PROPS["alpha"])
            + "<difference><product>"
            + _p("aero/alpha-rad")
            + r2d
            + "</product>"
            + _p(P["alpha_command_deg"])
            + "</difference></product>"
            + "<product>"
            + _p(SAS_PITCH_GAIN_PROPS["q"])
            + _p("velocities/q-rad_sec")
            + r2d
            + "</product>"
            + "</sum></product>"
            if schedule is not None
            else ""
        )
        + "</sum></product>"
    )
    L.append('    <channel name="pitch_sas">')
    L.append(
        "      <!-- alpha hold: on * (kalpha (alpha - alpha_cmd) + kq sqrt(qbar_ref / qbar) q"
        + (
            " + sched_on * s * (G_alpha (alpha - alpha_cmd) + G_q q)), degrees -->"
            if schedule is not None
            else "), degrees -->"
        )
    )
    L.append(_fcs_function(CHANNEL_SAS_PROPS["elevator"], pitch_expr, 6))
    L.append("    </channel>")

    L.append('    <channel name="channels">')
    for c in CHANNELS:
        lim = channel_limits(vehicle, c)
        terms = _p(CHANNEL_CMD_PROPS[c]) + (_p(CHANNEL_SAS_PROPS[c]) if c in CHANNEL_SAS_PROPS else "")
        expr = f"<sum>{terms}{_v(0.0)}</sum>"
        L.append(f"      <!-- {c}: command + SAS, limited to what its surfaces allow -->")
        L.append(_fcs_function(CHANNEL_POS_PROPS[c], expr, 6, clip=lim))
    L.append("    </channel>")

    L.append('    <channel name="surfaces">')
    for s in vehicle.control_surfaces:
        terms = "".join(
            f"<product>{_v(g)}{_p(CHANNEL_POS_PROPS[c])}</product>"
            for c, g in sorted(s.channels.items(), key=lambda kv: CHANNELS.index(kv[0]))
            if float(g) != 0.0
        )
        mix = " + ".join(f"{fmt(g)} {c}" for c, g in s.channels.items() if float(g) != 0.0) or "0"
        L.append(
            f"      <!-- {s.name} = {mix}, within "
            f"[{fmt(s.deflection_limits_deg[0])}, {fmt(s.deflection_limits_deg[1])}] deg -->"
        )
        L.append(
            _fcs_function(
                surface_position_prop(s.name), f"<sum>{terms}{_v(0.0)}</sum>", 6, clip=s.deflection_limits_deg
            )
        )
    L.append("    </channel>")
    L.append("  </flight_control>")
    return "\n".join(L)


def _schedule_functions(schedule, indent: int, compact: bool = True) -> list[str]:
    """FCS functions of the scheduled laws (:mod:`hsv_jsbsim.stability.schedule`): log10 qbar,
    the gain factor s = qbar_ref / max(qbar, qbar_min) and one table over (Mach, log10 qbar) per
    normalised gain (bilinear, ends held: the same interpolation as
    :func:`hsv_jsbsim.stability.schedule.scheduled_gains`)."""
    pad = " " * indent
    qbar_pa = "<product>" + _p("aero/qbar-psf") + _v(LBF_N / FT_M**2) + "</product>"
    lq = np.asarray(schedule["log10_qbar"].values, dtype=float)
    ms = np.asarray(schedule["mach"].values, dtype=float)
    qmin = 10.0 ** float(lq[0])
    out = [
        f"{pad}<!-- scheduled SAS ({schedule.attrs.get('method', '')}); designed by hsv_jsbsim.stability.schedule -->"
    ]
    out.append(_fcs_function(SAS_LOG10_QBAR_PROP, "<log10><max>" + qbar_pa + _v(qmin) + "</max></log10>", indent))
    scale = "<quotient>" + _v(float(schedule.attrs["qbar_ref_Pa"])) + "<max>" + qbar_pa + _v(qmin) + "</max></quotient>"
    out.append(_fcs_function(SAS_LQR_SCALE_PROP, scale, indent))
    look = ("velocities/mach", SAS_LOG10_QBAR_PROP)
    tables = {prop: schedule["gain_lateral_normalised"].sel(channel=c, state=x).values
              for (c, x), prop in SAS_LQR_GAIN_PROPS.items()}  # fmt: skip
    tables[SAS_PITCH_GAIN_PROPS["alpha"]] = schedule["gain_pitch_alpha_normalised"].values
    tables[SAS_PITCH_GAIN_PROPS["q"]] = schedule["gain_pitch_q_normalised"].values
    for prop, data in tables.items():
        out.append(f'{pad}<fcs_function name="{prop}">')
        out.append(f"{pad}  <function>")
        out.append(table(look, (ms, lq), np.asarray(data, dtype=float), indent + 4, compact))
        out.append(f"{pad}  </function>")
        out.append(f"{pad}</fcs_function>")
    return out


def _aerodynamics(vehicle, axes, body, surfaces, damping, compact: bool = True) -> str:
    L = ["  <aerodynamics>"]
    L.append("    <!-- static coefficients (body axes, JSBSim signs, moments about the CG):")
    L.append(
        "         body table over (Mach, alpha, beta) + each surface's table over (Mach, alpha, beta,"
        " own deflection) -->"
    )
    bp3 = (axes["mach"], axes["alpha"], axes["beta"])
    look3 = (_LOOKUP_MACH, _LOOKUP_ALPHA, _LOOKUP_BETA)
    for c in AXES.values():
        L.append(
            table_function(
                f"hsv/aero/{c}-body", look3, bp3, body[c], 4, description=f"{c} of the closed body", compact=compact
            )
        )
        for s in vehicle.control_surfaces:
            L.append(
                table_function(
                    f"hsv/aero/{c}-{s.name}",
                    (*look3, surface_position_prop(s.name)),
                    (*bp3, axes["deflection"]),
                    surfaces[s.name][c],
                    4,
                    description=f"{c} of control surface {s.name} alone at its own deflection",
                    compact=compact,
                )
            )
        terms = _p(f"hsv/aero/{c}-body") + "".join(_p(f"hsv/aero/{c}-{s.name}") for s in vehicle.control_surfaces)
        L.append(f'    <function name="{COEFFICIENT_PROPS[c]}">')
        L.append(f"      <description>static {c}: body + surfaces</description>")
        L.append(f"      <sum>{terms}{_v(0.0)}</sum>")
        L.append("    </function>")
    L.append("    <!-- damping derivatives over (Mach, alpha, beta), per radian of p b/2V, q c/2V, r b/2V -->")
    for d in _DAMPING_NAMES:
        L.append(table_function(f"hsv/aero/{d}", look3, bp3, damping[d], 4, compact=compact))

    qs = _p("aero/qbar-psf") + _p("metrics/Sw-sqft")
    for axis, c in AXES.items():
        L.append(f'    <axis name="{axis}">')
        length = _p(_MOMENT_LENGTH_PROP[axis]) if axis in _MOMENT_LENGTH_PROP else ""
        unit = "lbs ft" if length else "lbs"
        side = _p(SWITCH_SIDE_FORCE_PROP) if axis == "Y" else ""
        L.append(f'      <function name="hsv/aero/force/{axis}-static">')
        L.append(
            f"        <description>qbar S{' ' + ('b' if axis != 'PITCH' else 'c') if length else ''} {c} "
            f"[{unit}]</description>"
        )
        L.append(f"        <product>{qs}{length}{side}{_p(COEFFICIENT_PROPS[c])}</product>")
        L.append("      </function>")
        for d, rate, ref in DAMPING_DERIVATIVES[axis]:
            L.append(f'      <function name="hsv/aero/force/{axis}-{d}">')
            L.append(
                f"        <description>qbar S{' ' + ('b' if axis != 'PITCH' else 'c') if length else ''} {d} x "
                f"{'p' if 'p-aero' in rate else 'q' if 'q-aero' in rate else 'r'} {ref}/2V [{unit}]</description>"
            )
            L.append(
                f"        <product>{qs}{length}{side}{_p(SWITCH_DAMPING_PROP)}{_p('hsv/aero/' + d)}"
                f"{_p(rate)}{_p(_REF_LENGTH_PROP[ref])}</product>"
            )
            L.append("      </function>")
        L.append("    </axis>")
    L.append("  </aerodynamics>")
    return "\n".join(L)


def _external_reactions(cg_s) -> str:
    L = [
        "  <external_reactions>",
        "    <!-- body-frame moments and forces at the CG; magnitudes in SI from the hsv/injection properties -->",
    ]
    for axis, (prop, d) in {
        "roll": (INJECTED_ROLL_MOMENT_PROP, (1, 0, 0)),
        "pitch": (INJECTED_PITCH_MOMENT_PROP, (0, 1, 0)),
        "yaw": (INJECTED_YAW_MOMENT_PROP, (0, 0, 1)),
    }.items():
        L += [
            f'    <moment name="hsv-{axis}-moment" frame="BODY">',
            f"      <function><product>{_p(prop)}{_v(_NM_TO_LBFFT)}</product></function>",
            f"      <direction><x>{d[0]}</x><y>{d[1]}</y><z>{d[2]}</z></direction>",
            "    </moment>",
        ]
    for axis, prop in INJECTED_FORCE_PROPS.items():
        d = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[axis]
        L += [
            f'    <force name="hsv-force-{axis}" frame="BODY">',
            f"      <function><product>{_p(prop)}{_v(_N_TO_LBF)}</product></function>",
            location(None, cg_s, "M", 6),
            f"      <direction><x>{d[0]}</x><y>{d[1]}</y><z>{d[2]}</z></direction>",
            "    </force>",
        ]
    L.append("  </external_reactions>")
    return "\n".join(L)


def aircraft_xml(
    vehicle, components, *, ixz_zero: bool = False, name: str | None = None, compact_tables: bool = True
) -> str:
    """The text of the JSBSim aircraft file for ``vehicle`` and its component database.

    ``ixz_zero`` writes Ixz = 0 (the paper's assumption (2)); ``name`` defaults to the vehicle's
    name (``<name>_paper`` with ``ixz_zero``).  ``compact_tables``: the tables' numbers and data
    lines as :func:`hsv_jsbsim.io.jsbsim_xml.table` writes them by default (the same doubles as
    ``compact_tables=False``, the indented layout of earlier versions, in about 12 % less text;
    ``docs/jsbsim_aircraft.md``).  See the module docstring for the content.
    """
    name = _check_name("aircraft name", name or (paper_name(vehicle.name) if ixz_zero else vehicle.name))
    for s in vehicle.control_surfaces:
        _check_name("control surface name", s.name)
    axes, body, surfaces, damping = check_components(vehicle, components)
    sas = sas_values(vehicle)
    pitch = _default_pitch_sas(vehicle, components)
    scheduled = bool(sas["lqr_schedule_enabled"]) or bool(sas["pitch_schedule_enabled"])
    schedule = schedule_for(vehicle) if scheduled else None  # designed on the vehicle's default tables
    mp = vehicle.mass_properties()
    cg_s = body_to_structural(mp.cg)
    grid = (
        f"Mach {', '.join(fmt(x) for x in axes['mach'])}; alpha {', '.join(fmt(x) for x in axes['alpha'])} deg; "
        f"beta {', '.join(fmt(x) for x in axes['beta'])} deg; "
        f"deflection {', '.join(fmt(x) for x in axes['deflection'])} deg"
    )
    alt = components.attrs.get("altitude_m")
    header = [
        '<?xml version="1.0"?>',
        f'<fdm_config name="{name}" version="2.0" release="BETA">',
        "  <fileheader>",
        "    <author>hsv_jsbsim (generated by hsv_jsbsim.jsbsim.aircraft.write_aircraft; do not edit)</author>",
        f"    <description>{vehicle.name}{': Ixz = 0 variant for the paper assumptions' if ixz_zero else ''}. "
        f"Facet-flow aero database{' at altitude ' + fmt(float(alt)) + ' m' if alt is not None else ''}; "
        f"grid: {grid}</description>",
        f"    <version>hsv_jsbsim {__version__}</version>",
        '    <reference refID="WeiHuang" author="Wei, Huang" title="Lateral stability analysis of hypersonic'
        ' vehicle under pressure fluctuation by solving Mathieu differential equation" date=""/>',
        "  </fileheader>",
    ]
    parts = [
        *header,
        _metrics(vehicle, cg_s),
        _mass_balance(mp, cg_s, ixz_zero),
        _ground_reactions(vehicle, mp.mass),
        "  <propulsion/>",
        _flight_control(vehicle, sas, pitch, schedule, compact_tables),
        _aerodynamics(vehicle, axes, body, surfaces, damping, compact_tables),
        _external_reactions(cg_s),
        "</fdm_config>",
        "",
    ]
    return "\n".join(parts)


def _init_xml(altitude_m: float, mach: float, alpha_deg: float) -> str:
    """A JSBSim (version 1) initialisation file: position, then Mach, then alpha/beta (docs/jsbsim_facts.md)."""
    return "\n".join(
        [
            '<?xml version="1.0"?>',
            '<initialize name="hsv">',
            "  <!-- wings level, heading north at the equator, flight-path angle 0 -->",
            elem("latitude", 0.0, 2, unit="DEG"),
            elem("longitude", 0.0, 2, unit="DEG"),
            elem("altitude", altitude_m, 2, unit="M"),
            elem("mach", mach, 2),
            elem("alpha", alpha_deg, 2, unit="DEG"),
            elem("beta", 0.0, 2, unit="DEG"),
            elem("gamma", 0.0, 2, unit="DEG"),
            elem("phi", 0.0, 2, unit="DEG"),
            elem("psi", 0.0, 2, unit="DEG"),
            "</initialize>",
            "",
        ]
    )


def _write_if_changed(path: Path, text: str) -> None:
    if path.is_file() and path.read_text() == text:
        return
    atomic_write_text(path, text)


def aircraft_files(
    vehicle, components, *, ixz_zero: bool = False, name: str | None = None, compact_tables: bool = True
) -> dict[str, str]:
    """Every file of the aircraft, ``{path relative to the JSBSim root: text}``, nothing written.

    ``aircraft/<name>/<name>.xml`` (:func:`aircraft_xml`) and the initialisation files of
    :data:`INIT_CONDITIONS`, plus ``init_20km_mach10_trim.xml`` at the vertical-plane trim's
    angle of attack (:func:`vertical_trim`) when the vehicle can trim there.
    """
    name = name or (paper_name(vehicle.name) if ixz_zero else vehicle.name)
    text = aircraft_xml(vehicle, components, ixz_zero=ixz_zero, name=name, compact_tables=compact_tables)
    folder = f"aircraft/{name}"
    files = {f"{folder}/{name}.xml": text}
    for init_name, (alt, mach, alpha) in INIT_CONDITIONS.items():
        files[f"{folder}/{init_name}.xml"] = _init_xml(alt, mach, alpha)
    try:
        alpha_trim, _ = vertical_trim(vehicle, components, 20000.0, 10.0)
    except InputError:
        pass
    else:
        files[f"{folder}/init_20km_mach10_trim.xml"] = _init_xml(20000.0, 10.0, alpha_trim)
    return files


def write_files(files: dict[str, str], root_dir) -> list[Path]:
    """Write ``{relative path: text}`` under ``root_dir`` (atomically per file, unchanged files untouched)."""
    root = Path(root_dir)
    if root.exists() and not root.is_dir():
        raise InputError(f"root_dir {str(root)!r} is not a directory")
    paths = []
    for rel, text in files.items():
        path = root / rel
        make_output_dir(path.parent)
        _write_if_changed(path, text)
        paths.append(path)
    return paths


def write_aircraft(vehicle, aerodb=None, root_dir=".", *, ixz_zero: bool = False, name: str | None = None) -> Path:
    """Write ``root_dir/aircraft/<name>/<name>.xml`` and its initialisation files; return the XML path.

    Parameters
    ----------
    vehicle : hsv_jsbsim.vehicle.geometry.Vehicle
    aerodb : xarray.Dataset or None
        The component database of :func:`hsv_jsbsim.aero.database.build_components` for ``vehicle``;
        None builds it on :data:`DEFAULT_GRID`.
    root_dir : path
        JSBSim root: the aircraft goes in ``root_dir/aircraft/<name>/``.
    ixz_zero : bool
        Write Ixz = 0 (the paper's assumption (2)); the name then defaults to ``<vehicle>_paper``.
    name : str, optional
        Aircraft name (default the vehicle's).

    The initialisation files (:func:`aircraft_files`) are written beside it.  Nothing is
    written if the inputs are bad; files are replaced atomically.
    """
    if aerodb is None:
        aerodb = build_default_components(vehicle)
    files = aircraft_files(vehicle, aerodb, ixz_zero=ixz_zero, name=name)
    return write_files(files, root_dir)[0]


# ---------------------------------------------------------------------------------------------
# the default pitch SAS (designed on the aircraft's tables, hsv_jsbsim.stability.trim / .sas)
# ---------------------------------------------------------------------------------------------


def pitch_sas_gains(
    vehicle,
    components,
    altitude_m: float,
    mach: float,
    alpha_deg: float,
    elevator_deg: float,
    omega_rad_s: float = PITCH_SAS_OMEGA_RAD_S,
    zeta: float = PITCH_SAS_ZETA,
) -> tuple[float, float]:
    """Gains (k_alpha [deg/deg], k_q [deg per deg/s]) of the pitch SAS at one flight condition:
    the one design :func:`hsv_jsbsim.stability.sas.pitch_sas_gains` fed with the short-period
    derivatives of the aircraft's own tables (:func:`hsv_jsbsim.stability.trim.short_period_derivatives`).
    Raises InputError without pitch authority."""
    d = short_period_derivatives(vehicle, components, altitude_m, mach, alpha_deg, elevator_deg)
    if not abs(d["m_delta_per_s2_deg"]) > 0:
        raise InputError(
            f"the elevator of {vehicle.name!r} has no pitch authority at Mach {mach}, alpha {alpha_deg} deg"
        )
    return pitch_sas_gains_deg(
        d["z_alpha_per_s"], d["m_alpha_per_s2"], d["m_q_per_s"], d["m_delta_per_s2_deg"], omega_rad_s, zeta
    )


#: Reference condition of the aircraft's default pitch-SAS gains: 20 km, Mach 10.
PITCH_SAS_REFERENCE = (20000.0, 10.0)


def _default_pitch_sas(vehicle, components) -> dict[str, float]:
    """Default pitch-SAS settings: off, gains designed at the 20 km, Mach 10 trim (alpha 0 if none);
    zero gains when the vehicle flies the scheduled pitch gains (``pitch_schedule_enabled``)."""
    alt, mach = PITCH_SAS_REFERENCE
    values = {
        "enabled": 0.0,
        "alpha_command_deg": 0.0,
        "kalpha_deg_per_deg": 0.0,
        "kq_deg_per_deg_s": 0.0,
        "qbar_ref_Pa": float(dynamic_pressure_Pa(alt, mach)),
    }
    if channel_limits(vehicle, "elevator") is None or bool(sas_values(vehicle)["pitch_schedule_enabled"]):
        return values  # no elevator, or the scheduled pitch gains replace these (hsv_jsbsim.stability.schedule)
    try:
        alpha, elevator = vertical_trim(vehicle, components, alt, mach)
    except InputError:
        alpha, elevator = 0.0, 0.0
    try:
        k_a, k_q = pitch_sas_gains(vehicle, components, alt, mach, alpha, elevator)
    except InputError:
        return values
    values.update(alpha_command_deg=alpha, kalpha_deg_per_deg=k_a, kq_deg_per_deg_s=k_q)
    return values


# ---------------------------------------------------------------------------------------------
# example scripts
# ---------------------------------------------------------------------------------------------

#: Integrators the scripts select (JSBSim 1.3.3 enum eIntegrateType: 3 = Adams-Bashforth 2, the
#: value simulation.py uses too).  From the methods' characteristic polynomials: AB2 is stable on the
#: negative real axis down to -1/dt (AB3 -0.55/dt, AB4 -0.30/dt), which the stiff roll-hold pole
#: needs, and adds 4e-6 1/s of growth to a 1.8 Hz oscillation at 1 ms.  Explicit Euler, JSBSim's
#: default for the rotational rates, adds dt/(2 ln 10) log10/s (docs/jsbsim_facts.md).
SCRIPT_INTEGRATORS = {
    "simulation/integrator/rate/rotational": 3,
    "simulation/integrator/position/rotational": 3,
}
#: |beta| [deg] beyond which a script stops (the run has diverged).
SCRIPT_BETA_LIMIT_DEG = 30.0


class Ramp(NamedTuple):
    """A scripted ``<set>`` that ramps the property linearly to ``value`` over ``tc_s`` seconds
    (JSBSim's ``action="FG_RAMP"``); a plain number in an event's sets is a step (FG_STEP)."""

    value: float
    tc_s: float


class Function(NamedTuple):
    """A scripted ``<set>`` whose value is a JSBSim ``<function>`` (its inner XML, e.g.
    ``<product>...</product>``), evaluated once when the event fires."""

    xml: str


def _event(
    name: str,
    condition: str | list[str],
    sets: dict,
    indent: int = 4,
    logic: str | None = None,
    delay_s: float | None = None,
) -> str:
    """One script ``<event>``: ``sets`` maps a property to a value (a step) or a :class:`Ramp`;
    ``delay_s`` [s] delays the sets after the condition first holds (JSBSim's ``<delay>``)."""
    pad = " " * indent
    lines = [condition] if isinstance(condition, str) else list(condition)
    if len(lines) == 1:
        out = [f'{pad}<event name="{name}">', f"{pad}  <condition{attrs(logic=logic)}>{lines[0]}</condition>"]
    else:  # JSBSim reads one test per line
        out = [f'{pad}<event name="{name}">', f"{pad}  <condition{attrs(logic=logic)}>"]
        out += [f"{pad}    {c}" for c in lines]
        out.append(f"{pad}  </condition>")
    if delay_s is not None:
        if not (math.isfinite(float(delay_s)) and float(delay_s) >= 0.0):
            raise InputError(f"an event's delay must be a finite number of seconds >= 0, got {delay_s!r}")
        out.append(f"{pad}  <delay>{fmt(delay_s)}</delay>")
    for prop, value in sets.items():
        if isinstance(value, Ramp):
            if not (math.isfinite(float(value.tc_s)) and float(value.tc_s) > 0.0):
                raise InputError(f"a ramp's time tc_s must be positive, got {value.tc_s!r}")
            out.append(
                f'{pad}  <set name="{prop}" value="{fmt(value.value)}" action="FG_RAMP" tc="{fmt(value.tc_s)}"/>'
            )
        elif isinstance(value, Function):
            out += [f'{pad}  <set name="{prop}">', f"{pad}    <function>{value.xml}</function>", f"{pad}  </set>"]
        else:
            out.append(f'{pad}  <set name="{prop}" value="{fmt(value)}"/>')
    out.append(f"{pad}</event>")
    return "\n".join(out)


def _script_xml(
    aircraft: str,
    title: str,
    description: str,
    init: str,
    end_s: float,
    dt_s: float,
    start_sets: dict,
    events: list[str],
) -> str:
    L = [
        '<?xml version="1.0"?>',
        f'<runscript name="{title}">',
        f"  <description>{description} Generated by hsv_jsbsim.jsbsim.aircraft.write_scripts; runs in plain JSBSim"
        " (jsbsim.FGFDMExec(root).load_script(...)) and under `hsv run` with the p_rms hook.</description>",
        f'  <use aircraft="{aircraft}" initialize="{init}"/>',
        f'  <run start="0.0" end="{fmt(end_s)}" dt="{fmt(dt_s)}">',
        _event("integrators and controls", "simulation/sim-time-sec ge 0.0", {**SCRIPT_INTEGRATORS, **start_sets}),
        *events,
        _event(
            "diverged: |beta| over the limit",
            [f"aero/beta-deg ge {fmt(SCRIPT_BETA_LIMIT_DEG)}", f"aero/beta-deg le {fmt(-SCRIPT_BETA_LIMIT_DEG)}"],
            {"simulation/terminate": 1},
            logic="OR",
        ),
        "  </run>",
        "</runscript>",
        "",
    ]
    return "\n".join(L)


#: Rudder command [deg] of the scripts' yaw kick: the default vehicle's scheduled SAS answers
#: with about 1 deg of sideslip (the size of the mechanism map's saturation test) and no surface
#: at a stop; the decay then spans 5 decades above the steady lateral offset (~4e-6 deg) the
#: script's trim leaves, enough for a decaying verdict (a 0.2 deg kick left 4 decades and an
#: interval straddling 0).
YAW_KICK_DEG = 2.0
#: How long the rudder kick lasts [s].
YAW_KICK_LENGTH_S = 0.2
#: The trajectory scripts scale their kicks with the dynamic pressure:
#: rudder = YAW_KICK_DEG min(1, (qbar_ref / qbar)^YAW_KICK_QBAR_EXPONENT), qbar_ref that of the
#: glide's start (50 km, Mach 10).  The sideslip a fixed kick gives grows about as qbar^0.55 on the
#: default vehicle (0.09 deg at 50 km, 0.92 deg at 21 km) and as qbar on ``htv2_like_low_fins``,
#: which a fixed 2 deg kick departs at 24 km; scaled, the kicks stay near 0.1 deg (0.5 deg on
#: low fins) from 50 to 20 km with no surface at a stop.
YAW_KICK_QBAR_EXPONENT = 0.5
#: The trajectory scripts' repeated kicks: the first at this time [s], then every
#: :data:`KICK_INTERVAL_S`, up to :data:`KICKS_UNTIL_S` (the glide reaches 20 km at about 116 s).
#: At the default vehicle's k of about -0.9 log10/s a kick decays 5 decades in 5.5 s.
KICK_FIRST_S = 3.0
KICK_INTERVAL_S = 8.0
KICKS_UNTIL_S = 200.0
#: Angle of attack [deg] the glide script and the 50 km script hold.
GLIDE_ALPHA_DEG = 5.0
#: The glide holds :data:`GLIDE_ALPHA_DEG` (it skips between 25 and 45 km) until it first passes
#: this altitude [m], then descends at GLIDE_LOW_ALPHA_DEG.  The scripts fly the aircraft's own
#: lateral SAS (the vehicle file's [sas]: roll hold, aileron-rudder interconnect, sideslip
#: feedback and yaw damper with the 1/qbar schedule), which the lateral model finds stable over
#: the whole glide (slowest root below -3 1/s, Mach 6-12, 20-50 km, alpha 0-5 deg).
GLIDE_SWITCH_ALTITUDE_M = 30000.0
GLIDE_LOW_ALPHA_DEG = 2.0
#: The pull-up script: below this altitude [m] the alpha command ramps from
#: :data:`GLIDE_LOW_ALPHA_DEG` to :data:`PULLUP_ALPHA_DEG` over :data:`PULLUP_RAMP_S` (the elevator
#: command to the pitch trim there, at :data:`PULLUP_TRIM_MACH`); once the flight path turns up
#: (gamma >= 0) it ramps back; the script ends :data:`PULLUP_END_S` after the pull-up began.
PULLUP_ALTITUDE_M = 25000.0
PULLUP_ALPHA_DEG = 8.0
PULLUP_RAMP_S = 2.0
PULLUP_TRIM_MACH = 10.5
PULLUP_END_S = 30.0
#: The bank-reversal script: :data:`BANK_START_DELAY_S` after passing this altitude [m] (where the
#: glide's alpha command steps to :data:`GLIDE_LOW_ALPHA_DEG`; the delay lets that pitch transient
#: settle) the bank command ramps 0 -> +BANK over :data:`BANK_RAMP_S`, holds, then
#: :data:`BANK_HOLD_S` after the ramp's end reverses to -BANK over :data:`BANK_REVERSAL_S` (HTV-2's
#: first flight departed in such a manoeuvre), and holds; the script ends :data:`BANK_END_S` after
#: passing the altitude (or at 20 km).
BANK_ALTITUDE_M = 30000.0
BANK_START_DELAY_S = 3.0
BANK_DEG = 30.0
BANK_RAMP_S = 2.0
BANK_HOLD_S = 8.0
BANK_REVERSAL_S = 3.0
BANK_END_S = 30.0
#: A kick follows each manoeuvre ramp's end by this [s] (the forced motion of the ramp has decayed).
KICK_AFTER_RAMP_S = 3.0
#: The file-name suffix of a script with repeated yaw kicks; the same name without it is the
#: script's baseline (the same text minus the kicks, see :func:`kick_baseline_name`).
KICKS_SUFFIX = "_kicks"


def kick_events(
    times_s=None,
    *,
    trigger: str | None = None,
    delays_s=None,
    rudder_deg: float = YAW_KICK_DEG,
    length_s: float = YAW_KICK_LENGTH_S,
    label: str = "yaw kick",
    qbar_ref_Pa: float | None = None,
    qbar_exponent: float = YAW_KICK_QBAR_EXPONENT,
) -> list[str]:
    """The events of yaw kicks: the rudder command ``fcs/rudder-cmd-deg`` at ``rudder_deg`` [deg]
    for ``length_s`` [s], then back to 0.  Either at the simulation times ``times_s`` [s], or
    ``delays_s`` [s] after the condition ``trigger`` first holds (JSBSim ``<delay>``).  With
    ``qbar_ref_Pa`` [Pa] the command is ``rudder_deg min(1, (qbar_ref / qbar)^qbar_exponent)``
    at the kick's start (a JSBSim function of ``aero/qbar-psf``)."""
    if (times_s is None) == (trigger is None):
        raise InputError("kick_events needs either times_s or trigger with delays_s")
    if not (math.isfinite(float(length_s)) and float(length_s) > 0.0):
        raise InputError(f"kick length_s must be positive, got {length_s!r}")
    rud = CHANNEL_CMD_PROPS["rudder"]
    on: float | Function = float(rudder_deg)
    if qbar_ref_Pa is not None:
        if not (math.isfinite(float(qbar_ref_Pa)) and float(qbar_ref_Pa) > 0.0):
            raise InputError(f"kick qbar_ref_Pa must be positive, got {qbar_ref_Pa!r}")
        on = Function(
            f"<product><value>{fmt(rudder_deg)}</value><min><value>1.0</value><pow><quotient>"
            f"<value>{fmt(float(qbar_ref_Pa) / PSF_PA)}</value><property>aero/qbar-psf</property></quotient>"
            f"<value>{fmt(qbar_exponent)}</value></pow></min></product>"
        )
    out = []
    if times_s is not None:
        for t in times_s:
            t = float(t)
            out.append(_event(f"{label} at {fmt(t)} s", f"simulation/sim-time-sec ge {fmt(t)}", {rud: on}))
            out.append(
                _event(
                    f"{label} at {fmt(t)} s off",
                    f"simulation/sim-time-sec ge {fmt(round(t + float(length_s), 9))}",
                    {rud: 0.0},
                )
            )
        return out
    assert trigger is not None  # (checked above: exactly one of times_s and trigger)
    for d in delays_s if delays_s is not None else ():
        d = float(d)
        out.append(_event(f"{label} {fmt(d)} s after: {trigger}", trigger, {rud: on}, delay_s=d))
        out.append(
            _event(
                f"{label} {fmt(d)} s after: {trigger} off", trigger, {rud: 0.0}, delay_s=round(d + float(length_s), 9)
            )
        )
    return out


def kick_baseline_name(script_name: str) -> str | None:
    """The baseline of a kicked script (the same script without its kicks): the file name without
    :data:`KICKS_SUFFIX` (``<name>_glide_50km_to_20km_kicks.xml`` -> ``<name>_glide_50km_to_20km.xml``);
    None for a name without the suffix.  Accepts a bare name or a path (the folder is kept)."""
    p = Path(script_name)
    if not p.stem.endswith(KICKS_SUFFIX):
        return None
    return str(p.with_name(p.stem[: -len(KICKS_SUFFIX)] + p.suffix))


def glide_kick_times_s(until_s: float = KICKS_UNTIL_S) -> list[float]:
    """The kick times [s] of the kicked glide: :data:`KICK_FIRST_S`, then every :data:`KICK_INTERVAL_S`."""
    n = int(math.floor((float(until_s) - KICK_FIRST_S) / KICK_INTERVAL_S + 1e-9)) + 1
    return [KICK_FIRST_S + i * KICK_INTERVAL_S for i in range(max(n, 0))]


def script_texts(vehicle, components, name: str | None = None) -> dict[str, str]:
    """The example JSBSim scripts for aircraft ``name`` (default the vehicle's): file name -> text.

    All fly with the pitch SAS (the default vehicle is statically unstable in pitch), the
    elevator command at the pitch trim of the commanded alpha, and the aircraft's lateral SAS (the
    vehicle file's gains):

    * ``<name>_20km_mach10_yaw_kick.xml``: 20 km, Mach 10, trimmed in the vertical plane
      (:func:`vertical_trim`); a :data:`YAW_KICK_DEG` rudder kick from 1.0 to 1.2 s; 20 s at 0.5 ms.
    * ``<name>_50km_mach10_yaw_kick.xml``: the same kick at 50 km, Mach 10, alpha
      :data:`GLIDE_ALPHA_DEG` (no level trim exists there: lift cannot carry the weight and the
      vehicle sinks); 20 s at 1 ms.
    * ``<name>_glide_50km_to_20km.xml``: from 50 km, Mach 10, holding alpha
      :data:`GLIDE_ALPHA_DEG` down to :data:`GLIDE_SWITCH_ALTITUDE_M`, then
      :data:`GLIDE_LOW_ALPHA_DEG`: an unpowered descent that stops when the altitude passes 20 km
      (or at 600 s), at 1 ms.
    * ``<name>_glide_50km_to_20km_kicks.xml``: the glide with a yaw kick every
      :data:`KICK_INTERVAL_S` (:func:`glide_kick_times_s`).
    * ``<name>_pullup_25km.xml``: the glide, and below :data:`PULLUP_ALTITUDE_M` a pull-up to alpha
      :data:`PULLUP_ALPHA_DEG` (ramped), back to :data:`GLIDE_LOW_ALPHA_DEG` once the flight path
      turns up; ``_kicks``: kicks 0.1 s after the pull-up began and :data:`KICK_AFTER_RAMP_S` after
      its ramp ended.
    * ``<name>_bank_reversal_30km.xml``: the glide, and :data:`BANK_START_DELAY_S` after passing
      :data:`BANK_ALTITUDE_M` a bank to +:data:`BANK_DEG`, then a reversal to -:data:`BANK_DEG`; ``_kicks``: a kick
      :data:`KICK_AFTER_RAMP_S` after each ramp's end.

    Each ``*_kicks.xml`` is its baseline (:func:`kick_baseline_name`) plus the kick events: the
    two run the same flight until the first kick, so beta(kicks) - beta(baseline) is the kicks'
    free response.
    """
    name = name or vehicle.name
    alpha20, elev20 = vertical_trim(vehicle, components, 20000.0, 10.0)
    elev_glide = pitch_trim_elevator(vehicle, components, 10.0, GLIDE_ALPHA_DEG)
    elev_low = pitch_trim_elevator(vehicle, components, 10.0, GLIDE_LOW_ALPHA_DEG)
    elev_pull = pitch_trim_elevator(vehicle, components, PULLUP_TRIM_MACH, PULLUP_ALPHA_DEG)
    elev_back = pitch_trim_elevator(vehicle, components, PULLUP_TRIM_MACH, GLIDE_LOW_ALPHA_DEG)
    qref = float(dynamic_pressure_Pa(50000.0, 10.0))  # the kicks' reference: the glide's start
    P = PITCH_SAS_PROPS
    E = CHANNEL_CMD_PROPS["elevator"]
    PHI = SAS_PROPS["roll_hold_phi_command_deg"]

    def controls(case, alpha_cmd, elevator):
        # the lateral SAS is the aircraft's own (vehicle file); the scripts engage the pitch SAS
        return {P["enabled"]: 1.0, P["alpha_command_deg"]: alpha_cmd, E: elevator}

    kick = [
        _event("yaw kick on", "simulation/sim-time-sec ge 1.0", {CHANNEL_CMD_PROPS["rudder"]: YAW_KICK_DEG}),
        _event("yaw kick off", "simulation/sim-time-sec ge 1.2", {CHANNEL_CMD_PROPS["rudder"]: 0.0}),
    ]
    glide_desc = (
        f"From 50 km, Mach 10: the pitch SAS holds alpha {fmt(GLIDE_ALPHA_DEG)} deg (elevator command"
        f" {elev_glide:.4f} deg) down to {fmt(GLIDE_SWITCH_ALTITUDE_M)} m, then {fmt(GLIDE_LOW_ALPHA_DEG)} deg"
        f" (elevator command {elev_low:.4f} deg); lateral SAS on; an unpowered descent"
    )
    glide_switch = _event(
        f"below {fmt(GLIDE_SWITCH_ALTITUDE_M)} m: descend at alpha {fmt(GLIDE_LOW_ALPHA_DEG)} deg",
        f"position/h-sl-meters le {fmt(GLIDE_SWITCH_ALTITUDE_M)}",
        dict(controls("glide_below_30km", GLIDE_LOW_ALPHA_DEG, elev_low)),
    )
    kick_what = (
        f"a rudder command of {fmt(YAW_KICK_DEG)} min(1, (qbar_ref/qbar)^{fmt(YAW_KICK_QBAR_EXPONENT)}) deg,"
        f" qbar_ref = {qref:.1f} Pa, for {fmt(YAW_KICK_LENGTH_S)} s"
    )
    at_20km = _event("reached 20 km", "position/h-sl-meters le 20000.0", {"simulation/terminate": 1})

    def glide(kicks: bool) -> str:
        times = glide_kick_times_s()
        base = f"{name}_glide_50km_to_20km.xml"
        extra = kick_events(times, qbar_ref_Pa=qref) if kicks else []
        desc = glide_desc + " that stops when the altitude passes 20 km (or at 600 s)."
        if kicks:
            desc += (
                f" Yaw kicks ({kick_what}) every"
                f" {fmt(KICK_INTERVAL_S)} s from {fmt(KICK_FIRST_S)} s excite the lateral modes; the same script"
                f" without them is {base}."
            )
        return _script_xml(
            name,
            f"{name}: glide from 50 km to 20 km" + (" with yaw kicks" if kicks else ""),
            desc,
            "init_50km_mach10",
            600.0,
            0.001,
            controls("glide_50km_to_20km", GLIDE_ALPHA_DEG, elev_glide),
            [glide_switch, at_20km, *extra],
        )

    def pullup(kicks: bool) -> str:
        trig = f"position/h-sl-meters le {fmt(PULLUP_ALTITUDE_M)}"
        up = "flight-path/gamma-deg ge 0.0"
        events = [
            glide_switch,
            _event(
                f"below {fmt(PULLUP_ALTITUDE_M)} m: pull up to alpha {fmt(PULLUP_ALPHA_DEG)} deg",
                trig,
                {P["alpha_command_deg"]: Ramp(PULLUP_ALPHA_DEG, PULLUP_RAMP_S), E: Ramp(elev_pull, PULLUP_RAMP_S)},
            ),
            _event(
                f"flight path up: back to alpha {fmt(GLIDE_LOW_ALPHA_DEG)} deg",
                [trig, up],
                {P["alpha_command_deg"]: Ramp(GLIDE_LOW_ALPHA_DEG, PULLUP_RAMP_S), E: Ramp(elev_back, PULLUP_RAMP_S)},
                logic="AND",
            ),
            _event(
                f"{fmt(PULLUP_END_S)} s after the pull-up began: end",
                trig,
                {"simulation/terminate": 1},
                delay_s=PULLUP_END_S,
            ),
            at_20km,
        ]
        if kicks:
            # a <delay>ed event evaluates its values when its condition first holds, so the second
            # kick waits for the end of the ramp itself (the command at its target)
            events += kick_events(trigger=trig, delays_s=[0.1], qbar_ref_Pa=qref)
            events += kick_events(
                trigger=f"{P['alpha_command_deg']} ge {fmt(PULLUP_ALPHA_DEG)}",
                delays_s=[KICK_AFTER_RAMP_S],
                qbar_ref_Pa=qref,
            )
        base = f"{name}_pullup_25km.xml"
        desc = (
            glide_desc
            + f"; below {fmt(PULLUP_ALTITUDE_M)} m the alpha command ramps to {fmt(PULLUP_ALPHA_DEG)} deg over"
            f" {fmt(PULLUP_RAMP_S)} s (elevator command to {elev_pull:.4f} deg, the pitch trim at Mach"
            f" {fmt(PULLUP_TRIM_MACH)}) and, once the flight path turns up (gamma >= 0), back to"
            f" {fmt(GLIDE_LOW_ALPHA_DEG)} deg (elevator {elev_back:.4f} deg); the script ends {fmt(PULLUP_END_S)} s"
            " after the pull-up began (or at 20 km, or at 600 s)."
        )
        if kicks:
            desc += (
                f" Yaw kicks ({kick_what}) 0.1 s after"
                f" the pull-up began and {fmt(KICK_AFTER_RAMP_S)} s after its ramp ended; the same script"
                f" without them is {base}."
            )
        return _script_xml(
            name,
            f"{name}: pull-up at 25 km" + (" with yaw kicks" if kicks else ""),
            desc,
            "init_50km_mach10",
            600.0,
            0.001,
            controls("glide_50km_to_20km", GLIDE_ALPHA_DEG, elev_glide),
            events,
        )

    def bank_reversal(kicks: bool) -> str:
        trig = f"position/h-sl-meters le {fmt(BANK_ALTITUDE_M)}"
        # JSBSim takes a <delay>ed ramp's start value when the condition first holds, so the
        # reversal is keyed on the bank command at its target, not on the altitude
        banked = f"{PHI} ge {fmt(BANK_DEG)}"
        reversed_ = f"{PHI} le {fmt(-BANK_DEG)}"
        events = [
            glide_switch,
            _event(
                f"{fmt(BANK_START_DELAY_S)} s below {fmt(BANK_ALTITUDE_M)} m: bank to {fmt(BANK_DEG)} deg",
                trig,
                {PHI: Ramp(BANK_DEG, BANK_RAMP_S)},
                delay_s=BANK_START_DELAY_S,
            ),
            _event(
                f"{fmt(BANK_HOLD_S)} s after the bank: reverse to {fmt(-BANK_DEG)} deg",
                banked,
                {PHI: Ramp(-BANK_DEG, BANK_REVERSAL_S)},
                delay_s=BANK_HOLD_S,
            ),
            _event(
                f"{fmt(BANK_END_S)} s below {fmt(BANK_ALTITUDE_M)} m: end",
                trig,
                {"simulation/terminate": 1},
                delay_s=BANK_END_S,
            ),
            at_20km,
        ]
        if kicks:
            events += kick_events(trigger=banked, delays_s=[KICK_AFTER_RAMP_S], qbar_ref_Pa=qref)
            events += kick_events(trigger=reversed_, delays_s=[KICK_AFTER_RAMP_S], qbar_ref_Pa=qref)
        base = f"{name}_bank_reversal_30km.xml"
        desc = (
            glide_desc + f"; {fmt(BANK_START_DELAY_S)} s after passing {fmt(BANK_ALTITUDE_M)} m the bank command"
            f" (hsv/sas/roll-hold-phi-cmd-deg) ramps to {fmt(BANK_DEG)} deg over {fmt(BANK_RAMP_S)} s, holds"
            f" {fmt(BANK_HOLD_S)} s and reverses to {fmt(-BANK_DEG)} deg over {fmt(BANK_REVERSAL_S)} s; the script"
            f" ends {fmt(BANK_END_S)} s after passing {fmt(BANK_ALTITUDE_M)} m (or at 20 km, or at 600 s)."
        )
        if kicks:
            desc += (
                f" Yaw kicks ({kick_what})"
                f" {fmt(KICK_AFTER_RAMP_S)} s after each ramp ended; the same script without them is {base}."
            )
        return _script_xml(
            name,
            f"{name}: bank reversal at 30 km" + (" with yaw kicks" if kicks else ""),
            desc,
            "init_50km_mach10",
            600.0,
            0.001,
            controls("glide_50km_to_20km", GLIDE_ALPHA_DEG, elev_glide),
            events,
        )

    return {
        f"{name}_20km_mach10_yaw_kick.xml": _script_xml(
            name,
            f"{name}: 20 km Mach 10 yaw kick",
            f"20 km, Mach 10, trimmed (alpha {alpha20:.4f} deg, elevator {elev20:.4f} deg), pitch SAS,"
            f" lateral SAS on; a {fmt(YAW_KICK_DEG)} deg rudder kick from 1.0 s to 1.2 s excites the lateral modes.",
            "init_20km_mach10_trim",
            20.0,
            0.0005,
            controls("20km_mach10_yaw_kick", alpha20, elev20),
            kick,
        ),
        f"{name}_50km_mach10_yaw_kick.xml": _script_xml(
            name,
            f"{name}: 50 km Mach 10 yaw kick",
            f"50 km, Mach 10, alpha {fmt(GLIDE_ALPHA_DEG)} deg held by the pitch SAS (elevator command"
            f" {elev_glide:.4f} deg; lift cannot carry the weight there: the vehicle sinks), lateral SAS"
            f" on; a {fmt(YAW_KICK_DEG)} deg rudder kick from 1.0 s to 1.2 s.",
            "init_50km_mach10",
            20.0,
            0.001,
            controls("50km_mach10_yaw_kick", GLIDE_ALPHA_DEG, elev_glide),
            kick,
        ),
        f"{name}_glide_50km_to_20km.xml": glide(False),
        f"{name}_glide_50km_to_20km{KICKS_SUFFIX}.xml": glide(True),
        f"{name}_pullup_25km.xml": pullup(False),
        f"{name}_pullup_25km{KICKS_SUFFIX}.xml": pullup(True),
        f"{name}_bank_reversal_30km.xml": bank_reversal(False),
        f"{name}_bank_reversal_30km{KICKS_SUFFIX}.xml": bank_reversal(True),
    }


def write_scripts(vehicle, aerodb=None, root_dir=".", name: str | None = None) -> list[Path]:
    """Write :func:`script_texts` into ``root_dir/scripts/``; return the paths."""
    if aerodb is None:
        aerodb = build_default_components(vehicle)
    texts = script_texts(vehicle, aerodb, name=name)
    return write_files({f"scripts/{fname}": text for fname, text in texts.items()}, root_dir)


def build_aircraft_files(vehicle, aerodb=None, *, paper: bool = True, scripts: bool = True) -> dict[str, str]:
    """All files ``hsv build-aircraft`` writes, ``{path relative to the JSBSim root: text}``.

    The aircraft (:func:`aircraft_files`), with ``paper`` its Ixz = 0 variant ``<name>_paper``,
    and with ``scripts`` the example scripts (:func:`script_texts`), from one database
    (``aerodb`` or :func:`build_default_components`).  Everything is computed before anything is
    written, so a failure leaves no half-written set.
    """
    if aerodb is None:
        aerodb = build_default_components(vehicle)
    files = aircraft_files(vehicle, aerodb)
    if paper:
        files.update(aircraft_files(vehicle, aerodb, ixz_zero=True))
    if scripts:
        files.update({f"scripts/{k}": v for k, v in script_texts(vehicle, aerodb).items()})
    return files


def load_aircraft(root_dir, name: str, *, debug_level: int = 0):
    """A ``jsbsim.FGFDMExec`` with aircraft ``name`` loaded from ``root_dir/aircraft/<name>/``.

    Raises InputError if the folder or file is missing or JSBSim refuses the model
    (``load_model`` returns False rather than raising).
    """
    import jsbsim

    root = Path(root_dir)
    xml = root / "aircraft" / name / f"{name}.xml"
    if not root.is_dir():
        raise InputError(f"JSBSim root {str(root)!r} is not a directory")
    if not xml.is_file():
        raise InputError(f"no JSBSim aircraft {name!r}: {str(xml)!r} does not exist (run `hsv build-aircraft`)")
    if debug_level == 0:
        jsbsim.FGJSBBase().debug_lvl = 0  # JSBSim's start-up banner (a class-wide setting)
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_debug_level(debug_level)
    try:
        ok = fdm.load_model(name)
    except Exception as exc:  # noqa: BLE001 - JSBSim raises bare exceptions for some malformed XML
        raise InputError(f"JSBSim could not load aircraft {str(xml)!r}: {exc}") from None
    if not ok:
        raise InputError(f"JSBSim could not load aircraft {str(xml)!r} (load_model returned False)")
    return fdm
