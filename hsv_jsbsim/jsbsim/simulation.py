"""JSBSim runs of a vehicle with injected pressure-fluctuation moments.

:func:`simulate` flies the JSBSim aircraft of :mod:`hsv_jsbsim.jsbsim.aircraft` from a trimmed
straight-and-level condition with an initial sideslip and injects, every time step, the
fluctuation moments of :mod:`hsv_jsbsim.prms.signals` through the aircraft's external reactions;
:func:`run_script` does the same for a JSBSim script.  Both return a :class:`pandas.DataFrame`
time history (:data:`COLUMNS`) whose ``attrs`` hold the run's metadata, drift and growth rate.

How a run is set up (each step measured on this machine, see ``docs/jsbsim_facts.md``):

* **Integrators**: Adams-Bashforth 2 for the rotational rate and attitude
  (:func:`hsv_jsbsim.jsbsim.fdm.set_integrators`): JSBSim's default explicit Euler adds
  dt/(2 ln 10) log10/s of spurious growth; AB2's error on an undamped mode of angular frequency
  w is a growth of (w dt)^4 / (4 dt) 1/s (1e-6 1/s at 8 rad/s and dt = 1 ms) and it stays stable
  for real roots down to -1/dt (AB3 only to -0.55/dt), hence AB2.
* **Initial conditions** (:func:`hsv_jsbsim.jsbsim.fdm.set_initial_conditions`) in JSBSim's
  required order, wings level, heading east; the initial pitch rate is the rate -V/r at which
  the local horizontal turns (r = distance to the Earth's centre), so a trimmed vehicle follows
  the curved constant-altitude path instead of flying a tangent line out of it.
* **Trim** (``assumptions="full"``, :func:`hsv_jsbsim.jsbsim.trim.trim_full`): Newton iteration
  on (alpha, elevator command) that zeroes JSBSim's body-axis accelerations wdot and qdot at
  beta = 0: lift balances weight minus the centrifugal term at the initial altitude, the
  pitching moment is zero.  ``alpha_deg`` is the starting guess; the trimmed alpha is reported
  (``attrs["alpha_trim_deg"]``).  Mach is not held (drag decelerates the glider) unless
  ``hold_mach=True`` adds a constant forward force equal to the trim drag.  The altitude, Mach
  and alpha drift over the run are reported.
* **Pitch SAS** (``assumptions="full"``, ``pitch_hold=True``): the one design of
  :func:`hsv_jsbsim.stability.sas.pitch_sas_gains` with the short-period derivatives JSBSim's
  equations give at the trim (Z_alpha from wdot, M_alpha and M_delta from qdot, M_q from a
  difference in q), through the aircraft's FCS pitch hold when it has one.
* **The paper's assumptions** (``assumptions="paper"``, Wei & Huang's simplifications (1)-(4)):
  the Ixz = 0 variant of the aircraft (:func:`hsv_jsbsim.jsbsim.aircraft.paper_name`); damping
  derivatives and side force switched off (``SWITCH_DAMPING_PROP``, ``SWITCH_SIDE_FORCE_PROP``);
  the SAS off; and, every step, external reactions that remove what the paper's Eq. (4) drops:

  - the force: ``F_ext = T_lb G - F_aero`` cancels the aerodynamic force (drag and lift) and
    replaces it, with gravity, by the constant local-frame force ``G`` found at trim, so the
    centre of mass follows the trimmed constant-altitude, constant-speed path whatever the
    attitude (drag cancelled, Mach and altitude held; no gravity term g/V sin(phi) cos(theta)
    in beta'; the flight condition, hence a and b, stays constant);
  - the pitching moment is cancelled, so alpha stays at ``alpha_deg`` exactly (no trim by
    alpha: the vertical force balance is carried by ``F_ext``), with the elevator at 0 so the
    aerodynamics are those of ``fluctuation.mathieu_coefficients`` (zero deflections);
  - the rotational dynamics relative to the path frame (which turns at the constant rate
    ``w_path`` of the trimmed flight) are made exactly ``J w_rel' = M_aero + M_inj``:
    ``M_ext = w x (J w) - J (w_rel x w_path)`` with w the inertial body rate.  This drops the
    gyroscopic products of rates (the paper's linearisation) including those with the path's
    turn rate, which would otherwise act as a damping of 0.005 log10/s on this vehicle (its
    small Ix and large Cl_beta make p about 50 times r).

  - alpha held: the pitching moment also carries a stiff angle-of-attack hold
    (:data:`ALPHA_HOLD_OMEGA_RAD_S`), since rolling with sideslip turns the velocity into the
    body z axis;
  - roll (``paper_roll``): at alpha_0 = 0 the whole roll moment is cancelled (p = phi = 0, the
    paper's phi ~ 0), so JSBSim integrates beta' = -r, r' = (N_beta beta + N_inj)/Iz: exactly
    the Mathieu equation with a and b of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`;
    at alpha_0 != 0 the roll is free (p' = (L_beta beta + L_inj)/Ix) so that the kinematic
    beta' = p sin(alpha) - r cos(alpha) carries the paper's -alpha_0 L_beta/Ix term.

  Measured on this vehicle (20 km, Mach 10, 1 Hz): k = 0 within 1e-6 log10/s at scale 0 and
  the Mathieu k within 0.3 % inside the tongue.
* **The step loop** (:mod:`hsv_jsbsim.jsbsim.loop`) uses cached property nodes with pre-bound ``get_double_value`` /
  ``set_double_value`` methods and the precomputed modulation ``g[n]``
  (:func:`hsv_jsbsim.prms.signals.synthesise`) as a Python list; nothing is allocated per step but
  Python floats.  Every property the loop reads or writes is checked to exist before the run
  (JSBSim silently creates a property on write).  A moment written before ``fdm.run()`` acts over
  that step, computed from the state at its start (one step late, a k change below 3e-5).
* **Fluctuation coefficients**: N_betaf, L_betaf [N m/rad] of ``mathieu_coefficients`` at the
  current Mach, altitude and angle of attack, re-evaluated every ``update_interval_s``
  (default 1 s) of simulated time from a 3 x 3 x 3 (Mach, altitude, alpha) grid around the
  current condition, trilinearly interpolated (the grid is rebuilt when the vehicle leaves it;
  :class:`hsv_jsbsim.jsbsim.loop.CoefficientSchedule`).  With
  ``assumptions="paper"`` they stay at the initial condition (the paper's constant b).
* **Divergence**: the run stops cleanly when |beta| exceeds ``beta_limit_deg`` (every step),
  alpha departs from its initial value by more than ``alpha_limit_deg`` (every recorded row) or
  a recorded state turns non-finite; ``attrs["diverged"]`` and ``attrs["diverged_time_s"]`` say
  so, and the last row is the state that crossed the limit.

Units: SI and the column names' units; JSBSim's English units are converted with the exact
factors of :mod:`hsv_jsbsim.units`.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.aero.atmosphere import check_altitude
from hsv_jsbsim.aero.components import vehicle_key
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import RESOURCE_ROOT, atomic_write_text, make_output_dir
from hsv_jsbsim.io.jsonsafe import to_jsonable
from hsv_jsbsim.jsbsim.aircraft import (
    CHANNEL_CMD_PROPS,
    INJECTED_FORCE_PROPS,
    INJECTED_MOMENT_PROPS,
    PITCH_SAS_PROPS,
    SAS_PROPS,
    SAS_ROLL_HOLD_ON_PROP,
    SAS_YAW_DAMPER_ON_PROP,
    SWITCH_DAMPING_PROP,
    SWITCH_SIDE_FORCE_PROP,
    paper_name,
    surface_position_prop,
    write_aircraft,
)
from hsv_jsbsim.jsbsim.fdm import (  # noqa: F401  (re-exported: the FDM helpers' old home)
    ADAMS_BASHFORTH_2,
    INTEGRATOR_PROPS,
    FDMPool,
    arc_pitch_rate,
    load,
    nodes,
    reset_state,
    set_initial_conditions,
    set_integrators,
)
from hsv_jsbsim.jsbsim.history import (
    COLUMNS,
    RECORD,
    history,
    load_history,
    save_history,
)
from hsv_jsbsim.jsbsim.loop import PAPER_READ, CoefficientSchedule, run_loop
from hsv_jsbsim.jsbsim.trim import trim_full, trim_paper
from hsv_jsbsim.prms import levels as fl
from hsv_jsbsim.prms.signals import FluctuationSpec, synthesise
from hsv_jsbsim.stability.sas import PITCH_SAS_OMEGA_RAD_S, PITCH_SAS_ZETA, pitch_sas_gains  # noqa: F401
from hsv_jsbsim.units import DEG_PER_RAD, FT_M, PSF_PA, SLUG_FT2_KG_M2
from hsv_jsbsim.vehicle.geometry import Vehicle, available_vehicles, load_vehicle

__all__ = [
    "ASSUMPTIONS",
    "COLUMNS",
    "COMMAND_PROPERTIES",
    "AircraftRef",
    "FDMPool",
    "aircraft_envelope",
    "broadband_tau_s",
    "default_record_every",
    "load_history",
    "resolve_aircraft",
    "run_script",
    "save_history",
    "simulate",
]

ASSUMPTIONS = ("full", "paper")
DEFAULT_BETA_LIMIT_DEG = 30.0
#: A run also stops (diverged) when alpha departs from its initial value by more than this [deg]
#: (checked at every recorded row): the vehicle has lost its trim (tumbling).
DEFAULT_ALPHA_LIMIT_DEG = 30.0
#: The paper mode's angle-of-attack hold: a pitch moment -Iyy (w^2 (alpha - alpha0) + 2 zeta w
#: alphadot), w = min(this, 0.3/dt) [rad/s].  Rolling with sideslip turns the velocity into the
#: body z axis (alpha' = q - p tan(beta) ...); the hold pitches the body to keep alpha constant.
ALPHA_HOLD_OMEGA_RAD_S = 2.0 * math.pi * 40.0
ALPHA_HOLD_ZETA = 0.8
#: Properties the full-mode trim reads.
_TRIM_READ = (
    "accelerations/udot-ft_sec2",
    "accelerations/wdot-ft_sec2",
    "accelerations/qdot-rad_sec2",
    "velocities/vt-fps",
    "position/radius-to-vehicle-ft",
    "inertia/mass-slugs",
    "inertia/ixx-slugs_ft2",
    "inertia/iyy-slugs_ft2",
    "inertia/izz-slugs_ft2",
    "inertia/ixz-slugs_ft2",
)

#: Where the committed aircraft (``aircraft/``) and scripts (``scripts/``) are found: the clone's
#: top from a clone, ``hsv_jsbsim/_data`` from an installed wheel (see :mod:`hsv_jsbsim.io.files`).
_REPO_ROOT = RESOURCE_ROOT


# ---------------------------------------------------------------------------------------------
# aircraft resolution
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AircraftRef:
    """A JSBSim aircraft on disk: ``root_dir/aircraft/<name>/<name>.xml``, and its vehicle."""

    root_dir: Path
    name: str
    vehicle: object | None  # hsv_jsbsim.vehicle.geometry.Vehicle, None when unknown

    @property
    def xml_path(self) -> Path:
        return self.root_dir / "aircraft" / self.name / f"{self.name}.xml"


def _cache_root() -> Path:
    base = os.environ.get("HSV_JSBSIM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "hsv_jsbsim")
    return Path(base) / "aircraft_roots"


_IXZ_RE = re.compile(r"(<ixz\b[^>]*>)([^<]*)(</ixz>)")


def _paper_variant_from(ref: AircraftRef) -> AircraftRef:
    """The Ixz = 0 variant of an aircraft: the writer's ``<name>_paper`` beside it, or a copy
    of its XML with ``<ixz>`` set to 0 in the cache (nothing else changes)."""
    pname = paper_name(ref.name)
    beside = AircraftRef(ref.root_dir, pname, ref.vehicle)
    if beside.xml_path.is_file():
        return beside
    text = ref.xml_path.read_text()
    if not _IXZ_RE.search(text):
        # no <ixz> element: JSBSim's Ixz is already 0
        return ref
    new = _IXZ_RE.sub(r"\g<1> 0.0 \g<3>", text)
    key = hashlib.sha1(text.encode()).hexdigest()[:16]
    root = _cache_root() / f"paper-{key}"
    folder = root / "aircraft" / pname
    make_output_dir(folder)
    target = folder / f"{pname}.xml"
    if not target.is_file() or target.read_text() != new:
        atomic_write_text(target, new)
    return AircraftRef(root, pname, ref.vehicle)


def resolve_aircraft(vehicle_or_aircraft, assumptions="full", root_dir=None) -> AircraftRef:
    """Find (or write) the JSBSim aircraft for a vehicle, a vehicle name or an aircraft path.

    ``vehicle_or_aircraft``: a :class:`~hsv_jsbsim.vehicle.geometry.Vehicle`, a vehicle name such as
    ``"htv2_like"``, a path to ``.../aircraft/<name>/<name>.xml`` or to its folder.  A vehicle
    uses ``root_dir`` if given, else the repository's ``aircraft/`` when it holds this vehicle,
    else a cache folder (``$HSV_JSBSIM_CACHE`` or ``~/.cache/hsv_jsbsim``) where
    :func:`~hsv_jsbsim.jsbsim.aircraft.write_aircraft` writes it once.  ``assumptions="paper"``
    returns the Ixz = 0 variant.
    """
    if assumptions not in ASSUMPTIONS:
        raise InputError(f"unknown assumptions {assumptions!r}; choose one of {ASSUMPTIONS}")

    ref = None
    if isinstance(vehicle_or_aircraft, (str, Path)) and (
        str(vehicle_or_aircraft).endswith(".xml") or Path(vehicle_or_aircraft).is_dir()
    ):
        p = Path(vehicle_or_aircraft)
        if p.is_dir():
            p = p / f"{p.name}.xml"
        if not p.is_file():
            raise InputError(f"no JSBSim aircraft file {str(p)!r}")
        if p.parent.name != p.stem or p.parent.parent.name != "aircraft":
            raise InputError(f"aircraft file {str(p)!r} must sit at <root>/aircraft/<name>/<name>.xml")
        name = p.stem
        vehicle = None
        base = name[: -len("_paper")] if name.endswith("_paper") else name
        if base in available_vehicles():
            vehicle = load_vehicle(base)
        ref = AircraftRef(p.parent.parent.parent.resolve(), name, vehicle)
    else:
        if isinstance(vehicle_or_aircraft, Vehicle):
            vehicle = vehicle_or_aircraft
        elif isinstance(vehicle_or_aircraft, (str, Path)):
            vehicle = load_vehicle(vehicle_or_aircraft)
        else:
            raise InputError(
                f"vehicle_or_aircraft must be a Vehicle, a vehicle name or an aircraft path, "
                f"got {type(vehicle_or_aircraft).__name__}"
            )
        if root_dir is not None:
            ref = AircraftRef(Path(root_dir).resolve(), vehicle.name, vehicle)
        else:
            repo = AircraftRef(_REPO_ROOT, vehicle.name, vehicle)
            same = False
            if repo.xml_path.is_file() and vehicle.name in available_vehicles():
                same = vehicle_key(load_vehicle(vehicle.name)) == vehicle_key(vehicle)
            ref = repo if same else AircraftRef(_cache_root() / vehicle_key(vehicle), vehicle.name, vehicle)
        if not ref.xml_path.is_file():
            write_aircraft(vehicle, None, ref.root_dir)
    if assumptions == "paper":
        ref = _paper_variant_from(ref)
    return ref


_ENVELOPE_RE = re.compile(r'<function name="hsv/aero/CX-body">(.*?)</function>', re.S)


def aircraft_envelope(xml_path) -> dict | None:
    """(min, max) of the Mach, alpha [deg] and beta [deg] breakpoints of the aircraft's tables
    (keys ``mach``, ``alpha_deg``, ``beta_deg``) and the breakpoints themselves
    (``*_breakpoints*``), read from its body CX table; None for an aircraft not written by
    :mod:`hsv_jsbsim.jsbsim.aircraft`."""
    text = Path(xml_path).read_text()
    m = _ENVELOPE_RE.search(text)
    if not m:
        return None
    block = m.group(1)
    betas = [float(x) for x in re.findall(r'<tableData breakPoint="([^"]+)"', block)]
    table = re.search(r"<tableData[^>]*>(.*?)</tableData>", block, re.S)
    if table is None:
        return None
    first = table.group(1).strip().splitlines()
    alphas = [float(x) for x in first[0].split()]
    machs = [float(line.split()[0]) for line in first[1:] if line.strip()]
    return {
        "mach": (min(machs), max(machs)),
        "alpha_deg": (min(alphas), max(alphas)),
        "beta_deg": (min(betas), max(betas)) if betas else (-math.inf, math.inf),
        "mach_breakpoints": tuple(machs),
        "alpha_breakpoints_deg": tuple(alphas),
        "beta_breakpoints_deg": tuple(betas),
    }


_ENVELOPE_CACHE: dict = {}


def _cached_envelope(xml_path) -> dict | None:
    """:func:`aircraft_envelope`, read once per file version (path, modification time and size):
    a run checks its condition against it, and reading a 7.6 MB aircraft costs 15 ms a run."""
    path = Path(xml_path)
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    if key not in _ENVELOPE_CACHE:
        if len(_ENVELOPE_CACHE) > 16:
            _ENVELOPE_CACHE.clear()
        _ENVELOPE_CACHE[key] = aircraft_envelope(path)
    return _ENVELOPE_CACHE[key]


# ---------------------------------------------------------------------------------------------
# a run: checks, set-up, trim, injection
# ---------------------------------------------------------------------------------------------


RECORD_INTERVAL_S = 0.01
ROWS_PER_PERIOD = 50


def default_record_every(dt_s, max_freq_hz=None) -> int:
    """Steps between recorded rows: every :data:`RECORD_INTERVAL_S` of simulated time, or
    :data:`ROWS_PER_PERIOD` rows per period of ``max_freq_hz``, whichever is finer (at least 1)."""
    interval = RECORD_INTERVAL_S
    if max_freq_hz:
        interval = min(interval, 1.0 / (ROWS_PER_PERIOD * max_freq_hz))
    return max(1, int(math.floor(interval / dt_s + 1e-9)))


def _record_every(record_every, dt_s, spec):
    if record_every is None:
        fmax = spec.max_freq_hz if spec is not None else None
        if spec is not None and spec.model == "broadband":
            return 1
        return default_record_every(dt_s, fmax)
    try:
        r = int(record_every)
    except (TypeError, ValueError):
        raise InputError(f"record_every must be a positive integer, got {record_every!r}") from None
    if r < 1 or r != record_every:
        raise InputError(f"record_every must be a positive integer, got {record_every!r}")
    return r


def broadband_tau_s(vehicle, mach, altitude_m, alpha_deg=0.0):
    """Correlation time tau = F^1.433 delta*/U_e [s] of the Laganelli-Wolfe spectrum for the
    broadband model, at the windward lateral face.

    Uses ``fluctuation.correlation_time_s`` when the aero module provides it; otherwise raises
    InputError asking for ``tau_s`` in the fluctuation dict.
    """
    fn = getattr(fl, "correlation_time_s", None)
    if fn is None:
        raise InputError(
            "broadband fluctuation needs 'tau_s' [s] (the Laganelli-Wolfe correlation time "
            "F^1.433 delta*/U_e): this build's fluctuation module has no correlation_time_s"
        )
    return float(np.asarray(fn(vehicle, mach, altitude_m, alpha_deg)).max())


def _check_condition(ref, altitude_m, mach, alpha_deg, beta0_deg):
    for name, v in (("altitude_m", altitude_m), ("mach", mach), ("alpha_deg", alpha_deg), ("beta0_deg", beta0_deg)):
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(float(v)):
            raise InputError(f"{name} must be a finite number, got {v!r}")
    check_altitude(altitude_m)
    env = _cached_envelope(ref.xml_path)
    if env is not None:
        for name, v, key in (
            ("mach", mach, "mach"),
            ("alpha_deg", alpha_deg, "alpha_deg"),
            ("beta0_deg", beta0_deg, "beta_deg"),
        ):
            lo, hi = env[key]
            if not (lo <= float(v) <= hi):
                raise InputError(f"{name}={v!r} is outside the aero database of aircraft {ref.name!r} [{lo:g}, {hi:g}]")


def _check_run(assumptions, duration_s, dt_s, beta_limit_deg, paper_roll, alpha_deg, hold_mach):
    """Check the run inputs; return (n_steps, paper_roll resolved)."""
    if assumptions not in ASSUMPTIONS:
        raise InputError(f"unknown assumptions {assumptions!r}; choose one of {ASSUMPTIONS}")
    for name, v in (("duration_s", duration_s), ("dt_s", dt_s), ("beta_limit_deg", beta_limit_deg)):
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number, got {v!r}") from None
        if not (math.isfinite(fv) and fv > 0):
            raise InputError(f"{name} must be positive, got {v!r}")
    if dt_s > 0.1:
        raise InputError(f"dt_s={dt_s!r} s is too coarse for a JSBSim run (at most 0.1 s)")
    if paper_roll not in ("auto", "frozen", "free"):
        raise InputError(f"paper_roll must be 'auto', 'frozen' or 'free', got {paper_roll!r}")
    if paper_roll == "auto":
        paper_roll = "frozen" if float(alpha_deg) == 0.0 else "free"
    if hold_mach and assumptions == "paper":
        raise InputError("hold_mach applies to assumptions='full' (the paper mode holds Mach by itself)")
    n_steps = int(round(float(duration_s) / float(dt_s)))
    if n_steps < 1:
        raise InputError(f"duration_s={duration_s!r} is shorter than one step of dt_s={dt_s!r}")
    return n_steps, paper_roll


def _prepare_fdm(ref, dt_s, fdm_pool):
    """A loaded FDM (fresh or from the pool, with its snapshot), reset
    (:func:`hsv_jsbsim.jsbsim.fdm.reset_state`: the same state either way), with the run's dt,
    integrators, every property the run uses checked, and the FCS pitch hold off;
    (fdm, snapshot, has_fcs_pitch)."""
    if fdm_pool is not None:
        fdm, snapshot = fdm_pool.acquire(ref)
    else:
        fdm, snapshot = load(ref), None
        reset_state(fdm)
    fdm.set_dt(float(dt_s))
    set_integrators(fdm)
    nodes(
        fdm,
        list(_TRIM_READ)
        + [p for _, p, _ in RECORD]
        + list(PAPER_READ)
        + [
            CHANNEL_CMD_PROPS["elevator"],
            SWITCH_DAMPING_PROP,
            SWITCH_SIDE_FORCE_PROP,
            SAS_ROLL_HOLD_ON_PROP,
            SAS_YAW_DAMPER_ON_PROP,
            *INJECTED_MOMENT_PROPS.values(),
            *INJECTED_FORCE_PROPS.values(),
        ],
    )
    pm = fdm.get_property_manager()
    has_fcs_pitch = all(pm.hasNode(p) for p in PITCH_SAS_PROPS.values())
    if has_fcs_pitch:
        fdm[PITCH_SAS_PROPS["enabled"]] = 0.0  # on only below, with this trim's gains
    return fdm, snapshot, has_fcs_pitch


def _set_up_paper(fdm, altitude_m, mach, alpha_deg, beta0_deg, dt_s, paper_roll):
    """The paper's assumptions: switches and SAS off, the held path's trim, the initial condition.
    Returns (trim attrs, compensation constants for :func:`hsv_jsbsim.jsbsim.loop.run_loop`)."""
    fdm[SWITCH_DAMPING_PROP] = 0.0
    fdm[SWITCH_SIDE_FORCE_PROP] = 0.0
    # the paper has no SAS: every lateral loop off (those the aircraft has)
    pm = fdm.get_property_manager()
    for key in (
        "roll_hold_enabled",
        "yaw_damper_enabled",
        "sideslip_feedback_enabled",
        "aileron_rudder_interconnect_enabled",
        "lqr_schedule_enabled",
        "pitch_schedule_enabled",
    ):
        prop = SAS_PROPS.get(key)
        if prop is not None and pm.hasNode(prop):
            fdm[prop] = 0.0
    trim, g_ned, w_ned = trim_paper(fdm, altitude_m, mach, alpha_deg)
    inertia = tuple(fdm[f"inertia/{c}-slugs_ft2"] * SLUG_FT2_KG_M2 for c in ("ixx", "iyy", "izz", "ixz"))
    omega = min(ALPHA_HOLD_OMEGA_RAD_S, 0.3 / dt_s)
    paper = {
        "G_ned": tuple(g_ned),
        "w_ned": tuple(w_ned),
        "inertia": inertia,
        "alpha_rad": math.radians(alpha_deg),
        "alpha_hold_omega": omega,
        "alpha_hold_zeta": ALPHA_HOLD_ZETA,
        "roll": paper_roll,
    }
    trim["paper_roll"] = paper_roll
    trim["alpha_hold_omega_rad_s"] = omega
    set_initial_conditions(fdm, altitude_m, mach, alpha_deg, beta0_deg, arc_pitch_rate(fdm))
    return trim, paper


def _set_up_full(fdm, altitude_m, mach, alpha_deg, beta0_deg, hold_mach, pitch_hold, has_fcs_pitch):
    """The full model: JSBSim's trim, the pitch SAS designed on its derivatives, the initial
    condition.  Returns (trim attrs, the Python pitch SAS constants or None)."""
    trim = trim_full(fdm, altitude_m, mach, alpha_deg, hold_mach)
    q0 = arc_pitch_rate(fdm)
    set_initial_conditions(fdm, altitude_m, mach, trim["alpha_trim_deg"], beta0_deg, q0)
    pitch_sas = None
    if pitch_hold:
        gains = pitch_sas_gains(
            trim["z_alpha_per_s"],
            trim["dqdot_dalpha_per_s2_deg"] * DEG_PER_RAD,
            trim["dqdot_dq_per_s"],
            trim["dqdot_delevator_per_s2_deg"],
        )
        trim.update(
            pitch_sas_k_alpha_deg_per_rad=gains["k_alpha_deg_per_rad"],
            pitch_sas_k_q_deg_per_rad_s=gains["k_q_deg_per_rad_s"],
        )
        if has_fcs_pitch:
            # the aircraft's own pitch SAS (FCS, no Python per step), with this trim's gains:
            # elevator = cmd + kalpha (alpha - alpha_cmd) + kq sqrt(qbar_ref/qbar) q  [deg]
            engage_fcs_pitch_hold(fdm, trim, q0, gains)
            trim["pitch_sas_impl"] = "fcs"
        else:
            pitch_sas = {
                "elevator_deg": trim["elevator_trim_deg"],
                "alpha_rad": math.radians(trim["alpha_trim_deg"]),
                "q_rad_s": q0,
                **gains,
            }
            trim["pitch_sas_impl"] = "python"
        set_initial_conditions(fdm, altitude_m, mach, trim["alpha_trim_deg"], beta0_deg, q0)
    trim["pitch_hold"] = bool(pitch_hold)
    return trim, pitch_sas


@dataclass
class _Injection:
    """What the step loop injects: the modulation per step ``g`` (list), ``coeff_fn(mach, alt,
    alpha_deg)`` -> (N, L) [N m per unit g, per rad of beta if ``parametric``], re-evaluated every
    ``update_every`` steps, and the run attrs it adds."""

    g: list | None = None
    parametric: bool = True
    coeff_fn: object = None
    update_every: int = 1
    attrs: dict | None = None


def _injection(spec, vehicle, n_steps, dt_s, seed, mach, altitude_m, alpha_deg, beta_ref_deg, constant):
    """The fluctuation injection of ``spec`` at the start condition (``mach``, ``altitude_m``,
    ``alpha_deg``); ``beta_ref_deg`` sets a non-parametric model's amplitude; ``constant``: the
    coefficients stay at the start condition (else they follow the Mach, altitude and angle of
    attack every ``spec.update_interval_s``)."""
    if spec is None:
        return _Injection(update_every=n_steps + 1, attrs={})
    tau = spec.tau_s
    if spec.model == "broadband" and tau is None:
        tau = broadband_tau_s(vehicle, mach, altitude_m, alpha_deg)
    g = synthesise(spec, n_steps, dt_s, seed=seed, tau_s=tau).tolist()
    coeffs = CoefficientSchedule(vehicle)
    parametric = spec.parametric
    nb0, lb0 = coeffs.at(mach, altitude_m, alpha_deg)
    amp = spec.scale if parametric else spec.scale * math.radians(beta_ref_deg)
    fixed_n, fixed_l = spec.N_amplitude_Nm, spec.L_amplitude_Nm
    ui = spec.update_interval_s
    if constant or ui is None:
        update_every = n_steps + 1
    else:
        update_every = max(1, int(round(ui / dt_s)))
    if constant:
        const = (fixed_n if fixed_n is not None else amp * nb0, fixed_l if fixed_l is not None else amp * lb0)

        def coeff_fn(m, h, a):
            return const
    else:

        def coeff_fn(m, h, a):
            nb, lb = coeffs.at(m, h, a)
            return (fixed_n if fixed_n is not None else amp * nb, fixed_l if fixed_l is not None else amp * lb)

    attrs = {
        "fluctuation": to_jsonable({k: v for k, v in spec.__dict__.items() if k != "extra"}),
        "N_betaf_Nm": nb0,
        "L_betaf_Nm": lb0,
        "tau_s": tau,
        "update_every_steps": update_every,
    }
    return _Injection(g=g, parametric=parametric, coeff_fn=coeff_fn, update_every=update_every, attrs=attrs)


def _surfaces(vehicle):
    """(position property, lower, upper limit [deg]) of each control surface of ``vehicle``
    (None for an unknown vehicle): what the loop checks for saturation."""
    if vehicle is None:
        return None
    return [
        (surface_position_prop(s.name), float(s.deflection_limits_deg[0]), float(s.deflection_limits_deg[1]))
        for s in vehicle.control_surfaces
    ]


def engage_fcs_pitch_hold(fdm, trim, q0_rad_s, gains) -> None:
    """Engage the aircraft's own pitch SAS (its FCS, no Python per step) about ``trim`` (the
    ``alpha_trim_deg`` / ``elevator_trim_deg`` of :func:`hsv_jsbsim.jsbsim.trim.trim_full`) with
    ``gains`` (``k_alpha_deg_per_rad``, ``k_q_deg_per_rad_s`` of
    :func:`hsv_jsbsim.stability.sas.pitch_sas_gains`): elevator = cmd + kalpha (alpha - alpha_cmd)
    + kq sqrt(qbar_ref/qbar) q [deg], the command offset so that the initial pitch rate
    ``q0_rad_s`` (the turn of the local horizontal) needs no elevator change."""
    fdm[PITCH_SAS_PROPS["enabled"]] = 1.0
    if fdm.get_property_manager().hasNode(SAS_PROPS["pitch_schedule_enabled"]):
        fdm[SAS_PROPS["pitch_schedule_enabled"]] = 0.0  # this trim's gains, not the aircraft's schedule
    fdm[PITCH_SAS_PROPS["alpha_command_deg"]] = trim["alpha_trim_deg"]
    fdm[PITCH_SAS_PROPS["kalpha_deg_per_deg"]] = gains["k_alpha_deg_per_rad"] / DEG_PER_RAD
    fdm[PITCH_SAS_PROPS["kq_deg_per_deg_s"]] = gains["k_q_deg_per_rad_s"] / DEG_PER_RAD
    fdm[PITCH_SAS_PROPS["qbar_ref_Pa"]] = fdm["aero/qbar-psf"] * PSF_PA
    fdm[CHANNEL_CMD_PROPS["elevator"]] = trim["elevator_trim_deg"] - gains["k_q_deg_per_rad_s"] * q0_rad_s


def simulate(
    vehicle_or_aircraft,
    altitude_m,
    mach,
    alpha_deg=0.0,
    beta0_deg=1.0,
    duration_s=20.0,
    dt_s=0.001,
    fluctuation=None,
    seed=None,
    assumptions="full",
    *,
    root_dir=None,
    beta_limit_deg=DEFAULT_BETA_LIMIT_DEG,
    hold_mach=False,
    growth_window_s=None,
    paper_roll="auto",
    record_every=None,
    pitch_hold=True,
    alpha_limit_deg=DEFAULT_ALPHA_LIMIT_DEG,
    fdm_pool=None,
) -> pd.DataFrame:
    """Fly the vehicle's JSBSim aircraft from a trimmed condition with an initial sideslip.

    Parameters
    ----------
    vehicle_or_aircraft : Vehicle, str or path
        See :func:`resolve_aircraft`.
    altitude_m, mach : float
        Initial altitude [m] (0-86 km) and Mach number (inside the aircraft's tables).
    alpha_deg : float
        Angle of attack [deg]: the trim's starting guess (``"full"``) or the held value (``"paper"``).
    beta0_deg : float
        Initial sideslip [deg] (positive: wind from the right).
    duration_s, dt_s : float
        Simulated time and JSBSim step [s].
    fluctuation : dict or None
        The injected fluctuation, e.g. ``{"model": "sine", "freq_hz": 1.0, "scale": 1.0}``;
        keys in :class:`hsv_jsbsim.prms.signals.FluctuationSpec`.  None: no injection.
    seed : int or None
        Seeds the broadband process and random multi-sine phases.
    assumptions : {"full", "paper"}
        The whole 6-DOF model with the vehicle's SAS, or the paper's simplifications (module doc).
    root_dir : path, optional
        JSBSim root to use or write the aircraft in.
    beta_limit_deg : float
        |beta| beyond which the run stops and is flagged diverged (checked every step).
    alpha_limit_deg : float or None
        Departure of alpha from its initial value beyond which the run stops and is flagged
        diverged (checked at every recorded row; None: no limit).
    fdm_pool : FDMPool, optional
        Reuse a loaded FDM of this aircraft from the pool (and return it there after the run)
        instead of loading the aircraft again: for many runs in one process (Monte Carlo
        workers). The results are bit for bit those of a fresh FDM, whatever the pooled one
        flew before (:func:`hsv_jsbsim.jsbsim.fdm.reset_state`).
    hold_mach : bool
        ``"full"`` only: a constant forward force equal to the trim drag.
    growth_window_s : (float, float), optional
        Time window of the growth-rate fit; default: the window
        :func:`hsv_jsbsim.stability.growth.estimate_growth` finds itself (skipping the initial
        transient, stopping above a round-off floor or a saturation plateau).
    pitch_hold : bool
        ``"full"`` only: the pitch stability augmentation through the elevator channel (on by
        default; the default vehicle is statically unstable in pitch, see
        :data:`PITCH_SAS_OMEGA_RAD_S`).  Gains from the trim's own pitch derivatives
        (:func:`hsv_jsbsim.stability.sas.pitch_sas_gains`).
    record_every : int, optional
        Steps between recorded rows (beta is checked against the limit every step); default
        :func:`default_record_every`: every 10 ms of simulated time or 50 rows per period of the
        fastest forcing, whichever is finer.
    paper_roll : {"auto", "frozen", "free"}
        ``"paper"`` only: how the paper's phi ~ 0 is met; ``"auto"`` (default) is ``"frozen"``
        at alpha_deg = 0 and ``"free"`` otherwise.  ``"frozen"`` cancels the
        whole roll moment (aerodynamic and injected), so p = phi = 0 and JSBSim integrates
        beta'' = -(N_beta0 + scale N_betaf g(t)) cos(alpha0) beta / Iz: exactly the paper's
        Mathieu equation at alpha0 = 0 (its cases); at alpha0 != 0 it lacks the paper's
        -alpha0 L_beta/Ix term.  ``"free"`` lets the vehicle roll (p' = L/Ix) and keeps that
        term; with this vehicle's small Ix the roll rate is about 400 beta rad/s and the body
        spins up within seconds once beta passes ~0.5 deg, so use it with small beta only
        (the body's roll rate, not the equation, limits it: the gyroscopic compensation acts
        one step late).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, one row every ``record_every`` steps and the final state;
        ``attrs``: ``diverged``,
        ``diverged_time_s``, ``altitude_drift_m``, ``mach_drift``, ``alpha_drift_deg`` (and
        their maximum deviations), ``k_log10_per_s`` (:func:`hsv_jsbsim.stability.growth.estimate_growth`,
        stroboscopic for a single forcing frequency, else the norm fit) with ``k_method``,
        ``k_too_short``, the trim (``alpha_trim_deg``, ``elevator_trim_deg`` ...), the
        fluctuation coefficients at the start (``N_betaf_Nm``, ``L_betaf_Nm``), the run inputs.
    """
    n_steps, paper_roll = _check_run(assumptions, duration_s, dt_s, beta_limit_deg, paper_roll, alpha_deg, hold_mach)
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    if spec is not None:
        spec.check_dt(float(dt_s))
    record_every = _record_every(record_every, float(dt_s), spec)
    ref = resolve_aircraft(vehicle_or_aircraft, assumptions, root_dir)
    _check_condition(ref, altitude_m, mach, alpha_deg, beta0_deg)
    if spec is not None and ref.vehicle is None:
        raise InputError(f"aircraft {ref.name!r} has no known vehicle: the fluctuation coefficients need one")

    fdm, snapshot, has_fcs_pitch = _prepare_fdm(ref, dt_s, fdm_pool)
    h, m, a, b0 = float(altitude_m), float(mach), float(alpha_deg), float(beta0_deg)
    paper = pitch_sas = None
    if assumptions == "paper":
        trim, paper = _set_up_paper(fdm, h, m, a, b0, float(dt_s), paper_roll)
    else:
        trim, pitch_sas = _set_up_full(fdm, h, m, a, b0, hold_mach, pitch_hold, has_fcs_pitch)
    attrs = {
        "assumptions": assumptions,
        "aircraft": ref.name,
        "aircraft_root": str(ref.root_dir),
        "altitude_m": h,
        "mach": m,
        "alpha_deg": a,
        "beta0_deg": b0,
        "duration_s": float(duration_s),
        "dt_s": float(dt_s),
        "seed": seed,
        "fluctuation": None,
        "integrator_rotational": ADAMS_BASHFORTH_2,
        "integrator_rotational_name": "Adams-Bashforth 2",
        **trim,
    }
    beta_ref = spec.beta_ref_deg if spec is not None and spec.beta_ref_deg is not None else b0
    inj = _injection(
        spec,
        ref.vehicle,
        n_steps,
        float(dt_s),
        seed,
        m,
        h,
        trim["alpha_trim_deg"],
        beta_ref,
        constant=assumptions == "paper" or (spec is not None and spec.update_interval_s is None),
    )
    attrs.update(inj.attrs)
    out, diverged, _ = run_loop(
        fdm,
        n_steps,
        float(dt_s),
        g=inj.g,
        parametric=inj.parametric,
        coeff_fn=inj.coeff_fn,
        update_every=inj.update_every,
        record_every=record_every,
        beta_limit_rad=math.radians(float(beta_limit_deg)),
        paper=paper,
        pitch_sas=pitch_sas,
        alpha_limit_rad=None if alpha_limit_deg is None else math.radians(float(alpha_limit_deg)),
        surfaces=_surfaces(ref.vehicle),
    )
    if fdm_pool is not None:
        fdm_pool.release(ref, fdm, snapshot)
    return history(out, diverged, attrs, spec, growth_window_s)


# ---------------------------------------------------------------------------------------------
# JSBSim scripts
# ---------------------------------------------------------------------------------------------


#: The commands a script sets, as extra recorded columns (``run_script(..., record_properties=
#: COMMAND_PROPERTIES)``): the bank command of the roll hold and the lateral LQR, the pitch SAS's
#: alpha command and the three channel commands [deg].
COMMAND_PROPERTIES = {
    "phi_cmd_deg": SAS_PROPS["roll_hold_phi_command_deg"],
    "alpha_cmd_deg": PITCH_SAS_PROPS["alpha_command_deg"],
    "rudder_cmd_deg": CHANNEL_CMD_PROPS["rudder"],
    "aileron_cmd_deg": CHANNEL_CMD_PROPS["aileron"],
    "elevator_cmd_deg": CHANNEL_CMD_PROPS["elevator"],
}


def _record_properties(record_properties) -> dict[str, str]:
    """``record_properties`` checked: a mapping of column names (str) to property paths (str)."""
    if record_properties is None:
        return {}
    if not hasattr(record_properties, "items"):
        raise InputError(
            f"record_properties must be a mapping {{column: JSBSim property}}, got {type(record_properties).__name__}"
        )
    out = {}
    for col, prop in record_properties.items():
        if not (isinstance(col, str) and col and isinstance(prop, str) and prop):
            raise InputError(f"record_properties needs non-empty strings, got {col!r}: {prop!r}")
        out[col] = prop
    return out


def run_script(
    script_path,
    fluctuation=None,
    seed=None,
    *,
    root_dir=None,
    beta_limit_deg=DEFAULT_BETA_LIMIT_DEG,
    duration_s=None,
    record_every=None,
    growth_window_s=None,
    record_properties=None,
) -> pd.DataFrame:
    """Run a JSBSim script with the fluctuation hook active; return the time history.

    The script's aircraft is loaded from ``root_dir`` (default: the repository, the folder that
    holds ``scripts/``).  JSBSim's dt and end time come from the script (``duration_s`` cuts it
    shorter); the rotational integrators are set to Adams-Bashforth 2 after loading.  The
    fluctuation coefficients follow the current Mach, altitude and angle of attack
    (``update_interval_s``).

    ``record_properties``: a mapping ``{column: JSBSim property}`` of extra columns recorded after
    :data:`COLUMNS` at every recorded row, the property's value as JSBSim gives it (e.g.
    :data:`COMMAND_PROPERTIES`, the commands a script sets); None (default): :data:`COLUMNS` only.
    ``attrs["recorded_properties"]`` keeps the mapping.
    """
    import jsbsim

    p = Path(script_path)
    if not p.is_file():
        raise InputError(f"no JSBSim script {str(p)!r}")
    root = (
        Path(root_dir)
        if root_dir is not None
        else (p.resolve().parent.parent if p.resolve().parent.name == "scripts" else _REPO_ROOT)
    )
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    text = p.read_text()
    m = re.search(r'<use\s+aircraft="([^"]+)"', text)
    if not m:
        raise InputError(f"script {str(p)!r} names no aircraft (<use aircraft=...>)")
    name = m.group(1)
    xml = root / "aircraft" / name / f"{name}.xml"
    if not xml.is_file():
        raise InputError(f"script {str(p)!r} uses aircraft {name!r} but {str(xml)!r} does not exist")
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_debug_level(0)
    try:
        ok = fdm.load_script(str(p.resolve()))
    except Exception as exc:  # noqa: BLE001 - JSBSim's own error types; a user error here
        raise InputError(f"JSBSim could not load script {str(p)!r}: {exc}") from None
    if not ok:
        raise InputError(
            f"JSBSim could not load script {str(p)!r} or its aircraft {name!r} (load_script returned False)"
        )
    set_integrators(fdm)
    if not fdm.run_ic():
        raise InputError(f"JSBSim refused the initial conditions of script {str(p)!r}")
    dt = fdm.get_delta_t()
    end = None
    me = re.search(r'<run\b[^>]*\bend="([^"]+)"', text)
    if me:
        end = float(me.group(1))
    if duration_s is not None:
        end = float(duration_s) if end is None else min(end, float(duration_s))
    if end is None:
        raise InputError(f"script {str(p)!r} has no <run end=...> and no duration_s was given")
    n_steps = int(round(end / dt)) + 1
    record_every = _record_every(record_every, dt, spec)
    attrs = {
        "script": str(p),
        "aircraft": name,
        "aircraft_root": str(root),
        "dt_s": float(dt),
        "seed": seed,
        "fluctuation": None,
        "integrator_rotational": ADAMS_BASHFORTH_2,
        "integrator_rotational_name": "Adams-Bashforth 2",
    }
    vehicle = None
    base = name[: -len("_paper")] if name.endswith("_paper") else name
    if spec is not None:
        spec.check_dt(dt)
        if base not in available_vehicles():
            raise InputError(f"script aircraft {name!r} has no known vehicle: the fluctuation coefficients need one")
    if base in available_vehicles():
        vehicle = load_vehicle(base)
    inj = _injection(
        spec,
        vehicle,
        n_steps,
        dt,
        seed,
        fdm["velocities/mach"],
        fdm["position/h-sl-ft"] * FT_M,
        fdm["aero/alpha-deg"],
        spec.beta_ref_deg if spec is not None and spec.beta_ref_deg is not None else 1.0,
        constant=False,
    )
    attrs.update({k: inj.attrs[k] for k in ("fluctuation", "tau_s") if k in inj.attrs})
    extra = _record_properties(record_properties)
    if extra:
        attrs["recorded_properties"] = dict(extra)
    out, diverged, _ended = run_loop(
        fdm,
        n_steps,
        dt,
        g=inj.g,
        parametric=inj.parametric,
        coeff_fn=inj.coeff_fn,
        update_every=inj.update_every,
        record_every=record_every,
        beta_limit_rad=math.radians(float(beta_limit_deg)),
        paper=None,
        stop_on_script_end=True,
        surfaces=_surfaces(vehicle),
        extra_record=extra,
    )
    return history(out, diverged, attrs, spec, growth_window_s)
